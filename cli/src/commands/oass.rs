//! `empc oass`: the online active set strategy on one path or a sequence.
//!
//! - `empc oass FILE --from a,b --to c,d [--trace T.json] [--max-changes K]`:
//!   cold start at `--from`, homotopy to `--to`, one table row per step.
//! - `empc oass FILE --sequence SEQ.json [--strategy cold|warm|split|all]
//!   [--ns K] [--repeat R] [--json]`: run the sequence's `thetas` and print
//!   per strategy the active-set changes and microseconds per QP (summaries
//!   over the QPs after the first, as the qpOASES figures of issue 3 are).

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::anyhow;
use clap::{Args, ValueEnum};
use empc::oass::sequence::{run_sequence, SequenceReport, Strategy};
use empc::oass::{Budget, Event, OassError, OnlineSolver, SolverOptions, Status};
use empc::Tolerances;
use empc_verify::sequence::{compare_z_ref, ZRefComparison};
use serde::Serialize;
use serde_json::{Map, Value};

use crate::atomic;
use crate::errors::{self, check_theta_len, plural};
use crate::output::{
    bad_input, bounded, failed, parse_vector, print_json, CliError, EXIT_CHECK_FAILED,
};
use crate::progress::Progress;

/// Bounds of the numeric flags (beyond them a value is almost surely a typo).
const MAX_CHANGES: usize = 1_000_000_000;
const MAX_NS: usize = 10_000;
const MAX_REPEAT: usize = 10_000;

#[derive(Args)]
pub struct OassArgs {
    /// An mpqp-v1 file (a sequence file works too); optional with
    /// --sequence, whose file holds the problem.
    #[arg(required_unless_present = "sequence")]
    pub file: Option<PathBuf>,
    /// Start parameter: comma-separated, p entries.
    #[arg(
        long,
        requires = "to",
        conflicts_with = "sequence",
        allow_hyphen_values = true
    )]
    pub from: Option<String>,
    /// Target parameter: comma-separated, p entries.
    #[arg(long, requires = "from", allow_hyphen_values = true)]
    pub to: Option<String>,
    /// Write the homotopy as an empc-trace-v1 JSON file.
    #[arg(long, requires = "to")]
    pub trace: Option<PathBuf>,
    /// Largest number of active-set changes for the homotopy (a path cut
    /// short by it exits 1).
    #[arg(long, requires = "to", value_parser = bounded::<0, MAX_CHANGES>)]
    pub max_changes: Option<usize>,
    /// A sequence file (mpqp-v1 with `thetas`, optionally `z_ref`).
    #[arg(long)]
    pub sequence: Option<PathBuf>,
    /// Which strategies to run on the sequence.
    #[arg(long, value_enum, default_value = "all", requires = "sequence")]
    pub strategy: StrategyArg,
    /// Sub-steps per move for the split strategy.
    #[arg(long, default_value_t = 4, requires = "sequence", value_parser = bounded::<1, MAX_NS>)]
    pub ns: usize,
    /// Run the sequence this many times and keep each QP's fastest time.
    #[arg(long, default_value_t = 1, requires = "sequence", value_parser = bounded::<1, MAX_REPEAT>)]
    pub repeat: usize,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum StrategyArg {
    Cold,
    Warm,
    Split,
    All,
}

pub fn run(args: OassArgs) -> Result<ExitCode, CliError> {
    let tol = Tolerances::default();
    if let Some(seq) = &args.sequence {
        return run_sequence_mode(&args, seq, &tol);
    }
    let (Some(path), Some(from), Some(to)) = (&args.file, &args.from, &args.to) else {
        return Err(bad_input(anyhow!(
            "give either FILE with --from and --to, or --sequence"
        )));
    };
    if let Some(trace) = &args.trace {
        atomic::refuse_overwriting_inputs("--trace", trace, [path.as_path()])?;
    }
    let file = errors::read_problem(path, &tol)?;
    let qp = &file.problem;
    let theta0 = parse_vector("--from", from)?;
    let theta1 = parse_vector("--to", to)?;
    check_theta_len("--from", &theta0, qp.p())?;
    check_theta_len("--to", &theta1, qp.p())?;
    let mut solver = OnlineSolver::new(qp, tol);
    let cold = match solver.cold_start(&theta0) {
        Ok(cold) => cold,
        Err(e @ OassError::Infeasible { .. }) => {
            // Infeasible everywhere is the input's fault; at --from only, a result.
            errors::require_feasible(path, qp, &tol)?;
            return Err(failed(anyhow!("--from: {e}")));
        }
        Err(other) => return Err(bad_input(other)),
    };
    let initial = solver.solution().clone();
    let budget = Budget {
        max_changes: args.max_changes,
        max_time: None,
    };
    let h = solver.homotopy(&theta1, budget).map_err(failed)?;
    if let Some(trace_path) = &args.trace {
        let trace = h.to_trace(&theta0, &theta1, &initial, &file.name);
        atomic::write_via_path(trace_path, |tmp| trace.write(tmp))?;
    }
    // A path that stops short of tau = 1 is an incomplete result.
    let code = match h.status {
        Status::Reached => ExitCode::SUCCESS,
        Status::Infeasible { .. } | Status::BudgetSpent { .. } | Status::DeadlinePassed { .. } => {
            ExitCode::from(EXIT_CHECK_FAILED)
        }
    };
    if args.json {
        #[derive(Serialize)]
        struct PathOut<'a> {
            cold_start_changes: usize,
            initial: &'a empc::oass::Solution,
            homotopy: &'a empc::oass::Homotopy,
            solution: &'a empc::oass::Solution,
        }
        print_json(&PathOut {
            cold_start_changes: cold.changes,
            initial: &initial,
            homotopy: &h,
            solution: solver.solution(),
        })?;
        return Ok(code);
    }
    println!(
        "cold start at --from: {} changes, active set {}",
        cold.changes, initial.active_set
    );
    let events: Vec<(&str, String)> = h
        .steps
        .iter()
        .map(|s| match &s.event {
            Event::Added { row } => ("added", row.to_string()),
            Event::Removed { row } => ("removed", row.to_string()),
            Event::Reached => ("reached", "-".into()),
            Event::Infeasible { rows } => (
                "infeasible",
                rows.iter()
                    .map(usize::to_string)
                    .collect::<Vec<_>>()
                    .join(","),
            ),
            Event::Interrupted => ("interrupted", "-".into()),
        })
        .collect();
    // The row column is as wide as its widest entry (an infeasible event
    // lists all its blocking rows), so the table stays in line.
    let width = events
        .iter()
        .map(|(_, r)| r.len())
        .max()
        .unwrap_or(0)
        .max(4);
    println!(
        "{:>4}  {:>10}  {:>10}  {:<11}  {:>width$}  {:>13}  active set in force",
        "step", "tau_from", "tau_to", "event", "rows", "objective"
    );
    for (k, (s, (name, row))) in h.steps.iter().zip(&events).enumerate() {
        println!(
            "{:>4}  {:>10.6}  {:>10.6}  {:<11}  {:>width$}  {:>13.6e}  {}",
            k,
            s.tau_from,
            s.tau_to,
            name,
            row,
            qp.objective(&s.z, &s.theta_to),
            s.active_set
        );
    }
    let status = match &h.status {
        Status::Reached => "reached tau = 1".to_string(),
        Status::Infeasible { at_tau, rows } => {
            format!("QP infeasible beyond tau = {at_tau:.6} (rows {rows:?})")
        }
        Status::BudgetSpent { at_tau } => format!("change budget spent at tau = {at_tau:.6}"),
        Status::DeadlinePassed { at_tau } => format!("time budget spent at tau = {at_tau:.6}"),
    };
    println!(
        "{status}; {}",
        plural(h.changes, "active-set change", "active-set changes")
    );
    println!("final active set {}", solver.solution().active_set);
    Ok(code)
}

/// Totals, mean and max of changes; min, median, max of microseconds; over
/// the QPs after the first.
#[derive(Serialize)]
struct Summary {
    qps: usize,
    changes_total: usize,
    changes_mean: f64,
    changes_max: usize,
    micros_min: f64,
    micros_median: f64,
    micros_max: f64,
}

fn summarize(changes: &[usize], micros: &[f64]) -> Summary {
    let changes = changes.get(1..).unwrap_or(&[]);
    let mut micros: Vec<f64> = micros.get(1..).unwrap_or(&[]).to_vec();
    micros.sort_by(f64::total_cmp);
    let total: usize = changes.iter().sum();
    let count = changes.len();
    Summary {
        qps: count,
        changes_total: total,
        changes_mean: if count > 0 {
            total as f64 / count as f64
        } else {
            0.0
        },
        changes_max: changes.iter().copied().max().unwrap_or(0),
        micros_min: micros.first().copied().unwrap_or(0.0),
        micros_median: micros.get(micros.len() / 2).copied().unwrap_or(0.0),
        micros_max: micros.last().copied().unwrap_or(0.0),
    }
}

fn run_sequence_mode(
    args: &OassArgs,
    seq_path: &PathBuf,
    tol: &Tolerances,
) -> Result<ExitCode, CliError> {
    let seq = errors::read_problem(seq_path, tol)?;
    let thetas = seq.thetas.as_ref().ok_or_else(|| {
        bad_input(anyhow!(
            "{}: field `thetas`: missing (not a sequence file)",
            seq_path.display()
        ))
    })?;
    let file = match &args.file {
        Some(path) if path != seq_path => errors::read_problem(path, tol)?,
        _ => seq.clone(),
    };
    let qp = &file.problem;
    if seq.problem.n() != qp.n() || seq.problem.p() != qp.p() {
        return Err(bad_input(anyhow!(
            "{}: the sequence's problem has n = {}, p = {}, FILE has n = {}, p = {}",
            seq_path.display(),
            seq.problem.n(),
            seq.problem.p(),
            qp.n(),
            qp.p()
        )));
    }
    let strategies: Vec<Strategy> = match args.strategy {
        StrategyArg::Cold => vec![Strategy::Cold],
        StrategyArg::Warm => vec![Strategy::Warm],
        StrategyArg::Split => vec![Strategy::Split { ns: args.ns }],
        StrategyArg::All => vec![
            Strategy::Cold,
            Strategy::Warm,
            Strategy::Split { ns: args.ns },
        ],
    };
    let z_ref = seq.z_ref.as_deref();
    let mut out = Map::new();
    let mut text = Vec::new();
    let mut disagreements = Vec::new();
    let progress = Progress::new(
        "oass",
        Some((strategies.len() * args.repeat * thetas.len()) as u64),
    );
    for strategy in strategies {
        let mut best: Option<SequenceReport> = None;
        for _ in 0..args.repeat {
            progress.message(strategy.name());
            let report = run_sequence(qp, thetas, z_ref, strategy, tol, SolverOptions::default())
                .map_err(|e| match e {
                OassError::Problem(_) => bad_input(e),
                other => failed(other),
            })?;
            progress.inc(thetas.len() as u64);
            best = Some(match best {
                None => report,
                Some(mut b) => {
                    for (x, y) in b.micros.iter_mut().zip(&report.micros) {
                        *x = x.min(*y);
                    }
                    if let (Some(bt), Some(rt)) = (b.micros_total.as_mut(), &report.micros_total) {
                        for (x, y) in bt.iter_mut().zip(rt) {
                            *x = x.min(*y);
                        }
                    }
                    b
                }
            });
        }
        let report = best.expect("repeat >= 1");
        let comparison = z_ref.map(|r| compare_z_ref(&report.z, r, tol));
        let summary = summarize(&report.changes, &report.micros);
        let total_summary = report
            .changes_total
            .as_ref()
            .zip(report.micros_total.as_ref())
            .map(|(c, m)| summarize(c, m));
        text.push(format_summary(
            &report,
            &summary,
            total_summary.as_ref(),
            comparison.as_ref(),
        ));
        if let Some(c) = comparison.as_ref().filter(|c| !c.agrees()) {
            disagreements.push(format!(
                "{}: {} of {} QPs differ from z_ref beyond the tolerance {:.0e} (worst scaled |z - z_ref| {:.1e}), {} differ in feasibility",
                strategy.name(),
                c.beyond_tolerance.len(),
                thetas.len(),
                tol.agreement,
                c.worst,
                c.feasibility_differs.len()
            ));
        }
        let mut value = serde_json::to_value(&report).map_err(failed)?;
        if let Value::Object(obj) = &mut value {
            obj.insert(
                "summary".into(),
                serde_json::to_value(&summary).map_err(failed)?,
            );
            if let Some(ts) = &total_summary {
                obj.insert(
                    "summary_total".into(),
                    serde_json::to_value(ts).map_err(failed)?,
                );
            }
            if let Some(c) = &comparison {
                obj.insert("z_ref".into(), serde_json::to_value(c).map_err(failed)?);
            }
        }
        out.insert(strategy.name().into(), value);
    }
    if args.json {
        print_json(&Value::Object(out))?;
    } else {
        println!(
            "{} ({} QPs; summaries over the QPs after the first)",
            seq_path.display(),
            thetas.len()
        );
        println!(
            "{:<14} {:>8} {:>7} {:>5} {:>9} {:>9} {:>9}  notes",
            "strategy", "changes", "mean", "max", "min µs", "median µs", "max µs"
        );
        for line in text {
            println!("{line}");
        }
    }
    progress.finish();
    if disagreements.is_empty() {
        return Ok(ExitCode::SUCCESS);
    }
    for d in &disagreements {
        eprintln!("error: {}: {d}", seq_path.display());
    }
    Ok(ExitCode::from(EXIT_CHECK_FAILED))
}

fn format_summary(
    report: &SequenceReport,
    s: &Summary,
    total: Option<&Summary>,
    comparison: Option<&ZRefComparison>,
) -> String {
    let mut notes = Vec::new();
    if !report.infeasible.is_empty() {
        notes.push(format!("{} infeasible", report.infeasible.len()));
    }
    if !report.cold_fallbacks.is_empty() {
        notes.push(plural(
            report.cold_fallbacks.len(),
            "cold fallback",
            "cold fallbacks",
        ));
    }
    if let Some(c) = comparison {
        if c.compared > 0 {
            notes.push(format!("max scaled |z - z_ref| {:.1e}", c.worst));
        }
        if !c.beyond_tolerance.is_empty() {
            notes.push(format!("{} beyond tolerance", c.beyond_tolerance.len()));
        }
        if !c.feasibility_differs.is_empty() {
            notes.push(format!(
                "{} feasibility disagreements with z_ref",
                c.feasibility_differs.len()
            ));
        }
    }
    let name = match report.strategy {
        Strategy::Split { ns } => format!("split final/{ns}"),
        other => other.name().to_string(),
    };
    let mut line = format!(
        "{:<14} {:>8} {:>7.3} {:>5} {:>9.2} {:>9.2} {:>9.2}  {}",
        name,
        s.changes_total,
        s.changes_mean,
        s.changes_max,
        s.micros_min,
        s.micros_median,
        s.micros_max,
        notes.join(", ")
    );
    if let (Some(t), Strategy::Split { ns }) = (total, report.strategy) {
        line.push_str(&format!(
            "\n{:<14} {:>8} {:>7.3} {:>5} {:>9.2} {:>9.2} {:>9.2}",
            format!("split all/{ns}"),
            t.changes_total,
            t.changes_mean,
            t.changes_max,
            t.micros_min,
            t.micros_median,
            t.micros_max
        ));
    }
    line
}
