//! One module per subcommand: an `Args` struct (clap derive) and `run`.

pub mod info;
pub mod solve;
pub mod verify;
