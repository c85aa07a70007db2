//! `empc export c` end to end: the header compiles warning-free as C99
//! (`cc -std=c99 -Wall -Wextra -Werror -pedantic`), and a small C driver
//! evaluates it at 10,000 seeded theta on every shared problem and on the
//! demo's partitions (the default paper44, and soft3: traffic2d, horizon 3,
//! soft constraints). Its region and
//! z must equal `Partition::evaluate` (the same stored tree) to 1e-12, and
//! at every point it must answer what the linear scan answers: "outside"
//! exactly where the scan finds no region, otherwise the scan's region or
//! one whose law gives the same z to 1e-12.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use empc::Tolerances;
use empc_regions::Partition;
use empc_testkit::{empc, scratch_dir, shared_files};
use nalgebra::DVector;

const SAMPLES: usize = 10_000;

const DRIVER: &str = r#"
#include <stdio.h>
#include "mpc_law.h"

int main(void)
{
    mpc_law_real theta[MPC_LAW_N_PARAMS];
    mpc_law_real z[MPC_LAW_N_OUTPUTS];
    double value;
    int i, code;
    for (;;) {
        for (i = 0; i < MPC_LAW_N_PARAMS; ++i) {
            if (scanf("%lf", &value) != 1) {
                return 0;
            }
            theta[i] = (mpc_law_real)value;
        }
        code = mpc_law_evaluate(theta, z);
        printf("%d", code);
        if (code != MPC_LAW_OUTSIDE) {
            for (i = 0; i < MPC_LAW_N_OUTPUTS; ++i) {
                printf(" %.17g", (double)z[i]);
            }
        }
        printf("\n");
    }
}
"#;

/// Seeded theta in the regions' box widened by a fifth on each side, so
/// that some lie outside the feasible parameter set.
fn samples(partition: &Partition, seed: u64) -> Vec<DVector<f64>> {
    let (lo, hi) = partition.ball_box();
    let mut rng = empc_testkit::rng(seed);
    empc_testkit::widened_box_points(&lo, &hi, 0.2, SAMPLES, &mut rng)
        .into_iter()
        .map(DVector::from_vec)
        .collect()
}

/// Writes the driver into `dir` and compiles it against the header there
/// (strict C99, warnings as errors); the driver binary's path.
fn compile_driver(name: &str, dir: &Path) -> PathBuf {
    let driver = dir.join("driver.c");
    std::fs::write(&driver, DRIVER).unwrap();
    let binary = dir.join("driver");
    let cc = Command::new("cc")
        .args([
            "-std=c99",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-pedantic",
            "-O0",
            "-o",
        ])
        .arg(&binary)
        .arg(&driver)
        .output()
        .expect("a C compiler (cc) on PATH");
    assert!(
        cc.status.success(),
        "{name}: cc: {}",
        String::from_utf8_lossy(&cc.stderr)
    );
    binary
}

/// Exports, compiles and runs the driver on one partition file; checks it.
fn check_partition(name: &str, dir: &Path, partition_path: &Path, seed: u64) {
    let with_tree = dir.join("with-tree.json");
    empc!(&[
        "export",
        "tree",
        partition_path.to_str().unwrap(),
        "-o",
        with_tree.to_str().unwrap(),
    ])
    .ok();
    let header = dir.join("mpc_law.h");
    empc!(&[
        "export",
        "c",
        with_tree.to_str().unwrap(),
        "-o",
        header.to_str().unwrap(),
    ])
    .ok();
    let binary = compile_driver(name, dir);

    let tol = Tolerances::default();
    let partition = Partition::read(&with_tree).unwrap();
    assert!(
        partition.tree.is_some(),
        "{name}: the stored tree reads back"
    );
    let thetas = samples(&partition, seed);
    let mut input = String::new();
    for theta in &thetas {
        let line: Vec<String> = theta.iter().map(|x| format!("{x:e}")).collect();
        input.push_str(&line.join(" "));
        input.push('\n');
    }
    // The thetas go in through a file: writing them all to a pipe while the
    // driver fills its stdout pipe would deadlock both.
    let input_path = binary.with_extension("thetas");
    std::fs::write(&input_path, input).unwrap();
    let out = Command::new(&binary)
        .stdin(Stdio::from(std::fs::File::open(&input_path).unwrap()))
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), thetas.len(), "{name}: one line per theta");

    let (mut inside, mut outside) = (0, 0);
    for (theta, line) in thetas.iter().zip(&lines) {
        let mut fields = line.split_whitespace();
        let code: i64 = fields.next().unwrap().parse().unwrap();
        let z: Vec<f64> = fields.map(|f| f.parse().unwrap()).collect();
        let rust = partition.evaluate(theta, &tol);
        match rust {
            None => {
                assert_eq!(
                    code, -1,
                    "{name}: theta {theta} is outside in Rust, C says {code}"
                );
                outside += 1;
            }
            Some(e) => {
                assert_eq!(code, e.region as i64, "{name}: theta {theta}");
                assert_eq!(z.len(), e.z.len());
                for (c, r) in z.iter().zip(e.z.iter()) {
                    assert!(
                        (c - r).abs() <= 1e-12 * r.abs().max(1.0),
                        "{name}: theta {theta}: C {c} vs Rust {r}"
                    );
                }
                inside += 1;
            }
        }
        let scan = partition.locate_linear(theta, &tol);
        assert_eq!(
            scan.is_some(),
            code >= 0,
            "{name}: theta {theta}: scan {scan:?}, C {code}"
        );
        if let Some(s) = scan {
            let law = partition.regions[s].primal(theta);
            for (a, b) in law.iter().zip(&z) {
                assert!(
                    (a - b).abs() <= 1e-12 * a.abs().max(1.0),
                    "{name}: theta {theta}: scan region {s} gives {a}, C region {code} {b}"
                );
            }
        }
    }
    assert!(
        inside > SAMPLES / 10,
        "{name}: {inside} of {SAMPLES} inside"
    );
    assert!(outside > 0, "{name}: no sample outside");
}

#[test]
fn header_compiles_and_matches_the_law_on_every_shared_problem() {
    let files = shared_files("problems");
    assert!(!files.is_empty());
    for (seed, file) in files.iter().enumerate() {
        let name = file.file_stem().unwrap().to_string_lossy().into_owned();
        let dir = scratch_dir(&format!("export_c_{name}"));
        let partition = dir.join("partition.json");
        empc!(&[
            "regions",
            file.to_str().unwrap(),
            "-o",
            partition.to_str().unwrap(),
        ])
        .ok();
        check_partition(&name, &dir, &partition, seed as u64 + 1);
    }
}

#[test]
fn header_compiles_and_matches_the_law_on_the_demo_partition() {
    let dir = scratch_dir("export_c_demo");
    let partition = dir.join("partition.json");
    empc!(&[
        "regions",
        "traffic2d",
        "--horizon",
        "3",
        "--soft",
        "-o",
        partition.to_str().unwrap(),
    ])
    .ok();
    check_partition("demo-soft3", &dir, &partition, 99);
    // The demo's default writes its partition beside the loop it ran.
    let demo = dir.join("demo");
    empc!(&["demo", "--cycles", "1", "-o", demo.to_str().unwrap()]).ok();
    check_partition("demo-paper44", &dir, &demo.join("partition.json"), 98);
}

#[test]
fn float_header_compiles_and_a_bad_prefix_is_named() {
    let dir = scratch_dir("export_c_float");
    let partition = dir.join("partition.json");
    empc!(&[
        "regions",
        "traffic2d",
        "--horizon",
        "2",
        "-o",
        partition.to_str().unwrap(),
    ])
    .ok();
    let header = dir.join("mpc_law.h");
    empc!(&[
        "export",
        "c",
        partition.to_str().unwrap(),
        "--float",
        "-o",
        header.to_str().unwrap(),
    ])
    .ok();
    let text = std::fs::read_to_string(&header).unwrap();
    assert!(text.contains("typedef float mpc_law_real;"));
    compile_driver("float", &dir);
    let bad = dir.join("bad.h");
    let out = empc!(&[
        "export",
        "c",
        partition.to_str().unwrap(),
        "--prefix",
        "9law",
        "-o",
        bad.to_str().unwrap(),
    ]);
    assert_eq!(out.code, 2);
    assert!(out.stderr.contains("--prefix"));
}
