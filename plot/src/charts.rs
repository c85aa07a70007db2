//! Charts for the traffic study, from plain series so they do not depend on
//! the traffic crate's JSON: active-set changes per control cycle for the
//! three strategies (the paper's Figs. 7 and 8, as grouped bars or lines),
//! average changes against the number of sample intervals n_s (Fig. 6),
//! CPU time per cycle and queue trajectories (lines). Several charts stack
//! vertically into one image, one panel each, so that the three strategies
//! can also be compared panel by panel on a shared x range.
//!
//! In the SVG, bars carry `class="bar" data-series="K"` and line markers
//! `class="point" data-series="K"` (K is the series' index in its chart).

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

use super::colors::CHART_PALETTE;
use super::draw::{fit_size, ipt, measure, text_style, tick_label, Metrics};
use super::svg_tags::SvgTags;
use super::{ensure_fonts, PlotError, FONT_FAMILY};

/// One named sequence of values (NaN: missing, drawn as a gap).
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    pub name: String,
    pub values: Vec<f64>,
}

impl Series {
    pub fn new(name: impl Into<String>, values: Vec<f64>) -> Self {
        Self {
            name: name.into(),
            values,
        }
    }
}

/// How a chart draws its series.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ChartKind {
    /// Lines through the values, with a marker per value when there are
    /// few enough values to see them.
    #[default]
    Line,
    /// Grouped bars: at each x, one bar per series side by side.
    Bar,
}

/// One panel.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Chart {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub kind: ChartKind,
    /// The x of each value; None: 1, 2, ... (control cycles).
    pub x: Option<Vec<f64>>,
    pub series: Vec<Series>,
    /// A logarithmic y axis (for CPU times spanning decades); values <= 0
    /// are left out.
    pub log_y: bool,
}

impl Chart {
    pub fn new(
        kind: ChartKind,
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            kind,
            x: None,
            series: Vec::new(),
            log_y: false,
        }
    }

    pub fn with_log_y(mut self) -> Self {
        self.log_y = true;
        self
    }

    pub fn with_x(mut self, x: Vec<f64>) -> Self {
        self.x = Some(x);
        self
    }

    pub fn with_series(mut self, series: Series) -> Self {
        self.series.push(series);
        self
    }

    /// The x of value k.
    fn x_at(&self, k: usize) -> f64 {
        self.x.as_ref().map_or((k + 1) as f64, |x| x[k])
    }

    fn len(&self) -> usize {
        self.series
            .iter()
            .map(|s| s.values.len())
            .max()
            .unwrap_or(0)
    }

    fn validate(&self, index: usize) -> Result<(), PlotError> {
        let field = |f: &str| format!("charts[{index}].{f}");
        if self.series.is_empty() {
            return Err(PlotError::invalid(
                field("series"),
                "a chart needs at least one series",
            ));
        }
        let n = self.len();
        if n == 0 {
            return Err(PlotError::invalid(field("series"), "every series is empty"));
        }
        if let Some(x) = &self.x {
            if x.len() < n {
                return Err(PlotError::invalid(
                    field("x"),
                    format!("{} x values for series of length {n}", x.len()),
                ));
            }
            if let Some(k) = x.iter().position(|v| !v.is_finite()) {
                return Err(PlotError::invalid(
                    field(&format!("x[{k}]")),
                    "x values must be finite",
                ));
            }
        }
        if self.log_y
            && !self
                .series
                .iter()
                .flat_map(|s| &s.values)
                .any(|v| *v > 0.0 && v.is_finite())
        {
            return Err(PlotError::invalid(
                field("series"),
                "a logarithmic axis needs a positive value",
            ));
        }
        for (s, series) in self.series.iter().enumerate() {
            if series.values.iter().any(|v| v.is_infinite()) {
                return Err(PlotError::invalid(
                    field(&format!("series[{s}]")),
                    "values must be finite or NaN (missing)",
                ));
            }
        }
        Ok(())
    }

    /// `[x_min, x_max, y_min, y_max]`: bars get half a spacing of room at
    /// both ends; y starts at zero for non-negative data.
    fn ranges(&self) -> [f64; 4] {
        let n = self.len();
        let xs: Vec<f64> = (0..n).map(|k| self.x_at(k)).collect();
        let (mut x0, mut x1) = xs
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        let spacing = bar_spacing(&xs);
        if self.kind == ChartKind::Bar || x1 <= x0 {
            x0 -= spacing / 2.0;
            x1 += spacing / 2.0;
        }
        if self.log_y {
            let positive = self
                .series
                .iter()
                .flat_map(|s| s.values.iter().copied())
                .filter(|v| v.is_finite() && *v > 0.0);
            let (lo, hi) =
                positive.fold((f64::INFINITY, 0.0_f64), |(a, b), v| (a.min(v), b.max(v)));
            return [x0, x1, lo / 1.5, hi * 1.5];
        }
        let values = self
            .series
            .iter()
            .flat_map(|s| s.values.iter().copied())
            .filter(|v| v.is_finite());
        let (lo, hi) = values.fold((0.0_f64, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
        let hi = if hi.is_finite() && hi > lo {
            hi
        } else {
            lo + 1.0
        };
        [x0, x1, lo, hi + 0.08 * (hi - lo)]
    }
}

/// The smallest gap between consecutive x values (1 for one value).
fn bar_spacing(xs: &[f64]) -> f64 {
    let mut sorted = xs.to_vec();
    sorted.sort_by(f64::total_cmp);
    let gap = sorted
        .windows(2)
        .map(|w| w[1] - w[0])
        .filter(|d| *d > 0.0)
        .fold(f64::INFINITY, f64::min);
    if gap.is_finite() {
        gap
    } else {
        1.0
    }
}

/// More values than this per series and line charts draw no markers.
const MARKER_LIMIT: usize = 120;

/// The charts, stacked, as an SVG document.
pub fn render_chart_svg(charts: &[Chart], width: u32, height: u32) -> Result<String, PlotError> {
    ensure_fonts()?;
    validate(charts)?;
    let mut text = String::new();
    let mut tags = SvgTags::default();
    {
        let root = SVGBackend::with_string(&mut text, (width, height)).into_drawing_area();
        draw_charts(&root, charts, &mut tags)?;
        root.present().map_err(PlotError::render)?;
    }
    tags.apply(&text)
}

/// The charts, stacked, as a PNG file.
pub fn render_chart_png(
    charts: &[Chart],
    path: impl AsRef<Path>,
    width: u32,
    height: u32,
) -> Result<(), PlotError> {
    ensure_fonts()?;
    validate(charts)?;
    let path = path.as_ref();
    let mut tags = SvgTags::default();
    let root = BitMapBackend::new(path, (width, height)).into_drawing_area();
    draw_charts(&root, charts, &mut tags)?;
    root.present().map_err(|e| PlotError::Io {
        path: path.display().to_string(),
        reason: e.to_string(),
    })
}

fn validate(charts: &[Chart]) -> Result<(), PlotError> {
    if charts.is_empty() {
        return Err(PlotError::invalid("charts", "nothing to draw"));
    }
    charts
        .iter()
        .enumerate()
        .try_for_each(|(k, c)| c.validate(k))
}

fn err<E: std::error::Error + Send + Sync>(e: DrawingAreaErrorKind<E>) -> PlotError {
    PlotError::render(e)
}

fn draw_charts<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    charts: &[Chart],
    tags: &mut SvgTags,
) -> Result<(), PlotError> {
    root.fill(&WHITE).map_err(err)?;
    let (width, _) = root.dim_in_pixel();
    // Each panel is sized like a full picture of its own height, so fonts
    // stay readable however many panels share the image.
    let panels = root.split_evenly((charts.len(), 1));
    for (chart, area) in charts.iter().zip(&panels) {
        // Fonts follow the width: a short panel keeps readable text.
        let m = Metrics::new(width, u32::MAX, 0.85);
        draw_chart(area, chart, &m, tags)?;
    }
    Ok(())
}

fn draw_chart<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    chart: &Chart,
    m: &Metrics,
    tags: &mut SvgTags,
) -> Result<(), PlotError> {
    let [x0, x1, y0, y1] = chart.ranges();
    // The title, then the legend row (for several series), then the plot:
    // drawn by hand so that the legend sits between title and data.
    let (panel_w, _) = area.dim_in_pixel();
    let title_size = fit_size(
        &chart.title,
        m.title * 0.9,
        FontStyle::Normal,
        panel_w as f64 - m.px(20.0),
    );
    let title_h = if chart.title.is_empty() {
        0.0
    } else {
        title_size * 1.3
    };
    let legend_h = if chart.series.len() > 1 {
        legend_height(m)
    } else {
        0.0
    };
    if title_h > 0.0 {
        let style = text_style(title_size, BLACK, HPos::Center, VPos::Center);
        area.draw(&Text::new(
            chart.title.clone(),
            ipt([panel_w as f64 / 2.0, m.px(10.0) + title_h / 2.0]),
            style,
        ))
        .map_err(err)?;
    }
    let mut builder = ChartBuilder::on(area);
    builder
        .margin(m.px(16.0))
        .margin_top(m.px(14.0) + title_h + legend_h)
        .x_label_area_size(m.px(70.0))
        .y_label_area_size(m.px(100.0));
    // Counts (every value an integer) get labels at integers only.
    let integral = !chart.log_y
        && chart
            .series
            .iter()
            .flat_map(|s| &s.values)
            .all(|v| !v.is_finite() || v.fract() == 0.0);
    let y_tick = |v: f64| {
        if integral && v.fract().abs() > 1e-9 {
            String::new()
        } else {
            tick_label(v)
        }
    };
    // The two axis types are different chart types in plotters; both end in
    // a data-to-pixel map and the plotting area's pixel range.
    macro_rules! mesh {
        ($ctx:expr) => {
            $ctx.configure_mesh()
                .light_line_style(RGBColor(238, 238, 238))
                .bold_line_style(RGBColor(215, 215, 215))
                .x_desc(chart.x_label.as_str())
                .y_desc(chart.y_label.as_str())
                .axis_desc_style((FONT_FAMILY, m.axis).into_font())
                .label_style((FONT_FAMILY, m.tick).into_font())
                .x_labels(10)
                .y_labels(6)
                .x_label_formatter(&|v| tick_label(*v))
                .y_label_formatter(&|v| y_tick(*v))
                .draw()
                .map_err(err)?
        };
    }
    let (xr, yr) = if chart.log_y {
        let mut ctx = builder
            .build_cartesian_2d(x0..x1, (y0..y1).log_scale())
            .map_err(err)?;
        mesh!(ctx);
        ctx.plotting_area().get_pixel_range()
    } else {
        let mut ctx = builder.build_cartesian_2d(x0..x1, y0..y1).map_err(err)?;
        mesh!(ctx);
        ctx.plotting_area().get_pixel_range()
    };
    // Data to pixels over the plotting area, as plotters maps them; the
    // ranges are the backend's, drawing on the panel is relative to it.
    let base = area.get_base_pixel();
    let y_unit = |y: f64| {
        if chart.log_y {
            (y.log10() - y0.log10()) / (y1.log10() - y0.log10())
        } else {
            (y - y0) / (y1 - y0)
        }
    };
    let to_px = |x: f64, y: f64| {
        let px = (xr.start - base.0) as f64 + (x - x0) / (x1 - x0) * (xr.end - xr.start) as f64;
        let py = (yr.end - base.1) as f64 - y_unit(y) * (yr.end - yr.start) as f64;
        (px.round() as i32, py.round() as i32)
    };
    let n = chart.len();
    let xs: Vec<f64> = (0..n).map(|k| chart.x_at(k)).collect();
    let drawable = |v: f64| v.is_finite() && (!chart.log_y || v > 0.0);
    match chart.kind {
        ChartKind::Bar => {
            let spacing = bar_spacing(&xs);
            let group = 0.8 * spacing;
            let bar = group / chart.series.len() as f64;
            for (s, series) in chart.series.iter().enumerate() {
                let color = CHART_PALETTE[s % CHART_PALETTE.len()];
                for (k, &v) in series.values.iter().enumerate() {
                    if !drawable(v) {
                        continue;
                    }
                    let left = xs[k] - group / 2.0 + s as f64 * bar;
                    let (a, b) = (to_px(left, 0.0_f64.max(y0)), to_px(left + bar, v));
                    // At least one pixel wide, so a dense chart keeps every bar.
                    let (xa, xb) = (a.0.min(b.0), a.0.max(b.0).max(a.0.min(b.0) + 1));
                    let pts = vec![(xa, a.1), (xb, a.1), (xb, b.1), (xa, b.1)];
                    area.draw(&Polygon::new(pts, color.mix(0.85).filled()))
                        .map_err(err)?;
                    tags.polygon(Some(format!(r#"class="bar" data-series="{s}""#)));
                }
            }
        }
        ChartKind::Line => {
            let width = m.px(2.5).max(1.0) as u32;
            for (s, series) in chart.series.iter().enumerate() {
                let color = CHART_PALETTE[s % CHART_PALETTE.len()];
                // NaN splits the line.
                let mut run: Vec<(i32, i32)> = Vec::new();
                for (k, &v) in series.values.iter().enumerate() {
                    if drawable(v) {
                        run.push(to_px(xs[k], v));
                    } else if !run.is_empty() {
                        area.draw(&PathElement::new(
                            std::mem::take(&mut run),
                            color.stroke_width(width),
                        ))
                        .map_err(err)?;
                    }
                }
                if !run.is_empty() {
                    area.draw(&PathElement::new(run, color.stroke_width(width)))
                        .map_err(err)?;
                }
                if series.values.len() <= MARKER_LIMIT {
                    for (k, &v) in series
                        .values
                        .iter()
                        .enumerate()
                        .filter(|(_, v)| drawable(**v))
                    {
                        area.draw(&Circle::new(
                            to_px(xs[k], v),
                            m.px(4.0).max(2.0) as i32,
                            color.filled(),
                        ))
                        .map_err(err)?;
                        tags.circle(Some(format!(r#"class="point" data-series="{s}""#)));
                    }
                }
            }
        }
    }
    if chart.series.len() > 1 {
        draw_chart_legend(
            area,
            chart,
            m,
            [
                xr.start as f64 - base.0 as f64,
                yr.start as f64 - base.1 as f64,
            ],
        )?;
    }
    Ok(())
}

/// Series names in one row between the title and the plot, starting at
/// the plot's left edge, so the legend never hides data. `origin` is the
/// plot's upper left corner in the area's pixels.
fn draw_chart_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    chart: &Chart,
    m: &Metrics,
    origin: [f64; 2],
) -> Result<(), PlotError> {
    let size = m.legend;
    let swatch = size * 1.5;
    let gap = m.px(10.0);
    let y = origin[1] - legend_height(m) / 2.0;
    let mut x = origin[0];
    for (s, series) in chart.series.iter().enumerate() {
        let color = CHART_PALETTE[s % CHART_PALETTE.len()];
        match chart.kind {
            ChartKind::Bar => area
                .draw(&Rectangle::new(
                    [ipt([x, y - size * 0.4]), ipt([x + swatch, y + size * 0.4])],
                    color.mix(0.85).filled(),
                ))
                .map_err(err)?,
            ChartKind::Line => area
                .draw(&PathElement::new(
                    vec![ipt([x, y]), ipt([x + swatch, y])],
                    color.stroke_width(m.px(3.0).max(1.0) as u32),
                ))
                .map_err(err)?,
        }
        let style = text_style(size, BLACK, HPos::Left, VPos::Center);
        area.draw(&Text::new(
            series.name.clone(),
            ipt([x + swatch + gap / 2.0, y]),
            style,
        ))
        .map_err(err)?;
        x += swatch + gap + measure(&series.name, size).0 + 2.0 * gap;
    }
    Ok(())
}

/// The strip reserved above each plot for its legend row.
fn legend_height(m: &Metrics) -> f64 {
    m.legend * 1.8
}

#[cfg(test)]
mod tests {
    use super::*;

    fn changes() -> Chart {
        Chart::new(
            ChartKind::Bar,
            "changes",
            "control cycle",
            "active-set changes",
        )
        .with_series(Series::new("MPC", vec![5.0, 6.0, 4.0, 7.0]))
        .with_series(Series::new("MPC-oass", vec![1.0, 0.0, 2.0, f64::NAN]))
        .with_series(Series::new("MPC-ours", vec![0.0, 0.0, 1.0, 0.0]))
    }

    #[test]
    fn bars_one_per_finite_value() {
        let svg = render_chart_svg(&[changes()], 900, 500).unwrap();
        assert_eq!(svg.matches(r#"class="bar""#).count(), 11);
        assert_eq!(svg.matches(r#"data-series="1""#).count(), 3);
    }

    #[test]
    fn lines_mark_each_value_and_panels_stack() {
        let sweep = Chart::new(ChartKind::Line, "n_s sweep", "n_s", "mean changes")
            .with_x(vec![1.0, 5.0, 10.0, 30.0, 60.0])
            .with_series(Series::new(
                "MPC-ours, last interval",
                vec![3.0, 1.2, 0.6, 0.2, 0.1],
            ));
        let svg = render_chart_svg(&[sweep.clone(), changes()], 1000, 1200).unwrap();
        assert_eq!(svg.matches(r#"class="point""#).count(), 5);
        assert_eq!(svg.matches(r#"class="bar""#).count(), 11);
        assert!(svg.contains("n_s sweep") && svg.contains("MPC-oass"));
    }

    #[test]
    fn bad_charts_are_rejected() {
        assert!(render_chart_svg(&[], 800, 600).is_err());
        let short_x = changes().with_x(vec![1.0]);
        let err = render_chart_svg(&[short_x], 800, 600).unwrap_err();
        assert!(
            matches!(err, PlotError::InvalidScene { ref field, .. } if field == "charts[0].x"),
            "{err}"
        );
        let inf = Chart::new(ChartKind::Line, "", "", "")
            .with_series(Series::new("a", vec![f64::INFINITY]));
        assert!(render_chart_svg(&[inf], 800, 600).is_err());
    }

    #[test]
    fn spacing_and_ranges() {
        assert_eq!(bar_spacing(&[1.0, 2.0, 4.0]), 1.0);
        assert_eq!(bar_spacing(&[3.0]), 1.0);
        let r = changes().ranges();
        assert_eq!((r[0], r[1], r[2]), (0.5, 4.5, 0.0));
        assert!(r[3] > 7.0);
    }
}
