//! The robot on embedded-hal 1.0: [`EpuckRobot`] implements the three `ssrl-nostd` HAL
//! traits over two PWM channels, two direction pins and three small traits a board
//! crate fills in ([`LineCamera`], [`RewardSource`], [`ControlTick`]). The control
//! loop only sees the HAL traits, so a real board plugs in here without touching it.

use embedded_hal::digital::{self, OutputPin};
use embedded_hal::pwm::{self, SetDutyCycle};
use ssrl_nostd::hal::{Arena, Camera, Wheels};
use ssrl_nostd::vision::{CameraLine, LightColour, WheelCommand};

/// The camera: fills a line of classified pixels (a board with an RGB camera calls
/// [`Pixel::from_rgb`](ssrl_nostd::vision::Pixel::from_rgb) per pixel).
pub trait LineCamera {
    /// Why a frame could not be read.
    type Error: core::fmt::Debug;
    /// Reads the current frame into `line`, pixel 0 on the robot's right.
    fn read_line(&mut self, line: &mut CameraLine) -> Result<(), Self::Error>;
}

/// The arena's side: the start of a trial and the worth of a light (an operator's
/// button and a radio link on a real arena, a script in the self-test).
pub trait RewardSource {
    /// Why the arena could not answer.
    type Error: core::fmt::Debug;
    /// Returns when the robot is at its start pose.
    fn begin_trial(&mut self) -> Result<(), Self::Error>;
    /// The raw reward r_v of the light of `colour`.
    fn light_value(&mut self, colour: LightColour) -> Result<f32, Self::Error>;
}

/// The control period: returns when the current one is over (a timer interrupt's
/// flag on a board).
pub trait ControlTick {
    /// Why the tick could not be awaited.
    type Error: core::fmt::Debug;
    /// Blocks until the next control period starts.
    fn wait(&mut self) -> Result<(), Self::Error>;
}

/// Why the wheels could not be driven.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "rtt", derive(defmt::Format))]
pub enum WheelError<T> {
    /// A PWM channel refused its duty cycle.
    Pwm(PwmKind),
    /// A direction pin could not be set.
    Direction(PinKind),
    /// The control tick failed.
    Tick(T),
}

/// [`pwm::ErrorKind`], with `defmt::Format` in the `rtt` build.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "rtt", derive(defmt::Format))]
pub enum PwmKind {
    /// See [`pwm::ErrorKind::Other`].
    Other,
}

/// [`digital::ErrorKind`], with `defmt::Format` in the `rtt` build.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "rtt", derive(defmt::Format))]
pub enum PinKind {
    /// See [`digital::ErrorKind::Other`].
    Other,
}

// Both `ErrorKind`s are non-exhaustive, with `Other` their only variant in 1.0.
fn pwm_error<E: pwm::Error>(e: E) -> PwmKind {
    match e.kind() {
        pwm::ErrorKind::Other | _ => PwmKind::Other,
    }
}

fn pin_error<E: digital::Error>(e: E) -> PinKind {
    match e.kind() {
        digital::ErrorKind::Other | _ => PinKind::Other,
    }
}

/// One wheel: a PWM channel for the speed, a pin for the direction (high = forward).
pub struct Motor<P, D> {
    /// The speed channel.
    pub pwm: P,
    /// The direction pin.
    pub direction: D,
}

impl<P: SetDutyCycle, D: OutputPin> Motor<P, D> {
    /// Sets `speed` ∈ [−`full_speed`, `full_speed`]: the direction pin from its sign,
    /// the duty cycle from its magnitude, rounded, never above the channel's maximum
    /// (anything non-finite is 0, anything beyond `full_speed` is full duty).
    fn set<T>(&mut self, speed: f32, full_speed: f32) -> Result<(), WheelError<T>> {
        let forward = speed >= 0.0 || speed.is_nan();
        let fraction = if speed.is_finite() && full_speed > 0.0 {
            (speed.abs() / full_speed).min(1.0)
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
        pin.map_err(|e| WheelError::Direction(pin_error(e)))?;
        self.pwm
            .set_duty_cycle(duty)
            .map_err(|e| WheelError::Pwm(pwm_error(e)))
    }
}

/// An e-puck-like robot from its parts, generic over every one of them.
pub struct EpuckRobot<LP, LD, RP, RD, Cam, Rew, Tick> {
    /// The left wheel.
    pub left: Motor<LP, LD>,
    /// The right wheel.
    pub right: Motor<RP, RD>,
    /// The camera.
    pub camera: Cam,
    /// The arena link.
    pub arena: Rew,
    /// The control period.
    pub tick: Tick,
    /// The wheel command that means full duty (the learner's `wheel_scale`).
    pub full_speed: f32,
}

impl<LP, LD, RP, RD, Cam, Rew, Tick> EpuckRobot<LP, LD, RP, RD, Cam, Rew, Tick>
where
    LP: SetDutyCycle,
    LD: OutputPin,
    RP: SetDutyCycle,
    RD: OutputPin,
{
    fn set_both<T>(&mut self, command: WheelCommand) -> Result<(), WheelError<T>> {
        self.left.set(command.left, self.full_speed)?;
        self.right.set(command.right, self.full_speed)
    }
}

impl<LP, LD, RP, RD, Cam, Rew, Tick> Wheels for EpuckRobot<LP, LD, RP, RD, Cam, Rew, Tick>
where
    LP: SetDutyCycle,
    LD: OutputPin,
    RP: SetDutyCycle,
    RD: OutputPin,
    Tick: ControlTick,
{
    type Error = WheelError<Tick::Error>;

    /// Sets both wheels, then waits out the control period.
    fn drive(&mut self, command: WheelCommand) -> Result<(), Self::Error> {
        self.set_both(command)?;
        self.tick.wait().map_err(WheelError::Tick)
    }

    fn stop(&mut self) -> Result<(), Self::Error> {
        self.set_both(WheelCommand::STOP)
    }
}

impl<LP, LD, RP, RD, Cam: LineCamera, Rew, Tick> Camera
    for EpuckRobot<LP, LD, RP, RD, Cam, Rew, Tick>
{
    type Error = Cam::Error;
    fn capture(&mut self, line: &mut CameraLine) -> Result<(), Self::Error> {
        self.camera.read_line(line)
    }
}

impl<LP, LD, RP, RD, Cam, Rew: RewardSource, Tick> Arena
    for EpuckRobot<LP, LD, RP, RD, Cam, Rew, Tick>
{
    type Error = Rew::Error;
    fn begin_trial(&mut self) -> Result<(), Self::Error> {
        self.arena.begin_trial()
    }
    fn light_value(&mut self, colour: LightColour) -> Result<f32, Self::Error> {
        self.arena.light_value(colour)
    }
}
