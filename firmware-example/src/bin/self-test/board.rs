//! DC wheel motors on embedded-hal 1.0: [`DcWheels`] is the paper robot's
//! [`Actuator`] over two PWM channels and two direction pins, converting the command's
//! unit (cm/s of wheel surface speed) into a duty cycle from the motors' top speed.
//! It only drives: the control period is a separate [`ControlClock`](ssrl_nostd::hal::ControlClock),
//! so a board's timer, camera and arena link plug in beside it through
//! [`ssrl_nostd::hal::Robot`] without touching the control loop. (The e-puck2 itself
//! has stepper motors: see `firmware-epuck2/` for its board layer.)

use embedded_hal::digital::{self, OutputPin};
use embedded_hal::pwm::{self, SetDutyCycle};
use ssrl_nostd::drive::WheelSpeeds;
use ssrl_nostd::hal::Actuator;

/// Why the wheels could not be driven.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "rtt", derive(defmt::Format))]
pub enum WheelError {
    /// A PWM channel refused its duty cycle.
    Pwm(pwm::ErrorKind),
    /// A direction pin could not be set.
    Direction(digital::ErrorKind),
}

/// One wheel: a PWM channel for the speed, a pin for the direction (high = forward).
pub struct Motor<P, D> {
    /// The speed channel.
    pub pwm: P,
    /// The direction pin.
    pub direction: D,
}

impl<P: SetDutyCycle, D: OutputPin> Motor<P, D> {
    /// Sets `speed` cm/s ∈ [−`top_speed`, `top_speed`]: the direction pin from its sign,
    /// the duty cycle from its magnitude, rounded, never above the channel's maximum
    /// (anything non-finite is 0, anything beyond `top_speed` is full duty).
    fn set(&mut self, speed: f32, top_speed: f32) -> Result<(), WheelError> {
        let forward = speed >= 0.0 || speed.is_nan();
        let fraction = if speed.is_finite() && top_speed > 0.0 {
            (speed.abs() / top_speed).min(1.0)
        } else {
            0.0
        };
        let max = self.pwm.max_duty_cycle();
        // Saturating float → int cast; fraction ∈ [0, 1] keeps it ≤ max.
        let duty = ((fraction * f32::from(max) + 0.5) as u16).min(max);
        let pin = if forward {
            self.direction.set_high()
        } else {
            self.direction.set_low()
        };
        pin.map_err(|e| WheelError::Direction(digital::Error::kind(&e)))?;
        self.pwm
            .set_duty_cycle(duty)
            .map_err(|e| WheelError::Pwm(pwm::Error::kind(&e)))
    }
}

/// Two DC wheels, generic over their PWM channels and direction pins.
pub struct DcWheels<LP, LD, RP, RD> {
    /// The left wheel.
    pub left: Motor<LP, LD>,
    /// The right wheel.
    pub right: Motor<RP, RD>,
    /// The wheel speed at full duty, cm/s: the one conversion of this robot.
    pub top_speed: f32,
}

impl<LP, LD, RP, RD> Actuator for DcWheels<LP, LD, RP, RD>
where
    LP: SetDutyCycle,
    LD: OutputPin,
    RP: SetDutyCycle,
    RD: OutputPin,
{
    type Command = WheelSpeeds;
    type Error = WheelError;

    /// Sets both wheels and returns at once.
    fn actuate(&mut self, speeds: WheelSpeeds) -> Result<(), WheelError> {
        self.left.set(speeds.left, self.top_speed)?;
        self.right.set(speeds.right, self.top_speed)
    }

    fn stop(&mut self) -> Result<(), WheelError> {
        self.actuate(WheelSpeeds::STOP)
    }
}
