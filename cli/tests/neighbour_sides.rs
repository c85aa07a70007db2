//! Every neighbour `empc regions` records lies across its facet: it does
//! not end at the facet's hyperplane on the region's own side (a row of
//! the neighbour equal to the facet's row, facing the same way). At
//! degenerate facets the QP just beyond a facet (and the facet-to-facet
//! proposal) could name such a region; on ppopt-gen-x6-t3-m15-s2 region
//! 184's row 1 was linked to one (the verifier's `partition.neighbors`
//! found it). A neighbour across need not have the facet as a facet of its
//! own (it may wrap around a small region), so its Chebyshev center is no
//! test. The problem file is copied into tests/data so that the test does
//! not depend on ../shared.

use std::path::{Path, PathBuf};

use empc_testkit::{empc, scratch_dir};
use serde_json::Value;

fn rows(region: &Value) -> Vec<(Vec<f64>, f64)> {
    let poly = &region["polytope"];
    let a = poly["A"].as_array().expect("A");
    let b = poly["b"].as_array().expect("b");
    a.iter()
        .zip(b)
        .map(|(r, b)| {
            let r: Vec<f64> = r
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect();
            (r, b.as_f64().unwrap())
        })
        .collect()
}

fn unit((a, b): &(Vec<f64>, f64)) -> (Vec<f64>, f64) {
    let n = a.iter().map(|x| x * x).sum::<f64>().sqrt();
    (a.iter().map(|x| x / n).collect(), b / n)
}

fn wrong_side_links(problem: &Path, name: &str) -> Vec<String> {
    // One directory per problem: scratch_dir empties it, and the tests run in parallel.
    let out = scratch_dir(&format!("neighbour-sides-{name}")).join("partition.json");
    let run = empc!(&[
        "regions",
        problem.to_str().unwrap(),
        "-o",
        out.to_str().unwrap()
    ]);
    assert_eq!(run.code, 0, "{name}: {}", run.stderr);
    let part: Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let regions = part["regions"].as_array().unwrap();
    let mut wrong = Vec::new();
    for (k, region) in regions.iter().enumerate() {
        let own = rows(region);
        for (row, link) in region["neighbors"].as_array().unwrap().iter().enumerate() {
            let Some(j) = link.as_u64() else { continue };
            let (u, h) = unit(&own[row]);
            for (s, other) in rows(&regions[j as usize]).iter().enumerate() {
                let (v, g) = unit(other);
                let cosine: f64 = u.iter().zip(&v).map(|(x, y)| x * y).sum();
                if cosine > 1.0 - 1e-9 && (g - h).abs() <= 1e-9 * h.abs().max(1.0) {
                    wrong.push(format!(
                        "{name}: region {k} row {row} -> {j}: its row {s} is the facet's hyperplane facing the same way"
                    ));
                }
            }
        }
    }
    wrong
}

#[test]
fn neighbours_lie_across_their_facets_on_gen_x6() {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/ppopt-gen-x6-t3-m15-s2.json");
    let wrong = wrong_side_links(&path, "gen-x6");
    assert!(wrong.is_empty(), "{wrong:#?}");
}

#[test]
fn neighbours_lie_across_their_facets_on_every_shared_problem() {
    let files = empc_testkit::shared_files("problems");
    if files.is_empty() {
        eprintln!("skipped: ../shared/problems is not there");
        return;
    }
    for path in files {
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        let wrong = wrong_side_links(&path, &name);
        assert!(wrong.is_empty(), "{wrong:#?}");
    }
}
