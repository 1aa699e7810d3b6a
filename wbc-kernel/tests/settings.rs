//! The settings structs: per-type defaults chosen through `Real`.

use wbc_kernel::qp::{InputErrorKind, QpProblem, QpSolver, Settings, Status};
use wbc_kernel::report::WbcSettings;
use wbc_kernel::Real;

/// `Real::pick` returns its first argument for `f64` and its second (rounded) for `f32`, and
/// the defaults of both settings structs follow it (one field per struct checked against the
/// documented values of each column).
#[test]
fn defaults_are_picked_per_type() {
    assert_eq!((f64::SINGLE, f32::SINGLE), (false, true));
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
        assert_eq!(s.kkt_tol, T::pick(1e-8, 1e-4));
    }
    check::<f64>();
    check::<f32>();
}

/// `min -x0 + x1^2/2 - x1/2  s.t.  x0 + 0.3 x1 <= 1e20,  0 <= x1 <= 1` (`H = diag(0, 1)`,
/// semidefinite: proximal rounds): the rounds run along `x0` until the row blocks them; on the
/// row, `x1` minimises `x1^2/2 - 0.2 x1`, so the optimum is `x = (1e20 - 0.06, 0.2)`.
fn far_row_qp(s: &Settings<f64>) -> (Status, [f64; 2]) {
    let mut p = QpProblem::<f64, 2, 1>::new(2, 1).unwrap();
    p.linear_mut()[0] = -1.0;
    p.linear_mut()[1] = -0.5;
    p.set_hessian_sym(1, 1, 1.0).unwrap();
    p.set_row(0, &[1.0, 0.3], f64::NEG_INFINITY, 1e20).unwrap();
    p.set_var_bounds(1, 0.0, 1.0).unwrap();
    let mut solver = QpSolver::<f64, 2, 1>::new();
    let info = solver.solve(&p, s);
    let x = solver.solution();
    (info.status, [x[0], x[1]])
}

/// The solver reads the ray settings: on `far_row_qp` the defaults find the optimum; a
/// `ray_slope_tol` of 0.99 takes the blocking row (slope `|a'd| / (||d|| ||a||) = 0.96`) for
/// parallel to the ray, which is then unblocked, of zero curvature and descending, and so
/// certified `Unbounded`. (The other two ray settings do not change this outcome: the
/// adaptive proximal weight reaches the far row without the ray's extrapolation.)
#[test]
fn solver_reads_the_ray_settings() {
    let d = Settings::<f64>::default();
    let (st, x) = far_row_qp(&d);
    assert_eq!(st, Status::Optimal);
    // x0 to a few ulps of 1e20 (ulp 16384); x1 to 1e-6, far above what the stationarity
    // test (prox_tol 1e-11 of terms of size 1) leaves in it.
    assert!(
        (x[0] - 1e20).abs() <= 4.0 * 16384.0 && (x[1] - 0.2).abs() <= 1e-6,
        "{x:?}"
    );
    let loose = Settings {
        ray_slope_tol: 0.99,
        ..d
    };
    assert_eq!(far_row_qp(&loose).0, Status::Unbounded);
}

/// One bad value per field: `(field name, a copy of the defaults with that field broken)`.
/// Each is outside the range `Settings::validate` documents: negative, NaN or infinite
/// tolerances, zero limits, fractions of 1 or more, a non-positive weight or limit.
fn broken<T: Real>() -> Vec<(&'static str, Settings<T>)> {
    let d = Settings::<T>::default();
    let nan = T::c(f64::NAN);
    let mut v = Vec::new();
    let mut add = |name: &'static str, f: &dyn Fn(&mut Settings<T>)| {
        let mut s = d;
        f(&mut s);
        v.push((name, s));
    };
    add("max_iterations", &|s| s.max_iterations = 0);
    add("primal_tol", &|s| s.primal_tol = -T::c(1e-9));
    add("primal_tol", &|s| s.primal_tol = nan);
    add("primal_tol", &|s| s.primal_tol = T::INFINITY);
    add("dependency_tol", &|s| s.dependency_tol = T::one());
    add("dependency_tol", &|s| s.dependency_tol = nan);
    add("install_tol", &|s| s.install_tol = T::one());
    add("install_tol", &|s| s.install_tol = -T::c(1e-2));
    add("redundancy_tol", &|s| s.redundancy_tol = -T::one());
    add("symmetry_tol", &|s| s.symmetry_tol = nan);
    add("singular_tol", &|s| s.singular_tol = -T::c(1e-12));
    add("prox_rho", &|s| s.prox_rho = T::zero());
    add("prox_rho", &|s| s.prox_rho = T::INFINITY);
    add("prox_tol", &|s| s.prox_tol = nan);
    add("max_prox_rounds", &|s| s.max_prox_rounds = 0);
    add("divergence_limit", &|s| s.divergence_limit = T::zero());
    add("divergence_limit", &|s| s.divergence_limit = -T::one());
    add("max_abs_input", &|s| s.max_abs_input = T::zero());
    add("max_abs_input", &|s| s.max_abs_input = nan);
    add("ray_step_tol", &|s| s.ray_step_tol = -T::one());
    add("ray_slope_tol", &|s| s.ray_slope_tol = T::c(1.5));
    add("ray_extrapolation", &|s| s.ray_extrapolation = T::c(0.5));
    add("ray_extrapolation", &|s| s.ray_extrapolation = nan);
    add("refine_passes", &|s| s.refine_passes = 0);
    add("kkt_tol", &|s| s.kkt_tol = -T::one());
    add("kkt_tol", &|s| s.kkt_tol = nan);
    v
}

/// A solve with a bad setting returns `InvalidInput` naming exactly that field (kind
/// `InvalidSetting`, index 0) with a zero solution, after a successful solve (so the zero is
/// the refusal's, not a leftover), and the solver is usable again with the defaults. Values at
/// the edge of each range are accepted.
#[test]
fn bad_settings_are_refused_by_name() {
    fn check<T: Real>() {
        // min 1/2 |x|^2 - x0 - x1  s.t.  x0 + x1 <= 1: x = (0.5, 0.5).
        let mut p = QpProblem::<T, 2, 1>::new(2, 1).unwrap();
        p.set_hessian_sym(0, 0, T::one()).unwrap();
        p.set_hessian_sym(1, 1, T::one()).unwrap();
        p.linear_mut()[0] = -T::one();
        p.linear_mut()[1] = -T::one();
        p.set_row(0, &[T::one(), T::one()], -T::INFINITY, T::one())
            .unwrap();
        let mut solver = QpSolver::<T, 2, 1>::new();
        let d = Settings::<T>::default();
        assert_eq!(d.validate(), Ok(()));
        for (name, s) in broken::<T>() {
            assert_eq!(solver.solve(&p, &d).status, Status::Optimal);
            let field = format!("settings.{name}");
            let e = s.validate().expect_err(&field);
            assert_eq!(
                (e.field, e.index, e.kind),
                (field.as_str(), 0, InputErrorKind::InvalidSetting)
            );
            assert_eq!(solver.solve(&p, &s).status, Status::InvalidInput(e));
            assert_eq!(solver.solve_warm(&p, &s).status, Status::InvalidInput(e));
            assert!(solver.solution().iter().all(|v| *v == T::zero()), "{name}");
            assert!(e.to_string().starts_with(&format!("{field}[0] ")), "{e}");
        }
        // The edges of the ranges are valid.
        let edge = Settings {
            primal_tol: T::zero(),
            dependency_tol: T::zero(),
            install_tol: T::zero(),
            prox_tol: T::zero(),
            cycling_guard: 0,
            ray_extrapolation: T::one(),
            refine_passes: 1,
            max_prox_rounds: 1,
            max_iterations: 1,
            ..d
        };
        assert_eq!(edge.validate(), Ok(()));
    }
    check::<f64>();
    check::<f32>();
}

/// `WbcSettings::validate`: the QP settings by their nested names, `regularization > 0`
/// (zero is refused: the level QPs would not be strictly convex), `rank_tol` in `[0, 1)`,
/// `infeasible_relax` and `priority_tol` non-negative; and both formulations refuse a solve
/// with a bad setting by its name, with a zero solution.
#[test]
fn bad_formulation_settings_are_refused_by_name() {
    use nalgebra::{Matrix1x2, Vector1};
    use wbc_kernel::hqp::HqpNullspace;
    use wbc_kernel::tasks::TaskStack;
    use wbc_kernel::wqp::Wqp;

    let d = WbcSettings::<f64>::default();
    assert_eq!(d.validate(), Ok(()));
    let mut cases: Vec<(&str, WbcSettings<f64>)> = Vec::new();
    for (name, reg) in [
        ("settings.regularization", 0.0),
        ("settings.regularization", -1e-6),
        ("settings.regularization", f64::NAN),
    ] {
        cases.push((
            name,
            WbcSettings {
                regularization: reg,
                ..d
            },
        ));
    }
    cases.push(("settings.rank_tol", WbcSettings { rank_tol: 1.0, ..d }));
    cases.push((
        "settings.rank_tol",
        WbcSettings {
            rank_tol: -1e-9,
            ..d
        },
    ));
    cases.push((
        "settings.infeasible_relax",
        WbcSettings {
            infeasible_relax: f64::INFINITY,
            ..d
        },
    ));
    cases.push((
        "settings.priority_tol",
        WbcSettings {
            priority_tol: -1.0,
            ..d
        },
    ));
    for (name, qp) in broken::<f64>() {
        let field: &'static str = Box::leak(format!("settings.qp.{name}").into_boxed_str());
        cases.push((field, WbcSettings { qp, ..d }));
    }
    let mut ts = TaskStack::<f64, 2, 2, 1, 2>::new(2).unwrap();
    ts.begin_level().unwrap();
    ts.add_task(&Matrix1x2::new(1.0, 1.0), &Vector1::new(2.0), 1.0)
        .unwrap();
    let mut wqp = Wqp::<f64, 2, 2, 2>::new();
    let mut hqp = HqpNullspace::<f64, 2, 2, 2, 2>::new();
    for (name, s) in cases {
        let e = s.validate().expect_err(name);
        assert_eq!(
            (e.field, e.index, e.kind),
            (name, 0, InputErrorKind::InvalidSetting)
        );
        assert_eq!(wqp.solve(&ts, &d, false).status, Status::Optimal);
        assert_eq!(wqp.solve(&ts, &s, false).status, Status::InvalidInput(e));
        assert!(wqp.solution().iter().all(|v| *v == 0.0), "{name}");
        assert_eq!(hqp.solve(&ts, &d, false).status, Status::Optimal);
        assert_eq!(hqp.solve(&ts, &s, true).status, Status::InvalidInput(e));
        assert!(hqp.solution().iter().all(|v| *v == 0.0), "{name}");
    }
}
