//! Verification throughput: Clarabel reference solves with a reused
//! workspace (update_q / update_b) against a fresh solver per theta, and the
//! sampled partition checks. Work counts (checks) are printed beside time.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use empc::{MpqpFile, Tolerances};
use empc_regions::{explore_file, ExploreOptions};
use empc_verify::partition::{check_partition_sampled, SampleOptions};
use empc_verify::sampling::FeasibleSet;
use empc_verify::{solve_reference, ReferenceSolver, Report};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn load(name: &str) -> MpqpFile {
    empc_testkit::read_shared("problems", name)
}

fn reference_solves(c: &mut Criterion) {
    let tol = Tolerances::default();
    let mut group = c.benchmark_group("reference_solve");
    for name in ["traffic2d-N3.json", "rand4x2-s4-N3.json", "dblint-N10.json"] {
        let file = load(name);
        let qp = &file.problem;
        let set = FeasibleSet::new(qp, 1e3, &tol).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let thetas: Vec<_> = (0..32).map(|_| set.uniform(&mut rng).0).collect();
        group.bench_with_input(BenchmarkId::new("reused", name), &thetas, |b, thetas| {
            let mut solver = ReferenceSolver::new(qp, &tol).unwrap();
            b.iter(|| {
                for t in thetas {
                    black_box(solver.solve(t).unwrap());
                }
            })
        });
        group.bench_with_input(BenchmarkId::new("fresh", name), &thetas, |b, thetas| {
            b.iter(|| {
                for t in thetas {
                    black_box(solve_reference(qp, t, &tol).unwrap());
                }
            })
        });
    }
    group.finish();
}

fn sampled_partition(c: &mut Criterion) {
    let tol = Tolerances::default();
    let mut group = c.benchmark_group("partition_sampled");
    group.sample_size(10);
    for name in ["traffic2d-N3.json", "rand4x2-s4-N2.json"] {
        let file = load(name);
        let partition = explore_file(&file, &ExploreOptions::default(), &mut |_| {}).unwrap();
        let options = SampleOptions {
            samples: 200,
            boundary_samples: 50,
            ..SampleOptions::default()
        };
        let mut report = Report::new();
        check_partition_sampled(&partition, &tol, &options, &mut report).unwrap();
        let checks: usize = report.checks().values().map(|c| c.checked).sum();
        println!(
            "{name}: {checks} checks per run ({} regions)",
            partition.regions.len()
        );
        group.bench_function(BenchmarkId::from_parameter(name), |b| {
            b.iter(|| {
                let mut report = Report::new();
                check_partition_sampled(&partition, &tol, &options, &mut report).unwrap();
                black_box(report)
            })
        });
    }
    group.finish();
}

criterion_group!(benches, reference_solves, sampled_partition);
criterion_main!(benches);
