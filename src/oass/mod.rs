//! The online active set strategy (OASS) of Ferreau, Bock and Diehl (2008,
//! Int. J. Robust Nonlinear Control 18), the algorithm behind qpOASES
//! (Ferreau et al. 2014, Math. Prog. Comp. 6), as the paper of Zou, Lu and Li
//! uses it (its Section 3.1 and Algorithm 1).
//!
//! Given the optimum `(z, lambda, A)` of QP(theta0) and a target theta1, the
//! solver follows `theta(tau) = theta0 + tau (theta1 - theta0)`. For a fixed
//! active set the optimum is affine in tau (eq. 18a of the paper), so the
//! solver solves the KKT system once for the remaining interval, takes the
//! largest step that keeps every inactive row feasible (primal ratio test)
//! and every active multiplier nonnegative (dual ratio test, eq. 19), and adds
//! or removes the blocking row. The KKT factorization
//! ([`factorization::KktFactor`]) is updated in O(n^2) per change.
//!
//! - Degeneracy: a row that becomes active but depends on the active rows is
//!   exchanged with the active row whose multiplier reaches zero first when
//!   the new row's multiplier grows (qpOASES' `ensureLI`); when no active
//!   inequality row can leave, the QP is infeasible beyond that tau (Farkas).
//!   Ties go to removals; among primal ties to the row approached fastest
//!   per unit norm, then to the smallest row index. Cycling guard
//!   ([`SolverOptions::anti_cycling`]): the solver hashes the active set
//!   after each change; when a run of zero-length steps returns to a set it
//!   already visited at that tau, every tie is broken by the least row index
//!   over both ratio tests until tau advances (Murty's least-index rule for
//!   principal pivoting, which is finite for the positive definite
//!   `G_D H^-1 G_D'` of linearly independent degenerate rows D). A step cap
//!   ends any remaining cycle with an error instead of a hang.
//! - Interruption: [`Budget`] caps the active-set changes of one call and,
//!   optionally, its wall-clock time (a deadline per call, such as the
//!   real-time driver's sample interval), read from a [`clock::Clock`]
//!   between steps; the point reached is optimal for theta(tau) and the
//!   next call may aim anywhere.
//! - Cold start: a homotopy from an auxiliary QP (see [`homotopy::cold_start`]).
//! - Baseline: the paper's "traditional" primal active-set method, started
//!   cold from a phase-1 point for every QP ([`primal`]).

pub mod clock;
pub mod factorization;
pub mod homotopy;
pub mod primal;
pub mod sequence;

use std::time::Duration;

use nalgebra::DVector;
use serde::Serialize;
use thiserror::Error;

use crate::active_set::ActiveSet;
use crate::error::ProblemError;
use crate::trace::{Trace, TraceEvent, TracePoint, TraceStep, TRACE_FORMAT};

pub use clock::{Clock, MonotonicClock, TickClock};
pub use homotopy::cold_start::{cold_solve, ColdStart};
pub use homotopy::OnlineSolver;

/// An optimum of QP(theta).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Solution {
    pub active_set: ActiveSet,
    #[serde(with = "crate::serde_rows::vector")]
    pub z: DVector<f64>,
    /// Multipliers ordered like `active_set`.
    #[serde(with = "crate::serde_rows::vector")]
    pub lambda: DVector<f64>,
    #[serde(with = "crate::serde_rows::vector")]
    pub theta: DVector<f64>,
}

impl Solution {
    /// The solution as a trace point.
    pub fn to_trace_point(&self) -> TracePoint {
        TracePoint {
            active_set: self.active_set.clone(),
            z: self.z.clone(),
            lambda: self.lambda.clone(),
        }
    }
}

/// What one call may spend: an input, never mixed with the count used.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Budget {
    /// Largest number of active-set changes; `None` for no limit. Checked
    /// before each change: the call stops at the blocking point.
    pub max_changes: Option<usize>,
    /// Wall-clock time of one call; `None` for no limit. Checked between
    /// steps (after the first, so that every call makes progress): the call
    /// stops at the point the last step reached.
    pub max_time: Option<Duration>,
}

impl Budget {
    pub fn unlimited() -> Self {
        Self {
            max_changes: None,
            max_time: None,
        }
    }
    pub fn changes(k: usize) -> Self {
        Self {
            max_changes: Some(k),
            max_time: None,
        }
    }
    /// A deadline only.
    pub fn time(limit: Duration) -> Self {
        Self {
            max_changes: None,
            max_time: Some(limit),
        }
    }
    /// This budget with a deadline as well.
    pub fn with_time(self, limit: Duration) -> Self {
        Self {
            max_time: Some(limit),
            ..self
        }
    }
}

/// How a homotopy ended. Every ending leaves a valid optimum of
/// QP(theta(at_tau)) in the solver.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Status {
    /// tau = 1: the target QP is solved.
    Reached,
    /// QP(theta(tau)) is infeasible for tau just beyond `at_tau`; `rows`
    /// are the blocking row and the active rows it depends on.
    Infeasible { at_tau: f64, rows: Vec<usize> },
    /// The change budget ran out at `at_tau`.
    BudgetSpent { at_tau: f64 },
    /// The time budget ran out; the last step ended at `at_tau`.
    DeadlinePassed { at_tau: f64 },
}

/// What ends a step.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Event {
    Added { row: usize },
    Removed { row: usize },
    Reached,
    Infeasible { rows: Vec<usize> },
    Interrupted,
}

impl Event {
    /// The event in the trace format.
    pub fn to_trace(&self) -> TraceEvent {
        match self {
            Event::Added { row } => TraceEvent::Added { row: *row },
            Event::Removed { row } => TraceEvent::Removed { row: *row },
            Event::Reached => TraceEvent::Reached,
            Event::Infeasible { rows } => TraceEvent::Infeasible { rows: rows.clone() },
            Event::Interrupted => TraceEvent::Interrupted,
        }
    }
}

/// The smallest ratio of one test: the row it names and the tau at which it
/// blocks.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Ratio {
    pub row: usize,
    pub tau: f64,
}

/// One step of a homotopy.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Step {
    pub tau_from: f64,
    pub tau_to: f64,
    #[serde(with = "crate::serde_rows::vector")]
    pub theta_from: DVector<f64>,
    #[serde(with = "crate::serde_rows::vector")]
    pub theta_to: DVector<f64>,
    /// What happens at `tau_to`.
    pub event: Event,
    /// The active set in force during the step.
    pub active_set: ActiveSet,
    /// Optimum at `tau_to` for `active_set`.
    #[serde(with = "crate::serde_rows::vector")]
    pub z: DVector<f64>,
    /// Multipliers at `tau_to`, ordered like `active_set`.
    #[serde(with = "crate::serde_rows::vector")]
    pub lambda: DVector<f64>,
    /// Primal ratio test: first inactive row to block, if any before tau = 1.
    pub primal_ratio: Option<Ratio>,
    /// Dual ratio test: first active multiplier to reach zero, if any.
    pub dual_ratio: Option<Ratio>,
}

/// Work done, counted exactly (comparable across machines).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct Counters {
    /// Iterations of the homotopy loop (ratio tests performed).
    pub steps: usize,
    pub added: usize,
    pub removed: usize,
    /// Dependent rows swapped in for an active row (each also counts one
    /// addition and one removal).
    pub exchanges: usize,
    /// Steps that did not advance tau (degenerate events).
    pub zero_length_steps: usize,
    /// Rebuilds of the factorization from scratch.
    pub refactorizations: usize,
    /// Givens rotations applied to the factors (O(n) each).
    pub rotations: usize,
    /// Runs of zero-length steps that returned to an active set already
    /// visited at the same tau (detected only with the guard on).
    pub cycles_detected: usize,
    /// Iterations run under the least-index rule after a detected cycle.
    pub least_index_steps: usize,
}

impl Counters {
    /// Adds another call's counts.
    pub fn accumulate(&mut self, other: &Counters) {
        self.steps += other.steps;
        self.added += other.added;
        self.removed += other.removed;
        self.exchanges += other.exchanges;
        self.zero_length_steps += other.zero_length_steps;
        self.refactorizations += other.refactorizations;
        self.rotations += other.rotations;
        self.cycles_detected += other.cycles_detected;
        self.least_index_steps += other.least_index_steps;
    }
}

/// The outcome of one homotopy call.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Homotopy {
    pub steps: Vec<Step>,
    pub status: Status,
    /// Active-set changes made (additions plus removals).
    pub changes: usize,
    pub counters: Counters,
}

impl Homotopy {
    /// The steps as an `empc-trace-v1` trace from `initial` (the optimum at
    /// `theta_from`, i.e. the solver's solution before the call).
    pub fn to_trace(
        &self,
        theta_from: &DVector<f64>,
        theta_to: &DVector<f64>,
        initial: &Solution,
        problem_name: &str,
    ) -> Trace {
        Trace {
            format: TRACE_FORMAT.into(),
            solver: format!("empc-oass {}", env!("CARGO_PKG_VERSION")),
            problem: problem_name.into(),
            theta_from: theta_from.clone(),
            theta_to: theta_to.clone(),
            initial: initial.to_trace_point(),
            steps: self
                .steps
                .iter()
                .map(|s| TraceStep {
                    tau_from: s.tau_from,
                    tau_to: s.tau_to,
                    active_set: s.active_set.clone(),
                    z: s.z.clone(),
                    lambda: s.lambda.clone(),
                    event: s.event.to_trace(),
                })
                .collect(),
        }
    }
}

/// Settings of the online solver that are counts, not tolerances.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SolverOptions {
    /// Once a run of zero-length steps revisits an active set, break ties
    /// by the least row index until tau advances. Default true; false only
    /// to show cycling.
    pub anti_cycling: bool,
    /// Largest number of loop iterations of one call; `None` for
    /// `10 (m + n) + 10`. Ends a cycle with [`OassError::StepLimit`].
    pub max_steps: Option<usize>,
    /// Rebuild the factorization after this many updates. Default 1000.
    pub refactorization_interval: usize,
}

impl Default for SolverOptions {
    fn default() -> Self {
        Self {
            anti_cycling: true,
            max_steps: None,
            refactorization_interval: 1000,
        }
    }
}

/// Why the online solver could not proceed (bad input or a solver failure;
/// infeasibility along a path is a [`Status`], not an error).
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum OassError {
    /// A parameter vector of the wrong length or with a non-finite entry.
    #[error(transparent)]
    Problem(#[from] ProblemError),
    /// `homotopy` before a successful `cold_start`.
    #[error("the online solver has no solution yet: call cold_start first")]
    NotInitialized,
    /// QP(theta) has no feasible point (found by the cold start at `at_tau`
    /// of its auxiliary homotopy); `rows` block.
    #[error("QP(theta) is infeasible: rows {rows:?} cannot hold together")]
    Infeasible { rows: Vec<usize> },
    /// The equality rows are linearly dependent.
    #[error("field `equalities`: row {row} depends linearly on the other equality rows")]
    DependentEqualities { row: usize },
    /// More loop iterations than the step cap: a cycle the guard did not
    /// break, or a guard switched off.
    #[error("the homotopy did not finish within {steps} steps (cycling?)")]
    StepLimit { steps: usize },
}
