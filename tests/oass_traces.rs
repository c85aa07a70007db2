//! Traces written by the online solver pass the verifier's homotopy checks
//! (`empc_verify::homotopy::check_trace`: KKT at every breakpoint and step
//! middle, Clarabel agreement, continuity, events, termination,
//! infeasibility), on the traffic walk and on a path into an infeasible
//! region, including after a JSON round trip.

use empc::oass::{Budget, OnlineSolver};
use empc::trace::Trace;
use empc::{Mpqp, MpqpData, Tolerances};
use empc_verify::homotopy::check_trace;
use empc_verify::reference::ReferenceSolver;
use empc_verify::report::Report;
use nalgebra::{DMatrix, DVector};

fn check(qp: &Mpqp, traces: &[Trace]) -> Report {
    let tol = Tolerances::default();
    let mut reference = ReferenceSolver::new(qp, &tol).unwrap();
    let mut report = Report::new();
    for (k, trace) in traces.iter().enumerate() {
        let text = serde_json::to_string(trace).unwrap();
        let back: Trace = serde_json::from_str(&text).unwrap();
        assert_eq!(&back, trace);
        check_trace(
            qp,
            &back,
            &tol,
            &mut reference,
            &format!("path {k}"),
            &mut report,
        )
        .unwrap();
    }
    report
}

#[test]
fn traffic_walk_traces_pass_the_verifier() {
    let file = empc_testkit::read_shared("sequences", "traffic2d-N3-strict-walk.json");
    let qp = &file.problem;
    let thetas = file.thetas.as_ref().unwrap();
    let mut solver = OnlineSolver::new(qp, Tolerances::default());
    solver.cold_start(&thetas[0]).unwrap();
    let mut traces = Vec::new();
    // The moves with active-set changes, and a few without.
    for pair in thetas.windows(2).take(150) {
        let initial = solver.solution().clone();
        let h = solver.homotopy(&pair[1], Budget::unlimited()).unwrap();
        if h.changes > 0 || traces.len() < 5 {
            traces.push(h.to_trace(&pair[0], &pair[1], &initial, &file.name));
        }
    }
    let report = check(qp, &traces);
    assert!(report.ok(), "{:?}", report.failures());
}

#[test]
fn infeasible_and_interrupted_traces_pass_the_verifier() {
    // z <= 1 and z >= theta (feasible for theta <= 1), plus z2 <= theta.
    let data = MpqpData {
        h: DMatrix::identity(2, 2),
        f: DVector::zeros(2),
        f_theta: DMatrix::from_row_slice(2, 1, &[-1.0, -1.0]),
        g: DMatrix::from_row_slice(3, 2, &[1.0, 0.0, -1.0, 0.0, 0.0, 1.0]),
        w: DVector::from_vec(vec![1.0, 0.0, 0.5]),
        s_theta: DMatrix::from_row_slice(3, 1, &[0.0, -1.0, 0.0]),
        equalities: vec![],
        theta_a: DMatrix::zeros(0, 1),
        theta_b: DVector::zeros(0),
    };
    let qp = Mpqp::new(data, &Tolerances::default()).unwrap();
    let mut solver = OnlineSolver::new(&qp, Tolerances::default());
    let theta = |x: f64| DVector::from_vec(vec![x]);
    solver.cold_start(&theta(-1.0)).unwrap();
    let mut traces = Vec::new();
    for (target, budget) in [
        (2.0, Budget::unlimited()),
        (-1.0, Budget::changes(1)),
        (-2.0, Budget::unlimited()),
    ] {
        let initial = solver.solution().clone();
        let from = initial.theta.clone();
        let h = solver.homotopy(&theta(target), budget).unwrap();
        traces.push(h.to_trace(&from, &theta(target), &initial, "hand-made"));
    }
    let report = check(&qp, &traces);
    assert!(report.ok(), "{:?}", report.failures());
    assert!(report.count("homotopy.infeasibility").checked > 0);
}
