//! `empc plot` end to end: a partition written by `empc regions`, OASS
//! traces written here with the core solver, drawn as SVG (regions and
//! breakpoint markers counted) and PNG (size read from its header); bad
//! arguments exit with code 2.

use std::path::{Path, PathBuf};

use empc::oass::{Budget, OnlineSolver};
use empc::trace::{Trace, TraceEvent};
use empc::{MpqpFile, Tolerances};
use empc_testkit::{empc, scratch_dir, shared_path, Run};
use nalgebra::DVector;

fn problem() -> PathBuf {
    shared_path("problems", "traffic2d-N2.json")
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Writes the OASS traces from each state to the next; returns their paths
/// and how many breakpoints they make (events at one tau count once).
fn write_traces(dir: &Path, prefix: &str, states: &[[f64; 2]]) -> (Vec<PathBuf>, usize) {
    let file = MpqpFile::read(problem(), &Tolerances::default()).unwrap();
    let mut solver = OnlineSolver::new(&file.problem, Tolerances::default());
    let theta = |x: [f64; 2]| DVector::from_vec(x.to_vec());
    solver.cold_start(&theta(states[0])).unwrap();
    let mut paths = Vec::new();
    let mut breakpoints = 0;
    for (k, w) in states.windows(2).enumerate() {
        let initial = solver.solution().clone();
        let h = solver.homotopy(&theta(w[1]), Budget::unlimited()).unwrap();
        let trace: Trace = h.to_trace(&theta(w[0]), &theta(w[1]), &initial, "traffic2d-N2");
        let mut taus: Vec<f64> = trace
            .steps
            .iter()
            .filter(|s| !matches!(s.event, TraceEvent::Reached))
            .map(|s| s.tau_to)
            .collect();
        taus.dedup();
        breakpoints += taus.len();
        let path = dir.join(format!("{prefix}{k}.json"));
        trace.write(&path).unwrap();
        paths.push(path);
    }
    (paths, breakpoints)
}

fn png_size(path: &Path) -> (u32, u32) {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(&bytes[1..4], b"PNG");
    let be = |i: usize| u32::from_be_bytes([bytes[i], bytes[i + 1], bytes[i + 2], bytes[i + 3]]);
    (be(16), be(20))
}

#[test]
fn plots_a_partition_with_cycle_and_interval_traces() {
    let dir = scratch_dir("plot_cli_full");
    let partition = dir.join("partition.json");
    let Run {
        code, stderr: err, ..
    } = empc!(&["regions", s(&problem()), "-o", s(&partition)]);
    assert_eq!(code, 0, "{err}");
    let regions = empc_regions::Partition::read(&partition)
        .unwrap()
        .regions
        .len();
    let (cycles, b1) = write_traces(&dir, "cycle", &[[110.0, 8.0], [70.0, 40.0], [30.0, 70.0]]);
    let (intervals, b2) = write_traces(
        &dir,
        "interval",
        &[[30.0, 70.0], [25.0, 50.0], [15.0, 30.0], [10.0, 15.0]],
    );
    let svg = dir.join("fig.svg");
    let mut args: Vec<String> = vec![
        "plot".into(),
        s(&partition).into(),
        "-o".into(),
        s(&svg).into(),
        "--label".into(),
        "active-set".into(),
    ];
    for c in &cycles {
        args.extend(["--trace".into(), s(c).into()]);
    }
    for i in &intervals {
        args.extend(["--interval-trace".into(), s(i).into()]);
    }
    args.extend(["--cycle".into(), "3".into()]);
    let argv: Vec<&str> = args.iter().map(String::as_str).collect();
    let Run {
        code,
        stdout: out,
        stderr: err,
    } = empc!(&argv);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains(&format!("{regions} regions, 5 paths")),
        "{out}"
    );
    let text = std::fs::read_to_string(&svg).unwrap();
    assert_eq!(text.matches(r#"class="region""#).count(), regions);
    assert_eq!(text.matches(r#"class="breakpoint""#).count(), b1 + b2);
    assert!(text.contains("x(1|3)"), "interval labels");

    let png = dir.join("fig.png");
    let Run {
        code, stderr: err, ..
    } = empc!(&[
        "plot",
        s(&partition),
        "-o",
        s(&png),
        "--color",
        "cost",
        "--width",
        "800",
        "--height",
        "600",
    ]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(png_size(&png), (800, 600));
}

#[test]
fn bad_arguments_exit_2() {
    let dir = scratch_dir("plot_cli_bad");
    let partition = dir.join("partition.json");
    assert_eq!(
        empc!(&["regions", s(&problem()), "-o", s(&partition)]).code,
        0
    );
    let out = |name: &str| s(&dir.join(name)).to_string();
    let cases: Vec<Vec<String>> = vec![
        vec![out("fig.pdf")],
        vec![out("fig.svg"), "--slice".into(), "0,1".into()],
        vec![
            out("fig.svg"),
            "--slice".into(),
            "0,5".into(),
            "--at".into(),
            "1,2".into(),
        ],
        vec![out("fig.svg"), "--width".into(), "10".into()],
        vec![out("fig.svg"), "--trace".into(), s(&problem()).into()],
    ];
    for case in cases {
        let mut argv = vec!["plot", s(&partition), "-o"];
        argv.extend(case.iter().map(String::as_str));
        let Run {
            code, stderr: err, ..
        } = empc!(&argv);
        assert_eq!(code, 2, "{argv:?}: {err}");
        assert!(err.starts_with("error: "), "{err}");
    }
    // The valid twin.
    assert_eq!(
        empc!(&["plot", s(&partition), "-o", &out("fig.svg")]).code,
        0
    );
    // A one-parameter partition has nothing to draw in a plane.
    let one = dir.join("portfolio.json");
    let portfolio = problem().with_file_name("ppopt-portfolio8.json");
    assert_eq!(empc!(&["regions", s(&portfolio), "-o", s(&one)]).code, 0);
    let Run {
        code, stderr: err, ..
    } = empc!(&["plot", s(&one), "-o", &out("p1.svg")]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("p >= 2"), "{err}");
}
