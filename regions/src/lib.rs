//! # empc-regions: critical regions of an mpQP
//!
//! Polytopes, the critical region of an active set, the enumeration of the
//! partition (graph exploration and combinatorial), its adjacency graph,
//! point location and the `empc-partition-v1` export.
//!
//! ## Architecture
//!
//! | module | role |
//! |---|---|
//! | [`lp`] | the core's dense simplex on the dual (`empc::lp`), tuned for LPs with few variables |
//! | [`polytope`] | `Polytope` with row origins: Chebyshev ball, facets, redundancy, 2D vertices |
//! | [`precondition`] | unit rows of `[G w S]` before enumeration, H's conditioning, multipliers mapped back |
//! | [`qp`] | cold-start primal active-set QP solve at one theta |
//! | [`region`] | `CriticalRegion` of an active set: law and polytope |
//! | [`explore`] | graph (facet-stepping) exploration, rayon over the frontier |
//! | [`combinatorial`] | active-set enumeration with pruning (cross-check) |
//! | [`partition`] | `Partition`: stats, point location, evaluation, JSON format |
//! | [`export_c`] | the law and its tree as a header-only C99 evaluator |
//! | [`tree`] | binary search tree over the hyperplanes: point location in O(depth) |
//!
//! Call sequence: `explore` -> first region (`qp::solve` at a center point,
//! `CriticalRegion::build`) -> per layer, per facet: facet-to-facet proposal
//! or `qp::solve` beyond the facet -> deterministic merge -> `Partition`.
//!
//! Notation as in the core crate: the region of active set A is
//! `{ theta : A_R theta <= b_R }`, with the law `z = K theta + k`,
//! `lambda_A = L theta + l`.

pub mod combinatorial;
pub mod error;
pub mod explore;
pub mod export_c;
/// The core's LP kernel, re-exported where the explorer's modules find it.
pub use empc::lp;
pub mod partition;
pub mod polytope;
pub mod precondition;
pub mod qp;
pub mod region;
pub mod tree;

pub use error::RegionsError;
pub use explore::{explore, explore_file, Algorithm, ExploreOptions, Progress};
pub use partition::{
    Evaluation, ExploreStats, Incomplete, Partition, UnresolvedFacet, PARTITION_FORMAT,
};
pub use polytope::{Facet, Polytope, RowOrigin};
pub use region::CriticalRegion;
pub use tree::{SearchTree, TreeStats, TREE_FORMAT};
