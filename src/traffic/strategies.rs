//! The three controller strategies of the paper's Section 4.2, over the
//! online active set solver [`crate::oass`]:
//!
//! - `mpc`: a cold-start active-set solve from scratch at every cycle end
//!   (the paper's "traditional active set strategy");
//! - `oass`: the homotopy from the previous cycle's optimum to the QP of the
//!   newly measured queues (Ferreau et al. 2008; the paper's Section 3.1);
//! - `ours`: the cycle split into n_s sample intervals; at each the queues are
//!   measured and the homotopy continues towards that QP with a budget of
//!   active-set changes, interrupted when the budget is spent and restarted
//!   towards the next sample; at the cycle end (the last interval) it runs to
//!   the end, so the applied control is the exact optimum (the paper's
//!   Section 3.2, Algorithm 2);
//! - `ours-predicted` (our proposal): as `ours`, but each intermediate target
//!   is the queue state predicted for the cycle end from the partial
//!   measurement ([`Network::predict_cycle_end`]).
//!
//! All apply the first block u(0) of the optimum of the same QP at the same
//! measured state, so they give the same control up to solver tolerance.

use std::fmt;
use std::str::FromStr;

use nalgebra::DVector;

use super::closed_loop::{timed, Controller, Sample, SolveWork, TrafficError};
use super::network::Network;
use crate::kkt::kkt_residuals;
use crate::mpqp::Mpqp;
use crate::oass::{Budget, OassError, OnlineSolver, Solution, SolverOptions, Status};
use crate::tolerances::Tolerances;

/// Which strategy.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Strategy {
    Mpc,
    Oass,
    Ours,
    OursPredicted,
}

impl Strategy {
    pub const ALL: [Self; 4] = [Self::Mpc, Self::Oass, Self::Ours, Self::OursPredicted];

    /// The JSON key and command-line name.
    pub fn key(self) -> &'static str {
        match self {
            Self::Mpc => "mpc",
            Self::Oass => "oass",
            Self::Ours => "ours",
            Self::OursPredicted => "ours_predicted",
        }
    }
}

/// The name of a strategy in tables and pictures, from its key: the
/// paper's real-time variant (its "ours") is `real-time (30 intervals)`
/// with its number of sample intervals n_s when known, the predicted-target
/// variant `real-time, predicted targets (30 intervals)`; `mpc` and `oass`
/// keep the paper's `MPC` and `MPC-oass`. Unknown keys stay as they are.
pub fn strategy_name(key: &str, samples: Option<usize>) -> String {
    let intervals = |base: &str| match samples {
        Some(1) => format!("{base} (1 interval)"),
        Some(n) => format!("{base} ({n} intervals)"),
        None => base.to_string(),
    };
    match key.replace('-', "_").as_str() {
        "mpc" => "MPC".into(),
        "oass" => "MPC-oass".into(),
        "ours" => intervals("real-time"),
        "ours_predicted" => intervals("real-time, predicted targets"),
        _ => key.to_string(),
    }
}

impl fmt::Display for Strategy {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.key())
    }
}

impl FromStr for Strategy {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let s = s.replace('-', "_");
        Self::ALL.into_iter().find(|k| k.key() == s).ok_or_else(|| {
            format!("unknown strategy `{s}` (expected mpc, oass, ours or ours-predicted)")
        })
    }
}

/// Solver options of the study: the online solver's defaults. The closed
/// loop checks the KKT conditions of every applied optimum, so a point with
/// negative multipliers (what an earlier anti-cycling guard left on
/// degenerate traffic QPs; see the test
/// `study_options_give_kkt_points_on_degenerate_traffic_qps`) stops the run.
pub fn study_options() -> SolverOptions {
    SolverOptions::default()
}

/// Settings of the sample-interval strategies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct IntervalSettings {
    /// Sample intervals per cycle, n_s >= 1.
    pub samples: usize,
    /// Active-set changes allowed per intermediate interval.
    pub budget: usize,
}

/// An MPC controller: the condensed QP, how many inputs it applies, and the
/// solver state of its strategy.
pub struct MpcController {
    strategy: Strategy,
    qp: Mpqp,
    tol: Tolerances,
    nu: usize,
    solver: OnlineSolver,
    settings: IntervalSettings,
    net: Option<Network>,
    /// Timings of each cycle-end homotopy (oass, and the last interval of
    /// the real-time variants): the minimum over this many runs from the
    /// same solver state (>= 1; the cold starts of `mpc` are timed once).
    timing_repeats: usize,
}

impl MpcController {
    /// A controller for `qp` (condensed from the network's MPC spec) applying
    /// its first `nu` entries. `net` is needed by `ours_predicted` only.
    /// Uses [`study_options`].
    pub fn new(
        strategy: Strategy,
        qp: &Mpqp,
        nu: usize,
        tol: Tolerances,
        settings: IntervalSettings,
        net: Option<&Network>,
    ) -> Result<Self, TrafficError> {
        Self::with_options(strategy, qp, nu, tol, study_options(), settings, net)
    }

    /// As [`MpcController::new`] with explicit solver options.
    pub fn with_options(
        strategy: Strategy,
        qp: &Mpqp,
        nu: usize,
        tol: Tolerances,
        options: SolverOptions,
        settings: IntervalSettings,
        net: Option<&Network>,
    ) -> Result<Self, TrafficError> {
        if strategy == Strategy::OursPredicted && net.is_none() {
            return Err(TrafficError::Solver {
                cycle: 0,
                reason: "ours_predicted needs the network for its prediction".into(),
            });
        }
        if settings.samples == 0 {
            return Err(crate::error::ProblemError::Invalid {
                field: "samples".into(),
                reason: "n_s must be at least 1".into(),
            }
            .into());
        }
        Ok(Self {
            strategy,
            qp: qp.clone(),
            tol,
            nu,
            solver: OnlineSolver::with_options(qp, tol, options),
            settings,
            net: net.cloned(),
            timing_repeats: 1,
        })
    }

    /// Times every cycle-end homotopy `repeats` times (from clones of the
    /// same solver state; the clones are made outside the timed region) and
    /// records the minimum, so that the ratio rho of the paper's Table 3 is
    /// not a ratio of single timings of a few microseconds. 0 counts as 1.
    pub fn with_timing_repeats(mut self, repeats: usize) -> Self {
        self.timing_repeats = repeats.max(1);
        self
    }

    /// The fastest of `timing_repeats - 1` extra runs of the cycle-end
    /// homotopy to `theta`, each from a clone of the current solver state
    /// (infinity when there are none).
    fn repeated_cycle_end_ms(&self, theta: &DVector<f64>) -> f64 {
        let mut best = f64::INFINITY;
        for _ in 1..self.timing_repeats {
            let mut copy = self.solver.clone();
            let ms = if copy.is_initialized() {
                timed(|| copy.advance(theta, Budget::unlimited())).1
            } else {
                timed(|| copy.cold_start(theta)).1
            };
            best = best.min(ms);
        }
        best
    }

    fn first_input(&self, z: &DVector<f64>) -> DVector<f64> {
        z.rows(0, self.nu).into_owned()
    }

    /// The applied optimum must satisfy the KKT conditions of QP(theta): a
    /// wrong answer stops the run instead of silently steering the plant.
    /// Checked outside the timed region.
    fn check(
        &self,
        cycle: usize,
        theta: &DVector<f64>,
        solution: &Solution,
    ) -> Result<(), TrafficError> {
        let res = kkt_residuals(
            &self.qp,
            theta,
            &solution.z,
            &solution.active_set,
            &solution.lambda,
        );
        if res.max() > self.tol.kkt {
            return Err(TrafficError::Solver {
                cycle,
                reason: format!(
                    "{} returned a point that fails the KKT check at the measured queues \
                     (stationarity {:.2e}, primal {:.2e}, dual {:.2e}, complementarity {:.2e})",
                    self.strategy, res.stationarity, res.primal, res.dual, res.complementarity
                ),
            });
        }
        Ok(())
    }

    fn map_err(cycle: usize, e: OassError) -> TrafficError {
        match e {
            OassError::Infeasible { .. } => TrafficError::Infeasible { cycle },
            other => TrafficError::Solver {
                cycle,
                reason: other.to_string(),
            },
        }
    }

    /// Runs the homotopy to `theta` (cold start when the solver has no
    /// solution yet) with `budget`; returns the changes.
    fn homotopy_to(
        &mut self,
        cycle: usize,
        theta: &DVector<f64>,
        budget: Budget,
    ) -> Result<(usize, bool), TrafficError> {
        if !self.solver.is_initialized() {
            let cold = self
                .solver
                .cold_start(theta)
                .map_err(|e| Self::map_err(cycle, e))?;
            return Ok((cold.changes, true));
        }
        let adv = self
            .solver
            .advance(theta, budget)
            .map_err(|e| Self::map_err(cycle, e))?;
        match adv.status {
            Status::Reached => Ok((adv.changes, true)),
            Status::BudgetSpent { .. } | Status::DeadlinePassed { .. } => Ok((adv.changes, false)),
            Status::Infeasible { .. } => Err(TrafficError::Infeasible { cycle }),
        }
    }
}

impl Controller for MpcController {
    fn name(&self) -> String {
        self.strategy.key().into()
    }

    fn samples_per_cycle(&self) -> usize {
        match self.strategy {
            Strategy::Ours | Strategy::OursPredicted => self.settings.samples,
            _ => 1,
        }
    }

    fn sample(&mut self, sample: &Sample<'_>) -> Result<SolveWork, TrafficError> {
        let target = match (&self.net, self.strategy) {
            (Some(net), Strategy::OursPredicted) => {
                net.predict_cycle_end(sample.queues, sample.applied, sample.elapsed)
            }
            _ => sample.queues.clone(),
        };
        let budget = Budget::changes(self.settings.budget);
        let (result, ms) = timed(|| self.homotopy_to(sample.cycle, &target, budget));
        match result {
            Ok((changes, _)) => Ok(SolveWork {
                changes,
                cpu_ms: ms,
            }),
            // An intermediate QP that is infeasible (hard constraints) is not
            // applied: the solver keeps the optimum where the path stopped
            // and the next sample aims elsewhere.
            Err(TrafficError::Infeasible { .. }) => Ok(SolveWork {
                changes: 0,
                cpu_ms: ms,
            }),
            Err(e) => Err(e),
        }
    }

    fn cycle_end(
        &mut self,
        cycle: usize,
        queues: &DVector<f64>,
    ) -> Result<(DVector<f64>, SolveWork), TrafficError> {
        match self.strategy {
            Strategy::Mpc => {
                // From scratch on the preallocated solver: the work of
                // `oass::cold_solve` without its allocation.
                let (result, ms) = timed(|| self.solver.cold_start(queues));
                let cold = result.map_err(|e| Self::map_err(cycle, e))?;
                self.check(cycle, queues, self.solver.solution())?;
                let u = self.first_input(&self.solver.solution().z);
                Ok((
                    u,
                    SolveWork {
                        changes: cold.changes,
                        cpu_ms: ms,
                    },
                ))
            }
            _ => {
                let best_repeat = self.repeated_cycle_end_ms(queues);
                let (result, ms) = timed(|| self.homotopy_to(cycle, queues, Budget::unlimited()));
                let ms = ms.min(best_repeat);
                let (changes, reached) = result?;
                if !reached {
                    return Err(TrafficError::Solver {
                        cycle,
                        reason: "the last interval's homotopy stopped before its target".into(),
                    });
                }
                self.check(cycle, queues, self.solver.solution())?;
                let u = self.first_input(&self.solver.solution().z);
                Ok((
                    u,
                    SolveWork {
                        changes,
                        cpu_ms: ms,
                    },
                ))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strategies_are_named_in_words() {
        assert_eq!(strategy_name("ours", Some(30)), "real-time (30 intervals)");
        assert_eq!(strategy_name("ours", None), "real-time");
        assert_eq!(
            strategy_name("ours-predicted", Some(1)),
            "real-time, predicted targets (1 interval)"
        );
        assert_eq!(strategy_name("oass", Some(1)), "MPC-oass");
        assert_eq!(strategy_name("fixed", None), "fixed");
    }
}
