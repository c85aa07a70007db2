//! The traffic study's figures from its run records
//! (`empc::traffic::closed_loop::RunRecord`, one per strategy): active-set
//! changes per control cycle for MPC, MPC-oass and the real-time variant
//! (the paper's "ours"; its Figs. 7 and 8; for the real-time variant the
//! changes of the last sample interval,
//! the ones that bound the real-time computation), the mean changes against
//! the number of sample intervals n_s (Fig. 6), CPU time per cycle on a
//! logarithmic axis (the strategies differ by orders of magnitude, the
//! paper's Table 2), and the queue trajectories of one run.

use std::path::{Path, PathBuf};

use empc::traffic::closed_loop::RunRecord;
use empc::traffic::strategies::strategy_name;

use super::charts::{render_chart_png, Chart, ChartKind, Series};
use super::PlotError;

/// The name of a run's strategy in the charts: the paper's real-time
/// variant (its "ours") as `real-time (n_s intervals), last interval`, whose
/// counts and times are those of the last sample interval
/// ([`empc::traffic::strategies::strategy_name`] for the others).
pub fn strategy_label(record: &RunRecord) -> String {
    let name = strategy_name(&record.strategy, Some(record.samples_per_cycle));
    if record.samples_per_cycle > 1 {
        format!("{name}, last interval")
    } else {
        name
    }
}

/// Figs. 7 and 8: one panel per strategy, bars of the active-set changes
/// per cycle, all panels on the same cycles.
pub fn changes_panels(scenario: &str, records: &[&RunRecord]) -> Vec<Chart> {
    records
        .iter()
        .map(|r| {
            Chart::new(
                ChartKind::Bar,
                format!("{scenario} scenario: {}", strategy_label(r)),
                "control cycle",
                "active-set changes",
            )
            .with_x((0..r.changes.len()).map(|c| c as f64).collect())
            .with_series(Series::new(
                strategy_label(r),
                r.changes.iter().map(|&c| c as f64).collect(),
            ))
        })
        .collect()
}

/// Figs. 7 and 8 in one panel: a line per strategy.
pub fn changes_chart(scenario: &str, records: &[&RunRecord]) -> Chart {
    let mut chart = Chart::new(
        ChartKind::Line,
        format!("{scenario} scenario: active-set changes per cycle"),
        "control cycle",
        "active-set changes",
    );
    let n = records.iter().map(|r| r.changes.len()).max().unwrap_or(0);
    chart.x = Some((0..n).map(|c| c as f64).collect());
    for r in records {
        chart.series.push(Series::new(
            strategy_label(r),
            r.changes.iter().map(|&c| c as f64).collect(),
        ));
    }
    chart
}

/// The paper's Figs. 7 and 8: one bar panel per strategy (each on its own
/// y axis, so that no strategy hides under another) of the active-set
/// changes per cycle from cycle 1 on; cycle 0, a cold start on the empty
/// network for every strategy, is left out and its count named in the
/// panel's title.
pub fn changes_panels_after_cold_start(scenario: &str, records: &[&RunRecord]) -> Vec<Chart> {
    records
        .iter()
        .map(|r| {
            let cold = r.changes.first().copied().unwrap_or(0);
            Chart::new(
                ChartKind::Bar,
                format!(
                    "{scenario} scenario: {} (cycle 0 left out: {cold} changes)",
                    strategy_label(r)
                ),
                "control cycle",
                "active-set changes",
            )
            .with_x((1..r.changes.len()).map(|c| c as f64).collect())
            .with_series(Series::new(
                strategy_label(r),
                r.changes.iter().skip(1).map(|&c| c as f64).collect(),
            ))
        })
        .collect()
}

/// The paper's Fig. 6 with both sides of the trade-off: the mean changes of
/// the last sample interval against n_s (top) and the mean changes per
/// cycle over all intervals (bottom), one line per named sweep of
/// `(n_s, last, total)` rows.
pub fn sweep_tradeoff_panels(sweeps: &[empc::traffic::report::NamedSweep]) -> Vec<Chart> {
    let x: Vec<f64> = sweeps
        .first()
        .map(|(_, rows)| rows.iter().map(|r| r.0 as f64).collect())
        .unwrap_or_default();
    let mut last = Chart::new(
        ChartKind::Line,
        "changes in the last sample interval (the real-time work at the cycle end)",
        "sample intervals per cycle n_s",
        "mean changes per cycle",
    )
    .with_x(x.clone());
    let mut total = Chart::new(
        ChartKind::Line,
        "changes per cycle over all sample intervals",
        "sample intervals per cycle n_s",
        "mean changes per cycle",
    )
    .with_x(x);
    for (name, rows) in sweeps {
        last = last.with_series(Series::new(
            name.clone(),
            rows.iter().map(|r| r.1).collect(),
        ));
        total = total.with_series(Series::new(
            name.clone(),
            rows.iter().map(|r| r.2).collect(),
        ));
    }
    vec![last, total]
}

/// CPU time per cycle (ms), logarithmic.
pub fn cpu_chart(scenario: &str, records: &[&RunRecord]) -> Chart {
    let mut chart = Chart::new(
        ChartKind::Line,
        format!("{scenario} scenario: CPU time per cycle"),
        "control cycle",
        "CPU time [ms]",
    )
    .with_log_y();
    let n = records.iter().map(|r| r.cpu_ms.len()).max().unwrap_or(0);
    chart.x = Some((0..n).map(|c| c as f64).collect());
    for r in records {
        chart
            .series
            .push(Series::new(strategy_label(r), r.cpu_ms.clone()));
    }
    chart
}

/// Queue lengths measured at each cycle end, one line per link.
pub fn queue_chart(title: &str, record: &RunRecord, link_names: &[String]) -> Chart {
    let links = record.queues.iter().map(Vec::len).max().unwrap_or(0);
    let mut chart = Chart::new(ChartKind::Line, title, "control cycle", "queue [veh]");
    chart.x = Some((0..record.queues.len()).map(|c| c as f64).collect());
    for l in 0..links {
        let name = link_names
            .get(l)
            .cloned()
            .unwrap_or(format!("link {}", l + 1));
        let values = record
            .queues
            .iter()
            .map(|q| q.get(l).copied().unwrap_or(f64::NAN))
            .collect();
        chart.series.push(Series::new(name, values));
    }
    chart
}

/// Fig. 6: mean last-interval changes against n_s, and the mean changes
/// per cycle in total, from `(n_s, last, total)` rows.
pub fn sweep_panels(sweep: &[(usize, f64, f64)]) -> Vec<Chart> {
    let x: Vec<f64> = sweep.iter().map(|r| r.0 as f64).collect();
    vec![
        Chart::new(
            ChartKind::Line,
            "real-time: changes in the last sample interval",
            "sample intervals per cycle n_s",
            "mean changes",
        )
        .with_x(x.clone())
        .with_series(Series::new(
            "last interval",
            sweep.iter().map(|r| r.1).collect(),
        )),
        Chart::new(
            ChartKind::Line,
            "real-time: changes per cycle in total",
            "sample intervals per cycle n_s",
            "mean changes",
        )
        .with_x(x)
        .with_series(Series::new(
            "all intervals",
            sweep.iter().map(|r| r.2).collect(),
        )),
    ]
}

/// Writes the study's figures for one scenario as PNGs into `dir`, with
/// `prefix` (e.g. `constant-`) before each name: `changes-panels.png`
/// (Fig. 7 or 8, one panel per strategy), `changes.png` (the same in one
/// panel), `cpu.png`, `queues-<strategy>.png` per record, and, when a sweep
/// is given, `ns-sweep.png` (Fig. 6). Returns the files written.
pub fn write_figures(
    dir: &Path,
    prefix: &str,
    scenario: &str,
    records: &[&RunRecord],
    sweep: Option<&[(usize, f64, f64)]>,
) -> Result<Vec<PathBuf>, PlotError> {
    if records.is_empty() {
        return Err(PlotError::invalid("records", "no run to draw"));
    }
    let mut figures: Vec<(String, Vec<Chart>, (u32, u32))> = vec![
        (
            "changes-panels.png".into(),
            changes_panels(scenario, records),
            (1200, 400 * records.len() as u32),
        ),
        (
            "changes.png".into(),
            vec![changes_chart(scenario, records)],
            (1200, 600),
        ),
        (
            "cpu.png".into(),
            vec![cpu_chart(scenario, records)],
            (1200, 600),
        ),
    ];
    for r in records {
        let title = format!(
            "{scenario} scenario, {}: queues at cycle ends",
            strategy_label(r)
        );
        figures.push((
            format!("queues-{}.png", r.strategy),
            vec![queue_chart(&title, r, &[])],
            (1200, 600),
        ));
    }
    if let Some(sweep) = sweep.filter(|s| !s.is_empty()) {
        figures.push(("ns-sweep.png".into(), sweep_panels(sweep), (1200, 900)));
    }
    let mut written = Vec::new();
    for (name, charts, (w, h)) in figures {
        let path = dir.join(format!("{prefix}{name}"));
        render_chart_png(&charts, &path, w, h)?;
        written.push(path);
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render_chart_svg;

    fn record(strategy: &str, changes: Vec<usize>, cpu: Vec<f64>) -> RunRecord {
        let n = changes.len();
        RunRecord {
            strategy: strategy.into(),
            samples_per_cycle: 1,
            changes_total: changes.clone(),
            changes,
            cpu_ms_total: cpu.clone(),
            cpu_ms: cpu,
            u: vec![vec![20.0, 30.0]; n],
            queues: (0..n).map(|c| vec![c as f64, 2.0 * c as f64]).collect(),
            demand: vec![1200.0; n],
            tts_veh_h: 0.0,
            mean_queue: 0.0,
            max_queue: 0.0,
            served: 0,
            arrived: 0,
        }
    }

    #[test]
    fn figures_from_records() {
        let mpc = record("mpc", vec![6, 5, 7, 6], vec![1.0, 0.9, 1.1, 1.0]);
        let oass = record("oass", vec![2, 0, 1, 0], vec![0.02, 0.01, 0.015, 0.01]);
        let mut ours = record("ours", vec![0, 0, 1, 0], vec![0.002, 0.001, 0.003, 0.001]);
        ours.samples_per_cycle = 6;
        let records = [&mpc, &oass, &ours];
        let panels = changes_panels("constant", &records);
        assert_eq!(panels.len(), 3);
        assert_eq!(panels[1].series[0].name, "MPC-oass");
        assert_eq!(
            panels[2].series[0].name,
            "real-time (6 intervals), last interval"
        );
        let svg = render_chart_svg(&panels, 1200, 1200).unwrap();
        assert!(svg.contains("constant scenario: real-time (6 intervals), last interval"));
        assert!(!svg.contains("ours"));
        // Zero-change cycles draw zero-height bars: one bar per cycle.
        assert_eq!(svg.matches(r#"class="bar""#).count(), 12);
        let svg = render_chart_svg(
            &[
                changes_chart("random", &records),
                cpu_chart("random", &records),
            ],
            1200,
            1000,
        )
        .unwrap();
        assert_eq!(svg.matches(r#"class="point""#).count(), 24);
        let q = queue_chart("queues", &mpc, &["A-B".into()]);
        assert_eq!(q.series.len(), 2);
        assert_eq!(q.series[1].name, "link 2");
        // Figs. 7-8: cycle 0 is left out and named in the title.
        let after = changes_panels_after_cold_start("constant", &records);
        assert_eq!(after[0].x.as_deref(), Some(&[1.0, 2.0, 3.0][..]));
        assert_eq!(after[0].series[0].values, vec![5.0, 7.0, 6.0]);
        assert!(after[0].title.contains("cycle 0 left out: 6 changes"));
        let tradeoff = sweep_tradeoff_panels(&[
            ("a".into(), vec![(1, 2.0, 6.0), (2, 1.0, 7.0)]),
            ("b".into(), vec![(1, 1.5, 5.0), (2, 0.5, 8.0)]),
        ]);
        assert_eq!(tradeoff.len(), 2);
        assert_eq!(tradeoff[1].series[1].values, vec![5.0, 8.0]);
        let sweep = sweep_panels(&[(1, 2.0, 6.0), (10, 0.5, 6.5), (30, 0.1, 7.0)]);
        assert_eq!(sweep[0].x.as_deref(), Some(&[1.0, 10.0, 30.0][..]));
    }
}
