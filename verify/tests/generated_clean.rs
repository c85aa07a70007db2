//! The explorer's partitions of generated problems of PPOPT's family
//! (`empc example random`) pass every check of `empc verify --certify`:
//! paths of the online solver, sampled and certified partition checks.
//!
//! Each seed below once failed, on a correct or a nearly correct
//! partition, for a reason a fix in the explorer or the judge removed (the
//! note names it). The problems are generated here, not read: the family's
//! generator is part of the product.

use empc::generators::{random_mpqp, RandomMpqpSize};
use empc::MpqpFile;
use empc_regions::{explore_file, ExploreOptions};
use empc_verify::run::{run_checks, RunOptions};

/// Explores and certifies the problem; returns the exploration's count of
/// facets whose neighbour only a room probe found.
fn verify_generated(variables: usize, rows: usize, parameters: usize, seed: u64) -> usize {
    let size = RandomMpqpSize {
        variables,
        rows,
        parameters,
        seed,
    };
    let (qp, _) = random_mpqp(size).unwrap();
    let name = format!("gen-x{variables}-t{parameters}-m{rows}-s{seed}");
    let file = MpqpFile::new(name.clone(), "generated", qp);
    let partition = explore_file(&file, &ExploreOptions::default(), &mut |_| {}).unwrap();
    assert!(partition.incomplete.is_none(), "{name}: incomplete");
    let options = RunOptions {
        certify: true,
        ..RunOptions::default()
    };
    let outcome = run_checks(&file, Some(&partition), Vec::new(), &options).unwrap();
    assert!(
        outcome.report.ok(),
        "{name} ({} regions): {}",
        partition.regions.len(),
        outcome.report
    );
    partition.stats.by_room_probe
}

/// x8-t4-m20, seed 22 (a thin feasible parameter set in a corner of a box
/// of 193; f = 0 and F = 0, as in the whole family). Before: 212 regions
/// and 26 failures:
/// - 13 facets not covered: wedges of radius up to 5e-6 across a facet,
///   thinner than half the probe step, were rejected as lying on the
///   facet's own side (the explorer now also accepts a region whose
///   Chebyshev ball lies beyond the facet; 227 regions);
/// - 2 holes at sampled parameters outside Theta (the sampler's LPs took
///   their units from the 1e7 bounds on z);
/// - 3 regions where Clarabel ends at complementarity 1e-4 (now the
///   region's active set seeds the polish);
/// - 8 stationarity residuals of 0.35 at z = 1e-15 where z = 0 is optimal
///   (now measured against the path's largest terms too).
#[test]
fn x8_t4_m20_seed_22_verifies_clean() {
    verify_generated(8, 20, 4, 22);
}

/// x8-t4-m20, seed 1 (3,412 regions). Before: two law jumps of 1.9e-5
/// across a facet where a wedge of radius 3e-10 (below `min_radius`, so no
/// region) lies between the two regions; both laws are KKT points there,
/// which the continuity check now accepts.
#[test]
fn x8_t4_m20_seed_1_verifies_clean() {
    verify_generated(8, 20, 4, 1);
}

/// x8-t4-m20, seed 17 (785 regions). Before: two facets called boundaries
/// of the feasible parameter set (every probe's QP infeasible) with a
/// region across them (`partition.boundary`: missing links). The regions
/// across are slivers between the facet and the set's boundary, shallower
/// than the closest probe's step at the facet's center (2.9e-7 deep at
/// |theta| ~ 340 elsewhere on the facet); the explorer now probes where an
/// LP finds room across before it calls a facet a boundary.
#[test]
fn x8_t4_m20_seed_17_verifies_clean() {
    let by_room = verify_generated(8, 20, 4, 17);
    assert!(by_room >= 2, "the room probe found {by_room} neighbours");
}
