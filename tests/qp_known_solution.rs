//! The kernel QP solver against problems with a known KKT point
//! ([`wbc_host::gen::known_solution`]), in `f64` and `f32`.
//!
//! Each scalar gets the same tests through the `known_solution_tests!` macro; only the
//! condition-number range and the tolerances differ. The problems have `H` positive definite,
//! so `x*` is unique and compared directly; the multipliers are compared only when they are
//! unique (no redundant rows), otherwise the solver's own multipliers are checked through the
//! KKT conditions.
//!
//! # Tolerances
//!
//! Write `u` for the unit roundoff (`1.1e-16` in f64, `6e-8` in f32) and `k` for `cond(H)`.
//! Rounding the data (to f64 by the generator, to f32 by the conversion) perturbs `H` and `f`
//! by about `u` relative, which moves `x*` by about `k u` relative; a backward-stable solver
//! adds a modest multiple (a few `n`) of the same.
//!
//! * **f64, `k <= 1e8`:** `k u ~ 1e-8`, so `||x - x*||_inf <= 1e-6 (1 + ||x*||_inf)` leaves a
//!   factor of ~100 for growth with `n <= 60` and for the conditioning of the active normals
//!   (observed worst: 4e-9). Stationarity, a backward-error quantity independent of `k`, is
//!   held to `1e-9` (about `10^7 u`: `Hx` is formed with entries up to `sqrt(k) = 1e4`;
//!   observed 5e-11). Primal feasibility: `2e-9`, the solver's `primal_tol = 1e-9` (in the
//!   same units, violation over `||a|| + |b|`) plus as much again for rounding in evaluating
//!   `Ax`. Complementarity product: `1e-9` (observed 2e-11). Unique multipliers: `1e-6`
//!   relative to `1 + ||y*||_inf`; they are recovered through `H x`, whose entries carry the
//!   `sqrt(k)` eigenvalue scale, so the first-order bound `sqrt(k) k u ~ 1e-4` is the
//!   pessimistic worst case, but the observed worst is 4e-9 and `1e-6` still catches any
//!   wrong active set (an error of order one).
//! * **f32, `k <= 1e3`:** `k u ~ 6e-5`, so `1e-3` relative on `x` leaves a factor ~16 for the
//!   `n`-dependent growth (observed worst: 4e-5). At `k = 1e4` the bound `k u` is `6e-4`,
//!   within a factor 2 of the tolerance, and the KKT residuals reach `1.5e-4`, so f32 is not
//!   asked for more. Stationarity, primal feasibility and complementarity: `1e-4` (about
//!   `1600 u`): the solver's `primal_tol` is `1e-5` and evaluating `a'x` in f32 with
//!   `n <= 60` terms of size up to ~10 adds up to `n u 10 ~ 4e-5`; observed worst 4e-5.
//!   Unique multipliers: `1e-3` relative (observed worst 8e-5; a wrong active set gives
//!   errors of order one).

mod common;

use common::*;
use wbc_host::gen::{known_solution, KnownSpec};
use wbc_kernel::qp::Status;
use wbc_kernel::Real;

/// Tolerances of one scalar type (see the module docs for the justification).
#[derive(Clone, Copy)]
struct Tol {
    x: f64,
    stationarity: f64,
    primal: f64,
    complementarity: f64,
    y: f64,
}

/// Worst values seen over a batch, for the failure message.
#[derive(Default, Debug)]
struct Worst {
    x: f64,
    stationarity: f64,
    primal: f64,
    complementarity: f64,
    y: f64,
}

/// Solves one generated problem in `T` and checks it; returns a description of every failed
/// check (empty when it passes).
fn check<T: Real>(
    seed: u64,
    n: usize,
    spec: &KnownSpec,
    tol: Tol,
    worst: &mut Worst,
) -> Vec<String> {
    let (qp, sol) = known_solution(seed, n, spec);
    let r = solve::<T>(&qp);
    let mut bad = Vec::new();
    let tag = format!("seed {seed} n {n} cond {:.1e} m {}", spec.cond, qp.m);
    if !all_finite(&r.x) || !all_finite(&r.y_rows) || !all_finite(&r.y_bounds) {
        bad.push(format!("{tag}: non-finite output"));
        return bad;
    }
    if r.info.status != Status::Optimal {
        bad.push(format!(
            "{tag}: status {:?} after {} iterations",
            r.info.status, r.info.iterations
        ));
        return bad;
    }
    let ex = rel_err(&r.x, &sol.x);
    worst.x = worst.x.max(ex);
    if ex > tol.x {
        bad.push(format!("{tag}: x error {ex:.2e} > {:.0e}", tol.x));
    }
    let k = kkt(&qp, &r.x, &r.y_rows, &r.y_bounds);
    worst.stationarity = worst.stationarity.max(k.stationarity);
    worst.primal = worst.primal.max(k.primal);
    worst.complementarity = worst.complementarity.max(k.complementarity);
    if k.stationarity > tol.stationarity {
        bad.push(format!("{tag}: stationarity {:.2e}", k.stationarity));
    }
    if k.primal > tol.primal {
        bad.push(format!("{tag}: primal infeasibility {:.2e}", k.primal));
    }
    if k.sign > 0.0 {
        bad.push(format!("{tag}: multiplier of wrong sign {:.2e}", k.sign));
    }
    if k.complementarity > tol.complementarity {
        bad.push(format!("{tag}: complementarity {:.2e}", k.complementarity));
    }
    // The objective follows from x; check it against the known optimum as a sanity check
    // with the x tolerance scaled by the objective's magnitude.
    let obj = qp.objective(&r.x);
    if (obj - sol.objective).abs() > 10.0 * tol.x * (1.0 + sol.objective.abs() + inf_norm(&qp.f)) {
        bad.push(format!("{tag}: objective {obj} vs {}", sol.objective));
    }
    if sol.multipliers_unique {
        let ymax = 1.0 + inf_norm(&sol.y_rows).max(inf_norm(&sol.y_bounds));
        let ey = r
            .y_rows
            .iter()
            .zip(&sol.y_rows)
            .chain(r.y_bounds.iter().zip(&sol.y_bounds))
            .fold(0.0f64, |a, (p, q)| a.max((p - q).abs()))
            / ymax;
        worst.y = worst.y.max(ey);
        if ey > tol.y {
            bad.push(format!("{tag}: multiplier error {ey:.2e}"));
        }
    }
    bad
}

/// Runs `cases`, asserting that none fails; the message lists the first failures.
fn run<T: Real>(
    what: &str,
    cases: impl Iterator<Item = (u64, usize, KnownSpec)>,
    tol: Tol,
) -> usize {
    let mut worst = Worst::default();
    let mut bad = Vec::new();
    let mut count = 0;
    for (seed, n, spec) in cases {
        bad.extend(check::<T>(seed, n, &spec, tol, &mut worst));
        count += 1;
    }
    eprintln!("{what}: {count} problems, worst {worst:?}");
    assert!(
        bad.is_empty(),
        "{what}: {} failures of {count} problems (worst {worst:?}):\n{}",
        bad.len(),
        bad.iter().take(15).cloned().collect::<Vec<_>>().join("\n")
    );
    count
}

/// The size used for case `i`: cycles through 2..=60.
fn size(i: u64) -> usize {
    2 + (i % 59) as usize
}

/// Condition number of case `i`: log-uniform in `[1, cmax]` (golden-ratio sequence), and
/// exactly `cmax` every tenth case.
fn cond(i: u64, cmax: f64) -> f64 {
    if i % 10 == 9 {
        cmax
    } else {
        cmax.powf((i as f64 * 0.618_033_988_749_895).fract())
    }
}

macro_rules! known_solution_tests {
    ($name:ident, $t:ty, $cmax:expr, $tol:expr) => {
        mod $name {
            use super::*;

            const CMAX: f64 = $cmax;
            const TOL: Tol = $tol;

            /// 1000 problems with random active sets of every kind (`KnownSpec::sample`),
            /// n = 2..=60, cond(H) up to CMAX; also checks the batch covers every kind.
            #[test]
            fn sampled_1000() {
                let specs: Vec<(u64, usize, KnownSpec)> = (0..1000u64)
                    .map(|i| {
                        let n = size(i);
                        (1000 + i, n, KnownSpec::sample(1000 + i, n, cond(i, CMAX)))
                    })
                    .collect();
                let total =
                    |f: fn(&KnownSpec) -> usize| specs.iter().map(|s| f(&s.2)).sum::<usize>();
                assert!(total(|s| s.equalities) > 100);
                assert!(total(|s| s.lower_bounds) > 100 && total(|s| s.upper_bounds) > 100);
                assert!(total(|s| s.lower_rows) > 100 && total(|s| s.upper_rows) > 100);
                assert!(total(|s| s.weak_bounds) > 100 && total(|s| s.weak_rows) > 100);
                assert!(total(|s| s.redundant) > 100 && total(|s| s.inactive_rows) > 100);
                assert_eq!(run::<$t>("sampled", specs.into_iter(), TOL), 1000);
            }

            /// Only equality rows, from one up to n of them (n equalities fix x by A alone).
            #[test]
            fn equalities() {
                let cases = (0..60u64).map(|i| {
                    let n = size(i * 7);
                    let mut s = KnownSpec::unconstrained(cond(i, CMAX));
                    s.equalities = 1 + (i as usize % n);
                    s.inactive_rows = i as usize % 5;
                    (5000 + i, n, s)
                });
                run::<$t>("equalities", cases, TOL);
            }

            /// Vertex solutions: exactly n independent active constraints, mixed kinds.
            #[test]
            fn vertices() {
                let cases = (0..60u64).map(|i| {
                    let n = size(i * 5);
                    let mut s = KnownSpec::unconstrained(cond(i, CMAX));
                    s.lower_bounds = n / 4;
                    s.upper_bounds = n / 5;
                    s.equalities = n / 6;
                    s.lower_rows = n / 7;
                    s.upper_rows =
                        n - s.lower_bounds - s.upper_bounds - s.equalities - s.lower_rows;
                    s.inactive_rows = n;
                    s.bound_free_vars = true;
                    (6000 + i, n, s)
                });
                run::<$t>("vertices", cases, TOL);
            }

            /// Only active simple bounds (lower and upper), other variables boxed with slack.
            #[test]
            fn active_bounds() {
                let cases = (0..60u64).map(|i| {
                    let n = size(i * 3);
                    let mut s = KnownSpec::unconstrained(cond(i, CMAX));
                    s.lower_bounds = (i as usize) % (n / 2 + 1);
                    s.upper_bounds = (i as usize * 3) % (n - s.lower_bounds + 1);
                    s.bound_free_vars = i % 2 == 0;
                    (7000 + i, n, s)
                });
                run::<$t>("active_bounds", cases, TOL);
            }

            /// Active general inequality rows at either side among many inactive rows.
            #[test]
            fn active_rows() {
                let cases = (0..60u64).map(|i| {
                    let n = size(i * 11);
                    let mut s = KnownSpec::unconstrained(cond(i, CMAX));
                    s.lower_rows = n / 3;
                    s.upper_rows = n / 3;
                    s.inactive_rows = 2 * n;
                    (8000 + i, n, s)
                });
                run::<$t>("active_rows", cases, TOL);
            }

            /// Weakly active bounds and rows (at the bound, multiplier zero): multipliers are
            /// still unique, and must come out zero there.
            #[test]
            fn weakly_active() {
                let cases = (0..60u64).map(|i| {
                    let n = size(i * 13);
                    let mut s = KnownSpec::unconstrained(cond(i, CMAX));
                    s.weak_bounds = n / 4 + 1;
                    s.weak_rows = n / 4;
                    s.lower_rows = n / 5;
                    s.upper_bounds = n / 6;
                    s.inactive_rows = n / 2;
                    (9000 + i, n, s)
                });
                run::<$t>("weakly_active", cases, TOL);
            }

            /// Redundant rows (duplicates and combinations of active normals, at a bound or as
            /// equalities): x and the KKT conditions only.
            #[test]
            fn redundant_rows() {
                let cases = (0..60u64).map(|i| {
                    let n = size(i * 17);
                    let mut s = KnownSpec::unconstrained(cond(i, CMAX));
                    s.equalities = n / 5;
                    s.lower_bounds = n / 5 + 1;
                    s.upper_rows = n / 5;
                    s.redundant = 1 + (i as usize % 5);
                    s.inactive_rows = n / 3;
                    (10000 + i, n, s)
                });
                run::<$t>("redundant_rows", cases, TOL);
            }

            /// No constraints: the solver must return H^-1 (-f).
            #[test]
            fn unconstrained() {
                let cases = (0..30u64).map(|i| {
                    (
                        11000 + i,
                        size(i * 2),
                        KnownSpec::unconstrained(cond(i, CMAX)),
                    )
                });
                run::<$t>("unconstrained", cases, TOL);
            }
        }
    };
}

known_solution_tests!(
    f64_kernel,
    f64,
    1e8,
    Tol {
        x: 1e-6,
        stationarity: 1e-9,
        primal: 2e-9,
        complementarity: 1e-9,
        y: 1e-6,
    }
);

known_solution_tests!(
    f32_kernel,
    f32,
    1e3,
    Tol {
        x: 1e-3,
        stationarity: 1e-4,
        primal: 1e-4,
        complementarity: 1e-4,
        y: 1e-3,
    }
);
