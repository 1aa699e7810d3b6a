//! Rank-deficient level QPs in f32: a level whose rows depend on the levels above has no
//! curvature but the regularisation `eps = 1e-6` in those directions. The solver judges each
//! Cholesky pivot against its own diagonal entry (`pivot <= singular_tol * H_ii`); a pivot of
//! `eps` next to diagonal entries of ~1 (a partially dependent level) sits at the solver's own
//! f32 `singular_tol = 1e-6`, so the formulations' f32 default `qp.singular_tol = 1e-7`
//! (`WbcSettings::regularization` gives the reasoning) keeps a decade between them and factors
//! such levels directly.
//!
//! Each case runs the f32 and the f64 formulation on the same stack, passes every level QP
//! the formulation solved (through the `on_qp` export) to a cold solver with the formulation's
//! own QP settings, and asserts `Optimal` with `prox_rounds == 0` for every one, `Optimal`
//! for the whole solve, and the f32 solution against the f64 one.
//!
//! The f32 solution is compared where the lowest level determines every direction left (as
//! the arm's posture task does). In directions that no level determines, a level QP's answer
//! is its rounding error divided by `eps`: the gradient `w e a_hat` carries `u |f|`
//! (`u = 6e-8`) in them, and `u |f| / eps` is a few percent of `|f|`. That is the resolution
//! of `eps = 1e-6` in f32, not a property of the threshold, and the lower levels remove it
//! when they determine those directions.

use nalgebra::{Matrix1x3, Matrix3, Vector1, Vector3, Vector4};
use wbc_kernel::arm4_control::{ArmController, Priority, TcpReference};
use wbc_kernel::hqp::HqpNullspace;
use wbc_kernel::qp::{QpProblem, QpSolver, Settings, Status};
use wbc_kernel::report::WbcSettings;
use wbc_kernel::tasks::TaskStack;
use wbc_kernel::Real;

type Stack<T> = TaskStack<T, 3, 8, 1, 4>;
/// The cold-solve outcome `(status, proximal rounds)` of every level QP of a solve.
type Levels = Vec<(Status, u32)>;

/// Four levels over `x` in R^3: the row `a = (0.3, 0.7, -0.2)` with target 1, the same row
/// with target `b2` (a fully dependent level: its projected row is zero up to round-off and
/// its QP Hessian is `eps I`), a third row, and `x = (0.5, -1, 0.25)` (every direction left).
fn repeated_row<T: Real>(b2: f64) -> Stack<T> {
    let mut ts = Stack::<T>::new(3).unwrap();
    let a = Matrix1x3::new(T::c(0.3), T::c(0.7), T::c(-0.2));
    ts.begin_level().unwrap();
    ts.add_task(&a, &Vector1::new(T::one()), T::one()).unwrap();
    ts.begin_level().unwrap();
    ts.add_task(&a, &Vector1::new(T::c(b2)), T::one()).unwrap();
    ts.begin_level().unwrap();
    let c = Matrix1x3::new(T::c(0.1), T::c(-0.4), T::c(0.9));
    ts.add_task(&c, &Vector1::new(T::c(2.0)), T::one()).unwrap();
    ts.begin_level().unwrap();
    let r = Vector3::new(T::c(0.5), -T::one(), T::c(0.25));
    ts.add_task(&Matrix3::identity(), &r, T::one()).unwrap();
    ts
}

/// A cold solve of an exported QP with the formulation's QP settings: `(status, prox rounds)`.
fn cold<T: Real, const N: usize, const M: usize>(
    qp: &QpProblem<T, N, M>,
    s: &Settings<T>,
) -> (Status, u32) {
    let mut solver = QpSolver::<T, N, M>::new();
    let info = solver.solve(qp, s);
    (info.status, info.prox_rounds)
}

/// The formulation settings with every level built and solved as a QP (`direct_solves`
/// off), for the export of every level QP.
fn all_qps<T: Real>() -> WbcSettings<T> {
    WbcSettings {
        direct_solves: false,
        ..WbcSettings::default()
    }
}

/// HQP-nullspace on `ts`: the solution and the overall status with the default settings
/// (one-row levels solved directly where that is their QP's optimum), and every level QP's
/// cold-solve outcome with every level built as a QP (whose solution must agree).
fn hqp<T: Real>(ts: &Stack<T>) -> (Vec<f64>, Status, Levels) {
    let s = all_qps::<T>();
    let mut h = HqpNullspace::<T, 3, 4, 4, 4>::new();
    let mut levels = Vec::new();
    let rep_qp = h.solve_with(ts, &s, false, |_, qp| levels.push(cold(qp, &s.qp)));
    let x_qp: Vec<f64> = h.solution().iter().map(|v| v.to_f64()).collect();
    let rep = h.solve(ts, &WbcSettings::default(), false);
    let x: Vec<f64> = h.solution().iter().map(|v| v.to_f64()).collect();
    assert_eq!(rep.status, rep_qp.status);
    let d = max_diff(&x, &x_qp);
    assert!(
        d <= F32_TOL,
        "direct levels {x:?} vs all QPs {x_qp:?} ({d:e})"
    );
    (x, rep.status, levels)
}

/// f32 agreement with f64: `1e-5 (1 + |x|_inf)`, f32's `primal_tol`. The lowest level fixes
/// `x` to a problem of curvature >= 1, so the f32 error is its round-off (measured 1.0e-7
/// relative, 3.5e-7 on `|x| ~ 2.5`, about one ulp); the bound leaves a factor 100.
const F32_TOL: f64 = 1e-5;

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    let scale = 1.0 + b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
        / scale
}

#[test]
fn repeated_row_levels_factor_in_f32() {
    // b2 = 1: the repeated task agrees with the first; b2 = 3: it conflicts (its residual
    // cannot change, its gradient is pure round-off).
    for b2 in [1.0, 3.0] {
        let (x64, st64, lv64) = hqp::<f64>(&repeated_row(b2));
        let (x32, st32, lv32) = hqp::<f32>(&repeated_row(b2));
        assert_eq!(
            (st64, st32),
            (Status::Optimal, Status::Optimal),
            "b2 = {b2}"
        );
        assert_eq!(lv32.len(), 4, "every level solved");
        for (k, l) in lv32.iter().chain(&lv64).enumerate() {
            assert_eq!(
                *l,
                (Status::Optimal, 0),
                "b2 = {b2}, QP {k}: no proximal round"
            );
        }
        let d = max_diff(&x32, &x64);
        assert!(
            d <= F32_TOL,
            "b2 = {b2}: f32 {x32:?} vs f64 {x64:?} ({d:e})"
        );
    }
}

/// The fully dependent level of `repeated_row(3)` has the Hessian `eps I`: every pivot equals
/// its own diagonal entry, so the solver factors it with its own f32 default as well as with
/// the formulations' (before pivots were judged against their own diagonal, the default's
/// absolute threshold `1e-6 max(1, max H_ii)` equalled `eps` and sent this level to the
/// proximal rounds).
#[test]
fn the_fully_dependent_level_factors_with_either_default() {
    let s = all_qps::<f32>();
    let mut h = HqpNullspace::<f32, 3, 4, 4, 4>::new();
    let mut second = None;
    h.solve_with(&repeated_row::<f32>(3.0), &s, false, |k, qp| {
        if k == 1 {
            second = Some(qp.clone());
        }
    });
    let qp = second.expect("level 1 solved");
    assert_eq!(cold(&qp, &s.qp), (Status::Optimal, 0));
    assert_eq!(cold(&qp, &Settings::default()), (Status::Optimal, 0));
}

/// One control step of the arm in f32 and f64 at the state `(q, qd)`: the f32 command and
/// its statuses, and the f64 command.
fn arm_step(q: [f64; 4], qd: [f64; 4]) -> ([f64; 8], [f64; 8], Levels, Status) {
    fn run<T: Real>(q: [f64; 4], qd: [f64; 4]) -> ([f64; 8], Levels, Status) {
        let v = |a: [f64; 4]| Vector4::new(T::c(a[0]), T::c(a[1]), T::c(a[2]), T::c(a[3]));
        let r = TcpReference::fixed(Vector3::new(T::c(0.6), T::c(0.9), T::zero()));
        // Every level QP, from a controller that builds every level as one; the command of
        // the default controller (direct levels), which must agree with it.
        let mut all = ArmController::<T>::scenario_a();
        all.settings = all_qps();
        let s = all.settings.qp;
        let mut levels = Vec::new();
        let qps = all.step_with(Priority::Nullspace, &v(q), &v(qd), &r, None, |_, qp| {
            levels.push(cold(qp, &s))
        });
        let mut ctl = ArmController::<T>::scenario_a();
        let cmd = ctl.step(Priority::Nullspace, &v(q), &v(qd), &r, None);
        assert_eq!(cmd.report.status, qps.report.status);
        let mut x = [0.0; 8];
        for i in 0..4 {
            x[i] = cmd.qdd[i].to_f64();
            x[4 + i] = cmd.tau[i].to_f64();
            let d = (x[4 + i] - qps.tau[i].to_f64()).abs();
            assert!(d <= ARM_F32_TOL * (1.0 + x[4 + i].abs()), "tau {i}: {d:e}");
        }
        (x, levels, cmd.report.status)
    }
    let (x64, lv64, st64) = run::<f64>(q, qd);
    assert_eq!(st64, Status::Optimal);
    assert!(lv64.iter().all(|l| *l == (Status::Optimal, 0)), "{lv64:?}");
    let (x32, lv32, st32) = run::<f32>(q, qd);
    (x32, x64, lv32, st32)
}

/// f32 agreement with f64 for the arm at `q = 0`: `2e-4 (1 + |x|_inf)`. The torque bounds of
/// joints 3 and 4 bind there, so the levels they block keep residuals and their solutions
/// depend on `eps` at first order; f32's error in the levels' undetermined directions (module
/// docs) then reaches the result. Measured 4.5e-5 (standing) and 1.2e-5 (moving), the same
/// with the solver's own threshold (the difference is only the proximal rounds); bound with
/// a factor 4.
const ARM_F32_TOL: f64 = 2e-4;

/// The arm's HQP-nullspace levels at the stretched pose `q = 0`, where the TCP x row of `J`
/// vanishes (the first task level is fully dependent on the dynamics: its Hessian is
/// `eps I`), standing and moving: every level QP factors in f32, and the torques and
/// accelerations agree with f64.
#[test]
fn arm_levels_at_the_singular_pose_factor_in_f32() {
    for qd in [[0.0; 4], [0.5, -0.5, 0.25, 0.0]] {
        let (x32, x64, levels, st) = arm_step([0.0; 4], qd);
        assert_eq!(st, Status::Optimal, "qd = {qd:?}");
        assert_eq!(levels.len(), 4, "qd = {qd:?}: four task levels solved");
        for (k, l) in levels.iter().enumerate() {
            assert_eq!(*l, (Status::Optimal, 0), "qd = {qd:?}, level {k}");
        }
        let d = max_diff(&x32, &x64);
        assert!(
            d <= ARM_F32_TOL,
            "qd = {qd:?}: f32 {x32:?} vs f64 {x64:?} ({d:e})"
        );
    }
}
