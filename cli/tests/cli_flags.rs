//! Issue 14, item 4: every numeric flag of every command, given extreme
//! values, ends with exit 0, 1 or 2: no panic (`verify --paths
//! 18446744073709551615` was "capacity overflow"), no abort on memory
//! (`--paths 1000000000`), no hang (`regions --threads 1000000`).
//!
//! The flags come from each command's `--help`, so a new numeric flag
//! without a case here fails the test instead of going untested.

mod cli_common;

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use cli_common::{empc, tiny_trace, tiny_with_partition, work_dir};
use empc_testkit::Run;

/// The values every numeric flag is given.
const EXTREMES: &[&str] = &[
    "18446744073709551616",
    "18446744073709551615",
    "1000000000",
    "-1",
    "1e308",
    "NaN",
    "inf",
];

/// Far above the slowest accepted run (the paper's report on two cycles).
const HANG: Duration = Duration::from_secs(300);

/// Options of `empc COMMAND --help` that take a value: `--flag <VALUE>`.
fn options_with_values(command: &[&str]) -> Vec<String> {
    let mut args = command.to_vec();
    args.push("--help");
    let run = empc!(&args);
    run.stdout
        .lines()
        .filter_map(|l| {
            let t = l.trim();
            let flag = t.split_whitespace().find(|w| w.starts_with("--"))?;
            t.contains('<')
                .then(|| flag.trim_end_matches(',').to_string())
        })
        .collect()
}

/// Runs `empc` with a deadline; a run past it is killed and reported.
fn run_with_deadline(args: &[String]) -> Run {
    let mut child = Command::new(env!("CARGO_BIN_EXE_empc"))
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run empc");
    let started = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            let mut stderr = String::new();
            use std::io::Read;
            child
                .stderr
                .take()
                .unwrap()
                .read_to_string(&mut stderr)
                .unwrap();
            return Run {
                code: status.code().unwrap_or(-1),
                stdout: String::new(),
                stderr,
            };
        }
        if started.elapsed() > HANG {
            child.kill().unwrap();
            panic!("empc {args:?} hangs");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// One command: its base arguments (flag, value) that make a small valid
/// run, its numeric flags, and its other options with values.
struct Case {
    command: Vec<&'static str>,
    base: Vec<(String, String)>,
    positional: Vec<String>,
    numeric: Vec<&'static str>,
    other: Vec<&'static str>,
}

fn cases(dir: &Path) -> Vec<Case> {
    let (problem, partition) = tiny_with_partition(dir);
    let trace = tiny_trace(dir, &problem);
    let problem = problem.display().to_string();
    let partition = partition.display().to_string();
    let trace = trace.display().to_string();
    let out = |name: &str| dir.join(name).display().to_string();
    let spec = dir.join("spec.toml");
    // A spec written by `empc example` (so it is valid whatever the format).
    let spec_run = empc!(&[
        "example",
        "traffic2d",
        "-o",
        &out("example.json"),
        "--spec",
        spec.to_str().unwrap(),
    ]);
    assert_eq!(spec_run.code, 0, "{}", spec_run.stderr);
    let bench_dir = dir.join("bench");
    std::fs::create_dir_all(&bench_dir).unwrap();
    std::fs::copy(&problem, bench_dir.join("tiny.json")).unwrap();
    let pair = |f: &str, v: &str| (f.to_string(), v.to_string());
    vec![
        Case {
            command: vec!["regions"],
            base: vec![],
            positional: vec![problem.clone()],
            numeric: vec!["--horizon", "--min-radius", "--threads"],
            other: vec!["--variant", "--output", "--algorithm"],
        },
        Case {
            command: vec!["verify"],
            base: vec![pair("--paths", "1"), pair("--samples", "10")],
            positional: vec![problem.clone()],
            numeric: vec!["--paths", "--samples", "--seed"],
            other: vec!["--partition", "--trace", "--backend"],
        },
        Case {
            command: vec!["oass"],
            base: vec![pair("--from", "-0.9,0"), pair("--to", "0.9,0")],
            positional: vec![problem.clone()],
            numeric: vec!["--max-changes"],
            other: vec![
                "--from",
                "--to",
                "--trace",
                "--sequence",
                "--strategy",
                "--ns",
                "--repeat",
            ],
        },
        Case {
            command: vec!["oass"],
            base: vec![pair("--sequence", &problem)],
            positional: vec![],
            numeric: vec!["--ns", "--repeat"],
            other: vec![
                "--from",
                "--to",
                "--trace",
                "--sequence",
                "--strategy",
                "--max-changes",
            ],
        },
        Case {
            command: vec!["traffic"],
            base: vec![pair("--cycles", "2"), pair("--strategy", "mpc")],
            positional: vec![],
            numeric: vec![
                "--budget",
                "--demand",
                "--cycles",
                "--seed",
                "--horizon",
                "--sweep",
                "--ns",
                "--baselines",
                "--queue-target",
                "--soft-linear",
                "--tts-seeds",
            ],
            other: vec![
                "--network",
                "--scenario",
                "--strategy",
                "--output",
                "--controller",
                "--cycle-row",
                "--input-reference",
                "--arrivals",
                "--travel",
            ],
        },
        Case {
            command: vec!["paper"],
            base: vec![
                pair("--cycles", "2"),
                pair("--sweep", "1"),
                pair("-o", &out("paper")),
            ],
            positional: vec![],
            numeric: vec!["--seed", "--seeds", "--repeats", "--sweep", "--cycles"],
            other: vec!["--output", "--network", "--arrivals", "--travel"],
        },
        Case {
            command: vec!["plot"],
            base: vec![
                pair("-o", &out("fig.svg")),
                pair("--interval-trace", &trace),
            ],
            positional: vec![partition.clone()],
            numeric: vec!["--cycle", "--width", "--height"],
            other: vec![
                "--output",
                "--label",
                "--color",
                "--trace",
                "--interval-trace",
                "--slice",
                "--at",
                "--title",
            ],
        },
        Case {
            command: vec!["html"],
            base: vec![pair("-o", &out("page.html"))],
            positional: vec![partition.clone()],
            numeric: vec!["--ns"],
            other: vec!["--trace", "--slice", "--at", "--title", "--output"],
        },
        Case {
            command: vec!["demo"],
            base: vec![pair("-o", &out("demo"))],
            positional: vec![],
            numeric: vec!["--horizon", "--ns", "--cycles"],
            other: vec!["--output", "--formulation"],
        },
        Case {
            command: vec!["condense"],
            base: vec![pair("-o", &out("condensed.json"))],
            positional: vec![spec.display().to_string()],
            numeric: vec!["--grid"],
            other: vec!["--output"],
        },
        Case {
            command: vec!["example"],
            base: vec![pair("-o", &out("example2.json"))],
            positional: vec!["traffic2d".into()],
            numeric: vec![
                "--horizon",
                "--grid",
                "--variables",
                "--rows",
                "--parameters",
                "--states",
                "--inputs",
                "--seed",
            ],
            other: vec!["--variant", "--output", "--spec"],
        },
        Case {
            command: vec!["bench", "regions"],
            base: vec![pair("--repeat", "1")],
            positional: vec![bench_dir.display().to_string()],
            numeric: vec!["--threads", "--repeat", "--ppopt-timeout"],
            other: vec!["--ppopt", "--ppopt-algorithm"],
        },
        Case {
            command: vec!["solve"],
            base: vec![pair("--theta", "0,0")],
            positional: vec![problem.clone()],
            numeric: vec![],
            other: vec!["--theta"],
        },
        Case {
            command: vec!["locate"],
            base: vec![pair("--theta", "0,0")],
            positional: vec![partition.clone()],
            numeric: vec![],
            other: vec!["--theta"],
        },
        Case {
            command: vec!["info"],
            base: vec![],
            positional: vec![problem.clone()],
            numeric: vec![],
            other: vec![],
        },
    ]
}

#[test]
fn every_numeric_flag_survives_extreme_values() {
    let dir = work_dir("cli_flags_extremes");
    for case in cases(&dir) {
        // 1. The list of numeric flags is complete.
        for flag in options_with_values(&case.command) {
            assert!(
                case.numeric.contains(&flag.as_str()) || case.other.contains(&flag.as_str()),
                "{:?}: flag {flag} is in neither list; add it",
                case.command
            );
        }
        // 2. Each numeric flag with each extreme value.
        for flag in &case.numeric {
            for value in EXTREMES {
                let mut args: Vec<String> = case.command.iter().map(|s| s.to_string()).collect();
                args.extend(case.positional.iter().cloned());
                for (f, v) in case.base.iter().filter(|(f, _)| f != flag) {
                    args.push(f.clone());
                    args.push(v.clone());
                }
                args.push(flag.to_string());
                args.push(value.to_string());
                let run = run_with_deadline(&args);
                assert!(
                    run.ended_cleanly(),
                    "empc {args:?}: exit {}: {}",
                    run.code,
                    run.stderr
                );
            }
        }
    }
}
