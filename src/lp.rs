//! The core crate's one LP kernel: the region explorer's many tiny LPs and
//! the core's own validation (emptiness of the parameter set, feasibility
//! of QP(theta), Chebyshev balls). The verifier runs its LPs on this kernel
//! by default with Clarabel (through good_lp) as the second opinion, or on
//! Clarabel or HiGHS with `--backend`; their certificates are re-checked
//! exactly (`empc_verify::exact`).
//!
//! The LPs here have few variables (the p parameters plus a radius) and many
//! rows: `minimize c'x subject to A x <= b`, x free, A of size m x d with
//! d = p + 1 small. Instead of a tableau over the m rows (O(m (m + d)) per
//! pivot) this kernel runs the primal simplex
//! method on the dual in standard form,
//!
//! ```text
//! minimize b'y   subject to   A'y = -c,  y >= 0,
//! ```
//!
//! whose tableau has only d rows, so a pivot costs O(d m). The primal optimum
//! is the dual's simplex multiplier vector pi: the reduced cost of column j is
//! `b_j - A_j pi`, nonnegative exactly when x = pi is primal feasible
//! (Dantzig, Linear Programming and Extensions, ch. 6). An unbounded dual
//! means an infeasible primal; an infeasible dual an unbounded (or infeasible)
//! primal. Pivoting uses Dantzig's rule and falls back to Bland's rule, which
//! cannot cycle, after a run of degenerate pivots. The tableau is updated,
//! never refactorized, during the pivots; each answer is checked instead
//! (the point against every row, the basic multipliers' signs), and a
//! failed check rebuilds the tableau from the basis and pivots on.
//!
//! `regions/benches/lp.rs` compares this kernel with good_lp (microlp
//! backend) on the Chebyshev LPs of real regions; docs/regions.md records why the
//! explorer uses this kernel. It replaced a two-phase tableau simplex over
//! the m rows (Bland's rule, no refactorization) that the core used for
//! validation.

use nalgebra::{DMatrix, DVector};

/// The end of one LP solve.
#[derive(Debug, Clone, PartialEq)]
pub enum LpOutcome {
    /// An optimal point and its objective value.
    Optimal { x: DVector<f64>, value: f64 },
    /// No x satisfies `A x <= b`.
    Infeasible,
    /// The objective is unbounded below (or the problem is both infeasible
    /// and dual infeasible; the explorer never poses such LPs).
    Unbounded,
}

/// Consecutive degenerate pivots after which the kernel switches from
/// Dantzig's rule to Bland's rule for the rest of the solve.
const DEGENERATE_RUN_BEFORE_BLAND: usize = 8;

/// Minimizes `c'x` subject to `A x <= b` with x free. `tol` is the absolute
/// pivot and optimality tolerance; callers scale rows to unit norm first.
pub fn minimize(c: &DVector<f64>, a: &DMatrix<f64>, b: &DVector<f64>, tol: f64) -> LpOutcome {
    minimize_with(c.as_slice(), a.nrows(), |j, r| a[(j, r)], |j| b[j], tol)
}

/// [`minimize`] that also returns, when optimal, the multipliers y >= 0 of
/// the rows (the dual's basic solution: `A'y = -c`, `b'y = -value`), one
/// per row of A. They are what an LP certificate is made of.
pub fn minimize_with_duals(
    c: &DVector<f64>,
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    tol: f64,
) -> (LpOutcome, Option<DVector<f64>>) {
    let (m, d) = a.shape();
    if d == 0 {
        return (minimize(c, a, b, tol), Some(DVector::zeros(m)));
    }
    WORKSPACE.with(|ws| {
        let mut ws = ws.borrow_mut();
        let ws = &mut *ws;
        let outcome = solve(c.as_slice(), m, &|j, r| a[(j, r)], &|j| b[j], tol, ws);
        let duals = matches!(outcome, LpOutcome::Optimal { .. }).then(|| {
            let width = m + d + 1;
            let mut y = DVector::zeros(m);
            for (r, &col) in ws.basis.iter().enumerate() {
                if col < m {
                    y[col] = ws.t[r * width + m + d].max(0.0);
                }
            }
            y
        });
        (outcome, duals)
    })
}

/// Reusable tableau storage, one per thread: the explorer solves many
/// thousands of tiny LPs, and allocation would otherwise dominate them.
#[derive(Default)]
struct Workspace {
    t: Vec<f64>,
    rc: Vec<f64>,
    sign: Vec<f64>,
    basis: Vec<usize>,
}

thread_local! {
    static WORKSPACE: std::cell::RefCell<Workspace> = std::cell::RefCell::new(Workspace::default());
}

/// [`minimize`] with the rows given by accessors: `a(j, r)` is entry (j, r)
/// of the m x d matrix A (d = `c.len()`), `b(j)` entry j of b. Lets callers
/// pose LPs over subsets of their rows without copying them.
pub fn minimize_with(
    c: &[f64],
    m: usize,
    a: impl Fn(usize, usize) -> f64,
    b: impl Fn(usize) -> f64,
    tol: f64,
) -> LpOutcome {
    let d = c.len();
    if d == 0 {
        return if (0..m).all(|j| b(j) >= -tol) {
            LpOutcome::Optimal {
                x: DVector::zeros(0),
                value: 0.0,
            }
        } else {
            LpOutcome::Infeasible
        };
    }
    WORKSPACE.with(|ws| {
        let mut ws = ws.borrow_mut();
        let ws = &mut *ws;
        solve(c, m, &a, &b, tol, ws)
    })
}

fn solve(
    c: &[f64],
    m: usize,
    a: &impl Fn(usize, usize) -> f64,
    b: &impl Fn(usize) -> f64,
    tol: f64,
    ws: &mut Workspace,
) -> LpOutcome {
    let d = c.len();
    // Tableau: d rows; columns y_0..y_{m-1}, artificials a_0..a_{d-1}, rhs.
    let cols = m + d;
    let rhs = cols;
    let width = cols + 1;
    ws.t.clear();
    ws.t.resize(d * width, 0.0);
    ws.sign.clear();
    ws.sign.resize(d, 1.0);
    ws.basis.clear();
    ws.basis.extend(m..m + d);
    ws.rc.clear();
    ws.rc.resize(width, 0.0);
    let t = &mut ws.t;
    let sign = &mut ws.sign;
    let basis = &mut ws.basis;
    let rc = &mut ws.rc;
    for r in 0..d {
        sign[r] = if -c[r] < 0.0 { -1.0 } else { 1.0 };
        for j in 0..m {
            t[r * width + j] = sign[r] * a(j, r);
        }
        t[r * width + m + r] = 1.0;
        t[r * width + rhs] = sign[r] * -c[r];
    }

    // Phase 1: minimize the sum of artificials. Reduced costs of the
    // artificial-basis start: -sum of rows for y columns, 0 for artificials.
    for r in 0..d {
        for j in 0..m {
            rc[j] -= t[r * width + j];
        }
        rc[rhs] -= t[r * width + rhs];
    }
    if run(t, rc, basis, d, width, m, tol).is_err() {
        // Phase 1 is bounded below by zero; an unbounded ray means round-off.
        return LpOutcome::Unbounded;
    }
    let infeasibility = -rc[rhs];
    let scale = c.iter().fold(1.0_f64, |acc, x| acc.max(x.abs()));
    if infeasibility > tol * scale * (d as f64) {
        return LpOutcome::Unbounded;
    }
    // Drive artificials out of the basis; a row with no y entry is a
    // redundant equation and keeps its artificial at zero.
    for r in 0..d {
        if basis[r] >= m {
            let row = &t[r * width..r * width + m];
            if let Some(j) = (0..m).max_by(|&i, &k| row[i].abs().total_cmp(&row[k].abs())) {
                if row[j].abs() > tol {
                    pivot(t, rc, basis, d, width, r, j);
                }
            }
        }
    }
    // Phase 2: cost b on y, zero on artificials, artificials barred.
    rc.iter_mut().for_each(|x| *x = 0.0);
    for j in 0..m {
        rc[j] = b(j);
    }
    for r in 0..d {
        let cb = if basis[r] < m { b(basis[r]) } else { 0.0 };
        if cb != 0.0 {
            for j in 0..width {
                rc[j] -= cb * t[r * width + j];
            }
        }
    }
    let mut x = DVector::zeros(d);
    for round in 0..=REFACTORIZATIONS {
        if run(t, rc, basis, d, width, m, tol).is_err() {
            return LpOutcome::Infeasible;
        }
        // pi_r (of the sign-scaled row r) is minus the artificial's reduced cost.
        x = DVector::from_fn(d, |r, _| sign[r] * -rc[m + r]);
        refine(c, a, b, basis, m, t, width, &mut x);
        // The pivots update the tableau without refactorizing it; on rows
        // that are nearly parallel (slab-like regions of ppopt-gen-x10, 25
        // rows) it drifts until a basis passes as optimal whose point
        // violates a row by 2.5e-2, or whose multipliers (recomputed by
        // `refine`) are negative. Either sends the solve back to the
        // simplex from a tableau rebuilt from the basis.
        let primal_violated = (0..m).any(|j| {
            let slack = b(j) - (0..d).map(|r| a(j, r) * x[r]).sum::<f64>();
            slack < -VIOLATION * tol * 1.0_f64.max(b(j).abs())
        });
        let dual_violated = dual_violation(t, d, width, tol);
        if !(primal_violated || dual_violated)
            || round == REFACTORIZATIONS
            || !refactor(a, b, c, sign, basis, m, t, rc, width)
        {
            break;
        }
        if dual_violation(t, d, width, tol) && dual_pivots(t, rc, basis, d, width, m, tol).is_err()
        {
            // No column can enter: no y >= 0 meets A'y = -c, so the LP in
            // x would be unbounded, which round-off alone cannot cause
            // after phase 1 found such a y; keep the point.
            break;
        }
    }
    let value = c.iter().zip(x.iter()).map(|(ci, xi)| ci * xi).sum();
    LpOutcome::Optimal { x, value }
}

/// Tableau rebuilds after which a point that still violates a row is
/// returned as it is (round-off of an ill-conditioned basis, not drift).
const REFACTORIZATIONS: usize = 3;

/// A row violated by more than this many pivot tolerances (relative to
/// max(1, |b_j|)) at the returned point, or a multiplier as negative
/// relative to the largest, triggers a refactorization.
const VIOLATION: f64 = 10.0;

/// Rebuilds the phase-2 tableau and reduced costs from the basis alone:
/// `T = B^-1 [A_s' I c_s]` with B the basic columns of the initial tableau
/// (sign-scaled rows), and `rc = cost - c_B' T`. False when a basic column
/// is artificial or B is singular (the tableau is left as it was).
#[allow(clippy::too_many_arguments)]
fn refactor(
    a: &impl Fn(usize, usize) -> f64,
    b: &impl Fn(usize) -> f64,
    c: &[f64],
    sign: &[f64],
    basis: &[usize],
    m: usize,
    t: &mut [f64],
    rc: &mut [f64],
    width: usize,
) -> bool {
    let d = c.len();
    if basis.iter().any(|&j| j >= m) {
        return false;
    }
    let initial = |r: usize, j: usize| -> f64 {
        if j < m {
            sign[r] * a(j, r)
        } else if j < m + d {
            f64::from(u8::from(j - m == r))
        } else {
            sign[r] * -c[r]
        }
    };
    let basic = DMatrix::from_fn(d, d, |r, k| initial(r, basis[k]));
    let full = DMatrix::from_fn(d, width, initial);
    let Some(rebuilt) = basic.lu().solve(&full) else {
        return false;
    };
    if rebuilt.iter().any(|v| !v.is_finite()) {
        return false;
    }
    for r in 0..d {
        for j in 0..width {
            t[r * width + j] = rebuilt[(r, j)];
        }
    }
    for j in 0..width {
        let cost = if j < m { b(j) } else { 0.0 };
        rc[j] = cost - (0..d).map(|r| b(basis[r]) * rebuilt[(r, j)]).sum::<f64>();
    }
    true
}

/// True when a basic multiplier (the tableau's right-hand side) is
/// negative beyond `VIOLATION` pivot tolerances of the largest one.
fn dual_violation(t: &[f64], d: usize, width: usize, tol: f64) -> bool {
    let rhs = width - 1;
    let largest = largest_multiplier(t, d, width);
    (0..d).any(|r| t[r * width + rhs] < -VIOLATION * tol * largest)
}

/// max(1, the largest basic multiplier's magnitude).
fn largest_multiplier(t: &[f64], d: usize, width: usize) -> f64 {
    (0..d).fold(1.0_f64, |acc, r| acc.max(t[r * width + width - 1].abs()))
}

/// Pivots after which a simplex run stops: a guard against loops of
/// round-off (Bland's rule cannot cycle in exact arithmetic).
fn pivot_limit(d: usize, allowed: usize) -> usize {
    100 * (d + allowed) + 100
}

/// Dual simplex pivots on the tableau until its right-hand side (the basic
/// multipliers) is nonnegative: the most negative row leaves, and of the
/// columns with a negative entry in it the one of least reduced cost per
/// unit enters (reduced costs, the slacks, stay nonnegative). In x this is
/// a primal simplex step: the row of negative multiplier is released and
/// x moves along the edge to the first row it meets.
fn dual_pivots(
    t: &mut [f64],
    rc: &mut [f64],
    basis: &mut [usize],
    d: usize,
    width: usize,
    allowed: usize,
    tol: f64,
) -> Result<(), Unbounded> {
    let rhs = width - 1;
    for _ in 0..pivot_limit(d, allowed) {
        let largest = largest_multiplier(t, d, width);
        let leaving = (0..d)
            .filter(|&r| t[r * width + rhs] < -tol * largest)
            .min_by(|&r, &k| t[r * width + rhs].total_cmp(&t[k * width + rhs]));
        let Some(r) = leaving else {
            return Ok(());
        };
        let mut entering: Option<(usize, f64)> = None;
        for j in 0..allowed {
            let e = t[r * width + j];
            if e < -tol {
                let ratio = rc[j].max(0.0) / -e;
                if entering.is_none_or(|(_, best)| ratio < best) {
                    entering = Some((j, ratio));
                }
            }
        }
        let Some((j, _)) = entering else {
            return Err(Unbounded);
        };
        pivot(t, rc, basis, d, width, r, j);
    }
    Ok(())
}

/// Recomputes the optimum from the final basis instead of the reduced costs
/// the pivots updated: x solves `A_B x = b_B` (the basic rows are tight) and
/// the basic multipliers solve `A_B' y_B = -c`. A large right-hand side (a
/// parameter-set row at 1e7, the radius cap at 1e8) enters the reduced-cost
/// updates and, after cancellation, leaves x with only a few correct digits
/// (facet points of ppopt-gen-x8-t4-m20-s5 came out on a grid of 2^-16,
/// coarser than the facets); the d x d solve gives them back. Kept only
/// when the basis is square in the rows (no artificial left) and the solve
/// is not worse than the tableau's answer.
#[allow(clippy::too_many_arguments)]
fn refine(
    c: &[f64],
    a: &impl Fn(usize, usize) -> f64,
    b: &impl Fn(usize) -> f64,
    basis: &[usize],
    m: usize,
    t: &mut [f64],
    width: usize,
    x: &mut DVector<f64>,
) {
    let d = c.len();
    if basis.iter().any(|&j| j >= m) {
        return;
    }
    let ab = DMatrix::from_fn(d, d, |r, k| a(basis[r], k));
    let bb = DVector::from_fn(d, |r, _| b(basis[r]));
    // `solve` is None for a singular basis: the tableau's answer stays.
    let Some(refined) = ab.clone().lu().solve(&bb) else {
        return;
    };
    let residual = |v: &DVector<f64>| (&ab * v - &bb).amax();
    if refined.iter().all(|v| v.is_finite()) && residual(&refined) <= residual(x) {
        *x = refined;
    }
    let minus_c = DVector::from_fn(d, |k, _| -c[k]);
    if let Some(y) = ab.transpose().lu().solve(&minus_c) {
        let rhs = width - 1;
        if y.iter().all(|v| v.is_finite()) {
            for (r, &v) in y.iter().enumerate() {
                t[r * width + rhs] = v;
            }
        }
    }
}

struct Unbounded;

/// Simplex iterations on the tableau; only the first `allowed` columns may
/// enter. Ends when every allowed reduced cost is at least `-tol`.
fn run(
    t: &mut [f64],
    rc: &mut [f64],
    basis: &mut [usize],
    d: usize,
    width: usize,
    allowed: usize,
    tol: f64,
) -> Result<(), Unbounded> {
    let rhs = width - 1;
    let mut degenerate_run = 0;
    for _ in 0..pivot_limit(d, allowed) {
        let bland = degenerate_run >= DEGENERATE_RUN_BEFORE_BLAND;
        // 1. Entering column.
        let mut entering = None;
        let mut best = -tol;
        for j in 0..allowed {
            if rc[j] < best {
                entering = Some(j);
                if bland {
                    break;
                }
                best = rc[j];
            }
        }
        let Some(j) = entering else {
            return Ok(());
        };
        // 2. Ratio test, ties to the smallest basic index (Bland).
        let mut leaving: Option<(usize, f64)> = None;
        for r in 0..d {
            let e = t[r * width + j];
            if e > tol {
                let ratio = t[r * width + rhs] / e;
                leaving = match leaving {
                    None => Some((r, ratio)),
                    Some((k, q))
                        if ratio < q - tol || (ratio <= q + tol && basis[r] < basis[k]) =>
                    {
                        Some((r, ratio))
                    }
                    keep => keep,
                };
            }
        }
        let Some((r, ratio)) = leaving else {
            return Err(Unbounded);
        };
        degenerate_run = if ratio.abs() <= tol {
            degenerate_run + 1
        } else {
            0
        };
        pivot(t, rc, basis, d, width, r, j);
    }
    Ok(())
}

fn pivot(
    t: &mut [f64],
    rc: &mut [f64],
    basis: &mut [usize],
    d: usize,
    width: usize,
    row: usize,
    col: usize,
) {
    let p = t[row * width + col];
    for j in 0..width {
        t[row * width + j] /= p;
    }
    let (before, rest) = t.split_at_mut(row * width);
    let (pivot_row, after) = rest.split_at_mut(width);
    for other in before.chunks_mut(width).chain(after.chunks_mut(width)) {
        let factor = other[col];
        if factor != 0.0 {
            for j in 0..width {
                other[j] -= factor * pivot_row[j];
            }
        }
    }
    let factor = rc[col];
    if factor != 0.0 {
        for j in 0..width {
            rc[j] -= factor * pivot_row[j];
        }
    }
    debug_assert!(row < d);
    basis[row] = col;
}

/// The largest ball `{ x : |x - center| <= radius }` inside `A x <= b` (rows
/// need not be normalized), radius capped at `radius_cap`. The LP is always
/// feasible because the radius is free; a negative optimal radius means the
/// set is empty and gives `None`.
pub fn chebyshev_ball(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    radius_cap: f64,
    tol: f64,
) -> Option<(DVector<f64>, f64)> {
    chebyshev_ball_in_units(a, b, radius_cap, tol, 1.0)
}

/// [`chebyshev_ball`] in coordinates measured in units of the set's size
/// (the largest distance of a row's hyperplane from the origin, at least
/// 1), so that the absolute feasibility tolerance means the same on a set
/// of size 1e8 (parameters scaled by 1e6, say) as on one of size 1. For
/// the parameter sets of a problem, whose scale is the user's.
pub fn chebyshev_ball_scaled(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    radius_cap: f64,
    tol: f64,
) -> Option<(DVector<f64>, f64)> {
    let size = (0..a.nrows())
        .filter_map(|i| {
            let norm = a.row(i).norm();
            (norm > 0.0).then(|| b[i].abs() / norm)
        })
        .filter(|d| d.is_finite())
        .fold(1.0_f64, f64::max);
    chebyshev_ball_in_units(a, b, radius_cap, tol, size)
}

fn chebyshev_ball_in_units(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    radius_cap: f64,
    tol: f64,
    size: f64,
) -> Option<(DVector<f64>, f64)> {
    let (m, p) = a.shape();
    let mut ext = DMatrix::zeros(m + 1, p + 1);
    let mut rhs = DVector::zeros(m + 1);
    for i in 0..m {
        let norm = a.row(i).norm();
        let scale = if norm > 0.0 { 1.0 / norm } else { 1.0 };
        for j in 0..p {
            ext[(i, j)] = a[(i, j)] * scale;
        }
        ext[(i, p)] = if norm > 0.0 { 1.0 } else { 0.0 };
        rhs[i] = b[i] * scale / size;
    }
    ext[(m, p)] = 1.0;
    rhs[m] = radius_cap / size;
    let mut c = DVector::zeros(p + 1);
    c[p] = -1.0;
    match minimize(&c, &ext, &rhs, tol) {
        LpOutcome::Optimal { x, .. } => {
            let radius = x[p];
            if radius < -tol {
                None
            } else {
                Some((x.rows(0, p) * size, radius.max(0.0) * size))
            }
        }
        LpOutcome::Infeasible | LpOutcome::Unbounded => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_and_phase_one() {
        let a = DMatrix::from_row_slice(5, 2, &[1., 0., 0., 1., -1., 0., 0., -1., 1., 1.]);
        let b = DVector::from_vec(vec![1., 2., 0., 0., 2.5]);
        let c = DVector::from_vec(vec![-1., -1.]);
        match minimize(&c, &a, &b, 1e-10) {
            LpOutcome::Optimal { value, .. } => assert!((value + 2.5).abs() < 1e-9),
            other => panic!("{other:?}"),
        }
        // x >= 3, x <= 5, min x -> 3.
        let a = DMatrix::from_row_slice(2, 1, &[-1., 1.]);
        let b = DVector::from_vec(vec![-3., 5.]);
        let c = DVector::from_vec(vec![1.]);
        match minimize(&c, &a, &b, 1e-10) {
            LpOutcome::Optimal { x, .. } => assert!((x[0] - 3.0).abs() < 1e-9),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn infeasible_and_unbounded() {
        let a = DMatrix::from_row_slice(2, 1, &[1., -1.]);
        let b = DVector::from_vec(vec![1., -2.]);
        let c = DVector::from_vec(vec![1.]);
        assert_eq!(minimize(&c, &a, &b, 1e-10), LpOutcome::Infeasible);
        let a = DMatrix::from_row_slice(1, 1, &[1.]);
        let b = DVector::from_vec(vec![1.]);
        assert_eq!(minimize(&c, &a, &b, 1e-10), LpOutcome::Unbounded);
    }

    #[test]
    fn duals_certify_the_optimum() {
        let a = DMatrix::from_row_slice(5, 2, &[1., 0., 0., 1., -1., 0., 0., -1., 1., 1.]);
        let b = DVector::from_vec(vec![1., 2., 0., 0., 2.5]);
        let c = DVector::from_vec(vec![-1., -1.]);
        let (LpOutcome::Optimal { value, .. }, Some(y)) = minimize_with_duals(&c, &a, &b, 1e-10)
        else {
            panic!("not optimal")
        };
        assert!((a.transpose() * &y + &c).amax() < 1e-12, "{y}");
        assert!((b.dot(&y) + value).abs() < 1e-12 && y.min() >= 0.0);
    }

    #[test]
    fn chebyshev_square_and_empty() {
        let a = DMatrix::from_row_slice(4, 2, &[1., 0., 0., 1., -1., 0., 0., -1.]);
        let b = DVector::from_vec(vec![2., 2., 0., 0.]);
        let (center, radius) = chebyshev_ball(&a, &b, 1e6, 1e-10).unwrap();
        assert!((radius - 1.0).abs() < 1e-9);
        assert!((center[0] - 1.0).abs() < 1e-9 && (center[1] - 1.0).abs() < 1e-9);
        let b = DVector::from_vec(vec![-1., 2., 0., 0.]);
        assert!(chebyshev_ball(&a, &b, 1e6, 1e-10).is_none());
    }
}
