//! Issue 14, item 1: outputs are atomic. A write that fails midway (here a
//! real one: the file-size limit of the process, which makes `write` fail
//! with EFBIG as a full disk fails with ENOSPC) leaves the previous file
//! intact; an output path equal to an input is refused; parent directories
//! are created for every command alike.

mod cli_common;

use std::process::Command;

use cli_common::{empc, tiny_trace, tiny_with_partition, work_dir};

/// Runs `empc ARGS` under `ulimit -f BLOCKS` (512-byte blocks in POSIX sh),
/// with SIGXFSZ ignored so that the write fails instead of killing it.
fn empc_with_file_limit(blocks: u64, args: &[&str]) -> (i32, String) {
    let script = format!("trap '' XFSZ; ulimit -f {blocks}; exec \"$0\" \"$@\"");
    let out = Command::new("sh")
        .arg("-c")
        .arg(script)
        .arg(env!("CARGO_BIN_EXE_empc"))
        .args(args)
        .output()
        .expect("run sh");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn a_disk_full_run_leaves_the_previous_partition_intact() {
    let dir = work_dir("atomic_disk_full");
    let (problem, partition) = tiny_with_partition(&dir);
    let before = std::fs::read(&partition).unwrap();
    assert!(
        before.len() > 2048,
        "the partition must exceed the limit below"
    );
    // Two blocks: the new partition cannot be written whole.
    let (code, stderr) = empc_with_file_limit(
        2,
        &[
            "regions",
            problem.to_str().unwrap(),
            "-o",
            partition.to_str().unwrap(),
        ],
    );
    assert_eq!(code, 1, "{stderr}");
    assert!(stderr.starts_with("error: "), "{stderr}");
    assert_eq!(
        std::fs::read(&partition).unwrap(),
        before,
        "the old partition changed"
    );
    let located = empc!(&["locate", partition.to_str().unwrap(), "--theta", "0,0"]);
    assert_eq!(
        located.code, 0,
        "the old partition no longer parses: {}",
        located.stderr
    );
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains("empc-tmp"))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
    // The valid twin: without the limit the same command succeeds.
    let run = empc!(&[
        "regions",
        problem.to_str().unwrap(),
        "-o",
        partition.to_str().unwrap(),
    ]);
    assert_eq!(run.code, 0, "{}", run.stderr);
}

#[test]
fn an_output_equal_to_an_input_is_refused() {
    let dir = work_dir("atomic_same_path");
    let (problem, partition) = tiny_with_partition(&dir);
    let trace = tiny_trace(&dir, &problem);
    let problem_text = std::fs::read(&problem).unwrap();
    let p = problem.to_str().unwrap();
    let part = partition.to_str().unwrap();
    let t = trace.to_str().unwrap();
    for args in [
        vec!["regions", p, "-o", p],
        vec!["oass", p, "--from", "0,0", "--to", "0.5,0", "--trace", p],
        vec!["html", part, "--trace", t, "-o", t],
        vec!["html", part, "-o", part],
    ] {
        let run = empc!(&args);
        assert_eq!(run.code, 2, "{args:?}: {}", run.stderr);
        assert!(
            run.stderr.contains("is also an input"),
            "{args:?}: {}",
            run.stderr
        );
    }
    assert_eq!(std::fs::read(&problem).unwrap(), problem_text);
    // A path that only looks different is the same file.
    let dotted = dir.join(".").join("tiny.json");
    let run = empc!(&["regions", p, "-o", dotted.to_str().unwrap()]);
    assert_eq!(run.code, 2, "{}", run.stderr);
}

#[test]
fn every_command_creates_missing_parent_directories() {
    let dir = work_dir("atomic_parents");
    let (problem, partition) = tiny_with_partition(&dir);
    let p = problem.to_str().unwrap();
    let part = partition.to_str().unwrap();
    let spec = dir.join("spec.toml");
    let new = |name: &str| dir.join("new").join(name).join("out");
    let outputs = [
        ("regions", new("regions").with_extension("json")),
        ("html", new("html").with_extension("html")),
        ("oass", new("oass").with_extension("json")),
        ("example", new("example").with_extension("json")),
        ("condense", new("condense").with_extension("json")),
    ];
    for (command, out) in &outputs {
        let o = out.to_str().unwrap();
        let args: Vec<&str> = match *command {
            "regions" => vec!["regions", p, "-o", o],
            "html" => vec!["html", part, "-o", o],
            "oass" => vec!["oass", p, "--from", "0,0", "--to", "0.5,0", "--trace", o],
            "example" => vec![
                "example",
                "traffic2d",
                "-o",
                o,
                "--spec",
                spec.to_str().unwrap(),
            ],
            _ => vec!["condense", spec.to_str().unwrap(), "-o", o],
        };
        let run = empc!(&args);
        assert_eq!(run.code, 0, "{command}: {}", run.stderr);
        assert!(out.exists(), "{command}: {} not written", out.display());
    }
}
