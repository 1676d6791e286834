//! Learners as files: a lifetime's learner written as a snapshot at any trial
//! (`sim-host export`), read back and described (`sim-host inspect`), and used as the
//! starting point of an experiment's learners (`learner.start`). The format is
//! `ssrl_nostd::snapshot`'s, the one the firmware stores in flash and can be built
//! with, so a policy trained here continues on the robot.

use ssrl_nostd::rand_core::SeedableRng;
use ssrl_nostd::snapshot::{self, SnapshotError, Summary};
use ssrl_nostd::{DefaultRng, TrialRng};

use crate::conditions::{Boxed, Build, HOST_WINDOW_CAPACITY, HostLearner, LEARNER};
use crate::error::SimError;
use crate::experiment::{ExperimentSpec, run_trials_until};
use ssrl_arena::world::SimWorld;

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

/// The snapshot of learner lifetime `lifetime` of `spec` after its first `trial`
/// trials: the learner and its lifetime's seed, from which trial `trial`'s stream and
/// every later one derive.
pub fn export(spec: &ExperimentSpec, lifetime: u32, trial: u32) -> Result<Vec<u8>, SimError> {
    spec.validate()?;
    if lifetime >= spec.lifetimes {
        return Err(SimError::LifetimeOutOfRange {
            lifetime,
            max: spec.lifetimes - 1,
        });
    }
    if trial > spec.trials {
        return Err(SimError::TrialOutOfRange {
            trial,
            trials: spec.trials + 1,
        });
    }
    let seeds = spec
        .seeds(lifetime)
        .condition(crate::conditions::Condition::seed_stream(&LEARNER));
    let mut world = SimWorld::new(
        spec.world,
        spec.layout(lifetime),
        DefaultRng::seed_from_u64(seeds.world),
    );
    let build = Build {
        config: spec.config,
        window: spec.window,
        start: spec.learner_start,
    };
    let mut start = DefaultRng::lifetime_start(seeds.controller);
    let mut learner = (LEARNER.build)(&build, &mut start).map_err(SimError::Controller)?;
    run_trials_until(
        &mut learner,
        &mut world,
        seeds.controller,
        spec,
        trial,
        &[],
        &|_| {},
    )?;
    let mut bytes = vec![0u8; snapshot::max_len::<19, 2, HOST_WINDOW_CAPACITY>()];
    let len = snapshot::save::<19, 2, HOST_WINDOW_CAPACITY, DefaultRng>(
        &learner.0,
        seeds.controller,
        &mut bytes,
    )
    .map_err(SimError::Snapshot)?;
    bytes.truncate(len);
    Ok(bytes)
}
