//! The Clarabel interior-point backend, the independent cross-check of the kernel's QP solver.
//!
//! [`solve`] converts a [`DenseQp`] to Clarabel's conic form
//!
//! ```text
//! minimise 1/2 x'Px + q'x   subject to   G x + s = b,   s in K
//! ```
//!
//! with `P` the upper triangle of `H` (symmetrised as `(H[i][j] + H[j][i]) / 2`), `q = f`, and
//! the constraints stacked as:
//!
//! * **zero cone** (`G x = b`): every row with `bl[i] == bu[i]` and every variable with
//!   `lb[j] == ub[j]` (a fixed variable is an equality too: two opposite inequalities would
//!   leave the interior-point method no interior);
//! * **non-negative cone** (`G x <= b`): `a_i x <= bu[i]` and `-a_i x <= -bl[i]` for each finite
//!   side of every other row, and `x_j <= ub[j]`, `-x_j <= -lb[j]` for each finite side of every
//!   other variable. Infinite sides are skipped.
//!
//! Tolerances are tight (`tol_gap_abs`, `tol_gap_rel`, `tol_feas` = `1e-12`, `max_iter` 500)
//! because the tests compare `x` with the kernel's to `1e-6` relative. `1e-10` is not enough
//! for that: on strongly convex QPs with modulus `1e-2` Clarabel's stopping point at `1e-10`
//! was up to `2.8e-6` (relative) from the kernel's exact active-set answer, the kernel's
//! point having the lower objective and no worse feasibility; at `1e-12` the worst of the same
//! 1000 problems was `3.2e-8`. When the tight tolerances stall, [`solve`] retries at the
//! looser tolerances of [`RETRY_TOLS`] (`1e-10`, then Clarabel's defaults `1e-8`) and says so
//! in the message.
//!
//! # What a tolerance means for the distance to the optimum
//!
//! Clarabel (0.11, `info.rs`) stops with `Solved` at tolerance `t` ([`TIGHT_TOL`] or a later
//! entry of [`RETRY_TOLS`]) when, at its final iterate `(x, s, z)`, measured on the original
//! (unequilibrated) data in 2-norms:
//!
//! * **gap**: `|p - d| < t` or `|p - d| < t * max(1, min(|p|, |d|))`, `p` the primal objective
//!   and `d` the dual one;
//! * **primal residual**: `||G x + s - b|| < t * max(1, ||b|| + ||x|| + ||s||)`, with `s` in the
//!   cone (so every constraint of the QP holds up to that residual);
//! * **dual residual**: `||P x + G'z + q|| < t * max(1, ||q|| + ||x|| + ||z||)`.
//!
//! So `x` violates a constraint by at most `t` times a **global** scale (the norms of all of
//! `b`, `x` and the slacks together, not of that row), and its objective is within about the
//! gap, `t (1 + |obj|)`, of the optimum **plus** the residuals times the multipliers and the
//! point: roughly `||z|| * ||primal residual|| + ||x - x*|| * ||dual residual||`. Where the
//! multipliers are moderate that is `O(t (1 + |obj|))`. Where they are large, as with
//! near-dependent equality rows (multipliers of `1 / (distance between the rows)` and opposite
//! signs), the bound says little: a violation of `1e-7` far inside the primal test can buy a
//! change of the objective of order one, and Clarabel has been seen to report `Solved` with an
//! objective clearly worse, or (by violating) clearly better, than the kernel's exactly
//! feasible optimum. `x` itself is bounded only through curvature: with `H` strongly convex of
//! modulus `mu`, `||x - x*|| <= sqrt(2 e / mu)` for an objective error `e`, which is how
//! `1e-10` (`e` about `1e-10`, `mu = 1e-2`) allowed the `2.8e-6` above. `AlmostSolved` means
//! the same tests passed only at the reduced tolerances (`1e-7` in [`settings`]; Clarabel's
//! defaults `5e-5` for the gap and `1e-4` for feasibility at the last retry). This is why
//! `wbc qp solve --solver both` judges both answers on the file's data
//! ([`crate::cli::compare`]) instead of trusting either status.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::time::Instant;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus, SupportedConeT,
    ZeroConeT,
};

use crate::dense::DenseQp;

/// Outcome of one Clarabel solve, in the exchange format's terms.
#[derive(Clone, Debug, PartialEq)]
pub struct ClarabelResult {
    /// Exchange-format status: `"optimal"`, `"infeasible"`, `"iteration_limit"`,
    /// `"unsupported"`, or `"invalid_input"` when the [`DenseQp`] itself is malformed (vector
    /// lengths inconsistent with `n`/`m`, `n == 0`, a NaN anywhere, an infinite entry of `H`,
    /// `f` or `A`, or a lower bound above its upper bound).
    ///
    /// Mapping from Clarabel: `Solved` and `AlmostSolved` (reduced accuracy, see the message)
    /// → `"optimal"`; `PrimalInfeasible`, `DualInfeasible` and their `Almost` forms →
    /// `"infeasible"` (the message says which: dual infeasible means unbounded below);
    /// `MaxIterations`, `MaxTime` → `"iteration_limit"`; anything else (numerical error,
    /// insufficient progress, a setup error, a panic inside Clarabel) → `"unsupported"`.
    pub status: &'static str,
    /// Clarabel's primal iterate, for `"optimal"` and `"iteration_limit"` only (for an
    /// infeasible problem Clarabel's `x` is a certificate, not a point, so it is `None`).
    pub x: Option<Vec<f64>>,
    /// `1/2 x'Hx + f'x` at [`ClarabelResult::x`], computed from the original data.
    pub objective: Option<f64>,
    /// Interior-point iterations.
    pub iterations: u32,
    /// Wall time of Clarabel's setup (`DefaultSolver::new`) plus `solve`, in microseconds;
    /// the conversion to conic form is excluded.
    pub solve_time_us: f64,
    /// Human-readable detail: Clarabel's status name, and why for anything not plainly optimal.
    pub message: String,
}

impl ClarabelResult {
    fn refused(status: &'static str, message: String) -> Self {
        Self {
            status,
            x: None,
            objective: None,
            iterations: 0,
            solve_time_us: 0.0,
            message,
        }
    }
}

/// Checks what Clarabel needs and the exchange format promises: consistent lengths, `n >= 1`,
/// finite `H`, `f`, `A`, no NaN bound, no empty interval.
fn check(qp: &DenseQp) -> Result<(), String> {
    if qp.n == 0 {
        return Err("n: must be at least 1".into());
    }
    qp.check_lengths().map_err(|e| e.to_string())?;
    let finite = |name: &str, v: &[f64]| -> Result<(), String> {
        match v.iter().position(|x| !x.is_finite()) {
            Some(k) => Err(format!("{name}[{k}]: not a finite number")),
            None => Ok(()),
        }
    };
    finite("H", &qp.h)?;
    finite("f", &qp.f)?;
    finite("A", &qp.a)?;
    let interval = |lo: &str, hi: &str, l: &[f64], u: &[f64]| -> Result<(), String> {
        for (k, (&a, &b)) in l.iter().zip(u).enumerate() {
            if a.is_nan() || b.is_nan() {
                return Err(format!("{lo}[{k}] or {hi}[{k}]: NaN"));
            }
            if a > b || a == f64::INFINITY || b == f64::NEG_INFINITY {
                return Err(format!("{lo}[{k}] > {hi}[{k}]"));
            }
        }
        Ok(())
    };
    interval("bl", "bu", &qp.bl, &qp.bu)?;
    interval("lb", "ub", &qp.lb, &qp.ub)?;
    Ok(())
}

/// Clarabel's conic data for a checked [`DenseQp`].
struct Conic {
    p: CscMatrix<f64>,
    g: CscMatrix<f64>,
    b: Vec<f64>,
    cones: Vec<SupportedConeT<f64>>,
}

/// Builds a CSC matrix from dense rows (`rows.len() x n`, each row of length `n`).
fn csc_from_rows(rows: &[(Vec<(usize, f64)>, f64)], n: usize) -> CscMatrix<f64> {
    // Count entries per column, then place them: rows are visited in order, so row indices
    // within each column come out sorted, as CSC requires.
    let mut colptr = vec![0usize; n + 1];
    for (row, _) in rows {
        for &(j, _) in row {
            colptr[j + 1] += 1;
        }
    }
    for j in 0..n {
        colptr[j + 1] += colptr[j];
    }
    let nnz = colptr[n];
    let mut next = colptr.clone();
    let mut rowval = vec![0usize; nnz];
    let mut nzval = vec![0.0; nnz];
    for (i, (row, _)) in rows.iter().enumerate() {
        for &(j, v) in row {
            rowval[next[j]] = i;
            nzval[next[j]] = v;
            next[j] += 1;
        }
    }
    CscMatrix::new(rows.len(), n, colptr, rowval, nzval)
}

fn to_conic(qp: &DenseQp) -> Conic {
    let n = qp.n;
    // P: upper triangle of the symmetrised H, column by column.
    let mut colptr = Vec::with_capacity(n + 1);
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    colptr.push(0);
    for j in 0..n {
        for i in 0..=j {
            let v = 0.5 * (qp.h[i * n + j] + qp.h[j * n + i]);
            if v != 0.0 {
                rowval.push(i);
                nzval.push(v);
            }
        }
        colptr.push(rowval.len());
    }
    let p = CscMatrix::new(n, n, colptr, rowval, nzval);

    // Each constraint row as (sparse entries, rhs): equalities first, then inequalities.
    let mut eq: Vec<(Vec<(usize, f64)>, f64)> = Vec::new();
    let mut ineq: Vec<(Vec<(usize, f64)>, f64)> = Vec::new();
    for i in 0..qp.m {
        let row: Vec<(usize, f64)> = qp.a[i * n..(i + 1) * n]
            .iter()
            .enumerate()
            .filter(|(_, &v)| v != 0.0)
            .map(|(j, &v)| (j, v))
            .collect();
        let (lo, hi) = (qp.bl[i], qp.bu[i]);
        if lo == hi {
            eq.push((row, hi));
            continue;
        }
        if hi.is_finite() {
            ineq.push((row.clone(), hi));
        }
        if lo.is_finite() {
            ineq.push((row.iter().map(|&(j, v)| (j, -v)).collect(), -lo));
        }
    }
    for j in 0..n {
        let (lo, hi) = (qp.lb[j], qp.ub[j]);
        if lo == hi {
            eq.push((vec![(j, 1.0)], hi));
            continue;
        }
        if hi.is_finite() {
            ineq.push((vec![(j, 1.0)], hi));
        }
        if lo.is_finite() {
            ineq.push((vec![(j, -1.0)], -lo));
        }
    }
    let mut cones = Vec::new();
    if !eq.is_empty() {
        cones.push(ZeroConeT(eq.len()));
    }
    if !ineq.is_empty() {
        cones.push(NonnegativeConeT(ineq.len()));
    }
    let mut rows = eq;
    rows.extend(ineq);
    let b = rows.iter().map(|(_, rhs)| *rhs).collect();
    let g = csc_from_rows(&rows, n);
    Conic { p, g, b, cones }
}

/// Gap and feasibility tolerance of [`settings`].
pub const TIGHT_TOL: f64 = 1e-12;

/// The settings [`solve`] uses first: Clarabel's defaults with tight tolerances
/// ([`TIGHT_TOL`] on the absolute and relative gap and on feasibility), reduced-accuracy
/// tolerances of `1e-7` (reached only when the tight ones stall), `max_iter` 500, silent.
pub fn settings() -> DefaultSettings<f64> {
    DefaultSettings {
        tol_gap_abs: TIGHT_TOL,
        tol_gap_rel: TIGHT_TOL,
        tol_feas: TIGHT_TOL,
        tol_ktratio: 1e-10,
        reduced_tol_gap_abs: 1e-7,
        reduced_tol_gap_rel: 1e-7,
        reduced_tol_feas: 1e-7,
        max_iter: 500,
        verbose: false,
        ..DefaultSettings::default()
    }
}

/// Solves `qp` with Clarabel ([`solve_limited`] with `max_iter` 500). Never panics: malformed
/// input gives `"invalid_input"`, and a panic inside Clarabel is caught and reported as
/// `"unsupported"`.
pub fn solve(qp: &DenseQp) -> ClarabelResult {
    solve_limited(qp, 500)
}

/// Tolerances tried in turn by [`solve_limited`]: [`TIGHT_TOL`], then `1e-10`, then
/// Clarabel's own defaults (`1e-8`, with its default reduced tolerances).
pub const RETRY_TOLS: [f64; 3] = [TIGHT_TOL, 1e-10, 1e-8];

/// Solves `qp` at [`settings`] with `max_iter` replaced. When Clarabel stalls at those tight
/// tolerances (`InsufficientProgress`, which happens on QPs whose curvature is only a small
/// regularisation in some directions, like the arm's torque directions; or `AlmostSolved`,
/// only the reduced `1e-7` accuracy reached), the problem is solved again at the next, looser
/// tolerance of [`RETRY_TOLS`] (same `max_iter`), down to Clarabel's defaults. The first
/// `Solved` answer is returned, its message then saying what happened, e.g.
/// `Solved (after InsufficientProgress at 1e-12, solved at 1e-10)` (it starts with the
/// status of the attempt returned). When no attempt reaches `Solved`, the first
/// `AlmostSolved` answer is returned, or else the last attempt. Iterations and time add up
/// over all attempts.
pub fn solve_limited(qp: &DenseQp, max_iter: u32) -> ClarabelResult {
    let attempt = |k: usize, tol: f64| {
        let s = if k + 1 == RETRY_TOLS.len() {
            DefaultSettings {
                max_iter,
                verbose: false,
                ..DefaultSettings::default()
            }
        } else {
            DefaultSettings {
                max_iter,
                tol_gap_abs: tol,
                tol_gap_rel: tol,
                tol_feas: tol,
                ..settings()
            }
        };
        solve_with(qp, s)
    };
    let stalled = |r: &ClarabelResult| {
        (r.status == "unsupported" && r.message.starts_with("InsufficientProgress"))
            || r.message.starts_with("AlmostSolved")
    };
    let mut iterations = 0;
    let mut time = 0.0;
    let mut history: Vec<String> = Vec::new();
    let mut almost: Option<ClarabelResult> = None;
    let mut last = None;
    for (k, tol) in RETRY_TOLS.into_iter().enumerate() {
        let r = attempt(k, tol);
        iterations += r.iterations;
        time += r.solve_time_us;
        if !stalled(&r) {
            last = Some((r, tol));
            break;
        }
        let what = r.message.split(':').next().unwrap_or("").to_string();
        history.push(format!("{what} at {tol:e}"));
        if almost.is_none() && r.status == "optimal" {
            almost = Some(r.clone());
        }
        last = Some((r, tol));
    }
    let Some((last, tol)) = last else {
        return ClarabelResult::refused("unsupported", "no attempt made".into());
    };
    let mut out = if stalled(&last) {
        almost.unwrap_or(last)
    } else {
        last
    };
    out.iterations = iterations;
    out.solve_time_us = time;
    if !history.is_empty() && !stalled(&out) {
        out.message = format!(
            "{} (after {}, solved at {tol:e})",
            out.message,
            history.join(", ")
        );
    }
    out
}

/// [`solve`] with explicit Clarabel settings (e.g. a smaller `max_iter`).
pub fn solve_with(qp: &DenseQp, settings: DefaultSettings<f64>) -> ClarabelResult {
    if let Err(msg) = check(qp) {
        return ClarabelResult::refused("invalid_input", msg);
    }
    let conic = to_conic(qp);
    let (tol, reduced_gap, reduced_feas) = (
        settings.tol_gap_rel,
        settings.reduced_tol_gap_rel,
        settings.reduced_tol_feas,
    );
    let run = catch_unwind(AssertUnwindSafe(|| {
        let start = Instant::now();
        let mut solver =
            match DefaultSolver::new(&conic.p, &qp.f, &conic.g, &conic.b, &conic.cones, settings) {
                Ok(s) => s,
                Err(e) => return Err(format!("clarabel setup failed: {e}")),
            };
        solver.solve();
        let us = start.elapsed().as_secs_f64() * 1e6;
        let sol = &solver.solution;
        Ok((sol.status, sol.x.clone(), sol.iterations, us))
    }));
    let (status, x, iterations, us) = match run {
        Ok(Ok(r)) => r,
        Ok(Err(msg)) => return ClarabelResult::refused("unsupported", msg),
        Err(_) => return ClarabelResult::refused("unsupported", "clarabel panicked".into()),
    };
    let (name, keep_x, message) = match status {
        SolverStatus::Solved => ("optimal", true, "Solved".to_string()),
        SolverStatus::AlmostSolved => (
            "optimal",
            true,
            format!(
                "AlmostSolved: reduced accuracy (gap within {reduced_gap:e}, feasibility \
                 within {reduced_feas:e}, not {tol:e})"
            ),
        ),
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            ("infeasible", false, format!("{status:?}"))
        }
        SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => (
            "infeasible",
            false,
            format!("{status:?}: unbounded (dual infeasible)"),
        ),
        SolverStatus::MaxIterations | SolverStatus::MaxTime => {
            ("iteration_limit", true, format!("{status:?}"))
        }
        other => ("unsupported", false, format!("{other:?}")),
    };
    let x = if keep_x && x.len() == qp.n && x.iter().all(|v| v.is_finite()) {
        Some(x)
    } else {
        None
    };
    let objective = x.as_deref().map(|x| qp.objective(x));
    ClarabelResult {
        status: name,
        x,
        objective,
        iterations,
        solve_time_us: us,
        message,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const INF: f64 = f64::INFINITY;

    /// min 1/2 (x0^2 + x1^2) - x0 - x1  s.t.  x0 + x1 <= 1, 0 <= x <= 10  →  x = (0.5, 0.5).
    fn small() -> DenseQp {
        DenseQp {
            name: Some("small".into()),
            n: 2,
            h: vec![1.0, 0.0, 0.0, 1.0],
            f: vec![-1.0, -1.0],
            m: 1,
            a: vec![1.0, 1.0],
            bl: vec![-INF],
            bu: vec![1.0],
            lb: vec![0.0, 0.0],
            ub: vec![10.0, 10.0],
        }
    }

    #[test]
    fn solves_small_qp() {
        let r = solve(&small());
        assert_eq!(r.status, "optimal", "{}", r.message);
        let x = r.x.expect("x");
        assert!(
            (x[0] - 0.5).abs() < 1e-8 && (x[1] - 0.5).abs() < 1e-8,
            "{x:?}"
        );
        assert!((r.objective.expect("objective") + 0.75).abs() < 1e-8);
        assert!(r.iterations > 0);
        assert!(r.solve_time_us > 0.0);
    }

    #[test]
    fn equality_row_and_fixed_variable() {
        // min 1/2 |x|^2 s.t. x0 + x1 + x2 = 3, x2 = 2 (fixed)  →  x = (0.5, 0.5, 2).
        let qp = DenseQp {
            name: None,
            n: 3,
            h: vec![1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
            f: vec![0.0; 3],
            m: 1,
            a: vec![1.0, 1.0, 1.0],
            bl: vec![3.0],
            bu: vec![3.0],
            lb: vec![-INF, -INF, 2.0],
            ub: vec![INF, INF, 2.0],
        };
        let r = solve(&qp);
        assert_eq!(r.status, "optimal", "{}", r.message);
        let x = r.x.expect("x");
        for (got, want) in x.iter().zip([0.5, 0.5, 2.0]) {
            assert!((got - want).abs() < 1e-8, "{x:?}");
        }
    }

    #[test]
    fn unconstrained() {
        let qp = DenseQp {
            name: None,
            n: 1,
            h: vec![2.0],
            f: vec![-4.0],
            m: 0,
            a: vec![],
            bl: vec![],
            bu: vec![],
            lb: vec![-INF],
            ub: vec![INF],
        };
        let r = solve(&qp);
        assert_eq!(r.status, "optimal", "{}", r.message);
        assert!((r.x.expect("x")[0] - 2.0).abs() < 1e-8);
    }

    #[test]
    fn infeasible_rows() {
        let mut qp = small();
        qp.bl = vec![-INF];
        qp.bu = vec![-1.0]; // x0 + x1 <= -1 with x >= 0
        let r = solve(&qp);
        assert_eq!(r.status, "infeasible", "{}", r.message);
        assert!(r.x.is_none() && r.objective.is_none());
    }

    #[test]
    fn unbounded_is_infeasible_with_message() {
        // min -x with x >= 0 and H = 0: unbounded below.
        let qp = DenseQp {
            name: None,
            n: 1,
            h: vec![0.0],
            f: vec![-1.0],
            m: 0,
            a: vec![],
            bl: vec![],
            bu: vec![],
            lb: vec![0.0],
            ub: vec![INF],
        };
        let r = solve(&qp);
        assert_eq!(r.status, "infeasible", "{}", r.message);
        assert!(r.message.contains("unbounded"), "{}", r.message);
    }

    #[test]
    fn iteration_limit() {
        let mut s = settings();
        s.max_iter = 1;
        let r = solve_with(&small(), s);
        assert_eq!(r.status, "iteration_limit", "{}", r.message);
    }

    #[test]
    fn malformed_input_is_refused() {
        let mut qp = small();
        qp.f.pop();
        assert_eq!(solve(&qp).status, "invalid_input");
        let mut qp = small();
        qp.h[1] = f64::NAN;
        let r = solve(&qp);
        assert_eq!(r.status, "invalid_input");
        assert!(r.message.starts_with("H[1]"), "{}", r.message);
        let mut qp = small();
        qp.lb[1] = 11.0;
        let r = solve(&qp);
        assert_eq!(r.status, "invalid_input");
        assert_eq!(r.message, "lb[1] > ub[1]");
        assert_eq!(solve(&DenseQp::default()).status, "invalid_input");
    }
}
