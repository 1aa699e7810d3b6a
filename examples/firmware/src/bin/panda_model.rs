//! The Franka Emika Panda on a Cortex-M4F: the chain that `wbc codegen` wrote
//! (`examples/robots/panda_model.rs`, `f32`, no URDF parser on the chip).
//!
//! 1. The model (mass matrix, bias, tip pose, Jacobian, `Jdot qd`: `RobotModel::evaluate`) at
//!    200 states, each evaluation timed by SysTick under QEMU `-icount` (run-qemu.sh with
//!    `WBC_FIRMWARE_BIN=panda-model` turns the ticks into `instructions panda_model N`).
//! 2. A reach: the generic controller with HQP-nullspace (the buffer-zone limits of joints 4
//!    and 6, the asymmetric ones, then the tip pose, then the posture; torque limits the
//!    URDF's efforts), 200 cycles of 1 ms from the "ready" posture to a pose 0.12 m and 0.3 rad
//!    away, the plant the chain's own forward dynamics; each whole step (model, tasks, the
//!    level QPs) timed: `instructions panda_hqp_step N`. Both limits stay outside their
//!    buffers, so their levels are empty (and not solved).
//! 3. The same reach from `Q_LIMITS`, inside both buffer zones, with a controller of its own:
//!    both limit levels active on every cycle, `instructions panda_hqp_limits N`.
//!
//! Every result is printed, for the host test that repeats both in f32 and compares.
#![no_std]
#![no_main]

use core::sync::atomic::{compiler_fence, Ordering};

use cortex_m_rt::{entry, exception, ExceptionFrame};
use nalgebra::SVector;
use wbc_kernel::chain::{Chain, ModelSettings};
use wbc_kernel::controller::Formulation;
use wbc_kernel::model::RobotModel;
use wbc_kernel::qp::Status;
use wbc_kernel::robot_tasks::TipReference;

use defmt_semihosting as _;

#[allow(dead_code)] // the firmware uses the f32 description only
mod panda {
    include!("../../../robots/panda_model.rs");
}

/// The states, tasks and reference, shared with the host test.
#[path = "../panda_setup.rs"]
mod setup;
use setup::{reach_setup, state, PandaController, Q_LIMITS, Q_READY};

#[path = "../clock.rs"]
mod clock;
use clock::{elapsed, measure_empty, measure_nops, now};

const STATES: u32 = 200;
const EXIT_BAD_MODEL: i32 = 1;
const EXIT_NOT_OPTIMAL: i32 = 3;
const CYCLES: u32 = 200;
const EXIT_NONFINITE: i32 = 2;
const EXIT_HARDFAULT: i32 = 4;
const EXIT_NO_PERIPHERALS: i32 = 5;
const EXIT_PANIC: i32 = 101;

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
    clock::start(cp.SYST);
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
    // From "ready", then (a controller of its own) from inside both limits' buffer zones.
    reach(&mut ctrl, &chain, &reference, Q_READY, "panda_hqp_step", &mut code);
    let mut ctrl = match PandaController::new(&tasks, effort) {
        Ok(c) => c,
        Err(_) => exit(EXIT_BAD_MODEL),
    };
    reach(&mut ctrl, &chain, &reference, Q_LIMITS, "panda_hqp_limits", &mut code);
    defmt::println!("exit {=i32}", code);
    exit(code)
}

/// `CYCLES` steps of the reach from `q0` at rest, each timed and printed as the line
/// `model NAME cycle K ticks T tau ... status S iters I`; a step that is not optimal raises
/// `code` to `EXIT_NOT_OPTIMAL`.
fn reach(
    ctrl: &mut PandaController,
    chain: &Chain<f32, 7>,
    reference: &TipReference<f32>,
    q0: [f32; 7],
    name: &str,
    code: &mut i32,
) {
    let mut q = SVector::<f32, 7>::from(q0);
    let mut qd = SVector::<f32, 7>::zeros();
    for k in 0..CYCLES {
        let t0 = now();
        compiler_fence(Ordering::SeqCst);
        let cmd = step(ctrl, chain, &q, &qd, reference);
        compiler_fence(Ordering::SeqCst);
        let t1 = now();
        let t = &cmd.tau;
        defmt::println!(
            "model {=str} cycle {=u32} ticks {=u32} tau {=f32} {=f32} {=f32} {=f32} {=f32} {=f32} {=f32} status {=str} iters {=u32}",
            name,
            k,
            elapsed(t0, t1),
            t[0], t[1], t[2], t[3], t[4], t[5], t[6],
            if cmd.report.status == Status::Optimal { "optimal" } else { "not_optimal" },
            cmd.report.iterations
        );
        if cmd.report.status != Status::Optimal {
            *code = (*code).max(EXIT_NOT_OPTIMAL);
        }
        let m = chain.evaluate(&q, &qd);
        let Some(qdd) = m.forward_dynamics(&cmd.tau) else {
            defmt::println!("error: forward dynamics failed at cycle {=u32}", k);
            exit(EXIT_NONFINITE)
        };
        qd += qdd * 1e-3;
        q += qd * 1e-3;
    }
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
