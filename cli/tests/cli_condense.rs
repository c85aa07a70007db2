//! `empc condense` and `empc example` end to end: the shipped example spec
//! condenses to the shared traffic2d-N3 problem, the built-in example to the
//! shared files, and bad specs exit with code 2 naming the field.

use std::path::PathBuf;
use std::process::Command;

use empc::{MpqpFile, Tolerances};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn empc() -> Command {
    Command::new(env!("CARGO_BIN_EXE_empc"))
}

fn out_path(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
    dir.join(name)
}

fn assert_equal_problems(a: &empc::Mpqp, b: &empc::Mpqp) {
    for (x, y) in [
        (a.h(), b.h()),
        (a.f_theta(), b.f_theta()),
        (a.g(), b.g()),
        (a.s_theta(), b.s_theta()),
    ] {
        assert!((x - y).amax() < 1e-9);
    }
    assert!((a.f() - b.f()).amax() < 1e-9);
    assert!((a.w() - b.w()).amax() < 1e-9);
}

#[test]
fn example_spec_condenses_to_the_shared_problem() {
    let tol = Tolerances::default();
    let out = out_path("traffic2d-N3-from-spec.json");
    let run = empc()
        .arg("condense")
        .arg(root().join("examples/traffic2d-N3.toml"))
        .arg("-o")
        .arg(&out)
        .arg("--json")
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let summary: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    assert_eq!(summary["n"], 6);
    assert_eq!(summary["feasible_parameter_set"]["nonempty"], true);
    let ours = MpqpFile::read(&out, &tol).unwrap();
    let shared = MpqpFile::read(root().join("../shared/problems/traffic2d-N3.json"), &tol).unwrap();
    assert_equal_problems(&ours.problem, &shared.problem);
}

#[test]
fn example_reports_an_empty_feasible_set_beyond_five() {
    let out = out_path("traffic2d-N6.json");
    let run = empc()
        .args([
            "example",
            "traffic2d",
            "--horizon",
            "6",
            "--grid",
            "5",
            "-o",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(run.status.success());
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(stderr.contains("EMPTY"), "{stderr}");
    assert!(stderr.contains("oversaturated"), "{stderr}");
    let soft = empc()
        .args([
            "example",
            "traffic2d",
            "--horizon",
            "6",
            "--soft",
            "--grid",
            "5",
            "-o",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(soft.status.success());
    let stderr = String::from_utf8_lossy(&soft.stderr);
    assert!(stderr.contains("25 of 25 grid points"), "{stderr}");
}

#[test]
fn bad_specs_exit_2_naming_the_field() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
    let good = std::fs::read_to_string(root().join("examples/traffic2d-N3.toml")).unwrap();
    for (name, text, field) in [
        (
            "bad-shape.toml",
            good.replace("e = [38.0, 38.0]", "e = [38.0]"),
            "system.e",
        ),
        (
            "bad-horizon.toml",
            good.replace("horizon = 3", "horizon = 0"),
            "horizon",
        ),
        (
            "bad-key.toml",
            good.replace("[cost]", "[cost]\nqq = 1"),
            "qq",
        ),
        ("bad-toml.toml", "horizon = ".to_string(), "TOML"),
    ] {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        let run = empc()
            .arg("condense")
            .arg(&path)
            .arg("-o")
            .arg(dir.join("unused.json"))
            .output()
            .unwrap();
        assert_eq!(run.status.code(), Some(2), "{name}");
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert!(stderr.contains(field), "{name}: {stderr}");
    }
    let run = empc()
        .args(["example", "traffic2d", "--variant", "nope", "-o"])
        .arg(dir.join("unused.json"))
        .output()
        .unwrap();
    assert_eq!(run.status.code(), Some(2));
}
