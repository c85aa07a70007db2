//! # empc-regions: critical regions of an mpQP
//!
//! Polytopes, the critical region of an active set, the enumeration of the
//! partition, its adjacency graph, point location and export.

pub mod plot;
