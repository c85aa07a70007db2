//! The region explorer on every shared problem, checked by dense sampling
//! against Clarabel (empc-verify's reference solver): every sample where
//! QP(theta) is feasible lies in a region, in the interior of at most one,
//! and the law of its region satisfies KKT there and equals Clarabel's z.
//! Also: graph and combinatorial enumeration agree, output does not depend
//! on the thread count, and the partition file round-trips.

use empc::kkt::kkt_residuals;
use empc::{MpqpFile, Tolerances};
use empc_regions::{explore_file, Algorithm, ExploreOptions, Partition};
use empc_testkit::Rng;
use empc_verify::reference::{ReferenceOutcome, ReferenceSolver};
use nalgebra::DVector;

fn shared(name: &str) -> MpqpFile {
    empc_testkit::read_shared("problems", &format!("{name}.json"))
}

fn all_shared() -> Vec<MpqpFile> {
    empc_testkit::shared_files("problems")
        .iter()
        .map(|p| MpqpFile::read(p, &Tolerances::default()).unwrap())
        .collect()
}

fn explore_with(file: &MpqpFile, algorithm: Algorithm, tol: Tolerances) -> Partition {
    let options = ExploreOptions {
        algorithm,
        tolerances: tol,
        ..ExploreOptions::default()
    };
    explore_file(file, &options, &mut |_| {}).unwrap_or_else(|e| panic!("{}: {e}", file.name))
}

/// The box `theta_A theta <= theta_b` of a shared problem (all are boxes).
fn parameter_box(file: &MpqpFile) -> (Vec<f64>, Vec<f64>) {
    let qp = &file.problem;
    let p = qp.p();
    let mut lo = vec![f64::NEG_INFINITY; p];
    let mut hi = vec![f64::INFINITY; p];
    for i in 0..qp.q() {
        let row = qp.theta_a().row(i);
        let nonzero: Vec<usize> = (0..p).filter(|&j| row[j] != 0.0).collect();
        assert_eq!(nonzero.len(), 1, "{}: Theta is not a box", file.name);
        let j = nonzero[0];
        let v = qp.theta_b()[i] / row[j];
        if row[j] > 0.0 {
            hi[j] = hi[j].min(v);
        } else {
            lo[j] = lo[j].max(v);
        }
    }
    (lo, hi)
}

/// Sampling against Clarabel; returns the number of feasible samples.
fn check_by_sampling(file: &MpqpFile, partition: &Partition, samples: usize, seed: u64) -> usize {
    let tol = Tolerances::default();
    let qp = &file.problem;
    let mut reference = ReferenceSolver::new(qp, &tol).unwrap();
    let (lo, hi) = parameter_box(file);
    // Every other sample from the box around the regions' Chebyshev balls,
    // so that tiny feasible sets (traffic2d-N5) are sampled too.
    let (balls_lo, balls_hi) = partition.ball_box();
    let near_lo: Vec<f64> = balls_lo.iter().zip(&lo).map(|(b, l)| b.max(*l)).collect();
    let near_hi: Vec<f64> = balls_hi.iter().zip(&hi).map(|(b, h)| b.min(*h)).collect();
    let mut rng = empc_testkit::rng(seed);
    let mut feasible = 0;
    for k in 0..samples {
        let (a, b) = if k % 2 == 0 {
            (&lo, &hi)
        } else {
            (&near_lo, &near_hi)
        };
        let theta = DVector::from_fn(qp.p(), |j, _| a[j] + (b[j] - a[j]) * rng.random::<f64>());
        let scale = 1.0_f64.max(theta.amax());
        let deep: Vec<usize> = partition
            .regions
            .iter()
            .filter(|r| r.polytope.interior_distance(&theta) > tol.facet_step * scale)
            .map(|r| r.id)
            .collect();
        assert!(
            deep.len() <= 1,
            "{}: theta {theta:?} in the interiors of regions {deep:?}",
            file.name
        );
        match reference.solve(&theta).unwrap() {
            ReferenceOutcome::Solved(sol) => {
                feasible += 1;
                let id = partition.locate(&theta, &tol).unwrap_or_else(|| {
                    panic!("{}: feasible theta {theta:?} lies in no region", file.name)
                });
                assert_eq!(
                    partition.regions[partition.locate_linear(&theta, &tol).unwrap()]
                        .primal(&theta),
                    partition.regions[id].primal(&theta),
                    "{}: walk and scan disagree at {theta:?}",
                    file.name
                );
                let region = &partition.regions[id];
                let z = region.primal(&theta);
                let lambda = region.dual(&theta);
                let residuals = kkt_residuals(qp, &theta, &z, &region.active_set, &lambda);
                assert!(
                    residuals.max() <= tol.kkt,
                    "{}: region {id} law fails KKT at {theta:?}: {residuals:?}",
                    file.name
                );
                if sol.polished {
                    let gap = (&z - &sol.z).amax() / 1.0_f64.max(sol.z.amax());
                    assert!(
                        gap <= tol.agreement,
                        "{}: region {id} z differs from Clarabel by {gap:.2e} at {theta:?}",
                        file.name
                    );
                } else {
                    // Clarabel's raw iterate (its polishing did not certify
                    // an active set): the law, which passed KKT, must be at
                    // least as good. Seen on dblint-N10, where the iterate
                    // differs by 2e-4 with a higher objective.
                    let ours = qp.objective(&z, &theta);
                    let theirs = qp.objective(&sol.z, &theta);
                    assert!(
                        ours <= theirs + tol.agreement * 1.0_f64.max(theirs.abs()),
                        "{}: region {id} objective {ours} above Clarabel's {theirs} at {theta:?}",
                        file.name
                    );
                }
            }
            ReferenceOutcome::Infeasible { .. } => {
                assert!(
                    deep.is_empty(),
                    "{}: infeasible theta {theta:?} deep inside region {deep:?}",
                    file.name
                );
            }
            ReferenceOutcome::Inconclusive { .. } => {}
        }
    }
    feasible
}

/// Every shared problem: the graph count equals the file's consensus count
/// (traffic2d-N5 has none: PPOPT's runs gave 1 or 2; gen-x6 is checked in
/// its own test) and dense sampling confirms the partition.
#[test]
fn graph_exploration_matches_consensus_and_sampling() {
    for file in all_shared() {
        let partition = explore_with(&file, Algorithm::Graph, Tolerances::default());
        assert_eq!(partition.stats.unresolved_facets, 0, "{}", file.name);
        let truth = file
            .truth
            .as_ref()
            .and_then(|t| t.get("regions"))
            .and_then(|v| v.as_u64());
        match (file.name.as_str(), truth) {
            ("ppopt-gen-x6-t3-m15-s2", _) => {}
            (_, Some(t)) => assert_eq!(partition.regions.len() as u64, t, "{}", file.name),
            ("traffic2d-N5", None) => assert_eq!(partition.regions.len(), 2),
            (name, None) => panic!("{name}: no consensus count"),
        }
        let feasible = check_by_sampling(&file, &partition, 150, 7);
        assert!(feasible > 0, "{}: no feasible sample", file.name);
    }
}

/// ppopt-gen-x6: PPOPT's 367 regions include one whose Chebyshev radius is
/// about 2.8e-8 (Theta is the box |theta_i| <= 145). At the default
/// `min_radius` (1e-9) the explorer reports 367; at 1e-7 that region is not
/// full-dimensional and it reports 366.
#[test]
fn gen_x6_counts_depend_only_on_min_radius() {
    let file = shared("ppopt-gen-x6-t3-m15-s2");
    let default = explore_with(&file, Algorithm::Graph, Tolerances::default());
    let coarse_tol = Tolerances {
        min_radius: 1e-7,
        ..Tolerances::default()
    };
    let coarse = explore_with(&file, Algorithm::Graph, coarse_tol);
    assert_eq!(default.regions.len(), 367);
    assert_eq!(coarse.regions.len(), 366);
    let thin: Vec<f64> = default
        .regions
        .iter()
        .map(|r| r.chebyshev_radius)
        .filter(|&r| r <= coarse_tol.min_radius)
        .collect();
    assert_eq!(thin.len(), 1, "{thin:?}");
    check_by_sampling(&file, &default, 300, 11);
}

/// Graph and combinatorial enumeration find the same regions: equal counts,
/// and each graph region's Chebyshev center lies in a combinatorial region
/// with the same law there.
#[test]
fn graph_and_combinatorial_agree() {
    let tol = Tolerances::default();
    for name in [
        "ppopt-factory",
        "ppopt-portfolio8",
        "ppopt-gen-x4-t2-m10-s1",
        "dblint-N5",
        "traffic2d-N1",
        "traffic2d-N2",
        "traffic2d-N3",
        "traffic2d-P0-N3",
        "traffic2d-eqcycle-N3",
        "traffic2d-x0toN-N3",
        "rand4x2-s4-N2",
    ] {
        let file = shared(name);
        let graph = explore_with(&file, Algorithm::Graph, tol);
        let comb = explore_with(&file, Algorithm::Combinatorial, tol);
        assert_eq!(graph.regions.len(), comb.regions.len(), "{name}");
        for r in &graph.regions {
            let c = &r.chebyshev_center;
            let other = comb
                .locate_linear(c, &tol)
                .unwrap_or_else(|| panic!("{name}: graph region {} not covered", r.id));
            let gap = (r.primal(c) - comb.regions[other].primal(c)).amax();
            assert!(gap <= tol.agreement, "{name}: laws differ by {gap:.2e}");
        }
    }
}

/// Region ids, neighbours and laws do not depend on the thread count.
#[test]
fn output_is_the_same_with_two_threads() {
    let file = shared("rand4x2-s4-N2");
    let run = |threads| {
        let options = ExploreOptions {
            threads,
            ..ExploreOptions::default()
        };
        let mut value = explore_file(&file, &options, &mut |_| {})
            .unwrap()
            .to_value();
        value.as_object_mut().unwrap().remove("stats");
        value
    };
    assert_eq!(run(1), run(2));
}

/// Writing and reading a partition keeps every region; point location on
/// the read partition gives the same regions.
#[test]
fn partition_file_round_trips() {
    let tol = Tolerances::default();
    let file = shared("traffic2d-P0-N3");
    let partition = explore_with(&file, Algorithm::Graph, tol);
    let dir = std::env::temp_dir().join(format!("empc-regions-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("partition.json");
    partition.write(&path).unwrap();
    let back = Partition::read(&path).unwrap();
    assert_eq!(back.regions, partition.regions);
    assert_eq!(back.stats, partition.stats);
    assert_eq!(back.problem.problem, partition.problem.problem);
    for r in &partition.regions {
        assert_eq!(back.locate(&r.chebyshev_center, &tol), Some(r.id));
    }
    std::fs::remove_dir_all(&dir).ok();
}
