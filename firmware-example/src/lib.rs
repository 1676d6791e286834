//! SSRL on a Cortex-M4F (the e-puck2's STM32F407): one binary per concept, as
//! embassy's examples are, and this small library they share.
//!
//! | binary | what it shows | run it (in `firmware-example/`) |
//! |---|---|---|
//! | `self-test` (the default) | the paper's learner through the one control loop, host = target bit for bit, and every budget: flash, RAM, stack, a step's and an update's instructions | `cargo run --release` |
//! | `persist` | learned state that survives power loss: snapshots in a power-fail-safe store, a simulated reset, the restore's cost | `cargo run --release --features persist --bin persist` |
//! | `fil` | firmware in the loop: the learner in QEMU as the robot's brain, `sim-host fil` as its body | `sim-host fil` (builds and starts it) |
//! | `fil-obstacle` | the same for the obstacle task: eight proximity readings in, wheel speeds out, the obstacle learner | `cargo build --release --features fil --bin fil-obstacle` |
//!
//! The library: [`say!`] and the panic handler and [`finish`] of every binary
//! ([`console`]), the cost counter and the stack's high-water mark ([`measure`]), and
//! the learner's static home ([`learner_in_static`]); with the feature `fil`, the
//! two FIL binaries' shared code ([`fil`]: SysTick clock, USART1 driver, link meter,
//! the serve-and-report sequence, generic over the task). Beyond that one module,
//! which exists only in builds with the FIL binaries' feature, the library does not
//! depend on any one binary's features, only on the console's `qemu`/`rtt` choice.
#![no_std]

pub mod console;
#[cfg(feature = "fil")]
pub mod fil;
pub mod measure;

use core::mem::MaybeUninit;

use ssrl_nostd::paper::PaperLearner;
use ssrl_nostd::self_test;

#[cfg(all(feature = "qemu", feature = "rtt"))]
compile_error!("choose one of the features `qemu` (default) and `rtt`");
#[cfg(not(any(feature = "qemu", feature = "rtt")))]
compile_error!("enable the feature `qemu` (default) or `rtt`");

pub use console::finish;

/// The paper's learner in its static home (it is ~3.9 KiB, the stack budget 2 KiB),
/// seeded as the self-test's, built by a function of its own so that the construction's
/// temporaries leave the stack before the control loop runs. `None` when called twice.
#[inline(never)]
pub fn learner_in_static() -> Option<&'static mut PaperLearner> {
    let slot = cortex_m::singleton!(: MaybeUninit<PaperLearner> = MaybeUninit::uninit())?;
    self_test::init_in(slot, self_test::SELF_TEST_SEED).ok()
}
