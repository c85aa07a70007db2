//! `empc bench locate FILE...`: the cost of one point location by the
//! search tree, the adjacency walk and the linear scan, in the same run, on
//! the same seeded random feasible theta.
//!
//! Each FILE is a partition (empc-partition-v1) or an mpQP (mpqp-v1, explored
//! first). Theta is drawn uniformly from the bounding box of the parameter
//! set (of the regions' Chebyshev balls when that set is unbounded) and kept
//! when the scan finds a region (rejection sampling). Queries are timed in
//! batches of `BATCH`; the figure is the median over batches of the time per
//! query. The scan runs on the first `--scan-samples` queries only. Every
//! query's law is compared between the three methods; a disagreement beyond
//! `Tolerances::agreement` makes the exit code 1.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use clap::Args;
use empc::{MpqpFile, Tolerances};
use empc_regions::lp::{self, LpOutcome};
use empc_regions::{explore_file, ExploreOptions, Partition};
use nalgebra::DVector;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::output::{bad_input, failed, print_json, CliError, EXIT_CHECK_FAILED};

/// Queries timed together (the clock's resolution is far above one query).
const BATCH: usize = 64;

#[derive(Args)]
pub struct BenchLocateArgs {
    /// Partition files (empc-partition-v1) or mpQP files (mpqp-v1).
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Random feasible theta per file.
    #[arg(long, default_value_t = 10_000)]
    pub samples: usize,
    /// Of those, how many the linear scan times.
    #[arg(long, default_value_t = 1_000)]
    pub scan_samples: usize,
    /// Passes over the queries; the median is over all batches of all passes.
    #[arg(long, default_value_t = 5)]
    pub repeat: usize,
    /// Seed of the theta sampler.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Print the rows as JSON instead of a markdown table.
    #[arg(long)]
    pub json: bool,
}

#[derive(Serialize)]
struct Row {
    partition: String,
    regions: usize,
    parameters: usize,
    samples: usize,
    tree_depth: usize,
    tree_nodes: usize,
    worst_case_comparisons: usize,
    tree_build_seconds: f64,
    tree_ns: f64,
    walk_ns: f64,
    scan_ns: f64,
    /// Queries whose law differs between the methods.
    mismatches: usize,
}

pub fn run(args: BenchLocateArgs) -> Result<ExitCode, CliError> {
    if args.samples == 0 || args.repeat == 0 {
        return Err(bad_input(anyhow::anyhow!(
            "--samples and --repeat: must be at least 1"
        )));
    }
    let tol = Tolerances::default();
    let mut rows = Vec::new();
    for path in &args.files {
        let mut partition = read_or_explore(path, &tol)?;
        if partition.tree.is_none() {
            partition.build_tree(&tol);
        }
        rows.push(measure(path, &partition, &args, &tol)?);
    }
    let mismatches: usize = rows.iter().map(|r| r.mismatches).sum();
    if args.json {
        print_json(&rows)?;
    } else {
        println!("| partition | regions | p | samples | tree depth | tree nodes | worst-case comparisons | tree build s | tree ns | walk ns | scan ns | mismatches |");
        println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
        for r in &rows {
            println!(
                "| {} | {} | {} | {} | {} | {} | {} | {:.3} | {:.0} | {:.0} | {:.0} | {} |",
                r.partition,
                r.regions,
                r.parameters,
                r.samples,
                r.tree_depth,
                r.tree_nodes,
                r.worst_case_comparisons,
                r.tree_build_seconds,
                r.tree_ns,
                r.walk_ns,
                r.scan_ns,
                r.mismatches
            );
        }
    }
    Ok(if mismatches == 0 {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(EXIT_CHECK_FAILED)
    })
}

fn read_or_explore(path: &Path, tol: &Tolerances) -> Result<Partition, CliError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| bad_input(anyhow::anyhow!("{}: {e}", path.display())))?;
    if text.contains(empc_regions::PARTITION_FORMAT) {
        return Partition::from_json(&text, tol)
            .map_err(|e| bad_input(anyhow::anyhow!("{}: {e}", path.display())));
    }
    let file = MpqpFile::read(path, tol)
        .map_err(|e| bad_input(anyhow::anyhow!("{}: {e}", path.display())))?;
    let options = ExploreOptions {
        tolerances: *tol,
        ..ExploreOptions::default()
    };
    explore_file(&file, &options, &mut |_| {})
        .map_err(|e| failed(anyhow::anyhow!("{}: {e}", file.name)))
}

/// The bounding box of the parameter set by 2p LPs, or of the regions'
/// Chebyshev balls where that set is unbounded.
fn sampling_box(partition: &Partition, tol: &Tolerances) -> (Vec<f64>, Vec<f64>) {
    let qp = &partition.problem.problem;
    let p = qp.p();
    let (a, b) = (qp.theta_a(), qp.theta_b());
    let (mut lo, mut hi) = partition.ball_box();
    let norms: Vec<f64> = (0..a.nrows())
        .map(|i| a.row(i).norm().max(f64::MIN_POSITIVE))
        .collect();
    for j in 0..p {
        for sign in [1.0, -1.0] {
            let mut c = vec![0.0; p];
            c[j] = sign;
            let outcome = lp::minimize_with(
                &c,
                a.nrows(),
                |i, k| a[(i, k)] / norms[i],
                |i| b[i] / norms[i],
                tol.lp_feasibility,
            );
            if let LpOutcome::Optimal { value, .. } = outcome {
                if sign > 0.0 {
                    lo[j] = value;
                } else {
                    hi[j] = -value;
                }
            }
        }
    }
    (lo, hi)
}

fn measure(
    path: &Path,
    partition: &Partition,
    args: &BenchLocateArgs,
    tol: &Tolerances,
) -> Result<Row, CliError> {
    let p = partition.problem.problem.p();
    let tree = partition.tree.as_ref().expect("built by the caller");
    // 1. Seeded feasible queries, by rejection against the scan.
    let (lo, hi) = sampling_box(partition, tol);
    let mut rng = ChaCha8Rng::seed_from_u64(args.seed);
    let mut queries: Vec<DVector<f64>> = Vec::with_capacity(args.samples);
    let mut expected: Vec<usize> = Vec::with_capacity(args.samples);
    let budget = args.samples.saturating_mul(1000);
    for _ in 0..budget {
        if queries.len() == args.samples {
            break;
        }
        let theta = DVector::from_fn(p, |j, _| lo[j] + (hi[j] - lo[j]) * rng.random::<f64>());
        if let Some(id) = partition.locate_linear(&theta, tol) {
            queries.push(theta);
            expected.push(id);
        }
    }
    if queries.is_empty() {
        return Err(failed(anyhow::anyhow!(
            "{}: no feasible theta among {budget} samples of the parameter box",
            path.display()
        )));
    }
    // 2. Agreement of the laws.
    let scale = |z: &DVector<f64>| z.amax().max(1.0);
    let mut mismatches = 0;
    for (theta, &id) in queries.iter().zip(&expected) {
        let z = partition.regions[id].primal(theta);
        for found in [
            tree.locate(theta.as_slice(), tol),
            partition.locate(theta, tol),
        ] {
            let same = found.is_some_and(|k| {
                (partition.regions[k].primal(theta) - &z).amax() <= tol.agreement * scale(&z)
            });
            mismatches += usize::from(!same);
        }
    }
    // 3. Timing: median over batches of the time per query.
    let time = |count: usize, f: &dyn Fn(&DVector<f64>) -> Option<usize>| -> f64 {
        let mut per_query = Vec::new();
        for _ in 0..args.repeat {
            for batch in queries[..count.min(queries.len())].chunks(BATCH) {
                let start = Instant::now();
                let mut found = 0usize;
                for q in batch {
                    found += std::hint::black_box(f(std::hint::black_box(q))).map_or(0, |k| k + 1);
                }
                std::hint::black_box(found);
                per_query.push(start.elapsed().as_secs_f64() * 1e9 / batch.len() as f64);
            }
        }
        per_query.sort_by(f64::total_cmp);
        per_query[per_query.len() / 2]
    };
    let tree_ns = time(queries.len(), &|q| tree.locate(q.as_slice(), tol));
    let walk_ns = time(queries.len(), &|q| partition.locate(q, tol));
    let scan_ns = time(args.scan_samples.max(1), &|q| {
        partition.locate_linear(q, tol)
    });
    let stats = tree.stats();
    Ok(Row {
        partition: path.file_name().map_or_else(
            || path.display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        ),
        regions: partition.regions.len(),
        parameters: p,
        samples: queries.len(),
        tree_depth: stats.depth,
        tree_nodes: stats.nodes,
        worst_case_comparisons: stats.worst_case_comparisons,
        tree_build_seconds: stats.build_seconds,
        tree_ns,
        walk_ns,
        scan_ns,
        mismatches,
    })
}
