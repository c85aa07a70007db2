//! Bad mpqp-v1 files given to `empc info` and `empc solve`: each defect gives
//! its own one-line error on stderr (naming the field at fault) and exit
//! code 2, never a panic; the valid twin succeeds.

use empc_testkit::{empc, scratch_dir, write_file, Run};
use serde_json::{json, Value};

/// A valid 2-variable, 1-parameter problem: min 1/2|z|^2 + theta (z1 - z2)
/// s.t. z <= 1, theta in [-1, 1].
fn valid() -> Value {
    json!({
        "format": "mpqp-v1",
        "name": "tiny",
        "description": "test problem",
        "H": [[1.0, 0.0], [0.0, 1.0]],
        "f": [0.0, 0.0],
        "F": [[1.0], [-1.0]],
        "G": [[1.0, 0.0], [0.0, 1.0]],
        "w": [1.0, 1.0],
        "S": [[0.0], [0.0]],
        "theta_A": [[1.0], [-1.0]],
        "theta_b": [1.0, 1.0]
    })
}

/// (file name, file text, a word the error must contain).
fn bad_files() -> Vec<(&'static str, String, &'static str)> {
    let mut missing = valid();
    missing.as_object_mut().unwrap().remove("w");
    let mut shape = valid();
    shape["F"] = json!([[1.0], [-1.0], [0.0]]);
    let nan =
        serde_json::to_string(&valid())
            .unwrap()
            .replacen("\"f\":[0.0,0.0]", "\"f\":[NaN,0.0]", 1);
    assert!(nan.contains("NaN"));
    let mut indefinite = valid();
    indefinite["H"] = json!([[1.0, 2.0], [2.0, 1.0]]);
    let mut empty = valid();
    empty["theta_b"] = json!([-1.0, -1.0]);
    vec![
        ("missing-field.json", missing.to_string(), "`w`"),
        ("wrong-shape.json", shape.to_string(), "`F`"),
        ("nan.json", nan, "`f`"),
        (
            "indefinite.json",
            indefinite.to_string(),
            "positive definite",
        ),
        (
            "empty-theta.json",
            empty.to_string(),
            "parameter set is empty",
        ),
        (
            "not-json.json",
            "this is { not json".to_string(),
            "not-json.json",
        ),
    ]
}

#[test]
fn valid_twin_succeeds() {
    let dir = scratch_dir("bad_files_valid");
    let path = write_file(&dir, "valid.json", &valid().to_string());
    let p = path.to_str().unwrap();
    let Run { code, stderr, .. } = empc!(&["info", p]);
    assert_eq!(code, 0, "{stderr}");
    let Run {
        code,
        stdout,
        stderr,
    } = empc!(&["solve", p, "--theta", "0.5"]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("active set"), "{stdout}");
}

#[test]
fn each_bad_file_has_its_own_one_line_error_and_exit_2() {
    let dir = scratch_dir("bad_files");
    for command in ["info", "solve"] {
        let mut messages = Vec::new();
        for (name, text, needle) in bad_files() {
            let path = write_file(&dir, name, &text);
            let mut args = vec![command, path.to_str().unwrap()];
            if command == "solve" {
                args.extend(["--theta", "0.5"]);
            }
            let Run { code, stderr, .. } = empc!(&args);
            assert_eq!(code, 2, "{command} {name}: {stderr}");
            let lines: Vec<&str> = stderr.lines().collect();
            assert_eq!(lines.len(), 1, "{command} {name}: not one line: {stderr}");
            assert!(
                lines[0].starts_with("error: "),
                "{command} {name}: {stderr}"
            );
            assert!(
                lines[0].contains(needle),
                "{command} {name}: `{needle}` not in {stderr}"
            );
            assert!(!stderr.contains("panicked"), "{command} {name}: {stderr}");
            messages.push(lines[0].to_string());
        }
        let mut distinct = messages.clone();
        distinct.sort();
        distinct.dedup();
        assert_eq!(
            distinct.len(),
            messages.len(),
            "{command}: shared messages {messages:?}"
        );
    }
}
