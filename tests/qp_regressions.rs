//! Regression tests: minimal reproducers of kernel QP solver bugs found by the test suite,
//! each asserting the documented behaviour the fixed solver now delivers.
//!
//! Root cause of bugs 1, 2, 4, 5 and 6: the iterate is formed as the
//! unconstrained minimiser plus a step back to the working set, so when
//! `|x_unconstrained| = |H^-1 f|` is large compared with the solution (a large `|f|` against
//! a small curvature, or in proximal mode `|f| / rho` with `rho = 1e-6` / `1e-3`), the
//! result keeps only about `u |f| / lambda` absolute accuracy, and `Optimal` is reported
//! even when [`SolveInfo::max_violation`](wbc_kernel::qp::SolveInfo) shows the working set
//! itself is violated. Fixed by one step of iterative refinement of the working set before
//! `Optimal` is accepted. Bug 3 (proximal rounds that never settle): the proximal
//! unconstrained minimiser is now formed as a correction of the round's centre,
//! `x_k - (H + rho I)^-1 (H x_k + f)`, so its round-off no longer scales with `|f| / rho`.

use wbc_kernel::qp::{QpProblem, QpSolver, Settings, SolveInfo, Status};
use wbc_kernel::Real;

const INF: f64 = f64::INFINITY;

/// Builds and cold-solves a problem of at most 8 variables and 8 rows; returns the solver
/// (for the solution) and the summary.
#[allow(clippy::type_complexity)]
fn solve<T: Real>(
    h: &[&[f64]],
    f: &[f64],
    rows: &[(&[f64], f64, f64)],
    bounds: &[(f64, f64)],
) -> (
    Box<QpProblem<T, 8, 8>>,
    Box<QpSolver<T, 8, 8>>,
    SolveInfo<T>,
) {
    let n = f.len();
    let mut p = Box::new(QpProblem::<T, 8, 8>::new(n, rows.len()).unwrap());
    for i in 0..n {
        for j in 0..n {
            p.hessian_mut()[(i, j)] = T::c(h[i][j]);
        }
        p.linear_mut()[i] = T::c(f[i]);
        p.set_var_bounds(i, T::c(bounds[i].0), T::c(bounds[i].1))
            .unwrap();
    }
    for (i, r) in rows.iter().enumerate() {
        let a: Vec<T> = r.0.iter().map(|&v| T::c(v)).collect();
        p.set_row(i, &a, T::c(r.1), T::c(r.2)).unwrap();
    }
    let mut s = Box::new(QpSolver::<T, 8, 8>::new());
    let info = s.solve(&p, &Settings::default());
    (p, s, info)
}

/// Bug 1 (f64, positive definite, cold): `min 1/2 x^2 + 1e12 x, 1.3008 <= x <= 4.687`. The
/// lower bound is active, `x* = 1.3008449492355239`. The solver returns `Optimal` with
/// `x = 1.3009033` (error 6e-5, a feasible but wrong point); with `f = 1e16` it returns
/// `x = 2.0`, with `f = 1e17` `x = 0` (violating the bound by 1.3, still `Optimal`).
#[test]
fn huge_linear_term_loses_active_bound_f64() {
    let lb = 1.3008449492355239;
    for f in [1e12, 1e16, 1e17] {
        let (_, s, info) = solve::<f64>(&[&[1.0]], &[f], &[], &[(lb, 4.687019025262079)]);
        if info.status == Status::Optimal {
            let x = s.solution()[0];
            assert!(
                (x - lb).abs() <= 1e-9 * (1.0 + lb),
                "f = {f:e}: x = {x}, expected {lb}"
            );
        }
    }
}

/// Bug 1 in f32: `min 1.155 x^2 + 1e5 x, 1.3008 <= x <= 4.687` gives `Optimal` with
/// `x = 1.3007813`, below the bound by `6.4e-5` (primal_tol is `1e-5`); `f = 1e8` gives
/// `x = 0`.
#[test]
fn huge_linear_term_loses_active_bound_f32() {
    let lb = 1.3008449492355239f64;
    for f in [1e5, 1e8] {
        let (_, s, info) = solve::<f32>(
            &[&[2.3097978341823078]],
            &[f],
            &[],
            &[(lb, 4.687019025262079)],
        );
        if info.status == Status::Optimal {
            let x = s.solution()[0] as f64;
            assert!(
                (x - lb).abs() <= 1e-5 * (1.0 + lb),
                "f = {f:e}: x = {x}, expected {lb}"
            );
        }
    }
}

/// Bug 2 (proximal mode, the same loss amplified by `1 / rho`): the LP
/// `min -1e6 x, -3.2816 <= x <= -0.81875` (H = 0) returns `Optimal` with `x = -0.8187256`,
/// above the upper bound by `2.7e-5`; `f = -1e12` gives `x = 0` (violation 0.82). In f32,
/// `f = -1e3` already gives `x = -0.8125` (violation `6e-3`).
#[test]
fn lp_huge_linear_term_violates_bound() {
    let ub = -0.8187526536172153;
    for f in [-1e6, -1e12] {
        let (p, s, info) = solve::<f64>(&[&[0.0]], &[f], &[], &[(-3.281586829555506, ub)]);
        if info.status == Status::Optimal {
            let x = s.solution()[0];
            assert!(
                p.max_violation(s.solution()) <= 1e-9 * (1.0 + ub.abs()),
                "f = {f:e}: x = {x}"
            );
            assert!((x - ub).abs() <= 1e-8, "f = {f:e}: x = {x}, expected {ub}");
        }
    }
    let (p, s, info) = solve::<f32>(&[&[0.0]], &[-1e3], &[], &[(-3.281586829555506, ub)]);
    if info.status == Status::Optimal {
        assert!(
            p.max_violation(s.solution()) <= 1e-5 * (1.0 + ub.abs() as f32),
            "f32: x = {:?}",
            s.solution()
        );
    }
}

/// The 4-variable LP of bug 3 and bug 4.
#[allow(clippy::type_complexity)]
fn lp4() -> ([f64; 4], [([f64; 4], f64, f64); 4], [(f64, f64); 4]) {
    (
        [0.0, 0.0, 2.592998387681932, 2.8081484021980376],
        [
            ([0.0, 0.0, 0.0, 2.735747680944878], -INF, 0.0),
            (
                [
                    -2.210321383651498,
                    -2.9819054657071518,
                    0.0,
                    2.5201160508593174,
                ],
                -1.8409584622964112,
                0.0,
            ),
            ([0.0; 4], 0.0, 0.0),
            (
                [
                    -1.0324321317277474,
                    0.7862111235753177,
                    1.9691890300304253,
                    -2.8179445960992986,
                ],
                -INF,
                1.5598457851642225,
            ),
        ],
        [
            (0.0, 1.554250535572256),
            (-2.905100482888484, 0.0),
            (-0.18783421587121882, 0.0),
            (-2.4552176615448182, 0.0),
        ],
    )
}

/// Bug 3 (f64, LP): a feasible, bounded 4-variable LP (H = 0, 4 rows, boxed variables) ends
/// with `IterationLimit` after 8 working-set changes and all 200 proximal rounds, though its
/// x is feasible and optimal: the rounds never meet `prox_tol = 1e-11` because each round's
/// x carries noise of about `u |f| / rho ~ 1e-10`. Generated LPs (`qp_status.rs`,
/// `linear_program_matches_clarabel`, e.g. seed 901) end the same way in 36 of 40 cases.
/// (Also: `Status::IterationLimit` is documented as "`max_iterations` working-set changes",
/// but here it comes from `max_prox_rounds`.)
#[test]
fn lp_proximal_rounds_do_not_converge_f64() {
    let (f, rows, bounds) = lp4();
    let z = [0.0; 4];
    let h: [&[f64]; 4] = [&z, &z, &z, &z];
    let r: Vec<(&[f64], f64, f64)> = rows.iter().map(|r| (&r.0[..], r.1, r.2)).collect();
    let (_, _, info) = solve::<f64>(&h, &f, &r, &bounds);
    assert_eq!(info.status, Status::Optimal, "{info:?}");
}

/// Bug 4 (f32, the same LP): `Optimal` with row 3 (in the final working set) violated by
/// `6.5e-4` (relative `1.2e-4`, twelve times `primal_tol = 1e-5`).
#[test]
fn lp_optimal_violates_working_row_f32() {
    let (f, rows, bounds) = lp4();
    let z = [0.0; 4];
    let h: [&[f64]; 4] = [&z, &z, &z, &z];
    let r: Vec<(&[f64], f64, f64)> = rows.iter().map(|r| (&r.0[..], r.1, r.2)).collect();
    let (p, s, info) = solve::<f32>(&h, &f, &r, &bounds);
    if info.status == Status::Optimal {
        let v = p.max_violation(s.solution());
        assert!(v <= 1e-5 * (1.0 + 5.0), "violation {v} with status Optimal");
    }
}

/// Bug 5 (f64, warm start): `H = L L'` of rank 4 in 5 variables (the kernel factorises it
/// as positive definite), `x_1..x_4` fixed at 0, `0.31298 <= x_0 <= 2.02`. A cold solve with
/// `f = 0` is right; `solve_warm` after changing `f` to `0.01` keeps the (correct) working set
/// but returns `Optimal`, 0 iterations, `x_0 = 0.3125` — violating its own active lower bound
/// by `4.8e-4` (reported in `max_violation`). A cold solve of the same problem is right.
#[test]
fn warm_start_full_working_set_wrong_x() {
    let l = [
        [
            -0.14760759936278456,
            -2.055467443062351,
            -2.6900230793963713,
            -2.0798527604573285,
        ],
        [0.0, 2.919300102558023, 0.0, -0.7555028010432807],
        [0.0, 0.0, 0.0, 0.008080817817652257],
        [
            0.0,
            2.031346567426447,
            -0.025624733735555977,
            -0.9776983579169113,
        ],
        [-2.1863482620558594, 0.0, 0.0, 0.0],
    ];
    let h: Vec<Vec<f64>> = (0..5)
        .map(|i| {
            (0..5)
                .map(|j| (0..4).map(|k| l[i][k] * l[j][k]).sum())
                .collect()
        })
        .collect();
    let hr: Vec<&[f64]> = h.iter().map(|r| &r[..]).collect();
    let lb0 = 0.3129801473887596;
    let bounds = [
        (lb0, 2.0211778997274443),
        (0.0, 0.0),
        (0.0, 0.0),
        (0.0, 0.0),
        (0.0, 0.0),
    ];
    let (mut p, mut s, info) = solve::<f64>(&hr, &[0.0; 5], &[], &bounds);
    assert_eq!(info.status, Status::Optimal);
    assert!(
        (s.solution()[0] - lb0).abs() < 1e-9,
        "cold: {:?}",
        s.solution()
    );
    for j in 0..5 {
        p.linear_mut()[j] = 0.01;
    }
    let info = s.solve_warm(&p, &Settings::default());
    if info.status == Status::Optimal {
        assert!(
            (s.solution()[0] - lb0).abs() < 1e-9,
            "warm: x = {:?}, max_violation {}",
            s.solution(),
            info.max_violation
        );
    }
}

/// Bug 6 (f32, positive definite, cold): `H = L L'` with a full-rank but moderately
/// ill-conditioned 3x3 `L`, `x_0` fixed at 0, `-2.1899 <= x_1 <= 0`, `-1.6926 <= x_2 <= 0`,
/// `f = (0, 2.01, 1.81)`: `Optimal` with `x_1 = -2.1914`, below its bound by `1.5e-3`.
#[test]
fn f32_optimal_violates_bound() {
    let l = [
        [
            -1.3340074970183156,
            -2.0223208488842688,
            -2.6532647222718757,
        ],
        [0.8083479489056127, -0.5262464485343552, 1.542171430289243],
        [-1.250505291186706, 0.9294227156069214, -2.351687079357396],
    ];
    let h: Vec<Vec<f64>> = (0..3)
        .map(|i| {
            (0..3)
                .map(|j| (0..3).map(|k| l[i][k] * l[j][k]).sum())
                .collect()
        })
        .collect();
    let hr: Vec<&[f64]> = h.iter().map(|r| &r[..]).collect();
    let f = [0.0, 2.010119806134599, 1.8101045770177684];
    let bounds = [
        (0.0, 0.0),
        (-2.1898970054817672, 0.0),
        (-1.6925512882313059, 0.0),
    ];
    let (p, s, info) = solve::<f32>(&hr, &f, &[], &bounds);
    if info.status == Status::Optimal {
        let v = p.max_violation(s.solution());
        assert!(
            v <= 1e-5 * (1.0 + 2.19),
            "violation {v}: x = {:?}",
            s.solution()
        );
    }
}
