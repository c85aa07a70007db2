//! The traffic figures as PNGs of the requested size, from synthetic run
//! records shaped like the paper's (100 cycles, three strategies), left
//! under the target directory for looking at.

mod plot_support;

use empc::traffic::closed_loop::RunRecord;
use empc_plot::render_chart_png;
use empc_plot::traffic::{
    changes_chart, changes_panels, cpu_chart, queue_chart, sweep_panels, write_figures,
};
use plot_support::out_dir;

/// A seeded record: `level` changes on average, CPU time about `ms`.
fn record(strategy: &str, level: f64, ms: f64, seed: u64) -> RunRecord {
    use empc_testkit::Rng;
    let mut rng = empc_testkit::rng(seed);
    let mut next = move || rng.random::<f64>();
    let cycles = 100;
    let changes: Vec<usize> = (0..cycles)
        .map(|_| (level * 2.0 * next()).round() as usize)
        .collect();
    let cpu: Vec<f64> = (0..cycles).map(|_| ms * (0.5 + next())).collect();
    RunRecord {
        strategy: strategy.into(),
        samples_per_cycle: 1,
        changes_total: changes.clone(),
        changes,
        cpu_ms_total: cpu.clone(),
        cpu_ms: cpu,
        u: vec![vec![25.0, 25.0]; cycles],
        queues: (0..cycles)
            .map(|c| {
                (0..4)
                    .map(|l| 20.0 + 15.0 * ((c + 7 * l) as f64 / 9.0).sin() + 10.0 * next())
                    .collect()
            })
            .collect(),
        demand: vec![1200.0; cycles],
        tts_veh_h: 0.0,
        mean_queue: 0.0,
        max_queue: 0.0,
        served: 0,
        arrived: 0,
    }
}

fn png_size(path: &std::path::Path) -> (u32, u32) {
    let reader = png::Decoder::new(std::fs::File::open(path).unwrap())
        .read_info()
        .unwrap();
    (reader.info().width, reader.info().height)
}

#[test]
fn traffic_figures_render_at_their_size() {
    let mpc = record("mpc", 6.0, 1.0, 1);
    let oass = record("oass", 1.0, 0.02, 2);
    let ours = record("ours", 0.6, 0.002, 3);
    let records = [&mpc, &oass, &ours];
    let dir = out_dir();
    let figures = [
        (
            "fig4-changes-panels.png",
            changes_panels("Constant", &records),
            (1200, 1200),
        ),
        (
            "fig4-changes-lines.png",
            vec![changes_chart("Random", &records)],
            (1200, 600),
        ),
        (
            "cpu.png",
            vec![cpu_chart("Constant", &records)],
            (1200, 600),
        ),
        (
            "queues.png",
            vec![queue_chart("MPC-ours: queues at cycle ends", &ours, &[])],
            (1200, 600),
        ),
        (
            "fig2-sweep.png",
            sweep_panels(&[
                (1, 3.1, 6.0),
                (5, 1.2, 6.2),
                (10, 0.6, 6.3),
                (20, 0.3, 6.5),
                (30, 0.2, 6.6),
                (60, 0.1, 7.0),
            ]),
            (1200, 900),
        ),
    ];
    for (name, charts, (w, h)) in figures {
        let path = dir.join(name);
        render_chart_png(&charts, &path, w, h).unwrap();
        assert_eq!(png_size(&path), (w, h), "{name}");
    }
    // The one-call form the traffic study uses.
    let written = write_figures(
        &dir,
        "constant-",
        "Constant",
        &records,
        Some(&[(1, 3.0, 6.0), (30, 0.2, 6.6)]),
    )
    .unwrap();
    assert_eq!(written.len(), 3 + 3 + 1);
    assert_eq!(png_size(&written[0]), (1200, 1200));
    assert!(written.iter().all(|p| p.exists()));
    assert!(write_figures(&dir, "", "Constant", &[], None).is_err());
}
