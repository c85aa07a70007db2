//! `empc solve` end to end: the binary's answer agrees with a direct Clarabel
//! solve (built here from the file, independently of `empc-verify`'s
//! adapter) at sampled feasible parameters of every shared problem; a theta
//! of the wrong length and an infeasible QP(theta) exit with code 2.

use std::path::PathBuf;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use empc::{Mpqp, MpqpFile, RowKind, Tolerances};
use empc_testkit::{empc, scratch_dir, shared_files, shared_path, Run};
use nalgebra::DVector;
use serde_json::Value;

/// QP(theta) straight through Clarabel (presolve on, Clarabel's own
/// dense-to-CSC conversion, tight tolerances): z, or None when Clarabel
/// does not report Solved.
fn direct_clarabel(qp: &Mpqp, theta: &DVector<f64>) -> Option<Vec<f64>> {
    let h: Vec<Vec<f64>> = qp
        .h()
        .row_iter()
        .map(|r| r.iter().copied().collect())
        .collect();
    let p = CscMatrix::from(h.iter()).to_triu();
    let rhs = qp.rhs(theta);
    let eq: Vec<usize> = (0..qp.m())
        .filter(|&i| qp.row_kind(i) == RowKind::Equality)
        .collect();
    let ineq: Vec<usize> = (0..qp.m())
        .filter(|&i| qp.row_kind(i) == RowKind::Inequality)
        .collect();
    let rows: Vec<Vec<f64>> = eq
        .iter()
        .chain(&ineq)
        .map(|&i| qp.g().row(i).iter().copied().collect())
        .collect();
    let a = if rows.is_empty() {
        CscMatrix::zeros((0, qp.n()))
    } else {
        CscMatrix::from(rows.iter())
    };
    let b: Vec<f64> = eq.iter().chain(&ineq).map(|&i| rhs[i]).collect();
    let q: Vec<f64> = qp.gradient(theta).iter().copied().collect();
    let mut cones = Vec::new();
    if !eq.is_empty() {
        cones.push(SupportedConeT::ZeroConeT(eq.len()));
    }
    if !ineq.is_empty() {
        cones.push(SupportedConeT::NonnegativeConeT(ineq.len()));
    }
    // Tight gap and feasibility tolerances: on a weakly active row an
    // interior-point iterate is off by about the square root of the gap
    // tolerance, and the defaults (1e-8) would leave 1e-4-sized errors.
    let settings = DefaultSettings {
        verbose: false,
        tol_gap_abs: 1e-13,
        tol_gap_rel: 1e-13,
        tol_feas: 1e-12,
        max_iter: 400,
        ..DefaultSettings::default()
    };
    let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings).ok()?;
    solver.solve();
    (solver.solution.status == SolverStatus::Solved).then(|| solver.solution.x.clone())
}

fn theta_arg(theta: &DVector<f64>) -> String {
    theta
        .iter()
        .map(|v| format!("{v:.17e}"))
        .collect::<Vec<_>>()
        .join(",")
}

fn json_vector(v: &Value, key: &str) -> DVector<f64> {
    let items = v[key]
        .as_array()
        .unwrap_or_else(|| panic!("no `{key}` in {v}"));
    DVector::from_iterator(items.len(), items.iter().map(|x| x.as_f64().unwrap()))
}

#[test]
fn solve_agrees_with_direct_clarabel_on_shared_problems() {
    let tol = Tolerances::default();
    for path in shared_files("problems") {
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        let file = MpqpFile::read(&path, &tol).unwrap();
        let qp = &file.problem;
        let ball = qp.feasible_parameter_summary(1e3, &tol).unwrap();
        let center = DVector::from_vec(ball.center.clone());
        // The lifted Chebyshev ball lies in the lifted feasible set, so the
        // center moved by 0.9 r along +-e_j stays a feasible parameter.
        let mut thetas = vec![center.clone()];
        for j in 0..qp.p().min(2) {
            for sign in [1.0, -1.0] {
                let mut t = center.clone();
                t[j] += sign * 0.9 * ball.radius;
                thetas.push(t);
            }
        }
        for theta in thetas {
            let Run {
                code,
                stdout,
                stderr,
            } = empc!(&[
                "solve",
                path.to_str().unwrap(),
                "--theta",
                &theta_arg(&theta),
                "--json",
            ]);
            assert_eq!(code, 0, "{name} at {theta:?}: {stderr}");
            let v: Value = serde_json::from_str(&stdout).unwrap();
            assert_eq!(v["verdict"], "solved", "{name}: {v}");
            let z = json_vector(&v, "z");
            let lambda = json_vector(&v, "lambda_full");
            assert_eq!(lambda.len(), qp.m());
            let direct = DVector::from_vec(
                direct_clarabel(qp, &theta)
                    .unwrap_or_else(|| panic!("{name}: direct solve failed")),
            );
            let err = (&z - &direct).amax() / direct.amax().max(1.0);
            assert!(err <= tol.agreement, "{name}: |z - z_clarabel| = {err:e}");
            let objective = v["objective"].as_f64().unwrap();
            let direct_objective = qp.objective(&direct, &theta);
            assert!(
                (objective - direct_objective).abs()
                    <= tol.agreement * direct_objective.abs().max(1.0),
                "{name}: objective {objective} vs {direct_objective}"
            );
        }
    }
}

#[test]
fn solve_text_output_names_every_part() {
    let path = shared_path("problems", "traffic2d-N2.json");
    let Run { code, stdout, .. } = empc!(&["solve", path.to_str().unwrap(), "--theta", "50,50"]);
    assert_eq!(code, 0);
    for label in ["status", "objective", "z ", "lambda", "active set"] {
        assert!(stdout.contains(label), "missing `{label}` in {stdout}");
    }
}

#[test]
fn wrong_theta_and_infeasible_qp_exit_2() {
    let path = shared_path("problems", "traffic2d-N2.json");
    let p = path.to_str().unwrap();
    let Run { code, stderr, .. } = empc!(&["solve", p, "--theta", "1"]);
    assert_eq!(code, 2);
    assert!(
        stderr.contains("theta") && stderr.contains("expected 2"),
        "{stderr}"
    );
    let Run { code, stderr, .. } = empc!(&["solve", p, "--theta", "1,abc"]);
    assert_eq!(code, 2);
    assert!(stderr.contains("--theta"), "{stderr}");
    // x1 = 500 vehicles is far beyond the road's capacity: no input keeps
    // the predicted queue within its bound.
    let Run { code, stderr, .. } = empc!(&["solve", p, "--theta", "500,50"]);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("infeasible"), "{stderr}");
}

/// The oracle's repro: a copy of traffic2d-N3 whose rows of G, w and S are
/// multiplied by 1e6 was "solved" at objective -255.35 at this theta, where
/// the optimum (of the original, and so of the copy) is -262.34. Now the
/// copy's answer is the original's.
#[test]
fn rows_scaled_by_1e6_give_the_original_optimum() {
    let tol = Tolerances::default();
    let path = shared_path("problems", "traffic2d-N3.json");
    let file = MpqpFile::read(&path, &tol).unwrap();
    let qp = &file.problem;
    let copy = empc_verify::strategies::ScaledCopy::new(
        qp,
        DVector::from_element(qp.m(), 1e6),
        DVector::from_element(qp.n(), 1.0),
        DVector::from_element(qp.p(), 1.0),
    )
    .unwrap();
    let scaled_path = scratch_dir("solve_rows_1e6").join("traffic2d-N3-rows-1e6.json");
    MpqpFile::new(
        "traffic2d-N3-rows-1e6",
        "rows of G, w, S x1e6",
        copy.scaled.clone(),
    )
    .write(&scaled_path)
    .unwrap();
    let theta = "33.40404,43.292402";
    let run = |p: &PathBuf| {
        let Run {
            code,
            stdout: out,
            stderr: err,
        } = empc!(&["solve", p.to_str().unwrap(), "--theta", theta, "--json"]);
        assert_eq!(code, 0, "{err}");
        let v: Value = serde_json::from_str(&out).unwrap();
        v["objective"].as_f64().unwrap()
    };
    let original = run(&path);
    let scaled = run(&scaled_path);
    std::fs::remove_file(&scaled_path).ok();
    assert!(
        (original - scaled).abs() <= 1e-6 * original.abs(),
        "original {original}, scaled {scaled}"
    );
}
