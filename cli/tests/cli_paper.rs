//! `empc paper` on a short run writes a report with every section and the
//! paper's numbers beside ours.

use empc_testkit::{empc, scratch_dir};

#[test]
fn paper_writes_every_section() {
    let dir = scratch_dir("paper_short");
    let out = dir.to_str().unwrap();
    empc!(&["paper", "--cycles", "4", "--sweep", "2", "-o", out]).ok();
    let report = std::fs::read_to_string(dir.join("REPORT.md")).unwrap();
    for needle in [
        "## 1. The 2D example",
        "| 6 | empty | 0 % |",
        "[62, 64, 61, 65]",
        "## 3.1 Toy network, constant scenario",
        "## 3.2 Toy network, random scenario",
        "MPC 1024 / 835",
        "## 4. Choosing n_s",
        "n_s sweep, real-time, predicted targets",
        "| real-time (",
    ] {
        assert!(report.contains(needle), "missing `{needle}`");
    }
    assert!(dir.join("traffic-random.json").exists());
    for figure in [
        "changes-constant.svg",
        "changes-random.svg",
        "sweep-constant.svg",
    ] {
        let svg = std::fs::read_to_string(dir.join(figure)).unwrap();
        assert!(svg.contains("<svg"), "{figure}");
        assert!(report.contains(figure), "{figure} not linked");
    }
}
