//! The certified checks against mutated partitions: one
//! rhs tightened or loosened by 1e-4 (a thin hole, a thin overlap), a region
//! shifted past the parameter set's boundary, a wrong row origin, a wrong
//! Chebyshev center or radius, a duplicated region; on copies with rows or
//! parameters scaled by 1e6 and 1e-6, a hole and an overlap of 1e-5 of the
//! parameter set's size. And the clean twins: the explorer's partitions,
//! also of those scaled copies, certify clean, with exact certificates
//! counted.

mod common;

use common::load;
use empc::{Mpqp, MpqpData, Tolerances};
use empc_regions::{explore, explore_file, ExploreOptions, Partition, RowOrigin};
use empc_verify::certified::{
    check as cert, check_partition_certified, Certificates, CertifyOptions,
};
use empc_verify::Report;

fn partition(name: &str) -> Partition {
    explore_file(&load(name), &ExploreOptions::default(), &mut |_| {}).unwrap()
}

fn certified(p: &Partition, exact: bool) -> (Report, Certificates) {
    let mut report = Report::new();
    let options = CertifyOptions {
        exact,
        ..CertifyOptions::default()
    };
    let certs =
        check_partition_certified(p, &Tolerances::default(), &options, &mut report).unwrap();
    (report, certs)
}

/// A region, one of its facet rows with a neighbour, and that neighbour.
fn linked(p: &Partition) -> (usize, usize, usize) {
    p.regions
        .iter()
        .find_map(|r| {
            r.neighbors
                .iter()
                .enumerate()
                .find_map(|(row, n)| n.map(|j| (r.id, row, j)))
        })
        .expect("a linked facet")
}

#[test]
fn clean_partitions_certify_clean_with_exact_counts() {
    for name in ["traffic2d-N2.json", "dblint-N5.json", "rand4x2-s4-N2.json"] {
        let p = partition(name);
        let (report, certs) = certified(&p, false);
        assert!(report.ok(), "{name}:\n{report}");
        assert_eq!(report.count(cert::CHEBYSHEV).checked, p.regions.len());
        assert_eq!(report.count(cert::ORIGINS).checked, p.regions.len());
        // Every passed claim is counted once, exact or within tolerance.
        for check in [cert::POLYTOPE, cert::CHEBYSHEV, cert::OVERLAP] {
            let t = certs.0.get(check).copied().unwrap_or_default();
            assert_eq!(
                t.exact + t.tolerance,
                report.count(check).checked,
                "{name} {check}"
            );
        }
        assert!(certs.exact() > 0, "{name}: no exact certificate");
        // --exact fails exactly when some claim holds only within tolerance.
        let (strict, _) = certified(&p, true);
        assert_eq!(
            strict.ok(),
            certs.tolerance_only() == 0,
            "{name}:\n{strict}"
        );
    }
}

#[test]
fn thin_hole_and_thin_overlap_are_caught() {
    let clean = partition("traffic2d-N2.json");
    let (k, row, _) = linked(&clean);
    let mut p = clean.clone();
    p.regions[k].polytope.b[row] -= 1e-4;
    let (r, _) = certified(&p, false);
    assert!(r.count(cert::FACETS).failed > 0, "{r}");
    assert!(r.count(cert::POLYTOPE).failed > 0, "{r}");
    let mut p = clean.clone();
    p.regions[k].polytope.b[row] += 1e-4;
    let (r, _) = certified(&p, false);
    assert!(r.count(cert::OVERLAP).failed > 0, "{r}");
    assert!(r.count(cert::POLYTOPE).failed > 0, "{r}");
}

/// A second copy of one region: every facet of the copy is covered and
/// every law is right, only the overlap claim can see it. The smallest
/// region's copy is found by the pairs that start on a common hyperplane,
/// the largest's by the point that must lie in one region only.
#[test]
fn a_duplicated_region_is_caught() {
    let clean = partition("rand4x2-s4-N2.json");
    let by_radius = |r: &&empc_regions::CriticalRegion| r.chebyshev_radius;
    let smallest = clean
        .regions
        .iter()
        .min_by(|x, y| by_radius(x).total_cmp(&by_radius(y)));
    let largest = clean
        .regions
        .iter()
        .max_by(|x, y| by_radius(x).total_cmp(&by_radius(y)));
    for original in [smallest, largest].map(|r| r.unwrap().id) {
        let mut p = clean.clone();
        let mut copy = p.regions[original].clone();
        copy.id = p.regions.len();
        p.regions.push(copy);
        let (r, _) = certified(&p, false);
        assert!(
            r.count(cert::OVERLAP).failed > 0,
            "copy of {original}:\n{r}"
        );
    }
}

#[test]
fn region_shifted_past_the_parameter_set_is_caught() {
    let clean = partition("traffic2d-N2.json");
    // A region with a facet on the parameter set's boundary, moved outward
    // across it by half its radius: b += A d, center += d.
    let (k, row) = clean
        .regions
        .iter()
        .find_map(|r| {
            (0..r.polytope.len())
                .find(|&i| {
                    r.neighbors[i].is_none()
                        && matches!(r.polytope.origins[i], RowOrigin::ParamSet(_))
                })
                .map(|i| (r.id, i))
        })
        .expect("a region on the parameter set's boundary");
    let mut p = clean.clone();
    let region = &mut p.regions[k];
    let d = region.polytope.a.row(row).transpose() * (0.5 * region.chebyshev_radius);
    region.polytope.b += &region.polytope.a * &d;
    region.chebyshev_center += &d;
    let (r, _) = certified(&p, false);
    assert!(r.count(cert::POLYTOPE).failed > 0, "{r}");
}

#[test]
fn wrong_origin_center_and_radius_are_caught() {
    let clean = partition("traffic2d-N2.json");
    let (k, row, _) = linked(&clean);
    // Wrong origin: the row claims another origin of the same region.
    let mut p = clean.clone();
    let other = p.regions[k].polytope.origins[(row + 1) % p.regions[k].polytope.len()];
    p.regions[k].polytope.origins[row] = other;
    let (r, _) = certified(&p, false);
    assert!(r.count(cert::ORIGINS).failed > 0, "{r}");
    // Wrong center, radius too large, radius too small.
    let radius = clean.regions[k].chebyshev_radius;
    let mut p = clean.clone();
    let u = p.regions[k].polytope.a.row(row).transpose();
    p.regions[k].chebyshev_center += u * (0.5 * radius);
    let (r, _) = certified(&p, false);
    assert!(r.count(cert::CHEBYSHEV).failed > 0, "center: {r}");
    for factor in [1.01, 0.99] {
        let mut p = clean.clone();
        p.regions[k].chebyshev_radius = radius * factor;
        let (r, _) = certified(&p, false);
        assert!(r.count(cert::CHEBYSHEV).failed > 0, "radius x{factor}: {r}");
    }
}

/// The problem with row i of (G, w, S) times `row_factor` and theta = s t
/// (parameters times `parameter_factor`: t is the new parameter).
fn scaled(qp: &Mpqp, row_factor: f64, parameter_factor: f64) -> Mpqp {
    let d = qp.data();
    let s = parameter_factor;
    let data = MpqpData {
        h: d.h.clone(),
        f: d.f.clone(),
        // f + F theta = f + (F s) t.
        f_theta: &d.f_theta * s,
        g: &d.g * row_factor,
        w: &d.w * row_factor,
        s_theta: &d.s_theta * (row_factor * s),
        equalities: d.equalities.clone(),
        theta_a: &d.theta_a * s * row_factor,
        theta_b: &d.theta_b * row_factor,
    };
    Mpqp::new(data, &Tolerances::default()).unwrap()
}

/// The explorer's own partitions of the scaled copies. With parameters
/// x1e-6 (a parameter set of size 1.4e8) the explorer once clipped its 2-d
/// facets at an absolute 1e8 and dropped rows of Theta from two regions;
/// the judge caught that (certified.polytope, chebyshev, facets).
/// On rand4x2-s4-N2 with parameters x1e6 (a set of size 5e-6) the judge's
/// LPs ran in absolute units and two facets showed holes of float noise;
/// with parameters x1e-6 the boundary LP over (theta, z) mixed units and
/// found feasible parameters beyond two boundary facets.
#[test]
fn scaled_problems_certify_clean() {
    for name in ["traffic2d-N2.json", "dblint-N5.json", "rand4x2-s4-N2.json"] {
        let qp = load(name).problem;
        for (rows, params) in [(1e6, 1.0), (1e-6, 1.0), (1.0, 1e6), (1.0, 1e-6)] {
            let q = scaled(&qp, rows, params);
            let p = explore(&q, &ExploreOptions::default()).unwrap();
            let (report, _) = certified(&p, false);
            assert!(
                report.ok(),
                "{name}, rows x{rows:e}, parameters x{params:e}:\n{report}"
            );
        }
    }
}

/// The largest distance of a row of Theta from the origin.
fn parameter_set_size(qp: &Mpqp) -> f64 {
    let (a, b) = (qp.theta_a(), qp.theta_b());
    (0..a.nrows())
        .map(|i| b[i].abs() / a.row(i).norm())
        .fold(0.0, f64::max)
}

/// The judge is not blinded by the scale: on every scaled copy one rhs
/// tightened by 1e-5 of the parameter set's size (a thin hole) and one
/// loosened by as much (a thin overlap) are caught. With parameters x1e6
/// (a set of size 1.4e-4) an absolute floor of 1 in the band hid both.
#[test]
fn thin_hole_and_overlap_are_caught_on_scaled_problems() {
    let qp = load("traffic2d-N2.json").problem;
    for (rows, params) in [(1.0, 1.0), (1e6, 1.0), (1e-6, 1.0), (1.0, 1e6), (1.0, 1e-6)] {
        let q = scaled(&qp, rows, params);
        let clean = explore(&q, &ExploreOptions::default()).unwrap();
        let (k, row, _) = linked(&clean);
        let poly = &clean.regions[k].polytope;
        let delta = 1e-5 * parameter_set_size(&q) * poly.a.row(row).norm();
        let label = format!("rows x{rows:e}, parameters x{params:e}, delta {delta:e}");
        let mut p = clean.clone();
        p.regions[k].polytope.b[row] -= delta;
        let (r, _) = certified(&p, false);
        assert!(r.count(cert::FACETS).failed > 0, "hole, {label}:\n{r}");
        assert!(r.count(cert::POLYTOPE).failed > 0, "hole, {label}:\n{r}");
        let mut p = clean.clone();
        p.regions[k].polytope.b[row] += delta;
        let (r, _) = certified(&p, false);
        assert!(r.count(cert::OVERLAP).failed > 0, "overlap, {label}:\n{r}");
        assert!(r.count(cert::POLYTOPE).failed > 0, "overlap, {label}:\n{r}");
    }
}
