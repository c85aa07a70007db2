//! MPC condensing against the shared traffic2d files and against a direct
//! solve of the uncondensed problem.
//!
//! The oracle keeps the predicted states as variables, `v = [u(0..N-1);
//! x(1..N); s]`, with the dynamics as equality rows, and finds the optimum by
//! enumerating active sets of its KKT system (small problems only). Its
//! inequality rows are written in the condensed order, so its multipliers are
//! the condensed problem's; the condensed KKT residuals at the oracle's u then
//! certify that the condensed optimizer equals the uncondensed one.

use empc::examples::{traffic2d, Traffic2dVariant};
use empc::kkt::kkt_residuals;
use empc::mpc::{condense, MpcSpec, Prediction};
use empc::{ActiveSet, Mpqp, MpqpFile, Tolerances};
use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn shared_problem(name: &str) -> MpqpFile {
    empc_testkit::read_shared("problems", &format!("{name}.json"))
}

fn max_diff(a: &DMatrix<f64>, b: &DMatrix<f64>, what: &str, name: &str) -> f64 {
    assert_eq!(a.shape(), b.shape(), "{name}: shape of {what}");
    (a - b).amax()
}

fn assert_same_problem(ours: &Mpqp, theirs: &Mpqp, name: &str) {
    let v = |x: &DVector<f64>| DMatrix::from_column_slice(x.len(), 1, x.as_slice());
    let diffs = [
        ("H", max_diff(ours.h(), theirs.h(), "H", name)),
        ("f", max_diff(&v(ours.f()), &v(theirs.f()), "f", name)),
        ("F", max_diff(ours.f_theta(), theirs.f_theta(), "F", name)),
        ("G", max_diff(ours.g(), theirs.g(), "G", name)),
        ("w", max_diff(&v(ours.w()), &v(theirs.w()), "w", name)),
        ("S", max_diff(ours.s_theta(), theirs.s_theta(), "S", name)),
        (
            "theta_A",
            max_diff(ours.theta_a(), theirs.theta_a(), "theta_A", name),
        ),
        (
            "theta_b",
            max_diff(&v(ours.theta_b()), &v(theirs.theta_b()), "theta_b", name),
        ),
    ];
    for (what, d) in diffs {
        assert!(d <= 1e-9, "{name}: {what} differs by {d:e}");
    }
    assert_eq!(ours.equalities(), theirs.equalities(), "{name}: equalities");
}

#[test]
fn traffic2d_matches_the_shared_files() {
    for horizon in 1..=5 {
        let ours = condense(&traffic2d(horizon, Traffic2dVariant::Base, false)).unwrap();
        let name = format!("traffic2d-N{horizon}");
        assert_same_problem(&ours, &shared_problem(&name).problem, &name);
    }
    for variant in [
        Traffic2dVariant::X0ToN,
        Traffic2dVariant::P0,
        Traffic2dVariant::EqCycle,
    ] {
        let ours = condense(&traffic2d(3, variant, false)).unwrap();
        let name = format!("traffic2d-{variant}-N3");
        assert_same_problem(&ours, &shared_problem(&name).problem, &name);
    }
}

/// A QP `min 1/2 v'Hv + c'v  s.t.  A_eq v = b_eq, A_in v <= b_in`.
struct DirectQp {
    h: DMatrix<f64>,
    c: DVector<f64>,
    a_eq: Vec<DVector<f64>>,
    b_eq: Vec<f64>,
    a_in: Vec<DVector<f64>>,
    b_in: Vec<f64>,
    /// Rows of `a_in` that hold with equality: always active, multiplier free.
    forced: Vec<usize>,
}

/// The optimum of a strictly convex QP by enumerating active sets (smallest
/// first): the first KKT point found is the optimum. Returns (v, active rows,
/// their multipliers) or None when no active set gives a KKT point
/// (infeasible QP).
fn solve_by_enumeration(qp: &DirectQp) -> Option<(DVector<f64>, Vec<usize>, Vec<f64>)> {
    let nv = qp.h.nrows();
    let dof = nv - qp.a_eq.len() - qp.forced.len();
    let free: Vec<usize> = (0..qp.a_in.len())
        .filter(|i| !qp.forced.contains(i))
        .collect();
    let m = free.len();
    let mut subset: Vec<usize> = Vec::new();
    for size in 0..=dof.min(m) {
        subset.clear();
        subset.extend(0..size);
        loop {
            let mut active: Vec<usize> = qp.forced.clone();
            active.extend(subset.iter().map(|&i| free[i]));
            active.sort_unstable();
            if let Some(found) = try_active_set(qp, &active) {
                return Some(found);
            }
            // Next combination of `size` rows out of m.
            let mut i = size;
            while i > 0 && subset[i - 1] == m - size + i - 1 {
                i -= 1;
            }
            if i == 0 {
                break;
            }
            subset[i - 1] += 1;
            for j in i..size {
                subset[j] = subset[j - 1] + 1;
            }
        }
    }
    None
}

fn try_active_set(qp: &DirectQp, active: &[usize]) -> Option<(DVector<f64>, Vec<usize>, Vec<f64>)> {
    let nv = qp.h.nrows();
    let ne = qp.a_eq.len();
    let k = ne + active.len();
    let mut kkt = DMatrix::zeros(nv + k, nv + k);
    let mut rhs = DVector::zeros(nv + k);
    kkt.view_mut((0, 0), (nv, nv)).copy_from(&qp.h);
    rhs.rows_mut(0, nv).copy_from(&(-&qp.c));
    let rows = qp
        .a_eq
        .iter()
        .zip(&qp.b_eq)
        .chain(active.iter().map(|&i| (&qp.a_in[i], &qp.b_in[i])));
    for (j, (a, b)) in rows.enumerate() {
        for l in 0..nv {
            kkt[(nv + j, l)] = a[l];
            kkt[(l, nv + j)] = a[l];
        }
        rhs[nv + j] = *b;
    }
    let lu = kkt.clone().lu();
    let sol = lu.solve(&rhs)?;
    if (&kkt * &sol - &rhs).amax() > 1e-8 * (1.0 + rhs.amax()) {
        return None; // singular: dependent active rows
    }
    let v = sol.rows(0, nv).into_owned();
    let lambda: Vec<f64> = (0..active.len()).map(|j| sol[nv + ne + j]).collect();
    if active
        .iter()
        .zip(&lambda)
        .any(|(i, &l)| !qp.forced.contains(i) && l < -1e-9)
    {
        return None;
    }
    for (i, (a, b)) in qp.a_in.iter().zip(&qp.b_in).enumerate() {
        if !active.contains(&i) && a.dot(&v) > b + 1e-9 * (1.0 + b.abs()) {
            return None;
        }
    }
    Some((v, active.to_vec(), lambda))
}

/// The uncondensed problem of `spec` at x(0) = theta, written independently
/// of the condensing: states are variables, the dynamics equality rows.
fn uncondensed(spec: &MpcSpec, theta: &DVector<f64>) -> Option<DirectQp> {
    let model = spec.validate().unwrap();
    let (nx, nu, n) = (spec.nx(), spec.nu(), spec.horizon);
    let steps = spec.state_steps();
    let per_step = spec.states.lower.as_ref().map_or(0, Vec::len)
        + spec.states.upper.as_ref().map_or(0, Vec::len)
        + spec.states.rows.len();
    let n_slack = if spec.states.soft.is_some() {
        per_step * steps.len()
    } else {
        0
    };
    let (iu, ix, is) = (0, nu * n, nu * n + nx * n);
    let nv = is + n_slack;
    let u_at = |k: usize| iu + k * nu;
    let x_at = |k: usize| ix + (k - 1) * nx; // k >= 1
    let mut h = DMatrix::zeros(nv, nv);
    let mut c = DVector::zeros(nv);
    for k in 0..n {
        h.view_mut((u_at(k), u_at(k)), (nu, nu))
            .copy_from(&(&model.r * 2.0));
    }
    for k in 1..=n {
        let weight = if k == n { &model.p } else { &model.q };
        h.view_mut((x_at(k), x_at(k)), (nx, nx))
            .copy_from(&(weight * 2.0));
    }
    let mut a_eq = Vec::new();
    let mut b_eq = Vec::new();
    // x(k+1) - A x(k) - B u(k) = e, with x(0) = theta moved to the right.
    for k in 0..n {
        for i in 0..nx {
            let mut row = DVector::zeros(nv);
            row[x_at(k + 1) + i] = 1.0;
            for j in 0..nu {
                row[u_at(k) + j] = -model.b[(i, j)];
            }
            let mut rhs = model.e[i];
            if k == 0 {
                rhs += (model.a.row(i) * theta)[0];
            } else {
                for j in 0..nx {
                    row[x_at(k) + j] = -model.a[(i, j)];
                }
            }
            a_eq.push(row);
            b_eq.push(rhs);
        }
    }
    let mut a_in = Vec::new();
    let mut b_in = Vec::new();
    let mut forced = Vec::new();
    for k in 0..n {
        let mut push = |coef: &[f64], bound: f64, equality: bool| {
            let mut row = DVector::zeros(nv);
            row.rows_mut(u_at(k), nu).copy_from_slice(coef);
            if equality {
                // Kept among the rows so that row numbers match the condensed
                // problem; the enumeration keeps it active with a free multiplier.
                forced.push(a_in.len());
            }
            a_in.push(row);
            b_in.push(bound);
        };
        let unit = |i: usize, s: f64| {
            let mut v = vec![0.0; nu];
            v[i] = s;
            v
        };
        for (i, &ub) in spec.inputs.upper.iter().flatten().enumerate() {
            push(&unit(i, 1.0), ub, false);
        }
        for (i, &lb) in spec.inputs.lower.iter().flatten().enumerate() {
            push(&unit(i, -1.0), -lb, false);
        }
        for r in &spec.inputs.rows {
            push(&r.coefficients, r.bound, r.equality);
        }
    }
    let mut slack = 0;
    for &k in &steps {
        let mut rows: Vec<(Vec<f64>, f64)> = Vec::new();
        for (i, &ub) in spec.states.upper.iter().flatten().enumerate() {
            let mut v = vec![0.0; nx];
            v[i] = 1.0;
            rows.push((v, ub));
        }
        for (i, &lb) in spec.states.lower.iter().flatten().enumerate() {
            let mut v = vec![0.0; nx];
            v[i] = -1.0;
            rows.push((v, -lb));
        }
        for r in &spec.states.rows {
            rows.push((r.coefficients.clone(), r.bound));
        }
        for (coef, bound) in rows {
            let mut row = DVector::zeros(nv);
            let mut bound = bound;
            if k == 0 {
                bound -= DVector::from_vec(coef).dot(theta);
            } else {
                row.rows_mut(x_at(k), nx).copy_from_slice(&coef);
            }
            if n_slack > 0 {
                row[is + slack] = -1.0;
                slack += 1;
            } else if k == 0 && bound < 0.0 {
                return None; // x(0) itself violates a hard row
            }
            a_in.push(row);
            b_in.push(bound);
        }
    }
    if let Some(soft) = &spec.states.soft {
        for j in 0..n_slack {
            h[(is + j, is + j)] = 2.0 * soft.quadratic;
            c[is + j] = soft.linear;
            let mut row = DVector::zeros(nv);
            row[is + j] = -1.0;
            a_in.push(row);
            b_in.push(0.0);
        }
    }
    Some(DirectQp {
        h,
        c,
        a_eq,
        b_eq,
        a_in,
        b_in,
        forced,
    })
}

/// Samples theta in the parameter box and checks condensed against uncondensed.
/// Returns how many samples had a feasible QP.
fn check_against_uncondensed(spec: &MpcSpec, samples: usize, seed: u64) -> usize {
    let tol = Tolerances::default();
    let qp = condense(spec).unwrap();
    let model = spec.validate().unwrap();
    let pred = Prediction::new(&model, spec.horizon);
    let n_u = spec.nu() * spec.horizon;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut feasible = 0;
    for _ in 0..samples {
        let theta = DVector::from_fn(spec.nx(), |i, _| {
            rng.random_range(spec.parameters.lower[i]..=spec.parameters.upper[i])
        });
        let direct =
            uncondensed(spec, &theta).and_then(|d| solve_by_enumeration(&d).map(|s| (d, s)));
        assert_eq!(
            direct.is_some(),
            qp.is_qp_feasible(&theta, &tol),
            "{}: feasibility disagrees at theta = {theta:?}",
            spec.name
        );
        let Some((direct_qp, (v, active, lambda))) = direct else {
            continue;
        };
        feasible += 1;
        // Condensed z = [U; s]: the oracle's u and slacks.
        let mut z = DVector::zeros(qp.n());
        z.rows_mut(0, n_u).copy_from(&v.rows(0, n_u));
        let n_s = qp.n() - n_u;
        let nv = v.len();
        z.rows_mut(n_u, n_s).copy_from(&v.rows(nv - n_s, n_s));
        let res = kkt_residuals(
            &qp,
            &theta,
            &z,
            &ActiveSet::from_rows(active.clone()),
            &DVector::from_vec(lambda),
        );
        assert!(
            res.max() < 1e-8,
            "{}: condensed KKT at the direct optimum, theta = {theta:?}: {res:?}",
            spec.name
        );
        // The oracle's objective equals J computed by simulating the model.
        let j_direct = 0.5 * v.dot(&(&direct_qp.h * &v)) + direct_qp.c.dot(&v);
        let u = z.rows(0, n_u).into_owned();
        let mut j_sim = 0.0;
        for k in 1..=spec.horizon {
            let x = &pred.phi[k] * &theta + &pred.gamma[k] * &u + &pred.c[k];
            let w = if k == spec.horizon {
                &model.p
            } else {
                &model.q
            };
            j_sim += x.dot(&(w * &x));
        }
        for k in 0..spec.horizon {
            let uk = u.rows(k * spec.nu(), spec.nu());
            j_sim += uk.dot(&(&model.r * uk));
        }
        if let Some(soft) = &spec.states.soft {
            let s = z.rows(n_u, n_s);
            j_sim += soft.linear * s.sum() + soft.quadratic * s.dot(&s);
        }
        assert!(
            (j_direct - j_sim).abs() < 1e-8 * (1.0 + j_sim.abs()),
            "{}: objective",
            spec.name
        );
    }
    feasible
}

#[test]
fn traffic2d_condensed_equals_uncondensed() {
    for horizon in 1..=2 {
        for variant in Traffic2dVariant::ALL {
            let spec = traffic2d(horizon, variant, false);
            let feasible = check_against_uncondensed(&spec, 40, 7 + horizon as u64);
            assert!(feasible > 0, "{}: no feasible sample", spec.name);
        }
    }
    let soft = traffic2d(1, Traffic2dVariant::Base, true);
    assert_eq!(
        check_against_uncondensed(&soft, 30, 3),
        30,
        "the soft QP is always feasible"
    );
}

#[test]
fn random_systems_condensed_equal_uncondensed() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for case in 0..6 {
        let mut r = |lo: f64, hi: f64| rng.random_range(lo..hi);
        let text = format!(
            r#"
            name = "random-{case}"
            horizon = {horizon}
            [system]
            a = [[{}, {}], [{}, {}]]
            b = [[{}], [{}]]
            e = [{}, {}]
            [cost]
            q = [[{q1}, 0.0], [0.0, 1.0]]
            r = [[{}]]
            p = [[2.0, 0.5], [0.5, 1.5]]
            [inputs]
            lower = [-1.0]
            upper = [1.0]
            [states]
            upper = [3.0, 3.0]
            rows = [{{ coefficients = [1.0, 1.0], bound = 4.0 }}]
            {soft}
            [parameters]
            lower = [-3.0, -3.0]
            upper = [3.0, 3.0]
            "#,
            r(0.5, 1.2),
            r(-0.5, 0.5),
            r(-0.5, 0.5),
            r(0.5, 1.2),
            r(-1.0, 1.0),
            r(0.2, 1.0),
            r(-0.3, 0.3),
            r(-0.3, 0.3),
            r(0.05, 1.0),
            q1 = r(0.0, 2.0),
            horizon = if case % 2 == 1 { 1 } else { 2 },
            soft = if case % 2 == 1 {
                "soft = { linear = 50.0, quadratic = 0.5 }"
            } else {
                ""
            },
        );
        let spec = MpcSpec::from_toml_str(&text).unwrap();
        let feasible = check_against_uncondensed(&spec, 25, case);
        assert!(feasible > 0, "{}: no feasible sample", spec.name);
    }
}

#[test]
fn traffic2d_soft_penalty_is_exact_where_the_hard_problem_is_feasible() {
    use empc::examples::TRAFFIC2D_SOFT;
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut largest = 0.0_f64;
    for horizon in 1..=2 {
        let hard = traffic2d(horizon, Traffic2dVariant::Base, false);
        let soft = traffic2d(horizon, Traffic2dVariant::Base, true);
        let n_u = 2 * horizon;
        for _ in 0..40 {
            let theta = DVector::from_vec(vec![
                rng.random_range(0.0..=140.0),
                rng.random_range(0.0..=110.0),
            ]);
            let Some((v, _, lambda)) =
                uncondensed(&hard, &theta).and_then(|d| solve_by_enumeration(&d))
            else {
                continue;
            };
            largest = lambda.iter().fold(largest, |a, &l| a.max(l));
            if horizon == 1 {
                let (vs, _, _) =
                    solve_by_enumeration(&uncondensed(&soft, &theta).unwrap()).unwrap();
                let du = (vs.rows(0, n_u) - v.rows(0, n_u)).amax();
                assert!(
                    du < 1e-7,
                    "soft and hard optimum differ by {du} at {theta:?}"
                );
            }
        }
    }
    assert!(
        largest < TRAFFIC2D_SOFT.linear,
        "largest hard multiplier {largest} exceeds the exact-penalty weight"
    );
    println!("largest hard multiplier sampled: {largest:.4}");
}

/// The uncondensed QP at one theta as an mpQP with a single dummy parameter
/// (zero F and S), so that the Clarabel reference can solve it.
fn direct_as_mpqp(d: &DirectQp) -> Mpqp {
    let nv = d.h.nrows();
    let rows: Vec<&DVector<f64>> = d.a_in.iter().chain(&d.a_eq).collect();
    let m = rows.len();
    let g = DMatrix::from_fn(m, nv, |i, j| rows[i][j]);
    let w = DVector::from_iterator(m, d.b_in.iter().chain(&d.b_eq).copied());
    let mut equalities = d.forced.clone();
    equalities.extend(d.a_in.len()..m);
    Mpqp::new(
        empc::MpqpData {
            h: d.h.clone(),
            f: d.c.clone(),
            f_theta: DMatrix::zeros(nv, 1),
            g,
            w,
            s_theta: DMatrix::zeros(m, 1),
            equalities,
            theta_a: DMatrix::from_row_slice(2, 1, &[1.0, -1.0]),
            theta_b: DVector::from_vec(vec![1.0, 0.0]),
        },
        &Tolerances::default(),
    )
    .unwrap()
}

/// Condensed and uncondensed problems through Clarabel at sampled theta:
/// the same inputs u(0..N-1). Returns the number of feasible samples.
fn check_with_reference(spec: &MpcSpec, samples: usize, seed: u64) -> usize {
    use empc_verify::reference::solve_reference;
    let tol = Tolerances::default();
    let qp = condense(spec).unwrap();
    let n_u = spec.nu() * spec.horizon;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut solved = 0;
    for _ in 0..samples {
        let theta = DVector::from_fn(spec.nx(), |i, _| {
            rng.random_range(spec.parameters.lower[i]..=spec.parameters.upper[i])
        });
        let condensed = solve_reference(&qp, &theta, &tol).unwrap();
        let Some(direct) = uncondensed(spec, &theta) else {
            assert!(condensed.solution().is_none());
            continue;
        };
        let zero = DVector::zeros(1);
        let direct = solve_reference(&direct_as_mpqp(&direct), &zero, &tol).unwrap();
        match (condensed.solution(), direct.solution()) {
            (Some(a), Some(b)) => {
                let du = (a.z.rows(0, n_u) - b.z.rows(0, n_u)).amax();
                let scale = 1.0_f64.max(b.z.rows(0, n_u).amax());
                assert!(
                    du / scale < tol.agreement,
                    "{}: u differs by {du:e} at {theta:?}",
                    spec.name
                );
                solved += 1;
            }
            (None, None) => {}
            (a, b) => panic!(
                "{}: one formulation solved, the other not, at {theta:?}: {a:?} / {b:?}",
                spec.name,
                a = a.is_some(),
                b = b.is_some()
            ),
        }
    }
    solved
}

#[test]
fn longer_horizons_and_the_toy_network_agree_through_clarabel() {
    for horizon in [3, 4] {
        let spec = traffic2d(horizon, Traffic2dVariant::Base, false);
        assert!(
            check_with_reference(&spec, 30, 40 + horizon as u64) > 0,
            "{}",
            spec.name
        );
    }
    let soft = traffic2d(5, Traffic2dVariant::Base, true);
    assert_eq!(check_with_reference(&soft, 20, 50), 20);
}

#[cfg(feature = "traffic")]
#[test]
fn the_toy_network_agrees_through_clarabel() {
    let toy = empc::traffic::Network::toy().mpc_spec();
    assert_eq!(check_with_reference(&toy, 10, 60), 10);
}
