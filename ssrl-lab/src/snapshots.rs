//! Learners as files: a lifetime's learner written as a snapshot at any trial
//! (`sim-host export`), read back and described (`sim-host inspect`), and used as the
//! starting point of an experiment's learners (`learner.start`). The format is
//! `ssrl_nostd::snapshot`'s, the one the firmware stores in flash and can be built
//! with, so a policy trained here continues on the robot.

use ssrl_nostd::DefaultRng;
use ssrl_nostd::rand_core::SeedableRng;
use ssrl_nostd::snapshot;

use crate::conditions::LEARNER;
use crate::controller::HOST_WINDOW_CAPACITY;
use crate::error::SimError;
use crate::experiment::{lifetime_controller, run_trials_until};
use crate::observe::{LifetimeWatch, Unwatched};
use crate::spec::ExperimentSpec;
use ssrl_arena::world::SimWorld;

pub use crate::controller::{learner_from, summarise};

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
    if spec.kind != crate::spec::TaskKind::Lights {
        return Err(SimError::NoTrajectories);
    }
    let seeds = spec
        .seeds(lifetime)
        .condition(crate::condition::Condition::seed_stream(&LEARNER));
    let layout = spec.layout(lifetime);
    let mut world = SimWorld::new(spec.world, layout, DefaultRng::seed_from_u64(seeds.world));
    let mut learner = lifetime_controller(
        spec,
        &LEARNER,
        crate::conditions::build_learner,
        seeds.controller,
    )?;
    run_trials_until(
        &mut learner,
        &mut world,
        seeds.controller,
        spec,
        trial,
        &[],
        &LifetimeWatch {
            observer: &Unwatched,
            condition: crate::condition::Condition::name(&LEARNER),
            lifetime,
            layout,
        },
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
