//! The parameter unit of the judge's parameter-space tolerances.
//!
//! `Tolerances::row_scale` (`max(1, |a|, |b|)`) and `Tolerances::min_radius`
//! have an absolute floor: a parameter of size 1. Where the parameter set
//! is smaller (parameters x1e6: traffic2d-N2's Theta becomes a box of size
//! 1.4e-4) that floor is taken in units of the set's size, so that the band
//! `kkt * row_scale` stays 1e-6 of the set: the absolute band of 1e-6 was
//! 0.7 % of such a set and hid holes and overlaps 1e4 times wider than it
//! does at unit scale. On a set of size 1 or larger nothing changes.

use empc::{Mpqp, Tolerances};

/// `min(1, size of Theta)`, the size below which a parameter-space number
/// counts as zero, and Theta's size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParameterUnit {
    unit: f64,
    size: f64,
}

impl ParameterUnit {
    /// The unit of a parameter set of size 1.
    pub const ONE: ParameterUnit = ParameterUnit {
        unit: 1.0,
        size: 1.0,
    };

    /// Of the problem's Theta: its size is the largest distance of a row's
    /// hyperplane from the origin (1 without such a row).
    pub fn of(qp: &Mpqp) -> Self {
        let size = crate::lp::set_size(qp.theta_a(), qp.theta_b());
        ParameterUnit {
            unit: size.min(1.0),
            size,
        }
    }

    pub fn value(self) -> f64 {
        self.unit
    }

    /// Theta's size (1 without a row off the origin).
    pub fn size(self) -> f64 {
        self.size
    }

    /// A radius cap given for a set of size 1, at Theta's size where that
    /// is larger (a cap of 1e8 inside a set of size 1.4e8 cut regions off).
    pub fn cap(self, cap: f64) -> f64 {
        cap * self.size.max(1.0)
    }

    /// The scale of a row `a theta <= b`: `Tolerances::row_scale` with
    /// theta of the unit's size (`max(u, |a| u, |b|)`).
    pub fn row_scale(self, norm: f64, rhs: f64) -> f64 {
        (self.unit * 1.0_f64.max(norm)).max(rhs.abs())
    }

    /// `min_radius` in the unit.
    pub fn min_radius(self, tol: &Tolerances) -> f64 {
        tol.min_radius * self.unit
    }

    /// The widest seam of round-off at |theta| = `at` (infinity norm):
    /// `SEAM_WIDTH` times max(unit, at).
    pub fn seam(self, at: f64) -> f64 {
        SEAM_WIDTH * self.unit.max(at)
    }

    /// True when a set of this inscribed radius is full-dimensional.
    pub fn is_full_dimensional(self, tol: &Tolerances, radius: f64) -> bool {
        radius > self.min_radius(tol)
    }
}

/// Relative to `max(unit, |theta|)`: the widest seam of round-off between
/// regions. Rows of two laws meet to round-off times |theta| where they
/// are evaluated, not times their offsets: accepted (within tolerance
/// only) as an overlap where both laws are optimal, as a gap between a
/// facet and the regions across it and as a probe just outside a
/// neighbour. 1e-8: the seams of ppopt-gen-x8-t4-m20-s5 reach 4.3e-9 at
/// |theta| ~ 0.2 (laws 2e-7 apart, both optimal), the gaps of
/// ppopt-gen-x10-t5-m25-s6 1.9e-6 at |theta| ~ 711; 100 times below the
/// containment band `kkt`, and far below a row moved by 1e-4.
pub const SEAM_WIDTH: f64 = 1e-8;

/// How far beyond the bulk of a right-hand side an entry counts as
/// "no bound" ([`far_rhs_cap`]).
pub const FAR_RATIO: f64 = 1e10;

/// Where a "no bound" entry is capped, in units of the bulk: far above
/// what a solution of the bulk's size reaches, near enough for an
/// interior-point method (Clarabel calls a well-conditioned QP dual
/// infeasible with slacks of 1e11 against a cost of 18).
pub const FAR_CAP: f64 = 1e4;

/// The cap for right-hand sides that stand for "no bound" (w = 1e20 or
/// 1e300, as QP codes write infinity), `None` without such entries: the
/// sizes of `values` are taken in ascending order from `base`, each
/// joining the bulk while it is at most [`FAR_RATIO`] times the bulk's
/// largest; the first beyond that and all larger are far, and the cap is
/// [`FAR_CAP`] times the bulk's largest. A row `a x <= b` with b above the
/// cap is replaced by `a x <= cap`, a subset: an LP or QP answer valid for
/// the capped rows that leaves them inactive is valid for the originals
/// (the QP's KKT test in the user's data decides that), while b = 1e300 in
/// an LP's units or in Clarabel's iterates overflows (the answers were NaN
/// and "inaccurate" on traffic2d-N3 with every w = 1e300).
fn far_rhs_cap(values: impl Iterator<Item = f64>, base: f64) -> Option<f64> {
    let mut sizes: Vec<f64> = values.map(f64::abs).filter(|x| x.is_finite()).collect();
    sizes.sort_by(f64::total_cmp);
    let mut bulk = base.abs().max(f64::MIN_POSITIVE);
    for &x in &sizes {
        if x > FAR_RATIO * bulk {
            return Some(FAR_CAP * bulk);
        }
        bulk = bulk.max(x);
    }
    None
}

/// `values` with their entries of "no bound" capped ([`far_rhs_cap`]).
pub fn cap_far_rhs(values: &mut [f64], base: f64) {
    if let Some(cap) = far_rhs_cap(values.iter().copied(), base) {
        values
            .iter_mut()
            .filter(|x| **x > cap)
            .for_each(|x| *x = cap);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn far_right_hand_sides_are_capped_above_the_bulk() {
        let values = [3.0, -40.0, 1e300, 2.0, 1e20];
        assert_eq!(far_rhs_cap(values.into_iter(), 1.0), Some(4e5));
        assert_eq!(far_rhs_cap([3.0, 5e9, 1e15].into_iter(), 1.0), None);
        assert_eq!(far_rhs_cap([3.0, 5e9, 1e20].into_iter(), 1.0), Some(5e13));
        assert_eq!(far_rhs_cap([3.0, -1e7].into_iter(), 1.0), None);
    }

    #[test]
    fn unit_scale_is_the_core_row_scale() {
        for (n, b) in [(0.5, 0.2), (1.0, 3.0), (4.0, -2.0), (1e-3, 1e-7)] {
            assert_eq!(
                ParameterUnit::ONE.row_scale(n, b),
                Tolerances::row_scale(n, b)
            );
        }
        let u = ParameterUnit {
            unit: 1e-4,
            size: 1e-4,
        };
        assert_eq!(u.row_scale(1.0, 1e-5), 1e-4);
        assert_eq!(u.row_scale(1.0, 3e-4), 3e-4);
        assert_eq!(u.row_scale(1e6, 1.0), 100.0);
    }
}
