//! Every row of a partition's regions, indexed by its hyperplane: which
//! regions have a facet on a given hyperplane, facing a given way. The
//! certified facet coverage asks it for the regions that start where a
//! facet ends (a lookup instead of a scan of all regions), and the overlap
//! claim asks it for the pairs that start on a common hyperplane
//! (`certified` module docs, item 3).
//!
//! A row `q x <= r` lies on `{n x = c}` (n a unit normal pointing out of the
//! region) near a ball (x0, R) when its unit normal q^ = q / |q| is within
//! [`TILT_MAX`] of n and the two hyperplanes stay within the containment
//! band of each other over the ball: `|(q^ - n) x0 - (r/|q| - c)| + |q^ - n| R
//! <= band`. Rows of two laws that meet on a facet are not parallel to
//! round-off: on ppopt-gen-x8-t4-m20-s5 neighbours' facet rows differ by
//! angles up to 1e-4 over regions of size 1e-2. Rows are bucketed by the
//! projections of their unit normal on two fixed directions (one in the
//! plane; buckets of width 2 [`TILT_MAX`] or more, so a lookup reads 3 x 3
//! cells) and sorted by offset `r / |q|` within a cell, so a lookup is a
//! few binary searches and a scan of the rows in the window that the band
//! and the tilt allow. Two unit normals within TILT_MAX have keys within
//! TILT_MAX |u| for a direction u, which sets the buckets' width. One
//! projection alone left x10-s6's lookups scanning 400 M rows, 99.8 % of
//! them with other normals (its regions' rows crowd a few directions, at
//! offsets near 0, where the window in offset spans them all). Rows whose band in offset
//! is wide are kept apart, by bucket only: a lookup reads all of their
//! home buckets (on ppopt-gen-x10-t5-m25-s6, a parameter box of 727, 2 %
//! of 540,000 rows are wide; scanning them all made every lookup cost
//! 13,000 tilts).

use empc::Tolerances;
use empc_regions::CriticalRegion;
use nalgebra::{DMatrix, DVector};

/// How far (relative to the row's scale) the two hyperplanes may part
/// over the ball. A filter of candidates, not a tolerance of a claim: the
/// set difference and the pairwise overlap checks decide, on the rows
/// themselves. Neighbours on ppopt-gen-x8-t4-m20-s5 part by 3e-6 over a
/// region's bounding box (1e-4 tilts, boxes of size 1e-2).
pub const PLANE_BAND: f64 = 1e-4;

/// Largest distance between the unit normals of rows on one hyperplane,
/// whatever the ball: beyond it the rows are not parallel.
pub const TILT_MAX: f64 = 1e-3;

/// Rows whose band in offset exceeds this are few (rows of tiny norm) and
/// scanned on every lookup rather than widening every lookup's window.
const WIDE: f64 = 1e-3;

#[derive(Clone, Copy)]
struct Entry {
    /// The cell of the normal's two keys.
    bucket: (i64, i64),
    offset: f64,
    region: u32,
    row: u32,
    /// Where the row's unit normal starts in `PlaneIndex::normals`.
    normal: u32,
}

/// Component j of the two key directions (module docs): weights
/// 1/sqrt(j+2), the second with alternating signs (in 1-D the two agree).
fn direction(which: usize, j: usize) -> f64 {
    let sign = if which == 1 && j % 2 == 1 { -1.0 } else { 1.0 };
    sign / ((j + 2) as f64).sqrt()
}

/// The two keys of a unit normal (module docs).
fn keys(n: &[f64]) -> (f64, f64) {
    let key = |which| {
        n.iter()
            .enumerate()
            .map(|(j, x)| x * direction(which, j))
            .sum()
    };
    (key(0), key(1))
}

/// The cell of a unit normal's keys.
fn cell(n: &[f64], width: f64) -> (i64, i64) {
    let (k0, k1) = keys(n);
    ((k0 / width).floor() as i64, (k1 / width).floor() as i64)
}

/// The width of the buckets in `dim` dimensions (module docs): normals
/// within [`TILT_MAX`] fall in neighbouring buckets of both keys (the two
/// directions have the same length).
fn bucket_width(dim: usize) -> f64 {
    let spread = (0..dim)
        .map(|j| direction(0, j).powi(2))
        .sum::<f64>()
        .sqrt();
    TILT_MAX * spread.max(2.0) * (1.0 + 1e-9)
}

/// The rows of all regions, by hyperplane.
pub struct PlaneIndex {
    /// Sorted by bucket, then offset.
    entries: Vec<Entry>,
    /// Rows of a wide band, sorted by bucket.
    wide: Vec<Entry>,
    width: f64,
    bucket_width: f64,
    /// The rows' unit normals, `dim` numbers each.
    normals: Vec<f64>,
    dim: usize,
}

/// `|q^ - n|` for a unit normal `q^`.
fn tilt_of(unit: &[f64], n: &DVector<f64>) -> f64 {
    unit.iter()
        .zip(n.iter())
        .map(|(q, n)| (q - n).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// The ball a lookup is about: rows must stay on the hyperplane over it.
#[derive(Clone, Copy)]
pub struct Near<'a> {
    pub center: &'a DVector<f64>,
    pub radius: f64,
}

/// True when row `k` of `{a x <= b}` lies on `{n x = c}` with outward
/// normal `n` (a unit vector) over the ball `near` (module docs), `band`
/// ([`PLANE_BAND`]) relative to the row's scale.
pub fn row_on_plane(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    k: usize,
    (n, c): (&DVector<f64>, f64),
    near: Near<'_>,
) -> bool {
    let band = PLANE_BAND;
    let norm = a.row(k).norm();
    if norm == 0.0 || !norm.is_finite() || near.center.len() != a.ncols() {
        return false;
    }
    let (mut tilt2, mut at_center) = (0.0, 0.0);
    for j in 0..a.ncols() {
        let t = a[(k, j)] / norm - n[j];
        tilt2 += t * t;
        at_center += t * near.center[j];
    }
    let tilt = tilt2.sqrt();
    tilt <= TILT_MAX
        && (at_center - (b[k] / norm - c)).abs() + tilt * near.radius
            <= band * Tolerances::row_scale(norm, b[k]) / norm
}

impl PlaneIndex {
    /// Every row of every region.
    pub fn new(regions: &[CriticalRegion]) -> Self {
        let band = PLANE_BAND;
        let dim = regions.first().map_or(0, |r| r.polytope.a.ncols());
        let bucket_width = bucket_width(dim);
        let (mut entries, mut wide, mut normals) = (Vec::new(), Vec::new(), Vec::new());
        let mut width = 0.0_f64;
        for region in regions {
            let (a, b) = (&region.polytope.a, &region.polytope.b);
            for k in 0..b.len() {
                let norm = a.row(k).norm();
                if norm == 0.0 || !norm.is_finite() || !b[k].is_finite() || a.ncols() != dim {
                    continue;
                }
                let unit: Vec<f64> = a.row(k).iter().map(|x| x / norm).collect();
                let entry = Entry {
                    bucket: cell(&unit, bucket_width),
                    offset: b[k] / norm,
                    region: region.id as u32,
                    row: k as u32,
                    normal: normals.len() as u32,
                };
                normals.extend(unit);
                let w = band * Tolerances::row_scale(norm, b[k]) / norm;
                if w > WIDE {
                    wide.push(entry);
                } else {
                    width = width.max(w);
                    entries.push(entry);
                }
            }
        }
        entries.sort_by(|x, y| x.bucket.cmp(&y.bucket).then(x.offset.total_cmp(&y.offset)));
        wide.sort_by_key(|e| e.bucket);
        Self {
            entries,
            wide,
            width,
            bucket_width,
            normals,
            dim,
        }
    }

    /// Every (region, row) on `{n x = c}` with outward normal `n` (unit)
    /// over the ball `ball_of(region)` (`None`: not a candidate). Every
    /// such ball must lie in `window`.
    pub fn on_plane<'a, F>(
        &'a self,
        regions: &'a [CriticalRegion],
        (n, c): (&'a DVector<f64>, f64),
        window: Near<'_>,
        ball_of: F,
    ) -> impl Iterator<Item = (usize, usize)> + 'a
    where
        F: Fn(usize) -> Option<(DVector<f64>, f64)> + 'a,
    {
        // |r/|q| - c| <= band + tilt (|x0| + R) at a ball (x0, R) inside
        // the window's.
        let w = (self.width + TILT_MAX * (2.0 * window.radius + window.center.norm()))
            * (1.0 + 1e-9)
            + f64::EPSILON * c.abs();
        let home = cell(n.as_slice(), self.bucket_width);
        let (entries, wide) = (&self.entries, &self.wide);
        let cells = (home.0 - 1..=home.0 + 1)
            .flat_map(move |k0| (home.1 - 1..=home.1 + 1).map(move |k1| (k0, k1)));
        let ranges = cells.flat_map(move |k| {
            let lo = entries.partition_point(|e| (e.bucket, e.offset) < (k, c - w));
            let hi = entries.partition_point(|e| (e.bucket, e.offset) <= (k, c + w));
            let near = &entries[lo..hi.max(lo)];
            let lo = wide.partition_point(|e| e.bucket < k);
            let hi = wide.partition_point(|e| e.bucket <= k);
            near.iter().chain(&wide[lo..hi])
        });
        let dim = self.dim;
        ranges
            .filter(move |e| {
                // The tilt first: it rules out most rows without a ball.
                let at = e.normal as usize;
                n.len() == dim && tilt_of(&self.normals[at..at + dim], n) <= TILT_MAX
            })
            .map(|e| (e.region as usize, e.row as usize))
            .filter(move |&(i, k)| {
                let poly = &regions[i].polytope;
                ball_of(i).is_some_and(|(center, radius)| {
                    row_on_plane(
                        &poly.a,
                        &poly.b,
                        k,
                        (n, c),
                        Near {
                            center: &center,
                            radius,
                        },
                    )
                })
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use empc::kkt::AffineLaw;
    use empc_regions::{Polytope, RowOrigin};

    fn region(id: usize, a: &[[f64; 2]], b: &[f64]) -> CriticalRegion {
        let m = b.len();
        CriticalRegion {
            id,
            active_set: Default::default(),
            polytope: Polytope {
                a: DMatrix::from_fn(m, 2, |i, j| a[i][j]),
                b: DVector::from_column_slice(b),
                origins: vec![RowOrigin::ParamSet(0); m],
            },
            law: AffineLaw {
                gain: DMatrix::zeros(0, 2),
                offset: DVector::zeros(0),
                dual_gain: DMatrix::zeros(0, 2),
                dual_offset: DVector::zeros(0),
            },
            neighbors: vec![None; m],
            chebyshev_center: DVector::zeros(2),
            chebyshev_radius: 0.0,
        }
    }

    #[test]
    fn finds_the_rows_on_a_plane_facing_one_way_only() {
        // Two unit squares side by side, and one shifted by 1e-3.
        let left = region(
            0,
            &[[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]],
            &[1.0, 0.0, 1.0, 0.0],
        );
        // The right square's left row, scaled by 3 and tilted by round-off.
        let right = region(
            1,
            &[[-3.0, 3e-9], [1.0, 0.0], [0.0, 1.0], [0.0, -1.0]],
            &[-3.0, 2.0, 1.0, 0.0],
        );
        let shifted = region(2, &[[-1.0, 0.0], [1.0, 0.0]], &[-1.001, 2.0]);
        let regions = vec![left, right, shifted];
        let index = PlaneIndex::new(&regions);
        let x = DVector::from_vec(vec![1.0, 0.0]);
        let center = DVector::from_vec(vec![1.0, 0.5]);
        let near = Near {
            center: &center,
            radius: 1.0,
        };
        let ball = |_| Some((center.clone(), 1.0));
        let forward: Vec<_> = index.on_plane(&regions, (&x, 1.0), near, ball).collect();
        assert_eq!(forward, vec![(0, 0)]);
        let back: Vec<_> = index
            .on_plane(&regions, (&(-&x), -1.0), near, ball)
            .collect();
        assert_eq!(back, vec![(1, 0)]);
        // A tilt of 1e-4 is on the plane over a ball of radius 0.01, not 1.
        let tilted = region(3, &[[-1.0, 1e-4]], &[-1.0]);
        let close = DVector::from_vec(vec![1.0, 0.05]);
        let small = Near {
            center: &close,
            radius: 0.01,
        };
        let back = (&(-&x), -1.0);
        let on = |near| row_on_plane(&tilted.polytope.a, &tilted.polytope.b, 0, back, near);
        assert!(on(small));
        assert!(!on(near));
    }
}
