//! The partition: regions with laws and neighbours, work statistics, point
//! location, and the `empc-partition-v1` JSON format.
//!
//! Point location: [`Partition::locate_linear`] scans every region;
//! [`Partition::locate`] walks the adjacency graph from a fixed start region,
//! each step crossing the facet that theta violates most (a straight walk in
//! the spirit of the neighbour search of Tondel et al. 2003), and falls back
//! to the scan when the walk leaves the partition or exceeds its step budget,
//! so both always agree on which law applies.
//!
//! The format (documented in docs/formats.md):
//!
//! ```text
//! { "format": "empc-partition-v1",
//!   "problem": { ...the mpqp-v1 object... },
//!   "regions": [ { "id", "active_set", "polytope": {"A", "b", "origins"},
//!                  "primal": {"K", "k"}, "dual": {"L", "l"},
//!                  "neighbors", "chebyshev": {"center", "radius"} } ],
//!   "stats": { "regions", "lps", "qps", "seconds", "threads", ... },
//!   "search_tree": { "format": "empc-search-tree-v2", ... } }   (optional)
//! ```
//!
//! [`Partition::evaluate`] uses the search tree ([`crate::tree`]) when the
//! partition has one ([`Partition::build_tree`]), the walk otherwise.

use std::path::Path;

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};
use serde_json::Value;

use empc::kkt::AffineLaw;
use empc::{ActiveSet, MpqpFile, Tolerances};

use crate::error::RegionsError;
use crate::polytope::{Polytope, RowOrigin};
use crate::region::CriticalRegion;
use crate::tree::SearchTree;

/// Relative overshoot of the walk past a facet along the segment (the
/// segment's parameter runs from 0 at the start center to 1 at theta).
const WALK_OVERSHOOT: f64 = 1e-9;

/// How far (in adjacency steps) the walk searches past a facet whose
/// recorded neighbour does not hold the next stretch of the segment.
const WALK_SEARCH_DEPTH: usize = 2;

/// The format tag of partition files.
pub const PARTITION_FORMAT: &str = "empc-partition-v1";

/// Work counts and timing of one exploration. Counts are exact and do not
/// depend on the thread count; `seconds` is wall time.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ExploreStats {
    pub algorithm: String,
    pub regions: usize,
    pub lps: usize,
    pub qps: usize,
    pub seconds: f64,
    pub threads: usize,
    /// Facets probed (graph).
    pub facets_crossed: usize,
    /// Facets whose neighbour the facet-to-facet rule gave without a QP.
    pub facet_to_facet: usize,
    /// Facets whose probes all left the feasible parameter set, yet whose
    /// neighbour a probe where the facet has room across found (a sliver
    /// between the facet and the set's boundary).
    pub by_room_probe: usize,
    /// Active sets found that duplicate an accepted region (same law, meeting
    /// interiors), merged into it.
    pub merged_duplicates: usize,
    /// Facets where neither rule nor QP found a neighbour (should be 0).
    pub unresolved_facets: usize,
    /// Active sets tested (combinatorial).
    pub candidates: usize,
}

/// A partition of the feasible parameter set into critical regions.
#[derive(Debug, Clone)]
pub struct Partition {
    pub problem: MpqpFile,
    pub regions: Vec<CriticalRegion>,
    pub stats: ExploreStats,
    /// `Some` when the exploration left facets unresolved: regions beyond
    /// them may be missing. Written as the top-level `incomplete` key.
    pub incomplete: Option<Incomplete>,
    /// The point-location tree, when built ([`Partition::build_tree`]) or
    /// read with the file; stored as the optional `search_tree` field.
    pub tree: Option<SearchTree>,
}

/// A facet across which the explorer found no neighbour and no boundary of
/// the feasible parameter set.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct UnresolvedFacet {
    /// The region's id.
    pub region: usize,
    /// The facet's row in the region's polytope.
    pub row: usize,
    /// The facet row's origin, in the problem's indices.
    #[serde(with = "origin_json")]
    pub origin: RowOrigin,
}

/// `RowOrigin` in the file's spelling (`{"primal": 3}`), as in `origins`.
mod origin_json {
    use super::{OriginJson, RowOrigin};
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer>(o: &RowOrigin, s: S) -> Result<S::Ok, S::Error> {
        OriginJson::from(*o).serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<RowOrigin, D::Error> {
        Ok(match OriginJson::deserialize(d)? {
            OriginJson::Primal(i) => RowOrigin::Primal(i),
            OriginJson::Dual(i) => RowOrigin::Dual(i),
            OriginJson::ParamSet(i) => RowOrigin::ParamSet(i),
        })
    }
}

impl From<RowOrigin> for OriginJson {
    fn from(o: RowOrigin) -> Self {
        match o {
            RowOrigin::Primal(i) => OriginJson::Primal(i),
            RowOrigin::Dual(i) => OriginJson::Dual(i),
            RowOrigin::ParamSet(i) => OriginJson::ParamSet(i),
        }
    }
}

impl std::fmt::Display for UnresolvedFacet {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let origin = match self.origin {
            RowOrigin::Primal(i) => format!("primal row {i}"),
            RowOrigin::Dual(i) => format!("dual row {i}"),
            RowOrigin::ParamSet(i) => format!("parameter-set row {i}"),
        };
        write!(f, "region {} facet {} ({origin})", self.region, self.row)
    }
}

/// Why a partition is incomplete.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Incomplete {
    /// Every unresolved facet, in region then row order.
    pub unresolved: Vec<UnresolvedFacet>,
}

impl Incomplete {
    /// The first few unresolved facets, for an error line.
    pub fn summary(&self) -> String {
        const SHOWN: usize = 5;
        let mut text: Vec<String> = self
            .unresolved
            .iter()
            .take(SHOWN)
            .map(ToString::to_string)
            .collect();
        if self.unresolved.len() > SHOWN {
            text.push(format!("and {} more", self.unresolved.len() - SHOWN));
        }
        format!(
            "{} unresolved facet(s): {}",
            self.unresolved.len(),
            text.join(", ")
        )
    }
}

/// The law at one theta: the region holding it, z and the active rows'
/// multipliers.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    pub region: usize,
    pub z: DVector<f64>,
    pub lambda: DVector<f64>,
}

#[derive(Serialize, Deserialize)]
struct PolytopeJson {
    #[serde(rename = "A")]
    a: Vec<Vec<f64>>,
    b: Vec<f64>,
    origins: Vec<OriginJson>,
}

#[derive(Serialize, Deserialize, Clone, Copy)]
#[serde(rename_all = "snake_case")]
enum OriginJson {
    Primal(usize),
    Dual(usize),
    ParamSet(usize),
}

#[derive(Serialize, Deserialize)]
struct PrimalJson {
    #[serde(rename = "K")]
    gain: Vec<Vec<f64>>,
    k: Vec<f64>,
}

#[derive(Serialize, Deserialize)]
struct DualJson {
    #[serde(rename = "L")]
    gain: Vec<Vec<f64>>,
    l: Vec<f64>,
}

#[derive(Serialize, Deserialize)]
struct ChebyshevJson {
    center: Vec<f64>,
    radius: f64,
}

#[derive(Serialize, Deserialize)]
struct RegionJson {
    id: usize,
    active_set: Vec<usize>,
    polytope: PolytopeJson,
    primal: PrimalJson,
    dual: DualJson,
    neighbors: Vec<Option<usize>>,
    chebyshev: ChebyshevJson,
}

#[derive(Serialize, Deserialize)]
struct PartitionJson {
    format: String,
    problem: Value,
    regions: Vec<RegionJson>,
    #[serde(default)]
    stats: ExploreStats,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    incomplete: Option<Incomplete>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    search_tree: Option<Value>,
}

/// The document as written: the same keys as [`PartitionJson`], regions
/// converted one at a time while serialising.
#[derive(Serialize)]
struct PartitionOut<'a> {
    format: &'static str,
    problem: Value,
    regions: RegionsOut<'a>,
    stats: &'a ExploreStats,
    #[serde(skip_serializing_if = "Option::is_none")]
    incomplete: Option<&'a Incomplete>,
    #[serde(skip_serializing_if = "Option::is_none")]
    search_tree: Option<Value>,
}

struct RegionsOut<'a>(&'a [CriticalRegion]);

impl Serialize for RegionsOut<'_> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(self.0.iter().map(RegionJson::from))
    }
}

impl From<&CriticalRegion> for RegionJson {
    fn from(r: &CriticalRegion) -> Self {
        RegionJson {
            id: r.id,
            active_set: r.active_set.rows().to_vec(),
            polytope: PolytopeJson {
                a: rows(&r.polytope.a),
                b: r.polytope.b.iter().copied().collect(),
                origins: r.polytope.origins.iter().map(|&o| o.into()).collect(),
            },
            primal: PrimalJson {
                gain: rows(&r.law.gain),
                k: r.law.offset.iter().copied().collect(),
            },
            dual: DualJson {
                gain: rows(&r.law.dual_gain),
                l: r.law.dual_offset.iter().copied().collect(),
            },
            neighbors: r.neighbors.clone(),
            chebyshev: ChebyshevJson {
                center: r.chebyshev_center.iter().copied().collect(),
                radius: r.chebyshev_radius,
            },
        }
    }
}

fn rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| m.row(i).iter().copied().collect())
        .collect()
}

fn format_error(field: impl Into<String>, reason: impl Into<String>) -> RegionsError {
    RegionsError::Format {
        field: field.into(),
        reason: reason.into(),
    }
}

/// A matrix from rows, checked against `ncols` (needed when there are no rows).
fn matrix(field: &str, data: &[Vec<f64>], ncols: usize) -> Result<DMatrix<f64>, RegionsError> {
    for (i, r) in data.iter().enumerate() {
        if r.len() != ncols {
            return Err(format_error(
                field,
                format!("row {i} has {} entries, expected {ncols}", r.len()),
            ));
        }
        if let Some(x) = r.iter().find(|x| !x.is_finite()) {
            return Err(format_error(field, format!("row {i}: {x} is not finite")));
        }
    }
    Ok(DMatrix::from_fn(data.len(), ncols, |i, j| data[i][j]))
}

fn vector(field: &str, data: &[f64], len: usize) -> Result<DVector<f64>, RegionsError> {
    if data.len() != len {
        return Err(format_error(
            field,
            format!("{} entries, expected {len}", data.len()),
        ));
    }
    Ok(DVector::from_column_slice(data))
}

impl Partition {
    /// The smallest box `(lo, hi)` holding every region's Chebyshev ball:
    /// a cheap sampling box of the feasible parameter set (empty partition:
    /// `lo = +inf`, `hi = -inf`).
    pub fn ball_box(&self) -> (Vec<f64>, Vec<f64>) {
        let p = self.problem.problem.p();
        let mut lo = vec![f64::INFINITY; p];
        let mut hi = vec![f64::NEG_INFINITY; p];
        for r in &self.regions {
            for j in 0..p {
                lo[j] = lo[j].min(r.chebyshev_center[j] - r.chebyshev_radius);
                hi[j] = hi[j].max(r.chebyshev_center[j] + r.chebyshev_radius);
            }
        }
        (lo, hi)
    }

    /// The adjacency graph as undirected edges `(a, b)`, `a < b`, each once,
    /// sorted; links of a region to itself are left out.
    pub fn adjacency_edges(&self) -> Vec<(usize, usize)> {
        let mut edges: Vec<(usize, usize)> = self
            .regions
            .iter()
            .flat_map(|r| {
                r.neighbors
                    .iter()
                    .flatten()
                    .filter(move |&&other| other != r.id)
                    .map(move |&other| (r.id.min(other), r.id.max(other)))
            })
            .collect();
        edges.sort_unstable();
        edges.dedup();
        edges
    }

    /// The partition as a JSON value.
    pub fn to_value(&self) -> Value {
        serde_json::to_value(self.document()).expect("partition values are finite")
    }

    /// The document, serialised region by region (no copy of the regions).
    fn document(&self) -> PartitionOut<'_> {
        PartitionOut {
            format: PARTITION_FORMAT,
            problem: self.problem.to_value(),
            regions: RegionsOut(&self.regions),
            stats: &self.stats,
            incomplete: self.incomplete.as_ref(),
            search_tree: self.tree.as_ref().map(SearchTree::to_value),
        }
    }

    /// The partition as pretty JSON text.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(&self.document()).expect("partition values are finite")
    }

    /// Reads a partition from JSON text, checking every shape and index.
    pub fn from_json(text: &str, tol: &Tolerances) -> Result<Self, RegionsError> {
        let value = empc::mpqp_file::parse_json_lenient(text)?;
        match value.get("format") {
            Some(Value::String(s)) if s == PARTITION_FORMAT => {}
            Some(other) => {
                return Err(format_error(
                    "format",
                    format!("expected \"{PARTITION_FORMAT}\", got {other}"),
                ))
            }
            None => return Err(format_error("format", "missing")),
        }
        let doc: PartitionJson = serde_json::from_value(value).map_err(|e| {
            format_error(
                "(document)",
                empc::mpqp_file::describe_value_error(&e.to_string()),
            )
        })?;
        let problem = MpqpFile::from_value(doc.problem, tol)?;
        let (n, p, m, q) = (
            problem.problem.n(),
            problem.problem.p(),
            problem.problem.m(),
            problem.problem.q(),
        );
        let count = doc.regions.len();
        let mut regions = Vec::with_capacity(count);
        for (index, r) in doc.regions.into_iter().enumerate() {
            let at = |field: &str| format!("regions[{index}].{field}");
            if r.id != index {
                return Err(format_error(
                    at("id"),
                    format!("{} should equal its position {index}", r.id),
                ));
            }
            if let Some(&bad) = r.active_set.iter().find(|&&i| i >= m) {
                return Err(format_error(
                    at("active_set"),
                    format!("row {bad} out of range (m = {m})"),
                ));
            }
            let active = ActiveSet::from_rows(r.active_set.iter().copied());
            if active.len() != r.active_set.len() || active.rows() != r.active_set.as_slice() {
                return Err(format_error(
                    at("active_set"),
                    "rows must be ascending and distinct",
                ));
            }
            let rows_count = r.polytope.b.len();
            let a = matrix(&at("polytope.A"), &r.polytope.a, p)?;
            if a.nrows() != rows_count {
                return Err(format_error(
                    at("polytope.A"),
                    format!("{} rows but b has {rows_count}", a.nrows()),
                ));
            }
            let b = vector(&at("polytope.b"), &r.polytope.b, rows_count)?;
            if r.polytope.origins.len() != rows_count {
                return Err(format_error(
                    at("polytope.origins"),
                    format!(
                        "{} entries, expected {rows_count}",
                        r.polytope.origins.len()
                    ),
                ));
            }
            let mut origins = Vec::with_capacity(rows_count);
            for o in &r.polytope.origins {
                origins.push(match *o {
                    OriginJson::Primal(i) if i < m => RowOrigin::Primal(i),
                    OriginJson::Dual(i) if i < m => RowOrigin::Dual(i),
                    OriginJson::ParamSet(i) if i < q => RowOrigin::ParamSet(i),
                    _ => {
                        return Err(format_error(
                            at("polytope.origins"),
                            "row index out of range",
                        ))
                    }
                });
            }
            let gain = matrix(&at("primal.K"), &r.primal.gain, p)?;
            if gain.nrows() != n {
                return Err(format_error(
                    at("primal.K"),
                    format!("{} rows, expected n = {n}", gain.nrows()),
                ));
            }
            let offset = vector(&at("primal.k"), &r.primal.k, n)?;
            let dual_gain = matrix(&at("dual.L"), &r.dual.gain, p)?;
            if dual_gain.nrows() != active.len() {
                return Err(format_error(
                    at("dual.L"),
                    format!(
                        "{} rows, expected |active_set| = {}",
                        dual_gain.nrows(),
                        active.len()
                    ),
                ));
            }
            let dual_offset = vector(&at("dual.l"), &r.dual.l, active.len())?;
            if r.neighbors.len() != rows_count {
                return Err(format_error(
                    at("neighbors"),
                    format!(
                        "{} entries, expected one per polytope row ({rows_count})",
                        r.neighbors.len()
                    ),
                ));
            }
            if let Some(bad) = r.neighbors.iter().flatten().find(|&&id| id >= count) {
                return Err(format_error(
                    at("neighbors"),
                    format!("region {bad} does not exist ({count} regions)"),
                ));
            }
            let center = vector(&at("chebyshev.center"), &r.chebyshev.center, p)?;
            regions.push(CriticalRegion {
                id: index,
                active_set: active,
                polytope: Polytope::new(a, b, origins),
                law: AffineLaw {
                    gain,
                    offset,
                    dual_gain,
                    dual_offset,
                },
                neighbors: r.neighbors,
                chebyshev_center: center,
                chebyshev_radius: r.chebyshev.radius,
            });
        }
        if let Some(inc) = &doc.incomplete {
            if let Some(bad) = inc
                .unresolved
                .iter()
                .find(|u| u.region >= count || u.row >= regions[u.region].polytope.len())
            {
                return Err(format_error(
                    "incomplete.unresolved",
                    format!("{bad}: no such region or facet row"),
                ));
            }
        }
        let tree = match doc.search_tree {
            Some(value) => Some(SearchTree::from_value(value, &regions, p)?),
            None => None,
        };
        Ok(Self {
            problem,
            regions,
            stats: doc.stats,
            incomplete: doc.incomplete,
            tree,
        })
    }

    /// The one-line warning every reader prints for an incomplete partition.
    pub fn incomplete_warning(&self) -> Option<String> {
        self.incomplete.as_ref().map(|inc| {
            format!(
                "warning: this partition is INCOMPLETE (written with --allow-incomplete): {}; \
                 regions beyond them may be missing",
                inc.summary()
            )
        })
    }

    /// Reads a partition file.
    pub fn read(path: impl AsRef<Path>) -> Result<Self, RegionsError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| RegionsError::Io {
            path: path.display().to_string(),
            reason: e.to_string(),
        })?;
        Self::from_json(&text, &Tolerances::default())
    }

    /// Writes the partition as pretty JSON, streamed region by region
    /// through a buffer (no JSON tree or text of the whole partition in
    /// memory).
    pub fn write(&self, path: impl AsRef<Path>) -> Result<(), RegionsError> {
        use std::io::Write;
        let path = path.as_ref();
        let io = |e: std::io::Error| RegionsError::Io {
            path: path.display().to_string(),
            reason: e.to_string(),
        };
        let file = std::fs::File::create(path).map_err(io)?;
        let mut out = std::io::BufWriter::new(file);
        serde_json::to_writer_pretty(&mut out, &self.document())
            .map_err(|e| io(std::io::Error::other(e)))?;
        out.write_all(b"\n").map_err(io)?;
        out.flush().map_err(io)
    }

    /// The region holding theta by a scan of all regions: of those that hold
    /// it within tolerance, the one where theta is deepest inside.
    pub fn locate_linear(&self, theta: &DVector<f64>, tol: &Tolerances) -> Option<usize> {
        let mut best: Option<(usize, f64)> = None;
        for r in &self.regions {
            if r.polytope.contains(theta, tol) {
                let depth = r.polytope.interior_distance(theta);
                if best.is_none_or(|(_, d)| depth > d) {
                    best = Some((r.id, depth));
                }
            }
        }
        best.map(|(id, _)| id)
    }

    /// A region holding `point` among the given regions and their neighbours
    /// up to `WALK_SEARCH_DEPTH` steps away, breadth first.
    fn search_near(&self, from: &[usize], point: &DVector<f64>, tol: &Tolerances) -> Option<usize> {
        let mut seen: Vec<usize> = from.to_vec();
        let mut layer: Vec<usize> = from.to_vec();
        for depth in 0..=WALK_SEARCH_DEPTH {
            if let Some(&id) = layer
                .iter()
                .find(|&&id| self.regions[id].polytope.contains(point, tol))
            {
                return Some(id);
            }
            if depth == WALK_SEARCH_DEPTH {
                break;
            }
            let mut next = Vec::new();
            for &id in &layer {
                for &n in self.regions[id].neighbors.iter().flatten() {
                    if !seen.contains(&n) {
                        seen.push(n);
                        next.push(n);
                    }
                }
            }
            layer = next;
        }
        None
    }

    /// The region holding theta by a straight-line walk over the adjacency
    /// graph from region 0's Chebyshev center (region 0 is the explorer's
    /// first region, near the center of the feasible parameter set): in each
    /// region the segment toward theta leaves through the facet with the
    /// smallest exit parameter, and the walk moves to that facet's neighbour.
    /// The scan decides when the walk leaves the partition, passes through a
    /// lower-dimensional face where neighbours disagree, or exceeds one step
    /// per region.
    pub fn locate(&self, theta: &DVector<f64>, tol: &Tolerances) -> Option<usize> {
        let start = self.regions.first()?;
        let origin = &start.chebyshev_center;
        let direction = theta - origin;
        let mut current = 0;
        let mut t = 0.0;
        for _ in 0..self.regions.len() {
            let r = &self.regions[current];
            if r.polytope.contains(theta, tol) {
                return Some(current);
            }
            let along = &r.polytope.a * &direction;
            let at_origin = &r.polytope.a * origin;
            let mut exit: Option<(usize, f64)> = None;
            for i in 0..r.polytope.len() {
                if tol.is_blocking(r.polytope.b[i] - at_origin[i], along[i]) {
                    let ti = (r.polytope.b[i] - at_origin[i]) / along[i];
                    if exit.is_none_or(|(_, best)| ti < best) {
                        exit = Some((i, ti));
                    }
                }
            }
            let Some((row, t_exit)) = exit else { break };
            if t_exit + tol.step < t {
                break;
            }
            // Just past the exit point: the facet's recorded neighbour, or
            // (where a facet touches several regions) one of its neighbours.
            let past = origin + &direction * (t_exit + WALK_OVERSHOOT);
            let Some(first) = r.neighbors[row] else { break };
            let next = self.search_near(&[first, current], &past, tol);
            match next {
                Some(id) if id != current => {
                    current = id;
                    t = t_exit;
                }
                _ => break,
            }
        }
        self.locate_linear(theta, tol)
    }

    /// Builds the search tree ([`crate::tree`]) and keeps it with the
    /// partition (written as `search_tree`).
    pub fn build_tree(&mut self, tol: &Tolerances) -> &SearchTree {
        self.tree.insert(SearchTree::build(&self.regions, tol))
    }

    /// The explicit law at theta: region, z and lambda, located by the search
    /// tree when the partition has one and by [`Partition::locate`]
    /// otherwise. `None` when theta lies outside the feasible parameter set
    /// (no region holds it within `tol.primal_feasibility`).
    pub fn evaluate(&self, theta: &DVector<f64>, tol: &Tolerances) -> Option<Evaluation> {
        let region = match &self.tree {
            Some(tree) => tree.locate(theta.as_slice(), tol)?,
            None => self.locate(theta, tol)?,
        };
        let r = &self.regions[region];
        Some(Evaluation {
            region,
            z: r.primal(theta),
            lambda: r.dual(theta),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::explore::{explore, ExploreOptions};
    use empc::{Mpqp, MpqpData};

    /// min 1/2|z|^2 - theta'z s.t. z1 + z2 <= 1, theta in [-2, 2]^2.
    fn partition() -> Partition {
        let data = MpqpData {
            h: DMatrix::identity(2, 2),
            f: DVector::zeros(2),
            f_theta: -DMatrix::identity(2, 2),
            g: DMatrix::from_row_slice(1, 2, &[1.0, 1.0]),
            w: DVector::from_vec(vec![1.0]),
            s_theta: DMatrix::zeros(1, 2),
            equalities: vec![],
            theta_a: DMatrix::from_row_slice(4, 2, &[1., 0., 0., 1., -1., 0., 0., -1.]),
            theta_b: DVector::from_vec(vec![2.0; 4]),
        };
        let qp = Mpqp::new(data, &Tolerances::default()).unwrap();
        explore(&qp, &ExploreOptions::default()).unwrap()
    }

    #[test]
    fn two_regions_and_their_neighbours() {
        let part = partition();
        assert_eq!(part.regions.len(), 2);
        // Each region has the other across the facet z1 + z2 = 1.
        for r in &part.regions {
            assert!(r.neighbors.contains(&Some(1 - r.id)), "{:?}", r.neighbors);
        }
        let inside = DVector::from_vec(vec![0.2, 0.1]);
        let tol = Tolerances::default();
        let id = part.locate(&inside, &tol).unwrap();
        assert!(part.regions[id].active_set.is_empty());
        assert_eq!(part.locate_linear(&inside, &tol), Some(id));
        assert_eq!(part.locate(&DVector::from_vec(vec![5.0, 5.0]), &tol), None);
    }

    #[test]
    fn json_round_trip_and_named_errors() {
        let tol = Tolerances::default();
        let part = partition();
        let text = part.to_json();
        let back = Partition::from_json(&text, &tol).unwrap();
        assert_eq!(back.regions, part.regions);
        let field_of = |text: &str| match Partition::from_json(text, &tol) {
            Err(RegionsError::Format { field, .. }) => field,
            other => panic!("expected a format error, got {other:?}"),
        };
        assert_eq!(
            field_of(&text.replace(PARTITION_FORMAT, "empc-partition-v0")),
            "format"
        );
        let mut value = part.to_value();
        value["regions"][0]["neighbors"][0] = serde_json::json!(7);
        assert_eq!(field_of(&value.to_string()), "regions[0].neighbors");
        let mut value = part.to_value();
        value["regions"][1]["primal"]["k"] = serde_json::json!([1.0]);
        assert_eq!(field_of(&value.to_string()), "regions[1].primal.k");
        let mut value = part.to_value();
        value["regions"][0]["active_set"] = serde_json::json!([3]);
        assert_eq!(field_of(&value.to_string()), "regions[0].active_set");
    }
}
