//! Every recorded neighbour lies across its facet: its Chebyshev center is
//! beyond the facet's hyperplane. At degenerate facets the QP just beyond a
//! facet (and the facet-to-facet proposal) can name a region that touches
//! the facet from the region's own side; on ppopt-gen-x6-t3-m15-s2 region
//! 184's row 1 was linked to such a region (the verifier's
//! `partition.neighbors` found it). The problem file is copied into
//! tests/data so that the test does not depend on ../shared.

use std::path::{Path, PathBuf};

use empc::{MpqpFile, Tolerances};
use empc_regions::{explore_file, ExploreOptions, Partition};

fn explore(path: &Path) -> Partition {
    let file = MpqpFile::read(path, &Tolerances::default())
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    explore_file(&file, &ExploreOptions::default(), &mut |_| {})
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn wrong_side_links(partition: &Partition) -> Vec<String> {
    let mut wrong = Vec::new();
    for region in &partition.regions {
        let poly = &region.polytope;
        for (row, link) in region.neighbors.iter().enumerate() {
            let Some(j) = *link else { continue };
            let center = &partition.regions[j].chebyshev_center;
            let beyond = (poly.a.row(row) * center)[0] - poly.b[row];
            if beyond <= 0.0 {
                wrong.push(format!(
                    "region {} row {row} -> {j}: center {beyond:.3e} beyond the facet",
                    region.id
                ));
            }
        }
    }
    wrong
}

#[test]
fn neighbours_lie_across_their_facets_on_gen_x6() {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/ppopt-gen-x6-t3-m15-s2.json");
    let partition = explore(&path);
    assert_eq!(partition.regions.len(), 367);
    let wrong = wrong_side_links(&partition);
    assert!(wrong.is_empty(), "{wrong:#?}");
}

#[test]
fn neighbours_lie_across_their_facets_on_every_shared_problem() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/problems");
    let Ok(entries) = std::fs::read_dir(&dir) else {
        eprintln!("skipped: {} is not there", dir.display());
        return;
    };
    let mut files: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    files.sort();
    assert!(!files.is_empty());
    for path in files {
        let wrong = wrong_side_links(&explore(&path));
        assert!(wrong.is_empty(), "{}: {wrong:#?}", path.display());
    }
}
