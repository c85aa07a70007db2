//! `empc verify FILE --trace T [--trace T2 ..] [--json]`: checks saved
//! homotopy traces (format empc-trace-v1, written by empc or by another
//! solver) against the problem: KKT and Clarabel at every breakpoint and
//! step middle, event rows, termination (see `empc_verify::homotopy`).
//! Exit 0 when every check holds, 1 when one fails, 2 for bad input. With
//! `--json`, stdout is the report.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::anyhow;
use clap::Args;
use empc::trace::Trace;
use empc::{MpqpFile, Tolerances};
use empc_verify::{check_trace, ReferenceSolver, Report, VerifyError};
use rayon::prelude::*;

use crate::output::{bad_input, failed, print_json, CliError, EXIT_CHECK_FAILED};

#[derive(Args)]
pub struct VerifyArgs {
    /// An mpqp-v1 file (problem or sequence).
    pub file: PathBuf,
    /// A homotopy trace (empc-trace-v1) to check; repeat for several.
    #[arg(long = "trace", value_name = "TRACE")]
    pub traces: Vec<PathBuf>,
    /// Print the report as JSON on stdout instead of a table.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: VerifyArgs) -> Result<ExitCode, CliError> {
    let tol = Tolerances::default();
    let file = MpqpFile::read(&args.file, &tol).map_err(bad_input)?;
    let qp = &file.problem;
    if args.traces.is_empty() {
        return Err(bad_input(anyhow!(
            "nothing to verify: give at least one --trace FILE"
        )));
    }
    let mut traces = Vec::with_capacity(args.traces.len());
    for path in &args.traces {
        let trace = Trace::read(path).map_err(bad_input)?;
        empc_verify::validate_trace(qp, &trace)
            .map_err(|e| bad_input(anyhow!("{}: {e}", path.display())))?;
        traces.push((path.display().to_string(), trace));
    }
    // Independent traces in parallel, one Clarabel workspace per thread.
    let reports: Vec<Result<Report, VerifyError>> = traces
        .par_iter()
        .map_init(
            || ReferenceSolver::new(qp, &tol),
            |solver, (label, trace)| {
                let solver = solver.as_mut().map_err(|e| VerifyError::ReferenceSetup {
                    reason: e.to_string(),
                })?;
                let mut report = Report::new();
                check_trace(qp, trace, &tol, solver, label, &mut report)?;
                Ok(report)
            },
        )
        .collect();
    let mut report = Report::new();
    for r in reports {
        report.merge(r.map_err(failed)?);
    }
    if args.json {
        print_json(&report.to_json())?;
    } else {
        println!("{report}");
    }
    Ok(if report.ok() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(EXIT_CHECK_FAILED)
    })
}
