//! `empc info` describes every shared problem and sequence file: exit 0, the
//! dimensions of the file, and a feasible parameter set for the problems the
//! shared README lists as feasible.

use empc::{MpqpFile, Tolerances};
use empc_testkit::{empc, shared_files};
use serde_json::Value;

#[test]
fn info_describes_every_shared_file() {
    let tol = Tolerances::default();
    let mut files = shared_files("problems");
    files.extend(shared_files("sequences"));
    assert!(files.len() >= 21, "found {} shared files", files.len());
    for path in files {
        let out = empc!(&["info", "--json", path.to_str().unwrap()]);
        assert_eq!(out.code, 0, "{}: {}", path.display(), out.stderr);
        let info: Value = serde_json::from_str(&out.stdout).unwrap();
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
    let out = empc!(&[
        "bench",
        "validate",
        "--variables",
        "60,320",
        "--exact",
        "--json",
    ]);
    assert_eq!(out.code, 0, "{}", out.stderr);
    let rows: Value = serde_json::from_str(&out.stdout).unwrap();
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
