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

/// The same problem as [`solve`] builds, for Clarabel (the independent reference).
fn dense(
    h: &[&[f64]],
    f: &[f64],
    rows: &[(&[f64], f64, f64)],
    bounds: &[(f64, f64)],
) -> wbc_host::dense::DenseQp {
    wbc_host::dense::DenseQp {
        name: None,
        n: f.len(),
        h: h.concat(),
        f: f.to_vec(),
        m: rows.len(),
        a: rows.iter().flat_map(|r| r.0.to_vec()).collect(),
        bl: rows.iter().map(|r| r.1).collect(),
        bu: rows.iter().map(|r| r.2).collect(),
        lb: bounds.iter().map(|b| b.0).collect(),
        ub: bounds.iter().map(|b| b.1).collect(),
    }
}

/// Cold in `T`, then warm with `f` moved to `0.9 f + 0.01` (the two solves of
/// `qp_proptest.rs`): both must end `want`.
fn cold_then_warm<T: Real>(
    h: &[&[f64]],
    f: &[f64],
    rows: &[(&[f64], f64, f64)],
    bounds: &[(f64, f64)],
    want: Status,
) {
    let name = core::any::type_name::<T>();
    let (mut p, mut s, info) = solve::<T>(h, f, rows, bounds);
    assert_eq!(info.status, want, "{name} cold: {info:?}");
    for (j, &fj) in f.iter().enumerate() {
        p.linear_mut()[j] = T::c(0.9 * fj + 0.01);
    }
    let info = s.solve_warm(&p, &Settings::default());
    assert_eq!(info.status, want, "{name} warm: {info:?}");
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

/// Bug 7 (f32, `H = I`, `f = 0`, cold and warm; found by `well_scaled_optimal_is_feasible`
/// in CI): 8 variables, 5 rows (one of them zero), infeasible. At the end the bound
/// `x_7 >= -0.891` is a combination of the 7 members with multipliers `|r| ~ 800`
/// (`sum_k |r_k b_k| = 4118`) and misses it by `0.279`. The redundancy test allowed
/// `redundancy_tol (|b| + sum_k |r_k b_k|) = 1e-4 * 4119 = 0.41` in f32, so the bound was
/// set aside as redundant and the solve ended `Inaccurate` (the certificate rejected the
/// point) instead of `Infeasible`. Clarabel (the independent reference) reports it primal
/// infeasible; f64 and f32 must both say `Infeasible`, cold and warm.
#[test]
fn f32_inconsistent_dependent_bound_not_set_aside() {
    let a: [[f64; 8]; 5] = [
        [0.0; 8],
        [
            -2.0378093606524876,
            -2.7691283933662003,
            0.0,
            -0.6796645842559896,
            0.8285578835305817,
            -0.39501032202315095,
            2.9300398912992485,
            1.842191468619136,
        ],
        [0.8747991360732607, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [
            -2.078648250751441,
            0.0,
            0.0,
            0.7210075742296476,
            1.6112699058662279,
            -2.73462907516102,
            0.0,
            1.8749088011692485,
        ],
        [
            2.194751281022708,
            0.8131512141630828,
            0.0,
            -1.9215534985123108,
            -0.14647706664192542,
            -0.9059755481816364,
            1.8627704861780632,
            1.6151381959758364,
        ],
    ];
    let rb = [
        (0.0, 0.0),
        (-2.730786606975344, -0.3764480539512875),
        (-2.4406361497147055, 0.0),
        (0.0, 0.47049378997215713),
        (-2.684750277830612, 0.0),
    ];
    let vb = [
        (-INF, -2.5264249819130633),
        (0.0, 0.5476803743207393),
        (0.0, 0.0),
        (-2.550288114477107, 0.0),
        (-1.759240613714385, 0.0),
        (-INF, 0.0),
        (-0.9818472521628838, 0.0),
        (-0.8910369482154861, 0.0),
    ];
    let eye: Vec<Vec<f64>> = (0..8)
        .map(|i| (0..8).map(|j| if i == j { 1.0 } else { 0.0 }).collect())
        .collect();
    let h: Vec<&[f64]> = eye.iter().map(|r| r.as_slice()).collect();
    let rows: Vec<(&[f64], f64, f64)> = (0..5).map(|i| (&a[i][..], rb[i].0, rb[i].1)).collect();
    let reference = wbc_host::clarabel_qp::solve(&dense(&h, &[0.0; 8], &rows, &vb));
    assert_eq!(reference.status, "infeasible", "{}", reference.message);
    cold_then_warm::<f64>(&h, &[0.0; 8], &rows, &vb, Status::Infeasible);
    cold_then_warm::<f32>(&h, &[0.0; 8], &rows, &vb, Status::Infeasible);
}

/// Bug 8 (f32, an LP, cold and warm; found by `valid_convex_data` with a random seed): 8
/// variables, 7 rows, infeasible by a small gap. At the end row 4 (`>= -1.0263`) is a
/// combination of the 8 members with `sum_k |r_k b_k| = 192` and misses it by `7.3e-4`
/// (f64: `7.2e-4`). With the round-off allowance of the combination at `16 n eps` of that sum
/// (`2.9e-3` in f32) the row was set aside and the solve ended `Inaccurate`; the sum's own
/// bound, `q eps` of it (`1.8e-4`), separates the two. Clarabel reports it primal infeasible.
#[test]
fn f32_lp_small_gap_is_infeasible() {
    let a: [[f64; 8]; 7] = [
        [
            -1.0114691764715604,
            1.4632549561553914,
            -2.808408205863869,
            0.37947066778256505,
            0.009218338057217874,
            -1.7963199771931446,
            1.7869632927323345,
            0.0,
        ],
        [
            -1.6547813084065355,
            0.0,
            0.0,
            -2.733934285734167,
            -0.0757592122125987,
            0.0,
            0.18269659711116387,
            0.0,
        ],
        [
            2.459100276369581,
            -1.6544338053723302,
            -2.79411236929699,
            1.549143886515983,
            -2.2300639108335654,
            -0.4768317354252432,
            0.04871055946181808,
            -0.6119246747434707,
        ],
        [
            -1.6153105922345072,
            -1.9780177155322356,
            -2.8679458998494645,
            1.6914687174108982,
            0.0,
            -0.6817191334967398,
            -0.3196713606995201,
            0.0,
        ],
        [
            -0.11818295241220649,
            0.0,
            0.7697344068126009,
            -2.9166661099599325,
            0.0,
            -1.4231941188890902,
            -1.564368591099586,
            0.5353286035425767,
        ],
        [0.0; 8],
        [
            0.8682157810456594,
            0.0,
            0.0,
            2.563761321562462,
            0.0,
            0.8707681975535799,
            -1.9356543180720827,
            1.8104540967503289,
        ],
    ];
    let rb = [
        (0.0, 2.431172031521759),
        (-1.823317668982797, -1.0103883433824794),
        (-2.059342402924363, 0.0),
        (-0.027188477884320585, INF),
        (-1.0262627384098681, INF),
        (0.0, INF),
        (0.0, 1.8379207992908744),
    ];
    let vb = [
        (0.0, 1.8476042291206818),
        (0.05995792026123919, 2.855089887591634),
        (-2.6125420252764187, 0.0),
        (0.0, 0.06394526598607765),
        (0.0, 2.844784097914032),
        (-1.1417286781775007, 0.0),
        (0.0, INF),
        (1.6887712269954995, INF),
    ];
    let f = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.021110771682215233, 0.0];
    let zero = [[0.0; 8]; 8];
    let h: Vec<&[f64]> = zero.iter().map(|r| &r[..]).collect();
    let rows: Vec<(&[f64], f64, f64)> = (0..7).map(|i| (&a[i][..], rb[i].0, rb[i].1)).collect();
    let reference = wbc_host::clarabel_qp::solve(&dense(&h, &f, &rows, &vb));
    assert_eq!(reference.status, "infeasible", "{}", reference.message);
    cold_then_warm::<f64>(&h, &f, &rows, &vb, Status::Infeasible);
    cold_then_warm::<f32>(&h, &f, &rows, &vb, Status::Infeasible);
}

/// Bug 9 (f64, an LP; found by `optimal_is_feasible_arbitrary` with a random seed):
/// `min 0.01 x, -6.9 <= x <= 0, 0 <= 1e-300 x <= 1.94`, i.e. `x >= 0`: `x* = 0`. The row's
/// squared norm underflows to 0, so it was taken for a zero row and set aside, and the solver
/// returned `Optimal` at `x = -6.9`. Now such a row is refused
/// ([`InputErrorKind::TooSmall`](wbc_kernel::qp::InputErrorKind)); one just above the
/// threshold (`1e-140`, squares `1e-280`) is solved, to the closed form `x* = 0`.
#[test]
fn row_with_underflowing_norm_is_refused() {
    use wbc_kernel::qp::InputErrorKind;
    let bounds = [(-6.899585839346293, 0.0)];
    let (_, _, info) = solve::<f64>(&[&[0.0]], &[0.01], &[(&[1e-300], 0.0, 1.94)], &bounds);
    match info.status {
        Status::InvalidInput(e) => {
            assert_eq!(
                (e.field, e.index, e.kind),
                ("A", 0, InputErrorKind::TooSmall)
            )
        }
        other => panic!("expected a TooSmall refusal, got {other:?}"),
    }
    let (_, s, info) = solve::<f64>(&[&[0.0]], &[0.01], &[(&[1e-140], 0.0, 1.94)], &bounds);
    assert_eq!(info.status, Status::Optimal, "{info:?}");
    assert_eq!(s.solution()[0], 0.0, "{info:?}");
}

/// Bug 10 (f32, strictly convex, cold and warm; found by `well_scaled_optimal_is_feasible`
/// with a random seed): 7 variables, 2 rows, infeasible. Rows 0 and 1 restricted to `x_0`,
/// `x_6` are nearly parallel (`det / (|r_0| |r_1|) = 3.6e-3`); with `x_1` at its bound they
/// give `x_6 = -4282`, past its bound `-1.55`, whose normal is then exactly dependent on the
/// three members. f32 computed its `d_2` at `4.9e-5` of `||d||` (the near-parallel member,
/// added at `1.2e-3` of its norm, amplifies round-off about 830-fold), above the fixed
/// `dependency_tol`, stepped `1.4e9` along a variable in no row and returned `Optimal` with a
/// member row violated by `2.0`, which the certificate excused at that `||x||_inf`. Now the
/// dependency test includes the working set's amplification, the certificate's floor is each
/// row's own terms, and both precisions find the Farkas certificate Clarabel agrees with.
#[test]
fn f32_dependent_bound_after_near_parallel_rows() {
    let h: [[f64; 7]; 7] = [
        [
            1.4868822137675197,
            -0.23726876923389326,
            -0.5936705081361031,
            0.0,
            -0.06832443918867326,
            0.0,
            0.0745167185656977,
        ],
        [
            -0.23726876923389326,
            1.412568902143962,
            0.2573711266047698,
            0.0,
            0.033296052179538356,
            0.0,
            -0.03631369066579564,
        ],
        [
            -0.5936705081361031,
            0.2573711266047698,
            1.7273159019952924,
            0.0,
            0.08331009715343982,
            0.0,
            -0.09086053448782588,
        ],
        [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
        [
            -0.06832443918867326,
            0.033296052179538356,
            0.08331009715343982,
            0.0,
            1.4966470184296166,
            0.0,
            -0.01045697062290415,
        ],
        [0.0, 0.0, 0.0, 0.0, 0.0, 1.1723261065471358, 0.0],
        [
            0.0745167185656977,
            -0.03631369066579564,
            -0.09086053448782588,
            0.0,
            -0.01045697062290415,
            0.0,
            1.01140469129655,
        ],
    ];
    let f = [0.0; 7];
    let a: [[f64; 7]; 2] = [
        [
            -2.047742141606852,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            -0.29766996350332897,
        ],
        [
            -0.4128820143193846,
            1.4742629314884397,
            0.0,
            0.0,
            0.0,
            0.0,
            -0.059570849205599935,
        ],
    ];
    let rows = [(&a[0][..], 0.0, 0.6081398760206197), (&a[1][..], 0.0, 0.0)];
    let bounds = [
        (-0.21388209254446938, INF),
        (1.3003660389184215, 2.073299335760224),
        (0.0, 0.0),
        (0.0, 0.0),
        (-INF, 0.0),
        (0.0, 0.0),
        (-1.5526005959171887, 0.0),
    ];
    let h: Vec<&[f64]> = h.iter().map(|r| &r[..]).collect();
    let reference = wbc_host::clarabel_qp::solve(&dense(&h, &f, &rows, &bounds));
    assert_eq!(reference.status, "infeasible", "{}", reference.message);
    cold_then_warm::<f64>(&h, &f, &rows, &bounds, Status::Infeasible);
    cold_then_warm::<f32>(&h, &f, &rows, &bounds, Status::Infeasible);
}

/// Bug 11 (f32, LPs, cold and warm; found by `optimal_is_feasible_arbitrary` with a random
/// seed): a row whose far side is nearly infinite. `min 0.01 x, x >= -7.2,
/// -4.77 x in [-1e15, 0]` (so `x >= 0`, `x* = 0`) and `min 0.01 x, x >= 0,
/// -4.77 x in [-1e15, -3.74]` (`x* = 3.74 / 4.77`). The far side set the data's scale of x
/// to `2e14`, and the tolerances of the near side (the sides' round-off, `16 n eps 1e15`, and
/// a set-aside row's `redundancy_tol` of both sides) grew with it: f32 returned `Optimal` at
/// `x = -7.2` (violation `34`) and at `x = 0` (violation `3.7`). Now they are measured at the
/// answer's `||x||_inf` and the variables' bounds, and at the side itself. Closed forms.
#[test]
fn far_row_side_does_not_excuse_the_near_one() {
    fn check<T: Real>(lo: f64, hi: f64, lb: f64, want: f64) {
        let name = core::any::type_name::<T>();
        let a = [-4.771110475518541];
        let rows = [(&a[..], lo, hi)];
        let (mut p, mut s, info) = solve::<T>(&[&[0.0]], &[0.01], &rows, &[(lb, INF)]);
        let x = s.solution()[0].to_f64();
        assert_eq!(info.status, Status::Optimal, "{name} cold: {info:?}");
        // f32's relative round-off, a few ulps of the answer and of the row's value.
        assert!(
            (x - want).abs() <= 1e-6 * (1.0 + want.abs()),
            "{name} cold: x = {x}"
        );
        p.linear_mut()[0] = T::c(0.019);
        let info = s.solve_warm(&p, &Settings::default());
        let x = s.solution()[0].to_f64();
        assert_eq!(info.status, Status::Optimal, "{name} warm: {info:?}");
        assert!(
            (x - want).abs() <= 1e-6 * (1.0 + want.abs()),
            "{name} warm: x = {x}"
        );
    }
    let near = -3.741952015236041;
    let want = near / -4.771110475518541;
    check::<f64>(-1e15, 0.0, -7.2081940880678435, 0.0);
    check::<f32>(-1e15, 0.0, -7.2081940880678435, 0.0);
    check::<f64>(-1e15, near, 0.0, want);
    check::<f32>(-1e15, near, 0.0, want);
}

/// Bug 12 (f64, an LP; found by `optimal_is_feasible_arbitrary` with a random seed): a
/// variable bound far out, `-1e50 <= x_1 <= -2.0055`, and an equality `5.087 x_1 = 0`:
/// infeasible (the bound's normal is the row's over `5.087`, a Farkas certificate in closed
/// form). The round-off floor of the redundancy test was measured at the largest variable
/// bound (`16 n eps 1e50`), the bound was set aside and the solver returned `Optimal` at
/// `x_1 = 0`. With the equality on `x_0` instead the problem is feasible: `x_0 = 0`, `x_1` in
/// its bounds. f32 with `-1e12` (f32 refuses `1e50`, beyond its `max_abs_input`).
#[test]
fn far_variable_bound_does_not_excuse_an_inconsistent_equality() {
    fn check<T: Real>(far: f64) {
        let name = core::any::type_name::<T>();
        let bounds = [(-2.6852371627609273, 0.0), (far, -2.005531236504035)];
        let zero: [&[f64]; 2] = [&[0.0, 0.0], &[0.0, 0.0]];
        let on_x1 = [0.0, 5.087274605118903];
        let (_, _, info) = solve::<T>(&zero, &[0.0, 0.0], &[(&on_x1[..], 0.0, 0.0)], &bounds);
        assert_eq!(info.status, Status::Infeasible, "{name}: {info:?}");
        let on_x0 = [5.087274605118903, 0.0];
        let (_, s, info) = solve::<T>(&zero, &[0.0, 0.0], &[(&on_x0[..], 0.0, 0.0)], &bounds);
        assert_eq!(info.status, Status::Optimal, "{name}: {info:?}");
        let x = s.solution();
        assert!(x[0].to_f64().abs() <= 1e-12, "{name}: x = {x:?}");
        let x1 = x[1].to_f64();
        assert!(
            far <= x1 && x1 <= -2.005531236504035 * (1.0 - 1e-6),
            "{name}: x = {x:?}"
        );
    }
    check::<f64>(-1e50);
    check::<f32>(-1e12);
}

/// Bug 13 (f32, an LP, cold; found by `optimal_is_feasible_arbitrary` with a random seed):
/// `min -4.63 x_1, 0.1355 <= x_0 <= 1e15, x_1 >= 0, 7.787 x_0 + 9.986 x_1 in [-3.22, 0]`:
/// infeasible (the row is at least `7.787 * 0.1355 = 1.055` on the box, closed form). With
/// the row in the working set, f32 returned `Optimal` at `x = (0.1355, 0)`, the row violated
/// by `1.055`: the certificate measured a member's round-off at `xref = 1e15`, which the far
/// bound sets. Now at the member's own side and the data's scale without that bound, so the
/// point fails the certificate; f64 (and f32 from a warm start) prove infeasibility.
#[test]
fn far_bound_does_not_excuse_a_member_row() {
    fn run<T: Real>() -> (Status, Status) {
        let a = [7.787402132456731, 9.986436511990588];
        let rows = [(&a[..], -3.224142499847529, 0.0)];
        let bounds = [(0.1354651265762513, 1e15), (0.0, INF)];
        let zero: [&[f64]; 2] = [&[0.0, 0.0], &[0.0, 0.0]];
        let (mut p, mut s, cold) = solve::<T>(&zero, &[0.0, -4.631423265647325], &rows, &bounds);
        p.linear_mut()[1] = T::c(0.9 * -4.631423265647325 + 0.01);
        let warm = s.solve_warm(&p, &Settings::default());
        (cold.status, warm.status)
    }
    assert_eq!(run::<f64>(), (Status::Infeasible, Status::Infeasible));
    let (cold, warm) = run::<f32>();
    // Never `Optimal`; f32's cold path cannot certify its point and says so.
    assert!(
        matches!(cold, Status::Infeasible | Status::Inaccurate),
        "{cold:?}"
    );
    assert_eq!(warm, Status::Infeasible);
}

/// Bug 14 (f32, LPs over cones, cold; found by `valid_convex_data` with random seeds): every
/// finite side is 0, so the data give no scale of `x`. `min 2.25 x, -0.155 x <= 0`
/// (`x* = 0`) ended at `x = 1e-13` from its proximal steps of `|f| / rho = 1e3`, and the
/// certificate, measuring round-off at a scale of 0, called it `Inaccurate`. Now such data
/// take the proximal rounds' own scale. Closed form: `x* = 0`, in both precisions.
#[test]
fn lp_over_a_cone_is_certified() {
    fn check<T: Real>() {
        let name = core::any::type_name::<T>();
        let a = [-0.15530033304279178];
        let rows = [(&a[..], -INF, 0.0)];
        let (_, s, info) = solve::<T>(&[&[0.0]], &[2.2498077120637543], &rows, &[(-INF, INF)]);
        assert_eq!(info.status, Status::Optimal, "{name}: {info:?}");
        // Within the round-off of the proximal steps, `eps |f| / rho` (`rho = prox_rho |f|`
        // for an LP without a scale), with a factor 16 for the few operations of a step:
        // what the certificate may accept, `2e-3` in f32, `4e-9` in f64.
        let rho = Settings::<T>::default().prox_rho.to_f64();
        let bound = 16.0 * T::EPSILON.to_f64() / rho;
        let x = s.solution()[0].to_f64();
        assert!(x.abs() <= bound, "{name}: x = {x}, bound {bound}");
    }
    check::<f64>();
    check::<f32>();
}
