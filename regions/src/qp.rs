//! A cold-start QP solve at one parameter, for the explorer's first region
//! and for facets where the facet-to-facet rule does not hold.
//!
//! The primal active-set method for strictly convex QPs (Nocedal and Wright,
//! Numerical Optimization, Algorithm 16.3): from a feasible point, solve the
//! equality-constrained QP on the working set W, step toward its minimizer
//! until a row blocks (add it), and at a minimizer drop the row with the most
//! negative multiplier until all are nonnegative. A blocking row is never a
//! combination of W's rows (it has `g_i'p > 0` for a step p in W's null
//! space), so W keeps linearly independent rows (LICQ) throughout, and its
//! final law is a valid region law. The starting point is the center of the
//! largest ball (in z) inside the inequality rows, found by an LP, so that the
//! start is strictly feasible when the QP has an interior.

use nalgebra::{Cholesky, DMatrix, DVector, Dyn};

use empc::kkt::HessianFactor;
use empc::{ActiveSet, Mpqp, RowKind, Tolerances};

use crate::lp::{self, LpOutcome};

/// An optimal solution of QP(theta).
#[derive(Debug, Clone, PartialEq)]
pub struct QpSolution {
    pub z: DVector<f64>,
    /// The final working set: linearly independent rows, equalities included.
    pub active_set: ActiveSet,
    /// Multipliers of `active_set`, in its order.
    pub lambda: DVector<f64>,
    /// Active-set changes made.
    pub iterations: usize,
}

/// How a QP solve ended.
#[derive(Debug, Clone, PartialEq)]
pub enum QpOutcome {
    Optimal(QpSolution),
    /// No z satisfies the constraints at this theta.
    Infeasible,
    /// The method could not finish; the reason says why.
    Failed(QpFailure),
}

/// Why a QP solve failed.
#[derive(Debug, Clone, PartialEq)]
pub enum QpFailure {
    /// The working set's rows (unit-normalised) are numerically dependent:
    /// the smallest pivot of `G_W H^-1 G_W'` is below the independence
    /// tolerance relative to the largest.
    DependentWorkingSet { rows: ActiveSet },
    /// The iteration cap was reached (cycling at a degenerate vertex).
    IterationCap { iterations: usize },
}

impl std::fmt::Display for QpFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            QpFailure::DependentWorkingSet { rows } => write!(
                f,
                "the working set {rows} is numerically dependent (rows normalised to unit norm)"
            ),
            QpFailure::IterationCap { iterations } => write!(
                f,
                "no optimum after {iterations} active-set changes (cycling at a degenerate vertex)"
            ),
        }
    }
}

/// Solves QP(theta) from scratch.
pub fn solve(qp: &Mpqp, hf: &HessianFactor, theta: &DVector<f64>, tol: &Tolerances) -> QpOutcome {
    solve_from(qp, hf, theta, None, tol)
}

/// Solves QP(theta), starting from `start = (z, W)` when z satisfies every
/// row at theta within tolerance and W (linearly independent, equalities
/// included) is tight at z; otherwise from the LP start. The explorer warms
/// up with the law of the region next door.
pub fn solve_from(
    qp: &Mpqp,
    hf: &HessianFactor,
    theta: &DVector<f64>,
    start: Option<(DVector<f64>, ActiveSet)>,
    tol: &Tolerances,
) -> QpOutcome {
    let b = qp.rhs(theta);
    for i in qp.parameter_only_rows() {
        if tol.is_violated(b[i], Tolerances::row_scale(0.0, b[i])) {
            return QpOutcome::Infeasible;
        }
    }
    let warm = start.filter(|(z, _)| {
        let gz = qp.g() * z;
        qp.qp_rows().all(|i| {
            let scale = Tolerances::row_scale(qp.row_norm(i), b[i]);
            match qp.row_kind(i) {
                RowKind::Equality => tol.is_active(b[i] - gz[i], scale),
                _ => !tol.is_violated(b[i] - gz[i], scale),
            }
        })
    });
    let (mut z, mut working) = match warm {
        Some(start) => start,
        None => match feasible_start(qp, &b, tol) {
            Some(z) => (z, ActiveSet::from_rows(qp.equality_rows())),
            None => return QpOutcome::Infeasible,
        },
    };
    let q = qp.gradient(theta);
    let hinv_q = hf.solve_vec(&q);
    let g = qp.g();
    let max_iterations = 10 * (qp.m() + qp.n()) + 50;
    for iteration in 0..max_iterations {
        // 1. Minimizer of the QP with W held as equalities.
        let Some((z_w, lambda)) = equality_qp(qp, hf, &hinv_q, &b, &working, tol) else {
            return QpOutcome::Failed(QpFailure::DependentWorkingSet { rows: working });
        };
        let step = &z_w - &z;
        let scale = 1.0_f64.max(z.amax());
        if step.amax() <= tol.primal_feasibility * scale {
            // 2. At the minimizer on W: optimal unless a multiplier is negative.
            z = z_w;
            let mut worst: Option<(usize, f64)> = None;
            for (k, &row) in working.rows().iter().enumerate() {
                if qp.row_kind(row) == RowKind::Equality {
                    continue;
                }
                if tol.is_dual_infeasible(lambda[k]) && worst.is_none_or(|(_, w)| lambda[k] < w) {
                    worst = Some((row, lambda[k]));
                }
            }
            match worst {
                None => {
                    return QpOutcome::Optimal(QpSolution {
                        z,
                        active_set: working,
                        lambda,
                        iterations: iteration,
                    })
                }
                Some((row, _)) => {
                    working.remove(row);
                }
            }
            continue;
        }
        // 3. Ratio test along the step over rows outside W.
        let mut alpha = 1.0;
        let mut blocking = None;
        let g_step = g * &step;
        let g_z = g * &z;
        for i in qp.qp_rows() {
            if working.contains(i) {
                continue;
            }
            let gp = g_step[i];
            let slack = (b[i] - g_z[i]).max(0.0);
            if tol.is_blocking(slack, gp) {
                let ratio = slack / gp;
                if ratio < alpha {
                    alpha = ratio;
                    blocking = Some(i);
                }
            }
        }
        z += step * alpha;
        if let Some(i) = blocking {
            working.insert(i);
        }
    }
    QpOutcome::Failed(QpFailure::IterationCap {
        iterations: max_iterations,
    })
}

/// `argmin 1/2 z'Hz + q'z s.t. G_W z = b_W` and its multipliers, by the
/// range-space formulas `lambda = -M^-1 (b_W + G_W H^-1 q)`,
/// `z = -H^-1 (q + G_W' lambda)`, `M = G_W H^-1 G_W'`. The rows of W are
/// scaled to unit norm first, so that the independence test does not
/// depend on how the user scaled each row; the multipliers are mapped back
/// (`lambda_i = mu_i / |g_i|`).
fn equality_qp(
    qp: &Mpqp,
    hf: &HessianFactor,
    hinv_q: &DVector<f64>,
    b: &DVector<f64>,
    working: &ActiveSet,
    tol: &Tolerances,
) -> Option<(DVector<f64>, DVector<f64>)> {
    if working.is_empty() {
        return Some((-hinv_q.clone(), DVector::zeros(0)));
    }
    let rows = working.rows();
    let n = qp.n();
    let gw = DMatrix::from_fn(rows.len(), n, |i, j| {
        qp.g()[(rows[i], j)] / qp.row_norm(rows[i])
    });
    let bw = DVector::from_fn(rows.len(), |i, _| b[rows[i]] / qp.row_norm(rows[i]));
    let hinv_gwt = hf.solve(&gw.transpose());
    let m = &gw * &hinv_gwt;
    let scale = m.diagonal().amax().max(f64::MIN_POSITIVE);
    let chol: Cholesky<f64, Dyn> = Cholesky::new(m)?;
    let pivot_min = chol
        .l_dirty()
        .diagonal()
        .iter()
        .fold(f64::INFINITY, |acc, x| acc.min(x.abs()));
    if pivot_min * pivot_min <= tol.linear_independence * scale {
        return None;
    }
    let mu = -chol.solve(&(bw + &gw * hinv_q));
    let z = -(hinv_q + hinv_gwt * &mu);
    let lambda = DVector::from_fn(rows.len(), |i, _| mu[i] / qp.row_norm(rows[i]));
    Some((z, lambda))
}

/// The center of the largest ball inside the inequality rows that satisfies
/// the equality rows, or `None` when no z is feasible. Rows are scaled to
/// unit norm; the radius is capped at 1 (any interior point will do).
fn feasible_start(qp: &Mpqp, b: &DVector<f64>, tol: &Tolerances) -> Option<DVector<f64>> {
    let n = qp.n();
    let rows: Vec<usize> = qp.qp_rows().collect();
    let equalities = rows
        .iter()
        .filter(|&&i| qp.row_kind(i) == RowKind::Equality)
        .count();
    let count = rows.len() + equalities + 1;
    let mut a = DMatrix::zeros(count, n + 1);
    let mut rhs = DVector::zeros(count);
    let mut r = 0;
    for &i in &rows {
        let norm = qp.row_norm(i);
        for j in 0..n {
            a[(r, j)] = qp.g()[(i, j)] / norm;
        }
        rhs[r] = b[i] / norm;
        if qp.row_kind(i) == RowKind::Equality {
            r += 1;
            for j in 0..n {
                a[(r, j)] = -qp.g()[(i, j)] / norm;
            }
            rhs[r] = -b[i] / norm;
        } else {
            a[(r, n)] = 1.0;
        }
        r += 1;
    }
    a[(r, n)] = 1.0;
    rhs[r] = 1.0;
    let mut c = DVector::zeros(n + 1);
    c[n] = -1.0;
    match lp::minimize(&c, &a, &rhs, tol.lp_feasibility) {
        LpOutcome::Optimal { x, .. } => {
            let radius = x[n];
            let z = x.rows(0, n).into_owned();
            if radius >= 0.0 {
                return Some(z);
            }
            // No interior: accept z when every row holds within tolerance
            // (the inequalities pin z on a lower-dimensional face).
            let slack = b - qp.g() * &z;
            let ok = rows.iter().all(|&i| {
                let scale = Tolerances::row_scale(qp.row_norm(i), b[i]);
                match qp.row_kind(i) {
                    RowKind::Equality => tol.is_active(slack[i], scale),
                    _ => !tol.is_violated(slack[i], scale),
                }
            });
            ok.then_some(z)
        }
        LpOutcome::Infeasible | LpOutcome::Unbounded => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use empc::kkt::kkt_residuals;
    use empc::MpqpData;

    fn box_qp() -> Mpqp {
        // min 1/2|z|^2 - theta'z s.t. -1 <= z_i <= 1, z1 + z2 <= 1.5.
        let data = MpqpData {
            h: DMatrix::identity(2, 2),
            f: DVector::zeros(2),
            f_theta: -DMatrix::identity(2, 2),
            g: DMatrix::from_row_slice(5, 2, &[1., 0., 0., 1., -1., 0., 0., -1., 1., 1.]),
            w: DVector::from_vec(vec![1., 1., 1., 1., 1.5]),
            s_theta: DMatrix::zeros(5, 2),
            equalities: vec![],
            theta_a: DMatrix::from_row_slice(4, 2, &[1., 0., 0., 1., -1., 0., 0., -1.]),
            theta_b: DVector::from_vec(vec![3., 3., 3., 3.]),
        };
        Mpqp::new(data, &Tolerances::default()).unwrap()
    }

    #[test]
    fn solutions_satisfy_kkt() {
        let tol = Tolerances::default();
        let qp = box_qp();
        let hf = HessianFactor::new(&qp);
        for theta in [[0.2, 0.1], [2.0, 2.0], [2.0, -2.5], [-3.0, 0.5], [1.0, 0.9]] {
            let theta = DVector::from_vec(theta.to_vec());
            let QpOutcome::Optimal(s) = solve(&qp, &hf, &theta, &tol) else {
                panic!("no solution at {theta}");
            };
            let r = kkt_residuals(&qp, &theta, &s.z, &s.active_set, &s.lambda);
            assert!(r.max() < 1e-9, "{theta} {r:?}");
        }
        // At (2, 2) the projection onto the set is (0.75, 0.75): only row 4.
        let QpOutcome::Optimal(s) = solve(&qp, &hf, &DVector::from_vec(vec![2.0, 2.0]), &tol)
        else {
            panic!()
        };
        assert_eq!(s.active_set, ActiveSet::from_rows([4]));
    }

    #[test]
    fn infeasible_qp_is_reported() {
        let tol = Tolerances::default();
        let mut data = box_qp().data().clone();
        // z1 <= -2 contradicts -z1 <= 1.
        data.w[0] = -2.0;
        let qp = Mpqp::new(data, &tol).unwrap();
        let hf = HessianFactor::new(&qp);
        assert_eq!(
            solve(&qp, &hf, &DVector::from_vec(vec![0.0, 0.0]), &tol),
            QpOutcome::Infeasible
        );
    }
}
