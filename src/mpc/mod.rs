//! Linear MPC specifications and their condensing into an mpQP.
//!
//! The system is the discrete LTI model with an affine term,
//! `x(k+1) = A x(k) + B u(k) + e` (the store-and-forward model of Zou, Lu and
//! Li, eq. 4, with the demand as e), the cost is
//!
//! ```text
//! J = x(N)' P x(N) + sum_{k=0}^{N-1} [ x(k)' Q x(k) + u(k)' R u(k) ]
//! ```
//!
//! (the paper's eq. 13) and the constraints are boxes and polyhedral rows on
//! every input u(0..N-1) (coupled rows such as `u1 + u2 <= cycle - lost time`,
//! eq. 9, optionally as equalities) and on the predicted states of chosen
//! steps (eq. 12). Substituting `x(k) = A^k x(0) + sum_j A^(k-1-j) (B u(j) + e)`
//! (eq. 14) gives the condensed mpQP of eq. 15 with `z = [u(0); ...; u(N-1)]`
//! and `theta = x(0)`:
//!
//! ```text
//! 1/2 z' H z + (f + F theta)' z = J - (terms without z),   G z <= w + S theta
//! ```
//!
//! so H is twice the condensed Hessian. Row order: for each step k the input
//! rows (upper bounds, lower bounds, polyhedral rows), then for each chosen
//! step the state rows (upper bounds, lower bounds, polyhedral rows). These
//! are the conventions of the shared `traffic2d-*` problem files.
//!
//! Soft state constraints (exact penalty, as in Kerrigan and Maciejowski
//! 2000): every state row `c'x(k) <= d` gets its own slack `s >= 0`,
//! `c'x(k) - s <= d`, and J gains `linear * s + quadratic * s^2`. With
//! `linear` above the largest multiplier of the hard problem the soft optimum
//! equals the hard one wherever the hard problem is feasible; the quadratic
//! term keeps H positive definite. Then `z = [U; s]` and the slack rows
//! `-s <= 0` follow the state rows.

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::error::ProblemError;
use crate::mpqp::{Mpqp, MpqpData};
use crate::tolerances::Tolerances;

pub mod dare;
mod feasible;
mod fields;

pub use feasible::{feasible_set_report, FeasibleSetReport, MAX_GRID_POINTS};
use fields::{check_constraints, dense, vector};

/// A linear MPC problem as read from TOML or JSON. Matrices are arrays of rows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MpcSpec {
    /// A short name, used as the mpQP's name.
    #[serde(default)]
    pub name: String,
    /// Prediction horizon N (number of steps), at least 1.
    pub horizon: usize,
    pub system: System,
    pub cost: Cost,
    #[serde(default)]
    pub inputs: Constraints,
    #[serde(default)]
    pub states: StateConstraints,
    /// The parameter set: a box on theta = x(0).
    pub parameters: ParameterBox,
    /// Labels for plots and reports.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub names: Option<Names>,
}

/// `x+ = A x + B u + e`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct System {
    /// nx x nx.
    pub a: Vec<Vec<f64>>,
    /// nx x nu.
    pub b: Vec<Vec<f64>>,
    /// Affine term (nx), zero when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub e: Option<Vec<f64>>,
}

/// Weights of J (the paper's eq. 13).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Cost {
    /// nx x nx, symmetric positive semidefinite: weight of x(1..N-1) (x(0) is a constant).
    pub q: Vec<Vec<f64>>,
    /// nu x nu, symmetric positive definite.
    pub r: Vec<Vec<f64>>,
    /// Terminal weight of x(N); Q when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub p: Option<Vec<Vec<f64>>>,
    /// State reference (nx): the state terms weigh `x(k) - x_ref`; zero when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x_ref: Option<Vec<f64>>,
    /// Input reference (nu): the input terms weigh `u(k) - u_ref`; zero when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub u_ref: Option<Vec<f64>>,
}

/// One polyhedral row `coefficients' v <= bound` (or `=` when `equality`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinearRow {
    pub coefficients: Vec<f64>,
    pub bound: f64,
    #[serde(default)]
    pub equality: bool,
}

/// Bounds and rows on a vector (inputs).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Constraints {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lower: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub upper: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub rows: Vec<LinearRow>,
}

/// Bounds and rows on predicted states, the steps that carry them, and the
/// optional soft version.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StateConstraints {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lower: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub upper: Option<Vec<f64>>,
    /// Inequality rows only (an equality on a predicted state cannot be softened).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub rows: Vec<LinearRow>,
    /// Predicted steps carrying the rows, each in 0..=N, increasing; 1..=N
    /// when absent. Step 0 rows constrain the parameter only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub steps: Option<Vec<usize>>,
    /// Soft constraints with slack variables; hard when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub soft: Option<SoftPenalty>,
}

/// Penalty `linear * s + quadratic * s^2` per slack.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SoftPenalty {
    /// Exact-penalty weight (positive); must exceed the hard problem's largest multiplier.
    pub linear: f64,
    /// Positive, keeps H positive definite.
    pub quadratic: f64,
}

/// `lower <= theta <= upper`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParameterBox {
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
}

/// Names and units of states and inputs, for plot labels.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Names {
    #[serde(default)]
    pub states: Vec<String>,
    #[serde(default)]
    pub state_units: Vec<String>,
    #[serde(default)]
    pub inputs: Vec<String>,
    #[serde(default)]
    pub input_units: Vec<String>,
}

/// The validated dense data of a spec.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub e: DVector<f64>,
    pub q: DMatrix<f64>,
    pub r: DMatrix<f64>,
    pub p: DMatrix<f64>,
    /// References of the cost (zero when the spec has none).
    pub x_ref: DVector<f64>,
    pub u_ref: DVector<f64>,
}

impl Model {
    /// One step of the model: `A x + B u + e`.
    pub fn step(&self, x: &DVector<f64>, u: &DVector<f64>) -> DVector<f64> {
        &self.a * x + &self.b * u + &self.e
    }
}

impl MpcSpec {
    /// Parses TOML text.
    pub fn from_toml_str(text: &str) -> Result<Self, ProblemError> {
        toml::from_str(text).map_err(|e| ProblemError::Parse {
            what: "MPC spec (TOML)".into(),
            reason: e.to_string(),
        })
    }

    /// Parses JSON text.
    pub fn from_json_str(text: &str) -> Result<Self, ProblemError> {
        serde_json::from_str(text).map_err(|e| ProblemError::Parse {
            what: "MPC spec (JSON)".into(),
            reason: e.to_string(),
        })
    }

    /// Reads a `.toml` or `.json` file (by extension; TOML otherwise).
    pub fn read(path: impl AsRef<std::path::Path>) -> Result<Self, ProblemError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| ProblemError::Io {
            path: path.display().to_string(),
            reason: e.to_string(),
        })?;
        let parsed = if path.extension().is_some_and(|x| x == "json") {
            Self::from_json_str(&text)
        } else {
            Self::from_toml_str(&text)
        };
        parsed.map_err(|e| match e {
            ProblemError::Parse { what, reason } => ProblemError::Parse {
                what: format!("{}: {what}", path.display()),
                reason,
            },
            other => other,
        })
    }

    /// Number of states.
    pub fn nx(&self) -> usize {
        self.system.a.len()
    }

    /// Number of inputs.
    pub fn nu(&self) -> usize {
        self.system.b.first().map_or(0, Vec::len)
    }

    /// Steps carrying state rows (1..=N by default).
    pub fn state_steps(&self) -> Vec<usize> {
        self.states
            .steps
            .clone()
            .unwrap_or_else(|| (1..=self.horizon).collect())
    }

    /// Checks every field and returns the dense model.
    pub fn validate(&self) -> Result<Model, ProblemError> {
        if self.horizon == 0 {
            return Err(ProblemError::invalid("horizon", "must be at least 1"));
        }
        let nx = self.nx();
        if nx == 0 {
            return Err(ProblemError::invalid("system.a", "has no rows"));
        }
        let a = dense("system.a", &self.system.a, nx, nx)?;
        let nu = self.nu();
        if nu == 0 {
            return Err(ProblemError::invalid("system.b", "has no columns"));
        }
        let b = dense("system.b", &self.system.b, nx, nu)?;
        let e = match &self.system.e {
            Some(v) => vector("system.e", v, nx)?,
            None => DVector::zeros(nx),
        };
        let q = dense("cost.q", &self.cost.q, nx, nx)?;
        let r = dense("cost.r", &self.cost.r, nu, nu)?;
        let p = match &self.cost.p {
            Some(p) => dense("cost.p", p, nx, nx)?,
            None => q.clone(),
        };
        let x_ref = match &self.cost.x_ref {
            Some(v) => vector("cost.x_ref", v, nx)?,
            None => DVector::zeros(nx),
        };
        let u_ref = match &self.cost.u_ref {
            Some(v) => vector("cost.u_ref", v, nu)?,
            None => DVector::zeros(nu),
        };
        for (field, m) in [("cost.q", &q), ("cost.r", &r), ("cost.p", &p)] {
            if (m - m.transpose()).amax() > 0.0 {
                return Err(ProblemError::invalid(field, "is not symmetric"));
            }
        }
        for (field, m) in [("cost.q", &q), ("cost.p", &p)] {
            let min_eig = m.clone().symmetric_eigenvalues().min();
            if min_eig < -f64::EPSILON * m.amax().max(1.0) * nx as f64 {
                return Err(ProblemError::invalid(
                    field,
                    format!("is not positive semidefinite (eigenvalue {min_eig:.3e})"),
                ));
            }
        }
        if r.clone().cholesky().is_none() {
            return Err(ProblemError::invalid("cost.r", "is not positive definite"));
        }
        check_constraints(
            "inputs",
            &self.inputs.lower,
            &self.inputs.upper,
            &self.inputs.rows,
            nu,
        )?;
        check_constraints(
            "states",
            &self.states.lower,
            &self.states.upper,
            &self.states.rows,
            nx,
        )?;
        if let Some(i) = self.states.rows.iter().position(|r| r.equality) {
            return Err(ProblemError::invalid(
                format!("states.rows[{i}].equality"),
                "equalities on predicted states are not supported (write two inequalities)",
            ));
        }
        let steps = self.state_steps();
        for (i, &k) in steps.iter().enumerate() {
            if k > self.horizon {
                return Err(ProblemError::invalid(
                    format!("states.steps[{i}]"),
                    format!("step {k} is beyond the horizon {}", self.horizon),
                ));
            }
            if i > 0 && k <= steps[i - 1] {
                return Err(ProblemError::invalid(
                    "states.steps",
                    "must be strictly increasing",
                ));
            }
        }
        if let Some(soft) = &self.states.soft {
            for (field, v) in [
                ("states.soft.linear", soft.linear),
                ("states.soft.quadratic", soft.quadratic),
            ] {
                if !(v.is_finite() && v > 0.0) {
                    return Err(ProblemError::invalid(
                        field,
                        format!("must be positive and finite, got {v}"),
                    ));
                }
            }
        }
        let lo = vector("parameters.lower", &self.parameters.lower, nx)?;
        let hi = vector("parameters.upper", &self.parameters.upper, nx)?;
        if let Some(i) = (0..nx).find(|&i| lo[i] > hi[i]) {
            return Err(ProblemError::invalid(
                format!("parameters.lower[{i}]"),
                format!("{} exceeds parameters.upper[{i}] = {}", lo[i], hi[i]),
            ));
        }
        if let Some(names) = &self.names {
            for (field, list, len) in [
                ("names.states", &names.states, nx),
                ("names.state_units", &names.state_units, nx),
                ("names.inputs", &names.inputs, nu),
                ("names.input_units", &names.input_units, nu),
            ] {
                if !list.is_empty() && list.len() != len {
                    return Err(ProblemError::DimensionMismatch {
                        field: field.into(),
                        expected: format!("{len} entries"),
                        got: format!("{} entries", list.len()),
                    });
                }
            }
        }
        Ok(Model {
            a,
            b,
            e,
            q,
            r,
            p,
            x_ref,
            u_ref,
        })
    }

    /// Number of rows per input step and per state step.
    fn rows_per_step(&self) -> (usize, usize) {
        let count = |c_lo: &Option<Vec<f64>>, c_hi: &Option<Vec<f64>>, rows: &[LinearRow]| {
            c_lo.as_ref().map_or(0, Vec::len) + c_hi.as_ref().map_or(0, Vec::len) + rows.len()
        };
        (
            count(&self.inputs.lower, &self.inputs.upper, &self.inputs.rows),
            count(&self.states.lower, &self.states.upper, &self.states.rows),
        )
    }

    /// Human-readable label of every row of the condensed G, in order, in the
    /// words of the spec's names: `green 1 + green 2 <= 60 at step 0`,
    /// `queue 1 (N-S) >= 0 at step 2 (soft)`, `slack of row 15 >= 0`.
    pub fn row_labels(&self) -> Vec<String> {
        let mut labels = Vec::new();
        let xn = |i: usize| {
            self.names
                .as_ref()
                .and_then(|n| n.states.get(i).cloned())
                .unwrap_or(format!("x{}", i + 1))
        };
        let un = |i: usize| {
            self.names
                .as_ref()
                .and_then(|n| n.inputs.get(i).cloned())
                .unwrap_or(format!("u{}", i + 1))
        };
        for k in 0..self.horizon {
            push_labels(
                &mut labels,
                &self.inputs.upper,
                &self.inputs.lower,
                &self.inputs.rows,
                k,
                &un,
                "u",
            );
        }
        for k in self.state_steps() {
            push_labels(
                &mut labels,
                &self.states.upper,
                &self.states.lower,
                &self.states.rows,
                k,
                &xn,
                "x",
            );
        }
        if self.states.soft.is_some() {
            let inputs = self.horizon * self.rows_per_step().0;
            let soft = labels.len() - inputs;
            for j in 0..soft {
                labels[inputs + j].push_str(" (soft)");
                labels.push(format!("slack of row {} >= 0", inputs + j));
            }
        }
        labels
    }
}

fn push_labels(
    out: &mut Vec<String>,
    upper: &Option<Vec<f64>>,
    lower: &Option<Vec<f64>>,
    rows: &[LinearRow],
    k: usize,
    name: &dyn Fn(usize) -> String,
    what: &str,
) {
    if let Some(u) = upper {
        for (i, v) in u.iter().enumerate() {
            out.push(format!("{} <= {v} at step {k}", name(i)));
        }
    }
    if let Some(l) = lower {
        for (i, v) in l.iter().enumerate() {
            out.push(format!("{} >= {v} at step {k}", name(i)));
        }
    }
    for r in rows {
        let op = if r.equality { "=" } else { "<=" };
        let lhs = linear_text(&r.coefficients, name).unwrap_or_else(|| format!("0 {what}"));
        out.push(format!("{lhs} {op} {} at step {k}", r.bound));
    }
}

/// `c1 v1 + c2 v2 ...` with the signs folded in and unit coefficients left
/// out (`green 1 + green 2`, `0.5 queue 1 - queue 2`); None when every
/// coefficient is zero.
fn linear_text(coefficients: &[f64], name: &dyn Fn(usize) -> String) -> Option<String> {
    let mut text = String::new();
    for (i, &c) in coefficients.iter().enumerate().filter(|(_, c)| **c != 0.0) {
        let sign = match (text.is_empty(), c < 0.0) {
            (true, true) => "-",
            (true, false) => "",
            (false, true) => " - ",
            (false, false) => " + ",
        };
        let magnitude = if c.abs() == 1.0 {
            String::new()
        } else {
            format!("{} ", c.abs())
        };
        text.push_str(&format!("{sign}{magnitude}{}", name(i)));
    }
    (!text.is_empty()).then_some(text)
}

/// Stacked rows `C v <= d` of one step (upper, lower, polyhedral) and which are equalities.
fn step_rows(
    upper: &Option<Vec<f64>>,
    lower: &Option<Vec<f64>>,
    rows: &[LinearRow],
    dim: usize,
) -> (Vec<DVector<f64>>, Vec<f64>, Vec<bool>) {
    let mut c = Vec::new();
    let mut d = Vec::new();
    let mut eq = Vec::new();
    if let Some(u) = upper {
        for (i, &v) in u.iter().enumerate() {
            let mut row = DVector::zeros(dim);
            row[i] = 1.0;
            c.push(row);
            d.push(v);
            eq.push(false);
        }
    }
    if let Some(l) = lower {
        for (i, &v) in l.iter().enumerate() {
            let mut row = DVector::zeros(dim);
            row[i] = -1.0;
            c.push(row);
            d.push(-v);
            eq.push(false);
        }
    }
    for r in rows {
        c.push(DVector::from_column_slice(&r.coefficients));
        d.push(r.bound);
        eq.push(r.equality);
    }
    (c, d, eq)
}

/// Prediction matrices: `x(k) = phi[k] x(0) + gamma[k] U + c[k]`, k = 0..=N.
#[derive(Debug, Clone)]
pub struct Prediction {
    pub phi: Vec<DMatrix<f64>>,
    pub gamma: Vec<DMatrix<f64>>,
    pub c: Vec<DVector<f64>>,
}

impl Prediction {
    /// Builds the matrices of eq. 14 by the recursion
    /// `phi[k+1] = A phi[k]`, `gamma[k+1] = A gamma[k] + [0 .. B .. 0]`, `c[k+1] = A c[k] + e`.
    pub fn new(model: &Model, horizon: usize) -> Self {
        let nx = model.a.nrows();
        let nu = model.b.ncols();
        let n = nu * horizon;
        let mut phi = vec![DMatrix::identity(nx, nx)];
        let mut gamma = vec![DMatrix::zeros(nx, n)];
        let mut c = vec![DVector::zeros(nx)];
        for k in 0..horizon {
            let mut g = &model.a * &gamma[k];
            g.view_mut((0, k * nu), (nx, nu)).copy_from(&model.b);
            phi.push(&model.a * &phi[k]);
            gamma.push(g);
            c.push(&model.a * &c[k] + &model.e);
        }
        Self { phi, gamma, c }
    }
}

/// Condenses a spec with the default tolerances (see [`condense_with`]).
pub fn condense(spec: &MpcSpec) -> Result<Mpqp, ProblemError> {
    condense_with(spec, &Tolerances::default())
}

/// Condenses a spec into the mpQP of the paper's eq. 15 (module docs give the
/// conventions); the result is validated by [`Mpqp::new`].
pub fn condense_with(spec: &MpcSpec, tol: &Tolerances) -> Result<Mpqp, ProblemError> {
    let model = spec.validate()?;
    let nx = spec.nx();
    let nu = spec.nu();
    let horizon = spec.horizon;
    let n_u = nu * horizon;
    let pred = Prediction::new(&model, horizon);

    // 1. Cost: J = sum_k (x(k) - x_ref)' W_k (x(k) - x_ref) + sum_k (u(k) - u_ref)' R
    //    (u(k) - u_ref) with W_k = Q (k < N), P (k = N); k = 0 does not depend
    //    on U and is dropped, as are the constants of the references.
    let mut hu = DMatrix::zeros(n_u, n_u);
    let mut fu = DVector::zeros(n_u);
    let mut fth = DMatrix::zeros(n_u, nx);
    let r_uref = &model.r * &model.u_ref * -2.0;
    for k in 0..horizon {
        let mut block = hu.view_mut((k * nu, k * nu), (nu, nu));
        block += &model.r * 2.0;
        let mut rows = fu.rows_mut(k * nu, nu);
        rows += &r_uref;
    }
    for k in 1..=horizon {
        let weight = if k == horizon { &model.p } else { &model.q };
        let gw = pred.gamma[k].transpose() * weight;
        hu += &gw * &pred.gamma[k] * 2.0;
        fu += &gw * (&pred.c[k] - &model.x_ref) * 2.0;
        fth += &gw * &pred.phi[k] * 2.0;
    }

    // 2. Input rows per step, then state rows per chosen step.
    let (cu, du, equ) = step_rows(
        &spec.inputs.upper,
        &spec.inputs.lower,
        &spec.inputs.rows,
        nu,
    );
    let (cx, dx, _) = step_rows(
        &spec.states.upper,
        &spec.states.lower,
        &spec.states.rows,
        nx,
    );
    let steps = spec.state_steps();
    let n_state_rows = cx.len() * steps.len();
    let n_slack = if spec.states.soft.is_some() {
        n_state_rows
    } else {
        0
    };
    let n = n_u + n_slack;
    let m = cu.len() * horizon + n_state_rows + n_slack;
    let mut g = DMatrix::zeros(m, n);
    let mut w = DVector::zeros(m);
    let mut s = DMatrix::zeros(m, nx);
    let mut equalities = Vec::new();
    let mut row = 0;
    for k in 0..horizon {
        for (j, c) in cu.iter().enumerate() {
            g.view_mut((row, k * nu), (1, nu)).copy_from(&c.transpose());
            w[row] = du[j];
            if equ[j] {
                equalities.push(row);
            }
            row += 1;
        }
    }
    // c' x(k) <= d  <=>  c' gamma_k U <= d - c' c_k - c' phi_k theta.
    let mut slack = 0;
    for &k in &steps {
        for (j, c) in cx.iter().enumerate() {
            let ct = c.transpose();
            g.view_mut((row, 0), (1, n_u))
                .copy_from(&(&ct * &pred.gamma[k]));
            w[row] = dx[j] - (&ct * &pred.c[k])[0];
            s.view_mut((row, 0), (1, nx))
                .copy_from(&(-(&ct * &pred.phi[k])));
            if n_slack > 0 {
                g[(row, n_u + slack)] = -1.0;
                slack += 1;
            }
            row += 1;
        }
    }
    let mut h = DMatrix::zeros(n, n);
    h.view_mut((0, 0), (n_u, n_u)).copy_from(&hu);
    let mut f = DVector::zeros(n);
    f.rows_mut(0, n_u).copy_from(&fu);
    let mut f_theta = DMatrix::zeros(n, nx);
    f_theta.view_mut((0, 0), (n_u, nx)).copy_from(&fth);
    if let Some(soft) = &spec.states.soft {
        for j in 0..n_slack {
            h[(n_u + j, n_u + j)] = 2.0 * soft.quadratic;
            f[n_u + j] = soft.linear;
            g[(row, n_u + j)] = -1.0;
            row += 1;
        }
    }
    // The two symmetric halves of H come from different products; average
    // them so that rounding never trips the symmetry check.
    let h = (&h + h.transpose()) * 0.5;

    // 3. Theta box: rows theta_i <= upper_i, then -theta_i <= -lower_i.
    let mut theta_a = DMatrix::zeros(2 * nx, nx);
    let mut theta_b = DVector::zeros(2 * nx);
    for i in 0..nx {
        theta_a[(i, i)] = 1.0;
        theta_b[i] = spec.parameters.upper[i];
        theta_a[(nx + i, i)] = -1.0;
        theta_b[nx + i] = -spec.parameters.lower[i];
    }
    Mpqp::new(
        MpqpData {
            h,
            f,
            f_theta,
            g,
            w,
            s_theta: s,
            equalities,
            theta_a,
            theta_b,
        },
        tol,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn double_integrator() -> MpcSpec {
        MpcSpec::from_toml_str(
            r#"
            horizon = 2
            [system]
            a = [[1.0, 1.0], [0.0, 1.0]]
            b = [[0.5], [1.0]]
            [cost]
            q = [[1.0, 0.0], [0.0, 1.0]]
            r = [[0.1]]
            [inputs]
            lower = [-1.0]
            upper = [1.0]
            [states]
            lower = [-5.0, -2.0]
            upper = [5.0, 2.0]
            [parameters]
            lower = [-5.0, -2.0]
            upper = [5.0, 2.0]
            "#,
        )
        .unwrap()
    }

    #[test]
    fn prediction_matches_simulation() {
        let spec = double_integrator();
        let model = spec.validate().unwrap();
        let pred = Prediction::new(&model, 2);
        let x0 = DVector::from_vec(vec![1.0, -0.5]);
        let u = DVector::from_vec(vec![0.3, -0.7]);
        let x1 = model.step(&x0, &u.rows(0, 1).into_owned());
        let x2 = model.step(&x1, &u.rows(1, 1).into_owned());
        let p2 = &pred.phi[2] * &x0 + &pred.gamma[2] * &u + &pred.c[2];
        assert!((p2 - x2).amax() < 1e-12);
    }

    /// With references the condensed cost `1/2 U'HU + (f + F theta)'U` differs
    /// from the simulated `J` by a constant in U: compare J at several U.
    #[test]
    fn references_enter_the_condensed_cost() {
        let mut spec = double_integrator();
        spec.cost.x_ref = Some(vec![0.7, -0.2]);
        spec.cost.u_ref = Some(vec![0.4]);
        let model = spec.validate().unwrap();
        let qp = condense(&spec).unwrap();
        let theta = DVector::from_vec(vec![1.0, -0.5]);
        let cost = |u: &DVector<f64>| {
            let mut x = theta.clone();
            let mut j = 0.0;
            for k in 0..2 {
                let uk = u.rows(k, 1).into_owned();
                let du = &uk - &model.u_ref;
                j += (du.transpose() * &model.r * &du)[0];
                x = model.step(&x, &uk);
                let dx = &x - &model.x_ref;
                let w = if k == 1 { &model.p } else { &model.q };
                j += (dx.transpose() * w * &dx)[0];
            }
            j
        };
        let condensed = |u: &DVector<f64>| {
            (u.transpose() * qp.h() * u)[0] * 0.5
                + ((qp.f() + qp.f_theta() * &theta).transpose() * u)[0]
        };
        let base = DVector::from_vec(vec![0.0, 0.0]);
        for u in [[0.3, -0.7], [1.0, 1.0], [-0.5, 0.2]] {
            let u = DVector::from_vec(u.to_vec());
            let a = cost(&u) - cost(&base);
            let b = condensed(&u) - condensed(&base);
            assert!((a - b).abs() < 1e-10, "{a} vs {b}");
        }
        spec.cost.u_ref = Some(vec![f64::NAN]);
        assert!(condense(&spec)
            .unwrap_err()
            .to_string()
            .contains("cost.u_ref"));
        spec.cost.u_ref = None;
        spec.cost.x_ref = Some(vec![1.0]);
        assert!(condense(&spec)
            .unwrap_err()
            .to_string()
            .contains("cost.x_ref"));
    }

    #[test]
    fn row_labels_read_as_inequalities_in_the_spec_names() {
        let spec = crate::examples::traffic2d(2, crate::examples::Traffic2dVariant::Base, true);
        let labels = spec.row_labels();
        assert_eq!(labels.len(), condense(&spec).unwrap().m());
        assert_eq!(labels[0], "green 1 <= 55 at step 0");
        assert_eq!(labels[3], "green 2 >= 5 at step 0");
        assert_eq!(labels[4], "green 1 + green 2 <= 60 at step 0");
        assert_eq!(labels[9], "green 1 + green 2 <= 60 at step 1");
        assert_eq!(labels[10], "queue 1 (N-S) <= 140 at step 1 (soft)");
        assert_eq!(labels[13], "queue 2 (W-E) >= 0 at step 1 (soft)");
        assert_eq!(labels[18], "slack of row 10 >= 0");
        let name = |i: usize| format!("v{i}");
        assert_eq!(
            linear_text(&[0.5, -1.0, 0.0, -2.0], &name).as_deref(),
            Some("0.5 v0 - v1 - 2 v3")
        );
        assert_eq!(linear_text(&[-1.0], &name).as_deref(), Some("-v0"));
        assert_eq!(linear_text(&[0.0], &name), None);
    }

    #[test]
    fn condensed_dimensions_and_soft_slacks() {
        let mut spec = double_integrator();
        let qp = condense(&spec).unwrap();
        assert_eq!((qp.n(), qp.m(), qp.p()), (2, 4 + 8, 2));
        spec.states.soft = Some(SoftPenalty {
            linear: 100.0,
            quadratic: 1.0,
        });
        let qp = condense(&spec).unwrap();
        assert_eq!((qp.n(), qp.m()), (2 + 8, 4 + 8 + 8));
        assert_eq!(spec.row_labels().len(), qp.m());
    }

    #[test]
    fn bad_fields_are_named() {
        let mut spec = double_integrator();
        spec.system.b = vec![vec![0.5]];
        let err = condense(&spec).unwrap_err();
        assert!(
            matches!(&err, ProblemError::DimensionMismatch { field, .. } if field == "system.b"),
            "{err}"
        );
        let mut spec = double_integrator();
        spec.cost.r = vec![vec![-1.0]];
        assert!(condense(&spec).unwrap_err().to_string().contains("cost.r"));
        let mut spec = double_integrator();
        spec.states.steps = Some(vec![1, 3]);
        assert!(condense(&spec)
            .unwrap_err()
            .to_string()
            .contains("states.steps[1]"));
        let mut spec = double_integrator();
        spec.inputs.lower = Some(vec![f64::NAN]);
        assert!(matches!(
            condense(&spec).unwrap_err(),
            ProblemError::NonFinite { .. }
        ));
        let mut spec = double_integrator();
        spec.horizon = 0;
        assert!(condense(&spec).unwrap_err().to_string().contains("horizon"));
        let err = MpcSpec::from_toml_str("horizon = 1\n[system]\na = [[1.0]]\n").unwrap_err();
        assert!(matches!(err, ProblemError::Parse { .. }));
        assert!(err.to_string().contains("missing field"), "{err}");
    }
}
