//! Colours: a qualitative palette for regions, assigned by greedy colouring
//! of the adjacency graph so that neighbouring regions never share a colour
//! (while the palette has more colours than the largest degree, which a
//! planar partition almost always allows), and the viridis scale for regions
//! coloured by a scalar (cost, an input, the number of active rows), which
//! stays ordered when printed in grey and for colour-blind readers.

use plotters::style::RGBColor;

/// Light qualitative colours (Tableau 20's light half and pastels): dark
/// region labels stay readable on all of them.
pub const REGION_PALETTE: [RGBColor; 12] = [
    RGBColor(174, 199, 232),
    RGBColor(255, 187, 120),
    RGBColor(152, 223, 138),
    RGBColor(255, 152, 150),
    RGBColor(197, 176, 213),
    RGBColor(196, 156, 148),
    RGBColor(247, 182, 210),
    RGBColor(219, 219, 141),
    RGBColor(158, 218, 229),
    RGBColor(204, 235, 197),
    RGBColor(254, 217, 166),
    RGBColor(222, 203, 228),
];

/// Dark, distinct colours for path overlays (one per path name).
pub const PATH_PALETTE: [RGBColor; 6] = [
    RGBColor(20, 20, 20),
    RGBColor(178, 24, 43),
    RGBColor(33, 102, 172),
    RGBColor(0, 109, 44),
    RGBColor(118, 42, 131),
    RGBColor(140, 81, 10),
];

/// Series colours of charts: the path colours, then four more, so that a
/// ten-link network's queues stay apart.
pub const CHART_PALETTE: [RGBColor; 10] = [
    PATH_PALETTE[0],
    PATH_PALETTE[1],
    PATH_PALETTE[2],
    PATH_PALETTE[3],
    PATH_PALETTE[4],
    PATH_PALETTE[5],
    RGBColor(230, 97, 1),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// Greedy colouring of a graph with `n` vertices: vertices in order of
/// decreasing degree (Welsh-Powell), each given the least used colour that
/// none of its coloured neighbours has. Returns a colour index per vertex;
/// indices go past `colors - 1` only when every colour is taken by a
/// neighbour, and the caller wraps them.
pub fn greedy_coloring(n: usize, edges: &[(usize, usize)], colors: usize) -> Vec<usize> {
    let mut neighbors = vec![Vec::new(); n];
    for &(a, b) in edges {
        if a < n && b < n && a != b {
            neighbors[a].push(b);
            neighbors[b].push(a);
        }
    }
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| neighbors[b].len().cmp(&neighbors[a].len()).then(a.cmp(&b)));
    let mut color = vec![usize::MAX; n];
    let mut used = vec![0usize; colors.max(1)];
    for v in order {
        let taken: Vec<usize> = neighbors[v]
            .iter()
            .map(|&u| color[u])
            .filter(|&c| c != usize::MAX)
            .collect();
        let choice = (0..used.len())
            .filter(|c| !taken.contains(c))
            .min_by_key(|&c| (used[c], c))
            .unwrap_or_else(|| {
                // Every palette colour is next door: take the first free index.
                (used.len()..)
                    .find(|c| !taken.contains(c))
                    .unwrap_or(used.len())
            });
        if choice < used.len() {
            used[choice] += 1;
        }
        color[v] = choice;
    }
    color
}

/// Control points of matplotlib's viridis, t = 0, 0.125, ..., 1.
const VIRIDIS: [(u8, u8, u8); 9] = [
    (68, 1, 84),
    (71, 44, 122),
    (59, 81, 139),
    (44, 113, 142),
    (33, 144, 141),
    (39, 173, 129),
    (92, 200, 99),
    (170, 220, 50),
    (253, 231, 37),
];

/// Viridis at t in [0, 1] (clamped), linearly interpolated.
pub fn viridis(t: f64) -> RGBColor {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * (VIRIDIS.len() - 1) as f64;
    let i = (x.floor() as usize).min(VIRIDIS.len() - 2);
    let f = x - i as f64;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    let mix = |p: u8, q: u8| (p as f64 + f * (q as f64 - p as f64)).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Black or white, whichever reads better on `background` (by its
/// luminance).
pub fn text_color_on(background: RGBColor) -> RGBColor {
    let RGBColor(r, g, b) = background;
    let luminance = 0.299 * r as f64 + 0.587 * g as f64 + 0.114 * b as f64;
    if luminance > 140.0 {
        RGBColor(0, 0, 0)
    } else {
        RGBColor(255, 255, 255)
    }
}

/// A value range that maps to [0, 1]; a single value maps to 0.5.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ValueRange {
    pub min: f64,
    pub max: f64,
}

impl ValueRange {
    /// The range of the finite values, or None when there are none.
    pub fn of(values: impl IntoIterator<Item = f64>) -> Option<Self> {
        let mut range: Option<Self> = None;
        for v in values.into_iter().filter(|v| v.is_finite()) {
            range = Some(match range {
                None => Self { min: v, max: v },
                Some(r) => Self {
                    min: r.min.min(v),
                    max: r.max.max(v),
                },
            });
        }
        range
    }

    /// Position of v in the range.
    pub fn unit(&self, v: f64) -> f64 {
        if self.max > self.min {
            (v - self.min) / (self.max - self.min)
        } else {
            0.5
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn neighbours_get_different_colours() {
        // A wheel: a hub joined to a 5-cycle needs 4 colours.
        let mut edges = vec![];
        for i in 1..=5 {
            edges.push((0, i));
            edges.push((i, i % 5 + 1));
        }
        let c = greedy_coloring(6, &edges, REGION_PALETTE.len());
        for &(a, b) in &edges {
            assert_ne!(c[a], c[b], "{a} and {b} share colour {}", c[a]);
        }
        assert!(c.iter().all(|&k| k < REGION_PALETTE.len()));
    }

    #[test]
    fn a_small_palette_overflows_rather_than_clashes() {
        // A triangle with two colours: the third vertex gets index 2.
        let c = greedy_coloring(3, &[(0, 1), (1, 2), (0, 2)], 2);
        let mut sorted = c.clone();
        sorted.sort();
        assert_eq!(sorted, vec![0, 1, 2]);
    }

    #[test]
    fn viridis_ends_and_contrast() {
        assert_eq!(viridis(0.0), RGBColor(68, 1, 84));
        assert_eq!(viridis(1.0), RGBColor(253, 231, 37));
        assert_eq!(viridis(f64::NAN), viridis(0.0));
        assert_eq!(text_color_on(viridis(0.0)), RGBColor(255, 255, 255));
        assert_eq!(text_color_on(viridis(1.0)), RGBColor(0, 0, 0));
        let r = ValueRange::of([3.0, f64::NAN, 1.0]).unwrap();
        assert_eq!((r.min, r.max, r.unit(2.0)), (1.0, 3.0, 0.5));
        assert!(ValueRange::of([f64::NAN]).is_none());
    }
}
