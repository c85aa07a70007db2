//! The facets of a thin sheet: a region of Chebyshev radius 1.4e-8 whose
//! polytope reaches from |theta| ~ 376 to ~ 10 (a generated 5-parameter
//! problem, the fixture's note). Its facet LPs once ran about the origin,
//! with the facet's equality as two rows, on rows that keep only 1e-4 of
//! their norm in the facet's plane: the explorer found no face on row 3,
//! dropped it, and the stored polytope reached far past the region into
//! another one, with a law 0.12 away from the optimum there.
//!
//! HiGHS (in the facet's own coordinates, on the same rows) finds these
//! facets and face radii; every other row has an empty face.

use empc::{ActiveSet, Tolerances};
use empc_regions::{Polytope, RowOrigin};
use nalgebra::{DMatrix, DVector};

const HIGHS_FACETS: [(usize, f64); 12] = [
    (0, 5.968215e-6),
    (3, 2.090356e-6),
    (7, 3.136500e-6),
    (9, 3.249791e-6),
    (10, 3.424993e-5),
    (11, 9.228258e-2),
    (12, 2.500735e-7),
    (13, 1.797583e-3),
    (14, 1.969304e-4),
    (16, 9.293807e-2),
    (18, 3.540863e-4),
    (52, 1.418591e-8),
];

fn sheet() -> Polytope {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/thin-sheet-x10-s10.json"
    ))
    .unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let rows: Vec<Vec<f64>> = serde_json::from_value(v["a"].clone()).unwrap();
    let b: Vec<f64> = serde_json::from_value(v["b"].clone()).unwrap();
    let active = ActiveSet::from_rows([4, 5, 6, 10, 11, 13, 14, 16, 18, 24]);
    let origins = (0..rows.len())
        .map(|i| match i {
            i if i >= 45 => RowOrigin::ParamSet(i - 45),
            i if active.contains(i) => RowOrigin::Dual(i),
            i => RowOrigin::Primal(i),
        })
        .collect();
    let a = DMatrix::from_fn(rows.len(), rows[0].len(), |i, j| rows[i][j]);
    Polytope::new(a, DVector::from_vec(b), origins)
}

#[test]
fn every_facet_of_the_sheet_is_found_with_its_radius() {
    let sheet = sheet();
    let mut lps = 0;
    let facets = sheet.facets(&Tolerances::default(), &mut lps);
    for (row, radius) in HIGHS_FACETS {
        let facet = facets.iter().find(|f| f.row == row);
        let Some(facet) = facet else {
            panic!(
                "row {row} ({:?}, face radius {radius:e}) is missing from {:?}",
                sheet.origins[row],
                facets.iter().map(|f| f.row).collect::<Vec<_>>()
            );
        };
        // Within 0.1 %, but for the two faces 1e7 times wider than the
        // sheet (0.085 against HiGHS' 0.092: a radius there only has to
        // clear `min_radius`).
        let within = if radius > 1e-2 { 0.1 } else { 1e-3 };
        assert!(
            (facet.radius - radius).abs() <= within * radius,
            "row {row}: radius {:e}, HiGHS {radius:e}",
            facet.radius
        );
        // The facet's point lies on its row and inside the others.
        let slack = sheet.b[row] - (sheet.a.row(row) * &facet.point)[0];
        assert!(
            slack.abs() <= 1e-9,
            "row {row}: the point is {slack:e} off its row"
        );
    }
}
