//! One home for every numerical threshold of the workspace.
//!
//! Algorithms never compare against float literals; they call the named
//! predicates below (`is_active`, `is_blocking`, ...), in the manner of
//! qpOASES' `isBlocking`. A `Tolerances` value is passed explicitly, there is
//! no global state, and `validate` rejects bad values instead of adjusting
//! them.

use serde::{Deserialize, Serialize};

use crate::error::ProblemError;

/// Numerical thresholds. Each field states whether it is absolute or
/// relative and what it means; the defaults are those of [`Tolerances::default`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Tolerances {
    /// Relative: largest `|H - H'|_max / max(1, |H|_max)` accepted as symmetric. Default 1e-9.
    pub symmetry: f64,
    /// Relative: smallest Cholesky pivot of H, divided by `max(1, |H|_max)`,
    /// accepted as positive definite. Default 1e-12.
    pub definiteness: f64,
    /// Scaled by the row norm: a row `g'z <= b` is violated when
    /// `g'z - b > primal_feasibility * max(1, |g|, |b|)`. Default 1e-9.
    pub primal_feasibility: f64,
    /// Absolute on a multiplier: `lambda < -dual_feasibility` is dual infeasible. Default 1e-9.
    pub dual_feasibility: f64,
    /// Scaled like `primal_feasibility`: a row counts as active when its slack
    /// is below `active * max(1, |g|, |b|)`. Default 1e-8.
    pub active: f64,
    /// Relative pivot threshold of a linear-independence test: a new active row
    /// whose component outside the span of the active rows has norm below
    /// `linear_independence * |row|` counts as dependent. Default 1e-10.
    pub linear_independence: f64,
    /// Absolute on the homotopy parameter tau in [0, 1]: two blocking events
    /// closer than this are ties, and a step shorter than this is a zero step.
    /// Default 1e-12.
    pub step: f64,
    /// Relative to the ratio test's denominator: a ratio-test denominator
    /// smaller than `blocking * max(1, |numerator|)` does not block. Default 1e-12.
    pub blocking: f64,
    /// Absolute in parameter space: a polytope whose Chebyshev radius is below
    /// this is not full-dimensional. The region explorer measures it after
    /// scaling each coordinate of a parameter box narrower than about 128
    /// up to that half-width (`empc_regions::precondition`), the verifier in
    /// the user's parameters. Default 1e-9 (ppopt-gen-x6, whose box keeps its scale,
    /// has a true region of radius 2.8e-8; 1e-7 would drop it).
    pub min_radius: f64,
    /// Scaled by the row norm: feasibility tolerance of the LPs on polytopes. Default 1e-9.
    pub lp_feasibility: f64,
    /// Relative to `max(1, |theta|_inf)` in the explorer's scaled parameters
    /// (see `min_radius`): how far beyond a facet's
    /// relative-interior point the region explorer probes for the neighbour.
    /// Must exceed the activity tolerances' reach in parameter space and stay
    /// below the thickness of the thinnest region to be found. Default 1e-6.
    pub facet_step: f64,
    /// Relative growth of the updated factor's residual that triggers a
    /// refactorization in the online solver. Default 1e-9.
    pub refactorization: f64,
    /// Verifier: largest scaled KKT residual accepted. Default 1e-6.
    pub kkt: f64,
    /// Verifier: largest `|z - z_ref|_inf / max(1, |z_ref|_inf)` accepted
    /// between two solvers. Default 1e-5.
    pub agreement: f64,
    /// Verifier, scaled like `active` for slacks and absolute for
    /// multipliers: an inequality row whose scaled slack and multiplier are
    /// both below this at an interior-point solution is a weak-activity
    /// candidate (on a weakly active row an interior-point method leaves both
    /// near the square root of its gap tolerance, about 1e-5 for Clarabel's
    /// defaults). Default 1e-4.
    pub weak_activity: f64,
}

impl Default for Tolerances {
    fn default() -> Self {
        Self {
            symmetry: 1e-9,
            definiteness: 1e-12,
            primal_feasibility: 1e-9,
            dual_feasibility: 1e-9,
            active: 1e-8,
            linear_independence: 1e-10,
            step: 1e-12,
            blocking: 1e-12,
            min_radius: 1e-9,
            lp_feasibility: 1e-9,
            facet_step: 1e-6,
            refactorization: 1e-9,
            kkt: 1e-6,
            agreement: 1e-5,
            weak_activity: 1e-4,
        }
    }
}

impl Tolerances {
    /// Tight thresholds for verification and for well-conditioned problems.
    pub fn strict() -> Self {
        Self {
            primal_feasibility: 1e-11,
            dual_feasibility: 1e-11,
            active: 1e-10,
            kkt: 1e-8,
            agreement: 1e-7,
            ..Self::default()
        }
    }

    /// Looser thresholds for fast online use (like qpOASES' `setToMPC`).
    pub fn fast() -> Self {
        Self {
            primal_feasibility: 1e-7,
            dual_feasibility: 1e-7,
            active: 1e-6,
            linear_independence: 1e-8,
            refactorization: 1e-7,
            kkt: 1e-5,
            agreement: 1e-4,
            ..Self::default()
        }
    }

    /// Checks that every field is finite and positive and that the active
    /// threshold is not tighter than the feasibility threshold.
    pub fn validate(&self) -> Result<(), ProblemError> {
        let fields = [
            ("symmetry", self.symmetry),
            ("definiteness", self.definiteness),
            ("primal_feasibility", self.primal_feasibility),
            ("dual_feasibility", self.dual_feasibility),
            ("active", self.active),
            ("linear_independence", self.linear_independence),
            ("step", self.step),
            ("blocking", self.blocking),
            ("min_radius", self.min_radius),
            ("lp_feasibility", self.lp_feasibility),
            ("facet_step", self.facet_step),
            ("refactorization", self.refactorization),
            ("kkt", self.kkt),
            ("agreement", self.agreement),
            ("weak_activity", self.weak_activity),
        ];
        for (name, value) in fields {
            if !(value.is_finite() && value > 0.0 && value < 1.0) {
                return Err(ProblemError::BadTolerance {
                    field: name,
                    reason: format!("must lie in (0, 1), got {value}"),
                });
            }
        }
        if self.active < self.primal_feasibility {
            return Err(ProblemError::BadTolerance {
                field: "active",
                reason: format!(
                    "must be at least primal_feasibility ({}), got {}",
                    self.primal_feasibility, self.active
                ),
            });
        }
        Ok(())
    }

    /// The scale of a row `g'z <= b` for feasibility and activity tests.
    pub fn row_scale(row_norm: f64, rhs: f64) -> f64 {
        1.0_f64.max(row_norm).max(rhs.abs())
    }

    /// True when a row with this slack (`b - g'z`) counts as active.
    pub fn is_active(&self, slack: f64, row_scale: f64) -> bool {
        slack.abs() <= self.active * row_scale
    }

    /// True when a row with this slack (`b - g'z`) is violated.
    pub fn is_violated(&self, slack: f64, row_scale: f64) -> bool {
        slack < -self.primal_feasibility * row_scale
    }

    /// True when a multiplier is dual infeasible (negative beyond tolerance).
    pub fn is_dual_infeasible(&self, lambda: f64) -> bool {
        lambda < -self.dual_feasibility
    }

    /// True when a ratio test with this denominator can block: the quantity
    /// moves toward its bound fast enough to matter.
    pub fn is_blocking(&self, numerator: f64, denominator: f64) -> bool {
        denominator > self.blocking * 1.0_f64.max(numerator.abs())
    }

    /// True when two homotopy parameters are the same event.
    pub fn is_tie(&self, tau_a: f64, tau_b: f64) -> bool {
        (tau_a - tau_b).abs() <= self.step
    }

    /// True when a row's component orthogonal to the active rows is too small
    /// for it to be added without losing linear independence.
    pub fn is_dependent(&self, residual_norm: f64, row_norm: f64) -> bool {
        residual_norm <= self.linear_independence * row_norm.max(f64::MIN_POSITIVE)
    }

    /// True when a polytope with this Chebyshev radius is full-dimensional.
    pub fn is_full_dimensional(&self, radius: f64) -> bool {
        radius > self.min_radius
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_validate() {
        Tolerances::default().validate().unwrap();
        Tolerances::strict().validate().unwrap();
        Tolerances::fast().validate().unwrap();
    }

    #[test]
    fn bad_value_is_named() {
        let tol = Tolerances {
            kkt: f64::NAN,
            ..Tolerances::default()
        };
        match tol.validate() {
            Err(ProblemError::BadTolerance { field, .. }) => assert_eq!(field, "kkt"),
            other => panic!("expected BadTolerance, got {other:?}"),
        }
        let tol = Tolerances {
            active: 1e-12,
            ..Tolerances::default()
        };
        assert!(matches!(
            tol.validate(),
            Err(ProblemError::BadTolerance {
                field: "active",
                ..
            })
        ));
    }
}
