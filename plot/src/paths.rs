//! Path overlays on a partition: homotopies as solid lines with an arrow
//! head, the real-time variant's sample intervals as dashed lines with a
//! marker at each interval end, breakpoint markers (ring: active-set change,
//! square: infeasible ahead, diamond: interrupted), and their annotations
//! placed by the rule of [`labels::place_annotation_avoiding`]: clear of
//! region labels, markers and each other, off the paths where possible,
//! moved out on a leader line when the first ring is full.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::colors::PATH_PALETTE;
use super::draw::{
    circle, dashes, err, fill, ipt, measure_styled, DrawResult, Frame, Metrics, INFEASIBLE_STOP,
};
use super::geometry::Point;
use super::labels::{self, Rect};
use super::svg_tags::SvgTags;
use super::{BreakpointKind, PartitionScene, PathStyle, FONT_FAMILY};

/// Draws every path of the scene: lines, then markers, then annotations,
/// so that text is never under a line of a later path.
pub(super) fn draw_paths<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    scene: &PartitionScene,
    frame: &Frame,
    m: &Metrics,
    names: &[String],
    segments: &[[Point; 2]],
    obstacles: &mut Vec<Rect>,
    tags: &mut SvgTags,
) -> DrawResult {
    let color_of = |name: &str| {
        PATH_PALETTE[names.iter().position(|n| n == name).unwrap_or(0) % PATH_PALETTE.len()]
    };
    let line = m.px(3.0).max(1.0) as u32;
    // Lines first, markers over all lines, annotations over everything.
    for path in &scene.paths {
        let color = color_of(&path.name);
        let pts: Vec<Point> = path.points.iter().map(|&p| frame.map(p)).collect();
        match path.style {
            PathStyle::Homotopy => {
                root.draw(&PathElement::new(
                    pts.iter().map(|&p| ipt(p)).collect::<Vec<_>>(),
                    color.stroke_width(line),
                ))
                .map_err(err)?;
                if let Some(head) = arrow_head(&pts, m.px(16.0)) {
                    fill(root, &head, color, tags, None)?;
                }
            }
            PathStyle::SampleInterval { .. } => {
                for dash in dashes(&pts, m.px(7.0), m.px(5.0)) {
                    root.draw(&PathElement::new(
                        dash.iter().map(|&p| ipt(p)).collect::<Vec<_>>(),
                        color.stroke_width(line),
                    ))
                    .map_err(err)?;
                }
            }
        }
    }
    for path in &scene.paths {
        let color = color_of(&path.name);
        let pts: Vec<Point> = path.points.iter().map(|&p| frame.map(p)).collect();
        let end_radius = match path.style {
            PathStyle::Homotopy => m.px(6.0),
            PathStyle::SampleInterval { .. } => m.px(4.5),
        };
        let marker = |p: Point| {
            [
                p[0] - end_radius,
                p[1] - end_radius,
                p[0] + end_radius,
                p[1] + end_radius,
            ]
        };
        if let Some(&start) = pts.first() {
            circle(
                root,
                start,
                end_radius,
                color,
                tags,
                Some(r#"class="path-start""#.into()),
            )?;
            obstacles.push(marker(start));
        }
        if let (PathStyle::SampleInterval { .. }, Some(&end)) = (path.style, pts.last()) {
            circle(
                root,
                end,
                end_radius,
                color,
                tags,
                Some(r#"class="path-end""#.into()),
            )?;
            obstacles.push(marker(end));
        }
        for bp in &path.breakpoints {
            let at = frame.map(bp.at);
            let r = m.px(7.0);
            match bp.kind {
                BreakpointKind::Change => {
                    circle(
                        root,
                        at,
                        r,
                        color,
                        tags,
                        Some(r#"class="breakpoint" data-kind="change""#.into()),
                    )?;
                    circle(root, at, r * 0.5, WHITE, tags, None)?;
                }
                BreakpointKind::Infeasible => {
                    let square = vec![
                        [at[0] - r, at[1] - r],
                        [at[0] + r, at[1] - r],
                        [at[0] + r, at[1] + r],
                        [at[0] - r, at[1] + r],
                    ];
                    fill(
                        root,
                        &square,
                        INFEASIBLE_STOP,
                        tags,
                        Some(r#"class="breakpoint" data-kind="infeasible""#.into()),
                    )?;
                }
                BreakpointKind::Interrupted => {
                    let diamond = vec![
                        [at[0], at[1] - r],
                        [at[0] + r, at[1]],
                        [at[0], at[1] + r],
                        [at[0] - r, at[1]],
                    ];
                    fill(
                        root,
                        &diamond,
                        color,
                        tags,
                        Some(r#"class="breakpoint" data-kind="interrupted""#.into()),
                    )?;
                }
            }
            obstacles.push([at[0] - r, at[1] - r, at[0] + r, at[1] + r]);
        }
    }
    // Point labels already written: a chain of paths names each joint once
    // (the end of one cycle's path is the start of the next).
    let mut written: Vec<(Point, String)> = Vec::new();
    let gaps = [m.px(9.0), m.px(26.0), m.px(46.0), m.px(70.0)];
    for path in &scene.paths {
        let color = color_of(&path.name);
        let map = |p: &[f64; 2]| frame.map(*p);
        let mut notes: Vec<(Point, String, bool)> = path
            .breakpoints
            .iter()
            .map(|b| (frame.map(b.at), b.text.clone(), false))
            .collect();
        if let (Some(t), Some(p)) = (&path.start_label, path.points.first()) {
            notes.push((map(p), t.clone(), true));
        }
        if let (Some(t), Some(p)) = (&path.end_label, path.points.last()) {
            notes.push((map(p), t.clone(), true));
        }
        for (at, text, italic) in notes.into_iter().filter(|n| !n.1.is_empty()) {
            let same =
                |(p, t): &(Point, String)| t == &text && (p[0] - at[0]).hypot(p[1] - at[1]) < 2.0;
            if italic && written.iter().any(same) {
                continue;
            }
            written.push((at, text.clone()));
            let size = m.annotation;
            let font_style = if italic {
                FontStyle::Italic
            } else {
                FontStyle::Bold
            };
            let (w, h) = measure_styled(&text, size, font_style);
            let pad = m.px(3.0);
            let (rect, ring) = labels::place_annotation_avoiding(
                at,
                (w + 2.0 * pad, h + 2.0 * pad),
                &gaps,
                obstacles,
                segments,
                frame.px,
            );
            obstacles.push(rect);
            if ring > 0 {
                // Moved out to find room: a leader line says whose it is.
                let end = [at[0].clamp(rect[0], rect[2]), at[1].clamp(rect[1], rect[3])];
                root.draw(&PathElement::new(
                    vec![ipt(at), ipt(end)],
                    color.mix(0.7).stroke_width(1),
                ))
                .map_err(err)?;
            }
            root.draw(&Rectangle::new(
                [ipt([rect[0], rect[1]]), ipt([rect[2], rect[3]])],
                WHITE.mix(0.85).filled(),
            ))
            .map_err(err)?;
            let style = TextStyle::from((FONT_FAMILY, size, font_style).into_font())
                .color(&color)
                .pos(Pos::new(HPos::Center, VPos::Center));
            let center = [(rect[0] + rect[2]) / 2.0, (rect[1] + rect[3]) / 2.0];
            root.draw(&Text::new(text, ipt(center), style))
                .map_err(err)?;
        }
    }
    Ok(())
}

/// A filled triangle at the end of a polyline pointing along its last
/// segment, or None for a path without length.
/// Every path's segments in pixels, which labels and annotations keep off
/// where they can.
pub(super) fn path_segments(scene: &PartitionScene, frame: &Frame) -> Vec<[Point; 2]> {
    scene
        .paths
        .iter()
        .flat_map(|p| {
            p.points
                .windows(2)
                .map(|w| [frame.map(w[0]), frame.map(w[1])])
                .collect::<Vec<_>>()
        })
        .collect()
}

fn arrow_head(pts: &[Point], size: f64) -> Option<Vec<Point>> {
    let end = *pts.last()?;
    let from = pts
        .iter()
        .rev()
        .find(|p| (p[0] - end[0]).hypot(p[1] - end[1]) > 1e-9)?;
    let (dx, dy) = (end[0] - from[0], end[1] - from[1]);
    let len = dx.hypot(dy);
    let (ux, uy) = (dx / len, dy / len);
    let base = [end[0] - ux * size, end[1] - uy * size];
    let half = size * 0.45;
    Some(vec![
        end,
        [base[0] - uy * half, base[1] + ux * half],
        [base[0] + uy * half, base[1] - ux * half],
    ])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arrow_points_forward() {
        let head = arrow_head(&[[0.0, 0.0], [10.0, 0.0]], 4.0).unwrap();
        assert_eq!(head[0], [10.0, 0.0]);
        assert!(head[1][0] < 10.0 && head[2][0] < 10.0);
        assert!(arrow_head(&[[1.0, 1.0]], 4.0).is_none());
    }
}
