//! `empc`: one subcommand per job. Errors go to stderr as one line plus
//! context; exit code 2 for bad input, 1 for failed checks, 0 otherwise.

mod commands;
mod output;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "empc",
    version,
    about = "Explicit-MPC region explorer and verification toolkit"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Describe an mpQP file: dimensions, conditioning, parameter sets.
    Info(commands::info::InfoArgs),
    /// Solve QP(theta) through the Clarabel reference adapter.
    Solve(commands::solve::SolveArgs),
    /// Verify homotopy traces and partitions: KKT, Clarabel, transitions.
    Verify(commands::verify::VerifyArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Info(args) => commands::info::run(args),
        Command::Solve(args) => commands::solve::run(args),
        Command::Verify(args) => commands::verify::run(args),
    };
    match result {
        Ok(code) => code,
        Err(err) => err.report(),
    }
}
