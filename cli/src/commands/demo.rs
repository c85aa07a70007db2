//! `empc demo [-o DIR]`: the README's main command. On the paper's 2D
//! traffic example (Section 2.3) in the reading that gives the paper's 44
//! critical regions (`Formulation::PAPER44`: N = 4, P = 0, R = 0.001 I, e = 0
//! in the prediction, hard state constraints; `--formulation soft3` for the
//! soft N = 3 problem the demo used before) it
//!
//! 1. builds the critical-region partition,
//! 2. runs a closed loop of four signal cycles and, per cycle, the three
//!    controllers of the paper: a cold start ("MPC"), the online active set
//!    strategy from the previous cycle's optimum ("MPC-oass"), and the
//!    real-time variant that follows the queues measured at n_s sample
//!    intervals inside the cycle (the paper's "MPC-ours", here "real-time"),
//! 3. verifies the partition (sampled) and every homotopy step against
//!    Clarabel,
//! 4. writes the partition, the traces, the plot and a markdown summary.
//!
//! Inside a cycle the queues are measured as the one-phase junctions of the
//! example serve them: link 1 is green first for u1 seconds, then link 2 for
//! u2 seconds, vehicles arriving at a constant rate, so the measured states
//! trace a bent path whose end is the next cycle's state.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::{Args, ValueEnum};
use empc::examples::{traffic2d, Traffic2dVariant, TRAFFIC2D_ARRIVALS, TRAFFIC2D_DISCHARGE};
use empc::mpc::{condense, MpcSpec};
use empc::oass::{cold_solve, Budget, OnlineSolver};
use empc::trace::Trace;
use empc::traffic::formulations::Formulation;
use empc::{MpqpFile, Tolerances};
use empc_plot::{
    path_from_trace, render_png, render_svg, PartitionScene, PathStyle, PlotOptions, SceneOptions,
    TraceOverlayOptions,
};
use empc_regions::{explore_file, ExploreOptions, Partition};
use empc_verify::homotopy::check_trace;
use empc_verify::reference::ReferenceSolver;
use empc_verify::report::Report;
use nalgebra::DVector;

use crate::atomic;
use crate::output::{bounded, failed, CliError};
use crate::progress::Progress;

/// Bounds of the flags: the partition grows fast with the horizon, and every
/// interval and cycle is a trace file.
const MAX_HORIZON: usize = 8;
const MAX_NS: usize = 1_000;
const MAX_CYCLES: usize = 1_000;

/// The paper's figures for this example (Section 2.3 and 3.2): critical
/// regions, and active-set changes per cycle of its four-cycle run.
pub(crate) const PAPER_REGIONS: usize = 44;
const PAPER_MPC_CHANGES: [usize; 4] = [62, 64, 61, 65];
pub(crate) const PAPER_OASS_CHANGES: [usize; 4] = [7, 3, 4, 1];
pub(crate) const PAPER_LAST_INTERVAL_CHANGES: [usize; 4] = [1, 1, 1, 0];

/// Which reading of the paper's 2D example the demo solves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum DemoFormulation {
    /// N = 4, P = 0, R = 0.001 I, u1 + u2 <= 60, states on x(1..N), e = 0 in
    /// the prediction, hard state constraints: 44 regions, as the paper's.
    Paper44,
    /// The base example (P = Q, R = 0.01 I, e = 38) with soft state
    /// constraints at N = 3 (54 regions).
    Soft3,
}

impl DemoFormulation {
    pub fn name(self) -> &'static str {
        match self {
            Self::Paper44 => "paper44",
            Self::Soft3 => "soft3",
        }
    }

    /// The horizon of the formulation when `--horizon` is absent.
    pub fn default_horizon(self) -> usize {
        match self {
            Self::Paper44 => Formulation::PAPER44.horizon,
            Self::Soft3 => 3,
        }
    }

    /// The MPC spec at `horizon`, built by the code the formulation study
    /// enumerates (paper44) or by the example builder (soft3).
    pub fn spec(self, horizon: usize) -> Result<MpcSpec, CliError> {
        match self {
            Self::Paper44 => Formulation {
                horizon,
                ..Formulation::PAPER44
            }
            .spec()
            .map_err(failed),
            Self::Soft3 => Ok(traffic2d(horizon, Traffic2dVariant::Base, true)),
        }
    }

    /// The demand of cycle c is `TRAFFIC2D_ARRIVALS * factors[c % len]`.
    pub fn demand_factors(self) -> &'static [f64] {
        match self {
            Self::Paper44 => &PAPER44_DEMAND_FACTORS,
            Self::Soft3 => &SOFT3_DEMAND_FACTORS,
        }
    }

    /// One line for summaries and captions.
    pub fn describe(self, horizon: usize) -> String {
        match self {
            Self::Paper44 => format!(
                "`paper44`: horizon {horizon}, P = 0, R = 0.001 I, u1 + u2 <= 60, state rows on x(1..N), \
                 e = 0 in the prediction (the demand ignored in the model, as Section 2.2 prints; the plant keeps it), \
                 hard state constraints"
            ),
            Self::Soft3 => format!(
                "`soft3`: horizon {horizon}, P = Q, R = 0.01 I, u1 + u2 <= 60, e = 38 in the prediction, \
                 soft state constraints"
            ),
        }
    }
}

#[derive(Args)]
pub struct DemoArgs {
    /// Output directory.
    #[arg(short, long, default_value = "empc-demo")]
    pub output: PathBuf,
    /// Reading of the paper's 2D example: `paper44` (the one that gives the
    /// paper's 44 regions, see docs/traffic.md) or `soft3` (soft state
    /// constraints, N = 3).
    #[arg(long, value_enum, default_value_t = DemoFormulation::Paper44)]
    pub formulation: DemoFormulation,
    /// Prediction horizon (cycles, 1 to 8); the formulation's (4 for
    /// paper44, 3 for soft3) when absent.
    #[arg(long, value_parser = bounded::<1, MAX_HORIZON>)]
    pub horizon: Option<usize>,
    /// Sample intervals per cycle of the real-time variant (1 to 1000).
    #[arg(long, default_value_t = 6, value_parser = bounded::<1, MAX_NS>)]
    pub ns: usize,
    /// Cycles of the closed loop (1 to 1000).
    #[arg(long, default_value_t = 4, value_parser = bounded::<1, MAX_CYCLES>)]
    pub cycles: usize,
}

/// Cycle length of the example (seconds).
const CYCLE_SECONDS: f64 = 60.0;
/// First measured queues of the closed loop (vehicles).
pub(crate) const START_QUEUES: [f64; 2] = [20.0, 15.0];
/// Demand per cycle relative to the printed 38 vehicles under `soft3`, one
/// factor a cycle, so that the path turns instead of running straight.
/// Under `paper44` these factors take the queues out of the parameter set
/// in cycle 4 (x2 = 111.4 > 110), so it keeps the printed constant 38.
const SOFT3_DEMAND_FACTORS: [f64; 4] = [1.3, 0.7, 1.2, 0.9];
const PAPER44_DEMAND_FACTORS: [f64; 1] = [1.0];

/// One cycle of the closed loop as the three controllers saw it.
pub(crate) struct CycleRecord {
    theta: DVector<f64>,
    cold_changes: usize,
    pub(crate) warm_changes: usize,
    pub(crate) realtime_changes: Vec<usize>,
    traces: Vec<Trace>,
}

pub fn run(args: DemoArgs) -> Result<ExitCode, CliError> {
    let tol = Tolerances::default();
    std::fs::create_dir_all(&args.output)
        .with_context(|| format!("creating {}", args.output.display()))
        .map_err(failed)?;
    let progress = Progress::new("demo", None);

    // 1-2. The problem, its partition and the closed loop.
    let horizon = args
        .horizon
        .unwrap_or_else(|| args.formulation.default_horizon());
    let example = build_example(
        args.formulation,
        horizon,
        args.ns,
        args.cycles,
        &tol,
        &mut |stage| progress.message(stage),
    )?;
    let (file, qp, partition, records) = (
        &example.file,
        &example.qp,
        &example.partition,
        &example.records,
    );
    let problem_path = args.output.join("problem.json");
    atomic::write_via_path(&problem_path, |tmp| file.write(tmp))?;
    let partition_path = args.output.join("partition.json");
    atomic::write_via_path(&partition_path, |tmp| partition.write(tmp))?;

    // 3. Verification of every step against Clarabel.
    progress.message("verification");
    let mut report = Report::new();
    let mut reference = ReferenceSolver::new(qp, &tol).map_err(failed)?;
    for (c, record) in records.iter().enumerate() {
        for (k, trace) in record.traces.iter().enumerate() {
            let label = if k == 0 {
                format!("cycle {} oass", c + 1)
            } else {
                format!("cycle {} interval {k}", c + 1)
            };
            check_trace(qp, trace, &tol, &mut reference, &label, &mut report).map_err(failed)?;
        }
    }
    let traces_dir = args.output.join("traces");
    for (c, record) in records.iter().enumerate() {
        for (k, trace) in record.traces.iter().enumerate() {
            let name = if k == 0 {
                format!("cycle{}-oass.json", c + 1)
            } else {
                format!("cycle{}-interval{k}.json", c + 1)
            };
            atomic::write_via_path(&traces_dir.join(name), |tmp| trace.write(tmp))?;
        }
    }

    // 4. The pictures: the partition with the OASS path of every cycle, and
    //    with the real-time variant's sub-paths.
    progress.message("pictures");
    let mut written = Vec::new();
    for (name, realtime_paths) in [("partition-oass", false), ("partition-realtime", true)] {
        let scene = demo_scene(partition, records, realtime_paths).map_err(failed)?;
        let svg_path = args.output.join(format!("{name}.svg"));
        let png_path = args.output.join(format!("{name}.png"));
        let svg = render_svg(&scene, &PlotOptions::default()).map_err(failed)?;
        atomic::write_bytes(&svg_path, svg)?;
        atomic::write_via_path(&png_path, |tmp| {
            render_png(&scene, &PlotOptions::default(), tmp, 1200, 900)
                .map_err(|e| anyhow::anyhow!(crate::errors::one_line(&e.to_string())))
        })?;
        written.push(svg_path);
        written.push(png_path);
    }

    // 5. The summary.
    progress.finish();
    let summary = summary_markdown(&args, horizon, partition, records, &report);
    let summary_path = args.output.join("SUMMARY.md");
    atomic::write_bytes(&summary_path, &summary)?;
    println!("{summary}");
    println!("wrote {}", problem_path.display());
    println!("wrote {}", partition_path.display());
    for path in &written {
        println!("wrote {}", path.display());
    }
    println!(
        "wrote {}/ (one empc-trace-v1 file per homotopy)",
        traces_dir.display()
    );
    println!("wrote {}", summary_path.display());
    Ok(if report.ok() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(crate::output::EXIT_CHECK_FAILED)
    })
}

/// The demo's example: the problem file, its QP, its partition and the
/// closed loop's cycles (shared with `empc paper`'s Figs. 3 and 4).
pub(crate) struct Example {
    pub file: MpqpFile,
    pub qp: empc::Mpqp,
    pub partition: Partition,
    pub records: Vec<CycleRecord>,
}

/// Steps 1 and 2 of the demo: the paper's 2D example (`formulation` at
/// `horizon`), its partition, and `cycles` cycles of the closed loop with
/// the three controllers, the real-time one at `ns` intervals.
pub(crate) fn build_example(
    formulation: DemoFormulation,
    horizon: usize,
    ns: usize,
    cycles: usize,
    tol: &Tolerances,
    stage: &mut dyn FnMut(&'static str),
) -> Result<Example, CliError> {
    let tol = *tol;
    stage("partition");
    // 1. The problem and its partition.
    let spec = formulation.spec(horizon)?;
    let qp = condense(&spec).map_err(failed)?;
    let mut file = MpqpFile::new(
        spec.name.clone(),
        format!(
            "the paper's 2D traffic example, {}",
            formulation.describe(horizon)
        ),
        qp.clone(),
    );
    // Plots label their axes from `meta.names`.
    file.meta = Some(serde_json::json!({
        "horizon": spec.horizon,
        "formulation": formulation.name(),
        "soft": spec.states.soft.is_some(),
        "names": spec.names,
        "row_labels": spec.row_labels(),
    }));
    let options = ExploreOptions {
        tolerances: tol,
        ..ExploreOptions::default()
    };
    let partition = explore_file(&file, &options, &mut |_| {}).map_err(failed)?;
    stage("closed loop");

    // 2. The closed loop with the three controllers.
    let mut records = Vec::new();
    let mut warm = OnlineSolver::new(&qp, tol);
    let mut realtime = OnlineSolver::new(&qp, tol);
    let mut theta = DVector::from_row_slice(&START_QUEUES);
    warm.cold_start(&theta).map_err(failed)?;
    realtime.cold_start(&theta).map_err(failed)?;
    for cycle in 0..cycles {
        let u = warm.solution().z.rows(0, 2).into_owned();
        let factors = formulation.demand_factors();
        let demand = TRAFFIC2D_ARRIVALS * factors[cycle % factors.len()];
        let measured: Vec<DVector<f64>> = (1..=ns)
            .map(|k| queues_within_cycle(&theta, &u, demand, k as f64 / ns as f64))
            .collect();
        // The plant is oversaturated: its queues grow by at least 47 vehicles
        // a cycle and soon leave the box the partition covers (and, under
        // hard constraints, the QP's feasible set).
        if let Some(out) = measured.iter().find(|x| !qp.in_parameter_set(x, &tol)) {
            return Err(failed(anyhow::anyhow!(
                "cycle {}: the measured queues [{:.1}, {:.1}] leave the parameter set of `{}` \
                 (the example's demand exceeds what one cycle can discharge); use fewer --cycles",
                cycle + 1,
                out[0],
                out[1],
                formulation.name()
            )));
        }
        let next = measured.last().expect("ns >= 1").clone();

        let (_, cold_changes, _) = cold_solve(&qp, &next, &tol).map_err(failed)?;
        let initial = warm.solution().clone();
        let homotopy = warm.homotopy(&next, Budget::unlimited()).map_err(failed)?;
        let mut traces = vec![homotopy.to_trace(&theta, &next, &initial, &file.name)];
        let mut realtime_changes = Vec::new();
        let mut from = theta.clone();
        for target in &measured {
            let initial = realtime.solution().clone();
            let h = realtime
                .homotopy(target, Budget::unlimited())
                .map_err(failed)?;
            realtime_changes.push(h.changes);
            traces.push(h.to_trace(&from, target, &initial, &file.name));
            from = target.clone();
        }
        records.push(CycleRecord {
            theta: next.clone(),
            cold_changes,
            warm_changes: homotopy.changes,
            realtime_changes,
            traces,
        });
        theta = next;
    }
    Ok(Example {
        file,
        qp,
        partition,
        records,
    })
}

/// The partition with, per cycle, either the OASS path (one straight
/// homotopy from cycle end to cycle end) or the real-time variant's
/// sub-paths (one homotopy per sample interval).
pub(crate) fn demo_scene(
    partition: &Partition,
    records: &[CycleRecord],
    realtime_paths: bool,
) -> Result<PartitionScene, empc_plot::PlotError> {
    let intervals = records
        .first()
        .map_or(0, |r| r.traces.len().saturating_sub(1));
    let title = if realtime_paths {
        format!("real-time ({intervals} intervals): a homotopy per sample interval")
    } else {
        "MPC-oass: a homotopy per cycle".to_string()
    };
    let options = SceneOptions {
        title: Some(format!("{title} ({} regions)", partition.regions.len())),
        ..SceneOptions::default()
    };
    let mut scene = PartitionScene::from_partition(partition, &options)?;
    for (c, record) in records.iter().enumerate() {
        let traces = if realtime_paths {
            &record.traces[1..]
        } else {
            &record.traces[..1]
        };
        for (k, trace) in traces.iter().enumerate() {
            let style = if realtime_paths {
                PathStyle::SampleInterval {
                    cycle: c + 1,
                    interval: k + 1,
                }
            } else {
                PathStyle::Homotopy
            };
            let overlay = TraceOverlayOptions {
                style,
                name: if realtime_paths {
                    format!("cycle {} sample intervals", c + 1)
                } else {
                    "OASS homotopy per cycle".into()
                },
                start_label: (c == 0 && k == 0).then(|| format!("x({c})")),
                end_label: (k + 1 == traces.len()).then(|| format!("x({})", c + 1)),
                ..TraceOverlayOptions::default()
            };
            scene.paths.push(path_from_trace(trace, &overlay)?);
        }
    }
    Ok(scene)
}

/// Queues at fraction `s` of a cycle that starts at `x0` with green times
/// `u`: link 1 is served during [0, u1], link 2 during [u1, u1 + u2], both
/// at the example's discharge rate, while `demand` vehicles arrive evenly on
/// each link. A queue never drops below zero.
fn queues_within_cycle(x0: &DVector<f64>, u: &DVector<f64>, demand: f64, s: f64) -> DVector<f64> {
    let t = s * CYCLE_SECONDS;
    let green1 = t.min(u[0]).max(0.0);
    let green2 = (t - u[0]).clamp(0.0, u[1]);
    let rate = TRAFFIC2D_DISCHARGE;
    DVector::from_vec(vec![
        (x0[0] + demand * s - rate * green1).max(0.0),
        (x0[1] + demand * s - rate * green2).max(0.0),
    ])
}

/// The demand of the closed loop in words: constant, or one value a cycle.
pub(crate) fn demand_text(formulation: DemoFormulation) -> String {
    let per_cycle: Vec<String> = formulation
        .demand_factors()
        .iter()
        .map(|f| format!("{:.1}", TRAFFIC2D_ARRIVALS * f))
        .collect();
    match per_cycle.as_slice() {
        [one] => format!("a constant {one} vehicles arriving per link and cycle (Section 2.3's e)"),
        many => format!(
            "[{}] vehicles arriving per link, one value a cycle in turn",
            many.join(", ")
        ),
    }
}

fn summary_markdown(
    args: &DemoArgs,
    horizon: usize,
    partition: &empc_regions::Partition,
    records: &[CycleRecord],
    report: &Report,
) -> String {
    // The paper's counts belong to its own problem, which paper44 at its
    // horizon is the reading of, and to its four-cycle run.
    let paper_setting = args.formulation == DemoFormulation::Paper44
        && horizon == DemoFormulation::Paper44.default_horizon()
        && args.cycles == PAPER_MPC_CHANGES.len();
    let paper = |values: &[usize], c: usize| -> String {
        match values.get(c) {
            Some(v) if paper_setting => v.to_string(),
            _ => "-".into(),
        }
    };
    let mut s = String::new();
    let _ = writeln!(s, "# empc demo: the paper's 2D traffic example\n");
    let _ = writeln!(
        s,
        "Problem `{}` (Zou, Lu and Li, Section 2.3: two queues, green times 5 <= u <= 55; formulation {}): \
         {} critical regions, found in {:.3} s (the paper's partition has {PAPER_REGIONS} cells; \
         the formulation study in docs/traffic.md says why paper44 is the most plausible reading of it).\n",
        partition.problem.name,
        args.formulation.describe(horizon),
        partition.regions.len(),
        partition.stats.seconds
    );
    let _ = writeln!(s, "## Files written\n");
    let _ = writeln!(s, "| file | what it holds | read it with |");
    let _ = writeln!(s, "|---|---|---|");
    for (file, what, with) in [
        (
            "problem.json",
            "the condensed mpQP (mpqp-v1)",
            "`empc info problem.json`",
        ),
        (
            "partition.json",
            "the critical regions with their laws and neighbours (empc-partition-v1)",
            "`empc locate partition.json --theta 20,15`",
        ),
        (
            "traces/cycleC-oass.json",
            "the OASS homotopy of cycle C, from one cycle's end to the next (empc-trace-v1)",
            "`empc verify problem.json --trace traces/cycle1-oass.json`",
        ),
        (
            "traces/cycleC-intervalK.json",
            "the real-time variant's homotopy over sample interval K of cycle C",
            "`empc html partition.json --trace traces/cycle1-interval1.json -o page.html`",
        ),
        (
            "partition-oass.svg, .png",
            "the partition with the OASS path of every cycle",
            "a browser or image viewer",
        ),
        (
            "partition-realtime.svg, .png",
            "the partition with the sample-interval paths of the real-time variant",
            "a browser or image viewer",
        ),
        ("SUMMARY.md", "this page", ""),
    ] {
        let _ = writeln!(s, "| `{file}` | {what} | {with} |");
    }
    let _ = writeln!(
        s,
        "\n## Active-set changes per cycle\n\n\
         The closed loop runs {} signal cycles from the queues {:?}, {}; \
         the real-time variant measures the queues at {} sample intervals per cycle. Columns:\n\n\
         - **measured queues**: the state x at the end of the cycle (vehicles on link 1 and link 2), the parameter theta of the cycle's QP;\n\
         - **MPC (cold)**: active-set changes of a cold start from the empty active set (the paper's plain MPC, which it starts from a random point);\n\
         - **MPC-oass**: changes of one homotopy from the previous cycle's optimum to this cycle's state (each region boundary crossed is one change);\n\
         - **real-time, per interval**: changes of the real-time variant (the paper's \"MPC-ours\") in each sample interval, in order;\n\
         - **real-time, last interval**: the changes left at the end of the cycle, when the green times must be applied (the figure the real-time variant exists to make small);\n\
         - **paper**: the paper's figure for the same column (Section 2.3 for MPC and MPC-oass, Section 3.2 for the last interval), shown only for the default formulation `paper44` at horizon 4 and 4 cycles. \
         The paper's MPC counts come from a solver started at a random point, and it prints neither its start nor its demand over the run, so only the order of magnitude and the trend compare.\n",
        args.cycles,
        START_QUEUES,
        demand_text(args.formulation),
        args.ns
    );
    let _ = writeln!(
        s,
        "| cycle | measured queues | MPC (cold) | paper | MPC-oass | paper | real-time ({} intervals), per interval | real-time, last interval | paper |",
        args.ns
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|");
    for (c, r) in records.iter().enumerate() {
        let _ = writeln!(
            s,
            "| {} | [{:.1}, {:.1}] | {} | {} | {} | {} | {:?} | {} | {} |",
            c + 1,
            r.theta[0],
            r.theta[1],
            r.cold_changes,
            paper(&PAPER_MPC_CHANGES, c),
            r.warm_changes,
            paper(&PAPER_OASS_CHANGES, c),
            r.realtime_changes,
            r.realtime_changes.last().copied().unwrap_or(0),
            paper(&PAPER_LAST_INTERVAL_CHANGES, c)
        );
    }
    let _ = writeln!(
        s,
        "\n## Verification\n\nEvery homotopy step checked against Clarabel (KKT at breakpoints and step middles, events, region transitions): {}.\n",
        if report.ok() {
            "every check holds"
        } else {
            "FAILED (the demo exits 1)"
        }
    );
    let _ = writeln!(s, "```\n{}\n```", report.to_string().trim_end());
    s
}
