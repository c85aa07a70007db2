//! A sequence file's reference optima (`z_ref`) against solutions: the
//! comparison `empc oass --sequence` fails on, and the check `sequence.z_ref`
//! of the verifier (each `z_ref` against Clarabel at its theta).

use empc::{MpqpFile, Tolerances};
use nalgebra::DVector;
use serde::Serialize;

use crate::error::VerifyError;
use crate::reference::{ReferenceOutcome, ReferenceSolver};
use crate::report::Report;

/// The check name of [`check_z_ref`].
pub const Z_REF: &str = "sequence.z_ref";

/// How a sequence's solutions compare with its `z_ref`.
#[derive(Debug, Clone, Default, Serialize)]
pub struct ZRefComparison {
    /// QPs where both z and z_ref exist.
    pub compared: usize,
    /// Largest `|z - z_ref|_inf / max(1, |z_ref|_inf)` over them.
    pub worst: f64,
    /// QPs whose scaled error exceeds the tolerance `agreement`.
    pub beyond_tolerance: Vec<usize>,
    /// QPs where exactly one of z and z_ref exists.
    pub feasibility_differs: Vec<usize>,
}

impl ZRefComparison {
    /// True when every QP agrees with its reference.
    pub fn agrees(&self) -> bool {
        self.beyond_tolerance.is_empty() && self.feasibility_differs.is_empty()
    }
}

/// Compares solutions with a sequence's `z_ref` by the tolerance `agreement`
/// (`None` on either side: infeasible there).
pub fn compare_z_ref(
    z: &[Option<DVector<f64>>],
    z_ref: &[Option<DVector<f64>>],
    tol: &Tolerances,
) -> ZRefComparison {
    let mut out = ZRefComparison::default();
    for (index, (z, r)) in z.iter().zip(z_ref).enumerate() {
        match (z, r) {
            (Some(z), Some(r)) => {
                out.compared += 1;
                let err = if z.len() == r.len() {
                    (z - r).amax() / r.amax().max(1.0)
                } else {
                    f64::INFINITY
                };
                out.worst = out.worst.max(err);
                if err.is_nan() || err > tol.agreement {
                    out.beyond_tolerance.push(index);
                }
            }
            (None, None) => {}
            _ => out.feasibility_differs.push(index),
        }
    }
    out
}

/// `sequence.z_ref`: each `z_ref` of a sequence file against Clarabel at its
/// theta (one check per QP); nothing for a file without `thetas` and `z_ref`.
pub fn check_z_ref(
    file: &MpqpFile,
    tol: &Tolerances,
    report: &mut Report,
) -> Result<(), VerifyError> {
    let (Some(thetas), Some(z_ref)) = (&file.thetas, &file.z_ref) else {
        return Ok(());
    };
    let mut solver = ReferenceSolver::new(&file.problem, tol)?;
    let mut z = Vec::with_capacity(thetas.len());
    for theta in thetas {
        z.push(match solver.solve(theta)? {
            ReferenceOutcome::Solved(s) => Some(s.z),
            _ => None,
        });
    }
    let comparison = compare_z_ref(&z, z_ref, tol);
    for k in 0..thetas.len() {
        if comparison.beyond_tolerance.contains(&k) || comparison.feasibility_differs.contains(&k) {
            report.fail(
                Z_REF,
                format!("thetas[{k}]"),
                "z_ref disagrees with Clarabel",
                match (&z[k], &z_ref[k]) {
                    (Some(z), Some(r)) if z.len() == r.len() => format!(
                        "scaled |z - z_ref| = {:.2e}",
                        (z - r).amax() / r.amax().max(1.0)
                    ),
                    (None, _) => "Clarabel: infeasible".into(),
                    _ => "z_ref: infeasible (null)".into(),
                },
                format!("agreement within {:.0e}", tol.agreement),
            );
        } else {
            report.pass(Z_REF);
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn comparison_scales_by_the_reference_and_names_feasibility_differences() {
        let tol = Tolerances::default();
        let v = |x: &[f64]| Some(DVector::from_row_slice(x));
        let z = [v(&[100.0, 0.0]), v(&[1.0]), None, v(&[2.0]), None];
        let r = [
            v(&[100.0 + 50.0 * tol.agreement, 0.0]),
            v(&[1.1]),
            v(&[1.0]),
            None,
            None,
        ];
        let c = compare_z_ref(&z, &r, &tol);
        assert_eq!(c.compared, 2);
        assert_eq!(c.beyond_tolerance, vec![1]);
        assert_eq!(c.feasibility_differs, vec![2, 3]);
        assert!(!c.agrees());
    }
}
