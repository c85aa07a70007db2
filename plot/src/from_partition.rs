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
                format!("{name}: {} regions in the slice", cells.len())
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
    fn slice_rows_move_fixed_coordinates_to_the_right() {
        let a = nalgebra::DMatrix::from_row_slice(1, 3, &[1.0, 2.0, 3.0]);
        let b = DVector::from_vec(vec![10.0]);
        let at = DVector::from_vec(vec![0.0, 1.0, 2.0]);
        // Axes (0, 2): x + 3 y <= 10 - 2 * 1.
        assert_eq!(sliced_rows(&a, &b, (0, 2), &at), vec![([1.0, 3.0], 8.0)]);
    }
}
