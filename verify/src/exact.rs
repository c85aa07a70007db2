//! Exact re-checks of LP certificates in rational arithmetic.
//!
//! Every f64 of the file is an exact binary rational; the claims of the
//! certified checks are statements about these rationals, and the
//! certificates below prove them without rounding (num-rational over
//! num-bigint). The LP solver only proposes the certificate.
//!
//! 1. An upper bound `max { q'x : A x <= b } <= beta` (containment of a facet
//!    or a region in a half-space; a bounding box): multipliers y >= 0 with
//!    `A'y = q` give `q'x = y'A x <= b'y` (weak LP duality). The rows y
//!    supports are solved exactly for y (Gaussian elimination); when that
//!    fails (a degenerate or inexact dual) the float y is kept, its residual
//!    `e = q - A'y` is computed exactly and bounded over an exactly
//!    certified bounding box of the set: `q'x <= b'y + max_box e'x`.
//! 2. No ball of radius R in `{A x <= b}` (two regions do not overlap;
//!    the Chebyshev radius is not larger than claimed): y >= 0 with `A'y = 0`
//!    gives, for a ball (x, r) inside, `r sum_i y_i |a_i| <= b'y`, so
//!    `r <= b'y / sum_i y_i l_i` with rational lower bounds `l_i <= |a_i|`
//!    (Motzkin's transposition theorem, as a Farkas-type ray).
//! 3. A ball inside `{A x <= b}` (a region is full-dimensional): for each row
//!    `b_i - a_i c >= 0` and `(b_i - a_i c)^2 >= r^2 |a_i|^2`, no square root.

use nalgebra::{DMatrix, DVector};
use num_bigint::BigInt;
use num_rational::BigRational;
use num_traits::{Signed, ToPrimitive, Zero};

pub type Rational = BigRational;

/// The exact value of a finite f64 (`None` for NaN and infinities).
pub fn rational(x: f64) -> Option<Rational> {
    Rational::from_float(x)
}

fn rationals(v: impl Iterator<Item = f64>) -> Option<Vec<Rational>> {
    v.map(rational).collect()
}

/// A box `lo <= x <= hi` proven to contain a set.
#[derive(Debug, Clone)]
pub struct ExactBox {
    pub lo: Vec<Rational>,
    pub hi: Vec<Rational>,
}

impl ExactBox {
    /// `max { e'x : lo <= x <= hi }`.
    pub fn support_of(&self, e: &[Rational]) -> Rational {
        let mut s = Rational::zero();
        for (j, ej) in e.iter().enumerate() {
            if ej.is_positive() {
                s += ej * &self.hi[j];
            } else if ej.is_negative() {
                s += ej * &self.lo[j];
            }
        }
        s
    }
}

/// Solves `M y = t` (M given by columns, each of length k) exactly by
/// Gaussian elimination; columns without pivot get y = 0. `None` when the
/// system has no solution.
fn solve_columns(columns: &[Vec<Rational>], t: &[Rational]) -> Option<Vec<Rational>> {
    let k = t.len();
    let s = columns.len();
    // Augmented row-major matrix k x (s + 1).
    let mut m: Vec<Vec<Rational>> = (0..k)
        .map(|r| {
            let mut row: Vec<Rational> = columns.iter().map(|c| c[r].clone()).collect();
            row.push(t[r].clone());
            row
        })
        .collect();
    let mut pivots: Vec<(usize, usize)> = Vec::new();
    let mut row = 0;
    for col in 0..s {
        if row == k {
            break;
        }
        let Some(r) = (row..k).find(|&r| !m[r][col].is_zero()) else {
            continue;
        };
        m.swap(row, r);
        let p = m[row][col].clone();
        for j in col..=s {
            m[row][j] = &m[row][j] / &p;
        }
        for r in 0..k {
            if r != row && !m[r][col].is_zero() {
                let f = m[r][col].clone();
                for j in col..=s {
                    let v = &f * &m[row][j];
                    m[r][j] -= v;
                }
            }
        }
        pivots.push((row, col));
        row += 1;
    }
    if (row..k).any(|r| !m[r][s].is_zero()) {
        return None;
    }
    let mut y = vec![Rational::zero(); s];
    for (r, c) in pivots {
        y[c] = m[r][s].clone();
    }
    Some(y)
}

/// Rows the multipliers support, largest first (at most `limit`).
fn support(duals: &DVector<f64>, limit: usize) -> Vec<usize> {
    let top = duals.amax();
    let mut rows: Vec<usize> = (0..duals.len())
        .filter(|&i| duals[i] > 0.0 && duals[i] >= top * 1e-12)
        .collect();
    rows.sort_by(|&i, &j| duals[j].total_cmp(&duals[i]));
    rows.truncate(limit);
    rows
}

/// Item 1 of the module docs: an exact upper bound on `max q'x` over
/// `{A x <= b}` from the LP's multipliers, or `None` when they certify
/// nothing (then the claim holds only within the LP's tolerance).
pub fn linear_bound(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    q: &DVector<f64>,
    duals: &DVector<f64>,
    bounding_box: Option<&ExactBox>,
) -> Option<Rational> {
    let (_, d) = a.shape();
    let qr = rationals(q.iter().copied())?;
    let rows = support(duals, 2 * d);
    let row_of = |i: usize| rationals((0..d).map(|j| a[(i, j)]));
    // Exact multipliers on the support.
    let columns: Option<Vec<Vec<Rational>>> = rows.iter().map(|&i| row_of(i)).collect();
    let columns = columns?;
    if let Some(y) = solve_columns(&columns, &qr) {
        if y.iter().all(|v| !v.is_negative()) {
            let mut bound = Rational::zero();
            for (&i, yi) in rows.iter().zip(&y) {
                bound += yi * rational(b[i])?;
            }
            return Some(bound);
        }
    }
    // The float multipliers, their exact residual bounded over the box.
    let bx = bounding_box?;
    let mut e = qr;
    let mut bound = Rational::zero();
    for (&i, col) in rows.iter().zip(&columns) {
        let yi = rational(duals[i])?;
        for j in 0..d {
            e[j] -= &yi * &col[j];
        }
        bound += &yi * rational(b[i])?;
    }
    Some(bound + bx.support_of(&e))
}

/// An exactly certified bounding box of `{A x <= b}` from the 2d LPs of its
/// coordinates (`duals[2j]` of `max x_j`, `duals[2j+1]` of `max -x_j`).
pub fn bounding_box(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    duals: &[DVector<f64>],
) -> Option<ExactBox> {
    let d = a.ncols();
    let mut lo = Vec::with_capacity(d);
    let mut hi = Vec::with_capacity(d);
    for j in 0..d {
        let mut e = DVector::zeros(d);
        e[j] = 1.0;
        hi.push(linear_bound(a, b, &e, &duals[2 * j], None)?);
        lo.push(-linear_bound(a, b, &(-e), &duals[2 * j + 1], None)?);
    }
    Some(ExactBox { lo, hi })
}

/// `|a_i|^2` exactly.
fn squared_norm(row: &[Rational]) -> Rational {
    row.iter().fold(Rational::zero(), |s, v| s + v * v)
}

/// A rational `l <= sqrt(s)`, within a few ulps of it.
fn sqrt_below(s: &Rational) -> Rational {
    let mut f = s.to_f64().unwrap_or(0.0).sqrt();
    loop {
        let Some(l) = rational(f) else {
            return Rational::zero();
        };
        if &(&l * &l) <= s {
            return l;
        }
        f *= 1.0 - 4.0 * f64::EPSILON;
    }
}

/// Item 2 of the module docs: an exact upper bound on the radius of every
/// ball inside `{A x <= b}`, from the multipliers of its Chebyshev LP
/// (`duals` over the rows of A, then the radius cap row with bound `cap`).
/// `None` when they certify nothing.
pub fn radius_bound(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    cap: f64,
    duals: &DVector<f64>,
    bounding_box: Option<&ExactBox>,
) -> Option<Rational> {
    let (m, d) = a.shape();
    let rows = support(duals, 2 * (d + 1));
    // Columns (a_i, 1) for the rows of A, (0, 1) for the cap.
    let mut columns = Vec::with_capacity(rows.len());
    let mut lower_norms = Vec::with_capacity(rows.len());
    let mut rhs = Vec::with_capacity(rows.len());
    for &i in &rows {
        if i < m {
            let mut col = rationals((0..d).map(|j| a[(i, j)]))?;
            lower_norms.push(sqrt_below(&squared_norm(&col)));
            col.push(Rational::from_integer(BigInt::from(1)));
            columns.push(col);
            rhs.push(rational(b[i])?);
        } else {
            let mut col = vec![Rational::zero(); d];
            col.push(Rational::from_integer(BigInt::from(1)));
            columns.push(col);
            lower_norms.push(Rational::from_integer(BigInt::from(1)));
            rhs.push(rational(cap)?);
        }
    }
    let mut target = vec![Rational::zero(); d];
    target.push(Rational::from_integer(BigInt::from(1)));
    let finish = |y: &[Rational], residual_term: Rational| {
        let weight = y
            .iter()
            .zip(&lower_norms)
            .fold(Rational::zero(), |s, (yi, l)| s + yi * l);
        if !weight.is_positive() {
            return None;
        }
        let value = y
            .iter()
            .zip(&rhs)
            .fold(residual_term, |s, (yi, bi)| s + yi * bi);
        Some(value / weight)
    };
    if let Some(y) = solve_columns(&columns, &target) {
        if y.iter().all(|v| !v.is_negative()) {
            return finish(&y, Rational::zero());
        }
    }
    // Float multipliers: A'y = e (should be 0); sum y_i a_i x = e'x, so the
    // bound gains max_box(-e'x).
    let bx = bounding_box?;
    let y: Vec<Rational> = rows
        .iter()
        .map(|&i| rational(duals[i]))
        .collect::<Option<_>>()?;
    let mut e = vec![Rational::zero(); d];
    for (yi, col) in y.iter().zip(&columns) {
        for j in 0..d {
            e[j] -= yi * &col[j];
        }
    }
    finish(&y, bx.support_of(&e))
}

/// Item 3 of the module docs: the ball (center, radius) lies in `{A x <= b}`.
pub fn ball_inside(a: &DMatrix<f64>, b: &DVector<f64>, center: &DVector<f64>, radius: f64) -> bool {
    let (m, d) = a.shape();
    let (Some(c), Some(r)) = (rationals(center.iter().copied()), rational(radius)) else {
        return false;
    };
    if r.is_negative() || center.len() != d {
        return false;
    }
    let r2 = &r * &r;
    (0..m).all(|i| {
        let Some(row) = rationals((0..d).map(|j| a[(i, j)])) else {
            return false;
        };
        let Some(bi) = rational(b[i]) else {
            return false;
        };
        let slack = row.iter().zip(&c).fold(bi, |s, (aij, cj)| s - aij * cj);
        !slack.is_negative() && &slack * &slack >= &r2 * squared_norm(&row)
    })
}

/// `x <= y` for a rational and a finite f64.
pub fn at_most(x: &Rational, y: f64) -> bool {
    rational(y).is_some_and(|y| *x <= y)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square() -> (DMatrix<f64>, DVector<f64>) {
        let a = DMatrix::from_row_slice(4, 2, &[1., 0., 0., 1., -1., 0., 0., -1.]);
        (a, DVector::from_vec(vec![2., 2., 0., 0.]))
    }

    #[test]
    fn exact_and_residual_bounds() {
        let (a, b) = square();
        let q = DVector::from_vec(vec![1.0, 1.0]);
        let y = DVector::from_vec(vec![1.0, 1.0, 0.0, 0.0]);
        assert!(at_most(&linear_bound(&a, &b, &q, &y, None).unwrap(), 4.0));
        assert!(!at_most(
            &linear_bound(&a, &b, &q, &y, None).unwrap(),
            3.999
        ));
        // Negative multipliers certify nothing without a box ...
        let bad = DVector::from_vec(vec![1.0, 0.0, 0.0, 0.0]);
        assert!(linear_bound(&a, &b, &q, &bad, None).is_none());
        // ... and with one, the residual (0, 1) is bounded by the box.
        let bx = ExactBox {
            lo: vec![rational(0.0).unwrap(); 2],
            hi: vec![rational(2.0).unwrap(); 2],
        };
        assert!(at_most(
            &linear_bound(&a, &b, &q, &bad, Some(&bx)).unwrap(),
            4.0
        ));
    }

    #[test]
    fn radius_and_ball() {
        let (a, b) = square();
        // Rows 0 and 2 (x <= 2, -x <= 0) with y = 1/2 each: r <= 1.
        let y = DVector::from_vec(vec![0.5, 0.0, 0.5, 0.0, 0.0]);
        let r = radius_bound(&a, &b, 1e6, &y, None).unwrap();
        assert!(at_most(&r, 1.0) && !at_most(&r, 0.999));
        let c = DVector::from_vec(vec![1.0, 1.0]);
        assert!(ball_inside(&a, &b, &c, 1.0));
        assert!(!ball_inside(&a, &b, &c, 1.0 + 1e-15));
        let off = DVector::from_vec(vec![1.0 + 1e-15, 1.0]);
        assert!(!ball_inside(&a, &b, &off, 1.0));
    }
}
