//! The obstacle task's brain for *firmware in the loop*: [`ssrl_link::obstacle::Brain`]
//! (eight proximity readings in, wheel speeds out, the obstacle learner) served over
//! USART1 by the library's [`firmware_example::fil`] (what it does, what it prints,
//! how it ends), exactly as `fil` serves the paper's camera task.
//!
//! ```text
//! cargo build --release --features fil --bin fil-obstacle   # in firmware-example/
//! ```
#![no_std]
#![no_main]

use core::mem::MaybeUninit;

use cortex_m_rt::{entry, exception};
// The panic handler (prints where, exits 1) and `finish`: the library's, as every binary's.
use firmware_example::{fil, finish};
use ssrl_link::obstacle::Brain;

/// The brain's home, in `.bss` (3.8 KiB): [`fil::serve`] writes it in place.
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
