//! Simulated peripherals for the QEMU self-test: embedded-hal PWM channels and pins
//! whose state a [`ScriptedWorld`] reads back, and the camera, control clock and arena
//! over that world. They let the board path ([`DcWheels`](crate::board::DcWheels) in
//! a [`Robot`](ssrl_nostd::hal::Robot)) run the real control loop where no motors exist.

use core::cell::{Cell, RefCell};

use embedded_hal::digital::{self, OutputPin};
use embedded_hal::pwm::{self, SetDutyCycle};
use ssrl_nostd::drive::WheelSpeeds;
use ssrl_nostd::hal::{Arena, ControlClock, Sensor};
use ssrl_nostd::paper::vision::{CameraLine, LightColour};
use ssrl_nostd::self_test::ScriptedWorld;

/// The simulated timers' full-scale duty (a TIM ARR of 1000, as on many STM32 boards).
pub const MAX_DUTY: u16 = 1000;

/// What a simulated peripheral can refuse.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "rtt", derive(defmt::Format))]
pub enum SimFault {
    /// A duty cycle above [`MAX_DUTY`]: a bug in the wheel mapping.
    DutyTooHigh,
    /// The world was already borrowed (cannot happen in a sequential loop).
    Busy,
}

impl pwm::Error for SimFault {
    fn kind(&self) -> pwm::ErrorKind {
        pwm::ErrorKind::Other
    }
}

impl digital::Error for SimFault {
    fn kind(&self) -> digital::ErrorKind {
        digital::ErrorKind::Other
    }
}

/// The state the simulated peripherals share: the world, each wheel's duty and
/// direction, and counts the self-test checks.
pub struct SimBus {
    world: RefCell<ScriptedWorld>,
    duty: [Cell<u16>; 2],
    forward: [Cell<bool>; 2],
    top_speed: f32,
    /// Control periods waited through the clock.
    pub periods: Cell<u32>,
    /// Duty cycles refused.
    pub faults: Cell<u32>,
}

impl SimBus {
    /// A world at its start pose; a full-duty wheel moves at `top_speed` cm/s.
    pub fn new(top_speed: f32) -> Self {
        SimBus {
            world: RefCell::new(ScriptedWorld::new()),
            duty: [Cell::new(0), Cell::new(0)],
            forward: [Cell::new(true), Cell::new(true)],
            top_speed,
            periods: Cell::new(0),
            faults: Cell::new(0),
        }
    }

    /// The wheel speed the world sees, cm/s: duty back to a speed, signed by the pin.
    fn speed(&self, wheel: usize) -> f32 {
        let magnitude = f32::from(self.duty[wheel].get()) / f32::from(MAX_DUTY) * self.top_speed;
        if self.forward[wheel].get() {
            magnitude
        } else {
            -magnitude
        }
    }
}

/// Wheel index of the left motor.
pub const LEFT: usize = 0;
/// Wheel index of the right motor.
pub const RIGHT: usize = 1;

/// A PWM channel of one wheel.
pub struct SimPwm<'a> {
    /// The shared state.
    pub bus: &'a SimBus,
    /// [`LEFT`] or [`RIGHT`].
    pub wheel: usize,
}

impl pwm::ErrorType for SimPwm<'_> {
    type Error = SimFault;
}

impl SetDutyCycle for SimPwm<'_> {
    fn max_duty_cycle(&self) -> u16 {
        MAX_DUTY
    }
    fn set_duty_cycle(&mut self, duty: u16) -> Result<(), SimFault> {
        if duty > MAX_DUTY {
            self.bus.faults.set(self.bus.faults.get().wrapping_add(1));
            return Err(SimFault::DutyTooHigh);
        }
        if let Some(cell) = self.bus.duty.get(self.wheel) {
            cell.set(duty);
        }
        Ok(())
    }
}

/// The direction pin of one wheel (high = forward).
pub struct SimPin<'a> {
    /// The shared state.
    pub bus: &'a SimBus,
    /// [`LEFT`] or [`RIGHT`].
    pub wheel: usize,
}

impl digital::ErrorType for SimPin<'_> {
    type Error = SimFault;
}

impl OutputPin for SimPin<'_> {
    fn set_high(&mut self) -> Result<(), SimFault> {
        if let Some(cell) = self.bus.forward.get(self.wheel) {
            cell.set(true);
        }
        Ok(())
    }
    fn set_low(&mut self) -> Result<(), SimFault> {
        if let Some(cell) = self.bus.forward.get(self.wheel) {
            cell.set(false);
        }
        Ok(())
    }
}

/// The camera over the world.
pub struct SimCamera<'a>(pub &'a SimBus);

impl Sensor for SimCamera<'_> {
    type Observation = CameraLine;
    type Error = SimFault;
    fn sense(&mut self) -> Result<CameraLine, SimFault> {
        Ok(self
            .0
            .world
            .try_borrow()
            .map_err(|_| SimFault::Busy)?
            .line())
    }
}

/// The arena over the world.
pub struct SimArena<'a>(pub &'a SimBus);

impl Arena for SimArena<'_> {
    type Event = LightColour;
    type Value = f32;
    type Error = SimFault;
    fn begin_trial(&mut self) -> Result<(), SimFault> {
        let mut world = self.0.world.try_borrow_mut().map_err(|_| SimFault::Busy)?;
        Arena::begin_trial(&mut *world).map_err(|never| match never {})
    }
    fn raw_value(&mut self, colour: LightColour) -> Result<f32, SimFault> {
        let mut world = self.0.world.try_borrow_mut().map_err(|_| SimFault::Busy)?;
        world.raw_value(colour).map_err(|never| match never {})
    }
}

/// The control clock: a period passes in the world under the wheel speeds the PWM
/// channels and pins hold.
pub struct SimClock<'a>(pub &'a SimBus);

impl ControlClock for SimClock<'_> {
    type Error = SimFault;
    fn wait_for_tick(&mut self) -> Result<(), SimFault> {
        let bus = self.0;
        let speeds = WheelSpeeds {
            left: bus.speed(LEFT),
            right: bus.speed(RIGHT),
        };
        bus.world
            .try_borrow_mut()
            .map_err(|_| SimFault::Busy)?
            .advance(speeds);
        bus.periods.set(bus.periods.get().wrapping_add(1));
        Ok(())
    }
}
