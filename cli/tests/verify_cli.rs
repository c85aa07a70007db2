//! `empc verify FILE --trace T` end to end on a hand-made trace whose
//! breakpoints are known in closed form: a clean trace exits 0, a corrupted
//! one exits 1 naming the check, a malformed one exits 2.

use std::path::PathBuf;

use empc_testkit::{empc, shared_path, write_file, Run};
use serde_json::{json, Value};

fn problem() -> Value {
    empc_testkit::clip_problem()
}

/// theta from (0, 0) to (2, 0.5): z1 reaches 1 at tau = 1/2 (row 0 added),
/// then lambda_0 = 2 tau - 1 grows to 1 at tau = 1.
fn trace() -> Value {
    json!({
        "format": "empc-trace-v1",
        "solver": "hand-made",
        "problem": "clip",
        "theta_from": [0.0, 0.0],
        "theta_to": [2.0, 0.5],
        "initial": {"active_set": [], "z": [0.0, 0.0], "lambda": []},
        "steps": [
            {"tau_from": 0.0, "tau_to": 0.5, "active_set": [], "z": [1.0, 0.25], "lambda": [],
             "event": {"kind": "added", "row": 0}},
            {"tau_from": 0.5, "tau_to": 1.0, "active_set": [0], "z": [1.0, 0.5], "lambda": [1.0],
             "event": {"kind": "reached"}}
        ]
    })
}

fn dir() -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("verify_cli");
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn write(name: &str, v: &str) -> String {
    write_file(&dir(), name, v).to_string_lossy().into_owned()
}

#[test]
fn clean_trace_passes_with_json_report() {
    let p = write("clip.json", &problem().to_string());
    let t = write("clean.json", &trace().to_string());
    let Run {
        code,
        stdout,
        stderr,
    } = empc!(&["verify", &p, "--trace", &t, "--json"]);
    assert_eq!(code, 0, "{stdout}{stderr}");
    let report: Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(report["ok"], true);
    assert!(
        report["checks"]["homotopy.kkt"]["checked"]
            .as_u64()
            .unwrap()
            >= 5
    );
    assert_eq!(report["checks"]["homotopy.event"]["failed"], 0);
    assert!(report["failures"].as_array().unwrap().is_empty());
    assert!(
        report["worst"]["kkt.stationarity"]["value"]
            .as_f64()
            .unwrap()
            < 1e-9
    );
    // The table form says OK.
    let Run { code, stdout, .. } = empc!(&["verify", &p, "--trace", &t]);
    assert_eq!(code, 0);
    assert!(stdout.contains("OK:"), "{stdout}");
}

#[test]
fn corrupted_traces_fail_with_the_check_named() {
    let p = write("clip.json", &problem().to_string());
    // Wrong event row: row 1 never reaches its bound on this path.
    let mut bad = trace();
    bad["steps"][0]["event"]["row"] = json!(1);
    let t = write("wrong-row.json", &bad.to_string());
    let Run { code, stdout, .. } = empc!(&["verify", &p, "--trace", &t, "--json"]);
    assert_eq!(code, 1);
    let report: Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(report["ok"], false);
    assert!(
        report["checks"]["homotopy.event"]["failed"]
            .as_u64()
            .unwrap()
            >= 1
    );
    // Wrong breakpoint tau (z kept).
    let mut bad = trace();
    bad["steps"][0]["tau_to"] = json!(0.6);
    bad["steps"][1]["tau_from"] = json!(0.6);
    let t = write("wrong-tau.json", &bad.to_string());
    let Run { code, stdout, .. } = empc!(&["verify", &p, "--trace", &t]);
    assert_eq!(code, 1);
    assert!(
        stdout.contains("homotopy.kkt") && stdout.contains("FAIL"),
        "{stdout}"
    );
}

#[test]
fn malformed_trace_is_bad_input() {
    let p = write("clip.json", &problem().to_string());
    let t = write("not-json.json", "{ nope");
    let Run { code, stderr, .. } = empc!(&["verify", &p, "--trace", &t]);
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.starts_with("error: ")
            && stderr.contains("not-json.json")
            && stderr.contains("not valid JSON"),
        "{stderr}"
    );
    let mut bad = trace();
    bad["theta_to"] = json!([1.0]);
    let t = write("short-theta.json", &bad.to_string());
    let Run { code, stderr, .. } = empc!(&["verify", &p, "--trace", &t]);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("theta_to"), "{stderr}");
}

fn shared(name: &str) -> String {
    shared_path("problems", name).to_string_lossy().into_owned()
}

#[test]
fn default_run_builds_partition_and_paths_and_passes() {
    let p = shared("traffic2d-N2.json");
    let Run {
        code,
        stdout,
        stderr,
    } = empc!(&["verify", &p, "--certify", "--seed", "5", "--json"]);
    assert_eq!(code, 0, "{stdout}{stderr}");
    let report: Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(report["ok"], true);
    for check in [
        "oass.run",
        "homotopy.kkt",
        "homotopy.reference_z",
        "homotopy.region",
        "partition.coverage",
        "partition.continuity",
        "certified.facets",
        "certified.overlap",
    ] {
        assert!(
            report["checks"][check]["checked"].as_u64().unwrap_or(0) > 0,
            "{check} did not run: {stdout}"
        );
    }
    assert_eq!(report["checks"]["oass.run"]["checked"], 8);
}

#[test]
fn corrupted_partition_file_fails_and_foreign_one_is_bad_input() {
    let p = shared("traffic2d-N2.json");
    let part = dir().join("n2-partition.json");
    let Run { code, stderr, .. } = empc!(&["regions", &p, "-o", part.to_str().unwrap()]);
    assert_eq!(code, 0, "{stderr}");
    let text = std::fs::read_to_string(&part).unwrap();
    let Run { code, stderr, .. } = empc!(&[
        "verify",
        &p,
        "--partition",
        part.to_str().unwrap(),
        "--paths",
        "2",
    ]);
    assert_eq!(code, 0, "{stderr}");
    // Perturb one law offset by 1e-3.
    let mut v: Value = serde_json::from_str(&text).unwrap();
    let k0 = v["regions"][0]["primal"]["k"][0].as_f64().unwrap();
    v["regions"][0]["primal"]["k"][0] = json!(k0 + 1e-3);
    let bad = write("n2-bad-law.json", &v.to_string());
    let Run { code, stdout, .. } = empc!(&[
        "verify",
        &p,
        "--partition",
        &bad,
        "--paths",
        "0",
        "--certify",
        "--json",
    ]);
    assert_eq!(code, 1);
    let report: Value = serde_json::from_str(&stdout).unwrap();
    assert!(
        report["checks"]["certified.law"]["failed"]
            .as_u64()
            .unwrap()
            >= 1,
        "{stdout}"
    );
    // A partition of another problem is bad input.
    let other = shared("traffic2d-N3.json");
    let Run { code, stderr, .. } =
        empc!(&["verify", &other, "--partition", part.to_str().unwrap()]);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("another problem"), "{stderr}");
}
