//! Property tests of the region explorer on random small mpQPs, including
//! degenerate ones built on purpose: duplicate rows, parallel rows, and an
//! implied row (the sum of two others) that is weakly active wherever both
//! are active, so LICQ fails there. Properties: no facet is left
//! unresolved; every sample where Clarabel finds QP(theta) feasible lies in
//! a region whose law passes KKT there; no sample lies in two interiors; the
//! graph and combinatorial enumerations find the same number of regions.

use empc::kkt::kkt_residuals;
use empc::{Mpqp, MpqpData, MpqpFile, Tolerances};
use empc_regions::{explore_file, Algorithm, ExploreOptions, Partition};
use empc_verify::reference::{ReferenceOutcome, ReferenceSolver};
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;

/// How a random problem is made degenerate.
#[derive(Debug, Clone, Copy)]
enum Degeneracy {
    None,
    /// Row 0 repeated exactly.
    Duplicate,
    /// Row 0 scaled by 2 (same half-space).
    Parallel,
    /// Row 0 + row 1 added as a row of its own.
    ImpliedSum,
}

fn problem(
    n: usize,
    rows: Vec<Vec<f64>>,
    s_rows: Vec<Vec<f64>>,
    w: Vec<f64>,
    f_theta: Vec<f64>,
    degeneracy: Degeneracy,
) -> Mpqp {
    let mut g: Vec<Vec<f64>> = rows;
    let mut s: Vec<Vec<f64>> = s_rows;
    let mut w = w;
    match degeneracy {
        Degeneracy::None => {}
        Degeneracy::Duplicate => {
            g.push(g[0].clone());
            s.push(s[0].clone());
            w.push(w[0]);
        }
        Degeneracy::Parallel => {
            g.push(g[0].iter().map(|x| 2.0 * x).collect());
            s.push(s[0].iter().map(|x| 2.0 * x).collect());
            w.push(2.0 * w[0]);
        }
        Degeneracy::ImpliedSum => {
            g.push(g[0].iter().zip(&g[1]).map(|(a, b)| a + b).collect());
            s.push(s[0].iter().zip(&s[1]).map(|(a, b)| a + b).collect());
            w.push(w[0] + w[1]);
        }
    }
    let m = g.len();
    let p = 2;
    let data = MpqpData {
        h: DMatrix::identity(n, n) * 2.0,
        f: DVector::zeros(n),
        f_theta: DMatrix::from_row_slice(n, p, &f_theta[..n * p]),
        g: DMatrix::from_fn(m, n, |i, j| g[i][j]),
        w: DVector::from_vec(w),
        s_theta: DMatrix::from_fn(m, p, |i, j| s[i][j]),
        equalities: vec![],
        theta_a: DMatrix::from_row_slice(4, 2, &[1., 0., 0., 1., -1., 0., 0., -1.]),
        theta_b: DVector::from_vec(vec![1.0; 4]),
    };
    Mpqp::new(data, &Tolerances::default()).expect("valid by construction")
}

fn check(partition: &Partition, qp: &Mpqp, seed: u64) -> Result<(), TestCaseError> {
    let tol = Tolerances::default();
    let mut reference = ReferenceSolver::new(qp, &tol).unwrap();
    let mut state = seed;
    let mut uniform = || {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    for _ in 0..60 {
        let theta = DVector::from_fn(2, |_, _| 2.0 * uniform() - 1.0);
        let deep = partition
            .regions
            .iter()
            .filter(|r| r.polytope.interior_distance(&theta) > tol.facet_step)
            .count();
        prop_assert!(deep <= 1, "theta {theta} in {deep} interiors");
        if let ReferenceOutcome::Solved(_) = reference.solve(&theta).unwrap() {
            let id = partition.locate(&theta, &tol);
            prop_assert!(id.is_some(), "feasible theta {theta} lies in no region");
            let r = &partition.regions[id.unwrap()];
            let res = kkt_residuals(
                qp,
                &theta,
                &r.primal(&theta),
                &r.active_set,
                &r.dual(&theta),
            );
            prop_assert!(res.max() <= tol.kkt, "KKT {res:?} at {theta}");
        }
    }
    Ok(())
}

fn degeneracy() -> impl Strategy<Value = Degeneracy> {
    prop_oneof![
        Just(Degeneracy::None),
        Just(Degeneracy::Duplicate),
        Just(Degeneracy::Parallel),
        Just(Degeneracy::ImpliedSum),
    ]
}

proptest! {
    #![proptest_config(empc_testkit::proptest_config(32, 2024))]

    #[test]
    fn regions_cover_and_satisfy_kkt(
        n in 2usize..4,
        rows in prop::collection::vec(prop::collection::vec(-1.0f64..1.0, 3), 3..6),
        s_rows in prop::collection::vec(prop::collection::vec(-1.0f64..1.0, 2), 6),
        w in prop::collection::vec(0.1f64..1.0, 6),
        f_theta in prop::collection::vec(-2.0f64..2.0, 6),
        kind in degeneracy(),
    ) {
        let m = rows.len();
        let rows: Vec<Vec<f64>> = rows.into_iter().map(|r| r[..n].to_vec()).collect();
        // Rows with a tiny G part would be near-parameter-only; skip them.
        prop_assume!(rows.iter().all(|r| r.iter().map(|x| x * x).sum::<f64>() > 0.01));
        // Keep the random rows well apart (|cos| <= 0.95): nearly parallel
        // pairs make the KKT system of their joint active set so badly
        // conditioned that round-off alone fails the KKT check (a shrunk
        // case with cos = -0.99999999 did). Exact duplicates and parallels
        // come from `kind`, on purpose.
        for a in 0..m {
            for b in (a + 1)..m {
                let dot: f64 = rows[a].iter().zip(&rows[b]).map(|(x, y)| x * y).sum();
                let na: f64 = rows[a].iter().map(|x| x * x).sum::<f64>().sqrt();
                let nb: f64 = rows[b].iter().map(|x| x * x).sum::<f64>().sqrt();
                prop_assume!((dot / (na * nb)).abs() <= 0.95);
            }
        }
        let qp = problem(n, rows, s_rows[..m].to_vec(), w[..m].to_vec(), f_theta, kind);
        let file = MpqpFile::new("random", "", qp.clone());
        let graph = explore_file(&file, &ExploreOptions::default(), &mut |_| {}).unwrap();
        prop_assert_eq!(graph.stats.unresolved_facets, 0);
        check(&graph, &qp, 99)?;
        let options = ExploreOptions { algorithm: Algorithm::Combinatorial, ..ExploreOptions::default() };
        let comb = explore_file(&file, &options, &mut |_| {}).unwrap();
        prop_assert_eq!(graph.regions.len(), comb.regions.len(), "{:?}", kind);
    }
}
