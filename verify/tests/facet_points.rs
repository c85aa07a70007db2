//! The sampled checks' facet point lies on its face, also on a slab.
//!
//! The fixture is a region of the explorer's partition of a generated
//! 5-parameter problem (its note says which): a slab of Chebyshev radius
//! 3.2e-7 against a face of the parameter box at |theta| ~ 660, whose
//! facets are wide (radius ~4 within their hyperplanes). Posed with the
//! facet's equality as two rows, the LP's point lay 5.5 away from the face
//! and three correct neighbour links were reported wrong.

use empc::Tolerances;
use empc_verify::partition::facet_point;
use nalgebra::{DMatrix, DVector};

#[test]
fn the_facet_point_of_a_slab_lies_on_its_face() {
    let text = include_str!("data/slab-facet.json");
    let doc: serde_json::Value = serde_json::from_str(text).unwrap();
    let rows: Vec<Vec<f64>> = serde_json::from_value(doc["A"].clone()).unwrap();
    let b: Vec<f64> = serde_json::from_value(doc["b"].clone()).unwrap();
    let (m, p) = (rows.len(), rows[0].len());
    let a = DMatrix::from_fn(m, p, |i, j| rows[i][j]);
    let b = DVector::from_vec(b);
    let tol = Tolerances::default();
    let (point, radius) = facet_point(&a, &b, 0, 1e3, &tol).expect("a face");
    // On the facet's hyperplane, inside every other row.
    let scale = point.amax().max(1.0);
    let on_plane = ((a.row(0) * &point)[0] - b[0]).abs() / a.row(0).norm();
    assert!(on_plane <= 1e-9 * scale, "{on_plane:e} off the hyperplane");
    for k in 1..m {
        let slack = (b[k] - (a.row(k) * &point)[0]) / a.row(k).norm();
        assert!(slack >= -1e-9 * scale, "row {k} violated by {:e}", -slack);
    }
    // The face's in-plane radius, as HiGHS gives it (3.9596).
    assert!((radius - 3.9596).abs() < 1e-3, "radius {radius}");
}
