//! The whole chain on seeded random mpQPs: the region explorer's partition
//! and the online solver's traces verify clean (sampled partition checks,
//! LP-certified checks, trace checks with region transitions).
//! `H = M'M + delta I`, random G, S, `w > 0` so that QP(0) is feasible,
//! theta in [-1, 1]^p; the degenerate variant duplicates row 0 (the same
//! half-space twice), which breaks LICQ wherever row 0 is active.

use empc::{Mpqp, MpqpData, MpqpFile, Tolerances};
use empc_regions::{explore_file, ExploreOptions};
use empc_verify::certified::check_partition_certified;
use empc_verify::partition::{check_partition_sampled, check_trace_regions, SampleOptions};
use empc_verify::paths::random_oass_traces;
use empc_verify::{check_trace, ReferenceSolver, Report};
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;

fn problem(duplicate_row: bool) -> impl Strategy<Value = Mpqp> {
    (2usize..4, 2usize..6, 0.2f64..1.0).prop_flat_map(move |(n, m, delta)| {
        let p = 2;
        let values = prop::collection::vec(-1.0f64..1.0, n * n + n + n * p + m * n + m * p);
        let w = prop::collection::vec(0.2f64..1.0, m);
        (values, w).prop_map(move |(v, w)| {
            let mut at = 0;
            let mut take = |rows: usize, cols: usize| {
                let out = DMatrix::from_fn(rows, cols, |i, j| v[at + i * cols + j]);
                at += rows * cols;
                out
            };
            let root = take(n, n);
            let h = root.transpose() * &root + DMatrix::identity(n, n) * delta;
            let f = take(n, 1).column(0).into_owned();
            let f_theta = take(n, p);
            let mut g = take(m, n);
            let mut s_theta = take(m, p);
            let mut w = DVector::from_vec(w);
            if duplicate_row {
                g = g.insert_row(m, 0.0);
                s_theta = s_theta.insert_row(m, 0.0);
                let w0 = w[0];
                w = w.insert_row(m, w0);
                for j in 0..n {
                    g[(m, j)] = g[(0, j)];
                }
                for j in 0..p {
                    s_theta[(m, j)] = s_theta[(0, j)];
                }
            }
            let theta_a =
                DMatrix::from_row_slice(4, 2, &[1.0, 0.0, -1.0, 0.0, 0.0, 1.0, 0.0, -1.0]);
            let data = MpqpData {
                h,
                f,
                f_theta,
                g,
                w,
                s_theta,
                equalities: vec![],
                theta_a,
                theta_b: DVector::from_element(4, 1.0),
            };
            Mpqp::new(data, &Tolerances::default()).expect("well-posed by construction")
        })
    })
}

fn verify_chain(qp: Mpqp) -> Report {
    let tol = Tolerances::default();
    let file = MpqpFile::new("random", "proptest", qp);
    let qp = &file.problem;
    let mut report = Report::new();
    let partition = explore_file(&file, &ExploreOptions::default(), &mut |_| {}).expect("explorer");
    let options = SampleOptions {
        samples: 60,
        boundary_samples: 15,
        seed: 1,
        ..SampleOptions::default()
    };
    check_partition_sampled(&partition, &tol, &options, &mut report).unwrap();
    check_partition_certified(&partition, &tol, &Default::default(), &mut report).unwrap();
    let mut solver = ReferenceSolver::new(qp, &tol).unwrap();
    for (label, trace) in random_oass_traces(qp, "random", &tol, 3, 2, 1e3, &mut report) {
        check_trace(qp, &trace, &tol, &mut solver, &label, &mut report).unwrap();
        check_trace_regions(&partition, &trace, &tol, &label, &mut report);
    }
    report
}

proptest! {
    #![proptest_config(empc_testkit::proptest_config(12, 20261212))]

    #[test]
    fn random_problems_verify_clean(qp in problem(false)) {
        let report = verify_chain(qp);
        prop_assert!(report.ok(), "{}", report);
        for check in ["partition.coverage", "partition.kkt", "certified.law", "homotopy.kkt", "oass.run"] {
            prop_assert!(report.count(check).checked > 0, "{} did not run:\n{}", check, report);
        }
    }

    #[test]
    fn degenerate_problems_verify_clean(qp in problem(true)) {
        let report = verify_chain(qp);
        prop_assert!(report.ok(), "{}", report);
    }
}
