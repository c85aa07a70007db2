//! `empc solve FILE --theta a,b,..`: one QP(theta) through the Clarabel
//! reference adapter of `empc-verify` (its module docs give the active-set
//! rule). Prints z, lambda (one per row of G), the active and weakly active
//! rows and the objective. An infeasible QP(theta) is bad input (exit 2, said
//! plainly: theta lies outside the feasible parameter set); an inconclusive
//! Clarabel status is a failed solve (exit 1).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;
use empc::Tolerances;
use empc_verify::{ReferenceOutcome, ReferenceSolver};
use serde::Serialize;

use crate::output::{
    bad_input, failed, format_number, format_numbers, parse_vector, print_json, CliError,
    EXIT_BAD_INPUT, EXIT_CHECK_FAILED,
};

#[derive(Args)]
pub struct SolveArgs {
    /// An mpqp-v1 file (problem or sequence).
    pub file: PathBuf,
    /// The parameter, comma-separated (p entries).
    #[arg(long, allow_hyphen_values = true)]
    pub theta: String,
    /// Print a JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// Print lambda for every row of G (by default only the active rows').
    #[arg(long)]
    pub all: bool,
}

#[derive(Serialize)]
struct SolveOutput<'a> {
    problem: &'a str,
    theta: Vec<f64>,
    in_parameter_set: bool,
    #[serde(flatten)]
    outcome: &'a ReferenceOutcome,
}

pub fn run(args: SolveArgs) -> Result<ExitCode, CliError> {
    let tol = Tolerances::default();
    let file = crate::errors::read_problem(&args.file, &tol)?;
    let qp = &file.problem;
    let theta = parse_vector("--theta", &args.theta)?;
    crate::errors::check_theta_len("--theta", &theta, qp.p())?;
    qp.check_theta(&theta).map_err(bad_input)?;
    let mut solver = ReferenceSolver::new(qp, &tol).map_err(failed)?;
    let outcome = solver.solve(&theta).map_err(failed)?;
    let in_parameter_set = qp.in_parameter_set(&theta, &tol);
    let code = match outcome {
        ReferenceOutcome::Solved(_) => ExitCode::SUCCESS,
        ReferenceOutcome::Infeasible { .. } => ExitCode::from(EXIT_BAD_INPUT),
        ReferenceOutcome::Inconclusive { .. } => ExitCode::from(EXIT_CHECK_FAILED),
    };
    if args.json {
        print_json(&SolveOutput {
            problem: &file.name,
            theta: theta.iter().copied().collect(),
            in_parameter_set,
            outcome: &outcome,
        })?;
        return Ok(code);
    }
    if !in_parameter_set {
        eprintln!("warning: theta lies outside the parameter set theta_A theta <= theta_b");
    }
    match &outcome {
        ReferenceOutcome::Solved(s) => {
            println!(
                "status        solved (Clarabel, {} iterations{})",
                s.iterations,
                if s.polished { ", polished" } else { "" }
            );
            println!("objective     {}", format_number(s.objective));
            println!("z             {}", format_numbers(s.z.iter()));
            if args.all {
                println!("lambda        {}", format_numbers(s.lambda_full.iter()));
            } else {
                let active: Vec<String> = s
                    .active_set
                    .rows()
                    .iter()
                    .map(|&i| format!("{i}: {}", format_number(s.lambda_full[i])))
                    .collect();
                println!(
                    "lambda        {{{}}} (active rows; --all for all {} rows)",
                    active.join(", "),
                    s.lambda_full.len()
                );
            }
            println!("active set    {}", s.active_set);
            if !s.weakly_active.is_empty() {
                println!(
                    "weakly active {} (on their bound with a negligible multiplier)",
                    s.weakly_active
                );
            }
        }
        ReferenceOutcome::Infeasible { status } => {
            eprintln!("error: QP(theta) is infeasible (theta is outside the feasible parameter set): {status}");
        }
        ReferenceOutcome::Inconclusive { status } => {
            eprintln!("error: the reference solver could not decide QP(theta): {status}");
        }
    }
    Ok(code)
}
