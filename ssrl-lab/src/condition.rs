//! The one trait every condition of an experiment is behind: a name, a seed stream,
//! and how to run one lifetime. The registry of conditions by name is the
//! `conditions` module (the conditions table), the runner that runs them the `experiment` module: both are
//! above this one and import it.

use ssrl_nostd::Config;

use crate::error::SimError;
use crate::observe::Observer;
use crate::spec::{ExperimentSpec, LifetimeRun, Parameters, TaskKind, window_for};

/// A condition's parameters when the experiment file does not set them
/// (`[condition.<name>]`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Defaults {
    /// The experiment's `[learner]` section: the paper's learner, its random control
    /// (the paper reuses the learner's ranges) and the SSRL variants (the paper's
    /// learner with one change).
    Learner,
    /// Its own: these learner parameters and a reward window of this percentage of
    /// the lifetime (rounded as [`window_for`] rounds). The `[learner]` section never
    /// changes them.
    Own {
        /// The learner parameters.
        config: Config,
        /// The window, % of the lifetime's trials.
        window_percent: f64,
    },
}

/// The parameters `condition` runs at in `spec`: those the experiment sets for it by
/// name, else its [`Defaults`]. Nothing else: not which conditions run beside it.
pub fn parameters_of(spec: &ExperimentSpec, condition: &dyn Condition) -> Parameters {
    if let Some(set) = spec.set_parameters(condition.name()) {
        return set;
    }
    match condition.defaults() {
        Defaults::Learner => Parameters {
            config: spec.config,
            window: spec.window,
        },
        Defaults::Own {
            config,
            window_percent,
        } => Parameters {
            config,
            window: window_for(spec.trials, window_percent),
        },
    }
}

/// One way to control the robot through a lifetime (the paper: its learner and its
/// random control).
pub trait Condition: Sync {
    /// The name used on the command line and in the outputs.
    fn name(&self) -> &'static str;
    /// One line on what it is.
    fn description(&self) -> &'static str;
    /// Its seed stream: its controller's and its world's generators are seeded from
    /// the lifetime's seed and this number (see [`crate::spec::LifetimeSeeds`]).
    fn seed_stream(&self) -> u64;
    /// Where its parameters come from when the experiment does not set them.
    fn defaults(&self) -> Defaults;
    /// The file name of its reward-per-trial figure (paper Fig. 3b/3c).
    fn per_trial_figure(&self) -> &'static str;
    /// Whether it has a controller for the task `kind` (an experiment naming a
    /// condition that has none is refused when it is read).
    fn runs(&self, kind: &TaskKind) -> bool;
    /// Runs one lifetime, recording the poses of the trials in `record`, telling
    /// `observer` of its trials, the poses it asks for and the lifetime's end.
    fn run_lifetime(
        &self,
        spec: &ExperimentSpec,
        lifetime: u32,
        record: &[u32],
        observer: &dyn Observer,
    ) -> Result<LifetimeRun, SimError>;
}
