//! Errors of the region crate: bad input and explorations that cannot finish,
//! each naming where it happened.

use thiserror::Error;

use empc::{ActiveSet, ProblemError};

/// Why an exploration, a partition file or an option was rejected.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum RegionsError {
    /// The problem itself is invalid (from the core crate).
    #[error(transparent)]
    Problem(#[from] ProblemError),
    /// No theta of the parameter set gives a feasible QP.
    #[error("the feasible parameter set is empty: no theta in theta_A theta <= theta_b gives a feasible QP")]
    EmptyFeasibleSet,
    /// The cold-start QP failed at a point where the QP is feasible.
    #[error("the QP solve failed at theta = {theta:?}: {reason}")]
    QpFailed { theta: Vec<f64>, reason: String },
    /// The feasible parameter set is not empty, yet no region was found.
    #[error("no full-dimensional region found although the feasible parameter set is not empty (lifted Chebyshev radius {radius:.3e} at theta = {center:?}): {reason}")]
    NoRegion {
        radius: f64,
        center: Vec<f64>,
        reason: String,
    },
    /// The problem is too badly scaled or conditioned to enumerate accurately.
    #[error("field `{field}`: the explorer cannot enumerate this problem accurately: {reason}")]
    Inaccurate { field: &'static str, reason: String },
    /// The exploration found more regions than `ExploreOptions::max_regions`.
    #[error("more than {limit} regions (option `max_regions`)")]
    TooManyRegions { limit: usize },
    /// The combinatorial enumeration would test more active sets than allowed.
    #[error("the combinatorial enumeration exceeded {limit} candidate active sets (option `max_candidates`); use the graph algorithm")]
    TooManyCandidates { limit: usize },
    /// An option is out of range.
    #[error("option `{field}`: {reason}")]
    BadOption { field: &'static str, reason: String },
    /// A partition file is malformed.
    #[error("empc-partition-v1 field `{field}`: {reason}")]
    Format { field: String, reason: String },
    /// A region's active set is linearly dependent where a law was needed.
    #[error("active set {active_set} is linearly dependent")]
    Dependent { active_set: ActiveSet },
    /// Reading or writing a file failed.
    #[error("{path}: {reason}")]
    Io { path: String, reason: String },
}
