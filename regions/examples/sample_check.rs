//! Dense-sampling check of a partition: `cargo run --release -p empc-regions
//! --example sample_check -- FILE [SAMPLES]`. Samples Theta uniformly (fixed
//! seed), solves the QP at each sample and reports feasible samples outside
//! every region, samples in two interiors, and law mismatches.

use empc::kkt::{kkt_residuals, HessianFactor};
use empc::{MpqpFile, Tolerances};
use empc_regions::qp::{self, QpOutcome};
use empc_regions::{explore_file, ExploreOptions};
use empc_testkit::Rng;
use nalgebra::DVector;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let path = &args[1];
    let samples: usize = args.get(2).map_or(20000, |s| s.parse().unwrap());
    let tol = Tolerances::default();
    let file = MpqpFile::read(path, &tol).unwrap();
    let qp = &file.problem;
    let part = explore_file(&file, &ExploreOptions::default(), &mut |_| {}).unwrap();
    let hf = HessianFactor::new(qp);
    // Bounding box of Theta from its rows (boxes in all shared files).
    let p = qp.p();
    let mut lo = vec![f64::NEG_INFINITY; p];
    let mut hi = vec![f64::INFINITY; p];
    for i in 0..qp.q() {
        let row = qp.theta_a().row(i);
        let nz: Vec<usize> = (0..p).filter(|&j| row[j] != 0.0).collect();
        if nz.len() == 1 {
            let j = nz[0];
            let v = qp.theta_b()[i] / row[j];
            if row[j] > 0.0 {
                hi[j] = hi[j].min(v)
            } else {
                lo[j] = lo[j].max(v)
            }
        }
    }
    let mut rng = empc_testkit::rng(12345);
    let (mut feasible, mut uncovered, mut double, mut mismatch) = (0, 0, 0, 0);
    for _ in 0..samples {
        let theta = DVector::from_fn(p, |j, _| lo[j] + (hi[j] - lo[j]) * rng.random::<f64>());
        if !qp.in_parameter_set(&theta, &tol) {
            continue;
        }
        let QpOutcome::Optimal(sol) = qp::solve(qp, &hf, &theta, &tol) else {
            continue;
        };
        feasible += 1;
        let inside: Vec<usize> = part
            .regions
            .iter()
            .filter(|r| r.polytope.contains(&theta, &tol))
            .map(|r| r.id)
            .collect();
        let interior: Vec<usize> = part
            .regions
            .iter()
            .filter(|r| r.polytope.interior_distance(&theta) > 1e-6)
            .map(|r| r.id)
            .collect();
        if interior.len() > 1 {
            double += 1;
            if double < 5 {
                println!("double {theta:?} {interior:?}");
            }
        }
        match part.locate(&theta, &tol) {
            None => {
                uncovered += 1;
                if uncovered < 10 {
                    println!(
                        "uncovered {:?} active {} lambda {:?}",
                        theta.as_slice(),
                        sol.active_set,
                        sol.lambda.as_slice()
                    );
                }
            }
            Some(id) => {
                let r = &part.regions[id];
                let z = r.primal(&theta);
                let lam = r.dual(&theta);
                let res = kkt_residuals(qp, &theta, &z, &r.active_set, &lam);
                let dz = (&z - &sol.z).amax() / 1f64.max(sol.z.amax());
                if res.max() > 1e-6 || dz > 1e-5 {
                    mismatch += 1;
                    if mismatch < 5 {
                        println!(
                            "mismatch {theta:?} region {id} kkt {:.2e} dz {dz:.2e}",
                            res.max()
                        );
                    }
                }
                let _ = inside;
            }
        }
    }
    println!("{}: regions {} feasible samples {feasible} uncovered {uncovered} double {double} mismatch {mismatch}", file.name, part.regions.len());
}
