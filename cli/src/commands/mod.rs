//! One module per subcommand: an `Args` struct (clap derive) and `run`.

pub mod condense;
pub mod example;
pub mod html;
pub mod info;
pub mod regions;
pub mod solve;
