//! Errors of the core crate: bad input, named by field.

use thiserror::Error;

/// Why a problem, a file or a setting was rejected. Each variant names the
/// field at fault so that a user can fix the input without reading code.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum ProblemError {
    /// A matrix or vector has the wrong size.
    #[error("field `{field}`: wrong shape (expected {expected}, found {got})")]
    DimensionMismatch {
        field: String,
        expected: String,
        got: String,
    },
    /// A NaN or an infinity.
    #[error("field `{field}`: entry {index} is not finite ({value})")]
    NonFinite {
        field: String,
        index: String,
        value: f64,
    },
    /// H differs from its transpose beyond the symmetry tolerance.
    #[error("field `H`: not symmetric, |H - H'| = {asymmetry:.3e} at ({row}, {col})")]
    NotSymmetric {
        row: usize,
        col: usize,
        asymmetry: f64,
    },
    /// The Cholesky factorization of H failed.
    #[error("field `H`: not positive definite (Cholesky pivot {pivot} is {value:.3e})")]
    NotPositiveDefinite { pivot: usize, value: f64 },
    /// The parameter set `theta_A theta <= theta_b` has no point.
    #[error("fields `theta_A`, `theta_b`: the parameter set is empty{detail}")]
    EmptyParameterSet { detail: String },
    /// A row index (in `equalities`, say) outside the constraint rows.
    #[error("field `{field}`: index {index} is out of range (there are {len} rows)")]
    IndexOutOfRange {
        field: String,
        index: usize,
        len: usize,
    },
    /// A row `0'z <= w_i` with `w_i < 0` (or `0'z = w_i != 0`): no z satisfies it.
    #[error(
        "row {row} of `G`: all zero with S = 0 and w = {w}: the QP is infeasible for every theta"
    )]
    InfeasibleZeroRow { row: usize, w: f64 },
    /// A value out of its allowed range, or a file that does not parse.
    #[error("field `{field}`: {reason}")]
    Invalid { field: String, reason: String },
    /// A tolerance outside its allowed range.
    #[error("tolerance `{field}`: {reason}")]
    BadTolerance { field: &'static str, reason: String },
    /// The input is not valid JSON / TOML, or misses a key.
    #[error("{what}: {reason}")]
    Parse { what: String, reason: String },
    /// The file could not be read or written.
    #[error("{path}: {reason}")]
    Io { path: String, reason: String },
}

impl ProblemError {
    pub(crate) fn invalid(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Self::Invalid {
            field: field.into(),
            reason: reason.into(),
        }
    }
}
