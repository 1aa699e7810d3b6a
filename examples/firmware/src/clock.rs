// SysTick as an instruction counter under QEMU `-icount` (shared by the firmware binaries:
// `src/main.rs`, `src/bin/panda_model.rs`): reads, differences and the two calibration regions.

use core::sync::atomic::{compiler_fence, Ordering};

use cortex_m::peripheral::syst::SystClkSource;
use cortex_m::peripheral::SYST;

/// Starts SysTick counting down from its full 24-bit range on the core clock (under
/// `-icount`, 25.6 ticks per executed instruction).
pub fn start(mut syst: SYST) {
    syst.set_clock_source(SystClkSource::Core);
    syst.set_reload(RELOAD);
    syst.clear_current();
    syst.enable_counter();
}

/// SysTick's reload value: the full 24 bits.
pub const RELOAD: u32 = 0x00FF_FFFF;

#[inline(always)]
pub fn now() -> u32 {
    SYST::get_current()
}

/// Ticks from `start` to `end` of the down-counting 24-bit SysTick (one wrap at most: every
/// measured region is far below 2^24 ticks).
#[inline(always)]
pub fn elapsed(start: u32, end: u32) -> u32 {
    start.wrapping_sub(end) & RELOAD
}

/// Ticks of an empty measured region (the two SysTick reads and the fences).
#[inline(never)]
pub fn measure_empty() -> u32 {
    let t0 = now();
    compiler_fence(Ordering::SeqCst);
    compiler_fence(Ordering::SeqCst);
    let t1 = now();
    elapsed(t0, t1)
}

/// Ticks of a region of exactly 1000 `nop`s plus the empty region's overhead.
#[inline(never)]
pub fn measure_nops() -> u32 {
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
