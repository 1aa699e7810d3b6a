//! The Franka Emika Panda's rigid-body model on a Cortex-M4F: the chain that `wbc codegen`
//! wrote (`examples/robots/panda_model.rs`, `f32`), evaluated (mass matrix, bias, tip pose,
//! Jacobian, `Jdot qd`: `RobotModel::evaluate`) at 200 states, each evaluation timed by
//! SysTick under QEMU `-icount` (run-qemu.sh with `WBC_FIRMWARE_BIN=panda-model` turns the
//! ticks into `instructions panda_model N`). Every result is printed, for the host test that
//! compares it with the host's f32 evaluation of the same chain.
#![no_std]
#![no_main]

use core::sync::atomic::{compiler_fence, Ordering};

use cortex_m::peripheral::syst::SystClkSource;
use cortex_m::peripheral::SYST;
use cortex_m_rt::{entry, exception, ExceptionFrame};
use nalgebra::SVector;
use wbc_kernel::chain::{Chain, ModelSettings};
use wbc_kernel::model::RobotModel;
use wbc_kernel::sin_cos_f32;

use defmt_semihosting as _;

#[allow(dead_code)] // the firmware uses the f32 description only
mod panda {
    include!("../../../robots/panda_model.rs");
}

const STATES: u32 = 200;
const RELOAD: u32 = 0x00FF_FFFF;
const EXIT_BAD_MODEL: i32 = 1;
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
    defmt::println!("exit {=i32}", code);
    exit(code)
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
