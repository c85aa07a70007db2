//! `empc traffic`: the traffic study of Zou, Lu and Li, Section 4, on a
//! network file (the toy network by default): the strategies in closed loop
//! with the queue-level plant, tables (markdown) and JSON; optionally the
//! n_s sweep of the paper's Fig. 6.

use std::path::PathBuf;
use std::process::ExitCode;

use crate::atomic;
use crate::output::{bad_input, bounded, failed, nonnegative_finite, print_json, CliError};
use crate::progress::Progress;
use clap::Args;
use empc::traffic::closed_loop::TrafficError;
use empc::traffic::plant::PlantOptions;
use empc::traffic::report::{rho_histogram, rho_table, strategy_tables, sweep_table};
use empc::traffic::scenario::{Scenario, ScenarioKind, CONSTANT_DEMAND, PAPER_CYCLES};
use empc::traffic::strategies::{IntervalSettings, Strategy};
use empc::traffic::study::{paper_samples, run_all, sweep};
use empc::traffic::Network;
use empc::Tolerances;

/// Bounds of the numeric flags: beyond them a run would not end in a day
/// (cycles, horizon, n_s) or the value is a typo (budget).
const MAX_CYCLES: usize = 100_000;
const MAX_HORIZON: usize = 50;
const MAX_NS: usize = 1_000;
const MAX_BUDGET: usize = 1_000_000;

/// The network and the plant's options, shared by `empc traffic` and
/// `empc paper`.
#[derive(Args)]
pub struct PlantArgs {
    /// A bundled network by name (`toy`, `grid2x2`: the 2 x 2 grid of
    /// data/grid2x2-network.toml) or a network file (network-v1 TOML); the
    /// toy network when absent.
    #[arg(long)]
    pub network: Option<PathBuf>,
    /// Plant arrivals: `poisson` (random arrivals and turns) or
    /// `deterministic` (evenly spaced arrivals, turns by accumulated shares).
    #[arg(long, default_value = "poisson")]
    pub arrivals: String,
    /// Plant travel along links: `instant` (point queues) or `free-flow`
    /// (length / free-flow speed before joining the queue).
    #[arg(long, default_value = "instant")]
    pub travel: String,
}

impl PlantArgs {
    /// The network of `--network`.
    pub fn network(&self) -> Result<Network, CliError> {
        load_network(self.network.as_deref())
    }

    /// The plant of `--arrivals` and `--travel`.
    pub fn plant(&self) -> Result<PlantOptions, CliError> {
        Ok(PlantOptions {
            arrivals: self
                .arrivals
                .parse()
                .map_err(|e: String| bad_input(anyhow::anyhow!("--arrivals: {e}")))?,
            travel: self
                .travel
                .parse()
                .map_err(|e: String| bad_input(anyhow::anyhow!("--travel: {e}")))?,
        })
    }
}

#[derive(Args)]
pub struct TrafficArgs {
    #[command(flatten)]
    pub plant: PlantArgs,
    /// The MPC formulation: `paper` (the paper's eq. 12: cycle row <=, R on
    /// u) or `tuc` (cycle row =, R on the departure from the fixed-time
    /// plan; see docs/traffic.md).
    #[arg(long, default_value = "paper")]
    pub controller: String,
    /// Overrides the controller's junction rows: `inequality` or `equality`.
    #[arg(long)]
    pub cycle_row: Option<String>,
    /// Overrides what R weighs: `zero` (u) or `fixed-time` (u minus the
    /// fixed-time plan).
    #[arg(long)]
    pub input_reference: Option<String>,
    /// The state reference of the cost (veh, -1000 to 1000): the MPC steers
    /// every predicted queue to it; a negative target rewards predicted
    /// negative queues instead of penalising them.
    #[arg(long, allow_hyphen_values = true, value_parser = queue_target)]
    pub queue_target: Option<f64>,
    /// The linear weight of the soft state constraints (positive; the
    /// network file's when absent).
    #[arg(long, value_parser = positive)]
    pub soft_linear: Option<f64>,
    /// Also compare the TTS of fixed-time control and of the `paper` and
    /// `tuc` formulations (and this run's, when it is neither) over this many
    /// seeds from --seed (0 for none, up to 1000); the MPC rows run the
    /// --strategy (oass for `all`).
    #[arg(long, default_value_t = 0, value_parser = bounded::<0, 1000>)]
    pub tts_seeds: usize,
    /// constant (1200 veh/h) or random (200-2400 veh/h per cycle).
    #[arg(long, default_value = "constant")]
    pub scenario: String,
    /// mpc, oass, ours, ours-predicted or all.
    #[arg(long, default_value = "all")]
    pub strategy: String,
    /// Sample intervals per cycle of the real-time variant (`ours`, `ours-predicted`); `paper` picks n_a + 1 from an oass run.
    #[arg(long, default_value = "30")]
    pub ns: String,
    /// Active-set changes allowed per intermediate interval (the real-time variant).
    #[arg(long, default_value_t = 2, value_parser = bounded::<0, MAX_BUDGET>)]
    pub budget: usize,
    /// Source inflow of the constant scenario (veh/h, 0 to 100000).
    #[arg(long, default_value_t = CONSTANT_DEMAND, value_parser = demand)]
    pub demand: f64,
    /// Signal cycles of the closed-loop run (the paper's 100 by default;
    /// 1 to 100000).
    #[arg(long, default_value_t = PAPER_CYCLES, value_parser = bounded::<1, MAX_CYCLES>)]
    pub cycles: usize,
    /// Seed of the random scenario's demand (any value; the same seed gives
    /// the same run).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Prediction horizon (cycles, 1 to 50); the network file's when absent.
    #[arg(long, value_parser = bounded::<1, MAX_HORIZON>)]
    pub horizon: Option<usize>,
    /// Hard state constraints (infeasible cycles are then reported as errors).
    #[arg(long)]
    pub hard: bool,
    /// Also sweep n_s = 1..=MAX for the real-time variant (the paper's Fig. 6 uses 60;
    /// 1 to 1000).
    #[arg(long, value_parser = bounded::<1, MAX_NS>)]
    pub sweep: Option<usize>,
    /// Write traffic-SCENARIO.md and traffic-SCENARIO.json here.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Print the study as one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
    /// Also re-time the run's QPs with the paper's baselines (cold homotopy,
    /// cold primal active set, cold Clarabel, oass), each QP this many
    /// times (5 to 1000); 0 for none.
    #[arg(long, default_value_t = 0, value_parser = bounded::<0, 1000>)]
    pub baselines: usize,
}

/// Largest --demand: far beyond any road's capacity, yet finite in every
/// queue the plant computes.
const MAX_DEMAND: f64 = 100_000.0;

fn demand(text: &str) -> Result<f64, String> {
    let value = nonnegative_finite(text)?;
    if value > MAX_DEMAND {
        return Err(format!("{value} veh/h is above {MAX_DEMAND}"));
    }
    Ok(value)
}

fn queue_target(text: &str) -> Result<f64, String> {
    let value: f64 = text
        .parse()
        .map_err(|_| format!("expected a number, found `{text}`"))?;
    if !(value.is_finite() && value.abs() <= 1000.0) {
        return Err(format!("{value} veh is outside -1000..=1000"));
    }
    Ok(value)
}

fn positive(text: &str) -> Result<f64, String> {
    let value = nonnegative_finite(text)?;
    if value <= 0.0 {
        return Err("must be positive".into());
    }
    Ok(value)
}

/// The network of `--network`: a bundled name, else a file.
pub fn load_network(arg: Option<&std::path::Path>) -> Result<Network, CliError> {
    match arg {
        None => Ok(Network::toy()),
        Some(path) => match path.to_str().and_then(Network::bundled) {
            Some(net) if !path.exists() => Ok(net),
            _ => Network::read(path).map_err(bad_input),
        },
    }
}

/// Applies --controller and the formulation overrides.
fn apply_formulation(net: &mut Network, args: &TrafficArgs) -> Result<(), CliError> {
    use empc::traffic::network::{ControlVariant, CycleRow, InputReference};
    let variant: ControlVariant = args
        .controller
        .parse()
        .map_err(|e: String| bad_input(anyhow::anyhow!("--controller: {e}")))?;
    net.set_controller(variant);
    if let Some(row) = &args.cycle_row {
        net.spec.cycle_row = match row.as_str() {
            "inequality" => CycleRow::Inequality,
            "equality" => CycleRow::Equality,
            other => {
                return Err(bad_input(anyhow::anyhow!(
                    "--cycle-row: unknown `{other}` (expected inequality or equality)"
                )))
            }
        };
    }
    if let Some(reference) = &args.input_reference {
        net.spec.input_reference = match reference.as_str() {
            "zero" => InputReference::Zero,
            "fixed-time" => InputReference::FixedTime,
            other => {
                return Err(bad_input(anyhow::anyhow!(
                    "--input-reference: unknown `{other}` (expected zero or fixed-time)"
                )))
            }
        };
    }
    if let Some(target) = args.queue_target {
        net.spec.queue_target = target;
    }
    if let Some(w) = args.soft_linear {
        net.spec.soft.linear = w;
    }
    Ok(())
}

fn traffic_err(e: TrafficError) -> CliError {
    match e {
        TrafficError::Problem(p) => bad_input(p),
        other => failed(other),
    }
}

pub fn run(args: TrafficArgs) -> Result<ExitCode, CliError> {
    let mut net = args.plant.network()?;
    if let Some(n) = args.horizon {
        net.spec.horizon = n;
    }
    if args.hard {
        net.spec.state_constraints = empc::traffic::network::StateMode::Hard;
    }
    // The named variants of --tts-seeds run on the network before the
    // formulation flags.
    let base = net.clone();
    apply_formulation(&mut net, &args)?;
    let plant = args.plant.plant()?;
    let kind: ScenarioKind = args
        .scenario
        .parse()
        .map_err(|e: String| bad_input(anyhow::anyhow!("--scenario: {e}")))?;
    let strategies: Vec<Strategy> = if args.strategy == "all" {
        Strategy::ALL.to_vec()
    } else {
        vec![args
            .strategy
            .parse()
            .map_err(|e: String| bad_input(anyhow::anyhow!("--strategy: {e}")))?]
    };
    let tol = Tolerances::default();
    let scenario =
        Scenario::with_constant_demand(kind, args.cycles, args.seed, args.demand).with_plant(plant);
    let bar = Progress::new("traffic", Some((strategies.len() * args.cycles) as u64));
    let mut notes = Vec::new();
    let samples = if args.ns == "paper" {
        bar.message("n_a estimate");
        let est = run_all(
            &net,
            &scenario,
            &[Strategy::Oass],
            IntervalSettings {
                samples: 1,
                budget: args.budget,
            },
            &tol,
            &mut |_| {},
        )
        .map_err(traffic_err)?;
        let (n_a, ns) = paper_samples(&est.strategies["oass"]);
        notes.push(format!("n_s = {ns} by the paper's rule T_s = T_c / (n_a + 1), n_a = {n_a:.2} from the oass run"));
        ns
    } else {
        args.ns
            .parse::<usize>()
            .ok()
            .filter(|&n| (1..=MAX_NS).contains(&n))
            .ok_or_else(|| {
                bad_input(anyhow::anyhow!(
                    "--ns: expected a whole number in 1..={MAX_NS} or `paper`, found `{}`",
                    args.ns
                ))
            })?
    };
    let settings = IntervalSettings {
        samples,
        budget: args.budget,
    };
    let study = run_all(&net, &scenario, &strategies, settings, &tol, &mut |s| {
        bar.message(s.key());
        bar.inc(args.cycles as u64);
    })
    .map_err(traffic_err)?;
    bar.finish();

    let mut md = format!(
        "# Traffic study: {} scenario, {} cycles, seed {}, network `{}`\n\n",
        study.scenario, study.cycles, study.seed, net.spec.name
    );
    md.push_str(&format!(
        "horizon {} cycles, n_s = {samples}, budget {} changes per intermediate interval, {} state constraints; CPU times from this build ({}).\n\n",
        net.spec.horizon,
        args.budget,
        if args.hard { "hard" } else { "soft" },
        if cfg!(debug_assertions) { "debug: not for timing" } else { "release" }
    ));
    md.push_str(&format!(
        "Controller: {} ({}). Plant: {} arrivals, {} travel.\n\n",
        net.controller()
            .filter(|_| net.spec.soft == base.spec.soft)
            .map_or("custom".to_string(), |v| v.to_string()),
        net.formulation_text(),
        plant.arrivals,
        plant.travel
    ));
    for n in &notes {
        md.push_str(&format!("{n}\n\n"));
    }
    let records: Vec<_> = study.strategies.values().collect();
    md.push_str(&strategy_tables(&records));
    // Fixed-time control (even splits) on the same plant and seed: a
    // baseline for the traffic figures, not part of the JSON.
    let fixed = empc::traffic::closed_loop::run(
        &net,
        &scenario,
        &mut empc::traffic::closed_loop::FixedTime::new(&net),
    )
    .map_err(traffic_err)?;
    md.push_str(&format!(
        "\nBaseline, fixed-time control (even splits): TTS {:.2} veh h, mean queue {:.2} veh/link, max queue {:.0} veh, served {}.\n",
        fixed.tts_veh_h, fixed.mean_queue, fixed.max_queue, fixed.served
    ));
    if let (Some(ours), Some(oass)) = (study.strategies.get("ours"), study.strategies.get("oass")) {
        let paper = match kind {
            ScenarioKind::Constant => [27.0, 59.0, 12.0, 2.0],
            ScenarioKind::Random => [56.0, 25.0, 5.0, 4.0],
        };
        md.push_str(
            "\nrho = CPU(real-time, last interval) / CPU(oass) per cycle (the paper's Table 3):\n\n",
        );
        md.push_str(&rho_table(&rho_histogram(ours, oass), Some(&paper)));
    }
    if args.baselines > 0 {
        md.push_str(&baseline_section(&net, &study, args.baselines, &tol)?);
    }
    if args.tts_seeds > 0 {
        use empc::traffic::network::ControlVariant;
        use empc::traffic::quality::{tts_over_seeds, tts_table, Candidate};
        let mut candidates = vec![Candidate::fixed()];
        candidates.extend(
            ControlVariant::ALL
                .into_iter()
                .map(|v| Candidate::variant(&base, v)),
        );
        let spec = net.mpc_spec();
        if candidates
            .iter()
            .all(|c| c.net.as_ref().is_none_or(|n| n.mpc_spec() != spec))
        {
            candidates.push(Candidate {
                name: format!("MPC, {}", net.formulation_text()),
                net: Some(net.clone()),
            });
        }
        // Every strategy applies the same optimum: the one asked for, or
        // MPC-oass (the cheapest) for `all`.
        let tts_strategy = match strategies.as_slice() {
            [one] => *one,
            _ => Strategy::Oass,
        };
        let bar = Progress::new("TTS over seeds", None);
        let rows = tts_over_seeds(
            &net,
            &candidates,
            kind,
            args.demand,
            args.cycles,
            args.seed,
            args.tts_seeds,
            plant,
            tts_strategy,
            std::thread::available_parallelism().map_or(1, |n| n.get()),
            &tol,
        )
        .map_err(traffic_err)?;
        bar.finish();
        md.push_str(&format!(
            "\nTTS over seeds {}..{} ({} scenario, {} cycles; MPC rows: one {} run per seed, the optimum every strategy applies):\n\n{}",
            args.seed,
            args.seed.wrapping_add(args.tts_seeds as u64 - 1),
            kind,
            args.cycles,
            empc::traffic::strategies::strategy_name(tts_strategy.key(), None),
            tts_table(&rows)
        ));
    }
    let mut sweeps = Vec::new();
    if let Some(max) = args.sweep {
        for strategy in [Strategy::Ours, Strategy::OursPredicted] {
            let bar = Progress::new(&format!("n_s sweep ({strategy})"), Some(max as u64));
            let rows = sweep(
                &net,
                &scenario,
                strategy,
                1..=max,
                args.budget,
                &tol,
                &mut |_| bar.inc(1),
            )
            .map_err(traffic_err)?;
            bar.finish();
            md.push_str(&format!(
                "\nn_s sweep ({}; the paper's Fig. 6):\n\n",
                empc::traffic::strategies::strategy_name(strategy.key(), None)
            ));
            md.push_str(&sweep_table(&rows));
            sweeps.push((strategy.key().to_string(), rows));
        }
    }
    if let Some(dir) = &args.output {
        let base = dir.join(format!("traffic-{}", study.scenario));
        atomic::write_bytes(&base.with_extension("md"), &md)?;
        let json = serde_json::to_string_pretty(&study).map_err(failed)?;
        atomic::write_bytes(&base.with_extension("json"), json)?;
        let figures = write_figures(dir, &study, &sweeps)?;
        eprintln!(
            "wrote {}.md and .json, {}",
            base.display(),
            figures.join(", ")
        );
    }
    if args.json {
        print_json(&study)?;
    } else {
        print!("{md}");
    }
    Ok(ExitCode::SUCCESS)
}

/// The paper's baselines re-timed on the QPs of the run (the same for every
/// strategy): times as min and mean over the repetitions per QP, change
/// counts separately, and both ratio kinds against oass.
fn baseline_section(
    net: &Network,
    study: &empc::traffic::report::StudyJson,
    repetitions: usize,
    tol: &Tolerances,
) -> Result<String, CliError> {
    use empc::traffic::baselines::{baseline_table, time_baselines, ExtraSolver};
    use empc_verify::reference::{solve_reference, ReferenceOutcome};
    if repetitions < 5 {
        return Err(bad_input(anyhow::anyhow!(
            "--baselines: at least 5 repetitions per QP, got {repetitions}"
        )));
    }
    let Some(record) = study.strategies.values().next() else {
        return Ok(String::new());
    };
    let qp = empc::traffic::study::traffic_qp(net, tol).map_err(traffic_err)?;
    // The QPs of the run: the empty network at t = 0, then each cycle end.
    let mut thetas = vec![nalgebra::DVector::zeros(qp.p())];
    thetas.extend(
        record
            .queues
            .iter()
            .map(|q| nalgebra::DVector::from_column_slice(q)),
    );
    let clarabel = ExtraSolver {
        name: "clarabel (cold)".into(),
        work: "iterations".into(),
        solve: Box::new(|theta| match solve_reference(&qp, theta, tol) {
            Ok(ReferenceOutcome::Solved(s)) => Ok(s.iterations as usize),
            Ok(other) => Err(format!("no solution: {other:?}")),
            Err(e) => Err(e.to_string()),
        }),
    };
    let rows =
        time_baselines(&qp, &thetas, repetitions, tol, &mut [clarabel]).map_err(traffic_err)?;
    Ok(format!(
        "\nThe paper's baselines on the run's {} QPs after cycle 0, {repetitions} repetitions each (time: the minimum and the mean of the repetitions per QP, averaged over the QPs; ratios against oass):\n\n{}",
        thetas.len() - 1,
        baseline_table(&rows)
    ))
}

/// Writes the study's figures as SVG into `dir` (through the plots module of
/// empc-regions): changes and CPU time per cycle per strategy (the paper's
/// Figs. 7-8) and, when given, the n_s sweep (its Fig. 6). Returns the
/// file names.
pub fn write_figures(
    dir: &std::path::Path,
    study: &empc::traffic::report::StudyJson,
    sweeps: &[empc::traffic::report::NamedSweep],
) -> Result<Vec<String>, CliError> {
    use empc_plot::{render_chart_svg, Chart, ChartKind, Series};
    let mut names = Vec::new();
    let mut changes = Chart::new(
        ChartKind::Line,
        format!(
            "{} scenario: active-set changes per cycle (real-time: last interval)",
            study.scenario
        ),
        "control cycle",
        "active-set changes",
    );
    let mut cpu = Chart::new(
        ChartKind::Line,
        "CPU time per cycle (real-time: last interval)",
        "control cycle",
        "ms",
    );
    for rec in study.strategies.values() {
        let name = empc_plot::traffic::strategy_label(rec);
        changes = changes.with_series(Series::new(
            name.clone(),
            rec.changes.iter().map(|&c| c as f64).collect(),
        ));
        cpu = cpu.with_series(Series::new(name, rec.cpu_ms.clone()));
    }
    let svg = render_chart_svg(&[changes, cpu], 900, 700).map_err(failed)?;
    let name = format!("changes-{}.svg", study.scenario);
    atomic::write_bytes(&dir.join(&name), svg)?;
    names.push(name);
    if !sweeps.is_empty() {
        let mut chart = Chart::new(
            ChartKind::Line,
            format!(
                "{} scenario: mean changes in the last interval against n_s",
                study.scenario
            ),
            "sample intervals per cycle n_s",
            "active-set changes",
        )
        .with_x(sweeps[0].1.iter().map(|r| r.0 as f64).collect());
        for (key, rows) in sweeps {
            chart = chart.with_series(Series::new(
                empc::traffic::strategies::strategy_name(key, None),
                rows.iter().map(|r| r.1).collect(),
            ));
        }
        let svg = render_chart_svg(&[chart], 900, 400).map_err(failed)?;
        let name = format!("sweep-{}.svg", study.scenario);
        atomic::write_bytes(&dir.join(&name), svg)?;
        names.push(name);
    }
    Ok(names)
}
