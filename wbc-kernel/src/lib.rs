//! # wbc-kernel
//!
//! An allocation-free `no_std` whole-body-control kernel for redundant robots, after Li et al.,
//! "An Overview of Multi-task Control for Redundant Robot Based on Quadratic Programming"
//! (CIAC 2023).
//!
//! The core is a dense convex QP solver with compile-time capacities,
//!
//! ```text
//! minimise    1/2 x'Hx + f'x
//! subject to  lb <= x <= ub,   bl <= A x <= bu      (bl_i == bu_i is an equality)
//! ```
//!
//! solved by a dual active-set method ([`qp::QpSolver`]) whose every loop is bounded, that never
//! allocates, never panics on any input and never returns a non-finite number. It is generic
//! over `f32` and `f64` through [`Real`].
//!
//! ```
//! use wbc_kernel::qp::{QpProblem, QpSolver, Settings, Status};
//!
//! // min 1/2 (x0^2 + x1^2) - x0 - x1  s.t.  x0 + x1 <= 1,  0 <= x <= 10
//! let mut p = QpProblem::<f64, 2, 1>::new(2, 1).unwrap();
//! p.set_hessian_sym(0, 0, 1.0).unwrap();
//! p.set_hessian_sym(1, 1, 1.0).unwrap();
//! p.linear_mut()[0] = -1.0;
//! p.linear_mut()[1] = -1.0;
//! p.set_row(0, &[1.0, 1.0], f64::NEG_INFINITY, 1.0).unwrap();
//! for j in 0..2 {
//!     p.set_var_bounds(j, 0.0, 10.0).unwrap();
//! }
//! let mut solver = QpSolver::<f64, 2, 1>::new();
//! let info = solver.solve(&p, &Settings::default());
//! assert_eq!(info.status, Status::Optimal);
//! let x = solver.solution();
//! assert!((x[0] - 0.5).abs() < 1e-12 && (x[1] - 0.5).abs() < 1e-12);
//! ```
#![cfg_attr(not(test), no_std)]

pub mod arm4;
pub mod arm4_control;
pub mod chain;
pub mod controller;
pub mod dls;
pub mod hqp;
pub mod model;
pub mod nullspace;
pub mod qp;
mod reduced;
pub mod report;
pub mod robot_tasks;
mod scalar;
pub mod tasks;
pub mod wqp;

pub use scalar::{atan2_f32, sin_cos_f32, Real};
