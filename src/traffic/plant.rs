//! A queue-level stochastic traffic plant: the stand-in for the paper's
//! Paramics microsimulation (Section 4.1), deliberately not the controller's
//! linear model.
//!
//! Time advances in steps of 0.1 s. Vehicles arrive at the source as a
//! Poisson process of the current cycle's demand and join an entry link by
//! the source shares (waiting at the source while it is full). Each vehicle
//! draws its movement (left / right / straight with the network's turning
//! rates) when it joins a link, which fixes its next link or its exit. A
//! link's queue discharges in FIFO order only while the phase serving it is
//! green, at the saturation flow (one vehicle per saturation headway
//! `1 / s`); a head vehicle whose next link is full waits (spillback blocks
//! the whole queue behind it). Travel along a link is instantaneous (point
//! queues, as in the store-and-forward model). Everything is seeded.
//!
//! Green times are realized at the plant's resolution: a phase is green in
//! the steps whose start lies in its window, so green times are effectively
//! rounded to 0.1 s (which also makes the run insensitive to solver noise far
//! below that resolution).

use std::collections::VecDeque;

use nalgebra::DVector;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::network::Network;

/// The plant's time step (s), the paper's Table 1.
pub const PLANT_STEP: f64 = 0.1;

/// Per-link state: the queued vehicles' next links (None: exit).
#[derive(Debug, Clone)]
struct LinkQueue {
    vehicles: VecDeque<Option<usize>>,
    /// Discharge progress of the head vehicle in vehicles (reaches 1 after one
    /// saturation headway of green).
    progress: f64,
}

/// Totals since the start.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PlantTotals {
    /// Vehicle-hours spent in links and in the source queue.
    pub time_spent_veh_h: f64,
    /// Vehicles that left the network.
    pub served: u64,
    /// Vehicles generated at the source.
    pub arrived: u64,
}

/// The plant.
#[derive(Debug, Clone)]
pub struct Plant {
    net: Network,
    rng: ChaCha8Rng,
    links: Vec<LinkQueue>,
    /// Vehicles waiting at the source for a full entry link: their entry link.
    source_queue: VecDeque<usize>,
    /// Step counter within the current cycle and overall.
    step_in_cycle: usize,
    steps_per_cycle: usize,
    /// Time to the next source arrival (s).
    next_arrival: f64,
    /// Source demand of the current cycle (veh/s).
    rate: f64,
    /// Green windows of the current cycle, per input, in steps.
    windows: Vec<(usize, usize)>,
    totals: PlantTotals,
}

impl Plant {
    /// An empty network; the seed drives arrivals and turning.
    pub fn new(net: &Network, seed: u64) -> Self {
        let steps_per_cycle = (net.spec.cycle / PLANT_STEP).round() as usize;
        Self {
            net: net.clone(),
            rng: ChaCha8Rng::seed_from_u64(seed),
            links: vec![
                LinkQueue {
                    vehicles: VecDeque::new(),
                    progress: 0.0,
                };
                net.n_links()
            ],
            source_queue: VecDeque::new(),
            step_in_cycle: 0,
            steps_per_cycle,
            next_arrival: f64::INFINITY,
            rate: 0.0,
            windows: vec![(0, 0); net.n_inputs],
            totals: PlantTotals::default(),
        }
    }

    /// Plant steps per cycle.
    pub fn steps_per_cycle(&self) -> usize {
        self.steps_per_cycle
    }

    /// Starts a cycle with green times `u` (s) and source demand `demand` (veh/h).
    pub fn start_cycle(&mut self, u: &DVector<f64>, demand: f64) {
        self.step_in_cycle = 0;
        self.windows = self
            .net
            .green_windows(u)
            .into_iter()
            .map(|(s, e)| {
                (
                    (s / PLANT_STEP).round() as usize,
                    (e / PLANT_STEP).round() as usize,
                )
            })
            .collect();
        let new_rate = demand / 3600.0;
        // Memorylessness: redraw the waiting time under the new rate.
        if new_rate != self.rate || !self.next_arrival.is_finite() {
            self.rate = new_rate;
            self.next_arrival = self.exponential();
        }
    }

    fn exponential(&mut self) -> f64 {
        if self.rate <= 0.0 {
            return f64::INFINITY;
        }
        let u: f64 = self.rng.random();
        -(1.0 - u).ln() / self.rate
    }

    fn draw_movement(&mut self, link: usize) -> Option<usize> {
        let fr = self.net.turning_fractions();
        let r: f64 = self.rng.random();
        let d = if r < fr[0] {
            0
        } else if r < fr[0] + fr[1] {
            1
        } else {
            2
        };
        self.net.next[link][d]
    }

    fn is_full(&self, link: usize) -> bool {
        self.links[link].vehicles.len() as f64 >= self.net.capacity[link]
    }

    fn pick_entry(&mut self) -> usize {
        let r: f64 = self.rng.random();
        let mut acc = 0.0;
        let shares = &self.net.source_share;
        let last = shares.iter().rposition(|&s| s > 0.0).unwrap_or(0);
        for (z, &s) in shares.iter().enumerate() {
            acc += s;
            if s > 0.0 && r < acc {
                return z;
            }
        }
        last
    }

    /// Advances one step of 0.1 s.
    pub fn step(&mut self) {
        // 1. Poisson arrivals during this step join the source queue.
        let mut t = 0.0;
        while self.next_arrival <= PLANT_STEP - t {
            t += self.next_arrival;
            let z = self.pick_entry();
            self.source_queue.push_back(z);
            self.totals.arrived += 1;
            self.next_arrival = self.exponential();
        }
        self.next_arrival -= PLANT_STEP - t;
        // 2. Source queue into entry links, in order, while they have room.
        while let Some(&z) = self.source_queue.front() {
            if self.is_full(z) {
                break;
            }
            self.source_queue.pop_front();
            let movement = self.draw_movement(z);
            self.links[z].vehicles.push_back(movement);
        }
        // 3. Discharge on green at the saturation flow; spillback blocks.
        let k = self.step_in_cycle;
        for z in 0..self.net.n_links() {
            let (start, end) = self.windows[self.net.link_input[z]];
            let green = k >= start && k < end;
            if !green || self.links[z].vehicles.is_empty() {
                self.links[z].progress = 0.0;
                continue;
            }
            let progress = self.links[z].progress + self.net.saturation[z] * PLANT_STEP;
            self.links[z].progress = progress;
            if progress < 1.0 {
                continue;
            }
            let next = self.links[z].vehicles[0];
            match next {
                // Blocked: the head waits ready to leave, keeping no extra credit.
                Some(w) if self.is_full(w) => self.links[z].progress = 1.0,
                Some(w) => {
                    self.links[z].vehicles.pop_front();
                    self.links[z].progress -= 1.0;
                    let movement = self.draw_movement(w);
                    self.links[w].vehicles.push_back(movement);
                }
                None => {
                    self.links[z].vehicles.pop_front();
                    self.links[z].progress -= 1.0;
                    self.totals.served += 1;
                }
            }
        }
        // 4. Time spent by every vehicle in the system during this step.
        let inside: usize =
            self.links.iter().map(|l| l.vehicles.len()).sum::<usize>() + self.source_queue.len();
        self.totals.time_spent_veh_h += inside as f64 * PLANT_STEP / 3600.0;
        self.step_in_cycle += 1;
    }

    /// Queues per link (vehicles): the measured state.
    pub fn queues(&self) -> DVector<f64> {
        DVector::from_iterator(
            self.links.len(),
            self.links.iter().map(|l| l.vehicles.len() as f64),
        )
    }

    /// Vehicles waiting at the source.
    pub fn source_queue(&self) -> usize {
        self.source_queue.len()
    }

    /// Seconds since the cycle started.
    pub fn elapsed_in_cycle(&self) -> f64 {
        self.step_in_cycle as f64 * PLANT_STEP
    }

    pub fn totals(&self) -> PlantTotals {
        self.totals
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(seed: u64, u: f64, demand: f64, cycles: usize) -> (Plant, Vec<DVector<f64>>) {
        let net = Network::toy();
        let mut plant = Plant::new(&net, seed);
        let mut states = Vec::new();
        for _ in 0..cycles {
            plant.start_cycle(&DVector::from_element(net.n_inputs, u), demand);
            for _ in 0..plant.steps_per_cycle() {
                plant.step();
            }
            states.push(plant.queues());
        }
        (plant, states)
    }

    #[test]
    fn seeded_runs_repeat_and_conserve_vehicles() {
        let (a, sa) = run(9, 25.0, 1200.0, 20);
        let (_, sb) = run(9, 25.0, 1200.0, 20);
        let (_, sc) = run(10, 25.0, 1200.0, 20);
        assert_eq!(sa, sb);
        assert_ne!(sa, sc);
        let t = a.totals();
        let inside: f64 = a.queues().sum() + a.source_queue() as f64;
        assert_eq!(t.arrived as f64, t.served as f64 + inside);
        // 20 cycles of 55 s at 1200 veh/h: 367 arrivals expected, Poisson sd ~ 19.
        assert!(
            (t.arrived as f64 - 366.7).abs() < 6.0 * 19.2,
            "{}",
            t.arrived
        );
    }

    #[test]
    fn queues_respect_capacity_and_red_blocks_discharge() {
        // 5 s of green cannot serve 2400 veh/h: queues hit capacity and spill back.
        let (plant, states) = run(1, 5.0, 2400.0, 30);
        let cap = Network::toy().capacity[0];
        assert!(states.iter().all(|x| x.iter().all(|&v| v <= cap)));
        assert!(plant.source_queue() > 0);
        // Zero green: nothing is ever served.
        let (plant, _) = run(2, 0.0, 1200.0, 3);
        assert_eq!(plant.totals().served, 0);
    }

    #[test]
    fn discharge_rate_is_the_saturation_flow() {
        let net = Network::toy();
        let mut plant = Plant::new(&net, 4);
        // Fill link 5 (C -> D, whose movements all exit) and give it 55 s of green.
        for _ in 0..60 {
            plant.links[4].vehicles.push_back(None);
        }
        let mut u = DVector::zeros(net.n_inputs);
        u[net.link_input[4]] = 55.0;
        plant.start_cycle(&u, 0.0);
        for _ in 0..plant.steps_per_cycle() {
            plant.step();
        }
        let served = plant.totals().served as f64;
        let expected = 55.0 * net.saturation[4];
        assert!((served - expected).abs() <= 1.0, "{served} vs {expected}");
    }
}
