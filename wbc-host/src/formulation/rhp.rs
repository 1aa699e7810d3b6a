//! Recursive hierarchical projection (RHP, eqs. 21-28): HQP in projector form with a priority
//! matrix that can change continuously.
//!
//! The stack's levels are RHP's tasks `j = 0..r`; `Psi` (levels `x` tasks) assigns them to
//! the priority levels `k = 0..nl`. With `x*_0 = 0` and `P_0 = I`, level `k`:
//!
//! 1. `S` = the tasks whose entry changed, `|Psi_kj - Psi_{k-1,j}| > priority_tol`
//!    ([`WbcSettings::priority_tol`]; `Psi_{-1} = 0`); an empty `S` skips the level.
//! 2. Their equality rows `A` in descending order of `Psi_kj` (ties: lower index), with
//!    `Lambda = Psi_kj` on each row and the intermediate target (26)
//!    `b_hat = Lambda b + (I - Lambda) A x*`.
//! 3. The QP over `u` (all `nx` variables) and one slack per soft row of `S`:
//!
//!    ```text
//!    min  ||A (P u + x*) - b_hat||^2_W + sum w v^2 + eps ||[u; v]||^2
//!    s.t. hard rows on P u + x* (equalities as equalities)          (21c)
//!         bounds on P u + x*
//!         lo_hat <= C (P u + x*) + v <= hi_hat   soft rows of S      (21b)
//!         lo - v* <= C_j (P u + x*) <= hi - v*   soft rows solved before (21d)
//!    ```
//!
//!    A soft row's interval is blended like `b_hat`: at `Lambda = 0` it is widened to contain
//!    the current value, at 1 it is the row's own. After the first solved level every
//!    inequality interval (not the soft rows of `S`) is widened to contain the current `x*`
//!    (the spec's "slack of x* clamped at >= 0"), so that `u = 0` stays feasible against
//!    round-off.
//! 4. `x* += P u` (22); `P <- P (I - B' Lambda_B B)` (28) with `B` the modified
//!    Gram-Schmidt rows of `A P` (the `P` before the update; a row whose residual is at most
//!    `rank_tol * max(1, |row|)` is dropped) and `Lambda_B` the `Psi_kj` of each kept row's
//!    task. Soft rows do not enter the projector (as in HQP-nullspace).
//!
//! A level QP reported infeasible after the first solved level is retried once with every
//! interval widened by [`WbcSettings::infeasible_relax`], and otherwise keeps `x*` (flagged
//! `fallback`); a level at the iteration limit keeps `x*` too, except the first solved one,
//! which takes its iterate (HQP-nullspace's rules). With a 0/1 `Psi` that puts task `k` on
//! level `k`, RHP is HQP: the same minimiser as HQP-nullspace, level by level.
//!
//! Nothing allocates: one warm-startable QP solver per level, created once.

use nalgebra::{SMatrix, SVector};
use wbc_kernel::qp::{InputError, InputErrorKind, QpProblem, QpSolver, Status};
use wbc_kernel::report::{WbcReport, WbcSettings};
use wbc_kernel::tasks::{RowKind, TaskStack};
use wbc_kernel::Real;

use super::ghc::norm;
use super::priority::{descending, RhpPriority};
use super::projector::RowBasis;

/// RHP workspace: stacks of `NX` variables and `NL` tasks, `NK` levels (rows of `Psi`), QP
/// capacity `NQ` variables (`>= nx + soft rows of a level`) and `MQ` rows (`>= hard rows +
/// finite bounds + soft rows`).
#[derive(Clone, Debug)]
pub struct Rhp<
    T: Real,
    const NX: usize,
    const NQ: usize,
    const MQ: usize,
    const NL: usize,
    const NK: usize,
> {
    p: SMatrix<T, NX, NX>,
    x: SVector<T, NX>,
    qp: QpProblem<T, NQ, MQ>,
    solvers: [QpSolver<T, NQ, MQ>; NK],
    basis: RowBasis<T, NX>,
    /// Frozen slack of each soft row (by its ordinal among the stack's soft rows), and
    /// whether its task has been solved on some level of this cycle.
    vstar: [T; MQ],
    solved_soft: [bool; MQ],
    /// Task in `S` of the current level, and its `Psi_kj`.
    in_s: [bool; NL],
    lam: [T; NL],
    nx: usize,
}

impl<
        T: Real,
        const NX: usize,
        const NQ: usize,
        const MQ: usize,
        const NL: usize,
        const NK: usize,
    > Default for Rhp<T, NX, NQ, MQ, NL, NK>
{
    fn default() -> Self {
        Self::new()
    }
}

impl<
        T: Real,
        const NX: usize,
        const NQ: usize,
        const MQ: usize,
        const NL: usize,
        const NK: usize,
    > Rhp<T, NX, NQ, MQ, NL, NK>
{
    /// An empty workspace.
    pub fn new() -> Self {
        Self {
            p: SMatrix::identity(),
            x: SVector::zeros(),
            qp: QpProblem::empty(),
            solvers: [QpSolver::<T, NQ, MQ>::BLANK; NK],
            basis: RowBasis::new(NX),
            vstar: [T::zero(); MQ],
            solved_soft: [false; MQ],
            in_s: [false; NL],
            lam: [T::zero(); NL],
            nx: 0,
        }
    }

    /// The solution `x*` of the last solve (length `nx`).
    pub fn solution(&self) -> &[T] {
        &self.x.as_slice()[..self.nx.min(NX)]
    }

    /// The projector `P` after the last level of the last solve.
    pub fn projector(&self) -> &SMatrix<T, NX, NX> {
        &self.p
    }

    /// The QP of the level solved last.
    pub fn qp(&self) -> &QpProblem<T, NQ, MQ> {
        &self.qp
    }

    /// The solution `[u; v]` of level `k`'s QP in the last solve.
    pub fn level_solution(&self, k: usize) -> &[T] {
        self.solvers.get(k).map(|s| s.solution()).unwrap_or(&[])
    }

    /// Solves RHP for the tasks of `ts` (its levels) on the levels of `psi`; `warm` starts
    /// each level from that level's working set of the previous call.
    pub fn solve<const NR: usize, const NH: usize>(
        &mut self,
        ts: &TaskStack<T, NX, NR, NH, NL>,
        psi: &RhpPriority<T, NK, NL>,
        s: &WbcSettings<T>,
        warm: bool,
    ) -> WbcReport<T, NK> {
        self.solve_clocked(ts, psi, s, warm, |_, _| {}, || 0)
    }

    /// [`Rhp::solve`], calling `on_qp(level, qp)` with every QP just before it is solved and
    /// reading `clock` around every solve ([`WbcReport::solve_ticks`]).
    ///
    /// The report has one entry per level of `psi` (a skipped level stays `Unsolved`, with
    /// its rank 0): the rows the level added to the projector (`rank`) and the directions of
    /// `x` not yet fully removed by priority-1 rows (`nullspace_dim`; the hard equalities are
    /// constraints, not part of `P`, so this counts them as free). The status is `Optimal`
    /// when every solved QP was; otherwise the first non-optimal level's. `InvalidInput`
    /// when a setting is out of range ([`WbcSettings::validate`] names it) or (`"Psi"`) when
    /// `psi` does not have one column per task; a level QP that is refused or
    /// fails numerically makes that the status and `x` zero.
    pub fn solve_clocked<const NR: usize, const NH: usize>(
        &mut self,
        ts: &TaskStack<T, NX, NR, NH, NL>,
        psi: &RhpPriority<T, NK, NL>,
        s: &WbcSettings<T>,
        warm: bool,
        mut on_qp: impl FnMut(usize, &QpProblem<T, NQ, MQ>),
        mut clock: impl FnMut() -> u64,
    ) -> WbcReport<T, NK> {
        let mut rep = WbcReport::default();
        let nl = psi.levels().min(NK);
        rep.clear(nl);
        let nx = ts.nx().min(NX);
        self.nx = nx;
        self.x.fill(T::zero());
        self.p.fill(T::zero());
        for i in 0..nx {
            self.p[(i, i)] = T::one();
        }
        self.solved_soft = [false; MQ];
        if !warm {
            // Cold means every level, also one this call skips (its stored working set would
            // otherwise warm-start it when it is next solved).
            for sv in self.solvers.iter_mut() {
                sv.clear_working_set();
            }
        }
        if let Err(e) = s.validate() {
            rep.status = Status::from(e);
            return rep;
        }
        if psi.tasks() != ts.levels() {
            rep.status =
                Status::InvalidInput(InputError::new("Psi", psi.tasks(), InputErrorKind::Length));
            return rep;
        }
        let r = ts.levels().min(NL);
        let psi = psi.psi();
        let mut status = Status::Optimal;
        let mut refused: Option<Status> = None;
        let mut first_solved = true;
        // Directions fully removed so far (rows kept with priority 1).
        let mut removed = 0usize;
        let mut order = [0usize; NL];
        for k in 0..nl {
            let row = psi.row(k);
            let mut any = false;
            for j in 0..r {
                let before = if k == 0 { T::zero() } else { psi.get(k - 1, j) };
                self.in_s[j] = (row[j] - before).abs() > s.priority_tol;
                self.lam[j] = row[j];
                any |= self.in_s[j];
            }
            if !any {
                continue;
            }
            let in_s = self.in_s;
            let count = descending(row, |j| j < r && in_s[j], &mut order);
            let clamp = !first_solved;
            let mut lev = match self.build(ts, s, &order[..count], clamp, T::zero()) {
                Ok(()) => {
                    on_qp(k, &self.qp);
                    self.solve_level(k, s, warm, &mut clock, &mut rep)
                }
                Err(e) => Status::from(e),
            };
            let mut fallback = false;
            if lev == Status::Infeasible && !first_solved {
                fallback = true;
                if self
                    .build(ts, s, &order[..count], clamp, s.infeasible_relax)
                    .is_ok()
                {
                    on_qp(k, &self.qp);
                    lev = self.solve_level(k, s, warm, &mut clock, &mut rep);
                }
            }
            let accept = lev == Status::Optimal || (first_solved && lev == Status::IterationLimit);
            let l = &mut rep.level[k];
            l.iterations = self.solvers[k].info().iterations;
            if accept {
                self.take_step(ts, k, &order[..count]);
            } else {
                fallback = true;
                self.freeze_at_current(ts, &order[..count]);
            }
            first_solved = false;
            l.status = lev;
            l.fallback = fallback;
            if lev != Status::Optimal && status == Status::Optimal {
                status = lev;
            }
            if (lev.is_refused() || lev == Status::NumericalFailure) && refused.is_none() {
                refused = Some(lev);
            }
            // P <- P (I - B' Lambda B), B from the rows of A P (the P before the update).
            self.basis.reset(nx);
            let mut ahat = [T::zero(); NX];
            for &j in &order[..count] {
                for rr in ts.level_rows(j) {
                    if ts.row_kind(rr) != Some(RowKind::Equality) {
                        continue;
                    }
                    let a = ts.task_row(rr);
                    self.project_row(a, &mut ahat);
                    self.basis.push(&ahat, norm(a), self.lam[j], s.rank_tol);
                }
            }
            self.basis.apply_right(&mut self.p);
            removed += self.basis.strict_count();
            let l = &mut rep.level[k];
            l.rank = self.basis.count() as u8;
            l.nullspace_dim = nx.saturating_sub(removed) as u8;
        }
        // Per-level residual against the true targets at the final x.
        let xs = &self.x.as_slice()[..nx];
        for k in 0..nl {
            let mut res = T::zero();
            let mut sl = T::zero();
            for j in 0..r {
                let before = if k == 0 { T::zero() } else { psi.get(k - 1, j) };
                if (psi.get(k, j) - before).abs() > s.priority_tol {
                    res += ts.level_residual(j, xs);
                    let v = super::ghc::soft_violation(ts, j, xs);
                    sl += v * v;
                }
            }
            rep.level[k].residual = res;
            rep.level[k].slack_norm = sl.root();
        }
        for it in rep.level.iter().take(nl).map(|l| l.iterations) {
            rep.iterations += it;
            rep.max_level_iterations = rep.max_level_iterations.max(it);
        }
        if !(0..nx).all(|i| self.x[i].finite()) {
            status = Status::NumericalFailure;
        }
        if let Some(st) = refused {
            status = st;
        }
        if status.is_refused() || status == Status::NumericalFailure {
            self.x.fill(T::zero());
        }
        rep.status = status;
        rep
    }

    /// `out = P' a` (the row `a' P`).
    fn project_row(&self, a: &[T], out: &mut [T; NX]) {
        let nx = self.nx.min(NX);
        *out = [T::zero(); NX];
        for (j, o) in out.iter_mut().enumerate().take(nx) {
            let mut v = T::zero();
            for (i, &ai) in a.iter().enumerate().take(nx) {
                v += ai * self.p[(i, j)];
            }
            *o = v;
        }
    }

    /// `x* += P u`; the slacks of `S`'s soft rows become frozen.
    fn take_step<const NR: usize, const NH: usize>(
        &mut self,
        ts: &TaskStack<T, NX, NR, NH, NL>,
        k: usize,
        order: &[usize],
    ) {
        let nx = self.nx.min(NX);
        let z = self.solvers[k].solution();
        let mut step = [T::zero(); NX];
        for (i, st) in step.iter_mut().enumerate().take(nx) {
            for j in 0..nx {
                *st += self.p[(i, j)] * z.get(j).copied().unwrap_or(T::zero());
            }
        }
        for i in 0..nx {
            self.x[i] += step[i];
        }
        let mut col = nx;
        for &j in order {
            for rr in ts.level_rows(j) {
                if ts.row_kind(rr) != Some(RowKind::SoftInequality) {
                    continue;
                }
                let o = soft_ordinal(ts, rr);
                if let (Some(vs), Some(done)) = (self.vstar.get_mut(o), self.solved_soft.get_mut(o))
                {
                    *vs = z.get(col).copied().unwrap_or(T::zero());
                    *done = true;
                }
                col += 1;
            }
        }
    }

    /// A level that keeps `x*`: its soft rows are frozen at their current distance.
    fn freeze_at_current<const NR: usize, const NH: usize>(
        &mut self,
        ts: &TaskStack<T, NX, NR, NH, NL>,
        order: &[usize],
    ) {
        let nx = self.nx.min(NX);
        for &j in order {
            for rr in ts.level_rows(j) {
                let Ok((kind, _, lo, hi)) = ts.task_row_info(rr) else {
                    continue;
                };
                if kind != RowKind::SoftInequality {
                    continue;
                }
                let v = row_dot(ts.task_row(rr), &self.x.as_slice()[..nx]);
                let d = if v < lo {
                    lo - v
                } else if v > hi {
                    hi - v
                } else {
                    T::zero()
                };
                let o = soft_ordinal(ts, rr);
                if let (Some(vs), Some(done)) = (self.vstar.get_mut(o), self.solved_soft.get_mut(o))
                {
                    *vs = d;
                    *done = true;
                }
            }
        }
    }

    fn solve_level(
        &mut self,
        k: usize,
        s: &WbcSettings<T>,
        warm: bool,
        clock: &mut impl FnMut() -> u64,
        rep: &mut WbcReport<T, NK>,
    ) -> Status {
        let Some(solver) = self.solvers.get_mut(k) else {
            return Status::from(InputError::new("levels", k, InputErrorKind::Capacity));
        };
        let t0 = clock();
        let info = if warm {
            solver.solve_warm(&self.qp, &s.qp)
        } else {
            solver.solve(&self.qp, &s.qp)
        };
        rep.solve_ticks = rep.solve_ticks.wrapping_add(clock().wrapping_sub(t0));
        info.status
    }

    /// The QP of one level over `[u; v]` for the tasks `order` (sorted, in `S`).
    fn build<const NR: usize, const NH: usize>(
        &mut self,
        ts: &TaskStack<T, NX, NR, NH, NL>,
        s: &WbcSettings<T>,
        order: &[usize],
        clamp: bool,
        relax: T,
    ) -> Result<(), InputError> {
        let nx = self.nx.min(NX);
        let r = ts.levels().min(NL);
        let soft_rows = |j: usize| {
            ts.level_rows(j)
                .filter(|&rr| ts.row_kind(rr) == Some(RowKind::SoftInequality))
        };
        let soft_here: usize = order.iter().map(|&j| soft_rows(j).count()).sum();
        let mut frozen = 0;
        for j in 0..r {
            if self.in_s[j] {
                continue;
            }
            frozen += soft_rows(j)
                .filter(|&rr| {
                    self.solved_soft
                        .get(soft_ordinal(ts, rr))
                        .copied()
                        .unwrap_or(false)
                })
                .count();
        }
        let finite_bounds = (0..nx)
            .filter(|&j| {
                ts.bounds(j)
                    .is_ok_and(|(lo, hi)| lo.finite() || hi.finite())
            })
            .count();
        let n = nx + soft_here;
        let m = ts.hard_rows() + finite_bounds + soft_here + frozen;
        if n > NQ || m > MQ {
            return Err(InputError::new(
                "levels",
                n.max(m),
                InputErrorKind::Capacity,
            ));
        }
        self.qp.reset(n, m)?;
        let xs = self.x;
        let xsl = &xs.as_slice()[..nx];
        let interval = |lo: T, hi: T, v: T| -> (T, T) {
            let (mut l, mut h) = (lo - v - relax, hi - v + relax);
            if clamp {
                l = l.smaller(T::zero());
                h = h.larger(T::zero());
            }
            (l, h)
        };
        let mut ahat = [T::zero(); NX];
        // Objective over the equality rows of S: e = a'x* - b_hat = lambda (a'x* - b).
        for &j in order {
            let lam = self.lam[j];
            for rr in ts.level_rows(j) {
                let (kind, w, b, _) = ts.task_row_info(rr)?;
                if kind != RowKind::Equality {
                    continue;
                }
                let a = ts.task_row(rr);
                self.project_row(a, &mut ahat);
                let e = lam * (row_dot(a, xsl) - b);
                let h = self.qp.hessian_mut();
                for p in 0..nx {
                    let wa = w * ahat[p];
                    for q in 0..nx {
                        h[(p, q)] += wa * ahat[q];
                    }
                }
                let f = self.qp.linear_mut();
                for p in 0..nx {
                    f[p] += w * e * ahat[p];
                }
            }
        }
        let mut row = 0;
        for hr in 0..ts.hard_rows() {
            let c = ts.hard_row(hr);
            let (lo, hi) = ts.hard_bounds(hr)?;
            self.project_row(c, &mut ahat);
            Self::prune(&mut ahat, c, s.rank_tol);
            let v = row_dot(c, xsl);
            let (l, h) = if lo == hi {
                (lo - v, hi - v)
            } else {
                interval(lo, hi, v)
            };
            self.set_row(row, &ahat, nx)?;
            self.qp.set_row_bounds(row, l, h)?;
            row += 1;
        }
        for j in 0..nx {
            let (lo, hi) = ts.bounds(j)?;
            if !(lo.finite() || hi.finite()) {
                continue;
            }
            for (q, a) in ahat.iter_mut().enumerate() {
                *a = if q < nx { self.p[(j, q)] } else { T::zero() };
            }
            Self::prune(&mut ahat, &[T::one()], s.rank_tol);
            let (l, h) = interval(lo, hi, xsl[j]);
            self.set_row(row, &ahat, nx)?;
            self.qp.set_row_bounds(row, l, h)?;
            row += 1;
        }
        // Soft rows of S, each with its slack; the interval blended towards the current value.
        let mut col = nx;
        for &j in order {
            let lam = self.lam[j];
            for rr in soft_rows(j) {
                let (_, w, lo, hi) = ts.task_row_info(rr)?;
                let c = ts.task_row(rr);
                let v = row_dot(c, xsl);
                let lo_b = if v < lo {
                    lo + (T::one() - lam) * (v - lo)
                } else {
                    lo
                };
                let hi_b = if v > hi {
                    hi + (T::one() - lam) * (v - hi)
                } else {
                    hi
                };
                self.project_row(c, &mut ahat);
                self.set_row(row, &ahat, nx)?;
                self.qp.set_a(row, col, T::one())?;
                self.qp
                    .set_row_bounds(row, lo_b - v - relax, hi_b - v + relax)?;
                self.qp.hessian_mut()[(col, col)] += w;
                row += 1;
                col += 1;
            }
        }
        // Soft rows of tasks solved on earlier levels, slacks frozen.
        for j in 0..r {
            if self.in_s[j] {
                continue;
            }
            for rr in soft_rows(j) {
                let o = soft_ordinal(ts, rr);
                if !self.solved_soft.get(o).copied().unwrap_or(false) {
                    continue;
                }
                let (_, _, lo, hi) = ts.task_row_info(rr)?;
                let vs = self.vstar[o];
                let c = ts.task_row(rr);
                let (l, h) = interval(lo - vs, hi - vs, row_dot(c, xsl));
                self.project_row(c, &mut ahat);
                Self::prune(&mut ahat, c, s.rank_tol);
                self.set_row(row, &ahat, nx)?;
                self.qp.set_row_bounds(row, l, h)?;
                row += 1;
            }
        }
        let h = self.qp.hessian_mut();
        for d in 0..n {
            h[(d, d)] += s.regularization;
        }
        Ok(())
    }

    fn set_row(&mut self, row: usize, a: &[T; NX], nx: usize) -> Result<(), InputError> {
        let n = self.qp.n();
        let dst = self.qp.row_mut(row);
        if dst.len() < nx {
            // The flat index of the row's first entry.
            return Err(InputError::new("A", row * n, InputErrorKind::Length));
        }
        dst[..nx].copy_from_slice(&a[..nx]);
        Ok(())
    }

    /// A constraint row `P'c` (written into `a`) that is at most `rank_tol * max(1, |c|)`
    /// becomes exactly zero: round-off of a constraint the projections make constant (see the
    /// kernel's `reduced.rs`), which must not forbid a direction.
    fn prune(a: &mut [T; NX], c: &[T], rank_tol: T) {
        let a2 = a.iter().fold(T::zero(), |s, v| s + *v * *v);
        let c2 = c.iter().fold(T::zero(), |s, v| s + *v * *v);
        if a2 <= rank_tol * rank_tol * c2.larger(T::one()) {
            *a = [T::zero(); NX];
        }
    }
}

/// Ordinal of soft row `rr` among the stack's soft rows.
fn soft_ordinal<T: Real, const NX: usize, const NR: usize, const NH: usize, const NL: usize>(
    ts: &TaskStack<T, NX, NR, NH, NL>,
    rr: usize,
) -> usize {
    (0..rr)
        .filter(|&q| ts.row_kind(q) == Some(RowKind::SoftInequality))
        .count()
}

fn row_dot<T: Real>(a: &[T], x: &[T]) -> T {
    a.iter().zip(x).fold(T::zero(), |acc, (p, q)| acc + *p * *q)
}
