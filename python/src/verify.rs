//! `empc.verify`: the independent judge (empc-verify) as one call, the steps
//! of `empc verify`: enumerate the partition unless given one, trace seeded
//! random OASS paths unless given traces, check every trace step (KKT and
//! Clarabel), the region transitions, the partition by sampling and, with
//! `certify`, by LPs. A failed check is a `Report` with `ok == False`.

use std::path::PathBuf;

use empc::trace::Trace;
use empc::Tolerances;
use empc_regions::{explore_file, ExploreOptions};
use empc_verify::certified::{check_partition_certified, CertifyOptions};
use empc_verify::partition::{check_partition_sampled, check_trace_regions, SampleOptions};
use empc_verify::paths::random_oass_traces;
use empc_verify::{check_trace, ReferenceSolver, Report, VerifyError};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors;
use crate::interrupt;
use crate::online::PyTrace;
use crate::partition::PyPartition;
use crate::problem::{json_to_py, PyMpqp};

/// Random OASS paths traced when neither traces nor paths are given.
const DEFAULT_PATHS: usize = 8;
/// Radius cap for sampling unbounded feasible parameter sets.
const RADIUS_CAP: f64 = 1e3;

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
/// paths to trace (default 8 when no traces are given); `samples`: uniform samples of the
/// feasible parameter set (a quarter as many again near its boundary);
/// `certify`: also the LP-certified checks; `seed` fixes every random choice.
/// Runs without the GIL; Ctrl-C stops it between traces.
#[pyfunction]
#[pyo3(signature = (mpqp, partition=None, traces=None, certify=false, samples=200, paths=None, seed=0, threads=1))]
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
    // Given only traces, only those are checked (as `empc verify --trace`).
    let only_traces = !given.is_empty() && partition.is_none() && paths.is_none();
    let paths = paths.unwrap_or(if given.is_empty() { DEFAULT_PATHS } else { 0 });
    let report = interrupt::run(py, |cancel| -> Result<Report, VerifyError> {
        let mut report = Report::new();
        // 1. The partition: given, or enumerated here.
        let explored;
        let partition = match &given_partition {
            Some(p) => Some(p.as_ref()),
            None if only_traces => None,
            None => {
                let options = ExploreOptions {
                    threads,
                    tolerances: tol,
                    ..ExploreOptions::default()
                };
                match explore_file(file, &options, &mut |_| cancel.checkpoint()) {
                    Ok(p) => {
                        report.pass("partition.explore");
                        explored = p;
                        Some(&explored)
                    }
                    Err(e) => {
                        report.fail(
                            "partition.explore",
                            "problem",
                            "the region explorer failed",
                            e.to_string(),
                            "a partition",
                        );
                        None
                    }
                }
            }
        };
        // 2. The traces: given, plus random OASS paths.
        let mut traces = given;
        traces.extend(random_oass_traces(
            qp,
            &file.name,
            &tol,
            paths,
            seed,
            RADIUS_CAP,
            &mut report,
        ));
        // 3. Every step of every trace, and its region transitions.
        let mut solver = ReferenceSolver::new(qp, &tol)?;
        for (label, trace) in &traces {
            cancel.checkpoint();
            check_trace(qp, trace, &tol, &mut solver, label, &mut report)?;
            if let Some(p) = partition {
                check_trace_regions(p, trace, &tol, label, &mut report);
            }
        }
        // 4. The partition by sampling, then by LPs.
        if let Some(p) = partition {
            cancel.checkpoint();
            let options = SampleOptions {
                samples,
                boundary_samples: samples / 4,
                seed,
                radius_cap: RADIUS_CAP,
                ..SampleOptions::default()
            };
            check_partition_sampled(p, &tol, &options, &mut report)?;
            if certify {
                cancel.checkpoint();
                check_partition_certified(p, &tol, &CertifyOptions::default(), &mut report)?;
            }
        }
        Ok(report)
    })?
    .map_err(errors::verify)?;
    Ok(PyReport { inner: report })
}
