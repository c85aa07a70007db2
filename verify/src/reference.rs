//! The reference solver: QP(theta) through the interior-point solver Clarabel
//! (Goulart and Chen, "Clarabel: an interior-point solver for conic programs
//! with quadratic objectives", 2024).
//!
//! QP(theta) is `min 1/2 z'Hz + (f + F theta)'z  s.t.  G z <= w + S theta`.
//! Clarabel's standard form is `min 1/2 x'Px + q'x  s.t.  A x + s = b,
//! s in K`, with dual `y in K*` and stationarity `P x + q + A'y = 0`, so
//! `P = H` (passed upper-triangular, as Clarabel reads only that triangle),
//! `q = f + F theta`, `A` = the QP rows of G, `b = w + S theta` on those rows,
//! and the dual `y` is our multiplier lambda with the sign convention of
//! `crate::kkt` (`H z + q + G_A' lambda = 0`, `lambda >= 0`). Equality rows go
//! to the zero cone, inequality rows to the nonnegative cone. Rows of kind
//! `AlwaysTrue` are not passed; a `ParameterOnly` row `0 <= w_i + s_i'theta`
//! is tested directly, and a violated one makes QP(theta) infeasible without
//! a solve. The parameter set Theta is not consulted: QP(theta) is defined
//! for every theta.
//!
//! ## Active-set rule for weakly active rows
//!
//! An interior-point solution has a slack `s_i` and a multiplier `lambda_i`
//! for each inequality row with `s_i lambda_i` near zero, but neither is
//! exactly zero. With `s_i` scaled as in the feasibility tests,
//! `s_hat = (w_i + s_i'theta - g_i'z) / max(1, |g_i|, |b_i|)`, and lambda
//! absolute (as in `Tolerances::dual_feasibility`):
//!
//! - equality rows are always active;
//! - a row with `s_hat <= weak_activity` and `lambda_i <= weak_activity`
//!   is **weakly active**: at the solver's accuracy it is both on its bound and
//!   without force, and may or may not be in an optimal active set; it is
//!   reported in `weakly_active`, not in `active_set`;
//! - otherwise the row is **active** when `lambda_i > s_hat` (the larger
//!   member of the complementary pair is the nonzero one) and inactive else.
//!
//! The raw interior-point iterate is then **polished** (as OSQP does): the
//! equality-constrained KKT system of `active_set` (then of `active_set ∪
//! weakly_active`) is solved by a dense LU of the full KKT matrix (SVD when
//! the active rows are dependent) for z, lambda is Clarabel's plus the
//! least-norm correction that restores stationarity; when that point
//! violates a KKT condition the set is corrected (negative multipliers out,
//! violated rows in) for up to five rounds. The first point whose KKT
//! residuals are all within `Tolerances::kkt` replaces the iterate, and the
//! rows are judged again on it: a row of the set with a multiplier beyond
//! `Tolerances::dual_feasibility` is active, any other row on its bound
//! (`Tolerances::active`) weakly active. Without polishing a weakly active row leaves z off by about the
//! square root of Clarabel's gap tolerance (4e-5 in the unit test below),
//! more than `Tolerances::agreement`. `polished` says which one you got.
//!
//! So `active_set` holds the rows that are certainly active, and
//! `active_set ∪ weakly_active` the rows on their bound. Comparing active
//! sets across solvers is only meaningful when `weakly_active` is empty.
//!
//! ## Status mapping
//!
//! `Solved` is a success. `AlmostSolved` is one only when polishing (below)
//! yields a point within `Tolerances::kkt` of every KKT condition, which
//! certifies the unique optimum of the strictly convex QP; otherwise it is
//! inconclusive. `PrimalInfeasible` and `AlmostPrimalInfeasible` are
//! infeasible verdicts; every other status is inconclusive.
//!
//! Repeated solves of one mpQP at many theta reuse one Clarabel solver
//! ([`ReferenceSolver`]): only q and b change, through `update_q` and
//! `update_b`, which Clarabel allows when its presolve is off (it is, here)
//! and structural zeros are kept (the default). The KKT matrix keeps its
//! symbolic factorization; each solve restarts from Clarabel's default
//! initial point.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use empc::{ActiveSet, Mpqp, RowKind, Tolerances};
use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use crate::error::VerifyError;
use crate::kkt::{
    self, full_multipliers, gradient, kkt_residuals, objective, rhs, row_terms, stationarity_terms,
    HessianFactor, KktResiduals,
};

/// How a reference solve ended, in Clarabel's terms plus the one verdict
/// taken before any solve (a violated parameter-only row).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum ReferenceStatus {
    /// Clarabel: solved to full accuracy.
    Solved,
    /// Clarabel: solved to reduced accuracy only.
    AlmostSolved,
    /// Clarabel: certificate of primal infeasibility.
    PrimalInfeasible,
    /// Clarabel: certificate of primal infeasibility, reduced accuracy.
    AlmostPrimalInfeasible,
    /// Clarabel: certificate of dual infeasibility (an unbounded QP; cannot
    /// happen with H positive definite, so it signals numerical trouble).
    DualInfeasible,
    /// Clarabel: dual infeasibility at reduced accuracy.
    AlmostDualInfeasible,
    /// Clarabel: iteration limit reached.
    MaxIterations,
    /// Clarabel: time limit reached.
    MaxTime,
    /// Clarabel: numerical error (a failed factorization, say).
    NumericalError,
    /// Clarabel: no progress.
    InsufficientProgress,
    /// Clarabel: stopped by a callback (none is installed here).
    CallbackTerminated,
    /// Clarabel: did not run.
    Unsolved,
    /// Row `row` has `G_i = 0` and `w_i + S_i theta = value < 0`: no z can
    /// satisfy it, so QP(theta) is infeasible; Clarabel was not called.
    ParameterRowViolated { row: usize, value: f64 },
    /// Clarabel ended (solved or not) but neither its iterate nor a
    /// polished point passes the KKT test in the user's scaling, also after
    /// the retry with tighter settings: never reported as solved. The
    /// residuals are those of the better attempt.
    Inaccurate { residuals: KktResiduals },
}

impl ReferenceStatus {
    fn from_clarabel(status: SolverStatus) -> Self {
        match status {
            SolverStatus::Unsolved => Self::Unsolved,
            SolverStatus::Solved => Self::Solved,
            SolverStatus::PrimalInfeasible => Self::PrimalInfeasible,
            SolverStatus::DualInfeasible => Self::DualInfeasible,
            SolverStatus::AlmostSolved => Self::AlmostSolved,
            SolverStatus::AlmostPrimalInfeasible => Self::AlmostPrimalInfeasible,
            SolverStatus::AlmostDualInfeasible => Self::AlmostDualInfeasible,
            SolverStatus::MaxIterations => Self::MaxIterations,
            SolverStatus::MaxTime => Self::MaxTime,
            SolverStatus::NumericalError => Self::NumericalError,
            SolverStatus::InsufficientProgress => Self::InsufficientProgress,
            SolverStatus::CallbackTerminated => Self::CallbackTerminated,
        }
    }
}

impl std::fmt::Display for ReferenceStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::ParameterRowViolated { row, value } => write!(
                f,
                "row {row} of G is zero and its right-hand side w + S theta = {value:.6e} is negative"
            ),
            Self::Inaccurate { residuals: r } => write!(
                f,
                "inaccurate: Clarabel's answer fails the KKT test after a retry (stationarity {:.2e}, primal {:.2e}, dual {:.2e}, complementarity {:.2e})",
                r.stationarity, r.primal, r.dual, r.complementarity
            ),
            other => write!(f, "Clarabel status {other:?}"),
        }
    }
}

/// An optimum of QP(theta) as Clarabel found it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReferenceSolution {
    /// The optimizer (n).
    #[serde(serialize_with = "empc::serde_rows::vector::serialize")]
    pub z: DVector<f64>,
    /// One multiplier per row of G, in the user's row order; zero for rows
    /// that were not passed to Clarabel (`ParameterOnly`, `AlwaysTrue`).
    #[serde(serialize_with = "empc::serde_rows::vector::serialize")]
    pub lambda_full: DVector<f64>,
    /// Rows certainly active (module docs: the weak-activity rule).
    pub active_set: ActiveSet,
    /// Rows on their bound with a negligible multiplier.
    pub weakly_active: ActiveSet,
    /// `1/2 z'Hz + (f + F theta)'z` at `z`.
    pub objective: f64,
    /// Clarabel's interior-point iterations.
    pub iterations: u32,
    /// True when z and lambda are the polished KKT point of the identified
    /// active set (module docs), false when they are Clarabel's raw iterate.
    pub polished: bool,
    /// Clarabel's status: `Solved`, or `AlmostSolved` when polishing
    /// certified the optimum by its KKT residuals.
    pub status: ReferenceStatus,
}

impl ReferenceSolution {
    /// The multipliers of the rows of `active`, ordered like the set (the
    /// layout `crate::kkt::kkt_residuals` expects).
    pub fn lambda_of(&self, active: &ActiveSet) -> DVector<f64> {
        DVector::from_iterator(
            active.len(),
            active.rows().iter().map(|&r| self.lambda_full[r]),
        )
    }
}

/// The verdict of one reference solve. Only `Solved` is a success: Clarabel
/// status `Solved`, or `AlmostSolved` turned into a KKT-certified optimum
/// by polishing (module docs).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "verdict", rename_all = "snake_case")]
pub enum ReferenceOutcome {
    /// Clarabel status `Solved` (or a polished `AlmostSolved`).
    Solved(ReferenceSolution),
    /// `PrimalInfeasible`, `AlmostPrimalInfeasible`, or a violated
    /// parameter-only row.
    Infeasible { status: ReferenceStatus },
    /// Every other status: the reference cannot judge this theta.
    Inconclusive { status: ReferenceStatus },
}

impl ReferenceOutcome {
    /// The solution when the solve succeeded.
    pub fn solution(&self) -> Option<&ReferenceSolution> {
        match self {
            Self::Solved(s) => Some(s),
            _ => None,
        }
    }
}

/// Largest magnitude of the (equilibrated) linear cost q handed to
/// Clarabel; above it q and b are divided by a common factor (`attempt`).
const REFERENCE_MAGNITUDE: f64 = 1e3;

/// Clarabel's settings of the first attempt and of the retry.
fn settings(tight: bool) -> DefaultSettings<f64> {
    let base = DefaultSettings {
        verbose: false,
        presolve_enable: false,
        input_sparse_dropzeros: false,
        // Clarabel's own Ruiz equilibration runs on top of ours (module
        // docs); on the retry it may iterate longer and scale further.
        equilibrate_enable: true,
        ..DefaultSettings::default()
    };
    if !tight {
        return base;
    }
    DefaultSettings {
        tol_gap_abs: RETRY_TOLERANCE,
        tol_gap_rel: RETRY_TOLERANCE,
        tol_feas: RETRY_TOLERANCE,
        tol_ktratio: RETRY_TOLERANCE.sqrt(),
        max_iter: 4 * base.max_iter,
        equilibrate_max_iter: 4 * base.equilibrate_max_iter,
        iterative_refinement_reltol: 1e-15,
        iterative_refinement_abstol: 1e-15,
        iterative_refinement_max_iter: 4 * base.iterative_refinement_max_iter,
        ..base
    }
}

/// Gap and feasibility tolerance of the retry (Clarabel's defaults are
/// 1e-8): four orders tighter, still above rounding on equilibrated data.
const RETRY_TOLERANCE: f64 = 1e-12;

/// A Clarabel solver set up once for one mpQP and re-solved at many theta.
///
/// Clarabel sees the equilibrated problem (module docs): `z = D z_hat`,
/// each passed row multiplied by `e_i`. A second solver with tighter
/// settings is built on the first retry and kept.
///
/// Not `Sync` by design of its use: run one per thread (rayon's
/// `map_init`) when solving in parallel.
pub struct ReferenceSolver<'a> {
    qp: &'a Mpqp,
    tol: Tolerances,
    /// User row of each Clarabel row: equality rows first, then inequalities.
    rows: Vec<usize>,
    equality_count: usize,
    /// Variable scaling D (diagonal).
    d: DVector<f64>,
    /// Row scaling e of each Clarabel row.
    e: Vec<f64>,
    solver: DefaultSolver<f64>,
    /// The retry solver (tighter settings), built when first needed.
    retry: Option<DefaultSolver<f64>>,
    /// Solves done so far (for checks-per-second figures).
    solves: usize,
    /// Solves that needed the retry.
    retries: usize,
}

impl<'a> ReferenceSolver<'a> {
    /// Builds Clarabel's (equilibrated) problem for `qp` (at theta = 0;
    /// every solve overwrites q and b).
    pub fn new(qp: &'a Mpqp, tol: &Tolerances) -> Result<Self, VerifyError> {
        tol.validate()?;
        let mut rows: Vec<usize> = qp.equality_rows().collect();
        let equality_count = rows.len();
        rows.extend((0..qp.m()).filter(|&i| qp.row_kind(i) == RowKind::Inequality));
        let d = HessianFactor::new(qp).variable_scaling().clone();
        let e: Vec<f64> = rows
            .iter()
            .map(|&i| {
                let norm = (0..qp.n())
                    .map(|j| (qp.g()[(i, j)] * d[j]).powi(2))
                    .sum::<f64>()
                    .sqrt();
                // QP rows have a nonzero G row (`RowKind`).
                if norm > 0.0 {
                    1.0 / norm
                } else {
                    1.0
                }
            })
            .collect();
        let solver = Self::build(qp, &rows, equality_count, &d, &e, settings(false))?;
        Ok(Self {
            qp,
            tol: *tol,
            rows,
            equality_count,
            d,
            e,
            solver,
            retry: None,
            solves: 0,
            retries: 0,
        })
    }

    fn build(
        qp: &Mpqp,
        rows: &[usize],
        equality_count: usize,
        d: &DVector<f64>,
        e: &[f64],
        settings: DefaultSettings<f64>,
    ) -> Result<DefaultSolver<f64>, VerifyError> {
        let n = qp.n();
        let h_scaled = DMatrix::from_fn(n, n, |i, j| d[i] * qp.h()[(i, j)] * d[j]);
        let g_scaled = DMatrix::from_fn(rows.len(), n, |k, j| e[k] * qp.g()[(rows[k], j)] * d[j]);
        let all: Vec<usize> = (0..rows.len()).collect();
        let p = upper_triangle_csc(&h_scaled);
        let a = rows_csc(&g_scaled, &all);
        let q: Vec<f64> = (0..n).map(|j| d[j] * qp.f()[j]).collect();
        let b: Vec<f64> = rows.iter().zip(e).map(|(&i, &s)| s * qp.w()[i]).collect();
        let mut cones = Vec::new();
        if equality_count > 0 {
            cones.push(SupportedConeT::ZeroConeT(equality_count));
        }
        if rows.len() > equality_count {
            cones.push(SupportedConeT::NonnegativeConeT(
                rows.len() - equality_count,
            ));
        }
        DefaultSolver::new(&p, &q, &a, &b, &cones, settings).map_err(|e| {
            VerifyError::ReferenceSetup {
                reason: e.to_string(),
            }
        })
    }

    /// The problem this solver was built for.
    pub fn problem(&self) -> &'a Mpqp {
        self.qp
    }

    /// Number of solves run so far.
    pub fn solves(&self) -> usize {
        self.solves
    }

    /// Number of solves that needed the retry with tighter settings.
    pub fn retries(&self) -> usize {
        self.retries
    }

    /// Solves QP(theta). Errors only on a malformed theta or a refused data
    /// update; every solver ending is an outcome.
    pub fn solve(&mut self, theta: &DVector<f64>) -> Result<ReferenceOutcome, VerifyError> {
        let qp = self.qp;
        qp.check_theta(theta)?;
        let rhs = rhs(qp, theta);
        // 1. Parameter-only rows decide feasibility without z.
        for i in qp.parameter_only_rows() {
            let scale = Tolerances::row_scale(0.0, qp.w()[i]);
            if self.tol.is_violated(rhs[i], scale) {
                return Ok(ReferenceOutcome::Infeasible {
                    status: ReferenceStatus::ParameterRowViolated {
                        row: i,
                        value: rhs[i],
                    },
                });
            }
        }
        // 2. The first attempt; when its answer does not pass the KKT test
        //    in the user's scaling, the retry with tighter settings.
        let first = self.attempt(theta, &rhs, false)?;
        if !matches!(first, Attempt::Unaccepted { .. }) {
            return Ok(first.into_outcome());
        }
        self.retries += 1;
        self.build_retry()?;
        let second = self.attempt(theta, &rhs, true)?;
        Ok(match (second, first) {
            (
                Attempt::Unaccepted { residuals: r2, .. },
                Attempt::Unaccepted { residuals: r1, .. },
            ) => ReferenceOutcome::Inconclusive {
                status: ReferenceStatus::Inaccurate {
                    residuals: if r2.max() <= r1.max() || r1.max().is_nan() {
                        r2
                    } else {
                        r1
                    },
                },
            },
            (second, _) => second.into_outcome(),
        })
    }

    /// Builds the retry solver (tighter settings) on first use.
    fn build_retry(&mut self) -> Result<(), VerifyError> {
        if self.retry.is_none() {
            self.retry = Some(Self::build(
                self.qp,
                &self.rows,
                self.equality_count,
                &self.d,
                &self.e,
                settings(true),
            )?);
        }
        Ok(())
    }

    /// [`ReferenceSolver::solve`], and where its optimum is farther than
    /// `agreement` from a candidate's `z`, the retry with tighter settings:
    /// an answer accepted at Clarabel's default gap can sit 1e-5 from the
    /// optimum on data of size 1e2 (a generated problem's law, exact to
    /// 1e-12 by daqp, was "2.3e-5 from Clarabel"), so before the candidate
    /// is judged wrong the reference is asked again, more precisely. The
    /// tighter answer replaces the first only when it is accepted.
    ///
    /// Where Clarabel cannot decide, or calls QP(theta) infeasible, the
    /// candidate's active set `hint` seeds the polish (with zero
    /// multipliers): its KKT point stands only if it passes this crate's
    /// KKT test (primal feasibility included, so it refutes the
    /// infeasibility), and a KKT point of a convex QP is its optimum
    /// wherever the set came from. On generated problems with the 1e7
    /// bounds of PPOPT's family Clarabel ends at complementarity 1e-4 in
    /// regions of radius 5e-7 whose laws meet every KKT condition to 1e-15,
    /// and calls QPs infeasible whose optimum has |z| ~ 3e5.
    pub fn solve_near(
        &mut self,
        theta: &DVector<f64>,
        candidate: &DVector<f64>,
        hint: Option<&ActiveSet>,
    ) -> Result<ReferenceOutcome, VerifyError> {
        let first = self.solve(theta)?;
        let undecided = match &first {
            ReferenceOutcome::Inconclusive { status } | ReferenceOutcome::Infeasible { status } => {
                Some(*status)
            }
            ReferenceOutcome::Solved(_) => None,
        };
        if let (Some(status), Some(hint)) = (undecided, hint) {
            let qp = self.qp;
            let zero = DVector::zeros(qp.m());
            let none = ActiveSet::empty();
            if let Some(p) = polish(qp, theta, &zero, hint, &none, &self.tol) {
                let objective = objective(qp, &p.z, theta);
                return Ok(ReferenceOutcome::Solved(ReferenceSolution {
                    z: p.z,
                    lambda_full: p.lambda_full,
                    active_set: p.active_set,
                    weakly_active: p.weakly_active,
                    objective,
                    iterations: 0,
                    polished: true,
                    status,
                }));
            }
        }
        let ReferenceOutcome::Solved(s) = &first else {
            return Ok(first);
        };
        let qp = self.qp;
        if candidate.len() != qp.n()
            || crate::point::agreement(qp, theta, candidate, &s.z).0 <= self.tol.agreement
        {
            return Ok(first);
        }
        self.build_retry()?;
        self.retries += 1;
        let rhs = rhs(qp, theta);
        Ok(match self.attempt(theta, &rhs, true)? {
            Attempt::Final(outcome @ ReferenceOutcome::Solved(_)) => outcome,
            _ => first,
        })
    }

    /// One Clarabel solve of QP(theta) (first or retry solver), the
    /// active-set rule, the polish, and the KKT test of the result in the
    /// user's scaling.
    fn attempt(
        &mut self,
        theta: &DVector<f64>,
        rhs: &DVector<f64>,
        tight: bool,
    ) -> Result<Attempt, VerifyError> {
        let qp = self.qp;
        let n = qp.n();
        // 1. Overwrite q and b (scaled), keeping the factorization structure.
        let grad = gradient(qp, theta);
        let mut q: Vec<f64> = (0..n).map(|j| self.d[j] * grad[j]).collect();
        let mut b: Vec<f64> = self
            .rows
            .iter()
            .zip(&self.e)
            .map(|(&i, &s)| s * rhs[i])
            .collect();
        // The cost's magnitude: with z = s z', the QP in z' has the same P
        // and A and the data q / s, b / s (multipliers scale by s too), so a
        // theta far out on an unbounded parameter set (|q| ~ 1e5 against
        // H ~ 1) no longer stalls Clarabel; s = 1 for |q| up to 1e3 (b's
        // size is the row equilibration's business).
        let magnitude = q.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
        // Rows of "no bound" (b = 1e300) capped far above the others
        // (`units::far_rhs_cap`); the KKT test below runs on the real rows.
        crate::units::cap_far_rhs(&mut b, magnitude.max(1.0));
        let s = (magnitude / REFERENCE_MAGNITUDE).max(1.0);
        if s > 1.0 {
            q.iter_mut().chain(b.iter_mut()).for_each(|x| *x /= s);
        }
        let solver = match (tight, self.retry.as_mut()) {
            (true, Some(s)) => s,
            _ => &mut self.solver,
        };
        solver
            .update_q(&q)
            .and_then(|_| solver.update_b(&b))
            .map_err(|e| VerifyError::ReferenceUpdate {
                reason: e.to_string(),
            })?;
        // 2. Solve and map the status.
        solver.solve();
        self.solves += 1;
        let sol = &solver.solution;
        let status = ReferenceStatus::from_clarabel(sol.status);
        match status {
            ReferenceStatus::Solved | ReferenceStatus::AlmostSolved => {}
            ReferenceStatus::PrimalInfeasible | ReferenceStatus::AlmostPrimalInfeasible => {
                return Ok(Attempt::Final(ReferenceOutcome::Infeasible { status }))
            }
            _ => {
                return Ok(Attempt::Unaccepted {
                    status,
                    residuals: KktResiduals::infinite(),
                })
            }
        }
        // 3. Back to the user's scaling: z = D z_hat, lambda_i = e_i y_i.
        let z = DVector::from_fn(n, |j, _| s * self.d[j] * sol.x[j]);
        let mut lambda_full = DVector::zeros(qp.m());
        for (k, &i) in self.rows.iter().enumerate() {
            lambda_full[i] = s * self.e[k] * sol.z[k];
        }
        let iterations = sol.iterations;
        // 4. The active-set rule on the raw iterate.
        let gz = qp.g() * &z;
        let mut active = Vec::new();
        let mut weak = Vec::new();
        for (k, &i) in self.rows.iter().enumerate() {
            if k < self.equality_count {
                active.push(i);
                continue;
            }
            let slack = (rhs[i] - gz[i]) / row_terms(qp, i, &z, theta).max(f64::MIN_POSITIVE);
            let force = multiplier_share(qp, i, lambda_full[i], &z, theta, &lambda_full);
            if slack <= self.tol.weak_activity && force <= self.tol.weak_activity {
                weak.push(i);
            } else if force > slack {
                active.push(i);
            }
        }
        let active_set = ActiveSet::from_rows(active);
        let weakly_active = ActiveSet::from_rows(weak);
        // 5. Polish: the exact KKT point of the identified active set, kept
        //    only when it satisfies every KKT condition (scale-relative).
        if let Some(p) = polish(
            qp,
            theta,
            &lambda_full,
            &active_set,
            &weakly_active,
            &self.tol,
        ) {
            let objective = objective(qp, &p.z, theta);
            return Ok(Attempt::Final(ReferenceOutcome::Solved(
                ReferenceSolution {
                    z: p.z,
                    lambda_full: p.lambda_full,
                    active_set: p.active_set,
                    weakly_active: p.weakly_active,
                    objective,
                    iterations,
                    polished: true,
                    status,
                },
            )));
        }
        // 6. Without a polished point the raw iterate of the retry must pass
        //    the KKT test itself, with every passed row and its multiplier;
        //    its complementarity pairs may reach `agreement` (module docs).
        let all = ActiveSet::from_rows(self.rows.iter().copied());
        let lambda_all =
            DVector::from_iterator(all.len(), all.rows().iter().map(|&r| lambda_full[r]));
        let residuals = kkt_residuals(qp, theta, &z, &all, &lambda_all);
        // Only the retry's iterate (gap 1e-12) is accurate enough to stand
        // unpolished: at Clarabel's default gap z can be off by 1e-5.
        let accepted = tight
            && status == ReferenceStatus::Solved
            && residuals.stationarity <= self.tol.kkt
            && residuals.primal <= self.tol.kkt
            && residuals.dual <= self.tol.kkt
            && residuals.complementarity <= self.tol.agreement;
        if !accepted {
            return Ok(Attempt::Unaccepted { status, residuals });
        }
        let objective = objective(qp, &z, theta);
        Ok(Attempt::Final(ReferenceOutcome::Solved(
            ReferenceSolution {
                z,
                lambda_full,
                active_set,
                weakly_active,
                objective,
                iterations,
                polished: false,
                status,
            },
        )))
    }
}

/// The result of one attempt: final, or not accepted (retry, then
/// `Inaccurate`).
enum Attempt {
    Final(ReferenceOutcome),
    Unaccepted {
        status: ReferenceStatus,
        residuals: KktResiduals,
    },
}

impl Attempt {
    fn into_outcome(self) -> ReferenceOutcome {
        match self {
            Attempt::Final(o) => o,
            Attempt::Unaccepted { status, residuals } => ReferenceOutcome::Inconclusive {
                status: if residuals.max().is_finite() {
                    ReferenceStatus::Inaccurate { residuals }
                } else {
                    status
                },
            },
        }
    }
}

/// The scale-free size of row `row`'s multiplier at an iterate with
/// multipliers `lambda_full` on every row ([`crate::kkt::multiplier_share`]).
fn multiplier_share(
    qp: &Mpqp,
    row: usize,
    lambda: f64,
    z: &DVector<f64>,
    theta: &DVector<f64>,
    lambda_full: &DVector<f64>,
) -> f64 {
    let all = ActiveSet::from_rows(qp.qp_rows());
    let lambda_all = DVector::from_iterator(all.len(), all.rows().iter().map(|&r| lambda_full[r]));
    let terms = stationarity_terms(qp, theta, z, &all, &lambda_all);
    kkt::multiplier_share(qp, row, lambda, &terms)
}

struct Polished {
    z: DVector<f64>,
    lambda_full: DVector<f64>,
    active_set: ActiveSet,
    weakly_active: ActiveSet,
}

/// Correction rounds of the polish per starting set: each drops the rows
/// with negative multipliers and adds the violated rows (a primal-dual
/// active-set step), for interior-point answers that misjudge a nearly
/// active row.
const POLISH_ROUNDS: usize = 5;

/// Solves the equality-constrained KKT system of a candidate set (starting
/// from `active`, then from `active ∪ weak`) by a dense LU of the full KKT
/// matrix (an SVD minimum-norm solve when it is singular), corrects the set
/// for a few rounds, and returns the first point whose KKT residuals are all
/// within `tol.kkt`. Rows are then judged on the exact point: an inequality
/// row of the set is active when its multiplier exceeds
/// `tol.dual_feasibility`, any other inequality row on its bound
/// (`tol.is_active`) is weakly active.
fn polish(
    qp: &Mpqp,
    theta: &DVector<f64>,
    lambda_raw: &DVector<f64>,
    active: &ActiveSet,
    weak: &ActiveSet,
    tol: &Tolerances,
) -> Option<Polished> {
    let rhs = rhs(qp, theta);
    let mut starts = vec![active.clone()];
    if !weak.is_empty() {
        starts.push(ActiveSet::from_rows(
            active.rows().iter().chain(weak.rows()).copied(),
        ));
    }
    // A set whose point passes the KKT test at `kkt` but still violates a
    // row by more than `primal_feasibility` (or has a negative multiplier
    // beyond `dual_feasibility`) is corrected once more: on data of size
    // 1e2 the `kkt` band admits a point 1e-5 from the optimum, with one
    // weakly held row left out. It is kept as the answer only when the
    // corrections do not converge.
    let mut passing = None;
    for start in starts {
        let mut set = start;
        for _ in 0..POLISH_ROUNDS {
            let Some((z, lambda)) = kkt_point(qp, theta, lambda_raw, &set, tol) else {
                break;
            };
            let passes = kkt_residuals(qp, theta, &z, &set, &lambda).max() <= tol.kkt;
            // Correct the set: negative multipliers out, violated rows in
            // (both measured relative to their terms, as in `crate::kkt`).
            let gz = qp.g() * &z;
            let full = full_multipliers(qp.m(), &set, &lambda);
            let mut next: Vec<usize> = set
                .rows()
                .iter()
                .enumerate()
                .filter(|&(k, &row)| {
                    qp.row_kind(row) == RowKind::Equality
                        || lambda[k] >= 0.0
                        || multiplier_share(qp, row, lambda[k], &z, theta, &full)
                            <= tol.dual_feasibility
                })
                .map(|(_, &row)| row)
                .collect();
            next.extend((0..qp.m()).filter(|&i| {
                qp.row_kind(i) == RowKind::Inequality
                    && !set.contains(i)
                    && gz[i] - rhs[i] > tol.primal_feasibility * row_terms(qp, i, &z, theta)
            }));
            let next = ActiveSet::from_rows(next);
            if passes && next == set {
                return Some(classify(qp, theta, &rhs, z, &set, &lambda, tol));
            }
            if passes && passing.is_none() {
                passing = Some(classify(qp, theta, &rhs, z, &set, &lambda, tol));
            }
            if next == set {
                break;
            }
            set = next;
        }
    }
    passing
}

/// The exact KKT point of one set: z from the KKT system, lambda as
/// Clarabel's multipliers plus the least-norm correction that restores
/// stationarity at that z.
fn kkt_point(
    qp: &Mpqp,
    theta: &DVector<f64>,
    lambda_raw: &DVector<f64>,
    set: &ActiveSet,
    tol: &Tolerances,
) -> Option<(DVector<f64>, DVector<f64>)> {
    let n = qp.n();
    let k = set.len();
    let grad = gradient(qp, theta);
    let rhs = rhs(qp, theta);
    let mut kkt = DMatrix::zeros(n + k, n + k);
    kkt.view_mut((0, 0), (n, n)).copy_from(qp.h());
    let mut b = DVector::zeros(n + k);
    b.rows_mut(0, n).copy_from(&(-&grad));
    for (r, &row) in set.rows().iter().enumerate() {
        for j in 0..n {
            kkt[(n + r, j)] = qp.g()[(row, j)];
            kkt[(j, n + r)] = qp.g()[(row, j)];
        }
        b[n + r] = rhs[row];
    }
    // LU first; when the rows are linearly dependent (primal degeneracy,
    // LICQ fails) z is still unique and the minimum-norm solution of the
    // singular system gives it.
    let x = match kkt.clone().lu().solve(&b) {
        Some(x) => x,
        None => {
            let svd = kkt.svd(true, true);
            let cutoff = tol.linear_independence * svd.singular_values.max();
            svd.solve(&b, cutoff).ok()?
        }
    };
    if !x.iter().all(|v| v.is_finite()) {
        return None;
    }
    let z = x.rows(0, n).into_owned();
    // With LICQ the correction gives the unique lambda; without it, it
    // stays small and keeps the multipliers nonnegative, where the
    // minimum-norm solution of the singular system could make some negative.
    let lambda_ipm = DVector::from_iterator(k, set.rows().iter().map(|&row| lambda_raw[row]));
    if k == 0 {
        return Some((z, lambda_ipm));
    }
    let ga = DMatrix::from_fn(k, n, |r, j| qp.g()[(set.rows()[r], j)]);
    let residual = -(qp.h() * &z + &grad + ga.transpose() * &lambda_ipm);
    let svd = ga.transpose().svd(true, true);
    let cutoff = tol.linear_independence * svd.singular_values.max();
    let delta = svd.solve(&residual, cutoff).ok()?;
    Some((z, lambda_ipm + delta))
}

/// Active and weakly active rows at an exact KKT point (see [`polish`]).
fn classify(
    qp: &Mpqp,
    theta: &DVector<f64>,
    rhs: &DVector<f64>,
    z: DVector<f64>,
    set: &ActiveSet,
    lambda: &DVector<f64>,
    tol: &Tolerances,
) -> Polished {
    let lambda_full = full_multipliers(qp.m(), set, lambda);
    let gz = qp.g() * &z;
    let mut active_rows = Vec::new();
    let mut weak_rows = Vec::new();
    for i in qp.qp_rows() {
        let on_bound = (rhs[i] - gz[i]).abs() <= tol.active * row_terms(qp, i, &z, theta);
        let pushes = lambda_full[i] > 0.0
            && multiplier_share(qp, i, lambda_full[i], &z, theta, &lambda_full)
                > tol.dual_feasibility;
        if qp.row_kind(i) == RowKind::Equality || (set.contains(i) && pushes) {
            active_rows.push(i);
        } else if on_bound {
            weak_rows.push(i);
        }
    }
    Polished {
        z,
        lambda_full,
        active_set: ActiveSet::from_rows(active_rows),
        weakly_active: ActiveSet::from_rows(weak_rows),
    }
}

/// One-shot reference solve of QP(theta).
pub fn solve_reference(
    qp: &Mpqp,
    theta: &DVector<f64>,
    tol: &Tolerances,
) -> Result<ReferenceOutcome, VerifyError> {
    ReferenceSolver::new(qp, tol)?.solve(theta)
}

/// The upper triangle of a symmetric matrix in compressed sparse columns.
/// Zero entries are structural zeros and are left out; the diagonal of a
/// positive definite H is never zero.
fn upper_triangle_csc(h: &DMatrix<f64>) -> CscMatrix<f64> {
    let n = h.ncols();
    let mut colptr = Vec::with_capacity(n + 1);
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    colptr.push(0);
    for j in 0..n {
        for i in 0..=j {
            if h[(i, j)] != 0.0 {
                rowval.push(i);
                nzval.push(h[(i, j)]);
            }
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(n, n, colptr, rowval, nzval)
}

/// The listed rows of G (in that order) in compressed sparse columns.
fn rows_csc(g: &DMatrix<f64>, rows: &[usize]) -> CscMatrix<f64> {
    let n = g.ncols();
    let mut colptr = Vec::with_capacity(n + 1);
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    colptr.push(0);
    for j in 0..n {
        for (k, &i) in rows.iter().enumerate() {
            if g[(i, j)] != 0.0 {
                rowval.push(k);
                nzval.push(g[(i, j)]);
            }
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(rows.len(), n, colptr, rowval, nzval)
}

#[cfg(test)]
mod tests {
    use super::*;
    use empc::MpqpData;

    /// min 1/2 |z|^2 - theta'z  s.t.  z1 <= 1, z2 <= 1, z1 + z2 = c (row 2
    /// optional), theta in [-5, 5]^2.
    fn box_qp(with_equality: bool) -> Mpqp {
        let (g, w, s, eq) = if with_equality {
            (
                DMatrix::from_row_slice(3, 2, &[1.0, 0.0, 0.0, 1.0, 1.0, 1.0]),
                DVector::from_vec(vec![1.0, 1.0, 0.5]),
                DMatrix::zeros(3, 2),
                vec![2],
            )
        } else {
            (
                DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 1.0]),
                DVector::from_vec(vec![1.0, 1.0]),
                DMatrix::zeros(2, 2),
                vec![],
            )
        };
        let data = MpqpData {
            h: DMatrix::identity(2, 2),
            f: DVector::zeros(2),
            f_theta: -DMatrix::identity(2, 2),
            g,
            w,
            s_theta: s,
            equalities: eq,
            theta_a: DMatrix::from_row_slice(4, 2, &[1.0, 0.0, -1.0, 0.0, 0.0, 1.0, 0.0, -1.0]),
            theta_b: DVector::from_element(4, 5.0),
        };
        Mpqp::new(data, &Tolerances::default()).unwrap()
    }

    fn solved(outcome: ReferenceOutcome) -> ReferenceSolution {
        match outcome {
            ReferenceOutcome::Solved(s) => s,
            other => panic!("expected Solved, got {other:?}"),
        }
    }

    #[test]
    fn box_qp_known_solutions() {
        let tol = Tolerances::default();
        let qp = box_qp(false);
        let mut solver = ReferenceSolver::new(&qp, &tol).unwrap();
        // theta = (0.5, 3): z = (0.5, 1), row 1 active with lambda = 2.
        let theta = DVector::from_vec(vec![0.5, 3.0]);
        let s = solved(solver.solve(&theta).unwrap());
        assert!(
            (s.z[0] - 0.5).abs() < 1e-7 && (s.z[1] - 1.0).abs() < 1e-7,
            "{}",
            s.z
        );
        assert!((s.lambda_full[1] - 2.0).abs() < 1e-6);
        assert!(s.lambda_full[0].abs() < 1e-6);
        assert_eq!(s.active_set, ActiveSet::from_rows([1]));
        assert!(s.weakly_active.is_empty());
        assert!((s.objective - (0.5 * (0.25 + 1.0) - 0.25 - 3.0)).abs() < 1e-6);
        let r = kkt_residuals(
            &qp,
            &theta,
            &s.z,
            &s.active_set,
            &s.lambda_of(&s.active_set),
        );
        assert!(r.max() < tol.kkt, "{r:?}");
        // The same solver at another theta (update_q / update_b path).
        let theta = DVector::from_vec(vec![-2.0, 0.25]);
        let s = solved(solver.solve(&theta).unwrap());
        assert!((s.z[0] + 2.0).abs() < 1e-7 && (s.z[1] - 0.25).abs() < 1e-7);
        assert!(s.active_set.is_empty());
        assert_eq!(solver.solves(), 2);
    }

    #[test]
    fn weakly_active_row_is_reported_apart() {
        // theta1 = 1 puts z1 exactly on its bound with a zero multiplier.
        let tol = Tolerances::default();
        let qp = box_qp(false);
        let s = solved(solve_reference(&qp, &DVector::from_vec(vec![1.0, 0.0]), &tol).unwrap());
        assert!(s.polished);
        assert!(
            (s.z[0] - 1.0).abs() < 1e-12 && s.z[1].abs() < 1e-12,
            "{}",
            s.z
        );
        assert_eq!(s.weakly_active, ActiveSet::from_rows([0]));
        assert!(s.active_set.is_empty());
    }

    #[test]
    fn equality_row_uses_zero_cone() {
        let tol = Tolerances::default();
        let qp = box_qp(true);
        // z1 + z2 = 0.5 with z = theta projected: theta = (2, 0) gives
        // z = (1.25, -0.75) unconstrained by the bounds -> z1 <= 1 binds:
        // z = (1, -0.5), lambda_eq = theta2 - z2 = 0.5, lambda_0 = 2 - 1 - 0.5 = 0.5.
        let theta = DVector::from_vec(vec![2.0, 0.0]);
        let s = solved(solve_reference(&qp, &theta, &tol).unwrap());
        assert!(
            (s.z[0] - 1.0).abs() < 1e-7 && (s.z[1] + 0.5).abs() < 1e-7,
            "{}",
            s.z
        );
        assert_eq!(s.active_set, ActiveSet::from_rows([0, 2]));
        assert!((s.lambda_full[2] - 0.5).abs() < 1e-6);
        assert!((s.lambda_full[0] - 0.5).abs() < 1e-6);
    }

    #[test]
    fn infeasible_qp_and_parameter_row() {
        let tol = Tolerances::default();
        // z1 <= theta, -z1 <= -1 - theta... infeasible for every theta:
        // z1 <= theta and z1 >= theta + 1.
        let data = MpqpData {
            h: DMatrix::identity(1, 1),
            f: DVector::zeros(1),
            f_theta: DMatrix::zeros(1, 1),
            g: DMatrix::from_row_slice(3, 1, &[1.0, -1.0, 0.0]),
            w: DVector::from_vec(vec![0.0, -1.0, 1.0]),
            s_theta: DMatrix::from_row_slice(3, 1, &[1.0, -1.0, 1.0]),
            equalities: vec![],
            theta_a: DMatrix::from_row_slice(2, 1, &[1.0, -1.0]),
            theta_b: DVector::from_vec(vec![3.0, 3.0]),
        };
        let qp = Mpqp::new(data, &tol).unwrap();
        let mut solver = ReferenceSolver::new(&qp, &tol).unwrap();
        match solver.solve(&DVector::from_vec(vec![0.0])).unwrap() {
            ReferenceOutcome::Infeasible { status } => assert!(matches!(
                status,
                ReferenceStatus::PrimalInfeasible | ReferenceStatus::AlmostPrimalInfeasible
            )),
            other => panic!("expected Infeasible, got {other:?}"),
        }
        // Row 2 is 0 <= 1 + theta: violated at theta = -2 before any solve.
        match solver.solve(&DVector::from_vec(vec![-2.0])).unwrap() {
            ReferenceOutcome::Infeasible {
                status: ReferenceStatus::ParameterRowViolated { row, value },
            } => {
                assert_eq!(row, 2);
                assert!((value + 1.0).abs() < 1e-12);
            }
            other => panic!("expected ParameterRowViolated, got {other:?}"),
        }
        assert_eq!(solver.solves(), 1);
    }

    #[test]
    fn unconstrained_qp_solves() {
        let tol = Tolerances::default();
        let data = MpqpData {
            h: DMatrix::from_row_slice(2, 2, &[2.0, 0.5, 0.5, 1.0]),
            f: DVector::from_vec(vec![1.0, -1.0]),
            f_theta: DMatrix::zeros(2, 1),
            g: DMatrix::zeros(0, 2),
            w: DVector::zeros(0),
            s_theta: DMatrix::zeros(0, 1),
            equalities: vec![],
            theta_a: DMatrix::from_row_slice(2, 1, &[1.0, -1.0]),
            theta_b: DVector::from_vec(vec![1.0, 1.0]),
        };
        let qp = Mpqp::new(data, &tol).unwrap();
        let s = solved(solve_reference(&qp, &DVector::from_vec(vec![0.0]), &tol).unwrap());
        let exact = qp.h().clone().cholesky().unwrap().solve(&(-qp.f()));
        assert!((&s.z - exact).amax() < 1e-7);
    }

    #[test]
    fn wrong_theta_length_is_an_error() {
        let tol = Tolerances::default();
        let qp = box_qp(false);
        let err = solve_reference(&qp, &DVector::from_vec(vec![1.0]), &tol).unwrap_err();
        assert!(err.to_string().contains("theta"), "{err}");
    }
}
