//! Helpers shared by the QP test files: loading a [`DenseQp`] into a boxed kernel problem,
//! solving it, and measuring the KKT conditions in `f64`.
//!
//! Each test binary uses a different subset of these helpers.
#![allow(dead_code)]

use wbc_host::dense::DenseQp;
use wbc_kernel::qp::{QpProblem, QpSolver, Settings, SolveInfo, Status};
use wbc_kernel::Real;

/// Capacity in variables used by every test (the generators go up to n = 60).
pub const N: usize = 64;
/// Capacity in general rows (the generators stay below 3n + 3 = 183).
pub const M: usize = 192;

/// The kernel problem at the test capacities, boxed (it is about 130 kB in f64).
pub type Problem<T> = QpProblem<T, N, M>;
/// The kernel solver at the test capacities, boxed.
pub type Solver<T> = QpSolver<T, N, M>;

/// A boxed empty problem of the test capacities.
pub fn empty<T: Real>() -> Box<Problem<T>> {
    Box::new(Problem::<T>::new(1, 0).expect("1 x 0 fits"))
}

/// A boxed fresh solver.
pub fn solver<T: Real>() -> Box<Solver<T>> {
    Box::new(Solver::<T>::new())
}

/// Converts `qp` into a boxed kernel problem (panics if it does not fit: a test bug).
pub fn load<T: Real>(qp: &DenseQp) -> Box<Problem<T>> {
    let mut p = empty::<T>();
    qp.fill_kernel(&mut *p)
        .expect("generated problem fits the kernel");
    p
}

/// The result of one kernel solve, converted to `f64`.
#[derive(Clone, Debug)]
pub struct Solved {
    /// The solve summary (objective and violation converted to f64).
    pub info: SolveInfo<f64>,
    /// `solution()`.
    pub x: Vec<f64>,
    /// `row_multipliers()`.
    pub y_rows: Vec<f64>,
    /// `bound_multipliers()`.
    pub y_bounds: Vec<f64>,
}

/// Reads a finished solve out of `s` as `f64`.
pub fn read<T: Real>(s: &Solver<T>, info: SolveInfo<T>) -> Solved {
    Solved {
        info: SolveInfo {
            status: info.status,
            iterations: info.iterations,
            prox_rounds: info.prox_rounds,
            objective: info.objective.to_f64(),
            max_violation: info.max_violation.to_f64(),
            active: info.active,
        },
        x: s.solution().iter().map(|v| v.to_f64()).collect(),
        y_rows: s.row_multipliers().iter().map(|v| v.to_f64()).collect(),
        y_bounds: s.bound_multipliers().iter().map(|v| v.to_f64()).collect(),
    }
}

/// Cold-solves `qp` in scalar `T` with `settings`.
pub fn solve_with<T: Real>(qp: &DenseQp, settings: &Settings<T>) -> Solved {
    let p = load::<T>(qp);
    let mut s = solver::<T>();
    let info = s.solve(&p, settings);
    read(&s, info)
}

/// Cold-solves `qp` in scalar `T` with default settings.
pub fn solve<T: Real>(qp: &DenseQp) -> Solved {
    solve_with::<T>(qp, &Settings::default())
}

/// `max_i |v_i|` (0 for an empty slice).
pub fn inf_norm(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |a, x| a.max(x.abs()))
}

/// `||x - x*||_inf / (1 + ||x*||_inf)`, the relative error every accuracy test uses.
pub fn rel_err(x: &[f64], xs: &[f64]) -> f64 {
    assert_eq!(x.len(), xs.len());
    let d = x
        .iter()
        .zip(xs)
        .fold(0.0f64, |a, (p, q)| a.max((p - q).abs()));
    d / (1.0 + inf_norm(xs))
}

/// `true` when every entry is finite.
pub fn all_finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// The four KKT measures of a primal-dual pair, each scaled to be dimensionless:
///
/// * `stationarity = ||H x + f + A'y_r + y_b||_inf / (1 + max(||Hx||, ||f||, ||A'y_r||, ||y_b||))`
/// * `primal = max over constraints of violation / (||a|| + |b|)` (`||a|| = 1` for a bound)
/// * `sign`: the largest `|y| / (1 + ||y||_inf)` of a multiplier pointing at an infinite side
///   (positive with `bu = +inf` / `ub = +inf`, negative with `bl` / `lb = -inf`)
/// * `complementarity = max of |y| / (1 + ||y||_inf) * slack / (||a|| + |b|)` over the side the
///   multiplier's sign points at (infinite when that side is infinite and `y != 0`).
#[derive(Clone, Copy, Debug, Default)]
pub struct Kkt {
    /// Scaled stationarity residual.
    pub stationarity: f64,
    /// Scaled primal infeasibility.
    pub primal: f64,
    /// Scaled wrong-sign multiplier.
    pub sign: f64,
    /// Scaled complementarity product.
    pub complementarity: f64,
}

/// Evaluates [`Kkt`] for `(x, y_rows, y_bounds)` on the `f64` data of `qp`.
pub fn kkt(qp: &DenseQp, x: &[f64], y_rows: &[f64], y_bounds: &[f64]) -> Kkt {
    let (n, m) = (qp.n, qp.m);
    assert_eq!(x.len(), n);
    assert_eq!(y_rows.len(), m);
    assert_eq!(y_bounds.len(), n);
    let hx: Vec<f64> = (0..n)
        .map(|i| (0..n).map(|j| qp.h[i * n + j] * x[j]).sum())
        .collect();
    let aty: Vec<f64> = (0..n)
        .map(|j| (0..m).map(|i| qp.a[i * n + j] * y_rows[i]).sum())
        .collect();
    let ax: Vec<f64> = (0..m)
        .map(|i| (0..n).map(|j| qp.a[i * n + j] * x[j]).sum())
        .collect();
    let scale = 1.0
        + inf_norm(&hx)
            .max(inf_norm(&qp.f))
            .max(inf_norm(&aty))
            .max(inf_norm(y_bounds));
    let mut k = Kkt::default();
    for j in 0..n {
        let r = hx[j] + qp.f[j] + aty[j] + y_bounds[j];
        k.stationarity = k.stationarity.max(r.abs() / scale);
    }
    let ymax = 1.0 + inf_norm(y_rows).max(inf_norm(y_bounds));
    // One constraint: value v, bounds lo..hi, normal norm na, multiplier y.
    let mut one = |v: f64, lo: f64, hi: f64, na: f64, y: f64| {
        if lo.is_finite() {
            k.primal = k.primal.max((lo - v) / (na + lo.abs()));
        }
        if hi.is_finite() {
            k.primal = k.primal.max((v - hi) / (na + hi.abs()));
        }
        let side = if y > 0.0 { hi } else { lo };
        if y != 0.0 {
            if side.is_finite() {
                let slack = (side - v).abs() / (na + side.abs());
                k.complementarity = k.complementarity.max(y.abs() / ymax * slack);
            } else {
                k.sign = k.sign.max(y.abs() / ymax);
                k.complementarity = f64::INFINITY;
            }
        }
    };
    for j in 0..n {
        one(x[j], qp.lb[j], qp.ub[j], 1.0, y_bounds[j]);
    }
    for i in 0..m {
        let na = (0..n).map(|j| qp.a[i * n + j].powi(2)).sum::<f64>().sqrt();
        one(ax[i], qp.bl[i], qp.bu[i], na, y_rows[i]);
    }
    k
}

/// The statuses [`Status`] documents as possible outcomes of a solve.
pub fn documented(s: &Status) -> bool {
    matches!(
        s,
        Status::Optimal
            | Status::IterationLimit
            | Status::Infeasible
            | Status::Unbounded
            | Status::InvalidInput(_)
            | Status::CapacityExceeded(_)
            | Status::NumericalFailure
            | Status::Inaccurate
    )
}
