//! Region colours of the page: the plots' qualitative palette
//! (`empc_regions::plot::colors::REGION_PALETTE`) assigned by the plots'
//! greedy colouring of the adjacency graph, so that a region has the same
//! colour on the page as in `empc plot` pictures and neighbours differ.

use empc_regions::plot::colors::{greedy_coloring, REGION_PALETTE};
use empc_regions::Partition;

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

/// One CSS colour (`#rrggbb`) per region.
pub fn region_colors(partition: &Partition) -> Vec<String> {
    let edges = adjacency(partition);
    greedy_coloring(partition.regions.len(), &edges, REGION_PALETTE.len())
        .into_iter()
        .map(|k| {
            let c = REGION_PALETTE[k % REGION_PALETTE.len()];
            format!("#{:02x}{:02x}{:02x}", c.0, c.1, c.2)
        })
        .collect()
}
