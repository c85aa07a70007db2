//! The closed loop of plant and controller (the paper's Section 3.2 and
//! Algorithm 2).
//!
//! Every cycle the plant runs with the green times decided at the end of the
//! previous cycle. A controller with n_s sample intervals is shown the
//! measured queues at the end of intervals 1..n_s-1 (it may work towards
//! their QPs, nothing it computes there is applied) and, at the cycle end
//! (interval n_s), returns the green times of the next cycle: the first
//! block u(0) of the optimal input sequence. Work is recorded per cycle:
//! active-set changes and CPU time of the last interval (the real-time
//! critical one) and of the whole cycle.

use std::time::Instant;

use nalgebra::DVector;
use serde::Serialize;
use thiserror::Error;

use super::network::Network;
use super::plant::Plant;
use super::scenario::Scenario;
use crate::error::ProblemError;

/// Why a closed-loop run stopped.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum TrafficError {
    /// Bad network or problem data.
    #[error(transparent)]
    Problem(#[from] ProblemError),
    /// The QP of a measured state has no feasible point (hard state constraints).
    #[error("cycle {cycle}: the QP at the measured queues is infeasible (hard state constraints cannot be met; use soft constraints)")]
    Infeasible { cycle: usize },
    /// The solver failed otherwise.
    #[error("cycle {cycle}: solver failed: {reason}")]
    Solver { cycle: usize, reason: String },
}

/// Work of one solver call.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct SolveWork {
    /// Active-set changes.
    pub changes: usize,
    /// CPU (wall) time in ms, measured around the solver call.
    pub cpu_ms: f64,
}

/// An intermediate measurement inside a cycle.
#[derive(Debug, Clone)]
pub struct Sample<'a> {
    /// Cycle index (0-based) and sample index (1..n_s-1).
    pub cycle: usize,
    pub index: usize,
    /// Measured queues.
    pub queues: &'a DVector<f64>,
    /// Seconds since the cycle start.
    pub elapsed: f64,
    /// Green times applied in this cycle.
    pub applied: &'a DVector<f64>,
}

/// A signal controller in the closed loop.
pub trait Controller {
    /// Strategy name (`mpc`, `oass`, `ours`, ...).
    fn name(&self) -> String;
    /// Sample intervals per cycle, n_s >= 1 (1: only the cycle end).
    fn samples_per_cycle(&self) -> usize {
        1
    }
    /// An intermediate sample (only called when n_s > 1).
    fn sample(&mut self, _sample: &Sample<'_>) -> Result<SolveWork, TrafficError> {
        Ok(SolveWork::default())
    }
    /// The cycle end: the next cycle's green times and the work spent on them.
    fn cycle_end(
        &mut self,
        cycle: usize,
        queues: &DVector<f64>,
    ) -> Result<(DVector<f64>, SolveWork), TrafficError>;
}

/// Fixed-time control: every junction splits its cycle minus lost time
/// evenly among its phases. A baseline for traffic performance.
#[derive(Debug, Clone)]
pub struct FixedTime {
    greens: DVector<f64>,
}

impl FixedTime {
    pub fn new(net: &Network) -> Self {
        Self {
            greens: net.fixed_time_greens(),
        }
    }
}

impl Controller for FixedTime {
    fn name(&self) -> String {
        "fixed".into()
    }
    fn cycle_end(
        &mut self,
        _cycle: usize,
        _queues: &DVector<f64>,
    ) -> Result<(DVector<f64>, SolveWork), TrafficError> {
        Ok((self.greens.clone(), SolveWork::default()))
    }
}

/// One closed-loop run, per cycle and in total. Stable JSON keys (see
/// docs/traffic.md).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunRecord {
    pub strategy: String,
    pub samples_per_cycle: usize,
    /// Per cycle c: changes and CPU ms of the computation of the control
    /// applied in c, in its last interval and in total (with the samples taken
    /// during cycle c-1). Cycle 0 is decided at t = 0 on the empty network.
    pub changes: Vec<usize>,
    pub changes_total: Vec<usize>,
    pub cpu_ms: Vec<f64>,
    pub cpu_ms_total: Vec<f64>,
    /// Per cycle: the green times applied (s), the queues measured at its
    /// end (veh), the source demand (veh/h).
    pub u: Vec<Vec<f64>>,
    pub queues: Vec<Vec<f64>>,
    pub demand: Vec<f64>,
    /// Total time spent in the network and at the source (veh h).
    pub tts_veh_h: f64,
    /// Time-average queue per link (veh).
    pub mean_queue: f64,
    /// Largest queue measured at a cycle end (veh).
    pub max_queue: f64,
    /// Vehicles that left the network, and that arrived.
    pub served: u64,
    pub arrived: u64,
}

/// Runs `controller` on a fresh plant (seeded with `scenario.seed`) for the
/// scenario's cycles. The computation at the end of cycle c decides the
/// green times of cycle c+1; the first decision is taken at t = 0 on the
/// empty network and is recorded as cycle 0's work.
pub fn run(
    net: &Network,
    scenario: &Scenario,
    controller: &mut dyn Controller,
) -> Result<RunRecord, TrafficError> {
    let mut plant = Plant::with_options(net, scenario.seed, scenario.plant);
    let ns = controller.samples_per_cycle().max(1);
    let steps = plant.steps_per_cycle();
    let cycles = scenario.cycles();
    let mut rec = RunRecord {
        strategy: controller.name(),
        samples_per_cycle: ns,
        changes: Vec::with_capacity(cycles),
        changes_total: Vec::with_capacity(cycles),
        cpu_ms: Vec::with_capacity(cycles),
        cpu_ms_total: Vec::with_capacity(cycles),
        u: Vec::with_capacity(cycles),
        queues: Vec::with_capacity(cycles),
        demand: scenario.demand.clone(),
        tts_veh_h: 0.0,
        mean_queue: 0.0,
        max_queue: 0.0,
        served: 0,
        arrived: 0,
    };
    let record_decision = |rec: &mut RunRecord, last: SolveWork, intermediate: SolveWork| {
        rec.changes.push(last.changes);
        rec.cpu_ms.push(last.cpu_ms);
        rec.changes_total.push(intermediate.changes + last.changes);
        rec.cpu_ms_total.push(intermediate.cpu_ms + last.cpu_ms);
    };
    let (mut u, first) = controller.cycle_end(0, &plant.queues())?;
    record_decision(&mut rec, first, SolveWork::default());
    let mut queue_integral = 0.0;
    // Sample i (1..ns-1) is taken at the first plant step at or after i C / ns.
    let sample_steps: Vec<usize> = (1..ns)
        .map(|i| ((i * steps) as f64 / ns as f64).ceil() as usize)
        .collect();
    for cycle in 0..cycles {
        plant.start_cycle(&u, scenario.demand[cycle]);
        let mut next_sample = 0;
        let mut intermediate = SolveWork::default();
        for k in 1..=steps {
            plant.step();
            queue_integral += plant.queues().sum() * super::plant::PLANT_STEP;
            while next_sample < sample_steps.len() && sample_steps[next_sample] <= k {
                if k < steps {
                    let queues = plant.queues();
                    let work = controller.sample(&Sample {
                        cycle,
                        index: next_sample + 1,
                        queues: &queues,
                        elapsed: plant.elapsed_in_cycle(),
                        applied: &u,
                    })?;
                    intermediate.changes += work.changes;
                    intermediate.cpu_ms += work.cpu_ms;
                }
                next_sample += 1;
            }
        }
        let queues = plant.queues();
        rec.max_queue = rec.max_queue.max(queues.max());
        rec.u.push(u.iter().copied().collect());
        rec.queues.push(queues.iter().copied().collect());
        // The control of the next cycle; after the last cycle none is needed.
        if cycle + 1 < cycles {
            let (next_u, last) = controller.cycle_end(cycle + 1, &queues)?;
            u = next_u;
            record_decision(&mut rec, last, intermediate);
        }
    }
    let totals = plant.totals();
    rec.tts_veh_h = totals.time_spent_veh_h;
    rec.mean_queue = queue_integral / (cycles as f64 * net.spec.cycle * net.n_links() as f64);
    rec.served = totals.served;
    rec.arrived = totals.arrived;
    Ok(rec)
}

/// Times a closure in milliseconds.
pub fn timed<T>(f: impl FnOnce() -> T) -> (T, f64) {
    let start = Instant::now();
    let out = f();
    (out, start.elapsed().as_secs_f64() * 1e3)
}
