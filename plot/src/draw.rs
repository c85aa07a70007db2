//! Draws a [`PartitionScene`] with plotters onto any backend: axes and
//! title through a plotters chart, everything else (fills, boundaries,
//! hatching, paths, markers, labels, legend) in pixel coordinates on the
//! root area, in the order that keeps text on top. The SVG entry point
//! records what each polygon and circle means for [`SvgTags`].

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::colors::{self, ValueRange, REGION_PALETTE};
use super::geometry::{self, Point};
use super::labels::{self, Rect};
use super::svg_tags::SvgTags;
use super::{ColorMode, PartitionScene, PlotError, PlotOptions, FONT_FAMILY};

/// Widest callout label (pixels at the default size).
const CALLOUT_MAX_WIDTH: f64 = 130.0;

/// Grey for regions without a value in scalar colouring.
pub(super) const NO_VALUE: RGBColor = RGBColor(200, 200, 200);
pub(super) const BOUNDARY: RGBColor = RGBColor(70, 70, 70);
pub(super) const INFEASIBLE_FILL: RGBColor = RGBColor(232, 232, 232);
pub(super) const HATCH: RGBColor = RGBColor(150, 150, 150);
/// The marker of a path that stops because the QP turns infeasible.
pub(super) const INFEASIBLE_STOP: RGBColor = RGBColor(200, 0, 0);

pub(super) fn svg(scene: &PartitionScene, options: &PlotOptions) -> Result<String, PlotError> {
    let mut text = String::new();
    let mut tags = SvgTags::default();
    {
        let root =
            SVGBackend::with_string(&mut text, (options.width, options.height)).into_drawing_area();
        draw_scene(&root, scene, options, &mut tags)?;
        root.present().map_err(PlotError::render)?;
    }
    tags.apply(&text)
}

pub(super) fn png(
    scene: &PartitionScene,
    options: &PlotOptions,
    path: &Path,
    width: u32,
    height: u32,
) -> Result<(), PlotError> {
    if width < 200 || height < 150 {
        return Err(PlotError::invalid(
            "size",
            format!("{width}x{height} is too small for a legible plot (at least 200x150)"),
        ));
    }
    let mut tags = SvgTags::default();
    let root = BitMapBackend::new(path, (width, height)).into_drawing_area();
    draw_scene(&root, scene, options, &mut tags)?;
    root.present().map_err(|e| PlotError::Io {
        path: path.display().to_string(),
        reason: e.to_string(),
    })
}

/// Font sizes (pixels) and line widths for an image size.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Metrics {
    pub scale: f64,
    pub title: f64,
    pub axis: f64,
    pub tick: f64,
    pub legend: f64,
    pub annotation: f64,
}

impl Metrics {
    pub fn new(width: u32, height: u32, font_scale: f64) -> Self {
        let scale = (width as f64 / 1200.0).min(height as f64 / 900.0).max(0.25);
        let f = scale * font_scale.clamp(0.25, 4.0);
        Self {
            scale,
            title: (36.0 * f).max(13.0),
            axis: (30.0 * f).max(12.0),
            tick: (26.0 * f).max(11.0),
            legend: (24.0 * f).max(11.0),
            annotation: (22.0 * f).max(11.0),
        }
    }

    /// Region label sizes to try, largest first; none below 13 px, the
    /// smallest that stays readable in a PNG.
    pub fn label_sizes(&self) -> Vec<f64> {
        let mut v: Vec<f64> = [26.0, 22.0, 19.0, 16.0]
            .iter()
            .map(|s| (s * self.legend / 24.0).max(13.0))
            .collect();
        v.dedup();
        v
    }

    pub fn px(&self, v: f64) -> f64 {
        v * self.scale
    }
}

/// Width and height of text in pixels, from the embedded font.
pub(crate) fn measure(text: &str, size: f64) -> (f64, f64) {
    measure_styled(text, size, FontStyle::Normal)
}

/// The largest size up to `size` at which `text` fits in `width` pixels
/// (a long title shrinks instead of being cut at the image's edge), but
/// not below 12 px.
pub(crate) fn fit_size(text: &str, size: f64, style: FontStyle, width: f64) -> f64 {
    let w = measure_styled(text, size, style).0;
    if w <= width || w <= 0.0 {
        size
    } else {
        (size * width / w).max(12.0)
    }
}

/// Width and height of text in a given style (bold text is wider).
pub(crate) fn measure_styled(text: &str, size: f64, style: FontStyle) -> (f64, f64) {
    match (FONT_FAMILY, size, style).into_font().box_size(text) {
        Ok((w, h)) => (w as f64, h as f64),
        Err(_) => (0.6 * size * text.chars().count() as f64, size),
    }
}

pub(crate) fn text_style(size: f64, color: RGBColor, h: HPos, v: VPos) -> TextStyle<'static> {
    TextStyle {
        font: (FONT_FAMILY, size).into_font(),
        color: color.to_backend_color(),
        pos: Pos::new(h, v),
    }
}

pub(crate) fn ipt(p: Point) -> (i32, i32) {
    (p[0].round() as i32, p[1].round() as i32)
}

/// Maps parameter coordinates to pixels for the chart's plotting area.
#[derive(Debug, Clone, Copy)]
pub(super) struct Frame {
    pub(super) bounds: [f64; 4],
    /// Pixel rectangle `[left, top, right, bottom]`.
    pub(super) px: Rect,
}

impl Frame {
    pub(super) fn map(&self, p: Point) -> Point {
        let [x0, y0, x1, y1] = self.bounds;
        [
            self.px[0] + (p[0] - x0) / (x1 - x0) * (self.px[2] - self.px[0]),
            self.px[3] - (p[1] - y0) / (y1 - y0) * (self.px[3] - self.px[1]),
        ]
    }

    /// Parameter coordinates of a pixel.
    pub(super) fn unmap(&self, q: Point) -> Point {
        let [x0, y0, x1, y1] = self.bounds;
        [
            x0 + (q[0] - self.px[0]) / (self.px[2] - self.px[0]) * (x1 - x0),
            y0 + (self.px[3] - q[1]) / (self.px[3] - self.px[1]) * (y1 - y0),
        ]
    }

    /// A polygon in pixels, cut to the axes' range.
    fn polygon(&self, poly: &[Point]) -> Vec<Point> {
        let [x0, y0, x1, y1] = self.bounds;
        let mut p = poly.to_vec();
        for (a, b) in [
            ([1.0, 0.0], x1),
            ([-1.0, 0.0], -x0),
            ([0.0, 1.0], y1),
            ([0.0, -1.0], -y0),
        ] {
            p = geometry::clip(&p, a, b);
        }
        p.iter().map(|&q| self.map(q)).collect()
    }
}

pub(super) type DrawResult = Result<(), PlotError>;

pub(super) fn err<E: std::error::Error + Send + Sync>(e: DrawingAreaErrorKind<E>) -> PlotError {
    PlotError::render(e)
}

fn draw_scene<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    scene: &PartitionScene,
    options: &PlotOptions,
    tags: &mut SvgTags,
) -> DrawResult {
    let (width, height) = root.dim_in_pixel();
    let m = Metrics::new(width, height, options.font_scale);
    root.fill(&WHITE).map_err(err)?;
    let legend_width = if options.legend {
        (width as f64 * 0.25).round() as u32
    } else {
        0
    };
    let (plot_area, legend_area) = root.split_horizontally(width - legend_width);

    // 1. Axes and title through a plotters chart; its plotting area fixes
    //    the pixel frame of everything else.
    let [x0, y0, x1, y1] = scene.bounds;
    let title_size = fit_size(
        &scene.title,
        m.title,
        FontStyle::Bold,
        (width - legend_width) as f64 - m.px(20.0),
    );
    let mut chart = ChartBuilder::on(&plot_area)
        .caption(
            &scene.title,
            (FONT_FAMILY, title_size, FontStyle::Bold).into_font(),
        )
        .margin(m.px(18.0))
        .x_label_area_size(m.px(78.0))
        .y_label_area_size(m.px(96.0))
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(scene.x_label.as_str())
        .y_desc(scene.y_label.as_str())
        .axis_desc_style((FONT_FAMILY, m.axis).into_font())
        .label_style((FONT_FAMILY, m.tick).into_font())
        .x_labels(8)
        .y_labels(8)
        .x_label_formatter(&|v| tick_label(*v))
        .y_label_formatter(&|v| tick_label(*v))
        .draw()
        .map_err(err)?;
    let (xr, yr) = chart.plotting_area().get_pixel_range();
    let frame = Frame {
        bounds: scene.bounds,
        px: [
            xr.start as f64,
            yr.start as f64,
            xr.end as f64,
            yr.end as f64,
        ],
    };

    // 2. Fills: infeasible pieces under the regions, then the regions.
    let infeasible_px: Vec<Vec<Point>> = scene
        .infeasible
        .iter()
        .map(|p| frame.polygon(p))
        .filter(|p| p.len() >= 3)
        .collect();
    for poly in &infeasible_px {
        fill(
            root,
            poly,
            INFEASIBLE_FILL,
            tags,
            Some(r#"class="infeasible""#.to_string()),
        )?;
    }
    let fills = region_colors(scene, &options.color);
    let cells_px: Vec<Vec<Point>> = scene
        .cells
        .iter()
        .map(|c| frame.polygon(&c.vertices))
        .collect();
    for ((cell, poly), &color) in scene.cells.iter().zip(&cells_px).zip(&fills) {
        if poly.len() >= 3 {
            fill(
                root,
                poly,
                color,
                tags,
                Some(format!(r#"class="region" data-region="{}""#, cell.id)),
            )?;
        }
    }

    if let (ColorMode::Value { .. }, Some(range)) = (&options.color, value_range(scene)) {
        for (cell, poly) in scene.cells.iter().zip(&cells_px) {
            if let (Some(field), true) = (&cell.shading, poly.len() >= 3) {
                shade(root, &frame, poly, field, range, tags)?;
            }
        }
    }

    // 3. Lines: region boundaries, hatching of the infeasible part, the
    //    parameter set's outline.
    let thin = m.px(1.3).max(1.0) as u32;
    for poly in cells_px.iter().filter(|p| p.len() >= 3) {
        closed_line(root, poly, BOUNDARY, thin)?;
    }
    for poly in &infeasible_px {
        hatch(root, poly, m.px(11.0).max(4.0), thin)?;
    }
    if scene.outline.len() >= 3 {
        let outline = frame.polygon(&scene.outline);
        closed_line(root, &outline, BLACK, m.px(3.0).max(1.0) as u32)?;
    }

    // 4. Region labels, then path overlays with their annotations placed
    //    around the labels.
    let texts: Vec<String> = scene.cells.iter().map(|c| c.label.clone()).collect();
    let measure_fn = |t: &str, s: f64| measure(t, s);
    let segments = super::paths::path_segments(scene, &frame);
    let placed = labels::place_region_labels_avoiding(
        &cells_px,
        &texts,
        &m.label_sizes(),
        &measure_fn,
        &segments,
    );
    let mut obstacles: Vec<Rect> = Vec::new();
    let mut small = Vec::new();
    for (k, ((cell, label), &color)) in scene.cells.iter().zip(&placed).zip(&fills).enumerate() {
        match label {
            Some(l) => {
                let line_h = measure("0", l.size).1 * labels::LINE_SPACING;
                let n = l.lines.len() as f64;
                for (i, line) in l.lines.iter().enumerate() {
                    let style = text_style(
                        l.size,
                        colors::text_color_on(color),
                        HPos::Center,
                        VPos::Center,
                    );
                    let y = l.center[1] + (i as f64 - (n - 1.0) / 2.0) * line_h;
                    root.draw(&Text::new(line.clone(), ipt([l.center[0], y]), style))
                        .map_err(err)?;
                }
                obstacles.push(l.rect);
            }
            None if !cell.label.is_empty() && cells_px[k].len() >= 3 => small.push(k),
            None => {}
        }
    }
    let names = path_names(scene);
    super::paths::draw_paths(
        root,
        scene,
        &frame,
        &m,
        &names,
        &segments,
        &mut obstacles,
        tags,
    )?;
    // Regions too small for their label get it outside, on a leader line,
    // after the paths so that the callouts avoid the path annotations too.
    let unlabeled = draw_callouts(root, scene, &cells_px, &small, &m, &frame, &mut obstacles)?;

    // 5. The legend panel.
    if options.legend {
        let legend = super::legend::LegendInput {
            scene,
            options,
            names: &names,
            unlabeled: &unlabeled,
            values: value_range(scene),
        };
        super::legend::draw_legend(&legend_area, &legend, &m, frame.px[1], tags)?;
    }
    Ok(())
}

/// Callouts for the regions in `small` (indices into the scene's cells):
/// the label in a white box next to the region, joined to its pole by a
/// thin line. Returns the ids of regions whose callout would leave the plot
/// or cover other text (they are listed in the legend instead).
fn draw_callouts<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    scene: &PartitionScene,
    cells_px: &[Vec<Point>],
    small: &[usize],
    m: &Metrics,
    frame: &Frame,
    obstacles: &mut Vec<Rect>,
) -> Result<Vec<usize>, PlotError> {
    let size = *m.label_sizes().last().unwrap_or(&m.annotation);
    let pad = m.px(2.0);
    let mut unlabeled = Vec::new();
    for &k in small {
        let cell = &scene.cells[k];
        let (pole, _) = geometry::pole_of_inaccessibility(&cells_px[k], 0.5);
        let (w, h) = measure(&cell.label, size);
        let gaps = [m.px(22.0), m.px(40.0), m.px(60.0)];
        let rect = labels::place_annotation_rings(
            pole,
            (w + 2.0 * pad, h + 2.0 * pad),
            &gaps,
            obstacles,
            frame.px,
        );
        // A callout only goes where it covers no other text: crowded
        // callouts are worse than none (the legend lists those regions).
        // Long labels (big active sets) would hide whole regions: no
        // callout beyond a short width.
        let covers_text = obstacles
            .iter()
            .any(|o| labels::overlap_area(rect, *o) > 0.0);
        if covers_text
            || w > m.px(CALLOUT_MAX_WIDTH)
            || rect[0] < frame.px[0]
            || rect[2] > frame.px[2]
            || rect[1] < frame.px[1]
            || rect[3] > frame.px[3]
        {
            unlabeled.push(cell.id);
            continue;
        }
        obstacles.push(rect);
        let anchor = [
            pole[0].clamp(rect[0], rect[2]),
            pole[1].clamp(rect[1], rect[3]),
        ];
        root.draw(&PathElement::new(
            vec![ipt(pole), ipt(anchor)],
            BOUNDARY.stroke_width(1),
        ))
        .map_err(err)?;
        root.draw(&Rectangle::new(
            [ipt([rect[0], rect[1]]), ipt([rect[2], rect[3]])],
            WHITE.mix(0.9).filled(),
        ))
        .map_err(err)?;
        root.draw(&Rectangle::new(
            [ipt([rect[0], rect[1]]), ipt([rect[2], rect[3]])],
            BOUNDARY.stroke_width(1),
        ))
        .map_err(err)?;
        let center = [(rect[0] + rect[2]) / 2.0, (rect[1] + rect[3]) / 2.0];
        root.draw(&Text::new(
            cell.label.clone(),
            ipt(center),
            text_style(size, BLACK, HPos::Center, VPos::Center),
        ))
        .map_err(err)?;
    }
    Ok(unlabeled)
}

/// A tick label without trailing zeros (`100`, `2.5`).
pub(crate) fn tick_label(v: f64) -> String {
    let text = format!("{v:.6}");
    let text = text.trim_end_matches('0').trim_end_matches('.');
    if text == "-0" {
        "0".to_string()
    } else {
        text.to_string()
    }
}

/// The fill of each cell in scene order.
fn region_colors(scene: &PartitionScene, mode: &ColorMode) -> Vec<RGBColor> {
    match mode {
        ColorMode::Region => {
            let index: std::collections::HashMap<usize, usize> = scene
                .cells
                .iter()
                .enumerate()
                .map(|(k, c)| (c.id, k))
                .collect();
            let edges: Vec<(usize, usize)> = scene
                .adjacency
                .iter()
                .filter_map(|(a, b)| Some((*index.get(a)?, *index.get(b)?)))
                .collect();
            colors::greedy_coloring(scene.cells.len(), &edges, REGION_PALETTE.len())
                .into_iter()
                .map(|c| REGION_PALETTE[c % REGION_PALETTE.len()])
                .collect()
        }
        ColorMode::Value { .. } => {
            let range = value_range(scene);
            scene
                .cells
                .iter()
                .map(|c| match (c.value, range) {
                    (Some(v), Some(r)) if v.is_finite() => colors::viridis(r.unit(v)),
                    _ => NO_VALUE,
                })
                .collect()
        }
    }
}

/// The range of the cells' values and of their fields at the vertices.
fn value_range(scene: &PartitionScene) -> Option<ValueRange> {
    let fields = scene
        .cells
        .iter()
        .filter_map(|c| c.shading.as_ref().map(|s| (s, &c.vertices)))
        .flat_map(|(s, vs)| vs.iter().map(move |&v| s.value(v)));
    ValueRange::of(scene.cells.iter().filter_map(|c| c.value).chain(fields))
}

/// Largest side, in pixels, of the small triangles that shade a field.
const SHADE_PIXELS: f64 = 30.0;
/// Most subdivisions per edge of one fan triangle.
const SHADE_MAX_STEPS: usize = 10;

/// Fills a cell (pixels) with its field: a fan of triangles from the
/// centroid, each cut into small triangles of at most about
/// `SHADE_PIXELS` a side, coloured by the field at their centroids. Drawn
/// over the region's own fill.
fn shade<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    frame: &Frame,
    poly: &[Point],
    field: &super::Shading,
    range: ValueRange,
    tags: &mut SvgTags,
) -> DrawResult {
    let center = geometry::centroid(poly);
    let side = |p: Point, q: Point| (p[0] - q[0]).hypot(p[1] - q[1]);
    for k in 0..poly.len() {
        let (a, b, c) = (center, poly[k], poly[(k + 1) % poly.len()]);
        let longest = side(a, b).max(side(b, c)).max(side(a, c));
        let n = ((longest / SHADE_PIXELS).ceil() as usize).clamp(1, SHADE_MAX_STEPS);
        let at = |i: usize, j: usize| {
            let (s, t) = (i as f64 / n as f64, j as f64 / n as f64);
            [
                a[0] + s * (b[0] - a[0]) + t * (c[0] - a[0]),
                a[1] + s * (b[1] - a[1]) + t * (c[1] - a[1]),
            ]
        };
        for i in 0..n {
            for j in 0..n - i {
                let mut triangles = vec![[at(i, j), at(i + 1, j), at(i, j + 1)]];
                if i + j + 1 < n {
                    triangles.push([at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)]);
                }
                for t in triangles {
                    let mid = [
                        (t[0][0] + t[1][0] + t[2][0]) / 3.0,
                        (t[0][1] + t[1][1] + t[2][1]) / 3.0,
                    ];
                    let color = colors::viridis(range.unit(field.value(frame.unmap(mid))));
                    fill(root, &t, color, tags, None)?;
                }
            }
        }
    }
    Ok(())
}

/// Distinct path names in order of first appearance.
fn path_names(scene: &PartitionScene) -> Vec<String> {
    let mut names: Vec<String> = Vec::new();
    for p in &scene.paths {
        if !names.contains(&p.name) {
            names.push(p.name.clone());
        }
    }
    names
}

pub(super) fn fill<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    poly: &[Point],
    color: RGBColor,
    tags: &mut SvgTags,
    tag: Option<String>,
) -> DrawResult {
    let pts: Vec<(i32, i32)> = poly.iter().map(|&p| ipt(p)).collect();
    root.draw(&Polygon::new(pts, color.filled())).map_err(err)?;
    tags.polygon(tag);
    Ok(())
}

fn closed_line<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    poly: &[Point],
    color: RGBColor,
    width: u32,
) -> DrawResult {
    let mut pts: Vec<(i32, i32)> = poly.iter().map(|&p| ipt(p)).collect();
    if let Some(&first) = pts.first() {
        pts.push(first);
    }
    root.draw(&PathElement::new(pts, color.stroke_width(width)))
        .map_err(err)
}

/// Diagonal hatching (45 degrees, rising) of a polygon in pixels: scanlines
/// of the polygon rotated by 45 degrees, rotated back.
pub(super) fn hatch<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    poly: &[Point],
    spacing: f64,
    width: u32,
) -> DrawResult {
    let r = std::f64::consts::FRAC_1_SQRT_2;
    let rotate = |p: Point| [(p[0] - p[1]) * r, (p[0] + p[1]) * r];
    let back = |q: Point| [(q[0] + q[1]) * r, (q[1] - q[0]) * r];
    let rotated: Vec<Point> = poly.iter().map(|&p| rotate(p)).collect();
    let Some(b) = geometry::bbox(&rotated) else {
        return Ok(());
    };
    let mut y = (b[1] / spacing).ceil() * spacing;
    while y < b[3] {
        for pair in geometry::scanline(&rotated, y).chunks(2) {
            if let [xa, xb] = pair {
                let (p, q) = (back([*xa, y]), back([*xb, y]));
                root.draw(&PathElement::new(
                    vec![ipt(p), ipt(q)],
                    HATCH.stroke_width(width),
                ))
                .map_err(err)?;
            }
        }
        y += spacing;
    }
    Ok(())
}

/// Dashes of `on` pixels every `on + off` pixels along a polyline.
pub(super) fn dashes(points: &[Point], on: f64, off: f64) -> Vec<Vec<Point>> {
    let mut out = Vec::new();
    let mut current: Vec<Point> = Vec::new();
    let mut phase = 0.0; // distance into the current on+off period
    for w in points.windows(2) {
        let (a, b) = (w[0], w[1]);
        let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
        let mut t = 0.0;
        while t < len {
            let drawing = phase < on;
            let room = if drawing {
                on - phase
            } else {
                on + off - phase
            };
            let step = room.min(len - t);
            let p = |s: f64| {
                [
                    a[0] + (b[0] - a[0]) * s / len,
                    a[1] + (b[1] - a[1]) * s / len,
                ]
            };
            if drawing {
                if current.is_empty() {
                    current.push(p(t));
                }
                current.push(p(t + step));
            }
            t += step;
            phase += step;
            if phase >= on && drawing {
                out.push(std::mem::take(&mut current));
            }
            if phase >= on + off {
                phase = 0.0;
            }
        }
    }
    if current.len() >= 2 {
        out.push(current);
    }
    out
}

pub(super) fn circle<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    at: Point,
    radius: f64,
    color: RGBColor,
    tags: &mut SvgTags,
    tag: Option<String>,
) -> DrawResult {
    root.draw(&Circle::new(
        ipt(at),
        radius.max(1.0).round() as i32,
        color.filled(),
    ))
    .map_err(err)?;
    tags.circle(tag);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_titles_shrink_to_fit() {
        super::super::ensure_fonts().unwrap();
        let title = "real-time (6 intervals): a homotopy per sample interval (54 regions)";
        let size = fit_size(title, 36.0, FontStyle::Bold, 600.0);
        assert!(size < 36.0 && measure_styled(title, size, FontStyle::Bold).0 <= 601.0);
        assert_eq!(fit_size("short", 36.0, FontStyle::Bold, 600.0), 36.0);
    }

    #[test]
    fn tick_labels_drop_trailing_zeros() {
        assert_eq!(
            (tick_label(100.0), tick_label(2.5), tick_label(-0.0)),
            ("100".into(), "2.5".into(), "0".into())
        );
    }

    #[test]
    fn dashes_cover_about_the_on_fraction() {
        let d = dashes(&[[0.0, 0.0], [100.0, 0.0]], 6.0, 4.0);
        let total: f64 = d
            .iter()
            .map(|s| s.windows(2).map(|w| (w[1][0] - w[0][0]).abs()).sum::<f64>())
            .sum();
        assert_eq!(d.len(), 10);
        assert!((total - 60.0).abs() < 1e-9, "{total}");
    }
}
