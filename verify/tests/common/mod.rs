//! Test support: a homotopy tracer built from region laws alone
//! (`empc_verify::kkt::affine_law`), independent of the online solver, and the
//! shared problem files.
//!
//! On a fixed active set A the optimum is affine in tau; the next
//! breakpoint is the first tau where an inactive row's slack or an active
//! inequality row's multiplier reaches zero (the primal and dual ratio
//! tests of Ferreau, Bock, Diehl 2008). Meant for nondegenerate paths: a
//! row whose addition makes the active rows dependent ends the trace as
//! infeasible, which is right only when the problem has no degenerate
//! vertex on the path.

#![allow(dead_code)]

use empc::trace::{Trace, TraceEvent, TracePoint, TraceStep, TRACE_FORMAT};
use empc::{ActiveSet, Mpqp, MpqpFile, RowKind, Tolerances};
use empc_verify::kkt::{affine_law, HessianFactor};
use empc_verify::sampling::FeasibleSet;
use empc_verify::{ReferenceOutcome, ReferenceSolver};
use nalgebra::DVector;

/// One shared problem file, read and validated.
pub fn load(name: &str) -> MpqpFile {
    empc_testkit::read_shared("problems", name)
}

/// Two feasible parameters of a problem spanning most of the feasible
/// parameter set along a direction: the center of the lifted Chebyshev
/// ball moved to 95 % of the ray extent both ways along `direction`
/// (axis `axis` plus a small tilt on the next one, so that the path is in
/// general position).
pub fn feasible_pair(qp: &Mpqp, axis: usize) -> (DVector<f64>, DVector<f64>) {
    let tol = Tolerances::default();
    let set = FeasibleSet::new(qp, 1e3, &tol).unwrap();
    let mut d = DVector::zeros(qp.p());
    d[axis] = 1.0;
    if qp.p() > 1 {
        d[(axis + 1) % qp.p()] = 0.3;
    }
    let d = d.normalize();
    let c = set.center().clone();
    let up = set.ray_extent(&c, &d).unwrap();
    let down = set.ray_extent(&c, &(-&d)).unwrap();
    (&c - &d * (0.95 * down), &c + &d * (0.95 * up))
}

/// The trace of the homotopy from `theta_from` to `theta_to`, started from
/// Clarabel's active set at `theta_from`.
pub fn law_trace(qp: &Mpqp, theta_from: &DVector<f64>, theta_to: &DVector<f64>) -> Trace {
    let tol = Tolerances::default();
    let hf = HessianFactor::new(qp);
    let mut solver = ReferenceSolver::new(qp, &tol).unwrap();
    let start = match solver.solve(theta_from).unwrap() {
        ReferenceOutcome::Solved(s) => s,
        other => panic!("start not solvable: {other:?}"),
    };
    assert!(
        start.weakly_active.is_empty(),
        "degenerate start {}",
        start.weakly_active
    );
    let mut active = start.active_set.clone();
    let d = theta_to - theta_from;
    let theta_at = |tau: f64| theta_from + &d * tau;
    let law = affine_law(qp, &hf, &active, &tol).unwrap();
    let initial = TracePoint {
        active_set: active.clone(),
        z: law.primal(theta_from),
        lambda: law.dual(theta_from),
    };
    let mut steps = Vec::new();
    let mut tau = 0.0;
    for _ in 0..500 {
        let law = affine_law(qp, &hf, &active, &tol).unwrap();
        let theta = theta_at(tau);
        let z0 = law.primal(&theta);
        let dz = &law.gain * &d;
        let l0 = law.dual(&theta);
        let dl = &law.dual_gain * &d;
        let b0 = qp.rhs(&theta);
        let db = qp.s_theta() * &d;
        // Ratio tests: (tau, row, added?).
        let mut best: Option<(f64, usize, bool)> = None;
        let mut consider = |t: f64, row: usize, added: bool| {
            if t <= 1.0 && best.is_none_or(|(bt, _, _)| t < bt) {
                best = Some((t, row, added));
            }
        };
        for i in 0..qp.m() {
            if qp.row_kind(i) != RowKind::Inequality || active.contains(i) {
                continue;
            }
            let s0 = b0[i] - qp.g().row(i).transpose().dot(&z0);
            let s1 = db[i] - qp.g().row(i).transpose().dot(&dz);
            if s1 < -1e-14 {
                consider(tau + s0.max(0.0) / -s1, i, true);
            }
        }
        for (k, &i) in active.rows().iter().enumerate() {
            if qp.row_kind(i) != RowKind::Inequality {
                continue;
            }
            if dl[k] < -1e-14 {
                consider(tau + l0[k].max(0.0) / -dl[k], i, false);
            }
        }
        let (tau_to, event) = match best {
            None => (1.0, TraceEvent::Reached),
            Some((t, row, true)) => {
                let mut next = active.clone();
                next.insert(row);
                if affine_law(qp, &hf, &next, &tol).is_err() {
                    (t, TraceEvent::Infeasible { rows: vec![row] })
                } else {
                    (t, TraceEvent::Added { row })
                }
            }
            Some((t, row, false)) => (t, TraceEvent::Removed { row }),
        };
        let theta_end = theta_at(tau_to);
        steps.push(TraceStep {
            tau_from: tau,
            tau_to,
            active_set: active.clone(),
            z: law.primal(&theta_end),
            lambda: law.dual(&theta_end),
            event: event.clone(),
        });
        match event {
            TraceEvent::Added { row } => {
                active.insert(row);
            }
            TraceEvent::Removed { row } => {
                active.remove(row);
            }
            _ => break,
        }
        tau = tau_to;
    }
    Trace {
        format: TRACE_FORMAT.into(),
        solver: "law tracer (tests)".into(),
        problem: String::new(),
        theta_from: theta_from.clone(),
        theta_to: theta_to.clone(),
        initial,
        steps,
    }
}

/// Active sets along a trace, for assertions.
pub fn active_sets(trace: &Trace) -> Vec<ActiveSet> {
    trace.steps.iter().map(|s| s.active_set.clone()).collect()
}
