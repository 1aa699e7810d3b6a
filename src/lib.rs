//! Facade of the wbc workspace: re-exports both crates so the top-level examples, tests and
//! benchmarks can name them from one place.

pub use wbc_host as host;
pub use wbc_kernel as kernel;
