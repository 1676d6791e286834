//! The paper's camera task's brain for *firmware in the loop*: [`ssrl_link::paper::Brain`]
//! served over USART1 by the library's [`firmware_example::fil`] (what it does, what
//! it prints, how it ends), `sim-host fil` its body and arena. `fil-obstacle` is the
//! obstacle task's.
//!
//! ```text
//! cargo build --release --features fil --bin fil        # in firmware-example/
//! sim-host fil --lifetimes 1 --trials 50                # builds it, starts QEMU, runs
//! ```
#![no_std]
#![no_main]

use core::mem::MaybeUninit;

use cortex_m_rt::{entry, exception};
// The panic handler (prints where, exits 1) and `finish`: the library's, as every binary's.
use firmware_example::{fil, finish};
use ssrl_link::paper::Brain;

/// The brain's home, in `.bss` (~4.3 KiB): [`fil::serve`] writes it in place.
static mut BRAIN: MaybeUninit<Brain> = MaybeUninit::uninit();

#[exception]
fn SysTick() {
    fil::clock::wrapped();
}

#[entry]
fn main() -> ! {
    // SAFETY: `main` runs once and is the only code that names BRAIN, so this is
    // the one reference to it there ever is (the SysTick exception does not touch it).
    let Some(home) = (unsafe { (&raw mut BRAIN).as_mut() }) else {
        finish(false)
    };
    fil::serve(home)
}
