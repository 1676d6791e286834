//! SSRL on a real e-puck2 (STM32F407): clocks from the 24 MHz HSE to 168 MHz, both
//! steppers from a 50 kHz timer interrupt, the PO8030 camera line by DCMI + DMA, the
//! control tick from TIM2, logs over the programmer's UART passthrough.
//!
//! The selector (the 16-position rotary switch, read once at boot) picks what runs:
//!
//! | position | mode |
//! |---|---|
//! | 0 (and 5–15) | camera monitor: the classified line, capture timings and frame counters every control tick, wheels off |
//! | 1 | wheel check: 1 s each of forward, backward, spin left, spin right at 5 cm/s, then the monitor |
//! | 2 | trials: lifetimes of the paper's learner (or the random control) through `ssrl_nostd::run_trial` on this body, the arena (placing the robot, the light's worth) the operator's over USART3: run `sim-host operator --serial PORT` on the host (`robot.rs`) |
//! | 3 | bring-up: chip IDs, the camera's frame period and counters, the step interrupt's cycles, the stack's high-water mark, a wheel move's step counts, the dead-man, one camera band dumped for `band2png.py` (`bringup.rs`), then the monitor |
//! | 4 | obstacle avoidance, standalone: the IR sensors calibrated, then `ssrl_nostd::obstacle`'s learner trial after trial through `run_trial` on this body, no operator; a trial begins where the robot is (after a contact it backs off and turns away first); the learned state saved to flash (ssrl-store, sectors 10–11) every 10 trials and resumed at boot (`obstacle.rs`) |
//!
//! The independent watchdog runs in every mode once the boot is over (500 ms, fed only
//! by a healthy control step or an idle wait with the wheels stopped), and the step
//! interrupt's dead-man stops the wheels 100 ms after the loop last commanded them.
//!
//! Nothing here has run on a real robot: it builds and passes clippy; its logic is
//! tested on the host in the `epuck2` crate.
#![no_std]
#![no_main]

mod board;
mod bringup;
mod camera;
mod ir;
mod log;
mod motors;
mod obstacle;
mod robot;
mod tick;

use core::cell::RefCell;
use core::fmt::Write as _;
use core::mem::MaybeUninit;

use cortex_m_rt::{ExceptionFrame, entry, exception};
use epuck2::stepper::StepRate;
use ssrl_link::Link;
use ssrl_link::paper::Brain;
use ssrl_nostd::paper::vision::{CAMERA_PIXELS, Pixel};
use stm32f4xx_hal::pac;
use stm32f4xx_hal::prelude::*;
use stm32f4xx_hal::rcc::Config as RccConfig;

use epuck2::safety::LoopEvent;

use crate::camera::{Camera, CameraPins};
use crate::log::Log;
use crate::motors::Wheels;
use crate::tick::ControlTick;

#[entry]
fn main() -> ! {
    // Before anything uses the stack below main's frame: mark it, so bring-up can
    // report how deep it ever went.
    bringup::paint_stack();
    let (Some(dp), Some(mut cp)) = (pac::Peripherals::take(), cortex_m::Peripherals::take()) else {
        panic!("peripherals taken twice");
    };
    let reset_cause = board::reset_cause(&dp.RCC);
    cp.DCB.enable_trace();
    cp.DWT.enable_cycle_counter();

    // HSE 24 MHz from an oscillator (bypass) → 168 MHz; the HAL sets 5 wait states.
    let mut rcc = dp.RCC.freeze(
        RccConfig::hse(24.MHz())
            .bypass_hse_oscillator()
            .sysclk(168.MHz())
            .hclk(168.MHz())
            .pclk1(42.MHz())
            .pclk2(84.MHz())
            .require_pll48clk(),
    );
    let gpioa = dp.GPIOA.split(&mut rcc);
    let gpiob = dp.GPIOB.split(&mut rcc);
    let gpioc = dp.GPIOC.split(&mut rcc);
    let gpiod = dp.GPIOD.split(&mut rcc);
    let gpioe = dp.GPIOE.split(&mut rcc);

    // The motors first: their inputs float at reset, so drive them low before
    // anything slow (the camera's 1 s wake-up).
    let left = [
        gpioe.pe9.into_push_pull_output().erase_number(),
        gpioe.pe8.into_push_pull_output().erase_number(),
        gpioe.pe11.into_push_pull_output().erase_number(),
        gpioe.pe10.into_push_pull_output().erase_number(),
    ];
    let right = [
        gpioe.pe13.into_push_pull_output().erase_number(),
        gpioe.pe12.into_push_pull_output().erase_number(),
        gpioe.pe14.into_push_pull_output().erase_number(),
        gpioe.pe15.into_push_pull_output().erase_number(),
    ];
    let wheels = Wheels::start(dp.TIM3, left, right, &mut rcc);
    // Then the other pins GCtronic's board file drives at reset: LEDs off, IR emitters
    // off, the audio amplifier off, the SPI chip-selects of the unused devices high.
    let ir_pulses = board::safe_pins(
        gpiod.pd5,
        gpiod.pd6,
        gpiod.pd10,
        gpiod.pd11,
        gpiob.pb2,
        gpiod.pd14,
        (gpiob.pb12, gpiob.pb14, gpioe.pe2, gpioe.pe3),
        gpiod.pd7,
        (gpioa.pa15, gpiob.pb10, gpiod.pd12),
    );

    // USART3, PD8 TX / PD9 RX, 115200 8N1: the programmer's passthrough (log.rs).
    let (mut log, rx) =
        match dp
            .USART3
            .serial::<u8>((gpiod.pd8, gpiod.pd9), 115_200.bps(), &mut rcc)
        {
            Ok(serial) => {
                let (tx, rx) = serial.split();
                (Log::new(tx), rx)
            }
            Err(_) => panic!("USART3 refused 115200 baud"),
        };
    log!(
        log,
        "boot=firmware-epuck2 version={} reset_cause={}",
        env!("CARGO_PKG_VERSION"),
        reset_cause
    );
    match board::check_clocks(&rcc.clocks, &rcc, &dp.FLASH) {
        Ok(()) => log!(
            log,
            "clocks=ok sysclk=168000000 hse=24000000(bypass) pll=12/168/2/7 flash_ws=5"
        ),
        Err(e) => {
            log!(log, "clocks=FAIL {:?}", e);
            halt(&mut log);
        }
    }
    let mut wheels = match wheels {
        Ok(w) => w,
        Err(e) => {
            log!(log, "wheels=FAIL {:?}", e);
            halt(&mut log);
        }
    };
    let mut tick = match ControlTick::start(dp.TIM2, &mut rcc) {
        Ok(t) => t,
        Err(e) => {
            log!(log, "tick=FAIL {:?}", e);
            halt(&mut log);
        }
    };

    // Selector: SEL_0 PC13, SEL_1 PC14, SEL_2 PC15, SEL_3 PD4, pulled down
    // (board.h; `get_selector` in src/selector.c adds them as bits 0–3). The pulls are
    // set here, just before the read: wait for them to settle, read twice, agree
    // (`epuck2::selector`).
    let (sel0, sel1, sel2, sel3) = (
        gpioc.pc13.into_pull_down_input(),
        gpioc.pc14.into_pull_down_input(),
        gpioc.pc15.into_pull_down_input(),
        gpiod.pd4.into_pull_down_input(),
    );
    let selector = epuck2::selector::read_stable(
        || {
            [
                sel0.is_high(),
                sel1.is_high(),
                sel2.is_high(),
                sel3.is_high(),
            ]
        },
        || {
            cortex_m::asm::delay(
                epuck2::selector::SETTLE_US * (epuck2::clocks::SYSCLK_HZ / 1_000_000),
            )
        },
    );
    let selector = match selector {
        Ok(p) => {
            log!(log, "selector={}", p);
            p
        }
        Err(e) => {
            log!(log, "selector=unstable {:?} mode=monitor", e);
            0
        }
    };

    let pins = CameraPins {
        mclk: gpioa.pa0,
        scl: gpiob.pb8,
        sda: gpiob.pb9,
        hsync: gpioa.pa4,
        pclk: gpioa.pa6,
        vsync: gpiob.pb7,
        data: (
            gpioc.pc6, gpioc.pc7, gpioe.pe0, gpioe.pe1, gpioe.pe4, gpiob.pb6, gpioe.pe5, gpioe.pe6,
        ),
    };
    // A camera failure is reported and does not stop the modes that do not need it
    // (the wheel check, bring-up's other checks).
    let mut camera = match Camera::start(pins, dp.TIM5, dp.I2C1, dp.DCMI, dp.DMA2, &mut rcc) {
        Ok(c) => {
            log!(
                log,
                "camera=ok chip=0x{:04X} band=160x8 bytes={} buffers=2",
                c.chip_id,
                camera::BAND_WORDS * 4
            );
            Ok(c)
        }
        Err(e) => {
            log!(log, "camera=FAIL {:?}", e);
            Err(e)
        }
    };

    // The boot is over: from here a stalled loop resets the robot.
    match board::Watchdog::start(dp.IWDG, &dp.DBGMCU) {
        Ok(_) => log!(
            log,
            "watchdog=on timeout_ms={} deadman_ms=100",
            epuck2::safety::WATCHDOG_TIMEOUT_MS
        ),
        Err(e) => log!(log, "watchdog=FAIL {:?}", e),
    }

    match selector {
        1 => wheel_check(&mut wheels, &mut tick, &mut log),
        2 => match camera.as_mut() {
            Ok(camera) => trials(camera, &mut wheels, &mut tick, rx, &mut log),
            Err(_) => log!(log, "trials=not_started camera=FAIL"),
        },
        3 => bringup::run(
            bringup::Devices {
                camera: camera.as_mut().ok(),
                wheels: &mut wheels,
                tick: &mut tick,
                dbgmcu: &dp.DBGMCU,
            },
            &mut log,
        ),
        4 => {
            // IR0 … IR7 as analog inputs (GCtronic's board.h sets them so at reset).
            let ir_pins = ir::IrPins {
                ir0: gpioc.pc2.into_analog(),
                ir1: gpioc.pc3.into_analog(),
                ir2: gpioc.pc4.into_analog(),
                ir3: gpioc.pc5.into_analog(),
                ir4: gpiob.pb1.into_analog(),
                ir5: gpiob.pb0.into_analog(),
                ir6: gpioc.pc0.into_analog(),
                ir7: gpioc.pc1.into_analog(),
            };
            match ir::start(dp.ADC1, ir_pins, ir_pulses, &mut rcc) {
                Ok(mut ir) => obstacle::run(&mut ir, &mut wheels, &mut tick, dp.FLASH, &mut log),
                Err(e) => log!(log, "ir=FAIL {:?} obstacle=not_started", e),
            }
        }
        _ => {}
    }
    match camera.as_mut() {
        Ok(camera) => {
            log!(log, "mode=monitor");
            monitor(camera, &mut wheels, &mut tick, &mut log)
        }
        Err(_) => {
            log!(log, "mode=idle camera=FAIL wheels=stopped");
            wheels.stop();
            loop {
                board::feed(LoopEvent::IdleWheelsStopped);
                tick.wait();
            }
        }
    }
}

/// Lifetimes as the operator asks for them (`sim-host operator`), until they send
/// Stop: the controller seeds, trial counts and light values are the operator's
/// (their experiment file), the body and the control loop this robot's.
fn trials(
    camera: &mut Camera,
    wheels: &mut Wheels,
    tick: &mut ControlTick,
    rx: stm32f4xx_hal::serial::Rx<pac::USART3>,
    log: &mut Log,
) {
    // Built in place: the ~4.3 KiB brain (learner, random control) never crosses the
    // stack.
    let Some(slot) = cortex_m::singleton!(: MaybeUninit<Brain> = MaybeUninit::uninit()) else {
        return;
    };
    let brain = slot.write(Brain::new());
    log!(
        log,
        "mode=trials link=ssrl-link protocol={} waiting_for=sim-host_operator",
        ssrl_link::PROTOCOL_VERSION
    );
    let shared = RefCell::new(log);
    let mut link = Link::new(robot::Uart { rx, log: &shared });
    let mut body = robot::Body::new(ssrl_nostd::hal::Robot {
        sensor: robot::LineSensor(camera),
        actuator: robot::StepperWheels(wheels),
        clock: robot::Clock(tick),
        arena: (),
    });
    let served = brain.serve_operated(&mut link, &mut body);
    let overruns = body.robot.clock.0.overruns();
    let status = brain.learner().map(|l| l.trials());
    let mut log = shared.borrow_mut();
    let log: &mut Log = &mut log;
    match served {
        Ok(()) => log!(
            log,
            "trials=stopped by=operator learner_trials={:?} overruns={}",
            status,
            overruns
        ),
        Err(e) => log!(log, "trials=stopped error={:?}", e),
    }
}

/// Each wheel direction for one second at 5 cm/s (388 steps/s), then stop.
fn wheel_check(wheels: &mut Wheels, tick: &mut ControlTick, log: &mut Log) {
    let Ok(v) = StepRate::from_surface_speed(5.0) else {
        return;
    };
    for (name, left, right) in [
        ("forward", v, v),
        ("backward", v.reversed(), v.reversed()),
        ("spin_left", v.reversed(), v),
        ("spin_right", v, v.reversed()),
    ] {
        log!(
            log,
            "wheels={} left_milli_half_steps={} right={}",
            name,
            left.milli_half_steps_per_second(),
            right.milli_half_steps_per_second()
        );
        for _ in 0..tick::CONTROL_HZ {
            // Every period, as a control step does: the dead-man's kick.
            wheels.set(left, right);
            board::feed(LoopEvent::StepHealthy);
            tick.wait();
        }
    }
    wheels.stop();
    log!(
        log,
        "wheels=stopped ticks={} coil_faults={} deadman_trips={}",
        wheels.ticks(),
        wheels.coil_faults(),
        wheels.deadman_trips()
    );
}

/// The classified line every control tick: `R`, `G`, `B` or `.` per pixel, pixel 0
/// (the robot's right) last, so the text reads as the robot sees.
fn monitor(camera: &mut Camera, wheels: &mut Wheels, tick: &mut ControlTick, log: &mut Log) -> ! {
    wheels.stop();
    let mut line = [Pixel::Background; CAMERA_PIXELS];
    let mut text = [b'.'; CAMERA_PIXELS];
    let (mut last_ticks, mut last_total) = (wheels.ticks(), wheels.isr_cycles().1);
    loop {
        // The step interrupt's share of the CPU over the last period, in 0.1 %.
        let (isr_max, isr_total) = wheels.isr_cycles();
        let ticks = wheels.ticks();
        let busy = isr_total.wrapping_sub(last_total);
        let elapsed = u64::from(ticks.wrapping_sub(last_ticks).max(1))
            * u64::from(epuck2::clocks::SYSCLK_HZ / motors::STEP_TICK_HZ);
        let isr_load_permille = u64::from(busy) * 1000 / elapsed;
        (last_ticks, last_total) = (ticks, isr_total);
        match camera.capture_line(&mut line) {
            Ok(()) => {
                for (t, p) in text.iter_mut().zip(line.iter().rev()) {
                    *t = match p {
                        Pixel::Background => b'.',
                        Pixel::Light(ssrl_nostd::paper::vision::LightColour::Red) => b'R',
                        Pixel::Light(ssrl_nostd::paper::vision::LightColour::Green) => b'G',
                        Pixel::Light(ssrl_nostd::paper::vision::LightColour::Blue) => b'B',
                    };
                }
                let shown = core::str::from_utf8(&text).unwrap_or("?");
                let c = camera.counts();
                log!(
                    log,
                    "line={} capture_us={} reduce_us={} frame_us={} overruns={} frames=used:{},stale:{},dropped:{},torn:{},out_of_step:{} dma=fifo:{},fatal:{},dcmi_ovr:{} step_isr_max_cycles={} step_isr_load_permille={}",
                    shown,
                    camera.last.capture_cycles / 168,
                    camera.last.reduce_cycles / 168,
                    camera.frame_period_cycles() / 168,
                    tick.overruns(),
                    c.used,
                    c.stale,
                    c.dropped,
                    c.torn,
                    c.out_of_step,
                    c.fifo_errors,
                    c.dma_errors,
                    c.dcmi_overruns,
                    isr_max,
                    isr_load_permille
                );
                // The wheels are stopped in this mode: the step is healthy.
                wheels.stop();
                board::feed(LoopEvent::StepHealthy);
            }
            Err(e) => {
                log!(log, "line=FAIL {:?}", e);
                board::feed(LoopEvent::StepFailed);
            }
        }
        tick.wait();
    }
}

/// Stops here after a failed boot check, motors released.
fn halt(log: &mut Log) -> ! {
    // SAFETY: interrupts go off first; nothing runs after this.
    cortex_m::interrupt::disable();
    unsafe { motors::emergency_release() };
    log!(log, "halted");
    loop {
        cortex_m::asm::wfe();
    }
}

#[panic_handler]
fn panic(info: &core::panic::PanicInfo) -> ! {
    cortex_m::interrupt::disable();
    // SAFETY: interrupts are off and this never returns: nothing else touches GPIOE,
    // the NVIC or USART3 from here on.
    unsafe { motors::emergency_release() };
    let mut out = unsafe { log::PanicWriter::steal() };
    match info.location() {
        Some(l) => {
            let _ = write!(out, "\r\npanic at {}:{}\r\n", l.file(), l.line());
        }
        None => {
            let _ = out.write_str("\r\npanic\r\n");
        }
    }
    loop {
        cortex_m::asm::wfe();
    }
}

#[exception]
unsafe fn HardFault(frame: &ExceptionFrame) -> ! {
    // The step interrupt cannot preempt a HardFault: release the coils, or they stay
    // energised (and heat) for as long as the robot is on.
    // SAFETY: a HardFault never returns; nothing else runs.
    unsafe { motors::emergency_release() };
    let mut out = unsafe { log::PanicWriter::steal() };
    let _ = write!(out, "\r\nhardfault pc=0x{:08X}\r\n", frame.pc());
    loop {
        cortex_m::asm::wfe();
    }
}
