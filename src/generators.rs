//! Seeded random mpQP generators, for tests and benchmarks at any size.
//!
//! Two families, each fully determined by its sizes and a `u64` seed
//! (ChaCha8 stream of `rand_chacha`, the same stream on every platform):
//!
//! - [`random_mpqp`]: the family of PPOPT's `problem_generator.generate_mpqp`
//!   (x variables, t parameters, m random rows), drawn in the same order:
//!   `H = R'R + I` with `R` uniform on [0,1)^(n x n); a range value
//!   `round(20 u + 5)`; four density/shift levels `round(8 u + 1) / 10`
//!   (`x_border`, `x_shift`, `t_border`, `t_shift`); `f_i = round((u_i - 1/2) / u)`
//!   (one shared denominator); `range = range value * (lambda_max(H) -
//!   lambda_min(H))`; each random row of G keeps entry j with probability
//!   `1 - x_border` as `floor((u - x_shift) range)` (redrawn until the row is
//!   nonzero), each row of S likewise with `t_border`, `t_shift`;
//!   `w_i = u_i / u` (one shared denominator); then the `2n` rows
//!   `|z_j| <= 1e7`; `F = 0`; `Theta = { |theta_j| <= range }`. The stream is
//!   not numpy's, so a seed gives a problem of the family, not PPOPT's
//!   problem of that seed.
//! - [`random_mpc`]: a random stable LTI system condensed like the shared
//!   `rand4x2-*` files: `A` standard normal (Box-Muller), scaled to spectral
//!   radius 0.95; `B` standard normal (drawn after A); `Q = I`, `R = 0.1 I`,
//!   `P` the solution of the discrete algebraic Riccati equation;
//!   `-1 <= u <= 1`, `-5 <= x <= 5` on x(1..N), theta = x(0) in [-5, 5]^nx.

use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::error::ProblemError;
use crate::mpc::{Constraints, Cost, MpcSpec, ParameterBox, StateConstraints, System};
use crate::mpqp::{Mpqp, MpqpData};
use crate::tolerances::Tolerances;

/// Sizes and seed of a PPOPT-family problem.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RandomMpqpSize {
    /// Decision variables n (PPOPT's x).
    pub variables: usize,
    /// Random constraint rows (PPOPT's m); the `2n` bound rows come on top.
    pub rows: usize,
    /// Parameters p (PPOPT's t).
    pub parameters: usize,
    pub seed: u64,
}

/// What [`random_mpqp`] drew besides the matrices, for the file's `meta`.
#[derive(Debug, Clone, PartialEq)]
pub struct RandomMpqpDraw {
    pub range: f64,
    pub range_value: f64,
    pub x_border: f64,
    pub x_shift: f64,
    pub t_border: f64,
    pub t_shift: f64,
}

/// The bound of the `2n` rows `|z_j| <= BOUND_ROW` that PPOPT appends.
pub const PPOPT_BOUND_ROW: f64 = 1e7;

/// The ChaCha8 stream of a seed.
fn stream(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// PPOPT's density/shift levels: `round(8 u + 1) / 10`, one of 0.1 .. 0.9.
fn level(rng: &mut ChaCha8Rng) -> f64 {
    (8.0 * rng.random::<f64>() + 1.0).round() / 10.0
}

/// One sparse integer row: entry j kept when a uniform draw reaches `border`,
/// then `floor((u - shift) range)`. The mask is drawn first, then the values.
fn sparse_row(rng: &mut ChaCha8Rng, len: usize, border: f64, shift: f64, range: f64) -> Vec<f64> {
    let mask: Vec<bool> = (0..len).map(|_| rng.random::<f64>() >= border).collect();
    mask.iter()
        .map(|&keep| {
            if keep {
                ((rng.random::<f64>() - shift) * range).floor()
            } else {
                0.0
            }
        })
        .collect()
}

/// A problem of PPOPT's `generate_mpqp` family (module docs), validated.
pub fn random_mpqp(size: RandomMpqpSize) -> Result<(Mpqp, RandomMpqpDraw), ProblemError> {
    let RandomMpqpSize {
        variables: n,
        rows: m,
        parameters: p,
        seed,
    } = size;
    if n == 0 {
        return Err(ProblemError::invalid("variables", "must be at least 1"));
    }
    if p == 0 {
        return Err(ProblemError::invalid("parameters", "must be at least 1"));
    }
    let mut rng = stream(seed);
    let r = DMatrix::from_fn(n, n, |_, _| rng.random::<f64>());
    let h = r.transpose() * &r + DMatrix::identity(n, n);
    let range_value = (20.0 * rng.random::<f64>() + 5.0).round();
    let x_border = level(&mut rng);
    let x_shift = level(&mut rng);
    let t_border = level(&mut rng);
    let t_shift = level(&mut rng);
    let numerators: Vec<f64> = (0..n).map(|_| rng.random::<f64>()).collect();
    let denominator = rng.random::<f64>();
    let f = DVector::from_iterator(
        n,
        numerators.iter().map(|u| ((u - 0.5) / denominator).round()),
    );
    let eig = h.clone().symmetric_eigenvalues();
    let range = range_value * (eig.max() - eig.min());

    let mut g = DMatrix::zeros(m + 2 * n, n);
    let mut s = DMatrix::zeros(m + 2 * n, p);
    for i in 0..m {
        // PPOPT redraws a row of G until it is nonzero; with range < 1 (H
        // close to a multiple of I) every entry floors to 0 or -1, so a
        // nonzero row still comes after a few draws.
        let row = loop {
            let row = sparse_row(&mut rng, n, x_border, x_shift, range);
            if row.iter().any(|&v| v != 0.0) {
                break row;
            }
        };
        for (j, v) in row.into_iter().enumerate() {
            g[(i, j)] = v;
        }
        for (j, v) in sparse_row(&mut rng, p, t_border, t_shift, range)
            .into_iter()
            .enumerate()
        {
            s[(i, j)] = v;
        }
    }
    for j in 0..n {
        g[(m + j, j)] = 1.0;
        g[(m + n + j, j)] = -1.0;
    }
    let w_numerators: Vec<f64> = (0..m).map(|_| rng.random::<f64>()).collect();
    let w_denominator = rng.random::<f64>();
    let w = DVector::from_iterator(
        m + 2 * n,
        w_numerators
            .iter()
            .map(|u| u / w_denominator)
            .chain(std::iter::repeat_n(PPOPT_BOUND_ROW, 2 * n)),
    );
    let mut theta_a = DMatrix::zeros(2 * p, p);
    for j in 0..p {
        theta_a[(j, j)] = 1.0;
        theta_a[(p + j, j)] = -1.0;
    }
    let data = MpqpData {
        h,
        f,
        f_theta: DMatrix::zeros(n, p),
        g,
        w,
        s_theta: s,
        equalities: Vec::new(),
        theta_a,
        theta_b: DVector::from_element(2 * p, range),
    };
    let qp = Mpqp::new(data, &Tolerances::default())?;
    Ok((
        qp,
        RandomMpqpDraw {
            range,
            range_value,
            x_border,
            x_shift,
            t_border,
            t_shift,
        },
    ))
}

/// The raw data of a problem with a large dense H, for validation benchmarks
/// (`empc bench validate`): `H = R'R / n + I` with `R` standard normal (a
/// Marchenko-Pastur spectrum in [1, 5], so cond(H) is about 5 at any n), `f`
/// and `F` standard normal, `rows` standard normal rows of `G` and `S` with
/// `w = 1`, `Theta = [-1, 1]^p`. Not validated: the benchmark times that.
pub fn random_dense_data(size: RandomMpqpSize) -> MpqpData {
    let RandomMpqpSize {
        variables: n,
        rows: m,
        parameters: p,
        seed,
    } = size;
    let mut rng = stream(seed);
    let mut normal = move || {
        // Box-Muller: two uniforms, one normal (the second is not kept).
        let (u, v): (f64, f64) = (rng.random(), rng.random());
        (-2.0 * (1.0 - u).ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    };
    let r = DMatrix::from_fn(n, n, |_, _| normal());
    let mut h = r.transpose() * &r / n.max(1) as f64 + DMatrix::identity(n, n);
    // Exactly symmetric: the product's two triangles differ by round-off.
    for i in 0..n {
        for j in 0..i {
            h[(i, j)] = h[(j, i)];
        }
    }
    let mut theta_a = DMatrix::zeros(2 * p, p);
    for j in 0..p {
        theta_a[(j, j)] = 1.0;
        theta_a[(p + j, j)] = -1.0;
    }
    MpqpData {
        h,
        f: DVector::from_fn(n, |_, _| normal()),
        f_theta: DMatrix::from_fn(n, p, |_, _| normal()),
        g: DMatrix::from_fn(m, n, |_, _| normal()),
        w: DVector::from_element(m, 1.0),
        s_theta: DMatrix::from_fn(m, p, |_, _| normal()),
        equalities: Vec::new(),
        theta_a,
        theta_b: DVector::from_element(2 * p, 1.0),
    }
}

/// Sizes and seed of a random stable MPC problem.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RandomMpcSize {
    pub states: usize,
    pub inputs: usize,
    pub horizon: usize,
    pub seed: u64,
}

/// The drawn system of [`random_mpc`], for the file's `meta`.
#[derive(Debug, Clone, PartialEq)]
pub struct RandomMpcDraw {
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub terminal_p: DMatrix<f64>,
}

/// Spectral radius of the drawn A.
pub const MPC_SPECTRAL_RADIUS: f64 = 0.95;
/// Input bound: `|u_i| <= MPC_INPUT_BOUND`.
pub const MPC_INPUT_BOUND: f64 = 1.0;
/// State bound on x(1..N) and the parameter box: `|x_i| <= MPC_STATE_BOUND`.
pub const MPC_STATE_BOUND: f64 = 5.0;
/// Input weight: `R = MPC_INPUT_WEIGHT I` (Q = I).
pub const MPC_INPUT_WEIGHT: f64 = 0.1;
/// Riccati iteration: stop when the change is below this share of |P|.
const RICCATI_RELATIVE_CHANGE: f64 = 1e-13;
/// Riccati iteration budget (A is stable, so the iteration converges
/// linearly with rate rho(A)^2 at worst: 0.95^2 needs ~600 steps for 1e-13).
const RICCATI_MAX_ITERATIONS: usize = 100_000;

/// A standard normal draw (Box-Muller on two uniforms of the stream).
fn standard_normal(rng: &mut ChaCha8Rng) -> f64 {
    // 1 - u lies in (0, 1], so its logarithm is finite.
    let u1 = 1.0 - rng.random::<f64>();
    let u2 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// The stabilizing solution of `P = Q + A'PA - A'PB (R + B'PB)^-1 B'PA`, by
/// fixed-point iteration from P = Q (converges for a stable A).
pub fn discrete_riccati(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<DMatrix<f64>, ProblemError> {
    let mut p = q.clone();
    for _ in 0..RICCATI_MAX_ITERATIONS {
        let bt_p = b.transpose() * &p;
        let gain_lhs = r + &bt_p * b;
        let chol = gain_lhs.cholesky().ok_or_else(|| {
            ProblemError::invalid(
                "R",
                "R + B'PB is not positive definite in the Riccati iteration",
            )
        })?;
        let gain = chol.solve(&(&bt_p * a));
        let at_p = a.transpose() * &p;
        let mut next = q + &at_p * a - (&at_p * b) * gain;
        next = (&next + next.transpose()) * 0.5;
        let change = (&next - &p).norm();
        let scale = next.norm();
        p = next;
        if change <= RICCATI_RELATIVE_CHANGE * scale {
            return Ok(p);
        }
    }
    Err(ProblemError::invalid(
        "A",
        "the Riccati iteration did not converge (is (A, B) stabilizable?)",
    ))
}

fn scaled_identity(n: usize, v: f64) -> Vec<Vec<f64>> {
    (0..n)
        .map(|i| (0..n).map(|j| if i == j { v } else { 0.0 }).collect())
        .collect()
}

fn rows_of(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| m.row(i).iter().copied().collect())
        .collect()
}

/// A random stable MPC problem (module docs) as a spec; condense it with
/// [`crate::mpc::condense`].
pub fn random_mpc(size: RandomMpcSize) -> Result<(MpcSpec, RandomMpcDraw), ProblemError> {
    let RandomMpcSize {
        states: nx,
        inputs: nu,
        horizon,
        seed,
    } = size;
    if nx == 0 {
        return Err(ProblemError::invalid("states", "must be at least 1"));
    }
    if nu == 0 {
        return Err(ProblemError::invalid("inputs", "must be at least 1"));
    }
    if horizon == 0 {
        return Err(ProblemError::invalid("horizon", "must be at least 1"));
    }
    let mut rng = stream(seed);
    let a = DMatrix::from_fn(nx, nx, |_, _| standard_normal(&mut rng));
    let rho = a
        .complex_eigenvalues()
        .iter()
        .map(|l| l.norm())
        .fold(0.0, f64::max);
    if rho <= 0.0 || !rho.is_finite() {
        return Err(ProblemError::invalid(
            "seed",
            format!("the drawn A has spectral radius {rho:e}; try another seed"),
        ));
    }
    let a = a * (MPC_SPECTRAL_RADIUS / rho);
    let b = DMatrix::from_fn(nx, nu, |_, _| standard_normal(&mut rng));
    let q = DMatrix::identity(nx, nx);
    let r = DMatrix::identity(nu, nu) * MPC_INPUT_WEIGHT;
    let terminal_p = discrete_riccati(&a, &b, &q, &r)?;
    let spec = MpcSpec {
        name: format!("rand{nx}x{nu}-s{seed}-N{horizon}"),
        horizon,
        system: System {
            a: rows_of(&a),
            b: rows_of(&b),
            e: None,
        },
        cost: Cost {
            q: scaled_identity(nx, 1.0),
            r: scaled_identity(nu, MPC_INPUT_WEIGHT),
            p: Some(rows_of(&terminal_p)),
            x_ref: None,
            u_ref: None,
        },
        inputs: Constraints {
            lower: Some(vec![-MPC_INPUT_BOUND; nu]),
            upper: Some(vec![MPC_INPUT_BOUND; nu]),
            rows: Vec::new(),
        },
        states: StateConstraints {
            lower: Some(vec![-MPC_STATE_BOUND; nx]),
            upper: Some(vec![MPC_STATE_BOUND; nx]),
            ..StateConstraints::default()
        },
        parameters: ParameterBox {
            lower: vec![-MPC_STATE_BOUND; nx],
            upper: vec![MPC_STATE_BOUND; nx],
        },
        names: None,
    };
    Ok((spec, RandomMpcDraw { a, b, terminal_p }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mpc::condense;

    fn size(seed: u64) -> RandomMpqpSize {
        RandomMpqpSize {
            variables: 6,
            rows: 15,
            parameters: 3,
            seed,
        }
    }

    #[test]
    fn random_mpqp_is_deterministic_and_of_the_family() {
        let (a, draw) = random_mpqp(size(7)).unwrap();
        let (b, _) = random_mpqp(size(7)).unwrap();
        assert_eq!(a, b);
        let (c, _) = random_mpqp(size(8)).unwrap();
        assert_ne!(a, c);
        assert_eq!((a.n(), a.m(), a.p()), (6, 15 + 12, 3));
        // Integer rows, nonzero, then the 2n bound rows.
        for i in 0..15 {
            assert!(a.g().row(i).iter().all(|v| v.fract() == 0.0));
            assert!(a.g().row(i).iter().any(|&v| v != 0.0));
        }
        assert_eq!(a.w()[15], PPOPT_BOUND_ROW);
        assert_eq!(a.g()[(15 + 6, 0)], -1.0);
        assert!(a.theta_b().iter().all(|&v| v == draw.range));
        assert!((0.1..=0.9).contains(&draw.x_border));
        assert!((5.0..=25.0).contains(&draw.range_value));
    }

    #[test]
    fn random_mpqp_rejects_empty_sizes_by_name() {
        let mut s = size(1);
        s.variables = 0;
        let err = random_mpqp(s).unwrap_err();
        assert!(err.to_string().contains("variables"), "{err}");
        let mut s = size(1);
        s.parameters = 0;
        assert!(random_mpqp(s)
            .unwrap_err()
            .to_string()
            .contains("parameters"));
    }

    #[test]
    fn random_mpc_is_stable_and_riccati_holds() {
        let s = RandomMpcSize {
            states: 4,
            inputs: 2,
            horizon: 2,
            seed: 4,
        };
        let (spec, draw) = random_mpc(s).unwrap();
        let (again, _) = random_mpc(s).unwrap();
        assert_eq!(spec, again);
        let rho = draw
            .a
            .complex_eigenvalues()
            .iter()
            .map(|l| l.norm())
            .fold(0.0, f64::max);
        assert!((rho - MPC_SPECTRAL_RADIUS).abs() < 1e-9, "rho = {rho}");
        let (a, b, p) = (&draw.a, &draw.b, &draw.terminal_p);
        let r = DMatrix::identity(2, 2) * MPC_INPUT_WEIGHT;
        let gain = (&r + b.transpose() * p * b).try_inverse().unwrap() * (b.transpose() * p * a);
        let residual =
            DMatrix::identity(4, 4) + a.transpose() * p * a - a.transpose() * p * b * gain - p;
        assert!(residual.norm() < 1e-9 * p.norm(), "{residual}");
        let qp = condense(&spec).unwrap();
        // Per step 2 nu input rows, per predicted step 2 nx state rows.
        assert_eq!((qp.n(), qp.m(), qp.p()), (4, 2 * (4 + 8), 4));
    }
}
