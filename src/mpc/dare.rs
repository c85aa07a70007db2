//! The discrete algebraic Riccati equation (DARE) of the LQR,
//!
//! ```text
//! P = Q + A'PA - A'PB (R + B'PB)^-1 B'PA,
//! ```
//!
//! solved by the Riccati recursion from `P = Q` (value iteration of the
//! infinite-horizon LQR cost): monotone and convergent when (A, B) is
//! stabilizable and (A, Q^1/2) detectable. Its solution is the terminal
//! weight that makes a finite-horizon MPC cost equal the infinite-horizon
//! one where no constraint is active.

use nalgebra::DMatrix;

use crate::error::ProblemError;

/// Relative change of P between two iterations at which the recursion stops.
pub const DARE_TOLERANCE: f64 = 1e-12;
/// Iterations after which the recursion gives up (no stabilizing solution).
pub const DARE_MAX_ITERATIONS: usize = 100_000;

/// The stabilizing solution of the DARE for `(A, B, Q, R)`; an error naming
/// `cost.p` when the recursion does not converge (A, B not stabilizable) or
/// `R + B'PB` is singular.
pub fn dare(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<DMatrix<f64>, ProblemError> {
    let mut p = q.clone();
    for _ in 0..DARE_MAX_ITERATIONS {
        let bt_p = b.transpose() * &p;
        let gain_lhs = r + &bt_p * b;
        let Some(chol) = gain_lhs.cholesky() else {
            return Err(ProblemError::invalid(
                "cost.p",
                "DARE: R + B'PB is not positive definite",
            ));
        };
        // K = (R + B'PB)^-1 B'PA; P+ = Q + A'PA - A'PB K.
        let k = chol.solve(&(&bt_p * a));
        let at_p = a.transpose() * &p;
        let next = q + &at_p * a - (&at_p * b) * k;
        let next = (&next + next.transpose()) * 0.5;
        let change = (&next - &p).amax();
        let scale = next.amax().max(1.0);
        p = next;
        if !p.iter().all(|v| v.is_finite()) {
            break;
        }
        if change <= DARE_TOLERANCE * scale {
            return Ok(p);
        }
    }
    Err(ProblemError::invalid(
        "cost.p",
        format!("DARE: the Riccati recursion did not converge in {DARE_MAX_ITERATIONS} iterations ((A, B) not stabilizable?)"),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scalar_dare_matches_the_closed_form() {
        // a = 1: q = p^2 b^2 / (r + b^2 p), so b^2 p^2 - q b^2 p - q r = 0.
        let (b, q, r) = (-0.48_f64, 1.0 / 140.0, 0.01);
        let p = dare(
            &DMatrix::from_element(1, 1, 1.0),
            &DMatrix::from_element(1, 1, b),
            &DMatrix::from_element(1, 1, q),
            &DMatrix::from_element(1, 1, r),
        )
        .unwrap();
        let b2 = b * b;
        let exact = (q * b2 + (q * q * b2 * b2 + 4.0 * b2 * q * r).sqrt()) / (2.0 * b2);
        assert!(
            (p[(0, 0)] - exact).abs() < 1e-10 * exact,
            "{} vs {exact}",
            p[(0, 0)]
        );
    }

    #[test]
    fn unstabilizable_pair_is_an_error() {
        // x+ = 2x, no input: the cost grows without bound.
        let err = dare(
            &DMatrix::from_element(1, 1, 2.0),
            &DMatrix::from_element(1, 1, 0.0),
            &DMatrix::from_element(1, 1, 1.0),
            &DMatrix::from_element(1, 1, 1.0),
        )
        .unwrap_err();
        assert!(matches!(err, ProblemError::Invalid { field, .. } if field == "cost.p"));
        // The valid twin: a stable system without input.
        assert!(dare(
            &DMatrix::from_element(1, 1, 0.5),
            &DMatrix::from_element(1, 1, 0.0),
            &DMatrix::from_element(1, 1, 1.0),
            &DMatrix::from_element(1, 1, 1.0),
        )
        .is_ok());
    }
}
