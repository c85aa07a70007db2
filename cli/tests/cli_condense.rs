//! `empc condense` and `empc example` end to end: the shipped example spec
//! condenses to the shared traffic2d-N3 problem, the built-in example to the
//! shared files, and bad specs exit with code 2 naming the field.

use std::path::PathBuf;

use empc::{MpqpFile, Tolerances};
use empc_testkit::{empc, scratch_dir, shared_path, write_file};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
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
    let out = scratch_dir("condense_spec").join("traffic2d-N3-from-spec.json");
    let spec = root().join("examples/traffic2d-N3.toml");
    let run = empc!(&[
        "condense",
        spec.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--json"
    ])
    .ok();
    let summary: serde_json::Value = serde_json::from_str(&run.stdout).unwrap();
    assert_eq!(summary["n"], 6);
    assert_eq!(summary["feasible_parameter_set"]["nonempty"], true);
    let ours = MpqpFile::read(&out, &tol).unwrap();
    let shared = MpqpFile::read(shared_path("problems", "traffic2d-N3.json"), &tol).unwrap();
    assert_equal_problems(&ours.problem, &shared.problem);
}

#[test]
fn example_reports_an_empty_feasible_set_beyond_five() {
    let path = scratch_dir("condense_n6").join("traffic2d-N6.json");
    let out = path.to_str().unwrap();
    let run = empc!(&[
        "example",
        "traffic2d",
        "--horizon",
        "6",
        "--grid",
        "5",
        "-o",
        out
    ]);
    assert!(run.code == 0);
    let stderr = &run.stderr;
    assert!(stderr.contains("EMPTY"), "{stderr}");
    assert!(stderr.contains("oversaturated"), "{stderr}");
    let soft = empc!(&[
        "example",
        "traffic2d",
        "--horizon",
        "6",
        "--soft",
        "--grid",
        "5",
        "-o",
        out,
    ]);
    assert!(soft.code == 0);
    let stderr = &soft.stderr;
    assert!(stderr.contains("25 of 25 grid points"), "{stderr}");
}

#[test]
fn bad_specs_exit_2_naming_the_field() {
    let dir = scratch_dir("condense_bad_specs");
    let unused = dir.join("unused.json");
    let unused = unused.to_str().unwrap();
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
        let path = write_file(&dir, name, &text);
        let run = empc!(&["condense", path.to_str().unwrap(), "-o", unused]);
        assert_eq!(run.code, 2, "{name}");
        let stderr = &run.stderr;
        assert!(stderr.contains(field), "{name}: {stderr}");
    }
    let run = empc!(&["example", "traffic2d", "--variant", "nope", "-o", unused]);
    assert_eq!(run.code, 2);
}
