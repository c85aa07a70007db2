//! One traffic study: every strategy on one scenario, the n_s sweep of the
//! paper's Fig. 6, and the paper's rule for n_s, `T_s = T_c / (n_a + 1)`
//! with n_a the mean active-set changes per cycle of a closed-loop `oass` run.

use std::collections::BTreeMap;

use super::closed_loop::{run, RunRecord, TrafficError};
use super::network::Network;
use super::report::{StudyJson, Summary, SweepRow};
use super::scenario::Scenario;
use super::strategies::{IntervalSettings, MpcController, Strategy};
use crate::mpc::condense_with;
use crate::mpqp::Mpqp;
use crate::tolerances::Tolerances;

/// The network's condensed traffic mpQP.
pub fn traffic_qp(net: &Network, tol: &Tolerances) -> Result<Mpqp, TrafficError> {
    Ok(condense_with(&net.mpc_spec(), tol)?)
}

/// One closed-loop run of `strategy`.
pub fn run_strategy(
    net: &Network,
    qp: &Mpqp,
    scenario: &Scenario,
    strategy: Strategy,
    settings: IntervalSettings,
    tol: &Tolerances,
) -> Result<RunRecord, TrafficError> {
    run_strategy_repeated(net, qp, scenario, strategy, settings, 1, tol)
}

/// [`run_strategy`] with every cycle-end homotopy timed `repeats` times
/// (the minimum is recorded; see [`MpcController::with_timing_repeats`]).
pub fn run_strategy_repeated(
    net: &Network,
    qp: &Mpqp,
    scenario: &Scenario,
    strategy: Strategy,
    settings: IntervalSettings,
    repeats: usize,
    tol: &Tolerances,
) -> Result<RunRecord, TrafficError> {
    let mut controller = MpcController::new(strategy, qp, net.n_inputs, *tol, settings, Some(net))?
        .with_timing_repeats(repeats);
    run(net, scenario, &mut controller)
}

/// Runs each strategy; `progress` is told which one starts.
pub fn run_all(
    net: &Network,
    scenario: &Scenario,
    strategies: &[Strategy],
    settings: IntervalSettings,
    tol: &Tolerances,
    progress: &mut dyn FnMut(Strategy),
) -> Result<StudyJson, TrafficError> {
    run_all_repeated(net, scenario, strategies, settings, 1, tol, progress)
}

/// [`run_all`] with repeated cycle-end timings ([`run_strategy_repeated`]).
pub fn run_all_repeated(
    net: &Network,
    scenario: &Scenario,
    strategies: &[Strategy],
    settings: IntervalSettings,
    repeats: usize,
    tol: &Tolerances,
    progress: &mut dyn FnMut(Strategy),
) -> Result<StudyJson, TrafficError> {
    let qp = traffic_qp(net, tol)?;
    let mut out = BTreeMap::new();
    for &s in strategies {
        progress(s);
        out.insert(
            s.key().to_string(),
            run_strategy_repeated(net, &qp, scenario, s, settings, repeats, tol)?,
        );
    }
    Ok(StudyJson {
        scenario: scenario.kind.to_string(),
        cycles: scenario.cycles(),
        seed: scenario.seed,
        strategies: out,
    })
}

/// The paper's rule: n_s = n_a + 1 with n_a the mean changes per cycle of
/// `oass` (rounded up, so that an interval sees at most about one change).
pub fn paper_samples(oass: &RunRecord) -> (f64, usize) {
    let n_a = Summary::of(oass).changes_mean;
    (n_a, n_a.ceil() as usize + 1)
}

/// Mean last-interval and total changes per cycle for each n_s in `range`.
pub fn sweep(
    net: &Network,
    scenario: &Scenario,
    strategy: Strategy,
    range: std::ops::RangeInclusive<usize>,
    budget: usize,
    tol: &Tolerances,
    progress: &mut dyn FnMut(usize),
) -> Result<Vec<SweepRow>, TrafficError> {
    let qp = traffic_qp(net, tol)?;
    let mut out = Vec::new();
    for ns in range {
        progress(ns);
        let rec = run_strategy(
            net,
            &qp,
            scenario,
            strategy,
            IntervalSettings {
                samples: ns,
                budget,
            },
            tol,
        )?;
        let s = Summary::of(&rec);
        out.push((ns, s.changes_mean, s.changes_total_mean));
    }
    Ok(out)
}
