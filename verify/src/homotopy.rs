//! Checks of a homotopy trace (format `empc-trace-v1`, `empc::trace`).
//!
//! The online active set strategy (Ferreau, Bock, Diehl 2008) follows
//! `theta(tau) = theta_from + tau (theta_to - theta_from)`; on each step the
//! active set A_k is fixed, so z and lambda are affine in tau, and the step
//! ends where a primal ratio test (an inactive row reaches its bound: it is
//! added) or a dual ratio test (an active multiplier reaches zero: the row
//! is removed) blocks. The checks, with their names in the [`Report`]:
//!
//! - `homotopy.kkt`: KKT at the initial point, at the start of every step
//!   (the previous point with the multipliers carried over, zero for the row
//!   just added), at its end, and at its middle (z and lambda interpolated,
//!   exact for an affine law): the middle check is what shows that A_k is
//!   optimal on the step's interior.
//! - `homotopy.reference_z`, `homotopy.reference_objective`,
//!   `homotopy.reference_conclusive`: agreement with Clarabel at theta_from,
//!   at every breakpoint and at every step's middle (except the breakpoint of
//!   an `Infeasible` event when Clarabel does not solve it: it lies on the
//!   boundary of the feasible parameter set, and KKT certifies it there).
//! - `homotopy.continuity`: the first step starts at tau = 0 with the
//!   initial active set, and each step starts where the previous one ended.
//! - `homotopy.event`: the row named by an event is the one that enters or
//!   leaves (A_{k+1} = A_k + row or A_k - row), an added row is on its bound
//!   at the breakpoint (slack over the row's terms within `Tolerances::kkt`),
//!   a removed row's multiplier is zero there (its force's share of the
//!   stationarity terms within `Tolerances::kkt`, `crate::kkt`).
//! - `homotopy.termination`: the trace ends with `Reached` at tau = 1,
//!   `Infeasible` or `Interrupted`, and only its last step is terminal.
//! - `homotopy.infeasibility`: after an `Infeasible` event Clarabel must find
//!   QP(theta) infeasible at the target and halfway to it. The feasible
//!   parameter set is convex, so if it is left just beyond tau_to no later
//!   point of the segment can be feasible.
//!
//! Region transitions against a partition are checked by
//! `crate::partition` (they need the partition).

use empc::trace::{Trace, TraceEvent};
use empc::{ActiveSet, Mpqp, ProblemError, Tolerances};
use nalgebra::DVector;

use crate::error::VerifyError;
use crate::kkt::{
    gradient_terms, multiplier_share, rhs, row_terms, stationarity_terms, GRADIENT_FLOOR,
};
use crate::point::{check_against_reference, check_kkt_floored, fmt_vector, Candidate};
use crate::reference::{ReferenceOutcome, ReferenceSolver};
use crate::report::{FailureDetail, Report};

/// Check names recorded by [`check_trace`].
pub mod check {
    pub const CONTEXT: &str = "homotopy";
    pub const KKT: &str = "homotopy.kkt";
    pub const REFERENCE_Z: &str = "homotopy.reference_z";
    pub const CONTINUITY: &str = "homotopy.continuity";
    pub const EVENT: &str = "homotopy.event";
    pub const TERMINATION: &str = "homotopy.termination";
    pub const INFEASIBILITY: &str = "homotopy.infeasibility";
    pub const PROBLEM: &str = "homotopy.problem";
    pub const INTERRUPTED: &str = "homotopy.interrupted";
}

/// What the caller knows about where a trace comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TraceOrigin<'a> {
    /// The name of the problem file the trace is checked against.
    pub problem: &'a str,
    /// True when the trace was produced under a change budget (or the user
    /// accepts interrupted traces): an `Interrupted` event is then a normal
    /// ending, otherwise a failure.
    pub allow_interrupted: bool,
}

/// `homotopy.problem` (a warning when the trace names another problem than
/// the file: the field is informational, but a mismatch usually means the
/// wrong pair of files) and `homotopy.interrupted` (an `Interrupted` event
/// fails unless `origin.allow_interrupted`: a trace that stops short of its
/// target without a budget has not shown the path).
pub fn check_trace_origin(
    trace: &Trace,
    origin: &TraceOrigin<'_>,
    label: &str,
    report: &mut Report,
) {
    let at = if label.is_empty() { "trace" } else { label };
    if !trace.problem.is_empty() && trace.problem != origin.problem {
        report.warn(
            check::PROBLEM,
            at,
            format!(
                "the trace names problem \"{}\", the file is \"{}\"",
                trace.problem, origin.problem
            ),
        );
    }
    for (k, step) in trace.steps.iter().enumerate() {
        if step.event == TraceEvent::Interrupted {
            report.check(check::INTERRUPTED, origin.allow_interrupted, || {
                FailureDetail::new(
                    format!("{at}, step {k} end (tau = {})", step.tau_to),
                    "the trace was interrupted but no change budget was given (--allow-interrupted accepts it)",
                    "interrupted",
                    "reached or infeasible",
                )
            });
        }
    }
}

/// Rejects a trace that does not fit the problem (bad input, not a failed
/// check): format, dimensions, taus, and row indices of active sets and
/// events that are not rows of G taking part in the active-set logic.
pub fn validate_trace(qp: &Mpqp, trace: &Trace) -> Result<(), VerifyError> {
    trace.validate(qp.n(), qp.p())?;
    let bad_row = |field: String, row: usize| -> VerifyError {
        ProblemError::Invalid {
            field,
            reason: format!(
                "row {row} is not a constraint row of the QP (m = {}, rows of kind ParameterOnly/AlwaysTrue excluded)",
                qp.m()
            ),
        }
        .into()
    };
    let is_qp_row = |r: usize| r < qp.m() && qp.row_kind(r).is_qp_row();
    if let Some(&r) = trace
        .initial
        .active_set
        .rows()
        .iter()
        .find(|&&r| !is_qp_row(r))
    {
        return Err(bad_row("initial.active_set".into(), r));
    }
    for (k, s) in trace.steps.iter().enumerate() {
        if let Some(&r) = s.active_set.rows().iter().find(|&&r| !is_qp_row(r)) {
            return Err(bad_row(format!("steps[{k}].active_set"), r));
        }
        let rows: Vec<usize> = match &s.event {
            TraceEvent::Added { row } | TraceEvent::Removed { row } => vec![*row],
            TraceEvent::Infeasible { rows } => rows.clone(),
            TraceEvent::Reached | TraceEvent::Interrupted => vec![],
        };
        if let Some(&r) = rows.iter().find(|&&r| !is_qp_row(r)) {
            return Err(bad_row(format!("steps[{k}].event"), r));
        }
    }
    Ok(())
}

/// The multipliers of `from_set` carried over to `to_set` (zero for rows
/// new in `to_set`), ordered like `to_set`.
fn carry_multipliers(
    from_set: &ActiveSet,
    lambda: &DVector<f64>,
    to_set: &ActiveSet,
) -> DVector<f64> {
    DVector::from_iterator(
        to_set.len(),
        to_set
            .rows()
            .iter()
            .map(|&r| from_set.position(r).map_or(0.0, |k| lambda[k])),
    )
}

/// Checks a trace of `qp` (module docs list the checks). Reference solves
/// go through `solver`, which must be built for `qp`. Errors only on bad
/// input (see [`validate_trace`]) or a reference setup failure; every
/// finding is in `report`. `label` prefixes locations (a path number, say).
pub fn check_trace(
    qp: &Mpqp,
    trace: &Trace,
    tol: &Tolerances,
    solver: &mut ReferenceSolver<'_>,
    label: &str,
    report: &mut Report,
) -> Result<(), VerifyError> {
    validate_trace(qp, trace)?;
    let ctx = check::CONTEXT;
    let at = |what: &str| {
        if label.is_empty() {
            what.to_string()
        } else {
            format!("{label}, {what}")
        }
    };

    // Every point is measured against the path's largest stationarity
    // terms too (`kkt::kkt_residuals_floored`): z rounded on the way.
    let shaped = |z: &DVector<f64>, set: &ActiveSet, lambda: &DVector<f64>| {
        z.len() == qp.n()
            && lambda.len() == set.len()
            && set.rows().iter().all(|&r| r < qp.m())
            && z.iter().chain(lambda.iter()).all(|v| v.is_finite())
    };
    let initial_point = (
        0.0,
        &trace.initial.z,
        &trace.initial.active_set,
        &trace.initial.lambda,
    );
    let path_terms = std::iter::once(initial_point)
        .chain(
            trace
                .steps
                .iter()
                .map(|s| (s.tau_to, &s.z, &s.active_set, &s.lambda)),
        )
        .filter(|(_, z, set, lambda)| shaped(z, set, lambda))
        .map(|(tau, z, set, lambda)| gradient_terms(qp, &trace.theta_at(tau), z, set, lambda))
        .fold(0.0_f64, f64::max);
    let floor = GRADIENT_FLOOR * path_terms;

    // 1. The initial point.
    let theta0 = trace.theta_at(0.0);
    let initial = &trace.initial;
    let loc = at("initial point (tau = 0)");
    check_kkt_floored(
        qp,
        tol,
        Candidate {
            theta: &theta0,
            z: &initial.z,
            active_set: &initial.active_set,
            lambda: &initial.lambda,
        },
        floor,
        ctx,
        &loc,
        report,
    );
    let reference = solver.solve_near(&theta0, &initial.z, Some(&initial.active_set))?;
    check_against_reference(qp, tol, &theta0, &initial.z, &reference, ctx, &loc, report);

    // 2. The steps.
    let mut prev_tau = 0.0;
    let mut prev_set = initial.active_set.clone();
    let mut prev_z = initial.z.clone();
    let mut prev_lambda = initial.lambda.clone();
    let mut prev_event: Option<&TraceEvent> = None;
    let last = trace.steps.len().checked_sub(1);
    for (k, step) in trace.steps.iter().enumerate() {
        let step_loc = |what: &str| at(&format!("step {k} {what}"));
        // 2a. Continuity of tau.
        report.check(
            check::CONTINUITY,
            tol.is_tie(step.tau_from, prev_tau),
            || {
                FailureDetail::new(
                    step_loc("start"),
                    "the step does not start where the previous one ended",
                    format!("tau_from = {}", step.tau_from),
                    format!("tau_from = {prev_tau}"),
                )
            },
        );
        // 2b. The active set follows from the previous event.
        let expected_set = match prev_event {
            None => Some(prev_set.clone()),
            Some(TraceEvent::Added { row }) => {
                let mut s = prev_set.clone();
                s.insert(*row);
                Some(s)
            }
            Some(TraceEvent::Removed { row }) => {
                let mut s = prev_set.clone();
                s.remove(*row);
                Some(s)
            }
            Some(_) => None,
        };
        match expected_set {
            Some(expected) => {
                let check_name = if prev_event.is_none() {
                    check::CONTINUITY
                } else {
                    check::EVENT
                };
                report.check(check_name, expected == step.active_set, || {
                    FailureDetail::new(
                        step_loc("start"),
                        match prev_event {
                            None => "the first step's active set is not the initial one".to_string(),
                            Some(e) => format!(
                                "the active set does not follow from the previous event {e:?}; the rows {:?} differ",
                                expected.symmetric_difference(&step.active_set)
                            ),
                        },
                        step.active_set.to_string(),
                        expected.to_string(),
                    )
                });
            }
            None => {
                // A terminal event before this step was already reported.
            }
        }
        // 2c. KKT at the start: the previous point under the new active set.
        let theta_from = trace.theta_at(step.tau_from);
        let lambda_start = carry_multipliers(&prev_set, &prev_lambda, &step.active_set);
        if k > 0 {
            check_kkt_floored(
                qp,
                tol,
                Candidate {
                    theta: &theta_from,
                    z: &prev_z,
                    active_set: &step.active_set,
                    lambda: &lambda_start,
                },
                floor,
                ctx,
                &step_loc(&format!("start (tau = {})", step.tau_from)),
                report,
            );
        }
        // 2d. KKT and reference at the end (the breakpoint).
        let theta_to = trace.theta_at(step.tau_to);
        let end_loc = step_loc(&format!("end (tau = {})", step.tau_to));
        check_kkt_floored(
            qp,
            tol,
            Candidate {
                theta: &theta_to,
                z: &step.z,
                active_set: &step.active_set,
                lambda: &step.lambda,
            },
            floor,
            ctx,
            &end_loc,
            report,
        );
        let reference = solver.solve_near(&theta_to, &step.z, Some(&step.active_set))?;
        // The breakpoint of an `Infeasible` event lies on the boundary of the
        // feasible parameter set, where the QP's feasible set may have no
        // interior and an interior-point solver may call it infeasible or
        // stop short. There the KKT check above (primal feasibility included)
        // is the certificate; Clarabel is compared only when it solved.
        let on_boundary = matches!(step.event, TraceEvent::Infeasible { .. })
            && !matches!(reference, ReferenceOutcome::Solved(_));
        if !on_boundary {
            check_against_reference(
                qp, tol, &theta_to, &step.z, &reference, ctx, &end_loc, report,
            );
        }
        // 2e. The middle of a step of positive length.
        if step.tau_to - step.tau_from > tol.step {
            let tau_mid = 0.5 * (step.tau_from + step.tau_to);
            let theta_mid = trace.theta_at(tau_mid);
            let z_mid = (&prev_z + &step.z) * 0.5;
            let lambda_mid = (&lambda_start + &step.lambda) * 0.5;
            let mid_loc = step_loc(&format!("middle (tau = {tau_mid})"));
            check_kkt_floored(
                qp,
                tol,
                Candidate {
                    theta: &theta_mid,
                    z: &z_mid,
                    active_set: &step.active_set,
                    lambda: &lambda_mid,
                },
                floor,
                ctx,
                &mid_loc,
                report,
            );
            let reference = solver.solve_near(&theta_mid, &z_mid, Some(&step.active_set))?;
            check_against_reference(
                qp, tol, &theta_mid, &z_mid, &reference, ctx, &mid_loc, report,
            );
        }
        // 2f. The event at tau_to.
        let is_last = Some(k) == last;
        check_event(qp, tol, trace, k, is_last, solver, &end_loc, report)?;

        prev_tau = step.tau_to;
        prev_set = step.active_set.clone();
        prev_z = step.z.clone();
        prev_lambda = step.lambda.clone();
        prev_event = Some(&step.event);
    }
    if trace.steps.is_empty() {
        report.fail(
            check::TERMINATION,
            at("end"),
            "the trace has no steps, so no terminal event",
            "0 steps",
            "a last step with event reached, infeasible or interrupted",
        );
    }
    Ok(())
}

/// The event of step k: the named row, its bound or multiplier, and
/// termination.
fn check_event(
    qp: &Mpqp,
    tol: &Tolerances,
    trace: &Trace,
    k: usize,
    is_last: bool,
    solver: &mut ReferenceSolver<'_>,
    loc: &str,
    report: &mut Report,
) -> Result<(), VerifyError> {
    let step = &trace.steps[k];
    let theta = trace.theta_at(step.tau_to);
    let rhs = rhs(qp, &theta);
    let terminal = matches!(
        step.event,
        TraceEvent::Reached | TraceEvent::Infeasible { .. } | TraceEvent::Interrupted
    );
    report.check(check::TERMINATION, terminal == is_last, || {
        FailureDetail::new(
            loc,
            if is_last {
                "the trace ends without a terminal event"
            } else {
                "a terminal event before the last step"
            },
            format!("{:?}", step.event),
            if is_last {
                "reached, infeasible or interrupted"
            } else {
                "added or removed"
            },
        )
    });
    match &step.event {
        TraceEvent::Added { row } => {
            let row = *row;
            report.check(check::EVENT, !step.active_set.contains(row), || {
                FailureDetail::new(
                    loc,
                    format!("row {row} is added but already active"),
                    step.active_set.to_string(),
                    format!("a set without {row}"),
                )
            });
            let scale = row_terms(qp, row, &step.z, &theta).max(f64::MIN_POSITIVE);
            let slack = (rhs[row] - qp.g().row(row).transpose().dot(&step.z)) / scale;
            report.observe("event.added_row_slack", slack.abs(), || loc.to_string());
            report.check(check::EVENT, slack.abs() <= tol.kkt, || {
                FailureDetail::new(
                    loc,
                    format!("row {row} is added but is not on its bound at the breakpoint"),
                    format!("scaled slack {slack:.3e}"),
                    format!("|slack| <= {:.1e}", tol.kkt),
                )
            });
        }
        TraceEvent::Removed { row } => {
            let row = *row;
            match step.active_set.position(row) {
                None => report.fail(
                    check::EVENT,
                    loc,
                    format!("row {row} is removed but is not active"),
                    step.active_set.to_string(),
                    format!("a set with {row}"),
                ),
                Some(pos) => {
                    let terms =
                        stationarity_terms(qp, &theta, &step.z, &step.active_set, &step.lambda);
                    let force = multiplier_share(qp, row, step.lambda[pos], &terms);
                    report.observe("event.removed_row_multiplier", force, || loc.to_string());
                    report.check(check::EVENT, force <= tol.kkt, || {
                        FailureDetail::new(
                            loc,
                            format!("row {row} is removed but its multiplier is not zero at the breakpoint"),
                            format!("lambda = {:.3e} (scaled {force:.3e})", step.lambda[pos]),
                            format!("scaled |lambda| <= {:.1e}", tol.kkt),
                        )
                    });
                }
            }
        }
        TraceEvent::Reached => {
            report.check(check::TERMINATION, tol.is_tie(step.tau_to, 1.0), || {
                FailureDetail::new(
                    loc,
                    "the target is reported reached before tau = 1",
                    format!("tau_to = {}", step.tau_to),
                    "tau_to = 1",
                )
            });
        }
        TraceEvent::Infeasible { .. } => {
            for tau in [0.5 * (step.tau_to + 1.0), 1.0] {
                let theta_beyond = trace.theta_at(tau);
                let outcome = solver.solve(&theta_beyond)?;
                let infeasible = matches!(outcome, ReferenceOutcome::Infeasible { .. });
                report.check(check::INFEASIBILITY, infeasible && !tol.is_tie(step.tau_to, 1.0), || {
                    FailureDetail::new(
                        loc,
                        format!("the path is reported infeasible beyond tau = {}, but Clarabel disagrees at tau = {tau}", step.tau_to),
                        match &outcome {
                            ReferenceOutcome::Solved(s) => format!("solved, z = {}", fmt_vector(&s.z)),
                            ReferenceOutcome::Infeasible { status } => format!("infeasible ({status}) but tau_to = 1"),
                            ReferenceOutcome::Inconclusive { status } => format!("inconclusive ({status})"),
                        },
                        "infeasible",
                    )
                });
            }
        }
        TraceEvent::Interrupted => {}
    }
    Ok(())
}
