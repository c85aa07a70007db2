//! Certified partition checks: LPs instead of samples (checks named
//! `certified.*`). The LPs go through [`crate::lp`] (the core's kernel by
//! default, Clarabel through good_lp as its second opinion wherever it
//! refutes or fails), and every claim that holds is
//! re-proven in rational arithmetic from the LP's multipliers
//! ([`crate::exact`]); [`Certificates`] counts the claims proven exactly and
//! those that hold only within tolerance (docs/certificates.md).
//!
//! 1. Re-derivation, per region (Bemporad et al. 2002): `certified.law`: the
//!    affine law of the region's active set (KKT algebra, `empc::kkt`)
//!    equals the stored one; `certified.active_set`: at Clarabel's optimum
//!    at the region's Chebyshev center every row of the set is on its bound,
//!    and every row Clarabel finds certainly active is in the set or depends
//!    linearly on its rows (LICQ fails there and multipliers are not
//!    unique), and `certified.reference_z` / `certified.kkt`: the law there
//!    is optimal; `certified.origins`: each stored row is the critical-region
//!    row its origin names; `certified.polytope`: the stored polytope equals
//!    the critical region `{ theta : G_i (K theta + k) <= w_i + S_i theta
//!    (inactive i), L theta + l >= 0 (active inequalities), theta in Theta }`,
//!    by mutual containment, one bound per row of each (a bounding box or
//!    the row of the same origin settles most without an LP);
//!    `certified.chebyshev`: the stored ball lies inside, has the Chebyshev
//!    radius (the LP's multipliers bound every ball) and is thicker than
//!    `min_radius`.
//! 2. `certified.facets`: every facet F of every region is covered by the
//!    regions recorded across it: `F ⊆ P_j` for the recorded neighbour j, one
//!    bound per row of P_j; when that fails (no facet-to-facet property) by
//!    a set difference of F and all regions that hold a (p-1)-dimensional
//!    piece of it (recursive splitting, as MPT's `regiondiff`; within
//!    tolerance only). `certified.boundary`: a facet without neighbour lies
//!    in a supporting hyperplane of the feasible parameter set Theta_f (one
//!    LP on the lifted set: max a_i theta <= b_i). Theta_f is convex, so a
//!    (p-1)-dimensional piece of its boundary spans a supporting hyperplane,
//!    and a facet whose outside holds feasible parameters fails.
//! 3. `certified.overlap`: no two regions' interiors intersect. For a
//!    candidate pair no ball of radius `Tolerances::min_radius` fits in the
//!    intersection: two opposite rows prove it for neighbours, else the
//!    intersection's Chebyshev LP. Candidates: a walk between generic points
//!    changes the number of regions that hold it only at facets, and with
//!    every facet covered by regions that start on its hyperplane it grows
//!    only where two regions start on a common hyperplane. So, once one
//!    point is proven to lie in exactly one region, the pairs are those with
//!    facets on a common hyperplane facing the same way
//!    ([`crate::plane_index`]), the pairs across each facet, and every pair
//!    of meeting bounding boxes (a sweep) of a region whose facet matching
//!    failed, and of the regions holding a piece of such a facet; without
//!    that point, every pair of meeting boxes (docs/certificates.md). The
//!    walk argument holds only beyond the coverage band: the sweep also
//!    checks the pairs it cannot vouch for within the band.
//!
//! Together: the regions' union is closed under crossing any facet and
//! meets Theta_f's boundary only on supporting hyperplanes, so (Theta_f
//! being connected) it covers Theta_f, without holes and overlaps, up to
//! the claims' tolerances. Limits: containment holds to `Tolerances::kkt`
//! scaled by the row, dimension to `Tolerances::min_radius`; a region
//! thinner than `min_radius` is invisible to the overlap and coverage
//! claims; the set difference is exponential in the number of pieces in the
//! worst case (it runs only where a facet is not in its neighbour); the work
//! is O(R p) LPs for boxes, at most one LP per row for containment and one
//! per candidate pair that is not separated by opposite rows.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicUsize, Ordering};

use crate::kkt::{affine_law, HessianFactor};
use empc::{Mpqp, RowKind, Tolerances};
use empc_regions::{CriticalRegion, Partition, RowOrigin};
use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;

use crate::exact::{self, ExactBox};
use crate::lp::{self, stack, Backend, LpOutcome};

use crate::error::VerifyError;
use crate::facet_plane::{Plane, Rule};
use crate::partition::check_structure;
use crate::plane_index::{Near, PlaneIndex};
use crate::point::{check_point, Candidate};
use crate::reference::{ReferenceOutcome, ReferenceSolver};
use crate::report::{FailureDetail, Report};
use crate::units::ParameterUnit;

/// Check names of this module.
pub mod check {
    pub const CONTEXT: &str = "certified";
    pub const LAW: &str = "certified.law";
    pub const ACTIVE_SET: &str = "certified.active_set";
    pub const POLYTOPE: &str = "certified.polytope";
    pub const FACETS: &str = "certified.facets";
    pub const BOUNDARY: &str = "certified.boundary";
    pub const OVERLAP: &str = "certified.overlap";
    pub const ORIGINS: &str = "certified.origins";
    pub const CHEBYSHEV: &str = "certified.chebyshev";
    pub const EXACT: &str = "certified.exact";
}

/// Radius cap of every LP, so that unbounded sets have an answer: for a
/// parameter set of size up to 1, else times its size
/// ([`ParameterUnit::cap`]).
const LP_CAP: f64 = 1e8;

/// `1 + cos` of two rows taken as opposite by the overlap claim's
/// two-row certificate: an angle up to 1.4e-3. The bound itself accounts for the tilt
/// (over the bounding box), so this only picks the candidates.
const OPPOSITE: f64 = 1e-6;

/// How the certified checks run.
#[derive(Clone, Copy, Default)]
pub struct CertifyOptions<'a> {
    /// The LP solver (the kernel by default, docs/certificates.md).
    pub backend: Backend,
    /// Fail (check `certified.exact`) unless every claim is exactly certified.
    pub exact: bool,
    /// Called with (claims done, claims in all) as work finishes, from any thread.
    pub progress: Option<&'a (dyn Fn(usize, usize) + Sync)>,
}

/// Per check: claims proven in rational arithmetic, and claims that hold
/// only within the LP's floating-point tolerance (no certificate survived
/// the exact re-check, or the claim has none: an empty set, a set
/// difference).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct Tally {
    pub exact: usize,
    pub tolerance: usize,
}

/// [`Tally`] per check name.
#[derive(Debug, Clone, Default, PartialEq, Eq, serde::Serialize)]
pub struct Certificates(pub BTreeMap<&'static str, Tally>);

impl Certificates {
    fn claim(&mut self, check: &'static str, exact: bool) {
        let t = self.0.entry(check).or_default();
        if exact {
            t.exact += 1;
        } else {
            t.tolerance += 1;
        }
    }
    fn merge(&mut self, other: Certificates) {
        for (k, v) in other.0 {
            let t = self.0.entry(k).or_default();
            t.exact += v.exact;
            t.tolerance += v.tolerance;
        }
    }
    /// Claims that hold only within tolerance, over all checks.
    pub fn tolerance_only(&self) -> usize {
        self.0.values().map(|t| t.tolerance).sum()
    }
    pub fn exact(&self) -> usize {
        self.0.values().map(|t| t.exact).sum()
    }
}

/// A polytope's bounding box: floats from the LPs, and the exactly
/// certified box when the certificates survived.
struct BoundingBox {
    lo: DVector<f64>,
    hi: DVector<f64>,
    exact: Option<ExactBox>,
}

impl BoundingBox {
    /// The box from 2p LPs whose solutions prove themselves
    /// ([`lp::proves_itself`]; a suboptimal answer would shrink the box and
    /// hide candidate pairs). Where neither backend's does (thin, badly
    /// conditioned regions: a slab of radius 1.6e-8 on
    /// ppopt-gen-x10-t5-m25-s6 defeats both), that side of `outer` (a
    /// box of a set holding this one), without exact certificate; `None`
    /// without `outer`.
    fn of(
        a: &DMatrix<f64>,
        b: &DVector<f64>,
        backend: Backend,
        outer: Option<&BoundingBox>,
    ) -> Option<Self> {
        let p = a.ncols();
        let mut lo = DVector::zeros(p);
        let mut hi = DVector::zeros(p);
        let mut duals = Vec::with_capacity(2 * p);
        let mut certified = true;
        for j in 0..p {
            let mut e = DVector::zeros(p);
            e[j] = 1.0;
            for sign in [1.0, -1.0] {
                let objective = &e * sign;
                let solve = |backend| match lp::maximize(backend, &objective, a, b) {
                    LpOutcome::Optimal(s) if lp::proves_itself(&objective, a, b, &s) => Some(s),
                    _ => None,
                };
                let value = match solve(backend).or_else(|| solve(lp::second_opinion(backend))) {
                    Some(s) => {
                        duals.push(s.duals);
                        s.value
                    }
                    None => {
                        let o = outer?;
                        certified = false;
                        duals.push(DVector::zeros(a.nrows()));
                        if sign > 0.0 {
                            o.hi[j]
                        } else {
                            -o.lo[j]
                        }
                    }
                };
                if sign > 0.0 {
                    hi[j] = value;
                } else {
                    lo[j] = -value;
                }
            }
        }
        let exact = if certified {
            exact::bounding_box(a, b, &duals)
        } else {
            None
        };
        Some(BoundingBox { lo, hi, exact })
    }

    /// The verifier's band (`kkt`) at the boxes' scale: boxes from an
    /// interior-point LP may fall short of the region by more than
    /// round-off, and regions that touch at a facet must still meet.
    fn band(&self, other: &BoundingBox, tol: &Tolerances) -> f64 {
        let size = self
            .lo
            .iter()
            .chain(self.hi.iter())
            .chain(other.lo.iter())
            .chain(other.hi.iter())
            .fold(1.0_f64, |m, x| m.max(x.abs()));
        tol.kkt * size
    }

    /// The box's center and half-diagonal: a ball that holds it.
    fn ball(&self) -> (DVector<f64>, f64) {
        (
            (&self.lo + &self.hi) / 2.0,
            (&self.hi - &self.lo).norm() / 2.0,
        )
    }

    /// The ball of the boxes' intersection (each widened by `slack`);
    /// `None` when they do not meet.
    fn common_ball(&self, other: &BoundingBox, slack: f64) -> Option<(DVector<f64>, f64)> {
        if !self.meets(other, slack) {
            return None;
        }
        let lo = self.lo.zip_map(&other.lo, f64::max);
        let hi = self.hi.zip_map(&other.hi, f64::min).zip_map(&lo, f64::max);
        Some(((&lo + &hi) / 2.0, (&hi - &lo).norm() / 2.0 + slack.max(0.0)))
    }

    fn meets(&self, other: &BoundingBox, slack: f64) -> bool {
        (0..self.lo.len())
            .all(|j| self.lo[j] <= other.hi[j] + slack && other.lo[j] <= self.hi[j] + slack)
    }

    /// `max q'x` over the box, in floats.
    fn support(&self, q: &DVector<f64>) -> f64 {
        (0..q.len())
            .map(|j| (q[j] * self.hi[j]).max(q[j] * self.lo[j]))
            .sum()
    }
}

/// The claim `max { q'x : x in inner } <= beta`, decided in floats and, when
/// it holds, re-proven exactly: by the box alone when the box support is
/// small enough, by the `hint` row of inner (expected to be q itself up to
/// round-off) and the box, else by the LP's multipliers. `Err` holds the
/// excess. `bx` must contain inner.
fn bounded(
    inner: (&DMatrix<f64>, &DVector<f64>),
    bx: Option<&BoundingBox>,
    q: &DVector<f64>,
    beta: f64,
    backend: Backend,
    hint: Option<usize>,
) -> Result<bool, f64> {
    if let (Some(bx), Some(o)) = (bx, hint) {
        let residual = q - inner.0.row(o).transpose();
        if bx.exact.is_some() && inner.1[o] + bx.support(&residual) <= beta {
            let mut unit = DVector::zeros(inner.0.nrows());
            unit[o] = 1.0;
            if exact::linear_at_most(inner.0, inner.1, q, &unit, bx.exact.as_ref(), beta) {
                return Ok(true);
            }
        }
    }
    if let Some(bx) = bx {
        if bx.support(q) <= beta {
            if let Some(eb) = &bx.exact {
                if let Some(qd) = exact::dyadics(q.iter().copied()) {
                    if exact::at_most(&eb.support_of(&qd).into(), beta) {
                        return Ok(true);
                    }
                }
            }
        }
    }
    let judge = |outcome: LpOutcome| match outcome {
        LpOutcome::Optimal(s) if s.value <= beta => Ok(exact::linear_at_most(
            inner.0,
            inner.1,
            q,
            &s.duals,
            bx.and_then(|b| b.exact.as_ref()),
            beta,
        )),
        LpOutcome::Optimal(s) => Err(s.value - beta),
        // An empty inner set is contained in anything; no certificate.
        LpOutcome::Infeasible => Ok(false),
        LpOutcome::Unbounded => Err(f64::INFINITY),
        LpOutcome::Failed(_) => Err(f64::NAN),
    };
    let first = judge(lp::maximize(backend, q, inner.0, inner.1));
    if first == Ok(true) {
        return first;
    }
    // Refuted, failed or only within tolerance: the second opinion.
    let verdict = match (
        first,
        judge(lp::maximize(
            lp::second_opinion(backend),
            q,
            inner.0,
            inner.1,
        )),
    ) {
        (_, Ok(true)) => Ok(true),
        (Ok(false), _) | (_, Ok(false)) => Ok(false),
        (Ok(true), _) => Ok(true),
        (Err(e), Err(f)) => Err(if e.is_nan() { f } else { e }),
    };
    // Both solvers call a bounded set unbounded (or fail) on a needle (a
    // region of radius 1e-5 and length 1e2: its dual combines nearly
    // parallel rows): the LP once more with the set's bounding box as rows,
    // which it implies. Within tolerance only: the box rows carry no
    // certificate here.
    match (verdict, bx) {
        (Err(e), Some(bx)) if e.is_infinite() || e.is_nan() => {
            let p = inner.0.ncols();
            let mut box_a = DMatrix::zeros(2 * p, p);
            let mut box_b = DVector::zeros(2 * p);
            for j in 0..p {
                box_a[(2 * j, j)] = 1.0;
                box_b[2 * j] = bx.hi[j];
                box_a[(2 * j + 1, j)] = -1.0;
                box_b[2 * j + 1] = -bx.lo[j];
            }
            let (a, b) = stack(&[(inner.0, inner.1), (&box_a, &box_b)]);
            match lp::maximize(backend, q, &a, &b) {
                LpOutcome::Optimal(s) if s.value <= beta => Ok(false),
                LpOutcome::Optimal(s) => Err(s.value - beta),
                _ => Err(e),
            }
        }
        (verdict, _) => verdict,
    }
}

/// True when `{inner_a x <= inner_b} ⊆ {outer_a x <= outer_b}` up to
/// `tol.kkt` scaled by each outer row (in `unit`), row by row (`Ok(all rows exact)`);
/// returns the first violated outer row and its excess otherwise.
/// `hint(i)`: a row of inner that should prove outer row i (see [`bounded`]).
/// With `slivers` (inner full-dimensional: a region, not a facet, whose
/// caps hold no ball at all) a row whose cap holds no ball holds within
/// tolerance ([`cap_is_thin`]).
#[allow(clippy::too_many_arguments)]
fn contained(
    inner: (&DMatrix<f64>, &DVector<f64>),
    bx: Option<&BoundingBox>,
    outer: (&DMatrix<f64>, &DVector<f64>),
    tol: &Tolerances,
    unit: ParameterUnit,
    backend: Backend,
    hint: &dyn Fn(usize) -> Option<usize>,
    slivers: bool,
) -> Result<bool, (usize, f64)> {
    let mut all_exact = true;
    for i in 0..outer.0.nrows() {
        let c = outer.0.row(i).transpose();
        let scale = unit.row_scale(c.norm(), outer.1[i]);
        let beta = outer.1[i] + tol.kkt * scale;
        match bounded(inner, bx, &c, beta, backend, hint(i)) {
            Ok(exact) => all_exact &= exact,
            Err(e)
                if slivers && e.is_finite() && cap_is_thin(inner, &c, beta, tol, unit, backend) =>
            {
                all_exact = false;
            }
            Err(e) => return Err((i, e)),
        }
    }
    Ok(all_exact)
}

/// True when the part of `inner` beyond the row `q'x <= beta` holds no
/// ball of radius `min_radius` times max(unit, |theta|) (the overlap's
/// bound): a sliver, not a region that reaches past the row. Between nearly
/// parallel rows (a needle of ppopt-gen-x10-t5-m25-s6, radius 1.3e-5, its
/// rows 1e-7 apart in direction) both solvers' maxima of a row sit 4e-6
/// beyond it at points 2e-8 outside the other rows: their feasibility
/// tolerance, amplified by the rows' angle. A cap is judged thin when no
/// solver's ball fits in it (checked row by row) or a solver finds it
/// empty; a row loosened by 1e-4 leaves a cap far thicker.
fn cap_is_thin(
    inner: (&DMatrix<f64>, &DVector<f64>),
    q: &DVector<f64>,
    beta: f64,
    tol: &Tolerances,
    unit: ParameterUnit,
    backend: Backend,
) -> bool {
    let p = q.len();
    let beyond = DMatrix::from_fn(1, p, |_, j| -q[j]);
    let (a, b) = stack(&[inner, (&beyond, &DVector::from_element(1, -beta))]);
    let limit = |x: &DVector<f64>| tol.min_radius * unit.value().max(x.amax());
    // Only a ball checked row by row counts: on a slab of radius 5.6e-7 at
    // |theta| ~ 660 both solvers put a row's maximum 1.9e-4 beyond it
    // (HiGHS leaves it 4.5e-4 to spare) and claimed caps of radius above
    // the bound whose balls do not fit.
    let mut answered = false;
    for (center, _, fits) in solver_balls(&a, &b, unit.cap(LP_CAP), backend) {
        if fits > limit(&center) {
            return false;
        }
        answered = true;
    }
    // A solver that finds the cap empty has no ball for it either.
    answered
        || [backend, lp::second_opinion(backend)]
            .into_iter()
            .any(|be| {
                matches!(
                    lp::chebyshev(be, &a, &b, unit.cap(LP_CAP)),
                    LpOutcome::Infeasible
                )
            })
}

/// A polytope's rows `a theta <= b` with the origin of each row.
type RowsWithOrigins = (DMatrix<f64>, DVector<f64>, Vec<RowOrigin>);

/// The critical region of the active set, rows normalized. `Err` names a
/// row that no theta satisfies.
fn derived_polytope(
    qp: &Mpqp,
    region: &CriticalRegion,
    tol: &Tolerances,
) -> Result<RowsWithOrigins, String> {
    let law = &region.law;
    let p = qp.p();
    let active = region.active_set.len();
    if law.gain.shape() != (qp.n(), p)
        || law.offset.len() != qp.n()
        || law.dual_gain.shape() != (active, p)
        || law.dual_offset.len() != active
    {
        return Err(format!(
            "the law's shape (K {:?}, k {}, L {:?}, l {}) does not fit n = {}, p = {} and {active} active rows",
            law.gain.shape(),
            law.offset.len(),
            law.dual_gain.shape(),
            law.dual_offset.len(),
            qp.n(),
            p
        ));
    }
    // Each row with the magnitude of the terms it was computed from: a row
    // that is constant in the region (`g_i K = S_i`) comes out as float
    // noise of that size, which must not be normalized into a direction
    // (rows scaled by 1e6 would make it one).
    let mut rows: Vec<(DVector<f64>, f64, RowOrigin, f64)> = Vec::new();
    for i in 0..qp.m() {
        match qp.row_kind(i) {
            RowKind::AlwaysTrue | RowKind::Equality => {}
            _ if region.active_set.contains(i) => {
                let k = region.active_set.position(i).unwrap_or(0);
                let a = -law.dual_gain.row(k).transpose();
                let size = a.norm();
                rows.push((a, law.dual_offset[k], RowOrigin::Dual(i), size));
            }
            _ => {
                let gi = qp.g().row(i);
                let a = (gi * &law.gain).transpose() - qp.s_theta().row(i).transpose();
                let size = gi.norm() * law.gain.norm() + qp.s_theta().row(i).norm();
                let b = qp.w()[i] - (gi * &law.offset)[0];
                let b_size = qp.w()[i].abs() + gi.norm() * law.offset.norm();
                rows.push((a, b, RowOrigin::Primal(i), size.max(b_size)));
            }
        }
    }
    for j in 0..qp.q() {
        let a = qp.theta_a().row(j).transpose();
        let size = a.norm();
        rows.push((a, qp.theta_b()[j], RowOrigin::ParamSet(j), size));
    }
    let mut kept: Vec<(DVector<f64>, f64, RowOrigin)> = Vec::new();
    for (a, b, origin, size) in rows {
        let norm = a.norm();
        let scale = size.max(1.0);
        if norm <= tol.linear_independence * scale {
            if tol.is_violated(b, Tolerances::row_scale(scale, b)) {
                return Err(format!("a row 0 <= {b:.3e} of the critical region"));
            }
            continue;
        }
        kept.push((a / norm, b / norm, origin));
    }
    let a = DMatrix::from_fn(kept.len(), p, |i, j| kept[i].0[j]);
    let b = DVector::from_fn(kept.len(), |i, _| kept[i].1);
    Ok((a, b, kept.into_iter().map(|k| k.2).collect()))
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
    // A set the float LICQ test calls dependent may still have a unique
    // law, poorly conditioned: that one is solved in exact arithmetic.
    let derived = affine_law(qp, hf, &region.active_set, tol)
        .ok()
        .or_else(|| exact::exact_law(qp, &region.active_set));
    match derived {
        None => report.fail(
            check::LAW,
            &location,
            "the active set is linearly dependent: it has no law",
            "singular KKT matrix in exact arithmetic",
            "linearly independent rows",
        ),
        Some(law) => {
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
        let (z, lambda) = (region.law.primal(center), region.law.dual(center));
        let outcome = solver.solve_near(center, &z, Some(&region.active_set))?;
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
            let mut loose: Vec<usize> = region
                .active_set
                .rows()
                .iter()
                .copied()
                .filter(|&r| {
                    let scale = Tolerances::row_scale(qp.row_norm(r), rhs[r]);
                    (rhs[r] - gz[r]).abs() > tol.kkt * scale
                })
                .collect();
            let mut missing: Vec<usize> = s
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
            // Clarabel's rows are judged within its tolerance. Where they
            // differ from the set, the exact KKT point of the set at the
            // center decides: when it is the optimum, the set's rows are
            // on their bounds there and a row of positive slack is not
            // active (on a generated 5-parameter problem Clarabel called 4
            // rows of slack 1.6e-7 of their terms active beside a region of
            // radius 1.3e-7).
            if !(loose.is_empty() && missing.is_empty()) {
                if let Some(optimum) = exact::exact_optimum(qp, center, &region.active_set) {
                    loose.clear();
                    missing.retain(|&r| optimum.slack_signs[r] == std::cmp::Ordering::Equal);
                }
            }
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
    Ok(())
}

/// The stored polytope against the critical region of its active set: row
/// origins, mutual containment, and the stored Chebyshev ball (module docs,
/// items 1 and 2).
fn check_geometry(
    qp: &Mpqp,
    region: &CriticalRegion,
    bx: Option<&BoundingBox>,
    theta_box: Option<&BoundingBox>,
    tol: &Tolerances,
    backend: Backend,
    report: &mut Report,
    certs: &mut Certificates,
) {
    let unit = ParameterUnit::of(qp);
    let cap = unit.cap(LP_CAP);
    let location = format!("region {} (active set {})", region.id, region.active_set);
    let poly = &region.polytope;
    let stored = (&poly.a, &poly.b);
    let (a, b, origins) = match derived_polytope(qp, region, tol) {
        Err(why) => {
            report.fail(
                check::POLYTOPE,
                &location,
                format!("the critical region of the active set is empty: {why}"),
                "a nonempty region stored",
                "no region",
            );
            return;
        }
        Ok(d) => d,
    };
    // 1. Each stored row is the derived row of its origin (unit norms both).
    let wrong: Vec<String> = (0..poly.len())
        .filter_map(|r| {
            let o = poly.origins.get(r)?;
            let Some(k) = origins.iter().position(|x| x == o) else {
                return Some(format!("row {r}: {o:?} is no row of the critical region"));
            };
            let da = (poly.a.row(r) - a.row(k)).amax();
            let db = (poly.b[r] - b[k]).abs();
            let ok = da <= tol.agreement && db <= tol.agreement * unit.row_scale(1.0, b[k]);
            (!ok).then(|| format!("row {r}: {o:?} differs by {da:.2e} in a, {db:.2e} in b"))
        })
        .collect();
    report.check(
        check::ORIGINS,
        wrong.is_empty() && poly.origins.len() == poly.len(),
        || {
            FailureDetail::new(
                &location,
                "a stored row is not the row of the critical region its origin names",
                wrong.join("; "),
                "each row equal to the derived row of its origin",
            )
        },
    );
    // 2. Mutual containment.
    // The derived region lies in Theta (its rows are among them), so
    // Theta's box bounds it; each stored row is proven by its origin's row.
    let by_origin = |r: usize| {
        poly.origins
            .get(r)
            .and_then(|o| origins.iter().position(|x| x == o))
    };
    let to_stored = |k: usize| poly.origins.iter().position(|x| *x == origins[k]);
    let outcome = contained(stored, bx, (&a, &b), tol, unit, backend, &to_stored, true)
        .map_err(|(i, e)| {
            format!(
                "stored region exceeds derived row {i} ({:?}) by {e:.3e}",
                origins[i]
            )
        })
        .and_then(|x| {
            contained(
                (&a, &b),
                theta_box,
                stored,
                tol,
                unit,
                backend,
                &by_origin,
                true,
            )
            .map(|y| x && y)
            .map_err(|(i, e)| {
                format!(
                    "derived region exceeds stored row {i} ({:?}) by {e:.3e}",
                    poly.origins.get(i)
                )
            })
        });
    if let Ok(exact) = outcome {
        certs.claim(check::POLYTOPE, exact);
    }
    report.check(check::POLYTOPE, outcome.is_ok(), || {
        FailureDetail::new(
            &location,
            "the stored polytope is not the critical region of its active set",
            outcome.clone().err().unwrap_or_default(),
            "equal sets (mutual containment)",
        )
    });
    // 3. The stored ball: inside, of the Chebyshev radius, full-dimensional.
    let (center, radius) = (&region.chebyshev_center, region.chebyshev_radius);
    // The ball is judged in the band of the containment test below: a ball
    // may reach `kkt * row_scale` (in slack units) past a row, so its radius
    // may differ from the LP's by that band over the row's norm.
    let band = (0..poly.len())
        .filter_map(|i| {
            let norm = poly.a.row(i).norm();
            (norm > 0.0).then(|| tol.kkt * unit.row_scale(norm, poly.b[i]) / norm)
        })
        .fold(f64::INFINITY, f64::min);
    let slack = tol.agreement * radius.abs() + band.min(1.0).max(unit.min_radius(tol));
    let inner = (radius - slack).max(0.0);
    let agrees = |s: &lp::LpSolution| (s.x[qp.p()] - radius).abs() <= slack;
    let found = match lp::chebyshev(backend, &poly.a, &poly.b, cap) {
        LpOutcome::Optimal(s) if agrees(&s) => Some(s),
        first => match lp::chebyshev(lp::second_opinion(backend), &poly.a, &poly.b, cap) {
            LpOutcome::Optimal(s) if agrees(&s) => Some(s),
            second => match (first, second) {
                (LpOutcome::Optimal(s), _) | (_, LpOutcome::Optimal(s)) => Some(s),
                _ => None,
            },
        },
    };
    let best = found.as_ref().map_or(f64::NAN, |s| s.x[qp.p()]);
    let inside = center.len() == qp.p()
        && (0..poly.len()).all(|i| {
            let row = poly.a.row(i);
            poly.b[i] - (row * center)[0] + tol.kkt * unit.row_scale(row.norm(), poly.b[i])
                >= inner * row.norm()
        });
    let holds = inside
        && radius.is_finite()
        && (best - radius).abs() <= slack
        && unit.is_full_dimensional(tol, radius);
    report.check(check::CHEBYSHEV, holds, || {
        FailureDetail::new(
            &location,
            "the stored Chebyshev ball is not inside the region, not of its Chebyshev radius, or too thin",
            format!("center {:?}, radius {radius:.6e}; the LP's radius {best:.6e}", center.as_slice()),
            format!("a ball inside of radius within {slack:.1e} of the LP's, > {:.1e}", unit.min_radius(tol)),
        )
    });
    if holds {
        let exact_ball = exact::ball_inside(&poly.a, &poly.b, center, inner);
        let exact_bound = found.as_ref().is_some_and(|s| {
            exact::radius_at_most(
                &poly.a,
                &poly.b,
                cap,
                &s.duals,
                bx.and_then(|b| b.exact.as_ref()),
                radius + slack,
            )
        });
        let exact = exact_ball && exact_bound && inner > unit.min_radius(tol);
        certs.claim(check::CHEBYSHEV, exact);
    }
}

/// What the facet checks of one region found out for the overlap claim
/// (module docs, item 3).
#[derive(Default)]
struct Findings {
    /// Some facet is not covered by regions with a facet on its hyperplane
    /// facing back (or its link is unusable): this region and `flagged`
    /// are checked against every region whose box meets theirs.
    loose: bool,
    flagged: Vec<usize>,
    /// The regions that cover a facet from beyond: their facets need not
    /// be exactly parallel to this region's, so each pair is checked.
    touching: Vec<usize>,
}

/// Facet coverage and boundary checks of one region (module docs, item 2).
#[allow(clippy::too_many_arguments)]
fn check_facets(
    partition: &Partition,
    region: &CriticalRegion,
    boxes: &[Option<BoundingBox>],
    index: &PlaneIndex,
    lifted: (&DMatrix<f64>, &DVector<f64>, &DVector<f64>),
    tol: &Tolerances,
    backend: Backend,
    report: &mut Report,
    certs: &mut Certificates,
) -> Findings {
    let regions = &partition.regions;
    let poly = &region.polytope;
    let p = poly.a.ncols();
    let unit = ParameterUnit::of(&partition.problem.problem);
    let mut found = Findings::default();
    for row in 0..poly.len() {
        let location = format!(
            "region {}, facet row {row} ({:?})",
            region.id, poly.origins[row]
        );
        match region.neighbors[row] {
            Some(j) if !crate::partition::usable_link(partition, region.id, j) => {
                found.loose = true;
            }
            Some(j) => {
                let plane = Plane::new(&poly.a, &poly.b, row, unit);
                let mut eq = DMatrix::zeros(1, p);
                eq.row_mut(0).copy_from(&(-poly.a.row(row)));
                let eqb = DVector::from_element(1, -poly.b[row]);
                let (face_a, face_b) = stack(&[(&poly.a, &poly.b), (&eq, &eqb)]);
                let neighbor = &regions[j].polytope;
                let own = boxes[region.id].as_ref();
                let (center, radius) = own.map_or_else(
                    || (region.chebyshev_center.clone(), unit.cap(LP_CAP)),
                    BoundingBox::ball,
                );
                let near = Near {
                    center: &center,
                    radius,
                };
                let mut covered = match contained(
                    (&face_a, &face_b),
                    own,
                    (&neighbor.a, &neighbor.b),
                    tol,
                    unit,
                    backend,
                    &|_| None,
                    false,
                ) {
                    Ok(exact) => {
                        certs.claim(check::FACETS, exact);
                        found.touching.push(j);
                        // Over the boxes' intersection, which holds F.
                        let common = own
                            .zip(boxes[j].as_ref())
                            .and_then(|(a, b)| a.common_ball(b, a.band(b, tol)))
                            .unwrap_or((center.clone(), radius));
                        let common = Near {
                            center: &common.0,
                            radius: common.1,
                        };
                        if !plane.has_back_facing_row(&neighbor.a, &neighbor.b, common) {
                            // The neighbour holds the facet but does not
                            // start on its plane: it reaches back into this
                            // region.
                            found.loose = true;
                            found.flagged.push(j);
                        }
                        true
                    }
                    Err(_) => false,
                };
                if !covered {
                    // No facet-to-facet property here: the set difference
                    // with the regions that have a facet on the same
                    // hyperplane facing back (in a partition without
                    // overlaps only they can cover F), the recorded
                    // neighbour first.
                    let (u, h) = plane.normal();
                    let back = -u;
                    let meets = |x: usize| {
                        x != region.id
                            && boxes[x]
                                .as_ref()
                                .zip(own)
                                .is_some_and(|(a, b)| a.meets(b, a.band(b, tol)))
                    };
                    let ball_of = |x: usize| {
                        if x == region.id {
                            return None;
                        }
                        let (a, b) = boxes[x].as_ref().zip(own)?;
                        a.common_ball(b, a.band(b, tol))
                    };
                    let mut starting: Vec<usize> = index
                        .on_plane(regions, (&back, -h), near, ball_of)
                        .map(|(x, _)| x)
                        .collect();
                    starting.sort_by_key(|&x| (x != j, x));
                    starting.dedup();
                    let on_plane: Vec<&CriticalRegion> =
                        starting.iter().map(|&x| &regions[x]).collect();
                    let leftover =
                        facet_leftover(&poly.a, &poly.b, row, &polytopes(&on_plane), tol, unit);
                    covered = leftover.is_none();
                    found.touching.extend(&starting);
                    if let Some(leftover) = leftover {
                        // All regions around: a false "not covered" would
                        // cost a verdict; these pieces reach across F.
                        // Only those that hold a piece of F can cover it:
                        // the set difference runs on them alone.
                        let around: Vec<usize> = (0..regions.len()).filter(|&x| meets(x)).collect();
                        let list: Vec<&CriticalRegion> =
                            around.iter().map(|&x| &regions[x]).collect();
                        let meeting: Vec<usize> = pieces_meeting_facet(
                            &poly.a,
                            &poly.b,
                            row,
                            &polytopes(&list),
                            tol,
                            unit,
                        )
                        .into_iter()
                        .map(|k| around[k])
                        .collect();
                        let list: Vec<&CriticalRegion> =
                            meeting.iter().map(|&x| &regions[x]).collect();
                        covered = leftover_covered(
                            &leftover,
                            &poly.a,
                            &poly.b,
                            row,
                            &polytopes(&list),
                            tol,
                            unit,
                        );
                        if !covered {
                            // Only a seam left between the facet and the
                            // regions across it?
                            let mut all = starting.clone();
                            all.extend(&meeting);
                            let list: Vec<&CriticalRegion> =
                                all.iter().map(|&x| &regions[x]).collect();
                            covered = seam_covered(&leftover, &polytopes(&list), tol, unit);
                        }
                        found.loose = true;
                        found.flagged.extend(meeting);
                    }
                    if covered {
                        certs.claim(check::FACETS, false);
                    }
                }
                report.check(check::FACETS, covered, || {
                    FailureDetail::new(
                        &location,
                        format!("the facet is not covered by its neighbour {j} nor by the regions around it"),
                        "a piece of the facet in no region",
                        "covered",
                    )
                });
            }
            None => {
                // The lifted set's columns are in their units: a theta = (a C) theta'.
                let mut c = DVector::zeros(lifted.0.ncols());
                for k in 0..p {
                    c[k] = poly.a[(row, k)] * lifted.2[k];
                }
                let scale = unit.row_scale(poly.a.row(row).norm(), poly.b[row]);
                let beta = poly.b[row] + tol.kkt * scale;
                let outcome = bounded((lifted.0, lifted.1), None, &c, beta, backend, None);
                if let Ok(exact) = outcome {
                    certs.claim(check::BOUNDARY, exact);
                }
                report.check(check::BOUNDARY, outcome.is_ok(), || {
                    FailureDetail::new(
                        &location,
                        "the facet has no neighbour but feasible parameters lie beyond it",
                        format!(
                            "max a theta over Theta_f exceeds b by {:.6e}",
                            outcome.err().unwrap_or_default()
                        ),
                        format!("<= b = {:.6e}", poly.b[row]),
                    )
                });
            }
        }
    }
    found
}

/// The (A, b) of each region.
fn polytopes<'a>(list: &[&'a CriticalRegion]) -> Vec<(&'a DMatrix<f64>, &'a DVector<f64>)> {
    list.iter()
        .map(|x| (&x.polytope.a, &x.polytope.b))
        .collect()
}

/// True when the points just beyond the facet piece `{a x <= b, row
/// tight}` lie in the union of `pieces`. Everything is restricted to the
/// facet's hyperplane H = `{u x = h}` in coordinates of H (an orthonormal
/// basis of u's complement), so the set difference is one of ordinary
/// (p-1)-dimensional polytopes: an LP with the equality `u x = h` would
/// let its feasibility tolerance leak through rows nearly parallel to u
/// into in-plane errors many times larger, and report slivers of float
/// noise as holes.
fn facet_covered(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    row: usize,
    pieces: &[(&DMatrix<f64>, &DVector<f64>)],
    tol: &Tolerances,
    unit: ParameterUnit,
) -> bool {
    facet_leftover(a, b, row, pieces, tol, unit).is_none()
}

/// What [`facet_covered`] leaves: `None` when the facet is covered, else
/// the facet's plane and the parts of it (in H's coordinates; each holds a
/// ball of radius `min_radius`) that `pieces` leave uncovered. A facet of a
/// 1-parameter region is a point: its plane is `None`.
type Leftover = (Option<Plane>, Vec<(DMatrix<f64>, DVector<f64>)>);

fn facet_leftover(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    row: usize,
    pieces: &[(&DMatrix<f64>, &DVector<f64>)],
    tol: &Tolerances,
    unit: ParameterUnit,
) -> Option<Leftover> {
    let p = a.ncols();
    let norm = a.row(row).norm();
    if p < 2 || norm == 0.0 {
        // A facet of a 1-parameter region is a point: covered when a piece
        // holds it (within the band).
        let held = pieces.iter().any(|&(qa, qb)| {
            (0..qa.nrows()).all(|k| {
                let theta = a.row(row).transpose() * (b[row] / (norm * norm));
                let scale = unit.row_scale(qa.row(k).norm(), qb[k]);
                qb[k] - (qa.row(k) * &theta)[0] >= -tol.kkt * scale
            })
        });
        return (!held).then(|| (None, Vec::new()));
    }
    let plane = Plane::new(a, b, row, unit);
    // The face is empty on H: nothing to cover.
    let face = plane.restrict(a, b, Some(row), Rule::Face, tol.kkt, tol)?;
    let mut left = Vec::new();
    let restricted = restrict_pieces(&plane, pieces, tol);
    uncovered_parts(
        &face.0,
        &face.1,
        &restricted.iter().collect::<Vec<_>>(),
        tol,
        unit,
        false,
        &mut left,
    );
    (!left.is_empty()).then_some((Some(plane), left))
}

/// `pieces` restricted to `plane` by the points just beyond it.
fn restrict_pieces(
    plane: &Plane,
    pieces: &[(&DMatrix<f64>, &DVector<f64>)],
    tol: &Tolerances,
) -> Vec<(DMatrix<f64>, DVector<f64>)> {
    pieces
        .iter()
        .filter_map(|&(qa, qb)| plane.restrict(qa, qb, None, Rule::Across, tol.kkt, tol))
        .collect()
}

/// True when the parts `left` of a facet (from [`facet_leftover`]) are
/// covered by `pieces`: the leftover of a first set of pieces is all a
/// second set has to cover, so regions around a facet are tried on its
/// uncovered parts only, not on the whole facet again.
fn leftover_covered(
    (plane, left): &Leftover,
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    row: usize,
    pieces: &[(&DMatrix<f64>, &DVector<f64>)],
    tol: &Tolerances,
    unit: ParameterUnit,
) -> bool {
    let Some(plane) = plane else {
        return facet_covered(a, b, row, pieces, tol, unit);
    };
    let restricted = restrict_pieces(plane, pieces, tol);
    let restricted: Vec<_> = restricted.iter().collect();
    left.iter().all(|(la, lb)| {
        let mut still = Vec::new();
        uncovered_parts(la, lb, &restricted, tol, unit, true, &mut still);
        still.is_empty()
    })
}

/// True when the parts `left` of a facet (from [`facet_leftover`]) are
/// covered by `pieces` widened across the facet by a seam of
/// `ParameterUnit::seam`, 1e-8 times max(unit, |theta|) at each part
/// (within tolerance only). Neighbours' rows on a common plane come from
/// two laws and meet to round-off times |theta|: on
/// ppopt-gen-x10-t5-m25-s6 a neighbour starts 1.9e-6 beyond a facet at
/// |theta| ~ 711 whose plane passes 0.5 from the origin, outside the band
/// relative to the row's offset. A row loosened by 1e-4 leaves a far wider
/// gap and fails.
fn seam_covered(
    (plane, left): &Leftover,
    pieces: &[(&DMatrix<f64>, &DVector<f64>)],
    tol: &Tolerances,
    unit: ParameterUnit,
) -> bool {
    let Some(plane) = plane else {
        return false;
    };
    // |theta| about a part: its ball's largest.
    let reach = |la: &DMatrix<f64>, lb: &DVector<f64>| {
        let dim = la.ncols();
        match lp::chebyshev(Backend::Kernel, la, lb, unit.cap(LP_CAP)) {
            LpOutcome::Optimal(s) => {
                Some(plane.point(&s.x.rows(0, dim).into_owned()).amax() + s.x[dim])
            }
            _ => None,
        }
    };
    left.iter().all(|part| {
        let mut part = part.clone();
        let Some(mut at) = reach(&part.0, &part.1) else {
            return false;
        };
        // An elongated part reaches beyond its ball: what is left at the
        // seam of the ball's |theta| is tried again at its own.
        for _ in 0..SEAM_TRIALS {
            let widened = plane.with_seam(unit.seam(at));
            let restricted = restrict_pieces(&widened, pieces, tol);
            let mut still = Vec::new();
            uncovered_parts(
                &part.0,
                &part.1,
                &restricted.iter().collect::<Vec<_>>(),
                tol,
                unit,
                true,
                &mut still,
            );
            let Some(next) = still.pop() else {
                return true;
            };
            match reach(&next.0, &next.1) {
                Some(further) if further > 1.5 * at => {
                    at = further;
                    part = next;
                }
                _ => return false,
            }
        }
        false
    })
}

/// Widenings by [`seam_covered`] of one part, at most (each at 1.5 times
/// the |theta| of the one before).
const SEAM_TRIALS: usize = 8;

/// The positions in `pieces` of those that hold a (p-1)-dimensional piece
/// of the points just beyond the facet `{a x <= b, row tight}` (in H's
/// coordinates, as [`facet_covered`]): every region that may cover it.
fn pieces_meeting_facet(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    row: usize,
    pieces: &[(&DMatrix<f64>, &DVector<f64>)],
    tol: &Tolerances,
    unit: ParameterUnit,
) -> Vec<usize> {
    if a.ncols() < 2 || a.row(row).norm() == 0.0 {
        return (0..pieces.len()).collect();
    }
    let plane = Plane::new(a, b, row, unit);
    let Some(face) = plane.restrict(a, b, Some(row), Rule::Face, tol.kkt, tol) else {
        return Vec::new();
    };
    (0..pieces.len())
        .filter(|&k| {
            let (qa, qb) = pieces[k];
            plane
                .restrict(qa, qb, None, Rule::Across, tol.kkt, tol)
                .is_some_and(|(ra, rb)| {
                    let (ia, ib) = stack(&[(&face.0, &face.1), (&ra, &rb)]);
                    match lp::chebyshev(Backend::Kernel, &ia, &ib, unit.cap(LP_CAP)) {
                        LpOutcome::Optimal(s) => unit.is_full_dimensional(tol, s.x[ia.ncols()]),
                        // A failed solve cannot rule the piece out.
                        LpOutcome::Infeasible => false,
                        _ => true,
                    }
                })
        })
        .collect()
}

/// The parts of `{a y <= b}` (in H's coordinates) that the union of
/// `pieces` leaves uncovered, each holding a ball of radius `min_radius`
/// (in `unit`),
/// pushed to `out` (after the first if `first_only`): none when the
/// difference is thin.
fn uncovered_parts(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    pieces: &[&(DMatrix<f64>, DVector<f64>)],
    tol: &Tolerances,
    unit: ParameterUnit,
    first_only: bool,
    out: &mut Vec<(DMatrix<f64>, DVector<f64>)>,
) {
    difference(a, b, pieces, pieces, (false, 0), tol, unit, first_only, out);
}

/// Parts left over that are subtracted again by [`difference`] on one
/// path, at most: each holds a ball outside the pieces subtracted before.
const REPAIRS: usize = 16;

/// [`uncovered_parts`] of the cell `{a y <= b}` by `pieces`, a part of
/// `all` (those that meet the cell): a part left over whose ball's center
/// lies in a piece of `all` (one an LP wrongly judged to miss an enclosing
/// cell) has that piece subtracted (`forced`: the first piece is taken
/// without asking the LP again) before it is reported, up to `repairs`
/// times.
#[allow(clippy::too_many_arguments)]
fn difference(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    pieces: &[&(DMatrix<f64>, DVector<f64>)],
    all: &[&(DMatrix<f64>, DVector<f64>)],
    (forced, repairs): (bool, usize),
    tol: &Tolerances,
    unit: ParameterUnit,
    first_only: bool,
    out: &mut Vec<(DMatrix<f64>, DVector<f64>)>,
) {
    let cap = unit.cap(LP_CAP);
    // Full-dimensional by the kernel's Chebyshev LP; `failed`: the answer
    // where the solve fails.
    let thick = |a: &DMatrix<f64>, b: &DVector<f64>, failed: bool| match lp::chebyshev(
        Backend::Kernel,
        a,
        b,
        cap,
    ) {
        LpOutcome::Optimal(s) => unit.is_full_dimensional(tol, s.x[a.ncols()]),
        LpOutcome::Infeasible => false,
        _ => failed,
    };
    // A part of the cell: a failed solve cannot prove a hole.
    let full = |a: &DMatrix<f64>, b: &DVector<f64>| thick(a, b, false);
    // Whether a piece meets the cell: only a thin or empty intersection
    // rules it out. A failed solve keeps the piece (subtracting a piece
    // that misses costs work, skipping one that covers reports a hole: on
    // ppopt-gen-x10-t5-m25-s6 a cell of radius 9.5e-6 inside a piece with
    // 4.8e-4 to spare was left over that way).
    let meets = |a: &DMatrix<f64>, b: &DVector<f64>| thick(a, b, true);
    // A part left over is reported only with a ball that fits, checked row
    // by row at either solver's center: an LP solved near its tolerance
    // claims radii of 1e-8 whose balls lie outside the part.
    let ball = |a: &DMatrix<f64>, b: &DVector<f64>| {
        solver_balls(a, b, cap, Backend::Kernel).find_map(|(center, radius, fits)| {
            unit.is_full_dimensional(tol, radius.min(fits))
                .then_some(center)
        })
    };
    // Pieces that miss the cell are skipped in a loop, not by recursion:
    // around a facet of a 49,236-region partition there are thousands, and
    // one frame each overflowed a worker's stack.
    let mut start = 0;
    let (qa, qb) = loop {
        let Some(&(qa, qb)) = pieces.get(start) else {
            let Some(center) = ball(a, b) else {
                return;
            };
            // Subtracted, the piece leaves parts beyond one of its rows,
            // whose balls lie outside it.
            let inside = all
                .iter()
                .find(|&&(qa, qb)| unit.is_full_dimensional(tol, fitting_radius(qa, qb, &center)));
            match inside {
                Some(&piece) if repairs < REPAIRS => difference(
                    a,
                    b,
                    &[piece],
                    all,
                    (true, repairs + 1),
                    tol,
                    unit,
                    first_only,
                    out,
                ),
                _ => out.push((a.clone(), b.clone())),
            }
            return;
        };
        start += 1;
        if forced && start == 1 {
            break (qa, qb);
        }
        let (ia, ib) = stack(&[(a, b), (qa, qb)]);
        if meets(&ia, &ib) {
            break (qa, qb);
        }
    };
    // A piece that misses the cell misses every part of it below: test the
    // rest once here, not again in each part's recursion (around a facet of
    // a 49,236-region partition a difference of 5 pieces took 200-1,400
    // LPs, one of 115 pieces 69,000).
    let rest: Vec<&(DMatrix<f64>, DVector<f64>)> = pieces[start..]
        .iter()
        .copied()
        .filter(|(ra, rb)| {
            let (ia, ib) = stack(&[(a, b), (ra, rb)]);
            meets(&ia, &ib)
        })
        .collect();
    // F \ Q = union over k of F ∩ {q_k y >= b_k} ∩ {q_l y <= b_l, l < k}.
    for k in 0..qa.nrows() {
        let mut ra = DMatrix::zeros(k + 1, a.ncols());
        let mut rb = DVector::zeros(k + 1);
        for l in 0..k {
            ra.row_mut(l).copy_from(&qa.row(l));
            rb[l] = qb[l];
        }
        ra.row_mut(k).copy_from(&(-qa.row(k)));
        rb[k] = -qb[k];
        let (pa, pb) = stack(&[(a, b), (&ra, &rb)]);
        if full(&pa, &pb) {
            difference(
                &pa,
                &pb,
                &rest,
                all,
                (false, repairs),
                tol,
                unit,
                first_only,
                out,
            );
            if first_only && !out.is_empty() {
                return;
            }
        }
    }
}

/// The overlap claim of one candidate pair: no ball of radius
/// `tol.min_radius` (times `max(unit, |theta|)`) in the intersection.
fn check_overlap(
    partition: &Partition,
    (i, j): (usize, usize),
    boxes: &[Option<BoundingBox>],
    tol: &Tolerances,
    backend: Backend,
    report: &mut Report,
    certs: &mut Certificates,
) {
    let regions = &partition.regions;
    let unit = ParameterUnit::of(&partition.problem.problem);
    let cap = unit.cap(LP_CAP);
    let (a, b) = stack(&[
        (&regions[i].polytope.a, &regions[i].polytope.b),
        (&regions[j].polytope.a, &regions[j].polytope.b),
    ]);
    let bx = boxes[i].as_ref();
    if let Some(proof) =
        bx.and_then(|bx| separating_rows(&a, &b, regions[i].polytope.len(), bx, tol, unit))
    {
        report.pass(check::OVERLAP);
        certs.claim(check::OVERLAP, proof);
        return;
    }
    // A row of one region with the other's whole box beyond it: the
    // interiors are disjoint, proven by the exact box without LP.
    let by_box = boxes[i]
        .as_ref()
        .zip(boxes[j].as_ref())
        .and_then(|(bi, bj)| {
            box_beyond_a_row(&regions[i].polytope.a, &regions[i].polytope.b, bj)
                .or_else(|| box_beyond_a_row(&regions[j].polytope.a, &regions[j].polytope.b, bi))
        });
    if by_box == Some(true) {
        report.pass(check::OVERLAP);
        certs.claim(check::OVERLAP, true);
        return;
    }
    // Thin relative to where the intersection lies: rows of two laws meet
    // to round-off times |theta| (two regions of radius 0.7 at |theta| ~ 119
    // on ppopt-gen-x8-t4-m20-s5 share a slab of width 9e-9, 7e-11 of
    // |theta|, where both laws are optimal to 1e-12).
    let p = a.ncols();
    let limit = |s: &lp::LpSolution| tol.min_radius * unit.value().max(s.x.rows(0, p).amax());
    let thin = |s: &lp::LpSolution| s.x[p] <= limit(s);
    // Both solvers' balls are kept: a reported overlap needs one that fits.
    let mut witnesses: Vec<lp::LpSolution> = Vec::new();
    let solution = match lp::chebyshev(backend, &a, &b, cap) {
        LpOutcome::Optimal(s) if thin(&s) => Some(s),
        first => match lp::chebyshev(lp::second_opinion(backend), &a, &b, cap) {
            LpOutcome::Optimal(s) if thin(&s) => Some(s),
            second => {
                let mut both = [first, second].into_iter().filter_map(|o| match o {
                    LpOutcome::Optimal(s) => Some(s),
                    _ => None,
                });
                let kept = both.next();
                witnesses.extend(both);
                kept
            }
        },
    };
    // Infeasible Chebyshev LPs cannot happen (the radius is free); a
    // failed solve is no verdict.
    let radius = solution.as_ref().map_or(f64::INFINITY, |s| s.x[p]);
    let bound = solution.as_ref().map_or(unit.min_radius(tol), limit);
    // A slab up to `ParameterUnit::seam` (1e-8 times max(unit, |theta|))
    // where both laws are optimal (KKT to `kkt`, the verifier's own
    // residuals) is a seam where several regions meet (rows of two laws
    // agree to round-off, not exactly), not a partition error: held within
    // tolerance only. A row loosened by 1e-4 makes a slab far wider and
    // fails.
    let qp = &partition.problem.problem;
    let optimal_at = |k: usize, theta: &DVector<f64>| {
        let r = &regions[k];
        let z = r.primal(theta);
        let lambda = r.dual(theta);
        z.len() == qp.n()
            && lambda.len() == r.active_set.len()
            && crate::kkt::kkt_residuals(qp, theta, &z, &r.active_set, &lambda).max() <= tol.kkt
    };
    // Lazy: most pairs are thin without it, and each side costs a KKT check.
    let seam = || {
        solution.as_ref().is_some_and(|s| {
            let center = s.x.rows(0, p).into_owned();
            radius <= unit.seam(center.amax()) && optimal_at(i, &center) && optimal_at(j, &center)
        })
    };
    let mut holds = radius <= bound || seam();
    // An overlap is reported only with a ball that fits: the LP's center,
    // checked row by row. Where it does not fit, the LP's radius is not
    // borne out (LPs solved at tolerances near the bound; HiGHS at
    // tolerances of 1e-10 finds radius 0 there on ppopt-gen-x10-t5-m25-s6),
    // and the LP is solved again about its center (below).
    let mut fits = if holds {
        f64::NEG_INFINITY
    } else {
        solution
            .iter()
            .chain(&witnesses)
            .map(|s| fitting_radius(&a, &b, &s.x.rows(0, p).into_owned()))
            .fold(f64::NEG_INFINITY, f64::max)
    };
    let mut witnessed = fits > bound;
    // Undecided: solve again about each center (`localized_chebyshev`).
    // Far rows (a parameter-set row at 1e7) set the LP's units and so its
    // absolute tolerance; about the center, in units of the reach, the
    // simplex resolves far below 1e-9.
    let mut localized = false;
    if !holds && !witnessed {
        'centers: for s in solution.iter().chain(&witnesses) {
            let center = s.x.rows(0, p).into_owned();
            let reach = LOCAL_REACH * unit.value().max(center.amax());
            for be in [backend, lp::second_opinion(backend)] {
                match localized_chebyshev(&a, &b, &center, reach, bound, be) {
                    Local::Thin => {
                        localized = true;
                        break 'centers;
                    }
                    Local::Fits(radius) => {
                        (witnessed, fits) = (true, radius);
                        break 'centers;
                    }
                    Local::Unknown => {}
                }
            }
        }
        holds = localized;
    }
    report.check(check::OVERLAP, holds, || {
        let found = if witnessed {
            format!("Chebyshev radius of the intersection {radius:.3e}; a ball of radius {fits:.3e} fits")
        } else {
            format!("undecided: the LPs give radius {radius:.3e} but their ball does not fit (radius {fits:.3e} at its center), and the LPs about the center prove nothing")
        };
        FailureDetail::new(
            format!("regions {i} and {j}"),
            "the interiors of two regions intersect",
            found,
            format!("<= {bound:.1e} (min_radius times max(unit, |theta|))"),
        )
    });
    if holds {
        let bx = bx.and_then(|b| b.exact.as_ref());
        let thin = !localized && solution.as_ref().is_some_and(|s| s.x[p] <= bound);
        let exact = thin
            && solution
                .as_ref()
                .is_some_and(|s| exact::radius_at_most(&a, &b, cap, &s.duals, bx, bound));
        certs.claim(check::OVERLAP, exact);
    }
}

/// The end of [`localized_chebyshev`].
enum Local {
    /// No ball of radius above the bound in the pair's intersection.
    Thin,
    /// A ball of this radius (above the bound) fits every row.
    Fits(f64),
    Unknown,
}

/// Rounds of [`localized_chebyshev`]: each adds the rows its ball leaves.
const LOCAL_ROUNDS: usize = 8;

/// The Chebyshev LP solved again about `center`, in units of `reach`
/// (theta = center + reach y), so that the solvers' absolute tolerances are
/// fractions of the local geometry, not of the set's units: first on the
/// rows within `reach` of the center, then, as long as its ball leaves some
/// other row, with those rows added (constraint generation). Fewer rows
/// bound a larger set, so a thin answer on some of the rows holds for the
/// pair (within tolerance only: the shifted offsets are rounded); a ball
/// that no row leaves is an overlap. On a sheet reaching from |theta| ~ 222
/// to a region near the origin (generated x10-t5-m25, seed 9) the near rows
/// alone let the ball slide 8e-3 away, and the LPs proved nothing where
/// HiGHS finds radius 0.
fn localized_chebyshev(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    center: &DVector<f64>,
    reach: f64,
    bound: f64,
    backend: Backend,
) -> Local {
    let p = a.ncols();
    let shifted = b - a * center;
    let norms: Vec<f64> = (0..a.nrows()).map(|r| a.row(r).norm()).collect();
    let mut near: Vec<usize> = (0..a.nrows())
        .filter(|&r| shifted[r] <= reach * norms[r])
        .collect();
    for _ in 0..LOCAL_ROUNDS {
        let na = DMatrix::from_fn(near.len(), p, |r, k| a[(near[r], k)]);
        let nb = DVector::from_fn(near.len(), |r, _| shifted[near[r]] / reach);
        let LpOutcome::Optimal(s) = lp::chebyshev(backend, &na, &nb, 1.0) else {
            return Local::Unknown;
        };
        let radius = s.x[p] * reach;
        if radius <= bound {
            return Local::Thin;
        }
        let x = center + s.x.rows(0, p) * reach;
        let left: Vec<usize> = (0..a.nrows())
            .filter(|r| !near.contains(r))
            .filter(|&r| b[r] - (a.row(r) * &x)[0] < radius * norms[r])
            .collect();
        if left.is_empty() {
            let fit = fitting_radius(a, b, &x);
            return if fit > bound {
                Local::Fits(fit)
            } else {
                Local::Unknown
            };
        }
        near.extend(left);
    }
    Local::Unknown
}

/// How far from an LP's center (in units of max(unit, |center|)) the rows
/// of the localized re-solve of an undecided overlap reach: far above the
/// overlap bound (1e-9 of the same scale), far below a region's size.
const LOCAL_REACH: f64 = 1e-5;

/// The Chebyshev ball of `{a x <= b}` by `backend`, then by its second
/// opinion, each as (center, the LP's radius, the radius that fits about
/// the center row by row), lazily: LPs solved near their tolerance claim
/// radii whose balls lie outside the set.
fn solver_balls<'a>(
    a: &'a DMatrix<f64>,
    b: &'a DVector<f64>,
    cap: f64,
    backend: Backend,
) -> impl Iterator<Item = (DVector<f64>, f64, f64)> + 'a {
    [backend, lp::second_opinion(backend)]
        .into_iter()
        .filter_map(move |be| match lp::chebyshev(be, a, b, cap) {
            LpOutcome::Optimal(s) => {
                let center = s.x.rows(0, a.ncols()).into_owned();
                let fits = fitting_radius(a, b, &center);
                Some((center, s.x[a.ncols()], fits))
            }
            _ => None,
        })
}

/// The radius of the largest ball about `center` inside `{a x <= b}`
/// (negative when the center lies outside).
fn fitting_radius(a: &DMatrix<f64>, b: &DVector<f64>, center: &DVector<f64>) -> f64 {
    (0..a.nrows())
        .map(|r| {
            let row = a.row(r);
            let slack = b[r] - (row * center)[0];
            let norm = row.norm();
            if norm > 0.0 {
                slack / norm
            } else if slack >= 0.0 {
                f64::INFINITY
            } else {
                f64::NEG_INFINITY
            }
        })
        .fold(f64::INFINITY, f64::min)
}

/// `Some(true)` when a row `a_r x <= b_r` has the whole exact box on its
/// far side (`min a_r x >= b_r` over the box, in exact arithmetic), so the
/// region of the rows and the one in the box share no interior point.
fn box_beyond_a_row(a: &DMatrix<f64>, b: &DVector<f64>, bx: &BoundingBox) -> Option<bool> {
    // Only an exact proof settles the pair here; a float-only one (a box
    // touching the row) goes to the LP, whose multipliers may prove it.
    (0..a.nrows()).find_map(|r| {
        let away = -a.row(r).transpose();
        let proven = bx.support(&away) <= -b[r]
            && bx.exact.as_ref().is_some_and(|eb| {
                exact::dyadics(away.iter().copied())
                    .is_some_and(|q| exact::at_most(&eb.support_of(&q).into(), -b[r]))
            });
        proven.then_some(true)
    })
}

/// Most candidate pairs are neighbours: a row of the first region and a row
/// of the second are opposite (`a' ~= -a`) and fence the intersection into
/// a slab of width `(b + b') / |a|` ~ 0. Those two rows, with multipliers
/// 1, are the Farkas-type certificate of the overlap claim (item 2 of
/// `exact`) without an LP. `first` is the first region's row count in the
/// stacked `(a, b)`; `bx` its box. `Some(true)` when proven exactly.
fn separating_rows(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    first: usize,
    bx: &BoundingBox,
    tol: &Tolerances,
    unit: ParameterUnit,
) -> Option<bool> {
    let m = a.nrows();
    let norms: Vec<f64> = (0..m).map(|r| a.row(r).norm()).collect();
    let (mut best, mut pair) = (f64::INFINITY, None);
    for r in 0..first {
        for s in first..m {
            let cosine = a.row(r).dot(&a.row(s)) / (norms[r] * norms[s]);
            if cosine < -1.0 + OPPOSITE {
                let e = -(a.row(r) + a.row(s)).transpose();
                let bound = (b[r] + b[s] + bx.support(&e)) / (norms[r] + norms[s]);
                if bound < best {
                    (best, pair) = (bound, Some((r, s)));
                }
            }
        }
    }
    let (r, s) = pair?;
    if best > unit.min_radius(tol) {
        return None;
    }
    let mut y = DVector::zeros(m + 1);
    y[r] = 1.0;
    y[s] = 1.0;
    Some(exact::radius_at_most(
        a,
        b,
        unit.cap(LP_CAP),
        &y,
        bx.exact.as_ref(),
        unit.min_radius(tol),
    ))
}

/// Counts finished claims and tells `options.progress`.
struct Progress<'a> {
    done: AtomicUsize,
    total: usize,
    notify: Option<&'a (dyn Fn(usize, usize) + Sync)>,
}

impl Progress<'_> {
    fn step(&self) {
        let done = self.done.fetch_add(1, Ordering::Relaxed) + 1;
        if let Some(f) = self.notify {
            f(done, self.total);
        }
    }
}

/// Pairs of regions that have facets on one hyperplane facing the same
/// way, where one of them is an interior facet (a neighbour is recorded
/// across it), with bounding boxes that meet.
fn same_plane_pairs(
    regions: &[CriticalRegion],
    index: &PlaneIndex,
    boxes: &[Option<BoundingBox>],
    tol: &Tolerances,
    unit: ParameterUnit,
) -> Vec<(usize, usize)> {
    regions
        .par_iter()
        .flat_map_iter(|region| {
            let poly = &region.polytope;
            let mut found = Vec::new();
            let Some(own) = boxes[region.id].as_ref() else {
                return found;
            };
            let (center, radius) = own.ball();
            let near = Near {
                center: &center,
                radius,
            };
            for k in 0..poly.len() {
                let norm = poly.a.row(k).norm();
                if region.neighbors[k].is_none() || norm == 0.0 || !norm.is_finite() {
                    continue;
                }
                let n = poly.a.row(k).transpose() / norm;
                let ball_of = |j: usize| {
                    if j == region.id {
                        return None;
                    }
                    own.common_ball(boxes[j].as_ref()?, -unit.min_radius(tol))
                };
                for (j, _) in index.on_plane(regions, (&n, poly.b[k] / norm), near, ball_of) {
                    found.push((region.id.min(j), region.id.max(j)));
                }
            }
            found
        })
        .collect()
}

/// The center of one of the largest regions (by stored Chebyshev radius,
/// proven by `certified.chebyshev`) lies in no other region: some row of
/// each is violated by more than the band, re-proven exactly where the
/// `Some` says so. `None` when the few largest all fail.
fn single_cover_point(
    regions: &[CriticalRegion],
    tol: &Tolerances,
    unit: ParameterUnit,
) -> Option<bool> {
    let mut order: Vec<usize> = (0..regions.len())
        .filter(|&i| regions[i].chebyshev_radius.is_finite())
        .collect();
    order.sort_by(|&x, &y| {
        regions[y]
            .chebyshev_radius
            .total_cmp(&regions[x].chebyshev_radius)
    });
    order.into_iter().take(5).find_map(|i| {
        let x = &regions[i].chebyshev_center;
        if regions[i].chebyshev_radius <= unit.min_radius(tol)
            || x.len() != regions[i].polytope.a.ncols()
        {
            return None;
        }
        let mut exact = true;
        for (j, other) in regions.iter().enumerate() {
            if j == i {
                continue;
            }
            let (a, b) = (&other.polytope.a, &other.polytope.b);
            let row = (0..b.len()).find(|&k| {
                let scale = unit.row_scale(a.row(k).norm(), b[k]);
                (a.row(k) * x)[0] - b[k] > tol.kkt * scale
            })?;
            exact &= exact::beyond_row(a, b, row, x);
        }
        Some(exact)
    })
}

/// All certified checks (module docs), in parallel (rayon): per region the
/// re-derivation, geometry and facets, then the candidate pairs. Returns the
/// exact-certificate counts; with `options.exact` a claim that holds only
/// within tolerance fails `certified.exact`.
pub fn check_partition_certified(
    partition: &Partition,
    tol: &Tolerances,
    options: &CertifyOptions<'_>,
    report: &mut Report,
) -> Result<Certificates, VerifyError> {
    let qp = &partition.problem.problem;
    let mut certs = Certificates::default();
    // Reported by the sampled checks; here it only gates what can be followed.
    if !check_structure(partition, &mut Report::new()) {
        report.fail(
            crate::partition::check::STRUCTURE,
            "partition",
            "ids or neighbour lists do not fit the polytopes; certified checks skipped",
            "inconsistent lists",
            "one id per position, one neighbour entry per polytope row",
        );
        return Ok(certs);
    }
    let backend = options.backend;
    let unit = ParameterUnit::of(qp);
    let hf = HessianFactor::new(qp);
    let regions = &partition.regions;
    let progress = Progress {
        done: AtomicUsize::new(0),
        total: 3 * regions.len(),
        notify: options.progress,
    };
    let theta_box = BoundingBox::of(qp.theta_a(), qp.theta_b(), backend, None);
    // Every LP's radius cap: the box of last resort, so that no region
    // drops out of the overlap sweep (an unbounded parameter set).
    let p = qp.p();
    let cap_box = BoundingBox {
        lo: DVector::from_element(p, -unit.cap(LP_CAP)),
        hi: DVector::from_element(p, unit.cap(LP_CAP)),
        exact: None,
    };
    let outer = theta_box.as_ref().unwrap_or(&cap_box);
    let boxes: Vec<Option<BoundingBox>> = regions
        .par_iter()
        .map(|r| {
            let bx = BoundingBox::of(&r.polytope.a, &r.polytope.b, backend, Some(outer));
            progress.step();
            bx
        })
        .collect();
    // The boundary LPs mix parameters and variables of any two scales
    // (a Theta of size 1.4e-4 beside z of size 1e2): every column in its
    // own unit, by exact powers of two (`sampling::column_units`).
    let (lifted_a, lifted_b) = qp.lifted_feasible_set();
    let lifted_units = crate::sampling::column_units(&lifted_a);
    let lifted_a = &lifted_a * DMatrix::from_diagonal(&lifted_units);
    let index = PlaneIndex::new(regions);
    // 1.-2. Per region.
    let per_region: Vec<Result<(Report, Certificates, Findings), VerifyError>> = regions
        .par_iter()
        .map_init(
            || ReferenceSolver::new(qp, tol),
            |solver, region| {
                let solver = solver.as_mut().map_err(|e| VerifyError::ReferenceSetup {
                    reason: e.to_string(),
                })?;
                let mut r = Report::new();
                let mut c = Certificates::default();
                check_region(qp, &hf, tol, solver, region, &mut r)?;
                let bx = boxes[region.id].as_ref();
                check_geometry(
                    qp,
                    region,
                    bx,
                    theta_box.as_ref(),
                    tol,
                    backend,
                    &mut r,
                    &mut c,
                );
                let findings = check_facets(
                    partition,
                    region,
                    &boxes,
                    &index,
                    (&lifted_a, &lifted_b, &lifted_units),
                    tol,
                    backend,
                    &mut r,
                    &mut c,
                );
                progress.step();
                Ok((r, c, findings))
            },
        )
        .collect();
    // Regions whose every pair of meeting boxes is checked (item 3).
    let mut loose = vec![false; regions.len()];
    let mut pairs: Vec<(usize, usize)> = Vec::new();
    for (id, r) in per_region.into_iter().enumerate() {
        let (r, c, findings) = r?;
        if findings.loose {
            loose[id] = true;
        }
        for x in findings.flagged {
            loose[x] = true;
        }
        pairs.extend(
            findings
                .touching
                .into_iter()
                .map(|x| (id.min(x), id.max(x))),
        );
        report.merge(r);
        certs.merge(c);
    }
    // 3. Overlap of candidate pairs (module docs, item 3): regions that
    // start on a common hyperplane, and for loose regions every region
    // whose bounding box meets theirs (a sweep over the first coordinate);
    // every such pair when no point is proven to lie in exactly one region.
    match single_cover_point(regions, tol, unit) {
        Some(exact) => {
            report.pass(check::OVERLAP);
            certs.claim(check::OVERLAP, exact);
        }
        None => loose.iter_mut().for_each(|x| *x = true),
    }
    let mut order: Vec<usize> = (0..regions.len()).filter(|&i| boxes[i].is_some()).collect();
    let lo = |i: usize| boxes[i].as_ref().map_or(f64::INFINITY, |b| b.lo[0]);
    order.sort_by(|&x, &y| lo(x).total_cmp(&lo(y)));
    // Each loose region against every region whose box starts before its
    // own ends (a prefix of `order`): the pairs with a loose member and
    // meeting boxes. Walking from every region instead (the classic sweep)
    // cost 49 s on x10-s6, where boxes of needles span Theta and only
    // 5,622 of 49,236 regions are loose.
    let starts: Vec<f64> = order.iter().map(|&i| lo(i)).collect();
    let (boxes_ref, order_ref) = (&boxes, &order);
    let loose_ids: Vec<usize> = order.iter().copied().filter(|&i| loose[i]).collect();
    let swept: Vec<(usize, usize)> = loose_ids
        .par_iter()
        .flat_map_iter(|&i| {
            let bi = boxes_ref[i].as_ref().expect("filtered");
            let end = starts.partition_point(|&x| x <= bi.hi[0] - unit.min_radius(tol));
            order_ref[..end]
                .iter()
                .filter(move |&&j| {
                    j != i
                        && boxes_ref[j]
                            .as_ref()
                            .is_some_and(|bj| bi.meets(bj, -unit.min_radius(tol)))
                })
                .map(move |&j| (i.min(j), i.max(j)))
        })
        .collect();
    pairs.extend(swept);
    pairs.extend(same_plane_pairs(regions, &index, &boxes, tol, unit));
    pairs.par_sort_unstable();
    pairs.dedup();
    let per_pair = (regions.len().max(1) as f64) / (pairs.len().max(1) as f64);
    let credited = AtomicUsize::new(0);
    // Folded per thread (rayon keeps the order of the merges): one report
    // per pair would hold gigabytes on millions of pairs.
    let (r, c) = pairs
        .par_iter()
        .enumerate()
        .fold(
            || (Report::new(), Certificates::default()),
            |(mut r, mut c), (k, &pair)| {
                check_overlap(partition, pair, &boxes, tol, backend, &mut r, &mut c);
                // Progress counts a region's worth of pairs as one step.
                let due = ((k + 1) as f64 * per_pair) as usize;
                while credited.load(Ordering::Relaxed) < due.min(regions.len()) {
                    if credited.fetch_add(1, Ordering::Relaxed) < regions.len() {
                        progress.step();
                    }
                }
                (r, c)
            },
        )
        .reduce(
            || (Report::new(), Certificates::default()),
            |(mut r, mut c), (r2, c2)| {
                r.merge(r2);
                c.merge(c2);
                (r, c)
            },
        );
    report.merge(r);
    certs.merge(c);
    if options.exact {
        for (check, t) in &certs.0 {
            report.check(check::EXACT, t.tolerance == 0, || {
                FailureDetail::new(
                    *check,
                    "claims hold only within tolerance: no certificate survived the exact re-check",
                    format!("{} of {} claims", t.tolerance, t.exact + t.tolerance),
                    "every claim exactly certified (--exact)",
                )
            });
        }
    }
    Ok(certs)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_localized_re_solve_adds_the_rows_its_ball_leaves() {
        let rows = |r: &[[f64; 2]], b: &[f64]| {
            (
                DMatrix::from_fn(r.len(), 2, |i, j| r[i][j]),
                DVector::from_column_slice(b),
            )
        };
        let center = DVector::zeros(2);
        for backend in [Backend::Kernel, Backend::Clarabel] {
            // A slab 1e-12 wide at x = 0.5: near the center only its far
            // side, which lets the ball slide to x >> 0.5; the near side,
            // once added, makes it thin.
            let (a, b) = rows(
                &[[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]],
                &[0.5 + 1e-12, -0.5, 1.0, 1.0],
            );
            assert!(matches!(
                localized_chebyshev(&a, &b, &center, 1e-5, 1e-9, backend),
                Local::Thin
            ));
            // A box of half-width 1e-3 about the center: no row is near,
            // the ball of the reach fits them all, an overlap.
            let (a, b) = rows(
                &[[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]],
                &[1e-3, 1e-3, 1e-3, 1e-3],
            );
            let Local::Fits(radius) = localized_chebyshev(&a, &b, &center, 1e-5, 1e-9, backend)
            else {
                panic!("{backend:?}: the box holds a ball of the reach");
            };
            assert!(radius > 1e-9);
        }
    }

    /// A slab of radius 1.6e-8 (region 2990 of the explorer's partition of
    /// ppopt-gen-x10-t5-m25-s6): in one direction the kernel reports
    /// "unbounded" and Clarabel makes no progress. The box must still hold
    /// the slab: it holds HiGHS' optima that are feasible to 1e-12 (its
    /// others violate rows by 4e-8, which moves them 0.06 along the slab).
    #[test]
    fn the_box_of_a_thin_slab_holds_it() {
        let rows = [
            [
                -0.05644504644675107,
                0.6180002503707492,
                0.718852369395135,
                0.29777363894951187,
                0.097323061167853,
            ],
            [
                -0.057735807960629784,
                0.6187097479620511,
                0.7197271911862957,
                0.2938539813504767,
                0.09750606220860139,
            ],
            [
                0.0762074664566543,
                -0.6166321852978736,
                -0.7227965799983267,
                -0.2869885241794989,
                -0.09570716296611614,
            ],
            [
                0.05773532709543508,
                -0.6187093760281523,
                -0.7197270971207405,
                -0.29385487948036326,
                -0.0975066946202705,
            ],
            [
                0.05697776298618364,
                -0.6193966256786119,
                -0.7192940223320956,
                -0.29361569831797607,
                -0.09750531145328367,
            ],
            [
                0.05773323272977114,
                -0.6187112146918861,
                -0.71972660575448,
                -0.29385345767333443,
                -0.09750417958027294,
            ],
            [
                0.057738347471801926,
                -0.6187098528400293,
                -0.7197277706656605,
                -0.2938522348358853,
                -0.09750487908042844,
            ],
            [
                -0.057977116613902785,
                0.6191356110812574,
                0.7189643917791457,
                0.29446794622674394,
                0.09843058995466068,
            ],
        ];
        let a = DMatrix::from_fn(8, 5, |i, j| rows[i][j]);
        let b = DVector::from_vec(vec![
            -0.00035891853493347296,
            -4.273361177687538e-05,
            0.00028545703710301855,
            4.2727685843680004e-05,
            0.0003359074590834549,
            4.313716076390212e-05,
            4.264005150963311e-05,
            -0.000330881999683631,
        ]);
        let optima = [
            [
                0.00858919801707301,
                -0.2138809016233673,
                0.21284655001849304,
                -0.07405648016286628,
                0.01388335580636895,
            ],
            [
                0.0801411524048542,
                -0.20913397847574108,
                0.2468199964125601,
                -0.19451997680605856,
                0.138400816017047,
            ],
            [
                0.19095521493064468,
                -0.4073404612870458,
                0.4348027585598495,
                -0.12636682088342924,
                -0.13125584478595637,
            ],
        ];
        let (theta_a, theta_b) = (
            DMatrix::from_fn(10, 5, |i, j| {
                if i % 5 == j {
                    if i < 5 {
                        1.0
                    } else {
                        -1.0
                    }
                } else {
                    0.0
                }
            }),
            DVector::from_element(10, 5.0),
        );
        let outer = BoundingBox::of(&theta_a, &theta_b, Backend::Kernel, None).unwrap();
        let bx = BoundingBox::of(&a, &b, Backend::Kernel, Some(&outer)).expect("a box");
        for x in optima {
            let x = DVector::from_row_slice(&x);
            assert!((&a * &x - &b).max() <= 1e-12, "HiGHS' point is feasible");
            for j in 0..5 {
                assert!(
                    bx.lo[j] <= x[j] + 1e-3 && x[j] <= bx.hi[j] + 1e-3,
                    "{j}: {x} not in [{}, {}]",
                    bx.lo[j],
                    bx.hi[j]
                );
            }
        }
    }

    /// A wedge `0 <= y <= 1e-4 x, x <= 1` against the row `x >= delta`
    /// that cuts its apex: beyond the row lies a triangle of legs delta and
    /// 1e-4 delta. At delta = 5e-6 it reaches 5e-6 past the row (above the
    /// `kkt` band of 1e-6) but holds no ball of radius `min_radius` (its
    /// inradius is 2.5e-10): containment within tolerance only, as for
    /// region 18401 of ppopt-gen-x10-t5-m25-s6, a needle whose rows meet at
    /// angles of 1e-4. At delta = 1e-4 (a row moved by 1e-4, the mutation
    /// the judge must catch) the cap's inradius is 5e-9 and containment
    /// fails.
    #[test]
    fn a_sliver_at_a_needle_apex_is_within_tolerance_a_thick_cap_fails() {
        let inner_a = DMatrix::from_row_slice(3, 2, &[0.0, -1.0, -1e-4, 1.0, 1.0, 0.0]);
        let inner_b = DVector::from_vec(vec![0.0, 0.0, 1.0]);
        let tol = Tolerances::default();
        let no_hint = |_: usize| None;
        for backend in [Backend::Kernel, Backend::Clarabel] {
            let apex = |delta: f64| {
                let outer_a = DMatrix::from_row_slice(1, 2, &[-1.0, 0.0]);
                let outer_b = DVector::from_vec(vec![-delta]);
                contained(
                    (&inner_a, &inner_b),
                    None,
                    (&outer_a, &outer_b),
                    &tol,
                    ParameterUnit::ONE,
                    backend,
                    &no_hint,
                    true,
                )
            };
            assert_eq!(
                apex(5e-6),
                Ok(false),
                "{backend:?}: a sliver, within tolerance only"
            );
            assert!(
                apex(1e-4).is_err(),
                "{backend:?}: a cap of inradius 5e-9 fails"
            );
            assert!(apex(1e-2).is_err(), "{backend:?}");
        }
    }
}
