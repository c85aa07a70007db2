//! `empc paper -o DIR`: the whole reproduction of the paper's Sections 2.3
//! and 4, written to `DIR/REPORT.md` with the study JSON beside it. Timing
//! figures are only meaningful from a release build.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;
use empc::traffic::closed_loop::TrafficError;
use empc::traffic::network::TRAFFIC2D_NETWORK;
use empc::traffic::paper::{paper_report, PaperSettings};
use empc::traffic::Network;
use indicatif::ProgressBar;

use crate::commands::traffic::write_figures;
use crate::output::{bad_input, failed, CliError};

#[derive(Args)]
pub struct PaperArgs {
    /// Output directory.
    #[arg(short, long)]
    pub output: PathBuf,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Largest n_s of the sweep.
    #[arg(long, default_value_t = 60)]
    pub sweep: usize,
    #[arg(long, default_value_t = 100)]
    pub cycles: usize,
}

pub fn run(args: PaperArgs) -> Result<ExitCode, CliError> {
    if args.cycles < 2 || args.sweep == 0 {
        return Err(bad_input(anyhow::anyhow!(
            "--cycles must be at least 2 and --sweep at least 1"
        )));
    }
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
    let bar = ProgressBar::new_spinner();
    let out = paper_report(&toy, &net_2d, &settings, &mut |stage| {
        bar.set_message(stage.to_string())
    })
    .map_err(|e| match e {
        TrafficError::Problem(p) => bad_input(p),
        other => failed(other),
    })?;
    bar.finish_and_clear();
    std::fs::create_dir_all(&args.output)
        .map_err(|e| failed(anyhow::anyhow!("{}: {e}", args.output.display())))?;
    let mut figures = Vec::new();
    for (i, study) in out.studies.iter().enumerate() {
        let text = serde_json::to_string_pretty(study).map_err(failed)?;
        let path = args.output.join(format!("traffic-{}.json", study.scenario));
        std::fs::write(path, text).map_err(failed)?;
        // The sweeps ran on the constant scenario (the first study).
        let sweeps = if i == 0 { &out.sweeps[..] } else { &[] };
        figures.extend(write_figures(&args.output, study, sweeps)?);
    }
    let mut markdown = out.markdown;
    markdown.push_str("\n## Figures\n\n");
    for f in &figures {
        markdown.push_str(&format!("![{f}]({f})\n\n"));
    }
    std::fs::write(args.output.join("REPORT.md"), &markdown).map_err(failed)?;
    eprintln!("wrote {}", args.output.join("REPORT.md").display());
    Ok(ExitCode::SUCCESS)
}
