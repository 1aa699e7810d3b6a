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
//! nullspace is empty the remaining levels are skipped.

use nalgebra::SVector;

use crate::nullspace::NullspaceBasis;
use crate::qp::{InputError, InputErrorKind, QpProblem, QpSolver, Status};
use crate::report::{WbcReport, WbcSettings};
use crate::tasks::{dot, RowKind, TaskStack};
use crate::Real;

/// HQP-nullspace workspace: `NX` decision variables, QP capacity `NQ` (`>= nx + soft rows of
/// any level`) and `MQ` rows (`>= soft rows + hard inequality rows + finite bounds`), one warm
/// startable QP solver per level for `NL` levels.
#[derive(Clone, Debug)]
pub struct HqpNullspace<T: Real, const NX: usize, const NQ: usize, const MQ: usize, const NL: usize>
{
    basis: NullspaceBasis<T, NX>,
    x: SVector<T, NX>,
    vstar: SVector<T, MQ>,
    ahat: SVector<T, NX>,
    qp: QpProblem<T, NQ, MQ>,
    solvers: [QpSolver<T, NQ, MQ>; NL],
    nx: usize,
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
    /// An empty workspace.
    pub fn new() -> Self {
        Self {
            basis: NullspaceBasis::identity(0),
            x: SVector::zeros(),
            vstar: SVector::zeros(),
            ahat: SVector::zeros(),
            qp: QpProblem::empty(),
            solvers: core::array::from_fn(|_| QpSolver::new()),
            nx: 0,
        }
    }

    /// The solution `x*` of the last solve (length `nx`).
    pub fn solution(&self) -> &[T] {
        &self.x.as_slice()[..self.nx]
    }

    /// The QP of the level solved last (after [`HqpNullspace::solve_with`], the QP of every
    /// level is passed to its callback).
    pub fn qp(&self) -> &QpProblem<T, NQ, MQ> {
        &self.qp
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
    /// solved (for export and replay of the exact QPs).
    pub fn solve_with<const NR: usize, const NH: usize>(
        &mut self,
        ts: &TaskStack<T, NX, NR, NH, NL>,
        s: &WbcSettings<T>,
        warm: bool,
        mut on_qp: impl FnMut(usize, &QpProblem<T, NQ, MQ>),
    ) -> WbcReport<T, NL> {
        let nx = ts.nx();
        let mut rep = WbcReport::<T, NL> {
            levels: ts.levels(),
            ..WbcReport::default()
        };
        self.nx = nx;
        self.x.fill(T::zero());
        self.basis.reset(nx);

        // Level 0: minimum-norm solution of the hard equalities and their nullspace.
        for r in 0..ts.hard_rows() {
            let (lo, hi) = ts.hard_bounds(r);
            if lo == hi {
                let c = ts.hard_row(r);
                let e = lo - dot(c, &self.x.as_slice()[..nx]);
                self.basis.eliminate(c, s.rank_tol, Some((e, &mut self.x)));
            }
        }

        let mut status = Status::Optimal;
        let mut soft_before = 0usize;
        for k in 0..ts.levels() {
            let rows = ts.level_rows(k);
            let soft_here = rows
                .clone()
                .filter(|&r| ts.task_row_info(r).0 == RowKind::SoftInequality)
                .count();
            let r_dim = self.basis.dim();
            if r_dim == 0 {
                // No freedom left: the level cannot change x*.
                rep.level[k].nullspace_dim = 0;
                for (j, r) in rows
                    .filter(|&r| ts.task_row_info(r).0 == RowKind::SoftInequality)
                    .enumerate()
                {
                    self.vstar[soft_before + j] = soft_distance(ts, r, &self.x.as_slice()[..nx]);
                }
                soft_before += soft_here;
                continue;
            }
            let clamp = k > 0;
            let mut lev_status = match self.build_level(ts, s, k, soft_before, clamp, T::zero()) {
                Ok(()) => {
                    on_qp(k, &self.qp);
                    self.solve_level(k, s, warm)
                }
                Err(e) => Status::from(e),
            };
            let mut fallback = false;
            if lev_status == Status::Infeasible && k > 0 {
                fallback = true;
                if self
                    .build_level(ts, s, k, soft_before, clamp, s.infeasible_relax)
                    .is_ok()
                {
                    on_qp(k, &self.qp);
                    lev_status = self.solve_level(k, s, warm);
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
                let z = self.solvers[k].solution();
                self.basis.add_image(&z[..r_dim], &mut self.x);
                let mut sl = T::zero();
                for j in 0..soft_here {
                    let v = z[r_dim + j];
                    self.vstar[soft_before + j] = v;
                    sl += v * v;
                }
                l.slack_norm = sl.sqrt();
            } else {
                fallback = true;
                for (j, r) in rows
                    .clone()
                    .filter(|&r| ts.task_row_info(r).0 == RowKind::SoftInequality)
                    .enumerate()
                {
                    let v = soft_distance(ts, r, &self.x.as_slice()[..nx]);
                    self.vstar[soft_before + j] = v;
                    l.slack_norm += v * v;
                }
                l.slack_norm = l.slack_norm.sqrt();
            }
            l.status = lev_status;
            l.fallback = fallback;
            if lev_status != Status::Optimal && status == Status::Optimal {
                status = lev_status;
            }
            soft_before += soft_here;
            // N <- N null(A_k N) over the level's equality rows.
            let mut rank = 0u8;
            for r in rows {
                if ts.task_row_info(r).0 == RowKind::Equality
                    && self.basis.eliminate(ts.task_row(r), s.rank_tol, None)
                {
                    rank += 1;
                }
            }
            l.rank = rank;
            l.nullspace_dim = self.basis.dim() as u8;
        }
        for k in 0..ts.levels() {
            rep.level[k].residual = ts.level_residual(k, &self.x.as_slice()[..nx]);
        }
        if !(0..nx).all(|i| self.x[i].finite()) {
            self.x.fill(T::zero());
            status = Status::NumericalFailure;
        }
        rep.status = status;
        rep
    }

    fn solve_level(&mut self, k: usize, s: &WbcSettings<T>, warm: bool) -> Status {
        let solver = &mut self.solvers[k];
        let info = if warm {
            solver.solve_warm(&self.qp, &s.qp)
        } else {
            solver.solve(&self.qp, &s.qp)
        };
        info.status
    }

    /// Writes the QP (16) of level `k` into `self.qp`.
    fn build_level<const NR: usize, const NH: usize>(
        &mut self,
        ts: &TaskStack<T, NX, NR, NH, NL>,
        s: &WbcSettings<T>,
        k: usize,
        soft_before: usize,
        clamp: bool,
        relax: T,
    ) -> Result<(), InputError> {
        let nx = ts.nx();
        let r = self.basis.dim();
        let rows = ts.level_rows(k);
        let soft_here = rows
            .clone()
            .filter(|&i| ts.task_row_info(i).0 == RowKind::SoftInequality)
            .count();
        let hard_ineq = (0..ts.hard_rows()).filter(|&i| {
            let (lo, hi) = ts.hard_bounds(i);
            lo != hi
        });
        let finite_bounds = (0..nx).filter(|&j| {
            let (lo, hi) = ts.bounds(j);
            lo.finite() || hi.finite()
        });
        let m = soft_here + soft_before + hard_ineq.clone().count() + finite_bounds.clone().count();
        if r + soft_here > NQ || m > MQ {
            return Err(InputError::new("levels", k, InputErrorKind::Capacity));
        }
        self.qp.reset(r + soft_here, m)?;
        let xs = self.x;
        let xsl = &xs.as_slice()[..nx];
        // Interval of a row whose current value is `v`, shifted to the step `N u`.
        let interval = |lo: T, hi: T, v: T| -> (T, T) {
            let (mut l, mut h) = (lo - v - relax, hi - v + relax);
            if clamp {
                l = l.min(T::zero());
                h = h.max(T::zero());
            }
            (l, h)
        };
        let mut row = 0;
        let mut soft = 0;
        for i in rows {
            let a = ts.task_row(i);
            let (kind, w, lo, hi) = ts.task_row_info(i);
            self.basis.project(a, &mut self.ahat);
            let ax = dot(a, xsl);
            match kind {
                RowKind::Equality => {
                    let e = ax - lo;
                    let h = self.qp.hessian_mut();
                    for p in 0..r {
                        let wa = w * self.ahat[p];
                        for q in 0..=p {
                            h[(p, q)] += wa * self.ahat[q];
                        }
                    }
                    let f = self.qp.linear_mut();
                    for p in 0..r {
                        f[p] += w * e * self.ahat[p];
                    }
                }
                RowKind::SoftInequality => {
                    let col = r + soft;
                    self.qp.hessian_mut()[(col, col)] += w;
                    for p in 0..r {
                        self.qp.set_a(row, p, self.ahat[p])?;
                    }
                    self.qp.set_a(row, col, T::one())?;
                    // The level's own soft rows are not clamped: their slack absorbs violation.
                    self.qp
                        .set_row_bounds(row, lo - ax - relax, hi - ax + relax)?;
                    row += 1;
                    soft += 1;
                }
            }
        }
        // Soft rows of higher levels, with their slacks frozen (16d).
        let mut ordinal = 0;
        for lk in 0..k {
            for i in ts.level_rows(lk) {
                let (kind, _, lo, hi) = ts.task_row_info(i);
                if kind != RowKind::SoftInequality {
                    continue;
                }
                let a = ts.task_row(i);
                self.basis.project(a, &mut self.ahat);
                let v = self.vstar[ordinal];
                let (l, h) = interval(lo - v, hi - v, dot(a, xsl));
                for p in 0..r {
                    self.qp.set_a(row, p, self.ahat[p])?;
                }
                self.qp.set_row_bounds(row, l, h)?;
                row += 1;
                ordinal += 1;
            }
        }
        for i in hard_ineq {
            let c = ts.hard_row(i);
            let (lo, hi) = ts.hard_bounds(i);
            self.basis.project(c, &mut self.ahat);
            let (l, h) = interval(lo, hi, dot(c, xsl));
            for p in 0..r {
                self.qp.set_a(row, p, self.ahat[p])?;
            }
            self.qp.set_row_bounds(row, l, h)?;
            row += 1;
        }
        for j in finite_bounds {
            let (lo, hi) = ts.bounds(j);
            let (l, h) = interval(lo, hi, xs[j]);
            for p in 0..r {
                self.qp.set_a(row, p, self.basis.get(j, p))?;
            }
            self.qp.set_row_bounds(row, l, h)?;
            row += 1;
        }
        let h = self.qp.hessian_mut();
        for p in 0..r + soft_here {
            h[(p, p)] += s.regularization;
            for q in 0..p {
                h[(q, p)] = h[(p, q)];
            }
        }
        Ok(())
    }
}

/// Distance of a soft row's value to its interval (the slack it needs at `x`).
fn soft_distance<T: Real, const NX: usize, const NR: usize, const NH: usize, const NL: usize>(
    ts: &TaskStack<T, NX, NR, NH, NL>,
    r: usize,
    x: &[T],
) -> T {
    let (_, _, lo, hi) = ts.task_row_info(r);
    let ax = dot(ts.task_row(r), x);
    if ax < lo {
        lo - ax
    } else if ax > hi {
        hi - ax
    } else {
        T::zero()
    }
}
