//! Region enumeration on the shared problems, one thread and two.
//! `cargo bench -p empc-regions --bench explore`. Work counts (regions, LPs,
//! QPs) are printed by `empc bench regions DIR`; this bench gives criterion's
//! timing statistics.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use empc_regions::{explore_file, ExploreOptions};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("explore");
    group.sample_size(10);
    for name in [
        "traffic2d-N3",
        "dblint-N10",
        "rand4x2-s4-N2",
        "rand4x2-s4-N3",
        "ppopt-gen-x6-t3-m15-s2",
    ] {
        let file = empc_testkit::read_shared("problems", &format!("{name}.json"));
        for threads in [1, 2] {
            let options = ExploreOptions {
                threads,
                ..ExploreOptions::default()
            };
            group.bench_with_input(
                BenchmarkId::from_parameter(format!("{name}/threads={threads}")),
                &options,
                |b, options| {
                    b.iter(|| black_box(explore_file(&file, options, &mut |_| {}).unwrap()))
                },
            );
        }
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
