//! The dual active-set (Goldfarb-Idnani) iteration.

use nalgebra::{SMatrix, SVector};

use super::{QpProblem, Settings, Status};
use crate::Real;

/// One member of the working set.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct ActiveConstraint {
    /// `0..n` a simple bound on `x[id]`; `n..n+m` the general row `id - n`.
    pub id: u32,
    /// `true` when the upper side (`ub` or `bu`) is the active one.
    pub upper: bool,
}

/// Summary of one solve.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct SolveInfo<T> {
    /// The outcome; see [`Status`] for what `x` guarantees in each case.
    pub status: Status,
    /// Working-set changes (constraint adds and drops) made, over all proximal rounds.
    pub iterations: u32,
    /// Proximal rounds used (0 when H is positive definite).
    pub prox_rounds: u32,
    /// `1/2 x'Hx + f'x` at the returned `x` (0 when `x` is zeroed).
    pub objective: T,
    /// Largest constraint violation at the returned `x`, in constraint units.
    pub max_violation: T,
    /// Size of the final working set.
    pub active: u32,
}

/// Dual active-set QP solver with capacity `N` variables and `M` general rows.
///
/// Holds only workspace and the last working set (for warm starts); the problem is passed to
/// each solve. Nothing is allocated.
#[derive(Clone, Debug)]
pub struct QpSolver<T: Real, const N: usize, const M: usize> {
    pub(crate) n: usize,
    pub(crate) m: usize,
    pub(crate) x: SVector<T, N>,
    pub(crate) y_bounds: SVector<T, N>,
    pub(crate) y_rows: SVector<T, M>,
    pub(crate) j: SMatrix<T, N, N>,
    pub(crate) r: SMatrix<T, N, N>,
    pub(crate) info: SolveInfo<T>,
}

impl<T: Real, const N: usize, const M: usize> Default for QpSolver<T, N, M> {
    fn default() -> Self {
        Self::new()
    }
}

impl<T: Real, const N: usize, const M: usize> QpSolver<T, N, M> {
    /// A solver with an empty working set.
    pub fn new() -> Self {
        Self {
            n: 0,
            m: 0,
            x: SVector::zeros(),
            y_bounds: SVector::zeros(),
            y_rows: SVector::zeros(),
            j: SMatrix::zeros(),
            r: SMatrix::zeros(),
            info: SolveInfo::default(),
        }
    }

    /// Cold solve: starts from the unconstrained minimiser with an empty working set.
    pub fn solve(&mut self, p: &QpProblem<T, N, M>, s: &Settings<T>) -> SolveInfo<T> {
        let _ = (p, s);
        todo!()
    }

    /// Warm solve: starts from the working set the previous solve ended with (entries that do
    /// not fit the new problem are skipped).
    pub fn solve_warm(&mut self, p: &QpProblem<T, N, M>, s: &Settings<T>) -> SolveInfo<T> {
        let _ = (p, s);
        todo!()
    }

    /// The solution of the last solve (length `n`).
    pub fn solution(&self) -> &[T] {
        &self.x.as_slice()[..self.n]
    }

    /// Multipliers of the simple bounds (length `n`): with `y_b` these and `y_r` those of
    /// [`QpSolver::row_multipliers`], `H x + f + A' y_r + y_b = 0`; positive at an active
    /// upper side, negative at an active lower side, zero when inactive.
    pub fn bound_multipliers(&self) -> &[T] {
        &self.y_bounds.as_slice()[..self.n]
    }

    /// Multipliers of the general rows (length `m`), same sign convention.
    pub fn row_multipliers(&self) -> &[T] {
        &self.y_rows.as_slice()[..self.m]
    }

    /// Summary of the last solve.
    pub fn info(&self) -> SolveInfo<T> {
        self.info
    }

    /// The working set the last solve ended with.
    pub fn working_set(&self) -> &[ActiveConstraint] {
        &[]
    }

    /// Empties the stored working set, so the next `solve_warm` is a cold solve.
    pub fn clear_working_set(&mut self) {}
}
