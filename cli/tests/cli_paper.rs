//! `empc paper` on a short run writes a report with every section, the
//! paper's numbers beside ours, Tables 2-3 as intervals over the seeds, a
//! sentence per claim, and Figs. 3-8 under the paper's numbers; the network and
//! plant flags it shares with `empc traffic` are recorded in the report.

use empc_testkit::{empc, scratch_dir};

#[test]
fn paper_writes_every_section() {
    let dir = scratch_dir("paper_short");
    let out = dir.to_str().unwrap();
    empc!(&["paper", "--cycles", "4", "--sweep", "2", "--seeds", "2", "-o", out]).ok();
    let report = std::fs::read_to_string(dir.join("REPORT.md")).unwrap();
    for needle in [
        "## 1. The 2D example",
        "| 6 | empty | 0 % |",
        "[62, 64, 61, 65]",
        "## 3.1 Toy network, constant scenario",
        "## 3.2 Toy network, random scenario",
        "## 3.3 Table 2 over 2 seeds",
        "| MaxTime ms, mean [95 % interval] over 2 seeds | paper | AvgTime ms, mean [95 % interval] | paper |",
        "## 3.4 Table 3 over 2 seeds",
        "| rho from timings: % of cycles, mean [95 % interval] | rho from change counts (exact) | paper |",
        "## 4. Choosing n_s",
        "n_s sweep, real-time, predicted targets",
        "| real-time (",
        "## 5. The change budget",
        "| unlimited | constant |",
        "## 6. Control quality: fixed-time control and the tuc variant",
        "| fixed-time | ",
        "| MPC, paper | ",
        "| MPC, tuc | ",
        "The paper's comparison on the tuc variant",
        "| constant | ",
        "## 7. The paper's claims, measured",
        "- **Remark 1**",
        "- **The n_s rule**",
        "- **The cycle time**",
        "- **Table 3's columns** sum to 100 % (constant) and 90 % (random)",
        "- **Constant demand**",
        "- **Hard state constraints at cycle 0**",
        "## 8. Figures (numbered as in the paper)",
        "Network `toy` (5 junctions, 10 links) for sections 3-7; plant: poisson arrivals, instant travel.",
        "Figs. 3-4 use the formulation `paper44`: horizon 4, P = 0",
        "This run's enumeration found 44 critical regions (the same as the paper's)",
        "(44 critical regions, formulation `paper44`, the demo's default)",
        "## Run time",
    ] {
        assert!(report.contains(needle), "missing `{needle}`");
    }
    // Table rows carry `mean [lo, hi]` cells.
    let row = report
        .lines()
        .find(|l| l.starts_with("| MPC-oass | constant |"))
        .expect("a Table 2 row for MPC-oass");
    assert_eq!(row.matches(" [").count(), 2, "{row}");
    assert!(dir.join("traffic-random.json").exists());
    for (number, figure) in [
        (3, "fig3-partition-oass"),
        (4, "fig4-partition-realtime"),
        (5, "fig5-toy-network"),
        (6, "fig6-ns-sweep"),
        (7, "fig7-changes-constant"),
        (8, "fig8-changes-random"),
    ] {
        let svg = std::fs::read_to_string(dir.join(format!("{figure}.svg"))).unwrap();
        assert!(svg.contains("<svg"), "{figure}");
        assert!(dir.join(format!("{figure}.png")).exists(), "{figure}.png");
        assert!(
            report.contains(&format!("**Figure {number}.**"))
                && report.contains(&format!("![Figure {number}]({figure}.svg)")),
            "{figure} not captioned and linked"
        );
    }
    // Figs. 7-8 leave cycle 0 out and say so.
    let fig7 = std::fs::read_to_string(dir.join("fig7-changes-constant.svg")).unwrap();
    assert!(fig7.contains("cycle 0 left out"));
}

#[test]
fn paper_rejects_zero_seeds() {
    let dir = scratch_dir("paper_zero_seeds");
    let run = empc!(&["paper", "--seeds", "0", "-o", dir.to_str().unwrap()]);
    assert_eq!(run.code, 2, "{}", run.stderr);
}

#[test]
fn paper_records_the_network_and_plant_it_ran() {
    let dir = scratch_dir("paper_plant");
    let out = dir.to_str().unwrap();
    empc!(&[
        "paper",
        "--cycles",
        "2",
        "--sweep",
        "1",
        "--seeds",
        "1",
        "--repeats",
        "1",
        "--network",
        "grid2x2",
        "--arrivals",
        "deterministic",
        "--travel",
        "free-flow",
        "-o",
        out
    ])
    .ok();
    let report = std::fs::read_to_string(dir.join("REPORT.md")).unwrap();
    for needle in [
        "Network `grid2x2` (4 junctions, 8 links) for sections 3-7; plant: deterministic arrivals, free-flow travel.",
        "## 3.1 Network `grid2x2`, constant scenario",
        "(`--arrivals deterministic`)",
        "The network `grid2x2` (`--network`) drawn from its network file",
    ] {
        assert!(report.contains(needle), "missing `{needle}`");
    }
    // The traffic command's parser answers for both commands.
    let run = empc!(&["paper", "--arrivals", "sometimes", "-o", out]);
    assert_eq!(run.code, 2, "{}", run.stderr);
    assert!(run.stderr.contains("--arrivals"), "{}", run.stderr);
    let _ = std::fs::remove_dir_all(&dir);
}
