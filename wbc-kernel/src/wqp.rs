//! Weighted QP (eq. 8): every task of every level in one QP, weighted.
//!
//! Over `z = [x; v]` (`v` one slack per soft row) eq. 8 minimises
//!
//! ```text
//! sum_eq-rows w (a'x - b)^2 + sum_soft-rows w v^2 + eps ||z||^2
//! s.t.  lo <= c'x + v <= hi (soft rows),  hard rows,  lb <= x <= ub
//! ```
//!
//! with the equality slacks eliminated (the paper's remark after eq. 9). Levels only group
//! tasks for the diagnostics; priority is expressed by the weights alone.
//!
//! # How it is solved
//!
//! The hard equalities are taken out first, exactly as HQP-nullspace's level 0 does:
//! `x = x* + N u` with `x*` their minimum-norm solution and `N` an orthonormal basis of their
//! nullspace (see `reduced.rs`). Because `x*` is orthogonal to `N`, the QP over `[u; v]`
//!
//! ```text
//! min  sum_eq-rows w (a'(x* + N u) - b)^2 + sum_soft-rows w v^2 + eps ||[u; v]||^2
//! s.t. soft rows, hard inequality rows and bounds, all on x* + N u
//! ```
//!
//! has *the same minimiser* as eq. 8 (the objectives differ by the constant `eps ||x*||^2`):
//! it is a reformulation, not an approximation, and the host's tests check it against eq. 8
//! in its original form solved by Clarabel. It is what makes WQP cheap and well conditioned:
//! for the arm, `[M, -I] [qdd; tau] = -c` leaves 4 of the 8 variables, and the torque
//! directions, which eq. 8 only curves by `eps`, are gone (in `f32` that curvature is below the
//! factorisation's resolution and would need the solver's slow proximal rounds).
//!
//! With `WbcSettings::direct_solves` (the default) a QP of equality rows only is first
//! solved in closed form, as HQP-nullspace's levels are: its unconstrained minimiser, with
//! up to four violated constraints held at their sides; when that point passes the QP's
//! optimality tests it is the QP's optimum, and the QP's constraint rows are not written
//! (`Wqp::qp` is `None` for such a cycle).

use crate::qp::{InputError, QpProblem, QpSolver, Status};
use crate::reduced::{soft_distance, Carry, DirectWork, Reduced};
use crate::report::{WbcReport, WbcSettings};
use crate::tasks::{RowKind, TaskStack};
use crate::Real;

/// WQP workspace for `NX` decision variables, with QP capacity `NQ` variables
/// (`>= nx - rank of the hard equalities + soft rows`) and `MQ` rows (`>= soft rows + hard
/// inequality rows + finite bounds`).
#[derive(Clone, Debug)]
pub struct Wqp<T: Real, const NX: usize, const NQ: usize, const MQ: usize> {
    red: Reduced<T, NX, NQ, MQ>,
    solver: QpSolver<T, NQ, MQ>,
    /// The direct solve's held constraints.
    work: DirectWork<T, NX>,
    nx: usize,
    /// `true` when the last build succeeded: `red.qp` is its QP.
    built: bool,
}

impl<T: Real, const NX: usize, const NQ: usize, const MQ: usize> Default for Wqp<T, NX, NQ, MQ> {
    fn default() -> Self {
        Self::new()
    }
}

impl<T: Real, const NX: usize, const NQ: usize, const MQ: usize> Wqp<T, NX, NQ, MQ> {
    /// An empty workspace (`const`: fit for a `static`, nothing built on the stack).
    pub const fn new() -> Self {
        Self {
            red: Reduced::new(),
            solver: QpSolver::new(),
            work: DirectWork::new(),
            nx: 0,
            built: false,
        }
    }

    /// Takes the hard equalities of `ts` out and writes the reduced WQP into the internal QP
    /// (done by [`Wqp::solve`]; public so that the QP can be exported or inspected). Its
    /// variables are `[u; v]`: the coordinates in the hard equalities' nullspace, then the
    /// slacks. When the hard equalities leave nothing free and there is no soft row, it is a
    /// QP of one dummy variable (curvature `eps`, no row touches it) whose rows, all zero,
    /// carry the interval of every hard inequality and bound at `x*`: the QP of this build,
    /// never the previous one. `Ok(false)` when the hard equalities are inconsistent (the QP
    /// is still built, over the nullspace of the independent ones). Settings outside their
    /// range are an error naming the field ([`WbcSettings::validate`]).
    pub fn build<const NR: usize, const NH: usize, const NL: usize>(
        &mut self,
        ts: &TaskStack<T, NX, NR, NH, NL>,
        s: &WbcSettings<T>,
    ) -> Result<bool, InputError> {
        let (consistent, carry) = self.start(ts, s)?;
        self.red.build(ts, s, &carry, T::zero())?;
        self.built = true;
        Ok(consistent)
    }

    /// The common start of [`Wqp::build`] and `build_or_direct`: the settings checked, the
    /// hard equalities taken out (`Ok(false)`: inconsistent), and the rows the QP carries.
    fn start<const NR: usize, const NH: usize, const NL: usize>(
        &mut self,
        ts: &TaskStack<T, NX, NR, NH, NL>,
        s: &WbcSettings<T>,
    ) -> Result<(bool, Carry), InputError> {
        self.built = false;
        s.validate()?;
        self.nx = ts.nx();
        let consistent = self.red.start(ts, s);
        let carry = Carry {
            rows: 0..ts.task_rows(),
            frozen: 0..0,
            clamp: false,
            level: 0,
        };
        Ok((consistent, carry))
    }

    /// [`Wqp::build`], or with [`WbcSettings::direct_solves`] its QP solved in closed form
    /// where that passes the QP's tests (the unconstrained minimiser, or that point with
    /// violated constraints held at their sides; `direct` set, the QP not completed: `qp` is
    /// `None`), as HQP-nullspace solves a level directly; not tried for a QP with soft rows.
    /// The attempt's time counts as the solve's.
    fn build_or_direct<const NR: usize, const NH: usize, const NL: usize>(
        &mut self,
        ts: &TaskStack<T, NX, NR, NH, NL>,
        s: &WbcSettings<T>,
        clock: &mut impl FnMut() -> u64,
        rep: &mut WbcReport<T, NL>,
        direct: &mut bool,
    ) -> Result<bool, InputError> {
        let (consistent, carry) = self.start(ts, s)?;
        let r = self.red.basis.dim();
        let try_direct = s.direct_solves && ts.soft_rows() == 0 && r > 0 && consistent;
        if try_direct && carry.rows.len() < r {
            let t0 = clock();
            *direct = self
                .red
                .direct(ts, s, &carry, &mut self.solver, &mut self.work);
            rep.solve_ticks = rep.solve_ticks.wrapping_add(clock().wrapping_sub(t0));
            if *direct {
                return Ok(consistent);
            }
        }
        let part = self.red.build_objective(ts, s, &carry, T::zero())?;
        if try_direct && carry.rows.len() >= r {
            let t0 = clock();
            *direct =
                self.red
                    .direct_objective(ts, s, &carry, &part, &mut self.solver, &mut self.work);
            rep.solve_ticks = rep.solve_ticks.wrapping_add(clock().wrapping_sub(t0));
            if *direct {
                return Ok(consistent);
            }
        }
        self.red.build_constraints(ts, s, &carry, part)?;
        self.built = true;
        Ok(consistent)
    }

    /// Builds and solves the WQP of `ts`; `warm` starts from the previous cycle's working set.
    ///
    /// The solution (see [`Wqp::solution`]) is `x* + N u` for the QP's `u`, with the
    /// guarantees of the QP's [`Status`]; `Infeasible` also when the hard equalities are
    /// inconsistent (then `x` is the solution over the independent ones). After a refused
    /// build, and whenever the QP's status zeroes its output, it is zero.
    pub fn solve<const NR: usize, const NH: usize, const NL: usize>(
        &mut self,
        ts: &TaskStack<T, NX, NR, NH, NL>,
        s: &WbcSettings<T>,
        warm: bool,
    ) -> WbcReport<T, NL> {
        let mut rep = WbcReport::default();
        self.solve_into(ts, s, warm, &mut rep);
        rep
    }

    /// [`Wqp::solve`], writing the report into `rep` (no copy of the report on a small
    /// target).
    pub fn solve_into<const NR: usize, const NH: usize, const NL: usize>(
        &mut self,
        ts: &TaskStack<T, NX, NR, NH, NL>,
        s: &WbcSettings<T>,
        warm: bool,
        rep: &mut WbcReport<T, NL>,
    ) {
        self.solve_clocked(ts, s, warm, || 0, rep);
    }

    /// [`Wqp::solve_into`], reading `clock` (any monotonic tick counter) just before and after
    /// the QP solve and storing the difference in [`WbcReport::solve_ticks`].
    pub fn solve_clocked<const NR: usize, const NH: usize, const NL: usize>(
        &mut self,
        ts: &TaskStack<T, NX, NR, NH, NL>,
        s: &WbcSettings<T>,
        warm: bool,
        mut clock: impl FnMut() -> u64,
        rep: &mut WbcReport<T, NL>,
    ) {
        rep.clear(ts.levels());
        let mut direct = false;
        let consistent = match self.build_or_direct(ts, s, &mut clock, rep, &mut direct) {
            Ok(c) => c,
            Err(e) => {
                self.red.x.fill(T::zero());
                rep.status = Status::from(e);
                return;
            }
        };
        let r = self.red.basis.dim();
        let ns = ts.soft_rows();
        let (status, iterations) = if direct {
            // Solved directly (`WbcSettings::direct_solves`): the QP's optimum `u`, no QP.
            let z = self.solver.solution();
            self.red.basis.add_image(z, &mut self.red.x);
            (Status::Optimal, 0)
        } else if r + ns == 0 {
            // Nothing left to choose: x = x*, feasible or not (checked as HQP-nullspace
            // checks it). The dummy QP is solved all the same (by z = 0), so that
            // `qp_solution` is the solution of this cycle's `qp`.
            let bound = self.red.entry_bound;
            self.solver
                .solve_prevalidated(&self.red.qp, &s.qp, false, bound);
            let st = if self.red.hard_feasible(ts, s) {
                Status::Optimal
            } else {
                Status::Infeasible
            };
            (st, 0)
        } else {
            let t0 = clock();
            // `build` validated the settings.
            let bound = self.red.entry_bound;
            let info = self
                .solver
                .solve_prevalidated(&self.red.qp, &s.qp, warm, bound);
            rep.solve_ticks = rep.solve_ticks.wrapping_add(clock().wrapping_sub(t0));
            // The QP's variables are `[u; v]`; add_image reads the first `r`.
            let z = self.solver.solution();
            self.red.basis.add_image(z, &mut self.red.x);
            (info.status, info.iterations)
        };
        let zeroed = matches!(
            status,
            Status::InvalidInput(_) | Status::CapacityExceeded(_) | Status::NumericalFailure
        );
        let nx = self.nx.min(NX);
        if zeroed || !self.red.x.iter().take(nx).all(|v| v.finite()) {
            self.red.x.fill(T::zero());
        }
        rep.status = if consistent || status != Status::Optimal {
            status
        } else {
            Status::Infeasible
        };
        let xs = &self.red.x.as_slice()[..nx];
        if rep.status == Status::Optimal && !xs.iter().all(|v| v.finite()) {
            rep.status = Status::NumericalFailure;
        }
        rep.iterations = iterations;
        rep.max_level_iterations = iterations;
        let z = self.solver.solution();
        let active = self.solver.info().active.min(u8::MAX as u32) as u8;
        let mut soft = 0;
        // `levels <= NL` (TaskStack); clamped so that the compiler sees it.
        for k in 0..ts.levels().min(NL) {
            let l = &mut rep.level[k];
            l.status = rep.status;
            l.direct = direct;
            l.active = active;
            l.residual = ts.level_residual(k, xs);
            let mut sl = T::zero();
            for row in ts.level_rows(k) {
                if ts.row_kind(row) == Some(RowKind::SoftInequality) {
                    let v = if r + ns == 0 || zeroed {
                        soft_distance(ts, row, xs)
                    } else {
                        z.get(r + soft).copied().unwrap_or(T::zero())
                    };
                    sl += v * v;
                    soft += 1;
                }
            }
            l.slack_norm = sl.root();
        }
    }

    /// The decision variables `x` of the last solve (length `nx`; slacks excluded).
    pub fn solution(&self) -> &[T] {
        &self.red.x.as_slice()[..self.nx.min(NX)]
    }

    /// The QP solver's solution `[u; v]` of the last solve (the solution of [`Wqp::qp`]; for
    /// replaying the exported QP elsewhere and comparing), or of a direct solve `u`.
    pub fn qp_solution(&self) -> &[T] {
        self.solver.solution()
    }

    /// The multipliers of the QP's rows in the last solve, as
    /// [`QpSolver::row_multipliers`](crate::qp::QpSolver::row_multipliers) has them
    /// (`H z + f + A' y = 0` at [`Wqp::qp_solution`]), or of the constraints a direct solve
    /// held at their sides.
    pub fn qp_multipliers(&self) -> &[T] {
        self.solver.row_multipliers()
    }

    /// The reduced QP of the last build (for export and replay): variables `[u; v]`, or the
    /// one dummy variable when nothing was free, see [`Wqp::build`]. `None` when the last
    /// build was refused (or before the first), or the last solve was direct
    /// (`WbcSettings::direct_solves`): there is no QP of that cycle, and an earlier one is
    /// never handed out for it.
    pub fn qp(&self) -> Option<&QpProblem<T, NQ, MQ>> {
        self.built.then_some(&self.red.qp)
    }

    /// The bound on the magnitude of every entry of `H`, `f` and `A` of [`Wqp::qp`] that its
    /// build summed from the terms it formed anyway (`None` with `qp`). Within half of
    /// [`Settings::max_abs_input`](crate::qp::Settings::max_abs_input) it stands in for the
    /// solver's pass over the entries (they are then finite and in range); above that the
    /// entries are checked one by one, as for any QP.
    pub fn qp_entry_bound(&self) -> Option<T> {
        self.built.then_some(self.red.entry_bound)
    }
}
