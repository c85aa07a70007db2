//! Compares graph and combinatorial enumeration on one file:
//! `cargo run --release -p empc-regions --example compare_algorithms -- FILE [MIN_RADIUS]`.
//! Prints the active sets found by one algorithm only, with their Chebyshev radius.

use std::collections::BTreeMap;

use empc::{MpqpFile, Tolerances};
use empc_regions::{explore_file, Algorithm, ExploreOptions};

fn main() {
    let path = std::env::args().nth(1).expect("FILE");
    let mut tolerances = Tolerances::default();
    if let Some(r) = std::env::args().nth(2) {
        tolerances.min_radius = r.parse().expect("MIN_RADIUS");
    }
    let file = MpqpFile::read(&path, &tolerances).unwrap();
    let run = |algorithm| {
        let options = ExploreOptions {
            algorithm,
            tolerances,
            ..ExploreOptions::default()
        };
        explore_file(&file, &options, &mut |_| {}).unwrap()
    };
    let graph = run(Algorithm::Graph);
    let comb = run(Algorithm::Combinatorial);
    let key = |p: &empc_regions::Partition| -> BTreeMap<String, f64> {
        p.regions
            .iter()
            .map(|r| (r.active_set.to_string(), r.chebyshev_radius))
            .collect()
    };
    let (g, c) = (key(&graph), key(&comb));
    println!("graph {} combinatorial {}", g.len(), c.len());
    let mut radii: Vec<f64> = g.values().copied().collect();
    radii.sort_by(f64::total_cmp);
    println!("smallest graph radii {:?}", &radii[..radii.len().min(5)]);
    for (k, r) in &c {
        if !g.contains_key(k) {
            println!("combinatorial only: {k} radius {r:.3e}");
        }
    }
    for (k, r) in &g {
        if !c.contains_key(k) {
            println!("graph only: {k} radius {r:.3e}");
        }
    }
}
