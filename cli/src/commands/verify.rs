//! `empc verify FILE [--partition P] [--paths K] [--samples N] [--certify]
//! [--seed S] [--trace T ..] [--json]`: the verifier as a CI step.
//!
//! Builds what it is not given: without `--partition` the partition is
//! enumerated (`empc_regions::explore_file`), without `--trace` K random OASS
//! paths between seeded feasible parameters are traced. Then it checks the
//! traces (KKT and Clarabel at every breakpoint and step middle, events,
//! region transitions), the partition by sampling, and with `--certify` by
//! LPs: all in `empc_verify::run::run_checks`, shared with the Python
//! package; this command reads the files and presents the verdict. Given only
//! `--trace`, it checks just those traces. Exit 0 when every check holds, 1
//! when one fails, 2 for bad input. With `--json`, stdout is the report.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::anyhow;
use clap::Args;
use empc::Tolerances;
use empc_verify::lp::Backend;
use empc_verify::run::{run_checks, RunOptions, Stage};

use crate::commands::bench_verify::certificate_table;
use crate::errors;
use crate::output::{bad_input, bounded, failed, print_json, CliError, EXIT_CHECK_FAILED};
use crate::progress::Progress;

#[derive(Args)]
pub struct VerifyArgs {
    /// An mpqp-v1 file (problem or sequence).
    pub file: PathBuf,
    /// A partition (empc-partition-v1) of FILE to check instead of a fresh one.
    #[arg(long)]
    pub partition: Option<PathBuf>,
    /// A homotopy trace (empc-trace-v1) to check; repeat for several.
    #[arg(long = "trace", value_name = "TRACE")]
    pub traces: Vec<PathBuf>,
    /// Random OASS paths to trace and check (default 8 when no --trace).
    #[arg(long, value_parser = bounded::<0, MAX_PATHS>)]
    pub paths: Option<usize>,
    /// Uniform samples of the feasible parameter set for the partition
    /// (a quarter as many again near its boundary).
    #[arg(long, default_value_t = 200, value_parser = bounded::<0, MAX_SAMPLES>)]
    pub samples: usize,
    /// Also run the LP-certified partition checks.
    #[arg(long)]
    pub certify: bool,
    /// With --certify: fail unless every certified claim is proven in exact
    /// rational arithmetic (not only within the LP tolerance).
    #[arg(long, requires = "certify")]
    pub exact: bool,
    /// LP solver of the certified checks: kernel (Clarabel as second opinion), clarabel, or highs (cargo feature).
    #[arg(long, default_value_t = Backend::default())]
    pub backend: Backend,
    /// Seed of every random choice.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Print the report as JSON on stdout instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Accept traces that end with an `interrupted` event (produced under a
    /// change budget); without it such a trace fails.
    #[arg(long)]
    pub allow_interrupted: bool,
}

/// Bounds of --paths and --samples (each path and sample is kept in memory).
const MAX_PATHS: usize = 100_000;
const MAX_SAMPLES: usize = 10_000_000;

pub fn run(args: VerifyArgs) -> Result<ExitCode, CliError> {
    let tol = Tolerances::default();
    let file = errors::read_problem(&args.file, &tol)?;
    let qp = &file.problem;
    errors::require_feasible(&args.file, qp, &tol)?;
    let progress = Progress::new("verify", None);
    let started = Instant::now();

    // 1. Inputs: saved traces, a saved partition.
    let mut traces = Vec::with_capacity(args.traces.len());
    for path in &args.traces {
        let trace = errors::read_trace(path)?;
        empc_verify::validate_trace(qp, &trace)
            .map_err(|e| bad_input(anyhow!("{}: {e}", path.display())))?;
        traces.push((path.display().to_string(), trace));
    }
    let partition = match &args.partition {
        Some(path) => {
            let p = errors::read_partition(path)?;
            if p.problem.problem.data() != qp.data() {
                return Err(bad_input(anyhow!(
                    "{}: the partition belongs to another problem than {}",
                    path.display(),
                    args.file.display()
                )));
            }
            Some(p)
        }
        None => None,
    };

    // 2-5. Paths, traces, the sequence's z_ref, the partition's checks.
    let tell = |stage: Stage| progress.message(stage_message(stage));
    let options = RunOptions {
        paths: args.paths,
        samples: args.samples,
        certify: args.certify,
        exact: args.exact,
        backend: args.backend,
        allow_interrupted: args.allow_interrupted,
        explore_threads: 0,
        seed: args.seed,
        tolerances: tol,
        progress: Some(&tell),
        ..RunOptions::default()
    };
    let outcome = run_checks(&file, partition.as_ref(), traces, &options).map_err(failed)?;
    let report = outcome.report;
    let certificates = outcome.certificates;
    if let (Some(certs), false) = (&certificates, args.json) {
        println!("{}", certificate_table(certs));
    }
    progress.finish();
    let seconds = started.elapsed().as_secs_f64();
    let total: usize = report.checks().values().map(|c| c.checked).sum();
    if args.json {
        let mut json = report.to_json();
        if let (Some(c), Some(obj)) = (&certificates, json.as_object_mut()) {
            obj.insert(
                "certificates".into(),
                serde_json::to_value(c).map_err(failed)?,
            );
        }
        print_json(&json)?;
    } else {
        println!("{report}");
        println!(
            "{}, {}, {seconds:.2} s ({:.0} checks per second)",
            errors::plural(outcome.traces, "trace", "traces"),
            errors::plural(outcome.regions, "region", "regions"),
            total as f64 / seconds.max(f64::MIN_POSITIVE)
        );
    }
    Ok(if report.ok() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(EXIT_CHECK_FAILED)
    })
}

/// The progress line's text for a stage of the checks.
fn stage_message(stage: Stage) -> String {
    match stage {
        Stage::Explore { regions } => format!("exploring the partition ({regions} regions)"),
        Stage::Paths => "tracing OASS paths".into(),
        Stage::Traces { done, total } => format!("checking traces {done}/{total}"),
        Stage::Sequence => "checking the sequence's z_ref".into(),
        Stage::Sampled { done, total } => format!("sampled partition checks {done}/{total}"),
        Stage::Certified { done, total } => format!("certified checks {done}/{total}"),
    }
}
