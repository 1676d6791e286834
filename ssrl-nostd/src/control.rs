//! The control loop: one trial, sensing to reward, for any task and any robot.
//!
//! Three parts meet here, each with one job:
//! - the **task** ([`Task`]) says what the robot's observations mean to the network
//!   (observation → inputs), which observation ends a trial, what the outputs mean to
//!   the robot (activations → command in the robot's named unit), and what a finished
//!   trial is worth (its reward r(τ)); it may keep per-trial state for that;
//! - the **controller** ([`Controller`]) maps inputs to activations and learns;
//! - the **robot** ([`hal`](crate::hal)) senses, actuates, keeps time and tells what
//!   the arena says of an ending.
//!
//! [`run_trial`] only counts steps, enforces t_m ([`TrialLimits`]) and stops the
//! actuators on every path; the reward is the task's.

use core::fmt;

use rand_core::Rng;

use crate::error::{ConfigField, Error};
use crate::hal::{Actuator, Arena, ControlClock, Sensor};
use crate::{Controller, Inputs, StepObserver};

/// What a robot's observations and commands mean to a network of `I` inputs and `O`
/// outputs, and what a trial is worth: the robot-independent part of a task. The
/// paper's task is `paper::PaperTask`.
///
/// Per trial, [`run_trial`] calls [`begin_trial`](Self::begin_trial) once; per step
/// t = 0, 1, … [`encode`](Self::encode), then [`terminal`](Self::terminal), then (unless
/// the trial ends there) [`command`](Self::command); at the end
/// [`reward`](Self::reward) once. A task may keep per-trial state (distance covered,
/// collisions) in these calls: they take `&mut self`.
pub trait Task<const I: usize, const O: usize> {
    /// What the robot's [`Sensor`] reads.
    type Observation;
    /// What the network takes: [`InputBits<I>`](crate::InputBits) (binary, the fast
    /// path), `[bool; I]` or [`RealInputs<I>`](crate::RealInputs).
    type Inputs: Inputs<I>;
    /// What ends a trial early (the paper: the light reached, by colour).
    type Event: Copy;
    /// What the [`Arena`] says of an event that ended a trial (the paper: the light's
    /// raw value r_v, an `f32`); `()` for a task whose robot computes its reward itself.
    type Value: Copy;
    /// What the robot's [`Actuator`] takes.
    type Command;

    /// Starts a trial: resets whatever per-trial state the task keeps. Does nothing by
    /// default.
    #[inline(always)]
    fn begin_trial(&mut self) {}

    /// The network's inputs for one observation. A reading the network cannot take (a
    /// NaN, a value out of range) is refused here, with a typed error, and never
    /// reaches the controller.
    fn encode(&mut self, observation: &Self::Observation) -> Result<Self::Inputs, Error>;

    /// Whether this observation ends the trial, and with which event.
    fn terminal(
        &mut self,
        observation: &Self::Observation,
        inputs: &Self::Inputs,
    ) -> Option<Self::Event>;

    /// The command for one step's activations a ∈ [−1, 1]^O.
    fn command(&mut self, activations: &[f32; O]) -> Self::Command;

    /// The reward r(τ) of the finished trial `end`.
    fn reward(&mut self, end: &TrialEnd<Self::Event, Self::Value>) -> f32;
}

/// A task borrowed mutably is a task.
impl<const I: usize, const O: usize, T: Task<I, O> + ?Sized> Task<I, O> for &mut T {
    type Observation = T::Observation;
    type Inputs = T::Inputs;
    type Event = T::Event;
    type Value = T::Value;
    type Command = T::Command;

    #[inline(always)]
    fn begin_trial(&mut self) {
        T::begin_trial(self)
    }
    #[inline(always)]
    fn encode(&mut self, observation: &T::Observation) -> Result<T::Inputs, Error> {
        T::encode(self, observation)
    }
    #[inline(always)]
    fn terminal(&mut self, observation: &T::Observation, inputs: &T::Inputs) -> Option<T::Event> {
        T::terminal(self, observation, inputs)
    }
    #[inline(always)]
    fn command(&mut self, activations: &[f32; O]) -> T::Command {
        T::command(self, activations)
    }
    #[inline(always)]
    fn reward(&mut self, end: &TrialEnd<T::Event, T::Value>) -> f32 {
        T::reward(self, end)
    }
}

/// How long a trial may last: t_m control steps (paper §III-A). Valid by
/// construction: [`TrialLimits::new`] refuses 0.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct TrialLimits {
    max_steps: u32,
}

impl TrialLimits {
    /// t_m = 1000 steps, the paper's.
    pub const PAPER: TrialLimits = TrialLimits { max_steps: 1000 };

    /// Limits of `max_steps` = t_m ≥ 1 control steps.
    ///
    /// ```
    /// use ssrl_nostd::{ConfigField, Error, TrialLimits};
    /// assert_eq!(TrialLimits::new(1000), Ok(TrialLimits::PAPER));
    /// assert_eq!(TrialLimits::new(0), Err(Error::InvalidConfig(ConfigField::MaxSteps)));
    /// ```
    pub const fn new(max_steps: u32) -> Result<TrialLimits, Error> {
        if max_steps == 0 {
            return Err(Error::InvalidConfig(ConfigField::MaxSteps));
        }
        Ok(TrialLimits { max_steps })
    }

    /// t_m: control steps before the trial times out.
    pub const fn max_steps(&self) -> u32 {
        self.max_steps
    }
}

impl Default for TrialLimits {
    fn default() -> Self {
        TrialLimits::PAPER
    }
}

/// A finished trial, as the loop saw it: what [`Task::reward`] turns into r(τ).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct TrialEnd<E, V> {
    /// The event that ended the trial and what the arena said of it; `None` on
    /// timeout.
    pub reached: Option<(E, V)>,
    /// Control steps taken (t_c, or t_m on timeout).
    pub steps: u32,
    /// t_m, the limit the trial ran under.
    pub max_steps: u32,
}

/// How a trial ended.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct TrialOutcome<E, V> {
    /// The event that ended the trial and what the arena said of it (the paper: the
    /// light reached and its raw value r_v); `None` on timeout.
    pub reached: Option<(E, V)>,
    /// The reward r(τ) the task gave the trial.
    pub reward: f32,
    /// Control steps taken (t_c, or t_m on timeout).
    pub steps: u32,
    /// The expected reward r̄(τ) the controller's update compared r(τ) with, `None`
    /// for a controller that does not learn.
    pub expected_reward: Option<f32>,
}

/// Which part of the loop failed.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum LoopError<S, A, C, E> {
    /// The sensor failed.
    Sensor(S),
    /// The actuators failed.
    Actuator(A),
    /// The control clock failed.
    Clock(C),
    /// The arena failed.
    Arena(E),
    /// The task refused an observation (an input out of range): nothing reached the
    /// controller.
    Task(Error),
    /// The controller refused the reward (its state is unchanged).
    Controller(Error),
}

impl<S: fmt::Debug, A: fmt::Debug, C: fmt::Debug, E: fmt::Debug> fmt::Display
    for LoopError<S, A, C, E>
{
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LoopError::Sensor(e) => write!(f, "the sensor failed: {e:?}"),
            LoopError::Actuator(e) => write!(f, "the actuators failed: {e:?}"),
            LoopError::Clock(e) => write!(f, "the control clock failed: {e:?}"),
            LoopError::Arena(e) => write!(f, "the arena failed: {e:?}"),
            LoopError::Task(e) => write!(f, "the task refused an observation: {e}"),
            LoopError::Controller(e) => write!(f, "the controller refused the reward: {e}"),
        }
    }
}

impl<S: fmt::Debug, A: fmt::Debug, C: fmt::Debug, E: fmt::Debug> core::error::Error
    for LoopError<S, A, C, E>
{
}

/// The error of [`run_trial`] for a given robot.
pub type RunError<Bot> = LoopError<
    <Bot as Sensor>::Error,
    <Bot as Actuator>::Error,
    <Bot as ControlClock>::Error,
    <Bot as Arena>::Error,
>;

/// Runs one whole trial of `task` through `robot` and ends it in the controller.
///
/// At each step t = 0, 1, …: sense and encode; if the observation is terminal, the
/// trial ends with t_c = t and the arena is asked what the event is worth; if t = t_m,
/// it ends on timeout; otherwise the controller acts, the command is applied and the
/// loop waits for the next tick. The task turns the finished trial into its reward
/// ([`Task::reward`]), which ends the trial in the controller. The actuators are
/// stopped at the end, also when a HAL call fails. This is the one loop the simulator
/// and the firmware both run.
///
/// On `Err` the controller's learned state (μ, σ, window, trial count) is untouched;
/// what the abandoned trial accumulated is discarded by the next `begin_trial`.
///
/// `robot` is one value offering all four HAL traits, because on a robot as in a
/// simulator they share one world: driving moves what the camera sees
/// ([`hal::Robot`](crate::hal::Robot) assembles one from separate drivers). To see
/// every step's drawn weights, use [`run_trial_observed`].
///
/// ```
/// use core::convert::Infallible;
/// use ssrl_nostd::rand_core::SeedableRng;
/// use ssrl_nostd::drive::WheelSpeeds;
/// use ssrl_nostd::hal::{Actuator, Arena, ControlClock, Sensor};
/// use ssrl_nostd::paper::vision::{CameraLine, LightColour, Pixel, CAMERA_PIXELS};
/// use ssrl_nostd::paper::{self, PaperLearner, PaperTask};
/// use ssrl_nostd::{run_trial, Config, DefaultRng, TrialLimits};
///
/// /// A robot that sees red everywhere after three periods; red is worth 0.9.
/// struct Scripted { periods: u32 }
/// impl Sensor for Scripted {
///     type Observation = CameraLine;
///     type Error = Infallible;
///     fn sense(&mut self) -> Result<CameraLine, Infallible> {
///         let seen = if self.periods >= 3 { Pixel::RED } else { Pixel::Background };
///         Ok([seen; CAMERA_PIXELS])
///     }
/// }
/// impl Actuator for Scripted {
///     type Command = WheelSpeeds;
///     type Error = Infallible;
///     fn actuate(&mut self, _: WheelSpeeds) -> Result<(), Infallible> { Ok(()) }
///     fn stop(&mut self) -> Result<(), Infallible> { Ok(()) }
/// }
/// impl ControlClock for Scripted {
///     type Error = Infallible;
///     fn wait_for_tick(&mut self) -> Result<(), Infallible> { self.periods += 1; Ok(()) }
/// }
/// impl Arena for Scripted {
///     type Event = LightColour;
///     type Value = f32;
///     type Error = Infallible;
///     fn begin_trial(&mut self) -> Result<(), Infallible> { self.periods = 0; Ok(()) }
///     fn raw_value(&mut self, _: LightColour) -> Result<f32, Infallible> { Ok(0.9) }
/// }
///
/// let mut rng = DefaultRng::seed_from_u64(0);
/// let mut learner = PaperLearner::new(Config::PAPER, &mut rng).unwrap();
/// let limits = TrialLimits::PAPER;
/// let mut task = PaperTask::PAPER;
/// let outcome =
///     run_trial(&mut task, &limits, &mut learner, &mut Scripted { periods: 0 }, &mut rng).unwrap();
/// assert_eq!(outcome.reached, Some((LightColour::Red, 0.9)));
/// assert_eq!(outcome.steps, 3);
/// assert_eq!(outcome.reward, paper::reward_for(3, 1000, 0.9)); // (1000 − 3) / 1000 · 0.9
/// assert_eq!(learner.trials(), 1);
/// ```
pub fn run_trial<const I: usize, const O: usize, T, Ctl, Bot, R>(
    task: &mut T,
    limits: &TrialLimits,
    controller: &mut Ctl,
    robot: &mut Bot,
    rng: &mut R,
) -> Result<TrialOutcome<T::Event, T::Value>, RunError<Bot>>
where
    T: Task<I, O> + ?Sized,
    Ctl: Controller<I, O> + ?Sized,
    Bot: Sensor<Observation = T::Observation>
        + Actuator<Command = T::Command>
        + ControlClock
        + Arena<Event = T::Event, Value = T::Value>
        + ?Sized,
    R: Rng + ?Sized,
{
    run_trial_observed(task, limits, controller, robot, rng, &mut ())
}

/// [`run_trial`], showing every step's drawn weights and activations to `observer`
/// (for logging, plots or verification).
pub fn run_trial_observed<const I: usize, const O: usize, T, Ctl, Bot, R, Obs>(
    task: &mut T,
    limits: &TrialLimits,
    controller: &mut Ctl,
    robot: &mut Bot,
    rng: &mut R,
    observer: &mut Obs,
) -> Result<TrialOutcome<T::Event, T::Value>, RunError<Bot>>
where
    T: Task<I, O> + ?Sized,
    Ctl: Controller<I, O> + ?Sized,
    Bot: Sensor<Observation = T::Observation>
        + Actuator<Command = T::Command>
        + ControlClock
        + Arena<Event = T::Event, Value = T::Value>
        + ?Sized,
    R: Rng + ?Sized,
    Obs: StepObserver<I, O>,
{
    Arena::begin_trial(robot).map_err(LoopError::Arena)?;
    task.begin_trial();
    controller.begin_trial(rng);
    let ended = steps_until_terminal_or_timeout(task, limits, controller, robot, rng, observer);
    // Stop on every path: a robot must not keep its last command after a fault.
    let stopped = robot.stop().map_err(LoopError::Actuator);
    let end = ended?;
    stopped?;
    let reward = task.reward(&end);
    let report = controller
        .end_trial(reward)
        .map_err(LoopError::Controller)?;
    Ok(TrialOutcome {
        reached: end.reached,
        reward,
        steps: end.steps,
        expected_reward: report.expected_reward,
    })
}

/// The steps of a trial, up to a terminal observation or the timeout.
fn steps_until_terminal_or_timeout<const I: usize, const O: usize, T, Ctl, Bot, R, Obs>(
    task: &mut T,
    limits: &TrialLimits,
    controller: &mut Ctl,
    robot: &mut Bot,
    rng: &mut R,
    observer: &mut Obs,
) -> Result<TrialEnd<T::Event, T::Value>, RunError<Bot>>
where
    T: Task<I, O> + ?Sized,
    Ctl: Controller<I, O> + ?Sized,
    Bot: Sensor<Observation = T::Observation>
        + Actuator<Command = T::Command>
        + ControlClock
        + Arena<Event = T::Event, Value = T::Value>
        + ?Sized,
    R: Rng + ?Sized,
    Obs: StepObserver<I, O>,
{
    let max_steps = limits.max_steps();
    let mut steps = 0;
    loop {
        let observation = robot.sense().map_err(LoopError::Sensor)?;
        let inputs = task.encode(&observation).map_err(LoopError::Task)?;
        if let Some(event) = task.terminal(&observation, &inputs) {
            let value = robot.raw_value(event).map_err(LoopError::Arena)?;
            return Ok(TrialEnd {
                reached: Some((event, value)),
                steps,
                max_steps,
            });
        }
        if steps == max_steps {
            return Ok(TrialEnd {
                reached: None,
                steps,
                max_steps,
            });
        }
        let activations = controller.step(&inputs, rng, observer);
        robot
            .actuate(task.command(&activations))
            .map_err(LoopError::Actuator)?;
        robot.wait_for_tick().map_err(LoopError::Clock)?;
        steps += 1;
    }
}
