//! Point checks: is a candidate `(z, lambda, A)` optimal for QP(theta)?
//!
//! Two independent tests. (1) The KKT conditions of the mpQP (notation of
//! the `empc` crate docs), with the judge's own scale-relative residuals
//! ([`crate::kkt::kkt_residuals`]: each violation over the magnitude of the
//! terms that produce it); each must be at most `Tolerances::kkt`. (2) Agreement with the Clarabel reference
//! (see [`crate::reference`]): the distances of [`agreement`] in z and in
//! the objective, each at most `Tolerances::agreement`.
//! Active sets are not compared: in degenerate problems several are optimal.

use crate::kkt::{
    gradient, kkt_residuals_floored, nan_max, objective, HessianFactor, KktResiduals,
};
use empc::{ActiveSet, Mpqp, Tolerances};
use nalgebra::DVector;

use crate::reference::{ReferenceOutcome, ReferenceSolution, ReferenceStatus};
use crate::report::{FailureDetail, Report};

/// A claimed optimum of QP(theta); `lambda` is ordered like `active_set`.
#[derive(Debug, Clone, Copy)]
pub struct Candidate<'a> {
    pub theta: &'a DVector<f64>,
    pub z: &'a DVector<f64>,
    pub active_set: &'a ActiveSet,
    pub lambda: &'a DVector<f64>,
}

/// Measure names in [`Report::worst`].
pub mod measure {
    pub const STATIONARITY: &str = "kkt.stationarity";
    pub const PRIMAL: &str = "kkt.primal";
    pub const DUAL: &str = "kkt.dual";
    pub const COMPLEMENTARITY: &str = "kkt.complementarity";
    pub const Z_DISTANCE: &str = "reference.z_distance";
    pub const OBJECTIVE_DISTANCE: &str = "reference.objective_distance";
}

/// Check `{context}.kkt`: every scaled KKT residual of the candidate is at
/// most `tol.kkt`. Records the worst residuals; returns them.
pub fn check_kkt(
    qp: &Mpqp,
    tol: &Tolerances,
    candidate: Candidate<'_>,
    context: &str,
    location: &str,
    report: &mut Report,
) -> KktResiduals {
    check_kkt_floored(qp, tol, candidate, 0.0, context, location, report)
}

/// [`check_kkt`] with the stationarity scale at least `floor`
/// ([`crate::kkt::kkt_residuals_floored`]).
pub fn check_kkt_floored(
    qp: &Mpqp,
    tol: &Tolerances,
    candidate: Candidate<'_>,
    floor: f64,
    context: &str,
    location: &str,
    report: &mut Report,
) -> KktResiduals {
    let check = format!("{context}.kkt");
    let shapes_ok = candidate.z.len() == qp.n()
        && candidate.lambda.len() == candidate.active_set.len()
        && candidate.theta.len() == qp.p()
        && candidate.active_set.rows().iter().all(|&r| r < qp.m());
    let finite = candidate
        .z
        .iter()
        .chain(candidate.lambda.iter())
        .all(|v| v.is_finite());
    if !(shapes_ok && finite) {
        report.fail(
            &check,
            location,
            if shapes_ok {
                "candidate has a non-finite entry"
            } else {
                "candidate has the wrong shape"
            },
            format!(
                "z: {}, lambda: {}, active set {}",
                candidate.z.len(),
                candidate.lambda.len(),
                candidate.active_set
            ),
            format!(
                "z: {}, one lambda per active row, rows < {}",
                qp.n(),
                qp.m()
            ),
        );
        return KktResiduals::infinite();
    }
    let r = kkt_residuals_floored(
        qp,
        candidate.theta,
        candidate.z,
        candidate.active_set,
        candidate.lambda,
        floor,
    );
    for (measure, value) in [
        (measure::STATIONARITY, r.stationarity),
        (measure::PRIMAL, r.primal),
        (measure::DUAL, r.dual),
        (measure::COMPLEMENTARITY, r.complementarity),
    ] {
        report.observe(measure, value, || location.to_string());
    }
    // NaN fails: `max` would hide it.
    let worst = r.max();
    report.check(&check, worst <= tol.kkt, || {
        FailureDetail::new(
            location,
            format!(
                "KKT residuals (stationarity {:.2e}, primal {:.2e}, dual {:.2e}, complementarity {:.2e}) for active set {}",
                r.stationarity, r.primal, r.dual, r.complementarity, candidate.active_set
            ),
            format!("{worst:.3e}"),
            format!("<= {:.1e}", tol.kkt),
        )
    });
    r
}

/// Checks `{context}.reference_z` and `{context}.reference_objective`
/// (and `{context}.reference_conclusive` when Clarabel could not decide):
/// the candidate's z and objective agree with Clarabel's at theta.
pub fn check_against_reference(
    qp: &Mpqp,
    tol: &Tolerances,
    theta: &DVector<f64>,
    z: &DVector<f64>,
    reference: &ReferenceOutcome,
    context: &str,
    location: &str,
    report: &mut Report,
) {
    let z_check = format!("{context}.reference_z");
    let objective_check = format!("{context}.reference_objective");
    match reference {
        ReferenceOutcome::Solved(s) => {
            let (z_distance, distance) = if z.len() == qp.n() && s.z.len() == qp.n() {
                agreement(qp, theta, z, &s.z)
            } else {
                (f64::INFINITY, f64::INFINITY)
            };
            report.observe(measure::Z_DISTANCE, z_distance, || location.to_string());
            // `<=` is false for NaN, so a NaN distance fails.
            report.check(&z_check, z_distance <= tol.agreement, || {
                FailureDetail::new(
                    location,
                    "z differs from Clarabel's optimum",
                    format!("relative distance {z_distance:.3e}, z = {}", fmt_vector(z)),
                    format!("z = {} (within {:.1e})", fmt_vector(&s.z), tol.agreement),
                )
            });
            let objective = if z.len() == qp.n() {
                objective(qp, z, theta)
            } else {
                f64::NAN
            };
            report.observe(measure::OBJECTIVE_DISTANCE, distance, || {
                location.to_string()
            });
            report.check(&objective_check, distance <= tol.agreement, || {
                FailureDetail::new(
                    location,
                    "objective differs from Clarabel's optimal value",
                    format!("{objective:.10e}"),
                    format!("{:.10e} (relative {:.1e})", s.objective, tol.agreement),
                )
            });
        }
        ReferenceOutcome::Infeasible { status } => {
            report.fail(
                &z_check,
                location,
                "a solution is claimed where Clarabel finds QP(theta) infeasible",
                format!("z = {}", fmt_vector(z)),
                format!("infeasible ({status})"),
            );
        }
        ReferenceOutcome::Inconclusive { status } => {
            report.fail(
                &format!("{context}.reference_conclusive"),
                location,
                "the reference solver could not decide QP(theta); nothing is assumed",
                status.to_string(),
                "Clarabel status Solved or PrimalInfeasible",
            );
        }
    }
}

/// The floor of the z scale in [`agreement`], relative to the problem's
/// natural size of z at theta: small enough that a wrong z of ordinary
/// size is never excused (the floor is 1e-6 of the data's size, the
/// tolerance 1e-5 of that), large enough to cover the rounding of laws
/// whose terms cancel.
pub const AGREEMENT_FLOOR: f64 = 1e-6;

/// Distances of a candidate z from the reference z_ref, in z and in the
/// objective, each relative to the data's own scale (docs/verify.md,
/// "Tolerances"). Both are measured in the equilibrated variables
/// `z_hat = D^-1 z` of [`crate::kkt::HessianFactor`] (unit diagonal of the
/// Hessian), so that rescaling a variable changes neither:
///
/// - z: `|z_hat - z_hat_ref|_inf / s` with `s` the larger of
///   `|z_hat_ref|_inf` and `|z_hat|_inf`, but at least [`AGREEMENT_FLOOR`]
///   times the natural size of z_hat in this problem (the larger of the
///   gradient terms `|D| (|f| + |F| |theta|)` and the rows' reach
///   `(|w_i| + |s_i|'|theta|) / |g_i D|`), so that an optimum at z = 0 is
///   judged against rounding of that size, not against zero;
/// - objective: `|J(z) - J(z_ref)|` over the larger of the objective's
///   terms at either point (`1/2 |z|'|H||z| + |f + F theta|'|z|`) and the
///   square of that floor.
pub fn agreement(
    qp: &Mpqp,
    theta: &DVector<f64>,
    z: &DVector<f64>,
    z_ref: &DVector<f64>,
) -> (f64, f64) {
    let hf = HessianFactor::new(qp);
    let d = hf.variable_scaling();
    let unscale = |v: &DVector<f64>| DVector::from_fn(v.len(), |j, _| v[j] / d[j]);
    let (zh, zh_ref) = (unscale(z), unscale(z_ref));
    let grad = gradient(qp, theta);
    let grad_terms = (0..qp.n())
        .map(|j| {
            d[j] * (qp.f()[j].abs()
                + (0..qp.p())
                    .map(|c| (qp.f_theta()[(j, c)] * theta[c]).abs())
                    .sum::<f64>())
        })
        .fold(0.0_f64, f64::max);
    let row_reach = qp
        .qp_rows()
        .map(|i| {
            let norm = (0..qp.n())
                .map(|j| (qp.g()[(i, j)] * d[j]).powi(2))
                .sum::<f64>()
                .sqrt();
            let terms = qp.w()[i].abs()
                + (0..qp.p())
                    .map(|c| (qp.s_theta()[(i, c)] * theta[c]).abs())
                    .sum::<f64>();
            if norm > 0.0 {
                terms / norm
            } else {
                0.0
            }
        })
        .fold(0.0_f64, f64::max);
    let floor = AGREEMENT_FLOOR * grad_terms.max(row_reach);
    let scale = zh_ref
        .amax()
        .max(zh.amax())
        .max(floor)
        .max(f64::MIN_POSITIVE);
    let z_distance = inf_norm(&(&zh - &zh_ref)) / scale;
    let terms = |v: &DVector<f64>| {
        let hv = qp.h().abs() * v.abs();
        0.5 * v.abs().dot(&hv) + grad.abs().dot(&v.abs())
    };
    let objective_scale = terms(z)
        .max(terms(z_ref))
        .max(floor * floor)
        .max(f64::MIN_POSITIVE);
    let difference = (objective(qp, z, theta) - objective(qp, z_ref, theta)).abs();
    let objective_distance = if difference == 0.0 {
        0.0
    } else {
        difference / objective_scale
    };
    (z_distance, objective_distance)
}

/// KKT and reference checks of one candidate.
pub fn check_point(
    qp: &Mpqp,
    tol: &Tolerances,
    candidate: Candidate<'_>,
    reference: &ReferenceOutcome,
    context: &str,
    location: &str,
    report: &mut Report,
) -> KktResiduals {
    let r = check_kkt(qp, tol, candidate, context, location, report);
    let exact;
    let reference = match exact_reference(qp, tol, candidate, reference) {
        Some(proven) => {
            exact = proven;
            &exact
        }
        None => reference,
    };
    check_against_reference(
        qp,
        tol,
        candidate.theta,
        candidate.z,
        reference,
        context,
        location,
        report,
    );
    r
}

/// Where Clarabel would fail the candidate (its z or objective off by more
/// than `agreement`, QP(theta) called infeasible, no decision), the exact
/// KKT point of the candidate's active set, when it is the optimum
/// (`exact::exact_optimum`), takes Clarabel's place: it is the optimum
/// proven on the file's data, so the candidate is then judged against the
/// true optimizer. On a generated 5-parameter problem (x10-t5-m25, seed 12)
/// Clarabel's polished optimum at a region's center was 1.03e-5 from the
/// law where the set's exact KKT point is optimal.
fn exact_reference(
    qp: &Mpqp,
    tol: &Tolerances,
    candidate: Candidate<'_>,
    reference: &ReferenceOutcome,
) -> Option<ReferenceOutcome> {
    let disagrees = match reference {
        ReferenceOutcome::Solved(s) => {
            if candidate.z.len() != qp.n() || s.z.len() != qp.n() {
                return None;
            }
            let (z, objective) = agreement(qp, candidate.theta, candidate.z, &s.z);
            !(z <= tol.agreement && objective <= tol.agreement)
        }
        _ => true,
    };
    if !disagrees {
        return None;
    }
    let optimum = crate::exact::exact_optimum(qp, candidate.theta, candidate.active_set)?;
    let rows = qp.m();
    let on_bound = |r: usize| optimum.slack_signs[r] == std::cmp::Ordering::Equal;
    let value = objective(qp, &optimum.z, candidate.theta);
    Some(ReferenceOutcome::Solved(ReferenceSolution {
        z: optimum.z,
        lambda_full: optimum.lambda_full,
        active_set: candidate.active_set.clone(),
        weakly_active: ActiveSet::from_rows(
            (0..rows).filter(|&r| on_bound(r) && !candidate.active_set.contains(r)),
        ),
        objective: value,
        iterations: 0,
        polished: true,
        status: ReferenceStatus::Solved,
    }))
}

/// `|v|_inf`, NaN when any entry is NaN (nalgebra's `amax` skips NaN).
pub fn inf_norm(v: &DVector<f64>) -> f64 {
    v.iter().fold(0.0_f64, |a, x| nan_max(a, x.abs()))
}

/// `[a, b, c]` with 6 significant digits, for messages.
pub fn fmt_vector(v: &DVector<f64>) -> String {
    let parts: Vec<String> = v.iter().map(|x| format!("{x:.6e}")).collect();
    format!("[{}]", parts.join(", "))
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::reference::solve_reference;
    use empc::MpqpData;
    use nalgebra::DMatrix;

    /// min 1/2|z|^2 - theta'z s.t. z <= 1, theta in [-5, 5]^2: z = min(theta, 1)
    /// (also the exact module's test problem).
    pub(crate) fn qp() -> Mpqp {
        let data = MpqpData {
            h: DMatrix::identity(2, 2),
            f: DVector::zeros(2),
            f_theta: -DMatrix::identity(2, 2),
            g: DMatrix::identity(2, 2),
            w: DVector::from_element(2, 1.0),
            s_theta: DMatrix::zeros(2, 2),
            equalities: vec![],
            theta_a: DMatrix::from_row_slice(4, 2, &[1.0, 0.0, -1.0, 0.0, 0.0, 1.0, 0.0, -1.0]),
            theta_b: DVector::from_element(4, 5.0),
        };
        Mpqp::new(data, &Tolerances::default()).unwrap()
    }

    #[test]
    fn exact_optimum_passes_and_perturbed_fails() {
        let tol = Tolerances::default();
        let qp = qp();
        let theta = DVector::from_vec(vec![0.5, 3.0]);
        let reference = solve_reference(&qp, &theta, &tol).unwrap();
        let z = DVector::from_vec(vec![0.5, 1.0]);
        let a = ActiveSet::from_rows([1]);
        let lambda = DVector::from_vec(vec![2.0]);
        let mut report = Report::new();
        let c = Candidate {
            theta: &theta,
            z: &z,
            active_set: &a,
            lambda: &lambda,
        };
        check_point(&qp, &tol, c, &reference, "point", "here", &mut report);
        assert!(report.ok(), "{report}");
        assert_eq!(report.count("point.kkt").checked, 1);
        assert_eq!(report.count("point.reference_z").checked, 1);

        // A law off by 1e-3 in z: stationarity and the reference both object.
        let z_bad = DVector::from_vec(vec![0.501, 1.0]);
        let c = Candidate { z: &z_bad, ..c };
        let mut report = Report::new();
        check_point(&qp, &tol, c, &reference, "point", "there", &mut report);
        assert_eq!(report.count("point.kkt").failed, 1);
        assert_eq!(report.count("point.reference_z").failed, 1);
        // The objective is flat at the optimum: a 1e-3 error in z moves it
        // by 5e-7, inside the agreement tolerance; z and KKT catch it.
        assert_eq!(report.count("point.reference_objective").failed, 0);
        // |z_hat| = 1 at z_ref = (0.5, 1): the distance is the error itself.
        assert!(report.worst(measure::Z_DISTANCE).unwrap().value > 9e-4);

        // A negative multiplier: the wrong active set at this theta.
        let theta2 = DVector::from_vec(vec![0.5, 0.5]);
        let z2 = DVector::from_vec(vec![0.5, 1.0]);
        let lambda2 = DVector::from_vec(vec![-0.5]);
        let c = Candidate {
            theta: &theta2,
            z: &z2,
            active_set: &a,
            lambda: &lambda2,
        };
        let mut report = Report::new();
        let r = check_kkt(&qp, &tol, c, "point", "x", &mut report);
        // Stationarity of z2: 1 - 0.5 + lambda = 0 with terms 1 + 0.5 + 0.5.
        assert!((r.dual - 0.25).abs() < 1e-12, "{r:?}");
        assert_eq!(report.count("point.kkt").failed, 1);
    }

    #[test]
    fn wrong_shapes_and_nan_fail_without_panic() {
        let tol = Tolerances::default();
        let qp = qp();
        let theta = DVector::from_vec(vec![0.0, 0.0]);
        let z = DVector::from_vec(vec![0.0]);
        let a = ActiveSet::from_rows([7]);
        let lambda = DVector::zeros(1);
        let mut report = Report::new();
        let c = Candidate {
            theta: &theta,
            z: &z,
            active_set: &a,
            lambda: &lambda,
        };
        check_kkt(&qp, &tol, c, "p", "x", &mut report);
        assert_eq!(report.count("p.kkt").failed, 1);
        let z = DVector::from_vec(vec![f64::NAN, 0.0]);
        let a = ActiveSet::empty();
        let lambda = DVector::zeros(0);
        let c = Candidate {
            theta: &theta,
            z: &z,
            active_set: &a,
            lambda: &lambda,
        };
        let reference = solve_reference(&qp, &theta, &tol).unwrap();
        let mut report = Report::new();
        check_point(&qp, &tol, c, &reference, "p", "x", &mut report);
        assert_eq!(report.count("p.kkt").failed, 1);
        assert_eq!(report.count("p.reference_z").failed, 1);
    }
}
