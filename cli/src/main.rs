//! `empc`: one subcommand per job. Errors go to stderr as one line plus
//! context; exit code 2 for bad input, 1 for failed checks, 0 otherwise.

mod atomic;
mod commands;
mod errors;
mod output;
mod progress;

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
    /// The main job on a built-in default: partition, OASS paths, real-time variant, verification.
    Demo(commands::demo::DemoArgs),
    /// Enumerate the critical regions of an mpQP and write the partition.
    Regions(commands::regions::RegionsArgs),
    /// Locate a parameter in a partition: region, active set, z and lambda.
    Locate(commands::locate::LocateArgs),
    /// Benchmarks (`empc bench regions DIR`, `empc bench locate FILE...`).
    Bench(commands::bench::BenchArgs),
    /// Solve QP(theta) through the Clarabel reference adapter.
    Solve(commands::solve::SolveArgs),
    /// Verify homotopy traces and partitions: KKT, Clarabel, transitions.
    Verify(commands::verify::VerifyArgs),
    /// Condense an MPC spec (TOML or JSON) into an mpqp-v1 file.
    Condense(commands::condense::CondenseArgs),
    /// Export the explicit law: C header (`export c`), partition with its search tree (`export tree`).
    Export(commands::export::ExportArgs),
    /// Write a built-in example (the paper's traffic2d) as an mpqp-v1 file.
    Example(commands::example::ExampleArgs),
    /// The traffic study: strategies in closed loop with the queue-level plant.
    Traffic(commands::traffic::TrafficArgs),
    /// The whole reproduction of the paper's Sections 2.3 and 4: DIR/REPORT.md.
    Paper(commands::paper::PaperArgs),
    /// Studies of the paper's formulation (`empc study formulations`).
    Study(commands::study::StudyArgs),
    /// Draw a partition (SVG or PNG) with OASS traces over it.
    Plot(commands::plot::PlotArgs),
    /// Write the interactive teaching page of a partition and OASS traces.
    Html(commands::html::HtmlArgs),
    /// Online active set strategy: one homotopy path, or a parameter sequence.
    Oass(commands::oass::OassArgs),
}

fn main() -> ExitCode {
    // `empc ... | head` must end quietly, not panic in println! on a closed pipe.
    sigpipe::reset();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Info(args) => commands::info::run(args),
        Command::Demo(args) => commands::demo::run(args),
        Command::Regions(args) => commands::regions::run(args),
        Command::Locate(args) => commands::locate::run(args),
        Command::Bench(args) => commands::bench::run(args),
        Command::Solve(args) => commands::solve::run(args),
        Command::Verify(args) => commands::verify::run(args),
        Command::Condense(args) => commands::condense::run(args),
        Command::Example(args) => commands::example::run(args),
        Command::Export(args) => commands::export::run(args),
        Command::Traffic(args) => commands::traffic::run(args),
        Command::Paper(args) => commands::paper::run(args),
        Command::Study(args) => commands::study::run(args),
        Command::Plot(args) => commands::plot::run(args),
        Command::Html(args) => commands::html::run(args),
        Command::Oass(args) => commands::oass::run(args),
    };
    match result {
        Ok(code) => code,
        Err(err) => err.report(),
    }
}
