//! `empc bench regions --ppopt PYTHON` runs the anchor in the same run and
//! reports each run's outcome per file: a result, a timeout or a failure,
//! never a lost row. A stand-in interpreter (a shell script) plays PPOPT,
//! so that the test does not depend on PPOPT being installed.

use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};

use empc_testkit::{empc, scratch_dir, shared_path, write_file};
use serde_json::Value;

fn fake_python(dir: &Path, name: &str, body: &str) -> PathBuf {
    let path = write_file(dir, name, &format!("#!/bin/sh\n{body}\n"));
    std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755)).unwrap();
    path
}

fn bench_row(dir: &Path, python: &Path, extra: &[&str]) -> Value {
    let mut args = vec![
        "bench",
        "regions",
        dir.to_str().unwrap(),
        "--repeat",
        "1",
        "--json",
        "--ppopt",
        python.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let out = empc!(&args);
    assert_eq!(out.code, 0, "{}", out.stderr);
    let rows: Value = serde_json::from_str(&out.stdout).unwrap();
    assert_eq!(rows.as_array().unwrap().len(), 1, "{rows}");
    rows[0].clone()
}

#[test]
fn ppopt_runs_are_timed_in_the_same_run_and_failures_are_named() {
    let dir = scratch_dir("bench_ppopt");
    let problems = dir.join("problems");
    std::fs::create_dir_all(&problems).unwrap();
    std::fs::copy(
        shared_path("problems", "traffic2d-N1.json"),
        problems.join("traffic2d-N1.json"),
    )
    .unwrap();

    // The algorithm is the file's fastest unless one is named; chatter
    // before the result line is skipped.
    let ok = fake_python(
        &dir,
        "ok.sh",
        "echo \"some chatter\"; echo '{\"regions\": 5, \"seconds\": 2.5}'",
    );
    let row = bench_row(&problems, &ok, &[]);
    let run = &row["ppopt_here"];
    assert_eq!(run["status"], "ok", "{row}");
    assert_eq!(
        run["algorithm"], "combinatorial_graph",
        "the file's truth.ppopt_fastest"
    );
    assert_eq!(run["regions"], 5);
    let ours = row["seconds"].as_f64().unwrap();
    let speedup = run["speedup"].as_f64().unwrap();
    assert!((speedup - 2.5 / ours).abs() <= 1e-9 * speedup, "{row}");

    let row = bench_row(&problems, &ok, &["--ppopt-algorithm", "graph"]);
    assert_eq!(row["ppopt_here"]["algorithm"], "graph");

    let slow = fake_python(&dir, "slow.sh", "sleep 30");
    let row = bench_row(&problems, &slow, &["--ppopt-timeout", "1"]);
    assert_eq!(row["ppopt_here"]["status"], "timeout (1 s)", "{row}");
    assert!(row["ppopt_here"]["seconds"].is_null());

    let broken = fake_python(
        &dir,
        "broken.sh",
        "echo \"ModuleNotFoundError: No module named 'ppopt'\" >&2; exit 1",
    );
    let row = bench_row(&problems, &broken, &[]);
    let status = row["ppopt_here"]["status"].as_str().unwrap();
    assert!(
        status.starts_with("failed") && status.contains("No module named 'ppopt'"),
        "{status}"
    );

    let row = bench_row(&problems, &dir.join("no-such-python"), &[]);
    let status = row["ppopt_here"]["status"].as_str().unwrap();
    assert!(status.starts_with("cannot start"), "{status}");
}
