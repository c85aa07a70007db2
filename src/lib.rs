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
