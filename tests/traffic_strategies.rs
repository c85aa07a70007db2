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

/// The second layout (the 2 x 2 grid) loads and runs a closed loop with
/// every strategy and fixed-time control, on the default plant and on the
/// deterministic plant with travel times; the strategies agree there too.
#[test]
fn the_grid_layout_runs_every_strategy() {
    use empc::traffic::closed_loop::FixedTime;
    use empc::traffic::plant::{Arrivals, PlantOptions, Travel};
    let net = Network::bundled("grid2x2").unwrap();
    let qp = condense(&net.mpc_spec()).unwrap();
    let tol = Tolerances::default();
    let settings = IntervalSettings {
        samples: 4,
        budget: 1,
    };
    for plant in [
        PlantOptions::default(),
        PlantOptions {
            arrivals: Arrivals::Deterministic,
            travel: Travel::FreeFlow,
        },
    ] {
        let scenario = Scenario::new(ScenarioKind::Random, 10, 2).with_plant(plant);
        let mut records = Vec::new();
        for strategy in Strategy::ALL {
            let mut c =
                MpcController::new(strategy, &qp, net.n_inputs, tol, settings, Some(&net)).unwrap();
            let r = run(&net, &scenario, &mut c).unwrap();
            assert_eq!(r.u.len(), 10);
            assert!(
                r.served > 0 && r.arrived >= r.served,
                "{plant:?} {strategy}"
            );
            records.push(r);
        }
        for r in &records[1..] {
            assert!(
                control_difference(&records[0], r) < 1e-6,
                "{plant:?}: {}",
                r.strategy
            );
        }
        let fixed = run(&net, &scenario, &mut FixedTime::new(&net)).unwrap();
        assert!(fixed.u.iter().all(|u| u.iter().all(|&g| g == 28.0)));
    }
}

/// With even fixed-time splits the tuc variant's reference adds only a
/// constant on the equality rows (sum (u - a)^2 = sum u^2 - 2 a sum u + ...),
/// so tuc and the equality row alone apply the same control.
#[test]
fn tuc_equals_the_equality_row_alone_with_even_splits() {
    use empc::traffic::network::{ControlVariant, CycleRow};
    let mut tuc = Network::toy();
    tuc.set_controller(ControlVariant::Tuc);
    let mut eq = Network::toy();
    eq.spec.cycle_row = CycleRow::Equality;
    let tol = Tolerances::default();
    let settings = IntervalSettings {
        samples: 1,
        budget: 1,
    };
    let scenario = Scenario::new(ScenarioKind::Random, 15, 4);
    let runs: Vec<_> = [&tuc, &eq]
        .iter()
        .map(|net| {
            let qp = condense(&net.mpc_spec()).unwrap();
            let mut c =
                MpcController::new(Strategy::Oass, &qp, net.n_inputs, tol, settings, None).unwrap();
            run(net, &scenario, &mut c).unwrap()
        })
        .collect();
    assert!(control_difference(&runs[0], &runs[1]) < 1e-6);
    assert_eq!(runs[0].queues, runs[1].queues);
    // Every junction uses its whole cycle.
    for u in &runs[0].u {
        for j in 0..tuc.spec.junctions.len() {
            let k = tuc.junction_first_input[j];
            assert!((u[k] + u[k + 1] - tuc.spec.cycle).abs() < 1e-6);
        }
    }
}

/// The tuc variant beats fixed-time control's TTS on the toy network on
/// every one of three seeds, in both scenarios, and the paper's
/// formulation does not (the measurement docs/traffic.md explains).
#[test]
fn tuc_beats_fixed_time_on_the_toy_network() {
    use empc::traffic::network::ControlVariant;
    use empc::traffic::plant::PlantOptions;
    use empc::traffic::quality::{tts_over_seeds, Candidate};
    let toy = Network::toy();
    let candidates = [
        Candidate::fixed(),
        Candidate::variant(&toy, ControlVariant::Paper),
        Candidate::variant(&toy, ControlVariant::Tuc),
    ];
    for kind in [ScenarioKind::Constant, ScenarioKind::Random] {
        let rows = tts_over_seeds(
            &toy,
            &candidates,
            kind,
            1200.0,
            40,
            1,
            3,
            PlantOptions::default(),
            Strategy::Oass,
            2,
            &Tolerances::default(),
        )
        .unwrap();
        let (fixed, paper, tuc) = (&rows[0], &rows[1], &rows[2]);
        for s in 0..3 {
            assert!(tuc.tts[s] < fixed.tts[s], "{kind} seed {}: {rows:?}", s + 1);
            assert!(
                paper.tts[s] > fixed.tts[s],
                "{kind} seed {}: {rows:?}",
                s + 1
            );
        }
        assert!(fixed.green_share.iter().all(|&g| (g - 100.0).abs() < 1e-9));
        assert!(tuc.green_share.iter().all(|&g| (g - 100.0).abs() < 1e-6));
        assert!(paper.green_share.iter().all(|&g| g < 90.0), "{rows:?}");
    }
}
