//! The search tree answers what the linear scan answers: at
//! seeded theta in a box reaching beyond the feasible parameter set, and at
//! theta placed just inside and just outside the containment tolerance of
//! region boundaries (where the previous trees said "outside" while the scan
//! found a region), the tree says "outside" exactly where the scan does, and
//! otherwise gives the scan's region or one whose law gives the same z to
//! 1e-12. On a generated problem of 1,176 regions and, by proptest, on small
//! generated problems of several sizes.

use empc::generators::{random_mpqp, RandomMpqpSize};
use empc::{MpqpFile, Tolerances};
use empc_regions::{explore_file, ExploreOptions, Partition, SearchTree};
use empc_testkit::{ChaCha8Rng, Rng};
use nalgebra::DVector;
use proptest::prelude::*;

/// A seeded unit direction: components uniform in [-1/2, 1/2), normalised.
fn direction(rng: &mut ChaCha8Rng, p: usize) -> DVector<f64> {
    let d = DVector::from_fn(p, |_, _| rng.random::<f64>() - 0.5);
    let norm = d.norm();
    if norm > 0.0 {
        d / norm
    } else {
        DVector::from_element(p, 1.0 / (p as f64).sqrt())
    }
}

fn generated(variables: usize, rows: usize, parameters: usize, seed: u64) -> Partition {
    let size = RandomMpqpSize {
        variables,
        rows,
        parameters,
        seed,
    };
    let (qp, _) = random_mpqp(size).expect("a valid generated problem");
    let file = MpqpFile::new(format!("gen-{seed}"), "tree test", qp);
    explore_file(&file, &ExploreOptions::default(), &mut |_| {}).expect("explores")
}

/// The largest violation of theta over region `id`'s rows, each in units of
/// the scan's allowance for that row (`primal_feasibility * row_scale`).
fn violation_in_allowances(part: &Partition, id: usize, theta: &DVector<f64>) -> f64 {
    let tol = Tolerances::default();
    let poly = &part.regions[id].polytope;
    let v = &poly.a * theta;
    (0..poly.len())
        .map(|i| {
            let allowance =
                tol.primal_feasibility * Tolerances::row_scale(poly.a.row(i).norm(), poly.b[i]);
            (v[i] - poly.b[i]) / allowance
        })
        .fold(f64::NEG_INFINITY, f64::max)
}

/// Theta near region boundaries: from each region's Chebyshev center along
/// seeded directions to where the region ends, then past that point by a
/// fraction of the scan's allowance (both inside and outside the band).
fn boundary_points(part: &Partition, rng: &mut ChaCha8Rng, per_region: usize) -> Vec<DVector<f64>> {
    let tol = Tolerances::default();
    let p = part.problem.problem.p();
    let mut points = Vec::new();
    for r in &part.regions {
        let poly = &r.polytope;
        for _ in 0..per_region {
            let d = direction(rng, p);
            let at = &poly.a * &r.chebyshev_center;
            let along = &poly.a * &d;
            // The exit row: the smallest step to a row's hyperplane.
            let Some((row, t)) = (0..poly.len())
                .filter(|&i| along[i] > 0.0)
                .map(|i| (i, (poly.b[i] - at[i]) / along[i]))
                .min_by(|x, y| x.1.total_cmp(&y.1))
            else {
                continue;
            };
            let exit = &r.chebyshev_center + &d * t;
            let allowance = tol.primal_feasibility
                * Tolerances::row_scale(poly.a.row(row).norm(), poly.b[row])
                / along[row];
            for fraction in [0.5, 0.99, 1.01, 2.0] {
                points.push(&exit + &d * (fraction * allowance));
            }
        }
    }
    points
}

/// Seeded theta in the regions' box widened by a fifth on each side.
fn box_points(part: &Partition, rng: &mut ChaCha8Rng, count: usize) -> Vec<DVector<f64>> {
    let (lo, hi) = part.ball_box();
    empc_testkit::widened_box_points(&lo, &hi, 0.2, count, rng)
        .into_iter()
        .map(DVector::from_vec)
        .collect()
}

/// Counts (inside, outside, band points where the scan needed its
/// tolerance); panics on the first disagreement.
fn assert_tree_is_the_scan(
    part: &Partition,
    tree: &SearchTree,
    points: &[DVector<f64>],
) -> (usize, usize, usize) {
    let tol = Tolerances::default();
    let (mut inside, mut outside, mut band) = (0, 0, 0);
    for theta in points {
        let scan = part.locate_linear(theta, &tol);
        let found = tree.locate(theta.as_slice(), &tol);
        match (scan, found) {
            (None, None) => outside += 1,
            (Some(s), Some(t)) => {
                inside += 1;
                if violation_in_allowances(part, s, theta) > 0.0 {
                    band += 1;
                }
                let (zs, zt) = (part.regions[s].primal(theta), part.regions[t].primal(theta));
                for (a, b) in zs.iter().zip(zt.iter()) {
                    assert!(
                        (a - b).abs() <= 1e-12 * a.abs().max(1.0),
                        "theta {theta}: scan region {s} gives {a}, tree region {t} {b}"
                    );
                }
            }
            (s, t) => panic!(
                "theta {theta}: scan {s:?}, tree {t:?} (violation of the scan's region: {:?} allowances)",
                s.map(|s| violation_in_allowances(part, s, theta))
            ),
        }
    }
    (inside, outside, band)
}

#[test]
fn tree_is_the_scan_on_a_generated_problem_of_over_a_thousand_regions() {
    // docs/regions.md: --variables 8 --parameters 4 --rows 20 --seed 6.
    let part = generated(8, 20, 4, 6);
    assert!(part.incomplete.is_none());
    assert!(part.regions.len() >= 1000, "{} regions", part.regions.len());
    let tree = SearchTree::build(&part.regions, &Tolerances::default());
    // A query's worst case against the scan's (every row of every region):
    // the adjacency walk took 10.6 us at 3,550 regions, the scan 314 us.
    let scan_rows: usize = part.regions.iter().map(|r| r.polytope.len()).sum();
    let stats = tree.stats();
    assert!(
        stats.worst_case_comparisons * 20 <= scan_rows,
        "worst case {} comparisons, depth {}, against {scan_rows} rows of the scan",
        stats.worst_case_comparisons,
        stats.depth
    );
    let mut rng = empc_testkit::rng(6);
    let mut points = box_points(&part, &mut rng, 4000);
    points.extend(boundary_points(&part, &mut rng, 1));
    let (inside, outside, band) = assert_tree_is_the_scan(&part, &tree, &points);
    assert!(
        inside > 1000 && outside > 1000,
        "{inside} inside, {outside} outside"
    );
    assert!(band > 100, "only {band} points in the tolerance band");
}

proptest! {
    #![proptest_config(empc_testkit::proptest_config(12, 13))]

    #[test]
    fn tree_is_the_scan_on_small_generated_problems(
        variables in 2usize..6,
        rows in 4usize..12,
        parameters in 2usize..4,
        seed in 0u64..1000,
    ) {
        let part = generated(variables, rows, parameters, seed);
        prop_assume!(part.incomplete.is_none());
        let tree = SearchTree::build(&part.regions, &Tolerances::default());
        let mut rng = empc_testkit::rng(seed);
        let mut points = box_points(&part, &mut rng, 500);
        points.extend(boundary_points(&part, &mut rng, 4));
        assert_tree_is_the_scan(&part, &tree, &points);
    }
}
