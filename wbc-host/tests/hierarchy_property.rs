//! Strict priority of HQP-nullspace over random arm states and targets (proptest, 64 seeded
//! cases).
//!
//! Each case builds the cycle's hierarchy with `wbc_kernel::arm4_control::build_tasks` (hard
//! dynamics and torque bounds; levels x > y > theta > posture, all row weights 1) at a random
//! state — `q` in `[-pi, pi]^4` (covers singular and folded poses), `qd` in `[-1, 1]^4` rad/s —
//! and a random TCP target (`x, y` in `[-2.5, 2.5]` m, i.e. also beyond the 1.7 m reach;
//! `theta` in `[-pi, pi]`; a random posture reference), and solves it with HQP-nullspace.
//!
//! Properties:
//! * **Lower levels never degrade higher ones**: for every level `k`, the stack truncated to
//!   levels `0..=k` is solved on its own, and the residual of level `k` in the full solve is
//!   not above the truncated one beyond `1e-6 (1 + r_k)`. In exact arithmetic every lower level
//!   moves `x` inside the nullspace of all higher task rows, so the residual is unchanged; the
//!   tolerance covers the round-off of the Householder basis (`~1e-15 |x|`, `|x| <= ~1e3`
//!   here, entering the squared residual as `2 sqrt(r_k) |a| |dx|`) and rows dropped as
//!   dependent at the `1e-9` rank tolerance (which may then move `A_k x` by `~1e-9 |dx|`).
//!   The residuals must also not *drop* by more than that (lower levels cannot help level `k`
//!   either), which is the stronger equality.
//! * **Sanity against WQP**: the top level's residual of HQP-nullspace is at most that of
//!   WQP-1 (unweighted, i.e. divided by its weight 1000): HQP's level 0 minimises
//!   `r_0(x) + eps ||x - x*_0||^2` over the hard set, which contains the WQP solution, so
//!   `r_0(x_hqp) <= r_0(x_wqp) + eps ||x_wqp - x*_0||^2` (`x*_0` the minimum-norm dynamics
//!   solution) up to the QP tolerances (`1e-9 (1 + r)` allowance).
//! * every solve ends `Optimal` and the torques stay within the hard bounds.

mod common;

use common::restack;
use nalgebra::{Matrix4, SMatrix, SVector, Vector3, Vector4};

type Vector8<T> = SVector<T, 8>;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, RngSeed};
use wbc_kernel::arm4::Arm4;
use wbc_kernel::arm4_control::{
    build_tasks, ArmHqp, ArmParams, ArmTasks, ArmWqp, TcpReference, ARM_LEVELS,
};
use wbc_kernel::qp::Status;
use wbc_kernel::report::WbcSettings;

const EPS: f64 = 1e-6;
const WQP1: [f64; ARM_LEVELS] = [1000.0, 100.0, 10.0, 1.0, 0.0];

/// Minimum-norm solution of the dynamics `[M, -I] x = -c`: `x = A' (A A')^-1 b`.
fn min_norm_dynamics(ts: &ArmTasks<f64>) -> Vector8<f64> {
    let mut a = SMatrix::<f64, 4, 8>::zeros();
    let mut b = Vector4::zeros();
    for r in 0..4 {
        a.row_mut(r).copy_from_slice(ts.hard_row(r));
        b[r] = ts.hard_bounds(r).unwrap().0;
    }
    let aat: Matrix4<f64> = a * a.transpose();
    a.transpose() * aat.cholesky().expect("A A' is positive definite").solve(&b)
}

fn angle() -> std::ops::Range<f64> {
    -std::f64::consts::PI..std::f64::consts::PI
}

fn check_case(
    q: [f64; 4],
    qd: [f64; 4],
    target: [f64; 3],
    q_ref: [f64; 4],
) -> Result<(), TestCaseError> {
    let arm = Arm4::<f64>::paper();
    let mut params = ArmParams::<f64>::scenario_a();
    params.q_ref = Vector4::from(q_ref);
    let reference = TcpReference::fixed(Vector3::from(target));
    let settings = WbcSettings::<f64>::default();
    let (q, qd) = (Vector4::from(q), Vector4::from(qd));
    let model = arm.model(&q, &qd);
    let mut ts = ArmTasks::<f64>::with_full_width();
    build_tasks(
        &model,
        &q,
        &qd,
        &reference,
        &params,
        None,
        &[1.0; ARM_LEVELS],
        &mut ts,
    )
    .unwrap();
    prop_assert_eq!(ts.levels(), 4);

    let mut hqp = Box::new(ArmHqp::<f64>::new());
    let full = hqp.solve(&ts, &settings, false);
    prop_assert_eq!(full.status, Status::Optimal, "{:?}", full);
    let x: Vec<f64> = hqp.solution().to_vec();
    for i in 0..4 {
        prop_assert!(x[4 + i].abs() <= params.tau_max[i] * (1.0 + 1e-9) + 1e-9);
    }

    for k in 0..ts.levels() {
        let tk = restack(&ts, 0..=k);
        let mut h = Box::new(ArmHqp::<f64>::new());
        let rep = h.solve(&tk, &settings, false);
        prop_assert_eq!(rep.status, Status::Optimal);
        let alone = rep.level[k].residual;
        let with_lower = full.level[k].residual;
        // Recompute from x as well, independently of the report.
        prop_assert!((ts.level_residual(k, &x) - with_lower).abs() <= 1e-12 * (1.0 + with_lower));
        let tol = 1e-6 * (1.0 + alone);
        prop_assert!(
            with_lower <= alone + tol,
            "level {} degraded by the levels below: {:e} alone, {:e} with them",
            k,
            alone,
            with_lower
        );
        prop_assert!(
            with_lower >= alone - tol,
            "level {} improved by the levels below: {:e} alone, {:e} with them",
            k,
            alone,
            with_lower
        );
    }

    // Sanity: the top level of the hierarchy does at least as well as WQP-1 on it.
    let mut tw = ArmTasks::<f64>::with_full_width();
    build_tasks(&model, &q, &qd, &reference, &params, None, &WQP1, &mut tw).unwrap();
    let mut wqp = Box::new(ArmWqp::<f64>::new());
    let rw = wqp.solve(&tw, &settings, false);
    prop_assert_eq!(rw.status, Status::Optimal);
    let xw = Vector8::from_column_slice(wqp.solution());
    let r_wqp = tw.level_residual(0, wqp.solution()) / WQP1[0];
    let r_hqp = full.level[0].residual;
    let x0 = min_norm_dynamics(&ts);
    let slack = EPS * (xw - x0).norm_squared() + 1e-9 * (1.0 + r_wqp);
    prop_assert!(
        r_hqp <= r_wqp + slack,
        "HQP top-level residual {:e} above WQP-1's {:e} (+ {:e})",
        r_hqp,
        r_wqp,
        slack
    );
    Ok(())
}

#[test]
fn lower_levels_never_degrade_higher_ones() {
    let config = Config {
        cases: 64,
        rng_algorithm: RngAlgorithm::ChaCha,
        rng_seed: RngSeed::Fixed(0x5eed_a4a4),
        failure_persistence: None,
        ..Config::default()
    };
    let mut runner = proptest::test_runner::TestRunner::new(config);
    let strategy = (
        [angle(), angle(), angle(), angle()],
        [-1.0..1.0f64, -1.0..1.0, -1.0..1.0, -1.0..1.0],
        [-2.5..2.5f64, -2.5..2.5, angle()],
        [angle(), angle(), angle(), angle()],
    );
    runner
        .run(&strategy, |(q, qd, target, q_ref)| {
            check_case(q, qd, target, q_ref)
        })
        .unwrap();
}

/// The stretched (singular) arm and a target beyond reach: the x row of `J` is zero at
/// `q = 0`, so level 0 has no freedom it can use; the property must still hold.
#[test]
fn singular_pose_and_unreachable_target() {
    check_case([0.0; 4], [0.0; 4], [5.0, 0.9, 0.0], [0.0; 4]).unwrap();
    check_case([0.0; 4], [0.3, -0.2, 0.1, 0.0], [0.6, 0.9, 0.0], [0.0; 4]).unwrap();
}
