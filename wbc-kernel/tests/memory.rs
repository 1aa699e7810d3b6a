//! Deterministic memory bounds of the kernel's QP types (the README's size table).
//!
//! The solver holds two `N x N` factors (`J`, `R`), a handful of `N`- and `M`-vectors and the
//! working-set bookkeeping; nothing scales with anything but the capacities.

use core::mem::size_of;
use wbc_kernel::qp::{QpProblem, QpSolver};

/// Upper bound in scalars for the solver: 2 N^2 (J, R) + 10 N (vectors) + 3 M (row 2-norms,
/// 1-norms and multipliers), plus bookkeeping of at most 8 bytes per constraint and 128 bytes
/// of summary and scalars.
fn solver_bound<T>(n: usize, m: usize) -> usize {
    (2 * n * n + 10 * n + 3 * m) * size_of::<T>() + 8 * (n + m) + 128
}

#[test]
fn solver_at_arm_capacity_fits_its_bound() {
    assert!(size_of::<QpSolver<f32, 8, 16>>() <= solver_bound::<f32>(8, 16));
    assert!(size_of::<QpSolver<f64, 8, 16>>() <= solver_bound::<f64>(8, 16));
    // The arm's QP solver state: 1200 B (f32) and 2184 B (f64) today (`cargo run --example
    // sizes`; the last 8 B are the scale of x without the constraint that set it, which
    // keeps a far side from excusing near ones); the ceilings leave room for a few scalars,
    // so that growth is a decision, not an accident.
    assert!(size_of::<QpSolver<f32, 8, 16>>() <= 1232, "about 1.2 KiB");
    assert!(size_of::<QpSolver<f64, 8, 16>>() <= 2232, "about 2.2 KiB");
}

#[test]
fn solver_at_tool_capacity_fits_its_bound() {
    assert!(size_of::<QpSolver<f64, 128, 512>>() <= solver_bound::<f64>(128, 512));
}

#[test]
fn problem_is_dense_storage_only() {
    // H (N^2) + A (N M) + f, lb, ub (3 N) + bl, bu (2 M) scalars and two sizes.
    let exact = |n: usize, m: usize, s: usize| (n * n + n * m + 3 * n + 2 * m) * s + 16;
    assert_eq!(size_of::<QpProblem<f32, 8, 16>>(), exact(8, 16, 4));
    assert_eq!(size_of::<QpProblem<f64, 8, 16>>(), exact(8, 16, 8));
}
