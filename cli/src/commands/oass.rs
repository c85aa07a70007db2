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
use empc::{MpqpFile, Tolerances};
use serde::Serialize;
use serde_json::{Map, Value};

use crate::output::{bad_input, failed, parse_vector, print_json, CliError};

#[derive(Args)]
pub struct OassArgs {
    /// An mpqp-v1 file (a sequence file works too).
    pub file: PathBuf,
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
    /// Largest number of active-set changes for the homotopy.
    #[arg(long, requires = "to")]
    pub max_changes: Option<usize>,
    /// A sequence file (mpqp-v1 with `thetas`, optionally `z_ref`).
    #[arg(long)]
    pub sequence: Option<PathBuf>,
    /// Which strategies to run on the sequence.
    #[arg(long, value_enum, default_value = "all", requires = "sequence")]
    pub strategy: StrategyArg,
    /// Sub-steps per move for the split strategy.
    #[arg(long, default_value_t = 4, requires = "sequence")]
    pub ns: usize,
    /// Run the sequence this many times and keep each QP's fastest time.
    #[arg(long, default_value_t = 1, requires = "sequence")]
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
    let file = MpqpFile::read(&args.file, &tol).map_err(bad_input)?;
    if let Some(seq) = &args.sequence {
        return run_sequence_mode(&args, &file, seq, &tol);
    }
    let (Some(from), Some(to)) = (&args.from, &args.to) else {
        return Err(bad_input(anyhow!(
            "give either --from and --to, or --sequence"
        )));
    };
    let qp = &file.problem;
    let theta0 = parse_vector("--from", from)?;
    let theta1 = parse_vector("--to", to)?;
    for (flag, theta) in [("--from", &theta0), ("--to", &theta1)] {
        if theta.len() != qp.p() {
            return Err(bad_input(anyhow!(
                "{flag}: expected {} entries (p), got {}",
                qp.p(),
                theta.len()
            )));
        }
    }
    let mut solver = OnlineSolver::new(qp, tol);
    let cold = solver.cold_start(&theta0).map_err(|e| match e {
        OassError::Infeasible { .. } => failed(anyhow!("--from: {e}")),
        other => bad_input(other),
    })?;
    let initial = solver.solution().clone();
    let budget = Budget {
        max_changes: args.max_changes,
        max_time: None,
    };
    let h = solver.homotopy(&theta1, budget).map_err(failed)?;
    if let Some(path) = &args.trace {
        h.to_trace(&theta0, &theta1, &initial, &file.name)
            .write(path)
            .map_err(failed)?;
    }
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
        return Ok(ExitCode::SUCCESS);
    }
    println!(
        "cold start at --from: {} changes, active set {}",
        cold.changes, initial.active_set
    );
    println!(
        "{:>4}  {:>10}  {:>10}  {:<12}  {:>5}  {:>14}  active set in force",
        "step", "tau_from", "tau_to", "event", "row", "objective"
    );
    for (k, s) in h.steps.iter().enumerate() {
        let (name, row) = match &s.event {
            Event::Added { row } => ("added", row.to_string()),
            Event::Removed { row } => ("removed", row.to_string()),
            Event::Reached => ("reached", "-".into()),
            Event::Infeasible { rows } => ("infeasible", format!("{rows:?}")),
            Event::Interrupted => ("interrupted", "-".into()),
        };
        println!(
            "{:>4}  {:>10.6}  {:>10.6}  {:<12}  {:>5}  {:>14.6e}  {}",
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
    println!("{status}; {} active-set changes", h.changes);
    println!("final active set {}", solver.solution().active_set);
    Ok(ExitCode::SUCCESS)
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
    file: &MpqpFile,
    seq_path: &PathBuf,
    tol: &Tolerances,
) -> Result<ExitCode, CliError> {
    let seq = MpqpFile::read(seq_path, tol).map_err(bad_input)?;
    let thetas = seq.thetas.as_ref().ok_or_else(|| {
        bad_input(anyhow!(
            "{}: field `thetas`: missing (not a sequence file)",
            seq_path.display()
        ))
    })?;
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
    if args.ns == 0 || args.repeat == 0 {
        return Err(bad_input(anyhow!("--ns and --repeat must be at least 1")));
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
    for strategy in strategies {
        let mut best: Option<SequenceReport> = None;
        for _ in 0..args.repeat {
            let report = run_sequence(qp, thetas, z_ref, strategy, tol, SolverOptions::default())
                .map_err(|e| match e {
                OassError::Problem(_) => bad_input(e),
                other => failed(other),
            })?;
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
        let summary = summarize(&report.changes, &report.micros);
        let total_summary = report
            .changes_total
            .as_ref()
            .zip(report.micros_total.as_ref())
            .map(|(c, m)| summarize(c, m));
        text.push(format_summary(&report, &summary, total_summary.as_ref()));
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
    Ok(ExitCode::SUCCESS)
}

fn format_summary(report: &SequenceReport, s: &Summary, total: Option<&Summary>) -> String {
    let mut notes = Vec::new();
    if !report.infeasible.is_empty() {
        notes.push(format!("{} infeasible", report.infeasible.len()));
    }
    if !report.cold_fallbacks.is_empty() {
        notes.push(format!("{} cold fallbacks", report.cold_fallbacks.len()));
    }
    if let Some(err) = report.max_err_z_ref {
        notes.push(format!("max |z - z_ref| {err:.1e}"));
    }
    if !report.z_ref_disagreements.is_empty() {
        notes.push(format!(
            "{} feasibility disagreements with z_ref",
            report.z_ref_disagreements.len()
        ));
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
