//! The judge's own KKT algebra: the affine law of an active set and the KKT
//! residuals of a candidate, written apart from `empc::kkt` so that a bug
//! in the producer's algebra cannot pass its own test.
//!
//! ## The law of an active set
//!
//! For an active set A (rows of G held with equality) the KKT system of
//! QP(theta) (notation of the `empc` crate docs)
//!
//! ```text
//! [ H    G_A' ] [ z        ]   [ -(f + F theta)  ]
//! [ G_A  0    ] [ lambda_A ] = [ w_A + S_A theta ]
//! ```
//!
//! is affine in theta, so its solution is `z = K theta + k`,
//! `lambda_A = L theta + l` (Bemporad et al. 2002). The producer eliminates
//! z with a Cholesky factor of H and solves the Schur complement
//! `G_A H^-1 G_A'`; the judge instead factors the whole KKT matrix with a
//! dense full-pivoting LU, after equilibration: variables are scaled by
//! `D = diag(H_jj)^(-1/2)` (so the scaled Hessian has a unit diagonal) and
//! each active row by the inverse norm of its scaled row (`E`), i.e. it
//! solves
//!
//! ```text
//! [ D H D    D G_A' E ] [ D^-1 z         ]   [ -D (f + F theta)      ]
//! [ E G_A D  0        ] [ E^-1 lambda_A  ] = [ E (w_A + S_A theta)   ]
//! ```
//!
//! with one step of iterative refinement, for the p + 1 right-hand sides
//! (the columns of F and f, S_A and w_A) at once. Rows scaled by 1e6 or
//! variables by 1e3 then give the same law, to rounding, as the unscaled
//! problem. The active rows are linearly independent (LICQ) when the
//! smallest singular value of the scaled rows `E G_A D` satisfies
//! `sigma_min^2 > linear_independence * sigma_max^2`; otherwise there is no
//! unique law ([`SingularKkt`]).
//!
//! ## Residuals relative to the data's own scale
//!
//! Every residual is a violation divided by the magnitude of the terms that
//! produce it, so that it does not change when a row, a variable or the
//! parameter is rescaled (module table in docs/verify.md, "Tolerances"):
//!
//! - stationarity: `max_j d_j |H z + f + F theta + G_A' lambda|_j` over
//!   `max_j d_j ((|H| |z|)_j + |f_j| + (|F| |theta|)_j + (|G_A'|
//!   |lambda|)_j)`, normwise in the equilibrated variables (`d_j =
//!   H_jj^(-1/2)`), so that a variable whose terms all vanish does not turn
//!   rounding into a large ratio;
//! - primal feasibility, per row i: the violation of `g_i'z <= w_i +
//!   s_i'theta` (both ways for an equality row) over the row's terms
//!   ([`row_terms`]: `|g_i D|_1 |D^-1 z|_inf + |w_i| + |s_i|'|theta|`);
//! - dual sign, per active inequality row i: a negative multiplier's share
//!   of the stationarity terms, `max_j |g_ij lambda_i| d_j / max_j
//!   scale_j d_j` in the equilibrated variables ([`multiplier_share`]);
//! - complementarity, per active inequality row: the smaller of its scaled
//!   slack (as in primal feasibility) and its multiplier's share (as in the
//!   dual sign): it is zero when either member of the pair is.
//!
//! A denominator is never below `SCALE_FLOOR` times the largest
//! denominator of its kind, which keeps a component whose terms all vanish
//! from turning rounding noise into a large ratio.

use empc::kkt::AffineLaw;
use empc::{ActiveSet, Mpqp, RowKind, Tolerances};
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Smallest denominator of a residual, relative to the largest one of its
/// kind (module docs). Near the square root of machine precision squared:
/// a component 1e12 times smaller than the largest is measured against it.
pub const SCALE_FLOOR: f64 = 1e-12;

/// The absolute part of the stationarity scale, relative to the size of
/// the gradient over the parameter set ([`gradient_size`]): where a path
/// passes through a point with z = 0 and f + F theta = 0, every term
/// vanishes and rounding of 1e-17 would otherwise be a ratio near 1.
pub const GRADIENT_FLOOR: f64 = 1e-6;

/// `max_j d_j (|f_j| + sum_c |F_jc| t)` with t the largest distance
/// `|theta_b_k| / |theta_A_k|` of a row of Theta from the origin: the size
/// of the gradient f + F theta over the parameter set, in equilibrated
/// variables.
pub fn gradient_size(qp: &Mpqp, d: &DVector<f64>) -> f64 {
    let (ta, tb) = (qp.theta_a(), qp.theta_b());
    let t = (0..ta.nrows())
        .filter_map(|k| {
            let norm = ta.row(k).norm();
            (norm > 0.0).then(|| tb[k].abs() / norm)
        })
        .filter(|x| x.is_finite())
        .fold(0.0_f64, f64::max);
    (0..qp.n())
        .map(|j| d[j] * (qp.f()[j].abs() + qp.f_theta().row(j).abs().sum() * t))
        .fold(0.0_f64, f64::max)
}

/// The active rows are linearly dependent (LICQ fails): no unique law.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("KKT matrix singular for active set {active_set}: the active rows are linearly dependent")]
pub struct SingularKkt {
    pub active_set: ActiveSet,
}

/// The equilibrated Hessian, computed once per problem and shared by the
/// KKT systems of every active set: `D = diag(H_jj)^(-1/2)` and `D H D`.
#[derive(Debug, Clone)]
pub struct HessianFactor {
    /// The diagonal of D.
    d: DVector<f64>,
    /// D H D (unit diagonal).
    h_scaled: DMatrix<f64>,
}

impl HessianFactor {
    /// Builds the scaling from H (positive definite by `Mpqp::new`, so
    /// every diagonal entry is positive).
    pub fn new(qp: &Mpqp) -> Self {
        let h = qp.h();
        let d = DVector::from_fn(qp.n(), |j, _| {
            let hjj = h[(j, j)];
            if hjj > 0.0 {
                1.0 / hjj.sqrt()
            } else {
                1.0
            }
        });
        let h_scaled = DMatrix::from_fn(qp.n(), qp.n(), |i, j| d[i] * h[(i, j)] * d[j]);
        Self { d, h_scaled }
    }

    /// The variable scaling D (diagonal).
    pub fn variable_scaling(&self) -> &DVector<f64> {
        &self.d
    }
}

/// The affine law of an active set from the equilibrated KKT system
/// (module docs), or [`SingularKkt`] when its rows are linearly dependent.
pub fn affine_law(
    qp: &Mpqp,
    hf: &HessianFactor,
    active: &ActiveSet,
    tol: &Tolerances,
) -> Result<AffineLaw, SingularKkt> {
    let n = qp.n();
    let p = qp.p();
    let rows = active.rows();
    let k = rows.len();
    let singular = || SingularKkt {
        active_set: active.clone(),
    };
    if rows.iter().any(|&r| r >= qp.m()) || k > n {
        return Err(singular());
    }
    let d = &hf.d;
    // 1. Scaled active rows E G_A D with unit norms.
    let mut g_scaled = DMatrix::from_fn(k, n, |i, j| qp.g()[(rows[i], j)] * d[j]);
    let mut e = DVector::zeros(k);
    for i in 0..k {
        let norm = g_scaled.row(i).norm();
        if !(norm > 0.0 && norm.is_finite()) {
            return Err(singular());
        }
        e[i] = 1.0 / norm;
        g_scaled.row_mut(i).scale_mut(e[i]);
    }
    // 2. LICQ on the unit rows.
    if k > 0 {
        let sv = g_scaled.clone().svd(false, false).singular_values;
        let (lo, hi) = sv.iter().fold((f64::INFINITY, 0.0_f64), |(lo, hi), &s| {
            (lo.min(s), hi.max(s))
        });
        if (lo * lo).partial_cmp(&(tol.linear_independence * hi * hi))
            != Some(std::cmp::Ordering::Greater)
        {
            return Err(singular());
        }
    }
    // 3. The equilibrated KKT matrix and its p + 1 right-hand sides.
    let size = n + k;
    let mut kkt = DMatrix::zeros(size, size);
    kkt.view_mut((0, 0), (n, n)).copy_from(&hf.h_scaled);
    for i in 0..k {
        for j in 0..n {
            kkt[(n + i, j)] = g_scaled[(i, j)];
            kkt[(j, n + i)] = g_scaled[(i, j)];
        }
    }
    let mut rhs = DMatrix::zeros(size, p + 1);
    for j in 0..n {
        for c in 0..p {
            rhs[(j, c)] = -d[j] * qp.f_theta()[(j, c)];
        }
        rhs[(j, p)] = -d[j] * qp.f()[j];
    }
    for i in 0..k {
        for c in 0..p {
            rhs[(n + i, c)] = e[i] * qp.s_theta()[(rows[i], c)];
        }
        rhs[(n + i, p)] = e[i] * qp.w()[rows[i]];
    }
    // 4. Full-pivoting LU and one step of iterative refinement.
    let lu = kkt.clone().full_piv_lu();
    let mut x = lu.solve(&rhs).ok_or_else(singular)?;
    let residual = &rhs - &kkt * &x;
    if let Some(dx) = lu.solve(&residual) {
        x += dx;
    }
    if !x.iter().all(|v| v.is_finite()) {
        return Err(singular());
    }
    // 5. Undo the scaling: z = D z_hat, lambda = E mu.
    let gain = DMatrix::from_fn(n, p, |j, c| d[j] * x[(j, c)]);
    let offset = DVector::from_fn(n, |j, _| d[j] * x[(j, p)]);
    let dual_gain = DMatrix::from_fn(k, p, |i, c| e[i] * x[(n + i, c)]);
    let dual_offset = DVector::from_fn(k, |i, _| e[i] * x[(n + i, p)]);
    Ok(AffineLaw {
        gain,
        offset,
        dual_gain,
        dual_offset,
    })
}

/// Scale-relative KKT residuals of a candidate (module docs); each is zero
/// for an exact optimum and dimensionless.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct KktResiduals {
    pub stationarity: f64,
    pub primal: f64,
    pub dual: f64,
    pub complementarity: f64,
}

impl KktResiduals {
    /// The largest of the four; NaN when any is NaN.
    pub fn max(&self) -> f64 {
        [
            self.stationarity,
            self.primal,
            self.dual,
            self.complementarity,
        ]
        .into_iter()
        .fold(0.0_f64, |a, b| {
            if a.is_nan() || b.is_nan() {
                f64::NAN
            } else {
                a.max(b)
            }
        })
    }

    /// Every residual infinite (a candidate of the wrong shape).
    pub fn infinite() -> Self {
        Self {
            stationarity: f64::INFINITY,
            primal: f64::INFINITY,
            dual: f64::INFINITY,
            complementarity: f64::INFINITY,
        }
    }
}

/// `f + F theta`.
pub fn gradient(qp: &Mpqp, theta: &DVector<f64>) -> DVector<f64> {
    qp.f() + qp.f_theta() * theta
}

/// `w + S theta`.
pub fn rhs(qp: &Mpqp, theta: &DVector<f64>) -> DVector<f64> {
    qp.w() + qp.s_theta() * theta
}

/// `1/2 z'Hz + (f + F theta)'z`.
pub fn objective(qp: &Mpqp, z: &DVector<f64>, theta: &DVector<f64>) -> f64 {
    0.5 * z.dot(&(qp.h() * z)) + gradient(qp, theta).dot(z)
}

/// The magnitude of the terms of row i's constraint at (z, theta):
/// `sum_j |g_ij| d_j |z_hat|_inf + |w_i| + |s_i|'|theta|`, with `z_hat =
/// D^-1 z` the equilibrated variables ([`HessianFactor`]). The z part is
/// measured with the size of the whole iterate, not of the row's own
/// entries: a bound `-z_j <= 0` would otherwise measure its slack `z_j`
/// against itself, a ratio of 1 however close to the bound z_j is.
pub fn row_terms(qp: &Mpqp, i: usize, z: &DVector<f64>, theta: &DVector<f64>) -> f64 {
    RowTerms::new(qp, z).of(qp, i, theta)
}

/// [`row_terms`] of every row, sharing the equilibration and `z_hat`.
pub fn all_row_terms(qp: &Mpqp, z: &DVector<f64>, theta: &DVector<f64>) -> Vec<f64> {
    let terms = RowTerms::new(qp, z);
    (0..qp.m()).map(|i| terms.of(qp, i, theta)).collect()
}

/// What the rows' terms share: the equilibration `d` and `|z_hat|_inf`.
struct RowTerms {
    d: Vec<f64>,
    z_hat: f64,
}

impl RowTerms {
    fn new(qp: &Mpqp, z: &DVector<f64>) -> Self {
        let d: Vec<f64> = (0..qp.n())
            .map(|j| {
                let hjj = qp.h()[(j, j)];
                if hjj > 0.0 {
                    1.0 / hjj.sqrt()
                } else {
                    1.0
                }
            })
            .collect();
        let z_hat = (0..qp.n())
            .map(|j| z[j].abs() / d[j])
            .fold(0.0_f64, f64::max);
        RowTerms { d, z_hat }
    }

    fn of(&self, qp: &Mpqp, i: usize, theta: &DVector<f64>) -> f64 {
        let g = qp.g().row(i);
        let s = qp.s_theta().row(i);
        (0..qp.n()).map(|j| g[j].abs() * self.d[j]).sum::<f64>() * self.z_hat
            + qp.w()[i].abs()
            + s.iter()
                .zip(theta.iter())
                .map(|(a, b)| (a * b).abs())
                .sum::<f64>()
    }
}

/// `violation / max(scale, floor)`, zero when both vanish.
fn ratio(violation: f64, scale: f64, floor: f64) -> f64 {
    let den = scale.max(floor);
    if violation == 0.0 {
        0.0
    } else if den > 0.0 {
        violation / den
    } else {
        f64::INFINITY
    }
}

/// The KKT residuals of z with multipliers `lambda` for the rows of
/// `active` (ordered like the set) at theta (module docs). Shapes must fit
/// (`z`: n, `lambda`: |A|, rows < m).
pub fn kkt_residuals(
    qp: &Mpqp,
    theta: &DVector<f64>,
    z: &DVector<f64>,
    active: &ActiveSet,
    lambda: &DVector<f64>,
) -> KktResiduals {
    kkt_residuals_floored(qp, theta, z, active, lambda, 0.0)
}

/// The largest stationarity term `d_j terms_j` of a point (in
/// equilibrated variables, as the stationarity residual measures them).
pub fn gradient_terms(
    qp: &Mpqp,
    theta: &DVector<f64>,
    z: &DVector<f64>,
    active: &ActiveSet,
    lambda: &DVector<f64>,
) -> f64 {
    let scale = stationarity_terms(qp, theta, z, active, lambda);
    let d = HessianFactor::new(qp).d;
    (0..qp.n()).map(|j| scale[j] * d[j]).fold(0.0_f64, f64::max)
}

/// [`kkt_residuals`] with the stationarity scale at least `floor` (in
/// equilibrated variables): a point of a homotopy path is measured against
/// [`GRADIENT_FLOOR`] times the path's largest terms too. PPOPT's family
/// has f = 0 and F = 0, so z = 0 is optimal wherever no row is active;
/// reached after steps where |z| was 55, z is 1e-15 there, which against
/// the point's own terms (also 1e-15) was a stationarity residual of 0.35
/// (eight false alarms on a generated x8-t4-m20 problem, seed 22).
pub fn kkt_residuals_floored(
    qp: &Mpqp,
    theta: &DVector<f64>,
    z: &DVector<f64>,
    active: &ActiveSet,
    lambda: &DVector<f64>,
    floor: f64,
) -> KktResiduals {
    let n = qp.n();
    let rows = active.rows();
    // Stationarity, per variable.
    let mut stat = qp.h() * z + gradient(qp, theta);
    for (k, &row) in rows.iter().enumerate() {
        for j in 0..n {
            stat[j] += qp.g()[(row, j)] * lambda[k];
        }
    }
    // Normwise in the equilibrated variables: a variable whose terms all
    // vanish must not turn rounding into a large ratio.
    let scale = stationarity_terms(qp, theta, z, active, lambda);
    let d = HessianFactor::new(qp).d;
    let largest = (0..n)
        .map(|j| scale[j] * d[j])
        .fold(0.0_f64, f64::max)
        .max(GRADIENT_FLOOR * gradient_size(qp, &d))
        .max(floor);
    let stationarity = ratio(
        (0..n).map(|j| stat[j].abs() * d[j]).fold(0.0_f64, nan_max),
        largest,
        0.0,
    );
    // Primal feasibility, per row.
    let b = rhs(qp, theta);
    let gz = qp.g() * z;
    let terms = all_row_terms(qp, z, theta);
    let row_floor = SCALE_FLOOR * terms.iter().copied().fold(0.0, f64::max);
    let scaled_slack = |i: usize| -> f64 { ratio((b[i] - gz[i]).abs(), terms[i], row_floor) };
    let mut primal = 0.0_f64;
    for i in 0..qp.m() {
        let slack = b[i] - gz[i];
        let violation = match qp.row_kind(i) {
            RowKind::Equality => slack.abs(),
            RowKind::AlwaysTrue => 0.0,
            _ => (-slack).max(0.0),
        };
        primal = nan_max(primal, ratio(violation, terms[i], row_floor));
    }
    // Dual sign and complementarity, per active inequality row.
    let share = |row: usize, multiplier: f64| multiplier_share(qp, row, multiplier, &scale);
    let mut dual = 0.0_f64;
    let mut complementarity = 0.0_f64;
    for (k, &row) in rows.iter().enumerate() {
        if qp.row_kind(row) == RowKind::Equality {
            continue;
        }
        if lambda[k] < 0.0 || lambda[k].is_nan() {
            dual = nan_max(dual, share(row, lambda[k]));
        }
        let pair = scaled_slack(row).min(share(row, lambda[k]));
        complementarity = nan_max(
            complementarity,
            if lambda[k].is_nan() { f64::NAN } else { pair },
        );
    }
    KktResiduals {
        stationarity,
        primal,
        dual,
        complementarity,
    }
}

/// The magnitude of the stationarity terms of each variable j:
/// `(|H| |z|)_j + |f_j| + (|F| |theta|)_j + (|G_A'| |lambda|)_j`.
pub fn stationarity_terms(
    qp: &Mpqp,
    theta: &DVector<f64>,
    z: &DVector<f64>,
    active: &ActiveSet,
    lambda: &DVector<f64>,
) -> DVector<f64> {
    let n = qp.n();
    let mut scale = DVector::from_fn(n, |j, _| {
        let h_terms: f64 = (0..n).map(|c| (qp.h()[(j, c)] * z[c]).abs()).sum();
        let f_terms: f64 = (0..qp.p())
            .map(|c| (qp.f_theta()[(j, c)] * theta[c]).abs())
            .sum();
        h_terms + qp.f()[j].abs() + f_terms
    });
    for (k, &row) in active.rows().iter().enumerate() {
        for j in 0..n {
            scale[j] += (qp.g()[(row, j)] * lambda[k]).abs();
        }
    }
    scale
}

/// The share of a multiplier's force in the stationarity terms: the
/// largest `|g_row,j multiplier| d_j` over the largest `terms_j d_j`, with
/// `d_j = H_jj^(-1/2)` the variable scaling of [`HessianFactor`]. Measured
/// against the whole gradient (in equilibrated variables, so that a rescaled
/// variable changes nothing), not per variable: a negligible multiplier on
/// a variable whose other terms happen to vanish must stay negligible.
pub fn multiplier_share(qp: &Mpqp, row: usize, multiplier: f64, terms: &DVector<f64>) -> f64 {
    let d = |j: usize| {
        let hjj = qp.h()[(j, j)];
        if hjj > 0.0 {
            1.0 / hjj.sqrt()
        } else {
            1.0
        }
    };
    let scale = (0..qp.n()).map(|j| terms[j] * d(j)).fold(0.0_f64, f64::max);
    let force = (0..qp.n())
        .map(|j| (qp.g()[(row, j)] * multiplier).abs() * d(j))
        .fold(0.0_f64, nan_max);
    ratio(force, scale, 0.0)
}

/// `max` that keeps NaN (nalgebra's and f64's `max` drop it).
pub fn nan_max(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.max(b)
    }
}

/// Multipliers for every row of G (zero off the active set) from the
/// active-set-ordered vector.
pub fn full_multipliers(m: usize, active: &ActiveSet, lambda: &DVector<f64>) -> DVector<f64> {
    let mut full = DVector::zeros(m);
    for (k, &row) in active.rows().iter().enumerate() {
        full[row] = lambda[k];
    }
    full
}

#[cfg(test)]
mod tests {
    use super::*;
    use empc::MpqpData;

    /// min 1/2 z'Hz + (f + F theta)'z s.t. z1 <= 1 + theta, z1 + z2 <= 2,
    /// -z2 <= 1, theta in [-3, 3]; scaled copies by row factor `r` and
    /// variable factor `v` (z = v z').
    fn qp(r: f64, v: f64) -> Mpqp {
        let data = MpqpData {
            h: DMatrix::from_row_slice(2, 2, &[2.0 * v * v, 0.5 * v * v, 0.5 * v * v, 1.0 * v * v]),
            f: DVector::from_vec(vec![-v, -2.0 * v]),
            f_theta: DMatrix::from_row_slice(2, 1, &[-v, 0.5 * v]),
            g: DMatrix::from_row_slice(3, 2, &[r * v, 0.0, v, v, 0.0, -r * v]),
            w: DVector::from_vec(vec![r, 2.0, r]),
            s_theta: DMatrix::from_row_slice(3, 1, &[r, 0.0, 0.0]),
            equalities: vec![],
            theta_a: DMatrix::from_row_slice(2, 1, &[1.0, -1.0]),
            theta_b: DVector::from_vec(vec![3.0, 3.0]),
        };
        Mpqp::new(data, &Tolerances::default()).unwrap()
    }

    #[test]
    fn law_matches_producer_and_satisfies_kkt() {
        let tol = Tolerances::default();
        let q = qp(1.0, 1.0);
        let hf = HessianFactor::new(&q);
        let producer_hf = empc::kkt::HessianFactor::new(&q);
        for rows in [vec![], vec![0], vec![1], vec![0, 1], vec![1, 2]] {
            let a = ActiveSet::from_rows(rows);
            let law = affine_law(&q, &hf, &a, &tol).unwrap();
            let other = empc::kkt::affine_law(&q, &producer_hf, &a, &tol).unwrap();
            assert!((&law.gain - &other.gain).amax() < 1e-12, "{a}");
            assert!(
                (&law.dual_offset - &other.dual_offset).amax() < 1e-12,
                "{a}"
            );
            let theta = DVector::from_vec(vec![0.7]);
            let z = law.primal(&theta);
            let lambda = law.dual(&theta);
            let r = kkt_residuals(&q, &theta, &z, &a, &lambda);
            // Stationarity holds for every set; only the optimal one is
            // also primal and dual feasible.
            assert!(r.stationarity < 1e-14, "{a}: {r:?}");
        }
    }

    #[test]
    fn scaled_copies_give_the_same_law_and_residuals() {
        let tol = Tolerances::default();
        let a = ActiveSet::from_rows([0, 1]);
        let base = qp(1.0, 1.0);
        let law = affine_law(&base, &HessianFactor::new(&base), &a, &tol).unwrap();
        let theta = DVector::from_vec(vec![-0.4]);
        let base_res = kkt_residuals(&base, &theta, &law.primal(&theta), &a, &law.dual(&theta));
        for (r, v) in [
            (1e6, 1.0),
            (1e-6, 1.0),
            (1.0, 1e3),
            (1e6, 1e-3),
            (1e-6, 1e3),
        ] {
            let q = qp(r, v);
            let scaled = affine_law(&q, &HessianFactor::new(&q), &a, &tol).unwrap();
            // z = v z', lambda_0 = lambda_0' / r.
            let z = scaled.primal(&theta) * v;
            assert!((&z - law.primal(&theta)).amax() < 1e-12, "r {r}, v {v}");
            let l = scaled.dual(&theta);
            assert!((l[0] * r - law.dual(&theta)[0]).abs() < 1e-9 * (1.0 + l[0].abs() * r));
            // The residuals do not see the scaling (row 0's multiplier is
            // negative at this theta: the dual residual is not zero).
            let res = kkt_residuals(&q, &theta, &scaled.primal(&theta), &a, &l);
            assert!(res.stationarity < 1e-13 && res.primal < 1e-13, "{res:?}");
            assert!(
                (res.dual - base_res.dual).abs() < 1e-9,
                "r {r}, v {v}: {res:?}"
            );
            assert!(base_res.dual > 0.1);
            // A wrong z of relative size 1e-4 fails at every scale.
            let bad = scaled.primal(&theta) * (1.0 + 1e-4);
            let res = kkt_residuals(&q, &theta, &bad, &a, &l);
            assert!(res.max() > 1e-6, "r {r}, v {v}: {res:?}");
        }
    }

    #[test]
    fn negative_multiplier_and_violation_are_measured() {
        let q = qp(1.0, 1.0);
        let theta = DVector::from_vec(vec![0.0]);
        // z = (0, 0): row 0 slack 1, a claimed multiplier -1 on row 0.
        let z = DVector::zeros(2);
        let a = ActiveSet::from_rows([0]);
        let r = kkt_residuals(&q, &theta, &z, &a, &DVector::from_vec(vec![-1.0]));
        assert!(r.dual > 0.1, "{r:?}");
        assert!(r.complementarity > 0.1, "{r:?}");
        // z1 = 2 violates row 0 (z1 <= 1) by 1 of terms 2 + 1.
        let z = DVector::from_vec(vec![2.0, 0.0]);
        let r = kkt_residuals(&q, &theta, &z, &ActiveSet::empty(), &DVector::zeros(0));
        assert!((r.primal - 1.0 / 3.0).abs() < 1e-12, "{r:?}");
    }

    #[test]
    fn dependent_rows_are_singular() {
        let tol = Tolerances::default();
        let data = MpqpData {
            h: DMatrix::identity(2, 2),
            f: DVector::zeros(2),
            f_theta: DMatrix::zeros(2, 1),
            g: DMatrix::from_row_slice(3, 2, &[1.0, 0.0, 2.0, 0.0, 0.0, 1.0]),
            w: DVector::from_vec(vec![1.0, 2.0, 1.0]),
            s_theta: DMatrix::zeros(3, 1),
            equalities: vec![],
            theta_a: DMatrix::from_row_slice(2, 1, &[1.0, -1.0]),
            theta_b: DVector::from_vec(vec![1.0, 1.0]),
        };
        let q = Mpqp::new(data, &tol).unwrap();
        let hf = HessianFactor::new(&q);
        let err = affine_law(&q, &hf, &ActiveSet::from_rows([0, 1]), &tol).unwrap_err();
        assert_eq!(err.active_set, ActiveSet::from_rows([0, 1]));
        assert!(affine_law(&q, &hf, &ActiveSet::from_rows([0, 2]), &tol).is_ok());
        assert!(affine_law(&q, &hf, &ActiveSet::from_rows([0, 1, 2]), &tol).is_err());
    }
}
