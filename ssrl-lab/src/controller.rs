//! The host's controllers' common ground: what a condition's controller is built
//! from ([`Build`]), the learner the host runs ([`HostLearner`], its window up to
//! [`HOST_WINDOW_CAPACITY`] trials) boxed ([`Boxed`]), and that learner read from a
//! snapshot. The conditions, the baselines and the variants (the modules above this
//! one) build on it.

use rand_core::Rng;
use ssrl_nostd::network::StepObserver;
use ssrl_nostd::obstacle::{OBSTACLE_INPUTS, OBSTACLE_OUTPUTS};
use ssrl_nostd::paper::vision::{PAPER_INPUTS, PAPER_OUTPUTS};
use ssrl_nostd::snapshot::{self, SnapshotError, Summary};
use ssrl_nostd::{Config, Controller, DefaultRng, Inputs, Learner, TrialReport};

/// What a condition's controller is built from: the experiment's learner parameters
/// and its reward window's length.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Build {
    /// The learner's (and the random control's) parameters.
    pub config: Config,
    /// The reward window's length, trials (1..=[`HOST_WINDOW_CAPACITY`]).
    pub window: usize,
    /// A snapshot the learner starts from instead of fresh (`learner.start`).
    pub start: Option<&'static [u8]>,
}

/// How a condition builds its controller for a lifetime: from the learner parameters
/// and the window length, its initial state drawn from the controller's generator.
pub type Builder<C> = fn(&Build, &mut DefaultRng) -> Result<C, ssrl_nostd::Error>;

/// The controller of a task a condition does not run: a type with no values, so a
/// condition's `None` builder for that task needs no stand-in controller.
#[derive(Clone, Copy, Debug)]
pub enum Unavailable {}

impl<const I: usize, const O: usize> Controller<I, O> for Unavailable {
    fn begin_trial<R: Rng + ?Sized>(&mut self, _rng: &mut R) {
        match *self {}
    }
    fn step<X: Inputs<I> + ?Sized, R: Rng + ?Sized, Obs: StepObserver<I, O>>(
        &mut self,
        _inputs: &X,
        _rng: &mut R,
        _observer: &mut Obs,
    ) -> [f32; O] {
        match *self {}
    }
    fn end_trial(&mut self, _reward: f32) -> Result<TrialReport, ssrl_nostd::Error> {
        match *self {}
    }
}

/// The most trials a learner's reward window holds on the host: the paper's 20 % of
/// lifetimes up to 500,000 trials. A window of this capacity takes 400 KB, so the
/// learner is boxed ([`Boxed`]).
pub const HOST_WINDOW_CAPACITY: usize = 100_000;

/// The learner the host runs: the paper's network with a window of up to
/// [`HOST_WINDOW_CAPACITY`] trials.
pub type HostLearner = Learner<PAPER_INPUTS, PAPER_OUTPUTS, HOST_WINDOW_CAPACITY>;

/// The learner the host runs on the obstacle task: its network (8 readings + bias × 2
/// wheels), the same window capacity.
pub type ObstacleHostLearner = Learner<OBSTACLE_INPUTS, OBSTACLE_OUTPUTS, HOST_WINDOW_CAPACITY>;

/// A controller on the heap: a large one (a [`HostLearner`]) moves as a pointer, not
/// as 400 KB of stack.
#[derive(Clone, Debug)]
pub struct Boxed<C>(pub Box<C>);

impl<C: Controller<I, O>, const I: usize, const O: usize> Controller<I, O> for Boxed<C> {
    fn begin_trial<R: Rng + ?Sized>(&mut self, rng: &mut R) {
        self.0.begin_trial(rng);
    }
    fn step<X: Inputs<I> + ?Sized, R: Rng + ?Sized, Obs: StepObserver<I, O>>(
        &mut self,
        inputs: &X,
        rng: &mut R,
        observer: &mut Obs,
    ) -> [f32; O] {
        self.0.step(inputs, rng, observer)
    }
    fn end_trial(&mut self, reward: f32) -> Result<TrialReport, ssrl_nostd::Error> {
        self.0.end_trial(reward)
    }
}

/// What a snapshot of the paper's network holds (any window up to the host's
/// capacity), checked as a restore would check it.
pub fn summarise(bytes: &[u8]) -> Result<Summary, SnapshotError> {
    snapshot::summarise::<19, 2, HOST_WINDOW_CAPACITY>(bytes)
}

/// A host learner restored from `bytes` (its seed is not used: each lifetime draws
/// from streams of its own).
pub fn learner_from(bytes: &[u8]) -> Result<Boxed<HostLearner>, SnapshotError> {
    let mut learner = Box::new(HostLearner::blank());
    let mut unused = 0;
    snapshot::restore::<19, 2, HOST_WINDOW_CAPACITY, DefaultRng>(&mut learner, &mut unused, bytes)?;
    Ok(Boxed(learner))
}
