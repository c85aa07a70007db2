//! `empc bench regions DIR` (and `empc bench verify`, in bench_verify.rs): times the region enumeration on every mpqp-v1
//! file of a directory and compares with the reference seconds recorded in
//! each file (`truth.ppopt_fastest_seconds`, PPOPT's fastest correct run).
//! Prints per problem: regions (and the file's consensus count), median wall
//! seconds over `--repeat` runs, regions per second, the speed-up over the
//! reference, and the cost of one point location by the adjacency walk and
//! by the linear scan. With `--ppopt PYTHON` it also runs PPOPT itself on
//! each file in the same run (ppopt_run.py, the call that made the files'
//! references), so that the speed-up is measured on one machine: the
//! recorded references come from another, faster one.

use std::io::Read as _;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode, Stdio};
use std::time::{Duration, Instant};

use clap::{Args, Subcommand};
use empc::Tolerances;
use empc_regions::{explore_file, ExploreOptions, Partition};
use nalgebra::DVector;
use serde::Serialize;

use crate::errors;
use crate::output::{bad_input, bounded, failed, print_json, CliError, MAX_THREADS};
use crate::progress::Progress;

#[derive(Args)]
pub struct BenchArgs {
    #[command(subcommand)]
    pub target: BenchTarget,
}

#[derive(Subcommand)]
pub enum BenchTarget {
    /// Region enumeration on every mpqp-v1 file of a directory.
    Regions(BenchRegionsArgs),
    /// Point location: search tree, adjacency walk and linear scan.
    Locate(super::bench_locate::BenchLocateArgs),
    /// `verify --certify` on mpqp-v1 files: seconds, claims, exact
    /// certificates; `--compare` times both LP backends on the judge's LPs.
    Verify(crate::commands::bench_verify::BenchVerifyArgs),
    /// Reading a problem with a large dense H: parsing, validation (the
    /// Cholesky factorization) and the condition estimate, at sizes n.
    Validate(super::bench_validate::BenchValidateArgs),
}

#[derive(Args)]
pub struct BenchRegionsArgs {
    /// A directory of mpqp-v1 files (the shared problems).
    pub dir: PathBuf,
    /// Worker threads of the exploration (0 = one per core; at most 256).
    #[arg(long, default_value_t = 1, value_parser = bounded::<0, MAX_THREADS>)]
    pub threads: usize,
    /// Runs per problem; the median is reported (1 to 1000).
    #[arg(long, default_value_t = 5, value_parser = bounded::<1, 1000>)]
    pub repeat: usize,
    /// Print the rows as JSON instead of a markdown table.
    #[arg(long)]
    pub json: bool,
    /// A Python interpreter with PPOPT, numpy and gurobipy (as in the
    /// anchors' README): runs PPOPT once per file in this same run, with
    /// the file's fastest algorithm (`truth.ppopt_fastest`) unless
    /// `--ppopt-algorithm` names one.
    #[arg(long, value_name = "PYTHON")]
    pub ppopt: Option<PathBuf>,
    /// PPOPT's algorithm for every file (e.g. graph, combinatorial_graph,
    /// geometric).
    #[arg(long, requires = "ppopt")]
    pub ppopt_algorithm: Option<String>,
    /// Seconds after which a PPOPT run is stopped and reported as a timeout.
    #[arg(long, default_value_t = 300, requires = "ppopt", value_parser = bounded::<1, 86400>)]
    pub ppopt_timeout: usize,
}

/// PPOPT's run on one file in the same benchmark.
#[derive(Serialize)]
struct PpoptRun {
    algorithm: String,
    /// Regions PPOPT returned (it may return a region more than once).
    regions: Option<u64>,
    seconds: Option<f64>,
    /// Our median's speed-up over this run.
    speedup: Option<f64>,
    /// "ok", "timeout" or the failure's last line.
    status: String,
}

#[derive(Serialize)]
struct Row {
    problem: String,
    regions: usize,
    truth: Option<u64>,
    seconds: f64,
    regions_per_second: f64,
    reference_seconds: Option<f64>,
    speedup: Option<f64>,
    lps: usize,
    qps: usize,
    threads: usize,
    locate_walk_us: f64,
    locate_linear_us: f64,
    /// Peak resident set of the last run (the whole process: the problem,
    /// the partition, the exploration's state), where the OS reports it.
    peak_rss_kb: Option<u64>,
    kb_per_region: Option<f64>,
    /// What the exploration adds: the peak over the resident set before
    /// it started, per region (the process's own size left out).
    explore_kb_per_region: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    ppopt_here: Option<PpoptRun>,
}

/// Resets the kernel's peak-resident-set mark of this process (Linux:
/// "5" into /proc/self/clear_refs); false where that is not available.
fn reset_peak_rss() -> bool {
    std::fs::write("/proc/self/clear_refs", "5").is_ok()
}

/// The peak resident set since the last reset, in KB (Linux: `VmHWM` of
/// /proc/self/status).
fn read_peak_rss_kb() -> Option<u64> {
    read_status_kb("VmHWM:")
}

/// The resident set now, in KB (`VmRSS`).
fn read_rss_kb() -> Option<u64> {
    read_status_kb("VmRSS:")
}

fn read_status_kb(key: &str) -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with(key))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

pub fn run(args: BenchArgs) -> Result<ExitCode, CliError> {
    match args.target {
        BenchTarget::Regions(a) => regions(a),
        BenchTarget::Locate(a) => super::bench_locate::run(a),
        BenchTarget::Verify(a) => crate::commands::bench_verify::run(a),
        BenchTarget::Validate(a) => super::bench_validate::run(a),
    }
}

fn regions(args: BenchRegionsArgs) -> Result<ExitCode, CliError> {
    if args.repeat == 0 {
        return Err(bad_input(anyhow::anyhow!("--repeat: must be at least 1")));
    }
    let tol = Tolerances::default();
    let mut files: Vec<PathBuf> = std::fs::read_dir(&args.dir)
        .map_err(|e| bad_input(anyhow::anyhow!("{}: {e}", args.dir.display())))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    files.sort();
    let options = ExploreOptions {
        threads: args.threads,
        tolerances: tol,
        ..ExploreOptions::default()
    };
    let mut rows = Vec::new();
    let progress = Progress::new("bench regions", Some(files.len() as u64));
    for path in &files {
        progress.message(path.display().to_string());
        let file = errors::read_problem(path, &tol)?;
        let mut seconds = Vec::with_capacity(args.repeat);
        let mut last = None;
        let mut peak_rss_kb = None;
        let mut before_kb = None;
        for run in 0..args.repeat {
            // The previous run's partition goes first, so that the last
            // run's peak resident set is its own.
            drop(last.take());
            let measure_memory = run + 1 == args.repeat && reset_peak_rss();
            if measure_memory {
                before_kb = read_rss_kb();
            }
            let partition = explore_file(&file, &options, &mut |_| {})
                .map_err(|e| failed(anyhow::anyhow!("{}: {e}", file.name)))?;
            if measure_memory {
                peak_rss_kb = read_peak_rss_kb();
            }
            seconds.push(partition.stats.seconds);
            last = Some(partition);
        }
        let partition = last.expect("repeat >= 1");
        seconds.sort_by(f64::total_cmp);
        let median = seconds[seconds.len() / 2];
        let truth = file.truth.as_ref();
        let reference_seconds = truth
            .and_then(|t| t.get("ppopt_fastest_seconds"))
            .and_then(|v| v.as_f64());
        let (walk, linear) = locate_cost(&partition);
        let ppopt_here = args.ppopt.as_deref().map(|python| {
            let algorithm = args.ppopt_algorithm.clone().unwrap_or_else(|| {
                truth
                    .and_then(|t| t.get("ppopt_fastest"))
                    .and_then(|v| v.as_str())
                    .unwrap_or("combinatorial_graph")
                    .to_string()
            });
            progress.message(format!("{}: PPOPT {algorithm}", path.display()));
            let mut run = run_ppopt(python, path, &algorithm, args.ppopt_timeout);
            run.speedup = run.seconds.map(|s| s / median);
            run
        });
        rows.push(Row {
            problem: file.name.clone(),
            regions: partition.regions.len(),
            truth: truth
                .and_then(|t| t.get("regions"))
                .and_then(|v| v.as_u64()),
            seconds: median,
            regions_per_second: partition.regions.len() as f64 / median,
            reference_seconds,
            speedup: reference_seconds.map(|r| r / median),
            lps: partition.stats.lps,
            qps: partition.stats.qps,
            threads: partition.stats.threads,
            locate_walk_us: walk,
            locate_linear_us: linear,
            peak_rss_kb,
            kb_per_region: peak_rss_kb.map(|kb| kb as f64 / partition.regions.len().max(1) as f64),
            explore_kb_per_region: peak_rss_kb.zip(before_kb).map(|(peak, before)| {
                peak.saturating_sub(before) as f64 / partition.regions.len().max(1) as f64
            }),
            ppopt_here,
        });
        progress.inc(1);
    }
    progress.finish();
    if args.json {
        print_json(&rows)?;
        return Ok(ExitCode::SUCCESS);
    }
    println!("| problem | regions | truth | seconds | regions/s | PPOPT fastest s | speed-up | LPs | QPs | threads | locate walk us | locate scan us | peak RSS KB | KB/region | explore KB/region |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for r in &rows {
        println!(
            "| {} | {} | {} | {:.5} | {:.0} | {} | {} | {} | {} | {} | {:.2} | {:.2} | {} | {} | {} |",
            r.problem,
            r.regions,
            r.truth.map_or("-".into(), |t| t.to_string()),
            r.seconds,
            r.regions_per_second,
            r.reference_seconds
                .map_or("-".into(), |s| format!("{s:.4}")),
            r.speedup.map_or("-".into(), |s| format!("{s:.0}x")),
            r.lps,
            r.qps,
            r.threads,
            r.locate_walk_us,
            r.locate_linear_us,
            r.peak_rss_kb.map_or("-".into(), |kb| kb.to_string()),
            r.kb_per_region.map_or("-".into(), |kb| format!("{kb:.2}")),
            r.explore_kb_per_region
                .map_or("-".into(), |kb| format!("{kb:.2}"))
        );
    }
    if args.ppopt.is_some() {
        println!();
        println!("PPOPT in this run (one run per file):");
        println!();
        println!(
            "| problem | algorithm | PPOPT regions | PPOPT s | our median s | speed-up | status |"
        );
        println!("|---|---|---|---|---|---|---|");
        for r in &rows {
            let Some(run) = &r.ppopt_here else { continue };
            println!(
                "| {} | {} | {} | {} | {:.5} | {} | {} |",
                r.problem,
                run.algorithm,
                run.regions.map_or("-".into(), |n| n.to_string()),
                run.seconds.map_or("-".into(), |s| format!("{s:.4}")),
                r.seconds,
                run.speedup.map_or("-".into(), |s| format!("{s:.0}x")),
                run.status
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// The PPOPT runner, passed to the interpreter with `-c`.
const PPOPT_RUNNER: &str = include_str!("ppopt_run.py");

/// Runs PPOPT on one file, stopping it after `timeout` seconds. A failure
/// is a row's status, not the benchmark's: the anchor is optional.
fn run_ppopt(python: &Path, file: &Path, algorithm: &str, timeout: usize) -> PpoptRun {
    let mut run = PpoptRun {
        algorithm: algorithm.to_string(),
        regions: None,
        seconds: None,
        speedup: None,
        status: String::new(),
    };
    let child = Command::new(python)
        .arg("-c")
        .arg(PPOPT_RUNNER)
        .arg(file)
        .arg(algorithm)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn();
    let mut child = match child {
        Ok(c) => c,
        Err(e) => {
            run.status = format!("cannot start {}: {e}", python.display());
            return run;
        }
    };
    // Drained by threads, so that a chatty run cannot fill a pipe and stall.
    let drain = |pipe: Option<Box<dyn std::io::Read + Send>>| {
        std::thread::spawn(move || {
            let mut text = Vec::new();
            if let Some(mut pipe) = pipe {
                let _ = pipe.read_to_end(&mut text);
            }
            text
        })
    };
    let out = drain(child.stdout.take().map(|p| Box::new(p) as _));
    let err = drain(child.stderr.take().map(|p| Box::new(p) as _));
    let deadline = Instant::now() + Duration::from_secs(timeout as u64);
    let status = loop {
        match child.try_wait() {
            Ok(Some(status)) => break status,
            Ok(None) if Instant::now() >= deadline => {
                let _ = child.kill();
                let _ = child.wait();
                run.status = format!("timeout ({timeout} s)");
                return run;
            }
            Ok(None) => std::thread::sleep(Duration::from_millis(20)),
            Err(e) => {
                run.status = format!("wait failed: {e}");
                return run;
            }
        }
    };
    let output = std::process::Output {
        status,
        stdout: out.join().unwrap_or_default(),
        stderr: err.join().unwrap_or_default(),
    };
    let stdout = String::from_utf8_lossy(&output.stdout);
    let parsed = stdout
        .lines()
        .rev()
        .find_map(|l| serde_json::from_str::<serde_json::Value>(l).ok());
    match parsed {
        Some(v) if output.status.success() => {
            run.regions = v.get("regions").and_then(|x| x.as_u64());
            run.seconds = v.get("seconds").and_then(|x| x.as_f64());
            run.status = "ok".into();
        }
        _ => {
            let stderr = String::from_utf8_lossy(&output.stderr);
            let last = stderr.lines().rev().find(|l| !l.trim().is_empty());
            run.status = format!(
                "failed ({}): {}",
                output.status,
                last.unwrap_or("no message")
                    .chars()
                    .take(160)
                    .collect::<String>()
            );
        }
    }
    run
}

/// Microseconds per query of `locate` and `locate_linear`, over queries at
/// points between consecutive regions' Chebyshev centers (deterministic).
fn locate_cost(partition: &Partition) -> (f64, f64) {
    let n = partition.regions.len();
    if n == 0 {
        return (0.0, 0.0);
    }
    // At least 200 queries, at most 2,000 (the scan is O(regions) each).
    let queries: Vec<DVector<f64>> = (0..n.clamp(200, 2_000))
        .map(|i| {
            let a = &partition.regions[i % n].chebyshev_center;
            let b = &partition.regions[(i * 7 + 3) % n].chebyshev_center;
            a * 0.7 + b * 0.3
        })
        .collect();
    let time = |f: &dyn Fn(&DVector<f64>) -> Option<usize>| {
        let start = Instant::now();
        let mut found = 0usize;
        for q in &queries {
            found += f(q).is_some() as usize;
        }
        std::hint::black_box(found);
        start.elapsed().as_secs_f64() * 1e6 / queries.len() as f64
    };
    let tol = Tolerances::default();
    let walk = time(&|q| partition.locate(q, &tol));
    let linear = time(&|q| partition.locate_linear(q, &tol));
    (walk, linear)
}
