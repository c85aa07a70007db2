//! # empc: the core of the explicit-MPC region explorer
//!
//! The multi-parametric QP (mpQP), its file format, MPC condensing, the
//! online active set strategy and the traffic model of Zou, Lu and Li
//! (computation load balancing for real-time MPC of urban traffic signals).
//! The traffic study (`traffic`) is behind the cargo feature `traffic`
//! (off by default; the `empc` CLI turns it on), so that a user of the
//! mpQP / OASS core compiles neither it nor `rand`.
//!
//! ## Notation
//!
//! | symbol | code | meaning |
//! |---|---|---|
//! | z (n) | `z` | decision variables (the stacked inputs U of the paper) |
//! | theta (p) | `theta` | parameter (the measured state x(t)) |
//! | H (n x n) | `h()` | Hessian, symmetric positive definite |
//! | f (n), F (n x p) | `f()`, `f_theta()` | gradient `f + F theta` (the paper's g(x)) |
//! | G (m x n) | `g()` | constraint rows |
//! | w (m), S (m x p) | `w()`, `s_theta()` | right-hand side `w + S theta` (the paper's b(x) = W + E x) |
//! | theta_A (q x p), theta_b (q) | `theta_a()`, `theta_b()` | parameter set Theta |
//! | A | [`ActiveSet`] | rows holding with equality |
//! | lambda | `lambda` | multipliers of the active rows, ordered like A |
//! | tau in [0, 1] | `tau` | homotopy parameter, theta(tau) = theta0 + tau (theta1 - theta0) |
//!
//! The KKT conditions at theta: `H z + f + F theta + G_A' lambda = 0`,
//! `G_A z = w_A + S_A theta`, `G_I z <= w_I + S_I theta`, `lambda >= 0`
//! (equality rows: lambda free).
//!
//! ## Modules and what a library user takes from them
//!
//! | module | for a user of the crate |
//! |---|---|
//! | [`mpqp`] | [`Mpqp`]: a validated mpQP (from [`MpqpData`]), its rows' [`RowKind`], the parameter set's summary |
//! | [`mpqp_file`] | [`MpqpFile`]: the mpqp-v1 reader and writer, errors that name the field |
//! | [`active_set`] | [`ActiveSet`]: sorted, duplicate-free row indices (validated on deserialization) |
//! | [`mpc`] | `MpcSpec` and `condense`: an MPC problem to an mpQP; `dare`; the feasible-set report |
//! | [`oass`] | `OnlineSolver` (cold start, `homotopy`, `advance`), `Budget` and clocks, the primal baseline, sequence runs |
//! | [`trace`] | the empc-trace-v1 file of a homotopy |
//! | [`kkt`] | the affine law and KKT residuals of one active set (the producer's algebra; the verifier has its own) |
//! | [`lp`] | the dense dual simplex of the explorer and the core's validation (few variables, many rows) |
//! | [`tolerances`] | [`Tolerances`]: every threshold of the producer in one place |
//! | [`error`] | [`ProblemError`]: what is wrong with the input, and where |
//! | [`examples`] | the paper's 2D traffic example as an `MpcSpec` |
//! | `generators` | random mpQPs and MPC problems, seeded (feature `generators`) |
//! | `traffic` | the paper's traffic study (feature `traffic`) |
//!
//! `serde_rows` (the row-major JSON layout of every file format) is public
//! only for the serde derives of the workspace's other crates.

pub mod active_set;
pub mod error;
pub mod examples;
#[cfg(feature = "generators")]
pub mod generators;
pub mod kkt;
pub mod lp;
pub mod mpc;
pub mod mpqp;
pub mod mpqp_file;
pub mod oass;
#[doc(hidden)]
pub mod serde_rows;
pub mod tolerances;
pub mod trace;
#[cfg(feature = "traffic")]
pub mod traffic;

pub use active_set::{ActiveSet, UnsortedActiveSet};
pub use error::ProblemError;
pub use mpqp::{Mpqp, MpqpData, RowKind};
pub use mpqp_file::MpqpFile;
pub use tolerances::Tolerances;
