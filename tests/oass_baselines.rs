//! The paper's "traditional" baseline, the primal active-set method started
//! cold from a phase-1 point, solves the same QPs to the same optimum as the
//! online solver's cold start and as Clarabel: KKT residuals, z and the
//! objective, and the same feasibility verdicts.

use empc::kkt::kkt_residuals;
use empc::oass::primal::primal_active_set_solve;
use empc::oass::{cold_solve, OassError};
use empc::{Mpqp, Tolerances};
use empc_verify::reference::{solve_reference, ReferenceOutcome};
use nalgebra::DVector;

fn objective(qp: &Mpqp, theta: &DVector<f64>, z: &DVector<f64>) -> f64 {
    0.5 * z.dot(&(qp.h() * z)) + (qp.f() + qp.f_theta() * theta).dot(z)
}

fn check_sequence(name: &str, count: usize) -> (usize, usize) {
    let tol = Tolerances::default();
    let file = empc_testkit::read_shared("sequences", &format!("{name}.json"));
    let qp = &file.problem;
    let (mut solved, mut infeasible) = (0, 0);
    for theta in file.thetas.as_ref().unwrap().iter().take(count) {
        let primal = primal_active_set_solve(qp, theta, &tol);
        let cold = cold_solve(qp, theta, &tol);
        let reference = solve_reference(qp, theta, &tol).unwrap();
        match (primal, cold) {
            (Ok((p, counters)), Ok((c, _, _))) => {
                let r = kkt_residuals(qp, theta, &p.z, &p.active_set, &p.lambda);
                assert!(r.max() < 1e-8, "{name}: primal KKT {r:?}");
                assert!((&p.z - &c.z).amax() < 1e-8, "{name}: primal vs cold z");
                let ReferenceOutcome::Solved(s) = reference else {
                    panic!("{name}: Clarabel did not solve a feasible QP: {reference:?}");
                };
                let scale = 1.0_f64.max(s.z.amax());
                assert!(
                    (&p.z - &s.z).amax() < 1e-5 * scale,
                    "{name}: primal vs Clarabel z"
                );
                let (fp, fs) = (objective(qp, theta, &p.z), s.objective);
                assert!(
                    (fp - fs).abs() < 1e-6 * 1.0_f64.max(fs.abs()),
                    "{fp} vs {fs}"
                );
                assert!(counters.iterations >= 1);
                solved += 1;
            }
            (Err(OassError::Infeasible { .. }), Err(OassError::Infeasible { .. })) => {
                assert!(matches!(reference, ReferenceOutcome::Infeasible { .. }));
                infeasible += 1;
            }
            (p, c) => panic!("{name}: verdicts differ: primal {p:?}, cold {c:?}"),
        }
    }
    (solved, infeasible)
}

#[test]
fn primal_baseline_agrees_on_the_traffic_sequences() {
    let (solved, _) = check_sequence("traffic2d-N3-strict-walk", 40);
    assert!(solved > 0);
    // Every QP of this sequence is infeasible (z_ref all null): the three
    // solvers must say so.
    let (_, infeasible) = check_sequence("traffic2d-N3-strict-random", 20);
    assert_eq!(infeasible, 20);
    let (solved, _) = check_sequence("traffic2d-N3-inputonly-random", 20);
    assert!(solved > 0);
    let (solved, _) = check_sequence("traffic2d-N20-inputonly-random", 10);
    assert!(solved > 0);
}

#[test]
fn primal_baseline_agrees_on_the_random_mpqp() {
    let (solved, _) = check_sequence("randmpqp-n40-m120-p6", 10);
    assert!(solved > 0);
}
