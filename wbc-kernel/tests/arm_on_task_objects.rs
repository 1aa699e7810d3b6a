//! The arm's hierarchy (`arm4_control::build_tasks`, built from the generic task objects on the
//! arm's model embedded in 3-D) against the rows of the paper's Sect. 4 written out here from
//! `Arm4::model` (spec `arm4.md`, "The control problem of one cycle"): the dynamics `[M, -I]`
//! with `b = -c`, the torque bounds, one level each for x, y, theta with
//! `A = [J_i, 0]`, `b = xdd_ref + Kp (x_ref - x) + Kd (xd_ref - J_i qd) - (Jdot qd)_i`, the
//! posture `A = [I, 0]`, `b = Kp (q_ref - q) - Kd qd`, and the limit row `[1 0 0 0 | 0]`.
//!
//! Every row that is the same arithmetic is asserted bit for bit. The theta row's target is
//! not: the generic planar task reads the tip's angle from its rotation matrix
//! (`atan2(sin theta, cos theta)`), where the arm's own code used `theta = phi_4` directly.
//! Each of `sin`, `cos` and `atan2` is within an ulp or two, so the angle moves by at most a
//! few ulps of pi, and the target by `Kp` times that (for the reference angle too): the
//! tolerance `Kp * 16 eps * pi + 4 eps |b|` covers it with room. Away from `|theta_ref -
//! theta| = pi` nothing else differs; beyond it the generic task turns the short way (wrapped
//! into `(-pi, pi]`), tested below.

use nalgebra::{Vector3, Vector4};
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use wbc_kernel::arm4::Arm4;
use wbc_kernel::arm4_control::{
    build_tasks, ArmParams, ArmTasks, LimitTask, TcpReference, ARM_LEVELS,
};
use wbc_kernel::Real;

fn bits<T: Real>(a: T, b: T) -> bool {
    a.to_f64().to_bits() == b.to_f64().to_bits()
}

fn check<T: Real>(seed: u64) {
    let arm = Arm4::<T>::paper();
    let mut rng = SmallRng::seed_from_u64(seed);
    let mut r = |lo: f64, hi: f64| T::c(rng.random_range(lo..hi));
    let eps = T::EPSILON.to_f64();
    for case in 0..500 {
        let q = Vector4::new(r(-1.5, 1.5), r(-1.5, 1.5), r(-1.5, 1.5), r(-1.5, 1.5));
        let qd = Vector4::new(r(-2.0, 2.0), r(-2.0, 2.0), r(-2.0, 2.0), r(-2.0, 2.0));
        let model = arm.model(&q, &qd);
        // A reference angle within pi of the tip's (the unwrapped and the wrapped error agree).
        let reference = TcpReference {
            p: Vector3::new(r(-1.0, 1.0), r(-1.0, 1.0), model.tcp[2] + r(-3.0, 3.0)),
            v: Vector3::new(r(-1.0, 1.0), r(-1.0, 1.0), r(-1.0, 1.0)),
            a: Vector3::new(r(-1.0, 1.0), r(-1.0, 1.0), r(-1.0, 1.0)),
        };
        let mut params = ArmParams::<T>::scenario_a();
        params.q_ref = Vector4::new(r(-1.0, 1.0), r(-1.0, 1.0), r(-1.0, 1.0), r(-1.0, 1.0));
        let limit = (case % 2 == 0).then(|| LimitTask {
            b: r(-5.0, 5.0),
            alpha: r(0.0, 1.0),
        });
        let weights: [T; ARM_LEVELS] = core::array::from_fn(|k| T::c(10f64.powi(3 - k as i32)));
        let mut ts = ArmTasks::<T>::with_full_width();
        build_tasks(
            &model, &q, &qd, &reference, &params, limit, &weights, &mut ts,
        )
        .unwrap();

        // Hard rows: [M, -I] x = -c, |tau| <= tau_max.
        assert_eq!(ts.hard_rows(), 4);
        for i in 0..4 {
            let row = ts.hard_row(i);
            for j in 0..4 {
                assert!(bits(row[j], model.mass[(i, j)]), "case {case}: M[{i},{j}]");
                let e = if i == j { -T::one() } else { T::zero() };
                assert!(bits(row[4 + j], e), "case {case}: -I[{i},{j}]");
            }
            let (lo, hi) = ts.hard_bounds(i).unwrap();
            assert!(bits(lo, -model.bias[i]) && bits(hi, -model.bias[i]));
            assert!(ts.hard_is_equality(i));
            let (tl, th) = ts.bounds(4 + i).unwrap();
            assert!(bits(tl, -params.tau_max[i]) && bits(th, params.tau_max[i]));
        }

        // Levels: x, y, theta (one row each), posture (4 rows), the limit (1 row) if given.
        let levels = if limit.is_some() { 5 } else { 4 };
        assert_eq!(ts.levels(), levels, "case {case}");
        let sizes = [1, 1, 1, 4, 1];
        for (k, &n) in sizes.iter().enumerate().take(levels) {
            assert_eq!(ts.level_rows(k).len(), n, "case {case}: level {k}");
        }
        let gains = [params.xy, params.xy, params.theta];
        for t in 0..3 {
            let row = ts.task_row(ts.level_rows(t).start);
            let (_, w, lo, hi) = ts.task_row_info(ts.level_rows(t).start).unwrap();
            for j in 0..4 {
                assert!(
                    bits(row[j], model.jacobian[(t, j)]),
                    "case {case}: J[{t},{j}]"
                );
                assert!(bits(row[4 + j], T::zero()));
            }
            assert!(bits(w, weights[t]) && bits(lo, hi));
            let xd = (0..4).fold(T::zero(), |s, j| s + model.jacobian[(t, j)] * qd[j]);
            let g = gains[t];
            let b = reference.a[t]
                + g.kp * (reference.p[t] - model.tcp[t])
                + g.kd * (reference.v[t] - xd)
                - model.jdot_qd[t];
            if t < 2 {
                assert!(bits(lo, b), "case {case}: b of task {t}: {lo:?} vs {b:?}");
            } else {
                let tol = g.kp.to_f64() * 16.0 * eps * std::f64::consts::PI
                    + 4.0 * eps * b.to_f64().abs();
                let d = (lo.to_f64() - b.to_f64()).abs();
                assert!(
                    d <= tol,
                    "case {case}: theta target {lo:?} vs {b:?} ({d:e} > {tol:e})"
                );
            }
        }
        let p0 = ts.level_rows(3).start;
        for i in 0..4 {
            let row = ts.task_row(p0 + i);
            for j in 0..8 {
                let e = if i == j { T::one() } else { T::zero() };
                assert!(bits(row[j], e), "case {case}: posture row {i}");
            }
            let (_, w, lo, _) = ts.task_row_info(p0 + i).unwrap();
            let g = params.posture;
            let b = (params.q_ref[i] - q[i]) * g.kp - qd[i] * g.kd;
            assert!(
                bits(lo, b) && bits(w, weights[3]),
                "case {case}: posture target {i}"
            );
        }
        if let Some(l) = limit {
            let r0 = ts.level_rows(4).start;
            let row = ts.task_row(r0);
            for (j, v) in row.iter().enumerate() {
                assert!(bits(*v, if j == 0 { T::one() } else { T::zero() }));
            }
            let (_, w, lo, hi) = ts.task_row_info(r0).unwrap();
            assert!(bits(lo, l.b) && bits(hi, l.b) && bits(w, weights[4]));
        }
    }
}

#[test]
fn the_arm_rows_from_task_objects_are_the_papers_f64() {
    check::<f64>(31);
}

#[test]
fn the_arm_rows_from_task_objects_are_the_papers_f32() {
    check::<f32>(32);
}

/// Beyond half a turn the generic planar task turns the short way: reference angle 3, tip
/// angle -3 (unwrapped error 6) gives the error `6 - 2 pi`.
#[test]
fn the_theta_error_is_wrapped_into_half_a_turn() {
    let arm = Arm4::<f64>::paper();
    // All joints at -3/4: theta = phi_4 = -3.
    let q = Vector4::new(-0.75, -0.75, -0.75, -0.75);
    let qd = Vector4::zeros();
    let model = arm.model(&q, &qd);
    assert!((model.tcp[2] + 3.0).abs() < 1e-15);
    let reference = TcpReference::fixed(Vector3::new(0.0, 0.0, 3.0));
    let params = ArmParams::<f64>::scenario_a();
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
    let (_, _, b, _) = ts.task_row_info(ts.level_rows(2).start).unwrap();
    let expected = params.theta.kp * (6.0 - std::f64::consts::TAU) - model.jdot_qd[2];
    assert!((b - expected).abs() < 1e-12, "{b} vs {expected}");
}

/// The arm is one instance of the generic controller: `controller::Controller` over `Arm4`
/// (as a `RobotModel`) with the task list x, y, theta (`TipAxis`), posture and a buffer-zone
/// limit on joint 1 gives the same torques, bit for bit, as `ArmController` with the limit
/// task evaluated by the caller, for WQP-1 and HQP-nullspace over 1 500 closed-loop cycles
/// that drive joint 1 into its buffer (the limit's activation goes from 0 to 1).
#[test]
fn the_arm_controller_is_the_generic_controller_on_the_arm() {
    use wbc_kernel::arm4::deg2rad;
    use wbc_kernel::arm4_control::{ArmController, JointLimit, Priority};
    use wbc_kernel::controller::{Controller, Formulation};
    use wbc_kernel::robot_tasks::{Task, TipAxis};
    let params = ArmParams::<f64>::scenario_a();
    let limit = JointLimit {
        lo: deg2rad(-15.0),
        hi: deg2rad(15.0),
        beta: deg2rad(5.0),
        kp: 100.0,
        kv: 20.0,
    };
    let tasks = [
        Task::TipAxis {
            axis: TipAxis::X,
            gains: params.xy,
        },
        Task::TipAxis {
            axis: TipAxis::Y,
            gains: params.xy,
        },
        Task::TipAxis {
            axis: TipAxis::PlanarAngle,
            gains: params.theta,
        },
        Task::Posture {
            reference: params.q_ref,
            gains: params.posture,
        },
        Task::JointLimit { joint: 0, limit },
    ];
    let weights = [1000.0, 100.0, 10.0, 1.0, 10_000.0];
    let arm = Arm4::<f64>::paper();
    // Scenario A's start (q1 = 90 deg, outside the limit) and a target the arm reaches with
    // q1 inside it.
    let q0 = Vector4::new(
        deg2rad(90.0),
        deg2rad(-45.0),
        deg2rad(-45.0),
        deg2rad(-45.0),
    );
    let reference = TcpReference::fixed(Vector3::new(0.6, 0.9, 0.0));
    let mut alphas = (f64::MAX, f64::MIN);
    for (pr, form) in [
        (Priority::Weighted(weights), Formulation::Wqp(weights)),
        (Priority::Nullspace, Formulation::HqpNullspace),
    ] {
        let mut arm_ctl = ArmController::new(arm, params);
        let mut gen = Controller::<f64, 4, 8, 8, 5, 8, 16>::new(&tasks, params.tau_max).unwrap();
        let (mut q, mut qd) = (q0, Vector4::zeros());
        for k in 0..1500 {
            let lt = limit.task(q[0], qd[0]);
            alphas = (alphas.0.min(lt.alpha), alphas.1.max(lt.alpha));
            let a = arm_ctl.step(pr, &q, &qd, &reference, Some(lt));
            let g = gen.step(&arm, &q, &qd, &reference.tip(), form);
            assert_eq!(a.report.status, g.report.status, "{pr:?} cycle {k}");
            for i in 0..4 {
                assert!(
                    bits(a.tau[i], g.tau[i]) && bits(a.qdd[i], g.qdd[i]),
                    "{pr:?} cycle {k}: tau {} vs {}",
                    a.tau,
                    g.tau
                );
            }
            let qdd = arm.model(&q, &qd).forward_dynamics(&a.tau).unwrap();
            qd += qdd * 1e-3;
            q += qd * 1e-3;
        }
    }
    assert!(
        alphas.0 == 0.0 && alphas.1 == 1.0,
        "the limit's activation ranged over {alphas:?}"
    );
}
