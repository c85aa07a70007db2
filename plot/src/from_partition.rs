//! A [`PartitionScene`] from a computed [`Partition`]: each critical region
//! as a polygon (its ordered vertices for p = 2, or for a slice through a
//! point theta* the region intersected with the plane of two coordinates),
//! the parameter set's outline, the infeasible part of the parameter set
//! (the set minus the convex hull of the regions: the feasible parameters
//! form a convex set that the regions cover), the adjacency from the
//! regions' facet neighbours, labels by id or active set, and a scalar per
//! region for scalar colouring. Axis names and units come from the problem
//! file's `meta.names` (as `empc condense` writes them) when present.
//!
//! A slice keeps the rows `A theta <= b` of a region with every coordinate
//! but i and j fixed at theta*: `A_i x + A_j y <= b - sum_k A_k theta*_k`.

use empc::MpqpFile;
use nalgebra::DVector;

use super::geometry::{self, Point};
use super::scene::padded_bounds;
use super::{Cell, ColorMode, PartitionScene, PlotError, Shading};
use empc_regions::Partition;
use empc_regions::Polytope;

/// How regions are labelled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LabelMode {
    /// The region id.
    #[default]
    Id,
    /// The active set, `{0, 4, 7}`.
    ActiveSet,
    None,
}

/// The scalar a region is coloured by.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ColorBy {
    /// Palette colours, neighbours differ.
    #[default]
    Region,
    /// The optimal cost at the region's representative point.
    Cost,
    /// Entry `k` of the optimal z (the first input u0 for k = 0).
    Input(usize),
    /// The number of active rows.
    ActiveCount,
}

/// A plane through theta* spanned by coordinates i and j.
#[derive(Debug, Clone, PartialEq)]
pub struct Slice {
    pub axes: (usize, usize),
    pub at: DVector<f64>,
}

/// How to build the scene.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SceneOptions {
    pub label: LabelMode,
    pub color: ColorBy,
    /// Required for p > 2; for p = 2, None draws the whole plane.
    pub slice: Option<Slice>,
    /// Overrides the title (default: the problem's name and region count).
    pub title: Option<String>,
}

impl SceneOptions {
    /// The colour mode for [`super::PlotOptions`], with the colour bar's
    /// title.
    pub fn color_mode(&self, problem: &MpqpFile) -> ColorMode {
        match self.color {
            ColorBy::Region => ColorMode::Region,
            ColorBy::Cost => ColorMode::Value {
                name: "optimal cost".into(),
            },
            ColorBy::ActiveCount => ColorMode::Value {
                name: "active constraints".into(),
            },
            ColorBy::Input(k) => {
                let name = meta_name(problem, "inputs", "input_units", k)
                    .map_or(format!("z[{k}]"), |n| format!("z[{k}]: {n}"));
                ColorMode::Value { name }
            }
        }
    }
}

/// `names.<key>[k]` with its unit from `meta`, e.g. `queue 1 (N-S) [veh]`.
fn meta_name(problem: &MpqpFile, key: &str, unit_key: &str, k: usize) -> Option<String> {
    let names = problem.meta.as_ref()?.get("names")?;
    let name = names.get(key)?.get(k)?.as_str()?;
    Some(
        match names
            .get(unit_key)
            .and_then(|u| u.get(k))
            .and_then(|u| u.as_str())
        {
            Some(unit) if !unit.is_empty() => format!("{name} [{unit}]"),
            _ => name.to_string(),
        },
    )
}

/// The axis label of parameter coordinate i.
fn axis_label(problem: &MpqpFile, i: usize) -> String {
    match meta_name(problem, "states", "state_units", i) {
        Some(name) => format!("\u{3b8}{}: {name}", i + 1),
        None => format!("\u{3b8}{}", i + 1),
    }
}

/// What each row of G means: the problem's `meta.row_labels` when it has one
/// per row (files of `empc condense` and `empc example`), else the row's
/// inequality written out, `-0.48 z1 + z2 <= 102 - θ1` (as the teaching
/// page words it).
pub fn row_meanings(problem: &MpqpFile) -> Vec<String> {
    let qp = &problem.problem;
    let labels: Option<Vec<String>> = problem
        .meta
        .as_ref()
        .and_then(|m| m.get("row_labels"))
        .and_then(|l| l.as_array())
        .filter(|l| l.len() == qp.m())
        .and_then(|l| l.iter().map(|v| v.as_str().map(String::from)).collect());
    if let Some(labels) = labels {
        return labels;
    }
    let theta_name =
        |j: usize| meta_name(problem, "states", "", j).unwrap_or(format!("\u{3b8}{}", j + 1));
    let z_name = |j: usize| format!("z{}", j + 1);
    (0..qp.m())
        .map(|i| {
            let g: Vec<f64> = qp.g().row(i).iter().copied().collect();
            let s: Vec<f64> = qp.s_theta().row(i).iter().copied().collect();
            let lhs = linear_text(&g, &z_name, 4).unwrap_or_else(|| "0".into());
            let w = qp.w()[i];
            let rhs = match linear_text(&s, &theta_name, 3) {
                None => short_number(w),
                Some(param) if w == 0.0 => param,
                Some(param) => match param.strip_prefix('-') {
                    Some(rest) => format!("{} - {rest}", short_number(w)),
                    None => format!("{} + {param}", short_number(w)),
                },
            };
            let op = if qp.equality_rows().any(|e| e == i) {
                "="
            } else {
                "<="
            };
            format!("{lhs} {op} {rhs}")
        })
        .collect()
}

/// At most `limit` terms `c1 v1 + c2 v2 ...`, signs folded in, unit
/// coefficients left out; None when every coefficient is (nearly) zero.
fn linear_text(coeffs: &[f64], name: &dyn Fn(usize) -> String, limit: usize) -> Option<String> {
    let terms: Vec<(usize, f64)> = coeffs
        .iter()
        .copied()
        .enumerate()
        .filter(|(_, c)| c.abs() > 1e-12)
        .collect();
    if terms.is_empty() {
        return None;
    }
    let mut text = String::new();
    for (k, &(j, c)) in terms.iter().take(limit).enumerate() {
        text.push_str(match (k == 0, c < 0.0) {
            (true, true) => "-",
            (true, false) => "",
            (false, true) => " - ",
            (false, false) => " + ",
        });
        if (c.abs() - 1.0).abs() > 1e-12 {
            text.push_str(&short_number(c.abs()));
            text.push(' ');
        }
        text.push_str(&name(j));
    }
    if terms.len() > limit {
        text.push_str(&format!(" + ... ({} more)", terms.len() - limit));
    }
    Some(text)
}

/// Four significant digits, no exponent for everyday sizes.
fn short_number(x: f64) -> String {
    if x == 0.0 {
        return "0".into();
    }
    if x.abs() >= 1e5 || x.abs() < 1e-3 {
        return format!("{x:.2e}");
    }
    let digits = (3 - x.abs().log10().floor() as i32).max(0) as usize;
    let text = format!("{x:.digits$}");
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        text
    }
}

/// The title's name of a slice: the fixed coordinates and the axes,
/// `slice θ2 = 5, θ4 = 1 (axes θ1, θ3)`.
fn slice_name(slice: &Slice) -> String {
    let (i, j) = slice.axes;
    let fixed: Vec<String> = (0..slice.at.len())
        .filter(|&k| k != i && k != j)
        .map(|k| format!("\u{3b8}{} = {}", k + 1, short_number(slice.at[k])))
        .collect();
    format!(
        "slice {} (axes \u{3b8}{}, \u{3b8}{})",
        fixed.join(", "),
        i + 1,
        j + 1
    )
}

/// The 2D half-planes of `a theta <= b` in the plane of the slice.
fn sliced_rows(
    a: &nalgebra::DMatrix<f64>,
    b: &DVector<f64>,
    axes: (usize, usize),
    at: &DVector<f64>,
) -> Vec<([f64; 2], f64)> {
    let (i, j) = axes;
    (0..a.nrows())
        .map(|r| {
            let fixed: f64 = (0..a.ncols())
                .filter(|&k| k != i && k != j)
                .map(|k| a[(r, k)] * at[k])
                .sum();
            ([a[(r, i)], a[(r, j)]], b[r] - fixed)
        })
        .collect()
}

impl PartitionScene {
    /// The scene of a partition (see the module docs).
    pub fn from_partition(
        partition: &Partition,
        options: &SceneOptions,
    ) -> Result<Self, PlotError> {
        let problem = &partition.problem;
        let qp = &problem.problem;
        let p = qp.p();
        if p < 2 {
            return Err(PlotError::invalid(
                "problem",
                format!("the parameter has {p} coordinate: its partition is a set of intervals, and a partition picture needs p >= 2"),
            ));
        }
        let slice = match (&options.slice, p) {
            (Some(s), _) => {
                let (i, j) = s.axes;
                if i >= p || j >= p || i == j {
                    return Err(PlotError::invalid("slice", format!("axes ({i}, {j}) must be two different coordinates below p = {p}")));
                }
                if s.at.len() != p || s.at.iter().any(|v| !v.is_finite()) {
                    return Err(PlotError::invalid("slice.at", format!("need {p} finite numbers, got {}", s.at.len())));
                }
                s.clone()
            }
            (None, 2) => Slice {
                axes: (0, 1),
                at: DVector::zeros(2),
            },
            (None, _) => {
                return Err(PlotError::invalid(
                    "slice",
                    format!("the parameter has {p} coordinates: choose two and a point to slice through (--slice i,j --at theta)"),
                ))
            }
        };
        let whole_plane = options.slice.is_none() && p == 2;
        // The picture's vertices: the default tolerances are those of drawing,
        // not of the exploration.
        let tol = empc::Tolerances::default();

        // 1. The parameter set in the plane; unbounded sets are cut to the
        //    regions' extent.
        let big = 1e7;
        let theta_rows = sliced_rows(qp.theta_a(), qp.theta_b(), slice.axes, &slice.at);
        let outline = geometry::halfplane_polygon(&theta_rows, [-big, -big, big, big]);
        let bounded =
            geometry::bbox(&outline).is_some_and(|b| b.iter().all(|v| v.abs() < big * 0.999));

        // 2. Regions.
        let polygon_of = |poly: &Polytope, clip: [f64; 4]| -> Vec<Point> {
            if whole_plane {
                let v = poly.vertices_2d(&tol);
                if v.len() >= 3 {
                    return v;
                }
            }
            geometry::halfplane_polygon(&sliced_rows(&poly.a, &poly.b, slice.axes, &slice.at), clip)
        };
        let clip = if bounded {
            geometry::bbox(&outline).unwrap_or([-big, -big, big, big])
        } else {
            [-big, -big, big, big]
        };
        let mut cells = Vec::new();
        for region in &partition.regions {
            let vertices = polygon_of(&region.polytope, clip);
            if vertices.len() < 3 {
                continue; // the region misses this slice
            }
            let label = match options.label {
                LabelMode::Id => region.id.to_string(),
                LabelMode::ActiveSet => region.active_set.to_string(),
                LabelMode::None => String::new(),
            };
            let shading = region_shading(partition, region, &vertices, &slice, options.color);
            let value = match options.color {
                ColorBy::ActiveCount => Some(region.active_set.len() as f64),
                _ => shading.map(|s| s.value(s.center)),
            };
            cells.push(Cell {
                id: region.id,
                vertices,
                label,
                value,
                shading,
            });
        }
        if cells.is_empty() {
            return Err(PlotError::invalid(
                "slice",
                if whole_plane {
                    "the partition has no region to draw".to_string()
                } else {
                    format!(
                        "no region meets the plane through {:?}",
                        slice.at.as_slice()
                    )
                },
            ));
        }

        // 3. Frame, infeasible part, adjacency.
        let all: Vec<Point> = cells
            .iter()
            .flat_map(|c| c.vertices.iter().copied())
            .collect();
        let bounds = if bounded {
            padded_bounds(&outline, 0.02)
        } else {
            padded_bounds(&all, 0.05)
        };
        let outline = if bounded { outline } else { Vec::new() };
        let infeasible = if outline.len() >= 3 {
            geometry::convex_difference(&outline, &geometry::convex_hull(&all))
        } else {
            Vec::new()
        };
        let drawn: std::collections::BTreeSet<usize> = cells.iter().map(|c| c.id).collect();
        let adjacency: Vec<(usize, usize)> = partition
            .adjacency_edges()
            .into_iter()
            .filter(|(a, b)| drawn.contains(a) && drawn.contains(b))
            .collect();

        let title = options.title.clone().unwrap_or_else(|| {
            let name = if problem.name.is_empty() {
                "partition"
            } else {
                problem.name.as_str()
            };
            if whole_plane {
                format!("{name}: {} critical regions", cells.len())
            } else {
                format!("{name}: {}, {} regions", slice_name(&slice), cells.len())
            }
        });
        Ok(PartitionScene {
            bounds,
            x_label: axis_label(problem, slice.axes.0),
            y_label: axis_label(problem, slice.axes.1),
            title,
            cells,
            adjacency,
            outline,
            infeasible,
            paths: Vec::new(),
            row_meanings: row_meanings(problem),
        })
    }
}

/// The cost or input of a region as a field over its polygon (lifted back
/// to the full parameter for a slice), centred at the polygon's pole of
/// inaccessibility; None for the colourings that are one number per region.
fn region_shading(
    partition: &Partition,
    region: &empc_regions::CriticalRegion,
    vertices: &[Point],
    slice: &Slice,
    color: ColorBy,
) -> Option<Shading> {
    let qp = &partition.problem.problem;
    let b = geometry::bbox(vertices)?;
    let extent = (b[2] - b[0]).max(b[3] - b[1]);
    let (pole, _) = geometry::pole_of_inaccessibility(vertices, 1e-3 * extent);
    let lift = |p: [f64; 2]| {
        let mut theta = if slice.at.len() == qp.p() {
            slice.at.clone()
        } else {
            DVector::zeros(qp.p())
        };
        theta[slice.axes.0] = p[0];
        theta[slice.axes.1] = p[1];
        theta
    };
    let step = (extent / 2.0).max(f64::MIN_POSITIVE);
    match color {
        ColorBy::Region | ColorBy::ActiveCount => None,
        ColorBy::Cost => Some(Shading::fit(
            |p| {
                let theta = lift(p);
                qp.objective(&region.law.primal(&theta), &theta)
            },
            pole,
            step,
        )),
        ColorBy::Input(k) if k < qp.n() => {
            Some(Shading::fit(|p| region.law.primal(&lift(p))[k], pole, step))
        }
        ColorBy::Input(_) => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_and_slices_read_short() {
        assert_eq!(
            (
                short_number(60.0),
                short_number(-0.48),
                short_number(102.345)
            ),
            ("60".into(), "-0.48".into(), "102.3".into())
        );
        assert_eq!(short_number(2.0e6), "2.00e6");
        let name = |j: usize| format!("z{}", j + 1);
        assert_eq!(
            linear_text(&[1.0, 1.0, 0.0], &name, 4).as_deref(),
            Some("z1 + z2")
        );
        assert_eq!(
            linear_text(&[-0.48, 2.0, 1.0], &name, 2).as_deref(),
            Some("-0.48 z1 + 2 z2 + ... (1 more)")
        );
        let slice = Slice {
            axes: (0, 2),
            at: DVector::from_vec(vec![0.0, 5.0, 1.0, 1.5]),
        };
        assert_eq!(
            slice_name(&slice),
            "slice \u{3b8}2 = 5, \u{3b8}4 = 1.5 (axes \u{3b8}1, \u{3b8}3)"
        );
    }

    #[test]
    fn slice_rows_move_fixed_coordinates_to_the_right() {
        let a = nalgebra::DMatrix::from_row_slice(1, 3, &[1.0, 2.0, 3.0]);
        let b = DVector::from_vec(vec![10.0]);
        let at = DVector::from_vec(vec![0.0, 1.0, 2.0]);
        // Axes (0, 2): x + 3 y <= 10 - 2 * 1.
        assert_eq!(sliced_rows(&a, &b, (0, 2), &at), vec![([1.0, 3.0], 8.0)]);
    }
}
