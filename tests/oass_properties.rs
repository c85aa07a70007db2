//! Properties of the online solver on random well-posed mpQPs (seeded):
//! `H = M'M + delta I`, random G and S, `w > 0` so that QP(0) is feasible.
//!
//! - the end of every homotopy equals Clarabel's solution of QP(theta1)
//!   (`empc_verify::reference`) and the region law of the reached active set;
//! - every breakpoint satisfies the KKT conditions of QP(theta(tau));
//! - the updated factorization reconstructs the KKT matrix;
//! - the trace passes `empc_verify::homotopy::check_trace`;
//! - an infeasible status is confirmed by Clarabel at the target (the
//!   feasible parameter set is convex and theta0 lies in it).

use empc::kkt::{affine_law, kkt_residuals, HessianFactor};
use empc::oass::{cold_solve, Budget, OnlineSolver, Status};
use empc::{Mpqp, MpqpData, Tolerances};
use empc_verify::homotopy::check_trace;
use empc_verify::reference::{ReferenceOutcome, ReferenceSolver};
use empc_verify::report::Report;
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;

#[derive(Debug, Clone)]
struct Case {
    qp: Mpqp,
    thetas: Vec<DVector<f64>>,
}

fn matrix(rows: usize, cols: usize, values: &[f64]) -> DMatrix<f64> {
    DMatrix::from_fn(rows, cols, |i, j| values[i * cols + j])
}

fn case() -> impl Strategy<Value = Case> {
    (2usize..7, 1usize..12, 1usize..4, 0.05f64..1.0).prop_flat_map(|(n, m, p, delta)| {
        let values = prop::collection::vec(-1.0f64..1.0, n * n + n + n * p + m * n + m * p);
        let w = prop::collection::vec(0.1f64..1.0, m);
        let thetas = prop::collection::vec(prop::collection::vec(-2.0f64..2.0, p), 4);
        (values, w, thetas).prop_map(move |(values, w, thetas)| {
            let mut at = 0;
            let mut take = |rows: usize, cols: usize| {
                let out = matrix(rows, cols, &values[at..at + rows * cols]);
                at += rows * cols;
                out
            };
            let mroot = take(n, n);
            let h = mroot.transpose() * &mroot + DMatrix::identity(n, n) * delta;
            let f = take(n, 1).column(0).into_owned();
            let f_theta = take(n, p);
            let g = take(m, n);
            let s_theta = take(m, p);
            let data = MpqpData {
                h,
                f,
                f_theta,
                g,
                w: DVector::from_vec(w),
                s_theta,
                equalities: vec![],
                theta_a: DMatrix::zeros(0, p),
                theta_b: DVector::zeros(0),
            };
            Case {
                qp: Mpqp::new(data, &Tolerances::default()).expect("well-posed by construction"),
                thetas: thetas.into_iter().map(DVector::from_vec).collect(),
            }
        })
    })
}

/// The same problems made degenerate on purpose: row 0 duplicated, row 0
/// again scaled by 2 (a parallel copy of the same half-space), and the last
/// row turned into an equality.
fn degenerate_case() -> impl Strategy<Value = Case> {
    case().prop_map(|c| {
        let d = c.qp.data().clone();
        let (m, n, p) = (c.qp.m(), c.qp.n(), c.qp.p());
        let g = DMatrix::from_fn(m + 2, n, |i, j| match i {
            _ if i < m => d.g[(i, j)],
            _ if i == m => d.g[(0, j)],
            _ => 2.0 * d.g[(0, j)],
        });
        let s_theta = DMatrix::from_fn(m + 2, p, |i, j| match i {
            _ if i < m => d.s_theta[(i, j)],
            _ if i == m => d.s_theta[(0, j)],
            _ => 2.0 * d.s_theta[(0, j)],
        });
        let w = DVector::from_fn(m + 2, |i, _| match i {
            _ if i < m => d.w[i],
            _ if i == m => d.w[0],
            _ => 2.0 * d.w[0],
        });
        let equalities = if m >= 2 && n >= 2 {
            vec![m - 1]
        } else {
            vec![]
        };
        let data = MpqpData {
            g,
            s_theta,
            w,
            equalities,
            ..d
        };
        Case {
            qp: Mpqp::new(data, &Tolerances::default()).expect("still well-posed"),
            thetas: c.thetas,
        }
    })
}

proptest! {
    #![proptest_config(empc_testkit::proptest_config(96, 20081203))]

    #[test]
    fn homotopy_ends_at_the_reference_optimum(case in case()) {
        check_case(&case, true)?;
    }

    #[test]
    fn degenerate_rows_do_not_break_the_path(case in degenerate_case()) {
        check_case(&case, false)?;
    }
}

/// `strict_reference`: hold the trace to Clarabel at every breakpoint and
/// step middle too. Off for the degenerate variants, where Clarabel's
/// iterate at a point with dependent active rows can miss the optimum by
/// more than `Tolerances::agreement` (seen: 6e-5) or stop at MaxIterations
/// while the trace's point passes every KKT check, which for a positive
/// definite H makes it the unique optimum.
fn check_case(case: &Case, strict_reference: bool) -> Result<(), TestCaseError> {
    let tol = Tolerances::default();
    let qp = &case.qp;
    let hf = HessianFactor::new(qp);
    let mut reference = ReferenceSolver::new(qp, &tol).unwrap();
    let mut solver = OnlineSolver::new(qp, tol);
    if solver.cold_start(&DVector::zeros(qp.p())).is_err() {
        // An equality row can make QP(0) infeasible; Clarabel must agree.
        let outcome = reference.solve(&DVector::zeros(qp.p())).unwrap();
        let infeasible = matches!(outcome, ReferenceOutcome::Infeasible { .. });
        prop_assert!(infeasible, "cold start infeasible, Clarabel: {:?}", outcome);
        return Ok(());
    }
    for theta1 in &case.thetas {
        let initial = solver.solution().clone();
        let h = solver.homotopy(theta1, Budget::unlimited()).unwrap();
        for step in &h.steps {
            let r = kkt_residuals(qp, &step.theta_to, &step.z, &step.active_set, &step.lambda);
            prop_assert!(r.max() < 1e-7, "breakpoint KKT {:?} at {:?}", r, step);
        }
        // The verifier's homotopy checks on the trace (exchanges included).
        let trace = h.to_trace(&initial.theta, theta1, &initial, "random");
        let mut report = Report::new();
        check_trace(qp, &trace, &tol, &mut reference, "", &mut report).unwrap();
        let failed: Vec<&String> = report
            .checks()
            .iter()
            .filter(|(name, c)| {
                c.failed > 0 && (strict_reference || !name.starts_with("homotopy.reference"))
            })
            .map(|(name, _)| name)
            .collect();
        prop_assert!(
            failed.is_empty(),
            "trace checks {:?}: {:?}",
            failed,
            report.failures()
        );
        prop_assert!(solver.factor_reconstruction_error() < 1e-9);
        let outcome = reference.solve(theta1).unwrap();
        match (&h.status, &outcome) {
            (Status::Reached, ReferenceOutcome::Solved(sol)) => {
                let z = &solver.solution().z;
                let scale = 1.0f64.max(sol.z.amax());
                prop_assert!(
                    (z - &sol.z).amax() / scale < tol.agreement,
                    "z {} vs Clarabel {}",
                    z,
                    sol.z
                );
                let law = affine_law(qp, &hf, &solver.solution().active_set, &tol).unwrap();
                prop_assert!((law.primal(theta1) - z).amax() < 1e-8);
                let (cold, _, _) = cold_solve(qp, theta1, &tol).unwrap();
                prop_assert!(
                    (&cold.z - z).amax() < 1e-8,
                    "cold {} warm {} clarabel {} cold set {} warm set {}",
                    cold.z,
                    z,
                    sol.z,
                    cold.active_set,
                    solver.solution().active_set
                );
            }
            (Status::Infeasible { .. }, ReferenceOutcome::Infeasible { .. }) => {
                // The solver stays at the edge of the feasible set;
                // come back to theta = 0, which is feasible.
                let back = solver
                    .homotopy(&DVector::zeros(qp.p()), Budget::unlimited())
                    .unwrap();
                prop_assert_eq!(back.status, Status::Reached);
            }
            (Status::Reached, ReferenceOutcome::Infeasible { .. })
            | (Status::Infeasible { .. }, ReferenceOutcome::Solved(_)) => {
                prop_assert!(
                    false,
                    "feasibility disagrees: {:?} vs {:?}",
                    h.status,
                    outcome
                );
            }
            _ => {}
        }
    }
    Ok(())
}
