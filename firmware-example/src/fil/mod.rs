//! The robot's brain for *firmware in the loop*, for any task the link carries: the
//! code the FIL binaries share (`fil`, the paper's camera task; `fil-obstacle`, the
//! obstacle task), behind their feature `fil`. Each binary is its brain's static
//! home, its SysTick handler and a call to [`serve`].
//!
//! The firmware runs in QEMU (netduinoplus2) as the robot, `sim-host fil` is its
//! body and arena, and they talk over USART1 — the first `-serial` chardev — with
//! `ssrl-link`'s protocol. It is [`ssrl_link::brain::Brain`] on [`usart::Usart1`]:
//! the very same `ssrl_nostd::run_trial` as the host-only simulator, its four HAL
//! seams served over the link (a step's observation comes in, its wheel command goes
//! out). The host begins each lifetime with the controller's seed; the controller
//! (the task's learner, or the random control) is built here from it and learns
//! here.
//!
//! ```text
//! cargo build --release --features fil --bin fil --bin fil-obstacle   # in firmware-example/
//! sim-host fil --lifetimes 1 --trials 50                # builds them, starts QEMU, runs
//! ```
//!
//! Start-up ([`serve`]): SysTick as a 64-bit tick counter, a calibration loop, the
//! brain written in its home, USART1 enabled, one `0x00` sent (the host waits for
//! it, so nothing it sends is dropped by a receiver not yet enabled), then `fil
//! ready …` over semihosting, naming the task last (`task=paper`, `task=obstacle`).
//! The session ends with the host's `Stop`: the firmware prints what it counted
//! (`fil link …`, `fil cost …`) and exits 0; a failed link (or a host silent for
//! 2²⁷ ticks) exits 1, and so does a panic.
//!
//! What the link costs is measured here: SysTick ticks inside each step's
//! `Sensor::sense` (receive, check, decode, convert the observation) and
//! `Actuator::actuate` (encode and send the command), minus the ticks spent waiting
//! for bytes — deterministic under `-icount`, turned into instructions with the
//! calibration. The host parses every `fil …` line (`ssrl-remote`'s
//! `fil/report.rs`): their fields keep their names and order.

pub mod clock;
pub mod usart;

use core::mem::MaybeUninit;

use cortex_m_semihosting::{hprint, hprintln};
use ssrl_link::brain::{Brain, Meter, Span};
use ssrl_link::{Link, PROTOCOL_VERSION, RobotTask};

use crate::finish;
use crate::measure::stack;
use usart::Usart1;

/// Count and sum of some spans' ticks.
#[derive(Clone, Copy, Default)]
struct Stats {
    count: u32,
    sum: u64,
    max: u64,
}

impl Stats {
    #[inline]
    fn add(&mut self, ticks: u64) {
        self.count = self.count.saturating_add(1);
        self.sum = self.sum.saturating_add(ticks);
        self.max = self.max.max(ticks);
    }
}

/// Times each control step's link work with SysTick, without the waits for bytes.
///
/// Its methods, [`Stats::add`] and USART1's per-byte ones are `#[inline]`: this
/// library's non-generic code is compiled before LTO meets its generic callers, and
/// without the hints the link measured ~240 instructions a step more (4 105 against
/// 3 866, the paper's task) than when this code lived in the `fil` binary itself.
#[derive(Default)]
struct LinkMeter {
    begin: u64,
    waited_at_begin: u64,
    observation: Stats,
    command: Stats,
}

impl Meter<Usart1> for LinkMeter {
    #[inline]
    fn begin(&mut self, io: &Usart1) {
        self.waited_at_begin = io.waited();
        self.begin = clock::now();
    }

    #[inline]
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

/// Serves the host as task `K`'s brain until it says `Stop` (exit 0) or the link
/// fails (exit 1), printing the `fil …` lines on the way.
///
/// `home` is the brain's static home, in `.bss`: it is written in place here, once
/// the clock has started and been calibrated (a `const` value the compiler stores
/// field by field), so the brain (4.3 KiB for the paper's task, 3.8 KiB for the
/// obstacle task) never passes through the stack. The binary's SysTick handler must
/// call [`clock::wrapped`].
pub fn serve<K: RobotTask>(home: &'static mut MaybeUninit<Brain<K>>) -> ! {
    let Some(core) = cortex_m::Peripherals::take() else {
        hprintln!("fil error=core peripherals taken");
        finish(false)
    };
    clock::start(core.SYST);
    let calibration = clock::calibrate();
    let brain = home.write(Brain::new());
    let mut usart = Usart1::enable();
    usart.announce_ready();
    hprint!(
        "fil ready protocol={} calibration_instructions={} calibration_ticks={} task=",
        PROTOCOL_VERSION,
        clock::CALIBRATION_INSTRUCTIONS,
        calibration
    );
    // The name written as it is, not formatted: `{}` on a `&str` links core's
    // padding code (~1.5 KiB of flash) that no other line needs.
    hprint!(K::NAME);
    hprintln!();
    // What a span's own measurement costs (two clock reads, two counter reads).
    let mut probe = LinkMeter::default();
    probe.begin(&usart);
    probe.end(&usart, Span::Command);
    hprintln!("fil meter overhead_ticks={}", probe.command.sum);
    let mut link = Link::<K, _>::new(usart);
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
        // How deep the stack went: cortex-m-rt's `paint-stack` fills it before `main`.
        stack::top() - stack::lowest_used()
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
