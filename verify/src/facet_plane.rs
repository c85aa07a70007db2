//! A facet's hyperplane H = `{u x = h}` in coordinates of its own: the
//! rows of a polytope restricted to H, for the checks that ask what lies
//! on a facet or just beyond it (certified facet coverage, the sampled
//! neighbour check).
//!
//! An LP over `{a x <= b, u x = h}` lets its feasibility tolerance on the
//! equality leak through rows nearly parallel to u: a row at angle alpha
//! to H moves in the plane by the equality's error over sin(alpha), so at
//! the narrow junctions of large partitions slivers of float noise look
//! like (p-1)-dimensional pieces. In H's coordinates (an orthonormal basis
//! of u's complement) there is no equality, each row has its in-plane
//! norm, and rows parallel to u are constant on H and judged once.

use empc::Tolerances;
use nalgebra::{DMatrix, DVector};

use crate::lp::{self, Backend, LpOutcome};
use crate::units::ParameterUnit;

/// The facet's hyperplane `{u x = h}` and an orthonormal basis of u's
/// complement (the columns of a Householder reflection but the first).
#[derive(Clone)]
pub struct Plane {
    u: DVector<f64>,
    h: f64,
    basis: DMatrix<f64>,
    /// The unit of the rows' scale (bands of [`Plane::restrict`]).
    unit: ParameterUnit,
    /// A distance (in theta) by which [`Rule::Across`] pieces are widened
    /// besides their band: a seam between neighbours ([`Plane::with_seam`]).
    seam: f64,
}

/// How a row parallel to u (constant on H) is judged.
#[derive(Clone, Copy, PartialEq)]
pub enum Rule {
    /// A row of the region whose face it is: holds on H within the band.
    Face,
    /// A row of a piece that must cover the points just beyond H: facing
    /// back (`q.u < 0`, the piece's facet on H) it holds within the band,
    /// else the piece lies strictly beyond H; facing forward it must reach
    /// beyond H by more than round-off, else the piece ends at H (a region
    /// on the face's own side) and covers nothing across it; a piece
    /// thinner than the band beyond H still covers its slab.
    Across,
}

impl Plane {
    pub fn new(a: &DMatrix<f64>, b: &DVector<f64>, row: usize, unit: ParameterUnit) -> Self {
        let p = a.ncols();
        let norm = a.row(row).norm();
        let u = a.row(row).transpose() / norm;
        let mut v = u.clone();
        v[0] += if u[0] >= 0.0 { 1.0 } else { -1.0 };
        let vv = v.dot(&v);
        let reflection = DMatrix::identity(p, p) - &v * v.transpose() * (2.0 / vv);
        let basis = reflection.columns(1, p - 1).into_owned();
        Self {
            h: b[row] / norm,
            u,
            basis,
            unit,
            seam: 0.0,
        }
    }

    /// The same plane with `Rule::Across` pieces widened by `seam` (a
    /// distance in theta) besides their band: the rows of two neighbours'
    /// laws meet to round-off times |theta|, which the band, relative to
    /// each row's own offset, misses where a facet's plane passes near
    /// the origin but the facet lies far from it.
    pub fn with_seam(&self, seam: f64) -> Self {
        Self {
            seam,
            ..self.clone()
        }
    }

    /// The rows of `{qa x <= qb}` on H in its coordinates y
    /// (`x = h u + basis y`), each of unit norm, `skip` left out; rows
    /// parallel to u are judged by `rule` and dropped. A piece's rows are
    /// widened by `band` relative to the row's scale (in the plane's
    /// [`ParameterUnit`]; the verifier's `kkt`,
    /// as the sampled containment checks): seams of a few ulps between
    /// regions along lower-dimensional junctions are not holes. `None`
    /// when the set misses H (or, by `Rule::Across`, the points beyond it).
    pub fn restrict(
        &self,
        qa: &DMatrix<f64>,
        qb: &DVector<f64>,
        skip: Option<usize>,
        rule: Rule,
        band: f64,
        tol: &Tolerances,
    ) -> Option<(DMatrix<f64>, DVector<f64>)> {
        let mut rows: Vec<(DVector<f64>, f64)> = Vec::with_capacity(qa.nrows());
        for k in 0..qa.nrows() {
            if Some(k) == skip {
                continue;
            }
            let q = qa.row(k).transpose();
            let scale = self.unit.row_scale(q.norm(), qb[k]);
            let band = band * scale
                + if rule == Rule::Across {
                    self.seam * q.norm()
                } else {
                    0.0
                };
            let along = q.dot(&self.u);
            let slack = qb[k] - along * self.h;
            let in_plane = self.basis.transpose() * &q;
            let size = in_plane.norm();
            if size <= tol.linear_independence * q.norm().max(1.0) {
                let usable = match rule {
                    Rule::Face => slack >= -band,
                    Rule::Across if along < 0.0 => slack >= -band,
                    Rule::Across => slack > tol.lp_feasibility * scale,
                };
                if !usable {
                    return None;
                }
                continue;
            }
            let widened = if rule == Rule::Across {
                slack + band
            } else {
                slack
            };
            rows.push((in_plane / size, widened / size));
        }
        let dim = self.basis.ncols();
        let mut ra = DMatrix::zeros(rows.len(), dim);
        let mut rb = DVector::zeros(rows.len());
        for (r, (q, s)) in rows.into_iter().enumerate() {
            ra.row_mut(r).copy_from(&q.transpose());
            rb[r] = s;
        }
        Some((ra, rb))
    }

    /// H's unit normal u (pointing out of the facet's region) and offset h.
    pub fn normal(&self) -> (&DVector<f64>, f64) {
        (&self.u, self.h)
    }

    /// True when a row of `{qa x <= qb}` lies on H facing back (normal
    /// `-u`) over the ball `near`, see [`crate::plane_index::row_on_plane`]:
    /// the polytope has a facet on H and lies beyond it.
    pub fn has_back_facing_row(
        &self,
        qa: &DMatrix<f64>,
        qb: &DVector<f64>,
        near: crate::plane_index::Near<'_>,
    ) -> bool {
        let back = -&self.u;
        (0..qa.nrows()).any(|k| crate::plane_index::row_on_plane(qa, qb, k, (&back, -self.h), near))
    }

    /// The point `h u + basis y` of H.
    pub fn point(&self, y: &DVector<f64>) -> DVector<f64> {
        &self.u * self.h + &self.basis * y
    }
}

/// A point of the piece of the facet `{a x <= b, row tight}` that the
/// polytope `{qa x <= qb}` holds just beyond it (widened by `band`
/// relative to each row's scale, see [`Plane::restrict`]), at the centre of a (p-1)-ball of radius above
/// `min_radius`; `None` when there is no such piece. Needs p >= 2.
pub fn shared_piece(
    (a, b): (&DMatrix<f64>, &DVector<f64>),
    row: usize,
    (qa, qb): (&DMatrix<f64>, &DVector<f64>),
    radius_cap: f64,
    band: f64,
    tol: &Tolerances,
    min_radius: f64,
    unit: ParameterUnit,
) -> Option<DVector<f64>> {
    let plane = Plane::new(a, b, row, unit);
    let (fa, fb) = plane.restrict(a, b, Some(row), Rule::Face, band, tol)?;
    let (oa, ob) = plane.restrict(qa, qb, None, Rule::Across, band, tol)?;
    let dim = fa.ncols();
    let (sa, sb) = lp::stack(&[(&fa, &fb), (&oa, &ob)]);
    // The piece's ball must fit, row by row (the rows are of unit norm):
    // on a sheet of radius 1.3e-7 the kernel's center lay 1.6e-3 outside
    // the region and 4.3 outside its neighbour (a generated x10-t5-m25
    // problem, seed 7), and the laws were compared there. Clarabel is the
    // second opinion.
    let fits = |y: &DVector<f64>| {
        (0..sa.nrows())
            .map(|r| sb[r] - (sa.row(r) * y)[0])
            .fold(f64::INFINITY, f64::min)
            > min_radius
    };
    [Backend::Kernel, Backend::Clarabel]
        .into_iter()
        .find_map(
            |backend| match lp::chebyshev(backend, &sa, &sb, radius_cap) {
                LpOutcome::Optimal(s) if s.x[dim] > min_radius => {
                    let y = s.x.rows(0, dim).into_owned();
                    fits(&y).then(|| plane.point(&y))
                }
                _ => None,
            },
        )
}
