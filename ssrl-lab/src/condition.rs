//! The one trait every condition of an experiment is behind: a name, a seed stream,
//! and how to run one lifetime. The registry of conditions by name is the
//! `conditions` module, the runner that runs them the `experiment` module: both are
//! above this one and import it.

use crate::error::SimError;
use crate::spec::{ExperimentSpec, LifetimeRun};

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
