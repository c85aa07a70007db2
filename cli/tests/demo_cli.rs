//! `empc demo` end to end: it exits 0 (every check holds), writes the files
//! it names, and the partition and traces it writes read back; the default
//! formulation has the paper's 44 regions and `soft3` the old 54; a loop
//! that leaves the parameter set stops with exit 1 and says so.

use empc::trace::Trace;
use empc_regions::Partition;
use empc_testkit::{empc, scratch_dir};

#[test]
fn demo_writes_what_it_names_and_verifies() {
    let dir = scratch_dir("demo");
    let out = empc!(&["demo", "--cycles", "2", "-o", dir.to_str().unwrap()]);
    let stdout = &out.stdout;
    assert_eq!(out.code, 0, "stdout: {stdout}\nstderr: {}", out.stderr);
    let named: Vec<&str> = stdout
        .lines()
        .filter_map(|l| l.strip_prefix("wrote "))
        .map(|l| l.split(' ').next().unwrap().trim_end_matches('/'))
        .collect();
    assert!(named.len() >= 4, "{stdout}");
    for path in &named {
        assert!(
            std::path::Path::new(path).exists(),
            "named but missing: {path}"
        );
    }
    // The default is the reading that gives the paper's 44 cells.
    let partition = Partition::read(dir.join("partition.json")).unwrap();
    assert_eq!(partition.regions.len(), 44);
    assert!(
        stdout.contains("formulation `paper44`: horizon 4"),
        "{stdout}"
    );
    partition
        .problem
        .problem
        .check_theta(&partition.regions[0].chebyshev_center)
        .unwrap();
    let summary = std::fs::read_to_string(dir.join("SUMMARY.md")).unwrap();
    assert!(summary.contains("every check holds"), "{summary}");
    // One OASS trace and one per sample interval for each cycle.
    let traces: Vec<_> = std::fs::read_dir(dir.join("traces")).unwrap().collect();
    assert_eq!(traces.len(), 2 * (1 + 6));
    let trace = Trace::read(dir.join("traces/cycle1-oass.json")).unwrap();
    trace
        .validate(partition.problem.problem.n(), partition.problem.problem.p())
        .unwrap();
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn demo_compares_with_the_paper_on_its_default_only() {
    let dir = scratch_dir("demo_paper_columns");
    let out = empc!(&["demo", "-o", dir.to_str().unwrap()]);
    assert_eq!(out.code, 0, "{}", out.stderr);
    // Four cycles of paper44: the paper's counts stand beside ours.
    let row = out
        .stdout
        .lines()
        .find(|l| l.starts_with("| 1 | ["))
        .expect("the row of cycle 1");
    assert!(row.contains("| 62 |") && row.contains("| 7 |"), "{row}");
    let soft = scratch_dir("demo_soft3");
    let out = empc!(&[
        "demo",
        "--formulation",
        "soft3",
        "--cycles",
        "1",
        "-o",
        soft.to_str().unwrap()
    ]);
    assert_eq!(out.code, 0, "{}", out.stderr);
    assert_eq!(
        Partition::read(soft.join("partition.json"))
            .unwrap()
            .regions
            .len(),
        54
    );
    let row = out
        .stdout
        .lines()
        .find(|l| l.starts_with("| 1 | ["))
        .expect("the row of cycle 1");
    assert!(row.contains("| - |"), "{row}");
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(&soft);
}

#[test]
fn demo_stops_when_the_queues_leave_the_parameter_set() {
    let dir = scratch_dir("demo_leaves");
    let out = empc!(&["demo", "--cycles", "5", "-o", dir.to_str().unwrap()]);
    assert_eq!(out.code, 1, "{}", out.stderr);
    assert!(
        out.stderr.contains("cycle 5: the measured queues")
            && out.stderr.contains("leave the parameter set of `paper44`"),
        "{}",
        out.stderr
    );
    let _ = std::fs::remove_dir_all(&dir);
}
