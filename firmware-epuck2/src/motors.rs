//! The wheels on the robot: both steppers advanced by one TIM3 interrupt at
//! [`STEP_TICK_HZ`], their rates set from the control loop through atomics.
//!
//! Pins (IN1–IN4 order, `ChibiOS_ext/os/hal/boards/epuck2/board.h`,
//! e-puck2/e-puck2_main-processor): left `GPIOE_MOT_L_IN1` PE9, `IN2` PE8, `IN3` PE11,
//! `IN4` PE10; right `GPIOE_MOT_R_IN1` PE13, `IN2` PE12, `IN3` PE14, `IN4` PE15; all
//! push-pull outputs. GCtronic steps each motor from its own timer (TIM3 right, TIM4
//! left, `src/motors.c`) with a period of 1/rate; here one fixed 50 kHz tick drives
//! both through `epuck2::stepper::Stepper`'s accumulator, so a new rate applies within
//! 20 µs whatever the old period was.
//!
//! **Dead-man**: every rate the control loop sets is a kick; when the wheels have a
//! non-zero rate and no kick has come for `epuck2::safety::STEP_DEADMAN_TICKS`
//! (100 ms, three control periods), the interrupt stops both wheels itself and counts
//! the trip; the next command from the loop drives them again.

use core::cell::RefCell;
use core::sync::atomic::{AtomicI32, AtomicU32, Ordering};

use cortex_m::interrupt::Mutex;
use epuck2::clocks::{TIMCLK1_HZ, TimerPeriod};
use epuck2::safety::{DeadMan, STEP_DEADMAN_TICKS, Verdict};
use epuck2::stepper::{Motor, Mounting, StepRate, Stepper, StepperDriver};
use stm32f4xx_hal::gpio::{Output, gpioe::PEn};
use stm32f4xx_hal::pac::{self, Interrupt, TIM3, interrupt};
use stm32f4xx_hal::rcc::{Enable, Rcc, Reset};

/// The stepper tick, Hz: 20 µs, so a half-step lands within 20 µs of its ideal time
/// (±4.5 % of the shortest period, 455 µs at 1100 steps/s).
pub const STEP_TICK_HZ: u32 = 50_000;

/// The GPIOE pins of both motors, PE8–PE15.
const MOTOR_PINS_MASK: u32 = 0xFF00;

type Driver = StepperDriver<PEn<Output>>;

struct Isr {
    tim: TIM3,
    left: Driver,
    right: Driver,
    deadman: DeadMan,
}

static HANDOFF: Mutex<RefCell<Option<Isr>>> = Mutex::new(RefCell::new(None));
static LEFT_RATE: AtomicI32 = AtomicI32::new(0);
static RIGHT_RATE: AtomicI32 = AtomicI32::new(0);
static COIL_FAULTS: AtomicU32 = AtomicU32::new(0);
static TICKS: AtomicU32 = AtomicU32::new(0);
static ISR_CYCLES_MAX: AtomicU32 = AtomicU32::new(0);
static ISR_CYCLES_TOTAL: AtomicU32 = AtomicU32::new(0);
/// Incremented by every rate the control loop sets: the dead-man's kick.
static KICKS: AtomicU32 = AtomicU32::new(0);
static DEADMAN_TRIPS: AtomicU32 = AtomicU32::new(0);
static LEFT_HALF_STEPS: AtomicI32 = AtomicI32::new(0);
static RIGHT_HALF_STEPS: AtomicI32 = AtomicI32::new(0);

/// Why the wheels could not be started.
#[derive(Debug)]
#[allow(dead_code, reason = "the fields are read by Debug, in the log")]
pub enum WheelsError {
    /// The tick does not divide the timer clock (a firmware constant is wrong).
    Timer(epuck2::clocks::ClockError),
    /// The tick rate is outside what a `Stepper` accepts.
    Stepper(epuck2::stepper::StepperError),
    /// The dead-man's bound is out of range (a firmware constant is wrong).
    DeadMan(epuck2::safety::DeadManError),
    /// A coil input could not be driven low at start.
    Coil(epuck2::stepper::CoilError),
}

/// The control side of the wheels.
pub struct Wheels {
    _owned: (),
}

impl Wheels {
    /// Releases all eight coil inputs, hands both steppers to the TIM3 interrupt and
    /// starts the 50 kHz tick.
    pub fn start(
        tim: TIM3,
        left: [PEn<Output>; 4],
        right: [PEn<Output>; 4],
        rcc: &mut Rcc,
    ) -> Result<Wheels, WheelsError> {
        let period =
            TimerPeriod::exact(TIMCLK1_HZ, STEP_TICK_HZ, 16).map_err(WheelsError::Timer)?;
        let left = StepperDriver::new(
            Stepper::new(Mounting::Left, STEP_TICK_HZ).map_err(WheelsError::Stepper)?,
            Motor::new(left),
        )
        .map_err(WheelsError::Coil)?;
        let right = StepperDriver::new(
            Stepper::new(Mounting::Right, STEP_TICK_HZ).map_err(WheelsError::Stepper)?,
            Motor::new(right),
        )
        .map_err(WheelsError::Coil)?;
        let deadman = DeadMan::new(STEP_DEADMAN_TICKS, 0, 0).map_err(WheelsError::DeadMan)?;
        TIM3::enable(rcc);
        TIM3::reset(rcc);
        tim.psc().write(|w| w.psc().set(period.psc));
        // ARR ≤ 65535: TimerPeriod::exact was asked for a 16-bit counter.
        tim.arr().write(|w| w.arr().set(period.arr as u16));
        tim.egr().write(|w| w.ug().set_bit());
        tim.sr().modify(|_, w| w.uif().clear_bit());
        tim.dier().modify(|_, w| w.uie().set_bit());
        tim.cr1().modify(|_, w| w.cen().set_bit());
        cortex_m::interrupt::free(|cs| {
            HANDOFF.borrow(cs).replace(Some(Isr {
                tim,
                left,
                right,
                deadman,
            }));
        });
        // SAFETY: the handler below only touches what HANDOFF gave it and the atomics;
        // unmasking cannot break a critical section (none is open here).
        unsafe { cortex_m::peripheral::NVIC::unmask(Interrupt::TIM3) };
        Ok(Wheels { _owned: () })
    }

    /// Sets both rates; the interrupt applies them on its next tick. Each call is a
    /// kick of the dead-man: the loop is alive.
    pub fn set(&mut self, left: StepRate, right: StepRate) {
        LEFT_RATE.store(left.milli_half_steps_per_second(), Ordering::Relaxed);
        RIGHT_RATE.store(right.milli_half_steps_per_second(), Ordering::Relaxed);
        KICKS.fetch_add(1, Ordering::Release);
    }

    /// Times the dead-man stopped the wheels because the loop stopped commanding them.
    pub fn deadman_trips(&self) -> u32 {
        DEADMAN_TRIPS.load(Ordering::Relaxed)
    }

    /// Each wheel's position in half-steps since start (signed, forward positive).
    pub fn half_steps(&self) -> (i32, i32) {
        (
            LEFT_HALF_STEPS.load(Ordering::Relaxed),
            RIGHT_HALF_STEPS.load(Ordering::Relaxed),
        )
    }

    /// Stops both wheels; the coils are released on the next tick (20 µs).
    pub fn stop(&mut self) {
        self.set(StepRate::ZERO, StepRate::ZERO);
    }

    /// Coil writes that failed in the interrupt (the pins of this HAL cannot fail, so
    /// anything but 0 is a bug).
    pub fn coil_faults(&self) -> u32 {
        COIL_FAULTS.load(Ordering::Relaxed)
    }

    /// Step-timer ticks so far (wraps): shows the interrupt runs.
    pub fn ticks(&self) -> u32 {
        TICKS.load(Ordering::Relaxed)
    }

    /// The step interrupt's cost: the longest run so far and the total (wrapping),
    /// in CPU cycles (DWT), for the log to turn into a load.
    pub fn isr_cycles(&self) -> (u32, u32) {
        (
            ISR_CYCLES_MAX.load(Ordering::Relaxed),
            ISR_CYCLES_TOTAL.load(Ordering::Relaxed),
        )
    }
}

#[interrupt]
fn TIM3() {
    static mut STATE: Option<Isr> = None;
    if STATE.is_none() {
        *STATE = cortex_m::interrupt::free(|cs| HANDOFF.borrow(cs).take());
    }
    let start = cortex_m::peripheral::DWT::cycle_count();
    let Some(isr) = STATE.as_mut() else {
        return;
    };
    isr.tim.sr().modify(|_, w| w.uif().clear_bit());
    let now = TICKS.fetch_add(1, Ordering::Relaxed).wrapping_add(1);
    let kicks = KICKS.load(Ordering::Acquire);
    let (mut left, mut right) = (
        LEFT_RATE.load(Ordering::Relaxed),
        RIGHT_RATE.load(Ordering::Relaxed),
    );
    if left == 0 && right == 0 {
        isr.deadman.rest(now, kicks);
    } else {
        match isr.deadman.on_tick(now, kicks) {
            Verdict::Alive => {}
            Verdict::Tripped => {
                DEADMAN_TRIPS.fetch_add(1, Ordering::Relaxed);
                (left, right) = (0, 0);
            }
            Verdict::Stopped => (left, right) = (0, 0),
        }
    }
    isr.left.set_rate(StepRate::from_milli_half_steps(left));
    isr.right.set_rate(StepRate::from_milli_half_steps(right));
    for driver in [&mut isr.left, &mut isr.right] {
        if driver.on_tick().is_err() {
            COIL_FAULTS.fetch_add(1, Ordering::Relaxed);
            let _ = driver.stop();
        }
    }
    LEFT_HALF_STEPS.store(isr.left.stepper().half_steps(), Ordering::Relaxed);
    RIGHT_HALF_STEPS.store(isr.right.stepper().half_steps(), Ordering::Relaxed);
    let spent = cortex_m::peripheral::DWT::cycle_count().wrapping_sub(start);
    ISR_CYCLES_MAX.fetch_max(spent, Ordering::Relaxed);
    ISR_CYCLES_TOTAL.fetch_add(spent, Ordering::Relaxed);
}

/// Whether both commanded rates are zero, from anywhere (the link's idle wait).
pub fn stopped() -> bool {
    LEFT_RATE.load(Ordering::Relaxed) == 0 && RIGHT_RATE.load(Ordering::Relaxed) == 0
}

/// Releases every coil input now and keeps the step interrupt from driving them
/// again: for the panic handler, whoever owns the pins.
///
/// # Safety
///
/// Only with interrupts disabled and nothing else to run afterwards (the panic
/// handler): it writes GPIOE and the NVIC behind their owners' backs.
pub unsafe fn emergency_release() {
    cortex_m::peripheral::NVIC::mask(Interrupt::TIM3);
    // SAFETY: BSRR is write-only and set/reset per bit: writing the reset half for
    // PE8–PE15 drives exactly the motor inputs low and touches no other pin (the
    // camera's PE0–PE6 and PE7 keep their state). Nothing else runs (caller's promise).
    let gpioe = unsafe { pac::GPIOE::steal() };
    gpioe
        .bsrr()
        .write(|w| unsafe { w.bits(MOTOR_PINS_MASK << 16) });
}
