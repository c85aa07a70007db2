//! `empc regions` and `empc locate` end to end on a problem whose partition
//! is known in closed form: min 1/2|z|^2 - theta'z s.t. z <= 1 componentwise,
//! theta in [-3, 3]^2, so z = min(theta, 1) and the four regions are the
//! quadrants around (1, 1).

use std::path::PathBuf;
use std::process::Command;

use serde_json::{json, Value};

fn problem() -> Value {
    json!({
        "format": "mpqp-v1",
        "name": "clip",
        "description": "z = min(theta, 1) componentwise",
        "H": [[1.0, 0.0], [0.0, 1.0]],
        "f": [0.0, 0.0],
        "F": [[-1.0, 0.0], [0.0, -1.0]],
        "G": [[1.0, 0.0], [0.0, 1.0]],
        "w": [1.0, 1.0],
        "S": [[0.0, 0.0], [0.0, 0.0]],
        "theta_A": [[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]],
        "theta_b": [3.0, 3.0, 3.0, 3.0]
    })
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("empc-regions-cli-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn empc(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_empc"))
        .args(args)
        .output()
        .expect("runs")
}

#[test]
fn regions_json_then_locate() {
    let dir = scratch("ok");
    let problem_path = dir.join("clip.json");
    std::fs::write(&problem_path, problem().to_string()).unwrap();
    let partition_path = dir.join("partition.json");
    let out = empc(&[
        "regions",
        problem_path.to_str().unwrap(),
        "-o",
        partition_path.to_str().unwrap(),
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary: Value = serde_json::from_slice(&out.stdout).expect("stdout is only JSON");
    assert_eq!(summary["regions"], 4);
    let keys: Vec<&str> = summary
        .as_object()
        .unwrap()
        .keys()
        .map(|k| k.as_str())
        .collect();
    assert_eq!(keys.len(), 5, "{keys:?}");
    for key in ["regions", "seconds", "lps", "qps", "threads"] {
        assert!(summary.get(key).is_some(), "{key}");
    }
    // theta = (2, 0): row 0 active, z = (1, 0), lambda_0 = theta_1 - 1 = 1.
    let out = empc(&[
        "locate",
        partition_path.to_str().unwrap(),
        "--theta",
        "2,0",
        "--json",
    ]);
    assert!(out.status.success());
    let located: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(located["active_set"], json!([0]));
    let z = located["z"].as_array().unwrap();
    assert!((z[0].as_f64().unwrap() - 1.0).abs() < 1e-12 && z[1].as_f64().unwrap().abs() < 1e-12);
    assert!((located["lambda"][0].as_f64().unwrap() - 1.0).abs() < 1e-12);
    // Outside Theta: no region, exit 1.
    let out = empc(&["locate", partition_path.to_str().unwrap(), "--theta", "9,9"]);
    assert_eq!(out.status.code(), Some(1));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_input_exits_2_naming_the_field() {
    let dir = scratch("bad");
    let mut bad = problem();
    bad["w"] = json!([1.0]);
    let path = dir.join("bad.json");
    std::fs::write(&path, bad.to_string()).unwrap();
    let out = empc(&["regions", path.to_str().unwrap(), "--json"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("`w`"));
    let partition = dir.join("not-a-partition.json");
    std::fs::write(&partition, problem().to_string()).unwrap();
    let out = empc(&["locate", partition.to_str().unwrap(), "--theta", "0,0"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("format"));
    std::fs::remove_dir_all(&dir).ok();
}
