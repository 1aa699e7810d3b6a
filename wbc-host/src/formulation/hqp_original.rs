//! Hierarchical QP in constraint form (eq. 10), the reference the nullspace form is checked
//! against.
//!
//! Level `k` solves over the full `x` (plus one slack per soft row of the level)
//!
//! ```text
//! min  ||A_k x - b_k||^2_W + ||v||^2_W + eps ||[x; v]||^2
//! s.t. hard rows and bounds                               (10c)
//!      A_j x = A_j x*_{k-1}         for every equality row of a higher level   (10d)
//!      lo - v*_j <= C_j x <= hi - v*_j   for every soft row of a higher level  (10e)
//!      lo <= C_k x + v <= hi         (the level's soft rows, 10b)
//! ```
//!
//! From the second level on, every inequality (hard rows, bounds, frozen soft rows) is widened
//! to contain `x*_{k-1}` (the spec's round-off guard); a level reported infeasible is retried
//! with those bounds relaxed by `WbcSettings::infeasible_relax` and otherwise keeps `x*_{k-1}`.
//! Each level's QP is solved by the kernel's QP solver (in `f64`, at a host capacity) or by
//! Clarabel.

use wbc_kernel::qp::{QpProblem, QpSolver, Status};
use wbc_kernel::report::WbcSettings;
use wbc_kernel::tasks::{RowKind, TaskStack};
use wbc_kernel::Real;

use crate::dense::DenseQp;

/// Variables capacity of the host HQP-original QPs.
pub const HQP_MAX_N: usize = 32;
/// Row capacity of the host HQP-original QPs.
pub const HQP_MAX_M: usize = 96;

/// Which QP solver runs each level.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Backend {
    /// The kernel's active-set solver, `f64`.
    Kernel,
    /// Clarabel (interior point), the independent reference.
    #[cfg(feature = "clarabel")]
    Clarabel,
}

/// Result of one level.
#[derive(Clone, Debug, PartialEq)]
pub struct LevelOutcome {
    /// Status of the level's QP.
    pub status: Status,
    /// Iterations of the level's QP.
    pub iterations: u32,
    /// `true` when the relaxed retry was needed or the level kept `x*_{k-1}`.
    pub fallback: bool,
    /// The solution `[x; v]` of the level's last QP (the one `on_qp` saw last).
    pub solution: Vec<f64>,
    /// Wall time inside the QP solver for this level (retry included).
    pub solve_time: std::time::Duration,
}

/// HQP-original solver state (heap-allocated kernel workspace).
pub struct HqpOriginal {
    backend: Backend,
    problem: Box<QpProblem<f64, HQP_MAX_N, HQP_MAX_M>>,
    solver: Box<QpSolver<f64, HQP_MAX_N, HQP_MAX_M>>,
}

impl HqpOriginal {
    /// A solver using `backend` for every level.
    pub fn new(backend: Backend) -> Self {
        Self {
            backend,
            problem: Box::new(QpProblem::empty()),
            solver: Box::new(QpSolver::new()),
        }
    }

    /// Solves the hierarchy of `ts`; `on_qp(level, qp)` sees every QP solved. Returns `x*`
    /// of the last level and one outcome per level.
    pub fn solve<const NX: usize, const NR: usize, const NH: usize, const NL: usize>(
        &mut self,
        ts: &TaskStack<f64, NX, NR, NH, NL>,
        s: &WbcSettings<f64>,
        mut on_qp: impl FnMut(usize, &DenseQp),
    ) -> (Vec<f64>, Vec<LevelOutcome>) {
        let nx = ts.nx();
        let mut xs = vec![0.0; nx];
        let mut vstar: Vec<f64> = Vec::new();
        let mut out = Vec::new();
        for k in 0..ts.levels() {
            let widen = k > 0;
            let qp = level_qp(ts, s, k, &xs, &vstar, widen, 0.0);
            on_qp(k, &qp);
            let t0 = std::time::Instant::now();
            let (mut status, mut z, mut it) = self.solve_qp(&qp, s);
            let mut solve_time = t0.elapsed();
            let mut fallback = false;
            if status == Status::Infeasible && k > 0 {
                fallback = true;
                let qp = level_qp(ts, s, k, &xs, &vstar, widen, s.infeasible_relax);
                on_qp(k, &qp);
                let t0 = std::time::Instant::now();
                (status, z, it) = self.solve_qp(&qp, s);
                solve_time += t0.elapsed();
            }
            let soft_rows: Vec<usize> = ts
                .level_rows(k)
                .filter(|&r| ts.row_kind(r) == Some(RowKind::SoftInequality))
                .collect();
            if status == Status::Optimal {
                xs.copy_from_slice(&z[..nx]);
                for j in 0..soft_rows.len() {
                    vstar.push(z[nx + j]);
                }
            } else {
                fallback = true;
                for &r in &soft_rows {
                    let Ok((_, _, lo, hi)) = ts.task_row_info(r) else {
                        continue;
                    };
                    let ax = dot(ts.task_row(r), &xs);
                    vstar.push(if ax < lo {
                        lo - ax
                    } else if ax > hi {
                        hi - ax
                    } else {
                        0.0
                    });
                }
            }
            out.push(LevelOutcome {
                status,
                iterations: it,
                fallback,
                solution: z,
                solve_time,
            });
        }
        (xs, out)
    }

    fn solve_qp(&mut self, qp: &DenseQp, s: &WbcSettings<f64>) -> (Status, Vec<f64>, u32) {
        match self.backend {
            Backend::Kernel => {
                if let Err(e) = qp.fill_kernel(&mut *self.problem) {
                    return (Status::from(e), vec![0.0; qp.n], 0);
                }
                let info = self.solver.solve(&self.problem, &s.qp);
                (
                    info.status,
                    self.solver.solution().to_vec(),
                    info.iterations,
                )
            }
            #[cfg(feature = "clarabel")]
            Backend::Clarabel => {
                let r = crate::clarabel_qp::solve(qp);
                let status = match r.status {
                    "optimal" => Status::Optimal,
                    "infeasible" => Status::Infeasible,
                    "iteration_limit" => Status::IterationLimit,
                    _ => Status::NumericalFailure,
                };
                (status, r.x.unwrap_or_else(|| vec![0.0; qp.n]), r.iterations)
            }
        }
    }
}

/// `a` in `f64` (exact for `f32` entries).
fn wide64<T: Real>(a: &[T]) -> Vec<f64> {
    a.iter().map(|v| v.to_f64()).collect()
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The weighted QP of eq. 8 in its original form, over `[x; v]` (`x = [qdd; tau]` for the
/// arm, one slack per soft row): every task row of `ts` weighted in the objective, the hard
/// rows (equalities included) and bounds as constraints, `eps ||[x; v]||^2` added. This is
/// the independent reference for the kernel's WQP, which solves the same problem in the
/// nullspace of the hard equalities. Any scalar: an `f32` stack's entries are widened to
/// `f64` exactly.
pub fn wqp_qp<T: Real, const NX: usize, const NR: usize, const NH: usize, const NL: usize>(
    ts: &TaskStack<T, NX, NR, NH, NL>,
    s: &WbcSettings<T>,
) -> DenseQp {
    let mut q = level_qp_rows(
        ts,
        s,
        0..ts.task_rows(),
        0,
        &vec![0.0; ts.nx()],
        &[],
        false,
        0.0,
    );
    q.name = Some("wqp (eq. 8)".into());
    q
}

/// The QP (10) of level `k` around `xs = x*_{k-1}`.
fn level_qp<const NX: usize, const NR: usize, const NH: usize, const NL: usize>(
    ts: &TaskStack<f64, NX, NR, NH, NL>,
    s: &WbcSettings<f64>,
    k: usize,
    xs: &[f64],
    vstar: &[f64],
    widen: bool,
    relax: f64,
) -> DenseQp {
    level_qp_rows(ts, s, ts.level_rows(k), k, xs, vstar, widen, relax)
}

/// The QP (10) with the task rows `objective` in the objective and the rows of levels
/// `0..k` fixed at `xs` (equalities) or with frozen slacks (soft rows).
#[allow(clippy::too_many_arguments)]
fn level_qp_rows<T: Real, const NX: usize, const NR: usize, const NH: usize, const NL: usize>(
    ts: &TaskStack<T, NX, NR, NH, NL>,
    s: &WbcSettings<T>,
    objective: std::ops::Range<usize>,
    k: usize,
    xs: &[f64],
    vstar: &[f64],
    widen: bool,
    relax: f64,
) -> DenseQp {
    let nx = ts.nx();
    let rows: Vec<usize> = objective.collect();
    let soft: Vec<usize> = rows
        .iter()
        .copied()
        .filter(|&r| ts.row_kind(r) == Some(RowKind::SoftInequality))
        .collect();
    let n = nx + soft.len();
    let mut q = DenseQp {
        name: Some(format!("hqp-original level {}", k + 1)),
        n,
        h: vec![0.0; n * n],
        f: vec![0.0; n],
        lb: vec![f64::NEG_INFINITY; n],
        ub: vec![f64::INFINITY; n],
        ..Default::default()
    };
    let push_row = |q: &mut DenseQp, a: &[f64], slack: Option<usize>, lo: f64, hi: f64| {
        let mut row = vec![0.0; n];
        row[..nx].copy_from_slice(a);
        if let Some(j) = slack {
            row[nx + j] = 1.0;
        }
        q.a.extend(row);
        q.bl.push(lo);
        q.bu.push(hi);
        q.m += 1;
    };
    // Interval widened to contain the current value `v` (from the second level on).
    let wide = |lo: f64, hi: f64, v: f64| -> (f64, f64) {
        if widen {
            (lo.min(v) - relax, hi.max(v) + relax)
        } else {
            (lo, hi)
        }
    };
    // Objective of the level.
    let mut si = 0;
    for &r in &rows {
        let a = &wide64(ts.task_row(r));
        let Ok((kind, w, lo, hi)) = ts.task_row_info(r) else {
            continue;
        };
        let (w, lo, hi) = (w.to_f64(), lo.to_f64(), hi.to_f64());
        match kind {
            RowKind::Equality => {
                for i in 0..nx {
                    for j in 0..nx {
                        q.h[i * n + j] += w * a[i] * a[j];
                    }
                    q.f[i] -= w * lo * a[i];
                }
            }
            RowKind::SoftInequality => {
                let c = nx + si;
                q.h[c * n + c] += w;
                push_row(&mut q, a, Some(si), lo, hi);
                si += 1;
            }
        }
    }
    for i in 0..n {
        q.h[i * n + i] += s.regularization.to_f64();
    }
    // Hard rows (10c).
    for r in 0..ts.hard_rows() {
        let c = &wide64(ts.hard_row(r));
        let Ok((lo, hi)) = ts.hard_bounds(r) else {
            continue;
        };
        let (lo, hi) = (lo.to_f64(), hi.to_f64());
        if lo == hi {
            push_row(&mut q, c, None, lo, hi);
        } else {
            let (l, h) = wide(lo, hi, dot(c, xs));
            push_row(&mut q, c, None, l, h);
        }
    }
    // Higher levels: equalities fixed at x*_{k-1} (10d), soft rows with frozen slack (10e).
    let mut ord = 0;
    for lk in 0..k {
        for r in ts.level_rows(lk) {
            let a = &wide64(ts.task_row(r));
            let Ok((kind, _, lo, hi)) = ts.task_row_info(r) else {
                continue;
            };
            let (lo, hi) = (lo.to_f64(), hi.to_f64());
            let v = dot(a, xs);
            match kind {
                RowKind::Equality => push_row(&mut q, a, None, v, v),
                RowKind::SoftInequality => {
                    let (l, h) = wide(lo - vstar[ord], hi - vstar[ord], v);
                    push_row(&mut q, a, None, l, h);
                    ord += 1;
                }
            }
        }
    }
    for j in 0..nx {
        let Ok((lo, hi)) = ts.bounds(j) else {
            continue;
        };
        let (lo, hi) = (lo.to_f64(), hi.to_f64());
        let (l, h) = if lo.is_finite() || hi.is_finite() {
            wide(lo, hi, xs[j])
        } else {
            (lo, hi)
        };
        q.lb[j] = l;
        q.ub[j] = h;
    }
    q
}
