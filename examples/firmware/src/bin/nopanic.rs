//! Panic-reachability audit: the firmware's control loop (WQP-1 and HQP-nullspace steps, the
//! plant's forward dynamics) without any logging, so that the only code linked is the kernel's
//! solve path, the arm model and the runtime; and the Panda's (the rigid-body chain that
//! `wbc codegen` wrote, the generic controller with both formulations, the task objects).
//!
//! With feature `check-no-panic` the panic handler calls a function that does not exist: the
//! link succeeds only if no panic is reachable. With `panic-audit` alone the handler is an
//! ordinary one, and `check-no-panic.sh` lists the remaining calls into `core::panicking`.
#![no_std]
#![no_main]

use core::hint::black_box;

use cortex_m_rt::entry;
use nalgebra::{Vector3, Vector4};
use wbc_kernel::arm4::{deg2rad, Arm4};
use wbc_kernel::arm4_control::{ArmController, Priority, TcpReference};
use wbc_kernel::qp::Status;

#[allow(dead_code)] // the audit uses the f32 description only
mod panda {
    include!("../../../robots/panda_model.rs");
}

/// The Panda's chain, controller and plant for `cycles` cycles; `false` when anything is
/// refused or not optimal.
fn run_panda(cycles: u32) -> bool {
    use nalgebra::{Matrix3, SVector};
    use wbc_kernel::arm4_control::{Gains, JointLimit};
    use wbc_kernel::chain::{Chain, ModelSettings};
    use wbc_kernel::controller::{Controller, Formulation};
    use wbc_kernel::model::RobotModel;
    use wbc_kernel::robot_tasks::{Task, TipReference};
    let Ok(chain) = Chain::new(
        black_box(&panda::in_f32::JOINTS),
        black_box(&panda::in_f32::BODIES),
        black_box(&panda::in_f32::TIP),
        black_box(panda::in_f32::GRAVITY),
        &ModelSettings::default(),
    ) else {
        return false;
    };
    let g = Gains {
        kp: 100.0f32,
        kd: 20.0,
    };
    let q0 = black_box(SVector::<f32, 7>::from([
        0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785,
    ]));
    let tasks = [
        Task::JointLimit {
            joint: black_box(3),
            limit: JointLimit {
                lo: -3.0,
                hi: -0.07,
                beta: 0.1,
                kp: 400.0,
                kv: 40.0,
            },
        },
        Task::Orientation { gains: g },
        Task::Pose {
            position: g,
            orientation: g,
        },
        Task::Posture {
            reference: q0,
            gains: g,
        },
    ];
    let Ok(mut ctrl) = Controller::<f32, 7, 14, 20, 5, 14, 32>::new(
        black_box(&tasks),
        black_box(SVector::from(panda::in_f32::EFFORT)),
    ) else {
        return false;
    };
    let reference = black_box(TipReference::fixed(
        nalgebra::Vector3::new(0.4f32, -0.1, 0.5),
        Matrix3::identity(),
    ));
    let (mut q, mut qd) = (q0, SVector::<f32, 7>::zeros());
    let mut ok = true;
    for k in 0..cycles {
        let f = if k % 2 == 0 {
            Formulation::HqpNullspace
        } else {
            Formulation::Wqp([1.0, 1.0, 1.0, 1e-3, 0.0])
        };
        let cmd = ctrl.step(&chain, &q, &qd, &reference, black_box(f));
        ok &= cmd.report.status == Status::Optimal;
        let qdd = chain
            .evaluate(&q, &qd)
            .forward_dynamics(&cmd.tau)
            .unwrap_or_else(SVector::zeros);
        qd += qdd * 1e-3;
        q += qd * 1e-3;
    }
    ok
}

fn run(priority: Priority<f32>, cycles: u32) -> bool {
    let mut ctrl = ArmController::<f32>::scenario_a();
    let arm = Arm4::<f32>::paper();
    // black_box: the scenario is all constants; keep the compiler from specialising on them.
    let reference = black_box(TcpReference::fixed(Vector3::new(0.6f32, 0.9, 0.0)));
    let mut q = black_box(Vector4::new(
        deg2rad(90.0f32),
        deg2rad(-45.0f32),
        deg2rad(-45.0f32),
        deg2rad(-45.0f32),
    ));
    let mut qd = black_box(Vector4::<f32>::zeros());
    let dt = black_box(1e-3f32);
    let mut ok = true;
    for _ in 0..cycles {
        let cmd = ctrl.step(priority, &q, &qd, &reference, None);
        // The replay path of the firmware (step_with and the exported QPs) too.
        let _ = black_box(ctrl.wqp().qp().map_or(0, |qp| qp.n()));
        ok &= cmd.report.status == Status::Optimal;
        let model = arm.model(&q, &qd);
        let qdd = model
            .forward_dynamics(&cmd.tau)
            .unwrap_or_else(Vector4::zeros);
        qd += qdd * dt;
        q += qd * dt;
    }
    ok
}

#[entry]
fn main() -> ! {
    let cycles = black_box(20u32);
    let mut ok = run(
        black_box(Priority::Weighted([1000.0, 100.0, 10.0, 1.0, 0.0])),
        cycles,
    );
    ok &= run(black_box(Priority::Nullspace), cycles);
    // step_with with a callback (the firmware's replay of the HQP levels).
    let mut ctrl = ArmController::<f32>::scenario_a();
    let q = black_box(Vector4::<f32>::zeros());
    let mut seen = 0usize;
    let _ = ctrl.step_with(
        Priority::Nullspace,
        &q,
        &q,
        &black_box(TcpReference::fixed(Vector3::new(0.6f32, 0.9, 0.0))),
        None,
        |level, qp| seen += level + qp.n(),
    );
    black_box(seen);
    ok &= run_panda(cycles);
    semihosting::process::exit(if ok { 0 } else { 2 })
}

#[cfg(feature = "check-no-panic")]
#[panic_handler]
fn panic(_info: &core::panic::PanicInfo) -> ! {
    extern "C" {
        /// Deliberately undefined: referenced only if some panic is reachable.
        fn wbc_firmware_panic_is_reachable() -> !;
    }
    // SAFETY: never executed; the link fails when this call is reachable.
    unsafe { wbc_firmware_panic_is_reachable() }
}

#[cfg(not(feature = "check-no-panic"))]
#[panic_handler]
fn panic(_info: &core::panic::PanicInfo) -> ! {
    semihosting::process::exit(101)
}
