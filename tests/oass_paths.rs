//! Hand-made homotopies with known breakpoints and the degenerate cases of
//! issue 3: duplicate and parallel rows, a weakly active row, a vertex where
//! several rows become active at one tau, a path into an infeasible region
//! and back out, equality rows, and interruption by a change budget.

use empc::kkt::{affine_law, kkt_residuals, HessianFactor};
use empc::oass::{
    cold_solve, Budget, Event, Homotopy, OassError, OnlineSolver, SolverOptions, Status,
};
use empc::{ActiveSet, Mpqp, MpqpData, Tolerances};
use nalgebra::{DMatrix, DVector};

fn v(x: &[f64]) -> DVector<f64> {
    DVector::from_column_slice(x)
}

/// `min 1/2 |z|^2 - theta'z` (F = -I) subject to `G z <= w + S theta`.
fn tracking(g: &[f64], w: &[f64], s: &[f64], n: usize, equalities: Vec<usize>) -> Mpqp {
    let m = w.len();
    let data = MpqpData {
        h: DMatrix::identity(n, n),
        f: DVector::zeros(n),
        f_theta: -DMatrix::identity(n, n),
        g: DMatrix::from_row_slice(m, n, g),
        w: v(w),
        s_theta: DMatrix::from_row_slice(m, n, s),
        equalities,
        theta_a: DMatrix::zeros(0, n),
        theta_b: DVector::zeros(0),
    };
    Mpqp::new(data, &Tolerances::default()).unwrap()
}

/// Every step's end point is a KKT point of QP(theta_to) for its active set.
fn assert_kkt_path(qp: &Mpqp, h: &Homotopy) {
    for step in &h.steps {
        let r = kkt_residuals(qp, &step.theta_to, &step.z, &step.active_set, &step.lambda);
        assert!(r.max() < 1e-9, "{r:?} at {step:?}");
    }
}

fn events(h: &Homotopy) -> Vec<(Event, f64)> {
    h.steps
        .iter()
        .map(|s| (s.event.clone(), s.tau_to))
        .collect()
}

#[test]
fn one_breakpoint_each_way() {
    // z = min(theta, 1): the row enters at theta = 1, i.e. tau = 0.5 on 0 -> 2.
    let qp = tracking(&[1.0], &[1.0], &[0.0], 1, vec![]);
    let mut solver = OnlineSolver::new(&qp, Tolerances::default());
    solver.cold_start(&v(&[0.0])).unwrap();
    let h = solver.homotopy(&v(&[2.0]), Budget::unlimited()).unwrap();
    assert_eq!(
        events(&h),
        vec![(Event::Added { row: 0 }, 0.5), (Event::Reached, 1.0)]
    );
    assert_eq!(h.changes, 1);
    assert_kkt_path(&qp, &h);
    let sol = solver.solution();
    assert_eq!(sol.active_set, ActiveSet::from_rows([0]));
    assert!((sol.z[0] - 1.0).abs() < 1e-14 && (sol.lambda[0] - 1.0).abs() < 1e-14);
    let h = solver.homotopy(&v(&[0.0]), Budget::unlimited()).unwrap();
    assert_eq!(
        events(&h),
        vec![(Event::Removed { row: 0 }, 0.5), (Event::Reached, 1.0)]
    );
    assert!(solver.solution().z[0].abs() < 1e-14);
}

#[test]
fn duplicate_and_parallel_rows() {
    // Rows 0, 1 identical; row 2 the same hyperplane scaled by 2; row 3
    // parallel and never binding.
    let qp = tracking(
        &[1.0, 1.0, 2.0, 1.0],
        &[1.0, 1.0, 2.0, 1.5],
        &[0.0; 4],
        1,
        vec![],
    );
    let mut solver = OnlineSolver::new(&qp, Tolerances::default());
    solver.cold_start(&v(&[0.0])).unwrap();
    for target in [2.0, -1.0, 3.0, 1.0] {
        let h = solver.homotopy(&v(&[target]), Budget::unlimited()).unwrap();
        assert_eq!(h.status, Status::Reached);
        assert_kkt_path(&qp, &h);
        let expected = target.min(1.0);
        assert!((solver.solution().z[0] - expected).abs() < 1e-12);
        assert!(solver.solution().active_set.len() <= 1, "LICQ kept");
    }
}

#[test]
fn weakly_active_row_at_the_start() {
    // Cold start exactly on the breakpoint: the row is active with zero
    // multiplier or inactive with zero slack; both directions must work.
    let qp = tracking(&[1.0], &[1.0], &[0.0], 1, vec![]);
    for target in [0.0, 2.0] {
        let mut solver = OnlineSolver::new(&qp, Tolerances::default());
        solver.cold_start(&v(&[1.0])).unwrap();
        let h = solver.homotopy(&v(&[target]), Budget::unlimited()).unwrap();
        assert_eq!(h.status, Status::Reached);
        assert_kkt_path(&qp, &h);
        assert!((solver.solution().z[0] - f64::min(target, 1.0)).abs() < 1e-12);
    }
}

#[test]
fn vertex_with_dependent_rows() {
    // z1 <= 1, z2 <= 1, z1 + z2 <= 2 all pass through (1, 1), which the path
    // (0, 0) -> (2, 2) reaches at tau = 0.5: three rows, two dimensions.
    let qp = tracking(
        &[1.0, 0.0, 0.0, 1.0, 1.0, 1.0],
        &[1.0, 1.0, 2.0],
        &[0.0; 6],
        2,
        vec![],
    );
    let tol = Tolerances::default();
    let mut solver = OnlineSolver::new(&qp, tol);
    solver.cold_start(&v(&[0.0, 0.0])).unwrap();
    for target in [[2.0, 2.0], [3.0, 1.5], [0.5, 3.0], [-1.0, -1.0], [2.0, 2.0]] {
        let target = v(&target);
        let h = solver.homotopy(&target, Budget::unlimited()).unwrap();
        assert_eq!(h.status, Status::Reached);
        assert_kkt_path(&qp, &h);
        let (cold, _, _) = cold_solve(&qp, &target, &tol).unwrap();
        assert!((&solver.solution().z - &cold.z).amax() < 1e-12);
        // The region law of the reached active set gives the same z.
        let hf = HessianFactor::new(&qp);
        let law = affine_law(&qp, &hf, &solver.solution().active_set, &tol).unwrap();
        assert!((law.primal(&target) - &solver.solution().z).amax() < 1e-12);
    }
    // The first move crosses the vertex: all events at tau = 0.5.
    let mut solver = OnlineSolver::new(&qp, tol);
    solver.cold_start(&v(&[0.0, 0.0])).unwrap();
    let h = solver
        .homotopy(&v(&[2.0, 2.0]), Budget::unlimited())
        .unwrap();
    for (event, tau) in events(&h) {
        if event != Event::Reached {
            assert!((tau - 0.5).abs() < 1e-12, "{event:?} at {tau}");
        }
    }
}

#[test]
fn into_an_infeasible_region_and_back_out() {
    // z <= 1 and z >= theta: QP(theta) is feasible exactly for theta <= 1.
    let qp = tracking(&[1.0, -1.0], &[1.0, 0.0], &[0.0, -1.0], 1, vec![]);
    let mut solver = OnlineSolver::new(&qp, Tolerances::default());
    solver.cold_start(&v(&[0.5])).unwrap();
    let h = solver.homotopy(&v(&[2.0]), Budget::unlimited()).unwrap();
    match &h.status {
        Status::Infeasible { at_tau, rows } => {
            assert!((at_tau - 1.0 / 3.0).abs() < 1e-12, "{at_tau}");
            assert_eq!(rows, &vec![0, 1]);
        }
        other => panic!("expected infeasible, got {other:?}"),
    }
    assert_kkt_path(&qp, &h);
    // The solver holds the optimum at theta = 1, the edge of feasibility.
    assert!((solver.solution().theta[0] - 1.0).abs() < 1e-12);
    assert!((solver.solution().z[0] - 1.0).abs() < 1e-12);
    let h = solver.homotopy(&v(&[0.2]), Budget::unlimited()).unwrap();
    assert_eq!(h.status, Status::Reached);
    assert_kkt_path(&qp, &h);
    assert!((solver.solution().z[0] - 0.2).abs() < 1e-12);
    // A cold start at an infeasible theta is a typed error.
    assert!(matches!(
        solver.cold_start(&v(&[2.0])),
        Err(OassError::Infeasible { .. })
    ));
    assert!(matches!(
        solver.homotopy(&v(&[0.0]), Budget::unlimited()),
        Err(OassError::NotInitialized)
    ));
}

#[test]
fn equality_rows_stay_active() {
    // z1 + z2 = theta1 (equality), z1 <= 0.5.
    let qp = tracking(
        &[1.0, 1.0, 1.0, 0.0],
        &[0.0, 0.5],
        &[1.0, 0.0, 0.0, 0.0],
        2,
        vec![0],
    );
    let mut solver = OnlineSolver::new(&qp, Tolerances::default());
    solver.cold_start(&v(&[0.0, 0.0])).unwrap();
    for target in [[3.0, 1.0], [-2.0, 4.0], [1.0, -1.0]] {
        let h = solver.homotopy(&v(&target), Budget::unlimited()).unwrap();
        assert_eq!(h.status, Status::Reached);
        assert_kkt_path(&qp, &h);
        assert!(h.steps.iter().all(|s| s.active_set.contains(0)));
        assert!(h.steps.iter().all(|s| s.event != Event::Removed { row: 0 }));
    }
}

#[test]
fn budget_interrupts_and_a_new_target_continues() {
    // Two breakpoints on 0 -> 3: z1 <= 1 at tau = 1/3, z2 <= 2 at tau = 2/3.
    let qp = tracking(&[1.0, 0.0, 0.0, 1.0], &[1.0, 2.0], &[0.0; 4], 2, vec![]);
    let tol = Tolerances::default();
    let mut solver = OnlineSolver::new(&qp, tol);
    solver.cold_start(&v(&[0.0, 0.0])).unwrap();
    let h = solver
        .homotopy(&v(&[3.0, 3.0]), Budget::changes(1))
        .unwrap();
    match h.status {
        Status::BudgetSpent { at_tau } => assert!((at_tau - 2.0 / 3.0).abs() < 1e-12),
        ref other => panic!("expected an interruption, got {other:?}"),
    }
    assert_eq!(h.changes, 1);
    assert_eq!(h.steps.last().unwrap().event, Event::Interrupted);
    assert_kkt_path(&qp, &h);
    let sol = solver.solution().clone();
    let r = kkt_residuals(&qp, &sol.theta, &sol.z, &sol.active_set, &sol.lambda);
    assert!(r.max() < 1e-12);
    assert!((&sol.theta - v(&[2.0, 2.0])).amax() < 1e-12);
    // Continue toward a different target.
    let target = v(&[-1.0, 2.5]);
    let h = solver.homotopy(&target, Budget::unlimited()).unwrap();
    assert_eq!(h.status, Status::Reached);
    let (cold, _, _) = cold_solve(&qp, &target, &tol).unwrap();
    assert!((&solver.solution().z - &cold.z).amax() < 1e-12);
    // A zero budget still moves as far as no change is needed.
    let h = solver
        .homotopy(&v(&[3.0, 2.5]), Budget::changes(0))
        .unwrap();
    assert!(matches!(h.status, Status::BudgetSpent { at_tau } if (at_tau - 0.5).abs() < 1e-12));
}

#[test]
fn step_cap_ends_in_an_error_not_a_hang() {
    let qp = tracking(&[1.0, 0.0, 0.0, 1.0], &[1.0, 2.0], &[0.0; 4], 2, vec![]);
    let options = SolverOptions {
        max_steps: Some(1),
        ..SolverOptions::default()
    };
    let mut solver = OnlineSolver::with_options(&qp, Tolerances::default(), options);
    solver.cold_start(&v(&[0.0, 0.0])).unwrap();
    assert!(matches!(
        solver.cold_start(&v(&[3.0, 3.0])),
        Err(OassError::StepLimit { steps: 1 })
    ));
}

#[test]
fn bad_theta_is_named() {
    let qp = tracking(&[1.0], &[1.0], &[0.0], 1, vec![]);
    let mut solver = OnlineSolver::new(&qp, Tolerances::default());
    let err = solver.cold_start(&v(&[0.0, 1.0])).unwrap_err();
    assert!(err.to_string().contains("theta"), "{err}");
    let err = solver.cold_start(&v(&[f64::NAN])).unwrap_err();
    assert!(err.to_string().contains("theta"), "{err}");
    solver.cold_start(&v(&[0.0])).unwrap();
}

/// Regression (found by tests/oass_properties.rs): a cold start adds rows 1
/// and 2 at zero length, after which row 1's multiplier must leave. An early
/// anti-cycling rule forbade removing a row added in the same run of
/// zero-length steps and returned a point with a negative multiplier; the
/// guard now acts only after an active set repeats.
#[test]
fn regression_cold_start_removes_a_row_it_just_added() {
    let data = MpqpData {
        h: DMatrix::from_row_slice(
            2,
            2,
            &[
                1.0824194343323017,
                0.7852012040206985,
                0.7852012040206985,
                0.8292064657128602,
            ],
        ),
        f: DVector::zeros(2),
        f_theta: DMatrix::from_row_slice(2, 1, &[0.0, 0.5032762929465123]),
        g: DMatrix::from_row_slice(
            2,
            2,
            &[
                -0.9732360580830132,
                0.7407249109209597,
                -0.24565909673747108,
                -0.09632811360118747,
            ],
        ),
        w: v(&[0.1, 0.8469052121250399]),
        s_theta: DMatrix::from_row_slice(2, 1, &[0.35817871426810566, 0.9011503736889596]),
        equalities: vec![],
        theta_a: DMatrix::zeros(0, 1),
        theta_b: DVector::zeros(0),
    };
    let tol = Tolerances::default();
    let qp = Mpqp::new(data, &tol).unwrap();
    let theta = v(&[-1.974032440101699]);
    let (sol, changes, _) = cold_solve(&qp, &theta, &tol).unwrap();
    let r = kkt_residuals(&qp, &theta, &sol.z, &sol.active_set, &sol.lambda);
    assert!(r.max() < 1e-12, "{r:?}");
    assert_eq!(sol.active_set, ActiveSet::from_rows([1]));
    assert_eq!(changes, 3);
}
