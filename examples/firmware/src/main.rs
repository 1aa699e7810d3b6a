//! Scenario A on a Cortex-M4F: the f32 kernel (WQP-1, then HQP-nullspace), the arm model and
//! the plant all on board, under QEMU `mps2-an386`.
//!
//! Every control step is measured with SysTick on the core clock; under QEMU
//! `-icount shift=10` SysTick advances a fixed number of ticks per executed instruction, so
//! the tick counts give exact instruction counts (see `run-qemu.sh`). Everything is logged
//! through defmt over semihosting; the line formats are documented in the README. The exit
//! status (semihosting) is 0 when every step returned finite torques with an optimal solve.
#![no_std]
#![no_main]

use core::sync::atomic::{compiler_fence, Ordering};

use cortex_m_rt::{entry, exception, ExceptionFrame};
use nalgebra::{Vector3, Vector4};
use static_cell::ConstStaticCell;
use wbc_kernel::arm4::{deg2rad, Arm4};
use wbc_kernel::arm4_control::{ArmCommand, ArmController, ArmParams, Priority, TcpReference};
use wbc_kernel::qp::{QpProblem, Status};

use defmt_semihosting as _;

mod clock;
use clock::{elapsed, measure_empty, measure_nops, now};

/// Cycles of scenario A per algorithm (the first is cold, the rest warm-started).
const CYCLES: u32 = 200;
/// Control period.
const DT: f32 = 1e-3;
/// Exit codes (also documented in the README).
const EXIT_NONFINITE: i32 = 1;
const EXIT_NOT_OPTIMAL: i32 = 2;
const EXIT_PLANT: i32 = 3;
const EXIT_HARDFAULT: i32 = 4;
const EXIT_NO_PERIPHERALS: i32 = 5;
const EXIT_PANIC: i32 = 101;

/// The controller (about 10 KB), a `const` initial value in a static, so nothing is built on
/// the stack; each run configures it in place. That value is all zero bits (see
/// `ArmController::zeroed`), so the static is in `.bss` and costs no flash (`data_bytes` on
/// the log's flash line, asserted small by the host test). Built by value instead (`ArmController::scenario_a()`), its temporaries and the
/// destination are live together: twice its size on the stack.
static CONTROLLER: ConstStaticCell<ArmController<f32>> =
    ConstStaticCell::new(ArmController::zeroed());

/// RAM origin on mps2-an386 (memory.x).
const RAM_ORIGIN: usize = 0x2000_0000;

#[derive(Clone, Copy)]
enum Algo {
    Wqp,
    HqpNullspace,
}

impl Algo {
    fn name(self) -> &'static str {
        match self {
            Algo::Wqp => "wqp",
            Algo::HqpNullspace => "hqp_nullspace",
        }
    }
    fn priority(self) -> Priority<f32> {
        match self {
            Algo::Wqp => Priority::Weighted([1000.0, 100.0, 10.0, 1.0, 0.0]),
            Algo::HqpNullspace => Priority::Nullspace,
        }
    }
}

/// A monotonic tick counter over the down-counting 24-bit SysTick, for the kernel's clocked
/// step: it reads SysTick around every QP solve, so that the step's QP share is measured.
///
/// Each read is one call of [`TickClock::read`] (never inlined, so that every read executes
/// the same instructions, measured once by [`measure_clock`] and subtracted). Consecutive
/// reads must lie less than 2^24 ticks apart (one wrap at most), as every read inside a step
/// does.
struct TickClock {
    /// SysTick at the last read.
    last: u32,
    /// Ticks accumulated since the clock was started.
    acc: u64,
    /// Reads since the clock was started.
    reads: u32,
}

impl TickClock {
    fn start() -> Self {
        TickClock {
            last: now(),
            acc: 0,
            reads: 0,
        }
    }

    #[inline(never)]
    fn read(&mut self) -> u64 {
        let t = now();
        self.acc = self.acc.wrapping_add(u64::from(elapsed(self.last, t)));
        self.last = t;
        self.reads = self.reads.wrapping_add(1);
        self.acc
    }
}

/// The measured region's content: one control step (model, tasks, solve), with `clock` read
/// before and after every QP solve (`out.report.solve_ticks` is the sum of those intervals).
#[inline(never)]
fn control_step(
    ctrl: &mut ArmController<f32>,
    priority: Priority<f32>,
    q: &Vector4<f32>,
    qd: &Vector4<f32>,
    reference: &TcpReference<f32>,
    clock: &mut TickClock,
    out: &mut ArmCommand<f32>,
) {
    ctrl.step_clocked(
        priority,
        q,
        qd,
        reference,
        None,
        |_, _| {},
        || clock.read(),
        out,
    );
}

/// The clock's own cost, in ticks: a measured region holding one [`TickClock::read`] (the
/// empty region's overhead included), and the ticks that two consecutive reads add to the
/// interval between them (what each QP solve's measured interval holds besides the solve).
#[inline(never)]
fn measure_clock() -> (u32, u32) {
    let mut clock = TickClock::start();
    let t0 = now();
    compiler_fence(Ordering::SeqCst);
    core::hint::black_box(clock.read());
    compiler_fence(Ordering::SeqCst);
    let t1 = now();
    let a = clock.read();
    let b = clock.read();
    (elapsed(t0, t1), b.wrapping_sub(a) as u32)
}

/// Writes a QP as one line of numbers (format in the README; every index is within `n`, `m`,
/// so the accessors' NaN fallbacks for an out-of-range index never print):
/// `n N m M H <n*n row-major> f <n> A <m*n row-major> bl <m> bu <m> lb <n> ub <n>`.
struct QpLine<'a>(&'a QpProblem<f32, 8, 16>);

impl defmt::Format for QpLine<'_> {
    fn format(&self, fmt: defmt::Formatter<'_>) {
        let p = self.0;
        let (n, m) = (p.n(), p.m());
        defmt::write!(fmt, "n {=usize} m {=usize} H", n, m);
        let h = p.hessian();
        for i in 0..n {
            for j in 0..n {
                defmt::write!(fmt, " {=f32}", h[(i, j)]);
            }
        }
        defmt::write!(fmt, " f");
        for &v in p.linear().iter().take(n) {
            defmt::write!(fmt, " {=f32}", v);
        }
        defmt::write!(fmt, " A");
        for i in 0..m {
            for j in 0..n {
                defmt::write!(fmt, " {=f32}", p.a(i, j).unwrap_or(f32::NAN));
            }
        }
        defmt::write!(fmt, " bl");
        for i in 0..m {
            defmt::write!(fmt, " {=f32}", p.row_bounds(i).map_or(f32::NAN, |b| b.0));
        }
        defmt::write!(fmt, " bu");
        for i in 0..m {
            defmt::write!(fmt, " {=f32}", p.row_bounds(i).map_or(f32::NAN, |b| b.1));
        }
        defmt::write!(fmt, " lb");
        for j in 0..n {
            defmt::write!(fmt, " {=f32}", p.var_bounds(j).map_or(f32::NAN, |b| b.0));
        }
        defmt::write!(fmt, " ub");
        for j in 0..n {
            defmt::write!(fmt, " {=f32}", p.var_bounds(j).map_or(f32::NAN, |b| b.1));
        }
    }
}

/// Writes a slice of f32 as space-separated numbers.
struct Numbers<'a>(&'a [f32]);

impl defmt::Format for Numbers<'_> {
    // The two `defmt::write!` differ in their format strings (interned by defmt), which
    // clippy does not see: its `if_same_then_else` is a false positive here.
    #[allow(clippy::if_same_then_else)]
    fn format(&self, fmt: defmt::Formatter<'_>) {
        for (i, &v) in self.0.iter().enumerate() {
            if i == 0 {
                defmt::write!(fmt, "{=f32}", v);
            } else {
                defmt::write!(fmt, " {=f32}", v);
            }
        }
    }
}

/// Scenario A's fixed TCP target (`spec/arm4.md`).
fn scenario_reference() -> TcpReference<f32> {
    TcpReference::fixed(Vector3::new(0.6f32, 0.9, 0.0))
}

fn scenario_q0() -> Vector4<f32> {
    Vector4::new(
        deg2rad(90.0f32),
        deg2rad(-45.0f32),
        deg2rad(-45.0f32),
        deg2rad(-45.0f32),
    )
}

/// Runs `CYCLES` measured cycles of scenario A with `algo`, the plant integrated on board in
/// f32 exactly as the host's `sim::arm::run_kernel` does. Returns the worst exit code and the
/// stack peak (bytes) of this run (configuration and control loop; the free stack is
/// repainted at its end).
#[inline(never)]
fn run(algo: Algo, ctrl: &mut ArmController<f32>) -> (i32, u32) {
    // A fresh controller for this run, in place.
    ctrl.configure(Arm4::paper(), ArmParams::scenario_a());
    // The peak so far includes the configuration of the controller; repaint the free stack
    // to see the peak of the control loop alone.
    let (construction_peak, _) = stack_peak();
    // Stack in use while the loop runs, before any step: main's and this function's frames
    // (the controller is a static).
    let top = core::ptr::addr_of!(_stack_start) as u32;
    defmt::println!(
        "stack {=str} frame_bytes {=u32}",
        algo.name(),
        top.wrapping_sub(cortex_m::register::msp::read())
    );
    repaint_free_stack();
    let arm = Arm4::<f32>::paper();
    let reference = scenario_reference();
    let priority = algo.priority();
    let mut q = scenario_q0();
    let mut qd = Vector4::<f32>::zeros();
    let mut cmd = ArmCommand {
        qdd: Vector4::zeros(),
        tau: Vector4::zeros(),
        report: Default::default(),
    };
    let mut code = 0;
    for k in 0..CYCLES {
        let mut clock = TickClock::start();
        let t0 = now();
        compiler_fence(Ordering::SeqCst);
        control_step(ctrl, priority, &q, &qd, &reference, &mut clock, &mut cmd);
        compiler_fence(Ordering::SeqCst);
        let t1 = now();
        let ticks = elapsed(t0, t1);
        // The QP solves' ticks (at most the step's: the solves lie inside it).
        let qp_ticks = cmd.report.solve_ticks.min(u64::from(ticks)) as u32;
        let tau = cmd.tau;
        let status = cmd.report.status;
        defmt::println!(
            "cycle {=u32} {=str} tau {=f32} {=f32} {=f32} {=f32} ticks {=u32} status {=str} iters {=u32} qp_ticks {=u32} clock_reads {=u32}",
            k,
            algo.name(),
            tau[0],
            tau[1],
            tau[2],
            tau[3],
            ticks,
            status.name(),
            cmd.report.iterations,
            qp_ticks,
            clock.reads
        );
        if !(0..4).all(|i| tau[i].is_finite()) {
            defmt::println!(
                "error {=str} cycle {=u32}: non-finite torque",
                algo.name(),
                k
            );
            code = code.max(EXIT_NONFINITE);
        }
        if status != Status::Optimal {
            defmt::println!(
                "error {=str} cycle {=u32}: status {}",
                algo.name(),
                k,
                status
            );
            code = code.max(EXIT_NOT_OPTIMAL);
        }
        let model = arm.model(&q, &qd);
        let qdd_sim = match model.forward_dynamics(&tau) {
            Some(v) => v,
            None => {
                defmt::println!(
                    "error {=str} cycle {=u32}: forward dynamics failed",
                    algo.name(),
                    k
                );
                code = code.max(EXIT_PLANT);
                Vector4::zeros()
            }
        };
        qd += qdd_sim * DT;
        q += qd * DT;
    }
    let (loop_peak, _) = stack_peak();
    defmt::println!(
        "stack {=str} construction_peak_bytes {=u32} loop_peak_bytes {=u32}",
        algo.name(),
        construction_peak,
        loop_peak
    );
    // Repaint, so that the next run's construction_peak_bytes (and the replay's peak) is its
    // own and not this loop's peak carried over.
    repaint_free_stack();
    (code, construction_peak.max(loop_peak))
}

/// The replays' start: the controller configured afresh for scenario A with `direct_solves`
/// off (every QP built, so that it can be logged), and cycle 0's reference and state.
fn replay_start(ctrl: &mut ArmController<f32>) -> (TcpReference<f32>, Vector4<f32>, Vector4<f32>) {
    ctrl.configure(Arm4::paper(), ArmParams::scenario_a());
    ctrl.settings.direct_solves = false;
    (scenario_reference(), scenario_q0(), Vector4::zeros())
}

/// Logs the QP of the first (cold) WQP cycle and the kernel's solution of it, for replay on
/// the host. Not measured; the QP of the measured cycle 0 (the controller configured afresh,
/// cold start), built as a QP (`direct_solves` off: the measured cycle solves it directly
/// when its optimum is found in closed form, and builds no QP). Through the measured
/// `control_step`, whose QP stays in `Wqp::qp` after the step: no second instantiation of
/// the step for a logging callback (about 2 KB of flash at `opt-level "s"`).
#[inline(never)]
fn replay_wqp_cycle0(ctrl: &mut ArmController<f32>) {
    let (reference, q, qd) = replay_start(ctrl);
    let mut cmd = ArmCommand {
        qdd: Vector4::zeros(),
        tau: Vector4::zeros(),
        report: Default::default(),
    };
    let mut clock = TickClock::start();
    let priority = Algo::Wqp.priority();
    control_step(ctrl, priority, &q, &qd, &reference, &mut clock, &mut cmd);
    if let Some(qp) = ctrl.wqp().qp() {
        defmt::println!("qp wqp cycle 0 level 0 {}", QpLine(qp));
        defmt::println!(
            "sol wqp cycle 0 level 0 x {}",
            Numbers(ctrl.wqp().qp_solution())
        );
    }
}

/// Logs every level QP of the first (cold) HQP-nullspace cycle, for replay on the host. Not
/// measured; the QPs of the measured cycle 0 (the controller configured afresh, cold start),
/// every level built as a QP (`direct_solves` off, as in [`replay_wqp_cycle0`]).
#[inline(never)]
fn replay_hqp_cycle0(ctrl: &mut ArmController<f32>) {
    let (reference, q, qd) = replay_start(ctrl);
    let cmd = ctrl.step_with(
        Priority::Nullspace,
        &q,
        &qd,
        &reference,
        None,
        |level, qp| {
            defmt::println!(
                "qp hqp_nullspace cycle 0 level {=usize} {}",
                level,
                QpLine(qp)
            );
        },
    );
    defmt::println!(
        "sol hqp_nullspace cycle 0 x {}",
        Numbers(ctrl.hqp().solution())
    );
    let _ = cmd;
}

extern "C" {
    static _stack_start: u32;
    static _stack_end: u32;
    static __sdata: u32;
    static __edata: u32;
    static __sidata: u32;
}

/// Flash used (vector table, code, constants, `.data` initialisers), static RAM
/// (`.data` + `.bss` + `.uninit`) and `.data` alone (its image is part of the flash), from the
/// linker script's symbols.
fn memory_use() -> (u32, u32, u32) {
    // Only the addresses of the linker symbols are taken.
    let sdata = core::ptr::addr_of!(__sdata) as usize;
    let edata = core::ptr::addr_of!(__edata) as usize;
    let sidata = core::ptr::addr_of!(__sidata) as usize;
    let stack_end = core::ptr::addr_of!(_stack_end) as usize;
    (
        (sidata + (edata - sdata)) as u32,
        (stack_end - RAM_ORIGIN) as u32,
        (edata - sdata) as u32,
    )
}

/// Bytes of stack used so far: the painted region (`0xCCCC_CCCC`, cortex-m-rt's
/// `paint-stack`) that is no longer intact, scanned from the bottom of the stack.
#[inline(never)]
fn stack_peak() -> (u32, u32) {
    let top = core::ptr::addr_of!(_stack_start) as usize;
    let bottom = core::ptr::addr_of!(_stack_end) as usize;
    let mut p = bottom;
    // SAFETY: the linker script's symbols delimit the stack region; the words read from its
    // bottom up to the first used one lie below the current stack pointer.
    while p < top && unsafe { core::ptr::read_volatile(p as *const u32) } == STACK_PAINT {
        p += 4;
    }
    ((top - p) as u32, (top - bottom) as u32)
}

/// The paint of cortex-m-rt's `paint-stack`.
const STACK_PAINT: u32 = 0xCCCC_CCCC;

/// Paints the free stack (from its bottom to 64 bytes below this function's stack pointer)
/// again, so that a later [`stack_peak`] sees only what ran after this call.
#[inline(never)]
fn repaint_free_stack() {
    let sp = cortex_m::register::msp::read() as usize;
    let mut p = core::ptr::addr_of!(_stack_end) as usize;
    let end = (sp - 64) & !3;
    while p < end {
        // SAFETY: the words between the bottom of the stack region and 64 bytes below the
        // current stack pointer are unused (nothing is allocated there).
        unsafe { core::ptr::write_volatile(p as *mut u32, STACK_PAINT) };
        p += 4;
    }
}

#[entry]
fn main() -> ! {
    let Some(cp) = cortex_m::Peripherals::take() else {
        exit(EXIT_NO_PERIPHERALS)
    };
    clock::start(cp.SYST);

    defmt::println!(
        "wbc-firmware scenario A, {=u32} cycles per algorithm",
        CYCLES
    );
    let (flash, ram_static, data) = memory_use();
    defmt::println!(
        "flash_bytes {=u32} ram_static_bytes {=u32} data_bytes {=u32}",
        flash,
        ram_static,
        data
    );
    defmt::println!(
        "size_of ArmController {=usize} ArmCommand {=usize}",
        core::mem::size_of::<ArmController<f32>>(),
        core::mem::size_of::<ArmCommand<f32>>()
    );
    let empty = measure_empty();
    let nops = measure_nops();
    let (clock_read, clock_pair) = measure_clock();
    defmt::println!(
        "calib empty {=u32} nop1000 {=u32} clock_read {=u32} clock_pair {=u32}",
        empty,
        nops,
        clock_read,
        clock_pair
    );

    let ctrl = CONTROLLER.take();
    let (code_wqp, peak_wqp) = run(Algo::Wqp, ctrl);
    let (code_hqp, peak_hqp) = run(Algo::HqpNullspace, ctrl);
    let code = code_wqp.max(code_hqp);
    replay_wqp_cycle0(ctrl);
    replay_hqp_cycle0(ctrl);
    let (peak_end, size) = stack_peak();
    // The whole run's peak: every measured cycle and every construction (the control loops'
    // own peaks are logged per algorithm above).
    let peak = peak_wqp.max(peak_hqp).max(peak_end);
    defmt::println!(
        "stack_peak_bytes {=u32} stack_region_bytes {=u32}",
        peak,
        size
    );

    defmt::println!("exit {=i32}", code);
    exit(code)
}

fn exit(code: i32) -> ! {
    semihosting::process::exit(code)
}

#[exception]
unsafe fn HardFault(_ef: &ExceptionFrame) -> ! {
    semihosting::process::exit(EXIT_HARDFAULT)
}

#[panic_handler]
fn panic(_info: &core::panic::PanicInfo) -> ! {
    defmt::println!("panic");
    semihosting::process::exit(EXIT_PANIC)
}
