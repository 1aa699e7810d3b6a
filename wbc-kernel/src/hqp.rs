//! Hierarchical QP in nullspace form (eqs. 13-17, the recursive basis of Fig. 3).
//!
//! Level 0 is the hard equalities: `x*_0` is their minimum-norm solution and `N_0` an
//! orthonormal basis of their nullspace. Task level `k = 1..` solves, over `u` (and one slack
//! per soft row of the level),
//!
//! ```text
//! min  ||A_k (N u + x*) - b_k||^2_W + ||v||^2_W + eps ||[u; v]||^2
//! s.t. lo <= C_k (N u + x*) + v <= hi               (the level's soft rows, 16b)
//!      hard inequality rows and bounds on N u + x*   (16c)
//!      lo - v*_j <= C_j (N u + x*) <= hi - v*_j     (soft rows of higher levels, 16d)
//! ```
//!
//! then `x* += N u` (17) and `N <- N null(A_k N)` with the level's equality rows. From the
//! second task level on, every inequality's interval is widened to contain the current `x*`
//! (the spec's "slack of x* clamped at >= 0"), so `u = 0` stays feasible against round-off; a
//! level still reported infeasible is retried with bounds widened by
//! `WbcSettings::infeasible_relax`, and otherwise keeps `x*` (flagged `fallback`). A level
//! that ends at the iteration limit keeps `x*` too from the second level on (its dual iterate
//! may violate the hard bounds), while the first task level takes the iterate. When the
//! nullspace is empty the remaining levels are skipped. A level without rows (a buffer-zone
//! joint limit outside its buffer) is skipped too, as its QP would be solved by `u = 0`: from
//! the second level on always (its intervals are clamped to contain `u = 0`), the first level
//! when `x*` lies inside every hard interval exactly; it is reported `Optimal` with no
//! iterations and the nullspace it was given.
//!
//! A level of equality rows only is first solved in closed form
//! (`WbcSettings::direct_solves`, on by default): its QP's unconstrained minimiser through
//! the smaller of the system of its rows and its Hessian, then, while that point leaves an
//! interval the QP would carry, the most violated constraint held at its side (up to four,
//! a dual active-set pass without drops). The point is taken when it passes the QP's own
//! optimality tests (it is then that QP's optimum, the held constraints its working set);
//! no QP is built for it. Otherwise, or with the setting off, the level is built and solved
//! as a QP. On the 200 cycles of the arm's scenario A that the firmware runs every task
//! level is solved this way, those with an active torque limit included.

use crate::qp::{InputError, InputErrorKind, QpProblem, QpSolver, Status};
use crate::reduced::{soft_distance, Carry, DirectWork, Reduced};
use crate::report::{WbcReport, WbcSettings};
use crate::tasks::{RowKind, TaskStack};
use crate::Real;

/// HQP-nullspace workspace: `NX` decision variables, QP capacity `NQ` (`>= nx + soft rows of
/// any level`) and `MQ` rows (`>= soft rows + hard inequality rows + finite bounds`), one warm
/// startable QP solver per level for `NL` levels.
#[derive(Clone, Debug)]
pub struct HqpNullspace<T: Real, const NX: usize, const NQ: usize, const MQ: usize, const NL: usize>
{
    red: Reduced<T, NX, NQ, MQ>,
    solvers: [QpSolver<T, NQ, MQ>; NL],
    /// The direct solves' held constraints (one level at a time).
    work: DirectWork<T, NX>,
    nx: usize,
    /// `true` when the last solve built a level QP: `red.qp` is the last one.
    built: bool,
}

impl<T: Real, const NX: usize, const NQ: usize, const MQ: usize, const NL: usize> Default
    for HqpNullspace<T, NX, NQ, MQ, NL>
{
    fn default() -> Self {
        Self::new()
    }
}

impl<T: Real, const NX: usize, const NQ: usize, const MQ: usize, const NL: usize>
    HqpNullspace<T, NX, NQ, MQ, NL>
{
    /// An empty workspace (`const`: fit for a `static`, nothing built on the stack).
    pub const fn new() -> Self {
        Self {
            red: Reduced::new(),
            solvers: [QpSolver::<T, NQ, MQ>::BLANK; NL],
            work: DirectWork::new(),
            nx: 0,
            built: false,
        }
    }

    /// The solution `x*` of the last solve (length `nx`).
    pub fn solution(&self) -> &[T] {
        &self.red.x.as_slice()[..self.nx.min(NX)]
    }

    /// The QP solver's solution `[u; v]` of level `k` in the last solve (empty for a level
    /// that was not solved in it); pairs with the QP passed to the solve's callback.
    pub fn level_solution(&self, k: usize) -> &[T] {
        self.solvers.get(k).map(|s| s.solution()).unwrap_or(&[])
    }

    /// The multipliers of level `k`'s QP rows in the last solve (the solver's
    /// [`QpSolver::row_multipliers`](crate::qp::QpSolver::row_multipliers): with them
    /// `H z + f + A' y = 0` at the level's solution `z`, positive at an active upper side,
    /// negative at a lower one); those of the held constraints for a level solved directly
    /// (`WbcSettings::direct_solves`). Empty for a level that was not solved.
    pub fn level_multipliers(&self, k: usize) -> &[T] {
        self.solvers
            .get(k)
            .map(|s| s.row_multipliers())
            .unwrap_or(&[])
    }

    /// The QP of the level solved last in the last solve (after
    /// [`HqpNullspace::solve_with`], the QP of every level built is passed to its callback);
    /// `None` when the last solve built no level QP (refused settings, no freedom left) or
    /// its last level solved was solved directly.
    pub fn qp(&self) -> Option<&QpProblem<T, NQ, MQ>> {
        self.built.then_some(&self.red.qp)
    }

    /// The bound on the magnitude of every entry of `H`, `f` and `A` of
    /// [`HqpNullspace::qp`] that its build summed from the terms it formed anyway (`None`
    /// with `qp`). Within half of
    /// [`Settings::max_abs_input`](crate::qp::Settings::max_abs_input) it stands in for the
    /// solver's pass over the entries (they are then finite and in range); above that the
    /// entries are checked one by one, as for any QP.
    pub fn qp_entry_bound(&self) -> Option<T> {
        self.built.then_some(self.red.entry_bound)
    }

    /// Solves the hierarchy of `ts`; `warm` starts each level from that level's working set
    /// of the previous call.
    pub fn solve<const NR: usize, const NH: usize>(
        &mut self,
        ts: &TaskStack<T, NX, NR, NH, NL>,
        s: &WbcSettings<T>,
        warm: bool,
    ) -> WbcReport<T, NL> {
        self.solve_with(ts, s, warm, |_, _| {})
    }

    /// [`HqpNullspace::solve`], calling `on_qp(level, qp)` with every QP just before it is
    /// solved (for export and replay of the exact QPs; a level skipped for having no rows or
    /// no freedom left builds none, nor does a level solved directly: set
    /// `WbcSettings::direct_solves` to `false` to see every level's QP).
    ///
    /// Settings outside their range ([`WbcSettings::validate`]) are refused before anything
    /// is solved: `InvalidInput` naming the field, solution zero. A level whose QP is refused
    /// (`InvalidInput`, `CapacityExceeded`) or fails numerically makes that (the first such)
    /// the status and the solution zero. Inconsistent hard
    /// equalities (a dependent row that `x*` misses), or hard equalities that leave no freedom
    /// and put `x*` outside a hard inequality or bound, make the status `Infeasible`; the
    /// levels are still solved in the nullspace of the independent rows.
    pub fn solve_with<const NR: usize, const NH: usize>(
        &mut self,
        ts: &TaskStack<T, NX, NR, NH, NL>,
        s: &WbcSettings<T>,
        warm: bool,
        on_qp: impl FnMut(usize, &QpProblem<T, NQ, MQ>),
    ) -> WbcReport<T, NL> {
        let mut rep = WbcReport::default();
        self.solve_into(ts, s, warm, on_qp, &mut rep);
        rep
    }

    /// [`HqpNullspace::solve_with`], writing the report into `rep` (no copy of the report on
    /// a small target).
    pub fn solve_into<const NR: usize, const NH: usize>(
        &mut self,
        ts: &TaskStack<T, NX, NR, NH, NL>,
        s: &WbcSettings<T>,
        warm: bool,
        on_qp: impl FnMut(usize, &QpProblem<T, NQ, MQ>),
        rep: &mut WbcReport<T, NL>,
    ) {
        self.solve_clocked(ts, s, warm, on_qp, || 0, rep);
    }

    /// [`HqpNullspace::solve_into`], reading `clock` (any monotonic tick counter: a cycle
    /// counter on a target, nanoseconds on a host) just before and after every QP solve and
    /// adding the difference to [`WbcReport::solve_ticks`].
    pub fn solve_clocked<const NR: usize, const NH: usize>(
        &mut self,
        ts: &TaskStack<T, NX, NR, NH, NL>,
        s: &WbcSettings<T>,
        warm: bool,
        mut on_qp: impl FnMut(usize, &QpProblem<T, NQ, MQ>),
        mut clock: impl FnMut() -> u64,
        rep: &mut WbcReport<T, NL>,
    ) {
        // `nx <= NX`, `levels <= NL` (TaskStack); clamped so that the compiler sees it.
        let nx = ts.nx().min(NX);
        let levels = ts.levels().min(NL);
        rep.clear(ts.levels());
        self.nx = nx;
        self.built = false;
        if let Err(e) = s.validate() {
            self.red.x.fill(T::zero());
            rep.status = Status::from(e);
            return;
        }
        // Level 0: minimum-norm solution of the hard equalities and their nullspace.
        let consistent = self.red.start(ts, s);
        // With no freedom left no level QP checks the hard inequalities: check them here.
        let consistent = consistent && (self.red.basis.dim() > 0 || self.red.hard_feasible(ts, s));
        let mut status = if consistent {
            Status::Optimal
        } else {
            Status::Infeasible
        };
        let mut soft_before = 0usize;
        let mut refused: Option<Status> = None;
        for k in 0..levels {
            let rows = ts.level_rows(k);
            let soft_rows = || {
                rows.clone()
                    .filter(|&r| ts.row_kind(r) == Some(RowKind::SoftInequality))
            };
            let soft_here = soft_rows().count();
            let r_dim = self.red.basis.dim();
            if r_dim == 0 {
                // No freedom left: the level cannot change x*.
                rep.level[k].nullspace_dim = 0;
                let vstar = self.red.vstar.iter_mut().skip(soft_before);
                for (vs, r) in vstar.zip(soft_rows()) {
                    *vs = soft_distance(ts, r, &self.red.x.as_slice()[..nx]);
                }
                soft_before += soft_here;
                continue;
            }
            if rows.is_empty() && (k > 0 || self.red.hard_inside(ts)) {
                // A level without rows (a buffer-zone limit whose activation is zero): its QP
                // is `min eps |u|^2` over intervals that contain `u = 0` (clamped to, from the
                // second level on; the first level's when `x*` is inside every hard interval),
                // solved by `u = 0`, which changes neither `x*` nor `N`: not built, not
                // solved. (An empty first level with `x*` outside a hard interval is solved:
                // its QP is what brings `x*` inside.)
                rep.level[k].nullspace_dim = r_dim as u8;
                rep.level[k].status = Status::Optimal;
                continue;
            }
            let carry = Carry {
                rows: rows.clone(),
                frozen: 0..rows.start,
                clamp: k > 0,
                level: k,
            };
            // A level whose QP is solved in closed form (`WbcSettings::direct_solves`: its
            // unconstrained minimiser, or that point with violated constraints held at their
            // sides) is not built; its time counts as a solve.
            // Fewer rows than freedom: from the rows, before any build; otherwise from the
            // objective half of the build, which a declined attempt leaves for the rest.
            let try_direct = s.direct_solves && soft_here == 0;
            let mut direct = false;
            if try_direct && rows.len() < r_dim {
                let t0 = clock();
                if let Some(solver) = self.solvers.get_mut(k) {
                    direct = self.red.direct(ts, s, &carry, solver, &mut self.work);
                }
                rep.solve_ticks = rep.solve_ticks.wrapping_add(clock().wrapping_sub(t0));
            }
            let mut lev_status = if direct {
                Status::Optimal
            } else {
                let built = self
                    .red
                    .build_objective(ts, s, &carry, T::zero())
                    .and_then(|part| {
                        if try_direct && rows.len() >= r_dim {
                            let t0 = clock();
                            if let Some(solver) = self.solvers.get_mut(k) {
                                direct = self.red.direct_objective(
                                    ts,
                                    s,
                                    &carry,
                                    &part,
                                    solver,
                                    &mut self.work,
                                );
                            }
                            rep.solve_ticks =
                                rep.solve_ticks.wrapping_add(clock().wrapping_sub(t0));
                        }
                        if direct {
                            Ok(())
                        } else {
                            self.red.build_constraints(ts, s, &carry, part)
                        }
                    });
                match built {
                    Ok(()) if direct => Status::Optimal,
                    Ok(()) => {
                        self.built = true;
                        on_qp(k, &self.red.qp);
                        self.solve_level(k, s, warm, &mut clock, rep)
                    }
                    Err(e) => Status::from(e),
                }
            };
            if direct {
                self.built = false;
            }
            let mut fallback = false;
            if lev_status == Status::Infeasible && k > 0 {
                fallback = true;
                if self.red.build(ts, s, &carry, s.infeasible_relax).is_ok() {
                    on_qp(k, &self.red.qp);
                    lev_status = self.solve_level(k, s, warm, &mut clock, rep);
                }
            }
            let info = self.solvers[k].info();
            let accept =
                lev_status == Status::Optimal || (k == 0 && lev_status == Status::IterationLimit);
            let l = &mut rep.level[k];
            l.iterations = info.iterations;
            rep.iterations += info.iterations;
            rep.max_level_iterations = rep.max_level_iterations.max(info.iterations);
            if accept {
                // The level QP's variables are `[u; v]`: `r_dim` coordinates, then the
                // level's `soft_here` slacks (add_image reads the first `r_dim`).
                let z = self.solvers[k].solution();
                self.red.basis.add_image(z, &mut self.red.x);
                let mut sl = T::zero();
                let vstar = self.red.vstar.iter_mut().skip(soft_before);
                for (vs, &v) in vstar.zip(z.iter().skip(r_dim)).take(soft_here) {
                    *vs = v;
                    sl += v * v;
                }
                l.slack_norm = sl.root();
            } else {
                fallback = true;
                let vstar = self.red.vstar.iter_mut().skip(soft_before);
                for (vs, r) in vstar.zip(soft_rows()) {
                    let v = soft_distance(ts, r, &self.red.x.as_slice()[..nx]);
                    *vs = v;
                    l.slack_norm += v * v;
                }
                l.slack_norm = l.slack_norm.root();
            }
            l.status = lev_status;
            l.fallback = fallback;
            l.active = info.active.min(u8::MAX as u32) as u8;
            l.direct = direct;
            if lev_status != Status::Optimal && status == Status::Optimal {
                status = lev_status;
            }
            if (lev_status.is_refused() || lev_status == Status::NumericalFailure)
                && refused.is_none()
            {
                refused = Some(lev_status);
            }
            soft_before += soft_here;
            // N <- N null(A_k N) over the level's equality rows.
            let mut rank = 0u8;
            for r in rows {
                if ts.row_kind(r) == Some(RowKind::Equality)
                    && self.red.basis.eliminate(ts.task_row(r), s.rank_tol, None)
                {
                    rank += 1;
                }
            }
            l.rank = rank;
            l.nullspace_dim = self.red.basis.dim() as u8;
        }
        for k in 0..levels {
            rep.level[k].residual = ts.level_residual(k, &self.red.x.as_slice()[..nx]);
        }
        if !self.red.x.iter().take(nx).all(|v| v.finite()) {
            status = Status::NumericalFailure;
        }
        // A level QP the solver refused (its data out of range, e.g. from a runaway state) or
        // could not solve: no level result can be trusted, so none is returned.
        if let Some(st) = refused {
            status = st;
        }
        if status.is_refused() || status == Status::NumericalFailure {
            self.red.x.fill(T::zero());
        }
        rep.status = status;
    }

    fn solve_level(
        &mut self,
        k: usize,
        s: &WbcSettings<T>,
        warm: bool,
        clock: &mut impl FnMut() -> u64,
        rep: &mut WbcReport<T, NL>,
    ) -> Status {
        // `k < levels <= NL`.
        let Some(solver) = self.solvers.get_mut(k) else {
            return Status::from(InputError::new("levels", k, InputErrorKind::Capacity));
        };
        let t0 = clock();
        // `solve_clocked` validated the settings.
        let info = solver.solve_prevalidated(&self.red.qp, &s.qp, warm, self.red.entry_bound);
        rep.solve_ticks = rep.solve_ticks.wrapping_add(clock().wrapping_sub(t0));
        info.status
    }
}
