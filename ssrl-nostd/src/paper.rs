//! The paper's task (§III), and everything specific to it: a 60-pixel colour line in
//! ([`vision`]), two wheel speeds out, a trial ended by reaching a light and rewarded
//! by Eq. 8 — one instance of [`Task`], and the types sized for it.
//!
//! Nothing here is re-exported at the crate root: a robot with another task uses the
//! generic parts ([`Learner`], [`Task`], [`run_trial`](crate::run_trial)) and none of
//! these.

pub mod vision;

use crate::control::{Task, TrialEnd};
use crate::controller::MAX_ABS_REWARD;
use crate::drive::WheelSpeeds;
use crate::error::{ConfigField, Error};
use crate::{InputBits, Learner, RandomControl};
use vision::{CameraLine, LightColour, PAPER_INPUTS, PAPER_OUTPUTS};

/// Reward-window length of the paper: 20 % of a 4000-trial lifetime.
pub const PAPER_WINDOW: usize = 800;

/// The paper's learner: 18 camera bits + bias, 2 wheels, an 800-trial window.
pub type PaperLearner = Learner<PAPER_INPUTS, PAPER_OUTPUTS, PAPER_WINDOW>;

/// The paper's random control, sized like [`PaperLearner`].
pub type PaperRandomControl = RandomControl<PAPER_INPUTS, PAPER_OUTPUTS>;

/// Eq. 8: r = (t_m − t_c) / t_m · r_v for a light of raw value `raw_value` reached after
/// `steps` = t_c of `max_steps` = t_m steps (0 at or past t_m).
///
/// ```
/// assert_eq!(ssrl_nostd::paper::reward_for(250, 1000, 0.8), 0.6);
/// assert_eq!(ssrl_nostd::paper::reward_for(1000, 1000, 0.8), 0.0);
/// ```
pub fn reward_for(steps: u32, max_steps: u32, raw_value: f32) -> f32 {
    let remaining = max_steps.saturating_sub(steps) as f32;
    remaining / max_steps.max(1) as f32 * raw_value
}

/// The paper's light-seeking task: [`vision::encode`] turns the camera line into 18
/// region bits and the bias, [`vision::reached_light`] ends the trial when one light
/// fills all six regions, the two activations become wheel speeds in cm/s, linearly,
/// ±1 ↦ ±[`wheel_scale`](Self::wheel_scale) (the paper: ±15), and a trial's reward is
/// Eq. 8 for a light reached ([`reward_for`], with the raw value the arena gives) or
/// the [`timeout_penalty`](Self::timeout_penalty) (the paper: −0.25).
///
/// ```
/// use ssrl_nostd::drive::WheelSpeeds;
/// use ssrl_nostd::paper::{vision::LightColour, PaperTask};
/// use ssrl_nostd::{Task, TrialEnd};
/// let mut task = PaperTask::PAPER;
/// assert_eq!(task.command(&[1.0, -0.2]), WheelSpeeds { left: 15.0, right: -3.0 });
/// let timeout = TrialEnd::<LightColour, f32> { reached: None, steps: 1000, max_steps: 1000 };
/// assert_eq!(task.reward(&timeout), -0.25);
/// let red = TrialEnd { reached: Some((LightColour::Red, 0.9)), steps: 500, max_steps: 1000 };
/// assert_eq!(task.reward(&red), 0.45);
/// assert!(PaperTask::new(f32::NAN, -0.25).is_err());
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct PaperTask {
    wheel_scale: f32,
    timeout_penalty: f32,
}

impl PaperTask {
    /// Activations in [−1, 1] scaled to [−15, 15] cm/s (paper §III-C: "the range of
    /// values between full reverse and full forward for e-puck robots"); −0.25 for a
    /// trial that reaches no light (§III-A).
    pub const PAPER: PaperTask = PaperTask {
        wheel_scale: 15.0,
        timeout_penalty: -0.25,
    };

    /// The task with full activation mapped to `wheel_scale` cm/s (finite, > 0) and
    /// `timeout_penalty` for a trial that reaches no light (finite, within
    /// ±[`MAX_ABS_REWARD`]).
    pub fn new(wheel_scale: f32, timeout_penalty: f32) -> Result<PaperTask, Error> {
        if !(wheel_scale.is_finite() && wheel_scale > 0.0) {
            return Err(Error::InvalidConfig(ConfigField::WheelScale));
        }
        if !(timeout_penalty.is_finite() && timeout_penalty.abs() <= MAX_ABS_REWARD) {
            return Err(Error::InvalidConfig(ConfigField::TimeoutPenalty));
        }
        Ok(PaperTask {
            wheel_scale,
            timeout_penalty,
        })
    }

    /// The wheel speed of a full activation, cm/s.
    pub const fn wheel_scale(&self) -> f32 {
        self.wheel_scale
    }

    /// The reward of a trial that reaches no light.
    pub const fn timeout_penalty(&self) -> f32 {
        self.timeout_penalty
    }
}

impl Default for PaperTask {
    fn default() -> Self {
        PaperTask::PAPER
    }
}

impl Task<PAPER_INPUTS, PAPER_OUTPUTS> for PaperTask {
    type Observation = CameraLine;
    type Inputs = InputBits<PAPER_INPUTS>;
    type Event = LightColour;
    type Value = f32;
    type Command = WheelSpeeds;

    #[inline]
    fn encode(&mut self, line: &CameraLine) -> Result<InputBits<PAPER_INPUTS>, Error> {
        Ok(vision::encode(line))
    }

    #[inline]
    fn terminal(
        &mut self,
        _line: &CameraLine,
        inputs: &InputBits<PAPER_INPUTS>,
    ) -> Option<LightColour> {
        vision::reached_light(*inputs)
    }

    #[inline]
    fn command(&mut self, &[left, right]: &[f32; PAPER_OUTPUTS]) -> WheelSpeeds {
        WheelSpeeds::from_activations([left, right], self.wheel_scale)
    }

    /// Eq. 8 for a light reached, the timeout penalty otherwise.
    #[inline]
    fn reward(&mut self, end: &TrialEnd<LightColour, f32>) -> f32 {
        match end.reached {
            Some((_, raw_value)) => reward_for(end.steps, end.max_steps, raw_value),
            None => self.timeout_penalty,
        }
    }
}
