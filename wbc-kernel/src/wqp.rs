//! Weighted QP (eq. 8): every task of every level in one QP, weighted.
//!
//! Over `z = [x; v]` (`v` one slack per soft row) the QP minimises
//!
//! ```text
//! sum_eq-rows w (a'x - b)^2 + sum_soft-rows w v^2 + eps ||z||^2
//! s.t.  lo <= c'x + v <= hi (soft rows),  hard rows,  lb <= x <= ub
//! ```
//!
//! with the equality slacks eliminated (the paper's remark after eq. 9), written as
//! `1/2 z'Hz + f'z` with `H = A'WA + eps I`, `f = -A'Wb` (the objective halved: same minimiser).
//! Levels only group tasks for the diagnostics; priority is expressed by the weights alone.

use nalgebra::SVector;

use crate::qp::{InputError, QpProblem, QpSolver, Status};
use crate::report::{WbcReport, WbcSettings};
use crate::tasks::{RowKind, TaskStack};
use crate::Real;

/// WQP workspace with QP capacity `NQ` variables (`>= nx + soft rows`) and `MQ` rows
/// (`>= soft rows + hard rows`).
#[derive(Clone, Debug)]
pub struct Wqp<T: Real, const NQ: usize, const MQ: usize> {
    qp: QpProblem<T, NQ, MQ>,
    solver: QpSolver<T, NQ, MQ>,
    x: SVector<T, NQ>,
    nx: usize,
}

impl<T: Real, const NQ: usize, const MQ: usize> Default for Wqp<T, NQ, MQ> {
    fn default() -> Self {
        Self::new()
    }
}

impl<T: Real, const NQ: usize, const MQ: usize> Wqp<T, NQ, MQ> {
    /// An empty workspace.
    pub fn new() -> Self {
        Self {
            qp: QpProblem::empty(),
            solver: QpSolver::new(),
            x: SVector::zeros(),
            nx: 0,
        }
    }

    /// Writes the WQP of `ts` into the internal QP (done by [`Wqp::solve`]; public so that the
    /// QP can be exported or inspected).
    pub fn build<const NX: usize, const NR: usize, const NH: usize, const NL: usize>(
        &mut self,
        ts: &TaskStack<T, NX, NR, NH, NL>,
        s: &WbcSettings<T>,
    ) -> Result<(), InputError> {
        let nx = ts.nx();
        let ns = ts.soft_rows();
        let nh = ts.hard_rows();
        self.qp.reset(nx + ns, ns + nh)?;
        let qp = &mut self.qp;
        let mut soft = 0;
        for r in 0..ts.task_rows() {
            let a = ts.task_row(r);
            let (kind, w, lo, hi) = ts.task_row_info(r);
            match kind {
                RowKind::Equality => {
                    let h = qp.hessian_mut();
                    for i in 0..nx {
                        let wa = w * a[i];
                        if wa == T::zero() {
                            continue;
                        }
                        for j in 0..=i {
                            h[(i, j)] += wa * a[j];
                        }
                    }
                    let f = qp.linear_mut();
                    for i in 0..nx {
                        f[i] -= w * lo * a[i];
                    }
                }
                RowKind::SoftInequality => {
                    let k = nx + soft;
                    qp.hessian_mut()[(k, k)] += w;
                    for j in 0..nx {
                        qp.set_a(soft, j, a[j])?;
                    }
                    qp.set_a(soft, k, T::one())?;
                    qp.set_row_bounds(soft, lo, hi)?;
                    soft += 1;
                }
            }
        }
        let h = qp.hessian_mut();
        for i in 0..nx + ns {
            h[(i, i)] += s.regularization;
            for j in 0..i {
                h[(j, i)] = h[(i, j)];
            }
        }
        for r in 0..nh {
            let c = ts.hard_row(r);
            let (lo, hi) = ts.hard_bounds(r);
            for j in 0..nx {
                qp.set_a(ns + r, j, c[j])?;
            }
            qp.set_row_bounds(ns + r, lo, hi)?;
        }
        for j in 0..nx {
            let (lo, hi) = ts.bounds(j);
            qp.set_var_bounds(j, lo, hi)?;
        }
        self.nx = nx;
        Ok(())
    }

    /// Builds and solves the WQP of `ts`; `warm` starts from the previous cycle's working set.
    ///
    /// The solution (see [`Wqp::solution`]) is the QP's `x` with the guarantees of its
    /// [`Status`]; after a refused build it is zero.
    pub fn solve<const NX: usize, const NR: usize, const NH: usize, const NL: usize>(
        &mut self,
        ts: &TaskStack<T, NX, NR, NH, NL>,
        s: &WbcSettings<T>,
        warm: bool,
    ) -> WbcReport<T, NL> {
        let mut rep = WbcReport {
            levels: ts.levels(),
            ..WbcReport::default()
        };
        if let Err(e) = self.build(ts, s) {
            self.x.fill(T::zero());
            self.nx = ts.nx().min(NQ);
            rep.status = Status::from(e);
            return rep;
        }
        let info = if warm {
            self.solver.solve_warm(&self.qp, &s.qp)
        } else {
            self.solver.solve(&self.qp, &s.qp)
        };
        let z = self.solver.solution();
        self.x.fill(T::zero());
        self.x.as_mut_slice()[..z.len()].copy_from_slice(z);
        rep.status = info.status;
        rep.iterations = info.iterations;
        rep.max_level_iterations = info.iterations;
        let nx = self.nx;
        let mut soft = 0;
        for k in 0..ts.levels() {
            let l = &mut rep.level[k];
            l.status = info.status;
            l.residual = ts.level_residual(k, &self.x.as_slice()[..nx]);
            let mut sl = T::zero();
            for r in ts.level_rows(k) {
                if ts.task_row_info(r).0 == RowKind::SoftInequality {
                    sl += self.x[nx + soft] * self.x[nx + soft];
                    soft += 1;
                }
            }
            l.slack_norm = sl.sqrt();
        }
        rep
    }

    /// The decision variables `x` of the last solve (length `nx`; slacks excluded).
    pub fn solution(&self) -> &[T] {
        &self.x.as_slice()[..self.nx]
    }

    /// The QP of the last build (for export and replay).
    pub fn qp(&self) -> &QpProblem<T, NQ, MQ> {
        &self.qp
    }
}
