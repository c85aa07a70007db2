//! A queue-level stochastic traffic plant: the stand-in for the paper's
//! Paramics microsimulation (Section 4.1), deliberately not the controller's
//! linear model.
//!
//! Time advances in steps of 0.1 s. Vehicles arrive at the source as a
//! Poisson process of the current cycle's demand and join an entry link by
//! the source shares (waiting at the source while it is full). Each vehicle
//! draws its movement (left / right / straight with the network's turning
//! rates) when it joins a link, which fixes its next link or its exit.
//!
//! With [`Arrivals::Deterministic`] (the paper's constant scenario read
//! literally) nothing is random: vehicles arrive at evenly spaced times at
//! the demand rate (an arrival whenever the accumulated `rate * t` passes a
//! whole number, so that the count after t seconds is `floor(rate * t)`),
//! and the entry link and every movement are assigned by accumulated shares:
//! each option's credit grows by its share per vehicle and the vehicle takes
//! the option with the largest credit, which then pays 1 (the smooth
//! weighted round robin; with shares 0.3 / 0.3 / 0.4 every 10 vehicles of a
//! link turn 3 left, 3 right, 4 straight, evenly interleaved). The seed is
//! then irrelevant.
//!
//! A
//! link's queue discharges in FIFO order only while the phase serving it is
//! green, at the saturation flow (one vehicle per saturation headway
//! `1 / s`); a head vehicle whose next link is full waits (spillback blocks
//! the whole queue behind it). Travel along a link is instantaneous (point
//! queues, as in the store-and-forward model) by default; with
//! [`Travel::FreeFlow`] a vehicle entering a link runs its length at the
//! free-flow speed (`Network::travel_time`, 18 s for the default 250 m at
//! 50 km/h) before it joins the link's queue; running vehicles count
//! towards the link's content (its measured state and its capacity) but
//! cannot discharge. Everything is seeded.
//!
//! Green times are realized at the plant's resolution: a phase is green in
//! the steps whose start lies in its window, so green times are effectively
//! rounded to 0.1 s (which also makes the run insensitive to solver noise far
//! below that resolution).

use std::collections::VecDeque;
use std::fmt;
use std::str::FromStr;

use nalgebra::DVector;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use super::network::Network;

/// How vehicles arrive at the source and choose their movements.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Arrivals {
    /// A Poisson process of the demand rate, random entry links and turns.
    #[default]
    Poisson,
    /// Evenly spaced arrivals, entry links and turns by accumulated shares.
    Deterministic,
}

/// How vehicles travel along a link before they queue.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Travel {
    /// Point queues: a vehicle joins the queue on entering the link.
    #[default]
    Instant,
    /// Length / free-flow speed of running before joining the queue.
    FreeFlow,
}

/// The plant's options (the defaults are the study's plant).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct PlantOptions {
    pub arrivals: Arrivals,
    pub travel: Travel,
}

impl fmt::Display for Arrivals {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Poisson => "poisson",
            Self::Deterministic => "deterministic",
        })
    }
}

impl FromStr for Arrivals {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "poisson" => Ok(Self::Poisson),
            "deterministic" => Ok(Self::Deterministic),
            other => Err(format!(
                "unknown arrivals `{other}` (expected poisson or deterministic)"
            )),
        }
    }
}

impl fmt::Display for Travel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Instant => "instant",
            Self::FreeFlow => "free-flow",
        })
    }
}

impl FromStr for Travel {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "instant" => Ok(Self::Instant),
            "free-flow" => Ok(Self::FreeFlow),
            other => Err(format!(
                "unknown travel `{other}` (expected instant or free-flow)"
            )),
        }
    }
}

/// The plant's time step (s), the paper's Table 1.
pub const PLANT_STEP: f64 = 0.1;

/// Per-link state: the queued vehicles' next links (None: exit).
#[derive(Debug, Clone)]
struct LinkQueue {
    vehicles: VecDeque<Option<usize>>,
    /// Vehicles still running along the link: the step at which each joins
    /// the queue, and its next link.
    running: VecDeque<(u64, Option<usize>)>,
    /// Accumulated shares of the movements (deterministic turns).
    turn_credit: [f64; 3],
    /// Vehicles that left the link so far.
    departed: u64,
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
    options: PlantOptions,
    /// Steps since the start.
    clock: u64,
    /// Per link: free-flow travel time in steps (0 with instant travel).
    travel_steps: Vec<u64>,
    /// Deterministic arrivals: the accumulated `rate * t` not yet arrived,
    /// and the accumulated shares of the entry links.
    arrival_credit: f64,
    entry_credit: Vec<f64>,
}

impl Plant {
    /// An empty network; the seed drives arrivals and turning.
    pub fn new(net: &Network, seed: u64) -> Self {
        Self::with_options(net, seed, PlantOptions::default())
    }

    /// An empty network with the given arrivals and travel.
    pub fn with_options(net: &Network, seed: u64, options: PlantOptions) -> Self {
        let steps_per_cycle = (net.spec.cycle / PLANT_STEP).round() as usize;
        let travel_steps = net
            .travel_time
            .iter()
            .map(|&t| match options.travel {
                Travel::Instant => 0,
                Travel::FreeFlow => (t / PLANT_STEP).round() as u64,
            })
            .collect();
        Self {
            net: net.clone(),
            rng: ChaCha8Rng::seed_from_u64(seed),
            links: vec![
                LinkQueue {
                    vehicles: VecDeque::new(),
                    running: VecDeque::new(),
                    turn_credit: [0.0; 3],
                    departed: 0,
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
            options,
            clock: 0,
            travel_steps,
            arrival_credit: 0.0,
            entry_credit: vec![0.0; net.n_links()],
        }
    }

    /// The plant's options.
    pub fn options(&self) -> PlantOptions {
        self.options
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
        if self.options.arrivals == Arrivals::Deterministic {
            self.rate = new_rate;
            return;
        }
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

    /// The option of largest credit after adding `shares` to `credit`; it pays 1.
    fn by_credit(credit: &mut [f64], shares: &[f64]) -> usize {
        for (c, s) in credit.iter_mut().zip(shares) {
            *c += s;
        }
        let mut best = 0;
        for (i, (&c, &s)) in credit.iter().zip(shares).enumerate() {
            if s > 0.0 && (shares[best] <= 0.0 || c > credit[best]) {
                best = i;
            }
        }
        credit[best] -= 1.0;
        best
    }

    fn draw_movement(&mut self, link: usize) -> Option<usize> {
        let fr = self.net.turning_fractions();
        if self.options.arrivals == Arrivals::Deterministic {
            let d = Self::by_credit(&mut self.links[link].turn_credit, &fr);
            return self.net.next[link][d];
        }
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

    /// Vehicles on a link: queued and running.
    fn content(&self, link: usize) -> usize {
        self.links[link].vehicles.len() + self.links[link].running.len()
    }

    fn is_full(&self, link: usize) -> bool {
        self.content(link) as f64 >= self.net.capacity[link]
    }

    /// A vehicle enters `link`: it queues at once, or after the travel time.
    fn enter(&mut self, link: usize) {
        let movement = self.draw_movement(link);
        let steps = self.travel_steps[link];
        if steps == 0 {
            self.links[link].vehicles.push_back(movement);
        } else {
            self.links[link]
                .running
                .push_back((self.clock + steps, movement));
        }
    }

    fn pick_entry(&mut self) -> usize {
        if self.options.arrivals == Arrivals::Deterministic {
            let shares = self.net.source_share.clone();
            return Self::by_credit(&mut self.entry_credit, &shares);
        }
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
        // 0. Running vehicles that reached the queue join it.
        for link in &mut self.links {
            while let Some(&(ready, movement)) = link.running.front() {
                if ready > self.clock {
                    break;
                }
                link.running.pop_front();
                link.vehicles.push_back(movement);
            }
        }
        // 1. Arrivals during this step join the source queue.
        match self.options.arrivals {
            Arrivals::Poisson => {
                let mut t = 0.0;
                while self.next_arrival <= PLANT_STEP - t {
                    t += self.next_arrival;
                    let z = self.pick_entry();
                    self.source_queue.push_back(z);
                    self.totals.arrived += 1;
                    self.next_arrival = self.exponential();
                }
                self.next_arrival -= PLANT_STEP - t;
            }
            Arrivals::Deterministic => {
                self.arrival_credit += self.rate * PLANT_STEP;
                // The tolerance keeps rate * t from losing a vehicle to rounding.
                while self.arrival_credit >= 1.0 - 1e-9 {
                    self.arrival_credit -= 1.0;
                    let z = self.pick_entry();
                    self.source_queue.push_back(z);
                    self.totals.arrived += 1;
                }
            }
        }
        // 2. Source queue into entry links, in order, while they have room.
        while let Some(&z) = self.source_queue.front() {
            if self.is_full(z) {
                break;
            }
            self.source_queue.pop_front();
            self.enter(z);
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
                    self.links[z].departed += 1;
                    self.enter(w);
                }
                None => {
                    self.links[z].vehicles.pop_front();
                    self.links[z].progress -= 1.0;
                    self.links[z].departed += 1;
                    self.totals.served += 1;
                }
            }
        }
        // 4. Time spent by every vehicle in the system during this step.
        let inside: usize = (0..self.links.len())
            .map(|z| self.content(z))
            .sum::<usize>()
            + self.source_queue.len();
        self.totals.time_spent_veh_h += inside as f64 * PLANT_STEP / 3600.0;
        self.step_in_cycle += 1;
        self.clock += 1;
    }

    /// Vehicles per link, queued and running (the store-and-forward model's
    /// x_z): the measured state.
    pub fn queues(&self) -> DVector<f64> {
        DVector::from_iterator(
            self.links.len(),
            (0..self.links.len()).map(|z| self.content(z) as f64),
        )
    }

    /// Vehicles that left each link so far.
    pub fn departures(&self) -> Vec<u64> {
        self.links.iter().map(|l| l.departed).collect()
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

    fn run_with(options: PlantOptions, seed: u64, u: f64, demand: f64, cycles: usize) -> Plant {
        let net = Network::toy();
        let mut plant = Plant::with_options(&net, seed, options);
        for _ in 0..cycles {
            plant.start_cycle(&DVector::from_element(net.n_inputs, u), demand);
            for _ in 0..plant.steps_per_cycle() {
                plant.step();
            }
        }
        plant
    }

    #[test]
    fn deterministic_arrivals_follow_the_rate_and_ignore_the_seed() {
        let options = PlantOptions {
            arrivals: Arrivals::Deterministic,
            travel: Travel::Instant,
        };
        for (demand, cycles) in [(1200.0, 20), (437.0, 7), (2400.0, 3)] {
            let plant = run_with(options, 1, 25.0, demand, cycles);
            let expected = demand / 3600.0 * 55.0 * cycles as f64;
            let arrived = plant.totals().arrived as f64;
            assert!(
                (arrived - expected).abs() <= 1.0,
                "{demand} veh/h: {arrived} arrivals against {expected}"
            );
            let t = plant.totals();
            let inside = plant.queues().sum() + plant.source_queue() as f64;
            assert_eq!(t.arrived as f64, t.served as f64 + inside);
        }
        let a = run_with(options, 1, 25.0, 1200.0, 10);
        let b = run_with(options, 99, 25.0, 1200.0, 10);
        assert_eq!(a.queues(), b.queues());
        assert_eq!(a.totals(), b.totals());
    }

    #[test]
    fn accumulated_shares_interleave_exactly() {
        let shares = [0.3, 0.3, 0.4];
        let mut credit = [0.0; 3];
        let mut counts = [0; 3];
        let mut picks = Vec::new();
        for _ in 0..100 {
            let d = Plant::by_credit(&mut credit, &shares);
            counts[d] += 1;
            picks.push(d);
        }
        assert_eq!(counts, [30, 30, 40]);
        // Every prefix stays within one vehicle of its share.
        let mut seen = [0usize; 3];
        for (k, &d) in picks.iter().enumerate() {
            seen[d] += 1;
            for i in 0..3 {
                assert!((seen[i] as f64 - shares[i] * (k + 1) as f64).abs() < 1.0 + 1e-9);
            }
        }
        // A zero share is never picked.
        let mut credit = [0.0; 2];
        assert!((0..10).all(|_| Plant::by_credit(&mut credit, &[0.0, 1.0]) == 1));
    }

    #[test]
    fn free_flow_travel_delays_the_first_departure() {
        let net = Network::toy();
        let first_departure = |travel: Travel| {
            let mut plant = Plant::with_options(
                &net,
                3,
                PlantOptions {
                    arrivals: Arrivals::Deterministic,
                    travel,
                },
            );
            let mut u = DVector::zeros(net.n_inputs);
            u[net.link_input[0]] = 55.0;
            plant.start_cycle(&u, 1800.0);
            for k in 1..=plant.steps_per_cycle() {
                plant.step();
                if plant.departures()[0] > 0 {
                    return Some(k);
                }
            }
            None
        };
        let instant = first_departure(Travel::Instant).expect("a departure without travel time");
        let free = first_departure(Travel::FreeFlow).expect("a departure within the cycle");
        let travel_steps = (net.travel_time[0] / PLANT_STEP).round() as usize;
        assert!((net.travel_time[0] - 18.0).abs() < 1e-9, "250 m at 50 km/h");
        assert_eq!(free - instant, travel_steps, "{free} vs {instant}");
        // Running vehicles are on the link: they are measured and count towards capacity.
        let mut plant = Plant::with_options(
            &net,
            3,
            PlantOptions {
                arrivals: Arrivals::Deterministic,
                travel: Travel::FreeFlow,
            },
        );
        plant.start_cycle(&DVector::zeros(net.n_inputs), 3600.0);
        for _ in 0..100 {
            plant.step();
        }
        assert_eq!(plant.queues().sum(), 10.0);
        assert!(plant.links.iter().all(|l| l.vehicles.is_empty()));
    }
}
