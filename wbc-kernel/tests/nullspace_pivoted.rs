//! `NullspaceBasis::eliminate_pivoted` (all hard equalities at once when each row owns a pivot
//! column, as the dynamics `[M, -I]` do) against the row-by-row Householder elimination it
//! replaces, which is the independent reference here: both must give the same nullspace (the
//! same projector `N N'`, whatever rotation of the basis each picks) and the same minimum-norm
//! `x*`; and the formulations built on them must give the same solutions.
//!
//! Tolerances: the random rows below have pivots `|d| in [0.5, 2]` and other entries in
//! `[-2, 2]`, so `|D^-1 E_F|_F <= 4 sqrt(m (n - m)) = 16` and `cond(Z) <= 17`. Modified
//! Gram-Schmidt and Householder both lose at most a small multiple of `n cond u`
//! (`8 * 17 * u`): about `1.5e-14` in f64 and `8e-6` in f32. The bounds are `1e-12` (f64)
//! and `1e-4` (f32), a factor of ten above that.

use nalgebra::{SMatrix, SVector};
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use wbc_kernel::hqp::HqpNullspace;
use wbc_kernel::nullspace::NullspaceBasis;
use wbc_kernel::qp::Status;
use wbc_kernel::report::WbcSettings;
use wbc_kernel::tasks::TaskStack;
use wbc_kernel::wqp::Wqp;
use wbc_kernel::Real;

const N: usize = 8;

/// `m` rows over `nx` variables, row `k` with its own pivot column (a random permutation),
/// and right sides.
fn structured(rng: &mut SmallRng, m: usize, nx: usize) -> ([[f64; N]; N], [f64; N]) {
    let mut cols: Vec<usize> = (0..nx).collect();
    for i in (1..nx).rev() {
        cols.swap(i, rng.random_range(0..=i));
    }
    let pivots = &cols[..m];
    let mut rows = [[0.0; N]; N];
    let mut rhs = [0.0; N];
    for k in 0..m {
        for j in 0..nx {
            if !pivots.contains(&j) {
                rows[k][j] = rng.random_range(-2.0..2.0);
            }
        }
        let d: f64 = rng.random_range(0.5..2.0);
        rows[k][pivots[k]] = if rng.random_bool(0.5) { d } else { -d };
        rhs[k] = rng.random_range(-3.0..3.0);
    }
    (rows, rhs)
}

/// The row source `eliminate_pivoted` reads: the first `m` rows, `None` beyond.
fn rows_of<'a, T: Real>(
    rows: &'a [[T; N]; N],
    rhs: &'a [T; N],
    m: usize,
) -> impl Fn(usize) -> Option<(&'a [T; N], T)> {
    move |k| (k < m).then(|| (&rows[k], rhs[k]))
}

fn cast<T: Real>(rows: &[[f64; N]; N], rhs: &[f64; N]) -> ([[T; N]; N], [T; N]) {
    (rows.map(|r| r.map(T::c)), rhs.map(T::c))
}

/// The basis as a dense `nx x dim` matrix (columns beyond `dim` zero).
fn dense<T: Real>(b: &NullspaceBasis<T, N>, nx: usize) -> SMatrix<f64, N, N> {
    let mut out = SMatrix::<f64, N, N>::zeros();
    for i in 0..nx {
        for j in 0..b.dim() {
            out[(i, j)] = b.get(i, j).unwrap().to_f64();
        }
    }
    out
}

/// Both eliminations of the same rows; returns the largest of: projector difference, `x`
/// difference, `|N'N - I|`, `|E N|`, `|E x - b|` (all max-abs).
fn compare<T: Real>(rows: &[[f64; N]; N], rhs: &[f64; N], m: usize, nx: usize) -> f64 {
    let (r, b) = cast::<T>(rows, rhs);
    let tol = T::pick(1e-9, 1e-5);
    let mut piv = NullspaceBasis::<T, N>::identity(nx).unwrap();
    let mut xp = SVector::<T, N>::zeros();
    assert!(
        piv.eliminate_pivoted(m, rows_of(&r, &b, m), tol, &mut xp),
        "pivot structure not taken"
    );
    let mut hh = NullspaceBasis::<T, N>::identity(nx).unwrap();
    let mut xh = SVector::<T, N>::zeros();
    for k in 0..m {
        let e = b[k] - (0..nx).fold(T::zero(), |a, j| a + r[k][j] * xh[j]);
        assert!(hh.eliminate(&r[k][..nx], tol, Some((e, &mut xh))));
    }
    assert_eq!(piv.dim(), nx - m);
    assert_eq!(hh.dim(), nx - m);
    let (np, nh) = (dense(&piv, nx), dense(&hh, nx));
    let proj = (np * np.transpose() - nh * nh.transpose()).abs().max();
    let mut gram = np.transpose() * np;
    for j in 0..nx - m {
        gram[(j, j)] -= 1.0;
    }
    let orth = gram.abs().max();
    let e = SMatrix::<f64, N, N>::from_fn(|i, j| if i < m { rows[i][j] } else { 0.0 });
    let en = (e * np).abs().max();
    let xp64 = xp.map(|v| v.to_f64());
    let dx = (xp64 - xh.map(|v| v.to_f64())).abs().max();
    let res = (0..m)
        .map(|k| ((e * xp64)[k] - rhs[k]).abs())
        .fold(0.0, f64::max);
    [proj, dx, orth, en, res].into_iter().fold(0.0, f64::max)
}

#[test]
fn same_nullspace_and_solution_as_row_by_row_f64_and_f32() {
    let mut rng = SmallRng::seed_from_u64(11);
    for case in 0..200 {
        let nx = rng.random_range(2..=N);
        let m = rng.random_range(1..nx);
        let (rows, rhs) = structured(&mut rng, m, nx);
        let e64 = compare::<f64>(&rows, &rhs, m, nx);
        assert!(e64 <= 1e-12, "case {case} (m {m}, nx {nx}): f64 {e64:e}");
        let e32 = compare::<f32>(&rows, &rhs, m, nx);
        assert!(e32 <= 1e-4, "case {case} (m {m}, nx {nx}): f32 {e32:e}");
    }
}

/// Where the structure is missing, too weak or too badly scaled, nothing is eliminated: the
/// basis is the full space again and `x` untouched, for the caller's row-by-row path.
#[test]
fn declines_rows_it_cannot_take_and_leaves_the_full_space() {
    let x_before = SVector::<f64, N>::from_element(7.0);
    let check = |rows: [[f64; N]; N], m: usize, tol: f64| {
        let mut b = NullspaceBasis::<f64, N>::identity(3).unwrap();
        let mut x = x_before;
        assert!(!b.eliminate_pivoted(m, rows_of(&rows, &[1.0; N], m), tol, &mut x));
        assert_eq!(b.dim(), 3);
        assert_eq!(
            dense(&b, 3),
            dense(&NullspaceBasis::<f64, N>::identity(3).unwrap(), 3)
        );
        assert_eq!(x, x_before);
    };
    let mut pad = [[0.0; N]; N];
    // No column is any one row's own: [1 1 0], [1 1 0] (a repeated row) and [1 1 1].
    pad[0][..3].copy_from_slice(&[1.0, 1.0, 0.0]);
    pad[1][..3].copy_from_slice(&[1.0, 1.0, 0.0]);
    check(pad, 2, 1e-9);
    pad[1][..3].copy_from_slice(&[1.0, 1.0, 1.0]);
    pad[0][2] = 1.0;
    check(pad, 2, 1e-9);
    // An own column whose entry fails the rank test (|d| <= tol max(1, |c|)).
    let mut weak = [[0.0; N]; N];
    weak[0][..3].copy_from_slice(&[0.0, 0.0, 1e-12]);
    check(weak, 1, 1e-9);
    // More rows than variables.
    check([[1.0; N]; N], 4, 1e-9);
    // Too badly scaled for f32: [1e4 1 0], [1 0 1] pass the rank test (pivots 1 against row
    // norms 1e4 and 1.4: 1 > 1e-5 * 1e4) but D^-1 E_F has an entry of 1e4, so
    // cond(Z) u = 6e-4 > rank_tol = 1e-5.
    let mut rows = [[0.0f64; N]; N];
    rows[0][..3].copy_from_slice(&[1e4, 1.0, 0.0]);
    rows[1][..3].copy_from_slice(&[1.0, 0.0, 1.0]);
    let (r32, b32) = cast::<f32>(&rows, &[1.0; N]);
    let mut b = NullspaceBasis::<f32, N>::identity(3).unwrap();
    let mut x = SVector::<f32, N>::zeros();
    assert!(!b.eliminate_pivoted(2, rows_of(&r32, &b32, 2), 1e-5, &mut x));
    assert_eq!(b.dim(), 3);
    assert_eq!(
        dense(&b, 3),
        dense(&NullspaceBasis::<f64, N>::identity(3).unwrap(), 3)
    );
    // ... while f64 takes the same rows (1e4 u = 1e-12 <= 1e-9), as accurately as
    // n cond(Z) u = 3 * 1e4 * 1.1e-16 = 3.3e-12 allows (bound ten times that).
    let e = compare::<f64>(&rows, &[1.0; N], 2, 3);
    assert!(e <= 3.3e-11, "{e:e}");
    // Not from the full space: after a row-by-row elimination.
    let mut b = NullspaceBasis::<f64, N>::identity(3).unwrap();
    let mut x = SVector::<f64, N>::zeros();
    assert!(b.eliminate(&[1.0, 0.0, 0.0], 1e-9, None));
    let mut one = [[0.0; N]; N];
    one[0][1] = 1.0;
    assert!(!b.eliminate_pivoted(1, rows_of(&one, &[1.0; N], 1), 1e-9, &mut x));
    assert_eq!(b.dim(), 2);
}

type Ts = TaskStack<f64, N, 16, 8, 2>;

/// The same hard equalities in the pivoted form and with row 0 added to every other row (the
/// same affine set, but no column is row 0's own any more, so the formulations take the
/// row-by-row path), one task level of random rows, a posture level, and bounds.
fn stacks(rng: &mut SmallRng) -> (Ts, Ts) {
    let (m, nx) = (4, N);
    let (rows, rhs) = structured(rng, m, nx);
    let mut mixed = rows;
    let mut mixed_rhs = rhs;
    for k in 1..m {
        for j in 0..nx {
            mixed[k][j] += rows[0][j];
        }
        mixed_rhs[k] += rhs[0];
    }
    let tasks: Vec<([f64; N], f64)> = (0..3)
        .map(|_| {
            let mut a = [0.0; N];
            for v in a.iter_mut() {
                *v = rng.random_range(-1.0..1.0);
            }
            (a, rng.random_range(-1.0..1.0))
        })
        .collect();
    let build = |hard: &[[f64; N]; N], b: &[f64; N]| {
        let mut ts = Ts::new(nx).unwrap();
        for k in 0..m {
            let c = SMatrix::<f64, 1, N>::from_row_slice(&hard[k]);
            let d = SVector::<f64, 1>::new(b[k]);
            ts.add_hard(&c, &d, &d).unwrap();
        }
        for j in 0..nx {
            ts.set_bounds(j, -1.5, 1.5).unwrap();
        }
        ts.begin_level().unwrap();
        for (a, b) in &tasks {
            let a = SMatrix::<f64, 1, N>::from_row_slice(a);
            ts.add_task(&a, &SVector::<f64, 1>::new(*b), 1.0).unwrap();
        }
        ts.begin_level().unwrap();
        ts.add_task(
            &SMatrix::<f64, N, N>::identity(),
            &SVector::<f64, N>::zeros(),
            1e-2,
        )
        .unwrap();
        ts
    };
    (build(&rows, &rhs), build(&mixed, &mixed_rhs))
}

/// Both formulations give the same `x` (to `1e-7`: the QPs are the same up to a rotation of
/// `u` and round-off of order `cond * u`, which the solver's `1e-9`-level tolerances can turn
/// into differences of the active set's resolution; `1e-7` is well inside what a changed
/// active set would cost at this scale, ~1e-2) or the same non-optimal status.
#[test]
fn formulations_agree_with_and_without_the_pivot_structure() {
    let mut rng = SmallRng::seed_from_u64(5);
    let s = WbcSettings::default();
    let mut optimal = 0;
    for case in 0..100 {
        let (piv, mixed) = stacks(&mut rng);
        let mut w1 = Wqp::<f64, N, 8, 16>::new();
        let mut w2 = Wqp::<f64, N, 8, 16>::new();
        let (r1, r2) = (w1.solve(&piv, &s, false), w2.solve(&mixed, &s, false));
        assert_eq!(r1.status, r2.status, "case {case}: WQP");
        let mut h1 = HqpNullspace::<f64, N, 8, 16, 2>::new();
        let mut h2 = HqpNullspace::<f64, N, 8, 16, 2>::new();
        let (q1, q2) = (h1.solve(&piv, &s, false), h2.solve(&mixed, &s, false));
        assert_eq!(q1.status, q2.status, "case {case}: HQP");
        if r1.status == Status::Optimal && q1.status == Status::Optimal {
            optimal += 1;
            for (a, b) in [
                (w1.solution(), w2.solution()),
                (h1.solution(), h2.solution()),
            ] {
                let d = a
                    .iter()
                    .zip(b)
                    .map(|(x, y)| (x - y).abs())
                    .fold(0.0, f64::max);
                assert!(d <= 1e-7, "case {case}: {d:e}");
            }
        }
    }
    // Bounds of 1.5 on unit-scale data: most draws are feasible; the comparison must not be
    // vacuous.
    assert!(optimal >= 30, "only {optimal} optimal draws");
}
