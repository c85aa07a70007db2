//! The cycling guard on problems that cycle without it.
//!
//! All rows pass through z = 0 at theta = 0 (`w = 0`), so the path
//! theta = -1 -> 1 meets a vertex where up to ten rows in four dimensions are
//! tight at once. These three instances were found by a seeded random search
//! over small integer problems of this shape (38 of 200000 cycled): without
//! the guard the zero-length steps at tau = 0.5 revisit an active set
//! forever and the step cap ends the call; with it the homotopy reaches the
//! target, and the result is the optimum (KKT, Clarabel, a cold start).

use empc::kkt::kkt_residuals;
use empc::oass::{cold_solve, Budget, OassError, OnlineSolver, SolverOptions, Status};
use empc::{Mpqp, MpqpData, Tolerances};
use empc_verify::reference::solve_reference;
use nalgebra::{DMatrix, DVector};

/// (H, F, G, S), column-major, n = 4, p = 1, f = 0, w = 0.
type Instance = (
    &'static [f64],
    &'static [f64],
    &'static [f64],
    &'static [f64],
);

const INSTANCES: [Instance; 3] = [
    (
        &[
            11.0, -9.0, 7.0, -5.0, -9.0, 19.0, 0.0, 12.0, 7.0, 0.0, 19.0, 3.0, -5.0, 12.0, 3.0,
            10.0,
        ],
        &[-1.0, 2.0, -2.0, -1.0],
        &[
            0.0, 0.0, -1.0, 1.0, -3.0, -2.0, 3.0, -2.0, -2.0, -1.0, 3.0, 2.0, -1.0, 1.0, -3.0,
            -1.0, 3.0, -1.0, -2.0, 0.0, -3.0, 2.0, 1.0, 0.0, 1.0, 1.0, -1.0, -1.0, -1.0, -2.0, 1.0,
            1.0, 0.0, 2.0, 2.0, -2.0, 3.0, 2.0, -2.0, 0.0,
        ],
        &[-2.0, -1.0, 2.0, 0.0, 1.0, 0.0, 2.0, -2.0, 0.0, 1.0],
    ),
    (
        &[
            6.0, 6.0, 0.0, -4.0, 6.0, 22.0, -12.0, -3.0, 0.0, -12.0, 14.0, -4.0, -4.0, -3.0, -4.0,
            10.0,
        ],
        &[1.0, 1.0, 2.0, -2.0],
        &[
            2.0, 0.0, -2.0, -2.0, 2.0, -2.0, 0.0, -1.0, -2.0, -3.0, -1.0, -1.0, -1.0, 0.0, -1.0,
            -1.0, 0.0, -1.0, -3.0, 0.0, 2.0, 2.0, 2.0, 1.0, -2.0, -1.0, 2.0, 0.0, -2.0, 3.0, 1.0,
            2.0, -2.0, 0.0, 1.0, 1.0, 0.0, -1.0, -1.0, 0.0,
        ],
        &[0.0, -2.0, -1.0, 0.0, 3.0, -3.0, 2.0, -2.0, 2.0, -1.0],
    ),
    (
        &[
            19.0, -3.0, -11.0, 9.0, -3.0, 15.0, 13.0, 3.0, -11.0, 13.0, 19.0, -4.0, 9.0, 3.0, -4.0,
            11.0,
        ],
        &[-3.0, 1.0, -1.0, 2.0],
        &[
            -1.0, 0.0, -2.0, 2.0, 0.0, 2.0, 2.0, -3.0, 1.0, -3.0, -1.0, 0.0, 3.0, -1.0, -1.0, -3.0,
            -2.0, -2.0, -2.0, 2.0, 0.0, 2.0, 2.0, 2.0, 2.0, 1.0, 2.0, -2.0, 1.0, 1.0, -1.0, -1.0,
        ],
        &[1.0, 1.0, -1.0, -2.0, 2.0, 1.0, -1.0, -1.0],
    ),
];

fn problem(inst: &Instance) -> Mpqp {
    let (h, f_theta, g, s) = *inst;
    let m = s.len();
    let data = MpqpData {
        h: DMatrix::from_column_slice(4, 4, h),
        f: DVector::zeros(4),
        f_theta: DMatrix::from_column_slice(4, 1, f_theta),
        g: DMatrix::from_column_slice(m, 4, g),
        w: DVector::zeros(m),
        s_theta: DMatrix::from_column_slice(m, 1, s),
        equalities: vec![],
        theta_a: DMatrix::zeros(0, 1),
        theta_b: DVector::zeros(0),
    };
    Mpqp::new(data, &Tolerances::default()).unwrap()
}

fn solver(qp: &Mpqp, anti_cycling: bool) -> OnlineSolver {
    let options = SolverOptions {
        anti_cycling,
        max_steps: Some(200),
        ..SolverOptions::default()
    };
    let mut solver = OnlineSolver::with_options(qp, Tolerances::default(), options);
    solver.cold_start(&DVector::from_vec(vec![-1.0])).unwrap();
    solver
}

#[test]
fn without_the_guard_the_vertex_cycles() {
    for inst in &INSTANCES {
        let qp = problem(inst);
        let mut s = solver(&qp, false);
        let err = s
            .homotopy(&DVector::from_vec(vec![1.0]), Budget::unlimited())
            .unwrap_err();
        assert_eq!(err, OassError::StepLimit { steps: 200 });
    }
}

#[test]
fn with_the_guard_the_path_reaches_the_optimum() {
    let tol = Tolerances::default();
    for inst in &INSTANCES {
        let qp = problem(inst);
        let target = DVector::from_vec(vec![1.0]);
        let mut s = solver(&qp, true);
        let h = s.homotopy(&target, Budget::unlimited()).unwrap();
        assert_eq!(h.status, Status::Reached);
        assert!(h.counters.cycles_detected > 0 && h.counters.least_index_steps > 0);
        for step in &h.steps {
            let r = kkt_residuals(&qp, &step.theta_to, &step.z, &step.active_set, &step.lambda);
            assert!(r.max() < 1e-9, "{r:?} at {step:?}");
        }
        let sol = s.solution();
        let (cold, _, _) = cold_solve(&qp, &target, &tol).unwrap();
        assert!((&cold.z - &sol.z).amax() < 1e-9);
        let reference = solve_reference(&qp, &target, &tol).unwrap();
        let rz = &reference.solution().expect("Clarabel solves QP(1)").z;
        assert!((rz - &sol.z).amax() / 1.0f64.max(rz.amax()) < tol.agreement);
    }
}
