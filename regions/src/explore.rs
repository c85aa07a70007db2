//! Enumeration of the critical regions by graph (facet-stepping) exploration
//! (Tondel, Johansen, Bemporad 2003; Spjotvold et al. 2006 on the
//! facet-to-facet property).
//!
//! 0. Preconditioning ([`crate::precondition`]): the parameters are mapped
//!    to the parameter set's box (half-width ~128), the rows of `[G w S]`
//!    scaled to unit norm of `[G_i S_i]` and H's conditioning is judged;
//!    regions, laws and multipliers are mapped back at the end.
//! 1. A first region at a point of the feasible parameter set: the
//!    Chebyshev center of the lifted set `{(theta, z)}`, else a fixed
//!    schedule of probes around it; at each probe a cold QP solve gives a
//!    linearly independent optimal active set.
//! 2. The frontier, processed layer by layer: for every facet of every region
//!    in the layer (in parallel with rayon), a probe a small step
//!    (`tol.facet_step`) beyond the facet's relative-interior point. Across a
//!    `Primal(j)` facet the facet-to-facet rule proposes `A + {j}`, across a
//!    `Dual(j)` facet `A - {j}`; the proposal is accepted when its region is
//!    full-dimensional and contains the probe. Otherwise a QP solved at the
//!    probe gives the neighbour (or shows that the QP is infeasible beyond:
//!    the boundary of the feasible parameter set).
//! 3. A sequential, deterministic merge of the findings in region and
//!    facet order (the layer is crossed and merged in chunks of a fixed
//!    size, so that only one chunk's candidate regions are held at once): an active set seen before maps to its region; a new region
//!    whose interior meets a region with the same tight rows (hence the same
//!    law) is the same critical region under another active set and is merged
//!    (degenerate problems: duplicate rows, LICQ violated, weakly active rows);
//!    any other is a new region for the next layer.
//!
//! Region ids, neighbours and counts do not depend on the thread count: the
//! parallel step only computes, the merge decides, always in the same order.
//! The feasible parameter set of a convex mpQP is convex, hence connected,
//! so the graph reaches every full-dimensional region.

use std::collections::HashMap;
use std::time::Instant;

use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;

use empc::kkt::HessianFactor;
use empc::{ActiveSet, Mpqp, MpqpFile, Tolerances};

use crate::combinatorial;
use crate::error::RegionsError;
use crate::lp;
use crate::partition::{ExploreStats, Incomplete, Partition, UnresolvedFacet};
use crate::polytope::{Facet, RowOrigin, RADIUS_CAP};
use crate::precondition::precondition;
use crate::qp::{self, QpOutcome};
use crate::region::{BuiltRegion, CriticalRegion};

/// Which enumeration to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Algorithm {
    /// Facet-stepping graph exploration (the default).
    #[default]
    Graph,
    /// Combinatorial enumeration of active sets (Gupta et al. 2011).
    Combinatorial,
}

impl Algorithm {
    pub fn name(self) -> &'static str {
        match self {
            Algorithm::Graph => "graph",
            Algorithm::Combinatorial => "combinatorial",
        }
    }
}

/// Options of [`explore`].
#[derive(Debug, Clone, PartialEq)]
pub struct ExploreOptions {
    pub algorithm: Algorithm,
    /// Worker threads; 0 means rayon's default (one per core).
    pub threads: usize,
    pub tolerances: Tolerances,
    /// Stop with an error beyond this many regions.
    pub max_regions: usize,
    /// Combinatorial only: stop with an error beyond this many active sets tested.
    pub max_candidates: usize,
}

impl Default for ExploreOptions {
    fn default() -> Self {
        Self {
            algorithm: Algorithm::Graph,
            threads: 1,
            tolerances: Tolerances::default(),
            max_regions: 1_000_000,
            max_candidates: 2_000_000,
        }
    }
}

/// A progress report, sent after each layer (graph) or level (combinatorial).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    pub regions: usize,
    pub frontier: usize,
    pub seconds: f64,
}

/// Enumerates the partition of an mpQP.
pub fn explore(qp: &Mpqp, options: &ExploreOptions) -> Result<Partition, RegionsError> {
    let file = MpqpFile::new("", "", qp.clone());
    explore_file(&file, options, &mut |_| {})
}

/// Enumerates the partition of an mpQP file (the partition keeps the file's
/// name and information keys), reporting progress.
pub fn explore_file(
    file: &MpqpFile,
    options: &ExploreOptions,
    progress: &mut (dyn FnMut(Progress) + Send),
) -> Result<Partition, RegionsError> {
    options.tolerances.validate()?;
    if options.max_regions == 0 {
        return Err(RegionsError::BadOption {
            field: "max_regions",
            reason: "must be at least 1".into(),
        });
    }
    let start = Instant::now();
    // 0. Precondition: unit rows of [G S]; H's conditioning judged.
    let scaled = precondition(&file.problem, &options.tolerances)?;
    let qp = &scaled.problem;
    let run = |progress: &mut (dyn FnMut(Progress) + Send)| match options.algorithm {
        Algorithm::Graph => graph(qp, options, &start, progress),
        Algorithm::Combinatorial => combinatorial::enumerate(qp, options, &start, progress),
    };
    // One thread runs in the caller without a pool (no start-up cost on the
    // tiny problems); otherwise a pool of the requested size.
    let (threads, result) = if options.threads == 1 {
        (1, run(progress))
    } else {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(options.threads)
            .build()
            .map_err(|e| RegionsError::BadOption {
                field: "threads",
                reason: e.to_string(),
            })?;
        (pool.current_num_threads(), pool.install(|| run(progress)))
    };
    let (mut regions, mut stats, unresolved) = result?;
    for r in &mut regions {
        scaled.unscale(r, &options.tolerances);
    }
    stats.seconds = start.elapsed().as_secs_f64();
    stats.threads = threads;
    stats.algorithm = options.algorithm.name().to_string();
    stats.regions = regions.len();
    Ok(Partition {
        problem: file.clone(),
        regions,
        stats,
        incomplete: (!unresolved.is_empty()).then_some(Incomplete { unresolved }),
        tree: None,
    })
}

/// The accepted regions and the maps that decide whether a finding is new.
pub(crate) struct Collector {
    pub built: Vec<BuiltRegion>,
    /// Active set (including merged aliases) -> region id.
    pub ids: HashMap<ActiveSet, usize>,
    /// Tight rows -> regions with them.
    by_tight: HashMap<ActiveSet, Vec<usize>>,
    pub merged: usize,
}

impl Collector {
    pub fn new() -> Self {
        Self {
            built: Vec::new(),
            ids: HashMap::new(),
            by_tight: HashMap::new(),
            merged: 0,
        }
    }

    /// Accepts a region or maps it to the region it duplicates; returns the id.
    /// A duplicate has the same tight rows (so the same law) and an interior
    /// that meets the other's: one contains the other's Chebyshev center.
    pub fn add(&mut self, b: BuiltRegion, tol: &Tolerances) -> (usize, bool) {
        if let Some(&id) = self.ids.get(&b.region.active_set) {
            return (id, false);
        }
        if let Some(list) = self.by_tight.get(&b.tight_rows) {
            for &id in list {
                let other = &self.built[id].region;
                let inside = other.polytope.interior_distance(&b.region.chebyshev_center)
                    > tol.min_radius
                    || b.region.polytope.interior_distance(&other.chebyshev_center)
                        > tol.min_radius;
                if inside {
                    self.ids.insert(b.region.active_set.clone(), id);
                    self.merged += 1;
                    return (id, false);
                }
            }
        }
        let id = self.built.len();
        self.ids.insert(b.region.active_set.clone(), id);
        self.by_tight
            .entry(b.tight_rows.clone())
            .or_default()
            .push(id);
        let mut b = b;
        b.region.id = id;
        self.built.push(b);
        (id, true)
    }
}

/// `items.map(f)` in order, on the current rayon pool when `parallel`.
pub(crate) fn map_all<T: Sync, R: Send>(
    items: &[T],
    parallel: bool,
    f: impl Fn(&T) -> R + Sync + Send,
) -> Vec<R> {
    if parallel {
        items.par_iter().map(f).collect()
    } else {
        items.iter().map(f).collect()
    }
}

/// Regions, work counts and the facets left unresolved.
pub(crate) type Explored = (Vec<CriticalRegion>, ExploreStats, Vec<UnresolvedFacet>);

/// What lies beyond one facet.
enum Crossing {
    Boundary,
    Known(usize),
    New(Box<BuiltRegion>),
    Unresolved,
}

/// Work counts of one facet crossing.
#[derive(Default, Clone, Copy)]
struct Work {
    lps: usize,
    qps: usize,
    facet_to_facet: usize,
    by_room_probe: usize,
}

fn graph(
    qp: &Mpqp,
    options: &ExploreOptions,
    start: &Instant,
    progress: &mut (dyn FnMut(Progress) + Send),
) -> Result<Explored, RegionsError> {
    let tol = &options.tolerances;
    let parallel = options.threads != 1;
    let mut unresolved = Vec::new();
    let hf = HessianFactor::new(qp);
    let mut stats = ExploreStats::default();
    let first = first_region(qp, &hf, tol, &mut stats)?;
    let mut collector = Collector::new();
    stats.lps += first.lps;
    let (id, _) = collector.add(first, tol);
    let mut frontier = vec![id];
    while !frontier.is_empty() {
        let first_new = collector.built.len();
        let mut next = Vec::new();
        // The layer in chunks of LAYER_CHUNK regions, each crossed against
        // the collector as the earlier chunks left it (their new regions,
        // not yet finished, count as known): at most one chunk's candidate
        // regions (full, unreduced polytopes) are held at once. The chunk
        // size does not depend on the thread count, so the partition does
        // not either.
        for chunk in frontier.chunks(LAYER_CHUNK) {
            // 1. Parallel: cross every facet of the chunk against a read-only view.
            let view = &collector;
            let results: Vec<Vec<(Crossing, Work)>> = map_all(chunk, parallel, |&rid| {
                let b = &view.built[rid];
                b.facets
                    .iter()
                    .map(|f| cross(qp, &hf, view, &b.region, f, tol))
                    .collect()
            });
            // 2. Sequential merge in region, then facet order.
            for (&rid, crossings) in chunk.iter().zip(results) {
                for (k, (crossing, work)) in crossings.into_iter().enumerate() {
                    stats.lps += work.lps;
                    stats.qps += work.qps;
                    stats.facet_to_facet += work.facet_to_facet;
                    stats.by_room_probe += work.by_room_probe;
                    stats.facets_crossed += 1;
                    let neighbor = match crossing {
                        Crossing::Boundary => None,
                        Crossing::Known(id) => Some(id),
                        Crossing::Unresolved => {
                            stats.unresolved_facets += 1;
                            unresolved.push(UnresolvedFacet {
                                region: rid,
                                row: k,
                                origin: collector.built[rid].region.polytope.origins[k],
                            });
                            None
                        }
                        Crossing::New(b) => {
                            let (id, fresh) = collector.add(*b, tol);
                            if fresh {
                                next.push(id);
                                if collector.built.len() > options.max_regions {
                                    return Err(RegionsError::TooManyRegions {
                                        limit: options.max_regions,
                                    });
                                }
                            }
                            Some(id)
                        }
                    };
                    collector.built[rid].region.neighbors[k] = neighbor;
                }
                // The region is closed: its facet points are no longer
                // needed (memory: a few hundred bytes a facet).
                collector.built[rid].facets = Vec::new();
            }
        }
        // 3. Parallel: facets of the new regions (the tail of the list).
        let fresh = &mut collector.built[first_new..];
        stats.lps += if parallel {
            fresh.par_iter_mut().map(|b| b.finish(tol)).sum::<usize>()
        } else {
            fresh.iter_mut().map(|b| b.finish(tol)).sum::<usize>()
        };
        frontier = next;
        progress(Progress {
            regions: collector.built.len(),
            frontier: frontier.len(),
            seconds: start.elapsed().as_secs_f64(),
        });
    }
    stats.merged_duplicates = collector.merged;
    Ok((
        collector.built.into_iter().map(|b| b.region).collect(),
        stats,
        unresolved,
    ))
}

/// The probe beyond a facet: `point + step * normal`.
pub(crate) fn probe_point(
    region: &CriticalRegion,
    facet: &Facet,
    tol: &Tolerances,
    scale: f64,
) -> DVector<f64> {
    let normal = region.polytope.a.row(facet.row).transpose();
    let step = scale * tol.facet_step * 1.0_f64.max(facet.point.amax());
    &facet.point + normal * step
}

fn cross(
    qp: &Mpqp,
    hf: &HessianFactor,
    view: &Collector,
    region: &CriticalRegion,
    facet: &Facet,
    tol: &Tolerances,
) -> (Crossing, Work) {
    let mut work = Work::default();
    let origin = region.polytope.origins[facet.row];
    if let RowOrigin::ParamSet(_) = origin {
        return (Crossing::Boundary, work);
    }
    let probe = probe_point(region, facet, tol, 1.0);
    // A probe outside Theta (or where QP(theta) is infeasible) may only mean
    // that the facet's center lies within a step of Theta_f's boundary, not
    // on it (a thin facet near a corner of Theta_f): closer probes decide.
    // Farther ones are skipped: Theta_f is convex, so the ray from the
    // facet's center stays outside once it has left.
    let mut outside_from = if qp.in_parameter_set(&probe, tol) {
        f64::INFINITY
    } else {
        1.0
    };
    // 1. The facet-to-facet rule: the proposal is the neighbour when its
    //    region is full-dimensional and touches the facet's center (two
    //    full-dimensional regions with different laws cannot overlap, so it
    //    lies across the facet).
    let mut proposal = region.active_set.clone();
    match origin {
        RowOrigin::Primal(j) if qp.row_kind(j).is_qp_row() => {
            proposal.insert(j);
        }
        // A parameter-only row: beyond it no z is feasible.
        RowOrigin::Primal(_) => return (Crossing::Boundary, work),
        RowOrigin::Dual(j) => {
            proposal.remove(j);
        }
        RowOrigin::ParamSet(_) => unreachable!("handled above"),
    }
    // A finding that is this region again (an alias of its active set, or a
    // piece the collector would merge into it) is no neighbour: the facet is
    // then crossed by the QP below.
    if outside_from.is_infinite() {
        if let Some(found) = try_active_set(qp, hf, view, &proposal, &facet.point, tol, &mut work) {
            if !is_self(view, &found, region.id, tol)
                && reaches(view, &found, region, facet, &probe, tol)
            {
                work.facet_to_facet += 1;
                return (found, work);
            }
        }
    }
    // 2. A QP just beyond the facet. Its region must touch the facet's
    //    center; if it does not, a thin region lies in between, and the probe
    //    moves closer (the scales of PROBE_SCALES) before the first finding
    //    is kept.
    let mut fallback = None;
    let across = Across {
        qp,
        hf,
        view,
        region,
        facet,
        tol,
    };
    // Closer probes first (a thin region in between), then farther ones (a
    // probe still inside this region, where its facet is nearly degenerate).
    for scale in PROBE_SCALES {
        if scale >= outside_from {
            continue;
        }
        let probe = probe_point(region, facet, tol, scale);
        if !qp.in_parameter_set(&probe, tol) {
            outside_from = scale;
            continue;
        }
        work.qps += 1;
        // Warm start from this region's law: primal feasible at the probe
        // beyond a dual facet (solve_from checks, and falls back otherwise).
        let start = Some((region.primal(&probe), region.active_set.clone()));
        let sol = match qp::solve_from(qp, hf, &probe, start, tol) {
            QpOutcome::Infeasible => {
                outside_from = scale;
                continue;
            }
            QpOutcome::Failed(_) => continue,
            QpOutcome::Optimal(sol) => sol,
        };
        if let Some(found) = across.finding(&sol, &probe, &mut work) {
            if finding_touches(view, &found, &facet.point, tol) {
                return (found, work);
            }
            fallback.get_or_insert(found);
        }
    }
    // 3. Every probe outside Theta_f. Theta_f is convex, so the facet lies
    //    on its boundary only if the facet's hyperplane supports it; a
    //    region across can be a sliver shallower than the closest probe's
    //    step at the facet's center yet deeper elsewhere on the facet (on a
    //    generated 5-parameter problem: under 1e-8 deep at the center, of
    //    radius 4.5e-7, left as a hole). One LP finds the facet point with
    //    the most room across; the probe goes beyond the midpoint between it
    //    and the facet's center (inside Theta_f by convexity).
    if fallback.is_none() && outside_from.is_finite() {
        work.lps += 1;
        if let Some(probe) = probe_with_room(qp, region, facet, tol) {
            work.qps += 1;
            if let QpOutcome::Optimal(sol) = qp::solve(qp, hf, &probe, tol) {
                if let Some(found) = across.finding(&sol, &probe, &mut work) {
                    work.by_room_probe += 1;
                    return (found, work);
                }
            }
        }
    }
    let nothing = if outside_from.is_finite() {
        // Infeasible down to the closest probe and no room across anywhere
        // on the facet: the facet lies on Theta_f's boundary.
        Crossing::Boundary
    } else {
        Crossing::Unresolved
    };
    (fallback.unwrap_or(nothing), work)
}

/// What a facet crossing looks up a QP's solution against.
struct Across<'a> {
    qp: &'a Mpqp,
    hf: &'a HessianFactor,
    view: &'a Collector,
    region: &'a CriticalRegion,
    facet: &'a Facet,
    tol: &'a Tolerances,
}

impl Across<'_> {
    /// The first of the solution's candidate active sets whose region holds
    /// the probe, is not this region again and lies across the facet.
    fn finding(
        &self,
        sol: &qp::QpSolution,
        probe: &DVector<f64>,
        work: &mut Work,
    ) -> Option<Crossing> {
        let (view, tol) = (self.view, self.tol);
        candidates_from_solution(self.qp, sol, tol)
            .into_iter()
            .filter_map(|candidate| {
                try_active_set(self.qp, self.hf, view, &candidate, probe, tol, work)
            })
            .find(|found| {
                !is_self(view, found, self.region.id, tol)
                    && reaches(view, found, self.region, self.facet, probe, tol)
            })
    }
}

/// The least room across a facet, relative to `max(1, |theta|_inf)`, for
/// which [`probe_with_room`] probes.
const ROOM_FLOOR: f64 = 1e-12;

/// A probe across the facet inside Theta_f, if there is room: the LP
///
/// ```text
/// max t  s.t.  theta in the region, on the facet's hyperplane,
///              (theta + t u, z) in the lifted feasible set,  0 <= t <= step
/// ```
///
/// (u the facet's unit normal, step the widest probe's) gives theta* and t*;
/// with t* clear of the LP's tolerance the probe is `(theta* + c) / 2 + t*/4
/// u` for the facet's center c, a point of Theta_f as the midpoint of
/// `(theta*, t*)` and `(c, 0)`, pulled halfway back.
fn probe_with_room(
    qp: &Mpqp,
    region: &CriticalRegion,
    facet: &Facet,
    tol: &Tolerances,
) -> Option<DVector<f64>> {
    let (p, n) = (qp.p(), qp.n());
    let d = p + n + 1;
    let poly = &region.polytope;
    let normal = poly.a.row(facet.row).transpose();
    let norm = normal.norm();
    if norm.is_nan() || norm <= 0.0 {
        return None;
    }
    let u = &normal / norm;
    let step =
        tol.facet_step * PROBE_SCALES[PROBE_SCALES.len() - 1] * 1.0_f64.max(facet.point.amax());
    let (lifted, lifted_b) = qp.lifted_feasible_set();
    let mut rows: Vec<(Vec<f64>, f64)> = Vec::with_capacity(poly.a.nrows() + lifted.nrows() + 3);
    let mut push = |mut row: Vec<f64>, rhs: f64| {
        let size = row.iter().map(|v| v * v).sum::<f64>().sqrt();
        if size > 0.0 && size.is_finite() {
            row.iter_mut().for_each(|v| *v /= size);
            rows.push((row, rhs / size));
        }
    };
    for i in 0..poly.a.nrows() {
        let mut row = vec![0.0; d];
        for j in 0..p {
            row[j] = poly.a[(i, j)];
        }
        if i == facet.row {
            push(row.iter().map(|v| -v).collect(), -poly.b[i]);
        }
        push(row, poly.b[i]);
    }
    for i in 0..lifted.nrows() {
        let mut row = vec![0.0; d];
        let mut along = 0.0;
        for j in 0..p {
            row[j] = lifted[(i, j)];
            along += lifted[(i, j)] * u[j];
        }
        for j in 0..n {
            row[p + j] = lifted[(i, p + j)];
        }
        row[d - 1] = along;
        push(row, lifted_b[i]);
    }
    let mut cap = vec![0.0; d];
    cap[d - 1] = 1.0;
    push(cap.clone(), step);
    cap[d - 1] = -1.0;
    push(cap, 0.0);
    let a = DMatrix::from_fn(rows.len(), d, |i, j| rows[i].0[j]);
    let b = DVector::from_fn(rows.len(), |i, _| rows[i].1);
    let mut c = DVector::zeros(d);
    c[d - 1] = -1.0;
    let lp::LpOutcome::Optimal { x, .. } = lp::minimize(&c, &a, &b, tol.lp_feasibility) else {
        return None;
    };
    let theta = x.rows(0, p).into_owned();
    let room = x[d - 1];
    // Rounding of the LP leaves |room| near 1e-15 |theta| on facets of
    // Theta_f; slivers were 2.9e-7 deep at |theta| ~ 340 (preconditioned
    // units). A false positive costs one QP, which then finds no solution.
    if room.is_nan() || room <= ROOM_FLOOR * 1.0_f64.max(theta.amax()) {
        return None;
    }
    Some((&theta + &facet.point) * 0.5 + u * (0.25 * room))
}

/// True when a finding is the region `id` itself: its own id, or a new
/// piece that [`Collector::add`] would merge into it (same tight rows,
/// interiors that meet).
fn is_self(view: &Collector, found: &Crossing, id: usize, tol: &Tolerances) -> bool {
    match found {
        Crossing::Known(k) => *k == id,
        Crossing::New(b) => {
            let own = &view.built[id];
            own.tight_rows == b.tight_rows
                && (own
                    .region
                    .polytope
                    .interior_distance(&b.region.chebyshev_center)
                    > tol.min_radius
                    || b.region
                        .polytope
                        .interior_distance(&own.region.chebyshev_center)
                        > tol.min_radius)
        }
        _ => false,
    }
}

/// True when the finding lies across the facet: it reaches the probe
/// beyond the facet (its interior distance there is above minus half the
/// probe's distance from the facet's hyperplane), or its Chebyshev ball
/// lies beyond that hyperplane. Within the activity tolerance of a
/// degenerate facet the QP (and the facet-to-facet proposal) can name a
/// region beside this one on its own side, ending at the hyperplane: its
/// distance at the probe is minus the whole step, and its ball lies behind
/// the hyperplane (up to the rows' round-off). A region across holds the
/// probe (up to round-off), or, thinner than half the step, has its ball
/// beyond; touching the facet's point, it then holds points just beyond
/// the facet (convexity), and the two share a piece of the facet. On a
/// generated 5-parameter problem a wedge of radius 5.4e-6 at |theta| ~ 660
/// across a facet was rejected by the probe alone (6.5e-4 beyond) and left
/// out.
fn reaches(
    view: &Collector,
    found: &Crossing,
    region: &CriticalRegion,
    facet: &Facet,
    probe: &DVector<f64>,
    tol: &Tolerances,
) -> bool {
    let other = match found {
        Crossing::Known(id) => &view.built[*id].region,
        Crossing::New(b) => &b.region,
        _ => return true,
    };
    let row = region.polytope.a.row(facet.row);
    let distance_beyond =
        |x: &DVector<f64>| ((row * x)[0] - region.polytope.b[facet.row]) / row.norm();
    if other.polytope.interior_distance(probe) > -0.5 * distance_beyond(probe) {
        return true;
    }
    let center = &other.chebyshev_center;
    let beyond = distance_beyond(center);
    // Beyond, sharing a piece of the facet (not only its point, to the
    // activity tolerance: a region that touches a small facet at one
    // corner lies beyond its hyperplane too), and clearly full-dimensional
    // (at the threshold the facet reduction's own LP can disagree: a region
    // of radius 1.09e-9, KKT matrix of condition 1e10, whose law is not
    // optimal at its center in exact arithmetic, came in this way on a
    // generated problem).
    other.chebyshev_radius > THIN_ACROSS * tol.min_radius
        && beyond > tol.min_radius.max(0.5 * other.chebyshev_radius)
        && (region.polytope.dim() < 2
            || region
                .polytope
                .shared_face_radius(facet.row, &other.polytope, tol)
                .is_some_and(|r| tol.is_full_dimensional(r)))
}

/// How many times `min_radius` a region taken across a facet by its ball
/// alone must measure ([`reaches`]).
const THIN_ACROSS: f64 = 10.0;

/// Regions of a layer crossed together (see `graph`).
const LAYER_CHUNK: usize = 512;

/// QP probes per facet, as multiples of the facet step.
const PROBE_SCALES: [f64; 5] = [1.0, 0.05, 0.0025, 20.0, 400.0];

fn finding_touches(
    view: &Collector,
    found: &Crossing,
    point: &DVector<f64>,
    tol: &Tolerances,
) -> bool {
    match found {
        Crossing::Known(id) => touches(&view.built[*id].region, point, tol),
        Crossing::New(b) => touches(&b.region, point, tol),
        _ => false,
    }
}

/// True when the point lies in the region up to the activity tolerance (a
/// facet point computed from another region's rows).
fn touches(region: &CriticalRegion, point: &DVector<f64>, tol: &Tolerances) -> bool {
    region.polytope.interior_distance(point) >= -tol.active * 1.0_f64.max(point.amax())
}

/// The QP's working set, and the same without rows whose multiplier is zero
/// at the probe (weakly active there).
pub(crate) fn candidates_from_solution(
    qp: &Mpqp,
    sol: &qp::QpSolution,
    tol: &Tolerances,
) -> Vec<ActiveSet> {
    let strong: ActiveSet = sol
        .active_set
        .rows()
        .iter()
        .enumerate()
        .filter(|&(k, &row)| {
            qp.row_kind(row) == empc::RowKind::Equality || sol.lambda[k] > tol.dual_feasibility
        })
        .map(|(_, &row)| row)
        .collect();
    if strong == sol.active_set {
        vec![strong]
    } else {
        vec![sol.active_set.clone(), strong]
    }
}

/// A known region touching the point under this active set, or a new one.
fn try_active_set(
    qp: &Mpqp,
    hf: &HessianFactor,
    view: &Collector,
    active: &ActiveSet,
    point: &DVector<f64>,
    tol: &Tolerances,
    work: &mut Work,
) -> Option<Crossing> {
    if let Some(&id) = view.ids.get(active) {
        return touches(&view.built[id].region, point, tol).then_some(Crossing::Known(id));
    }
    work.lps += 1;
    let built = CriticalRegion::candidate(qp, hf, active, tol).ok()?;
    touches(&built.region, point, tol).then(|| Crossing::New(Box::new(built)))
}

/// Probe schedule for the first region: fractions of the way from the lifted
/// set's Chebyshev center toward Theta's, and offsets of these relative sizes
/// (times Theta's Chebyshev radius) in fixed pseudo-random directions.
const START_FRACTIONS: [f64; 4] = [0.0, 0.05, 0.25, 0.5];
const START_OFFSETS: [f64; 4] = [0.0, 1e-3, 1e-2, 1e-1];
const START_DIRECTIONS: usize = 4;

fn first_region(
    qp: &Mpqp,
    hf: &HessianFactor,
    tol: &Tolerances,
    stats: &mut ExploreStats,
) -> Result<BuiltRegion, RegionsError> {
    let p = qp.p();
    let (a, b) = qp.lifted_feasible_set();
    stats.lps += 1;
    let Some((lifted, lifted_radius)) = lifted_center(&a, &b, p, tol) else {
        return Err(RegionsError::EmptyFeasibleSet);
    };
    let (theta_center, theta_radius) = if qp.q() > 0 {
        stats.lps += 1;
        lp::chebyshev_ball(qp.theta_a(), qp.theta_b(), RADIUS_CAP, tol.lp_feasibility)
            .unwrap_or((lifted.clone(), 0.0))
    } else {
        (lifted.clone(), 1.0)
    };
    // A fixed linear congruential sequence: deterministic directions.
    let mut seed: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut next_unit = || {
        seed = seed
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    let mut directions = Vec::new();
    for _ in 0..START_DIRECTIONS {
        let d = DVector::from_fn(p, |_, _| next_unit());
        let norm = d.norm().max(f64::MIN_POSITIVE);
        directions.push(d / norm);
    }
    let mut failed_at: Option<(DVector<f64>, String)> = None;
    for &fraction in &START_FRACTIONS {
        let base = &lifted + (&theta_center - &lifted) * fraction;
        for &offset in &START_OFFSETS {
            for d in &directions {
                let probe = &base + d * (offset * theta_radius);
                if !qp.in_parameter_set(&probe, tol) {
                    continue;
                }
                stats.qps += 1;
                let sol = match qp::solve(qp, hf, &probe, tol) {
                    QpOutcome::Optimal(sol) => sol,
                    QpOutcome::Infeasible => continue,
                    QpOutcome::Failed(why) => {
                        failed_at = Some((probe.clone(), why.to_string()));
                        continue;
                    }
                };
                for candidate in candidates_from_solution(qp, &sol, tol) {
                    if let Ok(built) = CriticalRegion::build(qp, hf, &candidate, tol) {
                        stats.lps += built.lps;
                        if touches(&built.region, &probe, tol) {
                            return Ok(built);
                        }
                    }
                }
                if offset == 0.0 {
                    break;
                }
            }
        }
    }
    if let Some((theta, reason)) = failed_at {
        return Err(RegionsError::QpFailed {
            theta: theta.iter().copied().collect(),
            reason,
        });
    }
    // Feasible, but no probe found a full-dimensional region: zero regions
    // on a non-empty feasible parameter set is never a partition.
    let reason = if tol.is_full_dimensional(lifted_radius) {
        "every probe's QP was infeasible or its optimal active set gave an empty or \
         lower-dimensional region (badly scaled data: compare |w| with |G| and |S|)"
    } else {
        "the feasible parameter set seems to have no interior (equality rows pinning theta?)"
    };
    Err(RegionsError::NoRegion {
        radius: lifted_radius,
        center: lifted.iter().copied().collect(),
        reason: reason.into(),
    })
}

/// The theta part of the lifted set's Chebyshev center and its radius, the
/// ball taken in theta only (z fixed), rows scaled by the norm of their
/// theta part.
fn lifted_center(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    p: usize,
    tol: &Tolerances,
) -> Option<(DVector<f64>, f64)> {
    let (m, d) = a.shape();
    let mut ext = DMatrix::zeros(m + 1, d + 1);
    let mut rhs = DVector::zeros(m + 1);
    for i in 0..m {
        let norm = a.row(i).norm();
        if norm == 0.0 {
            if b[i] < 0.0 {
                return None;
            }
            continue;
        }
        for j in 0..d {
            ext[(i, j)] = a[(i, j)] / norm;
        }
        ext[(i, d)] = a.row(i).columns(0, p).norm() / norm;
        rhs[i] = b[i] / norm;
    }
    ext[(m, d)] = 1.0;
    rhs[m] = RADIUS_CAP;
    let mut c = DVector::zeros(d + 1);
    c[d] = -1.0;
    match lp::minimize(&c, &ext, &rhs, tol.lp_feasibility) {
        lp::LpOutcome::Optimal { x, .. } if x[d] >= -tol.lp_feasibility => {
            Some((x.rows(0, p).into_owned(), x[d].max(0.0)))
        }
        _ => None,
    }
}
