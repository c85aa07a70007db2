//! `empc.verify`: the independent judge (empc-verify) as one call, the steps
//! of `empc verify` (`empc_verify::run::run_checks`, shared with the CLI):
//! enumerate the partition unless given one, trace seeded
//! random OASS paths unless given traces, check every trace step (KKT and
//! Clarabel), the region transitions, the partition by sampling and, with
//! `certify`, by LPs. A failed check is a `Report` with `ok == False`.

use std::path::PathBuf;

use empc::trace::Trace;
use empc::Tolerances;
use empc_verify::run::{run_checks, RunOptions, Stage};
use empc_verify::{Report, VerifyError};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors;
use crate::interrupt;
use crate::online::PyTrace;
use crate::partition::PyPartition;
use crate::problem::{json_to_py, PyMpqp};

/// The verifier's verdict: `ok`, `checks` (name -> {"checked", "failed"}),
/// `failures` (dicts with check, location, message, found, expected) and
/// `worst` (name -> {"value", "location"}). `str(report)` is the table of
/// `empc verify`.
#[pyclass(name = "Report", module = "empc", frozen)]
pub struct PyReport {
    inner: Report,
}

#[pymethods]
impl PyReport {
    /// True when every check held.
    #[getter]
    fn ok(&self) -> bool {
        self.inner.ok()
    }
    /// Check name -> {"checked": int, "failed": int}.
    #[getter]
    fn checks<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (name, count) in self.inner.checks() {
            let c = PyDict::new(py);
            c.set_item("checked", count.checked)?;
            c.set_item("failed", count.failed)?;
            d.set_item(name, c)?;
        }
        Ok(d)
    }
    /// The recorded failures (at most 50 per check), as in the JSON report.
    #[getter]
    fn failures<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let value = serde_json::to_value(self.inner.failures())
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        json_to_py(py, &value)
    }
    /// The whole report as the JSON document of `empc verify --json` (a dict).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_py(py, &self.inner.to_json())
    }
    fn __str__(&self) -> String {
        self.inner.to_string()
    }
    fn __repr__(&self) -> String {
        let checked: usize = self.inner.checks().values().map(|c| c.checked).sum();
        format!(
            "Report(ok={}, {} checks, {} failures)",
            if self.inner.ok() { "True" } else { "False" },
            checked,
            self.inner
                .checks()
                .values()
                .map(|c| c.failed)
                .sum::<usize>()
        )
    }
}

/// The `k`-th trace of a list (0-based), given as a Trace object (named
/// `trace K+1`) or as a path to an empc-trace-v1 file (named by the path).
pub(crate) fn trace_of(obj: &Bound<'_, PyAny>, k: usize) -> PyResult<(String, Trace)> {
    if let Ok(t) = obj.cast::<PyTrace>() {
        return Ok((format!("trace {}", k + 1), t.get().inner.clone()));
    }
    let path: PathBuf = obj.extract().map_err(|_| {
        PyValueError::new_err("traces: expected a list of empc.Trace objects or file paths")
    })?;
    let (trace, warnings) = Trace::read_with_warnings(&path).map_err(errors::problem)?;
    errors::warn_file(obj.py(), &path, &warnings)?;
    Ok((path.display().to_string(), trace))
}

/// Checks an mpQP's partition and online-solver paths against KKT and the
/// interior-point solver Clarabel (see the module docs); returns a Report.
/// `partition`: a Partition of `mpqp` (enumerated when None); `traces`:
/// Trace objects or empc-trace-v1 paths (given traces alone, without
/// `partition` or `paths`, are checked on their own); `paths`: random OASS
/// paths to trace (default 8 when no traces are given); `samples`: uniform
/// samples of the feasible parameter set (a quarter as many again near its
/// boundary);
/// `certify`: also the LP-certified checks; `seed` fixes every random choice;
/// `allow_interrupted`: accept traces that end with an `interrupted` event
/// (a change budget ran out). Runs without the GIL; Ctrl-C stops it within
/// the enumeration, between traces, samples, regions and certified claims.
#[pyfunction]
#[pyo3(signature = (mpqp, partition=None, traces=None, certify=false, samples=200, paths=None, seed=0, threads=1, allow_interrupted=false))]
#[allow(clippy::too_many_arguments)]
pub fn verify(
    py: Python<'_>,
    mpqp: &PyMpqp,
    partition: Option<&PyPartition>,
    traces: Option<Vec<Bound<'_, PyAny>>>,
    certify: bool,
    samples: usize,
    paths: Option<usize>,
    seed: u64,
    threads: usize,
    allow_interrupted: bool,
) -> PyResult<PyReport> {
    let tol = Tolerances::default();
    let qp = mpqp.problem();
    let file = &mpqp.file;
    let given: Vec<(String, Trace)> = traces
        .unwrap_or_default()
        .iter()
        .enumerate()
        .map(|(k, t)| trace_of(t, k))
        .collect::<PyResult<_>>()?;
    for (label, trace) in &given {
        empc_verify::validate_trace(qp, trace)
            .map_err(|e| PyValueError::new_err(format!("traces: {label}: {e}")))?;
    }
    if let Some(p) = partition {
        if p.inner.problem.problem.data() != qp.data() {
            return Err(PyValueError::new_err(
                "partition: it belongs to another problem than mpqp",
            ));
        }
    }
    let given_partition = partition.map(|p| p.inner.clone());
    let report = interrupt::run(py, |cancel| -> Result<Report, VerifyError> {
        // Every stage report is a chance to stop on Ctrl-C: between layers of
        // the enumeration, traces, samples, regions and certified claims.
        let stop_here = |_: Stage| cancel.checkpoint();
        let options = RunOptions {
            paths,
            samples,
            certify,
            allow_interrupted,
            explore_threads: threads,
            seed,
            tolerances: tol,
            progress: Some(&stop_here),
            ..RunOptions::default()
        };
        Ok(run_checks(file, given_partition.as_deref(), given, &options)?.report)
    })?
    .map_err(errors::verify)?;
    Ok(PyReport { inner: report })
}
