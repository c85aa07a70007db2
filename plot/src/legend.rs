//! The legend panel beside a partition: what the fills (palette or colour
//! bar), the hatching, the outline, each path style and the breakpoint
//! markers mean, so that a picture reads without its caption.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::colors::{self, ValueRange, PATH_PALETTE, REGION_PALETTE};
use super::draw::{
    circle, dashes, err, hatch, ipt, measure, text_style, DrawResult, Metrics, BOUNDARY,
    INFEASIBLE_FILL, NO_VALUE,
};
use super::geometry::Point;
use super::svg_tags::SvgTags;
use super::{ColorMode, PartitionScene, PathStyle, PlotOptions, FONT_FAMILY};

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
                area.draw(&Rectangle::new(
                    [
                        ipt([x, y - swatch / 2.0]),
                        ipt([x + swatch, y + swatch / 2.0]),
                    ],
                    colors::viridis(0.5).filled(),
                ))
                .map_err(err)?;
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
    if scene.paths.iter().any(|p| !p.breakpoints.is_empty()) {
        let r = m.px(7.0);
        circle(area, [x + swatch / 2.0, y], r, PATH_PALETTE[0], tags, None)?;
        circle(area, [x + swatch / 2.0, y], r * 0.5, WHITE, tags, None)?;
        text("breakpoint:", [text_x, y], m.legend)?;
        y += m.legend * 1.2;
        text("+r row r enters,", [text_x, y], m.legend * 0.9)?;
        y += m.legend * 1.1;
        text("\u{2212}r row r leaves", [text_x, y], m.legend * 0.9)?;
        y += row;
    }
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
        for k in 0..=4 {
            let t = k as f64 / 4.0;
            let v = range.min + t * (range.max - range.min);
            let ty = y + (1.0 - t) * bar_h;
            area.draw(&PathElement::new(
                vec![ipt([x + swatch, ty]), ipt([x + swatch + m.px(6.0), ty])],
                BLACK.stroke_width(1),
            ))
            .map_err(err)?;
            text(&format_tick(v, range), [text_x, ty], m.tick * 0.9)?;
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

/// A tick value with as many decimals as the range needs.
fn format_tick(v: f64, range: ValueRange) -> String {
    let span = (range.max - range.min).abs().max(v.abs() * 1e-12);
    if span == 0.0 || v.abs() >= 1e5 || (v != 0.0 && v.abs() < 1e-3) {
        return format!("{v:.3e}");
    }
    if v.fract() == 0.0 && range.min.fract() == 0.0 && range.max.fract() == 0.0 {
        // Integer data (counts) on integer ticks.
        return format!("{v:.0}");
    }
    let decimals = (1.0 - span.log10().floor()).clamp(0.0, 6.0) as usize;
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
    fn ticks_and_wrapping() {
        let r = ValueRange { min: 0.0, max: 0.5 };
        assert_eq!(format_tick(0.25, r), "0.25");
        let r = ValueRange { min: 0.0, max: 4.0 };
        assert_eq!(
            (format_tick(4.0, r), format_tick(1.5, r)),
            ("4".into(), "1.5".into())
        );
        let r = ValueRange {
            min: 0.0,
            max: 300.0,
        };
        assert_eq!(format_tick(150.0, r), "150");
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
