//! Errors of the verifier: bad input (named by field) and failures to set up
//! the reference solver. A check that fails is not an error: it is a failure
//! recorded in a [`crate::Report`].

use empc::ProblemError;
use thiserror::Error;

/// Why the verifier could not run a check at all.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum VerifyError {
    /// The problem, a parameter vector, a trace or a partition is malformed.
    #[error(transparent)]
    Problem(#[from] ProblemError),
    /// Clarabel rejected the problem data or settings at setup.
    #[error("reference solver setup failed: {reason}")]
    ReferenceSetup { reason: String },
    /// Clarabel refused a data update (`update_q` / `update_b`).
    #[error("reference solver data update failed: {reason}")]
    ReferenceUpdate { reason: String },
}
