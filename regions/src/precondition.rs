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
//! H's conditioning is judged relative to its norm: the laws come from
//! solves with H, which lose about log10(cond H) digits, so a problem with
//! `cond(H) > 1 / tol.linear_independence` is rejected (its rows would be
//! judged dependent or independent by round-off). Above 200 variables the
//! condition number is a Lanczos lower bound, so only a certain case is
//! rejected.

use empc::{Mpqp, MpqpData, Tolerances};

use crate::error::RegionsError;
use crate::region::CriticalRegion;

/// The row-normalised problem and the factor of each row (`|[G_i S_i]|`,
/// 1 for rows with neither).
pub struct Preconditioned {
    pub problem: Mpqp,
    pub row_norms: Vec<f64>,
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
    let data = qp.data();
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
    if row_norms.iter().all(|&c| c == 1.0) {
        return Ok(Preconditioned {
            problem: qp.clone(),
            row_norms,
        });
    }
    let mut scaled: MpqpData = data.clone();
    for (i, &c) in row_norms.iter().enumerate() {
        scaled.g.row_mut(i).scale_mut(1.0 / c);
        scaled.s_theta.row_mut(i).scale_mut(1.0 / c);
        scaled.w[i] /= c;
    }
    let problem = Mpqp::new(scaled, tol)?;
    Ok(Preconditioned { problem, row_norms })
}

impl Preconditioned {
    /// Maps a region of the scaled problem back to the user's rows: the
    /// multiplier of active row i is divided by its factor.
    pub fn unscale(&self, region: &mut CriticalRegion) {
        for (k, &row) in region.active_set.rows().iter().enumerate() {
            let c = self.row_norms[row];
            if c != 1.0 {
                region.law.dual_gain.row_mut(k).scale_mut(1.0 / c);
                region.law.dual_offset[k] /= c;
            }
        }
    }
}
