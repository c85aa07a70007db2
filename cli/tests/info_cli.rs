//! `empc info` describes every shared problem and sequence file: exit 0, the
//! dimensions of the file, and a feasible parameter set for the problems the
//! shared README lists as feasible.

use std::path::PathBuf;
use std::process::Command;

use empc::{MpqpFile, Tolerances};
use serde_json::Value;

fn shared_files() -> Vec<PathBuf> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared");
    let mut files = Vec::new();
    for dir in ["problems", "sequences"] {
        for entry in std::fs::read_dir(root.join(dir)).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|x| x == "json") {
                files.push(path);
            }
        }
    }
    files.sort();
    files
}

#[test]
fn info_describes_every_shared_file() {
    let tol = Tolerances::default();
    let files = shared_files();
    assert!(files.len() >= 21, "found {} shared files", files.len());
    for path in files {
        let out = Command::new(env!("CARGO_BIN_EXE_empc"))
            .args(["info", "--json"])
            .arg(&path)
            .output()
            .unwrap();
        assert_eq!(
            out.status.code(),
            Some(0),
            "{}: {}",
            path.display(),
            String::from_utf8_lossy(&out.stderr)
        );
        let info: Value = serde_json::from_slice(&out.stdout).unwrap();
        let file = MpqpFile::read(&path, &tol).unwrap();
        assert_eq!(info["n"], file.problem.n(), "{}", path.display());
        assert_eq!(info["m"], file.problem.m());
        assert_eq!(info["p"], file.problem.p());
        assert_eq!(info["parameter_set"]["empty"], false);
        assert_eq!(info["parameter_set"]["bounded"], true, "{}", path.display());
        // The strict random sequence is infeasible at every theta of its
        // closed loop, but its feasible parameter set is not empty.
        assert_eq!(
            info["feasible_parameter_set"]["empty"],
            false,
            "{}",
            path.display()
        );
        let center: Vec<f64> =
            serde_json::from_value(info["feasible_parameter_set"]["chebyshev_center"].clone())
                .unwrap();
        let theta = nalgebra::DVector::from_vec(center);
        assert!(
            file.problem.is_qp_feasible(&theta, &tol),
            "{}: center not feasible",
            path.display()
        );
        if let Some(k) = info["thetas"].as_u64() {
            assert_eq!(Some(k as usize), file.thetas.as_ref().map(|t| t.len()));
        }
    }
}

/// `empc bench validate` reads and validates dense problems and its
/// condition estimate (Lanczos, above 200 variables) is a lower bound of the
/// exact value, and a close one.
#[test]
fn bench_validate_estimate_is_a_close_lower_bound() {
    let out = Command::new(env!("CARGO_BIN_EXE_empc"))
        .args([
            "bench",
            "validate",
            "--variables",
            "60,320",
            "--exact",
            "--json",
        ])
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let rows: Value = serde_json::from_slice(&out.stdout).unwrap();
    let rows = rows.as_array().unwrap();
    assert_eq!(rows.len(), 2);
    for row in rows {
        let estimate = row["condition_estimate"].as_f64().unwrap();
        let exact = row["condition_exact"].as_f64().unwrap();
        assert!(
            estimate <= exact * (1.0 + 1e-9) && estimate >= 0.95 * exact,
            "{row}"
        );
        assert!(row["validate_seconds"].as_f64().unwrap() >= 0.0);
    }
}
