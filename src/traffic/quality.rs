//! Control quality: total time spent (TTS) of the MPC formulations against
//! fixed-time control over several seeds of the plant and the demand, and
//! the change counts of MPC-oass and the real-time variant on a formulation
//! (the paper's comparison redone on another controller).
//!
//! Every MPC strategy applies the same optimum ([`super::strategies`]), so
//! one run per seed of one strategy gives a formulation's traffic figures
//! (`oass` is the cheapest; `mpc` is a cold start per cycle); the
//! real-time variant is run only where its change counts are wanted.

use std::fmt::Write;

use super::closed_loop::{run, FixedTime, TrafficError};
use super::network::{ControlVariant, Network};
use super::plant::PlantOptions;
use super::report::Summary;
use super::scenario::{Scenario, ScenarioKind};
use super::stats::{parallel_map, rho_histogram_changes, Interval};
use super::strategies::{IntervalSettings, Strategy};
use super::study::{run_strategy, traffic_qp};
use crate::tolerances::Tolerances;

/// A controller of the TTS comparison: fixed-time, or an MPC formulation
/// (the network with its spec's formulation fields set).
#[derive(Debug, Clone)]
pub struct Candidate {
    pub name: String,
    /// None: fixed-time control.
    pub net: Option<Network>,
}

impl Candidate {
    /// Fixed-time control (even splits) on `net`'s plant.
    pub fn fixed() -> Self {
        Self {
            name: "fixed-time".into(),
            net: None,
        }
    }

    /// A named MPC variant on `net`.
    pub fn variant(net: &Network, variant: ControlVariant) -> Self {
        let mut net = net.clone();
        net.set_controller(variant);
        Self {
            name: format!("MPC, {variant}"),
            net: Some(net),
        }
    }
}

/// TTS of each candidate per seed, and the share of each junction's
/// cycle (minus lost time) given as green, averaged over junctions and
/// cycles (%).
#[derive(Debug, Clone)]
pub struct TtsRow {
    pub name: String,
    pub tts: Vec<f64>,
    pub green_share: Vec<f64>,
}

/// Mean over cycles and junctions of `sum_i u_{j,i} / (C - L_j)` (%).
pub fn green_share(net: &Network, u: &[Vec<f64>]) -> f64 {
    let mut sum = 0.0;
    let mut n = 0usize;
    for greens in u {
        for (j, junction) in net.spec.junctions.iter().enumerate() {
            let first = net.junction_first_input[j];
            let used: f64 = greens[first..first + junction.phases.len()].iter().sum();
            sum += used / (net.spec.cycle - junction.lost_time);
            n += 1;
        }
    }
    100.0 * sum / n.max(1) as f64
}

impl TtsRow {
    pub fn interval(&self) -> Interval {
        Interval::of(&self.tts)
    }
}

/// TTS of every candidate on seeds `first..first + seeds` of one scenario
/// (constant demand `demand`), each run on `plant`'s plant, the MPC
/// candidates with `strategy` (`mpc` is exact on every formulation, `oass`
/// is cheaper); runs in parallel on `threads` (TTS does not depend on
/// timing).
#[allow(clippy::too_many_arguments)]
pub fn tts_over_seeds(
    plant_net: &Network,
    candidates: &[Candidate],
    kind: ScenarioKind,
    demand: f64,
    cycles: usize,
    first: u64,
    seeds: usize,
    plant: PlantOptions,
    strategy: Strategy,
    threads: usize,
    tol: &Tolerances,
) -> Result<Vec<TtsRow>, TrafficError> {
    let qps = candidates
        .iter()
        .map(|c| c.net.as_ref().map(|n| traffic_qp(n, tol)).transpose())
        .collect::<Result<Vec<_>, _>>()?;
    let jobs: Vec<(usize, u64)> = (0..candidates.len())
        .flat_map(|c| (0..seeds.max(1) as u64).map(move |k| (c, first.wrapping_add(k))))
        .collect();
    let results = parallel_map(&jobs, threads, |&(c, seed)| {
        let scenario = Scenario::with_constant_demand(kind, cycles, seed, demand).with_plant(plant);
        match (&candidates[c].net, &qps[c]) {
            (Some(net), Some(qp)) => run_strategy(
                net,
                qp,
                &scenario,
                strategy,
                IntervalSettings {
                    samples: 1,
                    budget: 1,
                },
                tol,
            ),
            _ => run(plant_net, &scenario, &mut FixedTime::new(plant_net)),
        }
        .map(|r| (r.tts_veh_h, green_share(plant_net, &r.u)))
    });
    let mut rows: Vec<TtsRow> = candidates
        .iter()
        .map(|c| TtsRow {
            name: c.name.clone(),
            tts: Vec::new(),
            green_share: Vec::new(),
        })
        .collect();
    for (&(c, _), r) in jobs.iter().zip(results) {
        let (tts, share) = r?;
        rows[c].tts.push(tts);
        rows[c].green_share.push(share);
    }
    Ok(rows)
}

/// The TTS table: mean and 95 % interval over the seeds, and in how many
/// seeds each controller beats the first row (fixed-time control).
pub fn tts_table(rows: &[TtsRow]) -> String {
    let mut md = String::from(
        "| controller | TTS (veh h), mean [95 % interval] | min | max | seeds below the first row | green used (% of C - L) |\n|---|---|---|---|---|---|\n",
    );
    let base = rows.first().map(|r| r.tts.clone()).unwrap_or_default();
    for (i, row) in rows.iter().enumerate() {
        let wins = if i == 0 {
            "-".to_string()
        } else {
            let n = row.tts.iter().zip(&base).filter(|(a, b)| a < b).count();
            format!("{n} / {}", row.tts.len())
        };
        let _ = writeln!(
            md,
            "| {} | {} | {:.2} | {:.2} | {wins} | {:.1} |",
            row.name,
            row.interval().format(2),
            row.tts.iter().copied().fold(f64::INFINITY, f64::min),
            row.tts.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            Interval::of(&row.green_share).mean,
        );
    }
    md
}

/// Change counts of MPC-oass and the real-time variant on one formulation
/// and scenario over the seeds (means over the cycles after the first).
#[derive(Debug, Clone)]
pub struct ComparisonRow {
    pub scenario: ScenarioKind,
    pub oass: Interval,
    pub last: Interval,
    pub total: Interval,
    /// Share (%) of cycles with the exact rho (from change counts) <= 0.5.
    pub rho_le_half: Interval,
    /// Mean CPU ms per cycle of MPC-oass and of the real-time variant's
    /// last interval (single timings, runs two at a time on the threads).
    pub oass_ms: Interval,
    pub last_ms: Interval,
    /// Largest green-time difference between the two (s): both apply the same optimum.
    pub max_du: f64,
}

/// The paper's OASS / real-time comparison on `net`'s formulation: per
/// scenario and seed one MPC-oass and one real-time run (change counts
/// only, in parallel).
#[allow(clippy::too_many_arguments)]
pub fn oass_comparison(
    net: &Network,
    kinds: &[ScenarioKind],
    cycles: usize,
    first: u64,
    seeds: usize,
    plant: PlantOptions,
    settings: IntervalSettings,
    threads: usize,
    tol: &Tolerances,
) -> Result<Vec<ComparisonRow>, TrafficError> {
    let qp = traffic_qp(net, tol)?;
    let jobs: Vec<(ScenarioKind, u64, Strategy)> = kinds
        .iter()
        .flat_map(|&kind| {
            (0..seeds.max(1) as u64).flat_map(move |k| {
                [Strategy::Oass, Strategy::Ours].map(|s| (kind, first.wrapping_add(k), s))
            })
        })
        .collect();
    let results = parallel_map(&jobs, threads, |&(kind, seed, strategy)| {
        run_strategy(
            net,
            &qp,
            &Scenario::new(kind, cycles, seed).with_plant(plant),
            strategy,
            settings,
            tol,
        )
    });
    let mut results = results.into_iter();
    let mut rows = Vec::new();
    for &kind in kinds {
        let (mut oass, mut last, mut total, mut rho, mut max_du) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new(), 0.0f64);
        let (mut oass_ms, mut last_ms) = (Vec::new(), Vec::new());
        for _ in 0..seeds.max(1) {
            let o = results.next().expect("one result per job")?;
            let r = results.next().expect("one result per job")?;
            let (so, sr) = (Summary::of(&o), Summary::of(&r));
            oass.push(so.changes_mean);
            last.push(sr.changes_mean);
            total.push(sr.changes_total_mean);
            oass_ms.push(so.cpu_ms_mean);
            last_ms.push(sr.cpu_ms_mean);
            rho.push(rho_histogram_changes(&r, &o)[0]);
            max_du = max_du.max(super::report::control_difference(&o, &r));
        }
        let count = |v: &[f64]| Interval::of(v).clamped(0.0, f64::INFINITY);
        rows.push(ComparisonRow {
            scenario: kind,
            oass: count(&oass),
            last: count(&last),
            total: count(&total),
            rho_le_half: Interval::of(&rho).clamped(0.0, 100.0),
            oass_ms: count(&oass_ms),
            last_ms: count(&last_ms),
            max_du,
        });
    }
    Ok(rows)
}

/// The comparison as a markdown table.
pub fn comparison_table(rows: &[ComparisonRow]) -> String {
    let mut md = String::from(
        "| scenario | MPC-oass changes per cycle | real-time, last interval | real-time, all intervals | cycles with exact rho <= 0.5 (%) | CPU ms mean, MPC-oass | CPU ms mean, real-time last interval | max green difference (s) |\n|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} | {:.1e} |",
            r.scenario,
            r.oass.format(2),
            r.last.format(2),
            r.total.format(2),
            r.rho_le_half.format(1),
            r.oass_ms.format(4),
            r.last_ms.format(4),
            r.max_du
        );
    }
    md
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_tts_table_counts_wins_against_the_first_row() {
        let rows = vec![
            TtsRow {
                name: "fixed-time".into(),
                tts: vec![10.0, 12.0, 11.0],
                green_share: vec![100.0; 3],
            },
            TtsRow {
                name: "MPC, tuc".into(),
                tts: vec![9.0, 12.5, 10.0],
                green_share: vec![80.0; 3],
            },
        ];
        let md = tts_table(&rows);
        assert!(md.contains("| MPC, tuc | 10.50 ["), "{md}");
        assert!(md.contains("| 2 / 3 | 80.0 |"), "{md}");
        assert!(md.contains("| fixed-time | 11.00 ["), "{md}");
        let net = Network::toy();
        let full = net.fixed_time_greens().iter().copied().collect::<Vec<_>>();
        let half: Vec<f64> = full.iter().map(|g| g / 2.0).collect();
        assert!((green_share(&net, &[full.clone(), half]) - 75.0).abs() < 1e-12);
    }
}
