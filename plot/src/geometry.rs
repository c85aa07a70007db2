//! Plane geometry for drawing partitions: polygon area and centroid, point in
//! polygon, the pole of inaccessibility (the interior point farthest from the
//! boundary, Mapbox's `polylabel` algorithm: a quadtree search with a
//! best-first queue) where region labels go, convex hulls, polygons cut out
//! of half-planes (slices and the infeasible part of the parameter set), and
//! shared edges (the adjacency of cells given only as polygons).
//!
//! Polygons are vertex lists in order (either orientation), not closed: the
//! last vertex connects to the first. All tolerances here are geometric and
//! relative to the size of the data passed in, because the drawing works in
//! pixels and in parameter units alike.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// A point of the plane.
pub type Point = [f64; 2];

/// Signed area (positive when counter-clockwise).
pub fn signed_area(poly: &[Point]) -> f64 {
    let n = poly.len();
    let mut twice = 0.0;
    for i in 0..n {
        let [x0, y0] = poly[i];
        let [x1, y1] = poly[(i + 1) % n];
        twice += x0 * y1 - x1 * y0;
    }
    twice / 2.0
}

/// Area (absolute).
pub fn area(poly: &[Point]) -> f64 {
    signed_area(poly).abs()
}

/// The area centroid, or the vertex mean for a degenerate polygon.
pub fn centroid(poly: &[Point]) -> Point {
    let n = poly.len();
    if n == 0 {
        return [0.0, 0.0];
    }
    let a = signed_area(poly);
    let mean = {
        let s = poly
            .iter()
            .fold([0.0, 0.0], |s, p| [s[0] + p[0], s[1] + p[1]]);
        [s[0] / n as f64, s[1] / n as f64]
    };
    let scale = bbox(poly).map_or(0.0, |b| (b[2] - b[0]).max(b[3] - b[1]));
    if a.abs() <= f64::EPSILON * scale * scale {
        return mean;
    }
    // Shift to the mean first so that large coordinates do not cancel.
    let (mut cx, mut cy) = (0.0, 0.0);
    for i in 0..n {
        let [x0, y0] = [poly[i][0] - mean[0], poly[i][1] - mean[1]];
        let j = (i + 1) % n;
        let [x1, y1] = [poly[j][0] - mean[0], poly[j][1] - mean[1]];
        let cross = x0 * y1 - x1 * y0;
        cx += (x0 + x1) * cross;
        cy += (y0 + y1) * cross;
    }
    [mean[0] + cx / (6.0 * a), mean[1] + cy / (6.0 * a)]
}

/// `[x_min, y_min, x_max, y_max]`, or None for no points.
pub fn bbox(points: &[Point]) -> Option<[f64; 4]> {
    let first = points.first()?;
    let mut b = [first[0], first[1], first[0], first[1]];
    for p in points {
        b[0] = b[0].min(p[0]);
        b[1] = b[1].min(p[1]);
        b[2] = b[2].max(p[0]);
        b[3] = b[3].max(p[1]);
    }
    Some(b)
}

/// Even-odd point in polygon test (points on the boundary may go either way).
pub fn contains(poly: &[Point], p: Point) -> bool {
    let n = poly.len();
    let mut inside = false;
    let mut j = n.wrapping_sub(1);
    for i in 0..n {
        let (a, b) = (poly[i], poly[j]);
        if (a[1] > p[1]) != (b[1] > p[1]) {
            let x = a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1]);
            if p[0] < x {
                inside = !inside;
            }
        }
        j = i;
    }
    inside
}

/// Distance from p to the segment ab.
pub fn segment_distance(p: Point, a: Point, b: Point) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 {
        (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let (qx, qy) = (a[0] + t * dx, a[1] + t * dy);
    ((p[0] - qx).powi(2) + (p[1] - qy).powi(2)).sqrt()
}

/// Signed distance to the boundary: positive inside, negative outside.
pub fn boundary_distance(poly: &[Point], p: Point) -> f64 {
    let n = poly.len();
    let d = (0..n)
        .map(|i| segment_distance(p, poly[i], poly[(i + 1) % n]))
        .fold(f64::INFINITY, f64::min);
    if contains(poly, p) {
        d
    } else {
        -d
    }
}

/// One square of the polylabel search.
struct Probe {
    center: Point,
    half: f64,
    distance: f64,
    /// Upper bound of the distance anywhere inside the square.
    bound: f64,
}

impl Probe {
    fn new(poly: &[Point], center: Point, half: f64) -> Self {
        let distance = boundary_distance(poly, center);
        Self {
            center,
            half,
            distance,
            bound: distance + half * std::f64::consts::SQRT_2,
        }
    }
}

impl PartialEq for Probe {
    fn eq(&self, other: &Self) -> bool {
        self.bound == other.bound
    }
}
impl Eq for Probe {}
impl PartialOrd for Probe {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Probe {
    fn cmp(&self, other: &Self) -> Ordering {
        self.bound.total_cmp(&other.bound)
    }
}

/// The pole of inaccessibility of a polygon to within `precision`, and its
/// distance to the boundary (the radius of the largest inscribed circle
/// found). Degenerate polygons give their centroid and distance 0.
pub fn pole_of_inaccessibility(poly: &[Point], precision: f64) -> (Point, f64) {
    let Some(b) = bbox(poly) else {
        return ([0.0, 0.0], 0.0);
    };
    let (w, h) = (b[2] - b[0], b[3] - b[1]);
    // At most 256 starting squares along the long side: a sliver a
    // millionth as thick as it is long must not start a million probes.
    let cell = w.min(h).max(w.max(h) / 256.0);
    if poly.len() < 3 || w.min(h) <= 0.0 || !cell.is_finite() {
        return (centroid(poly), 0.0);
    }
    let precision = precision.max(cell * 1e-6);
    let half = cell / 2.0;
    let mut queue = BinaryHeap::new();
    let mut x = b[0];
    while x < b[2] {
        let mut y = b[1];
        while y < b[3] {
            queue.push(Probe::new(poly, [x + half, y + half], half));
            y += cell;
        }
        x += cell;
    }
    // The centroid is often a good first guess and bounds the search early.
    let mut best = Probe::new(poly, centroid(poly), 0.0);
    let middle = Probe::new(poly, [b[0] + w / 2.0, b[1] + h / 2.0], 0.0);
    if middle.distance > best.distance {
        best = middle;
    }
    while let Some(probe) = queue.pop() {
        if probe.distance > best.distance {
            best = Probe::new(poly, probe.center, 0.0);
        }
        if probe.bound - best.distance <= precision {
            continue;
        }
        let q = probe.half / 2.0;
        for (dx, dy) in [(-q, -q), (q, -q), (-q, q), (q, q)] {
            queue.push(Probe::new(
                poly,
                [probe.center[0] + dx, probe.center[1] + dy],
                q,
            ));
        }
    }
    (best.center, best.distance.max(0.0))
}

/// Convex hull (Andrew's monotone chain), counter-clockwise, without
/// collinear points.
pub fn convex_hull(points: &[Point]) -> Vec<Point> {
    let mut pts: Vec<Point> = points.to_vec();
    pts.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    let cross = |o: Point, a: Point, b: Point| {
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    };
    let mut hull: Vec<Point> = Vec::with_capacity(2 * pts.len());
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &Point>> = if pass == 0 {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev())
        };
        for &p in iter {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    hull
}

/// The polygon `{x in box : a_i . x <= b_i for all i}` by Sutherland-Hodgman
/// clipping of the box `[x_min, y_min, x_max, y_max]`; empty when the
/// intersection has no area.
pub fn halfplane_polygon(rows: &[([f64; 2], f64)], bounds: [f64; 4]) -> Vec<Point> {
    let mut poly = vec![
        [bounds[0], bounds[1]],
        [bounds[2], bounds[1]],
        [bounds[2], bounds[3]],
        [bounds[0], bounds[3]],
    ];
    for &(a, b) in rows {
        poly = clip(&poly, a, b);
        if poly.is_empty() {
            break;
        }
    }
    // Degenerate when thinner than 1e-12 of its own extent (the box may be
    // huge, standing in for the whole plane).
    let scale = bbox(&poly).map_or(0.0, |b| (b[2] - b[0]).max(b[3] - b[1]));
    if poly.len() < 3 || area(&poly) <= 1e-12 * scale * scale {
        return Vec::new();
    }
    poly
}

/// Keeps the part of a convex polygon with `a . x <= b`.
pub fn clip(poly: &[Point], a: [f64; 2], b: f64) -> Vec<Point> {
    let value = |p: Point| a[0] * p[0] + a[1] * p[1] - b;
    let n = poly.len();
    let mut out = Vec::with_capacity(n + 1);
    for i in 0..n {
        let (p, q) = (poly[i], poly[(i + 1) % n]);
        let (vp, vq) = (value(p), value(q));
        if vp <= 0.0 {
            out.push(p);
        }
        if (vp < 0.0 && vq > 0.0) || (vp > 0.0 && vq < 0.0) {
            let t = vp / (vp - vq);
            out.push([p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])]);
        }
    }
    out
}

/// The half-planes `a . x <= b` bounding a convex polygon, one per edge.
pub fn edges_as_halfplanes(poly: &[Point]) -> Vec<([f64; 2], f64)> {
    let ccw = signed_area(poly) >= 0.0;
    let n = poly.len();
    (0..n)
        .filter_map(|i| {
            let (p, q) = (poly[i], poly[(i + 1) % n]);
            let (dx, dy) = (q[0] - p[0], q[1] - p[1]);
            let len = (dx * dx + dy * dy).sqrt();
            if len == 0.0 {
                return None;
            }
            // Outward normal: right of the edge for counter-clockwise order.
            let a = if ccw {
                [dy / len, -dx / len]
            } else {
                [-dy / len, dx / len]
            };
            Some((a, a[0] * p[0] + a[1] * p[1]))
        })
        .collect()
}

/// The convex polygon `outer` minus the convex polygon `inner`, as disjoint
/// convex pieces: piece k is the part of `outer` beyond edge k of `inner` and
/// within edges 0..k. Used for the infeasible part of the parameter set
/// (Theta minus the convex feasible set).
pub fn convex_difference(outer: &[Point], inner: &[Point]) -> Vec<Vec<Point>> {
    let scale = bbox(outer).map_or(1.0, |b| (b[2] - b[0]).max(b[3] - b[1]));
    if inner.len() < 3 {
        return vec![outer.to_vec()];
    }
    let mut pieces = Vec::new();
    let halfplanes = edges_as_halfplanes(inner);
    for (k, &(a, b)) in halfplanes.iter().enumerate() {
        let mut piece = clip(outer, [-a[0], -a[1]], -b);
        for &(a2, b2) in &halfplanes[..k] {
            if piece.len() < 3 {
                break;
            }
            piece = clip(&piece, a2, b2);
        }
        if piece.len() >= 3 && area(&piece) > 1e-10 * scale * scale {
            pieces.push(piece);
        }
    }
    pieces
}

/// Whether two polygons share a boundary segment longer than `min_length`
/// (collinear edges within `tolerance` whose projections overlap).
pub fn share_edge(p: &[Point], q: &[Point], tolerance: f64, min_length: f64) -> bool {
    let (np, nq) = (p.len(), q.len());
    for i in 0..np {
        let (a, b) = (p[i], p[(i + 1) % np]);
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let len = (dx * dx + dy * dy).sqrt();
        if len <= min_length {
            continue;
        }
        let (ux, uy) = (dx / len, dy / len);
        for j in 0..nq {
            let (c, d) = (q[j], q[(j + 1) % nq]);
            let off = |r: Point| ((r[0] - a[0]) * uy - (r[1] - a[1]) * ux).abs();
            if off(c) > tolerance || off(d) > tolerance {
                continue;
            }
            let along = |r: Point| (r[0] - a[0]) * ux + (r[1] - a[1]) * uy;
            let (tc, td) = (along(c), along(d));
            let overlap = tc.max(td).min(len) - tc.min(td).max(0.0);
            if overlap > min_length {
                return true;
            }
        }
    }
    false
}

/// The x coordinates where the horizontal line at `y` crosses the polygon's
/// edges, sorted: consecutive pairs bound the inside (for hatching).
pub fn scanline(poly: &[Point], y: f64) -> Vec<f64> {
    let n = poly.len();
    let mut xs = Vec::new();
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        if (a[1] > y) != (b[1] > y) {
            xs.push(a[0] + (y - a[1]) * (b[0] - a[0]) / (b[1] - a[1]));
        }
    }
    xs.sort_by(f64::total_cmp);
    xs
}

/// Whether the axis-aligned rectangle `[x0, y0, x1, y1]` lies inside the
/// polygon with at least `margin` to its boundary.
pub fn rect_inside(poly: &[Point], rect: [f64; 4], margin: f64) -> bool {
    let corners = [
        [rect[0], rect[1]],
        [rect[2], rect[1]],
        [rect[2], rect[3]],
        [rect[0], rect[3]],
    ];
    if !corners
        .iter()
        .all(|&c| boundary_distance(poly, c) >= margin)
    {
        return false;
    }
    // A vertex of the polygon inside the rectangle means an edge cuts it.
    !poly.iter().any(|v| {
        v[0] > rect[0] - margin
            && v[0] < rect[2] + margin
            && v[1] > rect[1] - margin
            && v[1] < rect[3] + margin
    })
}

/// Whether two rectangles `[x0, y0, x1, y1]` overlap (touching is not).
pub fn rects_overlap(a: [f64; 4], b: [f64; 4]) -> bool {
    a[0] < b[2] && b[0] < a[2] && a[1] < b[3] && b[1] < a[3]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square() -> Vec<Point> {
        vec![[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]]
    }

    #[test]
    fn area_centroid_contains() {
        let s = square();
        assert_eq!(signed_area(&s), 4.0);
        assert_eq!(centroid(&s), [1.0, 1.0]);
        assert!(contains(&s, [1.0, 1.5]));
        assert!(!contains(&s, [2.5, 1.0]));
        let tri = vec![[0.0, 0.0], [3.0, 0.0], [0.0, 3.0]];
        let c = centroid(&tri);
        assert!((c[0] - 1.0).abs() < 1e-12 && (c[1] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn pole_of_a_thin_l_shape_is_in_the_thick_arm() {
        // An L: a fat 4x4 block with a thin 10x0.5 arm. The centroid drifts
        // toward the arm; the pole stays where a label fits.
        let l = vec![
            [0.0, 0.0],
            [14.0, 0.0],
            [14.0, 0.5],
            [4.0, 0.5],
            [4.0, 4.0],
            [0.0, 4.0],
        ];
        let (p, d) = pole_of_inaccessibility(&l, 1e-3);
        assert!((d - 2.0).abs() < 1e-2, "{p:?} {d}");
        assert!(p[0] < 4.0 && contains(&l, p));
        let (p, d) = pole_of_inaccessibility(&square(), 1e-6);
        assert!((p[0] - 1.0).abs() < 1e-3 && (d - 1.0).abs() < 1e-3);
    }

    #[test]
    fn pole_of_a_sliver_is_quick_and_inside() {
        let sliver = vec![[0.0, 0.0], [1000.0, 0.0], [1000.0, 1e-6], [0.0, 1e-6]];
        let (p, d) = pole_of_inaccessibility(&sliver, 0.5);
        assert!(d <= 1e-6 && (0.0..=1000.0).contains(&p[0]), "{p:?} {d}");
    }

    #[test]
    fn hull_drops_interior_and_collinear_points() {
        let pts = vec![
            [0.0, 0.0],
            [1.0, 0.0],
            [2.0, 0.0],
            [1.0, 1.0],
            [2.0, 2.0],
            [0.0, 2.0],
        ];
        let h = convex_hull(&pts);
        assert_eq!(h.len(), 4, "{h:?}");
        assert_eq!(area(&h), 4.0);
    }

    #[test]
    fn halfplanes_cut_a_triangle() {
        let tri = halfplane_polygon(&[([1.0, 1.0], 1.0)], [0.0, 0.0, 1.0, 1.0]);
        assert!((area(&tri) - 0.5).abs() < 1e-12);
        assert!(halfplane_polygon(&[([1.0, 0.0], -1.0)], [0.0, 0.0, 1.0, 1.0]).is_empty());
        // A small set inside a huge box (a bounded set cut from the plane).
        let unit = [
            ([1.0, 0.0], 1.0),
            ([-1.0, 0.0], 1.0),
            ([0.0, 1.0], 1.0),
            ([0.0, -1.0], 1.0),
        ];
        let small = halfplane_polygon(&unit, [-1e7, -1e7, 1e7, 1e7]);
        assert!((area(&small) - 4.0).abs() < 1e-6, "{small:?}");
    }

    #[test]
    fn difference_pieces_add_up() {
        let outer = square();
        let inner = vec![[0.0, 0.0], [2.0, 0.0], [0.0, 2.0]];
        let pieces = convex_difference(&outer, &inner);
        let total: f64 = pieces.iter().map(|p| area(p)).sum();
        assert!((total - 2.0).abs() < 1e-12, "{pieces:?}");
        assert!(convex_difference(&outer, &outer).is_empty());
    }

    #[test]
    fn shared_edges() {
        let a = square();
        let b = vec![[2.0, 1.0], [3.0, 1.0], [3.0, 3.0], [2.0, 3.0]];
        let c = vec![[2.0, 2.0], [3.0, 2.0], [3.0, 3.0]];
        assert!(share_edge(&a, &b, 1e-9, 1e-6));
        // c touches a only at the corner (2, 2).
        assert!(!share_edge(&a, &c, 1e-9, 1e-6));
    }

    #[test]
    fn rectangles_inside_and_overlapping() {
        let s = square();
        assert!(rect_inside(&s, [0.5, 0.5, 1.5, 1.5], 0.1));
        assert!(!rect_inside(&s, [0.5, 0.5, 2.5, 1.5], 0.0));
        assert!(rects_overlap([0.0, 0.0, 1.0, 1.0], [0.5, 0.5, 2.0, 2.0]));
        assert!(!rects_overlap([0.0, 0.0, 1.0, 1.0], [1.0, 0.0, 2.0, 1.0]));
        assert_eq!(scanline(&s, 1.0), vec![0.0, 2.0]);
    }
}
