// The Panda firmware's setup (`src/bin/panda_model.rs`), shared with the host test that repeats
// it (`tests/firmware_qemu.rs`, by `include!`), so that both sides compute the same states,
// tasks and reference. It reads the generated chain from a module `panda` next to it
// (`super::panda`, the `include!` of `examples/robots/panda_model.rs`).

use nalgebra::{Matrix3, SVector, Vector3};
use wbc_kernel::arm4_control::{Gains, JointLimit};
use wbc_kernel::chain::Chain;
use wbc_kernel::controller::Controller;
use wbc_kernel::robot_tasks::{Task, TipReference};
use wbc_kernel::sin_cos_f32;

use super::panda;

/// The firmware's controller: 7 joints, `x = [qdd; tau]`, 16 task rows, 4 levels, level QPs of
/// up to 14 variables and 32 rows.
pub type PandaController = Controller<f32, 7, 14, 16, 4, 14, 32>;

/// The Franka "ready" posture.
pub const Q_READY: [f32; 7] = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];

/// "Ready" with joints 4 and 6 (indices 3 and 5) 0.05 rad above their lower limits, inside
/// the 0.1 rad buffer zones of the reach's limit tasks: the start of the second reach, on
/// whose every cycle both limit levels are active (their PD law approaches the buffer's edge
/// without crossing it).
pub const Q_LIMITS: [f32; 7] = [0.0, -0.785, 0.0, -3.0218, 0.0, 0.0325, 0.785];

/// Rotation by `angle` about the unit `axis` (Rodrigues, with the kernel's sine and cosine,
/// so that the host computes the same bits).
pub fn axis_angle(axis: Vector3<f32>, angle: f32) -> Matrix3<f32> {
    let (s, c) = sin_cos_f32(angle);
    let k = axis.cross_matrix();
    Matrix3::identity() + k * s + k * k * (1.0 - c)
}

/// The reach's tasks (limits of joints 4 and 6, pose, posture), torque limits and reference.
pub fn reach_setup(
    chain: &Chain<f32, 7>,
) -> ([Task<f32, 7>; 4], SVector<f32, 7>, TipReference<f32>) {
    let q0 = SVector::<f32, 7>::from(Q_READY);
    let start = chain.forward_kinematics(&q0);
    let axis = Vector3::new(1.0f32, 1.0, 0.0) * core::f32::consts::FRAC_1_SQRT_2;
    let reference = TipReference::fixed(
        start.tip_position + Vector3::new(0.05, -0.1, -0.05),
        axis_angle(axis, 0.3) * start.tip_rotation,
    );
    let limit = |j: usize| Task::JointLimit {
        joint: j,
        limit: JointLimit {
            lo: panda::in_f32::LOWER[j],
            hi: panda::in_f32::UPPER[j],
            beta: 0.1,
            kp: 400.0,
            kv: 40.0,
        },
    };
    let g = Gains {
        kp: 100.0,
        kd: 20.0,
    };
    let tasks = [
        limit(3),
        limit(5),
        Task::Pose {
            position: g,
            orientation: g,
        },
        Task::Posture {
            reference: q0,
            gains: Gains { kp: 10.0, kd: 6.0 },
        },
    ];
    (tasks, SVector::from(panda::in_f32::EFFORT), reference)
}

/// State `k`: every joint swept by a sine of its own frequency around the middle of its
/// range, the velocities their derivatives (the host test computes the same states).
pub fn state(k: u32) -> (SVector<f32, 7>, SVector<f32, 7>) {
    let t = k as f32 * 0.01;
    let mut q = SVector::<f32, 7>::zeros();
    let mut qd = SVector::<f32, 7>::zeros();
    for i in 0..7 {
        let w = 1.0 + 0.37 * i as f32;
        let (s, c) = sin_cos_f32(w * t);
        let mid = 0.5 * (panda::in_f32::LOWER[i] + panda::in_f32::UPPER[i]);
        q[i] = mid + 0.8 * s;
        qd[i] = 0.8 * w * c;
    }
    (q, qd)
}
