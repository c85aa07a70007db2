//! The sequence driver: one mpQP, a list of parameters, three strategies.
//!
//! - `Cold`: every QP from scratch with the cold start (the paper's baseline
//!   "MPC"); the solver object, and so the factor of H, is reused, as an MPC
//!   code with a constant Hessian would.
//! - `Warm`: the online active set strategy from the previous optimum (the
//!   paper's "OASS").
//! - `Split { ns }`: each move theta_{k-1} -> theta_k cut into `ns` equal
//!   sub-steps solved in turn, the last one reported separately (the paper's
//!   real-time variant, Section 3.2, on a fixed path: the first `ns - 1`
//!   sub-steps run during the earlier sample intervals of the cycle).
//!
//! When a warm homotopy stops at an infeasible QP on its way, the driver
//! cold-starts at the target (counted in that QP's changes); a QP that the
//! cold start finds infeasible is reported as such and the next QP starts
//! cold.

use std::time::Instant;

use nalgebra::DVector;
use serde::Serialize;

use super::homotopy::OnlineSolver;
use super::{Budget, OassError, SolverOptions, Status};
use crate::mpqp::Mpqp;
use crate::tolerances::Tolerances;

/// How each QP of a sequence is solved.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Strategy {
    Cold,
    Warm,
    Split { ns: usize },
}

impl Strategy {
    /// `cold`, `warm` or `split`.
    pub fn name(&self) -> &'static str {
        match self {
            Strategy::Cold => "cold",
            Strategy::Warm => "warm",
            Strategy::Split { .. } => "split",
        }
    }
}

/// Per-QP results of one strategy over a sequence.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SequenceReport {
    pub strategy: Strategy,
    /// Active-set changes per QP (split: of the final sub-step).
    pub changes: Vec<usize>,
    /// Wall microseconds per QP (split: of the final sub-step).
    pub micros: Vec<f64>,
    /// Split only: changes and microseconds summed over the sub-steps.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub changes_total: Option<Vec<usize>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub micros_total: Option<Vec<f64>>,
    /// The optimum per QP, `None` where the QP was found infeasible.
    #[serde(skip)]
    pub z: Vec<Option<DVector<f64>>>,
    /// QPs found infeasible.
    pub infeasible: Vec<usize>,
    /// QPs where a warm homotopy met an infeasible QP on its way and the
    /// driver fell back to a cold start.
    pub cold_fallbacks: Vec<usize>,
    /// Largest `|z - z_ref|_inf` over the QPs where both exist.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_err_z_ref: Option<f64>,
    /// QPs where exactly one of z and z_ref exists (feasibility disagrees).
    pub z_ref_disagreements: Vec<usize>,
}

/// Runs one strategy over `thetas`. `z_ref` (one entry per theta) is
/// compared when given.
pub fn run_sequence(
    qp: &Mpqp,
    thetas: &[DVector<f64>],
    z_ref: Option<&[Option<DVector<f64>>]>,
    strategy: Strategy,
    tol: &Tolerances,
    options: SolverOptions,
) -> Result<SequenceReport, OassError> {
    for theta in thetas {
        qp.check_theta(theta)?;
    }
    if let Strategy::Split { ns: 0 } = strategy {
        return Err(crate::error::ProblemError::Invalid {
            field: "ns".into(),
            reason: "the number of sub-steps must be at least 1".into(),
        }
        .into());
    }
    let mut solver = OnlineSolver::with_options(qp, *tol, options);
    let count = thetas.len();
    let mut report = SequenceReport {
        strategy,
        changes: Vec::with_capacity(count),
        micros: Vec::with_capacity(count),
        changes_total: matches!(strategy, Strategy::Split { .. }).then(Vec::new),
        micros_total: matches!(strategy, Strategy::Split { .. }).then(Vec::new),
        z: Vec::with_capacity(count),
        infeasible: Vec::new(),
        cold_fallbacks: Vec::new(),
        max_err_z_ref: None,
        z_ref_disagreements: Vec::new(),
    };
    let mut sub_target = DVector::zeros(qp.p());
    let mut sub_from = DVector::zeros(qp.p());
    for (index, theta) in thetas.iter().enumerate() {
        // Each arm gives (changes, micros) of the reported solve, the totals
        // over sub-steps, and whether QP(theta) was solved.
        let (changes, micros, total, solved) =
            if !solver.is_initialized() || strategy == Strategy::Cold {
                let start = Instant::now();
                let result = solver.cold_start(theta);
                let micros = start.elapsed().as_secs_f64() * 1e6;
                let (changes, solved) = cold_changes(result)?;
                (changes, micros, (changes, micros), solved)
            } else {
                let ns = match strategy {
                    Strategy::Split { ns } => ns,
                    _ => 1,
                };
                sub_from.copy_from(&solver.solution().theta);
                let mut total = (0usize, 0.0f64);
                let mut last = (0usize, 0.0f64);
                let mut solved = false;
                for j in 1..=ns {
                    let target = if j == ns {
                        theta
                    } else {
                        let w = j as f64 / ns as f64;
                        sub_target.copy_from(&sub_from);
                        sub_target.axpy(w, theta, 1.0 - w);
                        &sub_target
                    };
                    let start = Instant::now();
                    let adv = solver.advance(target, Budget::unlimited())?;
                    let mut changes = adv.changes;
                    solved = adv.status == Status::Reached;
                    // An intermediate sub-target that is infeasible leaves the
                    // solver at the last feasible point of the path, from where
                    // the next sub-step continues; at the final target the
                    // driver falls back to a cold start.
                    if !solved && j == ns {
                        report.cold_fallbacks.push(index);
                        let (c, s) = cold_changes(solver.cold_start(theta))?;
                        changes += c;
                        solved = s;
                    }
                    let micros = start.elapsed().as_secs_f64() * 1e6;
                    total.0 += changes;
                    total.1 += micros;
                    last = (changes, micros);
                }
                (last.0, last.1, total, solved)
            };
        report.changes.push(changes);
        report.micros.push(micros);
        if let (Some(c), Some(m)) = (report.changes_total.as_mut(), report.micros_total.as_mut()) {
            c.push(total.0);
            m.push(total.1);
        }
        if solved {
            report.z.push(Some(solver.solution().z.clone()));
        } else {
            report.infeasible.push(index);
            report.z.push(None);
        }
    }
    if let Some(z_ref) = z_ref {
        let mut worst: Option<f64> = None;
        for (index, (z, r)) in report.z.iter().zip(z_ref).enumerate() {
            match (z, r) {
                (Some(z), Some(r)) if z.len() == r.len() => {
                    let err = (z - r).amax();
                    worst = Some(worst.map_or(err, |w: f64| w.max(err)));
                }
                (None, None) => {}
                _ => report.z_ref_disagreements.push(index),
            }
        }
        report.max_err_z_ref = worst;
    }
    Ok(report)
}

/// Changes of a cold start and whether it solved the QP; an infeasible QP
/// is an outcome (its changes are not counted), other errors propagate.
fn cold_changes(result: Result<super::ColdStart, OassError>) -> Result<(usize, bool), OassError> {
    match result {
        Ok(cold) => Ok((cold.changes, true)),
        Err(OassError::Infeasible { .. }) => Ok((0, false)),
        Err(e) => Err(e),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mpqp::tests::small;

    #[test]
    fn strategies_agree_and_split_needs_substeps() {
        let tol = Tolerances::default();
        let qp = Mpqp::new(small(), &tol).unwrap();
        let thetas: Vec<DVector<f64>> = [0.0, 2.0, -2.0, -3.0, 0.5]
            .iter()
            .map(|&t| DVector::from_vec(vec![t]))
            .collect();
        let opts = SolverOptions::default();
        let cold = run_sequence(&qp, &thetas, None, Strategy::Cold, &tol, opts).unwrap();
        let warm = run_sequence(&qp, &thetas, None, Strategy::Warm, &tol, opts).unwrap();
        let split =
            run_sequence(&qp, &thetas, None, Strategy::Split { ns: 3 }, &tol, opts).unwrap();
        // theta = -3 violates the parameter-only row 0 <= 2 + theta.
        for r in [&cold, &warm, &split] {
            assert_eq!(r.infeasible, vec![3]);
            for (a, b) in r.z.iter().zip(&cold.z) {
                match (a, b) {
                    (Some(a), Some(b)) => assert!((a - b).amax() < 1e-12),
                    (None, None) => {}
                    _ => panic!("feasibility differs"),
                }
            }
        }
        assert_eq!(warm.cold_fallbacks, vec![3]);
        let err = run_sequence(&qp, &thetas, None, Strategy::Split { ns: 0 }, &tol, opts);
        assert!(matches!(err, Err(OassError::Problem(_))));
    }
}
