//! `empc regions FILE -o partition.json`: enumerate the critical regions of
//! an mpQP and write the partition (empc-partition-v1). FILE is an mpqp-v1
//! file, an MPC spec (TOML or JSON, condensed by `empc::mpc`), or the
//! built-in `traffic2d` (with `--horizon`, `--variant`, `--soft`).

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use clap::{Args, ValueEnum};
use empc::examples::{traffic2d, Traffic2dVariant};
use empc::mpc::{condense_with, MpcSpec};
use empc::{MpqpFile, Tolerances};
use empc_regions::{explore_file, Algorithm, ExploreOptions, Progress, RegionsError};
use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;

use crate::atomic;
use crate::errors;
use crate::output::{
    bad_input, bounded, failed, positive_finite, print_json, CliError, MAX_HORIZON, MAX_THREADS,
};

#[derive(Clone, Copy, ValueEnum)]
pub enum AlgorithmArg {
    Graph,
    Combinatorial,
}

#[derive(Args)]
pub struct RegionsArgs {
    /// An mpqp-v1 file, an MPC spec (.toml or .json), or `traffic2d`.
    pub file: PathBuf,
    /// `traffic2d` only: prediction horizon N (1 to 20).
    #[arg(long, default_value_t = 3, value_parser = bounded::<1, MAX_HORIZON>)]
    pub horizon: usize,
    /// `traffic2d` only: base, x0toN, P0 or eqcycle.
    #[arg(long, default_value = "base")]
    pub variant: String,
    /// `traffic2d` only: soft state constraints.
    #[arg(long)]
    pub soft: bool,
    /// Smallest Chebyshev radius of a full-dimensional region (overrides the
    /// tolerance `min_radius`).
    #[arg(long, value_parser = positive_finite)]
    pub min_radius: Option<f64>,
    /// Where to write the partition (empc-partition-v1 JSON).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Enumeration algorithm.
    #[arg(long, value_enum, default_value = "graph")]
    pub algorithm: AlgorithmArg,
    /// Worker threads (0 = one per core; at most 256).
    #[arg(long, default_value_t = 1, value_parser = bounded::<0, MAX_THREADS>)]
    pub threads: usize,
    /// Print only `{"regions", "seconds", "lps", "qps", "threads"}` on stdout.
    #[arg(long)]
    pub json: bool,
}

#[derive(Serialize)]
struct Summary {
    regions: usize,
    seconds: f64,
    lps: usize,
    qps: usize,
    threads: usize,
}

/// Reads FILE as an mpqp-v1 file, an MPC spec, or the built-in `traffic2d`.
pub fn load_problem(
    file: &std::path::Path,
    horizon: usize,
    variant: &str,
    soft: bool,
    tol: &Tolerances,
) -> Result<MpqpFile, CliError> {
    if file.as_os_str() == "traffic2d" {
        let variant: Traffic2dVariant = variant
            .parse()
            .map_err(|e: String| bad_input(anyhow::anyhow!("--variant: {e}")))?;
        if horizon == 0 {
            return Err(bad_input(anyhow::anyhow!("--horizon: must be at least 1")));
        }
        let spec = traffic2d(horizon, variant, soft);
        let qp = condense_with(&spec, tol).map_err(bad_input)?;
        return Ok(MpqpFile::new(
            spec.name.clone(),
            "built-in traffic2d (Zou, Lu and Li, Section 2.3)",
            qp,
        ));
    }
    let text = std::fs::read_to_string(file)
        .map_err(|e| bad_input(anyhow::anyhow!("{}: {e}", file.display())))?;
    // A file with a `format`, or JSON that does not parse (a truncated
    // problem), gets the mpqp-v1 reader's message, not the spec reader's.
    let is_mpqp = match empc::mpqp_file::parse_json_lenient(&text) {
        Ok(v) => v.get("format").is_some(),
        Err(_) => file.extension().is_none_or(|e| e != "toml"),
    };
    if is_mpqp {
        return errors::read_problem(file, tol);
    }
    let spec = MpcSpec::read(file).map_err(bad_input)?;
    let qp = condense_with(&spec, tol).map_err(bad_input)?;
    Ok(MpqpFile::new(
        spec.name.clone(),
        format!("condensed from {}", file.display()),
        qp,
    ))
}

pub fn run(args: RegionsArgs) -> Result<ExitCode, CliError> {
    if let Some(out) = &args.output {
        atomic::refuse_overwriting_inputs("-o", out, [args.file.as_path()])?;
    }
    let mut tol = Tolerances::default();
    if let Some(r) = args.min_radius {
        tol.min_radius = r;
        tol.validate()
            .map_err(|e| bad_input(anyhow::anyhow!("--min-radius: {e}")))?;
    }
    let file = load_problem(&args.file, args.horizon, &args.variant, args.soft, &tol)?;
    let options = ExploreOptions {
        algorithm: match args.algorithm {
            AlgorithmArg::Graph => Algorithm::Graph,
            AlgorithmArg::Combinatorial => Algorithm::Combinatorial,
        },
        threads: args.threads,
        tolerances: tol,
        ..ExploreOptions::default()
    };
    let bar = ProgressBar::new_spinner();
    bar.set_style(
        ProgressStyle::with_template("{spinner} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_spinner()),
    );
    bar.enable_steady_tick(Duration::from_millis(200));
    let bar_handle = bar.clone();
    let mut report = move |p: Progress| {
        bar_handle.set_message(format!(
            "{} regions, frontier {}, {:.2} s",
            p.regions, p.frontier, p.seconds
        ));
    };
    let result = explore_file(&file, &options, &mut report);
    bar.finish_and_clear();
    let partition = result.map_err(|e| match e {
        RegionsError::EmptyFeasibleSet => errors::empty_feasible_set(&args.file),
        RegionsError::Problem(_)
        | RegionsError::BadOption { .. }
        | RegionsError::TooManyCandidates { .. } => bad_input(e),
        other => failed(other),
    })?;
    if let Some(path) = &args.output {
        atomic::write_via_path(path, |tmp| partition.write(tmp))?;
    }
    let s = &partition.stats;
    if args.json {
        print_json(&Summary {
            regions: s.regions,
            seconds: s.seconds,
            lps: s.lps,
            qps: s.qps,
            threads: s.threads,
        })?;
    } else {
        println!(
            "{}: {} ({}), {:.4} s, {} LPs, {} QPs, {}",
            if file.name.is_empty() {
                "problem"
            } else {
                &file.name
            },
            errors::plural(s.regions, "region", "regions"),
            s.algorithm,
            s.seconds,
            s.lps,
            s.qps,
            errors::plural(s.threads, "thread", "threads")
        );
        println!(
            "facets crossed {}, by the facet-to-facet rule {}, duplicates merged {}, unresolved {}",
            s.facets_crossed, s.facet_to_facet, s.merged_duplicates, s.unresolved_facets
        );
        if let Some(truth) = file.truth.as_ref().and_then(|t| t.get("regions")) {
            println!("truth.regions in the file: {truth}");
        }
        if let Some(path) = &args.output {
            println!("partition written to {}", path.display());
        }
    }
    Ok(ExitCode::SUCCESS)
}
