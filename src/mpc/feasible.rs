//! The size of a condensed problem's feasible parameter set
//! `{ theta in Theta : QP(theta) feasible }`: a Chebyshev ball of its lifted
//! description and the share of a regular grid over the parameter box whose
//! QP has a feasible point (one LP per grid point).

use nalgebra::DVector;
use serde::Serialize;

use super::MpcSpec;
use crate::mpqp::Mpqp;
use crate::tolerances::Tolerances;

/// How large the feasible parameter set `{ theta in Theta : QP(theta) feasible }`
/// of a condensed problem is: its Chebyshev ball in the lifted (theta, z)
/// space (a lower bound on the parameter-space radius) and the share of a
/// regular grid over the parameter box whose QP is feasible.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FeasibleSetReport {
    /// False when no theta of the box gives a feasible QP.
    pub nonempty: bool,
    pub chebyshev_center: Option<Vec<f64>>,
    pub chebyshev_radius: Option<f64>,
    /// Grid points tested (`per_axis^p`; 0 when p is too large to grid).
    pub grid_points: usize,
    /// Grid points with a feasible QP.
    pub grid_feasible: usize,
}

/// Largest number of grid points [`feasible_set_report`] evaluates.
pub const MAX_GRID_POINTS: usize = 1 << 16;

impl FeasibleSetReport {
    /// Share of the grid with a feasible QP, None without a grid.
    pub fn grid_fraction(&self) -> Option<f64> {
        (self.grid_points > 0).then(|| self.grid_feasible as f64 / self.grid_points as f64)
    }
}

/// Measures the feasible parameter set of `qp` over the box of `spec`
/// (`per_axis` grid points per parameter, skipped above [`MAX_GRID_POINTS`]).
pub fn feasible_set_report(
    qp: &Mpqp,
    spec: &MpcSpec,
    per_axis: usize,
    radius_cap: f64,
    tol: &Tolerances,
) -> FeasibleSetReport {
    let ball = qp.feasible_parameter_summary(radius_cap, tol);
    let p = qp.p();
    let total = (per_axis.max(2) as u128)
        .checked_pow(p as u32)
        .unwrap_or(u128::MAX);
    let (mut points, mut feasible) = (0, 0);
    if ball.is_some() && total <= MAX_GRID_POINTS as u128 {
        let per_axis = per_axis.max(2);
        let mut index = vec![0usize; p];
        loop {
            let theta = DVector::from_fn(p, |i, _| {
                let (lo, hi) = (spec.parameters.lower[i], spec.parameters.upper[i]);
                lo + (hi - lo) * index[i] as f64 / (per_axis - 1) as f64
            });
            points += 1;
            if qp.is_qp_feasible(&theta, tol) {
                feasible += 1;
            }
            let Some(axis) = (0..p).find(|&i| index[i] + 1 < per_axis) else {
                break;
            };
            index[axis] += 1;
            for i in 0..axis {
                index[i] = 0;
            }
        }
    }
    FeasibleSetReport {
        nonempty: ball.is_some(),
        chebyshev_center: ball.as_ref().map(|b| b.center.clone()),
        chebyshev_radius: ball.map(|b| b.radius),
        grid_points: points,
        grid_feasible: feasible,
    }
}
