//! Seams of round-off far from the origin: rows of two laws meet to
//! round-off times |theta| where they are evaluated, so a facet at
//! |theta| ~ 1e3 on a plane through the origin may lie a few 1e-6 short of
//! its neighbour. `certified.facets` holds such a gap (below 1e-8 times
//! |theta|) within tolerance and still fails on a gap of 1e-4.

mod common;

use common::load;
use empc::{Mpqp, MpqpData, Tolerances};
use empc_regions::{explore, ExploreOptions, Partition};
use empc_verify::certified::{check as cert, check_partition_certified, CertifyOptions};
use empc_verify::Report;
use nalgebra::DVector;

/// The problem in the parameter t = theta - c.
fn translated(qp: &Mpqp, c: &DVector<f64>) -> Mpqp {
    let d = qp.data();
    let data = MpqpData {
        h: d.h.clone(),
        // f + F theta = (f + F c) + F t; w + S theta = (w + S c) + S t.
        f: &d.f + &d.f_theta * c,
        f_theta: d.f_theta.clone(),
        g: d.g.clone(),
        w: &d.w + &d.s_theta * c,
        s_theta: d.s_theta.clone(),
        equalities: d.equalities.clone(),
        theta_b: &d.theta_b - &d.theta_a * c,
        theta_a: d.theta_a.clone(),
    };
    Mpqp::new(data, &Tolerances::default()).unwrap()
}

fn facet_failures(p: &Partition) -> usize {
    let mut report = Report::new();
    check_partition_certified(
        p,
        &Tolerances::default(),
        &CertifyOptions::default(),
        &mut report,
    )
    .unwrap();
    report.count(cert::FACETS).failed
}

#[test]
fn a_seam_far_from_the_origin_is_no_hole_but_a_wider_gap_is() {
    let qp = load("traffic2d-N2.json").problem;
    let clean = explore(&qp, &ExploreOptions::default()).unwrap();
    // A facet with a neighbour, its plane u theta = h and a direction v in it.
    let (k, row) = clean
        .regions
        .iter()
        .find_map(|r| {
            r.neighbors
                .iter()
                .position(Option::is_some)
                .map(|row| (r.id, row))
        })
        .expect("a linked facet");
    let a = clean.regions[k].polytope.a.row(row).transpose();
    let u = &a / a.norm();
    let h = clean.regions[k].polytope.b[row] / a.norm();
    let v = DVector::from_vec(vec![-u[1], u[0]]);
    // In t = theta - c the plane passes through the origin and the facet
    // lies about 1e3 from it.
    let c = &u * h - &v * 1e3;
    let qp = translated(&qp, &c);
    let clean = explore(&qp, &ExploreOptions::default()).unwrap();
    assert_eq!(facet_failures(&clean), 0);
    // The same facet in t: the linked row whose plane passes nearest the origin.
    let (k, row) = clean
        .regions
        .iter()
        .flat_map(|r| {
            (0..r.polytope.len())
                .filter(|&i| r.neighbors[i].is_some())
                .map(move |i| (r.id, i))
        })
        .min_by(|&(x, i), &(y, j)| {
            let off = |k: usize, i: usize| {
                let p = &clean.regions[k].polytope;
                p.b[i].abs() / p.a.row(i).norm()
            };
            off(x, i).total_cmp(&off(y, j))
        })
        .unwrap();
    let poly = &clean.regions[k].polytope;
    let norm = poly.a.row(row).norm();
    assert!(
        poly.b[row].abs() / norm < 1.0,
        "the plane passes near the origin"
    );
    let far = clean.regions[k].chebyshev_center.amax();
    assert!(far > 500.0, "the facet lies far from the origin: {far}");
    // A gap of 3e-6: beyond the containment band (1e-6 of the row's
    // offset, here below 1), within the seam (1e-8 times |theta| ~ 1e3).
    let mut p = clean.clone();
    p.regions[k].polytope.b[row] -= 3e-6 * norm;
    assert_eq!(facet_failures(&p), 0, "a seam of 3e-6 at |theta| {far}");
    let mut p = clean.clone();
    p.regions[k].polytope.b[row] -= 1e-4 * norm;
    assert!(facet_failures(&p) > 0, "a gap of 1e-4 at |theta| {far}");
}
