//! Benchmarks of the online active set strategy.
//!
//! - `sequence/*`: the shared sequences, per QP (criterion's throughput is
//!   one element per QP after the first): warm (OASS from the previous
//!   optimum), cold (the cold start for every QP), split (n_s = 4, all
//!   sub-steps), and `cold_solve` from scratch (H factored every call) on the
//!   first 200 QPs. Compare with the qpOASES figures in docs/oass.md.
//! - `factor_update/n`: one row added to and one removed from a factor with
//!   n/2 active rows, for n = 10 .. 160: the O(n^2) cost per change.
//!
//! Run: `cargo bench --bench oass`.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use empc::oass::factorization::KktFactor;
use empc::oass::{cold_solve, Budget, OnlineSolver};
use empc::{MpqpFile, Tolerances};
use empc_testkit::Rng;
use nalgebra::{DMatrix, DVector};

fn sequence(name: &str) -> MpqpFile {
    empc_testkit::read_shared("sequences", &format!("{name}.json"))
}

fn sequences(c: &mut Criterion) {
    let mut group = c.benchmark_group("sequence");
    group.sample_size(10);
    for name in ["randmpqp-n40-m120-p6", "traffic2d-N3-strict-walk"] {
        let file = sequence(name);
        let qp = &file.problem;
        let thetas = file.thetas.as_ref().unwrap();
        let tol = Tolerances::default();
        group.throughput(Throughput::Elements((thetas.len() - 1) as u64));
        let mut solver = OnlineSolver::new(qp, tol);
        group.bench_function(BenchmarkId::new("warm", name), |b| {
            b.iter(|| {
                solver.cold_start(&thetas[0]).unwrap();
                let mut changes = 0;
                for theta in &thetas[1..] {
                    changes += solver.advance(theta, Budget::unlimited()).unwrap().changes;
                }
                black_box(changes)
            })
        });
        group.bench_function(BenchmarkId::new("cold", name), |b| {
            b.iter(|| {
                let mut changes = 0;
                for theta in &thetas[1..] {
                    changes += solver.cold_start(theta).unwrap().changes;
                }
                black_box(changes)
            })
        });
        // From scratch, the factor of H included: the first 200 QPs.
        let few = &thetas[1..thetas.len().min(201)];
        group.throughput(Throughput::Elements(few.len() as u64));
        group.bench_function(BenchmarkId::new("cold_solve_from_scratch", name), |b| {
            b.iter(|| {
                let mut changes = 0;
                for theta in few {
                    changes += cold_solve(qp, theta, &tol).unwrap().1;
                }
                black_box(changes)
            })
        });
        group.throughput(Throughput::Elements((thetas.len() - 1) as u64));
        let ns = 4;
        group.bench_function(BenchmarkId::new("split4_all_substeps", name), |b| {
            let mut target = DVector::zeros(qp.p());
            b.iter(|| {
                solver.cold_start(&thetas[0]).unwrap();
                let mut changes = 0;
                for pair in thetas.windows(2) {
                    for j in 1..=ns {
                        let w = j as f64 / ns as f64;
                        target.copy_from(&pair[0]);
                        target.axpy(w, &pair[1], 1.0 - w);
                        changes += solver
                            .advance(&target, Budget::unlimited())
                            .unwrap()
                            .changes;
                    }
                }
                black_box(changes)
            })
        });
    }
    group.finish();
}

/// A seeded matrix, entries uniform in [-1, 1).
fn random_matrix(rows: usize, cols: usize, seed: u64) -> DMatrix<f64> {
    let mut rng = empc_testkit::rng(seed);
    DMatrix::from_fn(rows, cols, |_, _| rng.random_range(-1.0..1.0))
}

fn factor_updates(c: &mut Criterion) {
    let mut group = c.benchmark_group("factor_update");
    for n in [10usize, 20, 40, 80, 160] {
        let m = random_matrix(n, n, 1);
        let h = m.transpose() * &m + DMatrix::identity(n, n);
        let gt = random_matrix(n, n, 2);
        let mut factor = KktFactor::new(&h).unwrap();
        for row in 0..n / 2 {
            factor.project(gt.column(row).as_slice());
            factor.add_projected(row);
        }
        let mut spare = n / 2;
        group.bench_function(BenchmarkId::from_parameter(n), |b| {
            b.iter(|| {
                // One addition at the end and one removal at the front (the
                // most expensive position): k stays n/2, and the row that
                // leaves is the next one to enter.
                factor.project(gt.column(spare).as_slice());
                factor.add_projected(spare);
                let out = factor.rows()[0];
                factor.remove(0);
                spare = out;
                black_box(factor.len())
            })
        });
    }
    group.finish();
}

criterion_group!(benches, sequences, factor_updates);
criterion_main!(benches);
