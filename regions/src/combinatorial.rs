//! Combinatorial enumeration of critical regions (Gupta, Bhartiya, Nataraj
//! 2011): test every active set, by increasing size, pruning supersets.
//!
//! Candidates are the equality rows plus k inequality rows, generated in
//! lexicographic order (a child adds a row after its parent's last one), so
//! each set is tested once. A candidate is pruned, with all its supersets,
//! when its rows are linearly dependent (every superset is dependent too) or
//! when no (theta, z) satisfies the constraints with its rows held tight (an
//! LP; every superset asks for more). A surviving candidate's region is kept
//! when full-dimensional; duplicates of one critical region under several
//! active sets (degenerate problems) are merged by the rule of
//! [`crate::explore`]. Neighbours are found afterwards by probing each facet
//! and locating the probe. Exponential in the worst case: for small problems
//! and as an independent cross-check of the graph exploration.

use std::time::Instant;

use nalgebra::{DMatrix, DVector};

use empc::kkt::HessianFactor;
use empc::{ActiveSet, Mpqp, RowKind};

use crate::error::RegionsError;
use crate::explore::{map_all, probe_point, Collector, ExploreOptions, Explored, Progress};
use crate::lp::{self, LpOutcome};
use crate::partition::ExploreStats;
use crate::polytope::RowOrigin;
use crate::region::{BuiltRegion, CriticalRegion, Rejection};

/// The result of testing one candidate.
struct Tested {
    region: Option<BuiltRegion>,
    extend: bool,
    lps: usize,
}

pub(crate) fn enumerate(
    qp: &Mpqp,
    options: &ExploreOptions,
    start: &Instant,
    progress: &mut (dyn FnMut(Progress) + Send),
) -> Result<Explored, RegionsError> {
    let tol = &options.tolerances;
    let parallel = options.threads != 1;
    let hf = HessianFactor::new(qp);
    let mut stats = ExploreStats::default();
    let inequalities: Vec<usize> = (0..qp.m())
        .filter(|&i| qp.row_kind(i) == RowKind::Inequality)
        .collect();
    let base = ActiveSet::from_rows(qp.equality_rows());
    // (candidate, position in `inequalities` after which children may add rows)
    let mut level: Vec<(ActiveSet, usize)> = vec![(base.clone(), 0)];
    let mut collector = Collector::new();
    let (lifted_a, lifted_b) = qp.lifted_feasible_set();
    let mut size = base.len();
    while !level.is_empty() {
        stats.candidates += level.len();
        if stats.candidates > options.max_candidates {
            return Err(RegionsError::TooManyCandidates {
                limit: options.max_candidates,
            });
        }
        let tested: Vec<Tested> = map_all(&level, parallel, |(active, _)| {
            test(qp, &hf, &lifted_a, &lifted_b, active, tol)
        });
        let mut next = Vec::new();
        for ((active, from), t) in level.iter().zip(tested) {
            stats.lps += t.lps;
            if let Some(b) = t.region {
                collector.add(b, tol);
                if collector.built.len() > options.max_regions {
                    return Err(RegionsError::TooManyRegions {
                        limit: options.max_regions,
                    });
                }
            }
            if t.extend && size < qp.n() {
                for (pos, &row) in inequalities.iter().enumerate().skip(*from) {
                    let mut child = active.clone();
                    child.insert(row);
                    next.push((child, pos + 1));
                }
            }
        }
        size += 1;
        level = next;
        progress(Progress {
            regions: collector.built.len(),
            frontier: level.len(),
            seconds: start.elapsed().as_secs_f64(),
        });
    }
    stats.merged_duplicates = collector.merged;
    let mut regions: Vec<CriticalRegion> = Vec::with_capacity(collector.built.len());
    let built = collector.built;
    // Neighbours: the region holding the probe beyond each facet.
    let neighbors: Vec<Vec<Option<usize>>> = map_all(&built, parallel, |b| {
        b.facets
            .iter()
            .map(|f| {
                if let RowOrigin::ParamSet(_) = b.region.polytope.origins[f.row] {
                    return None;
                }
                let probe = probe_point(&b.region, f, tol, 1.0);
                built
                    .iter()
                    .filter(|o| o.region.id != b.region.id)
                    .find(|o| o.region.polytope.contains(&probe, tol))
                    .map(|o| o.region.id)
            })
            .collect()
    });
    for (b, n) in built.into_iter().zip(neighbors) {
        let mut r = b.region;
        r.neighbors = n;
        regions.push(r);
    }
    // The combinatorial enumeration tests every active set: no facet is
    // crossed, so none is left unresolved.
    Ok((regions, stats, Vec::new()))
}

fn test(
    qp: &Mpqp,
    hf: &HessianFactor,
    lifted_a: &DMatrix<f64>,
    lifted_b: &DVector<f64>,
    active: &ActiveSet,
    tol: &empc::Tolerances,
) -> Tested {
    // 1. Linear independence (the law exists) and the region.
    let built = CriticalRegion::build(qp, hf, active, tol);
    if let Err(Rejection::Dependent) = built {
        return Tested {
            region: None,
            extend: false,
            lps: 0,
        };
    }
    // 2. Some (theta, z) with the active rows tight.
    let extend = tight_feasible(qp, lifted_a, lifted_b, active, tol);
    let (region, lps) = match built {
        Ok(b) => {
            let lps = b.lps;
            (Some(b), lps)
        }
        Err(_) => (None, 1),
    };
    Tested {
        region,
        extend,
        lps: lps + 1,
    }
}

/// True when `{ (theta, z) : lifted rows, G_A z - S_A theta = w_A }` is
/// nonempty. The lifted rows come from [`Mpqp::lifted_feasible_set`]: theta_A
/// first, then one row per constraint (two for equalities), in row order.
fn tight_feasible(
    qp: &Mpqp,
    lifted_a: &DMatrix<f64>,
    lifted_b: &DVector<f64>,
    active: &ActiveSet,
    tol: &empc::Tolerances,
) -> bool {
    let (m, d) = lifted_a.shape();
    let p = qp.p();
    let extra: Vec<usize> = active
        .rows()
        .iter()
        .copied()
        .filter(|&i| qp.row_kind(i) == RowKind::Inequality)
        .collect();
    let mut a = DMatrix::zeros(m + extra.len(), d);
    let mut b = DVector::zeros(m + extra.len());
    for i in 0..m {
        let norm = lifted_a.row(i).norm().max(f64::MIN_POSITIVE);
        for j in 0..d {
            a[(i, j)] = lifted_a[(i, j)] / norm;
        }
        b[i] = lifted_b[i] / norm;
    }
    for (k, &row) in extra.iter().enumerate() {
        // -(G_i z - S_i theta) <= -w_i
        let mut norm = 0.0;
        for j in 0..p {
            norm += qp.s_theta()[(row, j)].powi(2);
        }
        for j in 0..qp.n() {
            norm += qp.g()[(row, j)].powi(2);
        }
        let norm = f64::sqrt(norm).max(f64::MIN_POSITIVE);
        for j in 0..p {
            a[(m + k, j)] = qp.s_theta()[(row, j)] / norm;
        }
        for j in 0..qp.n() {
            a[(m + k, p + j)] = -qp.g()[(row, j)] / norm;
        }
        b[m + k] = -qp.w()[row] / norm;
    }
    // Loosen every row by the feasibility tolerance: pruning must never
    // discard a set that is tight-feasible up to round-off.
    b.add_scalar_mut(tol.lp_feasibility);
    let c = DVector::zeros(d);
    !matches!(
        lp::minimize(&c, &a, &b, tol.lp_feasibility),
        LpOutcome::Infeasible
    )
}
