//! `empc_verify::run::run_checks`, the checks of `empc verify` and of the
//! Python package in one call: its stages report from inside the long checks
//! (a caller can stop there: the Python package unwinds on Ctrl-C), and a
//! sequence file's `z_ref` is checked.

mod common;

use std::panic::{self, AssertUnwindSafe};
use std::sync::Mutex;

use empc_regions::{explore_file, ExploreOptions};
use empc_verify::run::{run_checks, RunOptions, Stage};
use empc_verify::sequence::Z_REF;

#[test]
fn stages_report_from_inside_every_long_check() {
    let file = common::load("dblint-N5.json");
    let partition = explore_file(&file, &ExploreOptions::default(), &mut |_| {}).unwrap();
    let seen = Mutex::new(Vec::new());
    let record = |stage: Stage| seen.lock().unwrap().push(stage);
    let options = RunOptions {
        paths: Some(2),
        samples: 20,
        certify: true,
        progress: Some(&record),
        ..RunOptions::default()
    };
    let outcome = run_checks(&file, Some(&partition), Vec::new(), &options).unwrap();
    assert!(outcome.report.ok(), "{}", outcome.report);
    assert_eq!(
        (outcome.traces, outcome.regions),
        (2, partition.regions.len())
    );
    let seen = seen.into_inner().unwrap();
    // Units done before the check ended: the reports come from inside it.
    let inside = |pick: fn(&Stage) -> Option<(usize, usize)>| {
        seen.iter()
            .filter_map(pick)
            .any(|(done, total)| done >= 1 && done < total)
    };
    assert!(inside(|s| match *s {
        Stage::Traces { done, total } => Some((done, total)),
        _ => None,
    }));
    assert!(inside(|s| match *s {
        Stage::Sampled { done, total } => Some((done, total)),
        _ => None,
    }));
    assert!(inside(|s| match *s {
        Stage::Certified { done, total } => Some((done, total)),
        _ => None,
    }));
}

#[test]
fn a_caller_stops_the_certified_checks_from_a_stage_report() {
    struct Stop;
    let file = common::load("dblint-N5.json");
    let partition = explore_file(&file, &ExploreOptions::default(), &mut |_| {}).unwrap();
    let stop = |stage: Stage| {
        if matches!(stage, Stage::Certified { done: 1.., .. }) {
            panic::resume_unwind(Box::new(Stop));
        }
    };
    let options = RunOptions {
        paths: Some(0),
        samples: 0,
        certify: true,
        progress: Some(&stop),
        ..RunOptions::default()
    };
    let result = panic::catch_unwind(AssertUnwindSafe(|| {
        run_checks(&file, Some(&partition), Vec::new(), &options)
    }));
    let payload = result.err().expect("the checks ran to the end");
    assert!(payload.is::<Stop>(), "another panic came through");
}

#[test]
fn a_sequence_files_z_ref_is_checked_and_a_wrong_one_fails() {
    let path = empc_testkit::shared_files("sequences")
        .into_iter()
        .find(|p| p.ends_with("traffic2d-N3-inputonly-random.json"))
        .unwrap();
    let mut file = empc::MpqpFile::read(&path, &empc::Tolerances::default()).unwrap();
    assert!(file.z_ref.is_some());
    let options = RunOptions {
        paths: Some(0),
        samples: 10,
        ..RunOptions::default()
    };
    let report = run_checks(&file, None, Vec::new(), &options)
        .unwrap()
        .report;
    let count = report.checks()[Z_REF];
    assert_eq!(count.checked, file.thetas.as_ref().unwrap().len());
    assert_eq!(count.failed, 0, "{report}");
    let z_ref = file.z_ref.as_mut().unwrap();
    let k = z_ref.iter().position(|z| z.is_some()).unwrap();
    if let Some(z) = z_ref[k].as_mut() {
        z[0] += 1.0 + z[0].abs();
    }
    let report = run_checks(&file, None, Vec::new(), &options)
        .unwrap()
        .report;
    assert_eq!(report.checks()[Z_REF].failed, 1, "{report}");
}

/// A parameter set of one half-space: regions reach the LP caps (radius
/// 1e8), so the judge probes facets and solves QP(theta) far out. Both used
/// to fail: the probe across a facet went 1e-3 of the capped facet radius
/// (1) beyond it, over a neighbour of width 1; Clarabel stalled at
/// |q| ~ 1e8 until the reference scaled the cost's magnitude.
#[test]
fn an_unbounded_parameter_set_verifies_clean() {
    let text = r#"{"format":"mpqp-v1","name":"half-space",
        "H":[[1,0],[0,1]],"f":[0,0],"F":[[2,0],[-2,0]],
        "G":[[1,0],[0,1]],"w":[1,1],"S":[[0,0],[0,0]],
        "theta_A":[[1,0]],"theta_b":[1]}"#;
    let file = empc::MpqpFile::from_json_str(text, &empc::Tolerances::default()).unwrap();
    let partition = explore_file(&file, &ExploreOptions::default(), &mut |_| {}).unwrap();
    assert_eq!(partition.regions.len(), 3);
    let options = RunOptions {
        certify: true,
        ..RunOptions::default()
    };
    let outcome = run_checks(&file, Some(&partition), Vec::new(), &options).unwrap();
    assert!(outcome.report.ok(), "{}", outcome.report);
}

/// Right-hand sides that stand for "no bound", as QP codes write infinity:
/// traffic2d-N3 with every w = 1e300, and with every other w = 1e20. The
/// sampler's LPs took their units from 1e300 (every other row became 0 and
/// the samples NaN), and Clarabel failed on every point (slacks of 1e300,
/// then "dual infeasible" at 1e11); both now cap such rows far above the
/// rest, and the partition verifies clean, paths and samples included.
#[test]
fn right_hand_sides_of_no_bound_verify_clean() {
    let base: empc::MpqpFile = empc_testkit::read_shared("problems", "traffic2d-N3.json");
    for (label, far) in [("every w = 1e300", 1e300), ("every other w = 1e20", 1e20)] {
        let mut data = base.problem.data().clone();
        for i in 0..data.w.len() {
            if far > 1e100 || i % 2 == 0 {
                data.w[i] = far;
            }
        }
        let qp = empc::Mpqp::new(data, &empc::Tolerances::default()).unwrap();
        let file = empc::MpqpFile {
            problem: qp,
            ..base.clone()
        };
        let partition = explore_file(&file, &ExploreOptions::default(), &mut |_| {}).unwrap();
        if far > 1e100 {
            // No row can bind: one region, the unconstrained law (the
            // explorer once gave zero regions on such a w).
            assert_eq!(partition.regions.len(), 1, "{label}");
            assert!(partition.regions[0].active_set.is_empty(), "{label}");
        }
        let options = RunOptions {
            certify: true,
            ..RunOptions::default()
        };
        let outcome = run_checks(&file, Some(&partition), Vec::new(), &options).unwrap();
        assert!(outcome.report.ok(), "{label}:\n{}", outcome.report);
        assert!(
            outcome
                .report
                .count(empc_verify::partition::check::COVERAGE)
                .checked
                > 0,
            "{label}"
        );
    }
}
