//! The traffic study of Zou, Lu and Li, Section 4: a store-and-forward
//! network model ([`network`]), a queue-level stochastic plant standing in
//! for their Paramics microsimulation ([`plant`]), demand scenarios
//! ([`scenario`]) and the closed loop of plant and MPC controller
//! ([`closed_loop`]).

pub mod baselines;
pub mod claims;
pub mod closed_loop;
pub mod formulations;
pub mod network;
pub mod paper;
pub mod plant;
pub mod quality;
pub mod report;
pub mod scenario;
pub mod seeds;
pub mod stats;
pub mod strategies;
pub mod study;

pub use network::Network;
