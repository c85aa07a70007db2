//! The multi-parametric QP and its validation.
//!
//! ```text
//! minimize over z   1/2 z'Hz + (f + F theta)'z
//! subject to        G z <= w + S theta        (rows in `equalities` hold with =)
//! parameters        theta in Theta = { theta : theta_A theta <= theta_b }
//! ```
//!
//! The paper (Zou, Lu, Li, eq. 15) writes `min 1/2 U'HU + U'g(x)` s.t.
//! `GU <= b(x)` with `g(x) = F x`, `b(x) = W + E x`. Rows of G that are all
//! zero are classified (see [`RowKind`]) instead of being dropped, so that
//! every index the toolkit reports is a row of the problem the user wrote.

use std::sync::Arc;

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::error::ProblemError;
use crate::lp::{self, LpOutcome};
use crate::tolerances::Tolerances;

/// What a constraint row means for the QP's active-set logic.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[non_exhaustive]
pub enum RowKind {
    /// `g_i'z <= w_i + s_i'theta`: takes part in the active-set logic.
    Inequality,
    /// `g_i'z = w_i + s_i'theta`: always active.
    Equality,
    /// `g_i = 0`, `s_i != 0`: a condition `0 <= w_i + s_i'theta` on the
    /// parameter only; it belongs to the feasible parameter set, never to an
    /// active set.
    ParameterOnly,
    /// `g_i = 0`, `s_i = 0`, `w_i >= 0` (or `= 0` for an equality): always
    /// true, ignored by every algorithm.
    AlwaysTrue,
}

impl RowKind {
    /// True for rows that enter active sets.
    pub fn is_qp_row(self) -> bool {
        matches!(self, RowKind::Inequality | RowKind::Equality)
    }
}

/// Plain data of an mpQP as read from a file, before validation.
/// Field names follow the notation of the crate docs and of mpqp-v1.
#[derive(Debug, Clone, PartialEq)]
pub struct MpqpData {
    pub h: DMatrix<f64>,
    pub f: DVector<f64>,
    pub f_theta: DMatrix<f64>,
    pub g: DMatrix<f64>,
    pub w: DVector<f64>,
    pub s_theta: DMatrix<f64>,
    pub equalities: Vec<usize>,
    pub theta_a: DMatrix<f64>,
    pub theta_b: DVector<f64>,
}

/// A validated multi-parametric QP. Fields are private: every value of this
/// type has consistent shapes, finite entries, a symmetric positive definite
/// H and a nonempty parameter set.
#[derive(Debug, Clone, PartialEq)]
pub struct Mpqp {
    data: MpqpData,
    row_kinds: Vec<RowKind>,
    /// Row norms of G, reused by every feasibility test.
    row_norms: Vec<f64>,
    /// H = L L', the lower factor L found by validation (shared by clones:
    /// at n = 3000 it is 72 MB and 0.6 s of work).
    h_factor: Arc<DMatrix<f64>>,
}

/// A Chebyshev radius at this cap counts as unbounded in the parameter-set
/// summaries of `empc info`, `empc condense`, the paper report and the
/// Python `info()`.
pub const SUMMARY_RADIUS_CAP: f64 = 1e7;

/// How an mpQP's parameter set looks, for `empc info`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParameterSetSummary {
    /// Chebyshev center and radius of Theta (radius capped at `radius_cap`).
    pub center: Vec<f64>,
    pub radius: f64,
    /// False when the radius reached the cap: Theta is (numerically) unbounded.
    pub bounded: bool,
}

impl Mpqp {
    /// Validates the data: shapes, finiteness, symmetry and positive
    /// definiteness of H, indices of `equalities`, zero rows of G, and a
    /// nonempty parameter set.
    pub fn new(data: MpqpData, tol: &Tolerances) -> Result<Self, ProblemError> {
        tol.validate()?;
        // n from H unless f and F agree on another size: then H is the odd
        // one out and the error must name it, not f.
        let n = if data.h.nrows() != data.f.len() && data.f.len() == data.f_theta.nrows() {
            data.f.len()
        } else {
            data.h.nrows()
        };
        let m = data.g.nrows();
        let p = data.theta_a.ncols();
        let q = data.theta_a.nrows();
        if data.h.nrows() == 0 {
            return Err(ProblemError::invalid(
                "H",
                "the QP has no variables (H is 0 x 0)",
            ));
        }
        check_shape("H", &data.h, n, n)?;
        check_len("f", &data.f, n)?;
        check_shape("F", &data.f_theta, n, p)?;
        check_shape("G", &data.g, m, n)?;
        check_len("w", &data.w, m)?;
        check_shape("S", &data.s_theta, m, p)?;
        check_len("theta_b", &data.theta_b, q)?;
        if p == 0 {
            return Err(ProblemError::invalid(
                "theta_A",
                "the problem has no parameters (theta_A has no columns)",
            ));
        }
        check_finite_matrix("H", &data.h)?;
        check_finite_vector("f", &data.f)?;
        check_finite_matrix("F", &data.f_theta)?;
        check_finite_matrix("G", &data.g)?;
        check_finite_vector("w", &data.w)?;
        check_finite_matrix("S", &data.s_theta)?;
        check_finite_matrix("theta_A", &data.theta_a)?;
        check_finite_vector("theta_b", &data.theta_b)?;
        check_symmetric(&data.h, tol)?;
        let h_factor = Arc::new(cholesky_lower(&data.h, tol)?);

        let mut is_equality = vec![false; m];
        for &e in &data.equalities {
            if e >= m {
                return Err(ProblemError::IndexOutOfRange {
                    field: "equalities".into(),
                    index: e,
                    len: m,
                });
            }
            is_equality[e] = true;
        }
        let mut row_kinds = Vec::with_capacity(m);
        let mut row_norms = Vec::with_capacity(m);
        for i in 0..m {
            let g_norm = data.g.row(i).norm();
            let s_norm = data.s_theta.row(i).norm();
            row_norms.push(g_norm);
            let kind = if g_norm > 0.0 {
                if is_equality[i] {
                    RowKind::Equality
                } else {
                    RowKind::Inequality
                }
            } else if s_norm > 0.0 {
                RowKind::ParameterOnly
            } else {
                let w = data.w[i];
                let holds = if is_equality[i] { w == 0.0 } else { w >= 0.0 };
                if !holds {
                    return Err(ProblemError::InfeasibleZeroRow { row: i, w });
                }
                RowKind::AlwaysTrue
            };
            row_kinds.push(kind);
        }
        let mpqp = Self {
            data,
            row_kinds,
            row_norms,
            h_factor,
        };
        if q > 0 {
            let a = mpqp.data.theta_a.clone();
            let b = mpqp.data.theta_b.clone();
            if lp::chebyshev_ball_scaled(&a, &b, 1.0, tol.lp_feasibility).is_none() {
                return Err(ProblemError::EmptyParameterSet {
                    detail: String::new(),
                });
            }
        }
        Ok(mpqp)
    }

    /// Number of decision variables z.
    pub fn n(&self) -> usize {
        self.data.h.nrows()
    }
    /// Number of constraint rows of G (all kinds).
    pub fn m(&self) -> usize {
        self.data.g.nrows()
    }
    /// Number of parameters theta.
    pub fn p(&self) -> usize {
        self.data.theta_a.ncols()
    }
    /// Number of rows of the parameter set.
    pub fn q(&self) -> usize {
        self.data.theta_a.nrows()
    }

    /// H.
    pub fn h(&self) -> &DMatrix<f64> {
        &self.data.h
    }
    /// f.
    pub fn f(&self) -> &DVector<f64> {
        &self.data.f
    }
    /// F (n x p): the gradient's parameter map.
    pub fn f_theta(&self) -> &DMatrix<f64> {
        &self.data.f_theta
    }
    /// G (m x n).
    pub fn g(&self) -> &DMatrix<f64> {
        &self.data.g
    }
    /// w (m).
    pub fn w(&self) -> &DVector<f64> {
        &self.data.w
    }
    /// S (m x p): the right-hand side's parameter map.
    pub fn s_theta(&self) -> &DMatrix<f64> {
        &self.data.s_theta
    }
    /// theta_A (q x p).
    pub fn theta_a(&self) -> &DMatrix<f64> {
        &self.data.theta_a
    }
    /// theta_b (q).
    pub fn theta_b(&self) -> &DVector<f64> {
        &self.data.theta_b
    }
    /// Rows that hold with equality, as given.
    pub fn equalities(&self) -> &[usize] {
        &self.data.equalities
    }
    /// The plain data (for writing files).
    pub fn data(&self) -> &MpqpData {
        &self.data
    }
    /// The classification of row i.
    pub fn row_kind(&self, i: usize) -> RowKind {
        self.row_kinds[i]
    }
    /// All row kinds, in row order.
    pub fn row_kinds(&self) -> &[RowKind] {
        &self.row_kinds
    }
    /// Euclidean norm of row i of G.
    pub fn row_norm(&self, i: usize) -> f64 {
        self.row_norms[i]
    }
    /// Rows that take part in the active-set logic (inequalities and equalities).
    pub fn qp_rows(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.m()).filter(|&i| self.row_kinds[i].is_qp_row())
    }
    /// Rows that hold with equality and have a nonzero G row.
    pub fn equality_rows(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.m()).filter(|&i| self.row_kinds[i] == RowKind::Equality)
    }
    /// Rows that only constrain theta.
    pub fn parameter_only_rows(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.m()).filter(|&i| self.row_kinds[i] == RowKind::ParameterOnly)
    }
    /// Rows ignored because they always hold.
    pub fn always_true_rows(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.m()).filter(|&i| self.row_kinds[i] == RowKind::AlwaysTrue)
    }

    /// Checks a parameter vector's length and finiteness.
    pub fn check_theta(&self, theta: &DVector<f64>) -> Result<(), ProblemError> {
        check_len("theta", theta, self.p())?;
        check_finite_vector("theta", theta)
    }

    /// The gradient `f + F theta`.
    pub fn gradient(&self, theta: &DVector<f64>) -> DVector<f64> {
        &self.data.f + &self.data.f_theta * theta
    }
    /// The right-hand side `w + S theta`.
    pub fn rhs(&self, theta: &DVector<f64>) -> DVector<f64> {
        &self.data.w + &self.data.s_theta * theta
    }
    /// The objective `1/2 z'Hz + (f + F theta)'z`.
    pub fn objective(&self, z: &DVector<f64>, theta: &DVector<f64>) -> f64 {
        0.5 * z.dot(&(&self.data.h * z)) + self.gradient(theta).dot(z)
    }

    /// True when theta satisfies `theta_A theta <= theta_b` within tolerance.
    pub fn in_parameter_set(&self, theta: &DVector<f64>, tol: &Tolerances) -> bool {
        let v = &self.data.theta_a * theta;
        (0..self.q()).all(|i| {
            let scale =
                Tolerances::row_scale(self.data.theta_a.row(i).norm(), self.data.theta_b[i]);
            !tol.is_violated(self.data.theta_b[i] - v[i], scale)
        })
    }

    /// True when QP(theta) has a feasible point (an LP in z). The parameter
    /// set is not consulted: combine with [`Mpqp::in_parameter_set`].
    pub fn is_qp_feasible(&self, theta: &DVector<f64>, tol: &Tolerances) -> bool {
        let b = self.rhs(theta);
        for i in self.parameter_only_rows() {
            if b[i] < -tol.primal_feasibility * Tolerances::row_scale(0.0, self.data.w[i]) {
                return false;
            }
        }
        let rows: Vec<usize> = self.qp_rows().collect();
        if rows.is_empty() {
            return true;
        }
        // Equalities as two inequalities.
        let mut a_rows = Vec::new();
        let mut b_rows = Vec::new();
        for &i in &rows {
            a_rows.push(self.data.g.row(i).into_owned());
            b_rows.push(b[i]);
            if self.row_kinds[i] == RowKind::Equality {
                a_rows.push(-self.data.g.row(i).into_owned());
                b_rows.push(-b[i]);
            }
        }
        let a = DMatrix::from_rows(&a_rows);
        let bv = DVector::from_vec(b_rows);
        let c = DVector::zeros(self.n());
        !matches!(
            lp::minimize(&c, &a, &bv, tol.lp_feasibility),
            LpOutcome::Infeasible
        )
    }

    /// Chebyshev ball of the parameter set, radius capped at `radius_cap`
    /// (the summaries of `empc info` and the reports use
    /// [`SUMMARY_RADIUS_CAP`]).
    pub fn parameter_set_summary(
        &self,
        radius_cap: f64,
        tol: &Tolerances,
    ) -> Option<ParameterSetSummary> {
        let (center, radius) = lp::chebyshev_ball_scaled(
            &self.data.theta_a,
            &self.data.theta_b,
            radius_cap,
            tol.lp_feasibility,
        )?;
        Some(ParameterSetSummary {
            center: center.iter().copied().collect(),
            radius,
            bounded: radius < radius_cap * (1.0 - 1e-9),
        })
    }

    /// The feasible parameter set `{ theta in Theta : QP(theta) feasible }`,
    /// as the Chebyshev ball of its lifted description
    /// `{ (theta, z) : theta_A theta <= theta_b, G z - S theta <= w }`
    /// projected on theta. `None` when no theta of Theta gives a feasible QP.
    pub fn feasible_parameter_summary(
        &self,
        radius_cap: f64,
        tol: &Tolerances,
    ) -> Option<ParameterSetSummary> {
        let (a, b) = self.lifted_feasible_set();
        let (center, radius) = lp::chebyshev_ball_scaled(&a, &b, radius_cap, tol.lp_feasibility)?;
        let p = self.p();
        // The ball lives in (theta, z) space; its radius lower-bounds the
        // parameter-space radius and is zero exactly when the lifted set has no
        // interior (for example with equality rows, which are kept as pairs).
        Some(ParameterSetSummary {
            center: center.iter().take(p).copied().collect(),
            radius,
            bounded: radius < radius_cap * (1.0 - 1e-9),
        })
    }

    /// `{ (theta, z) : theta_A theta <= theta_b, G z - S theta <= w }` as
    /// `A [theta; z] <= b`, equalities as row pairs.
    pub fn lifted_feasible_set(&self) -> (DMatrix<f64>, DVector<f64>) {
        let p = self.p();
        let n = self.n();
        let mut rows: Vec<Vec<f64>> = Vec::new();
        let mut rhs = Vec::new();
        for i in 0..self.q() {
            let mut r = vec![0.0; p + n];
            for j in 0..p {
                r[j] = self.data.theta_a[(i, j)];
            }
            rows.push(r);
            rhs.push(self.data.theta_b[i]);
        }
        for i in 0..self.m() {
            if self.row_kinds[i] == RowKind::AlwaysTrue {
                continue;
            }
            let mut r = vec![0.0; p + n];
            for j in 0..p {
                r[j] = -self.data.s_theta[(i, j)];
            }
            for j in 0..n {
                r[p + j] = self.data.g[(i, j)];
            }
            let equality = self.data.equalities.contains(&i);
            if equality {
                rows.push(r.iter().map(|v| -v).collect());
                rhs.push(-self.data.w[i]);
            }
            rows.push(r);
            rhs.push(self.data.w[i]);
        }
        let a = DMatrix::from_fn(rows.len(), p + n, |i, j| rows[i][j]);
        (a, DVector::from_vec(rhs))
    }

    /// The 2-norm condition number of H (ratio of extreme eigenvalues).
    pub fn condition_number(&self) -> f64 {
        let eig = self.data.h.clone().symmetric_eigenvalues();
        eig.max() / eig.min()
    }
}

fn check_shape(
    field: &str,
    m: &DMatrix<f64>,
    rows: usize,
    cols: usize,
) -> Result<(), ProblemError> {
    if m.nrows() != rows || m.ncols() != cols {
        return Err(ProblemError::DimensionMismatch {
            field: field.into(),
            expected: format!("{rows} x {cols}"),
            got: format!("{} x {}", m.nrows(), m.ncols()),
        });
    }
    Ok(())
}

fn check_len(field: &str, v: &DVector<f64>, len: usize) -> Result<(), ProblemError> {
    if v.len() != len {
        return Err(ProblemError::DimensionMismatch {
            field: field.into(),
            expected: entries(len),
            got: entries(v.len()),
        });
    }
    Ok(())
}

/// `1 entry`, `3 entries`.
pub(crate) fn entries(n: usize) -> String {
    format!("{n} {}", if n == 1 { "entry" } else { "entries" })
}

fn check_finite_matrix(field: &str, m: &DMatrix<f64>) -> Result<(), ProblemError> {
    for i in 0..m.nrows() {
        for j in 0..m.ncols() {
            let v = m[(i, j)];
            if !v.is_finite() {
                return Err(ProblemError::NonFinite {
                    field: field.into(),
                    index: format!("({i}, {j})"),
                    value: v,
                });
            }
        }
    }
    Ok(())
}

fn check_finite_vector(field: &str, v: &DVector<f64>) -> Result<(), ProblemError> {
    for (i, x) in v.iter().enumerate() {
        if !x.is_finite() {
            return Err(ProblemError::NonFinite {
                field: field.into(),
                index: i.to_string(),
                value: *x,
            });
        }
    }
    Ok(())
}

fn check_symmetric(h: &DMatrix<f64>, tol: &Tolerances) -> Result<(), ProblemError> {
    let scale = 1.0_f64.max(h.amax());
    for i in 0..h.nrows() {
        for j in (i + 1)..h.ncols() {
            let d = (h[(i, j)] - h[(j, i)]).abs();
            if d > tol.symmetry * scale {
                return Err(ProblemError::NotSymmetric {
                    row: i,
                    col: j,
                    asymmetry: d,
                });
            }
        }
    }
    Ok(())
}

/// H is positive definite when its Cholesky factorization succeeds with
/// pivots above `definiteness * max(1, max |H_ij|)`.
/// Columns per block of [`cholesky_lower`]: the trailing update then runs
/// as matrix products (nalgebra hands large ones to a cache-blocked kernel).
const CHOLESKY_BLOCK: usize = 128;
/// Columns of the trailing matrix updated by one product: wider products
/// run faster, but each computes a triangle above the diagonal for nothing
/// (measured at n = 3000: 128 / 512 factors in 0.59 s, 64 / 64 in 0.74 s).
const CHOLESKY_UPDATE_WIDTH: usize = 512;

/// The lower Cholesky factor L of H = L L', right-looking and blocked, or
/// the first pivot (Schur complement entry) at or below the threshold. About
/// n^3/3 flops, most of them in the block updates.
fn cholesky_lower(h: &DMatrix<f64>, tol: &Tolerances) -> Result<DMatrix<f64>, ProblemError> {
    let n = h.nrows();
    let threshold = tol.definiteness * 1.0_f64.max(h.amax());
    let mut a = h.clone();
    let mut k = 0;
    while k < n {
        let b = CHOLESKY_BLOCK.min(n - k);
        let end = k + b;
        // 1. The diagonal block, column by column (left-looking inside it),
        //    and the panel below it: L21 = A21 L11^-T, column by column.
        for j in k..end {
            // Column c < j lies before column j in the column-major storage:
            // split there so that the update is a slice axpy (vectorised).
            let (before, after) = a.as_mut_slice().split_at_mut(j * n);
            let col_j = &mut after[j..n];
            for c in k..j {
                let col_c = &before[c * n + j..(c + 1) * n];
                let l_jc = col_c[0];
                if l_jc != 0.0 {
                    for (x, y) in col_j.iter_mut().zip(col_c) {
                        *x -= y * l_jc;
                    }
                }
            }
            let d = col_j[0];
            if d.is_nan() || d <= threshold {
                return Err(ProblemError::NotPositiveDefinite { pivot: j, value: d });
            }
            let d = d.sqrt();
            for x in col_j.iter_mut() {
                *x /= d;
            }
        }
        // 2. The trailing lower triangle: A22 -= L21 L21', one block column
        //    at a time so that the upper triangle is never touched.
        if end < n {
            let l21 = a.view((end, k), (n - end, b)).clone_owned();
            let mut jb = end;
            while jb < n {
                let width = CHOLESKY_UPDATE_WIDTH.min(n - jb);
                let top = l21.rows(jb - end, width).transpose();
                let lower = l21.rows(jb - end, n - jb);
                a.view_mut((jb, jb), (n - jb, width))
                    .gemm(-1.0, &lower, &top, 1.0);
                jb += width;
            }
        }
        k = end;
    }
    for j in 1..n {
        for i in 0..j {
            a[(i, j)] = 0.0;
        }
    }
    Ok(a)
}

/// Up to this size `condition_number_estimate` is the exact ratio of the
/// extreme eigenvalues (a symmetric eigensolver is cheap there).
const EXACT_CONDITION_UP_TO: usize = 200;
/// Largest Lanczos steps of the estimate (each one product with H or one
/// pair of triangular solves); it usually stops far earlier.
const LANCZOS_STEPS: usize = 60;
/// The estimate stops once its largest Ritz value changes by less than this,
/// relative: four digits are more than a condition number is read for, and
/// each step streams the whole matrix (memory-bound at large n).
const LANCZOS_AGREEMENT: f64 = 1e-4;

impl Mpqp {
    /// The 2-norm condition number of H: exact for small H, else estimated
    /// by the Lanczos method, on H for its largest eigenvalue and on H^-1
    /// (two triangular solves with the Cholesky factor per step) for the
    /// smallest: O(n^2) per step after one O(n^3/3) factorization. Ritz
    /// values lie inside the spectrum, so the estimate is a lower bound of
    /// the true value; the extreme ones converge in a few dozen steps.
    /// Returns `(value, exact)`.
    pub fn condition_number_estimate(&self) -> (f64, bool) {
        let h = &self.data.h;
        let n = h.nrows();
        if n <= EXACT_CONDITION_UP_TO {
            return (self.condition_number(), true);
        }
        let l = &self.h_factor;
        let largest = largest_ritz_value(n, |x| Some(h * x));
        let inverse_largest = largest_ritz_value(n, |x| {
            let y = l.solve_lower_triangular(x)?;
            l.tr_solve_lower_triangular(&y)
        });
        match (largest, inverse_largest) {
            (Some(a), Some(b)) => (a * b, false),
            _ => (f64::INFINITY, false),
        }
    }
}

/// The largest Ritz value of a symmetric positive definite operator of size
/// n (Lanczos with full reorthogonalisation), or `None` if `apply` fails or
/// gives a non-finite vector.
fn largest_ritz_value(
    n: usize,
    mut apply: impl FnMut(&DVector<f64>) -> Option<DVector<f64>>,
) -> Option<f64> {
    // A start vector with a component along every eigenvector, almost surely.
    let start = DVector::from_fn(n, |i, _| 1.0 + ((i * 7919) % 101) as f64 / 101.0);
    let mut basis: Vec<DVector<f64>> = vec![start.normalize()];
    let (mut alpha, mut beta) = (Vec::new(), Vec::new());
    let mut ritz = 0.0_f64;
    for step in 0..LANCZOS_STEPS.min(n) {
        let q = &basis[step];
        let mut w = apply(q)?;
        if !w.iter().all(|x| x.is_finite()) {
            return None;
        }
        alpha.push(q.dot(&w));
        // Full reorthogonalisation (twice is enough, Kahan): the Krylov
        // basis of a few dozen vectors stays orthonormal to round-off.
        for _ in 0..2 {
            for v in &basis {
                let c = v.dot(&w);
                w.axpy(-c, v, 1.0);
            }
        }
        let k = alpha.len();
        let t = DMatrix::from_fn(k, k, |i, j| match i.abs_diff(j) {
            0 => alpha[i],
            1 => beta[i.min(j)],
            _ => 0.0,
        });
        let previous = ritz;
        ritz = t.symmetric_eigenvalues().max();
        let norm = w.norm();
        if norm <= f64::EPSILON * ritz.abs() || (ritz - previous).abs() <= LANCZOS_AGREEMENT * ritz
        {
            break;
        }
        beta.push(norm);
        basis.push(w / norm);
    }
    Some(ritz)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use empc_testkit::Rng;

    /// A 2-variable, 1-parameter problem used by several unit tests.
    pub(crate) fn small() -> MpqpData {
        MpqpData {
            h: DMatrix::identity(2, 2),
            f: DVector::zeros(2),
            f_theta: DMatrix::from_row_slice(2, 1, &[1.0, -1.0]),
            g: DMatrix::from_row_slice(3, 2, &[1.0, 0.0, 0.0, 1.0, 0.0, 0.0]),
            w: DVector::from_vec(vec![1.0, 1.0, 2.0]),
            s_theta: DMatrix::from_row_slice(3, 1, &[0.0, 0.0, 1.0]),
            equalities: vec![],
            theta_a: DMatrix::from_row_slice(2, 1, &[1.0, -1.0]),
            theta_b: DVector::from_vec(vec![1.0, 1.0]),
        }
    }

    #[test]
    fn valid_problem_and_row_kinds() {
        let tol = Tolerances::default();
        let qp = Mpqp::new(small(), &tol).unwrap();
        assert_eq!((qp.n(), qp.m(), qp.p(), qp.q()), (2, 3, 1, 2));
        assert_eq!(qp.row_kind(2), RowKind::ParameterOnly);
        assert_eq!(qp.qp_rows().collect::<Vec<_>>(), vec![0, 1]);
        let theta = DVector::from_vec(vec![0.5]);
        assert!(qp.in_parameter_set(&theta, &tol));
        assert!(qp.is_qp_feasible(&theta, &tol));
        assert!(!qp.is_qp_feasible(&DVector::from_vec(vec![-3.0]), &tol));
    }

    #[test]
    fn each_defect_has_its_error() {
        let tol = Tolerances::default();
        let mut d = small();
        d.h = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]);
        assert!(matches!(
            Mpqp::new(d, &tol),
            Err(ProblemError::NotPositiveDefinite { .. })
        ));
        let mut d = small();
        d.h[(0, 1)] = 0.5;
        assert!(matches!(
            Mpqp::new(d, &tol),
            Err(ProblemError::NotSymmetric { .. })
        ));
        let mut d = small();
        d.f[1] = f64::NAN;
        assert!(
            matches!(Mpqp::new(d, &tol), Err(ProblemError::NonFinite { ref field, .. }) if field == "f")
        );
        let mut d = small();
        d.w = DVector::zeros(2);
        assert!(
            matches!(Mpqp::new(d, &tol), Err(ProblemError::DimensionMismatch { ref field, .. }) if field == "w")
        );
        let mut d = small();
        d.theta_b = DVector::from_vec(vec![-1.0, -1.0]);
        assert!(matches!(
            Mpqp::new(d, &tol),
            Err(ProblemError::EmptyParameterSet { .. })
        ));
        let mut d = small();
        d.s_theta[(2, 0)] = 0.0;
        d.w[2] = -1.0;
        assert!(matches!(
            Mpqp::new(d, &tol),
            Err(ProblemError::InfeasibleZeroRow { row: 2, .. })
        ));
        let mut d = small();
        d.equalities = vec![5];
        assert!(matches!(
            Mpqp::new(d, &tol),
            Err(ProblemError::IndexOutOfRange { .. })
        ));
    }

    #[test]
    fn blocked_cholesky_reconstructs_h_and_finds_the_failing_pivot() {
        let tol = Tolerances::default();
        // A seeded SPD matrix larger than two blocks: H = B B' + n I.
        let n = 2 * CHOLESKY_BLOCK + 17;
        // (empc-testkit's generator only: its fixtures are of another build
        // of this crate, so no empc type may cross.)
        let mut rng = empc_testkit::rng(12345);
        let b = DMatrix::from_fn(n, n, |_, _| rng.random_range(-0.5..0.5));
        let h = &b * b.transpose() + DMatrix::identity(n, n) * n as f64;
        let l = cholesky_lower(&h, &tol).unwrap();
        let residual = (&l * l.transpose() - &h).amax();
        assert!(residual < 1e-9 * h.amax(), "{residual}");
        // Make it indefinite after the first block: the pivot found is there.
        let mut bad = h.clone();
        let j = CHOLESKY_BLOCK + 5;
        bad[(j, j)] = -1.0;
        match cholesky_lower(&bad, &tol) {
            Err(ProblemError::NotPositiveDefinite { pivot, .. }) => assert_eq!(pivot, j),
            other => panic!("{other:?}"),
        }
    }

    /// A problem with this H, no constraint rows and one parameter: what
    /// the condition-number tests need.
    fn unconstrained(h: DMatrix<f64>, tol: &Tolerances) -> Mpqp {
        let n = h.nrows();
        let mut d = small();
        d.h = h;
        d.f = DVector::zeros(n);
        d.f_theta = DMatrix::zeros(n, 1);
        d.g = DMatrix::zeros(0, n);
        d.w = DVector::zeros(0);
        d.s_theta = DMatrix::zeros(0, 1);
        Mpqp::new(d, tol).unwrap()
    }

    #[test]
    fn condition_estimate_is_close_to_the_eigenvalue_ratio() {
        let tol = Tolerances::default();
        let n = EXACT_CONDITION_UP_TO + 30;
        // Diagonal H with known extreme eigenvalues 0.5 and 400.
        let qp = unconstrained(
            DMatrix::from_fn(n, n, |i, j| {
                if i == j {
                    0.5 + 399.5 * i as f64 / (n - 1) as f64
                } else {
                    0.0
                }
            }),
            &tol,
        );
        let (estimate, exact) = qp.condition_number_estimate();
        assert!(!exact);
        assert!(
            estimate <= 800.0 * (1.0 + 1e-9) && estimate > 700.0,
            "{estimate}"
        );
    }

    #[test]
    fn condition_estimate_finds_a_badly_conditioned_h() {
        // A rotated H with eigenvalues 1 .. 1e9 (geometric): the estimate
        // must stay a lower bound and come close, since the explorer rejects
        // cond(H) > 1e10 on it.
        let tol = Tolerances::default();
        let n = EXACT_CONDITION_UP_TO + 40;
        let q = DMatrix::from_fn(n, n, |i, j| ((i * 31 + j * 17) % 97) as f64 - 48.0)
            .qr()
            .q();
        let d = DMatrix::from_fn(n, n, |i, j| {
            if i == j {
                1e9_f64.powf(i as f64 / (n - 1) as f64)
            } else {
                0.0
            }
        });
        let h = &q * d * q.transpose();
        let qp = unconstrained((&h + h.transpose()) * 0.5, &tol);
        let (estimate, exact) = qp.condition_number_estimate();
        assert!(!exact);
        let truth = qp.condition_number();
        assert!(
            estimate <= truth * (1.0 + 1e-6) && estimate >= 0.9 * truth,
            "estimate {estimate:e}, exact {truth:e}"
        );
    }

    #[test]
    fn a_small_h_in_a_larger_problem_is_blamed_on_h() {
        let tol = Tolerances::default();
        let mut d = small();
        d.h = DMatrix::identity(1, 1);
        assert!(
            matches!(Mpqp::new(d, &tol), Err(ProblemError::DimensionMismatch { ref field, .. }) if field == "H")
        );
    }

    #[test]
    fn always_true_zero_row_is_kept_but_ignored() {
        let tol = Tolerances::default();
        let mut d = small();
        d.s_theta[(2, 0)] = 0.0;
        let qp = Mpqp::new(d, &tol).unwrap();
        assert_eq!(qp.row_kind(2), RowKind::AlwaysTrue);
        assert_eq!(qp.always_true_rows().collect::<Vec<_>>(), vec![2]);
    }
}
