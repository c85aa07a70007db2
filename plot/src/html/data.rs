//! What the page embeds: the partition as exported, region colours, and per
//! saved trace the trace itself, the verifier's verdict and the OASS change
//! counts of the real-time variant.
//!
//! Real-time variant (Zou, Lu and Li, Section 3.2, Algorithm 2 on a fixed
//! path): the segment from theta_from to theta_to is cut at tau = k / n_s,
//! k = 1..n_s; the online solver starts at the optimum of QP(theta_from) and
//! runs one homotopy per sub-path, each from where the previous one ended.
//! Only the last sub-path's changes delay the control action; the page sets
//! these counts beside the crossings it finds in each interval.

use empc::oass::{Budget, OnlineSolver, Status};
use empc::trace::{Trace, TraceEvent};
use empc::{MpqpFile, Tolerances};
use empc_regions::Partition;
use empc_verify::partition::check_trace_regions;
use empc_verify::{check_trace, ReferenceSolver, Report, VerifyError};
use serde::Serialize;
use serde_json::{json, Value};

/// The format tag of the embedded data block.
pub const PAGE_DATA_FORMAT: &str = "empc-html-data-v1";

/// The verifier's verdict on one trace.
#[derive(Debug, Clone, Serialize)]
pub struct Verdict {
    pub ok: bool,
    /// Evaluations of all checks, and how many failed.
    pub checked: usize,
    pub failed: usize,
    /// One line for the page.
    pub summary: String,
    /// The report in its documented JSON shape.
    pub report: Value,
}

impl Verdict {
    /// Condenses a report into a verdict.
    pub fn from_report(report: &Report) -> Self {
        let checked = report.checks().values().map(|c| c.checked).sum();
        let failed = report.checks().values().map(|c| c.failed).sum();
        let summary = match report.failures().first() {
            None => format!(
                "verified: all {checked} checks passed (KKT, Clarabel reference, continuity, events, termination, region transitions)"
            ),
            Some(f) => format!(
                "FAILED: {failed} of {checked} checks failed; first: {} at {}: {} (found {}, expected {})",
                f.check, f.location, f.message, f.found, f.expected
            ),
        };
        Self {
            ok: report.ok(),
            checked,
            failed,
            summary,
            report: report.to_json(),
        }
    }
}

/// OASS changes per sample interval of the real-time variant.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SplitCounts {
    pub ns: usize,
    /// Active-set changes of the homotopy on sub-path k (k = 0..ns).
    pub changes: Vec<usize>,
    /// `reached`, or why the split run stopped early.
    pub status: String,
}

/// One saved trace and what Rust found about it.
#[derive(Debug, Clone, Serialize)]
pub struct TraceData {
    /// The file name, as the page lists it.
    pub name: String,
    pub trace: Trace,
    pub verdict: Verdict,
    /// `None` when the online solver could not start at theta_from.
    pub split: Option<SplitCounts>,
    /// The changes the trace records, in order: what the page's geometric
    /// crossings should reproduce.
    pub events: Vec<EventRow>,
}

/// One active-set change of a trace.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EventRow {
    pub tau: f64,
    pub row: usize,
    /// `added` or `removed`.
    pub kind: &'static str,
}

/// Everything the page embeds.
#[derive(Debug, Clone)]
pub struct PageData {
    pub title: String,
    /// The `empc-partition-v1` document.
    pub partition: Value,
    pub colors: Vec<String>,
    /// Sample intervals the page starts with.
    pub ns: usize,
    pub traces: Vec<TraceData>,
    pub view: View,
    /// The tolerances of the page's own geometry, from the Rust side's.
    pub tolerances: PageTolerances,
}

/// What the page's JavaScript judges with, so that it has no literals of
/// its own: `slack` is the primal feasibility tolerance (relative to
/// `max(1, |b_i|)`, rows of unit norm), `tau` the distance along a unit
/// path under which two crossings are simultaneous: a tenth of the
/// explorer's facet step, closer than the explorer itself tells apart.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PageTolerances {
    pub slack: f64,
    pub tau: f64,
}

impl PageTolerances {
    pub fn new(tol: &Tolerances) -> Self {
        Self {
            slack: tol.primal_feasibility,
            tau: tol.facet_step / 10.0,
        }
    }
}

/// The plane the page draws: coordinates `axes` vary, the others stay at
/// their value in `at` (`None` for p = 2, where the plane is everything).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct View {
    pub axes: [usize; 2],
    pub at: Option<Vec<f64>>,
}

impl View {
    /// True when theta lies in the plane: every fixed coordinate equals its
    /// value in `at` within `tol.primal_feasibility` (relative to
    /// max(1, |at_k|)).
    pub fn contains(&self, theta: &nalgebra::DVector<f64>, tol: &Tolerances) -> bool {
        let Some(at) = &self.at else { return true };
        (0..at.len())
            .filter(|k| !self.axes.contains(k))
            .all(|k| (theta[k] - at[k]).abs() <= tol.primal_feasibility * 1.0_f64.max(at[k].abs()))
    }
}

impl PageData {
    /// The JSON block of the page.
    pub fn to_value(&self) -> Value {
        json!({
            "format": PAGE_DATA_FORMAT,
            "title": self.title,
            "partition": self.partition,
            "colors": self.colors,
            "ns": self.ns,
            "traces": self.traces,
            "view": self.view,
            "tolerances": self.tolerances,
        })
    }
}

/// The added and removed rows a trace records, in step order.
pub fn event_rows(trace: &Trace) -> Vec<EventRow> {
    trace
        .steps
        .iter()
        .filter_map(|s| match s.event {
            TraceEvent::Added { row } => Some(EventRow {
                tau: s.tau_to,
                row,
                kind: "added",
            }),
            TraceEvent::Removed { row } => Some(EventRow {
                tau: s.tau_to,
                row,
                kind: "removed",
            }),
            _ => None,
        })
        .collect()
}

/// Runs the verifier on a trace of the partition's problem: the homotopy
/// checks (KKT, Clarabel, continuity, events, termination) and the region
/// transitions against the partition (`homotopy.region`,
/// `homotopy.transition`). Errors when the trace does not fit the problem
/// (bad input) or Clarabel cannot be set up.
pub fn verify_trace(
    partition: &Partition,
    trace: &Trace,
    name: &str,
    tol: &Tolerances,
) -> Result<Verdict, VerifyError> {
    let qp = &partition.problem.problem;
    let mut solver = ReferenceSolver::new(qp, tol)?;
    let mut report = Report::new();
    check_trace(qp, trace, tol, &mut solver, name, &mut report)?;
    check_trace_regions(partition, trace, tol, name, &mut report);
    Ok(Verdict::from_report(&report))
}

/// The real-time variant on the trace's segment (module docs); `None` when
/// the online solver cannot start at theta_from.
pub fn split_changes(
    file: &MpqpFile,
    trace: &Trace,
    ns: usize,
    tol: &Tolerances,
) -> Option<SplitCounts> {
    let mut solver = OnlineSolver::new(&file.problem, *tol);
    solver.cold_start(&trace.theta_from).ok()?;
    let mut changes = Vec::with_capacity(ns);
    let mut status = "reached".to_string();
    for k in 1..=ns {
        let target = trace.theta_at(k as f64 / ns as f64);
        match solver.homotopy(&target, Budget::unlimited()) {
            Ok(h) => {
                changes.push(h.changes);
                if let Status::Infeasible { at_tau, rows } = h.status {
                    status = format!(
                        "sub-path {} turns infeasible at its tau = {at_tau:.4} (rows {rows:?})",
                        k
                    );
                    break;
                }
            }
            Err(e) => {
                status = format!("sub-path {k}: {e}");
                break;
            }
        }
    }
    Some(SplitCounts {
        ns,
        changes,
        status,
    })
}

/// Gathers a trace's page data: verdict, split counts, event rows.
pub fn trace_data(
    partition: &Partition,
    trace: Trace,
    name: &str,
    ns: usize,
    tol: &Tolerances,
) -> Result<TraceData, VerifyError> {
    let verdict = verify_trace(partition, &trace, name, tol)?;
    let split = split_changes(&partition.problem, &trace, ns, tol);
    let events = event_rows(&trace);
    Ok(TraceData {
        name: name.to_string(),
        trace,
        verdict,
        split,
        events,
    })
}
