//! # empc-verify: the independent judge of what the other crates compute
//!
//! Everything here is checked against the mpQP's KKT conditions (notation of
//! the `empc` crate docs) and against an independent interior-point solver,
//! Clarabel ([`reference`]). Only this crate talks to Clarabel, so that the
//! verifier stays an oracle separate from the online solver (own
//! factorizations) and from the region explorer; what it still shares with
//! them (data types, file readers, the LP kernel as first opinion) is listed
//! in docs/verify.md.
//!
//! | module | role |
//! |---|---|
//! | [`reference`] | QP(theta) through Clarabel: z, lambda, active set, typed outcome |
//! | [`certified`] | LP-certified partition checks: re-derivation, facet coverage, boundary, overlap |
//! | [`lp`] | the judge's LPs (Clarabel or HiGHS through good_lp, or the core kernel), with multipliers |
//! | [`exact`] | rigorous re-checks of the LP certificates (bounds, radii, balls): intervals first, rationals as fallback |
//! | [`interval`] | outward-rounded interval arithmetic on f64 (the certificates' fast proof path) |
//! | [`facet_plane`] | a facet's hyperplane in the units of the region's rows, and rows on it |
//! | [`plane_index`] | every row of every region indexed by hyperplane: which regions start on a facet's plane |
//! | [`homotopy`] | checks of every step of a homotopy trace (empc-trace-v1) |
//! | [`partition`] | sampled partition checks and region transitions of traces |
//! | [`paths`] | seeded random OASS paths as traces |
//! | [`kkt`] | the judge's own KKT algebra: region laws by an equilibrated dense LU, scale-relative residuals |
//! | [`point`] | KKT residuals and distance to Clarabel of one candidate |
//! | [`sampling`] | seeded samples of the feasible parameter set (uniform, near its boundary), ray extents |
//! | [`strategies`] | proptest strategies: random, degenerate and badly scaled mpQPs |
//! | [`report`] | counts per check, failures with details, worst measures |
//! | [`sequence`] | a sequence file's `z_ref` against solutions and against Clarabel |
//! | [`run`] | every check of `empc verify` in one call (the CLI and the Python package) |
//! | [`units`] | the parameter unit of parameter-space tolerances (the set's size where below 1) |

pub mod certified;
pub mod error;
pub mod exact;
pub mod facet_plane;
pub mod homotopy;
pub mod interval;
pub mod kkt;
pub mod lp;
pub mod partition;
pub mod paths;
pub mod plane_index;
pub mod point;
pub mod reference;
pub mod report;
pub mod run;
pub mod sampling;
pub mod sequence;
pub mod strategies;
pub mod units;

pub use error::VerifyError;
pub use homotopy::{check_trace, check_trace_origin, validate_trace, TraceOrigin};
pub use point::{check_against_reference, check_kkt, check_point, Candidate};
pub use reference::{
    solve_reference, ReferenceOutcome, ReferenceSolution, ReferenceSolver, ReferenceStatus,
};
pub use report::{CheckCount, Failure, Report, Warning};
