//! The conditions an experiment compares: any controller behind `ssrl_nostd`'s
//! [`Controller`] trait, by name.
//!
//! A condition says how to build its controller for a lifetime and which seed stream
//! its generators draw from. The stream is the condition's own, fixed in the registry,
//! so adding a condition never changes another's numbers, and a condition run alone
//! gives the same lifetimes as in a full experiment. Add a condition by adding a
//! `static` [`ControllerCondition`] and listing it in [`ALL`]; an experiment file then
//! names it in its `conditions` list.
//!
//! The learner is built with the experiment's reward window (`learner.window` of the
//! experiment file: by default 20 % of the lifetime) on storage of
//! [`HOST_WINDOW_CAPACITY`] trials, boxed. A window's numbers do not depend on the
//! capacity of its storage, so with the paper's 800-trial window it gives exactly the
//! lifetimes [`ssrl_nostd::PaperLearner`] gives (tested in `tests/experiment_file.rs`).

use rand_core::Rng;
use ssrl_nostd::network::StepObserver;
use ssrl_nostd::{
    Config, Controller, DefaultRng, Learner, PaperRandomControl, TrialReport, vision::PAPER_INPUTS,
    vision::PAPER_OUTPUTS,
};

use crate::SimError;
use crate::experiment::{ExperimentSpec, LifetimeRun, run_controller_lifetime};

/// One way to control the robot through a lifetime (the paper: its learner and its
/// random control).
pub trait Condition: Sync {
    /// The name used on the command line and in the outputs.
    fn name(&self) -> &'static str;
    /// One line on what it is.
    fn description(&self) -> &'static str;
    /// Its seed stream: its controller's and its world's generators are seeded from
    /// the lifetime's seed and this number (see [`crate::experiment::LifetimeSeeds`]).
    fn seed_stream(&self) -> u64;
    /// The file name of its reward-per-trial figure (paper Fig. 3b/3c).
    fn per_trial_figure(&self) -> &'static str;
    /// Runs one lifetime, recording the poses of the trials in `record`.
    fn run_lifetime(
        &self,
        spec: &ExperimentSpec,
        lifetime: u32,
        record: &[u32],
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<LifetimeRun, SimError>;
}

/// A condition from a controller type and how to build one for a lifetime.
pub struct ControllerCondition<C> {
    /// See [`Condition::name`].
    pub name: &'static str,
    /// See [`Condition::description`].
    pub description: &'static str,
    /// See [`Condition::seed_stream`].
    pub seed_stream: u64,
    /// See [`Condition::per_trial_figure`].
    pub per_trial_figure: &'static str,
    /// Builds the lifetime's controller from the learner parameters and the window
    /// length, drawing its initial state from the controller's generator.
    pub build: fn(&Build, &mut DefaultRng) -> Result<C, ssrl_nostd::Error>,
}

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

/// The most trials a learner's reward window holds on the host: the paper's 20 % of
/// lifetimes up to 500,000 trials. A window of this capacity takes 400 KB, so the
/// learner is boxed ([`Boxed`]).
pub const HOST_WINDOW_CAPACITY: usize = 100_000;

/// The learner the host runs: the paper's network with a window of up to
/// [`HOST_WINDOW_CAPACITY`] trials.
pub type HostLearner = Learner<PAPER_INPUTS, PAPER_OUTPUTS, HOST_WINDOW_CAPACITY>;

/// A controller on the heap: a large one (a [`HostLearner`]) moves as a pointer, not
/// as 400 KB of stack.
#[derive(Clone, Debug)]
pub struct Boxed<C>(pub Box<C>);

impl<C: Controller<I, O>, const I: usize, const O: usize> Controller<I, O> for Boxed<C> {
    fn begin_trial<R: Rng + ?Sized>(&mut self, rng: &mut R) {
        self.0.begin_trial(rng);
    }
    fn step<R: Rng + ?Sized, Obs: StepObserver<I, O>>(
        &mut self,
        inputs: &[bool; I],
        rng: &mut R,
        observer: &mut Obs,
    ) -> [f32; O] {
        self.0.step(inputs, rng, observer)
    }
    fn end_trial(&mut self, reward: f32) -> Result<TrialReport, ssrl_nostd::Error> {
        self.0.end_trial(reward)
    }
}

impl<C> Condition for ControllerCondition<C>
where
    C: Controller<PAPER_INPUTS, PAPER_OUTPUTS>,
{
    fn name(&self) -> &'static str {
        self.name
    }
    fn description(&self) -> &'static str {
        self.description
    }
    fn seed_stream(&self) -> u64 {
        self.seed_stream
    }
    fn per_trial_figure(&self) -> &'static str {
        self.per_trial_figure
    }
    fn run_lifetime(
        &self,
        spec: &ExperimentSpec,
        lifetime: u32,
        record: &[u32],
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<LifetimeRun, SimError> {
        run_controller_lifetime(spec, self, self.build, lifetime, record, progress)
    }
}

/// The paper's SSRL learner, μ ~ U[μ₀ range] at the start of the lifetime, with the
/// experiment's reward window.
pub static LEARNER: ControllerCondition<Boxed<HostLearner>> = ControllerCondition {
    name: "learner",
    description: "the paper's SSRL learner (Eq. 1-7, reward window of learner.window trials)",
    seed_stream: 0,
    per_trial_figure: "fig3c_learner_per_trial.png",
    build: |build, rng| match build.start {
        None => {
            HostLearner::with_window(build.config, build.window, rng).map(|l| Boxed(Box::new(l)))
        }
        Some(bytes) => crate::snapshots::learner_from(bytes).map_err(|e| {
            // Checked when the experiment was resolved: only a changed file gets here.
            let _ = e;
            ssrl_nostd::Error::InvalidSynapses
        }),
    },
};

/// The paper's control condition: μ and σ redrawn every trial, no learning. The paper
/// does not give the random control's ranges; it reuses the learner's: μ ~
/// U[mu_init_min, mu_init_max), σ ~ U[sigma_min, sigma_max) (the description in
/// `summary.json` says so, so a sweep of the σ bounds visibly changes it too).
pub static RANDOM: ControllerCondition<PaperRandomControl> = ControllerCondition {
    name: "random",
    description: "the paper's random control (no learning: every trial mu ~ U[learner.mu_init_min, learner.mu_init_max) and sigma ~ U[learner.sigma_min, learner.sigma_max), the learner's ranges)",
    seed_stream: 1,
    per_trial_figure: "fig3b_random_per_trial.png",
    build: |build, _rng| PaperRandomControl::new(build.config),
};

/// Every condition, in output order. Seed streams are distinct.
pub static ALL: [&dyn Condition; 2] = [&LEARNER, &RANDOM];

/// The paper's two conditions, the default experiment.
pub static PAPER: [&dyn Condition; 2] = [&LEARNER, &RANDOM];

/// The name of the condition the others are compared with (the paper's random control).
pub const BASELINE: &str = "random";

/// The condition called `name`.
pub fn by_name(name: &str) -> Option<&'static dyn Condition> {
    ALL.iter().copied().find(|c| c.name() == name)
}

/// Every condition's name, for help texts and errors.
pub fn names() -> Vec<&'static str> {
    ALL.iter().map(|c| c.name()).collect()
}
