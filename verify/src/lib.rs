//! # empc-verify: the independent judge of what the other crates compute
//!
//! Everything here is checked against the mpQP's KKT conditions (notation of
//! the `empc` crate docs) and against an independent interior-point solver,
//! Clarabel ([`reference`]). Only this crate talks to Clarabel, so that the
//! verifier stays an oracle separate from the online solver (own
//! factorizations) and from the region explorer (its LPs through good_lp).
//!
//! | module | role |
//! |---|---|
//! | [`reference`] | QP(theta) through Clarabel: z, lambda, active set, typed outcome |

pub mod error;
pub mod reference;

pub use error::VerifyError;
pub use reference::{
    solve_reference, ReferenceOutcome, ReferenceSolution, ReferenceSolver, ReferenceStatus,
};
