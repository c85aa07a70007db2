//! Random parameters in the feasible parameter set
//! `Theta_f = { theta in Theta : QP(theta) feasible }`, the projection on
//! theta of the lifted polyhedron `P = { (theta, z) : theta_A theta <=
//! theta_b, G z - S theta <= w }` (`Mpqp::lifted_feasible_set`).
//!
//! - Ray extent: the largest t with `c + t d in Theta_f` is one LP over
//!   (t, z) on P (core simplex `empc::lp::minimize`), exact and with no
//!   bisection.
//! - Uniform samples: rejection from the bounding box of Theta_f (2p LPs
//!   once), accepting theta when QP(theta) is feasible (an LP). When the box
//!   is much larger than Theta_f a bounded number of tries falls back to a
//!   ray sample (below); [`SampleKind`] says which one was drawn.
//! - Ray samples: `c + u t_max(d) d` from the Chebyshev center c in a
//!   random direction d, u uniform in [0, 1); near-boundary samples take
//!   `u = 1 - delta`, a relative distance `delta` from a facet of Theta_f.
//!
//! Every LP here (center, box, ray, feasibility of a theta) is solved on an
//! equilibrated copy ([`Equilibrated`]): rows and columns scaled to unit
//! size, the right-hand side in units of its median entry, and the answer
//! mapped back. Parameters and variables of the lifted set can differ by
//! many orders of magnitude (parameters x1e-6 beside variables x1e-3), and
//! the simplex's tolerances are absolute: on the raw lifted set of such a
//! copy of dblint-N5 the box collapsed to a point outside every region.
//!
//! Every generator takes an explicit seeded RNG, so runs repeat exactly.

use empc::lp::{chebyshev_ball_scaled, minimize, LpOutcome};
use empc::{Mpqp, Tolerances};
use nalgebra::{DMatrix, DVector};
use rand::Rng;
pub(crate) use rand_distr_free::standard_normal;

/// How a sample was drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SampleKind {
    /// Uniform in Theta_f (accepted from the bounding box).
    Uniform,
    /// On a random ray from the center (fallback after rejected tries).
    Ray,
    /// On a random ray, close to the boundary of Theta_f.
    NearBoundary,
}

/// `A x <= b` equilibrated: `x = cols .* x'` with `A' = R A diag(cols)` of
/// rows of unit norm and `b' = R b` of largest entry 1 (Ruiz's scaling in
/// the max norm, by powers of two so that scaling adds no rounding).
struct Equilibrated {
    a: DMatrix<f64>,
    b: DVector<f64>,
    cols: DVector<f64>,
}

/// Ruiz passes: each halves the log-spread of row and column sizes.
const RUIZ_PASSES: usize = 10;

fn power_of_two(x: f64) -> f64 {
    if x > 0.0 && x.is_finite() {
        2f64.powi(x.log2().round() as i32)
    } else {
        1.0
    }
}

/// Ruiz's scaling of `a` in the max norm by powers of two: `(R a C, R, C)`
/// with rows and columns of largest entry near 1.
fn ruiz(a: &DMatrix<f64>) -> (DMatrix<f64>, DVector<f64>, DVector<f64>) {
    let (m, n) = a.shape();
    let mut e = a.clone();
    let mut rows = DVector::from_element(m, 1.0);
    let mut cols = DVector::from_element(n, 1.0);
    for _ in 0..RUIZ_PASSES {
        for i in 0..m {
            let f = power_of_two(1.0 / e.row(i).amax().sqrt());
            e.row_mut(i).scale_mut(f);
            rows[i] *= f;
        }
        for j in 0..n {
            let f = power_of_two(1.0 / e.column(j).amax().sqrt());
            e.column_mut(j).scale_mut(f);
            cols[j] *= f;
        }
    }
    (e, rows, cols)
}

/// The column factors (powers of two) of Ruiz's scaling of `a`: each
/// variable of `a x <= b` in units where its column is of size 1. Scaling
/// by them is exact, so an LP over `a diag(c)` proves the same claims.
pub(crate) fn column_units(a: &DMatrix<f64>) -> DVector<f64> {
    ruiz(a).2
}

/// The median of the nonzero finite sizes of `values` (0 without one).
fn median_size(values: impl Iterator<Item = f64>) -> f64 {
    let mut sizes: Vec<f64> = values
        .map(f64::abs)
        .filter(|x| x.is_finite() && *x > 0.0)
        .collect();
    if sizes.is_empty() {
        return 0.0;
    }
    sizes.sort_by(f64::total_cmp);
    sizes[sizes.len() / 2]
}

impl Equilibrated {
    fn new(a: &DMatrix<f64>, b: &DVector<f64>) -> Self {
        let m = a.nrows();
        let (mut e, mut rows, mut cols) = ruiz(a);
        for i in 0..m {
            let norm = e.row(i).norm();
            if norm > 0.0 && norm.is_finite() {
                e.row_mut(i).unscale_mut(norm);
                rows[i] /= norm;
            }
        }
        let mut eb = b.component_mul(&rows);
        // Rows of "no bound" (b = 1e300) would set the units of every
        // other row to 1e-300: capped far above the others, a subset of
        // the set (`units::far_rhs_cap`).
        crate::units::cap_far_rhs(eb.as_mut_slice(), 1.0);
        let size = median_size(eb.iter().copied());
        if size > 0.0 {
            eb.unscale_mut(size);
            cols.scale_mut(size);
        }
        Self { a: e, b: eb, cols }
    }

    /// `min c'x` over the set, through the equilibrated LP.
    fn minimize(&self, c: &DVector<f64>, tol: f64) -> LpOutcome {
        match minimize(&c.component_mul(&self.cols), &self.a, &self.b, tol) {
            LpOutcome::Optimal { x, .. } => {
                let x = x.component_mul(&self.cols);
                LpOutcome::Optimal {
                    value: c.dot(&x),
                    x,
                }
            }
            other => other,
        }
    }
}

/// The feasible parameter set of one mpQP, prepared for sampling.
#[derive(Debug, Clone)]
pub struct FeasibleSet<'a> {
    qp: &'a Mpqp,
    tol: Tolerances,
    lifted_a: DMatrix<f64>,
    lifted_b: DVector<f64>,
    /// Column factors of the equilibrated lifted set, parameters only:
    /// random directions are drawn in those units.
    theta_units: DVector<f64>,
    /// `radius_cap` in parameter units.
    cap: f64,
    center: DVector<f64>,
    lower: DVector<f64>,
    upper: DVector<f64>,
}

/// Bounding-box tries before a uniform draw falls back to a ray sample.
const UNIFORM_TRIES: usize = 200;

/// Radius cap of the sampled set, in units of the parameter set's size:
/// an unbounded feasible parameter set is sampled inside this radius
/// around its center.
pub const SAMPLING_RADIUS_CAP: f64 = 1e3;

impl<'a> FeasibleSet<'a> {
    /// `None` when Theta_f is empty. `radius_cap` (in units of Theta's
    /// size, [`SAMPLING_RADIUS_CAP`]) bounds the set where it is unbounded:
    /// the box and rays stop that far from the center.
    pub fn new(qp: &'a Mpqp, radius_cap: f64, tol: &Tolerances) -> Option<Self> {
        let (lifted_a, lifted_b) = qp.lifted_feasible_set();
        let p = qp.p();
        let n = qp.n();
        let cap = radius_cap * crate::units::ParameterUnit::of(qp).size();
        let eq = Equilibrated::new(&lifted_a, &lifted_b);
        // The Chebyshev ball in the equilibrated coordinates, where every
        // direction of (theta, z) has its natural unit; the cap is in the
        // units of the set's own size (b' has median size 1).
        let (ball, _) = chebyshev_ball_scaled(&eq.a, &eq.b, radius_cap, tol.lp_feasibility)?;
        let center = DVector::from_fn(p, |j, _| ball[j] * eq.cols[j]);
        let mut lower = center.clone();
        let mut upper = center.clone();
        for j in 0..p {
            for sign in [1.0, -1.0] {
                let mut c = DVector::zeros(p + n);
                c[j] = sign;
                let bound = match eq.minimize(&c, tol.lp_feasibility) {
                    LpOutcome::Optimal { x, .. } => x[j],
                    LpOutcome::Unbounded => center[j] - sign * cap,
                    LpOutcome::Infeasible => center[j],
                };
                if sign > 0.0 {
                    lower[j] = bound.max(center[j] - cap);
                } else {
                    upper[j] = bound.min(center[j] + cap);
                }
            }
        }
        Some(Self {
            qp,
            tol: *tol,
            theta_units: eq.cols.rows(0, p).into_owned(),
            lifted_a,
            lifted_b,
            cap,
            center,
            lower,
            upper,
        })
    }

    /// The Chebyshev center of the equilibrated lifted set, projected on theta.
    pub fn center(&self) -> &DVector<f64> {
        &self.center
    }

    /// The radius cap in parameter units.
    pub fn radius_cap(&self) -> f64 {
        self.cap
    }

    /// The bounding box of Theta_f (clipped by the radius cap).
    pub fn bounds(&self) -> (&DVector<f64>, &DVector<f64>) {
        (&self.lower, &self.upper)
    }

    /// True when theta is in Theta and QP(theta) is feasible: the rows of
    /// the lifted set without z hold to rounding of their terms, and the
    /// others by an equilibrated LP in z.
    pub fn contains(&self, theta: &DVector<f64>) -> bool {
        let p = self.qp.p();
        let n = self.qp.n();
        let a_theta = self.lifted_a.columns(0, p);
        let a_z = self.lifted_a.columns(p, n);
        let rhs = &self.lifted_b - a_theta * theta;
        let mut keep = Vec::new();
        for i in 0..rhs.len() {
            if a_z.row(i).amax() > 0.0 {
                keep.push(i);
                continue;
            }
            let scale = self.lifted_b[i].abs() + a_theta.row(i).abs().dot(&theta.abs().transpose());
            if rhs[i] < -self.tol.primal_feasibility * scale {
                return false;
            }
        }
        if keep.is_empty() {
            return true;
        }
        let a = DMatrix::from_fn(keep.len(), n, |i, j| a_z[(keep[i], j)]);
        let b = DVector::from_fn(keep.len(), |i, _| rhs[keep[i]]);
        let eq = Equilibrated::new(&a, &b);
        !matches!(
            eq.minimize(&DVector::zeros(n), self.tol.lp_feasibility),
            LpOutcome::Infeasible
        )
    }

    /// The largest t >= 0 with `origin + t direction` in Theta_f, at most
    /// the radius cap; `None` when origin itself is not in it.
    pub fn ray_extent(&self, origin: &DVector<f64>, direction: &DVector<f64>) -> Option<f64> {
        let p = self.qp.p();
        let n = self.qp.n();
        // Variables (t, z): A_theta (origin + t d) + A_z z <= b.
        let a_theta = self.lifted_a.columns(0, p);
        let a_z = self.lifted_a.columns(p, n);
        let mut a = DMatrix::zeros(self.lifted_a.nrows() + 1, 1 + n);
        a.view_mut((0, 0), (self.lifted_a.nrows(), 1))
            .copy_from(&(a_theta * direction));
        a.view_mut((0, 1), (self.lifted_a.nrows(), n))
            .copy_from(&a_z);
        let mut b = DVector::zeros(self.lifted_a.nrows() + 1);
        b.rows_mut(0, self.lifted_a.nrows())
            .copy_from(&(&self.lifted_b - a_theta * origin));
        // t >= 0.
        a[(self.lifted_a.nrows(), 0)] = -1.0;
        let mut c = DVector::zeros(1 + n);
        c[0] = -1.0;
        let cap = self.cap / direction.norm().max(f64::MIN_POSITIVE);
        match Equilibrated::new(&a, &b).minimize(&c, self.tol.lp_feasibility) {
            LpOutcome::Optimal { x, .. } => Some(x[0].clamp(0.0, cap)),
            LpOutcome::Unbounded => Some(cap),
            LpOutcome::Infeasible => None,
        }
    }

    /// How deep Theta_f reaches across facet `row` of `{a theta <= b}`
    /// anywhere on the facet: the largest t in [-cap, cap] (cap the radius
    /// cap) with some theta of the facet and `theta + t u` in Theta_f (u the
    /// row's unit normal), an LP in (theta, z, t) on the equilibrated rows,
    /// taken as 0 when negative (a facet on Theta_f's boundary is then
    /// judged without asking the LP for a point exactly on it). `None` when
    /// the LP finds no such theta.
    pub fn room_across(&self, a: &DMatrix<f64>, b: &DVector<f64>, row: usize) -> Option<f64> {
        self.room_across_by(a, b, row, None)
    }

    /// [`FeasibleSet::room_across`] on the judge's LP module with `backend`
    /// (rows of unit norm in the set's units) instead of the equilibrated
    /// kernel: a second opinion where the kernel finds room of a size near
    /// its tolerance.
    pub fn room_across_with(
        &self,
        a: &DMatrix<f64>,
        b: &DVector<f64>,
        row: usize,
        backend: crate::lp::Backend,
    ) -> Option<f64> {
        self.room_across_by(a, b, row, Some(backend))
    }

    fn room_across_by(
        &self,
        a: &DMatrix<f64>,
        b: &DVector<f64>,
        row: usize,
        backend: Option<crate::lp::Backend>,
    ) -> Option<f64> {
        let (p, n) = (self.qp.p(), self.qp.n());
        let normal = a.row(row).transpose();
        let norm = normal.norm();
        if norm.is_nan() || norm <= 0.0 || a.ncols() != p {
            return None;
        }
        let u = normal / norm;
        let lifted = self.lifted_a.nrows();
        let count = lifted + a.nrows() + 3;
        let mut m = DMatrix::zeros(count, p + n + 1);
        let mut rhs = DVector::zeros(count);
        // (theta + t u, z) in the lifted set.
        m.view_mut((0, 0), (lifted, p + n))
            .copy_from(&self.lifted_a);
        m.view_mut((0, p + n), (lifted, 1))
            .copy_from(&(self.lifted_a.columns(0, p) * &u));
        rhs.rows_mut(0, lifted).copy_from(&self.lifted_b);
        // theta in the polytope, on the facet's hyperplane.
        for k in 0..a.nrows() {
            for j in 0..p {
                m[(lifted + k, j)] = a[(k, j)];
            }
            rhs[lifted + k] = b[k];
        }
        let last = lifted + a.nrows();
        for j in 0..p {
            m[(last, j)] = -a[(row, j)];
        }
        rhs[last] = -b[row];
        // -cap <= t <= cap.
        m[(last + 1, p + n)] = -1.0;
        rhs[last + 1] = self.cap;
        m[(last + 2, p + n)] = 1.0;
        rhs[last + 2] = self.cap;
        let mut c = DVector::zeros(p + n + 1);
        c[p + n] = -1.0;
        if let Some(backend) = backend {
            return match crate::lp::minimize(backend, &c, &m, &rhs) {
                crate::lp::LpOutcome::Optimal(s) => Some(s.x[p + n].clamp(0.0, self.cap)),
                crate::lp::LpOutcome::Unbounded => Some(self.cap),
                _ => None,
            };
        }
        match Equilibrated::new(&m, &rhs).minimize(&c, self.tol.lp_feasibility) {
            LpOutcome::Optimal { x, .. } => Some(x[p + n].clamp(0.0, self.cap)),
            LpOutcome::Unbounded => Some(self.cap),
            LpOutcome::Infeasible => None,
        }
    }

    fn random_direction<R: Rng>(&self, rng: &mut R) -> DVector<f64> {
        loop {
            // In the parameters' own units (the equilibrated columns).
            let d = DVector::from_fn(self.qp.p(), |j, _| {
                standard_normal(rng) * self.theta_units[j]
            });
            let norm = d.norm();
            if norm > 0.0 {
                return d / norm;
            }
        }
    }

    /// A point on a random ray from the center at relative position u.
    fn ray_point<R: Rng>(&self, rng: &mut R, u: f64) -> DVector<f64> {
        let d = self.random_direction(rng);
        let t = self.ray_extent(&self.center, &d).unwrap_or(0.0);
        &self.center + d * (u * t)
    }

    /// A uniform sample of Theta_f (see the module docs for the fallback).
    pub fn uniform<R: Rng>(&self, rng: &mut R) -> (DVector<f64>, SampleKind) {
        for _ in 0..UNIFORM_TRIES {
            let theta = DVector::from_fn(self.qp.p(), |j, _| {
                let (lo, hi) = (self.lower[j], self.upper[j]);
                if hi > lo {
                    rng.random_range(lo..hi)
                } else {
                    lo
                }
            });
            if self.contains(&theta) {
                return (theta, SampleKind::Uniform);
            }
        }
        let u: f64 = rng.random_range(0.0..1.0);
        (self.ray_point(rng, u), SampleKind::Ray)
    }

    /// A sample at relative distance `delta` (in (0, 1)) from the boundary
    /// of Theta_f along a random ray from the center.
    pub fn near_boundary<R: Rng>(&self, rng: &mut R, delta: f64) -> (DVector<f64>, SampleKind) {
        (self.ray_point(rng, 1.0 - delta), SampleKind::NearBoundary)
    }
}

/// A standard normal variate by the Box-Muller transform (rand 0.9 keeps
/// distributions in a separate crate; one function does not justify it).
mod rand_distr_free {
    use rand::Rng;

    pub fn standard_normal<R: Rng>(rng: &mut R) -> f64 {
        let u1: f64 = 1.0 - rng.random_range(0.0..1.0); // in (0, 1]
        let u2: f64 = rng.random_range(0.0..1.0);
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use empc::MpqpData;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    /// z scalar, |z| <= 1, z = theta1 + theta2 (equality), theta in [-3, 3]^2:
    /// Theta_f = { |theta1 + theta2| <= 1 } within the box.
    fn strip() -> Mpqp {
        let data = MpqpData {
            h: DMatrix::identity(1, 1),
            f: DVector::zeros(1),
            f_theta: DMatrix::zeros(1, 2),
            g: DMatrix::from_row_slice(3, 1, &[1.0, -1.0, 1.0]),
            w: DVector::from_vec(vec![1.0, 1.0, 0.0]),
            s_theta: DMatrix::from_row_slice(3, 2, &[0.0, 0.0, 0.0, 0.0, 1.0, 1.0]),
            equalities: vec![2],
            theta_a: DMatrix::from_row_slice(4, 2, &[1.0, 0.0, -1.0, 0.0, 0.0, 1.0, 0.0, -1.0]),
            theta_b: DVector::from_element(4, 3.0),
        };
        Mpqp::new(data, &Tolerances::default()).unwrap()
    }

    #[test]
    fn ray_extent_is_exact() {
        let tol = Tolerances::default();
        let qp = strip();
        let set = FeasibleSet::new(&qp, 1e3, &tol).unwrap();
        let origin = DVector::from_vec(vec![0.0, 0.0]);
        let d = DVector::from_vec(vec![1.0, 0.0]);
        assert!((set.ray_extent(&origin, &d).unwrap() - 1.0).abs() < 1e-9);
        let d = DVector::from_vec(vec![1.0, -1.0]) / 2f64.sqrt();
        // Along theta1 = -theta2 the strip is unbounded; the box stops it at 3 sqrt 2.
        assert!((set.ray_extent(&origin, &d).unwrap() - 3.0 * 2f64.sqrt()).abs() < 1e-9);
        assert!(set
            .ray_extent(&DVector::from_vec(vec![2.0, 2.0]), &d)
            .is_none());
    }

    #[test]
    fn room_across_a_facet_is_the_depth_of_theta_f_beyond_it() {
        let tol = Tolerances::default();
        let qp = strip();
        let set = FeasibleSet::new(&qp, 1e3, &tol).unwrap();
        // The square [0, 0.5]^2: across theta1 <= 0.5, Theta_f reaches to
        // theta1 = 1 at theta2 = 0 (room 0.5); across -theta2 <= 0 to
        // theta2 = -1.5 at theta1 = 0.5; across a facet on theta1 + theta2
        // = 1 (the triangle below it) nowhere.
        let a = DMatrix::from_row_slice(4, 2, &[1.0, 0.0, -1.0, 0.0, 0.0, 1.0, 0.0, -1.0]);
        let b = DVector::from_vec(vec![0.5, 0.0, 0.5, 0.0]);
        assert!((set.room_across(&a, &b, 0).unwrap() - 0.5).abs() < 1e-9);
        let clarabel = crate::lp::Backend::Clarabel;
        let by_clarabel = set.room_across_with(&a, &b, 0, clarabel);
        // An interior point: 0.5000019 (its tolerances in the set's units).
        assert!((by_clarabel.unwrap() - 0.5).abs() < 1e-5, "{by_clarabel:?}");
        assert!((set.room_across(&a, &b, 3).unwrap() - 1.5).abs() < 1e-9);
        let s = 0.5f64.sqrt();
        let triangle = DMatrix::from_row_slice(3, 2, &[s, s, -1.0, 0.0, 0.0, -1.0]);
        let tb = DVector::from_vec(vec![s, 0.0, 0.0]);
        assert!(set.room_across(&triangle, &tb, 0).unwrap() < 1e-9);
        // A facet outside Theta_f (on theta1 + theta2 = 2) has no room.
        let far = DVector::from_vec(vec![2.0 * s, 0.0, 0.0]);
        assert_eq!(set.room_across(&triangle, &far, 0), Some(0.0));
    }

    #[test]
    fn samples_are_feasible_and_seeded() {
        let tol = Tolerances::default();
        let qp = strip();
        let set = FeasibleSet::new(&qp, 1e3, &tol).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let draws: Vec<_> = (0..50).map(|_| set.uniform(&mut rng)).collect();
        assert!(draws.iter().all(|(t, _)| set.contains(t)));
        assert!(draws.iter().all(|(_, k)| *k == SampleKind::Uniform));
        let mut again = ChaCha8Rng::seed_from_u64(7);
        assert_eq!(set.uniform(&mut again).0, draws[0].0);
        for _ in 0..20 {
            let (t, _) = set.near_boundary(&mut rng, 1e-3);
            assert!(set.contains(&t));
            // Within 1e-3 (relative to the ray) of |theta1 + theta2| = 1 or the box.
            let s = (t[0] + t[1]).abs();
            assert!(s > 0.99 || t.amax() > 2.9, "{t}");
        }
    }

    /// The rows |z_j| <= 1e7 of PPOPT's family beside a parameter box of
    /// 193: equilibrated by the largest right-hand side, the box rows' b
    /// became 2e-5 in the LP's units and the kernel's absolute tolerance
    /// let 6 of 200 rays end up to 0.0094 outside Theta (the coverage
    /// check then called such samples holes). In units of the median
    /// right-hand side every ray ends in Theta.
    #[test]
    fn rays_end_inside_theta_beside_far_variable_bounds() {
        let tol = Tolerances::default();
        let size = empc::generators::RandomMpqpSize {
            variables: 8,
            rows: 20,
            parameters: 4,
            seed: 22,
        };
        let (qp, _) = empc::generators::random_mpqp(size).unwrap();
        let set = FeasibleSet::new(&qp, 1e3, &tol).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        for _ in 0..200 {
            let d = set.random_direction(&mut rng);
            let t = set.ray_extent(set.center(), &d).unwrap();
            let end = set.center() + &d * t;
            let over = (qp.theta_a() * &end - qp.theta_b()).max();
            assert!(
                over <= 1e-9 * qp.theta_b().amax(),
                "{over:e} beyond Theta at t = {t}"
            );
        }
    }
}
