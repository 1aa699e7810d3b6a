//! # wbc-host
//!
//! The std side of the wbc toolkit: the dense QP exchange format, the Clarabel cross-check
//! backend, and (in later modules) HQP-original, GHC, RHP and the closed-loop simulations.

pub mod arm_sim;
#[cfg(feature = "clarabel")]
pub mod clarabel_qp;
pub mod cli;
pub mod cli_sim;
pub mod dense;
pub mod gen;
pub mod hqp_original;
pub mod qpjson;
pub mod sim;
