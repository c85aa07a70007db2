//! No false alarm on a correct partition of a badly scaled problem: the
//! explorer's partition of a shared problem, mapped exactly onto a copy
//! whose rows are multiplied by 1e+-6 and whose parameters by 1e6 or 1e-6
//! (`ScaledCopy::partition`), passes every sampled check, and each check
//! ran. The same copies with a corrupted law or a hole still fail.

mod common;

use common::load;
use empc::Tolerances;
use empc_regions::{explore_file, ExploreOptions, Partition};
use empc_verify::partition::{check, check_partition_sampled, SampleOptions};
use empc_verify::strategies::ScaledCopy;
use empc_verify::Report;
use nalgebra::DVector;

fn sampled(p: &Partition) -> Report {
    let options = SampleOptions {
        samples: 60,
        boundary_samples: 15,
        seed: 5,
        ..SampleOptions::default()
    };
    let mut report = Report::new();
    check_partition_sampled(p, &Tolerances::default(), &options, &mut report).unwrap();
    report
}

/// The copies of one partition: rows x1e+-6 (alternating), variables
/// x1e+-3, parameters x1e6 and x1e-6 (all alike, so that Chebyshev balls
/// map onto balls).
fn scaled_partitions(name: &str) -> Vec<(String, Partition)> {
    let file = load(name);
    let original = explore_file(&file, &ExploreOptions::default(), &mut |_| {}).unwrap();
    let qp = &file.problem;
    let alt =
        |len: usize, x: f64| DVector::from_fn(len, |i, _| if i % 2 == 0 { x } else { 1.0 / x });
    [1e6, 1e-6]
        .into_iter()
        .map(|parameter| {
            let copy = ScaledCopy::new(
                qp,
                alt(qp.m(), 1e6),
                alt(qp.n(), 1e3),
                DVector::from_element(qp.p(), parameter),
            )
            .unwrap();
            (
                format!("{name}, rows x1e+-6, variables x1e+-3, parameters x{parameter:e}"),
                copy.partition(&original),
            )
        })
        .collect()
}

/// The sampler's LPs run on an equilibrated copy of the lifted set: on the
/// raw one, the dblint-N5 copy's box collapsed to a point that no region
/// holds and coverage never ran.
#[test]
fn correct_partitions_of_scaled_problems_pass_every_sampled_check() {
    for name in ["traffic2d-N2.json", "dblint-N5.json", "rand4x2-s4-N2.json"] {
        for (label, p) in scaled_partitions(name) {
            let report = sampled(&p);
            assert!(report.ok(), "{label}:\n{report}");
            for c in [
                check::STRUCTURE,
                check::COVERAGE,
                check::OVERLAP_SAMPLED,
                check::LOCATE,
                check::KKT,
                check::REFERENCE_Z,
                check::CONTINUITY,
                check::NEIGHBORS,
                check::BOUNDARY,
            ] {
                assert!(
                    report.count(c).checked > 0,
                    "{label}: {c} never ran\n{report}"
                );
            }
        }
    }
}

#[test]
fn a_wrong_law_in_a_scaled_problem_is_still_caught() {
    for (label, mut p) in scaled_partitions("traffic2d-N2.json") {
        // Region 0's z off by 1e-3 of its size at the region's center.
        let center = p.regions[0].chebyshev_center.clone();
        let size = p.regions[0].law.primal(&center).amax();
        assert!(size > 0.0, "{label}");
        p.regions[0].law.offset.add_scalar_mut(1e-3 * size);
        let report = sampled(&p);
        assert!(
            report.count(check::CONTINUITY).failed > 0 || report.count(check::KKT).failed > 0,
            "{label}:\n{report}"
        );
    }
}

/// A hole in a scaled copy is still seen: the largest region's first
/// linked facet moved inward by half its radius (relative to the copy's
/// own scale) fails coverage or the neighbour check at that facet.
#[test]
fn a_hole_in_a_scaled_problem_is_still_caught() {
    for name in ["traffic2d-N2.json", "dblint-N5.json"] {
        for (label, mut p) in scaled_partitions(name) {
            let biggest = p
                .regions
                .iter()
                .max_by(|a, b| a.chebyshev_radius.total_cmp(&b.chebyshev_radius))
                .unwrap()
                .id;
            let r = &mut p.regions[biggest];
            let row = r.neighbors.iter().position(Option::is_some).unwrap();
            let norm = r.polytope.a.row(row).norm();
            r.polytope.b[row] -= 0.5 * r.chebyshev_radius * norm;
            let report = sampled(&p);
            assert!(
                report.failures_of(check::NEIGHBORS).any(|f| f
                    .location
                    .starts_with(&format!("region {biggest}, facet row {row}"))),
                "{label}:\n{report}"
            );
        }
    }
}
