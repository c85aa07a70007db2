//! The reference solver does not depend on the scaling of the data: on
//! copies of every shared problem with rows multiplied by 1e+-6 and
//! variables by 1e+-3 (`empc_verify::strategies::ScaledCopy`), Clarabel's
//! answer at 40 seeded feasible parameters agrees with the answer on the
//! original (z after unscaling, objective), and it is never "solved" when
//! it is wrong.

mod common;

use empc::{MpqpFile, Tolerances};
use empc_verify::point::agreement;
use empc_verify::sampling::FeasibleSet;
use empc_verify::strategies::ScaledCopy;
use empc_verify::{ReferenceOutcome, ReferenceSolver};
use nalgebra::DVector;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

const SAMPLES: usize = 40;

/// Four copies: every row x1e6 (the repro), rows alternately x1e6
/// and x1e-6, variables alternately x1e3 and x1e-3, and both at once.
fn copies(qp: &empc::Mpqp) -> Vec<(&'static str, ScaledCopy)> {
    let all_rows = ScaledCopy::new(
        qp,
        DVector::from_element(qp.m(), 1e6),
        DVector::from_element(qp.n(), 1.0),
        DVector::from_element(qp.p(), 1.0),
    )
    .unwrap();
    vec![
        ("rows x1e6", all_rows),
        (
            "rows x1e+-6",
            ScaledCopy::alternating(qp, 1e6, 1.0, 1.0).unwrap(),
        ),
        (
            "variables x1e+-3",
            ScaledCopy::alternating(qp, 1.0, 1e3, 1.0).unwrap(),
        ),
        (
            "rows x1e+-6, variables x1e+-3",
            ScaledCopy::alternating(qp, 1e-6, 1e-3, 1.0).unwrap(),
        ),
    ]
}

#[test]
fn scaled_copies_of_every_shared_problem_agree_with_the_original() {
    let tol = Tolerances::default();
    let files = empc_testkit::shared_files("problems");
    assert!(files.len() >= 16);
    let mut compared = 0;
    for path in files {
        let file = MpqpFile::read(&path, &tol).unwrap();
        let qp = &file.problem;
        let name = &file.name;
        let set = FeasibleSet::new(qp, 1e3, &tol).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let thetas: Vec<DVector<f64>> = (0..SAMPLES).map(|_| set.uniform(&mut rng).0).collect();
        let mut base = ReferenceSolver::new(qp, &tol).unwrap();
        let optima: Vec<_> = thetas
            .iter()
            .map(|t| match base.solve(t).unwrap() {
                ReferenceOutcome::Solved(s) => s,
                other => panic!("{name} at {t}: {other:?}"),
            })
            .collect();
        for (label, copy) in copies(qp) {
            let mut solver = ReferenceSolver::new(&copy.scaled, &tol).unwrap();
            for (theta, optimum) in thetas.iter().zip(&optima) {
                let outcome = solver.solve(&copy.scaled_theta(theta)).unwrap();
                let s = match outcome {
                    ReferenceOutcome::Solved(s) => s,
                    other => panic!("{name}, {label}, theta {theta}: {other:?}"),
                };
                let z = copy.original_z(&s.z);
                let (dz, dj) = agreement(qp, theta, &z, &optimum.z);
                assert!(
                    dz <= tol.agreement && dj <= tol.agreement,
                    "{name}, {label}, theta {theta}: z distance {dz:.2e}, objective distance {dj:.2e} ({} vs {})",
                    s.objective,
                    optimum.objective
                );
                compared += 1;
            }
        }
    }
    assert_eq!(compared, 16 * 4 * SAMPLES);
}

/// The repro: traffic2d-N3 with every row of G, w and S multiplied
/// by 1e6, at theta = (33.40404, 43.292402), was "solved" at objective
/// -255.35 where the optimum is -262.34.
#[test]
fn traffic2d_n3_rows_times_1e6_is_solved_to_the_optimum() {
    let tol = Tolerances::default();
    let file = common::load("traffic2d-N3.json");
    let qp = &file.problem;
    let theta = DVector::from_vec(vec![33.40404, 43.292402]);
    let optimum = ReferenceSolver::new(qp, &tol)
        .unwrap()
        .solve(&theta)
        .unwrap();
    let optimum = optimum.solution().unwrap();
    let copy = &copies(qp)[0].1;
    let scaled = ReferenceSolver::new(&copy.scaled, &tol)
        .unwrap()
        .solve(&theta)
        .unwrap();
    let s = scaled.solution().unwrap();
    let (dz, dj) = agreement(qp, &theta, &copy.original_z(&s.z), &optimum.z);
    assert!(dz <= tol.agreement && dj <= tol.agreement, "{dz:e} {dj:e}");
    assert!(
        (s.objective - optimum.objective).abs() <= 1e-6 * optimum.objective.abs(),
        "{} vs {}",
        s.objective,
        optimum.objective
    );
    // Multipliers map back: lambda = r lambda', nonnegative.
    let lambda = copy.original_lambda(&s.lambda_full);
    assert!(
        lambda.iter().all(|&l| l >= -tol.dual_feasibility),
        "{lambda}"
    );
}

/// A point of `empc example random --variables 8 --rows 20 --parameters 4
/// --seed 2` where Clarabel's answer passed the KKT test at `kkt` 2.3e-5
/// away from the optimum, with the weakly held row 1 (multiplier 1.5e-3)
/// left out of its active set. The optimum is the verifier's own law of
/// the full set there (KKT holds to round-off); the reference must find it.
#[test]
fn a_weakly_held_row_is_not_left_out_of_the_polished_point() {
    let tol = Tolerances::default();
    let (qp, _) = empc::generators::random_mpqp(empc::generators::RandomMpqpSize {
        variables: 8,
        rows: 20,
        parameters: 4,
        seed: 2,
    })
    .unwrap();
    let theta = DVector::from_vec(vec![-69.09968675, 60.67570266, 128.80238185, 19.129248]);
    let set = empc::ActiveSet::from_rows([1, 3, 5, 7, 9, 11, 17, 19]);
    let hf = empc_verify::kkt::HessianFactor::new(&qp);
    let law = empc_verify::kkt::affine_law(&qp, &hf, &set, &tol).unwrap();
    let (z, lambda) = (law.primal(&theta), law.dual(&theta));
    let residuals = empc_verify::kkt::kkt_residuals(&qp, &theta, &z, &set, &lambda);
    assert!(
        residuals.max() < 1e-9,
        "the law is the optimum: {residuals:?}"
    );
    let outcome = ReferenceSolver::new(&qp, &tol)
        .unwrap()
        .solve(&theta)
        .unwrap();
    let s = outcome.solution().unwrap();
    let (dz, _) = agreement(&qp, &theta, &s.z, &z);
    assert!(
        dz <= 1e-9,
        "reference {dz:e} from the optimum, active set {}",
        s.active_set
    );
    assert_eq!(s.active_set, set);
}
