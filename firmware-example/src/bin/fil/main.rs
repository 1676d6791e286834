//! The robot's brain for *firmware in the loop*: this binary runs in QEMU
//! (netduinoplus2) as the robot, `sim-host fil` is its body and arena, and they talk
//! over USART1 — the first `-serial` chardev — with `ssrl-link`'s protocol.
//!
//! The firmware is [`ssrl_link::brain::Brain`] on [`usart::Usart1`]: the very same
//! `ssrl_nostd::run_trial` as the host-only simulator, its four HAL seams served over
//! the link (a step's camera frame comes in, its wheel command goes out). The host
//! begins each lifetime with the controller's seed; the controller (the paper's
//! learner, or the random control) is built here from it and learns here.
//!
//! ```text
//! cargo build --release --features fil --bin fil        # in firmware-example/
//! sim-host fil --lifetimes 1 --trials 50                # builds it, starts QEMU, runs
//! ```
//!
//! Start-up: SysTick as a 64-bit tick counter, a calibration loop, USART1 enabled,
//! one `0x00` sent (the host waits for it, so nothing it sends is dropped by a
//! receiver not yet enabled), then `fil ready …` over semihosting. The session ends
//! with the host's `Stop`: the firmware prints what it counted (`fil link …`, `fil
//! cost …`) and exits 0; a failed link (or a host silent for 2²⁷ ticks) exits 1,
//! and so does a panic.
//!
//! What the link costs is measured here: SysTick ticks inside each step's
//! `Sensor::sense` (receive, check, decode, unpack the camera frame) and
//! `Actuator::actuate` (encode and send the command), minus the ticks spent
//! waiting for bytes — deterministic under `-icount`, turned into instructions with
//! the calibration.
#![no_std]
#![no_main]

mod clock;
mod usart;

use core::mem::MaybeUninit;

use cortex_m_rt::entry;
use cortex_m_semihosting::hprintln;
// The panic handler (prints where, exits 1) and `finish`: the library's, as every binary's.
use firmware_example::finish;
use ssrl_link::brain::{Meter, Span};
use ssrl_link::paper::{Brain, Paper};
use ssrl_link::{Link, PROTOCOL_VERSION};

use usart::Usart1;

/// Count and sum of some spans' ticks.
#[derive(Clone, Copy, Default)]
struct Stats {
    count: u32,
    sum: u64,
    max: u64,
}

impl Stats {
    fn add(&mut self, ticks: u64) {
        self.count = self.count.saturating_add(1);
        self.sum = self.sum.saturating_add(ticks);
        self.max = self.max.max(ticks);
    }
}

/// Times each control step's link work with SysTick, without the waits for bytes.
#[derive(Default)]
struct LinkMeter {
    begin: u64,
    waited_at_begin: u64,
    observation: Stats,
    command: Stats,
}

impl Meter<Usart1> for LinkMeter {
    fn begin(&mut self, io: &Usart1) {
        self.waited_at_begin = io.waited();
        self.begin = clock::now();
    }

    fn end(&mut self, io: &Usart1, span: Span) {
        let elapsed = clock::now().saturating_sub(self.begin);
        let waited = io.waited().saturating_sub(self.waited_at_begin);
        let ticks = elapsed.saturating_sub(waited);
        match span {
            Span::Observation => self.observation.add(ticks),
            Span::Command => self.command.add(ticks),
        }
    }
}

/// The brain's home, in `.bss`: `main` writes it in place (a `const` value the
/// compiler stores field by field), so its ~4.3 KiB never pass through the stack.
static mut BRAIN: MaybeUninit<Brain> = MaybeUninit::uninit();

/// How deep the stack went: cortex-m-rt's `paint-stack` fills it before `main`.
fn stack_used() -> usize {
    unsafe extern "C" {
        static _stack_end: u32;
        static _stack_start: u32;
    }
    let mut p = (&raw const _stack_end).cast::<u32>();
    let top = (&raw const _stack_start) as usize;
    // SAFETY: word-aligned reads of RAM painted at start-up, between the stack
    // region's two linker-script bounds.
    while (p as usize) < top && unsafe { p.read_volatile() } == cortex_m_rt::STACK_PAINT_VALUE {
        p = unsafe { p.add(1) };
    }
    top - p as usize
}

#[entry]
fn main() -> ! {
    let Some(core) = cortex_m::Peripherals::take() else {
        hprintln!("fil error=core peripherals taken");
        finish(false)
    };
    clock::start(core.SYST);
    let calibration = clock::calibrate();
    // SAFETY: `main` runs once and is the only code that names BRAIN, so this is
    // the one reference to it there ever is (the SysTick exception does not touch it).
    let Some(slot) = (unsafe { (&raw mut BRAIN).as_mut() }) else {
        finish(false)
    };
    let brain = slot.write(Brain::new());
    let mut usart = Usart1::enable();
    usart.announce_ready();
    hprintln!(
        "fil ready protocol={} calibration_instructions={} calibration_ticks={}",
        PROTOCOL_VERSION,
        clock::CALIBRATION_INSTRUCTIONS,
        calibration
    );
    // What a span's own measurement costs (two clock reads, two counter reads).
    let mut probe = LinkMeter::default();
    probe.begin(&usart);
    probe.end(&usart, Span::Command);
    hprintln!("fil meter overhead_ticks={}", probe.command.sum);
    let mut link = Link::<Paper, _>::new(usart);
    let mut meter = LinkMeter::default();
    let served = brain.serve(&mut link, &mut meter);
    let total = clock::now();
    let stats = *link.stats();
    hprintln!(
        "fil link frames_ok={} frames_refused={} delivered={} duplicates={} stale={} gaps={} sessions={} refusals={} garbled={} frames_sent={}",
        stats.frames_ok,
        stats.frame_errors.total(),
        stats.delivered,
        stats.duplicates,
        stats.stale,
        stats.gaps,
        stats.sessions,
        stats.refusals,
        stats.garbled,
        stats.frames_sent
    );
    hprintln!(
        "fil cost observation_count={} observation_ticks_sum={} observation_ticks_max={} command_count={} command_ticks_sum={} command_ticks_max={} waited_ticks={} total_ticks={} stack_bytes={}",
        meter.observation.count,
        meter.observation.sum,
        meter.observation.max,
        meter.command.count,
        meter.command.sum,
        meter.command.max,
        link.transport().waited(),
        total,
        stack_used()
    );
    match served {
        Ok(()) => {
            hprintln!("fil end result=stopped");
            finish(true)
        }
        Err(e) => {
            hprintln!("fil end result=link_failed error={:?}", e);
            finish(false)
        }
    }
}
