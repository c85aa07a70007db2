//! The strategies of the paper's Section 4.2 apply the same control: the
//! same QP optimum at every cycle end, so the same green times and the same
//! plant trajectory; and their applied optimum satisfies the KKT conditions.

use empc::mpc::condense;
use empc::traffic::closed_loop::run;
use empc::traffic::report::control_difference;
use empc::traffic::scenario::{Scenario, ScenarioKind};
use empc::traffic::strategies::{IntervalSettings, MpcController, Strategy};
use empc::traffic::Network;
use empc::Tolerances;

#[test]
fn all_strategies_apply_the_same_control() {
    let net = Network::toy();
    let spec = net.mpc_spec();
    let qp = condense(&spec).unwrap();
    let tol = Tolerances::default();
    for kind in [ScenarioKind::Constant, ScenarioKind::Random] {
        let scenario = Scenario::new(kind, 12, 5);
        let settings = IntervalSettings {
            samples: 6,
            budget: 1,
        };
        let mut records = Vec::new();
        for strategy in Strategy::ALL {
            let mut c =
                MpcController::new(strategy, &qp, net.n_inputs, tol, settings, Some(&net)).unwrap();
            records.push(run(&net, &scenario, &mut c).unwrap());
        }
        for r in &records[1..] {
            let du = control_difference(&records[0], r);
            assert!(
                du < 1e-6,
                "{kind}: {} differs from mpc by {du:e} s",
                r.strategy
            );
            assert_eq!(
                r.queues, records[0].queues,
                "{kind}: {} changed the plant trajectory",
                r.strategy
            );
        }
        // The MPC is not trivial: the green times react to the queues.
        let first = &records[0].u;
        assert!(
            first.iter().any(|u| u != &first[first.len() - 1]),
            "{kind}: constant control"
        );
        // The interval strategy spends work inside the cycle: at some cycle
        // the earlier intervals did changes, not only the last one.
        assert!(
            records[2]
                .changes_total
                .iter()
                .zip(&records[2].changes)
                .any(|(total, last)| total > last),
            "{kind}: every change of {} fell in the last interval",
            records[2].strategy
        );
    }
}

/// The solver options of the study give KKT points on the traffic QPs at
/// sampled queues, many of them near zero (degenerate: slack and lower-bound
/// rows tight together), where the default anti-cycling guard did not.
#[test]
fn study_options_give_kkt_points_on_degenerate_traffic_qps() {
    use empc::kkt::kkt_residuals;
    use empc::oass::OnlineSolver;
    use empc::traffic::strategies::study_options;
    use nalgebra::DVector;
    use rand::{Rng, SeedableRng};
    let tol = Tolerances::default();
    let qp = condense(&Network::toy().mpc_spec()).unwrap();
    let mut solver = OnlineSolver::with_options(&qp, tol, study_options());
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    for k in 0..60 {
        let top = if k % 2 == 0 { 100.0 } else { 8.0 };
        let theta = DVector::from_fn(qp.p(), |_, _| rng.random_range(0.0..top));
        solver.cold_start(&theta).unwrap();
        let s = solver.solution();
        let res = kkt_residuals(&qp, &theta, &s.z, &s.active_set, &s.lambda);
        assert!(
            res.max() <= tol.kkt,
            "theta {:?}: {res:?}",
            theta.as_slice()
        );
    }
}
