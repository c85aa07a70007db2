//! `empc regions` and `empc locate` end to end on a problem whose partition
//! is known in closed form: min 1/2|z|^2 - theta'z s.t. z <= 1 componentwise,
//! theta in [-3, 3]^2, so z = min(theta, 1) and the four regions are the
//! quadrants around (1, 1).

mod cli_common;

use empc_testkit::{empc, scratch_dir};
use serde_json::{json, Value};

fn problem() -> Value {
    empc_testkit::clip_problem()
}

#[test]
fn regions_json_then_locate() {
    let dir = scratch_dir("regions_cli_ok");
    let problem_path = dir.join("clip.json");
    std::fs::write(&problem_path, problem().to_string()).unwrap();
    let partition_path = dir.join("partition.json");
    let out = empc!(&[
        "regions",
        problem_path.to_str().unwrap(),
        "-o",
        partition_path.to_str().unwrap(),
        "--json",
    ]);
    assert!(out.code == 0, "{}", out.stderr);
    let summary: Value = serde_json::from_str(&out.stdout).expect("stdout is only JSON");
    assert_eq!(summary["regions"], 4);
    let keys: Vec<&str> = summary
        .as_object()
        .unwrap()
        .keys()
        .map(|k| k.as_str())
        .collect();
    assert_eq!(keys.len(), 7, "{keys:?}");
    for key in [
        "regions",
        "seconds",
        "lps",
        "qps",
        "threads",
        "unresolved",
        "complete",
    ] {
        assert!(summary.get(key).is_some(), "{key}");
    }
    assert_eq!(summary["unresolved"], 0);
    assert_eq!(summary["complete"], true);
    // theta = (2, 0): row 0 active, z = (1, 0), lambda_0 = theta_1 - 1 = 1.
    let out = empc!(&[
        "locate",
        partition_path.to_str().unwrap(),
        "--theta",
        "2,0",
        "--json",
    ]);
    assert!(out.code == 0);
    let located: Value = serde_json::from_str(&out.stdout).unwrap();
    assert_eq!(located["active_set"], json!([0]));
    let z = located["z"].as_array().unwrap();
    assert!((z[0].as_f64().unwrap() - 1.0).abs() < 1e-12 && z[1].as_f64().unwrap().abs() < 1e-12);
    assert!((located["lambda"][0].as_f64().unwrap() - 1.0).abs() < 1e-12);
    // Outside Theta: no region, exit 1.
    let out = empc!(&["locate", partition_path.to_str().unwrap(), "--theta", "9,9"]);
    assert_eq!(out.code, 1);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_input_exits_2_naming_the_field() {
    let dir = scratch_dir("regions_cli_bad");
    let mut bad = problem();
    bad["w"] = json!([1.0]);
    let path = dir.join("bad.json");
    std::fs::write(&path, bad.to_string()).unwrap();
    let out = empc!(&["regions", path.to_str().unwrap(), "--json"]);
    assert_eq!(out.code, 2);
    assert!(out.stderr.contains("`w`"));
    let partition = dir.join("not-a-partition.json");
    std::fs::write(&partition, problem().to_string()).unwrap();
    let out = empc!(&["locate", partition.to_str().unwrap(), "--theta", "0,0"]);
    assert_eq!(out.code, 2);
    assert!(out.stderr.contains("format"));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn unresolved_facets_exit_1_unless_allowed_and_readers_warn() {
    // z = min(theta, 0.99) on [-1, 1]^2, quadrants of radii 0.995 and
    // 0.005. The explorer measures --min-radius after mapping the box to
    // half-width 128 (theta x128: radii 127 and 0.64): with 0.768 only the
    // large quadrant counts; the probes beyond its facets find the thin
    // quadrants, which do not, so those facets stay unresolved.
    // Before: exit 0, "unresolved 2" in the text only.
    let dir = scratch_dir("regions_cli_incomplete");
    let problem_path = dir.join("clip.json");
    let mut small = problem();
    small["w"] = json!([0.99, 0.99]);
    small["theta_b"] = json!([1.0, 1.0, 1.0, 1.0]);
    std::fs::write(&problem_path, small.to_string()).unwrap();
    let partition_path = dir.join("partition.json");
    let (problem_arg, partition_arg) = (
        problem_path.to_str().unwrap(),
        partition_path.to_str().unwrap(),
    );
    let args = [
        "regions",
        problem_arg,
        "--min-radius",
        "0.768",
        "-o",
        partition_arg,
    ];
    let out = empc!(&args);
    assert_eq!(out.code, 1);
    let stderr = &out.stderr;
    assert!(
        stderr.contains("unresolved facet") && stderr.contains("region 0 facet"),
        "{stderr}"
    );
    assert!(
        !partition_path.exists(),
        "no file without --allow-incomplete"
    );
    let mut allowed = args.to_vec();
    allowed.extend(["--allow-incomplete", "--json"]);
    let out = empc!(&allowed);
    assert!(out.code == 0, "{}", out.stderr);
    let summary: Value = serde_json::from_str(&out.stdout).unwrap();
    assert_eq!(summary["complete"], false);
    assert!(summary["unresolved"].as_u64().unwrap() > 0);
    let written: Value =
        serde_json::from_str(&std::fs::read_to_string(&partition_path).unwrap()).unwrap();
    assert!(!written["incomplete"]["unresolved"]
        .as_array()
        .unwrap()
        .is_empty());
    let out = empc!(&["locate", partition_arg, "--theta", "0,0"]);
    assert!(out.stderr.contains("INCOMPLETE"));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn ill_conditioned_h_exits_2_with_the_reason() {
    // H = R diag(1, 1e-12) R' for a rotation R: positive definite, but the
    // laws would lose 12 digits. Before: 2 regions, 4 unresolved facets, exit 0.
    let (c, s) = (0.6_f64, 0.8_f64);
    let (l1, l2) = (1.0, 1e-12);
    let h = [
        [c * c * l1 + s * s * l2, c * s * (l1 - l2)],
        [c * s * (l1 - l2), s * s * l1 + c * c * l2],
    ];
    let dir = scratch_dir("regions_cli_cond");
    let mut bad = problem();
    bad["H"] = json!(h);
    let path = dir.join("cond.json");
    std::fs::write(&path, bad.to_string()).unwrap();
    let out = empc!(&["regions", path.to_str().unwrap()]);
    assert_eq!(out.code, 2);
    let stderr = &out.stderr;
    assert!(
        stderr.contains("condition number") && stderr.contains("`H`"),
        "{stderr}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn generators_are_seeded_and_deterministic() {
    let dir = scratch_dir("regions_cli_gen");
    let write = |args: &[&str], name: &str| -> String {
        let path = dir.join(name);
        let mut all = args.to_vec();
        all.extend(["-o", path.to_str().unwrap()]);
        let out = empc!(&all);
        assert!(out.code == 0, "{}", out.stderr);
        std::fs::read_to_string(&path).unwrap()
    };
    let random = [
        "example",
        "random",
        "--variables",
        "5",
        "--rows",
        "12",
        "--parameters",
        "3",
    ];
    let a = write(&[&random[..], &["--seed", "3"]].concat(), "a.json");
    let b = write(&[&random[..], &["--seed", "3"]].concat(), "b.json");
    let c = write(&[&random[..], &["--seed", "4"]].concat(), "c.json");
    assert_eq!(a, b);
    assert_ne!(a, c);
    let doc: Value = serde_json::from_str(&a).unwrap();
    assert_eq!(doc["G"].as_array().unwrap().len(), 12 + 10);
    assert_eq!(doc["meta"]["seed"], 3);
    let mpc = [
        "example",
        "mpc",
        "--states",
        "3",
        "--inputs",
        "2",
        "--horizon",
        "2",
        "--seed",
        "9",
    ];
    let m1 = write(&mpc, "m1.json");
    assert_eq!(m1, write(&mpc, "m2.json"));
    let doc: Value = serde_json::from_str(&m1).unwrap();
    assert_eq!(doc["meta"]["A"].as_array().unwrap().len(), 3);
    // Both enumerate cleanly.
    for name in ["a.json", "m1.json"] {
        let path = dir.join(name);
        let out = empc!(&["regions", path.to_str().unwrap(), "--json"]);
        assert!(out.code == 0, "{name}: {}", out.stderr);
    }
    let out = empc!(&[
        "example",
        "random",
        "--variables",
        "0",
        "-o",
        dir.join("z.json").to_str().unwrap(),
    ]);
    assert_eq!(out.code, 2);
    assert!(out.stderr.contains("variables"));
    std::fs::remove_dir_all(&dir).ok();
}

/// Progress reaches a pipe (a CI log), not only a terminal: with stderr
/// captured, `empc regions` writes lines with the region count, the frontier
/// and the rate. Before: nothing at all when stderr was not a terminal. The
/// interval comes from EMPC_PROGRESS_SECONDS so that the test does not
/// depend on how long the exploration takes; a bad value is a warning.
#[test]
fn progress_lines_reach_a_pipe() {
    let dir = scratch_dir("regions_cli_progress");
    // 3,818 regions: about a second in the test build, ten lines at 0.1 s.
    let problem = cli_common::generated_problem(&dir);
    let explore = |interval: &str| {
        std::process::Command::new(env!("CARGO_BIN_EXE_empc"))
            .args(["regions", problem.to_str().unwrap(), "--json"])
            .env("EMPC_PROGRESS_SECONDS", interval)
            .output()
            .unwrap()
    };
    let out = explore("0");
    assert!(out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    let lines: Vec<&str> = stderr
        .lines()
        .filter(|l| l.starts_with("empc regions:"))
        .collect();
    assert!(
        lines
            .iter()
            .any(|l| l.contains("regions, frontier") && l.contains("regions/s")),
        "no progress line with counts in:\n{stderr}"
    );
    let out = explore("soon");
    assert!(out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("EMPC_PROGRESS_SECONDS=\"soon\" is not a number of seconds"),
        "{stderr}"
    );
    std::fs::remove_dir_all(&dir).ok();
}
