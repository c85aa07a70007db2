//! Times `SearchTree::locate` alone (no laws, no walk, no scan) on partition
//! files, building the tree where a file has none: the probe behind the
//! old-against-new tables of docs/deploy.md. `empc bench locate` is the
//! user-facing benchmark.
//!
//!     cargo run --release -p empc-regions --example tree_probe -- PARTITION...
//!
//! Per file: the tree's size, depth, worst case, build time and LPs, and the
//! median and 10th percentile of the time per query over 20 passes of
//! 10,000 seeded feasible theta in batches of 64, with the count of queries
//! whose law differs from the linear scan's.

use std::time::Instant;

use empc::Tolerances;
use empc_regions::Partition;
use empc_testkit::Rng;
use nalgebra::DVector;

fn main() {
    let tol = Tolerances::default();
    for path in std::env::args().skip(1) {
        let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
        let mut part = Partition::from_json(&text, &tol).unwrap_or_else(|e| panic!("{path}: {e}"));
        if part.tree.is_none() {
            part.build_tree(&tol);
        }
        let tree = part.tree.as_ref().expect("built above");
        let (lo, hi) = part.ball_box();
        let mut rng = empc_testkit::rng(1);
        let mut queries = Vec::new();
        while queries.len() < 10_000 {
            let theta = DVector::from_fn(lo.len(), |j, _| {
                lo[j] + (hi[j] - lo[j]) * rng.random::<f64>()
            });
            if let Some(id) = part.locate_linear(&theta, &tol) {
                queries.push((theta, id));
            }
        }
        let mismatches = queries
            .iter()
            .filter(|(theta, id)| {
                let z = part.regions[*id].primal(theta);
                !tree.locate(theta.as_slice(), &tol).is_some_and(|k| {
                    (part.regions[k].primal(theta) - &z).amax() <= 1e-9 * z.amax().max(1.0)
                })
            })
            .count();
        let mut per_query = Vec::new();
        for _ in 0..20 {
            for batch in queries.chunks(64) {
                let start = Instant::now();
                let mut found = 0usize;
                for (theta, _) in batch {
                    found += std::hint::black_box(
                        tree.locate(std::hint::black_box(theta.as_slice()), &tol),
                    )
                    .map_or(0, |k| k + 1);
                }
                std::hint::black_box(found);
                per_query.push(start.elapsed().as_secs_f64() * 1e9 / batch.len() as f64);
            }
        }
        per_query.sort_by(f64::total_cmp);
        let s = tree.stats();
        println!(
            "{path}: regions {} nodes {} depth {} worst {} build {:.1} s lps {} median {:.1} ns p10 {:.1} mismatches {mismatches}",
            part.regions.len(),
            s.nodes,
            s.depth,
            s.worst_case_comparisons,
            s.build_seconds,
            s.lps,
            per_query[per_query.len() / 2],
            per_query[per_query.len() / 10]
        );
    }
}
