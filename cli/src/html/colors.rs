//! Region colours of the page: the plots' qualitative palette, assigned by
//! greedy colouring of the partition's adjacency graph (Welsh-Powell order:
//! decreasing degree, each region the least used colour none of its coloured
//! neighbours has), so that neighbouring regions differ whenever the palette
//! has more colours than the largest degree.
//!
//! The same palette and rule as the `plots` branch's `regions::plot::colors`;
//! once that module is on main this file delegates to it.

use empc_regions::Partition;

/// Light qualitative colours on which dark labels stay readable.
pub const REGION_PALETTE: [&str; 12] = [
    "#aec7e8", "#ffbb78", "#98df8a", "#ff9896", "#c5b0d5", "#c49c94", "#f7b6d2", "#dbdb8d",
    "#9edae5", "#ccebc5", "#fed9a6", "#decbe4",
];

/// The undirected adjacency of the partition, each edge once (a < b).
pub fn adjacency(partition: &Partition) -> Vec<(usize, usize)> {
    let mut edges: Vec<(usize, usize)> = partition
        .regions
        .iter()
        .flat_map(|r| {
            r.neighbors
                .iter()
                .flatten()
                .filter(move |&&other| other != r.id)
                .map(move |&other| (r.id.min(other), r.id.max(other)))
        })
        .collect();
    edges.sort_unstable();
    edges.dedup();
    edges
}

/// Greedy colouring of `n` vertices; indices reach `colors` or more only
/// when every palette colour is taken by a neighbour (callers wrap them).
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
            .unwrap_or_else(|| (used.len()..).find(|c| !taken.contains(c)).unwrap_or(0));
        if choice < used.len() {
            used[choice] += 1;
        }
        color[v] = choice;
    }
    color
}

/// One CSS colour per region, neighbours distinct where the palette allows.
pub fn region_colors(partition: &Partition) -> Vec<String> {
    let edges = adjacency(partition);
    greedy_coloring(partition.regions.len(), &edges, REGION_PALETTE.len())
        .into_iter()
        .map(|c| REGION_PALETTE[c % REGION_PALETTE.len()].to_string())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_wheel_gets_four_colours_and_no_clash() {
        let mut edges = vec![];
        for i in 1..=5 {
            edges.push((0, i));
            edges.push((i, i % 5 + 1));
        }
        let c = greedy_coloring(6, &edges, REGION_PALETTE.len());
        for &(a, b) in &edges {
            assert_ne!(c[a], c[b], "{a} and {b} share colour {}", c[a]);
        }
        let mut distinct = c.clone();
        distinct.sort_unstable();
        distinct.dedup();
        assert_eq!(distinct.len(), 4);
    }

    #[test]
    fn a_small_palette_overflows_rather_than_clashes() {
        let c = greedy_coloring(3, &[(0, 1), (1, 2), (0, 2)], 2);
        let mut sorted = c.clone();
        sorted.sort_unstable();
        assert_eq!(sorted, vec![0, 1, 2]);
    }
}
