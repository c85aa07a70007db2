//! Building a [`PartitionScene`] by hand: from explicit polygons (tests,
//! other tools, a partition read from elsewhere). The builder finds the
//! adjacency of the cells from their shared edges when none is given, and
//! can derive the infeasible part of a convex parameter set as the set minus
//! the convex hull of the cells: the feasible parameters of an mpQP form a
//! convex set (a projection of a polytope) that the regions cover, so that
//! hull is exactly the feasible set.

use super::geometry::{self, Point};
use super::{Cell, PartitionScene, PathOverlay};

/// Collects cells, outline and paths, then fills in what can be derived.
#[derive(Debug, Clone, Default)]
pub struct SceneBuilder {
    scene: PartitionScene,
    explicit_adjacency: bool,
    infeasible_from_hull: bool,
}

impl SceneBuilder {
    /// A scene whose axes span `bounds = [x_min, y_min, x_max, y_max]`.
    pub fn new(bounds: [f64; 4]) -> Self {
        Self {
            scene: PartitionScene {
                bounds,
                ..Default::default()
            },
            ..Default::default()
        }
    }

    pub fn title(mut self, title: impl Into<String>) -> Self {
        self.scene.title = title.into();
        self
    }

    pub fn axes(mut self, x_label: impl Into<String>, y_label: impl Into<String>) -> Self {
        self.scene.x_label = x_label.into();
        self.scene.y_label = y_label.into();
        self
    }

    /// Adds a region.
    pub fn cell(
        mut self,
        id: usize,
        vertices: Vec<Point>,
        label: impl Into<String>,
        value: Option<f64>,
    ) -> Self {
        self.scene.cells.push(Cell {
            id,
            vertices,
            label: label.into(),
            value,
            shading: None,
        });
        self
    }

    /// Sets the adjacency instead of deriving it from shared edges.
    pub fn adjacency(mut self, pairs: Vec<(usize, usize)>) -> Self {
        self.scene.adjacency = pairs;
        self.explicit_adjacency = true;
        self
    }

    /// The parameter set's boundary.
    pub fn outline(mut self, outline: Vec<Point>) -> Self {
        self.scene.outline = outline;
        self
    }

    /// Adds an infeasible piece.
    pub fn infeasible(mut self, piece: Vec<Point>) -> Self {
        self.scene.infeasible.push(piece);
        self
    }

    /// Derives the infeasible part as outline minus the hull of all cells
    /// (for a convex outline).
    pub fn infeasible_outside_cells(mut self) -> Self {
        self.infeasible_from_hull = true;
        self
    }

    /// What each constraint row means, by row index (see
    /// [`PartitionScene::row_meanings`]).
    pub fn row_meanings(mut self, meanings: Vec<String>) -> Self {
        self.scene.row_meanings = meanings;
        self
    }

    pub fn path(mut self, path: PathOverlay) -> Self {
        self.scene.paths.push(path);
        self
    }

    pub fn build(mut self) -> PartitionScene {
        let b = self.scene.bounds;
        let scale = (b[2] - b[0])
            .abs()
            .max((b[3] - b[1]).abs())
            .max(f64::MIN_POSITIVE);
        if !self.explicit_adjacency {
            self.scene.adjacency =
                shared_edge_adjacency(&self.scene.cells, 1e-7 * scale, 1e-5 * scale);
        }
        if self.infeasible_from_hull && self.scene.outline.len() >= 3 {
            let all: Vec<Point> = self
                .scene
                .cells
                .iter()
                .flat_map(|c| c.vertices.iter().copied())
                .collect();
            let hull = geometry::convex_hull(&all);
            self.scene
                .infeasible
                .extend(geometry::convex_difference(&self.scene.outline, &hull));
        }
        self.scene
    }
}

/// Pairs of cell ids whose polygons share an edge segment.
pub fn shared_edge_adjacency(
    cells: &[Cell],
    tolerance: f64,
    min_length: f64,
) -> Vec<(usize, usize)> {
    let mut pairs = Vec::new();
    for i in 0..cells.len() {
        for j in i + 1..cells.len() {
            if geometry::share_edge(
                &cells[i].vertices,
                &cells[j].vertices,
                tolerance,
                min_length,
            ) {
                pairs.push((cells[i].id, cells[j].id));
            }
        }
    }
    pairs
}

/// Axes' bounds around some points with a relative margin, or the unit
/// square when there are none or they are all equal.
pub fn padded_bounds(points: &[Point], margin: f64) -> [f64; 4] {
    match geometry::bbox(points) {
        Some(b) if b[2] > b[0] && b[3] > b[1] => {
            let (dx, dy) = ((b[2] - b[0]) * margin, (b[3] - b[1]) * margin);
            [b[0] - dx, b[1] - dy, b[2] + dx, b[3] + dy]
        }
        Some(b) => [b[0] - 0.5, b[1] - 0.5, b[0] + 0.5, b[1] + 0.5],
        None => [0.0, 0.0, 1.0, 1.0],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builder_finds_neighbours_and_the_infeasible_corner() {
        let theta = vec![[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]];
        // Two triangles covering the lower-left half; the upper right
        // triangle of the square is infeasible.
        let scene = SceneBuilder::new([0.0, 0.0, 2.0, 2.0])
            .cell(4, vec![[0.0, 0.0], [2.0, 0.0], [1.0, 1.0]], "4", None)
            .cell(9, vec![[0.0, 0.0], [1.0, 1.0], [0.0, 2.0]], "9", None)
            .outline(theta)
            .infeasible_outside_cells()
            .build();
        assert_eq!(scene.adjacency, vec![(4, 9)]);
        let infeasible: f64 = scene.infeasible.iter().map(|p| geometry::area(p)).sum();
        assert!((infeasible - 2.0).abs() < 1e-9, "{:?}", scene.infeasible);
        scene.validate().unwrap();
    }

    #[test]
    fn padded_bounds_cases() {
        assert_eq!(
            padded_bounds(&[[0.0, 0.0], [10.0, 20.0]], 0.1),
            [-1.0, -2.0, 11.0, 22.0]
        );
        assert_eq!(padded_bounds(&[], 0.1), [0.0, 0.0, 1.0, 1.0]);
        assert_eq!(padded_bounds(&[[1.0, 1.0]], 0.1), [0.5, 0.5, 1.5, 1.5]);
    }
}
