//! Issue 14, items 2, 3 and 6: one error style with hints, one exit-code
//! rule, and the flag and output fixes, one test per message of the issue.

mod cli_common;

use cli_common::{contradictory, empc, tiny, tiny_trace, tiny_with_partition, work_dir, write};
use empc_testkit::Run;
use serde_json::json;

fn first_error(run: &Run) -> &str {
    run.stderr
        .lines()
        .find(|l| l.starts_with("error: "))
        .unwrap_or_else(|| panic!("no error line in {}", run.stderr))
}

fn hint(run: &Run) -> Option<&str> {
    run.stderr.lines().find_map(|l| l.strip_prefix("hint: "))
}

#[test]
fn a_small_h_in_a_larger_problem_blames_h_and_names_the_file() {
    let dir = work_dir("msg_small_h");
    let mut v = tiny();
    v["H"] = json!([[1.0]]);
    let path = write(&dir, "small-h.json", &v.to_string());
    let run = empc!(&["info", path.to_str().unwrap()]);
    assert_eq!(run.code, 2);
    let line = first_error(&run);
    assert!(
        line.contains("small-h.json: field `H`: wrong shape (expected 2 x 2, found 1 x 1)"),
        "{line}"
    );
}

#[test]
fn shape_nan_and_format_errors_name_the_file() {
    let dir = work_dir("msg_file_named");
    let mut shape = tiny();
    shape["w"] = json!([1.0]);
    let nan = tiny()
        .to_string()
        .replacen("\"f\":[0.0,0.0]", "\"f\":[NaN,0.0]", 1);
    let mut format = tiny();
    format["format"] = json!("mpqp-v2");
    for (name, text, needle) in [
        (
            "shape.json",
            shape.to_string(),
            "field `w`: wrong shape (expected 2 entries, found 1 entry)",
        ),
        ("nan.json", nan, "field `f`: entry 0 is not finite"),
        (
            "format.json",
            format.to_string(),
            "field `format`: expected \"mpqp-v1\", found \"mpqp-v2\"",
        ),
    ] {
        let path = write(&dir, name, &text);
        for command in ["info", "regions", "verify"] {
            let run = empc!(&[command, path.to_str().unwrap()]);
            assert_eq!(run.code, 2, "{command} {name}: {}", run.stderr);
            let line = first_error(&run);
            assert!(
                line.contains(&format!("{name}: {needle}")),
                "{command}: {line}"
            );
        }
    }
}

#[test]
fn a_partition_given_as_a_problem_or_a_trace_gets_a_hint() {
    let dir = work_dir("msg_partition_hint");
    let (problem, partition) = tiny_with_partition(&dir);
    let p = partition.to_str().unwrap();
    let run = empc!(&["info", p]);
    assert_eq!(run.code, 2);
    assert!(first_error(&run).contains("expected \"mpqp-v1\", found \"empc-partition-v1\""));
    assert!(
        hint(&run).unwrap().contains("`--partition`"),
        "{}",
        run.stderr
    );
    let run = empc!(&["verify", problem.to_str().unwrap(), "--trace", p]);
    assert_eq!(run.code, 2);
    let line = first_error(&run);
    assert!(
        line.contains("field `format`: expected \"empc-trace-v1\", found \"empc-partition-v1\""),
        "{line}"
    );
    assert!(!line.contains("invalid type"), "{line}");
    assert!(hint(&run).unwrap().contains("`--partition`"));
    // And a problem where a partition is expected.
    let run = empc!(&["locate", problem.to_str().unwrap(), "--theta", "0,0"]);
    assert_eq!(run.code, 2);
    assert!(
        hint(&run).unwrap().contains("a problem file"),
        "{}",
        run.stderr
    );
}

#[test]
fn a_truncated_problem_given_to_regions_is_a_json_error() {
    let dir = work_dir("msg_truncated");
    let text = serde_json::to_string_pretty(&tiny()).unwrap();
    let path = write(&dir, "truncated.json", &text[..text.len() / 2]);
    let run = empc!(&["regions", path.to_str().unwrap()]);
    assert_eq!(run.code, 2);
    let line = first_error(&run);
    assert!(line.contains("truncated.json: not valid JSON"), "{line}");
    assert!(!line.contains("MPC spec"), "{line}");
}

#[test]
fn nan_in_a_partition_is_named_as_written() {
    let dir = work_dir("msg_partition_nan");
    let (_, partition) = tiny_with_partition(&dir);
    let text = std::fs::read_to_string(&partition).unwrap();
    let mut value: serde_json::Value = serde_json::from_str(&text).unwrap();
    value["regions"][0]["chebyshev"]["radius"] = json!("NAN_HERE");
    let bad = serde_json::to_string_pretty(&value)
        .unwrap()
        .replace("\"NAN_HERE\"", "NaN");
    let path = write(&dir, "nan-partition.json", &bad);
    let run = empc!(&["locate", path.to_str().unwrap(), "--theta", "0,0"]);
    assert_eq!(run.code, 2);
    let line = first_error(&run);
    assert!(line.contains("nan-partition.json"), "{line}");
    assert!(line.contains("NaN is not a finite number"), "{line}");
    assert!(!line.contains("__empc"), "{line}");
}

#[test]
fn an_unwritable_png_path_is_one_plain_line() {
    let dir = work_dir("msg_png");
    let (_, partition) = tiny_with_partition(&dir);
    // A regular file where a directory is needed.
    let blocker = write(&dir, "blocker", "x");
    let out = blocker.join("fig.png");
    let run = empc!(&[
        "plot",
        partition.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(run.code, 1, "{}", run.stderr);
    assert_eq!(run.stderr.lines().count(), 1, "{}", run.stderr);
    let line = first_error(&run);
    for dump in ["Os {", "ImageError", "IoError", "kind:"] {
        assert!(!line.contains(dump), "{line}");
    }
}

#[test]
fn a_wrong_parameter_length_reads_the_same_in_solve_locate_and_oass() {
    let dir = work_dir("msg_theta_len");
    let (problem, partition) = tiny_with_partition(&dir);
    let (problem, partition) = (problem.to_str().unwrap(), partition.to_str().unwrap());
    let wording = "wrong length (expected 2 entries, the problem's parameter count p, found 3)";
    for (args, flag) in [
        (vec!["solve", problem, "--theta", "0,0,0"], "--theta"),
        (vec!["locate", partition, "--theta", "0,0,0"], "--theta"),
        (
            vec!["oass", problem, "--from", "0,0,0", "--to", "0.5,0"],
            "--from",
        ),
    ] {
        let run = empc!(&args);
        assert_eq!(run.code, 2, "{args:?}: {}", run.stderr);
        let line = first_error(&run);
        assert_eq!(line, format!("error: {flag}: {wording}"), "{args:?}");
    }
}

#[test]
fn unknown_keys_warn_everywhere_and_a_near_miss_gets_did_you_mean() {
    let dir = work_dir("msg_unknown_keys");
    let mut extra = tiny();
    extra["colour"] = json!("blue");
    let path = write(&dir, "extra.json", &extra.to_string());
    let p = path.to_str().unwrap();
    for args in [
        vec!["info", p],
        vec!["regions", p],
        vec!["solve", p, "--theta", "0,0"],
        vec!["verify", p, "--paths", "1", "--samples", "10"],
    ] {
        let run = empc!(&args);
        assert_eq!(run.code, 0, "{args:?}: {}", run.stderr);
        assert!(
            run.stderr.contains("warning: ") && run.stderr.contains("`colour`"),
            "{args:?}: {}",
            run.stderr
        );
    }
    // Traces warn the same way, in every command that reads them.
    let (problem, partition) = tiny_with_partition(&dir);
    let trace = tiny_trace(&dir, &problem);
    let mut doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&trace).unwrap()).unwrap();
    doc["colour"] = json!("blue");
    doc["steps"][0]["note"] = json!("x");
    let extra_trace = write(&dir, "extra-trace.json", &doc.to_string());
    let t = extra_trace.to_str().unwrap();
    let (problem, partition) = (problem.to_str().unwrap(), partition.to_str().unwrap());
    let page = dir.join("page.html");
    let picture = dir.join("picture.svg");
    for args in [
        vec!["verify", problem, "--trace", t],
        vec![
            "html",
            partition,
            "--trace",
            t,
            "-o",
            page.to_str().unwrap(),
        ],
        vec![
            "plot",
            partition,
            "--trace",
            t,
            "-o",
            picture.to_str().unwrap(),
        ],
    ] {
        let run = empc!(&args);
        assert_eq!(run.code, 0, "{args:?}: {}", run.stderr);
        for needle in [
            "extra-trace.json: unknown top-level key `colour` ignored",
            "extra-trace.json: unknown key `note` in `steps[0]` ignored",
        ] {
            assert!(
                run.stderr
                    .contains(&format!("warning: {}", dir.join(needle).display())),
                "{args:?}: {}",
                run.stderr
            );
        }
    }
    let mut typo = tiny();
    let a = typo.as_object_mut().unwrap().remove("theta_A").unwrap();
    typo["thetaA"] = a;
    let path = write(&dir, "typo.json", &typo.to_string());
    let run = empc!(&["info", path.to_str().unwrap()]);
    assert_eq!(run.code, 2);
    assert!(first_error(&run).contains("typo.json: field `theta_A`: missing"));
    assert_eq!(
        hint(&run),
        Some("did you mean `theta_A`? the file has a key `thetaA`")
    );
}

#[test]
fn a_duplicate_key_is_an_error_in_every_reader() {
    let dir = work_dir("msg_duplicate");
    let text = tiny()
        .to_string()
        .replacen("\"f\":[0.0,0.0]", "\"f\":[0.0,0.0],\"f\":[5.0,5.0]", 1);
    let path = write(&dir, "dup.json", &text);
    let run = empc!(&["info", path.to_str().unwrap()]);
    assert_eq!(run.code, 2);
    let line = first_error(&run);
    assert!(
        line.contains("dup.json: field `f`: duplicate key at line 1"),
        "{line}"
    );
    // The same in a trace file.
    let (problem, _) = tiny_with_partition(&dir);
    let trace = tiny_trace(&dir, &problem);
    let text = std::fs::read_to_string(&trace).unwrap().replacen(
        "\"solver\":",
        "\"solver\": \"x\", \"solver\":",
        1,
    );
    let dup_trace = write(&dir, "dup-trace.json", &text);
    let run = empc!(&[
        "verify",
        problem.to_str().unwrap(),
        "--trace",
        dup_trace.to_str().unwrap(),
    ]);
    assert_eq!(run.code, 2);
    assert!(
        first_error(&run).contains("field `solver`: duplicate key"),
        "{}",
        run.stderr
    );
}

#[test]
fn counts_are_in_the_right_number() {
    let dir = work_dir("msg_plurals");
    let (problem, partition) = tiny_with_partition(&dir);
    let run = empc!(&["regions", problem.to_str().unwrap()]);
    assert!(
        run.stdout.contains("3 regions") && run.stdout.contains(", 1 thread\n"),
        "{}",
        run.stdout
    );
    let trace = tiny_trace(&dir, &problem);
    let page = dir.join("page.html");
    let run = empc!(&[
        "html",
        partition.to_str().unwrap(),
        "--trace",
        trace.to_str().unwrap(),
        "-o",
        page.to_str().unwrap(),
    ]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    assert!(
        run.stdout.contains("(3 regions, 1 trace)"),
        "{}",
        run.stdout
    );
}

/// Item 3: the example, z1 <= -1 and z1 >= 1, gives 2 everywhere.
#[test]
fn a_problem_infeasible_everywhere_exits_2_from_every_command() {
    let dir = work_dir("exit_contradictory");
    let path = write(&dir, "contradictory.json", &contradictory().to_string());
    let p = path.to_str().unwrap();
    let mut messages = Vec::new();
    for args in [
        vec!["info", p],
        vec!["regions", p],
        vec!["verify", p],
        vec!["oass", p, "--from", "0,0", "--to", "0.5,0"],
    ] {
        let run = empc!(&args);
        assert_eq!(run.code, 2, "{args:?}: {}", run.stderr);
        let line = first_error(&run).to_string();
        assert!(
            line.contains("the feasible parameter set is empty"),
            "{args:?}: {line}"
        );
        messages.push(line);
    }
    messages.dedup();
    assert_eq!(messages.len(), 1, "one wording: {messages:?}");
    // The valid twin succeeds.
    let path = write(&dir, "tiny.json", &tiny().to_string());
    let run = empc!(&["info", path.to_str().unwrap()]);
    assert_eq!(run.code, 0, "{}", run.stderr);
}

#[test]
fn an_incomplete_path_exits_1() {
    let dir = work_dir("exit_incomplete_path");
    let path = write(&dir, "tiny.json", &tiny().to_string());
    let p = path.to_str().unwrap();
    let run = empc!(&["oass", p, "--from", "-0.9,0", "--to", "0.9,0"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let run = empc!(&[
        "oass",
        p,
        "--from",
        "-0.9,0",
        "--to",
        "0.9,0",
        "--max-changes",
        "1",
    ]);
    assert_eq!(run.code, 1, "{}{}", run.stdout, run.stderr);
    assert!(run.stdout.contains("change budget spent"), "{}", run.stdout);
}

/// Item 6: `--trace` takes one value per flag, so the partition after it
/// stays the positional argument.
#[test]
fn html_trace_takes_one_value_per_flag() {
    let dir = work_dir("flags_html_trace");
    let (problem, partition) = tiny_with_partition(&dir);
    let trace = tiny_trace(&dir, &problem);
    let page = dir.join("a/b/page.html");
    let run = empc!(&[
        "html",
        "--trace",
        trace.to_str().unwrap(),
        partition.to_str().unwrap(),
        "-o",
        page.to_str().unwrap(),
    ]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    assert!(page.exists(), "the parent directories are created");
}

fn sequence(dir: &std::path::Path, z_shift: f64) -> std::path::PathBuf {
    let mut v = tiny();
    let thetas = [-0.9, -0.3, 0.2, 0.8];
    v["thetas"] = json!(thetas.iter().map(|t| vec![*t, 0.0]).collect::<Vec<_>>());
    // The exact optimum of `tiny`: z = clip(-2 theta, 2 theta) at 1.
    v["z_ref"] = json!(thetas
        .iter()
        .map(|t: &f64| vec![(-2.0 * t).min(1.0) + z_shift, (2.0 * t).min(1.0)])
        .collect::<Vec<_>>());
    write(dir, &format!("seq-{z_shift}.json"), &v.to_string())
}

#[test]
fn oass_sequence_needs_no_file_and_fails_on_a_wrong_z_ref() {
    let dir = work_dir("flags_sequence");
    let good = sequence(&dir, 0.0);
    let run = empc!(&["oass", "--sequence", good.to_str().unwrap()]);
    assert_eq!(run.code, 0, "{}{}", run.stdout, run.stderr);
    let bad = sequence(&dir, 1e-3);
    let run = empc!(&["oass", "--sequence", bad.to_str().unwrap()]);
    assert_eq!(run.code, 1, "{}{}", run.stdout, run.stderr);
    assert!(
        run.stderr
            .contains("differ from z_ref beyond the tolerance"),
        "{}",
        run.stderr
    );
}

#[test]
fn verify_checks_z_ref_of_a_sequence_file() {
    let dir = work_dir("verify_z_ref");
    let good = sequence(&dir, 0.0);
    let run = empc!(&[
        "verify",
        good.to_str().unwrap(),
        "--paths",
        "1",
        "--samples",
        "10",
        "--json",
    ]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let report: serde_json::Value = serde_json::from_str(&run.stdout).unwrap();
    assert_eq!(report["checks"]["sequence.z_ref"]["checked"], 4);
    let bad = sequence(&dir, 1e-3);
    let run = empc!(&[
        "verify",
        bad.to_str().unwrap(),
        "--paths",
        "1",
        "--samples",
        "10",
        "--json",
    ]);
    assert_eq!(run.code, 1, "{}", run.stderr);
    let report: serde_json::Value = serde_json::from_str(&run.stdout).unwrap();
    assert_eq!(report["checks"]["sequence.z_ref"]["failed"], 4);
}

#[test]
fn solve_prints_the_active_multipliers_unless_all() {
    let dir = work_dir("flags_solve_all");
    let path = write(&dir, "tiny.json", &tiny().to_string());
    let p = path.to_str().unwrap();
    let run = empc!(&["solve", p, "--theta", "-0.9,0"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let lambda = run
        .stdout
        .lines()
        .find(|l| l.starts_with("lambda"))
        .unwrap();
    assert!(
        lambda.contains("{0: 0.8}") && lambda.contains("--all"),
        "{lambda}"
    );
    let run = empc!(&["solve", p, "--theta", "-0.9,0", "--all"]);
    let lambda = run
        .stdout
        .lines()
        .find(|l| l.starts_with("lambda"))
        .unwrap();
    assert!(lambda.contains("[0.8, 0]"), "{lambda}");
}

#[test]
fn locate_prints_readable_numbers() {
    let dir = work_dir("flags_locate");
    let (_, partition) = tiny_with_partition(&dir);
    let run = empc!(&["locate", partition.to_str().unwrap(), "--theta", "0.1,0"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let z = run.stdout.lines().find(|l| l.starts_with("z ")).unwrap();
    assert!(z.ends_with("[-0.2, 0.2]"), "{z}");
}

#[test]
fn every_flag_has_help_text() {
    for command in [
        "info", "demo", "regions", "locate", "solve", "verify", "condense", "example", "traffic",
        "paper", "plot", "html", "oass",
    ] {
        let run = empc!(&[command, "--help"]);
        assert_eq!(run.code, 0);
        let lines: Vec<&str> = run.stdout.lines().collect();
        for (k, line) in lines.iter().enumerate() {
            let t = line.trim();
            // Flags only, not the `- value: meaning` lines of possible values.
            if !t.starts_with('-') || t.starts_with("- ") {
                continue;
            }
            // `--flag <V>  help [default: x]`, or the help on the next line.
            let help = match t.split_once("  ") {
                Some((_, rest)) => rest.trim().to_string(),
                None => lines
                    .get(k + 1)
                    .map_or(String::new(), |l| l.trim().to_string()),
            };
            assert!(
                !help.is_empty() && !help.starts_with('[') && !help.starts_with('-'),
                "{command}: `{t}` has no help"
            );
        }
    }
}
