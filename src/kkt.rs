//! KKT algebra for a fixed active set.
//!
//! For an active set A (rows of G held with equality) the KKT system
//!
//! ```text
//! [ H    G_A' ] [ z      ]   [ -(f + F theta)  ]
//! [ G_A  0    ] [ lambda ] = [ w_A + S_A theta ]
//! ```
//!
//! is affine in theta, so its solution is an affine law
//! `z = K theta + k`, `lambda_A = L theta + l` (Bemporad et al. 2002). With
//! `M = G_A H^-1 G_A'`: `L = -M^-1 (S_A + G_A H^-1 F)`,
//! `l = -M^-1 (w_A + G_A H^-1 f)`, `K = -H^-1 (F + G_A' L)`,
//! `k = -H^-1 (f + G_A' l)`. M is invertible exactly when the active rows are
//! linearly independent (LICQ).

use nalgebra::{Cholesky, DMatrix, DVector, Dyn};
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::active_set::ActiveSet;
use crate::mpqp::{Mpqp, RowKind};
use crate::tolerances::Tolerances;

/// The active rows are linearly dependent (LICQ fails), so the KKT matrix is
/// singular.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("KKT matrix singular for active set {active_set}: the active rows are linearly dependent")]
pub struct SingularKkt {
    pub active_set: ActiveSet,
}

/// The affine law of an active set: `z = K theta + k`, `lambda_A = L theta + l`
/// with lambda ordered like the active set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AffineLaw {
    /// K (n x p).
    #[serde(with = "crate::serde_rows::matrix")]
    pub gain: DMatrix<f64>,
    /// k (n).
    #[serde(with = "crate::serde_rows::vector")]
    pub offset: DVector<f64>,
    /// L (|A| x p).
    #[serde(with = "crate::serde_rows::matrix")]
    pub dual_gain: DMatrix<f64>,
    /// l (|A|).
    #[serde(with = "crate::serde_rows::vector")]
    pub dual_offset: DVector<f64>,
}

impl AffineLaw {
    /// z at theta.
    pub fn primal(&self, theta: &DVector<f64>) -> DVector<f64> {
        &self.gain * theta + &self.offset
    }
    /// lambda_A at theta.
    pub fn dual(&self, theta: &DVector<f64>) -> DVector<f64> {
        &self.dual_gain * theta + &self.dual_offset
    }
}

/// The Cholesky factor of H, computed once per problem and shared by every
/// active set's law.
#[derive(Debug, Clone)]
pub struct HessianFactor {
    chol: Cholesky<f64, Dyn>,
}

impl HessianFactor {
    /// Factors H (validated positive definite by `Mpqp::new`).
    pub fn new(qp: &Mpqp) -> Self {
        let chol = Cholesky::new(qp.h().clone()).expect("Mpqp::new checked H positive definite");
        Self { chol }
    }

    /// `H^-1 X`.
    pub fn solve(&self, x: &DMatrix<f64>) -> DMatrix<f64> {
        self.chol.solve(x)
    }

    /// `H^-1 x`.
    pub fn solve_vec(&self, x: &DVector<f64>) -> DVector<f64> {
        self.chol.solve(x)
    }
}

/// The rows of G (and matching rows of w, S) of an active set.
pub fn active_rows(qp: &Mpqp, active: &ActiveSet) -> (DMatrix<f64>, DVector<f64>, DMatrix<f64>) {
    let rows = active.rows();
    let ga = DMatrix::from_fn(rows.len(), qp.n(), |i, j| qp.g()[(rows[i], j)]);
    let wa = DVector::from_fn(rows.len(), |i, _| qp.w()[rows[i]]);
    let sa = DMatrix::from_fn(rows.len(), qp.p(), |i, j| qp.s_theta()[(rows[i], j)]);
    (ga, wa, sa)
}

/// The affine law of an active set, or `SingularKkt` when its rows are
/// linearly dependent. `tol.linear_independence` decides singularity of M
/// relative to its largest diagonal entry.
pub fn affine_law(
    qp: &Mpqp,
    hf: &HessianFactor,
    active: &ActiveSet,
    tol: &Tolerances,
) -> Result<AffineLaw, SingularKkt> {
    law_and_factor(qp, hf, active, tol).map(|(law, _)| law)
}

/// The Schur complement's factor and `H^-1 G_A'`, kept for refinement.
struct SchurFactor {
    chol: Cholesky<f64, Dyn>,
    hinv_gat: DMatrix<f64>,
}

/// An affine law and its rounding error: `high + low` is the law to about
/// twice the working precision where cond(KKT) eps is small.
#[derive(Debug, Clone, PartialEq)]
pub struct RefinedLaw {
    pub high: AffineLaw,
    pub low: AffineLaw,
}

impl RefinedLaw {
    /// `high + low`, rounded once.
    pub fn rounded(&self) -> AffineLaw {
        AffineLaw {
            gain: &self.high.gain + &self.low.gain,
            offset: &self.high.offset + &self.low.offset,
            dual_gain: &self.high.dual_gain + &self.low.dual_gain,
            dual_offset: &self.high.dual_offset + &self.low.dual_offset,
        }
    }
}

/// [`affine_law`] with one step of iterative refinement whose KKT residual
/// is computed in twice the working precision ([`dot2`]): the correction
/// is the law's rounding error, kept apart as `low`. A region's row
/// `G_i K - S_i` can be 1e-6 of its terms (a facet nearly parallel to
/// the data's rows); formed from K in double precision alone it loses
/// those six digits (rows 2e-10 off their direction on a generated
/// 5-parameter problem, whose polytope then held a ball 3,000 times its
/// true radius and overlapped its neighbours).
pub fn affine_law_refined(
    qp: &Mpqp,
    hf: &HessianFactor,
    active: &ActiveSet,
    tol: &Tolerances,
) -> Result<RefinedLaw, SingularKkt> {
    let (high, factor) = law_and_factor(qp, hf, active, tol)?;
    let (ga, wa, sa) = active_rows(qp, active);
    let (n, p, k) = (qp.n(), qp.p(), active.len());
    let h = qp.h();
    // Residuals of the p + 1 columns (theta's, then the offset's):
    // r1 = -(F | f) - H (K | k) - G_A' (L | l), r2 = (S_A | w_A) - G_A (K | k).
    let z_col = |c: usize, r: usize| {
        if c < p {
            high.gain[(r, c)]
        } else {
            high.offset[r]
        }
    };
    let l_col = |c: usize, r: usize| {
        if c < p {
            high.dual_gain[(r, c)]
        } else {
            high.dual_offset[r]
        }
    };
    let mut r1 = DMatrix::zeros(n, p + 1);
    let mut r2 = DMatrix::zeros(k, p + 1);
    for c in 0..=p {
        for i in 0..n {
            let data = if c < p {
                qp.f_theta()[(i, c)]
            } else {
                qp.f()[i]
            };
            let terms = std::iter::once((-data, 1.0))
                .chain((0..n).map(|j| (-h[(i, j)], z_col(c, j))))
                .chain((0..k).map(|a| (-ga[(a, i)], l_col(c, a))));
            r1[(i, c)] = dot2(terms);
        }
        for a in 0..k {
            let data = if c < p { sa[(a, c)] } else { wa[a] };
            let terms =
                std::iter::once((data, 1.0)).chain((0..n).map(|j| (-ga[(a, j)], z_col(c, j))));
            r2[(a, c)] = dot2(terms);
        }
    }
    // The correction solves the KKT system for the residual, by the same
    // Schur complement: dL = M^-1 (G_A H^-1 r1 - r2), dK = H^-1 (r1 - G_A' dL).
    let hinv_r1 = hf.solve(&r1);
    let (dz, dl) = match &factor {
        None => (hinv_r1, DMatrix::zeros(0, p + 1)),
        Some(f) => {
            let dl = f.chol.solve(&(&ga * &hinv_r1 - &r2));
            let dz = &hinv_r1 - &f.hinv_gat * &dl;
            (dz, dl)
        }
    };
    let low = AffineLaw {
        gain: dz.columns(0, p).into_owned(),
        offset: dz.column(p).into_owned(),
        dual_gain: dl.columns(0, p).into_owned(),
        dual_offset: dl.column(p).into_owned(),
    };
    Ok(RefinedLaw { high, low })
}

/// `sum a_i b_i` with the error of every product and sum carried along
/// (Ogita, Rump and Oishi's Dot2): as accurate as if computed in twice the
/// working precision, then rounded once.
pub fn dot2(terms: impl Iterator<Item = (f64, f64)>) -> f64 {
    let (mut sum, mut error) = (0.0_f64, 0.0_f64);
    for (a, b) in terms {
        let product = a * b;
        let product_error = a.mul_add(b, -product);
        let next = sum + product;
        let z = next - sum;
        error += (sum - (next - z)) + (product - z) + product_error;
        sum = next;
    }
    sum + error
}

fn law_and_factor(
    qp: &Mpqp,
    hf: &HessianFactor,
    active: &ActiveSet,
    tol: &Tolerances,
) -> Result<(AffineLaw, Option<SchurFactor>), SingularKkt> {
    let (ga, wa, sa) = active_rows(qp, active);
    let n = qp.n();
    let p = qp.p();
    if active.is_empty() {
        let hinv_f = hf.solve(qp.f_theta());
        let hinv_f0 = hf.solve_vec(qp.f());
        let law = AffineLaw {
            gain: -hinv_f,
            offset: -hinv_f0,
            dual_gain: DMatrix::zeros(0, p),
            dual_offset: DVector::zeros(0),
        };
        return Ok((law, None));
    }
    let singular = || SingularKkt {
        active_set: active.clone(),
    };
    // More rows than variables are dependent whatever the rounding: the
    // Schur complement's last pivot is then noise, and on a generated
    // x10-t5-m25 problem (seed 13) noise above the threshold let 11-row
    // sets in, regions of radius 11 with no law, depending on the order
    // in which the build sums the products.
    if active.len() > n {
        return Err(singular());
    }
    let hinv_gat = hf.solve(&ga.transpose()); // n x k
    let m = &ga * &hinv_gat; // k x k
    let scale = m.diagonal().amax().max(f64::MIN_POSITIVE);
    let chol = Cholesky::new(m.clone()).ok_or_else(singular)?;
    let l_diag_min = chol
        .l_dirty()
        .diagonal()
        .iter()
        .fold(f64::INFINITY, |a, b| a.min(b.abs()));
    if l_diag_min * l_diag_min <= tol.linear_independence * scale {
        return Err(singular());
    }
    let hinv_fth = hf.solve(qp.f_theta()); // n x p
    let hinv_f0 = hf.solve_vec(qp.f()); // n
    let rhs_gain = &sa + &ga * &hinv_fth;
    let rhs_off = &wa + &ga * &hinv_f0;
    let dual_gain = -chol.solve(&rhs_gain);
    let dual_offset = -chol.solve(&rhs_off);
    let gain = -(&hinv_fth + &hinv_gat * &dual_gain);
    let offset = -(&hinv_f0 + &hinv_gat * &dual_offset);
    debug_assert_eq!(gain.shape(), (n, p));
    let law = AffineLaw {
        gain,
        offset,
        dual_gain,
        dual_offset,
    };
    Ok((law, Some(SchurFactor { chol, hinv_gat })))
}

/// Scaled KKT residuals of a candidate `(z, lambda, A)` at theta; each is
/// zero for an exact optimum.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct KktResiduals {
    /// `|H z + f + F theta + G_A' lambda|_inf / max(1, |f + F theta|_inf)`.
    pub stationarity: f64,
    /// Largest scaled violation of `G z <= w + S theta` (equalities both ways).
    pub primal: f64,
    /// Largest negative multiplier of an inequality row (as a positive number).
    pub dual: f64,
    /// Largest scaled `|lambda_i * slack_i|` over active rows.
    pub complementarity: f64,
}

impl KktResiduals {
    /// The largest of the four.
    pub fn max(&self) -> f64 {
        self.stationarity
            .max(self.primal)
            .max(self.dual)
            .max(self.complementarity)
    }
}

/// KKT residuals of z with multipliers `lambda` for the rows of `active`
/// (ordered like the set) at theta.
pub fn kkt_residuals(
    qp: &Mpqp,
    theta: &DVector<f64>,
    z: &DVector<f64>,
    active: &ActiveSet,
    lambda: &DVector<f64>,
) -> KktResiduals {
    let grad = qp.gradient(theta);
    let mut stat = qp.h() * z + &grad;
    for (k, &row) in active.rows().iter().enumerate() {
        stat += qp.g().row(row).transpose() * lambda[k];
    }
    let stationarity = stat.amax() / 1.0_f64.max(grad.amax());
    let b = qp.rhs(theta);
    let gz = qp.g() * z;
    let mut primal = 0.0_f64;
    for i in 0..qp.m() {
        let scale = Tolerances::row_scale(qp.row_norm(i), b[i]);
        let slack = b[i] - gz[i];
        let violation = match qp.row_kind(i) {
            RowKind::Equality => slack.abs(),
            RowKind::AlwaysTrue => 0.0,
            _ => (-slack).max(0.0),
        };
        primal = primal.max(violation / scale);
    }
    let mut dual = 0.0_f64;
    let mut complementarity = 0.0_f64;
    for (k, &row) in active.rows().iter().enumerate() {
        if qp.row_kind(row) != RowKind::Equality {
            dual = dual.max(-lambda[k]);
        }
        let scale = Tolerances::row_scale(qp.row_norm(row), b[row]);
        complementarity = complementarity.max((lambda[k] * (b[row] - gz[row])).abs() / scale);
    }
    KktResiduals {
        stationarity,
        primal,
        dual,
        complementarity,
    }
}

/// Multipliers for every row of G (zeros off the active set) from the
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
    use crate::mpqp::tests::small;

    #[test]
    fn dot2_keeps_what_plain_sums_cancel() {
        // 1e16 + 1 - 1e16: the plain sum loses the 1.
        assert_eq!(
            dot2([(1e16, 1.0), (1.0, 1.0), (-1e16, 1.0)].into_iter()),
            1.0
        );
        // (1 + 2^-30)(1 - 2^-30) - 1 = -2^-60: the product rounds to 1.
        let e = 2f64.powi(-30);
        assert_eq!(dot2([(1.0 + e, 1.0 - e), (-1.0, 1.0)].into_iter()), -e * e);
    }

    #[test]
    fn law_satisfies_kkt() {
        let tol = Tolerances::default();
        let qp = Mpqp::new(small(), &tol).unwrap();
        let hf = HessianFactor::new(&qp);
        // min 1/2|z|^2 + theta z1 - theta z2, z <= 1: at theta = -0.5 (z1 wants 0.5, z2 wants -0.5) nothing active.
        let law = affine_law(&qp, &hf, &ActiveSet::empty(), &tol).unwrap();
        let theta = DVector::from_vec(vec![-0.5]);
        let z = law.primal(&theta);
        assert!((z[0] - 0.5).abs() < 1e-12 && (z[1] + 0.5).abs() < 1e-12);
        // With row 0 active at theta = -2: z1 = 1, lambda = 2 - 1 = 1.
        let a = ActiveSet::from_rows([0]);
        let law = affine_law(&qp, &hf, &a, &tol).unwrap();
        let theta = DVector::from_vec(vec![-2.0]);
        let z = law.primal(&theta);
        let lambda = law.dual(&theta);
        assert!((z[0] - 1.0).abs() < 1e-12);
        assert!((lambda[0] - 1.0).abs() < 1e-12);
        let r = kkt_residuals(&qp, &theta, &z, &a, &lambda);
        assert!(r.max() < 1e-12, "{r:?}");
    }

    #[test]
    fn dependent_rows_are_singular() {
        let tol = Tolerances::default();
        let mut d = small();
        d.g = DMatrix::from_row_slice(3, 2, &[1.0, 0.0, 2.0, 0.0, 0.0, 0.0]);
        let qp = Mpqp::new(d, &tol).unwrap();
        let hf = HessianFactor::new(&qp);
        let err = affine_law(&qp, &hf, &ActiveSet::from_rows([0, 1]), &tol).unwrap_err();
        assert_eq!(err.active_set, ActiveSet::from_rows([0, 1]));
    }

    #[test]
    fn more_rows_than_variables_are_dependent() {
        // Three rows in two variables, every pair independent.
        let tol = Tolerances::default();
        let mut d = small();
        d.g = DMatrix::from_row_slice(3, 2, &[1.0, 0.0, 0.0, 1.0, 1.0, 1.0]);
        let qp = Mpqp::new(d, &tol).unwrap();
        let hf = HessianFactor::new(&qp);
        let all = ActiveSet::from_rows([0, 1, 2]);
        assert!(affine_law(&qp, &hf, &all, &tol).is_err());
        assert!(affine_law_refined(&qp, &hf, &all, &tol).is_err());
        assert!(affine_law(&qp, &hf, &ActiveSet::from_rows([0, 2]), &tol).is_ok());
    }
}
