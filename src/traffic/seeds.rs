//! The paper's Tables 2 and 3 over several seeds of the plant and the demand:
//! per seed one closed-loop run of MPC, MPC-oass and the real-time variant
//! (timed sequentially, every cycle-end homotopy timed `repeats` times and
//! its minimum kept), then per figure the mean and the 95 % interval over
//! the seeds ([`Interval`]). rho comes twice: from the timings, as the paper
//! does, and exactly from change counts ([`rho_from_changes`]).
//!
//! [`rho_from_changes`]: super::stats::rho_from_changes

use std::fmt::Write;

use serde::Serialize;

use super::closed_loop::{RunRecord, TrafficError};
use super::network::Network;
use super::plant::PlantOptions;
use super::quality::green_share;
use super::report::{rho_histogram, StudyJson, Summary};
use super::scenario::{Scenario, ScenarioKind};
use super::stats::{parallel_map, rho_histogram_changes, Interval};
use super::strategies::{strategy_name, IntervalSettings, Strategy};
use super::study::{run_all_repeated, run_strategy, traffic_qp};
use crate::tolerances::Tolerances;

/// The figures of one seed's runs in one scenario.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SeedFigures {
    pub seed: u64,
    pub mpc: Summary,
    pub oass: Summary,
    pub ours: Summary,
    /// Shares (%) of cycles in the paper's rho bins, rho from timings.
    pub rho_time: [f64; 4],
    /// The same with rho from change counts.
    pub rho_changes: [f64; 4],
    /// Share (%) of the cycles after the first in which MPC-oass changed
    /// its active set at all.
    pub oass_changing_share: f64,
    /// The same for the real-time variant's last interval.
    pub ours_changing_share: f64,
    /// Mean over the cycles after the first of the largest change of a
    /// measured queue between consecutive cycle ends (veh).
    pub queue_step: f64,
    /// Share of each junction's cycle minus lost time given as green (%,
    /// [`green_share`]); NaN until [`run_seeds`] sets it.
    pub green_share: f64,
}

impl SeedFigures {
    /// From the runs of one seed (`mpc`, `oass`, `ours` in `study`).
    pub fn of(study: &StudyJson) -> Self {
        let rec = |k: &str| &study.strategies[k];
        let (oass, ours) = (rec("oass"), rec("ours"));
        let later = oass.changes.len().saturating_sub(1).max(1);
        let changing = |r: &RunRecord| r.changes.iter().skip(1).filter(|&&c| c > 0).count();
        Self {
            seed: study.seed,
            mpc: Summary::of(rec("mpc")),
            oass: Summary::of(oass),
            ours: Summary::of(ours),
            rho_time: rho_histogram(ours, oass),
            rho_changes: rho_histogram_changes(ours, oass),
            oass_changing_share: 100.0 * changing(oass) as f64 / later as f64,
            ours_changing_share: 100.0 * changing(ours) as f64 / later as f64,
            queue_step: queue_step(oass),
            green_share: f64::NAN,
        }
    }
}

/// Mean over consecutive cycle ends of max_z |x_z(c) - x_z(c-1)|.
fn queue_step(rec: &RunRecord) -> f64 {
    let steps: Vec<f64> = rec
        .queues
        .windows(2)
        .map(|w| {
            w[0].iter()
                .zip(&w[1])
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
        })
        .collect();
    Interval::of(&steps).mean
}

/// One scenario over the seeds: the first seed's full study (every
/// strategy, for the JSON and the figures) and every seed's figures.
#[derive(Debug, Clone)]
pub struct ScenarioSeeds {
    pub kind: ScenarioKind,
    pub main: StudyJson,
    pub seeds: Vec<SeedFigures>,
}

impl ScenarioSeeds {
    /// Mean and interval of one figure over the seeds.
    pub fn interval(&self, f: impl Fn(&SeedFigures) -> f64) -> Interval {
        Interval::of(&self.seeds.iter().map(f).collect::<Vec<_>>())
    }
}

/// Runs `seeds` seeds from `first` (first, first + 1, ...): the first with
/// every strategy, the others with mpc, oass and ours. Sequential, since
/// the runs are timed. `progress` is told each seed.
pub fn run_seeds(
    net: &Network,
    kind: ScenarioKind,
    cycles: usize,
    first: u64,
    seeds: usize,
    plant: PlantOptions,
    settings: IntervalSettings,
    repeats: usize,
    tol: &Tolerances,
    progress: &mut dyn FnMut(u64),
) -> Result<ScenarioSeeds, TrafficError> {
    let mut main = None;
    let mut figures = Vec::new();
    for k in 0..seeds.max(1) {
        let seed = first.wrapping_add(k as u64);
        progress(seed);
        let strategies: &[Strategy] = if k == 0 {
            &Strategy::ALL
        } else {
            &[Strategy::Mpc, Strategy::Oass, Strategy::Ours]
        };
        let scenario = Scenario::new(kind, cycles, seed).with_plant(plant);
        let study = run_all_repeated(
            net,
            &scenario,
            strategies,
            settings,
            repeats,
            tol,
            &mut |_| {},
        )?;
        let mut f = SeedFigures::of(&study);
        f.green_share = green_share(net, &study.strategies["oass"].u);
        figures.push(f);
        if k == 0 {
            main = Some(study);
        }
    }
    Ok(ScenarioSeeds {
        kind,
        main: main.expect("at least one seed ran"),
        seeds: figures,
    })
}

/// Markdown: the paper's Table 2 (max and mean CPU ms per cycle, cycle 0
/// left out) as mean [95 % interval] over the seeds, beside the paper's
/// values; then the last-interval change counts the same way.
pub fn table2_seeds(scenarios: &[ScenarioSeeds], paper: &[[(f64, f64); 3]; 2]) -> String {
    let mut out = String::new();
    let n = scenarios.first().map_or(0, |s| s.seeds.len());
    let _ = writeln!(out, "| strategy | scenario | MaxTime ms, mean [95 % interval] over {n} seeds | paper | AvgTime ms, mean [95 % interval] | paper |");
    let _ = writeln!(out, "|---|---|---|---|---|---|");
    let pick = |f: &SeedFigures, k: usize| -> Summary {
        match k {
            0 => f.mpc.clone(),
            1 => f.oass.clone(),
            _ => f.ours.clone(),
        }
    };
    for k in 0..3 {
        for (i, sc) in scenarios.iter().enumerate() {
            let name = match k {
                0 => "MPC".to_string(),
                1 => "MPC-oass".to_string(),
                _ => format!(
                    "{}, last interval",
                    strategy_name("ours", Some(sc.seeds[0].ours.samples_per_cycle))
                ),
            };
            // Times are positive; a skewed figure's t-interval can reach below 0.
            let max = sc
                .interval(|f| pick(f, k).cpu_ms_max)
                .clamped(0.0, f64::INFINITY);
            let avg = sc
                .interval(|f| pick(f, k).cpu_ms_mean)
                .clamped(0.0, f64::INFINITY);
            let p = paper.get(i).map(|p| p[k]);
            let _ = writeln!(
                out,
                "| {name} | {} | {} | {} | {} | {} |",
                sc.kind,
                max.format(4),
                p.map_or("-".into(), |p| p.0.to_string()),
                avg.format(4),
                p.map_or("-".into(), |p| p.1.to_string()),
            );
        }
    }
    let _ = writeln!(
        out,
        "\nActive-set changes per cycle (real-time: last interval; cycle 0 left out), mean [95 % interval] over the seeds:\n"
    );
    let _ = writeln!(
        out,
        "| strategy | scenario | changes/cycle mean | changes/cycle max | changes/cycle in total |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|");
    for k in 0..3 {
        for sc in scenarios {
            let name = ["MPC", "MPC-oass", "real-time, last interval"][k];
            let _ = writeln!(
                out,
                "| {name} | {} | {} | {} | {} |",
                sc.kind,
                sc.interval(|f| pick(f, k).changes_mean).format(2),
                sc.interval(|f| pick(f, k).changes_max as f64).format(1),
                sc.interval(|f| pick(f, k).changes_total_mean).format(2),
            );
        }
    }
    out
}

/// Markdown: the paper's Table 3 (shares of cycles per rho bin) as mean
/// [95 % interval] over the seeds, rho from timings and from change counts,
/// beside the paper's column.
pub fn table3_seeds(scenarios: &[ScenarioSeeds], paper: &[[f64; 4]; 2]) -> String {
    let labels = [
        "rho <= 0.5",
        "0.5 < rho <= 1",
        "1 < rho <= 1.5",
        "1.5 < rho",
    ];
    let mut out = String::from("| bin | scenario | rho from timings: % of cycles, mean [95 % interval] | rho from change counts (exact) | paper |\n|---|---|---|---|---|\n");
    for (b, label) in labels.iter().enumerate() {
        for (i, sc) in scenarios.iter().enumerate() {
            let _ = writeln!(
                out,
                "| {label} | {} | {} | {} | {} |",
                sc.kind,
                sc.interval(|f| f.rho_time[b]).clamped(0.0, 100.0).format(1),
                sc.interval(|f| f.rho_changes[b])
                    .clamped(0.0, 100.0)
                    .format(1),
                paper
                    .get(i)
                    .map_or("-".into(), |p| format!("{:.0} %", p[b]))
            );
        }
    }
    out
}

/// The change budget's effect: per budget (None: unlimited) and scenario,
/// the last-interval and total changes per cycle of the real-time variant
/// over the seeds. Change counts only, so the runs go in parallel.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BudgetRow {
    pub budget: Option<usize>,
    pub scenario: String,
    pub last: Interval,
    pub total: Interval,
}

/// Runs the real-time variant with each budget on each scenario and seed.
pub fn budget_effect(
    net: &Network,
    kinds: &[ScenarioKind],
    cycles: usize,
    first: u64,
    seeds: usize,
    plant: PlantOptions,
    samples: usize,
    budgets: &[Option<usize>],
    threads: usize,
    tol: &Tolerances,
) -> Result<Vec<BudgetRow>, TrafficError> {
    let qp = traffic_qp(net, tol)?;
    let mut jobs = Vec::new();
    for &budget in budgets {
        for &kind in kinds {
            for k in 0..seeds.max(1) {
                jobs.push((budget, kind, first.wrapping_add(k as u64)));
            }
        }
    }
    let runs = parallel_map(&jobs, threads, |&(budget, kind, seed)| {
        let settings = IntervalSettings {
            samples,
            budget: budget.unwrap_or(usize::MAX),
        };
        run_strategy(
            net,
            &qp,
            &Scenario::new(kind, cycles, seed).with_plant(plant),
            Strategy::Ours,
            settings,
            tol,
        )
        .map(|r| Summary::of(&r))
    });
    let mut rows = Vec::new();
    let mut runs = runs.into_iter();
    for &budget in budgets {
        for &kind in kinds {
            let mut last = Vec::new();
            let mut total = Vec::new();
            for _ in 0..seeds.max(1) {
                let s = runs.next().expect("one run per job")?;
                last.push(s.changes_mean);
                total.push(s.changes_total_mean);
            }
            rows.push(BudgetRow {
                budget,
                scenario: kind.to_string(),
                last: Interval::of(&last),
                total: Interval::of(&total),
            });
        }
    }
    Ok(rows)
}

/// Markdown of [`budget_effect`].
pub fn budget_table(rows: &[BudgetRow]) -> String {
    let mut out = String::from("| budget (changes per intermediate interval) | scenario | last-interval changes per cycle, mean [95 % interval] | changes per cycle in total |\n|---|---|---|---|\n");
    for r in rows {
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} |",
            r.budget.map_or("unlimited".into(), |b| b.to_string()),
            r.scenario,
            r.last.format(2),
            r.total.format(2)
        );
    }
    out
}
