//! Urban traffic networks and their store-and-forward model.
//!
//! Zou, Lu and Li, Section 2.1, eq. 1-5 (after Aboudolas et al.): one state
//! per link, its queue x_z (vehicles); one input per phase, its green time
//! u_{j,i} (seconds) at junction j; one step per signal cycle C. With the
//! saturation flow s_z (veh/s), the green time G_z of the phase serving z at
//! its downstream junction, turning rates tau_{w,z} and the demand d_z
//! entering z from the source,
//!
//! ```text
//! x_z(k+1) = x_z(k) + sum_w tau_{w,z} s_w G_w(k) - s_z G_z(k) + C d_z
//! ```
//!
//! i.e. `x+ = A x + B u + e` with A = I. The MPC adds `g_min <= u <= g_max`,
//! `sum_i u_{j,i} + L_j <= C` per junction (`=` with `cycle_row =
//! "equality"`; [`ControlVariant`] names the formulations), `0 <= x <=
//! capacity` (soft by
//! default, so that every QP is feasible in oversaturated cycles),
//! `Q = diag(1/capacity)`, `R = 0.01 I` (the paper's Section 2.2).
//!
//! Turning: a vehicle arriving at junction j with heading h goes straight
//! (keeps h), left or right (h rotated); the outgoing link of j whose
//! departure heading matches is its next link, and where none matches the
//! vehicle leaves the network (to the sink). The network file format is
//! documented in `data/toy-network.toml`.

use std::collections::HashMap;
use std::path::Path;

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::error::ProblemError;
use crate::mpc::{
    Constraints, Cost, LinearRow, MpcSpec, Names, ParameterBox, SoftPenalty, StateConstraints,
    System,
};

/// A compass heading of a link end.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Heading {
    N,
    E,
    S,
    W,
}

impl Heading {
    /// The heading after a left turn.
    pub fn left(self) -> Self {
        match self {
            Self::N => Self::W,
            Self::W => Self::S,
            Self::S => Self::E,
            Self::E => Self::N,
        }
    }

    /// The heading after a right turn.
    pub fn right(self) -> Self {
        self.left().left().left()
    }
}

/// Turning fractions (sum 1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Turning {
    pub left: f64,
    pub right: f64,
    pub straight: f64,
}

/// One link as written in the file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkSpec {
    pub name: String,
    /// The source or a junction.
    pub from: String,
    /// A junction.
    pub to: String,
    /// Heading on arrival at `to`.
    pub heading: Heading,
    /// Heading on leaving `from`; `heading` when absent.
    #[serde(default)]
    pub departs: Option<Heading>,
    /// Vehicles; the network default when absent.
    #[serde(default)]
    pub capacity: Option<f64>,
    /// veh/h; the network default when absent.
    #[serde(default)]
    pub saturation_flow: Option<f64>,
    /// Metres; the network default when absent (plant travel times only).
    #[serde(default)]
    pub length: Option<f64>,
}

/// A signalized junction: its phases in signal order, each a list of the
/// incoming links it gives green.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JunctionSpec {
    pub name: String,
    /// Drawing position.
    pub x: f64,
    pub y: f64,
    /// All-red time per cycle (s).
    #[serde(default)]
    pub lost_time: f64,
    pub phases: Vec<Vec<String>>,
}

/// A share of the source's demand entering one link.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SourceLink {
    pub link: String,
    pub share: f64,
}

/// The source node.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SourceSpec {
    pub name: String,
    pub x: f64,
    pub y: f64,
    pub links: Vec<SourceLink>,
}

/// The sink node (where exits lead; drawing only).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SinkSpec {
    pub name: String,
    pub x: f64,
    pub y: f64,
}

/// State constraints of the controller's MPC.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum StateMode {
    Soft,
    Hard,
}

/// The junction rows `sum_i u_{j,i} + L_j <= C` of the MPC, or `= C`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CycleRow {
    /// `<=`, as the paper prints it: a junction may leave green unused.
    #[default]
    Inequality,
    /// `=`: every junction uses its whole cycle (fixed cycle time, as in TUC).
    Equality,
}

/// What the input weight R penalises.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum InputReference {
    /// `u' R u`, as the paper prints it: green itself costs.
    #[default]
    Zero,
    /// `(u - u_fixed)' R (u - u_fixed)`, with u_fixed the fixed-time plan
    /// (each junction's cycle minus lost time split evenly): departures from
    /// the nominal plan cost, as in TUC (Diakaki et al. 2002).
    FixedTime,
}

/// A named controller formulation (`empc traffic --controller`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ControlVariant {
    /// The paper's eq. 12 as printed: cycle row `<=`, `u' R u`.
    #[default]
    Paper,
    /// TUC-style: the cycle row as an equality and R on the departure from
    /// the fixed-time plan. Every junction runs its fixed cycle and the MPC
    /// only moves green between phases, which is what a traffic engineer
    /// configures in practice.
    Tuc,
}

impl ControlVariant {
    pub const ALL: [Self; 2] = [Self::Paper, Self::Tuc];

    /// The command-line name.
    pub fn key(self) -> &'static str {
        match self {
            Self::Paper => "paper",
            Self::Tuc => "tuc",
        }
    }

    /// The formulation's cycle row and input reference.
    pub fn formulation(self) -> (CycleRow, InputReference) {
        match self {
            Self::Paper => (CycleRow::Inequality, InputReference::Zero),
            Self::Tuc => (CycleRow::Equality, InputReference::FixedTime),
        }
    }
}

impl std::fmt::Display for ControlVariant {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.key())
    }
}

impl std::str::FromStr for ControlVariant {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|v| v.key() == s)
            .ok_or_else(|| format!("unknown controller `{s}` (expected paper or tuc)"))
    }
}

/// Default link length (m) when the network file gives none.
pub const DEFAULT_LINK_LENGTH: f64 = 250.0;
/// Default free-flow speed (km/h) when the network file gives none.
pub const DEFAULT_FREE_FLOW_SPEED: f64 = 50.0;

/// The network file (`network-v1`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NetworkSpec {
    pub format: String,
    pub name: String,
    /// Cycle time C (s).
    pub cycle: f64,
    /// Prediction horizon N (cycles).
    pub horizon: usize,
    pub g_min: f64,
    pub g_max: f64,
    /// Default saturation flow (veh/h).
    pub saturation_flow: f64,
    /// Default link capacity (vehicles).
    pub capacity: f64,
    pub turning: Turning,
    /// Input weight: R = r I.
    pub r: f64,
    /// Demand (veh/h) assumed by the controller's model (e = C d).
    pub model_demand: f64,
    pub state_constraints: StateMode,
    /// Exact-penalty weights of the soft state constraints.
    pub soft: SoftPenalty,
    /// The junction rows: `inequality` (default, as printed) or `equality`.
    #[serde(default)]
    pub cycle_row: CycleRow,
    /// What R penalises: `zero` (default, `u' R u`) or `fixed-time`.
    #[serde(default)]
    pub input_reference: InputReference,
    /// The queue every predicted link queue is steered to (veh; the state
    /// reference of the cost, 0 by default). A negative target makes the
    /// state cost increase with the queue over [target, capacity], so that a
    /// predicted negative queue is rewarded rather than penalised.
    #[serde(default)]
    pub queue_target: f64,
    /// Default link length (m) and free-flow speed (km/h), used by the plant
    /// when travel times are on ([`DEFAULT_LINK_LENGTH`],
    /// [`DEFAULT_FREE_FLOW_SPEED`] when absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub length: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub free_flow_speed: Option<f64>,
    pub source: SourceSpec,
    pub sink: SinkSpec,
    pub junctions: Vec<JunctionSpec>,
    pub links: Vec<LinkSpec>,
}

/// The format tag of network files.
pub const NETWORK_FORMAT: &str = "network-v1";

/// A validated network with resolved indices.
#[derive(Debug, Clone, PartialEq)]
pub struct Network {
    pub spec: NetworkSpec,
    /// Per link: downstream junction, phase index there, input index.
    pub link_junction: Vec<usize>,
    pub link_phase: Vec<usize>,
    pub link_input: Vec<usize>,
    /// Per link: capacity (veh) and saturation flow (veh/s).
    pub capacity: Vec<f64>,
    pub saturation: Vec<f64>,
    /// Per link: free-flow travel time (s), length / free-flow speed.
    pub travel_time: Vec<f64>,
    /// Per link: next link for [left, right, straight] (None: leaves the network).
    pub next: Vec<[Option<usize>; 3]>,
    /// Per link: share of the source demand.
    pub source_share: Vec<f64>,
    /// Per junction: the input index of its first phase.
    pub junction_first_input: Vec<usize>,
    /// Number of inputs (phases over all junctions).
    pub n_inputs: usize,
}

fn bad(field: impl Into<String>, reason: impl Into<String>) -> ProblemError {
    ProblemError::Invalid {
        field: field.into(),
        reason: reason.into(),
    }
}

impl Network {
    /// Reads and validates a TOML network file.
    pub fn read(path: impl AsRef<Path>) -> Result<Self, ProblemError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| ProblemError::Io {
            path: path.display().to_string(),
            reason: e.to_string(),
        })?;
        Self::from_toml_str(&text).map_err(|e| match e {
            ProblemError::Parse { what, reason } => ProblemError::Parse {
                what: format!("{}: {what}", path.display()),
                reason,
            },
            other => other,
        })
    }

    /// Parses and validates TOML text.
    pub fn from_toml_str(text: &str) -> Result<Self, ProblemError> {
        let spec: NetworkSpec = toml::from_str(text).map_err(|e| ProblemError::Parse {
            what: "network (TOML)".into(),
            reason: e.to_string(),
        })?;
        Self::new(spec)
    }

    /// The built-in toy network of the paper's Section 4 (`data/toy-network.toml`).
    pub fn toy() -> Self {
        Self::from_toml_str(TOY_NETWORK).expect("the bundled toy network is valid")
    }

    /// A bundled network by name ([`BUNDLED_NETWORKS`]): `toy` or `grid2x2`.
    pub fn bundled(name: &str) -> Option<Self> {
        BUNDLED_NETWORKS
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, text)| Self::from_toml_str(text).expect("bundled networks are valid"))
    }

    /// Validates a spec and resolves names to indices.
    pub fn new(spec: NetworkSpec) -> Result<Self, ProblemError> {
        if spec.format != NETWORK_FORMAT {
            return Err(bad(
                "format",
                format!("expected \"{NETWORK_FORMAT}\", got \"{}\"", spec.format),
            ));
        }
        for (field, v) in [
            ("cycle", spec.cycle),
            ("saturation_flow", spec.saturation_flow),
            ("capacity", spec.capacity),
            ("r", spec.r),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(bad(field, format!("must be positive, got {v}")));
            }
        }
        if spec.horizon == 0 {
            return Err(bad("horizon", "must be at least 1"));
        }
        if !(spec.g_min >= 0.0 && spec.g_min <= spec.g_max && spec.g_max.is_finite()) {
            return Err(bad(
                "g_min",
                format!(
                    "need 0 <= g_min <= g_max, got {} and {}",
                    spec.g_min, spec.g_max
                ),
            ));
        }
        for (field, v) in [
            ("length", spec.length),
            ("free_flow_speed", spec.free_flow_speed),
        ] {
            if let Some(v) = v {
                if !(v.is_finite() && v > 0.0) {
                    return Err(bad(field, format!("must be positive, got {v}")));
                }
            }
        }
        if !spec.queue_target.is_finite() {
            return Err(bad("queue_target", "must be finite"));
        }
        if !(spec.model_demand.is_finite() && spec.model_demand >= 0.0) {
            return Err(bad("model_demand", "must be nonnegative"));
        }
        let t = spec.turning;
        if [t.left, t.right, t.straight]
            .iter()
            .any(|v| !(0.0..=1.0).contains(v))
            || (t.left + t.right + t.straight - 1.0).abs() > f64::EPSILON * 8.0
        {
            return Err(bad(
                "turning",
                "left, right and straight must be in [0, 1] and sum to 1",
            ));
        }
        let mut junction_index = HashMap::new();
        for (j, junction) in spec.junctions.iter().enumerate() {
            if junction.name == spec.source.name
                || junction_index.insert(junction.name.clone(), j).is_some()
            {
                return Err(bad(
                    format!("junctions[{j}].name"),
                    format!("`{}` is used twice", junction.name),
                ));
            }
            if junction.phases.is_empty() {
                return Err(bad(
                    format!("junctions[{j}].phases"),
                    "a junction needs at least one phase",
                ));
            }
            let min_cycle = junction.phases.len() as f64 * spec.g_min + junction.lost_time;
            if !junction.lost_time.is_finite() || junction.lost_time < 0.0 || min_cycle > spec.cycle
            {
                return Err(bad(
                    format!("junctions[{j}].lost_time"),
                    format!(
                        "{} phases of g_min plus lost time {} exceed the cycle {}",
                        junction.phases.len(),
                        junction.lost_time,
                        spec.cycle
                    ),
                ));
            }
        }
        let mut link_index = HashMap::new();
        for (z, link) in spec.links.iter().enumerate() {
            if link_index.insert(link.name.clone(), z).is_some() {
                return Err(bad(
                    format!("links[{z}].name"),
                    format!("`{}` is used twice", link.name),
                ));
            }
            if !junction_index.contains_key(&link.to) {
                return Err(bad(
                    format!("links[{z}].to"),
                    format!("`{}` is not a junction", link.to),
                ));
            }
            if link.from != spec.source.name && !junction_index.contains_key(&link.from) {
                return Err(bad(
                    format!("links[{z}].from"),
                    format!("`{}` is neither the source nor a junction", link.from),
                ));
            }
            for (field, v) in [
                ("capacity", link.capacity),
                ("saturation_flow", link.saturation_flow),
                ("length", link.length),
            ] {
                if let Some(v) = v {
                    if !(v.is_finite() && v > 0.0) {
                        return Err(bad(
                            format!("links[{z}].{field}"),
                            format!("must be positive, got {v}"),
                        ));
                    }
                }
            }
        }
        let nl = spec.links.len();
        if nl == 0 {
            return Err(bad("links", "the network has no links"));
        }
        // Phases: every link served by exactly one phase of its downstream junction.
        let mut link_phase = vec![usize::MAX; nl];
        let mut link_input = vec![usize::MAX; nl];
        let mut junction_first_input = Vec::new();
        let mut input = 0;
        for (j, junction) in spec.junctions.iter().enumerate() {
            junction_first_input.push(input);
            for (i, phase) in junction.phases.iter().enumerate() {
                for name in phase {
                    let field = format!("junctions[{j}].phases[{i}]");
                    let &z = link_index
                        .get(name)
                        .ok_or_else(|| bad(&field, format!("unknown link `{name}`")))?;
                    if spec.links[z].to != junction.name {
                        return Err(bad(
                            &field,
                            format!("link `{name}` does not end at `{}`", junction.name),
                        ));
                    }
                    if link_phase[z] != usize::MAX {
                        return Err(bad(
                            &field,
                            format!("link `{name}` is served by two phases"),
                        ));
                    }
                    link_phase[z] = i;
                    link_input[z] = input + i;
                }
            }
            input += junction.phases.len();
        }
        if let Some(z) = link_phase.iter().position(|&p| p == usize::MAX) {
            return Err(bad(
                format!("links[{z}]"),
                format!(
                    "link `{}` is served by no phase of `{}`",
                    spec.links[z].name, spec.links[z].to
                ),
            ));
        }
        let link_junction: Vec<usize> = spec.links.iter().map(|l| junction_index[&l.to]).collect();
        // Turning destinations.
        let mut outgoing: HashMap<(&str, Heading), usize> = HashMap::new();
        for (z, link) in spec.links.iter().enumerate() {
            let departs = link.departs.unwrap_or(link.heading);
            if outgoing.insert((link.from.as_str(), departs), z).is_some()
                && link.from != spec.source.name
            {
                return Err(bad(
                    format!("links[{z}].departs"),
                    format!("two links leave `{}` heading {departs:?}", link.from),
                ));
            }
        }
        let next = spec
            .links
            .iter()
            .map(|l| {
                let at = l.to.as_str();
                [l.heading.left(), l.heading.right(), l.heading]
                    .map(|h| outgoing.get(&(at, h)).copied())
            })
            .collect();
        let mut source_share = vec![0.0; nl];
        for (k, s) in spec.source.links.iter().enumerate() {
            let &z = link_index.get(&s.link).ok_or_else(|| {
                bad(
                    format!("source.links[{k}].link"),
                    format!("unknown link `{}`", s.link),
                )
            })?;
            if spec.links[z].from != spec.source.name {
                return Err(bad(
                    format!("source.links[{k}].link"),
                    format!("link `{}` does not leave the source", s.link),
                ));
            }
            if !(s.share.is_finite() && s.share >= 0.0) {
                return Err(bad(
                    format!("source.links[{k}].share"),
                    "must be nonnegative",
                ));
            }
            source_share[z] += s.share;
        }
        let total: f64 = source_share.iter().sum();
        if (total - 1.0).abs() > f64::EPSILON * 8.0 {
            return Err(bad(
                "source.links",
                format!("shares must sum to 1, got {total}"),
            ));
        }
        let capacity = spec
            .links
            .iter()
            .map(|l| l.capacity.unwrap_or(spec.capacity))
            .collect();
        let saturation = spec
            .links
            .iter()
            .map(|l| l.saturation_flow.unwrap_or(spec.saturation_flow) / 3600.0)
            .collect();
        let speed = spec.free_flow_speed.unwrap_or(DEFAULT_FREE_FLOW_SPEED) / 3.6;
        let travel_time = spec
            .links
            .iter()
            .map(|l| l.length.or(spec.length).unwrap_or(DEFAULT_LINK_LENGTH) / speed)
            .collect();
        Ok(Self {
            n_inputs: input,
            travel_time,
            spec,
            link_junction,
            link_phase,
            link_input,
            capacity,
            saturation,
            next,
            source_share,
            junction_first_input,
        })
    }

    /// Sets the MPC formulation of a named controller variant.
    pub fn set_controller(&mut self, variant: ControlVariant) {
        let (row, reference) = variant.formulation();
        self.spec.cycle_row = row;
        self.spec.input_reference = reference;
        self.spec.queue_target = 0.0;
    }

    /// The formulation in words, e.g. `cycle row =, R on u - u_fixed, queue
    /// target 0 veh, soft weight 10`.
    pub fn formulation_text(&self) -> String {
        format!(
            "cycle row {}, R on {}, queue target {} veh, soft weight {}",
            match self.spec.cycle_row {
                CycleRow::Inequality => "<=",
                CycleRow::Equality => "=",
            },
            match self.spec.input_reference {
                InputReference::Zero => "u",
                InputReference::FixedTime => "u - u_fixed",
            },
            self.spec.queue_target,
            self.spec.soft.linear
        )
    }

    /// The named variant the spec's formulation is, if any (the queue
    /// target must be 0).
    pub fn controller(&self) -> Option<ControlVariant> {
        ControlVariant::ALL.into_iter().find(|v| {
            v.formulation() == (self.spec.cycle_row, self.spec.input_reference)
                && self.spec.queue_target == 0.0
        })
    }

    /// The fixed-time plan: every junction splits its cycle minus lost time
    /// evenly among its phases (clamped to the green bounds).
    pub fn fixed_time_greens(&self) -> DVector<f64> {
        let mut greens = DVector::zeros(self.n_inputs);
        for (j, junction) in self.spec.junctions.iter().enumerate() {
            let k = junction.phases.len();
            let g = ((self.spec.cycle - junction.lost_time) / k as f64)
                .clamp(self.spec.g_min, self.spec.g_max);
            for i in 0..k {
                greens[self.junction_first_input[j] + i] = g;
            }
        }
        greens
    }

    /// Number of links (states).
    pub fn n_links(&self) -> usize {
        self.spec.links.len()
    }

    /// Fractions `[left, right, straight]`.
    pub fn turning_fractions(&self) -> [f64; 3] {
        let t = self.spec.turning;
        [t.left, t.right, t.straight]
    }

    /// tau[(z, w)]: share of link w's discharge entering link z (eq. 3).
    pub fn turning_matrix(&self) -> DMatrix<f64> {
        let n = self.n_links();
        let fr = self.turning_fractions();
        let mut tau = DMatrix::zeros(n, n);
        for w in 0..n {
            for (d, dest) in self.next[w].iter().enumerate() {
                if let Some(z) = dest {
                    tau[(*z, w)] += fr[d];
                }
            }
        }
        tau
    }

    /// The store-and-forward model per cycle: A = I, B (links x phases), and
    /// e = C d for a source demand `demand` (veh/h).
    pub fn model(&self, demand: f64) -> (DMatrix<f64>, DMatrix<f64>, DVector<f64>) {
        let n = self.n_links();
        let tau = self.turning_matrix();
        let mut b = DMatrix::zeros(n, self.n_inputs);
        for w in 0..n {
            let col = self.link_input[w];
            b[(w, col)] -= self.saturation[w];
            for z in 0..n {
                b[(z, col)] += tau[(z, w)] * self.saturation[w];
            }
        }
        let e = DVector::from_fn(n, |z, _| {
            self.source_share[z] * demand / 3600.0 * self.spec.cycle
        });
        (DMatrix::identity(n, n), b, e)
    }

    /// The MPC of the paper's eq. 12 for this network.
    pub fn mpc_spec(&self) -> MpcSpec {
        let n = self.n_links();
        let nu = self.n_inputs;
        let (a, b, e) = self.model(self.spec.model_demand);
        let rows = |m: &DMatrix<f64>| {
            (0..m.nrows())
                .map(|i| m.row(i).iter().copied().collect())
                .collect()
        };
        let q = DMatrix::from_diagonal(&DVector::from_iterator(
            n,
            self.capacity.iter().map(|c| 1.0 / c),
        ));
        let r = DMatrix::identity(nu, nu) * self.spec.r;
        let coupling = self
            .spec
            .junctions
            .iter()
            .enumerate()
            .map(|(j, junction)| {
                let mut coefficients = vec![0.0; nu];
                for i in 0..junction.phases.len() {
                    coefficients[self.junction_first_input[j] + i] = 1.0;
                }
                LinearRow {
                    coefficients,
                    bound: self.spec.cycle - junction.lost_time,
                    equality: self.spec.cycle_row == CycleRow::Equality,
                }
            })
            .collect();
        let mut input_names = Vec::new();
        for junction in &self.spec.junctions {
            for i in 0..junction.phases.len() {
                input_names.push(format!("{} phase {}", junction.name, i + 1));
            }
        }
        MpcSpec {
            name: format!("{}-N{}", self.spec.name, self.spec.horizon),
            horizon: self.spec.horizon,
            system: System {
                a: rows(&a),
                b: rows(&b),
                e: Some(e.iter().copied().collect()),
            },
            cost: Cost {
                q: rows(&q),
                r: rows(&r),
                p: None,
                x_ref: (self.spec.queue_target != 0.0).then(|| vec![self.spec.queue_target; n]),
                u_ref: (self.spec.input_reference == InputReference::FixedTime)
                    .then(|| self.fixed_time_greens().iter().copied().collect()),
            },
            inputs: Constraints {
                lower: Some(vec![self.spec.g_min; nu]),
                upper: Some(vec![self.spec.g_max; nu]),
                rows: coupling,
            },
            states: StateConstraints {
                lower: Some(vec![0.0; n]),
                upper: Some(self.capacity.clone()),
                rows: Vec::new(),
                steps: None,
                soft: (self.spec.state_constraints == StateMode::Soft).then_some(self.spec.soft),
            },
            parameters: ParameterBox {
                lower: vec![0.0; n],
                upper: self.capacity.clone(),
            },
            names: Some(Names {
                states: self
                    .spec
                    .links
                    .iter()
                    .map(|l| format!("link {} ({}->{})", l.name, l.from, l.to))
                    .collect(),
                state_units: vec!["veh".into(); n],
                inputs: input_names,
                input_units: vec!["s".into(); nu],
            }),
        }
    }

    /// Green window `[start, end)` (s from cycle start) of every input under
    /// green times `u`: phases run in order from the cycle start, the lost
    /// time comes last.
    pub fn green_windows(&self, u: &DVector<f64>) -> Vec<(f64, f64)> {
        let mut windows = vec![(0.0, 0.0); self.n_inputs];
        for (j, junction) in self.spec.junctions.iter().enumerate() {
            let mut t = 0.0;
            for i in 0..junction.phases.len() {
                let k = self.junction_first_input[j] + i;
                windows[k] = (t, t + u[k]);
                t += u[k];
            }
        }
        windows
    }

    /// The model's prediction of the queues at the cycle end from queues `x`
    /// measured `elapsed` seconds into a cycle run with green times `u`: the
    /// remaining green of each phase and the remaining share of the demand
    /// (the store-and-forward model restricted to the rest of the cycle).
    pub fn predict_cycle_end(
        &self,
        x: &DVector<f64>,
        u: &DVector<f64>,
        elapsed: f64,
    ) -> DVector<f64> {
        let (_, b, e) = self.model(self.spec.model_demand);
        let remaining = DVector::from_iterator(
            self.n_inputs,
            self.green_windows(u)
                .into_iter()
                .map(|(s, t)| (t - s.max(elapsed)).max(0.0)),
        );
        let rest = ((self.spec.cycle - elapsed) / self.spec.cycle).clamp(0.0, 1.0);
        let mut pred = x + b * remaining + e * rest;
        for z in 0..self.n_links() {
            pred[z] = pred[z].clamp(0.0, self.capacity[z]);
        }
        pred
    }
}

/// The bundled toy network.
pub const TOY_NETWORK: &str = include_str!("../../data/toy-network.toml");

/// The second toy layout, a 2 x 2 grid (`data/grid2x2-network.toml`).
pub const GRID2X2_NETWORK: &str = include_str!("../../data/grid2x2-network.toml");

/// The bundled networks selectable by name (`empc traffic --network NAME`).
pub const BUNDLED_NETWORKS: [(&str, &str); 2] =
    [("toy", TOY_NETWORK), ("grid2x2", GRID2X2_NETWORK)];

/// The paper's 2D example as a network (`data/traffic2d-network.toml`).
pub const TRAFFIC2D_NETWORK: &str = include_str!("../../data/traffic2d-network.toml");

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn toy_network_is_valid_and_conserves_vehicles() {
        let net = Network::toy();
        assert_eq!(net.n_links(), 10);
        assert_eq!(net.spec.junctions.len(), 5);
        assert_eq!(net.n_inputs, 10);
        // A column of B: the served link loses s G, the downstream links gain
        // tau s G, the rest exits; so the column sum is -(exit share) s.
        let (_, b, _) = net.model(1200.0);
        let fr = net.turning_fractions();
        for w in 0..net.n_links() {
            let exit: f64 = (0..3)
                .filter(|&d| net.next[w][d].is_none())
                .map(|d| fr[d])
                .sum();
            let col = net.link_input[w];
            let served: Vec<usize> = (0..net.n_links())
                .filter(|&v| net.link_input[v] == col)
                .collect();
            assert_eq!(served, vec![w], "one link per phase in the toy network");
            let sum: f64 = b.column(col).sum();
            assert!((sum + exit * net.saturation[w]).abs() < 1e-12);
        }
        let spec = net.mpc_spec();
        let qp = crate::mpc::condense(&spec).unwrap();
        assert_eq!(qp.n(), 3 * 10 + 3 * 20);
    }

    #[test]
    fn the_grid_layout_is_valid_and_variants_change_only_their_rows() {
        let grid = Network::bundled("grid2x2").unwrap();
        assert_eq!(
            (grid.n_links(), grid.spec.junctions.len(), grid.n_inputs),
            (8, 4, 8)
        );
        assert!((grid.travel_time[0] - 200.0 / (50.0 / 3.6)).abs() < 1e-9);
        assert!(Network::bundled("nope").is_none());
        assert_eq!(grid.fixed_time_greens(), DVector::from_element(8, 28.0));
        let mut net = Network::toy();
        assert_eq!(net.controller(), Some(ControlVariant::Paper));
        let paper = crate::mpc::condense(&net.mpc_spec()).unwrap();
        net.set_controller(ControlVariant::Tuc);
        assert_eq!(net.controller(), Some(ControlVariant::Tuc));
        let spec = net.mpc_spec();
        assert!(spec.inputs.rows.iter().all(|r| r.equality));
        let tuc = crate::mpc::condense(&spec).unwrap();
        // Same Hessian; the equalities are the cycle rows of every step.
        assert!((paper.h() - tuc.h()).amax() < 1e-12);
        assert_eq!(tuc.equalities().len(), 5 * net.spec.horizon);
        // The fixed-time plan is feasible for the equality rows.
        let u = net.fixed_time_greens();
        for row in &spec.inputs.rows {
            let lhs: f64 = row
                .coefficients
                .iter()
                .zip(u.iter())
                .map(|(a, b)| a * b)
                .sum();
            assert!((lhs - row.bound).abs() < 1e-12);
        }
        // The input reference enters the linear term only: -2 R u_ref per step.
        let df = tuc.f() - paper.f();
        for k in 0..net.spec.horizon {
            for i in 0..net.n_inputs {
                assert!((df[k * net.n_inputs + i] + 2.0 * net.spec.r * u[i]).abs() < 1e-9);
            }
        }
        assert_eq!(
            "tuc".parse::<ControlVariant>().unwrap(),
            ControlVariant::Tuc
        );
        assert!("x".parse::<ControlVariant>().is_err());
    }

    #[test]
    fn bad_networks_name_the_field() {
        let bad_length = TOY_NETWORK.replace("length = 250.0", "length = -1.0");
        assert!(Network::from_toml_str(&bad_length)
            .unwrap_err()
            .to_string()
            .contains("length"));
        let bad_row =
            TOY_NETWORK.replace("name = \"toy\"", "name = \"toy\"\ncycle_row = \"maybe\"");
        assert!(Network::from_toml_str(&bad_row)
            .unwrap_err()
            .to_string()
            .contains("cycle_row"));
        let bad_link = TOY_NETWORK.replacen("to = \"B\"", "to = \"Q\"", 1);
        let err = Network::from_toml_str(&bad_link).unwrap_err();
        assert!(err.to_string().contains("links[0].to"), "{err}");
        let bad_turn = TOY_NETWORK.replace("straight = 0.4", "straight = 0.5");
        assert!(Network::from_toml_str(&bad_turn)
            .unwrap_err()
            .to_string()
            .contains("turning"));
        let bad_format = TOY_NETWORK.replace("network-v1", "network-v0");
        assert!(Network::from_toml_str(&bad_format)
            .unwrap_err()
            .to_string()
            .contains("format"));
    }

    #[test]
    fn prediction_at_cycle_start_is_the_model_step() {
        let net = Network::toy();
        let (a, b, e) = net.model(net.spec.model_demand);
        let x = DVector::from_element(10, 50.0);
        let u = DVector::from_element(10, 20.0);
        let full = &a * &x + &b * &u + &e;
        let pred = net.predict_cycle_end(&x, &u, 0.0);
        assert!((pred - full).amax() < 1e-9);
        let at_end = net.predict_cycle_end(&x, &u, net.spec.cycle);
        assert!((at_end - &x).amax() < 1e-12);
    }
}
