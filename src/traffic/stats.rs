//! Statistics of repeated closed-loop runs (one per seed of the plant and
//! the demand): the mean and the 95 % confidence interval of a figure over
//! the seeds, `mean +- t(0.975, n-1) s / sqrt(n)` with s the sample standard
//! deviation (Student's t, since 10 seeds are few); the exact variant of the
//! paper's rho from change counts; and a small parallel map for the runs
//! whose figures are change counts only (exact, so threads do not disturb
//! them; timed runs stay sequential).

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use serde::Serialize;

use super::closed_loop::RunRecord;
use super::report::RHO_BINS;

/// The mean of a figure over n runs and its 95 % confidence interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Interval {
    pub mean: f64,
    pub lo: f64,
    pub hi: f64,
    pub n: usize,
}

impl Interval {
    /// Mean and 95 % t-interval of `values` (the interval is the point
    /// itself for one value; NaN for none).
    pub fn of(values: &[f64]) -> Self {
        let n = values.len();
        if n == 0 {
            return Self {
                mean: f64::NAN,
                lo: f64::NAN,
                hi: f64::NAN,
                n,
            };
        }
        let mean = values.iter().sum::<f64>() / n as f64;
        if n == 1 {
            return Self {
                mean,
                lo: mean,
                hi: mean,
                n,
            };
        }
        let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        let half = t_975(n - 1) * (var / n as f64).sqrt();
        Self {
            mean,
            lo: mean - half,
            hi: mean + half,
            n,
        }
    }

    /// The interval cut to the range a figure can take (a share of cycles
    /// lies in [0, 100]; the t-interval of a few seeds can reach beyond).
    pub fn clamped(self, min: f64, max: f64) -> Self {
        Self {
            lo: self.lo.clamp(min, max),
            hi: self.hi.clamp(min, max),
            ..self
        }
    }

    /// `mean [lo, hi]` with `digits` decimals.
    pub fn format(&self, digits: usize) -> String {
        format!(
            "{:.d$} [{:.d$}, {:.d$}]",
            self.mean,
            self.lo,
            self.hi,
            d = digits
        )
    }
}

/// Student's t quantile t(0.975, df): the table value for df <= 30, the
/// Cornish-Fisher expansion around the normal quantile 1.959964 beyond
/// (error below 1e-4 there).
pub fn t_975(df: usize) -> f64 {
    const TABLE: [f64; 30] = [
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160,
        2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056,
        2.052, 2.048, 2.045, 2.042,
    ];
    match df {
        0 => f64::NAN,
        1..=30 => TABLE[df - 1],
        _ => {
            let z: f64 = 1.959964;
            let d = df as f64;
            z + (z.powi(3) + z) / (4.0 * d)
                + (5.0 * z.powi(5) + 16.0 * z.powi(3) + 3.0 * z) / (96.0 * d * d)
        }
    }
}

/// The exact rho of one cycle from change counts: a homotopy with k
/// active-set changes runs k + 1 segments (one linear-system update each,
/// the last one to tau = 1), so `(changes(ours, last interval) + 1) /
/// (changes(oass) + 1)` is the ratio of their work, machine independent.
pub fn rho_from_changes(ours: usize, oass: usize) -> f64 {
    (ours as f64 + 1.0) / (oass as f64 + 1.0)
}

/// Shares (in %) of the cycles after the first in the paper's four rho bins,
/// with rho from change counts ([`rho_from_changes`]).
pub fn rho_histogram_changes(ours: &RunRecord, oass: &RunRecord) -> [f64; 4] {
    let n = ours.changes.len().min(oass.changes.len());
    let rhos: Vec<f64> = (1..n)
        .map(|c| rho_from_changes(ours.changes[c], oass.changes[c]))
        .collect();
    bin_shares(&rhos)
}

/// Shares (in %) of `rhos` in `(-inf, 0.5]`, `(0.5, 1]`, `(1, 1.5]`, `(1.5, inf)`.
pub fn bin_shares(rhos: &[f64]) -> [f64; 4] {
    let mut counts = [0usize; 4];
    for &rho in rhos {
        let bin = RHO_BINS.iter().position(|&edge| rho <= edge).unwrap_or(3);
        counts[bin] += 1;
    }
    let total = counts.iter().sum::<usize>().max(1) as f64;
    counts.map(|k| 100.0 * k as f64 / total)
}

/// `f` over `jobs` on up to `threads` scoped threads; results in job order.
/// For runs whose figures are change counts (exact whatever else runs).
pub fn parallel_map<J: Sync, T: Send>(
    jobs: &[J],
    threads: usize,
    f: impl Fn(&J) -> T + Sync,
) -> Vec<T> {
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<T>>> = Mutex::new((0..jobs.len()).map(|_| None).collect());
    std::thread::scope(|scope| {
        for _ in 0..threads.clamp(1, jobs.len().max(1)) {
            scope.spawn(|| loop {
                let k = next.fetch_add(1, Ordering::Relaxed);
                let Some(job) = jobs.get(k) else { break };
                let out = f(job);
                results.lock().unwrap_or_else(|e| e.into_inner())[k] = Some(out);
            });
        }
    });
    results
        .into_inner()
        .unwrap_or_else(|e| e.into_inner())
        .into_iter()
        .map(|r| r.expect("every job ran"))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn intervals_and_quantiles() {
        let i = Interval::of(&[1.0, 2.0, 3.0]);
        assert_eq!(i.mean, 2.0);
        // s = 1, t(0.975, 2) = 4.303: half width 4.303 / sqrt(3).
        assert!((i.hi - 2.0 - 4.303 / 3f64.sqrt()).abs() < 1e-12);
        assert_eq!(Interval::of(&[5.0]).lo, 5.0);
        assert!(Interval::of(&[]).mean.is_nan());
        assert!((t_975(31) - 2.0395).abs() < 1e-3);
        assert!((t_975(1000) - 1.9623).abs() < 1e-3);
        assert_eq!(i.format(1), "2.0 [-0.5, 4.5]");
    }

    #[test]
    fn exact_rho_bins() {
        assert_eq!(rho_from_changes(0, 0), 1.0);
        assert_eq!(bin_shares(&[0.2, 1.0, 1.2, 9.0]), [25.0; 4]);
        let out = parallel_map(&[1, 2, 3, 4, 5], 2, |k| k * 10);
        assert_eq!(out, vec![10, 20, 30, 40, 50]);
    }
}
