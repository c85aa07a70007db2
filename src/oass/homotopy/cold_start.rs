//! Cold start: the optimum of QP(theta) from nothing, by a homotopy from an
//! auxiliary QP whose solution is known (the initial homotopy of qpOASES,
//! Ferreau et al. 2014, Section 4.1).
//!
//! 1. Add the equality rows and solve the equality-constrained QP: `z0`,
//!    `lambda0` (the unconstrained minimizer when there are none).
//! 2. The auxiliary QP keeps H, g and the equality rows and relaxes every
//!    other row to `b~_i = max(b_i, g_i'z0)`: `(z0, lambda0)` is optimal for
//!    it with only the equality rows active.
//! 3. Follow the straight line `b(tau) = b~ + tau (b - b~)` with the same
//!    homotopy loop as the parametric case. The feasible sets shrink with tau
//!    (`b~ >= b`), so an infeasibility met at any tau proves QP(theta)
//!    infeasible.
//!
//! Run from scratch for every QP this is the paper's baseline "MPC"; its
//! active-set changes are counted like those of the online strategy.

use nalgebra::DVector;

use super::OnlineSolver;
use crate::mpqp::{Mpqp, RowKind};
use crate::oass::{Budget, Counters, OassError, Solution, Status};
use crate::tolerances::Tolerances;

/// The outcome of a cold start.
#[derive(Debug, Clone, PartialEq)]
pub struct ColdStart {
    /// Active-set changes of the auxiliary homotopy (the equality rows,
    /// which are active from the start, are not counted).
    pub changes: usize,
    pub counters: Counters,
}

impl OnlineSolver {
    /// Solves QP(theta) from nothing and makes it the current point. On
    /// error the solver is left uninitialized.
    pub fn cold_start(&mut self, theta: &DVector<f64>) -> Result<ColdStart, OassError> {
        self.tol.validate()?;
        self.qp.check_theta(theta)?;
        self.initialized = false;
        let mut counters = Counters::default();
        // 1. Equality rows, then the equality-constrained optimum.
        self.factor.reset();
        self.factor_changed = true;
        self.active.iter_mut().for_each(|a| *a = false);
        self.reset_hash();
        self.updates_since_refactorization = 0;
        self.theta.copy_from(theta);
        self.dtheta.fill(0.0);
        self.set_target_data(theta);
        for row in 0..self.kinds.len() {
            if self.kinds[row] != RowKind::Equality {
                continue;
            }
            let proj = self.factor.project(self.gt.column(row).as_slice());
            if self.tol.is_dependent(proj.residual, proj.norm) {
                return Err(OassError::DependentEqualities { row });
            }
            self.add_row(row, 0.0);
        }
        self.target_solution();
        self.z.copy_from(&self.zstar);
        let k = self.factor.len();
        for p in 0..k {
            self.lambda[p] = self.lamstar[p];
        }
        // 2. Slacks of the auxiliary QP: violated rows pass through z0.
        for row in 0..self.kinds.len() {
            self.slack[row] = match self.kinds[row] {
                RowKind::Equality | RowKind::AlwaysTrue => self.slack_star[row],
                _ => self.slack_star[row].max(0.0),
            };
        }
        // 3. The auxiliary homotopy in the right-hand side.
        let (status, changes) = self.run(Budget::unlimited(), None, &mut counters, None)?;
        match status {
            Status::Reached => {
                self.initialized = true;
                self.sync_solution();
                Ok(ColdStart { changes, counters })
            }
            Status::Infeasible { rows, .. } => Err(OassError::Infeasible { rows }),
            Status::BudgetSpent { .. } | Status::DeadlinePassed { .. } => {
                unreachable!("an unlimited budget is never spent")
            }
        }
    }
}

/// Solves QP(theta) from scratch (factorization of H included): the
/// solution, its active-set changes and the work counters.
pub fn cold_solve(
    qp: &Mpqp,
    theta: &DVector<f64>,
    tol: &Tolerances,
) -> Result<(Solution, usize, Counters), OassError> {
    let mut solver = OnlineSolver::new(qp, *tol);
    let cold = solver.cold_start(theta)?;
    Ok((solver.solution().clone(), cold.changes, cold.counters))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mpqp::tests::small;
    use nalgebra::DMatrix;

    #[test]
    fn dependent_equalities_are_named() {
        let tol = Tolerances::default();
        let mut d = small();
        d.g = DMatrix::from_row_slice(3, 2, &[1.0, 1.0, 2.0, 2.0, 0.0, 0.0]);
        d.equalities = vec![0, 1];
        let qp = Mpqp::new(d, &tol).unwrap();
        let err = cold_solve(&qp, &DVector::from_vec(vec![0.0]), &tol).unwrap_err();
        assert_eq!(err, OassError::DependentEqualities { row: 1 });
        // The valid twin: one equality row.
        let mut d = small();
        d.equalities = vec![0];
        let qp = Mpqp::new(d, &tol).unwrap();
        let (sol, _, _) = cold_solve(&qp, &DVector::from_vec(vec![0.0]), &tol).unwrap();
        assert!((sol.z[0] - 1.0).abs() < 1e-14);
    }

    #[test]
    fn violated_parameter_only_row_is_infeasible() {
        // Row 2 of `small` is 0 <= 2 + theta: infeasible for theta < -2.
        let tol = Tolerances::default();
        let qp = Mpqp::new(small(), &tol).unwrap();
        let err = cold_solve(&qp, &DVector::from_vec(vec![-3.0]), &tol).unwrap_err();
        assert_eq!(err, OassError::Infeasible { rows: vec![2] });
        assert!(cold_solve(&qp, &DVector::from_vec(vec![-1.0]), &tol).is_ok());
    }
}
