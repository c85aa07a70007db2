//! `empc demo` end to end: it exits 0 (every check holds), writes the files
//! it names, and the partition and traces it writes read back.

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
    let partition = Partition::read(dir.join("partition.json")).unwrap();
    assert!(partition.regions.len() > 10);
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
