//! The host's multi-task formulations, on the kernel's QP solver.

pub mod hqp_original;
