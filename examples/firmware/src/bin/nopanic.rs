//! Panic-reachability audit: the firmware's control loop (WQP-1 and HQP-nullspace steps, the
//! plant's forward dynamics) without any logging, so that the only code linked is the kernel's
//! solve path, the arm model and the runtime.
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
