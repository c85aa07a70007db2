//! Random homotopy paths of the online solver (`empc::oass`), for checking:
//! K pairs of seeded uniform samples of the feasible parameter set
//! ([`crate::sampling`]); for each pair a cold start at the first, a
//! homotopy to the second, and the `empc-trace-v1` trace of it. A solver
//! error is a finding (check `oass.run`), not a verifier error.

use empc::oass::{Budget, OnlineSolver};
use empc::trace::Trace;
use empc::{Mpqp, Tolerances};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::point::fmt_vector;
use crate::report::Report;
use crate::sampling::FeasibleSet;

/// Check name of a solver run that ended in an error.
pub const OASS_RUN: &str = "oass.run";

/// K labelled OASS traces between seeded random feasible parameters.
/// Failed runs are recorded in `report`; the traces of the others returned.
pub fn random_oass_traces(
    qp: &Mpqp,
    name: &str,
    tol: &Tolerances,
    count: usize,
    seed: u64,
    radius_cap: f64,
    report: &mut Report,
) -> Vec<(String, Trace)> {
    let Some(set) = FeasibleSet::new(qp, radius_cap, tol) else {
        return Vec::new();
    };
    // A stream of its own, so that paths do not shift with the sample count.
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed_0a55);
    let pairs: Vec<_> = (0..count)
        .map(|_| (set.uniform(&mut rng).0, set.uniform(&mut rng).0))
        .collect();
    let mut traces = Vec::new();
    for (k, (from, to)) in pairs.into_iter().enumerate() {
        let label = format!("path {k}");
        let mut solver = OnlineSolver::new(qp, *tol);
        let run = solver.cold_start(&from).and_then(|_| {
            let initial = solver.solution().clone();
            solver
                .homotopy(&to, Budget::unlimited())
                .map(|h| h.to_trace(&from, &to, &initial, name))
        });
        match run {
            Ok(trace) => {
                report.pass(OASS_RUN);
                traces.push((label, trace));
            }
            Err(e) => report.fail(
                OASS_RUN,
                format!("{label} from {} to {}", fmt_vector(&from), fmt_vector(&to)),
                "the online solver stopped with an error",
                e.to_string(),
                "a trace",
            ),
        }
    }
    traces
}
