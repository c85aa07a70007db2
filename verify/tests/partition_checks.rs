//! Partition checks against partitions from the region explorer: a clean
//! partition verifies clean, and each corruption (drop a region, perturb one
//! law by 1e-3, swap two active sets, break a neighbour link, shrink a
//! polytope so that a hole opens) is reported by the check meant for it;
//! trace transitions against the partition.

mod common;

use common::{feasible_pair, law_trace, load};
use empc::Tolerances;
use empc_regions::{explore_file, ExploreOptions, Partition};
use empc_verify::partition::{check, check_partition_sampled, check_trace_regions, SampleOptions};
use empc_verify::Report;

fn partition(name: &str) -> Partition {
    let file = load(name);
    explore_file(&file, &ExploreOptions::default(), &mut |_| {}).unwrap()
}

fn sampled(p: &Partition) -> Report {
    let options = SampleOptions {
        samples: 150,
        boundary_samples: 40,
        seed: 3,
        ..SampleOptions::default()
    };
    let mut report = Report::new();
    check_partition_sampled(p, &Tolerances::default(), &options, &mut report).unwrap();
    report
}

#[test]
fn clean_partitions_verify_clean() {
    // rand4x2-s4-N2 is degenerate: the explorer used to link some of its
    // facets to their own region, which partition.structure reported.
    for name in [
        "traffic2d-N2.json",
        "traffic2d-P0-N3.json",
        "dblint-N5.json",
        "rand4x2-s4-N2.json",
    ] {
        let p = partition(name);
        let report = sampled(&p);
        assert!(report.ok(), "{name}:\n{report}");
        assert!(report.count(check::COVERAGE).checked >= 190);
        assert!(report.count(check::CONTINUITY).checked > 0, "{name}");
    }
}

/// A region with at least one neighbour, and that neighbour.
fn linked(p: &Partition) -> (usize, usize, usize) {
    for r in &p.regions {
        if let Some((row, Some(j))) = r.neighbors.iter().enumerate().find(|(_, n)| n.is_some()) {
            return (r.id, row, *j);
        }
    }
    panic!("no linked regions");
}

#[test]
fn perturbed_law_is_caught() {
    let mut p = partition("traffic2d-N2.json");
    let (k, _, _) = linked(&p);
    p.regions[k].law.offset[0] += 1e-3;
    let report = sampled(&p);
    assert!(report.count(check::CONTINUITY).failed > 0, "{report}");
    assert!(report.failures_of(check::CONTINUITY).all(|f| f
        .location
        .contains(&format!("region {k}"))
        || f.message.contains(&format!("regions {k} "))
        || f.message.contains(&format!("and {k} "))));
}

#[test]
fn dropped_region_is_caught() {
    let mut p = partition("traffic2d-N2.json");
    let biggest = p
        .regions
        .iter()
        .max_by(|a, b| a.chebyshev_radius.total_cmp(&b.chebyshev_radius))
        .unwrap()
        .id;
    p.regions.remove(biggest);
    let report = sampled(&p);
    assert!(report.count(check::COVERAGE).failed > 0, "{report}");
    assert!(report.count(check::STRUCTURE).failed > 0, "{report}");
}

#[test]
fn swapped_active_sets_are_caught() {
    let mut p = partition("traffic2d-N2.json");
    let (a, _, b) = linked(&p);
    let tmp = p.regions[a].active_set.clone();
    p.regions[a].active_set = p.regions[b].active_set.clone();
    p.regions[b].active_set = tmp;
    let report = sampled(&p);
    assert!(report.count(check::KKT).failed > 0, "{report}");
}

#[test]
fn broken_neighbor_link_is_caught() {
    let mut p = partition("traffic2d-N2.json");
    let (k, row, j) = linked(&p);
    // Point the link at some other region.
    let other = (0..p.regions.len()).find(|&x| x != k && x != j).unwrap();
    p.regions[k].neighbors[row] = Some(other);
    let report = sampled(&p);
    assert!(
        report.failures_of(check::NEIGHBORS).any(|f| f
            .location
            .starts_with(&format!("region {k}, facet row {row}"))),
        "{report}"
    );
    // A link removed: the facet claims to be on the boundary.
    let mut p = partition("traffic2d-N2.json");
    p.regions[k].neighbors[row] = None;
    let report = sampled(&p);
    assert!(report.count(check::BOUNDARY).failed > 0, "{report}");
}

#[test]
fn shrunk_polytope_hole_is_caught() {
    let mut p = partition("traffic2d-N2.json");
    let biggest = p
        .regions
        .iter()
        .max_by(|a, b| a.chebyshev_radius.total_cmp(&b.chebyshev_radius))
        .unwrap()
        .id;
    let r = &mut p.regions[biggest];
    let (row, _) = r
        .neighbors
        .iter()
        .enumerate()
        .find(|(_, n)| n.is_some())
        .unwrap();
    // Move one facet inward by half the Chebyshev radius.
    let norm = r.polytope.a.row(row).norm();
    r.polytope.b[row] -= 0.5 * r.chebyshev_radius * norm;
    let report = sampled(&p);
    assert!(
        report.count(check::COVERAGE).failed > 0 || report.count(check::NEIGHBORS).failed > 0,
        "{report}"
    );
    assert!(
        report.failures_of(check::NEIGHBORS).any(|f| f
            .location
            .starts_with(&format!("region {biggest}, facet row {row}"))),
        "{report}"
    );
}

#[test]
fn trace_transitions_match_the_partition() {
    let p = partition("traffic2d-N2.json");
    let qp = &p.problem.problem;
    let (a, b) = feasible_pair(qp, 0);
    let trace = law_trace(qp, &a, &b);
    let tol = Tolerances::default();
    let mut report = Report::new();
    check_trace_regions(&p, &trace, &tol, "path", &mut report);
    assert!(report.ok(), "{report}");
    assert!(report.count(check::TRANSITION).checked >= 2, "{report}");
    assert!(report.count(check::REGION).checked >= 2, "{report}");
    // A wrong event row no longer names the facet crossed.
    let mut bad = trace.clone();
    let k = bad
        .steps
        .iter()
        .position(|s| matches!(s.event, empc::trace::TraceEvent::Added { .. }))
        .unwrap();
    let other = qp
        .qp_rows()
        .find(|&r| !bad.steps[k].active_set.contains(r) && !bad.steps[k + 1].active_set.contains(r))
        .unwrap();
    bad.steps[k].event = empc::trace::TraceEvent::Added { row: other };
    let mut report = Report::new();
    check_trace_regions(&p, &bad, &tol, "path", &mut report);
    assert!(report.count(check::TRANSITION).failed > 0, "{report}");
}

fn certified(p: &Partition) -> Report {
    let mut report = Report::new();
    empc_verify::certified::check_partition_certified(
        p,
        &Tolerances::default(),
        &Default::default(),
        &mut report,
    )
    .unwrap();
    report
}

mod certified_checks {
    use super::*;
    use empc_verify::certified::check as cert;

    #[test]
    fn clean_partitions_certify_clean() {
        for name in [
            "traffic2d-N2.json",
            "traffic2d-P0-N3.json",
            "dblint-N5.json",
            "rand4x2-s4-N2.json",
        ] {
            let p = partition(name);
            let report = certified(&p);
            assert!(report.ok(), "{name}:\n{report}");
            assert_eq!(report.count(cert::LAW).checked, p.regions.len());
            assert!(report.count(cert::FACETS).checked > 0);
            assert!(
                report.count(cert::OVERLAP).checked > 0,
                "{name}: no candidate pairs"
            );
        }
    }

    #[test]
    fn each_corruption_fails_its_certified_check() {
        let clean = partition("traffic2d-N2.json");
        let (k, row, j) = linked(&clean);
        // Perturbed law.
        let mut p = clean.clone();
        p.regions[k].law.offset[0] += 1e-3;
        assert!(certified(&p).count(cert::LAW).failed > 0);
        // Swapped active sets: the laws no longer match their sets.
        let mut p = clean.clone();
        let tmp = p.regions[k].active_set.clone();
        p.regions[k].active_set = p.regions[j].active_set.clone();
        p.regions[j].active_set = tmp;
        let r = certified(&p);
        assert!(r.count(cert::LAW).failed >= 2, "{r}");
        // Broken link: a facet claimed to be on the boundary.
        let mut p = clean.clone();
        p.regions[k].neighbors[row] = None;
        assert!(certified(&p).count(cert::BOUNDARY).failed > 0);
        // Broken link: pointing elsewhere still certifies only if the true
        // neighbours cover the facet; the stored polytopes are unchanged, so
        // coverage holds by the set difference and the link error is the
        // sampled check's (partition.neighbors) to report.
        // Shrunk polytope: a hole, and the polytope is not its critical region.
        let mut p = clean.clone();
        let norm = p.regions[k].polytope.a.row(row).norm();
        p.regions[k].polytope.b[row] -= 0.5 * p.regions[k].chebyshev_radius * norm;
        let r = certified(&p);
        assert!(r.count(cert::POLYTOPE).failed > 0, "{r}");
        assert!(r.count(cert::FACETS).failed > 0, "{r}");
        // Grown polytope: overlap with the neighbour.
        let mut p = clean.clone();
        p.regions[k].polytope.b[row] += 0.5 * p.regions[j].chebyshev_radius * norm;
        let r = certified(&p);
        assert!(r.count(cert::OVERLAP).failed > 0, "{r}");
        // Dropped region: the neighbours' facets are uncovered.
        let mut p = clean.clone();
        p.regions.truncate(p.regions.len() - 1);
        let count = p.regions.len();
        for r in &mut p.regions {
            for n in &mut r.neighbors {
                if n.is_some_and(|x| x >= count) {
                    *n = None;
                }
            }
        }
        let r = certified(&p);
        assert!(r.count(cert::BOUNDARY).failed > 0, "{r}");
    }
}
