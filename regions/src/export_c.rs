//! The explicit law as C: a header-only, C99, allocation-free evaluator.
//!
//! The header holds the search tree ([`crate::tree`]) and every region's
//! rows and affine law `z = K theta + k` as `static const` arrays, and one
//! function
//!
//! ```c
//! static inline int PREFIX_evaluate(const PREFIX_real theta[PREFIX_N_PARAMS],
//!                                   PREFIX_real z[PREFIX_N_OUTPUTS]);
//! ```
//!
//! that walks the tree (one dot product of length p per level), tests the
//! leaf's candidate regions, writes z of the one where theta lies deepest
//! and returns its index (>= 0), or `PREFIX_OUTSIDE` (-1, z untouched) when
//! no candidate holds theta (theta outside the feasible parameter set). The
//! logic is that of [`SearchTree::locate`]: the same arithmetic in the same
//! order, each row carrying its containment limit (`-primal_feasibility *
//! row_scale`, the most negative slack accepted; with `float`, the
//! tolerance is at least `f32::EPSILON`) and its norm (depth is slack over
//! norm).

use std::fmt::Write;

use empc::Tolerances;

use crate::partition::Partition;
use crate::tree::{Node, SearchTree};

/// Options of [`c_header`].
#[derive(Debug, Clone, PartialEq)]
pub struct CExport {
    /// Emit `float` instead of `double`.
    pub float: bool,
    /// Prefix of every identifier (a C identifier; see [`valid_prefix`]).
    pub prefix: String,
}

impl Default for CExport {
    fn default() -> Self {
        Self {
            float: false,
            prefix: "mpc_law".into(),
        }
    }
}

/// True when `prefix` is a C identifier that cannot clash with reserved
/// names (ASCII letter first, then letters, digits, underscores).
pub fn valid_prefix(prefix: &str) -> bool {
    let mut chars = prefix.chars();
    chars.next().is_some_and(|c| c.is_ascii_alphabetic())
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

struct Writer<'a> {
    out: String,
    float: bool,
    prefix: &'a str,
}

impl Writer<'_> {
    /// A literal that parses back to the same `double` (shortest round-trip
    /// form), or to the nearest `float`.
    fn real(&self, x: f64) -> String {
        if self.float {
            format!("{:e}f", x as f32)
        } else {
            format!("{x:e}")
        }
    }

    /// `static const TYPE PREFIX_NAME[DIMS] = { rows };`, one row a line;
    /// an empty array gets one zero row (C forbids empty arrays).
    fn array(&mut self, ty: &str, name: &str, dims: &str, rows: Vec<String>, zero: &str) {
        let rows = if rows.is_empty() {
            vec![zero.to_string()]
        } else {
            rows
        };
        let _ = writeln!(
            self.out,
            "static const {ty} {}_{name}{dims} = {{",
            self.prefix
        );
        let last = rows.len() - 1;
        for (i, row) in rows.iter().enumerate() {
            let _ = writeln!(self.out, "    {row}{}", if i == last { "" } else { "," });
        }
        self.out.push_str("};\n\n");
    }

    fn reals(&self, values: impl Iterator<Item = f64>) -> String {
        let v: Vec<String> = values.map(|x| self.real(x)).collect();
        format!("{{{}}}", v.join(", "))
    }
}

/// The header text for a partition and its tree (built from `partition`).
pub fn c_header(
    partition: &Partition,
    tree: &SearchTree,
    options: &CExport,
    tol: &Tolerances,
) -> String {
    let p = partition.problem.problem.p();
    let n = partition.problem.problem.n();
    let count = partition.regions.len();
    let prefix = options.prefix.as_str();
    let upper = prefix.to_ascii_uppercase();
    let real = format!("{prefix}_real");
    let stats = tree.stats();
    let mut w = Writer {
        out: String::new(),
        float: options.float,
        prefix,
    };

    // 1. Preamble: what the file is and how to call it.
    let _ = write!(
        w.out,
        "/* {prefix}.h: the explicit MPC law of `{name}` ({count} regions, p = {p} parameters,\n\
         \x20* n = {n} outputs), written by empc {version} (`empc export c`). Header-only C99,\n\
         \x20* no allocation, no library calls.\n\
         \x20*\n\
         \x20*   int {prefix}_evaluate(const {real} theta[{upper}_N_PARAMS], {real} z[{upper}_N_OUTPUTS]);\n\
         \x20*\n\
         \x20* writes z = K theta + k of the region holding theta and returns that region's index\n\
         \x20* (>= 0, as in the partition file), or {upper}_OUTSIDE (-1, z untouched) when theta lies\n\
         \x20* outside the feasible parameter set.\n\
         \x20*\n\
         \x20* Point location: binary search tree over {planes} hyperplanes, {nodes} nodes, depth {depth};\n\
         \x20* at most {worst} comparisons per call (tree levels plus the rows of the leaf's regions).\n\
         \x20*/\n\
         #ifndef {upper}_H\n#define {upper}_H\n\n\
         #define {upper}_N_PARAMS {p}\n#define {upper}_N_OUTPUTS {n}\n#define {upper}_N_REGIONS {count}\n\
         #define {upper}_OUTSIDE (-1)\n\n\
         typedef {ty} {real};\n\n",
        name = partition.problem.name,
        version = env!("CARGO_PKG_VERSION"),
        planes = stats.hyperplanes,
        nodes = stats.nodes,
        depth = stats.depth,
        worst = stats.worst_case_comparisons,
        ty = if options.float { "float" } else { "double" },
    );

    // 2. The tree: hyperplanes and nodes.
    let planes: Vec<String> = tree
        .hyperplanes()
        .iter()
        .map(|h| w.reals(h.a.iter().copied().chain(std::iter::once(h.b))))
        .collect();
    let zero_row = w.reals(std::iter::repeat_n(0.0, p + 1));
    w.array(
        &real,
        "planes",
        &format!("[{}][{}]", planes.len().max(1), p + 1),
        planes,
        &zero_row,
    );
    let mut leaf_regions = Vec::new();
    let nodes: Vec<String> = tree
        .nodes()
        .iter()
        .map(|node| match node {
            Node::Split { hyperplane, le, gt } => format!("{{{hyperplane}, {le}, {gt}}}"),
            Node::Leaf(ids) => {
                let from = leaf_regions.len();
                leaf_regions.extend(ids.iter().map(|id| id.to_string()));
                format!("{{-1, {from}, {}}}", leaf_regions.len())
            }
        })
        .collect();
    w.out.push_str("/* Per node: hyperplane (-1 for a leaf), then the child for a'theta <= b and the\n * child otherwise; for a leaf, the range of its candidates in _leaf_regions. */\n");
    w.array(
        "int",
        "nodes",
        &format!("[{}][3]", nodes.len()),
        nodes,
        "{-1, 0, 0}",
    );
    let leaf_count = leaf_regions.len().max(1);
    w.array(
        "int",
        "leaf_regions",
        &format!("[{leaf_count}]"),
        leaf_regions,
        "0",
    );

    // 3. The regions: rows with their limits and norms, then the laws.
    let tolerance = if options.float {
        tol.primal_feasibility.max(f64::from(f32::EPSILON))
    } else {
        tol.primal_feasibility
    };
    let mut starts = vec!["0".to_string()];
    let mut rows = Vec::new();
    for r in &partition.regions {
        let poly = &r.polytope;
        for i in 0..poly.len() {
            let norm = poly.a.row(i).norm();
            let limit = -tolerance * Tolerances::row_scale(norm, poly.b[i]);
            rows.push(
                w.reals(
                    poly.a
                        .row(i)
                        .iter()
                        .copied()
                        .chain([poly.b[i], limit, norm]),
                ),
            );
        }
        starts.push(rows.len().to_string());
    }
    w.out.push_str("/* Region r is { theta : a'theta <= b } over rows _region_start[r] .. _region_start[r + 1] - 1;\n * a row is {a, b, limit, |a|}: theta is held when b - a'theta >= limit on every row. */\n");
    w.array(
        "int",
        "region_start",
        &format!("[{}]", count + 1),
        starts,
        "0",
    );
    let row_count = rows.len().max(1);
    let zero_region_row = w.reals(std::iter::repeat_n(0.0, p + 3));
    w.array(
        &real,
        "region_rows",
        &format!("[{row_count}][{}]", p + 3),
        rows,
        &zero_region_row,
    );
    let gains: Vec<String> = partition
        .regions
        .iter()
        .map(|r| {
            let lines: Vec<String> = (0..n)
                .map(|i| w.reals(r.law.gain.row(i).iter().copied()))
                .collect();
            format!("{{{}}}", lines.join(", "))
        })
        .collect();
    let zero_gain = format!(
        "{{{}}}",
        vec![w.reals(std::iter::repeat_n(0.0, p)); n].join(", ")
    );
    w.array(
        &real,
        "gain",
        &format!("[{}][{n}][{p}]", count.max(1)),
        gains,
        &zero_gain,
    );
    let offsets: Vec<String> = partition
        .regions
        .iter()
        .map(|r| w.reals(r.law.offset.iter().copied()))
        .collect();
    let zero_offset = w.reals(std::iter::repeat_n(0.0, n));
    w.array(
        &real,
        "offset",
        &format!("[{}][{n}]", count.max(1)),
        offsets,
        &zero_offset,
    );

    // 4. The evaluator.
    let _ = write!(
        w.out,
        "static inline int {prefix}_evaluate(const {real} theta[{upper}_N_PARAMS], {real} z[{upper}_N_OUTPUTS])\n\
         {{\n\
         \x20   int node = 0;\n\
         \x20   int k, i, j;\n\
         \x20   int best = {upper}_OUTSIDE, best_bounded = 0;\n\
         \x20   {real} s, best_depth = 0;\n\
         \x20   /* 1. Descend the tree. */\n\
         \x20   while ({prefix}_nodes[node][0] >= 0) {{\n\
         \x20       const {real} *h = {prefix}_planes[{prefix}_nodes[node][0]];\n\
         \x20       s = 0;\n\
         \x20       for (j = 0; j < {upper}_N_PARAMS; ++j) {{\n\
         \x20           s += h[j] * theta[j];\n\
         \x20       }}\n\
         \x20       node = s <= h[{upper}_N_PARAMS] ? {prefix}_nodes[node][1] : {prefix}_nodes[node][2];\n\
         \x20   }}\n\
         \x20   /* 2. Of the leaf's candidates holding theta, the one where theta lies deepest\n\
         \x20    * (the smallest slack over norm; unbounded when no row has a normal). */\n\
         \x20   for (k = {prefix}_nodes[node][1]; k < {prefix}_nodes[node][2]; ++k) {{\n\
         \x20       const int r = {prefix}_leaf_regions[k];\n\
         \x20       int inside = 1, bounded = 0;\n\
         \x20       {real} depth = 0;\n\
         \x20       for (i = {prefix}_region_start[r]; inside && i < {prefix}_region_start[r + 1]; ++i) {{\n\
         \x20           const {real} *row = {prefix}_region_rows[i];\n\
         \x20           s = 0;\n\
         \x20           for (j = 0; j < {upper}_N_PARAMS; ++j) {{\n\
         \x20               s += row[j] * theta[j];\n\
         \x20           }}\n\
         \x20           s = row[{upper}_N_PARAMS] - s;\n\
         \x20           if (s < row[{upper}_N_PARAMS + 1]) {{\n\
         \x20               inside = 0;\n\
         \x20           }} else if (row[{upper}_N_PARAMS + 2] > 0) {{\n\
         \x20               s = s / row[{upper}_N_PARAMS + 2];\n\
         \x20               if (!bounded || s < depth) {{\n\
         \x20                   depth = s;\n\
         \x20                   bounded = 1;\n\
         \x20               }}\n\
         \x20           }}\n\
         \x20       }}\n\
         \x20       if (inside && (best < 0 || (best_bounded && (!bounded || depth > best_depth)))) {{\n\
         \x20           best = r;\n\
         \x20           best_bounded = bounded;\n\
         \x20           best_depth = depth;\n\
         \x20       }}\n\
         \x20   }}\n\
         \x20   if (best < 0) {{\n\
         \x20       return {upper}_OUTSIDE;\n\
         \x20   }}\n\
         \x20   /* 3. Its law. */\n\
         \x20   for (i = 0; i < {upper}_N_OUTPUTS; ++i) {{\n\
         \x20       s = 0;\n\
         \x20       for (j = 0; j < {upper}_N_PARAMS; ++j) {{\n\
         \x20           s += {prefix}_gain[best][i][j] * theta[j];\n\
         \x20       }}\n\
         \x20       z[i] = s + {prefix}_offset[best][i];\n\
         \x20   }}\n\
         \x20   return best;\n\
         }}\n\n#endif /* {upper}_H */\n",
    );
    w.out
}
