//! The reference solver on every shared problem file: at the center of the
//! feasible parameter set Clarabel must report `Solved`, and its answer must
//! satisfy the KKT conditions; on sequence files it must match `z_ref`.

use empc::{MpqpFile, Tolerances};
use empc_testkit::shared_files as shared;
use empc_verify::kkt::kkt_residuals;
use empc_verify::sampling::SAMPLING_RADIUS_CAP;
use empc_verify::{ReferenceOutcome, ReferenceSolver};

#[test]
fn clarabel_solves_every_shared_problem_at_a_feasible_theta() {
    let tol = Tolerances::default();
    let files = shared("problems");
    assert!(files.len() >= 16, "found {} problem files", files.len());
    for path in files {
        let file = MpqpFile::read(&path, &tol).unwrap();
        let qp = &file.problem;
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        let summary = qp
            .feasible_parameter_summary(SAMPLING_RADIUS_CAP, &tol)
            .unwrap_or_else(|| panic!("{name}: empty feasible parameter set"));
        let theta = nalgebra::DVector::from_vec(summary.center);
        let mut solver = ReferenceSolver::new(qp, &tol).unwrap();
        let s = match solver.solve(&theta).unwrap() {
            ReferenceOutcome::Solved(s) => s,
            other => panic!("{name}: {other:?}"),
        };
        assert!(
            s.polished,
            "{name}: the interior-point answer was not polished"
        );
        let lambda = s.lambda_of(&s.active_set);
        let r = kkt_residuals(qp, &theta, &s.z, &s.active_set, &lambda);
        assert!(r.max() <= tol.kkt, "{name}: KKT residuals {r:?}");
        // The multipliers off the active set are negligible.
        for i in 0..qp.m() {
            if !s.active_set.contains(i) {
                assert!(
                    s.lambda_full[i].abs() <= tol.weak_activity,
                    "{name}: row {i} inactive with lambda {}",
                    s.lambda_full[i]
                );
            }
        }
        assert!(
            (s.objective - qp.objective(&s.z, &theta)).abs() <= 1e-9 * s.objective.abs().max(1.0)
        );
    }
}

#[test]
fn clarabel_matches_the_sequence_references() {
    let tol = Tolerances::default();
    for path in shared("sequences") {
        let file = MpqpFile::read(&path, &tol).unwrap();
        let qp = &file.problem;
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        let thetas = file.thetas.as_ref().unwrap();
        let z_ref = file.z_ref.as_ref().unwrap();
        let mut solver = ReferenceSolver::new(qp, &tol).unwrap();
        // A few entries per file keep the test fast.
        let stride = (thetas.len() / 5).max(1);
        let mut compared = 0;
        for k in (0..thetas.len()).step_by(stride) {
            let outcome = solver.solve(&thetas[k]).unwrap();
            match (&outcome, &z_ref[k]) {
                (ReferenceOutcome::Solved(s), Some(z)) => {
                    let err = (&s.z - z).amax() / z.amax().max(1.0);
                    assert!(err <= tol.agreement, "{name}[{k}]: |z - z_ref| = {err:e}");
                    compared += 1;
                }
                (ReferenceOutcome::Infeasible { .. }, None) => {}
                (o, z) => panic!("{name}[{k}]: outcome {o:?} vs reference {z:?}"),
            }
        }
        assert!(compared > 0 || z_ref.iter().all(|z| z.is_none()), "{name}");
    }
}
