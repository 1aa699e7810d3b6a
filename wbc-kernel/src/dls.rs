//! Damped least squares, the velocity-level single-task QP of eq. (3):
//!
//! ```text
//! qd* = argmin ||J qd - xd*||^2 + w_r ||qd||^2 = (J'J + w_r I)^-1 J' xd*
//! ```
//!
//! `w_r > 0` keeps the problem strictly convex at kinematic singularities (the damping trades
//! tracking accuracy for bounded joint velocities).

use nalgebra::{Cholesky, SMatrix, SVector};

use crate::Real;

/// Solves eq. (3) for a task Jacobian `J` (`R x C`) and target `xd` (`R`). Returns `None` (never
/// panics) when the data is not finite, `w_r` is not positive-or-zero-with-full-rank-`J`
/// (the normal matrix is not positive definite), or the result is not finite.
pub fn damped_least_squares<T: Real, const R: usize, const C: usize>(
    j: &SMatrix<T, R, C>,
    xd: &SVector<T, R>,
    w_r: T,
) -> Option<SVector<T, C>> {
    if !(w_r >= T::zero()) || j.iter().chain(xd.iter()).any(|v| !v.finite()) {
        return None;
    }
    let mut normal = j.transpose() * j;
    for i in 0..C {
        normal[(i, i)] += w_r;
    }
    let chol = Cholesky::new(normal)?;
    let qd = chol.solve(&(j.transpose() * xd));
    qd.iter().all(|v| v.finite()).then_some(qd)
}
