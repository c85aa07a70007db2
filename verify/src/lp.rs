//! The judge's linear programs, through good_lp.
//!
//! Every LP of the certified checks has the form
//!
//! ```text
//! minimize c'x   subject to   A x <= b,   x free,
//! ```
//!
//! and its solution carries the multipliers y >= 0 of the rows (the LP dual:
//! `A'y = -c`, `b'y = -value` at optimality), which [`crate::exact`] turns
//! into certificates checked in rational arithmetic. The LP solver is thus
//! trusted for nothing that is claimed exactly: a wrong dual fails the exact
//! re-check and the claim is reported as holding only within tolerance.
//!
//! Three backends, compared by `empc bench verify --compare`
//! (docs/certificates.md): Clarabel through good_lp (interior point), HiGHS
//! through good_lp (dual simplex; cargo feature `highs` of this crate, which
//! builds HiGHS from source) and the core's dense dual simplex `empc::lp`
//! (the explorer's kernel, so not independent of the producer; vertex
//! solutions with at most `x.len()` multipliers, which make clean
//! certificates).

use good_lp::solvers::{DualValues, SolutionWithDual};
use good_lp::{variable, Expression, ProblemVariables, ResolutionError, Solution, SolverModel};
use nalgebra::{DMatrix, DVector};

/// The LP solver behind the certified checks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Backend {
    /// HiGHS' dual simplex, one thread per LP (good_lp feature `highs`,
    /// this crate's feature `highs`; without it every solve fails).
    Highs,
    /// Clarabel's interior point method (good_lp feature `clarabel`); the
    /// second opinion of the kernel.
    Clarabel,
    /// The core's dense dual simplex (`empc::lp`), the explorer's own
    /// kernel; the default: 5x faster than Clarabel on the judge's LPs
    /// and, with vertex solutions, the source of most exact certificates
    /// (docs/certificates.md). Not independent of the explorer: a claim it
    /// refutes gets Clarabel's second opinion, and a claim it proves is
    /// worth what its exact certificate proves.
    #[default]
    Kernel,
}

impl Backend {
    pub fn name(self) -> &'static str {
        match self {
            Backend::Highs => "highs",
            Backend::Clarabel => "clarabel",
            Backend::Kernel => "kernel",
        }
    }
}

impl std::fmt::Display for Backend {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Backend {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "highs" => Ok(Backend::Highs),
            "clarabel" => Ok(Backend::Clarabel),
            "kernel" => Ok(Backend::Kernel),
            other => Err(format!(
                "unknown LP backend {other:?} (highs, clarabel, kernel)"
            )),
        }
    }
}

/// An optimal solution with the rows' multipliers.
#[derive(Debug, Clone, PartialEq)]
pub struct LpSolution {
    pub x: DVector<f64>,
    pub value: f64,
    /// y >= 0 with `A'y ~= -c`, one per row of A (clipped at zero).
    pub duals: DVector<f64>,
}

/// True when `s` solves `max q'x, A x <= b` and proves it to 1e-7
/// (relative to the data): x feasible, multipliers y >= 0 with A'y = q,
/// and b'y = q'x. A solver's word is not needed where this holds.
pub fn proves_itself(q: &DVector<f64>, a: &DMatrix<f64>, b: &DVector<f64>, s: &LpSolution) -> bool {
    let tol = 1e-7;
    if s.x.len() != a.ncols() || s.duals.len() != a.nrows() {
        return false;
    }
    let feasible = (0..a.nrows()).all(|i| {
        let ax = (a.row(i) * &s.x)[0];
        let size = 1.0_f64.max(b[i].abs()).max(a.row(i).norm() * s.x.amax());
        ax - b[i] <= tol * size
    });
    let dual = (a.transpose() * &s.duals - q).amax() <= tol * 1.0_f64.max(q.amax());
    let by: f64 = b
        .iter()
        .zip(s.duals.iter())
        .map(|(b, y)| (b * y).abs())
        .sum();
    let qx = q.dot(&s.x);
    let gap = (b.dot(&s.duals) - qx).abs() <= tol * 1.0_f64.max(by).max(qx.abs());
    feasible && dual && gap && s.duals.iter().all(|&y| y >= 0.0)
}

/// The end of one LP solve.
#[derive(Debug, Clone, PartialEq)]
pub enum LpOutcome {
    Optimal(LpSolution),
    /// No x satisfies `A x <= b`.
    Infeasible,
    /// The objective is unbounded below.
    Unbounded,
    /// The backend gave up (numerical trouble); the reason is kept.
    Failed(String),
}

/// Minimizes `c'x` subject to `A x <= b` with x free (module docs).
///
/// Every backend solves the LP with rows of unit norm and x in units of
/// the set's size (the largest distance of a row's hyperplane from the
/// origin; 1 when every hyperplane passes through it), so that the
/// solvers' absolute tolerances mean the same on rows scaled by 1e6 or
/// parameters of size 1e8 or 1e-4 as on the unit problem; x, the value and the duals are mapped back (`y_i = y'_i /
/// |a_i|`, so `A'y = -c` holds for the rows as given).
pub fn minimize(
    backend: Backend,
    c: &DVector<f64>,
    a: &DMatrix<f64>,
    b: &DVector<f64>,
) -> LpOutcome {
    minimize_in_units(backend, c, a, b, set_size(a, b))
}

/// The largest distance of a row's hyperplane from the origin (1 when
/// that is 0). No floor of 1: on a parameter set of size 5e-6
/// (rand4x2-s4-N2, parameters x1e6) the kernel's absolute 1e-10 was 2e-5
/// of the set, and slivers of that width became holes in facets.
pub(crate) fn set_size(a: &DMatrix<f64>, b: &DVector<f64>) -> f64 {
    let size = (0..a.nrows())
        .filter_map(|i| {
            let n = a.row(i).norm();
            (n > 0.0).then(|| b[i].abs() / n)
        })
        .filter(|x| x.is_finite())
        .fold(0.0_f64, f64::max);
    if size > 0.0 {
        size
    } else {
        1.0
    }
}

/// [`minimize`] with x in units of `size`.
fn minimize_in_units(
    backend: Backend,
    c: &DVector<f64>,
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    size: f64,
) -> LpOutcome {
    let (m, d) = a.shape();
    let norms: Vec<f64> = (0..m)
        .map(|i| {
            let n = a.row(i).norm();
            if n > 0.0 && n.is_finite() {
                n
            } else {
                1.0
            }
        })
        .collect();
    let unit_a = DMatrix::from_fn(m, d, |i, j| a[(i, j)] / norms[i]);
    let unit_b = DVector::from_fn(m, |i, _| b[i] / (norms[i] * size));
    match minimize_as_given(backend, c, &unit_a, &unit_b) {
        LpOutcome::Optimal(s) => {
            let x = s.x * size;
            let duals = DVector::from_fn(m, |i, _| s.duals[i] / norms[i]);
            LpOutcome::Optimal(LpSolution {
                value: c.dot(&x),
                x,
                duals,
            })
        }
        other => other,
    }
}

fn minimize_as_given(
    backend: Backend,
    c: &DVector<f64>,
    a: &DMatrix<f64>,
    b: &DVector<f64>,
) -> LpOutcome {
    if backend == Backend::Kernel {
        return kernel(c, a, b);
    }
    let (m, d) = a.shape();
    let mut vars = ProblemVariables::new();
    let x: Vec<_> = (0..d).map(|_| vars.add(variable())).collect();
    let objective: Expression = x.iter().zip(c.iter()).map(|(&v, &ci)| ci * v).sum();
    let rows: Vec<_> = (0..m)
        .map(|i| {
            let lhs: Expression = x
                .iter()
                .enumerate()
                .filter(|&(j, _)| a[(i, j)] != 0.0)
                .map(|(j, &v)| a[(i, j)] * v)
                .sum();
            lhs.leq(b[i])
        })
        .collect();
    let unsolved = vars.minimise(objective);
    // The dual sign of a `<=` row of a minimization is <= 0 in both
    // backends' conventions (d value / d b); y is its negation.
    macro_rules! finish {
        ($model:expr) => {{
            let mut model = $model;
            let refs: Vec<_> = rows.into_iter().map(|r| model.add_constraint(r)).collect();
            match model.solve() {
                Ok(mut solution) => {
                    let xs = DVector::from_iterator(d, x.iter().map(|&v| solution.value(v)));
                    let duals = solution.compute_dual();
                    let y = DVector::from_iterator(
                        m,
                        refs.iter().map(|r| (-duals.dual(r.clone())).max(0.0)),
                    );
                    let value = c.dot(&xs);
                    LpOutcome::Optimal(LpSolution {
                        x: xs,
                        value,
                        duals: y,
                    })
                }
                Err(ResolutionError::Infeasible) => LpOutcome::Infeasible,
                Err(ResolutionError::Unbounded) => LpOutcome::Unbounded,
                Err(e) => LpOutcome::Failed(e.to_string()),
            }
        }};
    }
    match backend {
        #[cfg(feature = "highs")]
        Backend::Highs => finish!(unsolved
            .using(good_lp::solvers::highs::highs)
            .set_threads(1)
            .set_parallel(good_lp::solvers::highs::HighsParallelType::Off)
            .set_presolve(good_lp::solvers::highs::HighsPresolveType::Off)),
        #[cfg(not(feature = "highs"))]
        Backend::Highs => LpOutcome::Failed("built without the feature highs".into()),
        Backend::Clarabel => finish!(unsolved.using(good_lp::solvers::clarabel::clarabel)),
        Backend::Kernel => kernel(c, a, b),
    }
}

/// Pivot and optimality tolerance of the kernel backend (absolute; the
/// judge's LP rows are of unit norm or close to it).
const KERNEL_TOLERANCE: f64 = 1e-10;

fn kernel(c: &DVector<f64>, a: &DMatrix<f64>, b: &DVector<f64>) -> LpOutcome {
    match empc::lp::minimize_with_duals(c, a, b, KERNEL_TOLERANCE) {
        (empc::lp::LpOutcome::Optimal { x, value }, Some(duals)) => {
            LpOutcome::Optimal(LpSolution { x, value, duals })
        }
        (empc::lp::LpOutcome::Optimal { .. }, None) => LpOutcome::Failed("no multipliers".into()),
        (empc::lp::LpOutcome::Infeasible, _) => LpOutcome::Infeasible,
        (empc::lp::LpOutcome::Unbounded, _) => LpOutcome::Unbounded,
    }
}

/// `max q'x` over `A x <= b`: `Ok(value, x, duals)`, `Err` with the outcome
/// otherwise. The duals certify `q = A'y`, `value <= b'y`.
pub fn maximize(
    backend: Backend,
    q: &DVector<f64>,
    a: &DMatrix<f64>,
    b: &DVector<f64>,
) -> LpOutcome {
    match minimize(backend, &(-q), a, b) {
        LpOutcome::Optimal(mut s) => {
            s.value = -s.value;
            LpOutcome::Optimal(s)
        }
        other => other,
    }
}

/// The rows of several polytopes `A_k x <= b_k` as one `A x <= b`.
pub fn stack(parts: &[(&DMatrix<f64>, &DVector<f64>)]) -> (DMatrix<f64>, DVector<f64>) {
    let rows: usize = parts.iter().map(|(a, _)| a.nrows()).sum();
    let cols = parts[0].0.ncols();
    let mut a = DMatrix::zeros(rows, cols);
    let mut b = DVector::zeros(rows);
    let mut at = 0;
    for (pa, pb) in parts {
        a.view_mut((at, 0), (pa.nrows(), cols)).copy_from(pa);
        b.rows_mut(at, pa.nrows()).copy_from(pb);
        at += pa.nrows();
    }
    (a, b)
}

/// The solver asked for a second opinion where `backend` fails or refutes
/// a claim: the core's kernel for Clarabel and HiGHS, Clarabel for the
/// kernel. A claim fails only when neither proves it, so one solver's
/// numerical trouble (an interior-point solve on rows scaled by 1e6, say)
/// is no false alarm; exact certificates keep a wrong "holds" from
/// passing unnoticed (`--exact`).
pub fn second_opinion(backend: Backend) -> Backend {
    match backend {
        Backend::Kernel => Backend::Clarabel,
        Backend::Clarabel | Backend::Highs => Backend::Kernel,
    }
}

/// The Chebyshev LP of `A x <= b`: variables (x, r), rows
/// `a_i x + |a_i| r <= b_i` and `r <= cap`; maximizes r. The solution's x
/// is (center, radius), its duals certify an upper bound on the radius
/// (`exact::radius_bound`). Rows of zero norm keep their `0 <= b_i`.
pub fn chebyshev(backend: Backend, a: &DMatrix<f64>, b: &DVector<f64>, cap: f64) -> LpOutcome {
    // A bounded set's radius is at most its size (some row's normal points
    // away from the ball's center, so that row's offset bounds the radius):
    // the LP runs with the cap at a few sizes, and with `cap` only when the
    // radius reaches that (an unbounded set). A cap of 1e8 beside rows of
    // offset 1e-2 costs a simplex the digits that tell a radius of 1e-8 from
    // zero (false overlaps of thin regions on ppopt-gen-x8-t4-m20-s5).
    let near = 4.0 * set_size(a, b);
    if near < cap {
        match chebyshev_capped(backend, a, b, near) {
            LpOutcome::Optimal(s) if s.x[a.ncols()] < 0.5 * near => return LpOutcome::Optimal(s),
            LpOutcome::Optimal(_) => {}
            other => return other,
        }
    }
    chebyshev_capped(backend, a, b, cap)
}

fn chebyshev_capped(backend: Backend, a: &DMatrix<f64>, b: &DVector<f64>, cap: f64) -> LpOutcome {
    let (m, p) = a.shape();
    let mut ext = DMatrix::zeros(m + 1, p + 1);
    let mut rhs = DVector::zeros(m + 1);
    for i in 0..m {
        for j in 0..p {
            ext[(i, j)] = a[(i, j)];
        }
        ext[(i, p)] = a.row(i).norm();
        rhs[i] = b[i];
    }
    ext[(m, p)] = 1.0;
    rhs[m] = cap;
    let mut c = DVector::zeros(p + 1);
    c[p] = 1.0;
    // The set's own size, not the cap's.
    match minimize_in_units(backend, &(-c), &ext, &rhs, set_size(a, b)) {
        LpOutcome::Optimal(mut s) => {
            s.value = -s.value;
            LpOutcome::Optimal(s)
        }
        other => other,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square() -> (DMatrix<f64>, DVector<f64>) {
        let a = DMatrix::from_row_slice(4, 2, &[1., 0., 0., 1., -1., 0., 0., -1.]);
        (a, DVector::from_vec(vec![2., 2., 0., 0.]))
    }

    #[test]
    fn both_backends_solve_a_box_with_duals() {
        let (a, b) = square();
        let q = DVector::from_vec(vec![1.0, 1.0]);
        for backend in [Backend::Clarabel, Backend::Kernel] {
            let LpOutcome::Optimal(s) = maximize(backend, &q, &a, &b) else {
                panic!("{backend:?}")
            };
            assert!((s.value - 4.0).abs() < 1e-6, "{backend:?} {}", s.value);
            let back = a.transpose() * &s.duals;
            assert!((back - &q).amax() < 1e-6, "{backend:?} duals {}", s.duals);
        }
    }

    #[test]
    fn chebyshev_centers_fit_in_thin_slabs() {
        // A slab of half-width 2e-8 about theta_1 = 0.7, in a box of size 2.
        let a = DMatrix::from_row_slice(4, 2, &[1., 0.3, -1., -0.3, 0., 1., 0., -1.]);
        let b = DVector::from_vec(vec![0.7 + 2e-8, -0.7 + 2e-8, 2., 2.]);
        for backend in [Backend::Kernel, Backend::Clarabel] {
            let LpOutcome::Optimal(s) = chebyshev(backend, &a, &b, 1e6) else {
                panic!("{backend:?}")
            };
            let r = s.x[2];
            let slack: Vec<f64> = (0..4)
                .map(|i| (b[i] - (a.row(i) * s.x.rows(0, 2))[0]) / a.row(i).norm())
                .collect();
            // The simplex's vertex fits to round-off, the interior point's
            // ball to its accuracy.
            let fit = if backend == Backend::Kernel {
                1e-15
            } else {
                1e-10
            };
            assert!(
                slack.iter().all(|&v| v >= r - fit),
                "{backend:?}: {r:e} {slack:?}"
            );
            assert!(
                (r - 2e-8 / 1.09f64.sqrt()).abs() < 1e-10,
                "{backend:?}: {r:e}"
            );
        }
    }

    #[test]
    fn infeasible_and_chebyshev() {
        let (a, mut b) = square();
        let LpOutcome::Optimal(s) = chebyshev(Backend::default(), &a, &b, 1e6) else {
            panic!()
        };
        // Within interior-point accuracy, whichever backend is the default.
        assert!((s.x[2] - 1.0).abs() < 1e-7, "radius {}", s.x[2]);
        b[0] = -1.0;
        let q = DVector::from_vec(vec![1.0, 0.0]);
        assert_eq!(
            maximize(Backend::default(), &q, &a, &b),
            LpOutcome::Infeasible
        );
    }
}
