//! The wall-clock budget of the online solver, measured by an injected
//! clock ([`TickClock`]: every reading advances it by one tick), so that
//! where a call stops depends on its steps, never on the machine's speed.
//! Continuing towards the same target after each interruption ends at the
//! optimum an unlimited call reaches, with the same active-set changes.

use std::time::Duration;

use empc::kkt::kkt_residuals;
use empc::oass::{Budget, Event, OnlineSolver, Status, TickClock};
use empc::{Mpqp, MpqpData, Tolerances};
use nalgebra::{DMatrix, DVector};

const TICK: Duration = Duration::from_micros(10);

/// `min 1/2 |z|^2 - theta'z` with `z1 <= 1`, `z2 <= 2`: on theta 0 -> (3, 3)
/// row 0 enters at tau = 1/3, row 1 at tau = 2/3.
fn two_breakpoints() -> Mpqp {
    let data = MpqpData {
        h: DMatrix::identity(2, 2),
        f: DVector::zeros(2),
        f_theta: -DMatrix::identity(2, 2),
        g: DMatrix::identity(2, 2),
        w: DVector::from_vec(vec![1.0, 2.0]),
        s_theta: DMatrix::zeros(2, 2),
        equalities: vec![],
        theta_a: DMatrix::zeros(0, 2),
        theta_b: DVector::zeros(0),
    };
    Mpqp::new(data, &Tolerances::default()).unwrap()
}

#[test]
fn a_deadline_of_one_tick_allows_one_step_per_call() {
    let qp = two_breakpoints();
    let mut solver = OnlineSolver::new(&qp, Tolerances::default());
    solver.cold_start(&DVector::zeros(2)).unwrap();
    let target = DVector::from_vec(vec![3.0, 3.0]);
    let mut clock = TickClock::new(TICK);
    let h = solver
        .homotopy_with_clock(&target, Budget::time(TICK), &mut clock)
        .unwrap();
    // One step (row 0 added at tau = 1/3), then the deadline, read between steps.
    assert!(
        matches!(h.status, Status::DeadlinePassed { at_tau } if (at_tau - 1.0 / 3.0).abs() < 1e-12)
    );
    assert_eq!(h.changes, 1);
    assert_eq!(h.counters.steps, 1);
    assert_eq!(clock.readings(), 2);
    assert_eq!(h.steps[0].event, Event::Added { row: 0 });
    let last = h.steps.last().unwrap();
    assert_eq!(last.event, Event::Interrupted);
    assert_eq!(last.tau_from, last.tau_to);
    let sol = solver.solution();
    assert!((&sol.theta - DVector::from_vec(vec![1.0, 1.0])).amax() < 1e-12);
    let r = kkt_residuals(&qp, &sol.theta, &sol.z, &sol.active_set, &sol.lambda);
    assert!(r.max() < 1e-12, "{r:?}");
    // Two more calls: row 1 at the old tau 2/3, then the target.
    let h = solver
        .homotopy_with_clock(&target, Budget::time(TICK), &mut clock)
        .unwrap();
    assert!(matches!(h.status, Status::DeadlinePassed { .. }));
    assert_eq!(h.steps[0].event, Event::Added { row: 1 });
    let h = solver
        .homotopy_with_clock(&target, Budget::time(TICK), &mut clock)
        .unwrap();
    assert_eq!(h.status, Status::Reached);
    assert_eq!(h.changes, 0);
    // A zero limit still makes the first step of a call; no limit reads no clock.
    let back = DVector::zeros(2);
    let h = solver
        .homotopy_with_clock(&back, Budget::time(Duration::ZERO), &mut clock)
        .unwrap();
    assert_eq!(h.counters.steps, 1);
    let readings = clock.readings();
    let h = solver
        .homotopy_with_clock(&back, Budget::unlimited(), &mut clock)
        .unwrap();
    assert_eq!(h.status, Status::Reached);
    assert_eq!(clock.readings(), readings);
}

#[test]
fn interrupted_calls_continue_to_the_unlimited_optimum() {
    let tol = Tolerances::default();
    let file = empc_testkit::read_shared("sequences", "randmpqp-n40-m120-p6.json");
    let thetas = file.thetas.as_ref().unwrap();
    let qp = &file.problem;
    let mut reference = OnlineSolver::new(qp, tol);
    let mut timed = OnlineSolver::new(qp, tol);
    reference.cold_start(&thetas[0]).unwrap();
    timed.cold_start(&thetas[0]).unwrap();
    let mut clock = TickClock::new(TICK);
    let limit_steps = 3;
    let budget = Budget::time(TICK * limit_steps as u32);
    let mut interruptions = 0;
    for theta in thetas.iter().skip(1).take(10) {
        let full = reference.advance(theta, Budget::unlimited()).unwrap();
        assert_eq!(full.status, Status::Reached);
        let mut changes = 0;
        loop {
            let adv = timed.advance_with_clock(theta, budget, &mut clock).unwrap();
            assert!(adv.counters.steps <= limit_steps);
            changes += adv.changes;
            let sol = timed.solution();
            let r = kkt_residuals(qp, &sol.theta, &sol.z, &sol.active_set, &sol.lambda);
            assert!(r.max() < 1e-8, "{r:?}");
            match adv.status {
                Status::Reached => break,
                Status::DeadlinePassed { .. } => interruptions += 1,
                other => panic!("unexpected {other:?}"),
            }
        }
        assert_eq!(changes, full.changes);
        assert_eq!(timed.solution().active_set, reference.solution().active_set);
        assert!((&timed.solution().z - &reference.solution().z).amax() < 1e-9);
    }
    assert!(
        interruptions > 0,
        "the limit never bit: the test shows nothing"
    );
}
