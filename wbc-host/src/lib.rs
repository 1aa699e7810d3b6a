//! # wbc-host
//!
//! The std side of the wbc toolkit: the dense QP exchange format, the Clarabel cross-check
//! backend, and (in later modules) HQP-original, GHC, RHP and the closed-loop simulations.

#[cfg(feature = "clarabel")]
pub mod clarabel_qp;
pub mod cli;
pub mod cli_sim;
pub mod dense;
pub mod formulation;
pub mod gen;
pub mod qpjson;
pub mod sim;
