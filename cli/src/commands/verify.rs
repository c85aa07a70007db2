//! `empc verify FILE [--partition P] [--paths K] [--samples N] [--certify]
//! [--seed S] [--trace T ..] [--json]`: the verifier as a CI step.
//!
//! Builds what it is not given: without `--partition` the partition is
//! enumerated (`empc_regions::explore_file`), without `--trace` K random OASS
//! paths between seeded feasible parameters are traced. Then it checks the
//! traces (KKT and Clarabel at every breakpoint and step middle, events,
//! region transitions), the partition by sampling, and with `--certify` by
//! LPs (see `empc_verify::{homotopy, partition, certified}`). Given only
//! `--trace`, it checks just those traces. Exit 0 when every check holds, 1
//! when one fails, 2 for bad input. With `--json`, stdout is the report.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::anyhow;
use clap::Args;
use empc::{MpqpFile, Tolerances};
use empc_regions::{explore_file, ExploreOptions};
use empc_verify::certified::{check_partition_certified, CertifyOptions};
use empc_verify::lp::Backend;
use empc_verify::partition::{check_partition_sampled, check_trace_regions, SampleOptions};
use empc_verify::paths::random_oass_traces;
use empc_verify::{
    check_trace, check_trace_origin, ReferenceSolver, Report, TraceOrigin, VerifyError,
};
use rayon::prelude::*;

use crate::commands::bench_verify::{certificate_table, ProgressLine};
use crate::commands::oass::compare_z_ref;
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
    /// LP solver of the certified checks: clarabel, kernel or highs (cargo feature).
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
/// Paths traced when neither --trace nor --paths is given.
const DEFAULT_PATHS: usize = 8;
/// Radius cap for sampling unbounded feasible parameter sets.
const RADIUS_CAP: f64 = 1e3;

pub fn run(args: VerifyArgs) -> Result<ExitCode, CliError> {
    let tol = Tolerances::default();
    let file = errors::read_problem(&args.file, &tol)?;
    let qp = &file.problem;
    errors::require_feasible(&args.file, qp, &tol)?;
    let progress = Progress::new("verify", None);
    let started = Instant::now();
    let mut report = Report::new();

    // 1. Inputs: saved traces, a saved partition.
    let mut traces = Vec::with_capacity(args.traces.len());
    for path in &args.traces {
        let trace = errors::read_trace(path)?;
        empc_verify::validate_trace(qp, &trace)
            .map_err(|e| bad_input(anyhow!("{}: {e}", path.display())))?;
        traces.push((path.display().to_string(), trace));
    }
    let only_traces = !args.traces.is_empty() && args.partition.is_none() && args.paths.is_none();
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
        None if only_traces => None,
        None => {
            progress.message("exploring the partition");
            let options = ExploreOptions {
                threads: 0,
                tolerances: tol,
                ..ExploreOptions::default()
            };
            match explore_file(&file, &options, &mut |_| {}) {
                Ok(p) => {
                    report.pass("partition.explore");
                    Some(p)
                }
                Err(e) => {
                    report.fail(
                        "partition.explore",
                        "problem",
                        "the region explorer failed",
                        e.to_string(),
                        "a partition",
                    );
                    None
                }
            }
        }
    };

    // 2. Paths of the online solver.
    progress.message("tracing OASS paths");
    let paths = match args.paths {
        Some(k) => k,
        None if args.traces.is_empty() => DEFAULT_PATHS,
        None => 0,
    };
    traces.extend(random_oass_traces(
        qp,
        &file.name,
        &tol,
        paths,
        args.seed,
        RADIUS_CAP,
        &mut report,
    ));

    // 3. Trace checks, one Clarabel workspace per thread.
    progress.message(format!(
        "checking {}",
        errors::plural(traces.len(), "trace", "traces")
    ));
    let trace_reports: Vec<Result<Report, VerifyError>> = traces
        .par_iter()
        .map_init(
            || ReferenceSolver::new(qp, &tol),
            |solver, (label, trace)| {
                let solver = solver.as_mut().map_err(|e| VerifyError::ReferenceSetup {
                    reason: e.to_string(),
                })?;
                let mut r = Report::new();
                check_trace(qp, trace, &tol, solver, label, &mut r)?;
                let origin = TraceOrigin {
                    problem: &file.name,
                    allow_interrupted: args.allow_interrupted,
                };
                check_trace_origin(trace, &origin, label, &mut r);
                if let Some(p) = &partition {
                    check_trace_regions(p, trace, &tol, label, &mut r);
                }
                Ok(r)
            },
        )
        .collect();
    for r in trace_reports {
        report.merge(r.map_err(failed)?);
    }

    // 4. The sequence's reference optima, when the file has them.
    check_z_ref(&file, &tol, &mut report).map_err(failed)?;

    // 5. Partition checks.
    let mut certificates = None;
    if let Some(p) = &partition {
        progress.message("checking the partition");
        let options = SampleOptions {
            samples: args.samples,
            boundary_samples: args.samples / 4,
            seed: args.seed,
            radius_cap: RADIUS_CAP,
            ..SampleOptions::default()
        };
        check_partition_sampled(p, &tol, &options, &mut report).map_err(failed)?;
        if args.certify {
            let progress = ProgressLine::new("certified checks");
            let notify = |done: usize, total: usize| progress.tick(done, total);
            let options = CertifyOptions {
                backend: args.backend,
                exact: args.exact,
                progress: Some(&notify),
            };
            let certs =
                check_partition_certified(p, &tol, &options, &mut report).map_err(failed)?;
            progress.finish();
            if !args.json {
                println!("{}", certificate_table(&certs));
            }
            certificates = Some(certs);
        }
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
            errors::plural(traces.len(), "trace", "traces"),
            errors::plural(
                partition.as_ref().map_or(0, |p| p.regions.len()),
                "region",
                "regions"
            ),
            total as f64 / seconds.max(f64::MIN_POSITIVE)
        );
    }
    Ok(if report.ok() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(EXIT_CHECK_FAILED)
    })
}

/// `sequence.z_ref`: each `z_ref` of a sequence file against Clarabel at its
/// theta, by the tolerance `agreement` (one check per QP).
fn check_z_ref(file: &MpqpFile, tol: &Tolerances, report: &mut Report) -> Result<(), VerifyError> {
    let (Some(thetas), Some(z_ref)) = (&file.thetas, &file.z_ref) else {
        return Ok(());
    };
    let mut solver = ReferenceSolver::new(&file.problem, tol)?;
    let mut z = Vec::with_capacity(thetas.len());
    for theta in thetas {
        z.push(match solver.solve(theta)? {
            empc_verify::ReferenceOutcome::Solved(s) => Some(s.z),
            _ => None,
        });
    }
    let comparison = compare_z_ref(&z, z_ref, tol);
    for k in 0..thetas.len() {
        if comparison.beyond_tolerance.contains(&k) || comparison.feasibility_differs.contains(&k) {
            report.fail(
                "sequence.z_ref",
                format!("thetas[{k}]"),
                "z_ref disagrees with Clarabel",
                match (&z[k], &z_ref[k]) {
                    (Some(z), Some(r)) if z.len() == r.len() => format!(
                        "scaled |z - z_ref| = {:.2e}",
                        (z - r).amax() / r.amax().max(1.0)
                    ),
                    (None, _) => "Clarabel: infeasible".into(),
                    _ => "z_ref: infeasible (null)".into(),
                },
                format!("agreement within {:.0e}", tol.agreement),
            );
        } else {
            report.pass("sequence.z_ref");
        }
    }
    Ok(())
}
