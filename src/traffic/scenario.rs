//! Demand scenarios of the paper's Section 4.2: a constant source inflow of
//! 1200 veh/h, or an inflow drawn per cycle uniformly from 200-2400 veh/h;
//! 100 cycles (the paper's 6000 s horizon); fixed, selectable seeds.

use std::fmt;
use std::str::FromStr;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::plant::PlantOptions;

/// Which demand profile.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ScenarioKind {
    Constant,
    Random,
}

impl fmt::Display for ScenarioKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Constant => "constant",
            Self::Random => "random",
        })
    }
}

impl FromStr for ScenarioKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "constant" => Ok(Self::Constant),
            "random" => Ok(Self::Random),
            other => Err(format!(
                "unknown scenario `{other}` (expected constant or random)"
            )),
        }
    }
}

/// Constant scenario inflow (veh/h).
pub const CONSTANT_DEMAND: f64 = 1200.0;
/// Range of the random scenario's per-cycle inflow (veh/h).
pub const RANDOM_DEMAND: (f64, f64) = (200.0, 2400.0);
/// The paper's number of cycles.
pub const PAPER_CYCLES: usize = 100;

/// A demand profile: the source inflow (veh/h) of every cycle, and the seed
/// of the plant's randomness (arrivals and turning).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Scenario {
    pub kind: ScenarioKind,
    pub seed: u64,
    pub demand: Vec<f64>,
    /// How the plant realizes the demand and the links (Poisson arrivals,
    /// random turns and instantaneous travel by default).
    pub plant: PlantOptions,
}

impl Scenario {
    /// `cycles` cycles of the scenario; the random inflows come from their
    /// own stream of `seed`, independent of the plant's.
    pub fn new(kind: ScenarioKind, cycles: usize, seed: u64) -> Self {
        Self::with_constant_demand(kind, cycles, seed, CONSTANT_DEMAND)
    }

    /// As [`Scenario::new`], with `constant` veh/h in the constant scenario.
    pub fn with_constant_demand(
        kind: ScenarioKind,
        cycles: usize,
        seed: u64,
        constant: f64,
    ) -> Self {
        let demand = match kind {
            ScenarioKind::Constant => vec![constant; cycles],
            ScenarioKind::Random => {
                let mut rng = ChaCha8Rng::seed_from_u64(seed);
                rng.set_stream(1);
                (0..cycles)
                    .map(|_| rng.random_range(RANDOM_DEMAND.0..=RANDOM_DEMAND.1))
                    .collect()
            }
        };
        Self {
            kind,
            seed,
            demand,
            plant: PlantOptions::default(),
        }
    }

    /// The same demand on a plant with `options`.
    pub fn with_plant(mut self, options: PlantOptions) -> Self {
        self.plant = options;
        self
    }

    pub fn cycles(&self) -> usize {
        self.demand.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn random_demand_is_seeded_and_in_range() {
        let a = Scenario::new(ScenarioKind::Random, 50, 3);
        let b = Scenario::new(ScenarioKind::Random, 50, 3);
        let c = Scenario::new(ScenarioKind::Random, 50, 4);
        assert_eq!(a, b);
        assert_ne!(a.demand, c.demand);
        assert!(a
            .demand
            .iter()
            .all(|d| (RANDOM_DEMAND.0..=RANDOM_DEMAND.1).contains(d)));
        assert!(Scenario::new(ScenarioKind::Constant, 5, 0)
            .demand
            .iter()
            .all(|&d| d == CONSTANT_DEMAND));
        assert_eq!(
            "random".parse::<ScenarioKind>().unwrap(),
            ScenarioKind::Random
        );
        assert!("x".parse::<ScenarioKind>().is_err());
    }
}
