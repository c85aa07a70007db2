//! Region colours of the page: the plots' qualitative palette
//! (`crate::colors::REGION_PALETTE`) assigned by the plots'
//! greedy colouring of the adjacency graph, so that a region has the same
//! colour on the page as in `empc plot` pictures and neighbours differ.

use crate::colors::{greedy_coloring, REGION_PALETTE};
use empc_regions::Partition;

/// One CSS colour (`#rrggbb`) per region.
pub fn region_colors(partition: &Partition) -> Vec<String> {
    let edges = partition.adjacency_edges();
    greedy_coloring(partition.regions.len(), &edges, REGION_PALETTE.len())
        .into_iter()
        .map(|k| {
            let c = REGION_PALETTE[k % REGION_PALETTE.len()];
            format!("#{:02x}{:02x}{:02x}", c.0, c.1, c.2)
        })
        .collect()
}
