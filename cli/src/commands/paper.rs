//! `empc paper -o DIR`: the whole reproduction of the paper's Sections 2.3
//! and 4, written to `DIR/REPORT.md` with the study JSON and the figures
//! beside it, numbered as in the paper: Figs. 3-4 (the 2D partition with the
//! closed-loop trajectory, the OASS homotopies and the real-time variant's
//! sub-paths), Fig. 5 (the toy network from its network file), Fig. 6 (the
//! n_s sweep, last-interval and total changes), Figs. 7-8 (changes per
//! cycle, one panel per strategy, cycle 0 left out). Timing figures are only
//! meaningful from a release build.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use crate::atomic;
use crate::commands::demo::{
    build_example, demand_text, demo_scene, DemoFormulation, PAPER_LAST_INTERVAL_CHANGES,
    PAPER_OASS_CHANGES, PAPER_REGIONS, START_QUEUES,
};
use crate::commands::traffic::PlantArgs;
use crate::output::{bad_input, bounded, failed, CliError};
use crate::progress::Progress;
use clap::Args;
use empc::traffic::closed_loop::TrafficError;
use empc::traffic::network::TRAFFIC2D_NETWORK;
use empc::traffic::paper::{
    network_title, paper_report, PaperOutput, PaperSettings, PAPER_NS, SWEEP_DENSE, SWEEP_STEP,
};
use empc::traffic::strategies::strategy_name;
use empc::traffic::Network;
use empc::Tolerances;
use empc_plot::{render_chart_png, render_chart_svg, render_png, Chart, PlotError, PlotOptions};

use empc_plot::render_svg;

/// Bounds of the flags (beyond them the report would not end in a day).
const MAX_SWEEP: usize = 1_000;
const MAX_CYCLES: usize = 100_000;
const MAX_SEEDS: usize = 1_000;
const MAX_REPEATS: usize = 100;

/// The 2D closed loop of Figs. 3-4: the demo's default formulation, sample
/// intervals and cycles (the paper draws four cycles).
const FIG34_FORMULATION: DemoFormulation = DemoFormulation::Paper44;
const FIG34_NS: usize = 6;
const FIG34_CYCLES: usize = 4;

/// The figure files, by the paper's figure numbers.
pub const FIG3: &str = "fig3-partition-oass.svg";
pub const FIG4: &str = "fig4-partition-realtime.svg";
pub const FIG5: &str = "fig5-toy-network.svg";
pub const FIG6: &str = "fig6-ns-sweep.svg";
pub const FIG7: &str = "fig7-changes-constant.svg";
pub const FIG8: &str = "fig8-changes-random.svg";

#[derive(Args)]
pub struct PaperArgs {
    /// Output directory (created when missing).
    #[arg(short, long)]
    pub output: PathBuf,
    /// First seed of the plant and the demand (any value; the same seeds
    /// give the same change counts).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Seeds of Tables 2-3 and of the budget table: seed, seed + 1, ...
    /// (1 to 1000; means and 95 % intervals are over these).
    #[arg(long, default_value_t = 10, value_parser = bounded::<1, MAX_SEEDS>)]
    pub seeds: usize,
    /// Timings of each cycle-end homotopy; the minimum is kept (1 to 100).
    #[arg(long, default_value_t = 5, value_parser = bounded::<1, MAX_REPEATS>)]
    pub repeats: usize,
    /// Largest n_s of the sweep (the paper's Fig. 6 uses 60; 1 to 1000).
    #[arg(long, default_value_t = 60, value_parser = bounded::<1, MAX_SWEEP>)]
    pub sweep: usize,
    /// Signal cycles of each closed-loop run (the paper's 100; 2 to 100000).
    #[arg(long, default_value_t = 100, value_parser = bounded::<2, MAX_CYCLES>)]
    pub cycles: usize,
    /// The network and plant of sections 3-7 (the paper's toy network and
    /// the study's plant by default), as `empc traffic` takes them.
    #[command(flatten)]
    pub plant: PlantArgs,
}

pub fn run(args: PaperArgs) -> Result<ExitCode, CliError> {
    let start = Instant::now();
    // The network of sections 3-7: the paper's toy network unless --network.
    let toy = args.plant.network()?;
    let plant = args.plant.plant()?;
    let net_2d = Network::from_toml_str(TRAFFIC2D_NETWORK).map_err(failed)?;
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let settings = PaperSettings {
        seed: args.seed,
        seeds: args.seeds,
        repeats: args.repeats,
        threads,
        cycles: args.cycles,
        sweep_max: args.sweep,
        plant,
        build: format!(
            "{} build, {threads} logical CPUs",
            if cfg!(debug_assertions) {
                "debug"
            } else {
                "release"
            },
        ),
        ..PaperSettings::default()
    };
    let bar = Progress::new("paper", None);
    let out = paper_report(&toy, &net_2d, &settings, &mut |stage| {
        bar.message(stage.to_string())
    })
    .map_err(|e| match e {
        TrafficError::Problem(p) => bad_input(p),
        other => failed(other),
    })?;
    for sc in &out.scenarios {
        let text = serde_json::to_string_pretty(&sc.main).map_err(failed)?;
        let path = args
            .output
            .join(format!("traffic-{}.json", sc.main.scenario));
        atomic::write_bytes(&path, text)?;
    }
    let figures_start = Instant::now();
    bar.message("figures");
    let mut markdown = out.markdown.clone();
    markdown.push_str(&write_paper_figures(&args.output, &toy, &out, &mut |s| {
        bar.message(s.to_string())
    })?);
    bar.finish();
    let _ = writeln!(markdown, "\n## Run time\n");
    for (stage, seconds) in &out.stages {
        let _ = writeln!(markdown, "- {stage}: {seconds:.1} s");
    }
    let _ = writeln!(
        markdown,
        "- figures: {:.1} s\n- total: {:.1} s",
        figures_start.elapsed().as_secs_f64(),
        start.elapsed().as_secs_f64()
    );
    atomic::write_bytes(&args.output.join("REPORT.md"), &markdown)?;
    eprintln!("wrote {}", args.output.join("REPORT.md").display());
    Ok(ExitCode::SUCCESS)
}

/// Writes Figs. 3-8 into `dir` and returns the report's figure section
/// (captions with the paper's numbers, each caption's numbers from the run).
fn write_paper_figures(
    dir: &Path,
    toy: &Network,
    out: &PaperOutput,
    stage: &mut dyn FnMut(&'static str),
) -> Result<String, CliError> {
    let mut md = String::from("\n## 8. Figures (numbered as in the paper)\n\n");
    let tol = Tolerances::default();

    // Figs. 3-4: the 2D partition with the closed loop's paths.
    let horizon = FIG34_FORMULATION.default_horizon();
    let example = build_example(
        FIG34_FORMULATION,
        horizon,
        FIG34_NS,
        FIG34_CYCLES,
        &tol,
        stage,
    )?;
    let regions = example.partition.regions.len();
    for (name, realtime) in [(FIG3, false), (FIG4, true)] {
        let scene = demo_scene(&example.partition, &example.records, realtime).map_err(failed)?;
        let svg = render_svg(&scene, &PlotOptions::default()).map_err(failed)?;
        atomic::write_bytes(&dir.join(name), svg)?;
        atomic::write_via_path(&dir.join(name).with_extension("png"), |tmp| {
            render_png(&scene, &PlotOptions::default(), tmp, 1200, 900).map_err(png_err)
        })?;
    }
    let oass: Vec<usize> = example.records.iter().map(|r| r.warm_changes).collect();
    let last: Vec<usize> = example
        .records
        .iter()
        .map(|r| r.realtime_changes.last().copied().unwrap_or(0))
        .collect();
    let total: Vec<usize> = example
        .records
        .iter()
        .map(|r| r.realtime_changes.iter().sum())
        .collect();
    let _ = writeln!(md, "{}", fig34_formulation_paragraph(regions, horizon));
    let _ = writeln!(md, "**Figure 3.** The 2D example's partition ({regions} critical regions, formulation `{}`, the demo's default) with the closed-loop trajectory of {FIG34_CYCLES} cycles and one MPC-oass homotopy per cycle (changes per cycle {oass:?}; the paper's {:?}).\n\n![Figure 3]({FIG3})\n", FIG34_FORMULATION.name(), PAPER_OASS_CHANGES);
    let _ = writeln!(md, "**Figure 4.** The same trajectory followed by the real-time variant: one homotopy per sample interval ({FIG34_NS} per cycle), dashed; last-interval changes per cycle {last:?} (the paper's {:?}), {total:?} over all intervals.\n\n![Figure 4]({FIG4})\n", PAPER_LAST_INTERVAL_CHANGES);

    // Fig. 5: the network of sections 3-7.
    stage("figure 5");
    let title = format!(
        "{}: {} junctions, {} one-way links (from its network file)",
        network_title(toy),
        toy.spec.junctions.len(),
        toy.spec.links.len()
    );
    let svg = empc_plot::network::network_svg(toy, &title, 1200, 800).map_err(failed)?;
    atomic::write_bytes(&dir.join(FIG5), svg)?;
    atomic::write_via_path(&dir.join(FIG5).with_extension("png"), |tmp| {
        empc_plot::network::network_png(toy, &title, tmp, 1200, 800).map_err(png_err)
    })?;
    let source = if toy.spec.name == "toy" {
        "The toy network drawn from data/toy-network.toml".to_string()
    } else {
        format!("The network `{}` (`--network`) drawn from its network file in place of the toy network", toy.spec.name)
    };
    let _ = writeln!(md, "**Figure 5.** {source} ({} junctions, {} links, T_c = {} s; the paper's figure is lost, the layout is the toolkit's plausible one).\n\n![Figure 5]({FIG5})\n", toy.spec.junctions.len(), toy.spec.links.len(), toy.spec.cycle);

    // Fig. 6: the sweep, both sides of the trade-off.
    stage("figure 6");
    let named: Vec<empc::traffic::report::NamedSweep> = out
        .sweeps
        .iter()
        .map(|(k, rows)| (strategy_name(k, None), rows.clone()))
        .collect();
    let charts = empc_plot::traffic::sweep_tradeoff_panels(&named);
    write_charts(dir, FIG6, &charts, 1200, 1000)?;
    let _ = writeln!(md, "**Figure 6.** Mean active-set changes against n_s = 1..{} (constant scenario, seed {}): in the last sample interval (top; the paper's figure) and per cycle over all intervals (bottom; the cost the paper's Remark 1 mentions). The paper's rule gives n_s = {}, the paper used {PAPER_NS}. The sweep takes every n_s up to {SWEEP_DENSE}, then every {SWEEP_STEP}th.\n\n![Figure 6]({FIG6})\n", out.sweeps.first().and_then(|s| s.1.last()).map_or(0, |r| r.0), out.scenarios[0].main.seed, out.rule_samples);

    // Figs. 7-8: changes per cycle, a panel per strategy, cycle 0 left out.
    stage("figures 7-8");
    for (sc, (number, name)) in out.scenarios.iter().zip([(7, FIG7), (8, FIG8)]) {
        let records: Vec<_> = sc.main.strategies.values().collect();
        let charts =
            empc_plot::traffic::changes_panels_after_cold_start(&sc.main.scenario, &records);
        write_charts(dir, name, &charts, 1200, 330 * charts.len() as u32)?;
        let cold: Vec<String> = records
            .iter()
            .map(|r| {
                format!(
                    "{} {}",
                    empc_plot::traffic::strategy_label(r),
                    r.changes.first().copied().unwrap_or(0)
                )
            })
            .collect();
        let _ = writeln!(md, "**Figure {number}.** {} scenario (seed {}): active-set changes per cycle, one panel per strategy on its own axis (the real-time variants: last interval), cycles 1-{}; cycle 0, a cold start on the empty network for every strategy, is left out (its changes: {}).\n\n![Figure {number}]({name})\n", sc.kind, sc.main.seed, sc.main.cycles.saturating_sub(1), cold.join(", "));
    }
    Ok(md)
}

/// Which reading of the 2D example Figs. 3-4 draw and why, with the region
/// count this run's explorer found.
fn fig34_formulation_paragraph(regions: usize, horizon: usize) -> String {
    let agreement = if regions == PAPER_REGIONS {
        "the same as the paper's".to_string()
    } else {
        format!("the paper has {PAPER_REGIONS}")
    };
    format!(
        "Figs. 3-4 use the formulation {}. The paper leaves open how it condensed the example; \
         of the {} readings of `empc study formulations` (N, P, R, cycle row, state steps, e, hard or soft) exactly two \
         give its {PAPER_REGIONS} critical regions, and this one keeps what Section 2.2 prints (e = 0 and hard state constraints), \
         where the other (N = 2, P = 0, R = 0.1 I, e = 38) needs a soft penalty the paper never mentions \
         (docs/traffic.md, \"Formulation study\"). This run's enumeration found {regions} critical regions ({agreement}). \
         The paper prints neither the start nor the demand of its four-cycle run; the closed loop below starts at the \
         queues {:?} with {}, which keeps it inside the parameter set \
         for {FIG34_CYCLES} cycles.\n",
        FIG34_FORMULATION.describe(horizon),
        empc::traffic::formulations::grid().len(),
        START_QUEUES,
        demand_text(FIG34_FORMULATION),
    )
}

fn png_err(e: PlotError) -> anyhow::Error {
    anyhow::anyhow!(crate::errors::one_line(&e.to_string()))
}

/// Writes `charts` stacked as `name` (SVG) and beside it as PNG.
fn write_charts(
    dir: &Path,
    name: &str,
    charts: &[Chart],
    width: u32,
    height: u32,
) -> Result<(), CliError> {
    let svg = render_chart_svg(charts, width, height).map_err(failed)?;
    atomic::write_bytes(&dir.join(name), svg)?;
    atomic::write_via_path(&dir.join(name).with_extension("png"), |tmp| {
        render_chart_png(charts, tmp, width, height).map_err(png_err)
    })
}
