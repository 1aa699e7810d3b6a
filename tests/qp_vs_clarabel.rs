//! The kernel QP solver against Clarabel (an independent interior-point solver) on random
//! feasible QPs from [`wbc_host::gen::random_qp`].
//!
//! # Clarabel's accuracy
//!
//! Clarabel stops when the duality gap is below `tol_gap_abs + tol_gap_rel |q|`. With the
//! host defaults (`1e-10`, `clarabel_qp::settings`) and objectives `|q|` of 100-300 here, that
//! is an objective error up to ~`3e-8`; for a strongly convex problem with modulus `mu` (the
//! smallest eigenvalue of `H`, at least `eps >= 1e-2` here) a feasible point with objective
//! error `g` is within `sqrt(2 g / mu)` of `x*`, i.e. up to `2e-3` in principle. In practice
//! the interior-point iterate is much closer, but on these problems it was still observed up
//! to `3e-6` from the (KKT-certified) kernel answer, which would break a `1e-6` comparison
//! for Clarabel's sake, not the kernel's. So `clarabel_qp::solve` runs at gap and
//! feasibility tolerance `1e-12`; then the worst observed difference is `3e-8`. When
//! Clarabel cannot reach `1e-12` (it reports `InsufficientProgress`, about 0.4% of these
//! problems), it retries at `1e-10`, which on those problems agrees to `5e-9`.
//!
//! # Tolerances
//!
//! * **x, f64 kernel vs Clarabel: `||x_k - x_c||_inf <= 1e-6 (1 + ||x_c||_inf)`.** The kernel's
//!   answer is exact up to rounding (an active-set method solves the final KKT system
//!   directly; `cond(H) <~ 1e4` here, so `~1e-12`), and the kernel's KKT residuals are
//!   checked as well (stationarity `1e-9`, primal `2e-9`, as in `qp_known_solution.rs`), so a
//!   difference in `x` is Clarabel's. With Clarabel at `1e-12` the observed worst difference
//!   is `3e-8`: `1e-6` leaves a margin of 30 for Clarabel's stopping point, while any wrong
//!   active set in the kernel moves `x` by orders of magnitude more. Problems that Clarabel
//!   solves only to `AlmostSolved` (reduced `1e-7` accuracy) are not compared on `x` and
//!   must be rare (< 1%).
//! * **objective: `|q_k - q_c| <= 1e-8 (1 + |q_c|)`.** The gap bound above, relative: at
//!   most `1e-10` relative even at the fallback tolerance; `1e-8` leaves a factor 100
//!   (observed worst `7e-11`).
//! * **x, f32 kernel vs Clarabel: `1e-3` relative**, on well-conditioned problems (tall `J`,
//!   `H = J'J + eps I` with `eps >= 0.1`, so `cond(H) <~ 40`): f32 rounding of the data and
//!   the solve gives ~`cond u n ~ 40 * 6e-8 * 60 ~ 1.4e-4` at worst (observed `3e-6`); the f32
//!   kernel's KKT residuals are held to `1e-4` as in `qp_known_solution.rs`.

mod common;

use common::*;
use wbc_host::clarabel_qp;
use wbc_host::dense::DenseQp;
use wbc_host::gen::{random_qp, RandomQpOptions};
use wbc_kernel::qp::Status;
use wbc_kernel::Real;

/// `x` tolerance of the f64 kernel against Clarabel (module docs).
const X_TOL_F64: f64 = 1e-6;
/// Objective tolerance against Clarabel (module docs).
const OBJ_TOL: f64 = 1e-8;
/// `x` tolerance of the f32 kernel against Clarabel (module docs).
const X_TOL_F32: f64 = 1e-3;

/// The size of case `i`: cycles through 2..=60.
fn size(i: u64) -> usize {
    2 + (i % 59) as usize
}

/// Case `i` of the f64 comparison: a mix of equality counts, inequality counts and Hessian
/// shapes (tall, square and wide `J`; ridge `eps` from `1e-2` to 1), all strictly convex.
fn case(i: u64) -> DenseQp {
    let n = size(i);
    let m_eq = match i % 4 {
        0 => 0,
        _ => (i as usize * 7) % (n / 2 + 1),
    };
    let m_ineq = (i as usize * 13) % (2 * n + 1);
    let o = RandomQpOptions {
        j_rows_per_n: [2.0, 1.0, 0.5][(i % 3) as usize],
        eps: [1e-2, 1e-1, 1.0][((i / 3) % 3) as usize],
        one_sided_prob: [0.3, 0.0, 1.0][((i / 9) % 3) as usize],
        bounded_var_prob: [0.7, 1.0, 0.0][((i / 27) % 3) as usize],
        ..RandomQpOptions::default()
    };
    random_qp(20_000 + i, n, m_eq, m_ineq, &o)
}

/// Compares the kernel in scalar `T` with Clarabel on `cases`; `x_tol` as documented.
/// Returns (compared, almost_solved) counts.
fn compare<T: Real>(
    cases: impl Iterator<Item = DenseQp>,
    x_tol: f64,
    check_obj: bool,
) -> (usize, usize) {
    let mut bad = Vec::new();
    let (mut compared, mut almost, mut worst_x, mut worst_obj) = (0, 0, 0.0f64, 0.0f64);
    for qp in cases {
        let name = qp.name.clone().unwrap_or_default();
        let c = clarabel_qp::solve(&qp);
        let k = solve::<T>(&qp);
        assert!(all_finite(&k.x), "{name}: non-finite kernel x");
        if c.status != "optimal" {
            bad.push(format!(
                "{name}: clarabel {} ({}) on a feasible problem",
                c.status, c.message
            ));
            continue;
        }
        if k.info.status != Status::Optimal {
            bad.push(format!(
                "{name}: kernel {:?} after {} iterations",
                k.info.status, k.info.iterations
            ));
            continue;
        }
        let kk = kkt(&qp, &k.x, &k.y_rows, &k.y_bounds);
        let (st, pr) = if T::SINGLE {
            (1e-4, 1e-4)
        } else {
            (1e-9, 2e-9)
        };
        if kk.stationarity > st || kk.primal > pr || kk.sign > 0.0 {
            bad.push(format!("{name}: kernel KKT {kk:?}"));
        }
        if c.message.starts_with("AlmostSolved") {
            almost += 1;
            continue;
        }
        let xc = c.x.expect("optimal has x");
        let e = rel_err(&k.x, &xc);
        worst_x = worst_x.max(e);
        if e > x_tol {
            bad.push(format!("{name}: x differs by {e:.2e} (rel)"));
        }
        if check_obj {
            let (qk, qc) = (qp.objective(&k.x), c.objective.expect("objective"));
            let eo = (qk - qc).abs() / (1.0 + qc.abs());
            worst_obj = worst_obj.max(eo);
            if eo > OBJ_TOL {
                bad.push(format!(
                    "{name}: objective {qk} vs clarabel {qc} ({eo:.2e} rel)"
                ));
            }
        }
        compared += 1;
    }
    eprintln!("{compared} compared, {almost} AlmostSolved, worst x {worst_x:.2e}, worst objective {worst_obj:.2e}");
    assert!(
        bad.is_empty(),
        "{} failures (worst x {worst_x:.2e}, objective {worst_obj:.2e}):\n{}",
        bad.len(),
        bad.iter().take(15).cloned().collect::<Vec<_>>().join("\n")
    );
    (compared, almost)
}

/// 1000 random strictly convex QPs, n = 2..=60, up to 2n inequality rows and n/2
/// equalities: the f64 kernel matches Clarabel in x and objective.
#[test]
fn f64_kernel_matches_clarabel_1000() {
    let (compared, almost) = compare::<f64>((0..1000).map(case), X_TOL_F64, true);
    assert_eq!(compared + almost, 1000);
    assert!(almost < 10, "{almost} AlmostSolved");
}

/// 300 well-conditioned problems (tall J, eps >= 0.1): the f32 kernel matches Clarabel to
/// 1e-3 relative.
#[test]
fn f32_kernel_matches_clarabel_well_conditioned() {
    let cases = (0..300u64).map(|i| {
        let n = size(i * 7);
        let o = RandomQpOptions {
            j_rows_per_n: 2.0,
            eps: [0.1, 1.0][(i % 2) as usize],
            ..RandomQpOptions::default()
        };
        random_qp(
            40_000 + i,
            n,
            (i as usize) % (n / 3 + 1),
            (i as usize * 5) % (2 * n + 1),
            &o,
        )
    });
    let (compared, almost) = compare::<f32>(cases, X_TOL_F32, false);
    assert_eq!(compared + almost, 300);
    assert!(almost < 3, "{almost} AlmostSolved");
}
