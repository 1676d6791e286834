//! Bring-up (selector 3): the first power-on of a real robot. Each device is checked on
//! its own (`epuck2::bringup::Runner`: a failure is reported and the next check runs),
//! each figure is printed beside the range a healthy board gives, and one camera band
//! is dumped as hex for `band2png.py` to save as a PNG. The robot must be lifted (the
//! wheels turn for 1 s). README.md's "First flash" says what each line should read.
//!
//! Not checked: the proximity sensors (no driver in this firmware yet), reported as
//! `skipped`.

use core::fmt::{self, Write};

use epuck2::bringup::{Expect, Outcome, Runner, dump_band, expected_half_steps, idcode, is_f407};
use epuck2::safety::LoopEvent;
use epuck2::stepper::StepRate;

use crate::board;
use crate::camera::{BAND_WORDS, CAPTURE, Camera};
use crate::log::Log;
use crate::motors::{self, Wheels};
use crate::tick::{self, ControlTick};

/// What bring-up checks.
pub struct Devices<'a> {
    /// The camera, if it started.
    pub camera: Option<&'a mut Camera>,
    /// Both wheels.
    pub wheels: &'a mut Wheels,
    /// The control tick.
    pub tick: &'a mut ControlTick,
    /// For the chip's ID.
    pub dbgmcu: &'a stm32f4xx_hal::pac::DBGMCU,
}

/// The stack's paint: a word the firmware never writes otherwise.
const PAINT: u32 = 0xC0FF_EE5A;
/// Left unpainted below the current stack pointer when painting (the painter's own
/// frame and anything it calls).
const PAINT_MARGIN: usize = 256;

// SAFETY: both symbols are defined by cortex-m-rt's link.x (`__sheap`: the first
// address after .bss/.uninit, 4-aligned; `_stack_start`: the top of RAM); only their
// addresses are taken.
unsafe extern "C" {
    static mut __sheap: u32;
    static _stack_start: u32;
}

/// Paints the unused stack (from the end of static RAM up to just below the stack
/// pointer) with [`PAINT`]; [`stack_high_water`] finds how far it was overwritten.
#[inline(never)]
pub fn paint_stack() {
    let sp = cortex_m::register::msp::read() as usize;
    let bottom = core::ptr::addr_of_mut!(__sheap);
    let mut p = bottom;
    while (p as usize) + PAINT_MARGIN < sp {
        // SAFETY: [__sheap, sp − margin) is RAM no one uses yet: above every static
        // (cortex-m-rt's link.x puts __sheap after .bss and .uninit, and this firmware
        // has no heap) and below the live stack; volatile, so the loop is not elided.
        unsafe {
            core::ptr::write_volatile(p, PAINT);
            p = p.add(1);
        }
    }
}

/// The deepest the stack has reached, in bytes from its top (`_stack_start`).
pub fn stack_high_water() -> u32 {
    let bottom = core::ptr::addr_of_mut!(__sheap) as *const u32;
    let top = core::ptr::addr_of!(_stack_start) as usize;
    let mut p = bottom;
    // SAFETY: reads between __sheap and the stack's top, all RAM; stops at the first
    // word that is not the paint (the deepest the stack has been).
    unsafe {
        while (p as usize) < top && core::ptr::read_volatile(p) == PAINT {
            p = p.add(1);
        }
    }
    (top - p as usize) as u32
}

/// The log, feeding the watchdog as it goes: a band dump takes ~0.45 s at 115200 baud,
/// longer than the watchdog's shortest timeout, with the wheels stopped.
struct Feeding<'a>(&'a mut Log);

impl Write for Feeding<'_> {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        if motors::stopped() {
            board::feed(LoopEvent::IdleWheelsStopped);
        }
        self.0.write_str(s)
    }
}

fn us(cycles: u32) -> u32 {
    cycles / (epuck2::clocks::SYSCLK_HZ / 1_000_000)
}

/// Runs every check, each on its own, and reports. Not inlined into `main` (cold: once
/// per power-on).
#[inline(never)]
#[cold]
pub fn run(d: Devices<'_>, log: &mut Log) {
    let Devices {
        mut camera,
        wheels,
        tick,
        dbgmcu,
    } = d;
    wheels.stop();
    let mut r = Runner::new(Feeding(log));

    r.check("mcu", &mut |out| {
        let raw = board::idcode(dbgmcu);
        let (dev, rev) = idcode(raw);
        let _ = write!(
            out,
            "dev_id=0x{dev:03X} rev_id=0x{rev:04X} expect_dev_id=0x413"
        );
        if is_f407(raw) {
            Outcome::Ok
        } else {
            Outcome::Failed
        }
    });
    // The clocks were checked at boot (a mismatch halts there, before this).
    r.check("clocks", &mut |out| {
        let _ = out.write_str("sysclk=168000000 checked_at_boot");
        Outcome::Ok
    });
    r.check("camera", &mut |out| match camera.as_deref() {
        Some(c) => {
            let _ = write!(out, "chip_id=0x{:04X} expect=0x8030", c.chip_id);
            if c.chip_id == epuck2::camera::po8030::CHIP_ID {
                Outcome::Ok
            } else {
                Outcome::Failed
            }
        }
        None => {
            let _ = out.write_str("not_started (see camera=FAIL above)");
            Outcome::Failed
        }
    });

    // One second of the control loop with the wheels stopped: the camera's figures.
    let overruns_before = tick.overruns();
    let mut lines_ok = 0u32;
    let mut line =
        [ssrl_nostd::paper::vision::Pixel::Background; ssrl_nostd::paper::vision::CAMERA_PIXELS];
    for _ in 0..tick::CONTROL_HZ {
        wheels.stop();
        if let Some(c) = camera.as_deref_mut()
            && c.capture_line(&mut line).is_ok()
        {
            lines_ok += 1;
        }
        board::feed(LoopEvent::IdleWheelsStopped);
        tick.wait();
    }
    let cam = camera.as_deref();
    r.figure(
        "camera_lines_per_s",
        cam.map(|_| lines_ok),
        Expect::exactly(tick::CONTROL_HZ),
    );
    r.figure(
        "frame_period_us",
        cam.map(|c| us(c.frame_period_cycles())),
        Expect::range(20_000, 250_000),
    );
    r.figure(
        "capture_us",
        cam.map(|c| us(c.last.capture_cycles)),
        Expect::range(1, 200),
    );
    r.figure(
        "reduce_us",
        cam.map(|c| us(c.last.reduce_cycles)),
        Expect::range(1, 2_000),
    );
    let counts = cam.map(|c| c.counts());
    r.figure(
        "frames_used",
        counts.map(|c| c.used),
        Expect::range(4, tick::CONTROL_HZ),
    );
    r.figure("frames_torn", counts.map(|c| c.torn), Expect::exactly(0));
    r.figure(
        "frames_out_of_step",
        counts.map(|c| c.out_of_step),
        Expect::exactly(0),
    );
    r.figure(
        "dma_fatal_errors",
        counts.map(|c| c.dma_errors),
        Expect::exactly(0),
    );
    r.figure(
        "dma_fifo_errors",
        counts.map(|c| c.fifo_errors),
        Expect::exactly(0),
    );
    r.figure(
        "dcmi_overruns",
        counts.map(|c| c.dcmi_overruns),
        Expect::exactly(0),
    );
    r.figure(
        "control_overruns",
        Some(tick.overruns().wrapping_sub(overruns_before)),
        Expect::exactly(0),
    );

    // The wheels: 1 s forward at 5 cm/s, each wheel's half-steps against the count
    // the step interrupt's ticks give.
    let rate = StepRate::from_surface_speed(5.0).unwrap_or(StepRate::ZERO);
    let (l0, r0) = wheels.half_steps();
    let t0 = wheels.ticks();
    for _ in 0..tick::CONTROL_HZ {
        wheels.set(rate, rate);
        board::feed(LoopEvent::StepHealthy);
        tick.wait();
    }
    wheels.stop();
    let ticks = wheels.ticks().wrapping_sub(t0);
    let (l1, r1) = wheels.half_steps();
    let expect = expected_half_steps(
        rate.milli_half_steps_per_second().unsigned_abs(),
        ticks,
        motors::STEP_TICK_HZ,
    );
    let steps = Expect::range(expect.saturating_sub(1), expect + 1);
    r.figure(
        "wheel_left_half_steps",
        u32::try_from(l1.wrapping_sub(l0)).ok(),
        steps,
    );
    r.figure(
        "wheel_right_half_steps",
        u32::try_from(r1.wrapping_sub(r0)).ok(),
        steps,
    );
    r.figure(
        "coil_faults",
        Some(wheels.coil_faults()),
        Expect::exactly(0),
    );

    // The dead-man: command a move, then stop commanding for 150 ms (more than its
    // 100 ms bound): the interrupt must stop the wheels by itself.
    let trips0 = wheels.deadman_trips();
    wheels.set(rate, rate);
    cortex_m::asm::delay(epuck2::clocks::SYSCLK_HZ / 1000 * 150);
    let (la, ra) = wheels.half_steps();
    cortex_m::asm::delay(epuck2::clocks::SYSCLK_HZ / 1000 * 20);
    let (lb, rb) = wheels.half_steps();
    wheels.stop();
    r.figure(
        "deadman_trips",
        Some(wheels.deadman_trips().wrapping_sub(trips0)),
        Expect::exactly(1),
    );
    r.figure(
        "deadman_half_steps_after_trip",
        Some((lb.wrapping_sub(la).unsigned_abs()).max(rb.wrapping_sub(ra).unsigned_abs())),
        Expect::exactly(0),
    );

    let (isr_max, _) = wheels.isr_cycles();
    r.figure(
        "step_isr_max_cycles",
        Some(isr_max),
        Expect::range(1, 1_680),
    );
    r.figure(
        "stack_high_water_bytes",
        Some(stack_high_water()),
        Expect::range(256, 32_768),
    );
    r.check("proximity", &mut |_| {
        Outcome::Skipped("no_proximity_driver_in_this_firmware")
    });

    // One band, as hex, for band2png.py.
    r.check("band", &mut |out| {
        let Some(c) = camera.as_deref_mut() else {
            let _ = out.write_str("no_camera");
            return Outcome::Failed;
        };
        let mut band = [0u32; BAND_WORDS];
        let start = epuck2::clocks::SYSCLK_HZ;
        let mut waited = 0u32;
        while c.take_band(&mut band).is_none() {
            cortex_m::asm::delay(start / 1000);
            waited += 1;
            if waited > 250 {
                let _ = out.write_str("no_fresh_band_in_250ms");
                return Outcome::Failed;
            }
        }
        match dump_band(
            out.log(),
            &band,
            usize::from(CAPTURE.columns()),
            usize::from(CAPTURE.rows()),
        ) {
            Ok(()) => {
                let _ = write!(out, "columns={} rows={}", CAPTURE.columns(), CAPTURE.rows());
                Outcome::Ok
            }
            Err(e) => {
                let _ = write!(out, "{e:?}");
                Outcome::Failed
            }
        }
    });
    let _ = r.finish();
}
