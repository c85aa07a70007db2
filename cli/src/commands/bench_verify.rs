//! `empc bench verify FILE.. [--compare] [--max-lps N]`: the certified
//! judge at scale. Per file: the explorer's partition (its seconds), then
//! `verify --certify`'s checks (their wall seconds on all cores, the checks
//! that failed, the claims exactly certified and those that hold only within
//! tolerance). With `--compare`, the judge's own LPs (Chebyshev balls and
//! bounding boxes of every region, the containment LPs of every facet in its
//! neighbour; evenly thinned to at most `--max-lps`) are solved by every
//! backend built in (the kernel, Clarabel, and HiGHS with empc-verify's
//! feature `highs`): seconds each, and agreement with Clarabel (same
//! outcome, optimal values within 1e-6 relative). docs/certificates.md
//! records the figures.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use clap::Args;
use empc::{MpqpFile, Tolerances};
use empc_regions::{explore_file, ExploreOptions, Partition};
use empc_verify::certified::{check_partition_certified, Certificates, CertifyOptions};
use empc_verify::lp::{self, Backend, LpOutcome};
use empc_verify::Report;
use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use crate::output::{bad_input, failed, print_json, CliError};
use crate::progress::Progress;

#[derive(Args)]
pub struct BenchVerifyArgs {
    /// mpqp-v1 problem files.
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// LP backend of the timed run.
    #[arg(long, default_value_t = Backend::default())]
    pub backend: Backend,
    /// Also solve the judge's LPs with both backends and compare.
    #[arg(long)]
    pub compare: bool,
    /// At most this many LPs per file for --compare.
    #[arg(long, default_value_t = 20_000)]
    pub max_lps: usize,
    /// Print the rows as JSON.
    #[arg(long)]
    pub json: bool,
}

#[derive(Serialize)]
struct Row {
    problem: String,
    regions: usize,
    explore_seconds: f64,
    certify_seconds: f64,
    threads: usize,
    checks: usize,
    failed: usize,
    exact: usize,
    tolerance_only: usize,
    backend: &'static str,
    compare: Option<Comparison>,
}

#[derive(Serialize)]
struct Comparison {
    lps: usize,
    /// One row per backend built in; Clarabel is the reference of agreement.
    backends: Vec<BackendFigures>,
}

#[derive(Serialize)]
struct BackendFigures {
    backend: &'static str,
    seconds: f64,
    /// LPs whose outcome and optimal value (1e-6 relative) match Clarabel's.
    agree_with_clarabel: usize,
    worst_relative_difference: f64,
    /// Optimal solutions that prove themselves to 1e-7 (relative to the
    /// data): x feasible, multipliers y >= 0 with A'y = q, and b'y = q'x.
    /// Where two backends disagree, the one whose solutions prove
    /// themselves is right.
    self_proven: usize,
}

/// True when the solution of `max q'x, A x <= b` proves itself (see
/// [`BackendFigures::self_proven`]).
fn proves_itself(l: &Instance, s: &lp::LpSolution) -> bool {
    lp::proves_itself(&l.q, &l.a, &l.b, s)
}

pub fn run(args: BenchVerifyArgs) -> Result<ExitCode, CliError> {
    let tol = Tolerances::default();
    let mut rows = Vec::new();
    for path in &args.files {
        let file = MpqpFile::read(path, &tol).map_err(bad_input)?;
        let started = Instant::now();
        let options = ExploreOptions {
            threads: 0,
            tolerances: tol,
            ..ExploreOptions::default()
        };
        let partition = explore_file(&file, &options, &mut |_| {}).map_err(failed)?;
        let explore_seconds = started.elapsed().as_secs_f64();
        let mut report = Report::new();
        let progress = Progress::new(&file.name, None);
        let notify = |done: usize, total: usize| {
            progress.message(format!("certified checks {done}/{total}"))
        };
        let certify = CertifyOptions {
            backend: args.backend,
            exact: false,
            progress: Some(&notify),
        };
        let started = Instant::now();
        let certs =
            check_partition_certified(&partition, &tol, &certify, &mut report).map_err(failed)?;
        let certify_seconds = started.elapsed().as_secs_f64();
        progress.finish();
        rows.push(Row {
            problem: file.name.clone(),
            regions: partition.regions.len(),
            explore_seconds,
            certify_seconds,
            threads: rayon::current_num_threads(),
            checks: report.checks().values().map(|c| c.checked).sum(),
            failed: report.checks().values().map(|c| c.failed).sum(),
            exact: certs.exact(),
            tolerance_only: certs.tolerance_only(),
            backend: args.backend.name(),
            compare: args.compare.then(|| compare(&partition, args.max_lps)),
        });
    }
    if args.json {
        print_json(&rows)?;
    } else {
        println!("| problem | regions | explore s | certify s | threads | checks | failed | exact | tolerance only | backend |");
        println!("|---|---|---|---|---|---|---|---|---|---|");
        for r in &rows {
            println!(
                "| {} | {} | {:.2} | {:.2} | {} | {} | {} | {} | {} | {} |",
                r.problem,
                r.regions,
                r.explore_seconds,
                r.certify_seconds,
                r.threads,
                r.checks,
                r.failed,
                r.exact,
                r.tolerance_only,
                r.backend
            );
        }
        if rows.iter().any(|r| r.compare.is_some()) {
            println!();
            println!("| problem | LPs | backend | seconds | agree with Clarabel | worst relative difference | self-proven |");
            println!("|---|---|---|---|---|---|---|");
            for r in &rows {
                for b in r.compare.iter().flat_map(|c| &c.backends) {
                    println!(
                        "| {} | {} | {} | {:.2} | {} | {:.1e} | {} |",
                        r.problem,
                        r.compare.as_ref().map_or(0, |c| c.lps),
                        b.backend,
                        b.seconds,
                        b.agree_with_clarabel,
                        b.worst_relative_difference,
                        b.self_proven
                    );
                }
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// One LP `max q'x s.t. A x <= b`.
struct Instance {
    q: DVector<f64>,
    a: DMatrix<f64>,
    b: DVector<f64>,
}

/// The judge's LPs of a partition (module docs), thinned to `max`.
fn instances(partition: &Partition, max: usize) -> Vec<Instance> {
    let mut all = Vec::new();
    for region in &partition.regions {
        let poly = &region.polytope;
        let (m, p) = poly.a.shape();
        // The Chebyshev LP as the backends see it.
        let mut ext = DMatrix::zeros(m + 1, p + 1);
        let mut rhs = DVector::zeros(m + 1);
        for i in 0..m {
            ext.view_mut((i, 0), (1, p)).copy_from(&poly.a.row(i));
            ext[(i, p)] = poly.a.row(i).norm();
            rhs[i] = poly.b[i];
        }
        ext[(m, p)] = 1.0;
        rhs[m] = 1e8;
        let mut q = DVector::zeros(p + 1);
        q[p] = 1.0;
        all.push(Instance { q, a: ext, b: rhs });
        for j in 0..p {
            for sign in [1.0, -1.0] {
                let mut q = DVector::zeros(p);
                q[j] = sign;
                all.push(Instance {
                    q,
                    a: poly.a.clone(),
                    b: poly.b.clone(),
                });
            }
        }
        for (row, n) in region.neighbors.iter().enumerate() {
            let Some(j) = *n else { continue };
            let Some(neighbor) = partition.regions.get(j) else {
                continue;
            };
            let mut a = poly.a.clone().insert_row(m, 0.0);
            a.row_mut(m).copy_from(&(-poly.a.row(row)));
            let b = poly.b.clone().insert_row(m, -poly.b[row]);
            for k in 0..neighbor.polytope.len() {
                all.push(Instance {
                    q: neighbor.polytope.a.row(k).transpose(),
                    a: a.clone(),
                    b: b.clone(),
                });
            }
        }
    }
    let step = all.len().div_ceil(max.max(1)).max(1);
    all.into_iter().step_by(step).collect()
}

fn compare(partition: &Partition, max: usize) -> Comparison {
    let lps = instances(partition, max);
    let solve = |backend| {
        let started = Instant::now();
        let out: Vec<LpOutcome> = lps
            .iter()
            .map(|l| lp::maximize(backend, &l.q, &l.a, &l.b))
            .collect();
        (out, started.elapsed().as_secs_f64())
    };
    let (reference, reference_seconds) = solve(Backend::Clarabel);
    let mut backends = Vec::new();
    for backend in [Backend::Kernel, Backend::Clarabel, Backend::Highs] {
        let (out, seconds) = if backend == Backend::Clarabel {
            (reference.clone(), reference_seconds)
        } else {
            solve(backend)
        };
        // A backend not compiled in fails every solve: no row for it.
        if backend == Backend::Highs && out.iter().all(|o| matches!(o, LpOutcome::Failed(_))) {
            continue;
        }
        let mut agree = 0;
        let mut worst = 0.0_f64;
        let self_proven = out
            .iter()
            .zip(&lps)
            .filter(|(o, l)| matches!(o, LpOutcome::Optimal(s) if proves_itself(l, s)))
            .count();
        for (x, c) in out.iter().zip(&reference) {
            match (x, c) {
                (LpOutcome::Optimal(x), LpOutcome::Optimal(y)) => {
                    let d = (x.value - y.value).abs() / y.value.abs().max(1.0);
                    worst = worst.max(d);
                    if d <= 1e-6 {
                        agree += 1;
                    }
                }
                (LpOutcome::Infeasible, LpOutcome::Infeasible)
                | (LpOutcome::Unbounded, LpOutcome::Unbounded) => agree += 1,
                _ => {}
            }
        }
        backends.push(BackendFigures {
            backend: backend.name(),
            seconds,
            agree_with_clarabel: agree,
            worst_relative_difference: worst,
            self_proven,
        });
    }
    Comparison {
        lps: lps.len(),
        backends,
    }
}

/// Claims exactly certified and within tolerance only, per check.
pub fn certificate_table(certs: &Certificates) -> String {
    let mut s = String::from("exact certificates (per check: exact / within tolerance only)\n");
    for (check, t) in &certs.0 {
        s.push_str(&format!("  {check:<22} {:>8} / {}\n", t.exact, t.tolerance));
    }
    s
}
