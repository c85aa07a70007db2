//! The homotopy loop of the online active set strategy (Ferreau, Bock and
//! Diehl 2008, Algorithm "online active set strategy"; the paper's Algorithm 1).
//!
//! The call moves the data of the QP along a straight line from the current
//! point to the target: `g(tau) = f + F theta(tau)`, `b(tau) = w + S theta(tau)`.
//! For the active set in force, the optimum at the target (`z*`, `lambda*`)
//! is one O(n^2) solve with the updated factors, and the optimum at fraction
//! `t` of the remaining interval is `(1 - t) z + t z*` (the KKT solution is
//! affine in the data). The primal ratio test over inactive rows uses the
//! slacks `s + t (s* - s)`, the dual ratio test the active multipliers
//! `lambda + t (lambda* - lambda)`; both need O(m n) for `G z*`.
//!
//! The cold start ([`cold_start`]) and the step records are child modules
//! so that the solver's state stays private to this module tree.

use nalgebra::{DMatrix, DVector};

pub mod cold_start;
mod records;

use self::records::record;
use super::clock::{Clock, MonotonicClock};
use super::factorization::KktFactor;
use super::{
    Budget, Counters, Event, Homotopy, OassError, Ratio, Solution, SolverOptions, Status, Step,
};
use crate::active_set::ActiveSet;
use crate::mpqp::{Mpqp, RowKind};
use crate::tolerances::Tolerances;

/// The outcome of a call that keeps no step records ([`OnlineSolver::advance`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Advance {
    pub status: Status,
    pub changes: usize,
    pub counters: Counters,
}

/// An online solver for one mpQP: the current optimum, the updated KKT
/// factors and a preallocated workspace. One solver serves any number of
/// homotopy calls without allocating in the loop.
#[derive(Debug, Clone)]
pub struct OnlineSolver {
    qp: Mpqp,
    tol: Tolerances,
    options: SolverOptions,
    /// G' (n x m): row i of G is a contiguous column.
    gt: DMatrix<f64>,
    kinds: Vec<RowKind>,
    factor: KktFactor,
    initialized: bool,
    /// The current point: theta, z, multipliers (factor order), slacks
    /// `b(theta) - G z` of every row, and which rows are active.
    theta: DVector<f64>,
    z: DVector<f64>,
    lambda: DVector<f64>,
    slack: DVector<f64>,
    active: Vec<bool>,
    updates_since_refactorization: usize,
    /// The target of the call: `theta1 - theta`, `g(theta1)`, `b(theta1)`.
    dtheta: DVector<f64>,
    theta_target: DVector<f64>,
    g1: DVector<f64>,
    b1: DVector<f64>,
    /// Workspace.
    zstar: DVector<f64>,
    lamstar: DVector<f64>,
    slack_star: DVector<f64>,
    b_a: DVector<f64>,
    alpha: DVector<f64>,
    jg: DVector<f64>,
    y: DVector<f64>,
    /// The target's stationarity residual `H z* + g1 + G_A' lambda*`, and
    /// whether the factors changed since it was last checked.
    stationarity: DVector<f64>,
    factor_changed: bool,
    /// Zobrist hash of the active set, and the hashes of the sets visited
    /// since tau last advanced: a repeat is a cycle.
    set_hash: u64,
    chain_hashes: Vec<u64>,
    cycling: bool,
    order: Vec<usize>,
    solution: Solution,
}

/// A chosen blocking event of one iteration.
#[derive(Debug, Clone, Copy)]
enum Blocking {
    Primal { row: usize, t: f64 },
    Dual { pos: usize, t: f64 },
}

impl OnlineSolver {
    /// A solver for `qp` (cloned) with the default options. Factors H once.
    pub fn new(qp: &Mpqp, tol: Tolerances) -> Self {
        Self::with_options(qp, tol, SolverOptions::default())
    }

    /// A solver with explicit options.
    pub fn with_options(qp: &Mpqp, tol: Tolerances, options: SolverOptions) -> Self {
        let (n, m, p) = (qp.n(), qp.m(), qp.p());
        let factor = KktFactor::new(qp.h()).expect("Mpqp::new checked H positive definite");
        Self {
            gt: qp.g().transpose(),
            kinds: qp.row_kinds().to_vec(),
            qp: qp.clone(),
            tol,
            options,
            factor,
            initialized: false,
            theta: DVector::zeros(p),
            z: DVector::zeros(n),
            lambda: DVector::zeros(n),
            slack: DVector::zeros(m),
            active: vec![false; m],
            updates_since_refactorization: 0,
            dtheta: DVector::zeros(p),
            theta_target: DVector::zeros(p),
            g1: DVector::zeros(n),
            b1: DVector::zeros(m),
            zstar: DVector::zeros(n),
            lamstar: DVector::zeros(n),
            slack_star: DVector::zeros(m),
            b_a: DVector::zeros(n),
            alpha: DVector::zeros(n),
            jg: DVector::zeros(n),
            y: DVector::zeros(n),
            stationarity: DVector::zeros(n),
            factor_changed: true,
            set_hash: 0,
            chain_hashes: Vec::with_capacity(2 * (m + 1)),
            cycling: false,
            order: Vec::with_capacity(n),
            solution: Solution {
                active_set: ActiveSet::empty(),
                z: DVector::zeros(n),
                lambda: DVector::zeros(0),
                theta: DVector::zeros(p),
            },
        }
    }

    pub fn qp(&self) -> &Mpqp {
        &self.qp
    }
    pub fn tolerances(&self) -> &Tolerances {
        &self.tol
    }
    pub fn options(&self) -> &SolverOptions {
        &self.options
    }
    pub fn set_options(&mut self, options: SolverOptions) {
        self.options = options;
    }
    /// True after a successful cold start (and until a failed one).
    pub fn is_initialized(&self) -> bool {
        self.initialized
    }

    /// The current optimum (meaningful once [`OnlineSolver::is_initialized`]).
    pub fn solution(&self) -> &Solution {
        &self.solution
    }

    /// How far the updated factors are from reconstructing the KKT matrix
    /// (see [`KktFactor::reconstruction_error`]); O(n^3), for tests.
    pub fn factor_reconstruction_error(&self) -> f64 {
        self.factor.reconstruction_error(self.qp.h(), &self.gt)
    }

    /// Follows the straight line from the current theta to `theta_target`,
    /// recording every step. A time limit in `budget` is measured by the
    /// machine's monotonic clock.
    pub fn homotopy(
        &mut self,
        theta_target: &DVector<f64>,
        budget: Budget,
    ) -> Result<Homotopy, OassError> {
        let mut clock = budget.max_time.map(|_| MonotonicClock::start());
        self.homotopy_impl(
            theta_target,
            budget,
            clock.as_mut().map(|c| c as &mut dyn Clock),
        )
    }

    /// [`OnlineSolver::homotopy`] with the time limit measured by `clock`
    /// (read only when `budget.max_time` is set).
    pub fn homotopy_with_clock(
        &mut self,
        theta_target: &DVector<f64>,
        budget: Budget,
        clock: &mut dyn Clock,
    ) -> Result<Homotopy, OassError> {
        self.homotopy_impl(theta_target, budget, Some(clock))
    }

    fn homotopy_impl(
        &mut self,
        theta_target: &DVector<f64>,
        budget: Budget,
        clock: Option<&mut dyn Clock>,
    ) -> Result<Homotopy, OassError> {
        self.begin(theta_target)?;
        let mut steps = Vec::new();
        let mut counters = Counters::default();
        let (status, changes) = self.run(budget, Some(&mut steps), &mut counters, clock)?;
        self.sync_solution();
        Ok(Homotopy {
            steps,
            status,
            changes,
            counters,
        })
    }

    /// The same path as [`OnlineSolver::homotopy`] without step records: the
    /// allocation-free form for closed loops and benchmarks.
    pub fn advance(
        &mut self,
        theta_target: &DVector<f64>,
        budget: Budget,
    ) -> Result<Advance, OassError> {
        let mut clock = budget.max_time.map(|_| MonotonicClock::start());
        self.advance_impl(
            theta_target,
            budget,
            clock.as_mut().map(|c| c as &mut dyn Clock),
        )
    }

    /// [`OnlineSolver::advance`] with the time limit measured by `clock`
    /// (read only when `budget.max_time` is set).
    pub fn advance_with_clock(
        &mut self,
        theta_target: &DVector<f64>,
        budget: Budget,
        clock: &mut dyn Clock,
    ) -> Result<Advance, OassError> {
        self.advance_impl(theta_target, budget, Some(clock))
    }

    fn advance_impl(
        &mut self,
        theta_target: &DVector<f64>,
        budget: Budget,
        clock: Option<&mut dyn Clock>,
    ) -> Result<Advance, OassError> {
        self.begin(theta_target)?;
        let mut counters = Counters::default();
        let (status, changes) = self.run(budget, None, &mut counters, clock)?;
        self.sync_solution();
        Ok(Advance {
            status,
            changes,
            counters,
        })
    }

    /// Checks the target and sets the call's data `g(theta1)`, `b(theta1)`.
    fn begin(&mut self, theta_target: &DVector<f64>) -> Result<(), OassError> {
        if !self.initialized {
            return Err(OassError::NotInitialized);
        }
        self.qp.check_theta(theta_target)?;
        self.dtheta.copy_from(theta_target);
        self.dtheta -= &self.theta;
        self.set_target_data(theta_target);
        Ok(())
    }

    fn set_target_data(&mut self, theta_target: &DVector<f64>) {
        self.theta_target.copy_from(theta_target);
        self.g1.copy_from(self.qp.f());
        self.g1.gemv(1.0, self.qp.f_theta(), theta_target, 1.0);
        self.b1.copy_from(self.qp.w());
        self.b1.gemv(1.0, self.qp.s_theta(), theta_target, 1.0);
    }

    /// The optimum at the target data for the active set in force: `z*`,
    /// `lambda*` (factor order) and the slacks `s* = b1 - G z*`.
    fn target_solution(&mut self) {
        let k = self.factor.len();
        for (p, &row) in self.factor.rows().iter().enumerate() {
            self.b_a[p] = self.b1[row];
        }
        debug_assert!(k <= self.b_a.len());
        self.factor.solve(
            &self.g1,
            &self.b_a,
            &mut self.zstar,
            &mut self.lamstar,
            &mut self.jg,
            &mut self.y,
        );
        self.slack_star.copy_from(&self.b1);
        self.slack_star.gemv_tr(-1.0, &self.gt, &self.zstar, 1.0);
    }

    /// Rebuilds the factors of the active set from `L^-T`, without
    /// allocating ([`KktFactor::refactorize`]).
    fn refactorize(&mut self, counters: &mut Counters) {
        self.factor.refactorize(&self.gt);
        self.updates_since_refactorization = 0;
        counters.refactorizations += 1;
    }

    /// Copies the current point (theta, which `run` has already moved to the
    /// point reached, z and the multipliers) into the public solution, rows
    /// sorted.
    fn sync_solution(&mut self) {
        let rows = self.factor.rows();
        self.order.clear();
        self.order.extend(0..rows.len());
        self.order.sort_unstable_by_key(|&p| rows[p]);
        self.solution.active_set = ActiveSet::from_rows(self.order.iter().map(|&p| rows[p]));
        self.solution.lambda =
            DVector::from_iterator(rows.len(), self.order.iter().map(|&p| self.lambda[p]));
        self.solution.z.copy_from(&self.z);
        self.solution.theta.copy_from(&self.theta);
    }

    /// Primal ratio test: the first inactive row (inequality or
    /// parameter-only) whose slack reaches zero before the target.
    fn primal_ratio(&self) -> Option<(usize, f64)> {
        let mut best: Option<(usize, f64, f64)> = None;
        for i in 0..self.kinds.len() {
            if self.active[i]
                || !matches!(self.kinds[i], RowKind::Inequality | RowKind::ParameterOnly)
            {
                continue;
            }
            let num = self.slack[i].max(0.0);
            let den = num - self.slack_star[i];
            if !self.tol.is_blocking(num, den) {
                continue;
            }
            let t = num / den;
            if t >= 1.0 {
                continue;
            }
            // Ties: the row approached fastest (per unit row norm), then the
            // smallest index: deterministic, and the steepest row is the one
            // a dual method would pick. Once a cycle is detected, the
            // smallest index only (Murty's least-index rule).
            let rate = den / self.qp.row_norm(i).max(f64::MIN_POSITIVE);
            best = match best {
                None => Some((i, t, rate)),
                Some((bi, bt, br)) => {
                    if self.tol.is_tie(t, bt) {
                        if rate > br && !self.cycling {
                            Some((i, t.min(bt), rate))
                        } else {
                            Some((bi, t.min(bt), br))
                        }
                    } else if t < bt {
                        Some((i, t, rate))
                    } else {
                        Some((bi, bt, br))
                    }
                }
            };
        }
        best.map(|(i, t, _)| (i, t))
    }

    /// Dual ratio test: the first active inequality row whose multiplier
    /// reaches zero before the target (position in factor order).
    fn dual_ratio(&self) -> Option<(usize, f64)> {
        let mut best: Option<(usize, f64)> = None;
        let rows = self.factor.rows();
        for (p, &row) in rows.iter().enumerate() {
            if self.kinds[row] == RowKind::Equality {
                continue;
            }
            let num = self.lambda[p].max(0.0);
            let den = num - self.lamstar[p];
            if !self.tol.is_blocking(num, den) {
                continue;
            }
            let t = num / den;
            if t >= 1.0 {
                continue;
            }
            best = match best {
                None => Some((p, t)),
                Some((bp, bt)) => {
                    if (t < bt && !self.tol.is_tie(t, bt))
                        || (self.tol.is_tie(t, bt) && row < rows[bp])
                    {
                        Some((p, t.min(bt)))
                    } else {
                        Some((bp, bt))
                    }
                }
            };
        }
        best
    }

    /// The homotopy loop from tau = 0 (the current point) toward the target
    /// data `g1`, `b1`. Returns the status and the number of changes.
    /// `clock` measures `budget.max_time` (no limit without one).
    fn run(
        &mut self,
        budget: Budget,
        mut steps: Option<&mut Vec<Step>>,
        counters: &mut Counters,
        clock: Option<&mut dyn Clock>,
    ) -> Result<(Status, usize), OassError> {
        let (n, m) = (self.qp.n(), self.qp.m());
        let max_steps = self.options.max_steps.unwrap_or(10 * (m + n) + 10);
        let rotations_before = self.factor.rotations();
        self.clear_chain();
        // The deadline: the clock is read at the start and between steps.
        let mut deadline = match (budget.max_time, clock) {
            (Some(limit), Some(clock)) => {
                let start = clock.elapsed();
                Some((clock, start, limit))
            }
            _ => None,
        };
        let mut tau = 0.0_f64;
        let mut changes = 0usize;
        let mut iterations = 0usize;
        let status = loop {
            // 0. Time budget, between steps: stop where the last step ended
            //    (optimal there for the active set in force).
            if iterations > 0 {
                if let Some((clock, start, limit)) = deadline.as_mut() {
                    if clock.elapsed().saturating_sub(*start) >= *limit {
                        record(&mut steps, || {
                            self.step_record(tau, tau, Event::Interrupted, None, None)
                        });
                        break Status::DeadlinePassed { at_tau: tau };
                    }
                }
            }
            iterations += 1;
            counters.steps += 1;
            if counters.steps > max_steps {
                return Err(OassError::StepLimit { steps: max_steps });
            }
            // 1. Optimum at the target for the active set in force.
            self.target_solution();
            // 2. Ratio tests; ties go to the removal.
            let primal = self.primal_ratio();
            let dual = self.dual_ratio();
            if self.cycling {
                counters.least_index_steps += 1;
            }
            // 3. No blocking row before the target: take the full step.
            let Some(blocking) = self.choose_blocking(primal, dual) else {
                self.accept_target(counters);
                record(&mut steps, || {
                    self.step_record(tau, 1.0, Event::Reached, None, None)
                });
                tau = 1.0;
                break Status::Reached;
            };
            let t = match blocking {
                Blocking::Primal { t, .. } | Blocking::Dual { t, .. } => t,
            };
            // The ratios in the caller's tau, named before the set changes.
            let ratio = |t: f64, row: usize| Ratio {
                row,
                tau: tau + t * (1.0 - tau),
            };
            let primal_ratio = primal.map(|(row, t)| ratio(t, row));
            let dual_ratio = dual.map(|(pos, t)| ratio(t, self.factor.rows()[pos]));
            // 4. Move to the blocking point; the active set stays optimal there.
            let tau_to = (tau + t * (1.0 - tau)).min(1.0);
            self.z.axpy(t, &self.zstar, 1.0 - t);
            let k = self.factor.len();
            for p in 0..k {
                self.lambda[p] += t * (self.lamstar[p] - self.lambda[p]);
            }
            self.slack.axpy(t, &self.slack_star, 1.0 - t);
            if self.tol.is_tie(tau_to, tau) {
                counters.zero_length_steps += 1;
            } else {
                self.clear_chain();
            }
            match blocking {
                Blocking::Primal { row, .. } => self.slack[row] = 0.0,
                Blocking::Dual { pos, .. } => self.lambda[pos] = 0.0,
            }
            let step = |solver: &Self, event| {
                solver.step_record(tau, tau_to, event, primal_ratio, dual_ratio)
            };
            // 5. Budget: stop at the blocking point, which is optimal.
            let needed = match blocking {
                Blocking::Dual { .. } => 1,
                Blocking::Primal { row, .. } => {
                    let proj = self.factor.project(self.gt.column(row).as_slice());
                    if self.tol.is_dependent(proj.residual, proj.norm) {
                        2
                    } else {
                        1
                    }
                }
            };
            if budget.max_changes.is_some_and(|max| changes + needed > max) {
                record(&mut steps, || step(self, Event::Interrupted));
                tau = tau_to;
                break Status::BudgetSpent { at_tau: tau };
            }
            // 6. Change the active set.
            match blocking {
                Blocking::Dual { pos, .. } => {
                    let row = self.factor.rows()[pos];
                    record(&mut steps, || step(self, Event::Removed { row }));
                    self.remove_position(pos);
                    self.note_change(counters);
                    counters.removed += 1;
                    changes += 1;
                }
                Blocking::Primal { row, .. } if needed == 1 => {
                    record(&mut steps, || step(self, Event::Added { row }));
                    // The projection of step 5 is still in the factor.
                    self.add_row(row, 0.0);
                    self.note_change(counters);
                    counters.added += 1;
                    changes += 1;
                }
                Blocking::Primal { row, .. } => {
                    // 7. Dependent row: exchange, or infeasible beyond tau_to.
                    let Some((out_pos, s)) = self.exchange_candidate() else {
                        let rows = self.dependence_rows(row);
                        record(&mut steps, || {
                            step(self, Event::Infeasible { rows: rows.clone() })
                        });
                        tau = tau_to;
                        break Status::Infeasible { at_tau: tau, rows };
                    };
                    let out_row = self.factor.rows()[out_pos];
                    record(&mut steps, || step(self, Event::Added { row }));
                    let k = self.factor.len();
                    for p in 0..k {
                        self.lambda[p] -= s * self.alpha[p];
                    }
                    self.lambda[out_pos] = 0.0;
                    record(&mut steps, || self.exchange_record(tau_to, row, s, out_row));
                    self.remove_position(out_pos);
                    self.factor.project(self.gt.column(row).as_slice());
                    self.add_row(row, s);
                    // One visited set for the two changes.
                    self.note_change(counters);
                    counters.exchanges += 1;
                    counters.added += 1;
                    counters.removed += 1;
                    changes += 2;
                }
            }
            tau = tau_to;
            // 8. Refactorize on schedule to bound the drift of the updates.
            self.updates_since_refactorization += 1;
            if self.updates_since_refactorization >= self.options.refactorization_interval {
                self.refactorize(counters);
            }
        };
        if status == Status::Reached {
            // Exactly the target, not theta + 1.0 * (target - theta).
            self.theta.copy_from(&self.theta_target);
        } else {
            self.theta.axpy(tau, &self.dtheta, 1.0);
        }
        counters.rotations += self.factor.rotations() - rotations_before;
        Ok((status, changes))
    }

    /// The blocking event of an iteration from the two ratio tests: the
    /// earlier one, a removal on a tie; once a cycle is detected, the least
    /// row index over both tests on a tie.
    fn choose_blocking(
        &self,
        primal: Option<(usize, f64)>,
        dual: Option<(usize, f64)>,
    ) -> Option<Blocking> {
        match (primal, dual) {
            (None, None) => None,
            (Some((row, t)), None) => Some(Blocking::Primal { row, t }),
            (None, Some((pos, t))) => Some(Blocking::Dual { pos, t }),
            (Some((row, tp)), Some((pos, td))) => {
                let tie = self.tol.is_tie(td, tp);
                if tie && self.cycling {
                    if self.factor.rows()[pos] < row {
                        Some(Blocking::Dual { pos, t: td })
                    } else {
                        Some(Blocking::Primal { row, t: tp })
                    }
                } else if td < tp || tie {
                    Some(Blocking::Dual { pos, t: td })
                } else {
                    Some(Blocking::Primal { row, t: tp })
                }
            }
        }
    }

    /// Takes the target optimum; refactorizes when the active rows' residual
    /// or the stationarity residual shows that the updated factors drifted
    /// (the multipliers can drift while the active rows still hold).
    fn accept_target(&mut self, counters: &mut Counters) {
        // Stationarity is checked when the factors changed since the last
        // check (it costs a product with H; a call that changed nothing
        // keeps the factors the last check accepted).
        let drifted = self.active_residual_too_large()
            || (self.factor_changed && self.stationarity_too_large());
        if drifted {
            self.refactorize(counters);
            self.target_solution();
        }
        self.factor_changed = false;
        self.z.copy_from(&self.zstar);
        let k = self.factor.len();
        for p in 0..k {
            self.lambda[p] = self.lamstar[p];
        }
        self.slack.copy_from(&self.slack_star);
    }

    /// `|H z* + g1 + G_A' lambda*|` beyond `refactorization` relative to
    /// the gradient, as the KKT check scales it. Allocation-free.
    fn stationarity_too_large(&mut self) -> bool {
        self.stationarity.copy_from(&self.g1);
        self.stationarity.gemv(1.0, self.qp.h(), &self.zstar, 1.0);
        for (p, &row) in self.factor.rows().iter().enumerate() {
            self.stationarity
                .axpy(self.lamstar[p], &self.gt.column(row), 1.0);
        }
        self.stationarity.amax() > self.tol.refactorization * self.g1.amax().max(1.0)
    }

    fn active_residual_too_large(&self) -> bool {
        self.factor.rows().iter().any(|&row| {
            let scale = Tolerances::row_scale(self.qp.row_norm(row), self.b1[row]);
            self.slack_star[row].abs() > self.tol.refactorization * scale
        })
    }

    /// Appends `row`, whose projection is the last one the factor computed
    /// and is independent of the active rows, with multiplier `lambda`.
    fn add_row(&mut self, row: usize, lambda: f64) {
        self.factor_changed = true;
        let k = self.factor.len();
        self.factor.add_projected(row);
        self.lambda[k] = lambda;
        self.active[row] = true;
        self.set_hash ^= zobrist(row);
    }

    /// Drops the active row at factor position `pos` and its multiplier.
    fn remove_position(&mut self, pos: usize) {
        self.factor_changed = true;
        let row = self.factor.rows()[pos];
        let k = self.factor.len();
        self.factor.remove(pos);
        for p in pos..(k - 1) {
            self.lambda[p] = self.lambda[p + 1];
        }
        self.active[row] = false;
        self.set_hash ^= zobrist(row);
    }

    /// Starts a new run of zero-length steps at the current active set.
    fn clear_chain(&mut self) {
        self.chain_hashes.clear();
        self.chain_hashes.push(self.set_hash);
        self.cycling = false;
    }

    /// Notes the active set after a change made at the current tau; a set
    /// seen before at this tau means the ratio tests cycle, and (with the
    /// guard on) ties are broken by the least row index from now until tau
    /// advances.
    fn note_change(&mut self, counters: &mut Counters) {
        if self.chain_hashes.contains(&self.set_hash) && self.options.anti_cycling {
            if !self.cycling {
                counters.cycles_detected += 1;
            }
            self.cycling = true;
        }
        self.chain_hashes.push(self.set_hash);
    }

    /// Resets the active-set hash (the factor was reset).
    fn reset_hash(&mut self) {
        self.set_hash = 0;
    }

    /// After a dependent projection: `alpha` with `a = N alpha`, and the
    /// active inequality row whose multiplier `lambda_p - s alpha_p` reaches
    /// zero first as the new multiplier s grows (ties: smallest row).
    fn exchange_candidate(&mut self) -> Option<(usize, f64)> {
        self.factor.dependence(&mut self.alpha);
        let rows = self.factor.rows();
        let k = rows.len();
        let scale = 1.0_f64.max(self.alpha.rows(0, k).amax());
        let mut best: Option<(usize, f64)> = None;
        for p in 0..k {
            if self.kinds[rows[p]] == RowKind::Equality
                || self.tol.is_dependent(self.alpha[p], scale)
            {
                continue;
            }
            let s = self.lambda[p].max(0.0) / self.alpha[p];
            best = match best {
                None => Some((p, s)),
                Some((bp, bs)) => {
                    if (s < bs && !self.tol.is_tie(s, bs))
                        || (self.tol.is_tie(s, bs) && rows[p] < rows[bp])
                    {
                        Some((p, s.min(bs)))
                    } else {
                        Some((bp, bs))
                    }
                }
            };
        }
        best
    }

    /// The blocking row and the active rows it depends on.
    fn dependence_rows(&self, row: usize) -> Vec<usize> {
        let rows = self.factor.rows();
        let k = rows.len();
        let scale = 1.0_f64.max(self.alpha.rows(0, k).amax());
        let mut out: Vec<usize> = (0..k)
            .filter(|&p| !self.tol.is_dependent(self.alpha[p].abs(), scale))
            .map(|p| rows[p])
            .collect();
        out.push(row);
        out.sort_unstable();
        out
    }
}

/// A fixed pseudo-random key per row (splitmix64), so that the XOR of the
/// keys of the active rows identifies the set with high probability.
fn zobrist(row: usize) -> u64 {
    let mut x = (row as u64).wrapping_add(0x9E37_79B9_7F4A_7C15);
    x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    x ^ (x >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mpqp::tests::small;

    #[test]
    fn breakpoint_of_the_small_problem() {
        // min 1/2|z|^2 + theta (z1 - z2), z <= 1: z = (-theta, theta), so on
        // theta: 0 -> 2 row 1 (z2 <= 1) enters at theta = 1, tau = 0.5.
        let tol = Tolerances::default();
        let qp = Mpqp::new(small(), &tol).unwrap();
        let mut solver = OnlineSolver::new(&qp, tol);
        solver.cold_start(&DVector::from_vec(vec![0.0])).unwrap();
        let h = solver
            .homotopy(&DVector::from_vec(vec![2.0]), Budget::unlimited())
            .unwrap();
        assert_eq!(h.steps[0].event, Event::Added { row: 1 });
        assert!((h.steps[0].tau_to - 0.5).abs() < 1e-15);
        assert_eq!(h.steps[0].primal_ratio.map(|r| r.row), Some(1));
        assert_eq!(h.status, Status::Reached);
        assert_eq!(solver.solution().active_set, ActiveSet::from_rows([1]));
        // z = (-2, 1), lambda = theta - 1 = 1.
        assert!((solver.solution().z[0] + 2.0).abs() < 1e-14);
        assert!((solver.solution().lambda[0] - 1.0).abs() < 1e-14);
        assert!(solver.factor_reconstruction_error() < 1e-14);
    }

    #[test]
    fn homotopy_needs_a_cold_start_and_a_valid_target() {
        let tol = Tolerances::default();
        let qp = Mpqp::new(small(), &tol).unwrap();
        let mut solver = OnlineSolver::new(&qp, tol);
        let target = DVector::from_vec(vec![0.5]);
        assert_eq!(
            solver.advance(&target, Budget::unlimited()).unwrap_err(),
            OassError::NotInitialized
        );
        solver.cold_start(&target).unwrap();
        let bad = DVector::from_vec(vec![0.5, 1.0]);
        assert!(matches!(
            solver.advance(&bad, Budget::unlimited()),
            Err(OassError::Problem(_))
        ));
        assert!(solver.advance(&target, Budget::unlimited()).is_ok());
    }
}
