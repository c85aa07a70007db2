//! Step records of the homotopy: the point in force at a breakpoint, in
//! the user's row order, as the `Step` type of [`super`] and the
//! `empc-trace-v1` format define it. Only `OnlineSolver::homotopy` builds
//! them; `advance` skips this module entirely.

use nalgebra::DVector;

use super::OnlineSolver;
use crate::active_set::ActiveSet;
use crate::oass::{Event, Ratio, Step};

/// Pushes the record `make` builds when the call keeps records (`homotopy`);
/// `advance` passes `None` and never builds one.
pub(super) fn record(steps: &mut Option<&mut Vec<Step>>, make: impl FnOnce() -> Step) {
    if let Some(steps) = steps {
        steps.push(make());
    }
}

impl OnlineSolver {
    /// The active set in force and its multipliers, sorted by row (for step records).
    fn sorted_point(&self) -> (ActiveSet, DVector<f64>) {
        let rows = self.factor.rows();
        let mut order: Vec<usize> = (0..rows.len()).collect();
        order.sort_unstable_by_key(|&p| rows[p]);
        (
            ActiveSet::from_rows(order.iter().map(|&p| rows[p])),
            DVector::from_iterator(rows.len(), order.iter().map(|&p| self.lambda[p])),
        )
    }

    pub(super) fn theta_at(&self, tau: f64) -> DVector<f64> {
        &self.theta + &self.dtheta * tau
    }

    pub(super) fn step_record(
        &self,
        tau_from: f64,
        tau_to: f64,
        event: Event,
        primal_ratio: Option<Ratio>,
        dual_ratio: Option<Ratio>,
    ) -> Step {
        let (active_set, lambda) = self.sorted_point();
        Step {
            tau_from,
            tau_to,
            theta_from: self.theta_at(tau_from),
            theta_to: self.theta_at(tau_to),
            event,
            active_set,
            z: self.z.clone(),
            lambda,
            primal_ratio,
            dual_ratio,
        }
    }

    /// The zero-length step of an exchange: the dependent row is in, with
    /// multiplier s, and the leaving row's multiplier has reached zero.
    pub(super) fn exchange_record(&self, tau: f64, row: usize, s: f64, out_row: usize) -> Step {
        let (active_set, lambda) = self.sorted_point();
        let mut pairs: Vec<(usize, f64)> = active_set
            .rows()
            .iter()
            .copied()
            .zip(lambda.iter().copied())
            .collect();
        pairs.push((row, s));
        pairs.sort_unstable_by_key(|&(r, _)| r);
        Step {
            tau_from: tau,
            tau_to: tau,
            theta_from: self.theta_at(tau),
            theta_to: self.theta_at(tau),
            event: Event::Removed { row: out_row },
            active_set: ActiveSet::from_rows(pairs.iter().map(|&(r, _)| r)),
            z: self.z.clone(),
            lambda: DVector::from_iterator(pairs.len(), pairs.iter().map(|&(_, l)| l)),
            primal_ratio: None,
            dual_ratio: None,
        }
    }
}
