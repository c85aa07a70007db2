//! `empc condense SPEC -o FILE`: an MPC spec (TOML or JSON) condensed into an
//! mpqp-v1 file (z = stacked inputs, theta = x(0); see `empc::mpc`), with a
//! plain report of the feasible parameter set on stderr.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;
use empc::mpc::{condense_with, feasible_set_report, FeasibleSetReport, MpcSpec};
use empc::mpqp::SUMMARY_RADIUS_CAP;
use empc::{MpqpFile, Tolerances};
use serde::Serialize;
use serde_json::json;

use crate::atomic;
use crate::output::{bad_input, bounded, print_json, CliError, MAX_GRID};

#[derive(Args)]
pub struct CondenseArgs {
    /// MPC spec, `.toml` or `.json`.
    pub spec: PathBuf,
    /// Output mpqp-v1 file.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Grid points per parameter for measuring the feasible parameter set
    /// (2 to 201).
    #[arg(long, default_value_t = 41, value_parser = bounded::<2, MAX_GRID>)]
    pub grid: usize,
    /// Print a JSON summary on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Below this share of the grid the feasible parameter set counts as tiny.
const TINY_SHARE: f64 = 0.05;

/// What `condense` and `example` print with `--json`.
#[derive(Serialize)]
pub struct CondenseSummary {
    pub name: String,
    pub output: String,
    pub n: usize,
    pub m: usize,
    pub p: usize,
    pub horizon: usize,
    pub soft: bool,
    pub feasible_parameter_set: FeasibleSetReport,
}

pub fn run(args: CondenseArgs) -> Result<ExitCode, CliError> {
    atomic::refuse_overwriting_inputs("-o", &args.output, [args.spec.as_path()])?;
    let spec = MpcSpec::read(&args.spec).map_err(bad_input)?;
    let description = format!("condensed by `empc condense` from {}", args.spec.display());
    write_condensed(&spec, &description, &args.output, args.grid, args.json)
}

/// Condenses, writes the file, reports the feasible parameter set (shared
/// with `empc example`).
pub fn write_condensed(
    spec: &MpcSpec,
    description: &str,
    output: &std::path::Path,
    grid: usize,
    as_json: bool,
) -> Result<ExitCode, CliError> {
    let tol = Tolerances::default();
    let qp = condense_with(spec, &tol).map_err(bad_input)?;
    let report = feasible_set_report(&qp, spec, grid, SUMMARY_RADIUS_CAP, &tol);
    let mut file = MpqpFile::new(spec.name.clone(), description, qp.clone());
    file.meta = Some(json!({
        "source": "empc condense",
        "horizon": spec.horizon,
        "nx": spec.nx(),
        "nu": spec.nu(),
        "soft": spec.states.soft.is_some(),
        "state_steps": spec.state_steps(),
        "row_labels": spec.row_labels(),
        "names": spec.names,
        "feasible_set_nonempty": report.nonempty,
    }));
    atomic::write_via_path(output, |tmp| file.write(tmp))?;
    describe_feasible_set(&report);
    let summary = CondenseSummary {
        name: spec.name.clone(),
        output: output.display().to_string(),
        n: qp.n(),
        m: qp.m(),
        p: qp.p(),
        horizon: spec.horizon,
        soft: spec.states.soft.is_some(),
        feasible_parameter_set: report,
    };
    if as_json {
        print_json(&summary)?;
    } else {
        println!(
            "wrote {} ({}: n = {}, m = {}, p = {}, horizon {})",
            summary.output, summary.name, summary.n, summary.m, summary.p, summary.horizon
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// Says plainly on stderr when the feasible parameter set is empty or tiny.
fn describe_feasible_set(report: &FeasibleSetReport) {
    if !report.nonempty {
        eprintln!(
            "warning: the feasible parameter set is EMPTY: no x(0) in the parameter box gives a \
             feasible QP (hard state constraints cannot be met over this horizon; try soft \
             state constraints or a shorter horizon)"
        );
        return;
    }
    let radius = report.chebyshev_radius.unwrap_or(0.0);
    match report.grid_fraction() {
        Some(share) => {
            let msg = format!(
                "{} of {} grid points ({:.1} %), Chebyshev radius {radius:.4} (lifted, a lower bound)",
                report.grid_feasible,
                report.grid_points,
                100.0 * share
            );
            if share < TINY_SHARE {
                eprintln!("warning: the feasible parameter set is TINY ({:.1} % of the parameter box): {msg}", 100.0 * share);
            } else {
                eprintln!("feasible parameter set: {msg}");
            }
        }
        None => eprintln!(
            "feasible parameter set: nonempty, Chebyshev radius {radius:.4} (lifted, a lower bound)"
        ),
    }
}
