//! # empc-verify
