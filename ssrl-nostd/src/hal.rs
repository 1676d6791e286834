//! The seam between the controller and a robot: what the robot offers, as four small
//! traits in the embedded-hal style (one job each, an associated `Error`).
//!
//! | trait | the robot's part | paper's e-puck |
//! |---|---|---|
//! | [`Sensor`] | reads an observation | the 60-pixel classified camera line |
//! | [`Actuator`] | applies a command until the next one | both wheels' speeds, in cm/s |
//! | [`ControlClock`] | says when a control period is over | a hardware timer; the simulator's time step |
//! | [`Arena`] | starts a trial, says what an ending event is worth | the operator, or the simulated arena |
//!
//! The simulator implements them with physics; a firmware on its board; the control
//! loop ([`run_trial`](crate::run_trial)) drives either. What an observation and a
//! command *are* is the task's choice ([`Task`](crate::Task)); a robot built from
//! separate drivers combines them with [`Robot`].

/// Reads what the robot perceives.
pub trait Sensor {
    /// One reading (the paper's robot: a `paper::vision::CameraLine`).
    type Observation;
    /// Why a reading could not be taken.
    type Error: core::fmt::Debug;

    /// The current reading.
    fn sense(&mut self) -> Result<Self::Observation, Self::Error>;
}

/// Acts on the world: applies a command and keeps it until the next one. It returns
/// at once; time passes in the [`ControlClock`], not here, so a motor driver only drives.
pub trait Actuator {
    /// One command, in the robot's named unit (the paper's robot:
    /// [`WheelSpeeds`](crate::drive::WheelSpeeds) in cm/s).
    type Command;
    /// Why a command could not be applied.
    type Error: core::fmt::Debug;

    /// Applies `command` from now until the next call.
    fn actuate(&mut self, command: Self::Command) -> Result<(), Self::Error>;

    /// Brings the actuators to rest at once (on a robot: motors stopped, de-energised
    /// where that is safe).
    fn stop(&mut self) -> Result<(), Self::Error>;
}

/// The control period.
pub trait ControlClock {
    /// Why the tick could not be awaited.
    type Error: core::fmt::Debug;

    /// Returns when the current control period is over: a firmware waits for its
    /// timer, a simulator advances its world by one time step under the commands in
    /// force. This call is what makes time pass in the control loop.
    fn wait_for_tick(&mut self) -> Result<(), Self::Error>;
}

/// The arena's side of a trial: what only the arena knows.
pub trait Arena {
    /// What can end a trial early (the paper: the light the robot reached, by colour).
    type Event;
    /// What the arena says of an event that ended a trial (the paper: the light's raw
    /// reward r_v, an `f32`). `()` when it has nothing to say: a task whose robot
    /// computes its own reward needs no word from the arena.
    type Value;
    /// Why the arena could not answer.
    type Error: core::fmt::Debug;

    /// Puts the robot at its start pose (the simulator resets it; on a real robot,
    /// returns when the operator or a homing routine has done so).
    fn begin_trial(&mut self) -> Result<(), Self::Error>;

    /// What `event` is worth, the raw value the task's reward starts from (the paper:
    /// the light reached; the robot sees that it reached a light, but only the arena
    /// knows its worth).
    fn raw_value(&mut self, event: Self::Event) -> Result<Self::Value, Self::Error>;
}

/// A part borrowed mutably is the part (as embedded-hal's `&mut T` impls): a
/// [`Robot`] can borrow drivers that live elsewhere.
impl<T: Sensor + ?Sized> Sensor for &mut T {
    type Observation = T::Observation;
    type Error = T::Error;
    #[inline(always)]
    fn sense(&mut self) -> Result<T::Observation, T::Error> {
        T::sense(self)
    }
}

impl<T: Actuator + ?Sized> Actuator for &mut T {
    type Command = T::Command;
    type Error = T::Error;
    #[inline(always)]
    fn actuate(&mut self, command: T::Command) -> Result<(), T::Error> {
        T::actuate(self, command)
    }
    #[inline(always)]
    fn stop(&mut self) -> Result<(), T::Error> {
        T::stop(self)
    }
}

impl<T: ControlClock + ?Sized> ControlClock for &mut T {
    type Error = T::Error;
    #[inline(always)]
    fn wait_for_tick(&mut self) -> Result<(), T::Error> {
        T::wait_for_tick(self)
    }
}

impl<T: Arena + ?Sized> Arena for &mut T {
    type Event = T::Event;
    type Value = T::Value;
    type Error = T::Error;
    #[inline(always)]
    fn begin_trial(&mut self) -> Result<(), T::Error> {
        T::begin_trial(self)
    }
    #[inline(always)]
    fn raw_value(&mut self, event: T::Event) -> Result<T::Value, T::Error> {
        T::raw_value(self, event)
    }
}

/// A robot assembled from four separate parts, each one trait: what a firmware with
/// a camera driver, a motor driver, a timer and a radio link hands the control loop.
///
/// ```
/// # use core::convert::Infallible;
/// use ssrl_nostd::hal::{ControlClock, Robot};
/// struct Timer { ticks: u32 }
/// impl ControlClock for Timer {
///     type Error = Infallible;
///     fn wait_for_tick(&mut self) -> Result<(), Infallible> { self.ticks += 1; Ok(()) }
/// }
/// let mut robot = Robot { sensor: (), actuator: (), clock: Timer { ticks: 0 }, arena: () };
/// robot.wait_for_tick().unwrap();
/// assert_eq!(robot.clock.ticks, 1);
/// ```
#[derive(Clone, Debug, Default)]
pub struct Robot<S, A, C, E> {
    /// The sensor.
    pub sensor: S,
    /// The actuators.
    pub actuator: A,
    /// The control period.
    pub clock: C,
    /// The arena's side.
    pub arena: E,
}

impl<S: Sensor, A, C, E> Sensor for Robot<S, A, C, E> {
    type Observation = S::Observation;
    type Error = S::Error;
    fn sense(&mut self) -> Result<S::Observation, S::Error> {
        self.sensor.sense()
    }
}

impl<S, A: Actuator, C, E> Actuator for Robot<S, A, C, E> {
    type Command = A::Command;
    type Error = A::Error;
    fn actuate(&mut self, command: A::Command) -> Result<(), A::Error> {
        self.actuator.actuate(command)
    }
    fn stop(&mut self) -> Result<(), A::Error> {
        self.actuator.stop()
    }
}

impl<S, A, C: ControlClock, E> ControlClock for Robot<S, A, C, E> {
    type Error = C::Error;
    fn wait_for_tick(&mut self) -> Result<(), C::Error> {
        self.clock.wait_for_tick()
    }
}

impl<S, A, C, E: Arena> Arena for Robot<S, A, C, E> {
    type Event = E::Event;
    type Value = E::Value;
    type Error = E::Error;
    fn begin_trial(&mut self) -> Result<(), E::Error> {
        self.arena.begin_trial()
    }
    fn raw_value(&mut self, event: E::Event) -> Result<E::Value, E::Error> {
        self.arena.raw_value(event)
    }
}
