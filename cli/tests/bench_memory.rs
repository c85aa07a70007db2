//! Memory of an exploration: `empc bench regions` reports what it adds to
//! the resident set, per region. A 5-parameter partition of ~42,000 regions
//! once took 1.3 GB resident, about 31 KB a region, where a region's data
//! is well under 2 KB (exploration state kept to the end, facets of closed
//! regions never dropped); the goal is at most ~4 KB a region.

mod cli_common;

use empc_testkit::{empc, scratch_dir};
use serde_json::Value;

#[test]
fn an_exploration_adds_at_most_4_kb_a_region() {
    if !std::path::Path::new("/proc/self/clear_refs").exists() {
        eprintln!("skipped: no /proc/self/clear_refs to reset the peak resident set");
        return;
    }
    let dir = scratch_dir("bench_memory");
    cli_common::generated_problem(&dir);
    let out = empc!(&["bench", "regions", dir.to_str().unwrap(), "--json"]).ok();
    let rows: Value = serde_json::from_str(&out.stdout).unwrap();
    let row = &rows[0];
    let regions = row["regions"].as_u64().unwrap();
    assert!(regions > 3000, "{regions} regions");
    let per_region = row["explore_kb_per_region"]
        .as_f64()
        .expect("the resident set is readable here");
    assert!(
        per_region <= 4.0,
        "{per_region:.2} KB a region over {regions} regions (peak {} KB)",
        row["peak_rss_kb"]
    );
    std::fs::remove_dir_all(&dir).ok();
}
