//! Pictures of explicit MPC: a 2D partition of the parameter space into
//! critical regions, with homotopy paths of the online active set strategy
//! drawn over it (the paper's Figs. 3 and 4), and line and bar charts for
//! the traffic study (its Figs. 6, 7 and 8), as SVG and PNG through
//! plotters.
//!
//! The renderer works on a small scene description ([`PartitionScene`]) rather
//! than on the partition itself, so that a scene can come from a computed
//! partition, from explicit polygons ([`SceneBuilder`]) or from another tool.
//! What makes the pictures readable is decided here:
//!
//! - region fills from a light palette given by greedy colouring of the
//!   adjacency graph, so neighbours differ ([`colors`]);
//! - region labels at each region's pole of inaccessibility, shrunk or left
//!   out (and listed in the legend) when they do not fit inside the region
//!   ([`labels`]);
//! - the infeasible part of the parameter set hatched, the parameter set
//!   outlined, a legend, and a viridis colour bar for scalar colouring;
//! - font sizes that scale with the image, DejaVu Sans embedded (a fresh
//!   machine has no system fonts).
//!
//! In the SVG, each region fill carries `class="region" data-region="ID"`,
//! each infeasible piece `class="infeasible"`, each breakpoint marker
//! `class="breakpoint"`, so tools and tests can find them.
//!
//! A computed partition becomes a scene through
//! [`PartitionScene::from_partition`] (with slices for p > 2), a trace
//! becomes an overlay through [`path_from_trace`], and the traffic study's
//! run records become charts through [`traffic`]. The teaching page (an
//! HTML file that walks OASS across the partition) is [`html`].
//!
//! ```
//! use empc_plot::{render_svg, Breakpoint, BreakpointKind, PathOverlay, PathStyle, PlotOptions, SceneBuilder};
//!
//! // Two regions split at x = 1, a path crossing the split.
//! let scene = SceneBuilder::new([0.0, 0.0, 2.0, 1.0])
//!     .title("two regions")
//!     .axes("x1", "x2")
//!     .cell(0, vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]], "{}", None)
//!     .cell(1, vec![[1.0, 0.0], [2.0, 0.0], [2.0, 1.0], [1.0, 1.0]], "{3}", None)
//!     .path(PathOverlay {
//!         name: "OASS homotopy".into(),
//!         points: vec![[0.5, 0.5], [1.5, 0.5]],
//!         breakpoints: vec![Breakpoint { at: [1.0, 0.5], text: "+3".into(), kind: BreakpointKind::Change, rows: vec![3] }],
//!         style: PathStyle::Homotopy,
//!         start_label: Some("x(t)".into()),
//!         end_label: Some("x(t+1)".into()),
//!     })
//!     .build();
//! assert_eq!(scene.adjacency, vec![(0, 1)]);
//! let svg = render_svg(&scene, &PlotOptions::default()).unwrap();
//! assert_eq!(svg.matches(r#"class="region""#).count(), 2);
//! assert_eq!(svg.matches(r#"class="breakpoint""#).count(), 1);
//! ```

pub mod charts;
pub mod colors;
mod draw;
pub mod from_partition;
pub mod geometry;
pub mod html;
pub mod labels;
mod legend;
pub mod network;
pub mod overlay;
mod paths;
pub mod scene;
mod svg_tags;
pub mod traffic;

use std::path::Path;
use std::sync::OnceLock;

use thiserror::Error;

pub use charts::{render_chart_png, render_chart_svg, Chart, ChartKind, Series};
pub use from_partition::{ColorBy, LabelMode, SceneOptions, Slice};
pub use overlay::{path_from_trace, TraceOverlayOptions};
pub use scene::SceneBuilder;

/// The font family name the plots register DejaVu Sans under.
pub const FONT_FAMILY: &str = "sans-serif";

/// What can go wrong while drawing.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum PlotError {
    /// The scene or chart is malformed (a NaN vertex, an empty axis range...).
    #[error("invalid {field}: {reason}")]
    InvalidScene { field: String, reason: String },
    /// plotters failed to draw.
    #[error("drawing failed: {0}")]
    Render(String),
    /// The embedded font could not be registered.
    #[error("font: {0}")]
    Font(String),
    /// The output file could not be written.
    #[error("{path}: {reason}")]
    Io { path: String, reason: String },
}

impl PlotError {
    pub(crate) fn invalid(field: impl Into<String>, reason: impl Into<String>) -> Self {
        PlotError::InvalidScene {
            field: field.into(),
            reason: reason.into(),
        }
    }

    pub(crate) fn render(e: impl std::fmt::Display) -> Self {
        PlotError::Render(e.to_string())
    }
}

/// A region of the picture.
#[derive(Debug, Clone, PartialEq)]
pub struct Cell {
    /// Region id (referred to by `adjacency` and written into the SVG).
    pub id: usize,
    /// The region as a polygon, vertices in order.
    pub vertices: Vec<[f64; 2]>,
    /// Text drawn inside the region; empty for none.
    pub label: String,
    /// The scalar for [`ColorMode::Value`] colouring (None: drawn grey).
    pub value: Option<f64>,
    /// The scalar as a field over the cell (a quadratic: the optimal cost
    /// of an mpQP region, or an affine input), for smooth shading in
    /// [`ColorMode::Value`]; None: one colour from `value`.
    pub shading: Option<Shading>,
}

/// A quadratic field `c + a u + b v + d u^2 + e u v + g v^2` in the local
/// coordinates `u = (x - center_x) / step`, `v = (y - center_y) / step`
/// (local, so that large parameter values do not cancel).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shading {
    pub center: [f64; 2],
    pub step: f64,
    /// `[c, a, b, d, e, g]`.
    pub coefficients: [f64; 6],
}

impl Shading {
    /// The field at a point.
    pub fn value(&self, p: [f64; 2]) -> f64 {
        let u = (p[0] - self.center[0]) / self.step;
        let v = (p[1] - self.center[1]) / self.step;
        let [c, a, b, d, e, g] = self.coefficients;
        c + a * u + b * v + d * u * u + e * u * v + g * v * v
    }

    /// The quadratic through six evaluations of `f` around `center`
    /// (exact when f is a quadratic, as the optimal cost is on a region).
    pub fn fit(f: impl Fn([f64; 2]) -> f64, center: [f64; 2], step: f64) -> Self {
        let at = |u: f64, v: f64| f([center[0] + u * step, center[1] + v * step]);
        let c = at(0.0, 0.0);
        let (px, mx, py, my) = (at(1.0, 0.0), at(-1.0, 0.0), at(0.0, 1.0), at(0.0, -1.0));
        let (a, d) = ((px - mx) / 2.0, (px + mx - 2.0 * c) / 2.0);
        let (b, g) = ((py - my) / 2.0, (py + my - 2.0 * c) / 2.0);
        let e = at(1.0, 1.0) - c - a - b - d - g;
        Self {
            center,
            step,
            coefficients: [c, a, b, d, e, g],
        }
    }
}

/// How an overlay path is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PathStyle {
    /// One homotopy from one control cycle to the next: a solid line (the
    /// paper's Figure 3).
    Homotopy,
    /// The homotopy of sample interval `interval` (1-based) inside control
    /// cycle `cycle`: a dotted line ending in a small marker (Fig. 4).
    SampleInterval { cycle: usize, interval: usize },
}

/// What happens at a breakpoint (chooses the marker).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BreakpointKind {
    /// One or more rows changed the active set.
    Change,
    /// The QP turns infeasible beyond this point.
    Infeasible,
    /// The solver stopped here (its change budget was spent).
    Interrupted,
}

/// A point on a path where the active set changes.
#[derive(Debug, Clone, PartialEq)]
pub struct Breakpoint {
    pub at: [f64; 2],
    /// The annotation, e.g. `+7` (row 7 entered) or `-3, +5`.
    pub text: String,
    pub kind: BreakpointKind,
    /// The rows the annotation cites (entering, leaving, or blocking an
    /// infeasible QP): the legend says what each means when the scene has
    /// `row_meanings`.
    pub rows: Vec<usize>,
}

/// A path drawn over the partition.
#[derive(Debug, Clone, PartialEq)]
pub struct PathOverlay {
    /// Legend entry; paths with the same name share one entry and colour.
    pub name: String,
    pub points: Vec<[f64; 2]>,
    pub breakpoints: Vec<Breakpoint>,
    pub style: PathStyle,
    /// Text at the first point, e.g. `x(t)`.
    pub start_label: Option<String>,
    /// Text at the last point, e.g. `x(t+1)`.
    pub end_label: Option<String>,
}

/// Everything a partition picture shows, in parameter coordinates.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PartitionScene {
    /// The axes' ranges `[x_min, y_min, x_max, y_max]`.
    pub bounds: [f64; 4],
    pub x_label: String,
    pub y_label: String,
    pub title: String,
    pub cells: Vec<Cell>,
    /// Pairs of cell ids whose regions share a facet.
    pub adjacency: Vec<(usize, usize)>,
    /// The parameter set's boundary (empty: not drawn).
    pub outline: Vec<[f64; 2]>,
    /// Parts of the parameter set where the QP has no feasible point.
    pub infeasible: Vec<Vec<[f64; 2]>>,
    pub paths: Vec<PathOverlay>,
    /// What row r of the constraints means (`green 1 + green 2 <= 60 at
    /// step 0`), by row index; the legend lists the rows the breakpoints
    /// cite. Empty: no list.
    pub row_meanings: Vec<String>,
}

/// How regions are filled.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum ColorMode {
    /// A palette colour per region, neighbours differ.
    #[default]
    Region,
    /// By each cell's `value`, on a colour bar titled `name`.
    Value { name: String },
}

/// Options of a partition picture.
#[derive(Debug, Clone, PartialEq)]
pub struct PlotOptions {
    pub color: ColorMode,
    /// Size of the SVG (the PNG size is passed to [`render_png`]).
    pub width: u32,
    pub height: u32,
    /// Draw the legend panel on the right.
    pub legend: bool,
    /// Multiplies every font size (1 = sizes chosen for the image size).
    pub font_scale: f64,
}

impl Default for PlotOptions {
    fn default() -> Self {
        Self {
            color: ColorMode::Region,
            width: DEFAULT_WIDTH,
            height: DEFAULT_HEIGHT,
            legend: true,
            font_scale: 1.0,
        }
    }
}

/// The default picture size in pixels.
pub const DEFAULT_WIDTH: u32 = 1200;
pub const DEFAULT_HEIGHT: u32 = 900;

/// Registers DejaVu Sans (regular, bold, oblique) as [`FONT_FAMILY`] once
/// per process; plotters needs it to measure and rasterize text.
pub fn ensure_fonts() -> Result<(), PlotError> {
    static FONTS: OnceLock<Result<(), String>> = OnceLock::new();
    FONTS
        .get_or_init(|| {
            use plotters::style::{register_font, FontStyle};
            for (style, bytes) in [
                (FontStyle::Normal, dejavu::sans::regular()),
                (FontStyle::Bold, dejavu::sans::bold()),
                (FontStyle::Oblique, dejavu::sans::oblique()),
                (FontStyle::Italic, dejavu::sans::oblique()),
            ] {
                register_font(FONT_FAMILY, style, bytes).map_err(|_| {
                    format!(
                        "embedded DejaVu Sans ({}) is not a valid font",
                        style.as_str()
                    )
                })?;
            }
            Ok(())
        })
        .clone()
        .map_err(PlotError::Font)
}

/// The partition picture as an SVG document.
pub fn render_svg(scene: &PartitionScene, options: &PlotOptions) -> Result<String, PlotError> {
    ensure_fonts()?;
    scene.validate()?;
    draw::svg(scene, options)
}

/// The partition picture as a PNG file of `width` x `height` pixels.
pub fn render_png(
    scene: &PartitionScene,
    options: &PlotOptions,
    path: impl AsRef<Path>,
    width: u32,
    height: u32,
) -> Result<(), PlotError> {
    ensure_fonts()?;
    scene.validate()?;
    draw::png(scene, options, path.as_ref(), width, height)
}

/// Writes SVG or PNG by the file's extension (`.svg`, `.png`), at the
/// options' size.
pub fn render_file(
    scene: &PartitionScene,
    options: &PlotOptions,
    path: impl AsRef<Path>,
) -> Result<(), PlotError> {
    let path = path.as_ref();
    match output_kind(path)? {
        OutputKind::Svg => {
            let text = render_svg(scene, options)?;
            write_text(path, &text)
        }
        OutputKind::Png => render_png(scene, options, path, options.width, options.height),
    }
}

/// The two output formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutputKind {
    Svg,
    Png,
}

/// The format named by a file's extension.
pub fn output_kind(path: &Path) -> Result<OutputKind, PlotError> {
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("svg") => Ok(OutputKind::Svg),
        Some("png") => Ok(OutputKind::Png),
        _ => Err(PlotError::invalid(
            "output",
            format!("{}: the file name must end in .svg or .png", path.display()),
        )),
    }
}

pub(crate) fn write_text(path: &Path, text: &str) -> Result<(), PlotError> {
    std::fs::write(path, text).map_err(|e| PlotError::Io {
        path: path.display().to_string(),
        reason: e.to_string(),
    })
}

fn check_points(field: &str, points: &[[f64; 2]]) -> Result<(), PlotError> {
    match points
        .iter()
        .position(|p| !p[0].is_finite() || !p[1].is_finite())
    {
        Some(k) => Err(PlotError::invalid(
            format!("{field}[{k}]"),
            "coordinates must be finite",
        )),
        None => Ok(()),
    }
}

impl PartitionScene {
    /// Checks the axes' range, finiteness of every point, polygons with at
    /// least three vertices, unique ids and adjacency between known ids.
    pub fn validate(&self) -> Result<(), PlotError> {
        let [x0, y0, x1, y1] = self.bounds;
        if !(self.bounds.iter().all(|v| v.is_finite()) && x0 < x1 && y0 < y1) {
            return Err(PlotError::invalid(
                "bounds",
                format!(
                    "need finite x_min < x_max and y_min < y_max, got {:?}",
                    self.bounds
                ),
            ));
        }
        let mut ids = std::collections::BTreeSet::new();
        for (k, c) in self.cells.iter().enumerate() {
            if c.vertices.len() < 3 {
                return Err(PlotError::invalid(
                    format!("cells[{k}].vertices"),
                    "a polygon needs at least 3 vertices",
                ));
            }
            check_points(&format!("cells[{k}].vertices"), &c.vertices)?;
            if !ids.insert(c.id) {
                return Err(PlotError::invalid(
                    format!("cells[{k}].id"),
                    format!("id {} appears twice", c.id),
                ));
            }
        }
        for (k, &(a, b)) in self.adjacency.iter().enumerate() {
            if !ids.contains(&a) || !ids.contains(&b) {
                return Err(PlotError::invalid(
                    format!("adjacency[{k}]"),
                    format!("({a}, {b}) names an unknown cell id"),
                ));
            }
        }
        check_points("outline", &self.outline)?;
        for (k, piece) in self.infeasible.iter().enumerate() {
            check_points(&format!("infeasible[{k}]"), piece)?;
        }
        for (k, path) in self.paths.iter().enumerate() {
            if path.points.is_empty() {
                return Err(PlotError::invalid(
                    format!("paths[{k}].points"),
                    "a path needs at least one point",
                ));
            }
            check_points(&format!("paths[{k}].points"), &path.points)?;
            let at: Vec<[f64; 2]> = path.breakpoints.iter().map(|b| b.at).collect();
            check_points(&format!("paths[{k}].breakpoints"), &at)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validation_names_the_field() {
        let mut scene = PartitionScene {
            bounds: [0.0, 0.0, 1.0, 1.0],
            ..Default::default()
        };
        scene.validate().unwrap();
        scene.cells.push(Cell {
            id: 3,
            vertices: vec![[0.0, 0.0], [1.0, f64::NAN], [0.0, 1.0]],
            label: String::new(),
            value: None,
            shading: None,
        });
        let err = scene.validate().unwrap_err();
        assert!(
            matches!(err, PlotError::InvalidScene { ref field, .. } if field == "cells[0].vertices[1]"),
            "{err}"
        );
        scene.cells[0].vertices[1] = [1.0, 0.0];
        scene.adjacency.push((3, 4));
        assert!(
            matches!(scene.validate(), Err(PlotError::InvalidScene { ref field, .. }) if field == "adjacency[0]")
        );
        scene.adjacency.clear();
        scene.bounds = [1.0, 0.0, 1.0, 1.0];
        assert!(scene.validate().is_err());
    }

    #[test]
    fn shading_fits_a_quadratic_exactly() {
        let f = |p: [f64; 2]| {
            3.0 + 2.0 * p[0] - p[1] + 0.5 * p[0] * p[0] + 0.25 * p[0] * p[1] - 2.0 * p[1] * p[1]
        };
        let s = Shading::fit(f, [100.0, -40.0], 7.0);
        for p in [[0.0, 0.0], [120.0, -30.0], [95.5, -41.0]] {
            assert!(
                (s.value(p) - f(p)).abs() <= 1e-9 * f(p).abs().max(1.0),
                "{p:?}"
            );
        }
    }

    #[test]
    fn output_kind_by_extension() {
        assert_eq!(output_kind(Path::new("a/b.SVG")).unwrap(), OutputKind::Svg);
        assert_eq!(output_kind(Path::new("fig.png")).unwrap(), OutputKind::Png);
        assert!(output_kind(Path::new("fig.pdf")).is_err());
    }

    #[test]
    fn registered_fonts_measure_text() {
        use plotters::style::{FontDesc, FontFamily, FontStyle};
        ensure_fonts().unwrap();
        // plotters resolves the family only once it is registered; an
        // unregistered family makes box_size fail.
        for style in [FontStyle::Normal, FontStyle::Bold, FontStyle::Oblique] {
            let (w, h) = FontDesc::new(FontFamily::Name(FONT_FAMILY), 20.0, style)
                .box_size("Hg 12")
                .unwrap();
            assert!(w > 20 && h > 10, "{}: {w} x {h}", style.as_str());
        }
    }
}
