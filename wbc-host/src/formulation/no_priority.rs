//! The "no priority" baseline of the paper's Fig. 6: every task solved alone, the joint-space
//! results summed, the rest by the hard equalities (for the arm: torque by inverse dynamics),
//! then clamped to the hard bounds.
//!
//! With `x = x0 + E p` ([`JointSpace`]; `p = qdd`, `tau = M qdd + c` for the arm), task `i`
//! alone is the unconstrained least-squares QP
//!
//! ```text
//! p_i = argmin ||A_i (x0 + E p) - b_i||^2_W + eps ||p||^2     (damped least squares, eq. 5)
//! ```
//!
//! (its soft rows, if any, with one slack each and no other constraint). Then
//! `x = clamp(x0 + E sum_i p_i, lb, ub)`: the hard inequality rows are not enforced, and the
//! clamped variables break the hard equalities (the arm's `qdd` is not the plant's). It shows
//! what the multi-task formulations add; it is not a controller to use.

use nalgebra::SVector;
use wbc_kernel::qp::{InputError, InputErrorKind, QpProblem, QpSolver, Status};
use wbc_kernel::report::{WbcReport, WbcSettings};
use wbc_kernel::tasks::{RowKind, TaskStack};
use wbc_kernel::Real;

use super::ghc::soft_violation;
use super::joint_space::JointSpace;

/// Workspace of the baseline: stacks of `NX` variables, `NH` hard rows, `NL` tasks; QP
/// capacity `NQ` variables (`>= np + soft rows of a task`) and `MQ` rows (`>= soft rows of a
/// task`).
#[derive(Clone, Debug)]
pub struct NoPriority<
    T: Real,
    const NX: usize,
    const NH: usize,
    const NQ: usize,
    const MQ: usize,
    const NL: usize,
> {
    np: usize,
    space: JointSpace<T, NX, NH>,
    qp: QpProblem<T, NQ, MQ>,
    solvers: [QpSolver<T, NQ, MQ>; NL],
    p: SVector<T, NX>,
    x: SVector<T, NX>,
}

impl<
        T: Real,
        const NX: usize,
        const NH: usize,
        const NQ: usize,
        const MQ: usize,
        const NL: usize,
    > NoPriority<T, NX, NH, NQ, MQ, NL>
{
    /// A workspace whose tasks act on the first `np` variables (the joint accelerations).
    pub fn new(np: usize) -> Self {
        Self {
            np,
            space: JointSpace::new(),
            qp: QpProblem::empty(),
            solvers: [QpSolver::<T, NQ, MQ>::BLANK; NL],
            p: SVector::zeros(),
            x: SVector::zeros(),
        }
    }

    /// The result `x` of the last solve (length `nx`), after clamping.
    pub fn solution(&self) -> &[T] {
        &self.x.as_slice()[..self.space.nx().min(NX)]
    }

    /// The solution `[p; v]` of task `k`'s QP in the last solve.
    pub fn task_solution(&self, k: usize) -> &[T] {
        self.solvers.get(k).map(|s| s.solution()).unwrap_or(&[])
    }

    /// Solves every task alone and combines them; `on_qp(task, qp)` sees each task's QP
    /// before it is solved and `clock` is read around each solve
    /// ([`WbcReport::solve_ticks`]). The status is the first non-optimal task QP's
    /// (`Optimal` otherwise); a refused QP zeroes `x`, and so do settings out of range
    /// (`InvalidInput` naming the field, [`WbcSettings::validate`]).
    pub fn solve_clocked<const NR: usize>(
        &mut self,
        ts: &TaskStack<T, NX, NR, NH, NL>,
        s: &WbcSettings<T>,
        mut on_qp: impl FnMut(usize, &QpProblem<T, NQ, MQ>),
        mut clock: impl FnMut() -> u64,
    ) -> WbcReport<T, NL> {
        let r = ts.levels().min(NL);
        let mut rep = WbcReport::default();
        rep.clear(r);
        self.x.fill(T::zero());
        self.p.fill(T::zero());
        if let Err(e) = s.validate() {
            rep.status = Status::from(e);
            return rep;
        }
        let mut status = Status::Optimal;
        match self.space.build(ts, self.np, s) {
            Err(e) => {
                rep.status = Status::from(e);
                return rep;
            }
            Ok(false) => status = Status::Infeasible,
            Ok(true) => {}
        }
        let np = self.np.min(NX);
        for k in 0..r {
            let lev = match self.build(ts, s, k) {
                Ok(()) => {
                    on_qp(k, &self.qp);
                    let t0 = clock();
                    let info = self.solvers[k].solve(&self.qp, &s.qp);
                    rep.solve_ticks = rep.solve_ticks.wrapping_add(clock().wrapping_sub(t0));
                    rep.level[k].iterations = info.iterations;
                    rep.iterations += info.iterations;
                    rep.max_level_iterations = rep.max_level_iterations.max(info.iterations);
                    info.status
                }
                Err(e) => Status::from(e),
            };
            rep.level[k].status = lev;
            if lev.is_refused() || lev == Status::NumericalFailure {
                status = lev;
                break;
            }
            if lev != Status::Optimal && status == Status::Optimal {
                status = lev;
            }
            let z = self.solvers[k].solution();
            for j in 0..np {
                self.p[j] += z.get(j).copied().unwrap_or(T::zero());
            }
        }
        self.space.lift(&self.p.as_slice()[..np], &mut self.x);
        let nx = self.space.nx().min(NX);
        for j in 0..nx {
            if let Ok((lo, hi)) = ts.bounds(j) {
                self.x[j] = self.x[j].larger(lo).smaller(hi);
            }
        }
        if !(0..nx).all(|j| self.x[j].finite()) && !status.is_refused() {
            status = Status::NumericalFailure;
        }
        if status.is_refused() || status == Status::NumericalFailure {
            self.x.fill(T::zero());
        }
        rep.status = status;
        let xs = &self.x.as_slice()[..nx];
        for k in 0..r {
            rep.level[k].residual = ts.level_residual(k, xs);
            rep.level[k].slack_norm = soft_violation(ts, k, xs);
        }
        rep
    }

    /// Task `k` alone: `min ||g'p + g0 - b||^2_W + soft slacks + eps ||[p; v]||^2`.
    fn build<const NR: usize>(
        &mut self,
        ts: &TaskStack<T, NX, NR, NH, NL>,
        s: &WbcSettings<T>,
        k: usize,
    ) -> Result<(), InputError> {
        let np = self.np.min(NX);
        let soft = ts
            .level_rows(k)
            .filter(|&rr| ts.row_kind(rr) == Some(RowKind::SoftInequality))
            .count();
        let n = np + soft;
        if n > NQ || soft > MQ {
            return Err(InputError::new("tasks", n, InputErrorKind::Capacity));
        }
        self.qp.reset(n, soft)?;
        let mut g = [T::zero(); NX];
        let mut row = 0;
        for rr in ts.level_rows(k) {
            let (kind, w, lo, hi) = ts.task_row_info(rr)?;
            let g0 = self.space.map_row(ts.task_row(rr), &mut g);
            match kind {
                RowKind::Equality => {
                    let e0 = g0 - lo;
                    let h = self.qp.hessian_mut();
                    for p in 0..np {
                        for q in 0..np {
                            h[(p, q)] += w * g[p] * g[q];
                        }
                    }
                    let f = self.qp.linear_mut();
                    for p in 0..np {
                        f[p] += w * e0 * g[p];
                    }
                }
                RowKind::SoftInequality => {
                    for (p, &gp) in g.iter().enumerate().take(np) {
                        self.qp.set_a(row, p, gp)?;
                    }
                    self.qp.set_a(row, np + row, T::one())?;
                    self.qp.set_row_bounds(row, lo - g0, hi - g0)?;
                    self.qp.hessian_mut()[(np + row, np + row)] += w;
                    row += 1;
                }
            }
        }
        let h = self.qp.hessian_mut();
        for d in 0..n {
            h[(d, d)] += s.regularization;
        }
        Ok(())
    }
}
