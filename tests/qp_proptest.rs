//! Property tests: arbitrary data into the kernel QP solver, f64 and f32.
//!
//! Whatever goes in (NaN, infinities, huge `1e300` and `1e50`, tiny `1e-300`, asymmetric or
//! indefinite or rank-deficient `H`, contradictory rows, empty intervals, random sizes within
//! the capacity), a solve must not panic, must return a documented status, and must return
//! finite `x`, multipliers, objective and violation (zeroed `x` when refused); an `Optimal`
//! answer must satisfy every constraint within the solver's own tolerance (see
//! [`violation_ok`]).
//!
//! That last property currently holds only for well-scaled positive definite problems
//! (`well_scaled_optimal_is_feasible`); over arbitrary or semidefinite data it fails because
//! of the solver bugs reproduced in `qp_regressions.rs`, so those two properties
//! (`optimal_is_feasible_arbitrary`, `valid_convex_optimal_is_feasible`) guard the fixes
//! of the bugs in `qp_regressions.rs`.
//!
//! The capacities are small (`N = 8`, `M = 10`) so that many cases run quickly.
//!
//! The cases come from a fixed seed ([`config`]), so every run, CI's included, tests the same
//! 400 problems per property and a failure reproduces. To search further, set proptest's own
//! variables: `PROPTEST_RNG_SEED=<u64> PROPTEST_CASES=200000 cargo test --release --test
//! qp_proptest`; a failure it finds is saved in `qp_proptest.proptest-regressions` and then
//! replayed by every run before the seeded cases (bugs 7 and 8 of `qp_regressions.rs` were found
//! that way, in CI, before the seed was fixed).

mod common;

use common::documented;
use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use wbc_kernel::qp::{QpProblem, QpSolver, Settings, Status};
use wbc_kernel::Real;

const N: usize = 8;
const M: usize = 10;

/// One raw problem: sizes, a Hessian recipe and the leading data (before conversion to `T`).
#[derive(Clone, Debug)]
struct Raw {
    n: usize,
    m: usize,
    /// 0: arbitrary entries (asymmetric in general); 1: symmetrised arbitrary entries (often
    /// indefinite); 2: `L L'` with `L` of `rank` columns (positive semidefinite, rank
    /// deficient when `rank < n`); 3: zero (an LP); 4: `0.1 L L' + I` with a full `L`
    /// (positive definite, well conditioned for tame data).
    h_mode: u8,
    rank: usize,
    h: Vec<f64>,
    f: Vec<f64>,
    a: Vec<f64>,
    /// `(lo, hi)` per row, then per variable; not necessarily ordered.
    rows: Vec<(f64, f64)>,
    vars: Vec<(f64, f64)>,
}

/// A value that is usually ordinary and sometimes extreme or non-finite.
fn wild() -> impl Strategy<Value = f64> {
    prop_oneof![
        12 => -10.0..10.0f64,
        3 => Just(0.0),
        2 => prop_oneof![Just(1e300), Just(-1e300)],
        2 => prop_oneof![Just(1e50), Just(-1e50), Just(1e15), Just(-1e15)],
        2 => prop_oneof![Just(1e-300), Just(-1e-300), Just(1e-20)],
        1 => Just(f64::NAN),
        1 => prop_oneof![Just(f64::INFINITY), Just(f64::NEG_INFINITY)],
    ]
}

/// A bound side: usually finite and moderate, sometimes infinite, sometimes wild.
fn side() -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => -5.0..5.0f64,
        4 => prop_oneof![Just(f64::INFINITY), Just(f64::NEG_INFINITY)],
        1 => wild(),
    ]
}

/// Only ordinary finite values (for the valid-input property).
fn tame() -> impl Strategy<Value = f64> {
    prop_oneof![8 => -3.0..3.0f64, 1 => Just(0.0)]
}

fn raw(
    value: fn() -> BoxedStrategy<f64>,
    bound: fn() -> BoxedStrategy<f64>,
) -> impl Strategy<Value = Raw> {
    (
        1..=N,
        0..=M,
        0..4u8,
        0..=N,
        prop::collection::vec(value(), N * N),
        prop::collection::vec(value(), N),
        prop::collection::vec(value(), M * N),
        prop::collection::vec((bound(), bound()), M),
        prop::collection::vec((bound(), bound()), N),
    )
        .prop_map(|(n, m, h_mode, rank, h, f, a, rows, vars)| Raw {
            n,
            m,
            h_mode,
            rank,
            h,
            f,
            a,
            rows,
            vars,
        })
}

/// The Hessian of `r` by its recipe (row-major `n x n`).
fn hessian(r: &Raw) -> Vec<f64> {
    let n = r.n;
    let mut h = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..n {
            h[i * n + j] = match r.h_mode {
                0 => r.h[i * N + j],
                1 => 0.5 * (r.h[i * N + j] + r.h[j * N + i]),
                2 => (0..r.rank.min(n))
                    .map(|k| r.h[i * N + k] * r.h[j * N + k])
                    .sum(),
                4 => {
                    let llt: f64 = (0..n).map(|k| r.h[i * N + k] * r.h[j * N + k]).sum();
                    0.1 * llt + if i == j { 1.0 } else { 0.0 }
                }
                _ => 0.0,
            };
        }
    }
    h
}

/// Sorts a pair of bounds and opens an interval at `+inf..+inf` or `-inf..-inf`, so that it
/// is a valid non-empty interval.
fn order(lo: &mut f64, hi: &mut f64) {
    if *lo > *hi {
        core::mem::swap(lo, hi);
    }
    if *lo == f64::INFINITY {
        *lo = f64::NEG_INFINITY;
    }
    if *hi == f64::NEG_INFINITY {
        *hi = f64::INFINITY;
    }
}

/// Loads `r` into a kernel problem of scalar `T` (values converted with `T::c`, so `1e300`
/// becomes infinite in f32). `ordered` makes every interval valid ([`order`]).
fn load<T: Real>(r: &Raw, ordered: bool) -> Box<QpProblem<T, N, M>> {
    let mut p = Box::new(QpProblem::<T, N, M>::new(r.n, r.m).expect("sizes within capacity"));
    let h = hessian(r);
    for i in 0..r.n {
        for j in 0..r.n {
            p.hessian_mut()[(i, j)] = T::c(h[i * r.n + j]);
        }
        p.linear_mut()[i] = T::c(r.f[i]);
        let (mut lo, mut hi) = r.vars[i];
        if ordered {
            order(&mut lo, &mut hi);
        }
        p.set_var_bounds(i, T::c(lo), T::c(hi)).unwrap();
    }
    for i in 0..r.m {
        let row: Vec<T> = (0..r.n).map(|j| T::c(r.a[i * N + j])).collect();
        let (mut lo, mut hi) = r.rows[i];
        if ordered {
            order(&mut lo, &mut hi);
        }
        p.set_row(i, &row, T::c(lo), T::c(hi)).unwrap();
    }
    p
}

/// `true` when `x` satisfies every constraint of `p` within the solver's acceptance rule
/// `violation <= primal_tol (||a|| + |b|)`, with a factor 10 on `primal_tol` and an added
/// `4 n u sum_j |a_j x_j|` for the rounding error of evaluating `a'x` in `T` (the solver and
/// this check may sum in different orders).
fn violation_ok<T: Real>(p: &QpProblem<T, N, M>, x: &[T], s: &Settings<T>) -> Result<(), String> {
    let n = p.n();
    let tol = 10.0 * s.primal_tol.to_f64();
    let u = T::EPSILON.to_f64();
    let side_ok = |v: f64, lo: f64, hi: f64, na: f64, mag: f64| {
        let viol = (lo - v).max(v - hi).max(0.0);
        let b = if v < lo { lo.abs() } else { hi.abs() };
        viol <= tol * (na + b) + 4.0 * n as f64 * u * mag
    };
    for j in 0..n {
        let (lo, hi) = p.var_bounds(j).unwrap();
        let v = x[j].to_f64();
        if !side_ok(v, lo.to_f64(), hi.to_f64(), 1.0, v.abs()) {
            return Err(format!("bound {j}: x = {v}, bounds [{lo:?}, {hi:?}]"));
        }
    }
    for i in 0..p.m() {
        let row = p.row(i);
        let (lo, hi) = p.row_bounds(i).unwrap();
        let v: f64 = row
            .iter()
            .zip(x)
            .map(|(a, x)| a.to_f64() * x.to_f64())
            .sum();
        let mag: f64 = row
            .iter()
            .zip(x)
            .map(|(a, x)| (a.to_f64() * x.to_f64()).abs())
            .sum();
        let na = row.iter().map(|a| a.to_f64().powi(2)).sum::<f64>().sqrt();
        if !side_ok(v, lo.to_f64(), hi.to_f64(), na, mag) {
            return Err(format!("row {i}: a'x = {v}, bounds [{lo:?}, {hi:?}]"));
        }
    }
    Ok(())
}

/// The checks every solve must pass (and, with `feasibility`, that `Optimal` means feasible);
/// returns the status.
fn check_solve<T: Real>(
    p: &QpProblem<T, N, M>,
    s: &mut QpSolver<T, N, M>,
    warm: bool,
    feasibility: bool,
) -> Result<Status, TestCaseError> {
    let st = Settings::<T>::default();
    let info = if warm {
        s.solve_warm(p, &st)
    } else {
        s.solve(p, &st)
    };
    prop_assert!(
        documented(&info.status),
        "undocumented status {:?}",
        info.status
    );
    prop_assert_eq!(s.solution().len(), p.n());
    prop_assert!(
        s.solution().iter().all(|v| v.finite()),
        "non-finite x {:?}",
        s.solution()
    );
    prop_assert!(
        s.bound_multipliers().iter().all(|v| v.finite()),
        "non-finite y_b"
    );
    prop_assert!(
        s.row_multipliers().iter().all(|v| v.finite()),
        "non-finite y_r"
    );
    prop_assert!(
        info.objective.finite() && info.max_violation.finite(),
        "{:?}",
        info
    );
    if info.status.is_refused() || info.status == Status::NumericalFailure {
        prop_assert!(
            s.solution().iter().all(|&v| v == T::zero()),
            "x not zeroed: {:?}",
            info.status
        );
    }
    if feasibility && info.status == Status::Optimal {
        if let Err(e) = violation_ok(p, s.solution(), &st) {
            return Err(TestCaseError::fail(format!(
                "optimal but infeasible ({}, {}): {e}; x = {:?}, {info:?}",
                core::any::type_name::<T>(),
                if warm { "warm" } else { "cold" },
                s.solution()
            )));
        }
    }
    Ok(info.status)
}

/// A cold solve, then a warm solve of the same problem with `f` perturbed.
fn arbitrary_case<T: Real>(
    r: &Raw,
    ordered: bool,
    feasibility: bool,
) -> Result<Status, TestCaseError> {
    let mut p = load::<T>(r, ordered);
    let mut s = Box::new(QpSolver::<T, N, M>::new());
    let status = check_solve(&p, &mut s, false, feasibility)?;
    for j in 0..r.n {
        let v = p.linear()[j];
        p.linear_mut()[j] = v * T::c(0.9) + T::c(0.01);
    }
    check_solve(&p, &mut s, true, feasibility)?;
    Ok(status)
}

fn boxed_wild() -> BoxedStrategy<f64> {
    wild().boxed()
}
fn boxed_side() -> BoxedStrategy<f64> {
    side().boxed()
}
fn boxed_tame() -> BoxedStrategy<f64> {
    tame().boxed()
}
fn boxed_tame_side() -> BoxedStrategy<f64> {
    prop_oneof![3 => tame(), 1 => prop_oneof![Just(f64::INFINITY), Just(f64::NEG_INFINITY)]].boxed()
}

/// The statuses a valid convex input may end with.
fn solve_outcome(s: &Status) -> bool {
    matches!(
        s,
        Status::Optimal | Status::Infeasible | Status::Unbounded | Status::IterationLimit
    )
}

/// 400 cases from a fixed seed, unless `PROPTEST_CASES` or `PROPTEST_RNG_SEED` say otherwise
/// (proptest reads them into its default configuration).
fn config() -> ProptestConfig {
    let d = ProptestConfig::default();
    let set = |name: &str| std::env::var_os(name).is_some();
    ProptestConfig {
        cases: if set("PROPTEST_CASES") { d.cases } else { 400 },
        rng_seed: if set("PROPTEST_RNG_SEED") {
            d.rng_seed
        } else {
            RngSeed::Fixed(0x9b_2026)
        },
        ..d
    }
}

proptest! {
    #![proptest_config(config())]

    /// Arbitrary (often invalid) data, f64: no panic, documented status, finite output.
    #[test]
    fn arbitrary_data_f64(r in raw(boxed_wild, boxed_side)) {
        arbitrary_case::<f64>(&r, false, false)?;
    }

    /// Arbitrary (often invalid) data, f32: no panic, documented status, finite output.
    #[test]
    fn arbitrary_data_f32(r in raw(boxed_wild, boxed_side)) {
        arbitrary_case::<f32>(&r, false, false)?;
    }

    /// Valid convex data (moderate values, `H = L L'` of any rank or zero, valid intervals,
    /// possibly contradictory rows): never refused, and the status is a solve outcome.
    #[test]
    fn valid_convex_data(r in raw(boxed_tame, boxed_tame_side), mode in 2..4u8) {
        let r = Raw { h_mode: mode, ..r };
        for status in [arbitrary_case::<f64>(&r, true, false)?, arbitrary_case::<f32>(&r, true, false)?] {
            prop_assert!(solve_outcome(&status), "valid convex input gave {:?}", status);
        }
    }

    /// Well-scaled strictly convex data (`H = 0.1 L L' + I`, moderate values, valid intervals,
    /// possibly contradictory rows), f64 and f32, cold and warm: a solve outcome, and
    /// `Optimal` answers satisfy every constraint within tolerance.
    #[test]
    fn well_scaled_optimal_is_feasible(r in raw(boxed_tame, boxed_tame_side)) {
        let r = Raw { h_mode: 4, ..r };
        for status in [arbitrary_case::<f64>(&r, true, true)?, arbitrary_case::<f32>(&r, true, true)?] {
            prop_assert!(solve_outcome(&status), "valid convex input gave {:?}", status);
        }
    }

    /// Arbitrary data: an `Optimal` answer satisfies every constraint within tolerance.
    #[test]
    fn optimal_is_feasible_arbitrary(r in raw(boxed_wild, boxed_side)) {
        arbitrary_case::<f64>(&r, false, true)?;
        arbitrary_case::<f32>(&r, false, true)?;
    }

    /// Valid convex data of any rank (LPs included): an `Optimal` answer is feasible.
    #[test]
    fn valid_convex_optimal_is_feasible(r in raw(boxed_tame, boxed_tame_side), mode in 2..4u8) {
        let r = Raw { h_mode: mode, ..r };
        arbitrary_case::<f64>(&r, true, true)?;
        arbitrary_case::<f32>(&r, true, true)?;
    }
}
