//! A 64-bit tick count from SysTick: the 24-bit down-counter free-running from the
//! core clock, its wraps counted by its exception. Under QEMU's `-icount shift=0`
//! one instruction is one nanosecond of virtual time and SysTick runs at the
//! netduinoplus2's 168 MHz, so ticks are deterministic, 0.168 per instruction
//! ([`calibrate`] measures the ratio).

use core::sync::atomic::{AtomicU32, Ordering, compiler_fence};

use cortex_m::peripheral::SYST;
use cortex_m::peripheral::syst::SystClkSource;

/// SysTick's reload: the whole 24-bit range.
const RELOAD: u32 = 0x00ff_ffff;

/// Wraps of the counter so far.
static WRAPS: AtomicU32 = AtomicU32::new(0);

/// Counts one wrap: the body of each FIL binary's SysTick exception handler.
///
/// The handler itself stays in each binary (`#[exception] fn SysTick() {
/// fil::clock::wrapped() }`): an exception handler is a binary's vector-table
/// entry, and defining it here would put it in every binary built with the `fil`
/// feature (the self-test too), and make its presence depend on the linker keeping
/// an exported symbol nothing calls. A binary without it gets cortex-m-rt's
/// `DefaultHandler`, which spins forever: the firmware would hang at the counter's
/// first wrap (2²⁴ ticks, about 0.1 s of virtual time).
#[inline(always)]
pub fn wrapped() {
    // One core, and the exception is the only writer: relaxed is enough.
    WRAPS.store(
        WRAPS.load(Ordering::Relaxed).wrapping_add(1),
        Ordering::Relaxed,
    );
}

/// Starts the counter from the core clock, with its wrap exception.
pub fn start(mut syst: SYST) {
    syst.set_clock_source(SystClkSource::Core);
    syst.set_reload(RELOAD);
    syst.clear_current();
    syst.enable_interrupt();
    syst.enable_counter();
}

/// Ticks since [`start`] (wraps after 2⁶⁴: never).
#[inline(always)]
pub fn now() -> u64 {
    loop {
        let before = WRAPS.load(Ordering::Relaxed);
        // Keep the counter's read between the two loads of the wrap count (one core:
        // ordering against the exception needs only the compiler's cooperation).
        compiler_fence(Ordering::SeqCst);
        let current = SYST::get_current();
        compiler_fence(Ordering::SeqCst);
        // A wrap between the two loads runs the exception before the second one.
        if WRAPS.load(Ordering::Relaxed) == before {
            return (u64::from(before) << 24) + u64::from(RELOAD.saturating_sub(current));
        }
    }
}

pub use crate::measure::CALIBRATION_INSTRUCTIONS;

/// Ticks the calibration loop ([`crate::measure::calibration_loop`]) takes: with
/// [`CALIBRATION_INSTRUCTIONS`], turns ticks into instructions.
#[inline(never)]
pub fn calibrate() -> u64 {
    let begin = now();
    crate::measure::calibration_loop();
    now().saturating_sub(begin)
}
