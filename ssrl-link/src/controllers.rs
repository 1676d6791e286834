//! The controllers a [`Brain`](crate::brain::Brain) runs, for every task: the learner
//! and the random control, sized by the task ([`Controllers`]), built, digested and
//! run by one generic implementation ([`Lifetimes`]); and what a task must say to be
//! run ([`RobotTask`]).

use ssrl_nostd::hal::{Actuator, Arena, ControlClock, Sensor};
use ssrl_nostd::{
    Config, DefaultRng, Learner, LearnerOptions, LoopError, RandomControl, Synapses, Task,
    TrialEnd, TrialLimits, TrialOutcome, TrialRng, run_trial,
};

use crate::message::{ControllerKind, LinkTask};

/// FNV-1a (64-bit) over the bits of every μ, then every σ, column-major: the same
/// number `ssrl_nostd::self_test::digest` gives for a learner, so a digest means the
/// same wherever the project prints one.
///
/// ```
/// use ssrl_link::brain::digest;
/// use ssrl_nostd::Synapses;
/// let a = digest(&Synapses::<3, 2>::splat(0.5), &Synapses::splat(0.9));
/// assert_ne!(a, digest(&Synapses::<3, 2>::splat(0.5), &Synapses::splat(0.8)));
/// ```
pub fn digest<const I: usize, const O: usize>(mu: &Synapses<I, O>, sigma: &Synapses<I, O>) -> u64 {
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    for value in mu.iter().chain(sigma.iter()) {
        for byte in value.to_bits().to_le_bytes() {
            hash = (hash ^ u64::from(byte)).wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    hash
}

/// Whether every μ is finite and every σ within `config`'s bounds.
fn healthy<const I: usize, const O: usize>(
    config: &Config,
    mu: &Synapses<I, O>,
    sigma: &Synapses<I, O>,
) -> bool {
    mu.iter().all(|m| m.is_finite())
        && sigma
            .iter()
            .all(|s| (config.sigma_min..=config.sigma_max).contains(s))
}

/// [`digest`] of a controller's μ and σ, and whether they are healthy.
pub(crate) fn state_of<const I: usize, const O: usize>(
    config: &Config,
    mu: &Synapses<I, O>,
    sigma: &Synapses<I, O>,
) -> (u64, bool) {
    (digest(mu, sigma), healthy(config, mu, sigma))
}

/// The control loop's error for a world `W`.
pub type WorldError<W> = LoopError<
    <W as Sensor>::Error,
    <W as Actuator>::Error,
    <W as ControlClock>::Error,
    <W as Arena>::Error,
>;

/// How one trial of task `K` in world `W` ended: its outcome, or the loop's error.
pub type TrialRun<K, W> =
    Result<TrialOutcome<<K as LinkTask>::Ending, <K as LinkTask>::Worth>, WorldError<W>>;

/// The controllers a brain can run for a task of `I` inputs and `O` outputs: the
/// learner (reward window up to `W` trials), in its own place so every lifetime
/// restarts it there and it never passes through the stack, and the random control.
/// One type for every task: only the sizes differ.
#[derive(Clone, Debug)]
pub struct Controllers<const I: usize, const O: usize, const W: usize> {
    learner: Learner<I, O, W>,
    random: Option<RandomControl<I, O>>,
}

impl<const I: usize, const O: usize, const W: usize> Controllers<I, O, W> {
    /// No controller built yet.
    pub const fn blank() -> Self {
        Controllers {
            learner: Learner::blank(),
            random: None,
        }
    }

    /// The learner (its state as of the last lifetime that ran it).
    pub fn learner(&self) -> &Learner<I, O, W> {
        &self.learner
    }

    /// The random control, once a random-control lifetime has begun.
    pub fn random(&self) -> Option<&RandomControl<I, O>> {
        self.random.as_ref()
    }
}

/// What a [`Brain`](crate::brain::Brain) does with a task's controllers; implemented once, for
/// [`Controllers`] of any size, for every [`RobotTask`] whose core task fits them.
pub trait Lifetimes<K: RobotTask> {
    /// Builds `kind` from a generator seeded with `seed` (a learner with a reward
    /// window of `window` trials), or says why not (nothing changed then).
    fn build(
        &mut self,
        kind: ControllerKind,
        seed: u64,
        window: u32,
    ) -> Result<(), ssrl_nostd::Error>;
    /// The digest and health of `kind` as it is now; `None` if it was never built.
    fn state(&self, kind: ControllerKind) -> Option<(u64, bool)>;
    /// Runs one trial of `kind` in `world`; `None` if `kind` was never built.
    fn run<W>(
        &mut self,
        kind: ControllerKind,
        task: &mut K::Core,
        limits: &TrialLimits,
        world: &mut W,
        rng: &mut DefaultRng,
    ) -> Option<TrialRun<K, W>>
    where
        W: Sensor<Observation = K::Sensed>
            + Actuator<Command = K::Actuated>
            + ControlClock
            + Arena<Event = K::Ending, Value = K::Worth>;
    /// The reward `task` gives the finished trial `end` (for a refused update's
    /// acknowledgement).
    fn reward(task: &mut K::Core, end: &TrialEnd<K::Ending, K::Worth>) -> f32;
}

impl<K, const I: usize, const O: usize, const W: usize> Lifetimes<K> for Controllers<I, O, W>
where
    K: RobotTask,
    K::Core: Task<
            I,
            O,
            Observation = K::Sensed,
            Command = K::Actuated,
            Event = K::Ending,
            Value = K::Worth,
        >,
{
    fn build(
        &mut self,
        kind: ControllerKind,
        seed: u64,
        window: u32,
    ) -> Result<(), ssrl_nostd::Error> {
        let mut rng = DefaultRng::lifetime_start(seed);
        match kind {
            // Restarted in place, whatever the window's length.
            ControllerKind::Learner => match usize::try_from(window) {
                Ok(w) => self.learner.restart(
                    LearnerOptions {
                        window: Some(w),
                        ..Config::PAPER.into()
                    },
                    &mut rng,
                ),
                Err(_) => Err(ssrl_nostd::Error::InvalidConfig(
                    ssrl_nostd::ConfigField::WindowLength,
                )),
            },
            ControllerKind::RandomControl => {
                RandomControl::new(Config::PAPER).map(|c| self.random = Some(c))
            }
        }
    }

    fn state(&self, kind: ControllerKind) -> Option<(u64, bool)> {
        match kind {
            ControllerKind::Learner => {
                let c = &self.learner;
                Some(state_of(c.config(), c.mu(), c.sigma()))
            }
            ControllerKind::RandomControl => {
                let c = self.random.as_ref()?;
                Some(state_of(c.config(), c.mu(), c.sigma()))
            }
        }
    }

    fn run<Wd>(
        &mut self,
        kind: ControllerKind,
        task: &mut K::Core,
        limits: &TrialLimits,
        world: &mut Wd,
        rng: &mut DefaultRng,
    ) -> Option<TrialRun<K, Wd>>
    where
        Wd: Sensor<Observation = K::Sensed>
            + Actuator<Command = K::Actuated>
            + ControlClock
            + Arena<Event = K::Ending, Value = K::Worth>,
    {
        Some(match kind {
            ControllerKind::Learner => run_trial(task, limits, &mut self.learner, world, rng),
            ControllerKind::RandomControl => {
                run_trial(task, limits, self.random.as_mut()?, world, rng)
            }
        })
    }

    fn reward(task: &mut K::Core, end: &TrialEnd<K::Ending, K::Worth>) -> f32 {
        task.reward(end)
    }
}

/// A task a [`Brain`](crate::brain::Brain) can run: its wire types ([`LinkTask`]), the no_std core's task
/// value, and the controllers sized for it.
pub trait RobotTask: LinkTask {
    /// The core task (an `ssrl_nostd::Task` whose observation, command, event and
    /// value are this task's [`Sensed`](LinkTask::Sensed), [`Actuated`](LinkTask::Actuated),
    /// [`Ending`](LinkTask::Ending) and [`Worth`](LinkTask::Worth)).
    type Core;
    /// The core task every trial starts from (the paper's parameters).
    const CORE: Self::Core;
    /// The task's [`Controllers`].
    type Controllers: Lifetimes<Self> + Clone + core::fmt::Debug;
    /// No controller built yet (a `const`, so a brain can be a `static`).
    const BLANK: Self::Controllers;
}
