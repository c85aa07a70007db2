//! Built-in MPC examples: the paper's two-dimensional traffic system.
//!
//! Zou, Lu and Li, Section 2.3, eq. 16-20: two one-phase junctions, queues
//! `x(k+1) = x(k) - 0.48 u(k) + [38; 38]` (T_c = 60 s), green times
//! `5 <= u <= 55`, `u1 + u2 <= 60`, queues `0 <= x1 <= 140`, `0 <= x2 <= 110`,
//! `Q = diag(1/140, 1/110)`, `R = 0.01 I`. As printed the example is
//! oversaturated: at most `0.48 * 60 = 28.8` vehicles leave per cycle while
//! `2 * 38 = 76` arrive, so with hard state constraints the set of initial
//! queues with a feasible QP shrinks with N and is empty beyond N = 5. The
//! soft variant (exact penalty) keeps every QP feasible.
//!
//! The variants reproduce the shared problem files `traffic2d-*`:
//! `base` (P = Q, state rows on x(1..N)), `x0toN` (state rows on x(0..N)),
//! `P0` (no terminal weight), `eqcycle` (`u1 + u2 = 60` as an equality).

use std::fmt;
use std::str::FromStr;

use crate::mpc::{
    Constraints, Cost, LinearRow, MpcSpec, Names, ParameterBox, SoftPenalty, StateConstraints,
    System,
};

/// Which of the shared `traffic2d` conventions to build.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Traffic2dVariant {
    /// P = Q, state constraints on x(1..N).
    #[default]
    Base,
    /// P = Q, state constraints on x(0..N) (the x(0) rows constrain theta only).
    X0ToN,
    /// P = 0.
    P0,
    /// `u1 + u2 = 60` as an equality.
    EqCycle,
}

impl Traffic2dVariant {
    /// Every variant, for listings.
    pub const ALL: [Self; 4] = [Self::Base, Self::X0ToN, Self::P0, Self::EqCycle];

    /// The name used in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::Base => "base",
            Self::X0ToN => "x0toN",
            Self::P0 => "P0",
            Self::EqCycle => "eqcycle",
        }
    }
}

impl fmt::Display for Traffic2dVariant {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Traffic2dVariant {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|v| v.name().eq_ignore_ascii_case(s))
            .ok_or_else(|| {
                format!("unknown traffic2d variant `{s}` (expected base, x0toN, P0 or eqcycle)")
            })
    }
}

/// Arrivals per cycle on each link of the 2D example.
pub const TRAFFIC2D_ARRIVALS: f64 = 38.0;
/// Vehicles discharged per second of green.
pub const TRAFFIC2D_DISCHARGE: f64 = 0.48;
/// Cycle length (s): the bound of `u1 + u2`.
pub const TRAFFIC2D_CYCLE: f64 = 60.0;

/// Exact-penalty weights of the soft variant. The linear weight must exceed
/// the multipliers of the hard problem for the soft optimum to equal the hard
/// one wherever the hard QP is feasible; sampled hard multipliers stay below 2
/// (tests/mpc_condense.rs measures them), so 10 leaves a margin. The quadratic
/// weight only keeps H positive definite.
pub const TRAFFIC2D_SOFT: SoftPenalty = SoftPenalty {
    linear: 10.0,
    quadratic: 0.01,
};

/// The paper's 2D example with horizon N; `soft` makes the state rows soft.
pub fn traffic2d(horizon: usize, variant: Traffic2dVariant, soft: bool) -> MpcSpec {
    let eye = vec![vec![1.0, 0.0], vec![0.0, 1.0]];
    let b = -TRAFFIC2D_DISCHARGE;
    let q = vec![vec![1.0 / 140.0, 0.0], vec![0.0, 1.0 / 110.0]];
    let name = match (variant, soft) {
        (Traffic2dVariant::Base, false) => format!("traffic2d-N{horizon}"),
        (v, false) => format!("traffic2d-{v}-N{horizon}"),
        (Traffic2dVariant::Base, true) => format!("traffic2d-soft-N{horizon}"),
        (v, true) => format!("traffic2d-{v}-soft-N{horizon}"),
    };
    MpcSpec {
        name,
        horizon,
        system: System {
            a: eye,
            b: vec![vec![b, 0.0], vec![0.0, b]],
            e: Some(vec![TRAFFIC2D_ARRIVALS, TRAFFIC2D_ARRIVALS]),
        },
        cost: Cost {
            q: q.clone(),
            r: vec![vec![0.01, 0.0], vec![0.0, 0.01]],
            p: Some(match variant {
                Traffic2dVariant::P0 => vec![vec![0.0, 0.0], vec![0.0, 0.0]],
                _ => q,
            }),
            x_ref: None,
            u_ref: None,
        },
        inputs: Constraints {
            lower: Some(vec![5.0, 5.0]),
            upper: Some(vec![55.0, 55.0]),
            rows: vec![LinearRow {
                coefficients: vec![1.0, 1.0],
                bound: TRAFFIC2D_CYCLE,
                equality: variant == Traffic2dVariant::EqCycle,
            }],
        },
        states: StateConstraints {
            lower: Some(vec![0.0, 0.0]),
            upper: Some(vec![140.0, 110.0]),
            rows: Vec::new(),
            steps: match variant {
                Traffic2dVariant::X0ToN => Some((0..=horizon).collect()),
                _ => None,
            },
            soft: soft.then_some(TRAFFIC2D_SOFT),
        },
        parameters: ParameterBox {
            lower: vec![0.0, 0.0],
            upper: vec![140.0, 110.0],
        },
        names: Some(Names {
            states: vec!["queue 1 (N-S)".into(), "queue 2 (W-E)".into()],
            state_units: vec!["veh".into(), "veh".into()],
            inputs: vec!["green 1".into(), "green 2".into()],
            input_units: vec!["s".into(), "s".into()],
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mpc::condense;

    #[test]
    fn variants_parse_and_print() {
        for v in Traffic2dVariant::ALL {
            assert_eq!(v.name().parse::<Traffic2dVariant>().unwrap(), v);
        }
        assert!("nope".parse::<Traffic2dVariant>().is_err());
    }

    #[test]
    fn soft_variant_has_one_slack_per_state_row() {
        let hard = condense(&traffic2d(2, Traffic2dVariant::Base, false)).unwrap();
        let soft = condense(&traffic2d(2, Traffic2dVariant::Base, true)).unwrap();
        assert_eq!(soft.n(), hard.n() + 8);
        assert_eq!(soft.m(), hard.m() + 8);
    }
}
