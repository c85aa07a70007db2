//! The paper's computation comparison re-timed on the QPs of one closed-loop
//! run (all strategies apply the same control, so they solve the same QPs:
//! theta = 0 at t = 0, then the queues measured at each cycle end):
//!
//! - `mpc`: the online solver's cold start (qpOASES' homotopy from an
//!   auxiliary QP, reusing the factor of H),
//! - `primal`: the "traditional" primal active-set method started cold from a
//!   phase-1 point ([`crate::oass::primal`]), the paper's Matlab baseline,
//! - `oass`: the homotopy from the previous QP's optimum,
//! - any further cold solver the caller passes (the CLI passes Clarabel).
//!
//! Each QP is solved `repetitions` times by each solver (from the same
//! starting state); the time of a QP is the minimum and the mean over the
//! repetitions. Change counts are exact and reported separately.

use std::time::Instant;

use nalgebra::DVector;
use serde::Serialize;

use super::closed_loop::TrafficError;
use crate::mpqp::Mpqp;
use crate::oass::primal::primal_active_set_solve;
use crate::oass::{Budget, OnlineSolver, Status};
use crate::tolerances::Tolerances;

/// One solver's figures over the QPs (cycle 0, a cold start for all, left out).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BaselineRow {
    pub solver: String,
    /// Mean over the QPs of the per-QP minimum, and of the per-QP mean (ms).
    pub min_ms_mean: f64,
    pub mean_ms_mean: f64,
    /// Largest per-QP mean (ms).
    pub mean_ms_max: f64,
    /// Mean active-set changes (or iterations, for interior-point solvers) per QP.
    pub work_mean: f64,
    /// What `work_mean` counts.
    pub work: String,
}

/// A cold solve of QP(theta) returning its work count.
pub type ColdSolve<'a> = Box<dyn FnMut(&DVector<f64>) -> Result<usize, String> + 'a>;

/// A further cold solver: its name, what its work count counts, and a solve
/// returning that count.
pub struct ExtraSolver<'a> {
    pub name: String,
    pub work: String,
    pub solve: ColdSolve<'a>,
}

/// Times `solve` `repetitions` times: (min, mean) in ms, and its last result.
fn repeat<T>(repetitions: usize, mut solve: impl FnMut() -> T) -> (f64, f64, T) {
    let mut times = Vec::with_capacity(repetitions);
    let mut out = None;
    for _ in 0..repetitions {
        let start = Instant::now();
        let r = solve();
        times.push(start.elapsed().as_secs_f64() * 1e3);
        out = Some(r);
    }
    let min = times.iter().copied().fold(f64::INFINITY, f64::min);
    let mean = times.iter().sum::<f64>() / times.len() as f64;
    (min, mean, out.expect("repetitions >= 1"))
}

struct Accumulator {
    min: Vec<f64>,
    mean: Vec<f64>,
    work: Vec<usize>,
}

impl Accumulator {
    fn new() -> Self {
        Self {
            min: Vec::new(),
            mean: Vec::new(),
            work: Vec::new(),
        }
    }
    fn push(&mut self, (min, mean): (f64, f64), work: usize) {
        self.min.push(min);
        self.mean.push(mean);
        self.work.push(work);
    }
    fn row(&self, solver: &str, work: &str) -> BaselineRow {
        let avg = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
        BaselineRow {
            solver: solver.into(),
            min_ms_mean: avg(&self.min),
            mean_ms_mean: avg(&self.mean),
            mean_ms_max: self.mean.iter().copied().fold(0.0, f64::max),
            work_mean: self.work.iter().sum::<usize>() as f64 / self.work.len().max(1) as f64,
            work: work.into(),
        }
    }
}

/// Times every solver on the QPs at `thetas` (the first is the cold start of
/// cycle 0 and is not counted), `repetitions` >= 1 times each.
pub fn time_baselines(
    qp: &Mpqp,
    thetas: &[DVector<f64>],
    repetitions: usize,
    tol: &Tolerances,
    extra: &mut [ExtraSolver<'_>],
) -> Result<Vec<BaselineRow>, TrafficError> {
    if repetitions == 0 {
        return Err(
            crate::error::ProblemError::invalid("repetitions", "must be at least 1").into(),
        );
    }
    let fail = |cycle: usize, reason: String| TrafficError::Solver { cycle, reason };
    let mut warm = OnlineSolver::new(qp, *tol);
    let mut cold = OnlineSolver::new(qp, *tol);
    let (mut mpc, mut primal, mut oass) =
        (Accumulator::new(), Accumulator::new(), Accumulator::new());
    let mut others: Vec<Accumulator> = extra.iter().map(|_| Accumulator::new()).collect();
    for (cycle, theta) in thetas.iter().enumerate() {
        if cycle == 0 {
            warm.cold_start(theta)
                .map_err(|e| fail(cycle, e.to_string()))?;
            continue;
        }
        let (min, mean, c) = repeat(repetitions, || cold.cold_start(theta));
        let c = c.map_err(|e| fail(cycle, e.to_string()))?;
        mpc.push((min, mean), c.changes);
        let (min, mean, p) = repeat(repetitions, || primal_active_set_solve(qp, theta, tol));
        let (_, counters) = p.map_err(|e| fail(cycle, e.to_string()))?;
        primal.push((min, mean), counters.changes());
        // The warm start repeats from the same previous optimum.
        let start = warm.clone();
        let (min, mean, w) = repeat(repetitions, || {
            warm.clone_from(&start);
            warm.advance(theta, Budget::unlimited())
        });
        let w = w.map_err(|e| fail(cycle, e.to_string()))?;
        if w.status != Status::Reached {
            return Err(fail(cycle, format!("oass ended with {:?}", w.status)));
        }
        oass.push((min, mean), w.changes);
        for (solver, acc) in extra.iter_mut().zip(others.iter_mut()) {
            let (min, mean, r) = repeat(repetitions, || (solver.solve)(theta));
            let work = r.map_err(|e| fail(cycle, format!("{}: {e}", solver.name)))?;
            acc.push((min, mean), work);
        }
    }
    let mut rows = vec![
        mpc.row("mpc (cold homotopy)", "changes"),
        primal.row("primal active set (cold, phase 1)", "changes"),
        oass.row("oass", "changes"),
    ];
    for (solver, acc) in extra.iter().zip(&others) {
        rows.push(acc.row(&solver.name, &solver.work));
    }
    Ok(rows)
}

/// The rows as markdown with both ratio kinds against oass: time (from the
/// minima and from the means) and active-set changes.
pub fn baseline_table(rows: &[BaselineRow]) -> String {
    let oass = rows.iter().find(|r| r.solver == "oass");
    let mut md = String::from(
        "| solver | ms per QP, min | ms per QP, mean | max of means | work per QP | oass / solver, time (min) | (mean) | oass / solver, changes |\n|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let (ratio_min, ratio_mean, ratio_changes) = match oass {
            Some(o) => (
                format!("{:.4}", o.min_ms_mean / r.min_ms_mean),
                format!("{:.4}", o.mean_ms_mean / r.mean_ms_mean),
                if r.work == "changes" && r.work_mean > 0.0 {
                    format!("{:.4}", o.work_mean / r.work_mean)
                } else {
                    "-".into()
                },
            ),
            None => ("-".into(), "-".into(), "-".into()),
        };
        md.push_str(&format!(
            "| {} | {:.4} | {:.4} | {:.4} | {:.2} {} | {ratio_min} | {ratio_mean} | {ratio_changes} |\n",
            r.solver, r.min_ms_mean, r.mean_ms_mean, r.mean_ms_max, r.work_mean, r.work
        ));
    }
    md
}
