//! Polytopes in H-representation `{ theta : A theta <= b }` whose rows
//! remember where they came from.
//!
//! A critical region's rows come from three places (Bemporad et al. 2002,
//! Section 4): primal feasibility of an inactive row of G under the region's
//! law, dual feasibility of an active row's multiplier, and the parameter set
//! Theta. [`RowOrigin`] names them in the user's row indices, so a facet of a
//! region says which constraint becomes active (primal) or inactive (dual)
//! beyond it (the facet-to-facet rule of Tondel et al. 2003).
//!
//! Geometry: the Chebyshev ball (largest inscribed ball, an LP), facets with
//! a relative-interior point each (the Chebyshev ball of the polytope
//! restricted to the row's hyperplane: a row is a facet exactly when that ball
//! has positive radius), redundancy removal (keep the facet rows), and for
//! p = 2 the ordered vertices. In one and two dimensions the facets come from
//! clipping each row's line against the others, without LPs.

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use empc::Tolerances;

use crate::lp::{self, LpOutcome};

/// Radius cap of every Chebyshev LP, so that unbounded sets have an answer.
/// Parameter-space units; far above any region of a bounded parameter set
/// (mpqp-v1 generators bound |theta_i| by 1e7).
pub const RADIUS_CAP: f64 = 1e8;

/// How far the 2-d facet segments reach: [`RADIUS_CAP`] times the largest
/// distance of a usable row's hyperplane from the origin (at least 1). An
/// absolute 1e8 clipped away facets of a parameter set of size 1.4e8
/// (parameters x1e-6), and the regions lost their rows of Theta.
fn clipping_cap(offset: &DVector<f64>, usable: &[bool]) -> f64 {
    let size = offset
        .iter()
        .zip(usable)
        .filter(|&(o, &u)| u && o.is_finite())
        .fold(1.0_f64, |m, (o, _)| m.max(o.abs()));
    RADIUS_CAP * size
}

/// Where a polytope row comes from, in the user's indices.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum RowOrigin {
    /// Primal feasibility of row `i` of G (an inactive row, or a
    /// parameter-only row): beyond this facet row i becomes active.
    Primal(usize),
    /// Dual feasibility of active row `i`: beyond this facet its multiplier
    /// turns negative and row i leaves the active set.
    Dual(usize),
    /// Row `i` of the parameter set `theta_A theta <= theta_b`.
    ParamSet(usize),
}

/// `{ theta : a theta <= b }`, one origin per row.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Polytope {
    #[serde(rename = "A", with = "empc::serde_rows::matrix")]
    pub a: DMatrix<f64>,
    #[serde(with = "empc::serde_rows::vector")]
    pub b: DVector<f64>,
    pub origins: Vec<RowOrigin>,
}

/// A facet: a row whose hyperplane meets the polytope in a (p-1)-dimensional
/// face, with a relative-interior point of that face.
#[derive(Debug, Clone, PartialEq)]
pub struct Facet {
    /// Index of the row in the polytope.
    pub row: usize,
    /// A point of the face's relative interior (its Chebyshev center within
    /// the hyperplane).
    pub point: DVector<f64>,
    /// Radius of the largest (p-1)-ball around `point` inside the face.
    pub radius: f64,
}

impl Polytope {
    /// A polytope from rows; `origins` must have one entry per row.
    pub fn new(a: DMatrix<f64>, b: DVector<f64>, origins: Vec<RowOrigin>) -> Self {
        debug_assert_eq!(a.nrows(), b.len());
        debug_assert_eq!(a.nrows(), origins.len());
        Self { a, b, origins }
    }

    /// Number of parameters.
    pub fn dim(&self) -> usize {
        self.a.ncols()
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.a.nrows()
    }

    /// True when the polytope has no rows (it is all of R^p).
    pub fn is_empty(&self) -> bool {
        self.a.nrows() == 0
    }

    /// True when theta satisfies every row within `tol.primal_feasibility`
    /// scaled by the row (see [`Tolerances::row_scale`]).
    pub fn contains(&self, theta: &DVector<f64>, tol: &Tolerances) -> bool {
        let v = &self.a * theta;
        (0..self.len()).all(|i| {
            let scale = Tolerances::row_scale(self.a.row(i).norm(), self.b[i]);
            !tol.is_violated(self.b[i] - v[i], scale)
        })
    }

    /// The smallest scaled slack `(b_i - a_i theta) / |a_i|` over rows with
    /// a nonzero normal: positive inside, the distance to the nearest
    /// hyperplane; negative outside. `+inf` without such rows.
    pub fn interior_distance(&self, theta: &DVector<f64>) -> f64 {
        let v = &self.a * theta;
        let mut best = f64::INFINITY;
        for i in 0..self.len() {
            let norm = self.a.row(i).norm();
            if norm > 0.0 {
                best = best.min((self.b[i] - v[i]) / norm);
            }
        }
        best
    }

    /// Chebyshev ball: center and radius (capped at [`RADIUS_CAP`]); `None`
    /// when the polytope is empty.
    pub fn chebyshev(&self, tol: &Tolerances) -> Option<(DVector<f64>, f64)> {
        for i in 0..self.len() {
            if self.a.row(i).norm() == 0.0 && self.b[i] < 0.0 {
                return None;
            }
        }
        lp::chebyshev_ball(&self.a, &self.b, RADIUS_CAP, tol.lp_feasibility)
    }

    /// True when the Chebyshev radius exceeds `tol.min_radius`.
    pub fn is_full_dimensional(&self, tol: &Tolerances) -> bool {
        self.chebyshev(tol)
            .is_some_and(|(_, r)| tol.is_full_dimensional(r))
    }

    /// The facets, in row order. Rows with a zero normal are never facets; of
    /// two rows describing the same hyperplane only the first is.
    /// The count of LPs solved is added to `lps`.
    pub fn facets(&self, tol: &Tolerances, lps: &mut usize) -> Vec<Facet> {
        let (m, p) = self.a.shape();
        // Unit normals and offsets, so that slacks are distances.
        let mut normal = DMatrix::zeros(m, p);
        let mut offset = DVector::zeros(m);
        let mut usable = vec![true; m];
        for i in 0..m {
            let norm = self.a.row(i).norm();
            if norm <= tol.linear_independence {
                usable[i] = false;
                continue;
            }
            for j in 0..p {
                normal[(i, j)] = self.a[(i, j)] / norm;
            }
            offset[i] = self.b[i] / norm;
        }
        // Duplicate hyperplanes: keep the first. Two rows are one hyperplane
        // when they lie within 1 % of `min_radius` of each other across the
        // set's extent (its largest offset): rows of a needle's walls differ
        // by 1e-8 in their normals and are distinct hyperplanes at |theta|
        // ~ 1 (merged, they left a region of radius 1.8e-9 on a generated
        // 5-parameter problem holding balls twice its own, overlapping 50
        // regions). Rows closer than that are one up to round-off.
        let extent = (0..m)
            .filter(|&i| usable[i] && offset[i].is_finite())
            .fold(1.0_f64, |e, i| e.max(offset[i].abs()));
        let apart = 0.01 * tol.min_radius;
        for i in 0..m {
            if !usable[i] {
                continue;
            }
            for k in (i + 1)..m {
                if usable[k]
                    && (normal.row(i) - normal.row(k)).norm() * extent
                        + (offset[i] - offset[k]).abs()
                        <= apart
                {
                    usable[k] = false;
                }
            }
        }
        // The LPs run about an interior point: `offset - normal c` are the
        // slacks at the Chebyshev center c, so that the kernel's absolute
        // tolerance is measured from the region, not from the origin, and
        // on a thin region it shrinks with the radius (`THIN_LP_TOLERANCE`).
        // A sheet of radius 1.4e-8 reaching from |theta| ~ 376 to ~ 10 (a
        // generated x10-t5-m25 problem, seed 10) lost a facet, and its
        // polytope reached into another region with a law 0.12 away
        // (see `facet_by_lp`; regions/tests/thin_sheet.rs).
        let mut center = DVector::zeros(p);
        let mut lp_tol = *tol;
        let mut thin = false;
        let distinct = usable.clone();
        if p > 2 {
            let Some((ball, radius)) = clarkson_ball(&normal, &offset, &usable, tol, lps) else {
                return Vec::new();
            };
            center = ball;
            offset -= &normal * &center;
            lp_tol.lp_feasibility = tol.lp_feasibility.min(THIN_LP_TOLERANCE * radius);
            thin = radius <= THIN_REGION;
            clarkson(&normal, &offset, &mut usable, &lp_tol, lps);
        }
        let tol = &lp_tol;
        let face = |i: usize, usable: &[bool], lps: &mut usize| {
            let found = if p <= 2 {
                facet_by_clipping(&normal, &offset, usable, i, tol)
            } else {
                *lps += 1;
                facet_by_lp(&normal, &offset, usable, i, tol)
                    .map(|(point, radius)| (point + &center, radius))
            };
            found
                .filter(|&(_, radius)| tol.is_full_dimensional(radius) || p == 1)
                .map(|(point, radius)| Facet {
                    row: i,
                    point,
                    radius,
                })
        };
        let mut facets: Vec<Facet> = (0..m)
            .filter(|&i| usable[i])
            .filter_map(|i| face(i, &usable, lps))
            .collect();
        if thin {
            let before = facets.len();
            recheck_thin(&normal, &offset, &distinct, &mut facets, tol, lps, &face);
            if facets.len() > before {
                // The first pass placed each facet's point among Clarkson's
                // rows; a facet the recheck adds can cut it off (by 7e-6 on
                // a sheet of radius 1.1e-8, generated x10-t5-m25 seed 13,
                // whose probes then named regions across other facets).
                let kept: Vec<bool> = (0..m).map(|i| facets.iter().any(|f| f.row == i)).collect();
                facets = (0..m)
                    .filter(|&i| kept[i])
                    .filter_map(|i| face(i, &kept, lps))
                    .collect();
            }
            facets.sort_by_key(|f| f.row);
        }
        facets
    }

    /// The radius of the largest ball of the face of `row` (within its
    /// hyperplane) that also lies in `other`: how large a piece of that
    /// face the two share (`None`: none). Rows of both must be of unit norm.
    pub fn shared_face_radius(
        &self,
        row: usize,
        other: &Polytope,
        tol: &Tolerances,
    ) -> Option<f64> {
        let (m, p) = (self.len(), self.dim());
        let count = m + other.len();
        let normal = DMatrix::from_fn(count, p, |i, j| {
            if i < m {
                self.a[(i, j)]
            } else {
                other.a[(i - m, j)]
            }
        });
        let offset = DVector::from_fn(count, |i, _| if i < m { self.b[i] } else { other.b[i - m] });
        let usable = vec![true; count];
        facet_by_lp(&normal, &offset, &usable, row, tol).map(|(_, r)| r)
    }

    /// The polytope restricted to the given rows (in the given order).
    pub fn select_rows(&self, rows: &[usize]) -> Self {
        let p = self.dim();
        let a = DMatrix::from_fn(rows.len(), p, |i, j| self.a[(rows[i], j)]);
        let b = DVector::from_fn(rows.len(), |i, _| self.b[rows[i]]);
        let origins = rows.iter().map(|&r| self.origins[r]).collect();
        Self::new(a, b, origins)
    }

    /// The same set described by its facet rows only.
    pub fn remove_redundant(&self, tol: &Tolerances) -> Self {
        let mut lps = 0;
        let rows: Vec<usize> = self.facets(tol, &mut lps).iter().map(|f| f.row).collect();
        self.select_rows(&rows)
    }

    /// For p = 2: the vertices in counter-clockwise order (empty for other
    /// dimensions and for sets without a bounded facet structure).
    pub fn vertices_2d(&self, tol: &Tolerances) -> Vec<[f64; 2]> {
        if self.dim() != 2 {
            return Vec::new();
        }
        let mut lps = 0;
        let facets = self.facets(tol, &mut lps);
        // The clipping's cap (`clipping_cap`): an end that far out is no vertex.
        let size = (0..self.len())
            .filter_map(|i| {
                let n = self.a.row(i).norm();
                (n > tol.linear_independence).then(|| self.b[i].abs() / n)
            })
            .filter(|x| x.is_finite())
            .fold(1.0_f64, f64::max);
        let far = 0.5 * RADIUS_CAP * size;
        let mut points: Vec<[f64; 2]> = Vec::new();
        for f in &facets {
            let norm = self.a.row(f.row).norm();
            let dir = [-self.a[(f.row, 1)] / norm, self.a[(f.row, 0)] / norm];
            for s in [-1.0, 1.0] {
                let v = [
                    f.point[0] + s * f.radius * dir[0],
                    f.point[1] + s * f.radius * dir[1],
                ];
                let scale = 1.0_f64.max(v[0].abs()).max(v[1].abs());
                let known = points
                    .iter()
                    .any(|q| (q[0] - v[0]).abs().max((q[1] - v[1]).abs()) <= tol.active * scale);
                if !known && v.iter().all(|x| x.abs() < far) {
                    points.push(v);
                }
            }
        }
        if points.is_empty() {
            return points;
        }
        let cx = points.iter().map(|v| v[0]).sum::<f64>() / points.len() as f64;
        let cy = points.iter().map(|v| v[1]).sum::<f64>() / points.len() as f64;
        points.sort_by(|u, v| {
            let au = (u[1] - cy).atan2(u[0] - cx);
            let av = (v[1] - cy).atan2(v[0] - cx);
            au.total_cmp(&av)
        });
        points
    }

    /// For p = 2: the area (shoelace formula over the ordered vertices).
    pub fn area_2d(&self, tol: &Tolerances) -> f64 {
        let v = self.vertices_2d(tol);
        let n = v.len();
        let twice: f64 = (0..n)
            .map(|i| v[i][0] * v[(i + 1) % n][1] - v[(i + 1) % n][0] * v[i][1])
            .sum();
        0.5 * twice.abs()
    }
}

/// In one or two dimensions: the segment (or point) where row i's line meets
/// the others, as (midpoint, half-length). p = 1 gives radius 0 when the
/// point is feasible.
fn facet_by_clipping(
    normal: &DMatrix<f64>,
    offset: &DVector<f64>,
    usable: &[bool],
    i: usize,
    tol: &Tolerances,
) -> Option<(DVector<f64>, f64)> {
    let p = normal.ncols();
    let base = normal.row(i).transpose() * offset[i];
    let dir = if p == 2 {
        DVector::from_vec(vec![-normal[(i, 1)], normal[(i, 0)]])
    } else {
        DVector::zeros(p)
    };
    let cap = clipping_cap(offset, usable);
    let (mut lo, mut hi) = (-cap, cap);
    for k in 0..normal.nrows() {
        if k == i || !usable[k] {
            continue;
        }
        // normal_k (base + t dir) <= offset_k
        let slope: f64 = (0..p).map(|j| normal[(k, j)] * dir[j]).sum();
        let slack = offset[k] - (0..p).map(|j| normal[(k, j)] * base[j]).sum::<f64>();
        if slope.abs() <= tol.linear_independence {
            // Parallel to the line (or p = 1): either always or never satisfied.
            if slack < -tol.lp_feasibility * 1.0_f64.max(offset[k].abs()) {
                return None;
            }
        } else if slope > 0.0 {
            hi = hi.min(slack / slope);
        } else {
            lo = lo.max(slack / slope);
        }
    }
    if p == 1 {
        return Some((base, 0.0));
    }
    if hi < lo {
        return None;
    }
    let mid = 0.5 * (lo + hi);
    Some((base + dir * mid, 0.5 * (hi - lo)))
}

/// Chebyshev radius (in the explorer's preconditioned units, where the
/// parameter set's half-width is about 128) below which [`Polytope::facets`]
/// checks its result ([`recheck_thin`]).
const THIN_REGION: f64 = 1e-5;

/// The facet of a row among the usable rows (counting its LP), if its face
/// holds a ball of `min_radius`.
type FaceOf<'a> = dyn Fn(usize, &[bool], &mut usize) -> Option<Facet> + 'a;

/// On a thin region, every distinct row not among the facets is tested
/// once more against the final facets (Clarkson's LP, about the center):
/// a row that cuts them leads, by the ray from the center to the LP's
/// optimum, to the first row it crosses, which is a facet the pass lost,
/// and that row is added when its face holds a ball of `min_radius`. On a
/// sheet of radius 8.2e-8 (a generated x10-t5-m25 problem, seed 7) a row
/// of face radius 0.013 was lost depending on the last bits of the data,
/// and the polytope overlapped 16 regions.
fn recheck_thin(
    normal: &DMatrix<f64>,
    offset: &DVector<f64>,
    distinct: &[bool],
    facets: &mut Vec<Facet>,
    tol: &Tolerances,
    lps: &mut usize,
    face: &FaceOf<'_>,
) {
    let (m, p) = normal.shape();
    // Each round adds a facet or ends; at most m rounds.
    for _ in 0..m {
        let known: Vec<usize> = facets.iter().map(|f| f.row).collect();
        let mut added = false;
        for i in (0..m).filter(|&i| distinct[i] && !known.contains(&i)) {
            let relaxed = offset[i] + 1.0_f64.max(offset[i].abs());
            let c: Vec<f64> = (0..p).map(|j| -normal[(i, j)]).collect();
            let count = known.len();
            *lps += 1;
            let outcome = lp::minimize_with(
                &c,
                count + 1,
                |r, j| normal[(if r < count { known[r] } else { i }, j)],
                |r| if r < count { offset[known[r]] } else { relaxed },
                tol.lp_feasibility,
            );
            let LpOutcome::Optimal { x, .. } = outcome else {
                continue;
            };
            let top: f64 = (0..p).map(|j| normal[(i, j)] * x[j]).sum();
            if top <= offset[i] + tol.lp_feasibility * 1.0_f64.max(offset[i].abs()) {
                continue;
            }
            // The first distinct row the ray from the center (the origin)
            // to x crosses.
            let hit = (0..m)
                .filter(|&k| distinct[k])
                .filter_map(|k| {
                    let speed: f64 = (0..p).map(|j| normal[(k, j)] * x[j]).sum();
                    (speed > tol.linear_independence).then(|| (k, offset[k] / speed))
                })
                .min_by(|a, b| a.1.total_cmp(&b.1));
            let Some((j, _)) = hit else { continue };
            if known.contains(&j) {
                continue;
            }
            if let Some(f) = face(j, distinct, lps) {
                facets.push(f);
                added = true;
                break;
            }
        }
        if !added {
            return;
        }
    }
}

/// The LP tolerance of [`Polytope::facets`] relative to the region's
/// Chebyshev radius, where that is below `lp_feasibility`.
const THIN_LP_TOLERANCE: f64 = 1e-3;

/// The Chebyshev ball of the usable rows, `None` when they hold no ball
/// of `min_radius`.
fn clarkson_ball(
    normal: &DMatrix<f64>,
    offset: &DVector<f64>,
    usable: &[bool],
    tol: &Tolerances,
    lps: &mut usize,
) -> Option<(DVector<f64>, f64)> {
    let (m, p) = normal.shape();
    let rows: Vec<usize> = (0..m).filter(|&i| usable[i]).collect();
    let sub = DMatrix::from_fn(rows.len(), p, |i, j| normal[(rows[i], j)]);
    let sub_b = DVector::from_fn(rows.len(), |i, _| offset[rows[i]]);
    *lps += 1;
    let (center, radius) = lp::chebyshev_ball(&sub, &sub_b, RADIUS_CAP, tol.lp_feasibility)?;
    tol.is_full_dimensional(radius).then_some((center, radius))
}

/// Clarkson's redundancy removal (Clarkson 1994; Fukuda's polyhedral FAQ):
/// each row is tested by an LP over the facets known so far, which is far
/// smaller than the full system. A row whose maximum over the known facets
/// stays within its bound is redundant; otherwise the segment from an
/// interior point to the LP optimum leaves the polytope through a facet not
/// yet known, found by ray shooting. Marks redundant rows unusable. The
/// rows come shifted to an interior point ([`clarkson_ball`]), the origin.
fn clarkson(
    normal: &DMatrix<f64>,
    offset: &DVector<f64>,
    usable: &mut [bool],
    tol: &Tolerances,
    lps: &mut usize,
) {
    let (m, p) = normal.shape();
    let rows: Vec<usize> = (0..m).filter(|&i| usable[i]).collect();
    // The caller shifted the rows to their Chebyshev center.
    let center = DVector::zeros(p);
    let mut known: Vec<usize> = Vec::new();
    let mut is_known = vec![false; m];
    for &i in &rows {
        // Each pass either classifies row i or adds a new facet, so at most
        // m passes are needed.
        for _ in 0..=m {
            if is_known[i] {
                break;
            }
            let relaxed = offset[i] + 1.0_f64.max(offset[i].abs());
            let count = known.len();
            let known_rows = &known;
            let c: Vec<f64> = (0..p).map(|j| -normal[(i, j)]).collect();
            *lps += 1;
            let outcome = lp::minimize_with(
                &c,
                count + 1,
                |r, j| normal[(if r < count { known_rows[r] } else { i }, j)],
                |r| {
                    if r < count {
                        offset[known_rows[r]]
                    } else {
                        relaxed
                    }
                },
                tol.lp_feasibility,
            );
            let LpOutcome::Optimal { x, .. } = outcome else {
                // Bounded by the relaxed row and feasible at the center:
                // only round-off lands here; keep the row to stay safe.
                is_known[i] = true;
                known.push(i);
                break;
            };
            let top: f64 = (0..p).map(|j| normal[(i, j)] * x[j]).sum();
            if top <= offset[i] + tol.lp_feasibility * 1.0_f64.max(offset[i].abs()) {
                usable[i] = false;
                break;
            }
            // Ray from the center to x: the first row it crosses is a facet.
            let dir = &x - &center;
            let mut hit: Option<(usize, f64)> = None;
            for &k in &rows {
                let speed: f64 = (0..p).map(|j| normal[(k, j)] * dir[j]).sum();
                if speed <= tol.linear_independence {
                    continue;
                }
                let reach: f64 = (0..p).map(|j| normal[(k, j)] * center[j]).sum();
                let t = (offset[k] - reach) / speed;
                if hit.is_none_or(|(_, best)| t < best) {
                    hit = Some((k, t));
                }
            }
            let j = match hit {
                Some((j, _)) if !is_known[j] => j,
                _ => i,
            };
            is_known[j] = true;
            known.push(j);
        }
    }
    for &i in &rows {
        if !is_known[i] {
            usable[i] = false;
        }
    }
}

/// The Chebyshev ball of `{ theta : normal theta <= offset }` within row i's
/// hyperplane, solved in the hyperplane's own coordinates: `theta = x0 + Q
/// y` with `x0 = o_i n_i` and Q an orthonormal basis of `n_i`'s complement
/// (Householder), maximize r subject to `n_k Q y + |n_k Q| r <= o_k - n_k
/// x0` (k != i). With the equality `n_i theta = o_i` as two rows instead,
/// the LP's feasibility tolerance leaks through rows nearly parallel to
/// n_i: on a sheet of width 2.8e-8 (a generated x10-t5-m25 problem, seed
/// 10) it found no face on two rows whose faces have radius 2.1e-6 and
/// more, and without them the region's polytope reached far beyond it.
fn facet_by_lp(
    normal: &DMatrix<f64>,
    offset: &DVector<f64>,
    usable: &[bool],
    i: usize,
    tol: &Tolerances,
) -> Option<(DVector<f64>, f64)> {
    let p = normal.ncols();
    let rows: Vec<usize> = (0..normal.nrows())
        .filter(|&k| k != i && usable[k])
        .collect();
    let ni = normal.row(i).transpose();
    let q = hyperplane_basis(&ni);
    let x0 = &ni * offset[i];
    let count = rows.len() + 1;
    let mut a = DMatrix::zeros(count, p);
    let mut b = DVector::zeros(count);
    // Rows scaled to unit in-plane norm: the kernel's tolerance is
    // absolute, and rows nearly parallel to n_i keep only 1e-4 of their
    // norm in the plane (at 1e-9 the kernel then stopped at radius -3.2e-5
    // where the face's radius is 2.1e-6).
    let mut r = 0;
    for &k in &rows {
        let nk = normal.row(k);
        let in_plane = nk * &q;
        let size = in_plane.norm();
        let rhs = offset[k] - (nk * &x0)[0];
        if size <= tol.linear_independence {
            // Parallel to the hyperplane: it holds on all of it or nowhere.
            if rhs < -tol.lp_feasibility {
                return None;
            }
            continue;
        }
        for j in 0..p - 1 {
            a[(r, j)] = in_plane[j] / size;
        }
        a[(r, p - 1)] = 1.0;
        b[r] = rhs / size;
        r += 1;
    }
    a[(r, p - 1)] = 1.0;
    b[r] = RADIUS_CAP;
    let a = a.rows(0, r + 1).into_owned();
    let b = b.rows(0, r + 1).into_owned();
    let mut c = DVector::zeros(p);
    c[p - 1] = -1.0;
    match lp::minimize(&c, &a, &b, tol.lp_feasibility) {
        LpOutcome::Optimal { x, .. } if x[p - 1] >= 0.0 => {
            let y = x.rows(0, p - 1).into_owned();
            Some((x0 + q * y, x[p - 1]))
        }
        _ => None,
    }
}

/// An orthonormal basis (p x (p - 1)) of the complement of the unit vector
/// u: the columns 2..p of the Householder reflection that maps u to +-e_1.
fn hyperplane_basis(u: &DVector<f64>) -> DMatrix<f64> {
    let p = u.len();
    let mut v = u.clone();
    let sign = if u[0] >= 0.0 { 1.0 } else { -1.0 };
    v[0] += sign * u.norm();
    let vv = v.norm_squared();
    DMatrix::from_fn(p, p - 1, |r, c| {
        let col = c + 1;
        let identity = if r == col { 1.0 } else { 0.0 };
        identity - 2.0 * v[r] * v[col] / vv
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_hyperplane_basis_is_orthonormal_and_orthogonal_to_u() {
        let units = [
            vec![1.0, 0.0, 0.0],
            vec![-1.0, 0.0, 0.0],
            vec![0.0, 0.0, 1.0],
            vec![0.3, -0.4, 0.5, 0.7],
            vec![-1.0, 1e-9, 0.0, 0.0, 0.0],
        ];
        for u in units {
            let u = DVector::from_vec(u).normalize();
            let q = hyperplane_basis(&u);
            assert_eq!(q.shape(), (u.len(), u.len() - 1));
            let gram = q.transpose() * &q;
            let identity = DMatrix::identity(u.len() - 1, u.len() - 1);
            assert!((gram - identity).amax() < 1e-15, "{u}");
            assert!((q.transpose() * &u).amax() < 1e-15, "{u}");
        }
    }

    /// Two rows whose normals differ by 5e-9 and offsets by 1e-7 at
    /// |theta| ~ 100 are two hyperplanes, the second the tighter one on
    /// the whole box: it is the facet. The old test (normals and relative
    /// offsets within 1e-8) took them as one and kept the looser first row,
    /// which left a slab of 1e-7 outside the region inside the polytope.
    #[test]
    fn nearly_parallel_rows_are_distinct_hyperplanes() {
        let tol = Tolerances::default();
        let tilted = DVector::from_vec(vec![1.0, 5e-9, 0.0]).normalize();
        let mut rows = vec![[1.0, 0.0, 0.0], [tilted[0], tilted[1], tilted[2]]];
        let mut b = vec![100.0, 100.0 - 1e-7];
        for j in 0..3 {
            let mut e = [0.0; 3];
            e[j] = -1.0;
            rows.push(e);
            b.push(if j == 0 { 0.0 } else { 1.0 });
            if j > 0 {
                e[j] = 1.0;
                rows.push(e);
                b.push(1.0);
            }
        }
        let a = DMatrix::from_fn(rows.len(), 3, |i, j| rows[i][j]);
        let origins = (0..rows.len()).map(RowOrigin::ParamSet).collect();
        let poly = Polytope::new(a, DVector::from_vec(b), origins);
        let mut lps = 0;
        let kept: Vec<usize> = poly.facets(&tol, &mut lps).iter().map(|f| f.row).collect();
        assert!(kept.contains(&1) && !kept.contains(&0), "facets {kept:?}");
    }

    fn square_with_redundant_rows() -> Polytope {
        // 0 <= x <= 1, 0 <= y <= 1, x + y <= 5 (redundant), x <= 1 again.
        let a = DMatrix::from_row_slice(6, 2, &[1., 0., 0., 1., -1., 0., 0., -1., 1., 1., 2., 0.]);
        let b = DVector::from_vec(vec![1., 1., 0., 0., 5., 2.]);
        let origins = (0..6).map(RowOrigin::ParamSet).collect();
        Polytope::new(a, b, origins)
    }

    /// A sliver of ppopt-gen-x8-t4-m20-s5 (Chebyshev radius 9e-8, rows of
    /// unit norm at offsets ~1e-2): every facet point lies on its facet to
    /// round-off. The facet LP carries the radius cap (1e8); before the
    /// kernel recomputed its optimum from the final basis, the point of
    /// row 0 came out on a grid of 2^-16, outside the facet.
    #[test]
    fn facet_points_of_a_thin_region_lie_on_their_facets() {
        let rows: [[f64; 5]; 7] = [
            [
                -0.6554384471241146,
                0.7408769283572333,
                -0.003041706941043818,
                0.1466034347427268,
                0.01800869514650333,
            ],
            [
                -0.6649490897892458,
                0.7352776171265718,
                -0.00122409219943176,
                0.13117940135330472,
                0.0181743633770976,
            ],
            [
                0.6643471870383486,
                -0.7324969917873814,
                -0.0031904732591166002,
                -0.14859607322218574,
                -0.018043433686897765,
            ],
            [
                0.6649382231223375,
                -0.7352858127673126,
                0.0012169175225532336,
                -0.1311886126375462,
                -0.018174205301946075,
            ],
            [
                0.6639801583861079,
                -0.7360380047654252,
                -0.0009946669014482077,
                -0.13182342526366805,
                -0.01819726220879918,
            ],
            [
                0.6558094105387712,
                -0.7403117104490726,
                0.00574219066877576,
                -0.1477146426969287,
                -0.017917153507159833,
            ],
            [
                -0.6617541877958809,
                0.7376466922881336,
                0.002405402098271736,
                0.13398867986414,
                0.018198858157783746,
            ],
        ];
        let a = DMatrix::from_fn(7, 4, |i, j| rows[i][j]);
        let b = DVector::from_fn(7, |i, _| rows[i][4]);
        let poly = Polytope::new(a, b, (0..7).map(RowOrigin::Primal).collect());
        let mut lps = 0;
        let facets = poly.facets(&Tolerances::default(), &mut lps);
        assert!(!facets.is_empty());
        for f in &facets {
            let slack = &poly.b - &poly.a * &f.point;
            assert!(
                slack[f.row].abs() < 1e-14,
                "row {}: off its facet by {:e}",
                f.row,
                slack[f.row]
            );
            let worst = slack.iter().fold(f64::INFINITY, |w, &s| w.min(s));
            assert!(
                worst > -1e-14,
                "row {}: outside the region by {:e}",
                f.row,
                -worst
            );
        }
    }

    #[test]
    fn facets_vertices_area_in_2d() {
        let tol = Tolerances::default();
        let poly = square_with_redundant_rows();
        let mut lps = 0;
        let rows: Vec<usize> = poly.facets(&tol, &mut lps).iter().map(|f| f.row).collect();
        assert_eq!(rows, vec![0, 1, 2, 3]);
        let v = poly.vertices_2d(&tol);
        assert_eq!(v.len(), 4);
        assert!((poly.area_2d(&tol) - 1.0).abs() < 1e-12);
        let (c, r) = poly.chebyshev(&tol).unwrap();
        assert!((r - 0.5).abs() < 1e-9 && (c[0] - 0.5).abs() < 1e-9);
        let reduced = poly.remove_redundant(&tol);
        assert_eq!(reduced.len(), 4);
        assert_eq!(reduced.origins[3], RowOrigin::ParamSet(3));
    }

    #[test]
    fn facets_by_lp_in_3d_match_the_cube() {
        let tol = Tolerances::default();
        // Unit cube plus the redundant x + y + z <= 4 and a duplicate of z <= 1.
        let mut rows = Vec::new();
        let mut rhs = Vec::new();
        for j in 0..3 {
            let mut r = [0.0; 3];
            r[j] = 1.0;
            rows.extend_from_slice(&r);
            rhs.push(1.0);
            r[j] = -1.0;
            rows.extend_from_slice(&r);
            rhs.push(0.0);
        }
        rows.extend_from_slice(&[1., 1., 1.]);
        rhs.push(4.0);
        rows.extend_from_slice(&[0., 0., 3.]);
        rhs.push(3.0);
        let n = rhs.len();
        let poly = Polytope::new(
            DMatrix::from_row_slice(n, 3, &rows),
            DVector::from_vec(rhs),
            (0..n).map(RowOrigin::ParamSet).collect(),
        );
        let mut lps = 0;
        let facets = poly.facets(&tol, &mut lps);
        assert_eq!(
            facets.iter().map(|f| f.row).collect::<Vec<_>>(),
            vec![0, 1, 2, 3, 4, 5]
        );
        assert!(lps >= 6);
        for f in &facets {
            assert!((f.radius - 0.5).abs() < 1e-9, "{f:?}");
            assert!(poly.contains(&f.point, &tol));
        }
    }

    #[test]
    fn empty_and_lower_dimensional() {
        let tol = Tolerances::default();
        // x <= 0 and x >= 1: empty.
        let a = DMatrix::from_row_slice(2, 1, &[1., -1.]);
        let poly = Polytope::new(
            a.clone(),
            DVector::from_vec(vec![0., -1.]),
            vec![RowOrigin::Primal(0), RowOrigin::Dual(1)],
        );
        assert!(poly.chebyshev(&tol).is_none());
        // x <= 0 and x >= 0: a point, not full-dimensional.
        let poly = Polytope::new(
            a,
            DVector::from_vec(vec![0., 0.]),
            vec![RowOrigin::Primal(0), RowOrigin::Dual(1)],
        );
        assert!(!poly.is_full_dimensional(&tol));
        assert!(poly.contains(&DVector::from_vec(vec![0.0]), &tol));
        assert!(!poly.contains(&DVector::from_vec(vec![0.1]), &tol));
    }
}
