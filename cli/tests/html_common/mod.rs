//! Shared set-up of the page tests: the built-in traffic2d example (N = 2,
//! it carries row labels), its partition through `empc regions`, an OASS
//! trace across it written with the online solver, and the page through
//! `empc html`.

// Each test binary uses its own subset of the fixture.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

use empc::oass::{Budget, OnlineSolver};
use empc::trace::Trace;
use empc::Tolerances;
use empc_regions::Partition;
use nalgebra::DVector;

pub fn empc() -> Command {
    Command::new(env!("CARGO_BIN_EXE_empc"))
}

/// A fresh directory for one test's files.
pub use empc_testkit::scratch_dir as work_dir;

fn run_ok(cmd: &mut Command) -> String {
    let out = cmd.output().unwrap();
    assert!(
        out.status.success(),
        "{cmd:?} failed:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// What one page was built from.
pub struct Fixture {
    pub partition_path: PathBuf,
    pub partition: Partition,
    pub trace_path: PathBuf,
    pub trace: Trace,
    pub page: PathBuf,
    /// What `empc html` printed.
    pub stdout: String,
}

/// The OASS trace of the straight path `from -> to`.
pub fn oass_path(partition: &Partition, from: &[f64], to: &[f64]) -> Trace {
    let from = DVector::from_column_slice(from);
    let to = DVector::from_column_slice(to);
    let qp = &partition.problem.problem;
    let mut solver = OnlineSolver::new(qp, Tolerances::default());
    solver.cold_start(&from).unwrap();
    let initial = solver.solution().clone();
    let h = solver.homotopy(&to, Budget::unlimited()).unwrap();
    h.to_trace(&from, &to, &initial, &partition.problem.name)
}

/// The OASS trace between two region centres: the pair of centres with the
/// smallest and the largest theta_1 + theta_2, a path across the partition.
pub fn oass_trace(partition: &Partition) -> Trace {
    let sum = |i: usize| partition.regions[i].chebyshev_center.sum();
    let ids: Vec<usize> = (0..partition.regions.len()).collect();
    let lo = *ids
        .iter()
        .min_by(|&&a, &&b| sum(a).total_cmp(&sum(b)))
        .unwrap();
    let hi = *ids
        .iter()
        .max_by(|&&a, &&b| sum(a).total_cmp(&sum(b)))
        .unwrap();
    oass_path(
        partition,
        partition.regions[lo].chebyshev_center.as_slice(),
        partition.regions[hi].chebyshev_center.as_slice(),
    )
}

/// A small mpQP with p = 3: z (n = 2) is the projection of
/// `(theta1 + 0.3 theta3, theta2 - 0.2 theta3)` onto the box |z_i| <= 1 cut
/// by z1 + z2 <= 1.5, for theta in [-3, 3]^3.
pub const PROJECTION_P3: &str = r#"{
  "format": "mpqp-v1", "name": "projection-p3",
  "H": [[1, 0], [0, 1]], "f": [0, 0], "F": [[-1, 0, -0.3], [0, -1, 0.2]],
  "G": [[1, 0], [0, 1], [-1, 0], [0, -1], [1, 1]], "w": [1, 1, 1, 1, 1.5],
  "S": [[0, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0]],
  "theta_A": [[1, 0, 0], [0, 1, 0], [0, 0, 1], [-1, 0, 0], [0, -1, 0], [0, 0, -1]],
  "theta_b": [3, 3, 3, 3, 3, 3]
}"#;

fn partition_of(dir: &Path, problem: &Path) -> (PathBuf, Partition) {
    let partition_path = dir.join("partition.json");
    run_ok(
        empc()
            .arg("regions")
            .arg(problem)
            .arg("-o")
            .arg(&partition_path),
    );
    let partition = Partition::read(&partition_path).unwrap();
    (partition_path, partition)
}

/// Example, partition, trace and page in `dir`, with `extra` arguments for
/// `empc html`.
pub fn build(dir: &Path, extra: &[&str]) -> Fixture {
    let problem = dir.join("traffic2d-N2.json");
    run_ok(
        empc()
            .args(["example", "traffic2d", "--horizon", "2", "-o"])
            .arg(&problem),
    );
    let (partition_path, partition) = partition_of(dir, &problem);
    let trace = oass_trace(&partition);
    finish(dir, partition_path, partition, trace, extra)
}

/// The p = 3 problem's partition and a trace in the plane theta3 = 1, with
/// the page drawn as the slice `--slice 0,1 --at 0,0,1` plus `extra`.
pub fn build_slice(dir: &Path, extra: &[&str]) -> Fixture {
    let problem = dir.join("projection-p3.json");
    std::fs::write(&problem, PROJECTION_P3).unwrap();
    let (partition_path, partition) = partition_of(dir, &problem);
    let trace = oass_path(&partition, &[-2.5, -2.8, 1.0], &[2.5, 2.0, 1.0]);
    let mut args = vec!["--slice", "0,1", "--at", "0,0,1"];
    args.extend_from_slice(extra);
    finish(dir, partition_path, partition, trace, &args)
}

fn finish(
    dir: &Path,
    partition_path: PathBuf,
    partition: Partition,
    trace: Trace,
    extra: &[&str],
) -> Fixture {
    let trace_path = dir.join("trace.json");
    trace.write(&trace_path).unwrap();
    let page = dir.join("oass.html");
    let stdout = run_ok(
        empc()
            .arg("html")
            .arg(&partition_path)
            .arg("--trace")
            .arg(&trace_path)
            .args(extra)
            .arg("-o")
            .arg(&page),
    );
    Fixture {
        partition_path,
        partition,
        trace_path,
        trace,
        page,
        stdout,
    }
}

/// The text between `open` (inclusive of its end) and the next `close`.
pub fn between<'a>(text: &'a str, open: &str, close: &str) -> Option<&'a str> {
    let start = text.find(open)? + open.len();
    let end = text[start..].find(close)? + start;
    Some(&text[start..end])
}
