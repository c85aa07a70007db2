//! Point location by a binary search tree over the partition's hyperplanes
//! (Tondel, Johansen, Bemporad 2003, "Evaluation of piecewise affine control
//! via binary search tree", Automatica 39; the same construction as MPT3's
//! `BinTreePolyUnion` and ParametricDAQP's BST).
//!
//! Every internal node holds one hyperplane `a'theta = b` (unit normal) of
//! some region's facet; a query goes to the `le` child when
//! `a'theta <= b` and to the `gt` child otherwise. A leaf holds the candidate
//! regions that meet its cell; the answer is the rule of the linear scan
//! ([`crate::partition::Partition::locate_linear`]) applied to them: of the
//! candidates that hold theta within `primal_feasibility`, the one where
//! theta lies deepest (the largest smallest scaled slack; the first on a
//! tie). No candidate holding theta means theta lies outside the feasible
//! parameter set.
//!
//! For the tree to answer what the scan answers, a leaf must hold the scan's
//! answer for every theta of its cell. Inside the partition that is the
//! region holding theta, so a region goes to every side of a split where it
//! has a piece thicker than round-off. The scan also accepts theta up to
//! the tolerance outside the outermost regions, so across a facet with no
//! neighbour (the boundary of the feasible parameter set, or an unresolved
//! facet) a region is classified as if that facet lay `primal_feasibility`
//! (times the row's scale, as the scan measures it) further out.
//!
//! Construction (top down, one node at a time):
//!
//! 1. The hyperplane pool: every region row, scaled to unit norm and signed
//!    so that its largest component is positive, deduplicated up to
//!    round-off ([`POOL_ULPS`] units of the last place). Each region
//!    remembers which pooled hyperplanes bound it and on which side.
//! 2. A bounding box of each region (2p LPs, over the region widened across
//!    its boundary facets), for cheap side tests.
//! 3. At a node with candidate regions N: score every hyperplane of a stride
//!    sample of N ([`SAMPLE_REGIONS`]) on that sample by the cheap tests
//!    (the region's own row, its box; inconclusive counts as both sides),
//!    ranking by Tondel's criterion: the larger child first, then the total.
//! 4. Classify all of N exactly for the best [`EXACT_TRIALS`]: own row (not a boundary
//!    facet), then box, then LPs over the (widened) region intersected with
//!    the node's cell (its path of half-spaces). A region goes to a side
//!    where its part is thicker than round-off; one that misses the cell is
//!    dropped.
//! 5. Split with the best exact hyperplane if its larger child is smaller
//!    than N; otherwise N becomes a leaf.
//!
//! The work is reported in [`TreeStats`]: depth, node count, leaves, the
//! largest leaf, the worst-case number of comparisons of one query (the
//! hyperplanes of the longest path plus every row of the leaf's candidates),
//! LPs and seconds of the construction.
//!
//! Queries read a layout built from the nodes ([`SearchTree`]'s `descent`):
//! one record per split with both children's links, and per leaf one
//! contiguous block of the rows its path has not already decided.

use std::collections::HashMap;
use std::time::Instant;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use serde_json::Value;

use empc::Tolerances;

use crate::error::RegionsError;
use crate::lp::{self, LpOutcome};
use crate::region::CriticalRegion;

/// The format tag of the tree inside a partition file (`search_tree`).
/// Version 2: leaves answer by the scan's deepest-region rule and hold the
/// regions widened across boundary facets. Version 1 trees (merged parallel
/// hyperplanes with different offsets, first-match leaves) are rejected.
pub const TREE_FORMAT: &str = "empc-search-tree-v2";

/// Hyperplanes within this many units of the last place of each other (in
/// the unit normal, and in the offset relative to its binade) share a pool
/// entry; the same many ulps are the thickness below which a region's piece
/// beyond a hyperplane counts as round-off (step 4). Rows of one geometric
/// facet computed by two regions differ by far less; distinct facets by far
/// more.
const POOL_ULPS: f64 = 4096.0;

/// Regions of a node sampled to score hyperplanes (step 3).
const SAMPLE_REGIONS: usize = 96;
/// Best-scored hyperplanes classified exactly per node (step 4).
const EXACT_TRIALS: usize = 8;
/// A guard on the depth; the progress rule of step 5 ends every path first
/// in practice (depth stays near log2 of the region count).
const MAX_DEPTH: usize = 128;

/// One node of the tree.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Node {
    /// Go to `le` when `a'theta <= b` for hyperplane `hyperplane`, else to `gt`.
    Split {
        hyperplane: usize,
        le: usize,
        gt: usize,
    },
    /// Candidate regions, tested in order.
    Leaf(Vec<usize>),
}

/// A hyperplane `a'theta = b` with `|a| = 1`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Hyperplane {
    pub a: Vec<f64>,
    pub b: f64,
}

/// Size and cost of a tree. Structural counts are recomputed when a tree is
/// read; `lps` and `build_seconds` are those of the construction.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct TreeStats {
    /// Distinct hyperplanes used by split nodes.
    pub hyperplanes: usize,
    pub nodes: usize,
    pub leaves: usize,
    /// Longest root-to-leaf path, in hyperplane comparisons.
    pub depth: usize,
    /// Most candidates in one leaf.
    pub max_leaf_regions: usize,
    /// Worst case over leaves of (hyperplanes on the path + rows of every
    /// candidate of the leaf): the most scalar comparisons of one query of
    /// the C evaluator, which tests every row. [`SearchTree::locate`] tests
    /// only the rows the path leaves open, so it stays within this bound.
    pub worst_case_comparisons: usize,
    /// LPs solved by the construction (boxes and exact side tests).
    pub lps: usize,
    pub build_seconds: f64,
}

/// A search tree with flat copies of the data a query touches.
#[derive(Debug, Clone, PartialEq)]
pub struct SearchTree {
    dim: usize,
    hyperplanes: Vec<Hyperplane>,
    nodes: Vec<Node>,
    stats: TreeStats,
    /// The descent: one record of `dim + 3` numbers per split in preorder
    /// (so a split's `le` child, when it is a split, is the next record):
    /// its hyperplane (a, then b) and, as bits, the links of its `le` and
    /// `gt` children. A link is a record's offset in `descent`, or
    /// [`LEAF_BIT`] | the offset of a leaf's block in `leaf_data`. Leaves
    /// take no record, so the last level of a query reads the leaf's block
    /// directly. One record is all a level reads. (Records that index a
    /// table of hyperplanes instead are 4x smaller but were slower: a
    /// second dependent load per level.)
    descent: Vec<f64>,
    /// The link of the root (`None` for an empty tree).
    root: Option<u64>,
    /// Leaf blocks: the count of candidates, then per candidate its region,
    /// the count of region rows its leaf's path does not already imply, and
    /// copies of those rows (`dim + 2` numbers each, as in `region_rows`).
    /// Counts and ids are stored as the bits of the f64. A block is one
    /// contiguous run of memory: a query reads no row through an index
    /// (rows reached by index into `region_rows` cost a dependent load
    /// each, and on a partition of thousands of regions a cache miss).
    leaf_data: Vec<f64>,
    /// Region rows, `dim + 2` numbers each (a, b, then the row's
    /// `Tolerances::row_scale`), region after region.
    region_rows: Vec<f64>,
    /// Per region row: the norm of its normal (0 for a constant row).
    region_norms: Vec<f64>,
    /// Start row of each region; one more entry than regions.
    region_start: Vec<u32>,
}

/// Marks a link to a leaf in the descent.
const LEAF_BIT: u64 = 1 << 63;

/// Which side of a hyperplane a region (within a node's cell) lies on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Side {
    Le,
    Gt,
    Both,
    /// The region does not meet the cell.
    Neither,
}

#[derive(Serialize, Deserialize)]
struct TreeJson {
    format: String,
    hyperplanes: Vec<Hyperplane>,
    nodes: Vec<Node>,
    #[serde(default)]
    stats: TreeStats,
}

fn format_error(field: impl Into<String>, reason: impl Into<String>) -> RegionsError {
    RegionsError::Format {
        field: format!("search_tree.{}", field.into()),
        reason: reason.into(),
    }
}

fn dot(a: &[f64], x: &[f64]) -> f64 {
    a.iter().zip(x).map(|(u, v)| u * v).sum()
}

/// `dot` with two accumulators: a shorter dependency chain in the descent,
/// where each level waits for the last. It rounds a few ulps differently
/// from a sequential sum (the C export's), far below the round-off
/// thickness ([`POOL_ULPS`]) the construction allows on either side of a
/// hyperplane.
fn dot_pairwise(a: &[f64], x: &[f64]) -> f64 {
    let (mut even, mut odd) = (0.0, 0.0);
    let mut pairs = a.chunks_exact(2).zip(x.chunks_exact(2));
    for (u, v) in pairs.by_ref() {
        even += u[0] * v[0];
        odd += u[1] * v[1];
    }
    if a.len() % 2 == 1 {
        even += a[a.len() - 1] * x[a.len() - 1];
    }
    even + odd
}

/// True when theta violates none of the rows (`dim + 2` numbers each: a,
/// b, the row's scale).
fn holds(rows: &[f64], dim: usize, theta: &[f64], tol: &Tolerances) -> bool {
    rows.chunks_exact(dim + 2).all(|row| {
        let slack = row[dim] - dot(&row[..dim], theta);
        !tol.is_violated(slack, row[dim + 1])
    })
}

impl SearchTree {
    /// Builds the tree of the given regions (their polytopes and ids as in
    /// the partition: `regions[i].id == i`).
    pub fn build(regions: &[CriticalRegion], tol: &Tolerances) -> Self {
        let start = Instant::now();
        let mut builder = Builder::new(regions, tol);
        let nodes = builder.run();
        let (hyperplanes, nodes) = compact(&builder.planes, builder.dim + 1, nodes);
        let mut tree = Self::assemble(regions, hyperplanes, nodes);
        tree.stats.lps = builder.lps;
        tree.stats.build_seconds = start.elapsed().as_secs_f64();
        tree
    }

    /// The tree from its parts, with flat copies and structural statistics.
    fn assemble(
        regions: &[CriticalRegion],
        hyperplanes: Vec<Hyperplane>,
        nodes: Vec<Node>,
    ) -> Self {
        let dim = regions.first().map_or_else(
            || hyperplanes.first().map_or(0, |h| h.a.len()),
            |r| r.polytope.dim(),
        );
        let mut region_rows = Vec::new();
        let mut region_norms = Vec::new();
        let mut region_start = vec![0u32];
        for r in regions {
            let poly = &r.polytope;
            for i in 0..poly.len() {
                let norm = poly.a.row(i).norm();
                region_rows.extend(poly.a.row(i).iter());
                region_rows.push(poly.b[i]);
                region_rows.push(Tolerances::row_scale(norm, poly.b[i]));
                region_norms.push(norm);
            }
            region_start.push(region_norms.len() as u32);
        }
        let (descent, root, leaf_data) = descent_layout(
            dim,
            &hyperplanes,
            &nodes,
            regions,
            &region_start,
            &region_rows,
        );
        let mut tree = Self {
            dim,
            hyperplanes,
            nodes,
            stats: TreeStats::default(),
            descent,
            root,
            leaf_data,
            region_rows,
            region_norms,
            region_start,
        };
        tree.stats = tree.structure_stats();
        tree
    }

    /// Depth, sizes and worst-case comparisons, from the nodes.
    fn structure_stats(&self) -> TreeStats {
        let mut stats = TreeStats {
            hyperplanes: self.hyperplanes.len(),
            nodes: self.nodes.len(),
            ..TreeStats::default()
        };
        if self.nodes.is_empty() {
            return stats;
        }
        let mut stack = vec![(0usize, 0usize)];
        while let Some((index, depth)) = stack.pop() {
            match &self.nodes[index] {
                Node::Split { le, gt, .. } => {
                    stack.push((*le, depth + 1));
                    stack.push((*gt, depth + 1));
                }
                Node::Leaf(ids) => {
                    stats.leaves += 1;
                    stats.depth = stats.depth.max(depth);
                    stats.max_leaf_regions = stats.max_leaf_regions.max(ids.len());
                    let rows: usize = ids.iter().map(|&id| self.region_rows_of(id).len()).sum();
                    stats.worst_case_comparisons = stats.worst_case_comparisons.max(depth + rows);
                }
            }
        }
        stats
    }

    fn region_rows_of(&self, id: usize) -> std::ops::Range<usize> {
        self.region_start[id] as usize..self.region_start[id + 1] as usize
    }

    /// Number of parameters.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// The hyperplanes, indexed by [`Node::Split::hyperplane`].
    pub fn hyperplanes(&self) -> &[Hyperplane] {
        &self.hyperplanes
    }

    /// The nodes; node 0 is the root and every child has a larger index than
    /// its parent.
    pub fn nodes(&self) -> &[Node] {
        &self.nodes
    }

    pub fn stats(&self) -> &TreeStats {
        &self.stats
    }

    /// The region holding theta (`theta.len() == dim`) by the scan's rule
    /// among the leaf's candidates: of those holding theta within
    /// `tol.primal_feasibility`, the one where theta lies deepest (the first
    /// on a tie). `None` when no candidate holds theta (theta outside the
    /// feasible parameter set). The tree covers the tolerance band of the
    /// `primal_feasibility` it was built with; a looser one at query time
    /// may answer `None` where the scan finds a region. Allocation-free.
    pub fn locate(&self, theta: &[f64], tol: &Tolerances) -> Option<usize> {
        debug_assert_eq!(theta.len(), self.dim);
        let dim = self.dim;
        let mut link = self.root?;
        // Two arms that each load their own link, so that the compiler
        // keeps a branch: a predicted branch lets the CPU fetch the next
        // levels before this dot product is done, a select would not.
        while link & LEAF_BIT == 0 {
            let at = link as usize;
            let record = &self.descent[at..at + dim + 3];
            if dot_pairwise(&record[..dim], theta) > record[dim] {
                link = record[dim + 2].to_bits();
                continue;
            }
            link = record[dim + 1].to_bits();
        }
        // Which candidates hold theta: only the rows the path leaves open
        // can be violated. Of two or more, the deepest (over all rows).
        let block = (link & !LEAF_BIT) as usize;
        let stride = dim + 2;
        let count = self.leaf_data[block].to_bits() as usize;
        let mut at = block + 1;
        let mut found: Option<(usize, usize, usize)> = None;
        for k in 0..count {
            let id = self.leaf_data[at].to_bits() as usize;
            let end = at + 2 + self.leaf_data[at + 1].to_bits() as usize * stride;
            if holds(&self.leaf_data[at + 2..end], dim, theta, tol) {
                if let Some((_, first, j)) = found {
                    return self.deepest(first, count - j, theta, tol);
                }
                found = Some((id, at, k));
            }
            at = end;
        }
        found.map(|(id, _, _)| id)
    }

    /// The scan's rule among the `count` leaf candidates from offset `at`
    /// in `leaf_data` (the first of which holds theta): the deepest, the
    /// first on a tie.
    fn deepest(
        &self,
        mut at: usize,
        count: usize,
        theta: &[f64],
        tol: &Tolerances,
    ) -> Option<usize> {
        let mut best: Option<(usize, f64)> = None;
        for _ in 0..count {
            let id = self.leaf_data[at].to_bits() as usize;
            if let Some(depth) = self.depth_in(id, theta, tol) {
                if best.is_none_or(|(_, d)| depth > d) {
                    best = Some((id, depth));
                }
            }
            at += 2 + self.leaf_data[at + 1].to_bits() as usize * (self.dim + 2);
        }
        best.map(|(id, _)| id)
    }

    /// The smallest scaled slack of theta in region `id` (as
    /// `Polytope::interior_distance`), or `None` when a row is violated
    /// beyond `tol.primal_feasibility` (as `Polytope::contains`).
    fn depth_in(&self, id: usize, theta: &[f64], tol: &Tolerances) -> Option<f64> {
        let stride = self.dim + 2;
        let mut depth = f64::INFINITY;
        for i in self.region_rows_of(id) {
            let row = &self.region_rows[i * stride..(i + 1) * stride];
            let slack = row[self.dim] - dot(&row[..self.dim], theta);
            if tol.is_violated(slack, row[self.dim + 1]) {
                return None;
            }
            let norm = self.region_norms[i];
            if norm > 0.0 {
                depth = depth.min(slack / norm);
            }
        }
        Some(depth)
    }

    /// The tree as the `search_tree` value of a partition file.
    pub fn to_value(&self) -> Value {
        let doc = TreeJson {
            format: TREE_FORMAT.into(),
            hyperplanes: self.hyperplanes.clone(),
            nodes: self.nodes.clone(),
            stats: self.stats.clone(),
        };
        serde_json::to_value(doc).expect("tree values are finite")
    }

    /// Reads the `search_tree` value of a partition file, checking the
    /// format tag, every index and every hyperplane against `regions`.
    pub fn from_value(
        value: Value,
        regions: &[CriticalRegion],
        p: usize,
    ) -> Result<Self, RegionsError> {
        match value.get("format") {
            Some(Value::String(s)) if s == TREE_FORMAT => {}
            Some(Value::String(s)) if s == "empc-search-tree-v1" => {
                return Err(format_error(
                    "format",
                    format!(
                        "\"{s}\" trees were built by a construction that merged parallel \
                         hyperplanes and can give wrong regions; rebuild with `empc export tree` \
                         (format \"{TREE_FORMAT}\")"
                    ),
                ))
            }
            Some(other) => {
                return Err(format_error(
                    "format",
                    format!("expected \"{TREE_FORMAT}\", got {other}"),
                ))
            }
            None => return Err(format_error("format", "missing")),
        }
        let doc: TreeJson =
            serde_json::from_value(value).map_err(|e| format_error("(object)", e.to_string()))?;
        for (i, h) in doc.hyperplanes.iter().enumerate() {
            if h.a.len() != p {
                return Err(format_error(
                    format!("hyperplanes[{i}].a"),
                    format!("{} entries, expected p = {p}", h.a.len()),
                ));
            }
            if !h.b.is_finite() || h.a.iter().any(|x| !x.is_finite()) {
                return Err(format_error(format!("hyperplanes[{i}]"), "not finite"));
            }
        }
        if doc.nodes.is_empty() {
            return Err(format_error(
                "nodes",
                "empty (a tree has at least its root)",
            ));
        }
        let count = doc.nodes.len();
        for (i, node) in doc.nodes.iter().enumerate() {
            match node {
                Node::Split { hyperplane, le, gt } => {
                    if *hyperplane >= doc.hyperplanes.len() {
                        return Err(format_error(
                            format!("nodes[{i}].split.hyperplane"),
                            format!(
                                "{hyperplane} out of range ({} hyperplanes)",
                                doc.hyperplanes.len()
                            ),
                        ));
                    }
                    for (name, child) in [("le", le), ("gt", gt)] {
                        if *child <= i || *child >= count {
                            return Err(format_error(
                                format!("nodes[{i}].split.{name}"),
                                format!("{child} must lie in ({i}, {count}): children follow their parent"),
                            ));
                        }
                    }
                }
                Node::Leaf(ids) => {
                    if let Some(bad) = ids.iter().find(|&&id| id >= regions.len()) {
                        return Err(format_error(
                            format!("nodes[{i}].leaf"),
                            format!("region {bad} does not exist ({} regions)", regions.len()),
                        ));
                    }
                }
            }
        }
        let mut tree = Self::assemble(regions, doc.hyperplanes, doc.nodes);
        tree.stats.lps = doc.stats.lps;
        tree.stats.build_seconds = doc.stats.build_seconds;
        Ok(tree)
    }
}

/// The query's layout of a tree (see [`SearchTree`]'s `descent`): the splits
/// in preorder with their hyperplanes and both links inline, and per leaf a
/// block of its candidates with the region rows that the leaf's path does
/// not imply. A row is implied when its hyperplane (unit, signed as the pool
/// signs it) is on the path, taken on the region's side: theta in the
/// leaf's cell then satisfies the row up to the pool's round-off, far
/// inside the scan's tolerance.
fn descent_layout(
    dim: usize,
    hyperplanes: &[Hyperplane],
    nodes: &[Node],
    regions: &[CriticalRegion],
    region_start: &[u32],
    region_rows: &[f64],
) -> (Vec<f64>, Option<u64>, Vec<f64>) {
    let stride = dim + 3;
    let row_stride = dim + 2;
    let bits = |n: usize| f64::from_bits(n as u64);
    let mut descent = Vec::new();
    let mut leaf_data = Vec::new();
    if nodes.is_empty() {
        return (descent, None, leaf_data);
    }
    // Every region row in the pool's form, once (a leaf compares each of
    // its rows with every hyperplane of its path).
    let units: Vec<Option<UnitRow>> = regions
        .iter()
        .flat_map(|r| {
            let poly = &r.polytope;
            (0..poly.len()).map(move |i| UnitRow::of(poly.a.row(i).iter().copied(), poly.b[i]))
        })
        .collect();
    let mut root = None;
    // Preorder: (node, path of (hyperplane, went le), the slot in `descent`
    // of the parent's link to it; `None` for the root).
    type Pending = (usize, Vec<(usize, bool)>, Option<usize>);
    let mut stack: Vec<Pending> = vec![(0, Vec::new(), None)];
    while let Some((index, path, slot)) = stack.pop() {
        let link = match &nodes[index] {
            Node::Split { hyperplane, le, gt } => {
                let at = descent.len();
                let h = &hyperplanes[*hyperplane];
                descent.extend_from_slice(&h.a);
                descent.push(h.b);
                descent.extend([0.0, 0.0]);
                let mut gt_path = path.clone();
                gt_path.push((*hyperplane, false));
                let mut le_path = path;
                le_path.push((*hyperplane, true));
                // The le child is placed next: the record after this one.
                stack.push((*gt, gt_path, Some(at + stride - 1)));
                stack.push((*le, le_path, Some(at + stride - 2)));
                at as u64
            }
            Node::Leaf(ids) => {
                let block = leaf_data.len();
                leaf_data.push(bits(ids.len()));
                for &id in ids {
                    leaf_data.push(bits(id));
                    let count_at = leaf_data.len();
                    leaf_data.push(0.0);
                    let mut open = 0;
                    for row in region_start[id] as usize..region_start[id + 1] as usize {
                        let implied = units[row].as_ref().is_some_and(|unit| {
                            path.iter()
                                .any(|&(h, went_le)| unit.implied_by(&hyperplanes[h], went_le))
                        });
                        if !implied {
                            leaf_data.extend_from_slice(
                                &region_rows[row * row_stride..(row + 1) * row_stride],
                            );
                            open += 1;
                        }
                    }
                    leaf_data[count_at] = bits(open);
                }
                LEAF_BIT | block as u64
            }
        };
        match slot {
            Some(slot) => descent[slot] = f64::from_bits(link),
            None => root = Some(link),
        }
    }
    (descent, root, leaf_data)
}

/// A region row `a'theta <= b` as the pool writes it: unit normal, signed so
/// that its largest component is positive, and whether the sign was kept.
struct UnitRow {
    a: Vec<f64>,
    b: f64,
    kept_sign: bool,
}

impl UnitRow {
    /// `None` for a row without a normal (it bounds nothing in theta).
    fn of(a: impl Iterator<Item = f64>, b: f64) -> Option<Self> {
        let mut a: Vec<f64> = a.collect();
        let norm = a.iter().map(|x| x * x).sum::<f64>().sqrt();
        if norm == 0.0 {
            return None;
        }
        let lead = (0..a.len())
            .max_by(|&j, &k| a[j].abs().total_cmp(&a[k].abs()))
            .unwrap_or(0);
        let sign = if a[lead] >= 0.0 { 1.0 } else { -1.0 };
        a.iter_mut().for_each(|x| *x *= sign / norm);
        Some(Self {
            a,
            b: sign * b / norm,
            kept_sign: sign > 0.0,
        })
    }

    /// True when the half-space of `h` (its `le` side when `went_le`, else
    /// its `gt` side) implies this row: the same hyperplane within the
    /// pool's round-off, the row's side taken (`le` when the row kept its
    /// sign, `gt` when it was flipped).
    fn implied_by(&self, h: &Hyperplane, went_le: bool) -> bool {
        let quantum = 2.0 * POOL_ULPS * f64::EPSILON;
        went_le == self.kept_sign
            && (self.b - h.b).abs() <= quantum * self.b.abs().max(1.0)
            && self
                .a
                .iter()
                .zip(&h.a)
                .all(|(x, y)| (x - y).abs() <= quantum)
    }
}

/// Keeps the hyperplanes that split nodes, renumbered in order of first use.
fn compact(pool: &[f64], stride: usize, nodes: Vec<Node>) -> (Vec<Hyperplane>, Vec<Node>) {
    let mut map: HashMap<usize, usize> = HashMap::new();
    let mut used = Vec::new();
    let nodes = nodes
        .into_iter()
        .map(|node| match node {
            Node::Split { hyperplane, le, gt } => {
                let next = map.len();
                let index = *map.entry(hyperplane).or_insert_with(|| {
                    used.push(hyperplane);
                    next
                });
                Node::Split {
                    hyperplane: index,
                    le,
                    gt,
                }
            }
            leaf => leaf,
        })
        .collect();
    let hyperplanes = used
        .iter()
        .map(|&h| Hyperplane {
            a: pool[h * stride..h * stride + stride - 1].to_vec(),
            b: pool[h * stride + stride - 1],
        })
        .collect();
    (hyperplanes, nodes)
}

/// A scored split: (larger child, total), hyperplane, the two children.
type Candidate = ((usize, usize), usize, Vec<usize>, Vec<usize>);

/// Construction state (module doc, steps 1-5).
struct Builder<'a> {
    regions: &'a [CriticalRegion],
    tol: &'a Tolerances,
    dim: usize,
    /// Pooled hyperplanes, `dim + 1` numbers each.
    planes: Vec<f64>,
    /// Per region: (pooled hyperplane, region lies on its `le` side), for
    /// rows that have a neighbour (a boundary facet is widened, so the
    /// region reaches past its own row there).
    own: Vec<Vec<(usize, bool)>>,
    /// Per region row: the norm of its normal (1 for a constant row) and
    /// its right-hand side divided by that norm, widened across a boundary
    /// facet by the scan's tolerance plus the LP's.
    rows: Vec<Vec<(f64, f64)>>,
    /// Per region: lower and upper corner of its (widened) bounding box.
    boxes: Vec<(Vec<f64>, Vec<f64>)>,
    lps: usize,
}

/// The pool key of a unit hyperplane: the normal on a grid of [`POOL_ULPS`]
/// ulps of 1, the offset on that grid times its binade (so that parallel
/// hyperplanes with different offsets never share a key).
fn pool_key(a: &[f64], b: f64) -> Vec<i64> {
    let quantum = POOL_ULPS * f64::EPSILON;
    let binade = b.abs().max(1.0).log2().ceil().exp2();
    a.iter()
        .map(|x| (x / quantum).round() as i64)
        .chain(std::iter::once((b / (quantum * binade)).round() as i64))
        .collect()
}

/// Round-off thickness at offset `b` (step 4).
fn round_off(b: f64) -> f64 {
    POOL_ULPS * f64::EPSILON * b.abs().max(1.0)
}

impl<'a> Builder<'a> {
    /// Steps 1 and 2: the hyperplane pool, the widened rows and the boxes.
    fn new(regions: &'a [CriticalRegion], tol: &'a Tolerances) -> Self {
        let dim = regions.first().map_or(0, |r| r.polytope.dim());
        let mut planes = Vec::new();
        let mut keys: HashMap<Vec<i64>, usize> = HashMap::new();
        let mut own = Vec::with_capacity(regions.len());
        let mut rows = Vec::with_capacity(regions.len());
        for r in regions {
            let poly = &r.polytope;
            let mut mine = Vec::with_capacity(poly.len());
            let mut scaled = Vec::with_capacity(poly.len());
            for i in 0..poly.len() {
                let norm = poly.a.row(i).norm();
                let boundary = r.neighbors.get(i).is_none_or(Option::is_none);
                let unit = if norm > 0.0 { norm } else { 1.0 };
                let mut rhs = poly.b[i] / unit;
                if boundary {
                    // What the scan accepts beyond the row, and the LP's own
                    // tolerance on top: a superset only costs candidates.
                    let scan = tol.primal_feasibility * Tolerances::row_scale(norm, poly.b[i]);
                    rhs += scan / unit + tol.lp_feasibility * rhs.abs().max(1.0);
                }
                scaled.push((unit, rhs));
                if norm <= tol.linear_independence {
                    continue;
                }
                let mut a: Vec<f64> = poly.a.row(i).iter().map(|x| x / norm).collect();
                let mut b = poly.b[i] / norm;
                let lead = (0..dim)
                    .max_by(|&j, &k| a[j].abs().total_cmp(&a[k].abs()))
                    .unwrap_or(0);
                let le = a[lead] >= 0.0;
                if !le {
                    a.iter_mut().for_each(|x| *x = -*x);
                    b = -b;
                }
                let next = planes.len() / (dim + 1);
                let index = *keys.entry(pool_key(&a, b)).or_insert_with(|| {
                    planes.extend_from_slice(&a);
                    planes.push(b);
                    next
                });
                if !boundary {
                    mine.push((index, le));
                }
            }
            mine.sort_unstable();
            // A hyperplane claimed on both sides (two rows a round-off apart)
            // tells nothing: the exact test decides.
            let mut claims: Vec<(usize, bool)> = Vec::with_capacity(mine.len());
            let mut k = 0;
            while k < mine.len() {
                let h = mine[k].0;
                let end = mine[k..].iter().take_while(|c| c.0 == h).count() + k;
                if mine[k..end].iter().all(|c| c.1 == mine[k].1) {
                    claims.push(mine[k]);
                }
                k = end;
            }
            own.push(claims);
            rows.push(scaled);
        }
        let boxes: Vec<(Vec<f64>, Vec<f64>, usize)> = regions
            .par_iter()
            .zip(&rows)
            .map(|(r, scaled)| bounding_box(r, scaled, tol))
            .collect();
        let lps = boxes.iter().map(|b| b.2).sum();
        Self {
            regions,
            tol,
            dim,
            planes,
            own,
            rows,
            boxes: boxes.into_iter().map(|(lo, hi, _)| (lo, hi)).collect(),
            lps,
        }
    }

    fn plane(&self, h: usize) -> (&[f64], f64) {
        let s = self.dim + 1;
        (
            &self.planes[h * s..h * s + self.dim],
            self.planes[h * s + self.dim],
        )
    }

    /// The cheap tests of steps 3 and 4: own row, then box (which holds the
    /// widened region with a margin, so a side it clears is certain).
    /// `None` when inconclusive.
    fn cheap_side(&self, region: usize, h: usize) -> Option<Side> {
        if let Ok(k) = self.own[region].binary_search_by_key(&h, |&(p, _)| p) {
            return Some(if self.own[region][k].1 {
                Side::Le
            } else {
                Side::Gt
            });
        }
        let (a, b) = self.plane(h);
        let (lo, hi) = &self.boxes[region];
        let (mut min, mut max) = (0.0, 0.0);
        for j in 0..self.dim {
            if a[j] == 0.0 {
                continue;
            }
            let (u, v) = (a[j] * lo[j], a[j] * hi[j]);
            min += u.min(v);
            max += u.max(v);
        }
        if max <= b - round_off(b) {
            Some(Side::Le)
        } else if min > b + round_off(b) {
            Some(Side::Gt)
        } else {
            None
        }
    }

    /// Step 4: the exact side of a (widened) region within the cell given by
    /// `path`: a side counts when the region's part there is thicker than
    /// round-off.
    fn exact_side(&self, region: usize, h: usize, path: &[(usize, bool)], lps: &mut usize) -> Side {
        if let Some(side) = self.cheap_side(region, h) {
            return side;
        }
        let (a, b) = self.plane(h);
        let poly = &self.regions[region].polytope;
        let scaled = &self.rows[region];
        let rows = poly.len();
        let entry = |j: usize, r: usize| -> f64 {
            if j < rows {
                poly.a[(j, r)] / scaled[j].0
            } else {
                let (h2, le) = path[j - rows];
                let v = self.plane(h2).0[r];
                if le {
                    v
                } else {
                    -v
                }
            }
        };
        let rhs = |j: usize| -> f64 {
            if j < rows {
                scaled[j].1
            } else {
                let (h2, le) = path[j - rows];
                let v = self.plane(h2).1;
                if le {
                    v
                } else {
                    -v
                }
            }
        };
        let m = rows + path.len();
        let mut extreme = |sign: f64| -> Option<f64> {
            *lps += 1;
            let c: Vec<f64> = a.iter().map(|x| sign * x).collect();
            match lp::minimize_with(&c, m, entry, rhs, self.tol.lp_feasibility) {
                LpOutcome::Optimal { value, .. } => Some(sign * value),
                LpOutcome::Unbounded => Some(-sign * f64::INFINITY),
                LpOutcome::Infeasible => None,
            }
        };
        let Some(min) = extreme(1.0) else {
            return Side::Neither;
        };
        let Some(max) = extreme(-1.0) else {
            return Side::Neither;
        };
        let eps = round_off(b);
        match (min < b - eps, max > b + eps) {
            (true, false) => Side::Le,
            (false, true) => Side::Gt,
            _ => Side::Both,
        }
    }

    /// Step 4 for all candidates: the two children's regions.
    fn split(
        &self,
        candidates: &[usize],
        h: usize,
        path: &[(usize, bool)],
    ) -> (Vec<usize>, Vec<usize>, usize) {
        let sides: Vec<(Side, usize)> = candidates
            .par_iter()
            .map(|&r| {
                let mut lps = 0;
                (self.exact_side(r, h, path, &mut lps), lps)
            })
            .collect();
        let (mut le, mut gt) = (Vec::new(), Vec::new());
        let mut lps = 0;
        for (&r, &(side, n)) in candidates.iter().zip(&sides) {
            lps += n;
            match side {
                Side::Le => le.push(r),
                Side::Gt => gt.push(r),
                Side::Both => {
                    le.push(r);
                    gt.push(r);
                }
                Side::Neither => {}
            }
        }
        (le, gt, lps)
    }

    /// Steps 3-5 for every node, depth first; returns the nodes.
    fn run(&mut self) -> Vec<Node> {
        let all: Vec<usize> = (0..self.regions.len()).collect();
        let mut nodes = vec![Node::Leaf(Vec::new())];
        let mut stack = vec![(0usize, all, Vec::<(usize, bool)>::new())];
        while let Some((index, candidates, path)) = stack.pop() {
            let choice = if candidates.len() <= 1 || path.len() >= MAX_DEPTH {
                None
            } else {
                self.choose(&candidates, &path)
            };
            let Some((h, le, gt)) = choice else {
                nodes[index] = Node::Leaf(candidates);
                continue;
            };
            let (le_index, gt_index) = (nodes.len(), nodes.len() + 1);
            nodes.push(Node::Leaf(Vec::new()));
            nodes.push(Node::Leaf(Vec::new()));
            nodes[index] = Node::Split {
                hyperplane: h,
                le: le_index,
                gt: gt_index,
            };
            let mut le_path = path.clone();
            le_path.push((h, true));
            let mut gt_path = path;
            gt_path.push((h, false));
            stack.push((gt_index, gt, gt_path));
            stack.push((le_index, le, le_path));
        }
        nodes
    }

    /// Steps 3-5 at one node: the hyperplane and the two children's regions,
    /// or `None` when no hyperplane makes progress.
    fn choose(
        &mut self,
        candidates: &[usize],
        path: &[(usize, bool)],
    ) -> Option<(usize, Vec<usize>, Vec<usize>)> {
        let n = candidates.len();
        let stride = n.div_ceil(SAMPLE_REGIONS).max(1);
        let sample: Vec<usize> = candidates.iter().step_by(stride).copied().collect();
        let mut pool: Vec<usize> = sample
            .iter()
            .flat_map(|&r| self.own[r].iter().map(|&(h, _)| h))
            .filter(|h| !path.iter().any(|(p, _)| p == h))
            .collect();
        pool.sort_unstable();
        pool.dedup();
        if pool.is_empty() {
            return None;
        }
        // Rank the whole pool by the cheap tests and classify the best few
        // exactly. (Classifying every pair at small nodes cost most of the
        // construction's LPs for trees no smaller.)
        let mut scored: Vec<((usize, usize), usize)> = pool
            .iter()
            .map(|&h| {
                let (mut le, mut gt) = (0, 0);
                for &r in &sample {
                    match self.cheap_side(r, h) {
                        Some(Side::Le) => le += 1,
                        Some(Side::Gt) => gt += 1,
                        _ => {
                            le += 1;
                            gt += 1;
                        }
                    }
                }
                ((le.max(gt), le + gt), h)
            })
            .collect();
        scored.sort_unstable();
        let mut best: Option<Candidate> = None;
        for &(_, h) in scored.iter().take(EXACT_TRIALS) {
            let (le, gt, lps) = self.split(candidates, h, path);
            self.lps += lps;
            let score = (le.len().max(gt.len()), le.len() + gt.len());
            if score.0 < n && best.as_ref().is_none_or(|b| score < b.0) {
                best = Some((score, h, le, gt));
            }
        }
        best.map(|(_, h, le, gt)| (h, le, gt))
    }
}

/// Step 2: the bounding box of a region by 2p LPs over its unit rows,
/// widened across boundary facets (infinite where the region is unbounded),
/// and the LP count.
fn bounding_box(
    region: &CriticalRegion,
    scaled: &[(f64, f64)],
    tol: &Tolerances,
) -> (Vec<f64>, Vec<f64>, usize) {
    let poly = &region.polytope;
    let p = poly.dim();
    let mut lo = vec![f64::NEG_INFINITY; p];
    let mut hi = vec![f64::INFINITY; p];
    let mut c = vec![0.0; p];
    for j in 0..p {
        for sign in [1.0, -1.0] {
            c[j] = sign;
            let outcome = lp::minimize_with(
                &c,
                poly.len(),
                |i, k| poly.a[(i, k)] / scaled[i].0,
                |i| scaled[i].1,
                tol.lp_feasibility,
            );
            // Widened by the LP tolerance, so that the box holds the region.
            if let LpOutcome::Optimal { value, .. } = outcome {
                let margin = tol.lp_feasibility * value.abs().max(1.0);
                if sign > 0.0 {
                    lo[j] = value - margin;
                } else {
                    hi[j] = -value + margin;
                }
            }
        }
        c[j] = 0.0;
    }
    (lo, hi, 2 * p)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::explore::{explore, ExploreOptions};
    use crate::partition::Partition;
    use empc::{Mpqp, MpqpData};
    use empc_testkit::Rng;
    use nalgebra::{DMatrix, DVector};

    /// min 1/2|z|^2 - theta'z s.t. G z <= 1 with `rows` seeded rows
    /// of G, theta in [-2, 2]^p: many regions of varied shape.
    fn partition(p: usize, rows: usize) -> Partition {
        let mut rng = empc_testkit::rng(0x9e37_79b9_7f4a_7c15);
        let g = DMatrix::from_fn(rows, p, |_, _| rng.random_range(-1.0..1.0));
        let mut theta_a = DMatrix::zeros(2 * p, p);
        for j in 0..p {
            theta_a[(2 * j, j)] = 1.0;
            theta_a[(2 * j + 1, j)] = -1.0;
        }
        let data = MpqpData {
            h: DMatrix::identity(p, p),
            f: DVector::zeros(p),
            f_theta: -DMatrix::identity(p, p),
            g,
            w: DVector::from_element(rows, 1.0),
            s_theta: DMatrix::zeros(rows, p),
            equalities: vec![],
            theta_a,
            theta_b: DVector::from_element(2 * p, 2.0),
        };
        let qp = Mpqp::new(data, &Tolerances::default()).unwrap();
        explore(&qp, &ExploreOptions::default()).unwrap()
    }

    /// The tree and the scan agree on seeded points of a box that reaches
    /// beyond the parameter set (so both "inside" and "outside" occur).
    fn agrees_with_the_scan(part: &Partition, tree: &SearchTree, seed: u64) {
        let tol = Tolerances::default();
        let p = tree.dim();
        let mut rng = empc_testkit::rng(seed);
        let mut outside = 0;
        for _ in 0..2000 {
            let theta = DVector::from_fn(p, |_, _| rng.random_range(-2.5..2.5));
            let scan = part.locate_linear(&theta, &tol);
            let found = tree.locate(theta.as_slice(), &tol);
            assert_eq!(scan.is_some(), found.is_some(), "theta {theta}");
            match (scan, found) {
                (Some(a), Some(b)) => {
                    let za = part.regions[a].primal(&theta);
                    let zb = part.regions[b].primal(&theta);
                    assert!(
                        (za - zb).amax() <= 1e-9,
                        "theta {theta}: regions {a} and {b}"
                    );
                }
                _ => outside += 1,
            }
        }
        assert!(outside > 0 && outside < 2000, "{outside} of 2000 outside");
    }

    #[test]
    fn tree_agrees_with_the_scan_in_two_and_three_dimensions() {
        let tol = Tolerances::default();
        for (p, rows, seed) in [(2, 8, 1), (3, 10, 2)] {
            let part = partition(p, rows);
            assert!(part.regions.len() > 8, "{} regions", part.regions.len());
            let tree = SearchTree::build(&part.regions, &tol);
            let stats = tree.stats();
            assert_eq!(stats.nodes, tree.nodes().len());
            assert_eq!(stats.leaves * 2 - 1, stats.nodes, "a full binary tree");
            assert!(stats.depth < part.regions.len(), "{stats:?}");
            assert!(stats.worst_case_comparisons >= stats.depth);
            agrees_with_the_scan(&part, &tree, seed);
        }
    }

    #[test]
    fn stored_tree_reads_back_and_bad_indices_are_named() {
        let tol = Tolerances::default();
        let mut part = partition(2, 6);
        part.build_tree(&tol);
        let text = part.to_json();
        let back = Partition::from_json(&text, &tol).unwrap();
        let (a, b) = (part.tree.as_ref().unwrap(), back.tree.as_ref().unwrap());
        assert_eq!(a.nodes(), b.nodes());
        assert_eq!(a.stats(), b.stats());
        let theta = DVector::from_vec(vec![0.3, -0.2]);
        assert_eq!(
            part.evaluate(&theta, &tol).unwrap().z,
            back.evaluate(&theta, &tol).unwrap().z
        );
        let field_of = |value: Value| match Partition::from_json(&value.to_string(), &tol) {
            Err(RegionsError::Format { field, .. }) => field,
            other => panic!("expected a format error, got {other:?}"),
        };
        let mut value = part.to_value();
        value["search_tree"]["format"] = serde_json::json!("empc-search-tree-v0");
        assert_eq!(field_of(value), "search_tree.format");
        let mut value = part.to_value();
        value["search_tree"]["nodes"][0] =
            serde_json::json!({"split": {"hyperplane": 0, "le": 0, "gt": 1}});
        assert_eq!(field_of(value), "search_tree.nodes[0].split.le");
        let mut value = part.to_value();
        let last = value["search_tree"]["nodes"].as_array().unwrap().len() - 1;
        value["search_tree"]["nodes"][last] = serde_json::json!({"leaf": [999]});
        assert_eq!(field_of(value), format!("search_tree.nodes[{last}].leaf"));
    }

    #[test]
    fn outside_the_feasible_set_is_none() {
        let tol = Tolerances::default();
        let mut part = partition(2, 4);
        part.build_tree(&tol);
        assert!(part
            .evaluate(&DVector::from_vec(vec![3.0, 0.0]), &tol)
            .is_none());
        let inside = part
            .evaluate(&DVector::from_vec(vec![0.0, 0.0]), &tol)
            .unwrap();
        assert!(inside.z.amax() <= 1e-12, "z = theta = 0 at the origin");
    }
}
