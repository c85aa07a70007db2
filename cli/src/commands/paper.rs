//! `empc paper -o DIR`: the whole reproduction of the paper's Sections 2.3
//! and 4, written to `DIR/REPORT.md` with the study JSON beside it. Timing
//! figures are only meaningful from a release build.

use std::path::PathBuf;
use std::process::ExitCode;

use crate::atomic;
use crate::commands::traffic::write_figures;
use crate::output::{bad_input, bounded, failed, CliError};
use crate::progress::Progress;
use clap::Args;
use empc::traffic::closed_loop::TrafficError;
use empc::traffic::network::TRAFFIC2D_NETWORK;
use empc::traffic::paper::{paper_report, PaperSettings};
use empc::traffic::Network;

/// Bounds of the flags (beyond them the report would not end in a day).
const MAX_SWEEP: usize = 1_000;
const MAX_CYCLES: usize = 100_000;

#[derive(Args)]
pub struct PaperArgs {
    /// Output directory (created when missing).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Seed of the random scenario's demand (any value; the same seed gives
    /// the same report).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Largest n_s of the sweep (the paper's Figure 2 uses 60; 1 to 1000).
    #[arg(long, default_value_t = 60, value_parser = bounded::<1, MAX_SWEEP>)]
    pub sweep: usize,
    /// Signal cycles of each closed-loop run (the paper's 100; 2 to 100000).
    #[arg(long, default_value_t = 100, value_parser = bounded::<2, MAX_CYCLES>)]
    pub cycles: usize,
}

pub fn run(args: PaperArgs) -> Result<ExitCode, CliError> {
    let toy = Network::toy();
    let net_2d = Network::from_toml_str(TRAFFIC2D_NETWORK).map_err(failed)?;
    let settings = PaperSettings {
        seed: args.seed,
        cycles: args.cycles,
        sweep_max: args.sweep,
        build: format!(
            "{} build, {} logical CPUs",
            if cfg!(debug_assertions) {
                "debug"
            } else {
                "release"
            },
            std::thread::available_parallelism().map_or(0, |n| n.get())
        ),
        ..PaperSettings::default()
    };
    let bar = Progress::new("paper", None);
    let out = paper_report(&toy, &net_2d, &settings, &mut |stage| {
        bar.message(stage.to_string())
    })
    .map_err(|e| match e {
        TrafficError::Problem(p) => bad_input(p),
        other => failed(other),
    })?;
    bar.finish();
    let mut figures = Vec::new();
    for (i, study) in out.studies.iter().enumerate() {
        let text = serde_json::to_string_pretty(study).map_err(failed)?;
        let path = args.output.join(format!("traffic-{}.json", study.scenario));
        atomic::write_bytes(&path, text)?;
        // The sweeps ran on the constant scenario (the first study).
        let sweeps = if i == 0 { &out.sweeps[..] } else { &[] };
        figures.extend(write_figures(&args.output, study, sweeps)?);
    }
    let mut markdown = out.markdown;
    markdown.push_str("\n## Figures\n\n");
    for f in &figures {
        markdown.push_str(&format!("![{f}]({f})\n\n"));
    }
    atomic::write_bytes(&args.output.join("REPORT.md"), &markdown)?;
    eprintln!("wrote {}", args.output.join("REPORT.md").display());
    Ok(ExitCode::SUCCESS)
}
