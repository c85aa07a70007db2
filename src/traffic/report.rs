//! Tables of the traffic study (the paper's Section 4.3): active-set changes
//! per cycle, CPU time per cycle (its Table 2), the histogram of
//! rho = time(real-time, last interval) / time(oass) in its four bins (its Table 3), the n_s sweep
//! (its Fig. 6), and traffic performance, as markdown; and the JSON object
//! of `empc traffic --json`.

use std::collections::BTreeMap;
use std::fmt::Write;

use serde::Serialize;

use super::closed_loop::RunRecord;
use super::strategies::strategy_name;

/// Per-strategy figures of one run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    pub strategy: String,
    pub samples_per_cycle: usize,
    /// Over the cycles after the first (cycle 0 is a cold start for every strategy).
    pub changes_mean: f64,
    pub changes_max: usize,
    pub changes_total_mean: f64,
    pub cpu_ms_max: f64,
    pub cpu_ms_mean: f64,
    pub cpu_ms_total_mean: f64,
    pub tts_veh_h: f64,
    pub mean_queue: f64,
    pub max_queue: f64,
    pub served: u64,
}

fn mean<T: Copy + Into<f64>>(v: &[T]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.iter().map(|&x| x.into()).sum::<f64>() / v.len() as f64
}

fn usize_f64(v: &[usize]) -> Vec<f64> {
    v.iter().map(|&x| x as f64).collect()
}

impl Summary {
    pub fn of(rec: &RunRecord) -> Self {
        let skip = usize::from(rec.changes.len() > 1);
        let changes = &rec.changes[skip..];
        Self {
            strategy: rec.strategy.clone(),
            samples_per_cycle: rec.samples_per_cycle,
            changes_mean: mean(&usize_f64(changes)),
            changes_max: changes.iter().copied().max().unwrap_or(0),
            changes_total_mean: mean(&usize_f64(&rec.changes_total[skip..])),
            cpu_ms_max: rec.cpu_ms[skip..].iter().copied().fold(0.0, f64::max),
            cpu_ms_mean: mean(&rec.cpu_ms[skip..]),
            cpu_ms_total_mean: mean(&rec.cpu_ms_total[skip..]),
            tts_veh_h: rec.tts_veh_h,
            mean_queue: rec.mean_queue,
            max_queue: rec.max_queue,
            served: rec.served,
        }
    }
}

/// Upper edges of the paper's rho bins (the last is open).
pub const RHO_BINS: [f64; 3] = [0.5, 1.0, 1.5];

/// Shares (in %) of cycles with rho = cpu(ours, last interval) / cpu(oass)
/// in `(-inf, 0.5]`, `(0.5, 1]`, `(1, 1.5]`, `(1.5, inf)`, over the cycles
/// after the first.
pub fn rho_histogram(ours: &RunRecord, oass: &RunRecord) -> [f64; 4] {
    let mut counts = [0usize; 4];
    let n = ours.cpu_ms.len().min(oass.cpu_ms.len());
    for c in 1..n {
        let rho = ours.cpu_ms[c] / oass.cpu_ms[c];
        let bin = RHO_BINS.iter().position(|&edge| rho <= edge).unwrap_or(3);
        counts[bin] += 1;
    }
    let total = counts.iter().sum::<usize>().max(1) as f64;
    counts.map(|k| 100.0 * k as f64 / total)
}

/// Largest difference of applied green times between two runs (s).
pub fn control_difference(a: &RunRecord, b: &RunRecord) -> f64 {
    a.u.iter()
        .zip(&b.u)
        .flat_map(|(x, y)| x.iter().zip(y).map(|(p, q)| (p - q).abs()))
        .fold(0.0, f64::max)
}

/// The `empc traffic --json` object.
#[derive(Debug, Clone, Serialize)]
pub struct StudyJson {
    pub scenario: String,
    pub cycles: usize,
    pub seed: u64,
    pub strategies: BTreeMap<String, RunRecord>,
}

/// Markdown: changes, CPU time and traffic performance per strategy.
pub fn strategy_tables(records: &[&RunRecord]) -> String {
    let mut out = String::new();
    let summaries: Vec<Summary> = records.iter().map(|r| Summary::of(r)).collect();
    let _ = writeln!(out, "| strategy | n_s | changes/cycle (last interval) mean | max | changes/cycle total mean | CPU ms max | CPU ms mean | CPU ms total mean |");
    let _ = writeln!(out, "|---|---|---|---|---|---|---|---|");
    for s in &summaries {
        let _ = writeln!(
            out,
            "| {} | {} | {:.2} | {} | {:.2} | {:.4} | {:.4} | {:.4} |",
            strategy_name(&s.strategy, Some(s.samples_per_cycle)),
            s.samples_per_cycle,
            s.changes_mean,
            s.changes_max,
            s.changes_total_mean,
            s.cpu_ms_max,
            s.cpu_ms_mean,
            s.cpu_ms_total_mean
        );
    }
    let _ = writeln!(out);
    let _ = writeln!(out, "| strategy | TTS (veh h) | mean queue (veh/link) | max queue (veh) | served (veh) | max green difference to the first row (s) |");
    let _ = writeln!(out, "|---|---|---|---|---|---|");
    for (r, s) in records.iter().zip(&summaries) {
        let _ = writeln!(
            out,
            "| {} | {:.2} | {:.2} | {:.0} | {} | {:.2e} |",
            strategy_name(&s.strategy, Some(s.samples_per_cycle)),
            s.tts_veh_h,
            s.mean_queue,
            s.max_queue,
            s.served,
            control_difference(records[0], r)
        );
    }
    out
}

/// Markdown: the rho histogram beside the paper's Table 3 column.
pub fn rho_table(shares: &[f64; 4], paper: Option<&[f64; 4]>) -> String {
    let labels = [
        "rho <= 0.5",
        "0.5 < rho <= 1",
        "1 < rho <= 1.5",
        "1.5 < rho",
    ];
    let mut out = String::from("| bin | measured (% of cycles) | paper |\n|---|---|---|\n");
    for (i, label) in labels.iter().enumerate() {
        let p = paper.map_or("-".to_string(), |p| format!("{:.0} %", p[i]));
        let _ = writeln!(out, "| {label} | {:.0} % | {p} |", shares[i]);
    }
    out
}

/// One n_s of a sweep: (n_s, mean last-interval changes, mean changes per cycle in total).
pub type SweepRow = (usize, f64, f64);

/// A sweep of one strategy: (strategy key, rows).
pub type NamedSweep = (String, Vec<SweepRow>);

/// Markdown: average last-interval changes per n_s.
pub fn sweep_table(sweep: &[SweepRow]) -> String {
    let mut out = String::from("| n_s | changes, last interval (mean) | changes per cycle in total (mean) |\n|---|---|---|\n");
    for (ns, last, total) in sweep {
        let _ = writeln!(out, "| {ns} | {last:.3} | {total:.2} |");
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(name: &str, cpu: Vec<f64>, changes: Vec<usize>) -> RunRecord {
        RunRecord {
            strategy: name.into(),
            samples_per_cycle: 1,
            changes_total: changes.clone(),
            changes,
            cpu_ms_total: cpu.clone(),
            cpu_ms: cpu,
            u: vec![vec![1.0, 2.0]; 5],
            queues: vec![vec![0.0]; 5],
            demand: vec![0.0; 5],
            tts_veh_h: 1.0,
            mean_queue: 2.0,
            max_queue: 3.0,
            served: 4,
            arrived: 4,
        }
    }

    #[test]
    fn rho_bins_and_summaries() {
        let oass = record("oass", vec![9.0, 1.0, 1.0, 1.0, 1.0], vec![9, 4, 2, 0, 2]);
        let ours = record("ours", vec![9.0, 0.5, 0.7, 1.2, 3.0], vec![9, 1, 1, 0, 0]);
        assert_eq!(rho_histogram(&ours, &oass), [25.0, 25.0, 25.0, 25.0]);
        let s = Summary::of(&oass);
        assert_eq!(s.changes_max, 4);
        assert!((s.changes_mean - 2.0).abs() < 1e-12);
        assert_eq!(control_difference(&ours, &oass), 0.0);
        let md = strategy_tables(&[&oass, &ours]);
        assert!(md.contains("| MPC-oass | 1 | 2.00 | 4 |"), "{md}");
        // The paper's "ours" is named by what it is.
        assert!(md.contains("| real-time (1 interval) | 1 |"), "{md}");
        assert!(!md.contains("ours"), "{md}");
    }
}
