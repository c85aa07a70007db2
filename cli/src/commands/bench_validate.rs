//! `empc bench validate`: what reading a problem with a large dense H costs.
//!
//! For each size n a seeded problem with `H = R'R / n + I` (cond about 5, see
//! `empc::generators::random_dense_data`) is written as mpqp-v1 JSON in
//! memory, then timed: parsing and validating the text (what every command
//! does first), validation alone (`Mpqp::new`: shapes, finiteness, symmetry,
//! the blocked Cholesky factorization), the condition estimate of `empc info`
//! (Lanczos on the stored factor), and with `--exact` the symmetric
//! eigensolver that `--exact-condition` runs.

use std::process::ExitCode;
use std::time::Instant;

use clap::Args;
use empc::generators::{random_dense_data, RandomMpqpSize};
use empc::mpqp_file::{matrix_value, vector_value};
use empc::{Mpqp, MpqpFile, Tolerances};
use serde::Serialize;
use serde_json::json;

use crate::output::{bad_input, bounded, failed, print_json, CliError};
use crate::progress::Progress;

#[derive(Args)]
pub struct BenchValidateArgs {
    /// Sizes n of H, comma-separated (each 1 to 5000).
    #[arg(long, value_delimiter = ',', default_values_t = [500, 1000, 2000, 3000],
          value_parser = bounded::<1, 5000>)]
    pub variables: Vec<usize>,
    /// Rows of G (0 to 1000).
    #[arg(long, default_value_t = 20, value_parser = bounded::<0, 1000>)]
    pub rows: usize,
    /// Parameters p (1 to 100).
    #[arg(long, default_value_t = 2, value_parser = bounded::<1, 100>)]
    pub parameters: usize,
    /// Seed of the problems.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Also time the exact condition number (a symmetric eigensolver: about
    /// a minute at n = 3000).
    #[arg(long)]
    pub exact: bool,
    /// Print the rows as JSON instead of a markdown table.
    #[arg(long)]
    pub json: bool,
}

#[derive(Serialize)]
struct Row {
    n: usize,
    json_megabytes: f64,
    read_seconds: f64,
    validate_seconds: f64,
    condition_estimate: f64,
    condition_estimate_seconds: f64,
    condition_exact: Option<f64>,
    condition_exact_seconds: Option<f64>,
}

pub fn run(args: BenchValidateArgs) -> Result<ExitCode, CliError> {
    if args.variables.is_empty() {
        return Err(bad_input(anyhow::anyhow!(
            "--variables: give at least one size"
        )));
    }
    let tol = Tolerances::default();
    let progress = Progress::new("bench validate", Some(args.variables.len() as u64));
    let mut rows = Vec::new();
    for &n in &args.variables {
        progress.message(format!("n = {n}"));
        let data = random_dense_data(RandomMpqpSize {
            variables: n,
            rows: args.rows,
            parameters: args.parameters,
            seed: args.seed,
        });
        let text = json!({
            "format": "mpqp-v1",
            "name": format!("dense-h-{n}"),
            "H": matrix_value(&data.h),
            "f": vector_value(&data.f),
            "F": matrix_value(&data.f_theta),
            "G": matrix_value(&data.g),
            "w": vector_value(&data.w),
            "S": matrix_value(&data.s_theta),
            "theta_A": matrix_value(&data.theta_a),
            "theta_b": vector_value(&data.theta_b),
        })
        .to_string();
        let clock = Instant::now();
        let file = MpqpFile::from_json_str(&text, &tol)
            .map_err(|e| failed(anyhow::anyhow!("n = {n}: {e}")))?;
        let read_seconds = clock.elapsed().as_secs_f64();
        drop(file);
        let clock = Instant::now();
        let qp = Mpqp::new(data, &tol).map_err(|e| failed(anyhow::anyhow!("n = {n}: {e}")))?;
        let validate_seconds = clock.elapsed().as_secs_f64();
        let clock = Instant::now();
        let (estimate, _) = qp.condition_number_estimate();
        let condition_estimate_seconds = clock.elapsed().as_secs_f64();
        let (condition_exact, condition_exact_seconds) = if args.exact {
            let clock = Instant::now();
            let exact = qp.condition_number();
            (Some(exact), Some(clock.elapsed().as_secs_f64()))
        } else {
            (None, None)
        };
        rows.push(Row {
            n,
            json_megabytes: text.len() as f64 / 1e6,
            read_seconds,
            validate_seconds,
            condition_estimate: estimate,
            condition_estimate_seconds,
            condition_exact,
            condition_exact_seconds,
        });
        progress.inc(1);
    }
    progress.finish();
    if args.json {
        print_json(&rows)?;
        return Ok(ExitCode::SUCCESS);
    }
    println!("| n | JSON MB | parse + validate s | validate s | cond estimate | estimate s | cond exact | exact s |");
    println!("|---|---|---|---|---|---|---|---|");
    let or_dash = |v: Option<f64>, digits: usize| v.map_or("-".into(), |v| format!("{v:.digits$}"));
    for r in &rows {
        println!(
            "| {} | {:.0} | {:.2} | {:.3} | {:.4} | {:.3} | {} | {} |",
            r.n,
            r.json_megabytes,
            r.read_seconds,
            r.validate_seconds,
            r.condition_estimate,
            r.condition_estimate_seconds,
            or_dash(r.condition_exact, 4),
            or_dash(r.condition_exact_seconds, 2),
        );
    }
    Ok(ExitCode::SUCCESS)
}
