//! The settings structs: per-type defaults chosen through `Real`.

use wbc_kernel::qp::{QpProblem, QpSolver, Settings, Status};
use wbc_kernel::report::WbcSettings;
use wbc_kernel::Real;

/// `Real::pick` returns its first argument for `f64` and its second (rounded) for `f32`, and
/// the defaults of both settings structs follow it (one field per struct checked against the
/// documented values of each column).
#[test]
fn defaults_are_picked_per_type() {
    assert!(!f64::SINGLE && f32::SINGLE);
    assert_eq!(f64::pick(1.0, 2.0), 1.0);
    assert_eq!(f32::pick(1.0, 2.0), 2.0f32);
    assert_eq!((f64::name(), f32::name()), ("f64", "f32"));
    assert_eq!(Settings::<f64>::default().primal_tol, 1e-9);
    assert_eq!(Settings::<f32>::default().primal_tol, 1e-5f32);
    assert_eq!(WbcSettings::<f64>::default().rank_tol, 1e-9);
    assert_eq!(WbcSettings::<f32>::default().rank_tol, 1e-5f32);
}

/// The tolerances that were literals in the solver (`T::c(1e-6)`, `T::c(1e-9)` twice,
/// `T::c(1e6)`, `REFINE_PASSES = 4`) are settings now, with the same values in both types, so
/// that no result changed.
#[test]
fn former_literals_keep_their_values() {
    fn check<T: Real>() {
        let s = Settings::<T>::default();
        assert_eq!(s.ray_step_tol, T::c(1e-6));
        assert_eq!(s.ray_slope_tol, T::c(1e-9));
        assert_eq!(s.ray_extrapolation, T::c(1e6));
        assert_eq!(s.refine_passes, 4);
    }
    check::<f64>();
    check::<f32>();
}

/// `min -x0 - x1/2  s.t.  x0 + 0.3 x1 <= 1e8,  0 <= x1 <= 1` (H = 0, proximal rounds): the
/// proximal steps run along `x0` until the row blocks them, and the optimum is
/// `x = (1e8 - 0.3, 1)`.
fn far_row_lp(s: &Settings<f64>) -> (Status, u32, [f64; 2]) {
    let mut p = QpProblem::<f64, 2, 1>::new(2, 1).unwrap();
    p.linear_mut()[0] = -1.0;
    p.linear_mut()[1] = -0.5;
    p.set_row(0, &[1.0, 0.3], f64::NEG_INFINITY, 1e8).unwrap();
    p.set_var_bounds(1, 0.0, 1.0).unwrap();
    let mut solver = QpSolver::<f64, 2, 1>::new();
    let info = solver.solve(&p, s);
    let x = solver.solution();
    (info.status, info.prox_rounds, [x[0], x[1]])
}

/// The solver reads the ray settings: on `far_row_lp` the defaults find the optimum; a
/// `ray_slope_tol` of 0.99 takes the blocking row (slope `|a'd| / (||d|| ||a||) = 0.96`) for
/// parallel to the ray, which is then unblocked and certified `Unbounded`; with
/// `ray_step_tol = 0` only bit-identical steps count as a ray, and one more round is needed
/// (4 and 5 rounds, measured: the counts are exact for this problem).
#[test]
fn solver_reads_the_ray_settings() {
    let d = Settings::<f64>::default();
    let (st, rounds, x) = far_row_lp(&d);
    assert_eq!(st, Status::Optimal);
    // The optimum to f64 rounding of 1e8 (ulp 1.5e-8) and the default primal_tol 1e-9
    // relative to the bound 1e8.
    assert!(
        (x[0] - (1e8 - 0.3)).abs() <= 1e-6 && (x[1] - 1.0).abs() <= 1e-9,
        "{x:?}"
    );
    assert_eq!(rounds, 4);
    let loose = Settings {
        ray_slope_tol: 0.99,
        ..d
    };
    assert_eq!(far_row_lp(&loose).0, Status::Unbounded);
    let exact = Settings {
        ray_step_tol: 0.0,
        ..d
    };
    let (st, rounds, _) = far_row_lp(&exact);
    assert_eq!((st, rounds), (Status::Optimal, 5));
}
