//! The online solver on the shared sequences: warm, cold and split solutions
//! match the files' `z_ref` (quadprog optima) to 1e-8, and every reported
//! optimum satisfies the KKT conditions.

use empc::kkt::kkt_residuals;
use empc::oass::sequence::{run_sequence, Strategy};
use empc::oass::{Budget, OnlineSolver, SolverOptions, Status};
use empc::{MpqpFile, Tolerances};

fn sequence(name: &str) -> MpqpFile {
    empc_testkit::read_shared("sequences", &format!("{name}.json"))
}

fn check_strategy(name: &str, strategy: Strategy) -> empc::oass::sequence::SequenceReport {
    let file = sequence(name);
    let thetas = file.thetas.as_ref().unwrap();
    let z_ref = file.z_ref.as_deref();
    let report = run_sequence(
        &file.problem,
        thetas,
        z_ref,
        strategy,
        &Tolerances::default(),
        SolverOptions::default(),
    )
    .unwrap();
    assert_eq!(report.changes.len(), thetas.len());
    assert!(
        report.z_ref_disagreements.is_empty(),
        "{name} {strategy:?}: feasibility disagrees with z_ref at {:?}",
        report.z_ref_disagreements
    );
    if let Some(err) = report.max_err_z_ref {
        assert!(err < 1e-8, "{name} {strategy:?}: max |z - z_ref| = {err:e}");
    }
    report
}

#[test]
fn warm_matches_z_ref_on_every_sequence() {
    for name in [
        "traffic2d-N3-strict-walk",
        "traffic2d-N3-inputonly-random",
        "traffic2d-N20-inputonly-random",
        "traffic2d-N3-strict-random",
        "randmpqp-n40-m120-p6",
    ] {
        let warm = check_strategy(name, Strategy::Warm);
        let cold = check_strategy(name, Strategy::Cold);
        // The point of the warm start (style guide): following the
        // homotopy from the previous optimum needs no more active-set
        // changes than starting every QP cold.
        let after_first =
            |r: &empc::oass::sequence::SequenceReport| -> usize { r.changes.iter().skip(1).sum() };
        assert!(
            after_first(&warm) <= after_first(&cold),
            "{name}: warm {} changes, cold {}",
            after_first(&warm),
            after_first(&cold)
        );
    }
}

#[test]
fn cold_and_split_match_z_ref() {
    let mut spread = false;
    for name in ["traffic2d-N3-strict-walk", "traffic2d-N3-inputonly-random"] {
        check_strategy(name, Strategy::Cold);
        let split = check_strategy(name, Strategy::Split { ns: 4 });
        // The split spreads work: where the sequence needs changes after
        // its first QP, the earlier intervals do some of them (on
        // inputonly-random one region holds every QP after the first).
        let totals = split.changes_total.unwrap();
        let needed: usize = totals.iter().skip(1).sum();
        let in_last: usize = split.changes.iter().skip(1).sum();
        assert!(
            needed == 0 || in_last < needed,
            "{name}: all {needed} changes fell in the last interval"
        );
        spread |= needed > 0;
    }
    assert!(spread, "no sequence needed changes after its first QP");
}

#[test]
fn every_warm_breakpoint_satisfies_kkt() {
    let file = sequence("traffic2d-N3-strict-walk");
    let qp = &file.problem;
    let tol = Tolerances::default();
    let thetas = file.thetas.as_ref().unwrap();
    let mut solver = OnlineSolver::new(qp, tol);
    solver.cold_start(&thetas[0]).unwrap();
    for theta in &thetas[1..100] {
        let h = solver.homotopy(theta, Budget::unlimited()).unwrap();
        assert_eq!(h.status, Status::Reached);
        for step in &h.steps {
            let r = kkt_residuals(qp, &step.theta_to, &step.z, &step.active_set, &step.lambda);
            assert!(r.max() < 1e-8, "{r:?} at {step:?}");
        }
    }
}

#[test]
fn refactorizing_after_every_change_changes_nothing() {
    let file = sequence("randmpqp-n40-m120-p6");
    let qp = &file.problem;
    let thetas = &file.thetas.as_ref().unwrap()[..200];
    let tol = Tolerances::default();
    let options = SolverOptions {
        refactorization_interval: 1,
        ..SolverOptions::default()
    };
    let mut updated = OnlineSolver::new(qp, tol);
    let mut rebuilt = OnlineSolver::with_options(qp, tol, options);
    updated.cold_start(&thetas[0]).unwrap();
    rebuilt.cold_start(&thetas[0]).unwrap();
    let mut refactorizations = 0;
    for theta in &thetas[1..] {
        let a = updated.advance(theta, Budget::unlimited()).unwrap();
        let b = rebuilt.advance(theta, Budget::unlimited()).unwrap();
        refactorizations += b.counters.refactorizations;
        assert_eq!(a.changes, b.changes);
        assert_eq!(updated.solution().active_set, rebuilt.solution().active_set);
        assert!((&updated.solution().z - &rebuilt.solution().z).amax() < 1e-10);
    }
    assert!(refactorizations > 0);
    assert!(updated.factor_reconstruction_error() < 1e-10);
}
