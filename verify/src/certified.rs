//! Certified partition checks: LPs instead of samples (checks named
//! `certified.*`). Every LP is the core crate's dense simplex
//! (`empc::lp::minimize`), not the region explorer's LP code.
//!
//! 1. Re-derivation, per region (Bemporad et al. 2002): `certified.law`: the
//!    affine law of the region's active set (KKT algebra, `empc::kkt`)
//!    equals the stored one; `certified.active_set`: at Clarabel's optimum
//!    at the region's Chebyshev center every row of the set is on its bound,
//!    and every row Clarabel finds certainly active is in the set or depends
//!    linearly on its rows (LICQ fails there and multipliers are not unique), and `certified.reference_z` / `certified.kkt`: the law there
//!    is optimal; `certified.polytope`: the stored polytope equals the
//!    critical region `{ theta : G_i (K theta + k) <= w_i + S_i theta
//!    (inactive i), L theta + l >= 0 (active inequalities), theta in Theta }`,
//!    by mutual containment, one LP per row of each.
//! 2. `certified.facets`: every facet F of every region is covered by the
//!    regions recorded across it: `F ⊆ P_j` for the recorded neighbour j by
//!    one LP per row of P_j; when that fails (no facet-to-facet property) by
//!    an exact set difference of F and all regions that hold a
//!    (p-1)-dimensional piece of it (recursive splitting, as MPT's
//!    `regiondiff`). `certified.boundary`: a facet without neighbour lies in a
//!    supporting hyperplane of the feasible parameter set Theta_f (one LP on
//!    the lifted set: max a_i theta <= b_i). Theta_f is convex, so a
//!    (p-1)-dimensional piece of its boundary spans a supporting hyperplane,
//!    and a facet whose outside holds feasible parameters fails.
//! 3. `certified.overlap`: no two regions' interiors intersect: for every
//!    pair with intersecting bounding boxes (2p LPs per region), the
//!    Chebyshev radius of the intersection is at most `Tolerances::min_radius`.
//!
//! Together: the regions' union is closed under crossing any facet and
//! meets Theta_f's boundary only on supporting hyperplanes, so (Theta_f
//! being connected) it covers Theta_f, without holes and overlaps, up to
//! the LP tolerances. Limits: every verdict holds up to `Tolerances::kkt`
//! (containment, scaled by the row) and `Tolerances::min_radius`
//! (dimension); a region thinner than `min_radius` is invisible to the
//! overlap and coverage LPs; the set difference is exponential in the number
//! of pieces in the worst case; the work is O(R p) LPs for boxes, O(sum of
//! rows) LPs for containment and one LP per candidate pair.

use crate::kkt::{affine_law, HessianFactor};
use empc::lp::{chebyshev_ball, minimize, LpOutcome};
use empc::{Mpqp, RowKind, Tolerances};
use empc_regions::{CriticalRegion, Partition};
use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;

use crate::error::VerifyError;
use crate::partition::{check_structure, facet_point};
use crate::point::{check_point, Candidate};
use crate::reference::{ReferenceOutcome, ReferenceSolver};
use crate::report::{FailureDetail, Report};

/// Check names of this module.
pub mod check {
    pub const CONTEXT: &str = "certified";
    pub const LAW: &str = "certified.law";
    pub const ACTIVE_SET: &str = "certified.active_set";
    pub const POLYTOPE: &str = "certified.polytope";
    pub const FACETS: &str = "certified.facets";
    pub const BOUNDARY: &str = "certified.boundary";
    pub const OVERLAP: &str = "certified.overlap";
}

/// Radius cap of every LP (parameter-space units), so that unbounded sets
/// have an answer.
const LP_CAP: f64 = 1e8;

/// `max c'x s.t. a x <= b`, `None` when infeasible, `+inf` when unbounded.
fn maximize(c: &DVector<f64>, a: &DMatrix<f64>, b: &DVector<f64>, tol: &Tolerances) -> Option<f64> {
    match minimize(&(-c), a, b, tol.lp_feasibility) {
        LpOutcome::Optimal { value, .. } => Some(-value),
        LpOutcome::Unbounded => Some(f64::INFINITY),
        LpOutcome::Infeasible => None,
    }
}

fn stack(parts: &[(&DMatrix<f64>, &DVector<f64>)]) -> (DMatrix<f64>, DVector<f64>) {
    let rows: usize = parts.iter().map(|(a, _)| a.nrows()).sum();
    let cols = parts[0].0.ncols();
    let mut a = DMatrix::zeros(rows, cols);
    let mut b = DVector::zeros(rows);
    let mut at = 0;
    for (pa, pb) in parts {
        a.view_mut((at, 0), (pa.nrows(), cols)).copy_from(pa);
        b.rows_mut(at, pa.nrows()).copy_from(pb);
        at += pa.nrows();
    }
    (a, b)
}

/// True when `{inner_a x <= inner_b} ⊆ {outer_a x <= outer_b}`, row by row;
/// returns the first violated outer row and its excess otherwise.
fn contained(
    inner: (&DMatrix<f64>, &DVector<f64>),
    outer: (&DMatrix<f64>, &DVector<f64>),
    tol: &Tolerances,
) -> Result<(), (usize, f64)> {
    for i in 0..outer.0.nrows() {
        let c = outer.0.row(i).transpose();
        let Some(best) = maximize(&c, inner.0, inner.1, tol) else {
            return Ok(()); // an empty inner set is contained in anything
        };
        let scale = Tolerances::row_scale(c.norm(), outer.1[i]);
        if best - outer.1[i] > tol.kkt * scale {
            return Err((i, best - outer.1[i]));
        }
    }
    Ok(())
}

/// The critical region of the active set, rows normalized. `Err` names a
/// row that no theta satisfies.
fn derived_polytope(
    qp: &Mpqp,
    region: &CriticalRegion,
    tol: &Tolerances,
) -> Result<(DMatrix<f64>, DVector<f64>), String> {
    let law = &region.law;
    let p = qp.p();
    let mut rows: Vec<(DVector<f64>, f64)> = Vec::new();
    for i in 0..qp.m() {
        match qp.row_kind(i) {
            RowKind::AlwaysTrue | RowKind::Equality => {}
            _ if region.active_set.contains(i) => {
                let k = region.active_set.position(i).unwrap_or(0);
                rows.push((-law.dual_gain.row(k).transpose(), law.dual_offset[k]));
            }
            _ => {
                let gi = qp.g().row(i);
                let a = (gi * &law.gain).transpose() - qp.s_theta().row(i).transpose();
                rows.push((a, qp.w()[i] - (gi * &law.offset)[0]));
            }
        }
    }
    for j in 0..qp.q() {
        rows.push((qp.theta_a().row(j).transpose(), qp.theta_b()[j]));
    }
    let mut kept: Vec<(DVector<f64>, f64)> = Vec::new();
    for (a, b) in rows {
        let norm = a.norm();
        if norm <= tol.linear_independence {
            if tol.is_violated(b, Tolerances::row_scale(0.0, b)) {
                return Err(format!("a row 0 <= {b:.3e} of the critical region"));
            }
            continue;
        }
        kept.push((a / norm, b / norm));
    }
    let a = DMatrix::from_fn(kept.len(), p, |i, j| kept[i].0[j]);
    let b = DVector::from_fn(kept.len(), |i, _| kept[i].1);
    Ok((a, b))
}

/// Relative max-difference of two matrices of the same shape.
fn relative_difference(x: &DMatrix<f64>, y: &DMatrix<f64>) -> f64 {
    if x.shape() != y.shape() {
        return f64::INFINITY;
    }
    let d = (x - y).iter().fold(
        0.0_f64,
        |a, v| if v.is_nan() { f64::NAN } else { a.max(v.abs()) },
    );
    d / y.amax().max(1.0)
}

/// Re-derivation checks of one region (module docs, item 1).
fn check_region(
    qp: &Mpqp,
    hf: &HessianFactor,
    tol: &Tolerances,
    solver: &mut ReferenceSolver<'_>,
    region: &CriticalRegion,
    report: &mut Report,
) -> Result<(), VerifyError> {
    let location = format!("region {} (active set {})", region.id, region.active_set);
    let law = &region.law;
    let k = region.active_set.len();
    let shapes = law.gain.shape() == (qp.n(), qp.p())
        && law.offset.len() == qp.n()
        && law.dual_gain.shape() == (k, qp.p())
        && law.dual_offset.len() == k;
    if !shapes {
        report.fail(
            check::LAW,
            &location,
            "the law's shape does not fit the problem and the active set",
            format!(
                "K {:?}, k {}, L {:?}, l {}",
                law.gain.shape(),
                law.offset.len(),
                law.dual_gain.shape(),
                law.dual_offset.len()
            ),
            format!(
                "K ({}, {}), k {}, L ({k}, {}), l {k}",
                qp.n(),
                qp.p(),
                qp.n(),
                qp.p()
            ),
        );
        return Ok(());
    }
    match affine_law(qp, hf, &region.active_set, tol) {
        Err(_) => report.fail(
            check::LAW,
            &location,
            "the active set is linearly dependent: it has no law",
            "singular KKT matrix",
            "linearly independent rows",
        ),
        Ok(law) => {
            let d = [
                relative_difference(&region.law.gain, &law.gain),
                relative_difference(
                    &DMatrix::from_column_slice(
                        region.law.offset.len(),
                        1,
                        region.law.offset.as_slice(),
                    ),
                    &DMatrix::from_column_slice(law.offset.len(), 1, law.offset.as_slice()),
                ),
                relative_difference(&region.law.dual_gain, &law.dual_gain),
                relative_difference(
                    &DMatrix::from_column_slice(
                        region.law.dual_offset.len(),
                        1,
                        region.law.dual_offset.as_slice(),
                    ),
                    &DMatrix::from_column_slice(
                        law.dual_offset.len(),
                        1,
                        law.dual_offset.as_slice(),
                    ),
                ),
            ];
            let worst =
                d.iter()
                    .copied()
                    .fold(0.0_f64, |a, v| if v.is_nan() { f64::NAN } else { a.max(v) });
            report.observe("certified.law_difference", worst, || location.clone());
            report.check(check::LAW, worst <= tol.agreement, || {
                FailureDetail::new(
                    &location,
                    "the stored law is not the law of the stored active set",
                    format!(
                        "relative difference (K, k, L, l) = {:?}",
                        d.iter().map(|v| format!("{v:.2e}")).collect::<Vec<_>>()
                    ),
                    format!("<= {:.1e}", tol.agreement),
                )
            });
        }
    }
    // Clarabel at the Chebyshev center.
    let center = &region.chebyshev_center;
    if center.len() == qp.p() {
        let outcome = solver.solve(center)?;
        let (z, lambda) = (region.law.primal(center), region.law.dual(center));
        check_point(
            qp,
            tol,
            Candidate {
                theta: center,
                z: &z,
                active_set: &region.active_set,
                lambda: &lambda,
            },
            &outcome,
            check::CONTEXT,
            &format!("{location} at its Chebyshev center"),
            report,
        );
        if let ReferenceOutcome::Solved(s) = &outcome {
            // The region's rows must be tight at the optimum, and a row
            // Clarabel finds certainly active must be in the set unless it
            // depends on the set's rows (then LICQ fails and the
            // multipliers, hence the certain rows, are not unique).
            let rhs = qp.rhs(center);
            let gz = qp.g() * &s.z;
            let loose: Vec<usize> = region
                .active_set
                .rows()
                .iter()
                .copied()
                .filter(|&r| {
                    let scale = Tolerances::row_scale(qp.row_norm(r), rhs[r]);
                    (rhs[r] - gz[r]).abs() > tol.kkt * scale
                })
                .collect();
            let missing: Vec<usize> = s
                .active_set
                .rows()
                .iter()
                .copied()
                .filter(|&r| !region.active_set.contains(r))
                .filter(|&r| {
                    let mut with = region.active_set.clone();
                    with.insert(r);
                    affine_law(qp, hf, &with, tol).is_ok()
                })
                .collect();
            report.check(check::ACTIVE_SET, loose.is_empty() && missing.is_empty(), || {
                FailureDetail::new(
                    &location,
                    format!("at the Chebyshev center rows {loose:?} of the set are not on their bound, rows {missing:?} are active with independent rows but missing"),
                    region.active_set.to_string(),
                    format!("{} (weakly active {})", s.active_set, s.weakly_active),
                )
            });
        }
    } else {
        report.fail(
            check::ACTIVE_SET,
            &location,
            "the Chebyshev center has the wrong length",
            center.len().to_string(),
            qp.p().to_string(),
        );
    }
    // The polytope by mutual containment.
    let stored = (&region.polytope.a, &region.polytope.b);
    match derived_polytope(qp, region, tol) {
        Err(why) => report.fail(
            check::POLYTOPE,
            &location,
            format!("the critical region of the active set is empty: {why}"),
            "a nonempty region stored",
            "no region",
        ),
        Ok((a, b)) => {
            let outcome = contained(stored, (&a, &b), tol)
                .map_err(|(i, e)| format!("stored region exceeds derived row {i} by {e:.3e}"))
                .and_then(|_| {
                    contained((&a, &b), stored, tol).map_err(|(i, e)| {
                        format!(
                            "derived region exceeds stored row {i} ({:?}) by {e:.3e}",
                            region.polytope.origins.get(i)
                        )
                    })
                });
            report.check(check::POLYTOPE, outcome.is_ok(), || {
                FailureDetail::new(
                    &location,
                    "the stored polytope is not the critical region of its active set",
                    outcome.clone().err().unwrap_or_default(),
                    "equal sets (mutual containment)",
                )
            });
        }
    }
    Ok(())
}

/// Bounding box of a polytope (`None` when empty).
fn bounding_box(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    tol: &Tolerances,
) -> Option<(DVector<f64>, DVector<f64>)> {
    let p = a.ncols();
    let mut lo = DVector::zeros(p);
    let mut hi = DVector::zeros(p);
    for j in 0..p {
        let mut c = DVector::zeros(p);
        c[j] = 1.0;
        hi[j] = maximize(&c, a, b, tol)?;
        lo[j] = -maximize(&(-c), a, b, tol)?;
    }
    Some((lo, hi))
}

fn boxes_meet(
    x: &(DVector<f64>, DVector<f64>),
    y: &(DVector<f64>, DVector<f64>),
    slack: f64,
) -> bool {
    (0..x.0.len()).all(|j| x.0[j] <= y.1[j] + slack && y.0[j] <= x.1[j] + slack)
}

/// True when the facet piece `{a x <= b, row tight}` is covered by the
/// union of `pieces` (recursive set difference).
fn facet_covered(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    row: usize,
    pieces: &[(&DMatrix<f64>, &DVector<f64>)],
    tol: &Tolerances,
) -> bool {
    let full = |a: &DMatrix<f64>, b: &DVector<f64>| {
        facet_point(a, b, row, LP_CAP, tol).is_some_and(|(_, r)| tol.is_full_dimensional(r))
    };
    let Some(((qa, qb), rest)) = pieces.split_first() else {
        return !full(a, b);
    };
    let (ia, ib) = stack(&[(a, b), (qa, qb)]);
    if !full(&ia, &ib) {
        return facet_covered(a, b, row, rest, tol);
    }
    // F \ Q = union over k of F ∩ {q_k x >= b_k} ∩ {q_l x <= b_l, l < k}.
    // A row normal to F's hyperplane is constant on it: it holds on all of
    // F (F ∩ Q is nonempty) and cuts nothing, so it is left out; otherwise
    // the neighbour's own facet row would return F itself as a piece.
    let u = a.row(row).transpose().normalize();
    for k in 0..qa.nrows() {
        let q = qa.row(k).transpose();
        if (&q - &u * q.dot(&u)).norm() <= tol.linear_independence * q.norm().max(1.0) {
            continue;
        }
        let mut ra = DMatrix::zeros(k + 1, a.ncols());
        let mut rb = DVector::zeros(k + 1);
        for l in 0..k {
            ra.row_mut(l).copy_from(&qa.row(l));
            rb[l] = qb[l];
        }
        ra.row_mut(k).copy_from(&(-qa.row(k)));
        rb[k] = -qb[k];
        let (pa, pb) = stack(&[(a, b), (&ra, &rb)]);
        if full(&pa, &pb) && !facet_covered(&pa, &pb, row, rest, tol) {
            return false;
        }
    }
    true
}

/// All certified checks (module docs). Regions are checked in parallel.
pub fn check_partition_certified(
    partition: &Partition,
    tol: &Tolerances,
    report: &mut Report,
) -> Result<(), VerifyError> {
    let qp = &partition.problem.problem;
    // Reported by the sampled checks; here it only gates what can be followed.
    if !check_structure(partition, &mut Report::new()) {
        report.fail(
            crate::partition::check::STRUCTURE,
            "partition",
            "ids or neighbour lists do not fit the polytopes; certified checks skipped",
            "inconsistent lists",
            "one id per position, one neighbour entry per polytope row",
        );
        return Ok(());
    }
    let hf = HessianFactor::new(qp);
    let regions = &partition.regions;
    // 1. Re-derivation.
    let per_region: Vec<Result<Report, VerifyError>> = regions
        .par_iter()
        .map_init(
            || ReferenceSolver::new(qp, tol),
            |solver, region| {
                let solver = solver.as_mut().map_err(|e| VerifyError::ReferenceSetup {
                    reason: e.to_string(),
                })?;
                let mut r = Report::new();
                check_region(qp, &hf, tol, solver, region, &mut r)?;
                Ok(r)
            },
        )
        .collect();
    for r in per_region {
        report.merge(r?);
    }
    let boxes: Vec<Option<(DVector<f64>, DVector<f64>)>> = regions
        .par_iter()
        .map(|r| bounding_box(&r.polytope.a, &r.polytope.b, tol))
        .collect();
    let (lifted_a, lifted_b) = qp.lifted_feasible_set();
    let p = qp.p();
    // 2. Facets.
    let facet_reports: Vec<Report> = regions
        .par_iter()
        .map(|region| {
            let mut r = Report::new();
            let poly = &region.polytope;
            for row in 0..poly.len() {
                let location = format!("region {}, facet row {row} ({:?})", region.id, poly.origins[row]);
                match region.neighbors[row] {
                    Some(j) if !crate::partition::usable_link(partition, region.id, j) => {}
                    Some(j) => {
                        let (fa, fb) = (&poly.a, &poly.b);
                        let mut eq = DMatrix::zeros(1, p);
                        eq.row_mut(0).copy_from(&(-poly.a.row(row)));
                        let eqb = DVector::from_element(1, -poly.b[row]);
                        let (face_a, face_b) = stack(&[(fa, fb), (&eq, &eqb)]);
                        let neighbor = &regions[j].polytope;
                        let mut covered = contained((&face_a, &face_b), (&neighbor.a, &neighbor.b), tol).is_ok();
                        if !covered {
                            let pieces: Vec<(&DMatrix<f64>, &DVector<f64>)> = regions
                                .iter()
                                .zip(&boxes)
                                .filter(|(x, bx)| x.id != region.id && bx.as_ref().zip(boxes[region.id].as_ref()).is_some_and(|(a, b)| boxes_meet(a, b, tol.min_radius)))
                                .map(|(x, _)| (&x.polytope.a, &x.polytope.b))
                                .collect();
                            covered = facet_covered(fa, fb, row, &pieces, tol);
                        }
                        r.check(check::FACETS, covered, || FailureDetail::new(&location, format!("the facet is not covered by its neighbour {j} nor by the regions around it"), "a piece of the facet in no region", "covered"));
                    }
                    None => {
                        let mut c = DVector::zeros(lifted_a.ncols());
                        for k in 0..p {
                            c[k] = poly.a[(row, k)];
                        }
                        let best = maximize(&c, &lifted_a, &lifted_b, tol).unwrap_or(f64::NEG_INFINITY);
                        let scale = Tolerances::row_scale(poly.a.row(row).norm(), poly.b[row]);
                        r.check(check::BOUNDARY, best - poly.b[row] <= tol.kkt * scale, || FailureDetail::new(&location, "the facet has no neighbour but feasible parameters lie beyond it", format!("max a theta over Theta_f = {best:.6e}"), format!("<= b = {:.6e}", poly.b[row])));
                    }
                }
            }
            r
        })
        .collect();
    for r in facet_reports {
        report.merge(r);
    }
    // 3. Overlap of candidate pairs.
    let pairs: Vec<(usize, usize)> = (0..regions.len())
        .flat_map(|i| ((i + 1)..regions.len()).map(move |j| (i, j)))
        .filter(|&(i, j)| {
            boxes[i]
                .as_ref()
                .zip(boxes[j].as_ref())
                .is_some_and(|(a, b)| boxes_meet(a, b, -tol.min_radius))
        })
        .collect();
    let overlaps: Vec<Report> = pairs
        .par_iter()
        .map(|&(i, j)| {
            let mut r = Report::new();
            let (a, b) = stack(&[
                (&regions[i].polytope.a, &regions[i].polytope.b),
                (&regions[j].polytope.a, &regions[j].polytope.b),
            ]);
            let radius =
                chebyshev_ball(&a, &b, LP_CAP, tol.lp_feasibility).map_or(0.0, |(_, rad)| rad);
            r.check(check::OVERLAP, !tol.is_full_dimensional(radius), || {
                FailureDetail::new(
                    format!("regions {i} and {j}"),
                    "the interiors of two regions intersect",
                    format!("Chebyshev radius of the intersection {radius:.3e}"),
                    format!("<= {:.1e}", tol.min_radius),
                )
            });
            r
        })
        .collect();
    for r in overlaps {
        report.merge(r);
    }
    Ok(())
}
