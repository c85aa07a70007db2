//! One module per subcommand: an `Args` struct (clap derive) and `run`.

pub mod bench;
pub mod bench_locate;
pub mod bench_validate;
pub mod bench_verify;
pub mod condense;
pub mod demo;
pub mod example;
pub mod export;
pub mod html;
pub mod info;
pub mod locate;
pub mod oass;
pub mod paper;
pub mod plot;
pub mod regions;
pub mod solve;
pub mod study;
pub mod traffic;
pub mod verify;
