//! `empc.OnlineSolver`: the online active set strategy (Ferreau, Bock, Diehl
//! 2008), warm-started from the previous call, with a change budget and the
//! paper's real-time split (Zou, Lu, Li, Section 3.2): the move from the last
//! parameter to the new one cut into `n_intervals` straight sub-homotopies.
//! `empc.Trace`: one homotopy in the empc-trace-v1 format.

use std::path::PathBuf;

use empc::oass::{Budget, Counters, OassError, OnlineSolver, Status, Step};
use empc::trace::Trace;
use empc::Tolerances;
use nalgebra::DVector;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays::{self, Dim};
use crate::errors;
use crate::problem::{json_to_py, PyMpqp};

/// One homotopy of the online solver (or of another solver) in the
/// empc-trace-v1 format: readable by `verify(traces=...)` and drawn by
/// `Partition.plot(traces=...)`.
#[pyclass(name = "Trace", module = "empc", frozen)]
pub struct PyTrace {
    pub inner: Trace,
}

#[pymethods]
impl PyTrace {
    /// Reads an empc-trace-v1 JSON file (unknown keys: a UserWarning each).
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        let (inner, warnings) = Trace::read_with_warnings(&path).map_err(errors::problem)?;
        errors::warn_file(py, &path, &warnings)?;
        Ok(Self { inner })
    }
    /// Writes the trace as empc-trace-v1 JSON.
    fn save(&self, path: PathBuf) -> PyResult<()> {
        self.inner.write(&path).map_err(errors::problem)
    }
    /// Start of the straight line, shape (p,).
    #[getter]
    fn theta_from<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        arrays::to_py_vector(py, &self.inner.theta_from).into_any()
    }
    /// End of the straight line, shape (p,).
    #[getter]
    fn theta_to<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        arrays::to_py_vector(py, &self.inner.theta_to).into_any()
    }
    /// The trace as a dict (the JSON document).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let value =
            serde_json::to_value(&self.inner).map_err(|e| PyValueError::new_err(e.to_string()))?;
        json_to_py(py, &value)
    }
    fn __len__(&self) -> usize {
        self.inner.steps.len()
    }
    fn __repr__(&self) -> String {
        format!(
            "Trace({} steps, theta {:?} -> {:?})",
            self.inner.steps.len(),
            self.inner.theta_from.as_slice(),
            self.inner.theta_to.as_slice()
        )
    }
}

/// The outcome of `OnlineSolver.solve`. `status` is "optimal" (z solves
/// QP(theta)), "infeasible" (QP(theta) has no feasible point; z is None) or
/// "budget_spent" (the change budget ran out: z solves QP(theta_reached), a
/// point on the way, and the next call continues from there).
#[pyclass(name = "Solution", module = "empc", frozen)]
pub struct PySolution {
    status: &'static str,
    z: Option<DVector<f64>>,
    lambda: Option<DVector<f64>>,
    active_set: Vec<usize>,
    theta_reached: DVector<f64>,
    changes: usize,
    cold: bool,
    steps: Vec<Step>,
    traces: Vec<Trace>,
    counters: Counters,
}

fn step_dict<'py>(py: Python<'py>, step: &Step) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("tau_from", step.tau_from)?;
    d.set_item("tau_to", step.tau_to)?;
    d.set_item("theta_from", arrays::to_py_vector(py, &step.theta_from))?;
    d.set_item("theta_to", arrays::to_py_vector(py, &step.theta_to))?;
    let event =
        serde_json::to_value(&step.event).map_err(|e| PyValueError::new_err(e.to_string()))?;
    d.set_item("event", json_to_py(py, &event)?)?;
    d.set_item("active_set", step.active_set.rows().to_vec())?;
    d.set_item("z", arrays::to_py_vector(py, &step.z))?;
    d.set_item("lambda", arrays::to_py_vector(py, &step.lambda))?;
    Ok(d)
}

#[pymethods]
impl PySolution {
    /// "optimal", "infeasible" or "budget_spent".
    #[getter]
    fn status(&self) -> &'static str {
        self.status
    }
    /// The optimum, shape (n,); None when infeasible.
    #[getter]
    fn z<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyAny>> {
        self.z
            .as_ref()
            .map(|z| arrays::to_py_vector(py, z).into_any())
    }
    /// Multipliers of the active rows, ordered like `active_set`.
    #[getter]
    fn lambda_<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyAny>> {
        self.lambda
            .as_ref()
            .map(|l| arrays::to_py_vector(py, l).into_any())
    }
    /// Active rows of G at the optimum, sorted.
    #[getter]
    fn active_set(&self) -> Vec<usize> {
        self.active_set.clone()
    }
    /// The parameter z solves QP at: theta, or the point where the budget ran out.
    #[getter]
    fn theta_reached<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        arrays::to_py_vector(py, &self.theta_reached).into_any()
    }
    /// Active-set changes of this call (additions plus removals).
    #[getter]
    fn changes(&self) -> usize {
        self.changes
    }
    /// True when this call started from scratch (the first call, after
    /// `reset`, or after an infeasible QP on the way).
    #[getter]
    fn cold(&self) -> bool {
        self.cold
    }
    /// The homotopy steps of this call, dicts with tau_from, tau_to,
    /// theta_from, theta_to, event, active_set, z, lambda (empty for a cold
    /// start).
    #[getter]
    fn steps<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.steps.iter().map(|s| step_dict(py, s)).collect()
    }
    /// One Trace per warm sub-homotopy of this call (n_intervals of them).
    #[getter]
    fn traces(&self) -> Vec<PyTrace> {
        self.traces
            .iter()
            .map(|t| PyTrace { inner: t.clone() })
            .collect()
    }
    /// Work counters (steps, added, removed, exchanges, refactorizations, ...).
    #[getter]
    fn counters<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let value = serde_json::to_value(self.counters)
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        json_to_py(py, &value)
    }
    fn __repr__(&self) -> String {
        format!(
            "Solution(status={:?}, changes={}, active_set={:?}, cold={})",
            self.status, self.changes, self.active_set, self.cold
        )
    }
}

/// The online active set strategy on one mpQP. The first `solve(theta)`
/// starts cold; each later call follows the straight line from the previous
/// parameter, in `n_intervals` equal sub-homotopies (the paper's real-time
/// variant; 1 = plain OASS), spending at most `max_changes` active-set
/// changes (None: no limit). `reset()` forgets the previous optimum.
#[pyclass(name = "OnlineSolver", module = "empc")]
pub struct PyOnlineSolver {
    solver: OnlineSolver,
    name: String,
    max_changes: Option<usize>,
    n_intervals: usize,
}

impl PyOnlineSolver {
    fn cold(&mut self, theta: &DVector<f64>, mut changes: usize) -> PyResult<PySolution> {
        match self.solver.cold_start(theta) {
            Ok(cold) => {
                changes += cold.changes;
                Ok(self.solution(
                    "optimal",
                    changes,
                    true,
                    Vec::new(),
                    Vec::new(),
                    cold.counters,
                ))
            }
            Err(OassError::Infeasible { .. }) => Ok(PySolution {
                status: "infeasible",
                z: None,
                lambda: None,
                active_set: Vec::new(),
                theta_reached: theta.clone(),
                changes,
                cold: true,
                steps: Vec::new(),
                traces: Vec::new(),
                counters: Counters::default(),
            }),
            Err(e) => Err(errors::oass(e)),
        }
    }

    fn solution(
        &self,
        status: &'static str,
        changes: usize,
        cold: bool,
        steps: Vec<Step>,
        traces: Vec<Trace>,
        counters: Counters,
    ) -> PySolution {
        let s = self.solver.solution();
        PySolution {
            status,
            z: Some(s.z.clone()),
            lambda: Some(s.lambda.clone()),
            active_set: s.active_set.rows().to_vec(),
            theta_reached: s.theta.clone(),
            changes,
            cold,
            steps,
            traces,
            counters,
        }
    }
}

#[pymethods]
impl PyOnlineSolver {
    #[new]
    #[pyo3(signature = (mpqp, max_changes=None, n_intervals=1))]
    fn new(mpqp: &PyMpqp, max_changes: Option<usize>, n_intervals: usize) -> PyResult<Self> {
        if n_intervals == 0 {
            return Err(PyValueError::new_err("n_intervals: must be at least 1"));
        }
        Ok(Self {
            solver: OnlineSolver::new(mpqp.problem(), Tolerances::default()),
            name: mpqp.file.name.clone(),
            max_changes,
            n_intervals,
        })
    }

    /// Solves QP(theta), theta of shape (p,), from the previous optimum.
    fn solve(&mut self, theta: &Bound<'_, PyAny>) -> PyResult<PySolution> {
        let theta = arrays::vector("theta", theta, Dim::Is(self.solver.qp().p()))?;
        if !self.solver.is_initialized() {
            return self.cold(&theta, 0);
        }
        let from = self.solver.solution().theta.clone();
        let ns = self.n_intervals;
        let mut steps = Vec::new();
        let mut traces = Vec::with_capacity(ns);
        let mut counters = Counters::default();
        let mut changes = 0;
        for j in 1..=ns {
            // 1. The sub-target: the j-th of ns equal pieces of the line.
            let target = if j == ns {
                theta.clone()
            } else {
                let w = j as f64 / ns as f64;
                &from * (1.0 - w) + &theta * w
            };
            let budget = match self.max_changes {
                Some(k) => Budget::changes(k.saturating_sub(changes)),
                None => Budget::unlimited(),
            };
            // 2. The homotopy from where the solver stands, recorded.
            let initial = self.solver.solution().clone();
            let h = self
                .solver
                .homotopy(&target, budget)
                .map_err(errors::oass)?;
            traces.push(h.to_trace(&initial.theta, &target, &initial, &self.name));
            changes += h.changes;
            counters.accumulate(&h.counters);
            steps.extend(h.steps);
            match h.status {
                Status::Reached => {}
                // (No time budget is set from Python, so a deadline stop
                // is a spent budget too.)
                Status::BudgetSpent { .. } | Status::DeadlinePassed { .. } => {
                    return Ok(self.solution(
                        "budget_spent",
                        changes,
                        false,
                        steps,
                        traces,
                        counters,
                    ))
                }
                // 3. An infeasible QP on the way: a sub-target leaves the
                //    solver at the last feasible point and the next piece
                //    continues; at theta itself the solver starts cold.
                Status::Infeasible { .. } if j == ns => {
                    let mut s = self.cold(&theta, changes)?;
                    s.steps = steps;
                    s.traces = traces;
                    return Ok(s);
                }
                Status::Infeasible { .. } => {}
            }
        }
        Ok(self.solution("optimal", changes, false, steps, traces, counters))
    }

    /// Forgets the previous optimum: the next solve starts cold.
    fn reset(&mut self) {
        let qp = self.solver.qp().clone();
        self.solver = OnlineSolver::new(&qp, Tolerances::default());
    }

    /// Largest number of active-set changes per call (None: no limit).
    #[getter]
    fn max_changes(&self) -> Option<usize> {
        self.max_changes
    }
    #[setter]
    fn set_max_changes(&mut self, value: Option<usize>) {
        self.max_changes = value;
    }
    /// Sub-homotopies per call (the real-time split; 1 = plain OASS).
    #[getter]
    fn n_intervals(&self) -> usize {
        self.n_intervals
    }
    #[setter]
    fn set_n_intervals(&mut self, value: usize) -> PyResult<()> {
        if value == 0 {
            return Err(PyValueError::new_err("n_intervals: must be at least 1"));
        }
        self.n_intervals = value;
        Ok(())
    }
    fn __repr__(&self) -> String {
        format!(
            "OnlineSolver(max_changes={:?}, n_intervals={}, initialized={})",
            self.max_changes,
            self.n_intervals,
            self.solver.is_initialized()
        )
    }
}
