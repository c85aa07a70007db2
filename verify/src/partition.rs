//! Sampled checks of a partition (`empc_regions::Partition`) and the region
//! transitions of a homotopy trace against it.
//!
//! mpQP theory (Bemporad et al. 2002): the critical regions are polytopes
//! with disjoint interiors covering the feasible parameter set Theta_f, on
//! each the optimizer is the region's affine law, and the optimizer is
//! continuous, so laws agree on shared facets. The sampled level tests this
//! at seeded random points (checks named `partition.*`):
//!
//! - `partition.structure`: ids equal positions, one neighbour entry per
//!   polytope row, neighbour ids in range.
//! - `partition.coverage`: every sample of Theta_f (uniform, and near its
//!   boundary, see [`crate::sampling`]) lies in some region;
//!   `partition.overlap_sampled`: at most one region has it in its interior
//!   (interior distance beyond [`radius_threshold`]);
//!   `partition.locate`: `Partition::locate` returns a region holding it.
//! - `partition.kkt`, `partition.reference_*`: the law of the region holding
//!   the sample satisfies KKT there and agrees with Clarabel.
//! - At a relative-interior point of every facet (found by an LP of our own,
//!   not the explorer's): `partition.neighbors`: the point pushed
//!   across the facet lies in the recorded neighbour (or, where the
//!   facet-to-facet property fails and one link cannot name every
//!   neighbour, in another region while the recorded one holds a
//!   (p-1)-dimensional piece of the facet); `partition.continuity`: the two
//!   laws agree at a relative-interior point of the piece of the facet both
//!   regions hold (not at the first region's facet point, which may lie
//!   outside the neighbour), as a difference relative to the laws'
//!   magnitude there ([`law_jump`], within `Tolerances::agreement`); for a
//!   facet with no neighbour, `partition.boundary`: the facet lies on the
//!   boundary of Theta (a tight row of Theta, or a probe outside it: probes
//!   never leave Theta) or the point across it is infeasible.
//!
//! Transitions (`homotopy.region`, `homotopy.transition`): the middle of each
//! step of positive length lies in a region with the step's active set (or,
//! in a degenerate problem, in a region whose law gives the step's z there;
//! its transitions are then not compared); its
//! breakpoint lies on a facet of that region whose row origin names the
//! event's row (`Primal(i)` for an added row, `Dual(i)` for a removed one),
//! and the next step's region is the neighbour across that facet.

use std::collections::HashMap;
use std::sync::atomic::{AtomicUsize, Ordering};

use empc::lp::{minimize, LpOutcome};
use empc::trace::{Trace, TraceEvent};
use empc::{ActiveSet, Mpqp, Tolerances};
use empc_regions::{CriticalRegion, Partition, Polytope, RowOrigin};
use nalgebra::{DMatrix, DVector};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use crate::error::VerifyError;
use crate::point::{check_point, fmt_vector, Candidate};
use crate::reference::{ReferenceOutcome, ReferenceSolver};
use crate::report::{FailureDetail, Report};
use crate::sampling::FeasibleSet;
use crate::units::ParameterUnit;

/// Check names of this module.
pub mod check {
    pub const CONTEXT: &str = "partition";
    pub const STRUCTURE: &str = "partition.structure";
    pub const COVERAGE: &str = "partition.coverage";
    pub const OVERLAP_SAMPLED: &str = "partition.overlap_sampled";
    pub const LOCATE: &str = "partition.locate";
    pub const KKT: &str = "partition.kkt";
    pub const REFERENCE_Z: &str = "partition.reference_z";
    pub const CONTINUITY: &str = "partition.continuity";
    pub const NEIGHBORS: &str = "partition.neighbors";
    pub const BOUNDARY: &str = "partition.boundary";
    pub const REGION: &str = "homotopy.region";
    pub const TRANSITION: &str = "homotopy.transition";
}

/// Settings of the sampled checks (not tolerances: sizes and positions).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleOptions {
    /// Uniform samples of Theta_f.
    pub samples: usize,
    /// Extra samples near the boundary of Theta_f.
    pub boundary_samples: usize,
    /// Relative distance of a boundary sample from the boundary along its ray.
    pub boundary_delta: f64,
    /// How far a facet point is pushed across its facet, relative to the
    /// facet's inscribed radius.
    pub facet_probe: f64,
    /// Radius cap for unbounded feasible parameter sets and facets, in
    /// units of the parameter set's size (`sampling::SAMPLING_RADIUS_CAP`).
    pub radius_cap: f64,
    pub seed: u64,
}

impl Default for SampleOptions {
    fn default() -> Self {
        Self {
            samples: 200,
            boundary_samples: 50,
            boundary_delta: 1e-3,
            facet_probe: 1e-3,
            radius_cap: 1e3,
            seed: 0,
        }
    }
}

/// `partition.structure`. Returns false when ids or list lengths are
/// inconsistent (nothing can be followed); a single bad link (out of range,
/// or to the region itself) is reported and then skipped by the facet
/// checks ([`usable_link`]).
pub fn check_structure(partition: &Partition, report: &mut Report) -> bool {
    let count = partition.regions.len();
    let mut sound = true;
    for (k, r) in partition.regions.iter().enumerate() {
        let shapes = r.id == k
            && r.neighbors.len() == r.polytope.len()
            && r.polytope.origins.len() == r.polytope.len();
        let ok = shapes
            && r.neighbors
                .iter()
                .all(|n| n.is_none_or(|j| j < count && j != k));
        sound &= shapes;
        report.check(check::STRUCTURE, ok, || {
            FailureDetail::new(
                format!("region {k}"),
                "id, neighbour list or origins inconsistent with the polytope",
                format!(
                    "id {}, {} rows, {} neighbours {:?}",
                    r.id,
                    r.polytope.len(),
                    r.neighbors.len(),
                    r.neighbors
                ),
                format!("id {k}, one neighbour (< {count}, not itself) per row"),
            )
        });
    }
    sound
}

/// True when a recorded link can be followed (checked by
/// [`check_structure`]).
pub fn usable_link(partition: &Partition, from: usize, to: usize) -> bool {
    to < partition.regions.len() && to != from
}

/// True when theta satisfies every row of the polytope within
/// `Tolerances::primal_feasibility` relative to the row's terms
/// `|a_i|'|theta| + |b_i|` (the judge's own test, scale-free).
pub fn holds(poly: &Polytope, theta: &DVector<f64>, tol: &Tolerances) -> bool {
    theta.len() == poly.a.ncols()
        && (0..poly.a.nrows()).all(|i| {
            let row = poly.a.row(i);
            let terms = row
                .iter()
                .zip(theta.iter())
                .map(|(a, t)| (a * t).abs())
                .sum::<f64>()
                + poly.b[i].abs();
            (row * theta)[0] - poly.b[i] <= tol.primal_feasibility * terms
        })
}

/// The Euclidean distance from theta to the nearest hyperplane of the
/// polytope, negative outside (`min_i (b_i - a_i theta) / |a_i|`).
pub fn interior_distance(poly: &Polytope, theta: &DVector<f64>) -> f64 {
    (0..poly.a.nrows())
        .map(|i| {
            let row = poly.a.row(i);
            let norm = row.norm();
            if norm > 0.0 {
                (poly.b[i] - (row * theta)[0]) / norm
            } else {
                f64::INFINITY
            }
        })
        .fold(f64::INFINITY, f64::min)
}

/// The radius below which a ball counts as a point: `Tolerances::min_radius`
/// where the feasible parameter set is at least of unit size, and relative
/// to its size (the half-width of its bounding box) where it is smaller, so
/// that shrinking the parameters by 1e-6 does not make every region thin.
pub fn radius_threshold(set: &FeasibleSet<'_>, tol: &Tolerances) -> f64 {
    let (lower, upper) = set.bounds();
    let half = (upper - lower).amax() * 0.5;
    tol.min_radius * half.min(1.0)
}

/// Regions holding theta within tolerance, with their interior distance.
fn holders(partition: &Partition, theta: &DVector<f64>, tol: &Tolerances) -> Vec<(usize, f64)> {
    partition
        .regions
        .iter()
        .enumerate()
        .filter(|(_, r)| holds(&r.polytope, theta, tol))
        .map(|(k, r)| (k, interior_distance(&r.polytope, theta)))
        .collect()
}

/// The region's law at theta as a KKT candidate.
fn law_point(region: &CriticalRegion, theta: &DVector<f64>) -> (DVector<f64>, DVector<f64>) {
    (region.law.primal(theta), region.law.dual(theta))
}

/// The sampled checks (module docs). Samples are drawn sequentially from
/// the seed, checked in parallel.
pub fn check_partition_sampled(
    partition: &Partition,
    tol: &Tolerances,
    options: &SampleOptions,
    report: &mut Report,
) -> Result<(), VerifyError> {
    check_partition_sampled_with(partition, tol, options, None, report)
}

/// [`check_partition_sampled`], telling `progress` (units done, units in
/// all: samples, then regions whose facets are probed) from any thread.
pub fn check_partition_sampled_with(
    partition: &Partition,
    tol: &Tolerances,
    options: &SampleOptions,
    progress: Option<&(dyn Fn(usize, usize) + Sync)>,
    report: &mut Report,
) -> Result<(), VerifyError> {
    let qp = &partition.problem.problem;
    let sound = check_structure(partition, report);
    let Some(set) = FeasibleSet::new(qp, options.radius_cap, tol) else {
        report.check(check::COVERAGE, partition.regions.is_empty(), || {
            FailureDetail::new(
                "partition",
                "regions exist but the feasible parameter set is empty",
                format!("{} regions", partition.regions.len()),
                "0 regions",
            )
        });
        return Ok(());
    };
    let min_radius = radius_threshold(&set, tol);
    // The facet LPs take the cap in parameter units.
    let options = &SampleOptions {
        radius_cap: set.radius_cap(),
        ..*options
    };
    let mut rng = ChaCha8Rng::seed_from_u64(options.seed);
    let mut samples: Vec<(String, DVector<f64>)> = Vec::new();
    for k in 0..options.samples {
        let (theta, kind) = set.uniform(&mut rng);
        samples.push((format!("sample {k} ({kind:?})"), theta));
    }
    for k in 0..options.boundary_samples {
        let (theta, _) = set.near_boundary(&mut rng, options.boundary_delta);
        samples.push((format!("boundary sample {k}"), theta));
    }
    let total = samples.len() + if sound { partition.regions.len() } else { 0 };
    let done = AtomicUsize::new(0);
    let step = || {
        let done = done.fetch_add(1, Ordering::Relaxed) + 1;
        if let Some(progress) = progress {
            progress(done, total);
        }
    };
    let sample_reports: Vec<Result<Report, VerifyError>> = samples
        .par_iter()
        .map_init(
            || ReferenceSolver::new(qp, tol),
            |solver, (label, theta)| {
                let solver = solver.as_mut().map_err(|e| VerifyError::ReferenceSetup {
                    reason: e.to_string(),
                })?;
                let mut r = Report::new();
                check_sample(partition, qp, tol, min_radius, solver, label, theta, &mut r)?;
                step();
                Ok(r)
            },
        )
        .collect();
    for r in sample_reports {
        report.merge(r?);
    }
    if sound {
        let facet_reports: Vec<Result<Report, VerifyError>> = (0..partition.regions.len())
            .into_par_iter()
            .map_init(
                || ReferenceSolver::new(qp, tol),
                |solver, k| {
                    let solver = solver.as_mut().map_err(|e| VerifyError::ReferenceSetup {
                        reason: e.to_string(),
                    })?;
                    let mut r = Report::new();
                    check_region_facets(
                        partition, &set, solver, tol, min_radius, options, k, &mut r,
                    )?;
                    step();
                    Ok(r)
                },
            )
            .collect();
        for r in facet_reports {
            report.merge(r?);
        }
    }
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn check_sample(
    partition: &Partition,
    qp: &Mpqp,
    tol: &Tolerances,
    min_radius: f64,
    solver: &mut ReferenceSolver<'_>,
    label: &str,
    theta: &DVector<f64>,
    report: &mut Report,
) -> Result<(), VerifyError> {
    let location = format!("{label} at theta = {}", fmt_vector(theta));
    let held = holders(partition, theta, tol);
    // The deepest region holding theta: its law is the candidate.
    let best = held
        .iter()
        .copied()
        .fold(None, |acc: Option<(usize, f64)>, h| match acc {
            Some(a) if a.1 >= h.1 => Some(a),
            _ => Some(h),
        })
        .map(|(k, _)| k);
    let candidate = best.map(|k| {
        let region = &partition.regions[k];
        (region, law_point(region, theta))
    });
    // Clarabel decides feasibility: the core LP that accepted the sample
    // scales its tolerance by the largest right-hand side (see docs/verify.md).
    // Against a candidate, what Clarabel cannot decide or calls infeasible
    // is tried from the candidate's active set (`solve_near`).
    let reference = match &candidate {
        Some((region, (z, _))) => solver.solve_near(theta, z, Some(&region.active_set))?,
        None => solver.solve(theta)?,
    };
    if held.is_empty() && matches!(reference, ReferenceOutcome::Infeasible { .. }) {
        return Ok(());
    }
    report.check(check::COVERAGE, !held.is_empty(), || {
        FailureDetail::new(
            &location,
            "a feasible parameter lies in no region (a hole in the partition)",
            "0 regions",
            "1 region",
        )
    });
    let interior: Vec<usize> = held
        .iter()
        .filter(|(_, d)| *d > min_radius)
        .map(|(k, _)| *k)
        .collect();
    report.check(check::OVERLAP_SAMPLED, interior.len() <= 1, || {
        FailureDetail::new(
            &location,
            "the parameter lies in the interior of several regions",
            format!("regions {interior:?}"),
            "at most one",
        )
    });
    if held.is_empty() {
        return Ok(());
    }
    let located = partition.locate(theta, tol);
    report.check(
        check::LOCATE,
        located.is_some_and(|k| held.iter().any(|(h, _)| *h == k)),
        || {
            FailureDetail::new(
                &location,
                "point location returned a region that does not hold the parameter",
                format!("{located:?}"),
                format!("one of {:?}", held.iter().map(|h| h.0).collect::<Vec<_>>()),
            )
        },
    );
    let Some((region, (z, lambda))) = candidate else {
        return Ok(());
    };
    let location = format!("{location}, region {}", region.id);
    check_point(
        qp,
        tol,
        Candidate {
            theta,
            z: &z,
            active_set: &region.active_set,
            lambda: &lambda,
        },
        &reference,
        check::CONTEXT,
        &location,
        report,
    );
    Ok(())
}

/// A relative-interior point of facet `row` of `{a x <= b}` (rows of unit
/// norm or not) and the radius of the largest (p-1)-ball around it in the
/// facet: max t s.t. `a_k x + t |a_k - (a_k . u) u| <= b_k` (k != row),
/// `a_row x = b_row`, with u the unit normal of the facet row.
///
/// The LP runs in units of the polytope's own size: theta = s x with `s`
/// the largest distance `|b_k| / |a_k|` of a hyperplane from the origin,
/// rows of unit norm, so that the LP's tolerances (absolute on
/// unit-norm rows) mean the same on a problem whose parameters are scaled
/// by 1e-6 as on the original.
pub fn facet_point(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    row: usize,
    radius_cap: f64,
    tol: &Tolerances,
) -> Option<(DVector<f64>, f64)> {
    let m = a.nrows();
    let size = (0..m)
        .filter_map(|k| {
            let norm = a.row(k).norm();
            (norm > 0.0).then(|| b[k].abs() / norm)
        })
        .filter(|d| d.is_finite())
        .fold(0.0_f64, f64::max);
    let size = if size > 0.0 { size } else { 1.0 };
    let mut a_unit = a * size;
    let mut b_unit = b.clone();
    for k in 0..m {
        let norm = a_unit.row(k).norm();
        if norm > 0.0 {
            a_unit.row_mut(k).unscale_mut(norm);
            b_unit[k] /= norm;
        }
    }
    let (x, t) = facet_point_unit(&a_unit, &b_unit, row, radius_cap / size, tol)?;
    Some((x * size, t * size))
}

fn facet_point_unit(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    row: usize,
    radius_cap: f64,
    tol: &Tolerances,
) -> Option<(DVector<f64>, f64)> {
    let (m, p) = a.shape();
    let normal = a.row(row).transpose();
    let norm = normal.norm();
    if norm == 0.0 {
        return None;
    }
    if p >= 2 {
        // In the facet's own coordinates (see `facet_plane`): with the
        // equality `u x = h` as two rows, the LP's feasibility tolerance
        // leaks through rows nearly parallel to u. On a slab of radius
        // 3.2e-7 at |theta| ~ 660 its point lay 5.5 from the face's piece
        // of radius 4 that the neighbour across holds, and the link was
        // called wrong.
        let plane = crate::facet_plane::Plane::new(a, b, row, ParameterUnit::ONE);
        let (fa, fb) = plane.restrict(
            a,
            b,
            Some(row),
            crate::facet_plane::Rule::Face,
            tol.kkt,
            tol,
        )?;
        let dim = fa.ncols();
        return match crate::lp::chebyshev(crate::lp::Backend::Kernel, &fa, &fb, radius_cap) {
            crate::lp::LpOutcome::Optimal(s) => {
                Some((plane.point(&s.x.rows(0, dim).into_owned()), s.x[dim]))
            }
            _ => None,
        };
    }
    let u = normal / norm;
    let mut lp_a = DMatrix::zeros(m + 3, p + 1);
    let mut lp_b = DVector::zeros(m + 3);
    for k in 0..m {
        let ak = a.row(k).transpose();
        for j in 0..p {
            lp_a[(k, j)] = ak[j];
        }
        if k != row {
            lp_a[(k, p)] = (&ak - &u * ak.dot(&u)).norm();
        }
        lp_b[k] = b[k];
    }
    for j in 0..p {
        lp_a[(m, j)] = -a[(row, j)];
    }
    lp_b[m] = -b[row];
    lp_a[(m + 1, p)] = 1.0;
    lp_b[m + 1] = radius_cap;
    lp_a[(m + 2, p)] = -1.0;
    let mut c = DVector::zeros(p + 1);
    c[p] = -1.0;
    match minimize(&c, &lp_a, &lp_b, tol.lp_feasibility) {
        LpOutcome::Optimal { x, .. } => Some((x.rows(0, p).into_owned(), x[p])),
        _ => None,
    }
}

#[allow(clippy::too_many_arguments)]
fn check_region_facets(
    partition: &Partition,
    set: &FeasibleSet<'_>,
    solver: &mut ReferenceSolver<'_>,
    tol: &Tolerances,
    min_radius: f64,
    options: &SampleOptions,
    k: usize,
    report: &mut Report,
) -> Result<(), VerifyError> {
    let region = &partition.regions[k];
    let poly = &region.polytope;
    let unit = ParameterUnit::of(&partition.problem.problem);
    for row in 0..poly.len() {
        let location = format!("region {k}, facet row {row} ({:?})", poly.origins[row]);
        let Some((point, radius)) = facet_point(&poly.a, &poly.b, row, options.radius_cap, tol)
        else {
            report.fail(
                check::NEIGHBORS,
                &location,
                "the row is not a facet: its face is empty",
                "empty face",
                "a facet",
            );
            continue;
        };
        if radius <= min_radius {
            report.fail(
                check::NEIGHBORS,
                &location,
                "the row is not a facet: its face is lower-dimensional",
                format!("inscribed radius {radius:.3e}"),
                format!("> {min_radius:.1e}"),
            );
            continue;
        }
        let normal = poly.a.row(row).transpose();
        let outward = &normal / normal.norm();
        // In one dimension a facet is a point and its "radius" is the LP cap;
        // the region's own inscribed radius bounds the probe too, and so does
        // the recorded neighbour's: on an unbounded parameter set a facet and
        // its region reach the cap, and a probe that far beyond the facet
        // (1e-3 of 1e3) jumps over a neighbour of width 1.
        let neighbour_radius = region.neighbors[row]
            .and_then(|j| partition.regions.get(j))
            .map_or(f64::INFINITY, |n| n.chebyshev_radius);
        let reach = radius.min(region.chebyshev_radius).min(neighbour_radius);
        let probe = &point + &outward * (options.facet_probe * reach);
        // A scan of every region: only where the recorded neighbour does
        // not hold the probe (or to name a missing link), so that the check
        // stays linear in the regions on partitions of 50,000.
        let holder = || {
            partition
                .regions
                .iter()
                .find(|x| x.id != k && interior_distance(&x.polytope, &probe) > 0.0)
                .map(|x| x.id)
        };
        match region.neighbors[row] {
            Some(j) if !usable_link(partition, k, j) => {}
            Some(j) => {
                let neighbor = &partition.regions[j];
                // Within a seam of round-off (`ParameterUnit::seam`): the
                // probe of region 19140 of ppopt-gen-x10-t5-m25-s6 lies
                // 7e-12 outside its neighbour, whose piece of the facet has
                // radius 5.5e-8 (HiGHS), and strictly inside no region.
                let inside =
                    interior_distance(&neighbor.polytope, &probe) > -unit.seam(probe.amax());
                // Without the facet-to-facet property a facet is shared by
                // several neighbours and one link cannot name them all; the
                // link is then right when the recorded neighbour holds a
                // (p-1)-dimensional piece of the facet and the point across
                // lies in some region.
                // The link holds a piece within the verifier's band; the laws are
                // compared at a point of a piece within the containment
                // tolerance, where both laws are the QP's solution.
                let held = if inside { None } else { holder() };
                let linked = inside
                    || (held.is_some()
                        && shared_piece(
                            region, neighbor, row, options, tol.kkt, tol, min_radius, unit,
                        )
                        .is_some());
                report.check(check::NEIGHBORS, linked, || {
                    FailureDetail::new(&location, format!("the point across the facet is not in the recorded neighbour {j}, which shares no piece of the facet"), format!("interior distance {:.3e} in region {j}", interior_distance(&neighbor.polytope, &probe)), "> 0")
                });
                // Compare with the region actually across the facet here
                // (the recorded one unless facet-to-facet fails), at a point
                // of the piece of the facet the two regions share.
                let across = if inside { Some(j) } else { held };
                let Some(across) = across else { continue };
                let piece = shared_piece(
                    region,
                    &partition.regions[across],
                    row,
                    options,
                    tol.primal_feasibility,
                    tol,
                    min_radius,
                    unit,
                );
                let Some(piece_point) = piece else { continue };
                let other = &partition.regions[across];
                let distance = law_jump(region, other, &piece_point);
                report.observe("partition.law_jump", distance, || location.clone());
                // Beyond `agreement` the jump still holds within tolerance
                // where both laws are KKT points there: the QP's
                // conditioning lets two laws optimal to `kkt` differ by
                // more (a wedge of radius 3e-10, below `min_radius`, left
                // between two regions of a generated x8-t4-m20 problem, seed
                // 1, a jump of 1.9e-5; both laws pass KKT at the point).
                let qp = &partition.problem.problem;
                let both_optimal = || {
                    [region, other].iter().all(|r| {
                        let z = r.law.primal(&piece_point);
                        let lambda = r.law.dual(&piece_point);
                        z.len() == qp.n()
                            && lambda.len() == r.active_set.len()
                            && crate::kkt::kkt_residuals(
                                qp,
                                &piece_point,
                                &z,
                                &r.active_set,
                                &lambda,
                            )
                            .max()
                                <= tol.kkt
                    })
                };
                let continuous = distance <= tol.agreement || both_optimal();
                report.check(check::CONTINUITY, continuous, || {
                    FailureDetail::new(
                        &location,
                        format!(
                            "the laws of regions {k} and {across} differ on their shared facet piece at {}",
                            fmt_vector(&piece_point)
                        ),
                        format!("jump {distance:.3e} relative to the laws' magnitude"),
                        format!("<= {:.1e}", tol.agreement),
                    )
                });
            }
            None => {
                let qp = &partition.problem.problem;
                if on_parameter_set_boundary(qp, &point, &outward, &probe, tol) {
                    report.pass(check::BOUNDARY);
                    continue;
                }
                let outcome = solver.solve(&probe)?;
                let mut outside = matches!(outcome, ReferenceOutcome::Infeasible { .. });
                // A probe within Clarabel's feasibility tolerance of Theta_f's
                // boundary can be "solved" beyond it: on a generated
                // 5-parameter problem (x10-t5-m25, seed 9) a probe 2.6e-10
                // beyond a facet at |theta| ~ 0.01, feasible to 1.7e-10,
                // where HiGHS finds no room across the facet at all. Where
                // no region holds the probe, the facet is a boundary within
                // tolerance when Theta_f reaches across it nowhere deeper
                // than twice the least region radius (or the seam): a hole
                // that shallow holds no region's ball.
                if !outside && matches!(outcome, ReferenceOutcome::Solved(_)) && holder().is_none()
                {
                    // Clarabel is the second opinion where the kernel finds
                    // room near its tolerance: 1.3e-7 on that facet, where
                    // HiGHS at tolerances of 1e-10 finds none.
                    let shallow = 2.0 * min_radius.max(unit.seam(point.amax()));
                    let within = |room: Option<f64>| room.is_some_and(|room| room <= shallow);
                    outside = within(set.room_across(&poly.a, &poly.b, row))
                        || within(set.room_across_with(
                            &poly.a,
                            &poly.b,
                            row,
                            crate::lp::Backend::Clarabel,
                        ));
                }
                report.check(check::BOUNDARY, outside, || {
                    FailureDetail::new(
                        &location,
                        match holder() {
                            Some(h) => format!("the facet has no neighbour but region {h} lies across it (a missing link)"),
                            None => "the facet has no neighbour but the parameters across it are feasible and in no region (a hole)".to_string(),
                        },
                        match &outcome {
                            ReferenceOutcome::Solved(_) => format!("Clarabel solves QP(theta) at {}", fmt_vector(&probe)),
                            ReferenceOutcome::Infeasible { status } | ReferenceOutcome::Inconclusive { status } => format!("{status} at {}", fmt_vector(&probe)),
                        },
                        "QP(theta) infeasible across a boundary facet",
                    )
                });
            }
        }
    }
    Ok(())
}

/// A relative-interior point of the piece of facet `row` of `region` that
/// `other` also holds (the facet LP of [`facet_point`] on the stacked
/// rows of both polytopes), when that piece is (p-1)-dimensional.
#[allow(clippy::too_many_arguments)]
fn shared_piece(
    region: &CriticalRegion,
    other: &CriticalRegion,
    row: usize,
    options: &SampleOptions,
    band: f64,
    tol: &Tolerances,
    min_radius: f64,
    unit: ParameterUnit,
) -> Option<DVector<f64>> {
    let (pa, pb) = (&region.polytope.a, &region.polytope.b);
    let (qa, qb) = (&other.polytope.a, &other.polytope.b);
    if pa.ncols() >= 2 && pa.row(row).norm() > 0.0 {
        // In the facet's own coordinates (see `facet_plane`).
        return crate::facet_plane::shared_piece(
            (pa, pb),
            row,
            (qa, qb),
            options.radius_cap,
            band,
            tol,
            min_radius,
            unit,
        );
    }
    // One parameter: the facet is a point, the stacked LP is exact enough.
    let (a, b) = crate::lp::stack(&[(pa, pb), (qa, qb)]);
    facet_point(&a, &b, row, options.radius_cap, tol)
        .filter(|(_, r)| *r > min_radius)
        .map(|(x, _)| x)
}

/// `|z_a(theta) - z_b(theta)|_inf` over the laws' magnitude at theta,
/// `max_i (|K| |theta| + |k|)_i` of the two laws: the size of the numbers
/// whose difference is taken, so that the measure does not change when a
/// variable or the parameter is rescaled (docs/verify.md, "Tolerances").
pub fn law_jump(a: &CriticalRegion, b: &CriticalRegion, theta: &DVector<f64>) -> f64 {
    let za = a.law.primal(theta);
    let zb = b.law.primal(theta);
    if za.len() != zb.len() {
        return f64::INFINITY;
    }
    let magnitude = |r: &CriticalRegion| {
        (0..r.law.offset.len())
            .map(|i| {
                r.law
                    .gain
                    .row(i)
                    .iter()
                    .zip(theta.iter())
                    .map(|(g, t)| (g * t).abs())
                    .sum::<f64>()
                    + r.law.offset[i].abs()
            })
            .fold(0.0_f64, f64::max)
    };
    let scale = magnitude(a).max(magnitude(b));
    let difference = crate::point::inf_norm(&(&za - &zb));
    if difference == 0.0 {
        0.0
    } else {
        difference / scale.max(f64::MIN_POSITIVE)
    }
}

/// True when the facet through `point` with unit outward normal `outward`
/// lies on the boundary of the parameter set Theta: a row of Theta is
/// tight at the point (`Tolerances::active`, relative to the row's terms)
/// and points the same way, or the probe across it violates a row of
/// Theta at all. Probes must stay inside Theta: QP(theta) is defined, and
/// may be feasible, outside it.
fn on_parameter_set_boundary(
    qp: &Mpqp,
    point: &DVector<f64>,
    outward: &DVector<f64>,
    probe: &DVector<f64>,
    tol: &Tolerances,
) -> bool {
    let (ta, tb) = (qp.theta_a(), qp.theta_b());
    (0..ta.nrows()).any(|i| {
        let row = ta.row(i);
        let terms = row
            .iter()
            .zip(point.iter())
            .map(|(a, x)| (a * x).abs())
            .sum::<f64>()
            + tb[i].abs();
        let slack = tb[i] - (row * point)[0];
        let tight = slack.abs() <= tol.active * terms.max(f64::MIN_POSITIVE);
        let aligned = (row * outward)[0] > 0.0;
        (tight && aligned) || (row * probe)[0] > tb[i]
    })
}

/// Region transitions of a trace (module docs).
pub fn check_trace_regions(
    partition: &Partition,
    trace: &Trace,
    tol: &Tolerances,
    label: &str,
    report: &mut Report,
) {
    if !check_structure(partition, &mut Report::new()) {
        report.fail(
            check::TRANSITION,
            label,
            "the partition's neighbour links are malformed",
            "see partition.structure",
            "a well-formed partition",
        );
        return;
    }
    let mut by_set: HashMap<&ActiveSet, Vec<usize>> = HashMap::new();
    for (k, r) in partition.regions.iter().enumerate() {
        by_set.entry(&r.active_set).or_default().push(k);
    }
    let at = |what: String| {
        if label.is_empty() {
            what
        } else {
            format!("{label}, {what}")
        }
    };
    // The region of each step of positive length.
    let mut step_region: Vec<Option<usize>> = vec![None; trace.steps.len()];
    for (k, step) in trace.steps.iter().enumerate() {
        if step.tau_to - step.tau_from <= tol.step {
            continue;
        }
        let theta_mid = trace.theta_at(0.5 * (step.tau_from + step.tau_to));
        let found = by_set.get(&step.active_set).and_then(|ids| {
            ids.iter()
                .copied()
                .find(|&j| holds(&partition.regions[j].polytope, &theta_mid, tol))
        });
        step_region[k] = found;
        // Degenerate problems have several optimal active sets on a step
        // (rows tight with zero multiplier, or dependent rows); then a region
        // with another set but the same optimizer on the step is a match,
        // and its transitions are not compared.
        let same_optimizer = || {
            let z_from = if k == 0 {
                &trace.initial.z
            } else {
                &trace.steps[k - 1].z
            };
            let z_mid = (z_from + &step.z) * 0.5;
            partition.regions.iter().any(|x| {
                holds(&x.polytope, &theta_mid, tol)
                    && crate::point::inf_norm(&(x.law.primal(&theta_mid) - &z_mid))
                        <= tol.agreement * z_mid.amax().max(1.0)
            })
        };
        report.check(check::REGION, found.is_some() || same_optimizer(), || {
            FailureDetail::new(
                at(format!("step {k} middle")),
                format!(
                    "no region with active set {} holds the step's middle",
                    step.active_set
                ),
                format!(
                    "located in {:?}",
                    partition
                        .locate(&theta_mid, tol)
                        .map(|j| (j, partition.regions[j].active_set.to_string()))
                ),
                format!("a region with active set {}", step.active_set),
            )
        });
    }
    for (k, step) in trace.steps.iter().enumerate() {
        let Some(r) = step_region[k] else { continue };
        let (row, want) = match step.event {
            TraceEvent::Added { row } => (row, RowOrigin::Primal(row)),
            TraceEvent::Removed { row } => (row, RowOrigin::Dual(row)),
            _ => continue,
        };
        let region = &partition.regions[r];
        let theta = trace.theta_at(step.tau_to);
        let location = at(format!("step {k} end (tau = {}), region {r}", step.tau_to));
        let facet = facet_row_at(region, &partition.problem.problem, &theta, want, tol);
        report.check(check::TRANSITION, facet.is_some(), || {
            FailureDetail::new(
                &location,
                format!("the breakpoint is not on a facet of region {r} defined by row {row}"),
                format!("facet origins {:?}", region.polytope.origins),
                format!("a tight facet with origin {want:?}"),
            )
        });
        let Some(facet) = facet else { continue };
        // The next step of positive length right after this event.
        let next = trace
            .steps
            .get(k + 1)
            .filter(|s| s.tau_to - s.tau_from > tol.step)
            .and(step_region.get(k + 1).copied().flatten());
        if let Some(next_region) = next {
            let recorded = region.neighbors[facet].filter(|&j| usable_link(partition, r, j));
            report.check(check::TRANSITION, recorded == Some(next_region), || {
                FailureDetail::new(
                    &location,
                    "the next step's region is not the neighbour across the facet",
                    format!("next step in region {next_region}"),
                    format!("neighbour {recorded:?}"),
                )
            });
        }
    }
}

/// A row of the polytope tight at theta that stands for the event's row:
/// its origin names that row, or (when the explorer kept another row of the
/// same hyperplane, as at a degenerate breakpoint) its hyperplane is the one
/// the event's row defines under the region's law.
fn facet_row_at(
    region: &CriticalRegion,
    qp: &Mpqp,
    theta: &DVector<f64>,
    origin: RowOrigin,
    tol: &Tolerances,
) -> Option<usize> {
    let poly = &region.polytope;
    let v = &poly.a * theta;
    let tight = |i: usize| {
        let scale = Tolerances::row_scale(poly.a.row(i).norm(), poly.b[i]);
        (poly.b[i] - v[i]).abs() <= tol.kkt * scale
    };
    if let Some(i) = (0..poly.len()).find(|&i| poly.origins[i] == origin && tight(i)) {
        return Some(i);
    }
    let law = &region.law;
    let (a, b) = match origin {
        RowOrigin::Primal(row) => {
            let gi = qp.g().row(row);
            (
                (gi * &law.gain).transpose() - qp.s_theta().row(row).transpose(),
                qp.w()[row] - (gi * &law.offset)[0],
            )
        }
        RowOrigin::Dual(row) => {
            let k = region.active_set.position(row)?;
            if k >= law.dual_offset.len() {
                return None;
            }
            (-law.dual_gain.row(k).transpose(), law.dual_offset[k])
        }
        RowOrigin::ParamSet(_) => return None,
    };
    let norm = a.norm();
    if norm <= tol.linear_independence {
        return None;
    }
    let (a, b) = (a / norm, b / norm);
    (0..poly.len()).find(|&i| {
        let n = poly.a.row(i).norm();
        tight(i)
            && (poly.a.row(i).transpose() / n - &a).amax() <= tol.agreement
            && (poly.b[i] / n - b).abs() <= tol.agreement * b.abs().max(1.0)
    })
}
