//! Task objects (`wbc_kernel::robot_tasks`): the SO(3) logarithm against nalgebra's
//! axis-angle (an independent implementation), including the angles near 0 and pi where the
//! formula switches; and the rows a pose task adds against the PD law written out.
//!
//! Tolerances (f64): `1e-9` away from pi; near pi the axis comes from a square root of
//! `1 - cos`, whose conditioning costs about half the digits at `pi - 1e-6` (`1e-7`).

use nalgebra::{Matrix3, Rotation3, SVector, Vector3, Vector6};
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use wbc_kernel::arm4_control::Gains;
use wbc_kernel::model::ModelState;
use wbc_kernel::robot_tasks::{add_dynamics, add_task, so3_log, Task, TipReference};
use wbc_kernel::tasks::TaskStack;

#[test]
fn so3_log_inverts_the_exponential() {
    let mut rng = SmallRng::seed_from_u64(8);
    for k in 0..2000 {
        let axis = Vector3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        )
        .normalize();
        let angle: f64 = match k % 4 {
            0 => rng.random_range(0.0..3.0),
            1 => std::f64::consts::PI - rng.random_range(1e-6..0.2),
            2 => rng.random_range(0.0..1e-6),
            _ => rng.random_range(3.0..std::f64::consts::PI - 1e-6),
        };
        let v = axis * angle;
        let r = Rotation3::from_scaled_axis(v).into_inner();
        let e = (so3_log(&r) - v).norm();
        let tol = if angle > 3.0 { 1e-7 } else { 1e-9 };
        assert!(e <= tol, "case {k}: angle {angle}: error {e:e}");
    }
    assert_eq!(so3_log(&Matrix3::<f64>::identity()), Vector3::zeros());
    // Exactly pi about x: either sign is the same rotation; the length must be pi.
    let r = Rotation3::from_scaled_axis(Vector3::x() * std::f64::consts::PI).into_inner();
    assert!((so3_log(&r).norm() - std::f64::consts::PI).abs() <= 1e-12);
}

/// A pose task's rows: `J` on the `qdd` columns, and the PD target on each row.
#[test]
fn the_pose_task_writes_the_pd_law() {
    let mut rng = SmallRng::seed_from_u64(2);
    let mut m = ModelState::<f64, 3> {
        mass: Matrix3::identity() * 2.0,
        bias: Vector3::new(0.1, -0.2, 0.3),
        tip_position: Vector3::new(0.4, 0.1, 0.5),
        tip_rotation: Rotation3::from_scaled_axis(Vector3::new(0.1, 0.2, -0.3)).into_inner(),
        jacobian: nalgebra::SMatrix::<f64, 6, 3>::from_fn(|_, _| rng.random_range(-1.0..1.0)),
        jdot_qd: Vector6::from_fn(|_, _| rng.random_range(-1.0..1.0)),
    };
    m.mass[(0, 1)] = 0.1;
    m.mass[(1, 0)] = 0.1;
    let q = SVector::<f64, 3>::new(0.1, 0.2, 0.3);
    let qd = SVector::<f64, 3>::new(-0.5, 0.4, 0.2);
    let reference = TipReference {
        position: Vector3::new(0.5, 0.0, 0.45),
        rotation: Matrix3::identity(),
        velocity: Vector6::from_fn(|i, _| 0.1 * i as f64),
        acceleration: Vector6::from_fn(|i, _| -0.05 * i as f64),
    };
    let (gp, go) = (
        Gains {
            kp: 100.0,
            kd: 20.0,
        },
        Gains { kp: 50.0, kd: 10.0 },
    );
    let mut ts = TaskStack::<f64, 6, 8, 3, 1>::with_full_width();
    add_dynamics(&mut ts, &m, &Vector3::from_element(5.0)).unwrap();
    ts.begin_level().unwrap();
    let task = Task::Pose {
        position: gp,
        orientation: go,
    };
    add_task(&mut ts, &task, &m, &q, &qd, &reference, 2.0).unwrap();
    assert_eq!(ts.task_rows(), 6);
    let v = m.jacobian * qd;
    let e_pos = reference.position - m.tip_position;
    // The orientation error: the rotation vector from the tip to the reference, here
    // R_ref = 1, so it is -log(R_tip) = (-0.1, -0.2, 0.3).
    let e_rot = Vector3::new(-0.1, -0.2, 0.3);
    for r in 0..6 {
        let (g, e) = if r < 3 {
            (gp, e_pos[r])
        } else {
            (go, e_rot[r - 3])
        };
        let b = reference.acceleration[r] + g.kp * e + g.kd * (reference.velocity[r] - v[r])
            - m.jdot_qd[r];
        let (_, w, lo, hi) = ts.task_row_info(r).unwrap();
        assert_eq!(w, 2.0);
        assert!((lo - b).abs() <= 1e-9 && lo == hi, "row {r}: {lo} vs {b}");
        let row = ts.task_row(r);
        for j in 0..3 {
            assert_eq!(row[j], m.jacobian[(r, j)]);
            assert_eq!(row[3 + j], 0.0, "no torque column in a tip task");
        }
    }
    // The dynamics: [M, -I] x = -c.
    assert_eq!(ts.hard_rows(), 3);
    let h = ts.hard_row(0);
    assert_eq!(&h[..6], &[2.0, 0.1, 0.0, -1.0, 0.0, 0.0]);
    assert_eq!(ts.hard_bounds(0).unwrap(), (-0.1, -0.1));
    assert_eq!(ts.bounds(4).unwrap(), (-5.0, 5.0));
}
