//! `empc locate partition.json --theta a,b,..`: the region holding theta,
//! its active set, and the law's z and lambda there, by the partition's
//! search tree (built on the fly when the file has none; `empc export tree`
//! stores it).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;
use empc::Tolerances;
use serde::Serialize;

use crate::output::{format_numbers, parse_vector, print_json, CliError, EXIT_CHECK_FAILED};

#[derive(Args)]
pub struct LocateArgs {
    /// A partition file (empc-partition-v1).
    pub partition: PathBuf,
    /// The parameter, comma-separated.
    #[arg(long, allow_hyphen_values = true)]
    pub theta: String,
    /// Print a JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

#[derive(Serialize)]
struct Located {
    region: Option<usize>,
    /// False when theta lies outside the feasible parameter set.
    inside: bool,
    active_set: Option<Vec<usize>>,
    z: Option<Vec<f64>>,
    lambda: Option<Vec<f64>>,
}

pub fn run(args: LocateArgs) -> Result<ExitCode, CliError> {
    let tol = Tolerances::default();
    let mut partition = crate::errors::read_partition(&args.partition)?;
    let theta = parse_vector("--theta", &args.theta)?;
    crate::errors::check_theta_len("--theta", &theta, partition.problem.problem.p())?;
    if partition.tree.is_none() {
        partition.build_tree(&tol);
    }
    let found = partition.evaluate(&theta, &tol);
    let region = found.as_ref().map(|e| &partition.regions[e.region]);
    let located = Located {
        region: region.map(|r| r.id),
        inside: found.is_some(),
        active_set: region.map(|r| r.active_set.rows().to_vec()),
        z: found.as_ref().map(|e| e.z.iter().copied().collect()),
        lambda: found.as_ref().map(|e| e.lambda.iter().copied().collect()),
    };
    if args.json {
        print_json(&located)?;
    } else {
        match region {
            Some(r) => {
                println!("region     {}", r.id);
                println!("active set {}", r.active_set);
                println!(
                    "z          {}",
                    format_numbers(located.z.as_deref().unwrap_or(&[]))
                );
                println!(
                    "lambda     {}",
                    format_numbers(located.lambda.as_deref().unwrap_or(&[]))
                );
            }
            None => {
                println!("outside: theta lies in no region (outside the feasible parameter set)")
            }
        }
    }
    Ok(if found.is_some() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(EXIT_CHECK_FAILED)
    })
}
