//! The legend panel beside a partition: what the fills (palette or colour
//! bar), the hatching, the outline, each path style and the breakpoint
//! markers mean, so that a picture reads without its caption.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::colors::{self, ValueRange, PATH_PALETTE, REGION_PALETTE};
use super::draw::{
    circle, dashes, err, fill, hatch, ipt, measure, text_style, DrawResult, Metrics, BOUNDARY,
    INFEASIBLE_FILL, INFEASIBLE_STOP, NO_VALUE,
};
use super::geometry::Point;
use super::svg_tags::SvgTags;
use super::{
    BreakpointKind, ColorMode, PartitionScene, PathStyle, PlotError, PlotOptions, FONT_FAMILY,
};

pub(super) struct LegendInput<'a> {
    pub(super) scene: &'a PartitionScene,
    pub(super) options: &'a PlotOptions,
    pub(super) names: &'a [String],
    pub(super) unlabeled: &'a [usize],
    pub(super) values: Option<ValueRange>,
}

/// The legend: what the fills, lines and markers mean, the colour bar for
/// scalar colouring, and which regions are too small to carry a label.
pub(super) fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    input: &LegendInput,
    m: &Metrics,
    top: f64,
    tags: &mut SvgTags,
) -> DrawResult {
    // Drawing on the legend's own area: its coordinates start at its left edge.
    let left = 0;
    let (width, height) = area.dim_in_pixel();
    let x = left as f64 + m.px(8.0);
    let right = left as f64 + width as f64 - m.px(10.0);
    let row = m.legend * 1.7;
    let swatch = m.legend * 1.6;
    let mut y = top + m.legend * 0.5;
    let text_x = x + swatch + m.px(10.0);
    let text = |s: &str, at: Point, size: f64| -> DrawResult {
        area.draw(&Text::new(
            s.to_string(),
            ipt(at),
            text_style(size, BLACK, HPos::Left, VPos::Center),
        ))
        .map_err(err)
    };
    let header = |s: &str, y: f64| -> DrawResult {
        let style = TextStyle::from((FONT_FAMILY, m.legend, FontStyle::Bold).into_font())
            .color(&BLACK)
            .pos(Pos::new(HPos::Left, VPos::Center));
        area.draw(&Text::new(s.to_string(), ipt([x, y]), style))
            .map_err(err)
    };
    let scene = input.scene;

    header("Legend", y)?;
    y += row;
    if !scene.cells.is_empty() {
        match &input.options.color {
            ColorMode::Region => {
                let third = swatch / 3.0;
                for k in 0..3 {
                    let x0 = x + k as f64 * third;
                    area.draw(&Rectangle::new(
                        [
                            ipt([x0, y - swatch / 2.0]),
                            ipt([x0 + third, y + swatch / 2.0]),
                        ],
                        REGION_PALETTE[k].filled(),
                    ))
                    .map_err(err)?;
                }
            }
            ColorMode::Value { .. } => {
                // Low, middle and high of the colour bar, as the palette
                // swatch shows three palette colours.
                let third = swatch / 3.0;
                for (k, t) in [0.1, 0.5, 0.9].into_iter().enumerate() {
                    let x0 = x + k as f64 * third;
                    area.draw(&Rectangle::new(
                        [
                            ipt([x0, y - swatch / 2.0]),
                            ipt([x0 + third, y + swatch / 2.0]),
                        ],
                        colors::viridis(t).filled(),
                    ))
                    .map_err(err)?;
                }
            }
        }
        area.draw(&Rectangle::new(
            [
                ipt([x, y - swatch / 2.0]),
                ipt([x + swatch, y + swatch / 2.0]),
            ],
            BOUNDARY.stroke_width(1),
        ))
        .map_err(err)?;
        text(
            &format!("critical region ({})", scene.cells.len()),
            [text_x, y],
            m.legend,
        )?;
        y += row;
    }
    if !scene.infeasible.is_empty() {
        let sq = [
            [x, y - swatch / 2.0],
            [x + swatch, y - swatch / 2.0],
            [x + swatch, y + swatch / 2.0],
            [x, y + swatch / 2.0],
        ];
        area.draw(&Rectangle::new(
            [ipt(sq[0]), ipt(sq[2])],
            INFEASIBLE_FILL.filled(),
        ))
        .map_err(err)?;
        hatch(area, &sq, m.px(7.0).max(3.0), 1)?;
        text("no feasible QP", [text_x, y], m.legend)?;
        y += row;
    }
    if scene.outline.len() >= 3 {
        // An outlined square, not a line: lines in the legend are paths.
        let half = swatch * 0.4;
        area.draw(&Rectangle::new(
            [
                ipt([x + swatch / 2.0 - half, y - half]),
                ipt([x + swatch / 2.0 + half, y + half]),
            ],
            BLACK.stroke_width(m.px(3.0).max(1.0) as u32),
        ))
        .map_err(err)?;
        text("parameter set \u{398}", [text_x, y], m.legend)?;
        y += row;
    }
    let line = m.px(3.0).max(1.0) as u32;
    for (k, name) in input.names.iter().enumerate() {
        let color = PATH_PALETTE[k % PATH_PALETTE.len()];
        let sampled = scene
            .paths
            .iter()
            .any(|p| &p.name == name && matches!(p.style, PathStyle::SampleInterval { .. }));
        if sampled {
            for d in dashes(&[[x, y], [x + swatch, y]], m.px(7.0), m.px(5.0)) {
                area.draw(&PathElement::new(
                    d.iter().map(|&p| ipt(p)).collect::<Vec<_>>(),
                    color.stroke_width(line),
                ))
                .map_err(err)?;
            }
        } else {
            area.draw(&PathElement::new(
                vec![ipt([x, y]), ipt([x + swatch, y])],
                color.stroke_width(line),
            ))
            .map_err(err)?;
        }
        for (i, t) in wrap(name, right - text_x, m.legend).iter().enumerate() {
            text(t, [text_x, y + i as f64 * m.legend * 1.2], m.legend)?;
        }
        y += row
            + (wrap(name, right - text_x, m.legend).len().saturating_sub(1)) as f64
                * m.legend
                * 1.2;
    }
    let has = |kind: BreakpointKind| {
        scene
            .paths
            .iter()
            .flat_map(|p| &p.breakpoints)
            .any(|b| b.kind == kind)
    };
    let r = m.px(7.0);
    let center = [x + swatch / 2.0, y];
    if has(BreakpointKind::Change) {
        circle(area, center, r, PATH_PALETTE[0], tags, None)?;
        circle(area, center, r * 0.5, WHITE, tags, None)?;
        text("breakpoint:", [text_x, y], m.legend)?;
        y += m.legend * 1.2;
        text("+r row r enters,", [text_x, y], m.legend * 0.9)?;
        y += m.legend * 1.1;
        text("\u{2212}r row r leaves", [text_x, y], m.legend * 0.9)?;
        y += row;
    }
    if has(BreakpointKind::Infeasible) {
        let c = [x + swatch / 2.0, y];
        let square = [
            [c[0] - r, c[1] - r],
            [c[0] + r, c[1] - r],
            [c[0] + r, c[1] + r],
            [c[0] - r, c[1] + r],
        ];
        fill(area, &square, INFEASIBLE_STOP, tags, None)?;
        text("path stops: QP infeasible", [text_x, y], m.legend)?;
        y += m.legend * 1.2;
        text("beyond (blocking rows)", [text_x, y], m.legend * 0.9)?;
        y += row;
    }
    if has(BreakpointKind::Interrupted) {
        let c = [x + swatch / 2.0, y];
        let diamond = [
            [c[0], c[1] - r],
            [c[0] + r, c[1]],
            [c[0], c[1] + r],
            [c[0] - r, c[1]],
        ];
        fill(area, &diamond, PATH_PALETTE[0], tags, None)?;
        text("path stops: change", [text_x, y], m.legend)?;
        y += m.legend * 1.2;
        text("budget spent", [text_x, y], m.legend * 0.9)?;
        y += row;
    }
    y = row_key(area, input, m, [x, y], right, height as f64)?;
    if let (ColorMode::Value { name }, Some(range)) = (&input.options.color, input.values) {
        y += m.legend * 0.5;
        header(name, y)?;
        y += row * 0.8;
        let bar_h = (height as f64 * 0.3).max(m.px(120.0));
        let steps = 64;
        for k in 0..steps {
            let t0 = k as f64 / steps as f64;
            let t1 = (k + 1) as f64 / steps as f64;
            // Top of the bar is the maximum.
            let (ya, yb) = (y + (1.0 - t1) * bar_h, y + (1.0 - t0) * bar_h);
            area.draw(&Rectangle::new(
                [ipt([x, ya]), ipt([x + swatch, yb + 1.0])],
                colors::viridis((t0 + t1) / 2.0).filled(),
            ))
            .map_err(err)?;
        }
        area.draw(&Rectangle::new(
            [ipt([x, y]), ipt([x + swatch, y + bar_h])],
            BLACK.stroke_width(1),
        ))
        .map_err(err)?;
        for v in round_ticks(range) {
            let t = range.unit(v);
            let ty = y + (1.0 - t) * bar_h;
            area.draw(&PathElement::new(
                vec![ipt([x + swatch, ty]), ipt([x + swatch + m.px(6.0), ty])],
                BLACK.stroke_width(1),
            ))
            .map_err(err)?;
            text(&format_round_tick(v, range), [text_x, ty], m.tick * 0.9)?;
        }
        y += bar_h + row;
        if scene.cells.iter().any(|c| c.value.is_none()) {
            area.draw(&Rectangle::new(
                [
                    ipt([x, y - swatch / 2.0]),
                    ipt([x + swatch, y + swatch / 2.0]),
                ],
                NO_VALUE.filled(),
            ))
            .map_err(err)?;
            text("no value", [text_x, y], m.legend)?;
            y += row;
        }
    }
    if !input.unlabeled.is_empty() {
        y += m.legend * 0.3;
        // A short list names the regions; a long one would fill the panel.
        let note = if input.unlabeled.len() <= 12 {
            let ids: Vec<String> = input.unlabeled.iter().map(|id| id.to_string()).collect();
            format!("not labelled (no room): {}", ids.join(", "))
        } else {
            format!("{} regions not labelled (no room)", input.unlabeled.len())
        };
        for t in wrap(&note, right - x, m.legend * 0.85) {
            if y > height as f64 - m.legend {
                break;
            }
            text(&t, [x, y], m.legend * 0.85)?;
            y += m.legend * 1.05;
        }
    }
    Ok(())
}

/// "Every row the breakpoints cite and what it means": one entry per row,
/// `24: queue 2 (W-E) >= 0 at step 1`, wrapped to the panel, as many as fit
/// above `bottom` (the rest counted). Returns the y below the list.
fn row_key<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    input: &LegendInput,
    m: &Metrics,
    [x, mut y]: Point,
    right: f64,
    bottom: f64,
) -> Result<f64, PlotError> {
    let meanings = &input.scene.row_meanings;
    let mut rows: Vec<usize> = input
        .scene
        .paths
        .iter()
        .flat_map(|p| &p.breakpoints)
        .flat_map(|b| b.rows.iter().copied())
        .filter(|&r| r < meanings.len())
        .collect();
    rows.sort_unstable();
    rows.dedup();
    if rows.is_empty() {
        return Ok(y);
    }
    let size = m.legend * 0.8;
    let line = size * 1.2;
    let style = |s: f64| text_style(s, BLACK, HPos::Left, VPos::Center);
    area.draw(&Text::new(
        "rows at the breakpoints:".to_string(),
        ipt([x, y]),
        style(size),
    ))
    .map_err(err)?;
    y += line;
    let indent = m.px(12.0);
    for (k, &r) in rows.iter().enumerate() {
        let lines = wrap(&format!("{r}: {}", meanings[r]), right - x - indent, size);
        // Room for this entry and, when more follow, the count line.
        let needed = lines.len() as f64 * line + if k + 1 < rows.len() { line } else { 0.0 };
        if y + needed > bottom - m.legend * 0.5 {
            let rest = rows.len() - k;
            let note = format!("... and {rest} more (row numbers as in G)");
            area.draw(&Text::new(note, ipt([x, y]), style(size)))
                .map_err(err)?;
            return Ok(y + line);
        }
        for (i, l) in lines.iter().enumerate() {
            let at = [if i == 0 { x } else { x + indent }, y];
            area.draw(&Text::new(l.clone(), ipt(at), style(size)))
                .map_err(err)?;
            y += line;
        }
    }
    Ok(y + m.legend * 0.5)
}

/// Tick values of a colour bar at round numbers: multiples of 1, 2, 2.5 or
/// 5 times a power of ten, 3 to 6 of them inside the range (the range's
/// ends when it is a single value).
fn round_ticks(range: ValueRange) -> Vec<f64> {
    let span = range.max - range.min;
    if span.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) || !span.is_finite() {
        return vec![range.min];
    }
    let raw = span / 4.0;
    let power = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0]
        .into_iter()
        .map(|f| f * power)
        .find(|s| span / s <= 5.0)
        .unwrap_or(10.0 * power);
    // A relative slack so that an end on a multiple is kept despite
    // rounding; clamping moves such an end by rounding error only.
    let first = (range.min / step - 1e-9).ceil();
    let last = (range.max / step + 1e-9).floor();
    (first as i64..=last as i64)
        .map(|k| (k as f64 * step).clamp(range.min, range.max))
        // -0.0 reads as 0.
        .map(|v| if v == 0.0 { 0.0 } else { v })
        .collect()
}

/// A round tick value: as many decimals as the tick spacing needs,
/// thousands without an exponent, an exponent only for very large or very
/// small values.
fn format_round_tick(v: f64, range: ValueRange) -> String {
    let ticks = round_ticks(range);
    let step = ticks
        .windows(2)
        .map(|w| w[1] - w[0])
        .next()
        .unwrap_or(v.abs().max(1.0));
    if v != 0.0 && (v.abs() >= 1e7 || v.abs() < 1e-4) {
        return format!("{v:.2e}");
    }
    let decimals = (-(step.log10().floor())).clamp(0.0, 6.0) as usize;
    // 2.5-steps need one more decimal than their power of ten.
    let decimals = if (step / 10f64.powi(-(decimals as i32)) - 2.5).abs() < 1e-9 {
        decimals + 1
    } else {
        decimals
    };
    format!("{v:.decimals$}")
}

/// Greedy word wrap by measured width.
pub(crate) fn wrap(text: &str, width: f64, size: f64) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    let mut current = String::new();
    for word in text.split(' ') {
        let candidate = if current.is_empty() {
            word.to_string()
        } else {
            format!("{current} {word}")
        };
        if measure(&candidate, size).0 > width && !current.is_empty() {
            lines.push(std::mem::replace(&mut current, word.to_string()));
        } else {
            current = candidate;
        }
    }
    if !current.is_empty() {
        lines.push(current);
    }
    lines
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colour_bar_ticks_are_round() {
        let text = |min: f64, max: f64| -> Vec<String> {
            let r = ValueRange { min, max };
            round_ticks(r)
                .iter()
                .map(|&v| format_round_tick(v, r))
                .collect()
        };
        assert_eq!(text(0.0, 0.5), ["0.0", "0.1", "0.2", "0.3", "0.4", "0.5"]);
        assert_eq!(text(0.0, 4.0), ["0", "1", "2", "3", "4"]);
        assert_eq!(text(-13.7, 287.2), ["0", "100", "200"]);
        assert_eq!(text(1234.5, 9876.5), ["2000", "4000", "6000", "8000"]);
        assert_eq!(text(0.0, 10.0), ["0", "2", "4", "6", "8", "10"]);
        assert_eq!(text(0.0, 12.0), ["0.0", "2.5", "5.0", "7.5", "10.0"]);
        assert_eq!(text(3.0, 3.0), ["3"]);
        for (min, max) in [(0.013, 0.0871), (-5.5, -0.2), (17.0, 1.9e6), (0.0, 1e-6)] {
            let ticks = round_ticks(ValueRange { min, max });
            assert!((2..=6).contains(&ticks.len()), "{min}..{max}: {ticks:?}");
            assert!(ticks.iter().all(|t| (min..=max).contains(t)), "{ticks:?}");
        }
        super::super::ensure_fonts().unwrap();
        let lines = wrap(
            "too small to label: 1, 2, 3, 4, 5, 6, 7, 8, 9, 10",
            120.0,
            16.0,
        );
        assert!(lines.len() > 1);
        assert!(lines
            .iter()
            .all(|l| measure(l, 16.0).0 <= 120.0 || !l.contains(' ')));
    }
}
