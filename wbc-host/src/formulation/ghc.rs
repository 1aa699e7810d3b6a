//! Generalized hierarchical control (GHC, eqs. 18-20): one copy of the joint-space variables
//! per task, each projected by its generalized projector, in one QP.
//!
//! The stack's levels are GHC's tasks `i = 0..r` (a level may hold several rows). With the
//! hard equalities solved for the trailing variables, `x = x0 + E p` ([`JointSpace`]; for the
//! arm `p = qdd`, `tau = M qdd + c`), GHC solves over `z = [p_1; ..; p_r]`
//!
//! ```text
//! min  sum_i ||A_i (x0 + E p_i) - b_i||^2_W + sum_soft w_s v_s^2 + eps ||[z; v]||^2
//! s.t. p = sum_i P_i p_i                                         (18d)
//!      hard inequality rows and bounds on x0 + E p              (18c)
//!      lo <= C (x0 + E p) + v <= hi   for the soft rows          (18b)
//!      equality rows left on p by the elimination
//! ```
//!
//! Each task is fitted by its own copy (the objective reads `A_i p_i`, not `A_i p`); the
//! projectors decide how much of each copy reaches `p`. The projector of task `i`
//! (eq. 20): stack the equality rows of every task `j` with `Psi_ij > 0` in descending order
//! of `Psi_ij` (ties: lower index first), orthonormalise them by modified Gram-Schmidt (a row
//! whose residual is at most `rank_tol * max(1, |row|)` is dropped,
//! [`WbcSettings::rank_tol`]), and `P_i = I - B' Lambda B` with `Lambda` the `Psi_ij` of each
//! kept row's task. `Psi_ii = 1` deletes task `i`; `Psi_ij = 1` puts task `j` above `i`.
//!
//! Soft inequalities enter as in (18b): all in one weighted term, on the combined `x`, not
//! prioritised against each other; task `k`'s soft rows are weighted by its activation
//! `1 - Psi_kk` (dropped at 0). A copy whose projector is exactly zero (its rows and the
//! tasks above span the whole space with priority 1, e.g. a deleted task under a full
//! hierarchy) costs no QP variables.
//!
//! Nothing allocates: the workspace is created once at fixed capacities (`NQ` QP variables,
//! `MQ` QP rows) and a new `Psi` may be given every cycle.

use nalgebra::{SMatrix, SVector};
use wbc_kernel::qp::{InputError, InputErrorKind, QpProblem, QpSolver, Status};
use wbc_kernel::report::{WbcReport, WbcSettings};
use wbc_kernel::tasks::{RowKind, TaskStack};
use wbc_kernel::Real;

use super::joint_space::JointSpace;
use super::priority::{descending, GhcPriority};
use super::projector::RowBasis;

/// No QP copy for this task.
const NO_COPY: usize = usize::MAX;

/// GHC workspace: stacks of `NX` variables and `NH` hard rows, `NL` tasks, QP capacity `NQ`
/// variables (`>= np * tasks with a copy + weighted soft rows`) and `MQ` rows (`>= soft rows
/// + hard inequality rows + finite bounds + equality rows left on p`).
#[derive(Clone, Debug)]
pub struct Ghc<
    T: Real,
    const NX: usize,
    const NH: usize,
    const NQ: usize,
    const MQ: usize,
    const NL: usize,
> {
    np: usize,
    space: JointSpace<T, NX, NH>,
    proj: [SMatrix<T, NX, NX>; NL],
    /// QP offset of each task's copy, or `NO_COPY`.
    offset: [usize; NL],
    /// Rows kept in each projector, and how many of them with priority 1.
    kept: [usize; NL],
    strict: [usize; NL],
    basis: RowBasis<T, NX>,
    qp: QpProblem<T, NQ, MQ>,
    solver: QpSolver<T, NQ, MQ>,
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
    > Ghc<T, NX, NH, NQ, MQ, NL>
{
    /// A workspace whose tasks act on the first `np` variables (`np = 4`, the joint
    /// accelerations, for the arm); the hard equalities must determine the others.
    pub fn new(np: usize) -> Self {
        Self {
            np,
            space: JointSpace::new(),
            proj: [SMatrix::zeros(); NL],
            offset: [NO_COPY; NL],
            kept: [0; NL],
            strict: [0; NL],
            basis: RowBasis::new(np),
            qp: QpProblem::empty(),
            solver: QpSolver::new(),
            p: SVector::zeros(),
            x: SVector::zeros(),
        }
    }

    /// The solution `x` of the last solve (length `nx`).
    pub fn solution(&self) -> &[T] {
        &self.x.as_slice()[..self.space.nx().min(NX)]
    }

    /// The QP of the last solve.
    pub fn qp(&self) -> &QpProblem<T, NQ, MQ> {
        &self.qp
    }

    /// The QP solver's solution `[z; v]` of the last solve.
    pub fn qp_solution(&self) -> &[T] {
        self.solver.solution()
    }

    /// The generalized projector `P_i` of task `i` of the last solve (`np x np` leading block).
    pub fn projector(&self, i: usize) -> Option<&SMatrix<T, NX, NX>> {
        self.proj.get(i)
    }

    /// Whether task `i` had a QP copy in the last solve (a zero projector has none).
    pub fn has_copy(&self, i: usize) -> bool {
        self.offset.get(i).is_some_and(|o| *o != NO_COPY)
    }

    /// Solves GHC for the tasks of `ts` (its levels) with priorities `psi`; `warm` starts
    /// from the previous solve's working set.
    pub fn solve<const NR: usize>(
        &mut self,
        ts: &TaskStack<T, NX, NR, NH, NL>,
        psi: &GhcPriority<T, NL>,
        s: &WbcSettings<T>,
        warm: bool,
    ) -> WbcReport<T, NL> {
        self.solve_clocked(ts, psi, s, warm, |_, _| {}, || 0)
    }

    /// [`Ghc::solve`], calling `on_qp(0, qp)` with the QP just before it is solved and
    /// reading `clock` around the solve ([`WbcReport::solve_ticks`]).
    ///
    /// The status is the QP's; `Infeasible` also when the hard equalities are inconsistent;
    /// `InvalidInput` when a setting is out of range ([`WbcSettings::validate`] names it),
    /// when `psi` does not have one row and column per task (`"Psi"`), when
    /// the hard equalities do not determine the variables after `np` (`"hard"`,
    /// [`InputErrorKind::RankDeficient`]) or the stack holds bad data;
    /// `CapacityExceeded` when the QP does not fit `NQ x MQ`. Whenever the status zeroes
    /// the QP's output, `x` is zero too.
    pub fn solve_clocked<const NR: usize>(
        &mut self,
        ts: &TaskStack<T, NX, NR, NH, NL>,
        psi: &GhcPriority<T, NL>,
        s: &WbcSettings<T>,
        warm: bool,
        mut on_qp: impl FnMut(usize, &QpProblem<T, NQ, MQ>),
        mut clock: impl FnMut() -> u64,
    ) -> WbcReport<T, NL> {
        let mut rep = WbcReport::default();
        let r = ts.levels().min(NL);
        rep.clear(r);
        self.x.fill(T::zero());
        let status = match self.build(ts, psi, s) {
            Err(e) => Status::from(e),
            Ok(consistent) => {
                on_qp(0, &self.qp);
                let t0 = clock();
                let info = if warm {
                    self.solver.solve_warm(&self.qp, &s.qp)
                } else {
                    self.solver.solve(&self.qp, &s.qp)
                };
                rep.solve_ticks = clock().wrapping_sub(t0);
                rep.iterations = info.iterations;
                rep.max_level_iterations = info.iterations;
                self.combine();
                if consistent || info.status != Status::Optimal {
                    info.status
                } else {
                    Status::Infeasible
                }
            }
        };
        let zeroed = status.is_refused() || status == Status::NumericalFailure;
        let nx = self.space.nx().min(NX);
        let status = if !zeroed && !(0..nx).all(|j| self.x[j].finite()) {
            Status::NumericalFailure
        } else {
            status
        };
        if status.is_refused() || status == Status::NumericalFailure {
            self.x.fill(T::zero());
        }
        rep.status = status;
        let xs = &self.x.as_slice()[..nx];
        for k in 0..r {
            let l = &mut rep.level[k];
            l.status = status;
            l.residual = ts.level_residual(k, xs);
            l.rank = self.kept[k] as u8;
            l.nullspace_dim = (self.np.saturating_sub(self.strict[k])) as u8;
            l.slack_norm = soft_violation(ts, k, xs);
        }
        rep
    }

    /// `p = sum_i P_i p_i`, `x = x0 + E p` from the QP's solution.
    fn combine(&mut self) {
        let np = self.np.min(NX);
        let z = self.solver.solution();
        self.p.fill(T::zero());
        for (proj, &off) in self.proj.iter().zip(&self.offset) {
            if off == NO_COPY {
                continue;
            }
            for i in 0..np {
                let mut v = T::zero();
                for j in 0..np {
                    v += proj[(i, j)] * z.get(off + j).copied().unwrap_or(T::zero());
                }
                self.p[i] += v;
            }
        }
        self.space.lift(&self.p.as_slice()[..np], &mut self.x);
    }

    /// Projectors, copy layout and the QP. `Ok(false)`: inconsistent hard equalities.
    fn build<const NR: usize>(
        &mut self,
        ts: &TaskStack<T, NX, NR, NH, NL>,
        psi: &GhcPriority<T, NL>,
        s: &WbcSettings<T>,
    ) -> Result<bool, InputError> {
        s.validate()?;
        let r = ts.levels().min(NL);
        if psi.tasks() != r {
            return Err(InputError::new("Psi", psi.tasks(), InputErrorKind::Length));
        }
        let consistent = self.space.build(ts, self.np, s)?;
        let np = self.np.min(NX);
        let psi = psi.psi();
        let mut g = [T::zero(); NX];
        let mut order = [0usize; NL];
        let mut n = 0;
        for i in 0..r {
            self.basis.reset(np);
            let row = psi.row(i);
            let count = descending(row, |j| row[j] > T::zero(), &mut order);
            for &j in &order[..count] {
                for rr in ts.level_rows(j) {
                    if ts.row_kind(rr) != Some(RowKind::Equality) {
                        continue;
                    }
                    let a = ts.task_row(rr);
                    self.space.map_row(a, &mut g);
                    let scale = norm(a);
                    self.basis.push(&g, scale, row[j], s.rank_tol);
                }
            }
            self.basis.write_projector(&mut self.proj[i]);
            self.kept[i] = self.basis.count();
            self.strict[i] = self.basis.strict_count();
            let has_rows = ts
                .level_rows(i)
                .any(|rr| ts.row_kind(rr) == Some(RowKind::Equality));
            if has_rows && !self.basis.spans_all_strictly() {
                self.offset[i] = n;
                n += np;
            } else {
                self.offset[i] = NO_COPY;
            }
        }
        for i in r..NL {
            self.offset[i] = NO_COPY;
        }
        // Soft rows weighted by their task's activation 1 - Psi_kk.
        let activation = |k: usize| T::one() - psi.get(k, k);
        let weighted_soft = |rr: usize, k: usize| {
            ts.task_row_info(rr).is_ok_and(|(kind, w, _, _)| {
                kind == RowKind::SoftInequality && w * activation(k) > T::zero()
            })
        };
        let mut soft = 0;
        for k in 0..r {
            soft += ts.level_rows(k).filter(|&rr| weighted_soft(rr, k)).count();
        }
        let hard_ineq = (0..ts.hard_rows()).filter(|&h| !ts.hard_is_equality(h));
        let nx = ts.nx().min(NX);
        let finite_bounds = (0..nx).filter(|&j| {
            ts.bounds(j)
                .is_ok_and(|(lo, hi)| lo.finite() || hi.finite())
        });
        let peq = self.space.p_equalities().count();
        let m = peq + hard_ineq.clone().count() + finite_bounds.clone().count() + soft;
        // Nothing to choose (no copy, no soft row): one dummy variable that no row touches, so
        // that the solver still checks every constraint, now a zero row, at x = x0.
        let nz = (n + soft).max(1);
        if nz > NQ || m > MQ {
            return Err(InputError::new(
                "tasks",
                nz.max(m),
                InputErrorKind::Capacity,
            ));
        }
        self.qp.reset(nz, m)?;
        // Objective: each copy fits its own task rows.
        for i in 0..r {
            let off = self.offset[i];
            if off == NO_COPY {
                continue;
            }
            for rr in ts.level_rows(i) {
                let (kind, w, b, _) = ts.task_row_info(rr)?;
                if kind != RowKind::Equality {
                    continue;
                }
                let g0 = self.space.map_row(ts.task_row(rr), &mut g);
                let e0 = g0 - b;
                let h = self.qp.hessian_mut();
                for p in 0..np {
                    let wg = w * g[p];
                    for q in 0..np {
                        h[(off + p, off + q)] += wg * g[q];
                    }
                }
                let f = self.qp.linear_mut();
                for p in 0..np {
                    f[off + p] += w * e0 * g[p];
                }
            }
        }
        // Rows: g'p in [lo, hi] with p = sum_i P_i p_i.
        let mut row = 0;
        let peqs: [([T; NX], T); NH] = {
            let mut a = [([T::zero(); NX], T::zero()); NH];
            for (dst, (rw, rhs)) in a.iter_mut().zip(self.space.p_equalities()) {
                *dst = (*rw, rhs);
            }
            a
        };
        for (rw, rhs) in peqs.iter().take(peq) {
            self.projected_row(row, rw, r, s.rank_tol)?;
            self.qp.set_row_bounds(row, *rhs, *rhs)?;
            row += 1;
        }
        for h in hard_ineq {
            let (lo, hi) = ts.hard_bounds(h)?;
            let g0 = self.space.map_row(ts.hard_row(h), &mut g);
            self.projected_row(row, &g, r, s.rank_tol)?;
            self.qp.set_row_bounds(row, lo - g0, hi - g0)?;
            row += 1;
        }
        for j in finite_bounds {
            let (lo, hi) = ts.bounds(j)?;
            let g0 = self.space.variable_row(j, &mut g);
            self.projected_row(row, &g, r, s.rank_tol)?;
            self.qp.set_row_bounds(row, lo - g0, hi - g0)?;
            row += 1;
        }
        let mut col = n;
        for k in 0..r {
            for rr in ts.level_rows(k) {
                if !weighted_soft(rr, k) {
                    continue;
                }
                let (_, w, lo, hi) = ts.task_row_info(rr)?;
                let g0 = self.space.map_row(ts.task_row(rr), &mut g);
                self.projected_row(row, &g, r, s.rank_tol)?;
                self.qp.set_a(row, col, T::one())?;
                self.qp.set_row_bounds(row, lo - g0, hi - g0)?;
                self.qp.hessian_mut()[(col, col)] += w * activation(k);
                row += 1;
                col += 1;
            }
        }
        let h = self.qp.hessian_mut();
        for d in 0..nz {
            h[(d, d)] += s.regularization;
        }
        Ok(consistent)
    }

    /// QP row `row`: `g' sum_i P_i p_i`, i.e. `P_i' g` in the columns of copy `i`. A row whose
    /// projected normal is at most `rank_tol * max(1, |g|)` is set to zero (round-off of a
    /// constraint the projections make constant; see the kernel's `reduced.rs`).
    fn projected_row(
        &mut self,
        row: usize,
        g: &[T; NX],
        r: usize,
        rank_tol: T,
    ) -> Result<(), InputError> {
        let np = self.np.min(NX);
        let mut vals = [T::zero(); NQ];
        let mut a2 = T::zero();
        for i in 0..r {
            let off = self.offset[i];
            if off == NO_COPY {
                continue;
            }
            let proj = &self.proj[i];
            for j in 0..np {
                let mut v = T::zero();
                for (q, &gq) in g.iter().enumerate().take(np) {
                    v += gq * proj[(q, j)];
                }
                if let Some(d) = vals.get_mut(off + j) {
                    *d = v;
                }
                a2 += v * v;
            }
        }
        let g2 = g.iter().fold(T::zero(), |a, v| a + *v * *v);
        let keep = a2 > rank_tol * rank_tol * g2.larger(T::one());
        for (j, &v) in vals.iter().enumerate().take(self.qp.n()) {
            self.qp.set_a(row, j, if keep { v } else { T::zero() })?;
        }
        Ok(())
    }
}

/// Euclidean norm of a row.
pub(crate) fn norm<T: Real>(a: &[T]) -> T {
    a.iter().fold(T::zero(), |acc, v| acc + *v * *v).root()
}

/// Norm of the violations of level `k`'s soft rows at `x` (each row's distance to its
/// interval).
pub(crate) fn soft_violation<
    T: Real,
    const NX: usize,
    const NR: usize,
    const NH: usize,
    const NL: usize,
>(
    ts: &TaskStack<T, NX, NR, NH, NL>,
    k: usize,
    x: &[T],
) -> T {
    let mut acc = T::zero();
    for rr in ts.level_rows(k) {
        let Ok((kind, _, lo, hi)) = ts.task_row_info(rr) else {
            continue;
        };
        if kind != RowKind::SoftInequality {
            continue;
        }
        let v: T = ts
            .task_row(rr)
            .iter()
            .zip(x)
            .fold(T::zero(), |a, (c, xv)| a + *c * *xv);
        let d = if v < lo {
            lo - v
        } else if v > hi {
            v - hi
        } else {
            T::zero()
        };
        acc += d * d;
    }
    acc.root()
}
