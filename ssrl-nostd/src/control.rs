//! The control loop: one trial, sensing to reward, through the HAL traits.

use rand_core::Rng;

use crate::error::{ConfigField, Error};
use crate::hal::{Arena, Camera, Wheels};
use crate::vision::{
    self, CameraLine, LightColour, PAPER_INPUTS, PAPER_OUTPUTS, Pixel, WheelCommand,
};
use crate::{Controller, MAX_ABS_REWARD, StepObserver, TrialReport};

/// How long a trial may last and what running out of time costs (paper §III-A).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct TrialLimits {
    /// t_m: control steps before the trial times out.
    pub max_steps: u32,
    /// The reward of a trial that reaches no light.
    pub timeout_penalty: f32,
}

impl TrialLimits {
    /// t_m = 1000 steps, penalty −0.25.
    pub const PAPER: TrialLimits = TrialLimits {
        max_steps: 1000,
        timeout_penalty: -0.25,
    };

    /// Checks both fields.
    pub fn validate(&self) -> Result<(), Error> {
        if self.max_steps == 0 {
            return Err(Error::InvalidConfig(ConfigField::MaxSteps));
        }
        if !(self.timeout_penalty.is_finite() && self.timeout_penalty.abs() <= MAX_ABS_REWARD) {
            return Err(Error::InvalidConfig(ConfigField::TimeoutPenalty));
        }
        Ok(())
    }

    /// Eq. 8: r = (t_m − t_c) / t_m · r_v for a light reached after `steps` = t_c steps.
    pub fn reward_for(&self, steps: u32, raw_value: f32) -> f32 {
        let remaining = self.max_steps.saturating_sub(steps) as f32;
        remaining / self.max_steps as f32 * raw_value
    }
}

impl Default for TrialLimits {
    fn default() -> Self {
        TrialLimits::PAPER
    }
}

/// How a trial ended.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct TrialOutcome {
    /// The light reached and its raw value r_v; `None` on timeout.
    pub reached: Option<(LightColour, f32)>,
    /// What the controller reported: reward, expected reward, steps.
    pub report: TrialReport,
}

/// Which part of the loop failed.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum LoopError<C, W, A> {
    /// The camera failed.
    Camera(C),
    /// The wheels failed.
    Wheels(W),
    /// The arena failed.
    Arena(A),
    /// The controller refused the limits or the reward (its state is unchanged).
    Controller(Error),
}

/// The error of [`run_trial`] for a given robot.
pub type RunError<Bot> =
    LoopError<<Bot as Camera>::Error, <Bot as Wheels>::Error, <Bot as Arena>::Error>;

/// Runs one whole trial through `robot` and ends it in the controller.
///
/// At each step t = 0, 1, …: capture a line and encode it; if all six regions show
/// one light, the trial ends with t_c = t and the reward of Eq. 8; if t = t_m, it ends
/// with the timeout penalty; otherwise the controller acts and the wheels drive one
/// period. The wheels are stopped at the end, also when a HAL call fails. This is the
/// one loop the simulator and the firmware both run.
///
/// On `Err` the controller's learned state (μ, σ, window, trial count) is untouched;
/// what the abandoned trial accumulated is discarded by the next `begin_trial`.
///
/// `robot` is one value offering all three HAL traits, because on a robot as in a
/// simulator they share one world: driving moves what the camera sees.
///
/// ```
/// use core::convert::Infallible;
/// use rand_core::SeedableRng;
/// use ssrl_nostd::hal::{Arena, Camera, Wheels};
/// use ssrl_nostd::vision::{CameraLine, LightColour, Pixel, WheelCommand};
/// use ssrl_nostd::{run_trial, Config, DefaultRng, PaperLearner, TrialLimits};
///
/// /// A robot that sees red everywhere after three steps; red is worth 0.9.
/// struct Scripted { steps: u32 }
/// impl Camera for Scripted {
///     type Error = Infallible;
///     fn capture(&mut self, line: &mut CameraLine) -> Result<(), Infallible> {
///         line.fill(if self.steps >= 3 { Pixel::RED } else { Pixel::Background });
///         Ok(())
///     }
/// }
/// impl Wheels for Scripted {
///     type Error = Infallible;
///     fn drive(&mut self, _: WheelCommand) -> Result<(), Infallible> { self.steps += 1; Ok(()) }
///     fn stop(&mut self) -> Result<(), Infallible> { Ok(()) }
/// }
/// impl Arena for Scripted {
///     type Error = Infallible;
///     fn begin_trial(&mut self) -> Result<(), Infallible> { self.steps = 0; Ok(()) }
///     fn light_value(&mut self, _: LightColour) -> Result<f32, Infallible> { Ok(0.9) }
/// }
///
/// let mut rng = DefaultRng::seed_from_u64(0);
/// let mut learner = PaperLearner::new(Config::PAPER, &mut rng).unwrap();
/// let limits = TrialLimits::PAPER;
/// let outcome = run_trial(&mut learner, &mut Scripted { steps: 0 }, &mut rng, &limits, &mut ())
///     .unwrap();
/// assert_eq!(outcome.reached, Some((LightColour::Red, 0.9)));
/// assert_eq!(outcome.report.steps, 3);
/// assert_eq!(outcome.report.reward, limits.reward_for(3, 0.9)); // (1000 − 3) / 1000 · 0.9
/// assert_eq!(learner.trials(), 1);
/// ```
pub fn run_trial<Ctl, Bot, R, Obs>(
    controller: &mut Ctl,
    robot: &mut Bot,
    rng: &mut R,
    limits: &TrialLimits,
    observer: &mut Obs,
) -> Result<TrialOutcome, RunError<Bot>>
where
    Ctl: Controller<PAPER_INPUTS, PAPER_OUTPUTS>,
    Bot: Camera + Wheels + Arena,
    R: Rng + ?Sized,
    Obs: StepObserver<PAPER_INPUTS, PAPER_OUTPUTS>,
{
    limits.validate().map_err(LoopError::Controller)?;
    Arena::begin_trial(robot).map_err(LoopError::Arena)?;
    controller.begin_trial(rng);
    let ended = drive_until_reached_or_timeout(controller, robot, rng, limits, observer);
    // Stop on every path: a robot must not keep its last command after a fault.
    let stopped = robot.stop().map_err(LoopError::Wheels);
    let (reward, reached) = ended?;
    stopped?;
    let report = controller
        .end_trial(reward)
        .map_err(LoopError::Controller)?;
    Ok(TrialOutcome { reached, report })
}

/// A trial's reward and the light reached, if any.
type TrialEnd = (f32, Option<(LightColour, f32)>);

/// The steps of a trial, up to the light or the timeout.
fn drive_until_reached_or_timeout<Ctl, Bot, R, Obs>(
    controller: &mut Ctl,
    robot: &mut Bot,
    rng: &mut R,
    limits: &TrialLimits,
    observer: &mut Obs,
) -> Result<TrialEnd, RunError<Bot>>
where
    Ctl: Controller<PAPER_INPUTS, PAPER_OUTPUTS>,
    Bot: Camera + Wheels + Arena,
    R: Rng + ?Sized,
    Obs: StepObserver<PAPER_INPUTS, PAPER_OUTPUTS>,
{
    let scale = controller.config().wheel_scale;
    let mut line: CameraLine = [Pixel::Background; vision::CAMERA_PIXELS];
    let mut steps = 0;
    loop {
        robot.capture(&mut line).map_err(LoopError::Camera)?;
        let inputs = vision::encode(&line);
        if let Some(colour) = vision::reached_light(&inputs) {
            let raw_value = robot.light_value(colour).map_err(LoopError::Arena)?;
            return Ok((
                limits.reward_for(steps, raw_value),
                Some((colour, raw_value)),
            ));
        }
        if steps == limits.max_steps {
            return Ok((limits.timeout_penalty, None));
        }
        let activations = controller.step(&inputs, rng, observer);
        robot
            .drive(WheelCommand::from_activations(activations, scale))
            .map_err(LoopError::Wheels)?;
        steps += 1;
    }
}
