//! A small dense linear-program solver for the core crate's own needs:
//! emptiness of the parameter set, feasibility of QP(theta), Chebyshev balls.
//!
//! Solves `minimize c'x subject to A x <= b` with x free, by the two-phase
//! tableau simplex method with Bland's rule (which cannot cycle). It is meant
//! for the small problems of validation; the region explorer uses its own LP
//! backend through good_lp.

use nalgebra::{DMatrix, DVector};

/// The end of one LP solve.
#[derive(Debug, Clone, PartialEq)]
pub enum LpOutcome {
    /// An optimal point and its objective value.
    Optimal { x: DVector<f64>, value: f64 },
    /// No x satisfies `A x <= b`.
    Infeasible,
    /// The objective decreases without bound on the feasible set.
    Unbounded,
}

/// Minimizes `c'x` subject to `A x <= b` (x free). `feasibility` is the
/// absolute pivot and feasibility tolerance of the tableau.
pub fn minimize(
    c: &DVector<f64>,
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    feasibility: f64,
) -> LpOutcome {
    let (m, n) = a.shape();
    // Columns: x+ (n), x- (n), slacks (m), artificials (one per row with b < 0), rhs.
    let negative_rows: Vec<usize> = (0..m).filter(|&i| b[i] < 0.0).collect();
    let n_art = negative_rows.len();
    let cols = 2 * n + m + n_art;
    let rhs = cols;
    let mut t = DMatrix::<f64>::zeros(m, cols + 1);
    let mut basis = vec![0usize; m];
    let mut art_index = 0;
    for i in 0..m {
        let sign = if b[i] < 0.0 { -1.0 } else { 1.0 };
        for j in 0..n {
            t[(i, j)] = sign * a[(i, j)];
            t[(i, n + j)] = -sign * a[(i, j)];
        }
        t[(i, 2 * n + i)] = sign;
        t[(i, rhs)] = sign * b[i];
        if b[i] < 0.0 {
            let col = 2 * n + m + art_index;
            t[(i, col)] = 1.0;
            basis[i] = col;
            art_index += 1;
        } else {
            basis[i] = 2 * n + i;
        }
    }
    let tol = feasibility.max(1e-14);

    // Phase 1: minimize the sum of artificials.
    if n_art > 0 {
        let mut cost = vec![0.0; cols];
        for k in 0..n_art {
            cost[2 * n + m + k] = 1.0;
        }
        if run_simplex(&mut t, &mut basis, &cost, cols, tol).is_err() {
            return LpOutcome::Infeasible;
        }
        let infeasibility: f64 = (0..m)
            .filter(|&i| basis[i] >= 2 * n + m)
            .map(|i| t[(i, rhs)])
            .sum();
        let scale = 1.0_f64.max(b.amax());
        if infeasibility > tol * scale * (m as f64).sqrt().max(1.0) {
            return LpOutcome::Infeasible;
        }
        // Drive remaining artificials out of the basis where possible.
        for i in 0..m {
            if basis[i] >= 2 * n + m {
                if let Some(j) = (0..2 * n + m).find(|&j| t[(i, j)].abs() > tol) {
                    pivot(&mut t, &mut basis, i, j);
                }
            }
        }
    }
    // Phase 2 on the original columns only (artificials barred).
    let mut cost = vec![0.0; cols];
    for j in 0..n {
        cost[j] = c[j];
        cost[n + j] = -c[j];
    }
    let allowed = 2 * n + m;
    if run_simplex(&mut t, &mut basis, &cost, allowed, tol).is_err() {
        return LpOutcome::Unbounded;
    }
    let mut x = DVector::zeros(n);
    for i in 0..m {
        let col = basis[i];
        if col < n {
            x[col] += t[(i, rhs)];
        } else if col < 2 * n {
            x[col - n] -= t[(i, rhs)];
        }
    }
    let value = c.dot(&x);
    LpOutcome::Optimal { x, value }
}

struct UnboundedDirection;

/// Bland's-rule simplex on the tableau `t` for the cost `cost`, entering only
/// columns below `allowed`.
fn run_simplex(
    t: &mut DMatrix<f64>,
    basis: &mut [usize],
    cost: &[f64],
    allowed: usize,
    tol: f64,
) -> Result<(), UnboundedDirection> {
    let m = t.nrows();
    let rhs = t.ncols() - 1;
    // A generous bound on pivots; Bland's rule terminates, this guards against
    // round-off loops only.
    let max_pivots = 50 * (m + allowed) + 1000;
    for _ in 0..max_pivots {
        // Reduced costs: c_j - c_B' B^-1 a_j, computed from the tableau.
        let mut entering = None;
        for j in 0..allowed {
            if basis.contains(&j) {
                continue;
            }
            let mut reduced = cost[j];
            for i in 0..m {
                reduced -= cost[basis[i]] * t[(i, j)];
            }
            if reduced < -tol {
                entering = Some(j);
                break;
            }
        }
        let Some(j) = entering else {
            return Ok(());
        };
        let mut leaving: Option<(usize, f64)> = None;
        for i in 0..m {
            let a = t[(i, j)];
            if a > tol {
                let ratio = t[(i, rhs)] / a;
                match leaving {
                    None => leaving = Some((i, ratio)),
                    Some((k, best)) => {
                        if ratio < best - tol || (ratio <= best + tol && basis[i] < basis[k]) {
                            leaving = Some((i, ratio));
                        }
                    }
                }
            }
        }
        let Some((i, _)) = leaving else {
            return Err(UnboundedDirection);
        };
        pivot(t, basis, i, j);
    }
    Ok(())
}

fn pivot(t: &mut DMatrix<f64>, basis: &mut [usize], row: usize, col: usize) {
    let p = t[(row, col)];
    let ncols = t.ncols();
    for j in 0..ncols {
        t[(row, j)] /= p;
    }
    for i in 0..t.nrows() {
        if i != row {
            let factor = t[(i, col)];
            if factor != 0.0 {
                for j in 0..ncols {
                    let v = t[(row, j)];
                    t[(i, j)] -= factor * v;
                }
            }
        }
    }
    basis[row] = col;
}

/// The largest ball `{ x : |x - center| <= radius }` inside `A x <= b`,
/// with the radius capped at `radius_cap` so that unbounded sets have an answer.
/// `None` when the set is empty.
pub fn chebyshev_ball(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    radius_cap: f64,
    feasibility: f64,
) -> Option<(DVector<f64>, f64)> {
    chebyshev_ball_in_leading(a, b, a.ncols(), radius_cap, feasibility)
}

/// Like [`chebyshev_ball`] for a lifted set `{ (x, y) : A [x; y] <= b }`:
/// the largest radius r such that some point (x, y) stays feasible when x
/// moves anywhere in a ball of radius r (y fixed). Only the first `leading`
/// columns enter the row norms. The returned center holds x and y.
pub fn chebyshev_ball_in_leading(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    leading: usize,
    radius_cap: f64,
    feasibility: f64,
) -> Option<(DVector<f64>, f64)> {
    let (m, n) = a.shape();
    let mut ext = DMatrix::zeros(m + 1, n + 1);
    let mut rhs = DVector::zeros(m + 1);
    for i in 0..m {
        for j in 0..n {
            ext[(i, j)] = a[(i, j)];
        }
        ext[(i, n)] = a.row(i).columns(0, leading).norm();
        rhs[i] = b[i];
    }
    ext[(m, n)] = 1.0;
    rhs[m] = radius_cap;
    let mut c = DVector::zeros(n + 1);
    c[n] = -1.0;
    match minimize(&c, &ext, &rhs, feasibility) {
        LpOutcome::Optimal { x, .. } => {
            let radius = x[n];
            if radius < -feasibility {
                None
            } else {
                Some((x.rows(0, n).into_owned(), radius.max(0.0)))
            }
        }
        LpOutcome::Infeasible => None,
        // The radius is capped, so the LP is bounded unless the cap is NaN.
        LpOutcome::Unbounded => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_lp() {
        // min -x - y s.t. x <= 1, y <= 2, -x <= 0, -y <= 0, x + y <= 2.5
        let a = DMatrix::from_row_slice(5, 2, &[1., 0., 0., 1., -1., 0., 0., -1., 1., 1.]);
        let b = DVector::from_vec(vec![1., 2., 0., 0., 2.5]);
        let c = DVector::from_vec(vec![-1., -1.]);
        match minimize(&c, &a, &b, 1e-10) {
            LpOutcome::Optimal { value, x } => {
                assert!((value + 2.5).abs() < 1e-9, "{value} {x}");
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn negative_rhs_needs_phase_one() {
        // x >= 3 (as -x <= -3), x <= 5, min x -> 3
        let a = DMatrix::from_row_slice(2, 1, &[-1., 1.]);
        let b = DVector::from_vec(vec![-3., 5.]);
        let c = DVector::from_vec(vec![1.]);
        match minimize(&c, &a, &b, 1e-10) {
            LpOutcome::Optimal { value, .. } => assert!((value - 3.0).abs() < 1e-9),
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
    fn chebyshev_of_square() {
        let a = DMatrix::from_row_slice(4, 2, &[1., 0., 0., 1., -1., 0., 0., -1.]);
        let b = DVector::from_vec(vec![2., 2., 0., 0.]);
        let (center, radius) = chebyshev_ball(&a, &b, 1e6, 1e-10).unwrap();
        assert!((radius - 1.0).abs() < 1e-9);
        assert!((center[0] - 1.0).abs() < 1e-9 && (center[1] - 1.0).abs() < 1e-9);
    }
}
