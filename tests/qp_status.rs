//! Every non-optimal outcome of the kernel QP solver, and the semidefinite and warm-start
//! paths: infeasible problems, the iteration limit, warm vs cold starts on a drifting
//! sequence, positive-semidefinite `H` (rank deficient and `H = 0`), unbounded problems and
//! refused inputs. Every test runs in `f64` and `f32` and checks that the returned `x` is
//! finite whatever the status.

mod common;

use common::*;
use wbc_host::clarabel_qp;
use wbc_host::dense::DenseQp;
use wbc_host::gen::{
    drifting_sequence, infeasible_qp_kind, known_solution, random_qp, InfeasibleKind, KnownSpec,
    RandomQpOptions,
};
use wbc_kernel::qp::{CapacityError, InputErrorKind, QpProblem, Settings, Status};
use wbc_kernel::Real;

const INF: f64 = f64::INFINITY;

/// Runs `$body` (a generic function taking a type parameter) for f64 and f32.
macro_rules! both {
    ($f:ident) => {
        $f::<f64>();
        $f::<f32>();
    };
}

/// A tiny dense problem built by hand (identity-scaled `H`).
fn tiny(
    n: usize,
    h_diag: f64,
    f: &[f64],
    rows: &[(&[f64], f64, f64)],
    bounds: &[(f64, f64)],
) -> DenseQp {
    let mut h = vec![0.0; n * n];
    for i in 0..n {
        h[i * n + i] = h_diag;
    }
    DenseQp {
        name: None,
        n,
        h,
        f: f.to_vec(),
        m: rows.len(),
        a: rows.iter().flat_map(|r| r.0.iter().copied()).collect(),
        bl: rows.iter().map(|r| r.1).collect(),
        bu: rows.iter().map(|r| r.2).collect(),
        lb: bounds.iter().map(|b| b.0).collect(),
        ub: bounds.iter().map(|b| b.1).collect(),
    }
}

// ---------------------------------------------------------------------------------------------
// Infeasible problems.
// ---------------------------------------------------------------------------------------------

fn infeasible_generated<T: Real>() {
    let mut count = 0;
    for kind in InfeasibleKind::ALL {
        for i in 0..25u64 {
            let n = 1 + (i as usize * 5) % 40;
            let qp = infeasible_qp_kind(300 + i, n, kind);
            let r = solve::<T>(&qp);
            assert!(all_finite(&r.x), "{:?}: non-finite x", qp.name);
            assert_eq!(r.info.status, Status::Infeasible, "{:?}", qp.name);
            count += 1;
        }
    }
    assert_eq!(count, 100);
}

/// 100 generated infeasible problems (25 of each kind: contradictory rows, equality outside
/// the box, bounds-and-rows, Farkas) are reported `Infeasible` with a finite x.
#[test]
fn infeasible_generated_kinds() {
    both!(infeasible_generated);
}

/// The generator's infeasible problems are infeasible for Clarabel too (a check of the
/// generator, so that the kernel test above means something).
#[test]
fn infeasible_generated_agree_with_clarabel() {
    for kind in InfeasibleKind::ALL {
        for i in 0..10u64 {
            let qp = infeasible_qp_kind(300 + i, 1 + (i as usize * 5) % 40, kind);
            let c = clarabel_qp::solve(&qp);
            assert_eq!(c.status, "infeasible", "{:?}: {}", qp.name, c.message);
        }
    }
}

fn infeasible_by_hand<T: Real>() {
    let cases = [
        // x0 + x1 >= 2 and x0 + x1 <= 1.
        tiny(
            2,
            1.0,
            &[0.0, 0.0],
            &[(&[1.0, 1.0], 2.0, INF), (&[1.0, 1.0], -INF, 1.0)],
            &[(-INF, INF); 2],
        ),
        // Two equalities on the same normal with different right-hand sides.
        tiny(
            2,
            1.0,
            &[1.0, 0.0],
            &[(&[1.0, -1.0], 1.0, 1.0), (&[-2.0, 2.0], 0.0, 0.0)],
            &[(-INF, INF); 2],
        ),
        // Equality x0 + x1 = 3 with 0 <= x <= 1.
        tiny(
            2,
            1.0,
            &[0.0, 0.0],
            &[(&[1.0, 1.0], 3.0, 3.0)],
            &[(0.0, 1.0); 2],
        ),
        // Each of x0 + x1 >= 1.5, x0 - x1 >= 1.5 meets the box -1 <= x <= 1, not both.
        tiny(
            2,
            1.0,
            &[0.0, 0.0],
            &[(&[1.0, 1.0], 1.5, INF), (&[1.0, -1.0], 1.5, INF)],
            &[(-1.0, 1.0); 2],
        ),
        // A row that the box cannot reach: x0 + x1 + x2 <= -4 with -1 <= x.
        tiny(
            3,
            1.0,
            &[0.0; 3],
            &[(&[1.0, 1.0, 1.0], -INF, -4.0)],
            &[(-1.0, INF); 3],
        ),
    ];
    for (k, qp) in cases.iter().enumerate() {
        let r = solve::<T>(qp);
        assert!(all_finite(&r.x), "case {k}: non-finite x");
        assert_eq!(r.info.status, Status::Infeasible, "case {k}");
    }
}

/// Small hand-made infeasible problems: contradictory rows, contradictory equalities, an
/// equality outside the bounds, rows and bounds with an empty intersection.
#[test]
fn infeasible_hand_made() {
    both!(infeasible_by_hand);
}

// ---------------------------------------------------------------------------------------------
// Iteration limit.
// ---------------------------------------------------------------------------------------------

fn iteration_limit<T: Real>() {
    for i in 0..20u64 {
        let n = 10 + i as usize;
        // A vertex solution: n active constraints, so at least n working-set changes.
        let mut spec = KnownSpec::unconstrained(10.0);
        spec.lower_bounds = n / 3;
        spec.upper_rows = n / 3;
        spec.lower_rows = n - 2 * (n / 3);
        spec.inactive_rows = n;
        let (qp, _) = known_solution(600 + i, n, &spec);
        let full = solve::<T>(&qp);
        assert_eq!(full.info.status, Status::Optimal);
        assert!(
            full.info.iterations >= n as u32,
            "{} iterations",
            full.info.iterations
        );
        for limit in [1u32, 2, n as u32 / 2] {
            let s = Settings::<T> {
                max_iterations: limit,
                ..Settings::default()
            };
            let r = solve_with::<T>(&qp, &s);
            assert_eq!(r.info.status, Status::IterationLimit, "limit {limit}");
            assert!(
                r.info.iterations <= limit,
                "{} > {limit}",
                r.info.iterations
            );
            assert!(all_finite(&r.x));
            assert!(r.info.max_violation.is_finite() && r.info.max_violation > 0.0);
        }
    }
}

/// `max_iterations` below what a vertex solution needs gives `IterationLimit`, never more
/// than the limit of working-set changes, and a finite x (which still violates something).
#[test]
fn iteration_limit_is_reported() {
    both!(iteration_limit);
}

// ---------------------------------------------------------------------------------------------
// Warm start.
// ---------------------------------------------------------------------------------------------

fn warm_start<T: Real>() {
    // Agreement of warm and cold x: both are exact active-set solutions of the same problem,
    // so they differ by rounding only: 1e-8 (f64) / 1e-3 (f32) relative.
    let tol = if T::SINGLE { 1e-3 } else { 1e-8 };
    let (mut sum_warm, mut sum_cold, mut steps, mut not_worse) = (0u64, 0u64, 0usize, 0usize);
    for (seed, n) in [(1u64, 10usize), (2, 25), (3, 40), (4, 60)] {
        let seq = drifting_sequence(700 + seed, n, 40);
        let mut warm = solver::<T>();
        for (k, qp) in seq.iter().enumerate() {
            let p = load::<T>(qp);
            let wi = warm.solve_warm(&p, &Settings::default());
            let w = read(&warm, wi);
            let c = solve::<T>(qp);
            assert_eq!(c.info.status, Status::Optimal, "seed {seed} step {k}");
            assert_eq!(
                w.info.status,
                Status::Optimal,
                "seed {seed} step {k} (warm)"
            );
            let e = rel_err(&w.x, &c.x);
            assert!(
                e <= tol,
                "seed {seed} step {k}: warm and cold x differ by {e:.2e}"
            );
            if k > 0 {
                sum_warm += w.info.iterations as u64;
                sum_cold += c.info.iterations as u64;
                steps += 1;
                not_worse += (w.info.iterations <= c.info.iterations) as usize;
            }
        }
    }
    eprintln!("warm {sum_warm} vs cold {sum_cold} iterations, warm <= cold on {not_worse}/{steps}");
    // The sequences are built so that the active set barely changes between steps: a warm
    // start should need a small fraction of the cold iterations.
    assert!(
        sum_warm * 5 < sum_cold,
        "warm {sum_warm} vs cold {sum_cold} iterations"
    );
    assert!(
        not_worse * 10 >= steps * 9,
        "warm <= cold on only {not_worse} of {steps} steps"
    );
}

/// On slowly varying sequences (drifting `f` and bounds), warm starts take fewer iterations
/// than cold starts in total (less than a fifth; observed 161 vs 6544) and per step (no more on at least 90% of the
/// steps), and reach the same x.
#[test]
fn warm_start_beats_cold_start() {
    both!(warm_start);
}

/// Installing the equality rows before the first scan (`Settings::install_tol`) changes the
/// path, not the answer: on seeded problems with equalities (some duplicated, so that one of
/// a pair is left to the iteration) the solve with the default `install_tol` and one with
/// `install_tol` just below 1 (only the first equality, whose `J'n` lies wholly outside the
/// empty working set, and rows orthogonal to the ones before it in `J`'s metric are
/// installed; the others go the ordinary way) reach the same status and `x` (to `1e-8` /
/// `1e-3` relative, the warm-start test's rounding tolerances), and the default never takes
/// more working-set changes in total (the installed rows save the add/drop churn).
fn equality_install<T: Real>() {
    let tol = if T::SINGLE { 1e-3 } else { 1e-8 };
    let (mut with, mut without) = (0u64, 0u64);
    for seed in 0..40u64 {
        let (n, m_eq, m_ineq) = [(8, 4, 8), (12, 6, 10), (20, 10, 20)][seed as usize % 3];
        let mut qp = random_qp(9_100 + seed, n, m_eq, m_ineq, &RandomQpOptions::default());
        if seed % 2 == 1 {
            // Duplicate the first equality row (consistent): the copy is dependent.
            let row: Vec<f64> = qp.a[..n].to_vec();
            qp.a.extend_from_slice(&row);
            qp.bl.push(qp.bl[0]);
            qp.bu.push(qp.bu[0]);
            qp.m += 1;
        }
        let d = Settings::<T>::default();
        let none = Settings {
            install_tol: T::c(1.0 - 1e-6),
            ..d
        };
        let a = solve_with::<T>(&qp, &d);
        let b = solve_with::<T>(&qp, &none);
        assert_eq!(a.info.status, Status::Optimal, "seed {seed}");
        assert_eq!(b.info.status, Status::Optimal, "seed {seed}");
        let e = rel_err(&a.x, &b.x);
        assert!(e <= tol, "seed {seed}: x differs by {e:.2e}");
        with += a.info.iterations as u64;
        without += b.info.iterations as u64;
    }
    assert!(
        with <= without,
        "{with} changes with the install, {without} without"
    );
}

#[test]
fn equality_install_changes_the_path_not_the_answer() {
    both!(equality_install);
}

fn seeded_warm_start<T: Real>() -> u32 {
    use wbc_kernel::qp::ActiveConstraint;
    // Warm and cold x agree to rounding (as in `warm_start`): 1e-8 (f64) / 1e-3 (f32).
    let tol = if T::SINGLE { 1e-3 } else { 1e-8 };
    let mut worst_seeded = 0;
    for (seed, n, m_eq, m_ineq) in [(1u64, 8, 1, 6), (2, 20, 3, 15), (3, 40, 5, 30)] {
        let qp = random_qp(1200 + seed, n, m_eq, m_ineq, &RandomQpOptions::default());
        let p = load::<T>(&qp);
        let s = Settings::default();
        let cold = solve::<T>(&qp);
        assert_eq!(cold.info.status, Status::Optimal, "seed {seed}");
        let mut first = solver::<T>();
        first.solve(&p, &s);
        let optimal: Vec<ActiveConstraint> = first.working_set().to_vec();
        assert!(
            optimal.len() >= 2,
            "seed {seed}: a problem with active constraints"
        );
        assert!(
            cold.info.iterations as usize >= optimal.len(),
            "a cold solve adds each member"
        );

        // The optimal working set, seeded into a fresh solver.
        let mut seeded = solver::<T>();
        seeded.set_working_set(&p, &optimal).unwrap();
        assert_eq!(seeded.working_set(), &optimal[..]);
        let info = seeded.solve_warm(&p, &s);
        let w = read(&seeded, info);
        assert_eq!(w.info.status, Status::Optimal, "seed {seed}");
        let e = rel_err(&w.x, &cold.x);
        assert!(e <= tol, "seed {seed}: seeded and cold x differ by {e:.2e}");
        worst_seeded = worst_seeded.max(w.info.iterations);

        // A nonsense seed: every variable's upper bound and every row's lower side, the
        // unbounded ones among them included (skipped), plus a duplicate.
        let m = qp.m;
        let mut junk: Vec<ActiveConstraint> = (0..n)
            .map(|j| ActiveConstraint {
                id: j as u32,
                upper: true,
            })
            .chain((0..m).map(|i| ActiveConstraint {
                id: (n + i) as u32,
                upper: false,
            }))
            .take(N)
            .collect();
        junk.push(junk[0]);
        junk.truncate(N);
        let mut nonsense = solver::<T>();
        nonsense.set_working_set(&p, &junk).unwrap();
        let info = nonsense.solve_warm(&p, &s);
        let w = read(&nonsense, info);
        assert_eq!(w.info.status, Status::Optimal, "seed {seed}: nonsense seed");
        let e = rel_err(&w.x, &cold.x);
        assert!(
            e <= tol,
            "seed {seed}: nonsense-seeded x differs by {e:.2e}"
        );

        // Refused seeds leave the stored set as it was.
        let bad = ActiveConstraint {
            id: (n + m) as u32,
            upper: false,
        };
        let e = seeded.set_working_set(&p, &[optimal[0], bad]).unwrap_err();
        assert_eq!(
            (e.field, e.index, e.kind),
            ("working_set", 1, InputErrorKind::Length)
        );
        let too_many = vec![optimal[0]; N + 1];
        let e = seeded.set_working_set(&p, &too_many).unwrap_err();
        assert_eq!(
            (e.field, e.index, e.kind),
            ("working_set", N + 1, InputErrorKind::Capacity)
        );
    }
    worst_seeded
}

/// `set_working_set` + `solve_warm`: seeding the optimal working set of a cold solve reaches
/// the same solution with no working-set change (every member's multiplier is non-negative
/// and nothing else is violated; measured 0 on every problem, both types), a nonsense seed
/// (all upper bounds and lower row sides, unbounded sides and a duplicate included) still
/// converges to the same optimum, and seeds with an id out of range or more entries than the
/// capacity are refused by name.
#[test]
fn seeded_working_set_warm_start() {
    assert_eq!(seeded_warm_start::<f64>(), 0);
    assert_eq!(seeded_warm_start::<f32>(), 0);
}

// ---------------------------------------------------------------------------------------------
// Semidefinite H.
// ---------------------------------------------------------------------------------------------

/// Objective agreement with Clarabel for semidefinite problems, where `x` need not be
/// unique: `|q_k - q_c| <= tol (1 + |q_c|)`. f64: `1e-9`, ten times Clarabel's relative gap
/// `1e-10` (the kernel's proximal fixed point is exact to `prox_tol = 1e-11`); observed worst
/// `2e-11`. f32: `1e-3` (f32 rounding of data of size ~10 and `prox_tol = 1e-6` through a
/// Hessian of norm ~5; observed `6e-6` where the solver converges).
fn obj_tol<T: Real>() -> f64 {
    if T::SINGLE {
        1e-3
    } else {
        1e-9
    }
}

/// KKT tolerances `(stationarity, primal)` for semidefinite problems. At the proximal fixed
/// point the stationarity residual of the original problem is `rho (x_{k+1} - x_k)`, below
/// `rho prox_tol`, so the f64 bound `1e-9` (as for definite problems) holds with a wide
/// margin (observed `5e-14`); primal `2 primal_tol` as for the definite case. f32: `1e-3`
/// and `2e-4` (observed `1e-6` and `4e-6` where the solver converges).
fn kkt_tol<T: Real>() -> (f64, f64) {
    if T::SINGLE {
        (1e-3, 2e-4)
    } else {
        (1e-9, 2e-9)
    }
}

fn check_against_clarabel<T: Real>(qp: &DenseQp, what: &str) {
    let c = clarabel_qp::solve(qp);
    assert_eq!(c.status, "optimal", "{what}: clarabel {}", c.message);
    let r = solve::<T>(qp);
    assert!(all_finite(&r.x), "{what}");
    assert_eq!(r.info.status, Status::Optimal, "{what}");
    assert!(
        r.info.prox_rounds > 0,
        "{what}: semidefinite H must use proximal rounds"
    );
    let (qk, qc) = (qp.objective(&r.x), c.objective.expect("objective"));
    let e = (qk - qc).abs() / (1.0 + qc.abs());
    assert!(
        e <= obj_tol::<T>(),
        "{what}: objective {qk} vs clarabel {qc} ({e:.2e})"
    );
    let k = kkt(qp, &r.x, &r.y_rows, &r.y_bounds);
    let (st, pr) = kkt_tol::<T>();
    assert!(
        k.stationarity <= st,
        "{what}: stationarity {:.2e}",
        k.stationarity
    );
    assert!(k.primal <= pr, "{what}: primal {:.2e}", k.primal);
    assert_eq!(k.sign, 0.0, "{what}: wrong-sign multiplier");
}

fn semidefinite<T: Real>() {
    for i in 0..40u64 {
        let n = 2 + (i as usize * 3) % 40;
        // H = J'J with J of n/2 rows: rank n/2, f in range(H) so bounded below.
        let o = RandomQpOptions {
            j_rows_per_n: 0.5,
            eps: 0.0,
            ..RandomQpOptions::default()
        };
        let qp = random_qp(800 + i, n, n / 5, n, &o);
        check_against_clarabel::<T>(&qp, &format!("rank-deficient seed {}", 800 + i));
    }
}

/// Rank-deficient `H = J'J` (rank n/2) with rows and bounds, f64: optimal, same objective
/// as Clarabel, KKT conditions hold.
#[test]
fn semidefinite_rank_deficient_matches_clarabel_f64() {
    semidefinite::<f64>();
}

/// The same in f32. Fails: 6 of the 40 end with `IterationLimit` after 200 proximal rounds
/// (seeds 809, 810, 813, 833, 837, 838), the rounds' noise `u |f| / rho` staying above
/// `prox_tol` (see `qp_regressions.rs`, bug 3).
#[test]
fn semidefinite_rank_deficient_matches_clarabel_f32() {
    semidefinite::<f32>();
}

fn linear_program<T: Real>() {
    for i in 0..40u64 {
        let n = 2 + (i as usize * 7) % 40;
        let o = RandomQpOptions {
            j_rows_per_n: 0.0,
            eps: 0.0,
            linear_noise: 1.0,
            bounded_var_prob: 1.0,
            ..RandomQpOptions::default()
        };
        let mut qp = random_qp(900 + i, n, n / 4, n / 2, &o);
        // Close every box so the LP is bounded.
        for j in 0..n {
            if !qp.lb[j].is_finite() {
                qp.lb[j] = -2.0;
            }
            if !qp.ub[j].is_finite() {
                qp.ub[j] = 2.0;
            }
        }
        assert!(qp.h.iter().all(|&v| v == 0.0));
        check_against_clarabel::<T>(&qp, &format!("LP seed {}", 900 + i));
    }
}

/// LPs (`H = 0`) with finite bounds on every variable: optimal, same objective as Clarabel.
/// Fails: 36 of 40 (f64) and 38 of 40 (f32) end with `IterationLimit` after 200 proximal
/// rounds, although their objective matches Clarabel to `4e-10` (f64) and their KKT
/// residuals are tiny (`qp_regressions.rs`, bugs 3 and 4).
#[test]
fn linear_program_matches_clarabel() {
    both!(linear_program);
}

// ---------------------------------------------------------------------------------------------
// Unbounded problems.
// ---------------------------------------------------------------------------------------------

fn unbounded<T: Real>() {
    let cases = [
        // min -x0, x0 free.
        tiny(2, 0.0, &[-1.0, 0.0], &[], &[(-INF, INF), (0.0, 1.0)]),
        // min -x0 - x1 s.t. x0 - x1 <= 1, x1 >= 0: unbounded along (1, 1).
        tiny(
            2,
            0.0,
            &[-1.0, -1.0],
            &[(&[1.0, -1.0], -INF, 1.0)],
            &[(-INF, INF), (0.0, INF)],
        ),
        // min -x1 with x1 >= 0 only, x0 boxed.
        tiny(
            3,
            0.0,
            &[0.0, -1.0, 0.5],
            &[(&[1.0, 0.0, 1.0], -1.0, 1.0)],
            &[(-1.0, 1.0), (0.0, INF), (-INF, INF)],
        ),
    ];
    for (k, qp) in cases.iter().enumerate() {
        let r = solve::<T>(qp);
        assert!(all_finite(&r.x), "case {k}: non-finite x");
        assert_eq!(r.info.status, Status::Unbounded, "case {k}");
    }
    // Semidefinite quadratic, unbounded along the null space of H: H = diag(1, 0), f = (0, -1).
    let mut qp = tiny(2, 1.0, &[0.0, -1.0], &[], &[(-INF, INF), (-INF, INF)]);
    qp.h[3] = 0.0;
    let r = solve::<T>(&qp);
    assert!(all_finite(&r.x));
    assert_eq!(r.info.status, Status::Unbounded, "semidefinite quadratic");
}

/// Problems unbounded below (LPs and a semidefinite quadratic) are `Unbounded`, x finite.
#[test]
fn unbounded_is_reported() {
    both!(unbounded);
}

// ---------------------------------------------------------------------------------------------
// Refused inputs.
// ---------------------------------------------------------------------------------------------

/// A valid 3 x 2 problem to corrupt.
fn valid() -> DenseQp {
    tiny(
        3,
        2.0,
        &[1.0, -1.0, 0.5],
        &[(&[1.0, 1.0, 0.0], -1.0, 1.0), (&[0.0, 1.0, -1.0], 0.0, 0.0)],
        &[(-1.0, 1.0); 3],
    )
}

fn refused<T: Real>() {
    let nan = f64::NAN;
    type Edit = fn(&mut DenseQp, f64);
    let cases: Vec<(&str, Edit, &str, InputErrorKind)> = vec![
        (
            "NaN in H",
            |q, v| q.h[4] = v,
            "H",
            InputErrorKind::NonFinite,
        ),
        (
            "NaN in f",
            |q, v| q.f[1] = v,
            "f",
            InputErrorKind::NonFinite,
        ),
        (
            "NaN in A",
            |q, v| q.a[2] = v,
            "A",
            InputErrorKind::NonFinite,
        ),
        (
            "NaN lb",
            |q, v| q.lb[0] = v,
            "lb",
            InputErrorKind::NonFinite,
        ),
        (
            "NaN ub",
            |q, v| q.ub[2] = v,
            "ub",
            InputErrorKind::NonFinite,
        ),
        (
            "NaN bl",
            |q, v| q.bl[1] = v,
            "bl",
            InputErrorKind::NonFinite,
        ),
        (
            "NaN bu",
            |q, v| q.bu[0] = v,
            "bu",
            InputErrorKind::NonFinite,
        ),
        (
            "inf in H",
            |q, _| q.h[0] = INF,
            "H",
            InputErrorKind::NonFinite,
        ),
        (
            "inf in f",
            |q, _| q.f[0] = -INF,
            "f",
            InputErrorKind::NonFinite,
        ),
        (
            "inf in A",
            |q, _| q.a[5] = INF,
            "A",
            InputErrorKind::NonFinite,
        ),
        (
            "bl > bu",
            |q, _| q.bl[0] = 2.0,
            "bl",
            InputErrorKind::EmptyInterval,
        ),
        (
            "lb > ub",
            |q, _| q.lb[1] = 3.0,
            "lb",
            InputErrorKind::EmptyInterval,
        ),
        (
            "asymmetric H",
            |q, _| q.h[1] = 0.5,
            "H",
            InputErrorKind::NotSymmetric,
        ),
        (
            "indefinite H",
            |q, _| {
                q.h[0] = -1.0;
            },
            "H",
            InputErrorKind::NotConvex,
        ),
    ];
    for (what, edit, field, kind) in cases {
        let mut qp = valid();
        edit(&mut qp, nan);
        let r = solve::<T>(&qp);
        match r.info.status {
            Status::InvalidInput(e) => {
                assert_eq!(e.field, field, "{what}: field");
                assert_eq!(e.kind, kind, "{what}: kind");
            }
            s => panic!("{what}: status {s:?}, expected InvalidInput"),
        }
        assert!(
            r.x.iter().all(|&v| v == 0.0),
            "{what}: x must be zeroed, got {:?}",
            r.x
        );
    }
    // A magnitude whose square overflows is out of range (1e200 in f64, 1e20 in f32).
    let big = if T::SINGLE { 1e20 } else { 1e200 };
    let mut qp = valid();
    qp.f[2] = big;
    let r = solve::<T>(&qp);
    match r.info.status {
        Status::InvalidInput(e) => {
            assert_eq!((e.field, e.kind), ("f", InputErrorKind::OutOfRange));
        }
        s => panic!("huge f: status {s:?}"),
    }
    assert!(all_finite(&r.x));
    // The untouched problem is solved.
    assert_eq!(solve::<T>(&valid()).info.status, Status::Optimal);
}

/// Each corrupted input gives `InvalidInput` naming the field and the reason, x zeroed.
#[test]
fn invalid_inputs_name_the_field() {
    both!(refused);
}

fn capacity<T: Real>() {
    let e = QpProblem::<T, 4, 3>::new(5, 0).expect_err("n > N");
    assert_eq!(
        (e.field, e.index, e.kind),
        ("n", 5, InputErrorKind::Capacity)
    );
    // The status keeps the error: field and size survive the conversion.
    let cap = CapacityError {
        field: "n",
        size: 5,
    };
    assert_eq!(Status::from(e), Status::CapacityExceeded(cap));
    assert_eq!(Status::from(e).input_error(), Some(e));
    assert_eq!(
        Status::from(e).to_string(),
        "capacity exceeded: n[5] exceeds the compile-time capacity"
    );
    let e = QpProblem::<T, 4, 3>::new(4, 4).expect_err("m > M");
    assert_eq!((e.field, e.kind), ("m", InputErrorKind::Capacity));
    let e = QpProblem::<T, 4, 3>::new(0, 0).expect_err("n == 0");
    assert_eq!((e.field, e.kind), ("n", InputErrorKind::Length));
    assert!(QpProblem::<T, 4, 3>::new(4, 3).is_ok());
    // Through the host conversion: a 65-variable DenseQp does not fit N = 64.
    let qp = random_qp(1, N + 1, 0, 0, &RandomQpOptions::default());
    let mut p = empty::<T>();
    let e = qp.fill_kernel(&mut *p).expect_err("n > 64");
    assert_eq!(Status::from(e).input_error(), Some(e));
    assert!(matches!(Status::from(e), Status::CapacityExceeded(c) if c.field == "n"));
    assert_eq!((e.field, e.index), ("n", N + 1));
}

/// `QpProblem::new` with `n > N` or `m > M` reports `Capacity` (status `CapacityExceeded`).
#[test]
fn capacity_exceeded() {
    both!(capacity);
}
