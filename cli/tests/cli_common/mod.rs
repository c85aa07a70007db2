//! Fixtures of the command-line tests: the `tiny` problem and its partition
//! and trace. The runner, scratch directories and file writing are
//! empc-testkit's, re-exported under the names these tests use.

#![allow(dead_code, unused_imports)] // each test file uses a part

use std::path::{Path, PathBuf};

pub use empc_testkit::{empc, scratch_dir as work_dir, write_file as write};
use serde_json::{json, Value};

/// min 1/2|z|^2 + 2 theta1 (z1 - z2) s.t. z <= 1, theta in [-1, 1]^2:
/// two variables, two parameters (the second has no effect, so that the
/// pictures have a plane), three regions.
pub fn tiny() -> Value {
    json!({
        "format": "mpqp-v1",
        "name": "tiny",
        "description": "test problem",
        "H": [[1.0, 0.0], [0.0, 1.0]],
        "f": [0.0, 0.0],
        "F": [[2.0, 0.0], [-2.0, 0.0]],
        "G": [[1.0, 0.0], [0.0, 1.0]],
        "w": [1.0, 1.0],
        "S": [[0.0, 0.0], [0.0, 0.0]],
        "theta_A": [[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]],
        "theta_b": [1.0, 1.0, 1.0, 1.0]
    })
}

/// `tiny` plus the rows z1 <= -1 and -z1 <= -1: infeasible for every theta.
pub fn contradictory() -> Value {
    let mut v = tiny();
    v["G"] = json!([[1.0, 0.0], [0.0, 1.0], [1.0, 0.0], [-1.0, 0.0]]);
    v["w"] = json!([1.0, 1.0, -1.0, -1.0]);
    v["S"] = json!([[0.0, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0]]);
    v
}

/// Writes `tiny` and its partition into `dir`: (problem, partition).
pub fn tiny_with_partition(dir: &Path) -> (PathBuf, PathBuf) {
    let problem = write(dir, "tiny.json", &tiny().to_string());
    let partition = dir.join("tiny-partition.json");
    let run = empc!(&[
        "regions".as_ref(),
        problem.as_os_str(),
        "-o".as_ref(),
        partition.as_os_str(),
    ]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    (problem, partition)
}

/// An OASS trace of `tiny` from theta = (-0.9, 0) to (0.9, 0) in `dir`.
pub fn tiny_trace(dir: &Path, problem: &Path) -> PathBuf {
    let trace = dir.join("tiny-trace.json");
    let run = empc!(&[
        "oass".as_ref(),
        problem.as_os_str(),
        "--from".as_ref(),
        "-0.9,0".as_ref(),
        "--to".as_ref(),
        "0.9,0".as_ref(),
        "--trace".as_ref(),
        trace.as_os_str(),
    ]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    trace
}

/// `empc example random --variables 10 --rows 20 --parameters 4 --seed 1`
/// written to `dir/gen.json`: 3,818 regions, about a second to explore in
/// the test build.
pub fn generated_problem(dir: &Path) -> PathBuf {
    let path = dir.join("gen.json");
    let args = [
        "example",
        "random",
        "--variables",
        "10",
        "--rows",
        "20",
        "--parameters",
        "4",
        "--seed",
        "1",
        "-o",
        path.to_str().unwrap(),
    ];
    empc!(&args).ok();
    path
}
