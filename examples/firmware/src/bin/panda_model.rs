//! The Franka Emika Panda on a Cortex-M4F: the chain that `wbc codegen` wrote
//! (`examples/robots/panda_model.rs`, `f32`, no URDF parser on the chip).
//!
//! 1. The model (mass matrix, bias, tip pose, Jacobian, `Jdot qd`: `RobotModel::evaluate`) at
//!    200 states, each evaluation timed by SysTick under QEMU `-icount` (run-qemu.sh with
//!    `WBC_FIRMWARE_BIN=panda-model` turns the ticks into `instructions panda_model N`).
//! 2. A reach: the generic controller with HQP-nullspace (the buffer-zone limits of joints 4
//!    and 6, the asymmetric ones, then the tip pose, then the posture; torque limits the
//!    URDF's efforts), 200 cycles of 1 ms from the "ready" posture to a pose 0.12 m and 0.3 rad
//!    away, the plant the chain's own forward dynamics; each whole step (model, tasks, four
//!    level QPs) timed: `instructions panda_hqp_step N`.
//!
//! Every result is printed, for the host test that repeats both in f32 and compares.
#![no_std]
#![no_main]

use core::sync::atomic::{compiler_fence, Ordering};

use cortex_m::peripheral::syst::SystClkSource;
use cortex_m::peripheral::SYST;
use cortex_m_rt::{entry, exception, ExceptionFrame};
use nalgebra::SVector;
use nalgebra::{Matrix3, Vector3};
use wbc_kernel::arm4_control::{Gains, JointLimit};
use wbc_kernel::chain::{Chain, ModelSettings};
use wbc_kernel::controller::{Controller, Formulation};
use wbc_kernel::model::RobotModel;
use wbc_kernel::qp::Status;
use wbc_kernel::robot_tasks::{Task, TipReference};
use wbc_kernel::sin_cos_f32;

use defmt_semihosting as _;

#[allow(dead_code)] // the firmware uses the f32 description only
mod panda {
    include!("../../../robots/panda_model.rs");
}

const STATES: u32 = 200;
const RELOAD: u32 = 0x00FF_FFFF;
const EXIT_BAD_MODEL: i32 = 1;
const EXIT_NOT_OPTIMAL: i32 = 3;
const CYCLES: u32 = 200;

/// The firmware's controller: 7 joints, `x = [qdd; tau]`, 16 task rows, 4 levels, level QPs of
/// up to 14 variables and 32 rows.
type PandaController = Controller<f32, 7, 14, 16, 4, 14, 32>;

/// The Franka "ready" posture.
const Q_READY: [f32; 7] = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];

/// Rotation by `angle` about the unit `axis` (Rodrigues, with the kernel's sine and cosine,
/// so that the host computes the same bits).
fn axis_angle(axis: Vector3<f32>, angle: f32) -> Matrix3<f32> {
    let (s, c) = sin_cos_f32(angle);
    let k = axis.cross_matrix();
    Matrix3::identity() + k * s + k * k * (1.0 - c)
}

/// The reach's tasks (limits of joints 4 and 6, pose, posture), torque limits and reference.
fn reach_setup(
    chain: &Chain<f32, 7>,
) -> ([Task<f32, 7>; 4], nalgebra::SVector<f32, 7>, TipReference<f32>) {
    let q0 = nalgebra::SVector::<f32, 7>::from(Q_READY);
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
    let g = Gains { kp: 100.0, kd: 20.0 };
    let tasks = [
        limit(3),
        limit(5),
        Task::Pose { position: g, orientation: g },
        Task::Posture { reference: q0, gains: Gains { kp: 10.0, kd: 6.0 } },
    ];
    (tasks, nalgebra::SVector::from(panda::in_f32::EFFORT), reference)
}
const EXIT_NONFINITE: i32 = 2;
const EXIT_HARDFAULT: i32 = 4;
const EXIT_NO_PERIPHERALS: i32 = 5;
const EXIT_PANIC: i32 = 101;

#[inline(always)]
fn now() -> u32 {
    SYST::get_current()
}

#[inline(always)]
fn elapsed(start: u32, end: u32) -> u32 {
    start.wrapping_sub(end) & RELOAD
}

/// Ticks of an empty measured region (the two SysTick reads and the fences).
#[inline(never)]
fn measure_empty() -> u32 {
    let t0 = now();
    compiler_fence(Ordering::SeqCst);
    compiler_fence(Ordering::SeqCst);
    let t1 = now();
    elapsed(t0, t1)
}

/// Ticks of exactly 1000 `nop`s plus the empty region's overhead (the calibration).
#[inline(never)]
fn measure_nops() -> u32 {
    let t0 = now();
    compiler_fence(Ordering::SeqCst);
    // SAFETY: 1000 `nop`s touch neither memory nor registers.
    unsafe {
        core::arch::asm!(
            ".rept 1000",
            "nop",
            ".endr",
            options(nomem, nostack, preserves_flags)
        )
    };
    compiler_fence(Ordering::SeqCst);
    let t1 = now();
    elapsed(t0, t1)
}

/// State `k`: every joint swept by a sine of its own frequency around the middle of its
/// range, the velocities their derivatives (the host test computes the same states).
fn state(k: u32) -> (SVector<f32, 7>, SVector<f32, 7>) {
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

#[inline(never)]
fn evaluate(
    chain: &Chain<f32, 7>,
    q: &SVector<f32, 7>,
    qd: &SVector<f32, 7>,
) -> wbc_kernel::model::ModelState<f32, 7> {
    chain.evaluate(q, qd)
}

#[entry]
fn main() -> ! {
    let Some(cp) = cortex_m::Peripherals::take() else {
        exit(EXIT_NO_PERIPHERALS)
    };
    let mut syst = cp.SYST;
    syst.set_clock_source(SystClkSource::Core);
    syst.set_reload(RELOAD);
    syst.clear_current();
    syst.enable_counter();
    defmt::println!("wbc-firmware panda model, {=u32} states", STATES);
    let empty = measure_empty();
    let nops = measure_nops();
    // The calibration line run-qemu.sh expects (no clock of QP solves here).
    defmt::println!(
        "calib empty {=u32} nop1000 {=u32} clock_read {=u32} clock_pair {=u32}",
        empty,
        nops,
        empty,
        0u32
    );
    let chain = match Chain::new(
        &panda::in_f32::JOINTS,
        &panda::in_f32::BODIES,
        &panda::in_f32::TIP,
        panda::in_f32::GRAVITY,
        &ModelSettings::default(),
    ) {
        Ok(c) => c,
        Err(_) => {
            defmt::println!("error: the generated Panda chain is refused");
            exit(EXIT_BAD_MODEL)
        }
    };
    let mut code = 0;
    for k in 0..STATES {
        let (q, qd) = state(k);
        let t0 = now();
        compiler_fence(Ordering::SeqCst);
        let m = evaluate(&chain, &q, &qd);
        compiler_fence(Ordering::SeqCst);
        let t1 = now();
        let b = &m.bias;
        let d = &m.jdot_qd;
        defmt::println!(
            "model panda_model cycle {=u32} ticks {=u32} bias {=f32} {=f32} {=f32} {=f32} {=f32} {=f32} {=f32} mdiag {=f32} {=f32} {=f32} {=f32} {=f32} {=f32} {=f32} tip {=f32} {=f32} {=f32} jdot {=f32} {=f32} {=f32} {=f32} {=f32} {=f32}",
            k,
            elapsed(t0, t1),
            b[0], b[1], b[2], b[3], b[4], b[5], b[6],
            m.mass[(0, 0)],
            m.mass[(1, 1)],
            m.mass[(2, 2)],
            m.mass[(3, 3)],
            m.mass[(4, 4)],
            m.mass[(5, 5)],
            m.mass[(6, 6)],
            m.tip_position[0],
            m.tip_position[1],
            m.tip_position[2],
            d[0], d[1], d[2], d[3], d[4], d[5]
        );
        if !m.mass.iter().chain(m.bias.iter()).all(|v| v.is_finite()) {
            code = EXIT_NONFINITE;
        }
    }
    // The reach.
    let (tasks, effort, reference) = reach_setup(&chain);
    let mut ctrl = match PandaController::new(&tasks, effort) {
        Ok(c) => c,
        Err(_) => {
            defmt::println!("error: the controller refused its tasks");
            exit(EXIT_BAD_MODEL)
        }
    };
    defmt::println!(
        "size_of PandaController {=usize}",
        core::mem::size_of::<PandaController>()
    );
    let mut q = nalgebra::SVector::<f32, 7>::from(Q_READY);
    let mut qd = nalgebra::SVector::<f32, 7>::zeros();
    for k in 0..CYCLES {
        let t0 = now();
        compiler_fence(Ordering::SeqCst);
        let cmd = step(&mut ctrl, &chain, &q, &qd, &reference);
        compiler_fence(Ordering::SeqCst);
        let t1 = now();
        let t = &cmd.tau;
        defmt::println!(
            "model panda_hqp_step cycle {=u32} ticks {=u32} tau {=f32} {=f32} {=f32} {=f32} {=f32} {=f32} {=f32} status {=str} iters {=u32}",
            k,
            elapsed(t0, t1),
            t[0], t[1], t[2], t[3], t[4], t[5], t[6],
            if cmd.report.status == Status::Optimal { "optimal" } else { "not_optimal" },
            cmd.report.iterations
        );
        if cmd.report.status != Status::Optimal {
            code = code.max(EXIT_NOT_OPTIMAL);
        }
        let m = chain.evaluate(&q, &qd);
        let Some(qdd) = m.forward_dynamics(&cmd.tau) else {
            defmt::println!("error: forward dynamics failed at cycle {=u32}", k);
            exit(EXIT_NONFINITE)
        };
        qd += qdd * 1e-3;
        q += qd * 1e-3;
    }
    defmt::println!("exit {=i32}", code);
    exit(code)
}

/// One whole control step (the model's evaluation included), the measured region.
#[inline(never)]
fn step(
    ctrl: &mut PandaController,
    chain: &Chain<f32, 7>,
    q: &nalgebra::SVector<f32, 7>,
    qd: &nalgebra::SVector<f32, 7>,
    reference: &TipReference<f32>,
) -> wbc_kernel::controller::Command<f32, 7, 4> {
    ctrl.step(chain, q, qd, reference, Formulation::HqpNullspace)
}

fn exit(code: i32) -> ! {
    semihosting::process::exit(code)
}

#[exception]
unsafe fn HardFault(_ef: &ExceptionFrame) -> ! {
    exit(EXIT_HARDFAULT)
}

#[panic_handler]
fn panic(_info: &core::panic::PanicInfo) -> ! {
    defmt::println!("panic");
    exit(EXIT_PANIC)
}
