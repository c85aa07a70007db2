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
//! Every generator takes an explicit seeded RNG, so runs repeat exactly.

use empc::lp::{minimize, LpOutcome};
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

/// The feasible parameter set of one mpQP, prepared for sampling.
#[derive(Debug, Clone)]
pub struct FeasibleSet<'a> {
    qp: &'a Mpqp,
    tol: Tolerances,
    lifted_a: DMatrix<f64>,
    lifted_b: DVector<f64>,
    center: DVector<f64>,
    lower: DVector<f64>,
    upper: DVector<f64>,
}

/// Bounding-box tries before a uniform draw falls back to a ray sample.
const UNIFORM_TRIES: usize = 200;

/// Radius cap of the sampled set: an unbounded feasible parameter set is
/// sampled inside a ball of this radius (parameter units) around its center.
pub const SAMPLING_RADIUS_CAP: f64 = 1e3;

impl<'a> FeasibleSet<'a> {
    /// `None` when Theta_f is empty. `radius_cap` bounds the set where it is
    /// unbounded (boxes and rays are clipped to `|theta - c|_inf <= cap`).
    pub fn new(qp: &'a Mpqp, radius_cap: f64, tol: &Tolerances) -> Option<Self> {
        let summary = qp.feasible_parameter_summary(radius_cap, tol)?;
        let center = DVector::from_vec(summary.center);
        let (a, b) = qp.lifted_feasible_set();
        let p = qp.p();
        let n = qp.n();
        // Clip to a box around the center so that every LP is bounded.
        let mut rows: Vec<Vec<f64>> = (0..a.nrows())
            .map(|i| a.row(i).iter().copied().collect())
            .collect();
        let mut rhs: Vec<f64> = b.iter().copied().collect();
        for j in 0..p {
            let mut up = vec![0.0; p + n];
            up[j] = 1.0;
            rows.push(up);
            rhs.push(center[j] + radius_cap);
            let mut down = vec![0.0; p + n];
            down[j] = -1.0;
            rows.push(down);
            rhs.push(radius_cap - center[j]);
        }
        let lifted_a = DMatrix::from_fn(rows.len(), p + n, |i, j| rows[i][j]);
        let lifted_b = DVector::from_vec(rhs);
        let mut lower = center.clone();
        let mut upper = center.clone();
        for j in 0..p {
            for sign in [1.0, -1.0] {
                let mut c = DVector::zeros(p + n);
                c[j] = sign;
                if let LpOutcome::Optimal { x, .. } =
                    minimize(&c, &lifted_a, &lifted_b, tol.lp_feasibility)
                {
                    if sign > 0.0 {
                        lower[j] = x[j];
                    } else {
                        upper[j] = x[j];
                    }
                }
            }
        }
        Some(Self {
            qp,
            tol: *tol,
            lifted_a,
            lifted_b,
            center,
            lower,
            upper,
        })
    }

    /// The Chebyshev center of the lifted set, projected on theta.
    pub fn center(&self) -> &DVector<f64> {
        &self.center
    }

    /// The bounding box of Theta_f (clipped by the radius cap).
    pub fn bounds(&self) -> (&DVector<f64>, &DVector<f64>) {
        (&self.lower, &self.upper)
    }

    /// True when theta is in Theta and QP(theta) is feasible.
    pub fn contains(&self, theta: &DVector<f64>) -> bool {
        self.qp.in_parameter_set(theta, &self.tol) && self.qp.is_qp_feasible(theta, &self.tol)
    }

    /// The largest t >= 0 with `origin + t direction` in Theta_f (clipped
    /// box included); `None` when origin itself is not in it.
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
        match minimize(&c, &a, &b, self.tol.lp_feasibility) {
            LpOutcome::Optimal { x, .. } => Some(x[0].max(0.0)),
            LpOutcome::Infeasible | LpOutcome::Unbounded => None,
        }
    }

    fn random_direction<R: Rng>(&self, rng: &mut R) -> DVector<f64> {
        loop {
            let d = DVector::from_fn(self.qp.p(), |_, _| standard_normal(rng));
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
}
