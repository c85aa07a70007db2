//! `empc locate partition.json --theta a,b,..`: the region holding theta,
//! its active set, and the law's z and lambda there.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;
use empc_regions::Partition;
use serde::Serialize;

use crate::output::{bad_input, parse_vector, print_json, CliError, EXIT_CHECK_FAILED};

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
    active_set: Option<Vec<usize>>,
    z: Option<Vec<f64>>,
    lambda: Option<Vec<f64>>,
}

pub fn run(args: LocateArgs) -> Result<ExitCode, CliError> {
    let partition = Partition::read(&args.partition).map_err(bad_input)?;
    if let Some(warning) = partition.incomplete_warning() {
        eprintln!("{warning}");
    }
    let theta = parse_vector("--theta", &args.theta)?;
    let p = partition.problem.problem.p();
    if theta.len() != p {
        return Err(bad_input(anyhow::anyhow!(
            "--theta: {} entries, the partition's problem has p = {p} parameters",
            theta.len()
        )));
    }
    let found = partition.locate(&theta).map(|id| &partition.regions[id]);
    let located = Located {
        region: found.map(|r| r.id),
        active_set: found.map(|r| r.active_set.rows().to_vec()),
        z: found.map(|r| r.primal(&theta).iter().copied().collect()),
        lambda: found.map(|r| r.dual(&theta).iter().copied().collect()),
    };
    if args.json {
        print_json(&located)?;
    } else {
        match found {
            Some(r) => {
                println!("region     {}", r.id);
                println!("active set {}", r.active_set);
                println!("z          {:?}", located.z.as_deref().unwrap_or(&[]));
                println!("lambda     {:?}", located.lambda.as_deref().unwrap_or(&[]));
            }
            None => println!("theta lies in no region (outside the feasible parameter set)"),
        }
    }
    Ok(if found.is_some() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(EXIT_CHECK_FAILED)
    })
}
