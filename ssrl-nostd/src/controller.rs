//! The interface the control loop drives: the learner and the random control alike.

use rand_core::Rng;

use crate::{Error, Inputs, StepObserver};

/// The largest reward magnitude a controller accepts. Any reward the paper's task
/// gives is within ±1; the bound keeps every window sum finite for any window length.
/// (How a reward's scale and η interact: the [crate docs](crate#choosing-η-the-reward-scale-and-the-trace-decay).)
pub const MAX_ABS_REWARD: f32 = 1.0e6;

/// What a controller reports at the end of a trial.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct TrialReport {
    /// The expected reward r̄(τ) the update compared the reward with (the paper's
    /// learner: the window mean before r(τ) entered it); `None` for a controller that
    /// does not learn.
    pub expected_reward: Option<f32>,
}

/// A policy over `I` inputs ([`Inputs`]: binary or real-valued) and `O` outputs in
/// [−1, 1], run trial by trial.
///
/// The control loop ([`run_trial`](crate::run_trial)) calls [`begin_trial`](Self::begin_trial)
/// once, [`step`](Self::step) once per control step, then [`end_trial`](Self::end_trial)
/// once with the trial's reward. The loop owns the step count; a controller keeps only
/// what it learns.
pub trait Controller<const I: usize, const O: usize> {
    /// Prepares a trial (the random control redraws its parameters here). Anything a
    /// trial abandoned midway accumulated is discarded here.
    fn begin_trial<R: Rng + ?Sized>(&mut self, rng: &mut R);

    /// One control step: sample the weights, compute the activations, update the
    /// controller's per-trial state, and show the step to `observer`.
    fn step<X: Inputs<I> + ?Sized, R: Rng + ?Sized, Obs: StepObserver<I, O>>(
        &mut self,
        inputs: &X,
        rng: &mut R,
        observer: &mut Obs,
    ) -> [f32; O];

    /// Ends the trial with its reward. A refused reward leaves every bit of state as it was.
    fn end_trial(&mut self, reward: f32) -> Result<TrialReport, Error>;
}

/// A controller borrowed mutably is a controller (as embedded-hal's `&mut T` impls):
/// a loop can drive one it does not own.
impl<const I: usize, const O: usize, C: Controller<I, O> + ?Sized> Controller<I, O> for &mut C {
    #[inline(always)]
    fn begin_trial<R: Rng + ?Sized>(&mut self, rng: &mut R) {
        C::begin_trial(self, rng)
    }

    #[inline(always)]
    fn step<X: Inputs<I> + ?Sized, R: Rng + ?Sized, Obs: StepObserver<I, O>>(
        &mut self,
        inputs: &X,
        rng: &mut R,
        observer: &mut Obs,
    ) -> [f32; O] {
        C::step(self, inputs, rng, observer)
    }

    #[inline(always)]
    fn end_trial(&mut self, reward: f32) -> Result<TrialReport, Error> {
        C::end_trial(self, reward)
    }
}

/// The reward checks shared by every controller.
pub(crate) fn check_reward(reward: f32) -> Result<(), Error> {
    if !reward.is_finite() {
        Err(Error::NonFiniteReward)
    } else if reward.abs() > MAX_ABS_REWARD {
        Err(Error::RewardOutOfRange)
    } else {
        Ok(())
    }
}
