//! `empc.Mpqp`: a validated multi-parametric QP
//!
//! ```text
//! minimize over z   1/2 z'Hz + (f + F theta)'z
//! subject to        G z <= w + S theta        (rows in `equalities` hold with =)
//! parameters        theta_A theta <= theta_b
//! ```
//!
//! with its mpqp-v1 file, a summary (`info`) and the built-in examples.

use std::path::PathBuf;

use empc::examples::{traffic2d, Traffic2dVariant};
use empc::mpc::condense_with;
use empc::mpqp::SUMMARY_RADIUS_CAP;
use empc::{MpqpData, MpqpFile, RowKind, Tolerances};
use empc_verify::ReferenceOutcome;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays::{self, Dim};
use crate::errors;

/// A multi-parametric QP, validated on construction:
///
///     minimize over z   1/2 z'Hz + (f + F theta)'z
///     subject to        G z <= w + S theta     (rows in `equalities` hold with =)
///     parameters        theta_A theta <= theta_b
///
/// Arguments are float64 arrays (anything numpy converts; C or F order;
/// copied once): H (n, n) symmetric positive definite, f (n,), F (n, p),
/// G (m, n), w (m,), S (m, p), theta_A (q, p), theta_b (q,), and
/// `equalities`, a list of row indices of G. A wrong shape, a NaN, an
/// asymmetric or indefinite H or an empty parameter set raise ValueError
/// naming the argument.
#[pyclass(name = "Mpqp", module = "empc", frozen)]
pub struct PyMpqp {
    pub file: MpqpFile,
}

impl PyMpqp {
    pub fn problem(&self) -> &empc::Mpqp {
        &self.file.problem
    }

    fn theta_as<'py>(
        &self,
        name: &str,
        theta: &Bound<'py, PyAny>,
    ) -> PyResult<nalgebra::DVector<f64>> {
        arrays::vector(name, theta, Dim::Is(self.problem().p()))
    }
}

/// A Python object from a JSON value (through the `json` module: one code
/// path for every nested report).
pub fn json_to_py<'py>(py: Python<'py>, value: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?
        .call_method1("loads", (value.to_string(),))
}

#[pymethods]
impl PyMpqp {
    #[new]
    #[pyo3(signature = (H, f, F, G, w, S, theta_A, theta_b, equalities=None, name=None))]
    #[allow(non_snake_case, clippy::too_many_arguments)]
    fn new(
        H: &Bound<'_, PyAny>,
        f: &Bound<'_, PyAny>,
        F: &Bound<'_, PyAny>,
        G: &Bound<'_, PyAny>,
        w: &Bound<'_, PyAny>,
        S: &Bound<'_, PyAny>,
        theta_A: &Bound<'_, PyAny>,
        theta_b: &Bound<'_, PyAny>,
        equalities: Option<&Bound<'_, PyAny>>,
        name: Option<String>,
    ) -> PyResult<Self> {
        let h = arrays::matrix("H", H, Dim::Any("n"), Dim::Any("n"))?;
        let n = h.nrows();
        if h.ncols() != n {
            return Err(PyValueError::new_err(format!(
                "H: expected a square 2-D array of shape (n, n), got shape ({n}, {})",
                h.ncols()
            )));
        }
        let f = arrays::vector("f", f, Dim::Is(n))?;
        let f_theta = arrays::matrix("F", F, Dim::Is(n), Dim::Any("p"))?;
        let p = f_theta.ncols();
        let g = arrays::matrix("G", G, Dim::Any("m"), Dim::Is(n))?;
        let m = g.nrows();
        let w = arrays::vector("w", w, Dim::Is(m))?;
        let s_theta = arrays::matrix("S", S, Dim::Is(m), Dim::Is(p))?;
        let theta_a = arrays::matrix("theta_A", theta_A, Dim::Any("q"), Dim::Is(p))?;
        let q = theta_a.nrows();
        let theta_b = arrays::vector("theta_b", theta_b, Dim::Is(q))?;
        let equalities = arrays::indices("equalities", equalities)?;
        let data = MpqpData {
            h,
            f,
            f_theta,
            g,
            w,
            s_theta,
            equalities,
            theta_a,
            theta_b,
        };
        let problem = empc::Mpqp::new(data, &Tolerances::default()).map_err(errors::problem)?;
        Ok(Self {
            file: MpqpFile::new(name.unwrap_or_default(), "built in Python", problem),
        })
    }

    /// Reads an mpqp-v1 JSON file (problems and sequences). OSError when the
    /// file cannot be read, ValueError when it is malformed.
    #[staticmethod]
    fn from_file(path: PathBuf) -> PyResult<Self> {
        let file = MpqpFile::read(&path, &Tolerances::default()).map_err(errors::problem)?;
        Ok(Self { file })
    }

    /// Writes the problem as an mpqp-v1 JSON file (information keys kept).
    fn to_file(&self, path: PathBuf) -> PyResult<()> {
        self.file.write(&path).map_err(errors::problem)
    }

    /// Dimensions (n, m, p, q), number of equality rows, zero rows of G,
    /// cond(H) (`condition_number_h`: exact up to n = 200, a lower-bound
    /// estimate above, `condition_number_h_exact` says which), and the
    /// Chebyshev balls of the parameter set and of the feasible parameter set
    /// (the latter's radius is a lower bound, taken in the lifted (theta, z)
    /// space), as a dict.
    fn info<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let qp = self.problem();
        let tol = Tolerances::default();
        let set = |s: Option<empc::mpqp::ParameterSetSummary>| -> PyResult<Bound<'py, PyDict>> {
            let d = PyDict::new(py);
            d.set_item("empty", s.is_none())?;
            if let Some(s) = s {
                d.set_item("bounded", s.bounded)?;
                d.set_item("chebyshev_center", s.center)?;
                d.set_item("chebyshev_radius", s.radius)?;
            }
            Ok(d)
        };
        let d = PyDict::new(py);
        d.set_item("name", &self.file.name)?;
        d.set_item("n", qp.n())?;
        d.set_item("m", qp.m())?;
        d.set_item("p", qp.p())?;
        d.set_item("q", qp.q())?;
        d.set_item(
            "equalities",
            qp.row_kinds()
                .iter()
                .filter(|k| **k == RowKind::Equality)
                .count(),
        )?;
        d.set_item(
            "parameter_only_rows",
            qp.parameter_only_rows().collect::<Vec<_>>(),
        )?;
        d.set_item(
            "always_true_rows",
            qp.always_true_rows().collect::<Vec<_>>(),
        )?;
        // Exact for n <= 200, a Lanczos lower bound above (seconds, not
        // minutes, at n = 3000); the flag says which.
        let (condition, exact) = qp.condition_number_estimate();
        d.set_item("condition_number_h", condition)?;
        d.set_item("condition_number_h_exact", exact)?;
        d.set_item(
            "parameter_set",
            set(qp.parameter_set_summary(SUMMARY_RADIUS_CAP, &tol))?,
        )?;
        d.set_item(
            "feasible_parameter_set",
            set(qp.feasible_parameter_summary(SUMMARY_RADIUS_CAP, &tol))?,
        )?;
        d.set_item("warnings", self.file.warnings.clone())?;
        Ok(d)
    }

    /// The optimum of QP(theta) by the interior-point solver Clarabel (the
    /// verifier's independent reference): a dict with `status` ("solved",
    /// "infeasible" or "inconclusive"), and when solved `z`, `active_set`,
    /// `objective`.
    fn reference<'py>(
        &self,
        py: Python<'py>,
        theta: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let theta = self.theta_as("theta", theta)?;
        let qp = self.problem();
        let outcome = py
            .detach(|| empc_verify::solve_reference(qp, &theta, &Tolerances::default()))
            .map_err(errors::verify)?;
        let d = PyDict::new(py);
        match outcome {
            ReferenceOutcome::Solved(s) => {
                d.set_item("status", "solved")?;
                d.set_item("z", arrays::to_py_vector(py, &s.z))?;
                d.set_item("active_set", s.active_set.rows().to_vec())?;
                d.set_item("objective", s.objective)?;
            }
            ReferenceOutcome::Infeasible { .. } => d.set_item("status", "infeasible")?,
            ReferenceOutcome::Inconclusive { .. } => d.set_item("status", "inconclusive")?,
        }
        Ok(d)
    }

    /// Enumerates the critical regions (graph exploration by facet stepping,
    /// or `algorithm="combinatorial"`) and returns the Partition. `threads`:
    /// worker threads (0 = one per core); `progress`: True for a line on
    /// stderr per layer of regions, or a callable (regions, frontier,
    /// seconds); `min_radius`: smallest Chebyshev radius of a region. Runs
    /// without the GIL; Ctrl-C stops it after the current layer.
    #[pyo3(signature = (threads=1, progress=None, algorithm="graph", min_radius=None))]
    fn regions(
        &self,
        py: Python<'_>,
        threads: usize,
        progress: Option<&Bound<'_, PyAny>>,
        algorithm: &str,
        min_radius: Option<f64>,
    ) -> PyResult<crate::partition::PyPartition> {
        crate::partition::explore(py, self, threads, progress, algorithm, min_radius)
    }

    /// The name in the file (empty when none).
    #[getter]
    fn name(&self) -> &str {
        &self.file.name
    }
    /// Number of decision variables.
    #[getter]
    fn n(&self) -> usize {
        self.problem().n()
    }
    /// Number of constraint rows.
    #[getter]
    fn m(&self) -> usize {
        self.problem().m()
    }
    /// Number of parameters.
    #[getter]
    fn p(&self) -> usize {
        self.problem().p()
    }
    /// Number of rows of the parameter set.
    #[getter]
    fn q(&self) -> usize {
        self.problem().q()
    }
    /// Hessian H, shape (n, n).
    #[getter(H)]
    fn h<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(arrays::to_py_matrix(py, self.problem().h())?.into_any())
    }
    /// Linear cost f, shape (n,).
    #[getter]
    fn f<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        arrays::to_py_vector(py, self.problem().f()).into_any()
    }
    /// Parameter map of the cost F, shape (n, p).
    #[getter(F)]
    fn f_theta<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(arrays::to_py_matrix(py, self.problem().f_theta())?.into_any())
    }
    /// Constraint rows G, shape (m, n).
    #[getter(G)]
    fn g<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(arrays::to_py_matrix(py, self.problem().g())?.into_any())
    }
    /// Right-hand side w, shape (m,).
    #[getter]
    fn w<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        arrays::to_py_vector(py, self.problem().w()).into_any()
    }
    /// Parameter map of the right-hand side S, shape (m, p).
    #[getter(S)]
    fn s_theta<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(arrays::to_py_matrix(py, self.problem().s_theta())?.into_any())
    }
    /// Rows of the parameter set theta_A, shape (q, p).
    #[getter(theta_A)]
    fn theta_a<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(arrays::to_py_matrix(py, self.problem().theta_a())?.into_any())
    }
    /// Offsets of the parameter set theta_b, shape (q,).
    #[getter]
    fn theta_b<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        arrays::to_py_vector(py, self.problem().theta_b()).into_any()
    }
    /// Rows of G that hold with equality.
    #[getter]
    fn equalities(&self) -> Vec<usize> {
        self.problem().equalities().to_vec()
    }
    /// Sequence files: the parameters, shape (k, p); None for a plain problem.
    #[getter]
    fn thetas<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        let Some(thetas) = &self.file.thetas else {
            return Ok(None);
        };
        let p = self.problem().p();
        let m = nalgebra::DMatrix::from_fn(thetas.len(), p, |i, j| thetas[i][j]);
        Ok(Some(arrays::to_py_matrix(py, &m)?.into_any()))
    }
    /// Sequence files: the reference optimum per parameter (None where the
    /// QP is infeasible); None for a plain problem.
    #[getter]
    fn z_ref<'py>(&self, py: Python<'py>) -> Option<Vec<Option<Bound<'py, PyAny>>>> {
        self.file.z_ref.as_ref().map(|list| {
            list.iter()
                .map(|z| z.as_ref().map(|z| arrays::to_py_vector(py, z).into_any()))
                .collect()
        })
    }
    /// The file's `truth` key (consensus region count of other tools), if any.
    #[getter]
    fn truth<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.file
            .truth
            .as_ref()
            .map(|t| json_to_py(py, t))
            .transpose()
    }

    fn __repr__(&self) -> String {
        let qp = self.problem();
        format!(
            "Mpqp({}n={}, m={}, p={}, q={}, equalities={})",
            if self.file.name.is_empty() {
                String::new()
            } else {
                format!("name={:?}, ", self.file.name)
            },
            qp.n(),
            qp.m(),
            qp.p(),
            qp.q(),
            qp.equalities().len()
        )
    }
}

/// A built-in example as an Mpqp. "traffic2d": the paper's 2D traffic example
/// (Zou, Lu and Li, Section 2.3), two one-phase junctions, z the stacked green
/// times of `horizon` cycles, theta the queues x(0) in [0,140]x[0,110].
/// `soft=True` makes the state constraints soft (every QP feasible);
/// `variant` is "base", "x0toN", "P0" or "eqcycle".
#[pyfunction]
#[pyo3(signature = (name, horizon=3, soft=false, variant="base"))]
pub fn example(name: &str, horizon: usize, soft: bool, variant: &str) -> PyResult<PyMpqp> {
    if name != "traffic2d" {
        return Err(PyValueError::new_err(format!(
            "name: unknown example {name:?} (known: \"traffic2d\")"
        )));
    }
    if horizon == 0 {
        return Err(PyValueError::new_err("horizon: must be at least 1"));
    }
    let variant: Traffic2dVariant = variant
        .parse()
        .map_err(|e: String| PyValueError::new_err(format!("variant: {e}")))?;
    let spec = traffic2d(horizon, variant, soft);
    let qp = condense_with(&spec, &Tolerances::default()).map_err(errors::problem)?;
    Ok(PyMpqp {
        file: MpqpFile::new(
            spec.name.clone(),
            format!(
                "the paper's 2D traffic example (Zou, Lu and Li, Section 2.3), horizon {horizon}{}, \
                 built by empc.example",
                if soft { ", soft state constraints" } else { "" }
            ),
            qp,
        ),
    })
}
