//! proptest strategies of mpQPs, for authors of QP and mpQP solvers who
//! test against the judge.
//!
//! - [`random_mpqp`]: PPOPT's `generate_mpqp` family (Kenefake et al.):
//!   `H = M M' + n I` with M standard normal, G and S standard normal, f
//!   and F normal, `w_i = 1 + |S_i|_1 theta_max + u_i` so that z = 0 is
//!   feasible at every theta of the box `|theta|_inf <= theta_max`
//!   (Theta_f is then the whole box, nonempty by construction).
//! - [`degenerate_mpqp`]: a random mpQP with two kinds of degeneracy added:
//!   a row repeated with a positive multiple (linearly dependent active
//!   rows, LICQ fails where it binds) and a row through the same vertex as
//!   two others (a primal-degenerate vertex, weakly active rows).
//! - [`scaled_mpqp`]: a random mpQP and a badly scaled copy of it
//!   ([`ScaledCopy`]): rows multiplied by `10^k`, variables by `10^l`,
//!   parameters by `10^j`, with the maps back, for scale-invariance
//!   properties (a solver must give the same z, multipliers and objective).
//!
//! Every problem is built from a `u64` seed through ChaCha8, so a failure
//! that proptest shrinks and persists is replayed exactly.

use empc::kkt::AffineLaw;
use empc::{Mpqp, MpqpData, MpqpFile, Tolerances};
use empc_regions::{CriticalRegion, Partition, Polytope};
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::sampling::standard_normal;

/// Sizes of a random mpQP.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Sizes {
    /// Variables n.
    pub variables: usize,
    /// Rows m of G.
    pub rows: usize,
    /// Parameters p.
    pub parameters: usize,
}

/// Half-width of the parameter box of the generated problems.
pub const THETA_MAX: f64 = 1.0;

fn normal_matrix(rng: &mut ChaCha8Rng, rows: usize, cols: usize) -> DMatrix<f64> {
    let mut m = DMatrix::zeros(rows, cols);
    for i in 0..rows {
        for j in 0..cols {
            m[(i, j)] = standard_normal(rng);
        }
    }
    m
}

/// The box `|theta|_inf <= half` as `theta_A theta <= theta_b`.
fn parameter_box(p: usize, half: f64) -> (DMatrix<f64>, DVector<f64>) {
    let mut a = DMatrix::zeros(2 * p, p);
    for j in 0..p {
        a[(2 * j, j)] = 1.0;
        a[(2 * j + 1, j)] = -1.0;
    }
    (a, DVector::from_element(2 * p, half))
}

/// The data of a random mpQP (module docs) from a seed.
pub fn random_data(sizes: Sizes, seed: u64) -> MpqpData {
    let Sizes {
        variables: n,
        rows: m,
        parameters: p,
    } = sizes;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let root = normal_matrix(&mut rng, n, n);
    let h = &root * root.transpose() + DMatrix::identity(n, n) * n as f64;
    let h = (&h + h.transpose()) * 0.5;
    let f = normal_matrix(&mut rng, n, 1).column(0).into_owned();
    let f_theta = normal_matrix(&mut rng, n, p);
    let g = normal_matrix(&mut rng, m, n);
    let s_theta = normal_matrix(&mut rng, m, p);
    let w = DVector::from_fn(m, |i, _| {
        1.0 + s_theta.row(i).abs().sum() * THETA_MAX + rng.random_range(0.0..1.0)
    });
    let (theta_a, theta_b) = parameter_box(p, THETA_MAX);
    MpqpData {
        h,
        f,
        f_theta,
        g,
        w,
        s_theta,
        equalities: vec![],
        theta_a,
        theta_b,
    }
}

/// Adds the two degeneracies of [`degenerate_mpqp`] to `data` (needs at
/// least two rows): row 0 repeated twice as large (same half-space), and a
/// row through the vertex where rows 0 and 1 meet at theta = 0.
pub fn make_degenerate(data: &mut MpqpData, seed: u64) {
    let (m, n) = data.g.shape();
    if m < 2 || n < 2 {
        return;
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x00de_c0de);
    let repeated = data.g.row(0) * 2.0;
    let repeated_rhs = data.w[0] * 2.0;
    let repeated_s = data.s_theta.row(0) * 2.0;
    // A vertex of rows 0 and 1 at theta = 0: the least-norm z with
    // g_0 z = w_0, g_1 z = w_1; the new row is a positive combination of
    // rows 0 and 1 plus noise orthogonal to neither, through that z.
    let g01 = data.g.rows(0, 2).into_owned();
    let w01 = data.w.rows(0, 2).into_owned();
    let Some(z) = (&g01 * g01.transpose())
        .try_inverse()
        .map(|inv| g01.transpose() * inv * &w01)
    else {
        return;
    };
    let (a, b) = (rng.random_range(0.2..1.0), rng.random_range(0.2..1.0));
    let through = data.g.row(0) * a + data.g.row(1) * b;
    let through_rhs = (&through * &z)[0];
    let through_s = data.s_theta.row(0) * a + data.s_theta.row(1) * b;
    let mut g = data.g.clone().insert_rows(m, 2, 0.0);
    g.set_row(m, &repeated);
    g.set_row(m + 1, &through);
    let mut s = data.s_theta.clone().insert_rows(m, 2, 0.0);
    s.set_row(m, &repeated_s);
    s.set_row(m + 1, &through_s);
    let mut w = data.w.clone().insert_rows(m, 2, 0.0);
    w[m] = repeated_rhs;
    w[m + 1] = through_rhs;
    data.g = g;
    data.s_theta = s;
    data.w = w;
}

/// A badly scaled copy of an mpQP: with `z = V z'`, `theta = P theta'` and
/// row i multiplied by `r_i`, `H' = V H V`, `f' = V f`, `F' = V F P`,
/// `G' = R G V`, `w' = R w`, `S' = R S P`, `theta_A' = theta_A P`. The
/// optimum maps back as `z = V z'`, `lambda_i = r_i lambda'_i`, the same
/// objective.
#[derive(Debug, Clone)]
pub struct ScaledCopy {
    pub original: Mpqp,
    pub scaled: Mpqp,
    /// r (one per row of G).
    pub row_factors: DVector<f64>,
    /// The diagonal of V.
    pub variable_factors: DVector<f64>,
    /// The diagonal of P.
    pub parameter_factors: DVector<f64>,
}

impl ScaledCopy {
    /// Scales `original` (errors when the scaled data fail validation,
    /// e.g. H no longer numerically positive definite).
    pub fn new(
        original: &Mpqp,
        row_factors: DVector<f64>,
        variable_factors: DVector<f64>,
        parameter_factors: DVector<f64>,
    ) -> Result<Self, empc::ProblemError> {
        let d = original.data();
        let (v, r, p) = (&variable_factors, &row_factors, &parameter_factors);
        let data = MpqpData {
            h: DMatrix::from_fn(d.h.nrows(), d.h.ncols(), |i, j| v[i] * d.h[(i, j)] * v[j]),
            f: DVector::from_fn(d.f.len(), |i, _| v[i] * d.f[i]),
            f_theta: DMatrix::from_fn(d.f_theta.nrows(), d.f_theta.ncols(), |i, j| {
                v[i] * d.f_theta[(i, j)] * p[j]
            }),
            g: DMatrix::from_fn(d.g.nrows(), d.g.ncols(), |i, j| r[i] * d.g[(i, j)] * v[j]),
            w: DVector::from_fn(d.w.len(), |i, _| r[i] * d.w[i]),
            s_theta: DMatrix::from_fn(d.s_theta.nrows(), d.s_theta.ncols(), |i, j| {
                r[i] * d.s_theta[(i, j)] * p[j]
            }),
            equalities: d.equalities.clone(),
            theta_a: DMatrix::from_fn(d.theta_a.nrows(), d.theta_a.ncols(), |i, j| {
                d.theta_a[(i, j)] * p[j]
            }),
            theta_b: d.theta_b.clone(),
        };
        // Validation tolerances are relative to max(1, |H|): a Hessian
        // scaled down by 1e-6 keeps its definiteness but not that margin.
        let tol = Tolerances {
            definiteness: f64::EPSILON,
            ..Tolerances::default()
        };
        Ok(Self {
            original: original.clone(),
            scaled: Mpqp::new(data, &tol)?,
            row_factors,
            variable_factors,
            parameter_factors,
        })
    }

    /// Alternating factors: rows `row_factor, 1/row_factor, ..`, variables
    /// `variable_factor, 1/variable_factor, ..`, parameters likewise.
    pub fn alternating(
        original: &Mpqp,
        row_factor: f64,
        variable_factor: f64,
        parameter_factor: f64,
    ) -> Result<Self, empc::ProblemError> {
        let alt =
            |len: usize, x: f64| DVector::from_fn(len, |i, _| if i % 2 == 0 { x } else { 1.0 / x });
        Self::new(
            original,
            alt(original.m(), row_factor),
            alt(original.n(), variable_factor),
            alt(original.p(), parameter_factor),
        )
    }

    /// The partition of the scaled problem that corresponds exactly to a
    /// partition of the original: polytopes `A P theta' <= b`, laws
    /// `z' = V^-1 (K P theta' + k)`, `lambda'_A = R_A^-1 (L P theta' + l)`,
    /// centers `P^-1 c`, and as radius the original one times
    /// `min_j 1/p_j` (the image of the ball contains that ball). Ids,
    /// active sets, row origins and neighbours do not change.
    pub fn partition(&self, original: &Partition) -> Partition {
        let (v, r, p) = (
            &self.variable_factors,
            &self.row_factors,
            &self.parameter_factors,
        );
        let shrink = p.iter().fold(f64::INFINITY, |a, &x| a.min(1.0 / x));
        let regions = original
            .regions
            .iter()
            .map(|region| {
                let poly = &region.polytope;
                let a =
                    DMatrix::from_fn(poly.a.nrows(), poly.a.ncols(), |i, j| poly.a[(i, j)] * p[j]);
                let law = &region.law;
                let rows = region.active_set.rows();
                let law = AffineLaw {
                    gain: DMatrix::from_fn(law.gain.nrows(), law.gain.ncols(), |i, j| {
                        law.gain[(i, j)] * p[j] / v[i]
                    }),
                    offset: DVector::from_fn(law.offset.len(), |i, _| law.offset[i] / v[i]),
                    dual_gain: DMatrix::from_fn(
                        law.dual_gain.nrows(),
                        law.dual_gain.ncols(),
                        |i, j| law.dual_gain[(i, j)] * p[j] / r[rows[i]],
                    ),
                    dual_offset: DVector::from_fn(law.dual_offset.len(), |i, _| {
                        law.dual_offset[i] / r[rows[i]]
                    }),
                };
                CriticalRegion {
                    polytope: Polytope {
                        a,
                        b: poly.b.clone(),
                        origins: poly.origins.clone(),
                    },
                    law,
                    chebyshev_center: region.chebyshev_center.component_div(p),
                    chebyshev_radius: region.chebyshev_radius * shrink,
                    ..region.clone()
                }
            })
            .collect();
        Partition {
            problem: MpqpFile::new(
                format!("{} (scaled)", original.problem.name),
                original.problem.description.clone(),
                self.scaled.clone(),
            ),
            regions,
            stats: original.stats.clone(),
            incomplete: original.incomplete.clone(),
            // The tree's hyperplanes live in the original parameters; a
            // scaled copy builds its own when asked.
            tree: None,
        }
    }

    /// theta' of the scaled problem for theta of the original.
    pub fn scaled_theta(&self, theta: &DVector<f64>) -> DVector<f64> {
        theta.component_div(&self.parameter_factors)
    }

    /// z of the original problem for z' of the scaled one.
    pub fn original_z(&self, z_scaled: &DVector<f64>) -> DVector<f64> {
        z_scaled.component_mul(&self.variable_factors)
    }

    /// Multipliers (one per row of G) of the original for those of the
    /// scaled problem.
    pub fn original_lambda(&self, lambda_scaled: &DVector<f64>) -> DVector<f64> {
        lambda_scaled.component_mul(&self.row_factors)
    }
}

fn sizes(
    max_variables: usize,
    max_rows: usize,
    max_parameters: usize,
) -> impl Strategy<Value = Sizes> {
    (
        1..=max_variables.max(1),
        1..=max_rows.max(1),
        1..=max_parameters.max(1),
    )
        .prop_map(|(variables, rows, parameters)| Sizes {
            variables,
            rows,
            parameters,
        })
}

/// Random mpQPs with up to the given sizes (module docs).
pub fn random_mpqp(
    max_variables: usize,
    max_rows: usize,
    max_parameters: usize,
) -> impl Strategy<Value = Mpqp> {
    (sizes(max_variables, max_rows, max_parameters), any::<u64>())
        .prop_filter_map("random data failed validation", |(s, seed)| {
            Mpqp::new(random_data(s, seed), &Tolerances::default()).ok()
        })
}

/// Random mpQPs with a repeated row and a primal-degenerate vertex
/// (module docs); at least 2 variables and 2 rows before the additions.
pub fn degenerate_mpqp(
    max_variables: usize,
    max_rows: usize,
    max_parameters: usize,
) -> impl Strategy<Value = Mpqp> {
    (
        sizes(max_variables.max(2), max_rows.max(2), max_parameters),
        any::<u64>(),
    )
        .prop_filter_map("degenerate data failed validation", |(s, seed)| {
            let s = Sizes {
                variables: s.variables.max(2),
                rows: s.rows.max(2),
                ..s
            };
            let mut data = random_data(s, seed);
            make_degenerate(&mut data, seed);
            Mpqp::new(data, &Tolerances::default()).ok()
        })
}

/// A random mpQP and a copy scaled by powers of ten: rows by up to
/// `10^±max_row_exponent`, variables by up to `10^±max_variable_exponent`,
/// parameters by up to `10^±max_parameter_exponent` (module docs).
pub fn scaled_mpqp(
    max_variables: usize,
    max_rows: usize,
    max_parameters: usize,
    max_row_exponent: i32,
    max_variable_exponent: i32,
    max_parameter_exponent: i32,
) -> impl Strategy<Value = ScaledCopy> {
    (
        random_mpqp(max_variables, max_rows, max_parameters),
        any::<u64>(),
    )
        .prop_filter_map("scaled copy failed validation", move |(qp, seed)| {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let mut powers = |len: usize, e: i32| {
                DVector::from_fn(len, |_, _| 10f64.powi(rng.random_range(-e..=e)))
            };
            let r = powers(qp.m(), max_row_exponent);
            let v = powers(qp.n(), max_variable_exponent);
            let p = powers(qp.p(), max_parameter_exponent);
            ScaledCopy::new(&qp, r, v, p).ok()
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kkt::{affine_law, HessianFactor};
    use empc::ActiveSet;
    use proptest::test_runner::{Config, TestRunner};

    #[test]
    fn random_problems_are_valid_and_feasible_at_zero() {
        let mut runner = TestRunner::new(Config {
            cases: 24,
            rng_algorithm: proptest::test_runner::RngAlgorithm::ChaCha,
            ..Config::default()
        });
        runner
            .run(&random_mpqp(5, 8, 3), |qp| {
                // z = 0 is feasible at every vertex of the parameter box.
                for corner in 0..(1usize << qp.p()) {
                    let theta = DVector::from_fn(qp.p(), |j, _| {
                        if corner >> j & 1 == 1 {
                            THETA_MAX
                        } else {
                            -THETA_MAX
                        }
                    });
                    let b = qp.w() + qp.s_theta() * &theta;
                    prop_assert!(b.iter().all(|&x| x > 0.0));
                }
                Ok(())
            })
            .unwrap();
    }

    #[test]
    fn degenerate_problems_have_a_dependent_pair_and_a_shared_vertex() {
        let tol = Tolerances::default();
        let mut data = random_data(
            Sizes {
                variables: 3,
                rows: 4,
                parameters: 2,
            },
            7,
        );
        make_degenerate(&mut data, 7);
        let qp = Mpqp::new(data, &tol).unwrap();
        assert_eq!(qp.m(), 6);
        let hf = HessianFactor::new(&qp);
        // Row 4 repeats row 0: together they have no law.
        assert!(affine_law(&qp, &hf, &ActiveSet::from_rows([0, 4]), &tol).is_err());
        // Rows 0, 1 and 5 meet in one point at theta = 0.
        let law = affine_law(&qp, &hf, &ActiveSet::from_rows([0, 1]), &tol).unwrap();
        let g01 = qp.g().rows(0, 2).into_owned();
        let z =
            g01.transpose() * (&g01 * g01.transpose()).try_inverse().unwrap() * qp.w().rows(0, 2);
        let slack5 = qp.w()[5] - (qp.g().row(5) * &z)[0];
        assert!(slack5.abs() < 1e-12 * qp.w()[5].abs().max(1.0), "{slack5}");
        assert_eq!(law.gain.nrows(), 3);
    }

    #[test]
    fn scaled_copy_maps_the_law_back() {
        let tol = Tolerances::default();
        let data = random_data(
            Sizes {
                variables: 3,
                rows: 5,
                parameters: 2,
            },
            11,
        );
        let qp = Mpqp::new(data, &tol).unwrap();
        let copy = ScaledCopy::alternating(&qp, 1e6, 1e3, 1e-6).unwrap();
        let a = ActiveSet::from_rows([1, 3]);
        let law = affine_law(&qp, &HessianFactor::new(&qp), &a, &tol).unwrap();
        let scaled = affine_law(&copy.scaled, &HessianFactor::new(&copy.scaled), &a, &tol).unwrap();
        let theta = DVector::from_vec(vec![0.3, -0.6]);
        let theta_s = copy.scaled_theta(&theta);
        let z = copy.original_z(&scaled.primal(&theta_s));
        let want = law.primal(&theta);
        assert!(
            (&z - &want).amax() <= 1e-9 * want.amax().max(1.0),
            "{z} vs {want}"
        );
    }
}
