//! `empc regions FILE -o partition.json`: enumerate the critical regions of
//! an mpQP and write the partition (empc-partition-v1). FILE is an mpqp-v1
//! file, an MPC spec (TOML or JSON, condensed by `empc::mpc`), or the
//! built-in `traffic2d` (with `--horizon`, `--variant`, `--soft`).

use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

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
    /// tolerance `min_radius`), in the explorer's scaled parameters: each
    /// coordinate of a parameter box narrower than about 128 is scaled up
    /// to that half-width.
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
    /// Print only `{"regions", "seconds", "lps", "qps", "threads", "unresolved", "complete"}` on stdout.
    #[arg(long)]
    pub json: bool,
    /// Write the partition even when facets stay unresolved (the file then
    /// records `incomplete`, and every reader warns); exit 0 instead of 1.
    #[arg(long)]
    pub allow_incomplete: bool,
}

#[derive(Serialize)]
struct Summary {
    regions: usize,
    seconds: f64,
    lps: usize,
    qps: usize,
    threads: usize,
    /// Facets left unresolved (0 for a complete partition).
    unresolved: usize,
    complete: bool,
}

/// Progress on stderr from before validation to the end: an indicatif
/// spinner on a terminal, otherwise one line every few seconds (from a
/// thread, so that long layers still report).
struct ProgressReport {
    bar: Option<ProgressBar>,
    latest: Arc<Mutex<Option<Progress>>>,
    stop: Arc<AtomicBool>,
    printer: Option<std::thread::JoinHandle<()>>,
}

impl ProgressReport {
    fn start() -> Self {
        let latest = Arc::new(Mutex::new(None));
        let stop = Arc::new(AtomicBool::new(false));
        if std::io::stderr().is_terminal() {
            let bar = ProgressBar::new_spinner();
            bar.set_style(
                ProgressStyle::with_template("{spinner} {msg}")
                    .unwrap_or_else(|_| ProgressStyle::default_spinner()),
            );
            bar.set_message("reading and validating the problem");
            bar.enable_steady_tick(Duration::from_millis(200));
            return Self {
                bar: Some(bar),
                latest,
                stop,
                printer: None,
            };
        }
        let (shared, flag) = (latest.clone(), stop.clone());
        let interval = crate::progress::line_interval();
        let printer = std::thread::spawn(move || {
            let started = Instant::now();
            let mut last_print = Instant::now();
            while !flag.load(Ordering::Relaxed) {
                std::thread::sleep(Duration::from_millis(100));
                if last_print.elapsed() < interval {
                    continue;
                }
                last_print = Instant::now();
                let line = match *shared.lock().unwrap_or_else(|e| e.into_inner()) {
                    Some(p) => progress_text(&p),
                    None => format!(
                        "reading, validating, first region ({:.0} s)",
                        started.elapsed().as_secs_f64()
                    ),
                };
                eprintln!("empc regions: {line}");
            }
        });
        Self {
            bar: None,
            latest,
            stop,
            printer: Some(printer),
        }
    }

    fn update(&self, p: Progress) {
        if let Some(bar) = &self.bar {
            bar.set_message(progress_text(&p));
        }
        *self.latest.lock().unwrap_or_else(|e| e.into_inner()) = Some(p);
    }

    fn finish(mut self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
        self.stop.store(true, Ordering::Relaxed);
        if let Some(handle) = self.printer.take() {
            let _ = handle.join();
        }
    }
}

fn progress_text(p: &Progress) -> String {
    let rate = if p.seconds > 0.0 {
        p.regions as f64 / p.seconds
    } else {
        0.0
    };
    format!(
        "{} regions, frontier {}, {:.1} s, {:.0} regions/s",
        p.regions, p.frontier, p.seconds, rate
    )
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
    let progress = ProgressReport::start();
    let loaded = load_problem(&args.file, args.horizon, &args.variant, args.soft, &tol);
    let file = match loaded {
        Ok(file) => file,
        Err(e) => {
            progress.finish();
            return Err(e);
        }
    };
    let options = ExploreOptions {
        algorithm: match args.algorithm {
            AlgorithmArg::Graph => Algorithm::Graph,
            AlgorithmArg::Combinatorial => Algorithm::Combinatorial,
        },
        threads: args.threads,
        tolerances: tol,
        ..ExploreOptions::default()
    };
    let result = {
        let mut report = |p: Progress| progress.update(p);
        explore_file(&file, &options, &mut report)
    };
    progress.finish();
    let partition = result.map_err(|e| match e {
        RegionsError::EmptyFeasibleSet => errors::empty_feasible_set(&args.file),
        RegionsError::Problem(_)
        | RegionsError::BadOption { .. }
        | RegionsError::Inaccurate { .. }
        | RegionsError::TooManyCandidates { .. } => bad_input(e),
        other => failed(other),
    })?;
    if let Some(inc) = &partition.incomplete {
        if !args.allow_incomplete {
            return Err(failed(anyhow::anyhow!(
                "the partition is incomplete: {}; regions beyond them may be missing \
                 (no file written; --allow-incomplete writes it, marked incomplete)",
                inc.summary()
            )));
        }
    }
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
            unresolved: s.unresolved_facets,
            complete: partition.incomplete.is_none(),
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
            "facets crossed {}, by the facet-to-facet rule {}, by a room probe {}, duplicates merged {}, unresolved {}",
            s.facets_crossed, s.facet_to_facet, s.by_room_probe, s.merged_duplicates, s.unresolved_facets
        );
        if let Some(truth) = file.truth.as_ref().and_then(|t| t.get("regions")) {
            println!("truth.regions in the file: {truth}");
        }
        if let Some(path) = &args.output {
            println!("partition written to {}", path.display());
        }
    }
    if let Some(warning) = partition.incomplete_warning() {
        eprintln!("{warning}");
    }
    Ok(ExitCode::SUCCESS)
}
