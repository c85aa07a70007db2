//! The LP backend choice: the Chebyshev-ball LPs of real regions (rows of
//! rand4x2-s4-N2's regions plus the parameter box, p = 4) solved by the
//! crate's dense dual-simplex kernel and by good_lp with its microlp backend
//! (model building included, as the explorer would have to pay it for each
//! of its thousands of LPs). `cargo bench -p empc-regions --bench lp`.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use empc_regions::polytope::RADIUS_CAP;
use empc_regions::{explore_file, lp, ExploreOptions, Polytope};
use good_lp::{microlp, variable, Expression, ProblemVariables, Solution, SolverModel};
use std::hint::black_box;

fn polytopes() -> Vec<Polytope> {
    let file = empc_testkit::read_shared("problems", "rand4x2-s4-N2.json");
    let partition = explore_file(&file, &ExploreOptions::default(), &mut |_| {}).expect("explores");
    partition.regions.into_iter().map(|r| r.polytope).collect()
}

/// The Chebyshev LP through good_lp + microlp.
fn chebyshev_good_lp(poly: &Polytope) -> f64 {
    let p = poly.dim();
    let mut vars = ProblemVariables::new();
    let x: Vec<_> = (0..p).map(|_| vars.add(variable())).collect();
    let r = vars.add(variable().max(RADIUS_CAP));
    let mut model = vars.maximise(r).using(microlp);
    for i in 0..poly.len() {
        let norm = poly.a.row(i).norm();
        let mut expr = Expression::from(0.0);
        for j in 0..p {
            expr += poly.a[(i, j)] * x[j];
        }
        expr += norm * r;
        model = model.with(expr.leq(poly.b[i]));
    }
    model.solve().map(|s| s.value(r)).unwrap_or(f64::NAN)
}

fn bench(c: &mut Criterion) {
    let polys = polytopes();
    // The backends must agree before their speed means anything. microlp's
    // answers are off by up to a few 1e-6 (absolute, with theta in
    // [-5, 5]^4); the largest difference is printed.
    let mut worst = 0.0_f64;
    for poly in &polys {
        let ours = lp::chebyshev_ball(&poly.a, &poly.b, RADIUS_CAP, 1e-9)
            .map(|(_, r)| r)
            .unwrap();
        let theirs = chebyshev_good_lp(poly);
        assert!((theirs - ours).abs() <= 1e-4, "{ours} vs {theirs}");
        worst = worst.max((theirs - ours).abs());
    }
    println!("largest radius difference, dense kernel vs good_lp+microlp: {worst:.1e}");
    let mut group = c.benchmark_group("chebyshev_lps_of_rand4x2_N2");
    group.sample_size(20);
    group.bench_with_input(
        BenchmarkId::from_parameter("dense_dual_simplex"),
        &polys,
        |b, polys| {
            b.iter(|| {
                for poly in polys {
                    black_box(lp::chebyshev_ball(&poly.a, &poly.b, RADIUS_CAP, 1e-9));
                }
            })
        },
    );
    group.bench_with_input(
        BenchmarkId::from_parameter("good_lp_microlp"),
        &polys,
        |b, polys| {
            b.iter(|| {
                for poly in polys {
                    black_box(chebyshev_good_lp(poly));
                }
            })
        },
    );
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
