//! Where text goes. Region labels sit at the region's pole of inaccessibility
//! (the interior point farthest from its boundary, which for long thin
//! regions is far better than the centroid); a label is drawn at the largest
//! of a few font sizes whose text box fits inside the region with a margin,
//! and left out when even the smallest does not fit. Since regions do not
//! overlap, labels inside their own regions cannot overlap each other: this
//! is what keeps a 44-region partition legible.
//!
//! Path annotations (the rows entering or leaving at a breakpoint, `x(t)` at
//! path ends) go in the first of eight positions around their anchor that
//! overlaps no placed text and stays in the plot; when all collide, the one
//! with the least overlap.
//!
//! Everything here is in pixels, y pointing down.

use super::geometry::{self, Point};

/// A text box `[x0, y0, x1, y1]` in pixels.
pub type Rect = [f64; 4];

/// A region label that fits.
#[derive(Debug, Clone, PartialEq)]
pub struct PlacedLabel {
    /// Centre of the text.
    pub center: Point,
    /// Font size in pixels.
    pub size: f64,
    pub rect: Rect,
    /// The text as drawn: one line, or a long list broken after commas.
    pub lines: Vec<String>,
}

/// Line spacing as a multiple of the text height.
pub const LINE_SPACING: f64 = 1.15;

/// Most lines a region label is broken into.
const MAX_LINES: usize = 4;

/// `text` broken after its commas into `k` lines of about equal length
/// (`{4, 9, 14, 19}` -> `{4, 9,` / `14, 19}`); None when it has fewer than
/// k comma-separated parts.
pub fn break_lines(text: &str, k: usize) -> Option<Vec<String>> {
    if k <= 1 {
        return Some(vec![text.to_string()]);
    }
    let parts: Vec<&str> = text.split(", ").collect();
    if parts.len() < k {
        return None;
    }
    let per = parts.len().div_ceil(k);
    let lines: Vec<String> = parts.chunks(per).map(|c| c.join(", ")).collect();
    let n = lines.len();
    Some(
        lines
            .into_iter()
            .enumerate()
            .map(|(i, l)| if i + 1 < n { l + "," } else { l })
            .collect(),
    )
}

/// Width and height of a block of lines.
fn block_size(
    lines: &[String],
    size: f64,
    measure: &dyn Fn(&str, f64) -> (f64, f64),
) -> (f64, f64) {
    let (mut w, mut h) = (0.0_f64, 0.0_f64);
    for l in lines {
        let (lw, lh) = measure(l, size);
        w = w.max(lw);
        h = h.max(lh);
    }
    let n = lines.len() as f64;
    (w, h * (1.0 + (n - 1.0) * LINE_SPACING))
}

/// Pixels kept between a label and its region's boundary.
pub const LABEL_MARGIN: f64 = 3.0;

/// Places the label of each polygon (pixel coordinates) at the first font
/// size in `sizes` (largest first) whose box fits. `measure(text, size)`
/// gives the text's width and height. Empty texts are never placed.
pub fn place_region_labels(
    polygons: &[Vec<Point>],
    texts: &[String],
    sizes: &[f64],
    measure: &dyn Fn(&str, f64) -> (f64, f64),
) -> Vec<Option<PlacedLabel>> {
    place_region_labels_avoiding(polygons, texts, sizes, measure, &[])
}

/// As [`place_region_labels`], preferring positions whose box no path
/// segment crosses: candidates around the pole are tried at each size
/// before the size shrinks, and a crossed position is taken only when no
/// clear one fits at any size.
pub fn place_region_labels_avoiding(
    polygons: &[Vec<Point>],
    texts: &[String],
    sizes: &[f64],
    measure: &dyn Fn(&str, f64) -> (f64, f64),
    segments: &[[Point; 2]],
) -> Vec<Option<PlacedLabel>> {
    polygons
        .iter()
        .zip(texts)
        .map(|(poly, text)| {
            if text.is_empty() || poly.len() < 3 {
                return None;
            }
            let (pole, radius) = geometry::pole_of_inaccessibility(poly, 0.5);
            let mut candidates = vec![pole, geometry::centroid(poly)];
            for (dx, dy) in [
                (0.0, -0.5),
                (0.0, 0.5),
                (-0.5, 0.0),
                (0.5, 0.0),
                (0.0, -0.8),
                (0.0, 0.8),
            ] {
                candidates.push([pole[0] + dx * radius, pole[1] + dy * radius]);
            }
            let mut crossed: Option<PlacedLabel> = None;
            let layouts: Vec<Vec<String>> = (1..=MAX_LINES)
                .filter_map(|k| break_lines(text, k))
                .collect();
            // Fewer lines first: one line at a small size reads better than
            // a short list broken in two.
            for (lines, &size) in layouts
                .iter()
                .flat_map(|l| sizes.iter().map(move |s| (l, s)))
            {
                let (w, h) = block_size(lines, size, measure);
                // A box wider than the inscribed circle can still fit a
                // long region, but one taller than its diameter cannot.
                if h > 2.0 * radius {
                    continue;
                }
                for &c in &candidates {
                    let rect = [
                        c[0] - w / 2.0,
                        c[1] - h / 2.0,
                        c[0] + w / 2.0,
                        c[1] + h / 2.0,
                    ];
                    if !geometry::rect_inside(poly, rect, LABEL_MARGIN) {
                        continue;
                    }
                    let grown = [rect[0] - 2.0, rect[1] - 2.0, rect[2] + 2.0, rect[3] + 2.0];
                    if !segments
                        .iter()
                        .any(|s| segment_hits_rect(s[0], s[1], grown))
                    {
                        return Some(PlacedLabel {
                            center: c,
                            size,
                            rect,
                            lines: lines.clone(),
                        });
                    }
                    if crossed.is_none() {
                        crossed = Some(PlacedLabel {
                            center: c,
                            size,
                            rect,
                            lines: lines.clone(),
                        });
                    }
                }
            }
            crossed
        })
        .collect()
}

/// Where an annotation of size `(w, h)` goes next to `anchor`, `gap` pixels
/// away, avoiding `obstacles` and staying inside `frame`. The chosen box is
/// returned and should be added to the obstacles by the caller.
pub fn place_annotation(
    anchor: Point,
    size: (f64, f64),
    gap: f64,
    obstacles: &[Rect],
    frame: Rect,
) -> Rect {
    place_annotation_rings(anchor, size, &[gap], obstacles, frame)
}

/// As [`place_annotation`], trying the eight positions at each distance in
/// `gaps` in turn (a callout may move further out to find room).
pub fn place_annotation_rings(
    anchor: Point,
    size: (f64, f64),
    gaps: &[f64],
    obstacles: &[Rect],
    frame: Rect,
) -> Rect {
    place_annotation_avoiding(anchor, size, gaps, obstacles, &[], frame).0
}

/// The placement rule of path annotations: the eight positions around the
/// anchor on each ring of `gaps` in turn (nearest first), each costed by
/// its overlap with placed text and markers, a penalty per path segment
/// crossing it (a quarter of its own area: text on a line is still
/// readable, text on text is not) and a heavy one for leaving the frame.
/// The first free position wins; when none is free, the cheapest. Returns
/// the box and the index of its ring (beyond the first, the caller draws a
/// leader line to the anchor).
pub fn place_annotation_avoiding(
    anchor: Point,
    size: (f64, f64),
    gaps: &[f64],
    obstacles: &[Rect],
    segments: &[[Point; 2]],
    frame: Rect,
) -> (Rect, usize) {
    let mut best: Option<(f64, Rect, usize)> = None;
    for (ring, &gap) in gaps.iter().enumerate() {
        let (cost, rect) = best_on_ring(anchor, size, gap, obstacles, segments, frame);
        if cost == 0.0 {
            return (rect, ring);
        }
        if best.is_none_or(|b| cost < b.0) {
            best = Some((cost, rect, ring));
        }
    }
    best.map(|(_, r, ring)| (r, ring)).unwrap_or((
        [anchor[0], anchor[1], anchor[0] + size.0, anchor[1] + size.1],
        0,
    ))
}

trait Worse {
    fn is_none_or_worse(&self, cost: f64) -> bool;
}

impl Worse for Option<(f64, Rect)> {
    fn is_none_or_worse(&self, cost: f64) -> bool {
        match self {
            None => true,
            Some((c, _)) => cost < *c,
        }
    }
}

/// The cheapest of the eight positions at distance `gap`: overlap area with
/// the obstacles plus a penalty for leaving the frame.
fn best_on_ring(
    anchor: Point,
    (w, h): (f64, f64),
    gap: f64,
    obstacles: &[Rect],
    segments: &[[Point; 2]],
    frame: Rect,
) -> (f64, Rect) {
    let d = gap;
    // Right, upper right, up, upper left, left, lower left, down, lower right.
    let offsets: [(f64, f64); 8] = [
        (d, -h / 2.0),
        (d * 0.7, -d * 0.7 - h),
        (-w / 2.0, -d - h),
        (-d * 0.7 - w, -d * 0.7 - h),
        (-d - w, -h / 2.0),
        (-d * 0.7 - w, d * 0.7),
        (-w / 2.0, d),
        (d * 0.7, d * 0.7),
    ];
    let mut best: Option<(f64, Rect)> = None;
    for (dx, dy) in offsets {
        let rect = [
            anchor[0] + dx,
            anchor[1] + dy,
            anchor[0] + dx + w,
            anchor[1] + dy + h,
        ];
        let outside = (frame[0] - rect[0]).max(0.0)
            + (rect[2] - frame[2]).max(0.0)
            + (frame[1] - rect[1]).max(0.0)
            + (rect[3] - frame[3]).max(0.0);
        let overlap: f64 = obstacles.iter().map(|o| overlap_area(rect, *o)).sum();
        let crossings = segments
            .iter()
            .filter(|s| segment_hits_rect(s[0], s[1], rect))
            .count();
        let cost = overlap + crossings as f64 * 0.25 * w * h + outside * (w + h) * h;
        if cost == 0.0 {
            return (0.0, rect);
        }
        if best.is_none_or_worse(cost) {
            best = Some((cost, rect));
        }
    }
    best.unwrap_or((
        f64::INFINITY,
        [anchor[0], anchor[1], anchor[0] + w, anchor[1] + h],
    ))
}

/// Whether the segment pq meets the rectangle (Liang-Barsky clipping).
pub fn segment_hits_rect(p: Point, q: Point, r: Rect) -> bool {
    let (dx, dy) = (q[0] - p[0], q[1] - p[1]);
    let (mut t0, mut t1) = (0.0_f64, 1.0_f64);
    for (den, num) in [
        (-dx, p[0] - r[0]),
        (dx, r[2] - p[0]),
        (-dy, p[1] - r[1]),
        (dy, r[3] - p[1]),
    ] {
        if den == 0.0 {
            if num < 0.0 {
                return false;
            }
        } else {
            let t = num / den;
            if den < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
            if t0 > t1 {
                return false;
            }
        }
    }
    true
}

/// Area of the intersection of two rectangles.
pub fn overlap_area(a: Rect, b: Rect) -> f64 {
    let w = (a[2].min(b[2]) - a[0].max(b[0])).max(0.0);
    let h = (a[3].min(b[3]) - a[1].max(b[1])).max(0.0);
    w * h
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A rough monospace measure: 0.6 em per character, 1 em high.
    fn measure(text: &str, size: f64) -> (f64, f64) {
        (0.6 * size * text.chars().count() as f64, size)
    }

    fn rect_poly(x0: f64, y0: f64, x1: f64, y1: f64) -> Vec<Point> {
        vec![[x0, y0], [x1, y0], [x1, y1], [x0, y1]]
    }

    #[test]
    fn labels_shrink_then_drop() {
        let polys = vec![
            rect_poly(0.0, 0.0, 200.0, 100.0), // fits at 20 px
            rect_poly(0.0, 0.0, 40.0, 18.0),   // only at 10 px
            rect_poly(0.0, 0.0, 8.0, 8.0),     // nothing fits
            rect_poly(0.0, 0.0, 200.0, 100.0), // empty text
        ];
        let texts: Vec<String> = ["17", "17", "17", ""]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let placed = place_region_labels(&polys, &texts, &[20.0, 14.0, 10.0], &measure);
        assert_eq!(placed[0].as_ref().unwrap().size, 20.0);
        assert_eq!(placed[1].as_ref().unwrap().size, 10.0);
        assert!(placed[2].is_none() && placed[3].is_none());
        let r = &placed[0].as_ref().unwrap().rect;
        assert!(geometry::rect_inside(&polys[0], *r, LABEL_MARGIN));
    }

    #[test]
    fn long_lists_break_after_commas() {
        assert_eq!(
            break_lines("{1, 2, 3, 4, 5}", 2).unwrap(),
            vec!["{1, 2, 3,", "4, 5}"]
        );
        assert_eq!(break_lines("{1, 2}", 3), None);
        assert_eq!(break_lines("17", 1).unwrap(), vec!["17"]);
        // A tall narrow region takes the list on three lines.
        let polys = vec![rect_poly(0.0, 0.0, 70.0, 80.0)];
        let texts = vec!["{10, 11, 12, 13, 14, 15}".to_string()];
        let placed = place_region_labels(&polys, &texts, &[12.0], &measure);
        let l = placed[0].as_ref().unwrap();
        assert!(l.lines.len() >= 2, "{:?}", l.lines);
        assert!(geometry::rect_inside(&polys[0], l.rect, LABEL_MARGIN));
    }

    #[test]
    fn labels_step_aside_from_paths() {
        let polys = vec![rect_poly(0.0, 0.0, 200.0, 100.0)];
        let texts = vec!["17".to_string()];
        // A horizontal path through the middle: the label moves off it.
        let path = [[[-10.0, 50.0], [210.0, 50.0]]];
        let placed = place_region_labels_avoiding(&polys, &texts, &[20.0], &measure, &path);
        let r = placed[0].as_ref().unwrap().rect;
        assert!(!segment_hits_rect(path[0][0], path[0][1], r), "{r:?}");
        assert!(segment_hits_rect(
            [0.0, 0.0],
            [10.0, 10.0],
            [5.0, 5.0, 6.0, 6.0]
        ));
        assert!(!segment_hits_rect(
            [0.0, 0.0],
            [10.0, 0.0],
            [5.0, 5.0, 6.0, 6.0]
        ));
    }

    #[test]
    fn annotations_avoid_each_other() {
        let frame = [0.0, 0.0, 500.0, 500.0];
        let mut obstacles = vec![];
        for _ in 0..4 {
            let r = place_annotation([250.0, 250.0], (40.0, 16.0), 8.0, &obstacles, frame);
            assert!(obstacles.iter().all(|o| overlap_area(r, *o) == 0.0));
            obstacles.push(r);
        }
        // Near the right edge the first choice (right of the anchor) is out.
        let r = place_annotation([495.0, 250.0], (40.0, 16.0), 8.0, &[], frame);
        assert!(r[2] <= frame[2], "{r:?}");
    }

    #[test]
    fn crowded_annotations_move_out_to_a_free_ring() {
        let frame = [0.0, 0.0, 500.0, 500.0];
        // The anchor is boxed in by text all around the first ring, and a
        // path runs through it horizontally.
        let anchor = [250.0, 250.0];
        let mut obstacles = vec![];
        for (dx, dy) in [
            (-60.0, -40.0),
            (-60.0, 0.0),
            (-60.0, 22.0),
            (20.0, -40.0),
            (20.0, 0.0),
            (20.0, 22.0),
            (-20.0, -40.0),
            (-20.0, 22.0),
            // The diagonals of the first ring.
            (20.0, -22.0),
            (-60.0, -22.0),
            (-20.0, -22.0),
            (20.0, 8.0),
            (-60.0, 8.0),
        ] {
            obstacles.push([
                anchor[0] + dx,
                anchor[1] + dy,
                anchor[0] + dx + 40.0,
                anchor[1] + dy + 18.0,
            ]);
        }
        let path = [[[0.0, 250.0], [500.0, 250.0]]];
        let (r, ring) = place_annotation_avoiding(
            anchor,
            (40.0, 16.0),
            &[8.0, 30.0, 60.0],
            &obstacles,
            &path,
            frame,
        );
        assert!(ring > 0, "{r:?}");
        assert!(
            obstacles.iter().all(|o| overlap_area(r, *o) == 0.0),
            "{r:?}"
        );
        assert!(!segment_hits_rect(path[0][0], path[0][1], r), "{r:?}");
    }
}
