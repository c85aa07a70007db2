//! Every check of `empc verify` in one call, for the CLI and the Python
//! package alike: enumerate the partition unless one is given, trace seeded
//! random OASS paths unless traces are given, check every trace step (KKT
//! and Clarabel), its origin and its region transitions, the sequence's
//! `z_ref`, the partition by sampling and, with `certify`, by LPs.
//!
//! The caller reads its inputs (with its own error style) and presents the
//! outcome; [`Stage`] reports tell it what runs, and are also where a caller
//! may stop the work (the Python package unwinds from them on Ctrl-C).

use empc::trace::Trace;
use empc::{MpqpFile, Tolerances};
use empc_regions::{explore_file, ExploreOptions, Partition};
use rayon::prelude::*;

use crate::certified::{check_partition_certified, Certificates, CertifyOptions};
use crate::error::VerifyError;
use crate::homotopy::{check_trace, check_trace_origin, TraceOrigin};
use crate::lp::Backend;
use crate::partition::{check_partition_sampled_with, check_trace_regions, SampleOptions};
use crate::paths::random_oass_traces;
use crate::reference::ReferenceSolver;
use crate::report::Report;
use crate::sampling::SAMPLING_RADIUS_CAP;
use crate::sequence::check_z_ref;

/// Random OASS paths traced when neither traces nor a path count are given.
pub const DEFAULT_PATHS: usize = 8;

/// What is running, with counts where known. Called from any thread.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// Enumerating the partition: regions found so far.
    Explore { regions: usize },
    /// Tracing the random OASS paths.
    Paths,
    /// Checking traces: done of total.
    Traces { done: usize, total: usize },
    /// The sequence file's `z_ref` against Clarabel.
    Sequence,
    /// Sampled partition checks: regions whose facets are done, of total.
    Sampled { done: usize, total: usize },
    /// Certified partition checks: claims done, of total.
    Certified { done: usize, total: usize },
}

/// How the checks run (the flags of `empc verify`).
#[derive(Clone, Copy)]
pub struct RunOptions<'a> {
    /// Random OASS paths to trace; `None`: [`DEFAULT_PATHS`] without given
    /// traces, none with them.
    pub paths: Option<usize>,
    /// Uniform samples of the feasible parameter set (a quarter as many
    /// again near its boundary).
    pub samples: usize,
    /// Also the LP-certified partition checks.
    pub certify: bool,
    /// With `certify`: every claim must be proven in exact arithmetic.
    pub exact: bool,
    /// LP solver of the certified checks.
    pub backend: Backend,
    /// Accept traces that end with an `interrupted` event.
    pub allow_interrupted: bool,
    /// Worker threads of the enumeration (0: one per core).
    pub explore_threads: usize,
    /// Radius cap for sampling unbounded feasible parameter sets, in units
    /// of the parameter set's size.
    pub radius_cap: f64,
    /// Seed of every random choice.
    pub seed: u64,
    pub tolerances: Tolerances,
    /// Told what runs; see [`Stage`].
    pub progress: Option<&'a (dyn Fn(Stage) + Sync)>,
}

impl Default for RunOptions<'_> {
    fn default() -> Self {
        Self {
            paths: None,
            samples: 200,
            certify: false,
            exact: false,
            backend: Backend::default(),
            allow_interrupted: false,
            explore_threads: 1,
            radius_cap: SAMPLING_RADIUS_CAP,
            seed: 0,
            tolerances: Tolerances::default(),
            progress: None,
        }
    }
}

/// The verdict and what it was reached on.
pub struct Outcome {
    pub report: Report,
    /// Per certified check, exact and within-tolerance claims (with `certify`).
    pub certificates: Option<Certificates>,
    /// Traces checked (given and traced).
    pub traces: usize,
    /// Regions of the partition checked (0 without one).
    pub regions: usize,
}

/// Runs every check (module docs). `partition`: a partition of `file`'s
/// problem to check instead of enumerating one; `traces`: labelled traces,
/// already validated against the problem (`validate_trace`). Given traces
/// alone (no partition, no path count), only those are checked.
pub fn run_checks(
    file: &MpqpFile,
    partition: Option<&Partition>,
    traces: Vec<(String, Trace)>,
    options: &RunOptions<'_>,
) -> Result<Outcome, VerifyError> {
    let tol = &options.tolerances;
    let qp = &file.problem;
    let tell = |stage: Stage| {
        if let Some(progress) = options.progress {
            progress(stage);
        }
    };
    let mut report = Report::new();

    // 1. The partition: given, or enumerated here.
    let only_traces = !traces.is_empty() && partition.is_none() && options.paths.is_none();
    let explored;
    let partition = match partition {
        Some(p) => Some(p),
        None if only_traces => None,
        None => {
            tell(Stage::Explore { regions: 0 });
            let explore = ExploreOptions {
                threads: options.explore_threads,
                tolerances: *tol,
                ..ExploreOptions::default()
            };
            match explore_file(file, &explore, &mut |p| {
                tell(Stage::Explore { regions: p.regions })
            }) {
                Ok(p) => {
                    report.pass("partition.explore");
                    explored = p;
                    Some(&explored)
                }
                Err(e) => {
                    report.fail(
                        "partition.explore",
                        "problem",
                        "the region explorer failed",
                        e.to_string(),
                        "a partition",
                    );
                    None
                }
            }
        }
    };

    // 2. Paths of the online solver.
    tell(Stage::Paths);
    let paths = options
        .paths
        .unwrap_or(if traces.is_empty() { DEFAULT_PATHS } else { 0 });
    let mut traces = traces;
    traces.extend(random_oass_traces(
        qp,
        &file.name,
        tol,
        paths,
        options.seed,
        options.radius_cap,
        &mut report,
    ));

    // 3. Every step of every trace, one Clarabel workspace per thread.
    let total = traces.len();
    let done = std::sync::atomic::AtomicUsize::new(0);
    tell(Stage::Traces { done: 0, total });
    let origin = TraceOrigin {
        problem: &file.name,
        allow_interrupted: options.allow_interrupted,
    };
    let trace_reports: Vec<Result<Report, VerifyError>> = traces
        .par_iter()
        .map_init(
            || ReferenceSolver::new(qp, tol),
            |solver, (label, trace)| {
                let solver = solver.as_mut().map_err(|e| VerifyError::ReferenceSetup {
                    reason: e.to_string(),
                })?;
                let mut r = Report::new();
                check_trace(qp, trace, tol, solver, label, &mut r)?;
                check_trace_origin(trace, &origin, label, &mut r);
                if let Some(p) = partition {
                    check_trace_regions(p, trace, tol, label, &mut r);
                }
                let done = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
                tell(Stage::Traces { done, total });
                Ok(r)
            },
        )
        .collect();
    for r in trace_reports {
        report.merge(r?);
    }

    // 4. The sequence's reference optima, when the file has them.
    tell(Stage::Sequence);
    check_z_ref(file, tol, &mut report)?;

    // 5. The partition by sampling, then by LPs.
    let mut certificates = None;
    if let Some(p) = partition {
        let sample = SampleOptions {
            samples: options.samples,
            boundary_samples: options.samples / 4,
            seed: options.seed,
            radius_cap: options.radius_cap,
            ..SampleOptions::default()
        };
        let sampled = |done: usize, total: usize| tell(Stage::Sampled { done, total });
        check_partition_sampled_with(p, tol, &sample, Some(&sampled), &mut report)?;
        if options.certify {
            let certified = |done: usize, total: usize| tell(Stage::Certified { done, total });
            let certify = CertifyOptions {
                backend: options.backend,
                exact: options.exact,
                progress: Some(&certified),
            };
            certificates = Some(check_partition_certified(p, tol, &certify, &mut report)?);
        }
    }
    Ok(Outcome {
        report,
        certificates,
        traces: traces.len(),
        regions: partition.map_or(0, |p| p.regions.len()),
    })
}
