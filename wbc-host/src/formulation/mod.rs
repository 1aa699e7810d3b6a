//! The host's multi-task formulations: HQP in constraint form (eq. 10), GHC (eqs. 18-20),
//! RHP (eqs. 21-28) and the "no priority" baseline, on the kernel's QP solver; with the
//! priority matrices they take.

pub mod ghc;
pub mod hqp_original;
pub mod joint_space;
pub mod no_priority;
pub mod priority;
mod projector;
pub mod rhp;
