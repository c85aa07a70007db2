//! The "traditional" baseline of the paper's comparison: a primal active-set
//! method started cold (Nocedal and Wright 2006, Algorithm 16.3; Fletcher's
//! method as in Matlab's `quadprog` active-set option), one QP at a time.
//!
//! 1. Phase 1: a feasible point of `G z <= b(theta)` from the simplex of
//!    [`crate::lp`] (zero objective); the working set starts with the
//!    equality rows and the rows active there, added while independent.
//! 2. For the working set W: the minimizer `z_W` of the QP with the rows of W
//!    as equalities (the updated factors of [`KktFactor`]), `p = z_W - z`.
//! 3. Ratio test over the rows outside W: the largest step `alpha <= 1`
//!    along p that keeps them feasible. A blocking row enters W.
//! 4. A full step ends at `z_W`: when no inequality multiplier of W is
//!    negative, z is optimal; otherwise the row with the most negative
//!    multiplier leaves W.
//!
//! Unlike the online strategy, nothing is reused between QPs: the factor of
//! H and the phase-1 point are computed for every call.

use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use super::factorization::KktFactor;
use super::{OassError, Solution};
use crate::active_set::ActiveSet;
use crate::lp::{minimize, LpOutcome};
use crate::mpqp::{Mpqp, RowKind};
use crate::tolerances::Tolerances;

/// Work of one primal active-set solve, counted exactly.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct PrimalCounters {
    /// Rows in the working set built at the phase-1 point.
    pub initial_working_set: usize,
    /// Iterations of steps 2-4.
    pub iterations: usize,
    /// Rows added by the ratio test.
    pub added: usize,
    /// Rows removed for a negative multiplier.
    pub removed: usize,
}

impl PrimalCounters {
    /// Active-set changes after phase 1 (additions plus removals).
    pub fn changes(&self) -> usize {
        self.added + self.removed
    }
}

/// Solves QP(theta) from nothing by the primal active-set method.
/// `Err(OassError::Infeasible)` when phase 1 finds no feasible point,
/// `Err(OassError::StepLimit)` after `10 (m + n) + 10` iterations.
pub fn primal_active_set_solve(
    qp: &Mpqp,
    theta: &DVector<f64>,
    tol: &Tolerances,
) -> Result<(Solution, PrimalCounters), OassError> {
    tol.validate()?;
    qp.check_theta(theta)?;
    let (n, m) = (qp.n(), qp.m());
    let kinds = qp.row_kinds();
    let g = qp.f() + qp.f_theta() * theta;
    let b = qp.w() + qp.s_theta() * theta;
    let gt = qp.g().transpose();
    let mut counters = PrimalCounters::default();
    // 1. Phase 1: equality rows as two inequalities; rows always true skipped.
    let mut lp_rows: Vec<(usize, f64)> = Vec::with_capacity(m + qp.equalities().len());
    for i in 0..m {
        match kinds[i] {
            RowKind::Equality => {
                lp_rows.push((i, 1.0));
                lp_rows.push((i, -1.0));
            }
            RowKind::Inequality => lp_rows.push((i, 1.0)),
            RowKind::ParameterOnly | RowKind::AlwaysTrue => {
                let scale = Tolerances::row_scale(qp.row_norm(i), b[i]);
                if tol.is_violated(b[i], scale) {
                    return Err(OassError::Infeasible { rows: vec![i] });
                }
            }
        }
    }
    let a_lp = DMatrix::from_fn(lp_rows.len(), n, |r, c| {
        lp_rows[r].1 * qp.g()[(lp_rows[r].0, c)]
    });
    let b_lp = DVector::from_fn(lp_rows.len(), |r, _| lp_rows[r].1 * b[lp_rows[r].0]);
    let mut z = match minimize(&DVector::zeros(n), &a_lp, &b_lp, tol.lp_feasibility) {
        LpOutcome::Optimal { x, .. } => x,
        LpOutcome::Infeasible => {
            return Err(OassError::Infeasible {
                rows: (0..m)
                    .filter(|&i| kinds[i] != RowKind::AlwaysTrue)
                    .collect(),
            })
        }
        LpOutcome::Unbounded => unreachable!("a zero objective is bounded"),
    };
    let factor_h = KktFactor::new(qp.h()).expect("Mpqp::new checked H positive definite");
    let mut factor = factor_h;
    let mut in_w = vec![false; m];
    let mut slack = &b - qp.g() * &z;
    let mut order: Vec<usize> = (0..m).filter(|&i| kinds[i] == RowKind::Equality).collect();
    order.extend((0..m).filter(|&i| {
        kinds[i] == RowKind::Inequality
            && tol.is_active(slack[i], Tolerances::row_scale(qp.row_norm(i), b[i]))
    }));
    for row in order {
        if factor.len() == n {
            break;
        }
        let proj = factor.project(gt.column(row).as_slice());
        if tol.is_dependent(proj.residual, proj.norm) {
            if kinds[row] == RowKind::Equality {
                return Err(OassError::DependentEqualities { row });
            }
            continue;
        }
        factor.add_projected(row);
        in_w[row] = true;
        counters.initial_working_set += 1;
    }
    let max_iterations = 10 * (m + n) + 10;
    let (mut z_w, mut lambda, mut b_w, mut jg, mut y) = (
        DVector::zeros(n),
        DVector::zeros(n),
        DVector::zeros(n),
        DVector::zeros(n),
        DVector::zeros(n),
    );
    loop {
        counters.iterations += 1;
        if counters.iterations > max_iterations {
            return Err(OassError::StepLimit {
                steps: max_iterations,
            });
        }
        // 2. The minimizer on the working set.
        for (p, &row) in factor.rows().iter().enumerate() {
            b_w[p] = b[row];
        }
        factor.solve(&g, &b_w, &mut z_w, &mut lambda, &mut jg, &mut y);
        let step = &z_w - &z;
        let gp = qp.g() * &step;
        // 3. Ratio test over the rows outside W.
        let mut blocking: Option<(usize, f64)> = None;
        for i in 0..m {
            if in_w[i] || kinds[i] != RowKind::Inequality {
                continue;
            }
            let num = slack[i].max(0.0);
            if !tol.is_blocking(num, gp[i]) {
                continue;
            }
            let t = num / gp[i];
            if t < 1.0 && blocking.is_none_or(|(_, bt)| t < bt) {
                blocking = Some((i, t));
            }
        }
        if let Some((row, t)) = blocking {
            z.axpy(t, &step, 1.0);
            slack.axpy(-t, &gp, 1.0);
            slack[row] = 0.0;
            factor.project(gt.column(row).as_slice());
            factor.add_projected(row);
            in_w[row] = true;
            counters.added += 1;
            continue;
        }
        // 4. Full step; optimal unless an inequality multiplier is negative.
        z.copy_from(&z_w);
        slack.axpy(-1.0, &gp, 1.0);
        let leaving = factor
            .rows()
            .iter()
            .enumerate()
            .filter(|&(p, &row)| {
                kinds[row] == RowKind::Inequality && tol.is_dual_infeasible(lambda[p])
            })
            .min_by(|a, b| lambda[a.0].total_cmp(&lambda[b.0]))
            .map(|(p, &row)| (p, row));
        match leaving {
            Some((pos, row)) => {
                factor.remove(pos);
                in_w[row] = false;
                counters.removed += 1;
            }
            None => break,
        }
    }
    let rows = factor.rows();
    let mut sorted: Vec<usize> = (0..rows.len()).collect();
    sorted.sort_unstable_by_key(|&p| rows[p]);
    let solution = Solution {
        active_set: ActiveSet::from_rows(sorted.iter().map(|&p| rows[p])),
        z,
        lambda: DVector::from_iterator(rows.len(), sorted.iter().map(|&p| lambda[p])),
        theta: theta.clone(),
    };
    Ok((solution, counters))
}
