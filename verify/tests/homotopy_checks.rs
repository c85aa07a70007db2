//! Homotopy checks on traces built from region laws: clean traces verify
//! clean, and each injected fault (a wrong breakpoint tau, a wrong event
//! row, a skipped step, a wrong terminal claim) is reported by the check
//! meant for it.

mod common;

use common::{feasible_pair, law_trace, load};
use empc::trace::{Trace, TraceEvent};
use empc::Tolerances;
use empc_verify::homotopy::check;
use empc_verify::{check_trace, ReferenceSolver, Report};
use nalgebra::DVector;

fn verify(file: &empc::MpqpFile, trace: &Trace) -> Report {
    let tol = Tolerances::default();
    let mut solver = ReferenceSolver::new(&file.problem, &tol).unwrap();
    let mut report = Report::new();
    check_trace(
        &file.problem,
        trace,
        &tol,
        &mut solver,
        "path 0",
        &mut report,
    )
    .unwrap();
    report
}

/// A traffic2d-N2 trace with at least two active-set changes.
fn traffic_trace() -> (empc::MpqpFile, Trace) {
    let file = load("traffic2d-N2.json");
    let (a, b) = feasible_pair(&file.problem, 0);
    let trace = law_trace(&file.problem, &a, &b);
    assert!(trace.steps.len() >= 3, "{} steps", trace.steps.len());
    (file, trace)
}

fn first_added_step(trace: &Trace) -> usize {
    trace
        .steps
        .iter()
        .position(|s| matches!(s.event, TraceEvent::Added { .. }) && s.tau_to > s.tau_from)
        .expect("a step that adds a row")
}

#[test]
fn clean_traces_verify_clean_on_shared_problems() {
    for name in [
        "traffic2d-N2.json",
        "traffic2d-N3.json",
        "rand4x2-s4-N2.json",
        "dblint-N5.json",
    ] {
        let file = load(name);
        for axis in 0..file.problem.p().min(2) {
            let (a, b) = feasible_pair(&file.problem, axis);
            let trace = law_trace(&file.problem, &a, &b);
            let report = verify(&file, &trace);
            assert!(report.ok(), "{name} axis {axis}:\n{report}");
            assert!(report.count(check::KKT).checked > 2 * trace.steps.len());
            assert_eq!(report.count(check::TERMINATION).failed, 0);
        }
    }
}

#[test]
fn wrong_breakpoint_tau_is_caught() {
    let (file, trace) = traffic_trace();
    let k = first_added_step(&trace);
    // Move the breakpoint later, keeping taus monotone and contiguous, z as written.
    let mut bad = trace.clone();
    let shift = 0.25 * (bad.steps[k + 1].tau_to - bad.steps[k].tau_to);
    bad.steps[k].tau_to += shift;
    bad.steps[k + 1].tau_from += shift;
    let report = verify(&file, &bad);
    assert!(report.count(check::KKT).failed > 0, "{report}");
    assert!(report.count(check::REFERENCE_Z).failed > 0, "{report}");
    assert!(report
        .failures()
        .iter()
        .any(|f| f.location.contains(&format!("step {k} end"))));

    // The same shift with z and lambda recomputed from the step's own law:
    // now the point is the law's, but the added row is past its bound.
    let qp = &file.problem;
    let hf = empc_verify::kkt::HessianFactor::new(qp);
    let law =
        empc_verify::kkt::affine_law(qp, &hf, &bad.steps[k].active_set, &Tolerances::default())
            .unwrap();
    let theta = bad.theta_at(bad.steps[k].tau_to);
    bad.steps[k].z = law.primal(&theta);
    bad.steps[k].lambda = law.dual(&theta);
    let report = verify(&file, &bad);
    assert!(
        report
            .failures_of(check::EVENT)
            .any(|f| f.message.contains("not on its bound")),
        "{report}"
    );
}

#[test]
fn wrong_event_row_is_caught() {
    let (file, trace) = traffic_trace();
    let k = first_added_step(&trace);
    let mut bad = trace.clone();
    let TraceEvent::Added { row } = bad.steps[k].event else {
        unreachable!()
    };
    // Another inequality row, inactive during the step.
    let other = file
        .problem
        .qp_rows()
        .find(|&r| {
            r != row
                && !bad.steps[k].active_set.contains(r)
                && !bad.steps[k + 1].active_set.contains(r)
        })
        .unwrap();
    bad.steps[k].event = TraceEvent::Added { row: other };
    let report = verify(&file, &bad);
    let events: Vec<_> = report.failures_of(check::EVENT).collect();
    assert!(
        events
            .iter()
            .any(|f| f.message.contains("not on its bound")),
        "{report}"
    );
    assert!(
        events.iter().any(|f| f.message.contains("does not follow")),
        "{report}"
    );
    // Everything else about the trace is right.
    assert_eq!(report.count(check::KKT).failed, 0, "{report}");
}

#[test]
fn skipped_step_is_caught() {
    let (file, trace) = traffic_trace();
    let mut bad = trace.clone();
    bad.steps.remove(1);
    let report = verify(&file, &bad);
    assert!(report.count(check::CONTINUITY).failed > 0, "{report}");
    assert!(report.count(check::EVENT).failed > 0, "{report}");
}

#[test]
fn false_terminal_claims_are_caught() {
    let (file, trace) = traffic_trace();
    // "Reached" claimed early: drop the last step and relabel.
    let mut bad = trace.clone();
    bad.steps.pop();
    bad.steps.last_mut().unwrap().event = TraceEvent::Reached;
    let report = verify(&file, &bad);
    assert!(report.count(check::TERMINATION).failed > 0, "{report}");
    // "Infeasible" claimed where the target is feasible.
    let mut bad = trace.clone();
    bad.steps.pop();
    bad.steps.last_mut().unwrap().event = TraceEvent::Infeasible { rows: vec![0] };
    let report = verify(&file, &bad);
    assert!(report.count(check::INFEASIBILITY).failed > 0, "{report}");
    // No terminal event at all.
    let mut bad = trace;
    bad.steps.pop();
    let report = verify(&file, &bad);
    assert!(report.count(check::TERMINATION).failed > 0, "{report}");
}

#[test]
fn infeasible_path_verifies_when_true() {
    // traffic2d-N2 from a feasible theta to one far outside the feasible set.
    let file = load("traffic2d-N2.json");
    let (a, _) = feasible_pair(&file.problem, 0);
    let b = DVector::from_vec(vec![400.0, 400.0]);
    let trace = law_trace(&file.problem, &a, &b);
    assert!(matches!(
        trace.steps.last().unwrap().event,
        TraceEvent::Infeasible { .. }
    ));
    let report = verify(&file, &trace);
    assert!(report.ok(), "{report}");
    assert_eq!(report.count(check::INFEASIBILITY).checked, 2);
}

#[test]
fn malformed_trace_is_bad_input() {
    let (file, mut trace) = traffic_trace();
    trace.steps[0].event = TraceEvent::Added { row: 10_000 };
    let tol = Tolerances::default();
    let mut solver = ReferenceSolver::new(&file.problem, &tol).unwrap();
    let err = check_trace(
        &file.problem,
        &trace,
        &tol,
        &mut solver,
        "",
        &mut Report::new(),
    )
    .unwrap_err();
    assert!(err.to_string().contains("steps[0].event"), "{err}");
}

#[test]
fn naive_tracers_false_infeasibility_is_caught() {
    // On ppopt-gen-x4-t2-m10-s1 the law tracer meets a row that depends on
    // the active rows and, lacking qpOASES' exchange rule, declares the
    // path infeasible although the target is feasible: a real solver bug of
    // the kind the verifier exists for.
    let file = load("ppopt-gen-x4-t2-m10-s1.json");
    let (a, b) = feasible_pair(&file.problem, 0);
    let trace = law_trace(&file.problem, &a, &b);
    assert!(matches!(
        trace.steps.last().unwrap().event,
        TraceEvent::Infeasible { .. }
    ));
    let report = verify(&file, &trace);
    assert!(report.count(check::INFEASIBILITY).failed > 0, "{report}");
}

/// Seeded OASS traces of the online solver itself (empc::oass).
mod oass_traces {
    use super::*;
    use empc_verify::paths::random_oass_traces;

    fn oass_trace(name: &str, min_steps: usize) -> (empc::MpqpFile, Trace) {
        let file = load(name);
        let tol = Tolerances::default();
        let mut runs = Report::new();
        for seed in 0..20 {
            let traces = random_oass_traces(&file.problem, name, &tol, 4, seed, 1e3, &mut runs);
            if let Some((_, t)) = traces.into_iter().find(|(_, t)| {
                t.steps.len() >= min_steps
                    && t.steps.iter().any(|s| {
                        matches!(s.event, TraceEvent::Added { .. }) && s.tau_to > s.tau_from
                    })
            }) {
                assert!(runs.ok(), "{runs}");
                return (file, t);
            }
        }
        panic!("no OASS trace with {min_steps} steps on {name}");
    }

    #[test]
    fn oass_traces_verify_clean_and_corruptions_are_caught() {
        let (file, trace) = oass_trace("traffic2d-N2.json", 3);
        let report = verify(&file, &trace);
        assert!(report.ok(), "{report}");
        // Wrong breakpoint tau.
        let k = first_added_step(&trace);
        let mut bad = trace.clone();
        let shift = 0.25 * (bad.steps[k + 1].tau_to - bad.steps[k].tau_to);
        bad.steps[k].tau_to += shift;
        bad.steps[k + 1].tau_from += shift;
        let r = verify(&file, &bad);
        assert!(
            r.count(check::KKT).failed > 0 && r.count(check::REFERENCE_Z).failed > 0,
            "{r}"
        );
        // Wrong event row.
        let mut bad = trace.clone();
        let other = file
            .problem
            .qp_rows()
            .find(|&r| {
                !bad.steps[k].active_set.contains(r) && !bad.steps[k + 1].active_set.contains(r)
            })
            .unwrap();
        bad.steps[k].event = TraceEvent::Added { row: other };
        assert!(verify(&file, &bad).count(check::EVENT).failed > 0);
        // Skipped step.
        let mut bad = trace;
        bad.steps.remove(k);
        let r = verify(&file, &bad);
        assert!(
            r.count(check::CONTINUITY).failed + r.count(check::EVENT).failed > 0,
            "{r}"
        );
    }
}

#[test]
fn trace_of_another_problem_is_a_warning() {
    use empc_verify::{check_trace_origin, TraceOrigin};
    let (file, mut trace) = traffic_trace();
    let origin = TraceOrigin {
        problem: &file.name,
        allow_interrupted: false,
    };
    trace.problem = file.name.clone();
    let mut report = Report::new();
    check_trace_origin(&trace, &origin, "t", &mut report);
    assert!(report.warnings().is_empty(), "{report}");
    trace.problem = "dblint-N5".into();
    let mut report = Report::new();
    check_trace_origin(&trace, &origin, "t", &mut report);
    assert!(report.ok(), "a name mismatch is not a failure");
    let w = &report.warnings()[0];
    assert_eq!(w.check, check::PROBLEM);
    assert!(w.message.contains("dblint-N5"), "{}", w.message);
}

#[test]
fn interrupted_trace_fails_without_a_budget() {
    use empc_verify::{check_trace_origin, TraceOrigin};
    let (file, mut trace) = traffic_trace();
    // Cut the trace after its first step and mark it interrupted: the
    // points stay optimal, so only the origin check can object.
    trace.steps.truncate(1);
    trace.steps[0].event = TraceEvent::Interrupted;
    let report = verify(&file, &trace);
    assert!(report.ok(), "{report}");
    for (allow, failed) in [(false, 1), (true, 0)] {
        let origin = TraceOrigin {
            problem: &file.name,
            allow_interrupted: allow,
        };
        let mut report = Report::new();
        check_trace_origin(&trace, &origin, "t", &mut report);
        assert_eq!(report.count(check::INTERRUPTED).failed, failed, "{report}");
        assert_eq!(report.count(check::INTERRUPTED).checked, 1);
    }
}
