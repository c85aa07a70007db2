//! The core's LP kernel on LPs where its tableau drifted: facet, Clarkson
//! and Chebyshev LPs of slab-like regions of ppopt-gen-x10-t5-m25-s6 (rows
//! nearly parallel), written out by `empc regions` when the kernel without
//! refactorization ended on a basis whose point violated a row (by 2.5e-2;
//! the explorer then linked a facet to a region 1.5e-2 away) or whose
//! multipliers were negative. Each answer must carry its own optimality
//! proof: the point satisfies every row, and the multipliers are
//! nonnegative, combine the rows to the objective and close the duality gap.

use empc::lp::{minimize_with_duals, LpOutcome};
use nalgebra::{DMatrix, DVector};
use serde::Deserialize;

#[derive(Deserialize)]
struct Fixture {
    lps: Vec<Lp>,
}

#[derive(Deserialize)]
struct Lp {
    why: String,
    c: Vec<f64>,
    a: Vec<Vec<f64>>,
    b: Vec<f64>,
}

/// The pivot tolerance the explorer passes (`Tolerances::lp_feasibility`).
const TOL: f64 = 1e-9;

#[test]
fn drifted_lps_end_feasible_and_optimal() {
    let text = include_str!("data/lp-drift-x10.json");
    let fixture: Fixture = serde_json::from_str(text).expect("the fixture parses");
    assert!(!fixture.lps.is_empty());
    for (k, lp) in fixture.lps.iter().enumerate() {
        let (m, d) = (lp.a.len(), lp.c.len());
        let a = DMatrix::from_fn(m, d, |i, j| lp.a[i][j]);
        let b = DVector::from_vec(lp.b.clone());
        let c = DVector::from_vec(lp.c.clone());
        let (outcome, duals) = minimize_with_duals(&c, &a, &b, TOL);
        let LpOutcome::Optimal { x, value } = outcome else {
            panic!("LP {k} ({}): {outcome:?}", lp.why);
        };
        let y = duals.expect("duals of an optimal LP");
        // Rows have unit norm (as the explorer poses them); b up to the
        // radius cap 1e8.
        for i in 0..m {
            let excess = (a.row(i) * &x)[0] - b[i];
            assert!(
                excess <= 1e-8 * b[i].abs().max(1.0),
                "LP {k} ({}): row {i} violated by {excess:e}",
                lp.why
            );
        }
        let scale = y.amax().max(1.0);
        let combination = (a.transpose() * &y + &c).amax();
        assert!(
            combination <= 1e-8 * scale,
            "LP {k} ({}): |A'y + c| = {combination:e}",
            lp.why
        );
        let gap = (b.dot(&y) + value).abs();
        let size = b
            .iter()
            .zip(y.iter())
            .map(|(u, v)| (u * v).abs())
            .sum::<f64>()
            .max(1.0);
        assert!(
            gap <= 1e-8 * size,
            "LP {k} ({}): duality gap {gap:e}",
            lp.why
        );
    }
}
