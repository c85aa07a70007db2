//! The paper's 2D example read as a family of formulations (Zou, Lu and Li,
//! Section 2.3). The paper prints one partition of 44 critical regions
//! (its Fig. 4) but leaves open how its model was condensed. Section 2.2
//! says the demand and exit flows "are ignored in the model" (`x+ = Ax + Bu`,
//! so e = 0 in the prediction while the plant keeps the demand), and the
//! state constraints hold for `x(t+k|t)`, `0 <= k < N`. The grid varies every
//! choice the text leaves open:
//!
//! | axis | values |
//! |---|---|
//! | horizon N | 2, 3, 4, 5 |
//! | terminal weight P | 0, Q, 10 Q, the DARE solution of (A, B, Q, R) |
//! | R scale | 0.1, 1, 10 (times the paper's R = 0.01 I) |
//! | cycle row `u1 + u2 <= 60` | inequality, equality |
//! | state steps | 1..N (the toolkit's default), 0..N-1 (as printed) |
//! | e in the prediction | 0 (as printed), 38 (the demand) |
//! | state constraints | hard, soft (exact penalty, [`TRAFFIC2D_SOFT`]) |
//!
//! 4 x 4 x 3 x 2 x 2 x 2 x 2 = 768 formulations. The region count of each
//! comes from the enumeration crate (the CLI's `empc study formulations`).

use std::fmt;

use nalgebra::DMatrix;
use serde::Serialize;

use crate::error::ProblemError;
use crate::examples::{traffic2d, Traffic2dVariant, TRAFFIC2D_ARRIVALS, TRAFFIC2D_SOFT};
use crate::mpc::dare::dare;
use crate::mpc::MpcSpec;

/// The terminal weight of a formulation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TerminalWeight {
    Zero,
    Q,
    TenQ,
    /// The solution of the DARE for the model's (A, B, Q, R).
    Dare,
}

impl TerminalWeight {
    pub const ALL: [Self; 4] = [Self::Zero, Self::Q, Self::TenQ, Self::Dare];
    pub fn name(self) -> &'static str {
        match self {
            Self::Zero => "0",
            Self::Q => "Q",
            Self::TenQ => "10Q",
            Self::Dare => "DARE",
        }
    }
}

/// Which predicted steps carry the state constraints.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StateSteps {
    /// x(1..N): the toolkit's default and the shared files' convention.
    OneToN,
    /// x(0..N-1), as the paper prints it (the x(0) rows constrain theta only).
    ZeroToNMinus1,
}

impl StateSteps {
    pub const ALL: [Self; 2] = [Self::OneToN, Self::ZeroToNMinus1];
    pub fn name(self) -> &'static str {
        match self {
            Self::OneToN => "1..N",
            Self::ZeroToNMinus1 => "0..N-1",
        }
    }
}

/// One reading of the paper's 2D example.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Formulation {
    pub horizon: usize,
    pub terminal: TerminalWeight,
    /// R = r_scale * 0.01 I.
    pub r_scale: f64,
    /// `u1 + u2 = 60` instead of `<=`.
    pub cycle_equality: bool,
    pub state_steps: StateSteps,
    /// The affine term of the prediction on each queue (0 or 38).
    pub e: f64,
    pub soft: bool,
}

impl fmt::Display for Formulation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "N={} P={} R={}x cycle{} states {} e={} {}",
            self.horizon,
            self.terminal.name(),
            self.r_scale,
            if self.cycle_equality { "=" } else { "<=" },
            self.state_steps.name(),
            self.e,
            if self.soft { "soft" } else { "hard" }
        )
    }
}

impl Formulation {
    /// The reading the study argues for: one of the two that give the
    /// paper's 44 regions, and the one that keeps what Section 2.2 prints
    /// (e = 0 in the prediction, hard state constraints) where the other
    /// needs a soft penalty the paper never mentions. The demo's default.
    pub const PAPER44: Formulation = Formulation {
        horizon: 4,
        terminal: TerminalWeight::Zero,
        r_scale: 0.1,
        cycle_equality: false,
        state_steps: StateSteps::OneToN,
        e: 0.0,
        soft: false,
    };
}

/// Horizons of the grid.
pub const GRID_HORIZONS: [usize; 4] = [2, 3, 4, 5];
/// Scales of R = 0.01 I in the grid.
pub const GRID_R_SCALES: [f64; 3] = [0.1, 1.0, 10.0];
/// The affine terms of the prediction in the grid: as printed, and the demand.
pub const GRID_E: [f64; 2] = [0.0, TRAFFIC2D_ARRIVALS];

/// The documented grid (module docs), in a fixed order: horizon slowest,
/// then P, R scale, cycle row, state steps, e, hard before soft.
pub fn grid() -> Vec<Formulation> {
    let mut out = Vec::new();
    for horizon in GRID_HORIZONS {
        for terminal in TerminalWeight::ALL {
            for r_scale in GRID_R_SCALES {
                for cycle_equality in [false, true] {
                    for state_steps in StateSteps::ALL {
                        for e in GRID_E {
                            for soft in [false, true] {
                                out.push(Formulation {
                                    horizon,
                                    terminal,
                                    r_scale,
                                    cycle_equality,
                                    state_steps,
                                    e,
                                    soft,
                                });
                            }
                        }
                    }
                }
            }
        }
    }
    out
}

impl Formulation {
    /// The MPC spec of this reading: the paper's example
    /// ([`traffic2d`]) with the grid's choices applied.
    pub fn spec(&self) -> Result<MpcSpec, ProblemError> {
        if self.horizon == 0 {
            return Err(ProblemError::invalid("horizon", "must be at least 1"));
        }
        if !(self.r_scale.is_finite() && self.r_scale > 0.0) {
            return Err(ProblemError::invalid(
                "r_scale",
                "must be a positive number",
            ));
        }
        if !self.e.is_finite() {
            return Err(ProblemError::invalid("e", "must be finite"));
        }
        let mut spec = traffic2d(self.horizon, Traffic2dVariant::Base, self.soft);
        spec.name = format!("traffic2d-formulation {self}");
        spec.system.e = Some(vec![self.e; 2]);
        for row in spec.cost.r.iter_mut() {
            for v in row.iter_mut() {
                *v *= self.r_scale;
            }
        }
        let q = spec.cost.q.clone();
        let p = match self.terminal {
            TerminalWeight::Zero => vec![vec![0.0; 2]; 2],
            TerminalWeight::Q => q,
            TerminalWeight::TenQ => q
                .iter()
                .map(|row| row.iter().map(|v| 10.0 * v).collect())
                .collect(),
            TerminalWeight::Dare => {
                let model = spec.validate()?;
                let p = dare(&model.a, &model.b, &model.q, &model.r)?;
                rows_of(&p)
            }
        };
        spec.cost.p = Some(p);
        for row in spec.inputs.rows.iter_mut() {
            row.equality = self.cycle_equality;
        }
        spec.states.steps = Some(match self.state_steps {
            StateSteps::OneToN => (1..=self.horizon).collect(),
            StateSteps::ZeroToNMinus1 => (0..self.horizon).collect(),
        });
        spec.states.soft = self.soft.then_some(TRAFFIC2D_SOFT);
        Ok(spec)
    }
}

fn rows_of(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    m.row_iter().map(|r| r.iter().copied().collect()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mpc::condense;

    #[test]
    fn grid_is_the_documented_product_and_every_spec_condenses() {
        let grid = grid();
        assert_eq!(grid.len(), 4 * 4 * 3 * 2 * 2 * 2 * 2);
        for f in grid.iter().filter(|f| f.horizon == 2) {
            let qp = condense(&f.spec().unwrap()).unwrap_or_else(|e| panic!("{f}: {e}"));
            let n_u = 2 * f.horizon;
            let slacks = if f.soft { 4 * f.horizon } else { 0 };
            assert_eq!(qp.n(), n_u + slacks, "{f}");
        }
    }

    #[test]
    fn paper44_is_a_reading_of_the_grid() {
        assert!(grid().contains(&Formulation::PAPER44));
        let qp = condense(&Formulation::PAPER44.spec().unwrap()).unwrap();
        assert_eq!(qp.n(), 8);
    }

    #[test]
    fn base_reading_is_the_shared_traffic2d_convention() {
        // P = Q, R as printed, inequality, x(1..N), e = 38, hard: the base
        // example of `empc example traffic2d`.
        let f = Formulation {
            horizon: 3,
            terminal: TerminalWeight::Q,
            r_scale: 1.0,
            cycle_equality: false,
            state_steps: StateSteps::OneToN,
            e: TRAFFIC2D_ARRIVALS,
            soft: false,
        };
        let mine = condense(&f.spec().unwrap()).unwrap();
        let base = condense(&traffic2d(3, Traffic2dVariant::Base, false)).unwrap();
        assert_eq!(mine.h(), base.h());
        assert_eq!(mine.g(), base.g());
        assert_eq!(mine.w(), base.w());
        assert_eq!(mine.s_theta(), base.s_theta());
        let bad = Formulation { r_scale: 0.0, ..f };
        assert!(
            matches!(bad.spec(), Err(ProblemError::Invalid { field, .. }) if field == "r_scale")
        );
    }
}
