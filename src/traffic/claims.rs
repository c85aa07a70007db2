//! The claims of Zou, Lu and Li that the toolkit's measurements bear on, a
//! sentence each, formatted from the values of the run (never from numbers
//! written into the text): Remark 1 on the total changes of the real-time
//! variant, the n_s rule against the paper's own n_s = 30, the cycle time
//! implied by its Table 1, the sum of its Table 3's columns, OASS in the
//! constant scenario, and why the toy network's QP with hard state
//! constraints is infeasible at cycle 0.

use std::fmt::Write;

use nalgebra::DVector;

use super::closed_loop::TrafficError;
use super::network::{Network, StateMode};
use super::paper::{PAPER_CYCLE_SECONDS, PAPER_HORIZON_SECONDS, PAPER_NS, PAPER_TABLE3};
use super::plant::{Arrivals, PlantOptions};
use super::report::NamedSweep;
use super::scenario::{ScenarioKind, PAPER_CYCLES};
use super::seeds::ScenarioSeeds;
use crate::mpc::condense_with;
use crate::oass::{cold_solve, OassError};
use crate::tolerances::Tolerances;

/// Bisection steps for the smallest uniform feasible queue.
const BISECTION_STEPS: usize = 40;

/// What the sentences are computed from.
pub struct ClaimInputs<'a> {
    pub toy: &'a Network,
    pub net_2d: &'a Network,
    /// Constant, then random.
    pub scenarios: &'a [ScenarioSeeds],
    pub sweeps: &'a [NamedSweep],
    /// Mean changes per cycle of MPC-oass (constant scenario, first seed)
    /// and the n_s the paper's rule gives from it.
    pub n_a: f64,
    pub rule_samples: usize,
    pub cycles: usize,
    pub seed: u64,
    /// The plant of the network runs (the constant-demand claim names it).
    pub plant: PlantOptions,
}

/// The toy network's QP with hard state constraints at the empty network.
#[derive(Debug, Clone, PartialEq)]
pub struct HardStart {
    /// None: QP(0) is feasible; otherwise the rows that block, as labels.
    pub blocking_rows: Option<Vec<String>>,
    /// The smallest c (veh, to bisection accuracy) with QP(c 1) feasible,
    /// None when even c = capacity is infeasible.
    pub least_uniform_queue: Option<f64>,
}

/// Solves the toy network's QP with hard state constraints at x(0) = 0 and
/// bisects the smallest equal queue on every link that makes it feasible.
pub fn hard_start(net: &Network, tol: &Tolerances) -> Result<HardStart, TrafficError> {
    let mut hard = net.clone();
    hard.spec.state_constraints = StateMode::Hard;
    let spec = hard.mpc_spec();
    let qp = condense_with(&spec, tol)?;
    let labels = spec.row_labels();
    let feasible = |c: f64| -> Result<Option<Vec<usize>>, TrafficError> {
        match cold_solve(&qp, &DVector::from_element(qp.p(), c), tol) {
            Ok(_) => Ok(None),
            Err(OassError::Infeasible { rows }) => Ok(Some(rows)),
            Err(e) => Err(TrafficError::Solver {
                cycle: 0,
                reason: e.to_string(),
            }),
        }
    };
    let blocking_rows = feasible(0.0)?.map(|rows| {
        rows.iter()
            .map(|&r| labels.get(r).cloned().unwrap_or(format!("row {r}")))
            .collect()
    });
    let top = net.capacity.iter().copied().fold(f64::INFINITY, f64::min);
    let top = if top.is_finite() {
        top
    } else {
        net.spec.capacity
    };
    let least_uniform_queue = if blocking_rows.is_none() {
        Some(0.0)
    } else if feasible(top)?.is_some() {
        None
    } else {
        let (mut lo, mut hi) = (0.0, top);
        for _ in 0..BISECTION_STEPS {
            let mid = 0.5 * (lo + hi);
            if feasible(mid)?.is_some() {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        Some(hi)
    };
    Ok(HardStart {
        blocking_rows,
        least_uniform_queue,
    })
}

/// The markdown section "The paper's claims, measured".
pub fn claims_section(input: &ClaimInputs<'_>, tol: &Tolerances) -> Result<String, TrafficError> {
    let mut md = String::from("## 7. The paper's claims, measured\n\n");
    let by_kind = |k: ScenarioKind| input.scenarios.iter().find(|s| s.kind == k);
    let n = input.scenarios.first().map_or(0, |s| s.seeds.len());

    // Remark 1: the total changes of the real-time variant.
    let remark: Vec<(String, f64, String)> = input
        .scenarios
        .iter()
        .map(|sc| {
            let total = sc.interval(|f| f.ours.changes_total_mean);
            let oass = sc.interval(|f| f.oass.changes_mean);
            let last = sc.interval(|f| f.ours.changes_mean);
            let text = format!(
                "{} scenario: {} changes per cycle over all intervals against {} for MPC-oass, {:.1} times as many, {} in the last interval",
                sc.kind,
                total.format(2),
                oass.format(2),
                total.mean / oass.mean,
                last.format(2)
            );
            (sc.kind.to_string(), total.mean / oass.mean, text)
        })
        .collect();
    if !remark.is_empty() {
        let verdict = if remark.iter().all(|r| r.1 > 1.5) {
            "far more than the \"slight\" increase the paper reports"
        } else if remark.iter().all(|r| r.1 <= 1.5) {
            "a slight increase, as the paper says"
        } else {
            "slight in one scenario only"
        };
        let parts: Vec<&str> = remark.iter().map(|r| r.2.as_str()).collect();
        let _ = writeln!(md, "- **Remark 1** (\"the total number of active set change slightly increased in some control cycle\"), {n} seeds: the real-time variant makes, in the {}; {verdict} (Fig. 6 gives both counts against n_s, Figs. 7-8 per cycle).", parts.join("; in the "));
    }

    // The n_s rule against the paper's choice.
    let ours = input.sweeps.iter().find(|(k, _)| k == "ours");
    let row = |ns: usize| ours.and_then(|(_, rows)| rows.iter().find(|r| r.0 == ns));
    let _ = write!(md, "- **The n_s rule** T_s = T_c / (n_a + 1): n_a = {:.2} changes per cycle of MPC-oass (constant scenario, seed {}) gives n_s = {}, while the paper ran n_s = {PAPER_NS}, picked by eye from its sweep (\"a good choice ... is around 30\") rather than by its rule.", input.n_a, input.seed, input.rule_samples);
    match (row(input.rule_samples), row(PAPER_NS)) {
        (Some(a), Some(b)) => {
            let _ = writeln!(md, " In the sweep (Fig. 6) the last interval needs {:.2} changes per cycle at n_s = {} and {:.2} at n_s = {PAPER_NS} ({:+.2}), for {:.2} and {:.2} changes per cycle in total ({:+.2}).", a.1, a.0, b.1, b.1 - a.1, a.2, b.2, b.2 - a.2);
        }
        _ => {
            let _ = writeln!(md, " (The sweep did not reach both n_s.)");
        }
    }

    // The cycle time behind Table 1.
    let implied = PAPER_HORIZON_SECONDS / PAPER_CYCLES as f64;
    let _ = writeln!(md, "- **The cycle time**: the paper's Table 1 gives T_c = {PAPER_CYCLE_SECONDS} s and a simulated horizon of {PAPER_HORIZON_SECONDS} s \"(100 cycles)\"; {PAPER_HORIZON_SECONDS} s / {PAPER_CYCLES} cycles = {implied} s per cycle, not {PAPER_CYCLE_SECONDS} s ({PAPER_CYCLES} cycles of {PAPER_CYCLE_SECONDS} s last {} s). The {} here uses T_c = {} s as in the table, so its {} cycles cover {} s; the 2D example (Section 2.3) uses T_c = {} s.", PAPER_CYCLES as f64 * PAPER_CYCLE_SECONDS, if input.toy.spec.name == "toy" { "toy network".to_string() } else { format!("network `{}`", input.toy.spec.name) }, input.toy.spec.cycle, input.cycles, input.cycles as f64 * input.toy.spec.cycle, input.net_2d.spec.cycle);

    // Table 3's columns.
    let sums = PAPER_TABLE3.map(|c| c.iter().sum::<f64>());
    let _ = writeln!(md, "- **Table 3's columns** sum to {} % (constant) and {} % (random): {} % of the random scenario's cycles are in no bin of the paper's table. Here every cycle after the first falls in exactly one bin, so each measured column sums to 100 %.", sums[0], sums[1], 100.0 - sums[1]);

    // OASS at constant demand.
    if let Some(sc) = by_kind(ScenarioKind::Constant) {
        let oass = sc.interval(|f| f.oass_changing_share).clamped(0.0, 100.0);
        let ours = sc.interval(|f| f.ours_changing_share).clamped(0.0, 100.0);
        let step = sc.interval(|f| f.queue_step);
        let (plant_text, plant_end) = match input.plant.arrivals {
            Arrivals::Poisson => (
                "The plant draws arrivals as a Poisson process and each vehicle's turn at random, so even at a constant 1200 veh/h",
                ": every cycle's QP differs from the last, unlike a deterministic simulation at steady state.",
            ),
            Arrivals::Deterministic => (
                "The plant's arrivals are evenly spaced and its turns follow the accumulated shares (`--arrivals deterministic`); at constant demand",
                ".",
            ),
        };
        let _ = writeln!(md, "- **Constant demand**: the paper says that MPC-oass and MPC-ours \"does not need any active set changes in most of the cycle\" (its Fig. 7). Here MPC-oass changes its active set in {} % of the cycles after the first and the real-time variant's last interval in {} % ({n} seeds, Fig. 7). {} the measured queues move by {} veh between cycle ends (the largest link's change, mean over cycles){}", oass.format(1), ours.format(1), plant_text, step.format(2), plant_end);
    }

    // The hard-constrained QP at cycle 0.
    let hard = hard_start(input.toy, tol)?;
    let spec = &input.toy.spec;
    let discharge = input
        .toy
        .saturation
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min)
        * spec.g_min;
    let supply: Vec<f64> = input
        .toy
        .source_share
        .iter()
        .filter(|&&s| s > 0.0)
        .map(|s| spec.cycle * spec.model_demand / 3600.0 * s)
        .collect();
    let supply_min = supply.iter().copied().fold(f64::INFINITY, f64::min);
    match &hard.blocking_rows {
        Some(rows) => {
            let _ = write!(md, "- **Hard state constraints at cycle 0** (`empc traffic --hard`): at t = 0 the network is empty, x(0) = 0, and the QP is infeasible: the cold start stops with the rows {} that cannot hold together. In the model every green lasts at least g_min = {} s and so discharges at least s g_min = {discharge:.2} veh per cycle from its link whatever the queue, while the source brings {supply_min:.2} veh per cycle to each entry link; the downstream links start empty, so x >= 0 cannot hold on all of them.", rows.join("; "), spec.g_min);
            match hard.least_uniform_queue {
                Some(c) => {
                    let _ = writeln!(md, " The QP becomes feasible once every link holds at least {c:.2} veh (the smallest equal queue x(0) = c 1 with a feasible QP, by bisection); the soft constraints of the default network keep every QP feasible.");
                }
                None => {
                    let _ = writeln!(
                        md,
                        " Even x(0) at capacity on every link leaves the QP infeasible."
                    );
                }
            }
        }
        None => {
            let _ = writeln!(
                md,
                "- **Hard state constraints at cycle 0**: the QP at x(0) = 0 is feasible for this network."
            );
        }
    }
    Ok(md)
}
