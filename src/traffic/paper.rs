//! The whole reproduction of Zou, Lu and Li (Sections 2.3 and 4) as one
//! markdown report: the 2D example's feasible parameter sets and its change
//! counts, the toy network's strategies in both scenarios, the paper's
//! Tables 2 and 3 as mean and 95 % interval over several seeds (rho from
//! repeated timings and exactly from change counts), the n_s rule and sweep
//! (its Fig. 6), the change budget's effect, and a sentence per claim of
//! the paper that the measurements bear on, each formatted from the values
//! of the run ([`super::claims`]). `empc paper` writes it with the figures.

use std::fmt::Write;
use std::time::Instant;

use super::claims::{claims_section, ClaimInputs};
use super::closed_loop::TrafficError;
use super::network::{ControlVariant, Network};
use super::plant::PlantOptions;
use super::quality::{
    comparison_table, oass_comparison, tts_over_seeds, tts_table, Candidate, TtsRow,
};
use super::report::{strategy_tables, sweep_table, NamedSweep, Summary, SweepRow};
use super::scenario::{Scenario, ScenarioKind, PAPER_CYCLES};
use super::seeds::{
    budget_effect, budget_table, run_seeds, table2_seeds, table3_seeds, BudgetRow, ScenarioSeeds,
};
use super::stats::parallel_map;
use super::strategies::{strategy_name, IntervalSettings, Strategy};
use super::study::{paper_samples, run_all, run_strategy, traffic_qp};
use crate::examples::{traffic2d, Traffic2dVariant};
use crate::mpc::{condense_with, feasible_set_report};
use crate::mpqp::SUMMARY_RADIUS_CAP;
use crate::tolerances::Tolerances;

/// The paper's Table 2 (ms): (max, avg) for mpc, oass, the real-time variant; constant then random.
pub const PAPER_TABLE2: [[(f64, f64); 3]; 2] = [
    [(1024.0, 835.0), (14.0, 0.437), (0.22, 0.1035)],
    [(1010.0, 861.0), (22.0, 0.49), (0.438, 0.1537)],
];
/// The paper's Table 3 (% of cycles per rho bin): constant, random.
pub const PAPER_TABLE3: [[f64; 4]; 2] = [[27.0, 59.0, 12.0, 2.0], [56.0, 25.0, 5.0, 4.0]];
/// The paper's 2D example: changes per cycle for MPC, OASS, and the last
/// intervals of its variant.
pub const PAPER_2D: [[usize; 4]; 3] = [[62, 64, 61, 65], [7, 3, 4, 1], [1, 1, 1, 0]];
/// The paper's Table 1: the cycle time T_c (s) and the simulated horizon
/// (s, "6000s (100 cycles)").
pub const PAPER_CYCLE_SECONDS: f64 = 55.0;
pub const PAPER_HORIZON_SECONDS: f64 = 6000.0;
/// The n_s the paper chose from its sweep (Section 4.3).
pub const PAPER_NS: usize = 30;

/// The sweep takes every n_s up to this, then every [`SWEEP_STEP`]-th.
pub const SWEEP_DENSE: usize = 20;
pub const SWEEP_STEP: usize = 5;

/// The n_s of the sweep up to `max`: 1..=20, then 25, 30, ... and `max`
/// itself: a run costs time linear in n_s, and beyond 20 both curves
/// change slowly (`empc traffic --sweep 60` gives every n_s).
pub fn sweep_grid(max: usize) -> Vec<usize> {
    let mut grid: Vec<usize> = (1..=max.min(SWEEP_DENSE)).collect();
    let mut ns = SWEEP_DENSE + SWEEP_STEP;
    while ns <= max {
        grid.push(ns);
        ns += SWEEP_STEP;
    }
    if grid.last() != Some(&max) {
        grid.push(max);
    }
    grid
}

/// Grid points per axis when measuring the 2D feasible parameter sets.
const GRID: usize = 41;

/// What the report is built from.
#[derive(Debug, Clone)]
pub struct PaperSettings {
    /// The first seed; the seeds are seed, seed + 1, ...
    pub seed: u64,
    /// Seeds of Tables 2 and 3 and of the budget table (>= 1).
    pub seeds: usize,
    /// Timings per cycle-end homotopy (the minimum is kept).
    pub repeats: usize,
    /// Worker threads of the runs that count changes only (the sweep, the
    /// budget table); the timed runs are sequential.
    pub threads: usize,
    pub cycles: usize,
    pub samples: usize,
    pub budget: usize,
    /// Largest n_s of the sweep.
    pub sweep_max: usize,
    /// Horizon of the 2D closed-loop run.
    pub horizon_2d: usize,
    /// The plant of every network run (sections 3-7).
    pub plant: PlantOptions,
    /// "release" or "debug", and the machine, for the timing caveat.
    pub build: String,
}

impl Default for PaperSettings {
    fn default() -> Self {
        Self {
            seed: 1,
            seeds: 10,
            repeats: 5,
            threads: 2,
            cycles: PAPER_CYCLES,
            samples: PAPER_NS,
            budget: 2,
            sweep_max: 60,
            horizon_2d: 10,
            plant: PlantOptions::default(),
            build: String::new(),
        }
    }
}

/// The report and what its figures are drawn from.
pub struct PaperOutput {
    pub markdown: String,
    /// Both scenarios over the seeds (`main`: the first seed's full study,
    /// written as JSON and drawn in the per-cycle figures).
    pub scenarios: Vec<ScenarioSeeds>,
    /// The n_s sweeps on the constant scenario, first seed: (strategy, rows
    /// (n_s, mean last-interval changes, mean total changes)).
    pub sweeps: Vec<NamedSweep>,
    pub budgets: Vec<BudgetRow>,
    /// n_s by the paper's rule (constant scenario, first seed).
    pub rule_samples: usize,
    /// Wall time of each stage (s).
    pub stages: Vec<(String, f64)>,
}

/// The report's name of a network: the paper's toy network, or by name.
pub fn network_title(net: &Network) -> String {
    if net.spec.name == "toy" {
        "Toy network".into()
    } else {
        format!("Network `{}`", net.spec.name)
    }
}

/// Builds the report on the network `toy` (the paper's toy network unless
/// the caller passes another); `progress` is told each stage.
pub fn paper_report(
    toy: &Network,
    net_2d: &Network,
    settings: &PaperSettings,
    progress: &mut dyn FnMut(&str),
) -> Result<PaperOutput, TrafficError> {
    let tol = Tolerances::default();
    let mut stages = Vec::new();
    let mut clock = Instant::now();
    let mut lap = |name: &str, stages: &mut Vec<(String, f64)>| {
        stages.push((name.to_string(), clock.elapsed().as_secs_f64()));
        clock = Instant::now();
    };
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# Reproduction of Zou, Lu and Li: computation load balancing real-time MPC\n"
    );
    let _ = writeln!(md, "Generated by `empc paper` ({}); seeds {}..{} ({} seeds; the first seed's runs give the per-scenario tables, the JSON and the figures), {} cycles, n_s = {}, budget {} changes per intermediate interval, each cycle-end homotopy timed {} times (minimum kept). Change counts are exact and machine independent; CPU times are wall times of this build on this machine, compared by ratios (the paper's are Matlab/qpOASES on 2018 hardware). Figures are numbered as in the paper (Figs. 3-8), tables too (Tables 2-3).\n", settings.build, settings.seed, settings.seed.wrapping_add(settings.seeds.max(1) as u64 - 1), settings.seeds.max(1), settings.cycles, settings.samples, settings.budget, settings.repeats.max(1));
    let _ = writeln!(
        md,
        "Network `{}` ({} junctions, {} links) for sections 3-7; plant: {} arrivals, {} travel.\n",
        toy.spec.name,
        toy.spec.junctions.len(),
        toy.spec.links.len(),
        settings.plant.arrivals,
        settings.plant.travel
    );

    // 1. The 2D example: feasible parameter sets.
    progress("2D feasible sets");
    let _ = writeln!(
        md,
        "## 1. The 2D example (Section 2.3): feasible parameter sets\n"
    );
    let _ = writeln!(md, "As printed the example is oversaturated: at most 0.48 * 60 = 28.8 vehicles leave per cycle, 76 arrive. With hard state constraints the feasible parameter set shrinks with N (grid 41 x 41 over the box):\n");
    let _ = writeln!(md, "| N | feasible grid points | share |\n|---|---|---|");
    for n in 1..=6 {
        let spec = traffic2d(n, Traffic2dVariant::Base, false);
        let qp = condense_with(&spec, &tol)?;
        let r = feasible_set_report(&qp, &spec, GRID, SUMMARY_RADIUS_CAP, &tol);
        if r.nonempty {
            let share = r.grid_fraction().unwrap_or(0.0);
            let _ = writeln!(
                md,
                "| {n} | {} / {} | {:.1} % |",
                r.grid_feasible,
                r.grid_points,
                100.0 * share
            );
        } else {
            let _ = writeln!(md, "| {n} | empty | 0 % |");
        }
    }
    let _ = writeln!(md, "\nThe paper does not mention it; since the queues grow by at least 47 vehicles per cycle whatever the control, no closed loop with hard state constraints stays feasible for long. We run it with soft state constraints.\n");

    // 2. The 2D example in closed loop.
    progress("2D closed loop");
    let mut net2 = net_2d.clone();
    net2.spec.horizon = settings.horizon_2d;
    let scen2 = Scenario::with_constant_demand(
        ScenarioKind::Constant,
        5,
        settings.seed,
        net2.spec.model_demand,
    );
    let s2 = run_all(
        &net2,
        &scen2,
        &[Strategy::Mpc, Strategy::Oass, Strategy::Ours],
        IntervalSettings {
            samples: settings.samples,
            budget: settings.budget,
        },
        &tol,
        &mut |_| {},
    )?;
    let _ = writeln!(
        md,
        "## 2. The 2D example in closed loop (horizon {})\n",
        settings.horizon_2d
    );
    let _ = writeln!(
        md,
        "| strategy | measured, cycles 1-4 | paper |\n|---|---|---|"
    );
    for (k, key) in ["mpc", "oass", "ours"].iter().enumerate() {
        let record = &s2.strategies[*key];
        let c = &record.changes;
        let _ = writeln!(
            md,
            "| {}{} | {:?} | {:?} |",
            strategy_name(key, Some(record.samples_per_cycle)),
            if k == 2 { ", last interval" } else { "" },
            &c[1..5.min(c.len())],
            PAPER_2D[k]
        );
    }
    let _ = writeln!(md, "\nCold-start counts depend on the solver and the horizon (the paper gives neither); the OASS and last-interval counts agree in order of magnitude: the homotopy needs a few changes per cycle, the interval strategy almost none at the cycle end.\n");

    lap("2D example", &mut stages);

    // 3. The toy network: every seed of both scenarios, timed sequentially.
    let interval_settings = IntervalSettings {
        samples: settings.samples,
        budget: settings.budget,
    };
    let mut scenarios = Vec::new();
    for kind in [ScenarioKind::Constant, ScenarioKind::Random] {
        let seeds = run_seeds(
            toy,
            kind,
            settings.cycles,
            settings.seed,
            settings.seeds,
            settings.plant,
            interval_settings,
            settings.repeats,
            &tol,
            &mut |seed| progress(&format!("network runs, {kind} scenario, seed {seed}")),
        )?;
        scenarios.push(seeds);
    }
    lap("network runs timed over the seeds", &mut stages);
    for (i, sc) in scenarios.iter().enumerate() {
        let study = &sc.main;
        let _ = writeln!(
            md,
            "## 3.{} {}, {} scenario, seed {}\n",
            i + 1,
            network_title(toy),
            sc.kind,
            study.seed
        );
        let recs: Vec<_> = study.strategies.values().collect();
        md.push_str(&strategy_tables(&recs));
        let sum = |k: &str| Summary::of(&study.strategies[k]);
        let (m, o, u) = (sum("mpc"), sum("oass"), sum("ours"));
        let p = PAPER_TABLE2[i];
        let _ = writeln!(md, "\nAverage-time ratios of this seed, measured vs paper: oass/mpc {:.3} vs {:.4}; real-time/oass {:.3} vs {:.3}. Our cold start is a homotopy in the same compiled solver, so it is far less expensive relative to OASS than the paper's Matlab baseline; the last-interval work of the interval strategy falls further below OASS than in the paper ({:.2} changes on average against {:.2} for oass). The three strategies apply the same green times (last column), hence the same traffic performance, as the paper's method requires.\n", o.cpu_ms_mean / m.cpu_ms_mean, p[1].1 / p[0].1, u.cpu_ms_mean / o.cpu_ms_mean, p[2].1 / p[1].1, u.changes_mean, o.changes_mean);
    }
    let n_seeds = scenarios[0].seeds.len();
    let _ = writeln!(md, "## 3.3 Table 2 over {n_seeds} seeds\n\nMaximum and average CPU time per cycle (cycle 0, a cold start for every strategy, left out) per seed, then the mean and the 95 % t-interval of those over the seeds (cut at 0). MPC's cold starts are timed once per cycle; MPC-oass and the real-time variant's last interval take the minimum of {} timings from the same solver state.\n", settings.repeats.max(1));
    md.push_str(&table2_seeds(&scenarios, &PAPER_TABLE2));
    let _ = writeln!(md, "\n## 3.4 Table 3 over {n_seeds} seeds\n\nrho = time(real-time, last interval) / time(MPC-oass) per cycle, and the exact rho = (changes(real-time, last interval) + 1) / (changes(MPC-oass) + 1) (a homotopy with k changes runs k + 1 segments); the share of the cycles after the first in each bin, mean and 95 % interval over the seeds (cut to [0, 100]).\n");
    md.push_str(&table3_seeds(&scenarios, &PAPER_TABLE3));

    // 4. n_s: the paper's rule and the sweep (change counts only: parallel).
    progress("n_s rule and sweep");
    let constant = Scenario::new(ScenarioKind::Constant, settings.cycles, settings.seed)
        .with_plant(settings.plant);
    let (n_a, rule_samples) = paper_samples(&scenarios[0].main.strategies["oass"]);
    let _ = writeln!(md, "\n## 4. Choosing n_s\n\nThe paper's rule T_s = T_c / (n_a + 1) with n_a = {n_a:.2} (mean changes per cycle of MPC-oass, constant scenario, seed {}) gives n_s = {rule_samples}; the paper settled on n_s = {PAPER_NS} from its sweep (Fig. 6).\n", settings.seed);
    let qp = traffic_qp(toy, &tol)?;
    let sweep_strategies = [Strategy::Ours, Strategy::OursPredicted];
    let jobs: Vec<(Strategy, usize)> = sweep_strategies
        .iter()
        .flat_map(|&s| {
            sweep_grid(settings.sweep_max)
                .into_iter()
                .map(move |ns| (s, ns))
        })
        .collect();
    let rows = parallel_map(&jobs, settings.threads, |&(strategy, ns)| {
        let settings = IntervalSettings {
            samples: ns,
            budget: settings.budget,
        };
        run_strategy(toy, &qp, &constant, strategy, settings, &tol).map(|r| {
            let s = Summary::of(&r);
            (ns, s.changes_mean, s.changes_total_mean)
        })
    });
    let mut sweeps: Vec<NamedSweep> = Vec::new();
    let mut rows = rows.into_iter();
    for strategy in sweep_strategies {
        let mut table: Vec<SweepRow> = Vec::new();
        for _ in sweep_grid(settings.sweep_max) {
            table.push(rows.next().expect("one row per job")?);
        }
        let _ = writeln!(
            md,
            "n_s sweep, {} (the paper's Fig. 6; constant scenario, seed {}):\n",
            strategy_name(strategy.key(), None),
            settings.seed
        );
        md.push_str(&sweep_table(&table));
        md.push('\n');
        sweeps.push((strategy.key().to_string(), table));
    }
    let _ = writeln!(md, "The predicted-state variant (our proposal) aims each intermediate homotopy at the model's prediction of the cycle-end queues; compare the two sweeps: it helps most where few samples are taken.\n");
    lap("n_s sweep", &mut stages);

    // 5. The change budget (change counts only: parallel).
    progress("change budget");
    // The study's own budget comes from the timed runs; the others run here.
    let others: Vec<Option<usize>> = [Some(1), Some(settings.budget.max(2)), None]
        .into_iter()
        .filter(|&b| b != Some(settings.budget))
        .collect();
    let mut budgets = budget_effect(
        toy,
        &[ScenarioKind::Constant],
        settings.cycles,
        settings.seed,
        settings.seeds,
        settings.plant,
        settings.samples,
        &others,
        settings.threads,
        &tol,
    )?;
    budgets.push(BudgetRow {
        budget: Some(settings.budget),
        scenario: ScenarioKind::Constant.to_string(),
        last: scenarios[0].interval(|f| f.ours.changes_mean),
        total: scenarios[0].interval(|f| f.ours.changes_total_mean),
    });
    budgets.sort_by_key(|r| r.budget.unwrap_or(usize::MAX));
    let _ = writeln!(md, "## 5. The change budget\n\nThe real-time variant ({} intervals, constant scenario) with a few or unlimited active-set changes per intermediate interval (the last interval always runs to its target), over the {n_seeds} seeds:\n", settings.samples);
    md.push_str(&budget_table(&budgets));
    md.push('\n');
    lap("change budget", &mut stages);

    // 6. Control quality: the tuc variant against fixed-time control, and
    // the paper's comparison redone on it (change counts: parallel).
    progress("control quality");
    md.push_str(&quality_section(
        toy,
        &scenarios,
        settings,
        interval_settings,
        &tol,
    )?);
    lap("control quality", &mut stages);

    // 7. The paper's claims, measured.
    progress("claims");
    let inputs = ClaimInputs {
        toy,
        net_2d,
        scenarios: &scenarios,
        sweeps: &sweeps,
        n_a,
        rule_samples,
        cycles: settings.cycles,
        seed: settings.seed,
        plant: settings.plant,
    };
    md.push_str(&claims_section(&inputs, &tol)?);
    lap("claims", &mut stages);
    Ok(PaperOutput {
        markdown: md,
        scenarios,
        sweeps,
        budgets,
        rule_samples,
        stages,
    })
}

/// Seeds of the OASS / real-time comparison on the tuc variant (at most):
/// its change counts vary little between seeds, and the report's time
/// budget is spent on the paper's own tables.
pub const TUC_COMPARISON_SEEDS: usize = 3;

/// Section 6: TTS of fixed-time control and of the `paper` and `tuc`
/// formulations over the seeds of both scenarios (the `paper` rows from the
/// timed MPC-oass runs), and MPC-oass against the real-time variant on `tuc`.
fn quality_section(
    toy: &Network,
    scenarios: &[ScenarioSeeds],
    settings: &PaperSettings,
    interval_settings: IntervalSettings,
    tol: &Tolerances,
) -> Result<String, TrafficError> {
    let mut md = String::from("## 6. Control quality: fixed-time control and the tuc variant\n\n");
    let tuc = Candidate::variant(toy, ControlVariant::Tuc);
    let _ = writeln!(md, "The paper's formulation (eq. 12: the cycle row `sum u + L <= C`, R on u) loses to fixed-time control (even splits) on the toy network with the default plant (docs/traffic.md; the rows below are this run's, on the network and plant named at the top); the tuc variant ({}: every junction runs its whole cycle, R weighs the departure from the fixed-time plan, as in TUC) beats it. Total time spent over the seeds (MPC, paper: the timed MPC-oass runs above; the other rows run here; docs/traffic.md has the experiments that isolate the cause):\n", tuc.net.as_ref().map_or(String::new(), |n| n.formulation_text()));
    let mut summary = Vec::new();
    for sc in scenarios {
        let mut rows = tts_over_seeds(
            toy,
            &[Candidate::fixed(), tuc.clone()],
            sc.kind,
            super::scenario::CONSTANT_DEMAND,
            settings.cycles,
            settings.seed,
            settings.seeds,
            settings.plant,
            Strategy::Oass,
            settings.threads,
            tol,
        )?;
        rows.insert(
            1,
            TtsRow {
                name: "MPC, paper".into(),
                tts: sc.seeds.iter().map(|f| f.oass.tts_veh_h).collect(),
                green_share: sc.seeds.iter().map(|f| f.green_share).collect(),
            },
        );
        let _ = writeln!(md, "{} scenario:\n\n{}", sc.kind, tts_table(&rows));
        summary.push((sc.kind, rows));
    }
    let seeds = settings.seeds.clamp(1, TUC_COMPARISON_SEEDS);
    let tuc_net = tuc.net.as_ref().expect("an MPC candidate has a network");
    let rows = oass_comparison(
        tuc_net,
        &[ScenarioKind::Constant, ScenarioKind::Random],
        settings.cycles,
        settings.seed,
        seeds,
        settings.plant,
        interval_settings,
        settings.threads,
        tol,
    )?;
    let _ = writeln!(md, "The paper's comparison on the tuc variant: MPC-oass against the real-time variant ({} intervals, budget {}), change counts and mean CPU ms per cycle after the first, mean [95 % interval] over seeds {}..{} (exact rho from change counts; the times are single timings of runs made two at a time, for orientation only; both apply the same optimum, the last column):\n\n{}", interval_settings.samples, interval_settings.budget, settings.seed, settings.seed.wrapping_add(seeds as u64 - 1), comparison_table(&rows));
    for ((kind, tts), row) in summary.iter().zip(&rows) {
        let (fixed, paper, tuc) = (&tts[0], &tts[1], &tts[2]);
        let below = tuc
            .tts
            .iter()
            .zip(&fixed.tts)
            .filter(|(a, b)| a < b)
            .count();
        let paper_oass = scenarios
            .iter()
            .find(|s| s.kind == *kind)
            .map_or(f64::NAN, |s| s.interval(|f| f.oass.changes_mean).mean);
        let _ = writeln!(md, "- {kind}: tuc {:.2} veh h against fixed-time {:.2} and paper {:.2} (below fixed-time in {below} of {} seeds); the paper's formulation gives {:.1} % of the green a junction could use, tuc all of it. On tuc MPC-oass changes its active set {:.2} times per cycle (paper: {paper_oass:.2}), so the real-time variant has little to spread: its last interval does {:.2} changes, all intervals {:.2}.", tuc.interval().mean, fixed.interval().mean, paper.interval().mean, tuc.tts.len(), paper.green_share.iter().sum::<f64>() / paper.green_share.len().max(1) as f64, row.oass.mean, row.last.mean, row.total.mean);
    }
    md.push('\n');
    Ok(md)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sweep_grid_is_dense_then_coarse() {
        assert_eq!(sweep_grid(3), vec![1, 2, 3]);
        let grid = sweep_grid(60);
        assert_eq!(grid.len(), 20 + 8);
        assert!(grid.contains(&PAPER_NS) && grid.ends_with(&[55, 60]));
        assert_eq!(sweep_grid(22).last(), Some(&22));
    }
}
