//! Preconditioning before enumeration, and the map back.
//!
//! Scaling row i of `G z <= w + S theta` by a positive factor changes
//! neither the feasible set nor the optimizer, only the row's multiplier
//! (`lambda_i = mu_i / c_i` when the row is multiplied by `c_i`). The
//! explorer enumerates the problem whose rows of `[G S]` have unit norm, so
//! that no tolerance depends on how the user wrote each row, and divides the
//! dual law of each active row by its factor on output. Active sets, region
//! polytopes, primal laws, Chebyshev balls and neighbours are unchanged.
//!
//! The parameters are scaled to the parameter set's bounding box first:
//! `theta = c + D theta~` with `D_j` the power of two nearest
//! `h_j / BOX_HALF_WIDTH` but at most 1 (`h_j` the box's half-width in
//! coordinate j; a power of two keeps the scaling exact) and `c_j` the box's
//! midpoint where the box lies far from the origin (else 0). A small box is
//! thus scaled up to half-width ~128, where the explorer's absolute
//! thresholds (the smallest Chebyshev radius, the probe step's floor, LP
//! feasibility) were validated; a larger one is already in the regime where
//! the probe step is relative to |theta| and keeps its scale. Regions are
//! mapped back row by row (`A D^-1`, renormalised; `b + A D^-1 c`), laws by
//! `K D^-1` and `k - K D^-1 c`; the Chebyshev ball scales with an isotropic
//! D and is recomputed otherwise. A coordinate in which the set is
//! unbounded keeps its scale.
//!
//! H's conditioning is judged relative to its norm: the laws come from
//! solves with H, which lose about log10(cond H) digits, so a problem with
//! `cond(H) > 1 / tol.linear_independence` is rejected (its rows would be
//! judged dependent or independent by round-off). Above 200 variables the
//! condition number is a Lanczos lower bound, so only a certain case is
//! rejected.

use empc::lp::{self, LpOutcome};
use empc::{Mpqp, MpqpData, Tolerances};
use nalgebra::{DMatrix, DVector};

use crate::error::RegionsError;
use crate::region::CriticalRegion;

/// The row-normalised problem in scaled parameters, the factor of each row
/// (`|[G_i S_i D]|`, 1 for rows with neither) and the parameter map.
pub struct Preconditioned {
    pub problem: Mpqp,
    pub row_norms: Vec<f64>,
    /// `theta = center + scale .* theta~`; `None` when it is the identity.
    pub parameters: Option<ParameterMap>,
}

/// The half-width a smaller coordinate of the parameter box is scaled up
/// to (within a factor of 2^(1/2)). The explorer's thresholds were
/// validated on boxes of this size and larger (ppopt-gen-x6 and -x8,
/// half-widths 145 and 119, with true regions of radius 3e-8; -x10, 727): a
/// box of half-width 1 would make such regions thinner than `min_radius`
/// and the probe step, which is absolute below |theta| = 1.
pub const BOX_HALF_WIDTH: f64 = 128.0;

/// The affine map of the parameters: `theta = center + scale .* theta~`.
#[derive(Debug, Clone, PartialEq)]
pub struct ParameterMap {
    pub center: DVector<f64>,
    /// Powers of two, so that scaling a row is exact.
    pub scale: DVector<f64>,
}

impl ParameterMap {
    /// The map to the box of `theta_A theta <= theta_b` (2p LPs), `None`
    /// when it is the identity: every coordinate's half-width is about
    /// [`BOX_HALF_WIDTH`] or more (or unbounded) and the box lies near the
    /// origin.
    pub fn of_parameter_set(qp: &Mpqp, tol: &Tolerances) -> Option<Self> {
        let (a, b) = (qp.theta_a(), qp.theta_b());
        let p = qp.p();
        let norms: Vec<f64> = (0..a.nrows())
            .map(|i| a.row(i).norm().max(f64::MIN_POSITIVE))
            .collect();
        let mut center = DVector::zeros(p);
        let mut scale = DVector::from_element(p, 1.0);
        for j in 0..p {
            let mut end = [0.0; 2];
            let mut bounded = true;
            for (k, sign) in [1.0, -1.0].into_iter().enumerate() {
                let mut c = vec![0.0; p];
                c[j] = sign;
                match lp::minimize_with(
                    &c,
                    a.nrows(),
                    |i, col| a[(i, col)] / norms[i],
                    |i| b[i] / norms[i],
                    tol.lp_feasibility,
                ) {
                    LpOutcome::Optimal { value, .. } => end[k] = sign * value,
                    _ => bounded = false,
                }
            }
            let (lo, hi) = (end[0], end[1]);
            let half = 0.5 * (hi - lo);
            if !bounded || !half.is_finite() || half <= 0.0 {
                continue;
            }
            // Scaled up, never down: above BOX_HALF_WIDTH the probe step is
            // already relative to |theta| over nearly all of the box, and
            // scaling down would coarsen it near the origin (ppopt-gen-x10,
            // half-width 727, loses 20 regions of thickness ~3e-6 there).
            let exponent = (half / BOX_HALF_WIDTH).log2().round().min(0.0);
            scale[j] = 2f64.powi(exponent as i32);
            let mid = 0.5 * (hi + lo);
            if mid.abs() > 2.0 * half {
                center[j] = mid;
            }
        }
        let identity = center.iter().all(|&c| c == 0.0) && scale.iter().all(|&s| s == 1.0);
        (!identity).then_some(Self { center, scale })
    }

    /// The data in `theta~`: `f + F c`, `F D`; `w + S c`, `S D`;
    /// `theta_A D theta~ <= theta_b - theta_A c`.
    fn apply(&self, data: &mut MpqpData) {
        data.f += &data.f_theta * &self.center;
        data.w += &data.s_theta * &self.center;
        data.theta_b -= &data.theta_a * &self.center;
        for (j, &s) in self.scale.iter().enumerate() {
            data.f_theta.column_mut(j).scale_mut(s);
            data.s_theta.column_mut(j).scale_mut(s);
            data.theta_a.column_mut(j).scale_mut(s);
        }
    }

    /// An affine function `G theta~ + g` as one of theta.
    fn unscale_affine(&self, gain: &mut DMatrix<f64>, offset: &mut DVector<f64>) {
        for (j, &s) in self.scale.iter().enumerate() {
            gain.column_mut(j).scale_mut(1.0 / s);
        }
        *offset -= &*gain * &self.center;
    }

    /// The region in theta: rows renormalised, laws mapped, the Chebyshev
    /// ball scaled (isotropic D) or recomputed.
    fn unscale(&self, region: &mut CriticalRegion, tol: &Tolerances) {
        let poly = &mut region.polytope;
        for (j, &s) in self.scale.iter().enumerate() {
            poly.a.column_mut(j).scale_mut(1.0 / s);
        }
        poly.b += &poly.a * &self.center;
        for i in 0..poly.a.nrows() {
            let norm = poly.a.row(i).norm();
            if norm > 0.0 {
                poly.a.row_mut(i).scale_mut(1.0 / norm);
                poly.b[i] /= norm;
            }
        }
        let law = &mut region.law;
        self.unscale_affine(&mut law.gain, &mut law.offset);
        self.unscale_affine(&mut law.dual_gain, &mut law.dual_offset);
        let mapped = &self.center + self.scale.component_mul(&region.chebyshev_center);
        let (smallest, largest) = self
            .scale
            .iter()
            .fold((f64::INFINITY, 0.0_f64), |(lo, hi), &s| {
                (lo.min(s), hi.max(s))
            });
        if smallest == largest {
            region.chebyshev_center = mapped;
            region.chebyshev_radius *= smallest;
        } else if let Some((center, radius)) = region.polytope.chebyshev(tol) {
            region.chebyshev_center = center;
            region.chebyshev_radius = radius;
        } else {
            // The image of the ball holds the ball of the smallest scale.
            region.chebyshev_center = mapped;
            region.chebyshev_radius *= smallest;
        }
    }
}

/// Checks H's conditioning, then scales every row of `[G w S]` by
/// `1 / |[G_i S_i]|`.
pub fn precondition(qp: &Mpqp, tol: &Tolerances) -> Result<Preconditioned, RegionsError> {
    // Exact for small H; above, a lower bound (Lanczos on the factor that
    // validation found): a rejection is then certain, and a 2000-variable H
    // costs a fraction of a second instead of a full eigensolve.
    let (condition, _) = qp.condition_number_estimate();
    let limit = 1.0 / tol.linear_independence;
    if condition.is_nan() || condition > limit {
        return Err(RegionsError::Inaccurate {
            field: "H",
            reason: format!(
                "condition number {condition:.3e} exceeds 1 / linear_independence = {limit:.1e}: \
                 region laws would carry about {:.0} wrong digits",
                condition.log10()
            ),
        });
    }
    let parameters = ParameterMap::of_parameter_set(qp, tol);
    let mut data: MpqpData = qp.data().clone();
    if let Some(map) = &parameters {
        map.apply(&mut data);
    }
    let m = qp.m();
    let row_norms: Vec<f64> = (0..m)
        .map(|i| {
            let lifted = (data.g.row(i).norm_squared() + data.s_theta.row(i).norm_squared()).sqrt();
            if lifted > 0.0 {
                lifted
            } else {
                1.0
            }
        })
        .collect();
    if parameters.is_none() && row_norms.iter().all(|&c| c == 1.0) {
        return Ok(Preconditioned {
            problem: qp.clone(),
            row_norms,
            parameters,
        });
    }
    for (i, &c) in row_norms.iter().enumerate() {
        data.g.row_mut(i).scale_mut(1.0 / c);
        data.s_theta.row_mut(i).scale_mut(1.0 / c);
        data.w[i] /= c;
    }
    let problem = Mpqp::new(data, tol)?;
    Ok(Preconditioned {
        problem,
        row_norms,
        parameters,
    })
}

impl Preconditioned {
    /// Maps a region of the scaled problem back to the user's rows and
    /// parameters: the multiplier of active row i is divided by its factor,
    /// then the parameter map is undone.
    pub fn unscale(&self, region: &mut CriticalRegion, tol: &Tolerances) {
        for (k, &row) in region.active_set.rows().iter().enumerate() {
            let c = self.row_norms[row];
            if c != 1.0 {
                region.law.dual_gain.row_mut(k).scale_mut(1.0 / c);
                region.law.dual_offset[k] /= c;
            }
        }
        if let Some(map) = &self.parameters {
            map.unscale(region, tol);
        }
    }
}
