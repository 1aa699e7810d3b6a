#![doc = include_str!("../README.md")]
//!
//! This facade crate re-exports both crates so the top-level examples, tests and benchmarks
//! can name them from one place (and runs the README's example as a doctest).

pub use wbc_host as host;
pub use wbc_kernel as kernel;
