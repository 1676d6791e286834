//! The paper's experiment (§III): lifetimes of trials for each condition (the SSRL
//! learner and the random control, or any [`Condition`]), with every seed derived
//! from one master seed.
//!
//! Lifetime `i` of every condition shares one light layout (drawn from the lifetime's
//! layout stream), so the learner's lifetime `i` and the random control's lifetime `i`
//! are a fair pair. Each condition's controller and world (motor noise) have their
//! own generators, seeded from the lifetime's seed and the condition's seed stream.
//! A lifetime depends on nothing but its seeds, so the results are the same for any
//! number of threads.

use rand_core::SeedableRng;
use rayon::prelude::*;
use ssrl_nostd::obstacle::{OBSTACLE_INPUTS, OBSTACLE_OUTPUTS};
use ssrl_nostd::paper::vision::{LightColour, PAPER_INPUTS, PAPER_OUTPUTS};
use ssrl_nostd::{Controller, DefaultRng, LoopError, TrialOutcome, TrialRng, run_trial};

use crate::condition::Condition;
use crate::controller::{Build, Builder};
use crate::error::SimError;
use crate::observe::{LifetimeWatch, Observer, WatchedTrial};
use ssrl_arena::world::SimWorld;

pub use crate::spec::{
    ConditionSeeds, ExperimentSpec, LifetimeArena, LifetimeRun, LifetimeSeeds, MAX_LIFETIMES,
    MAX_TRIALS, ObstacleSetting, Parameters, RecordedTrial, TaskKind, TrialRecord, derive_seed,
    window_for,
};
use ssrl_arena::ObstacleWorld;

/// How often a long run reports trials done to its observer, in trials.
const PROGRESS_EVERY: u32 = 50;

/// Runs one lifetime of `condition`, recording the poses of the trials in `record`
/// (0-based indices). `observer` is told of trials done, of the trials whose poses it
/// asks for, and of the lifetime when it ends.
pub fn run_lifetime(
    spec: &ExperimentSpec,
    condition: &dyn Condition,
    lifetime: u32,
    record: &[u32],
    observer: &dyn Observer,
) -> Result<LifetimeRun, SimError> {
    spec.validate()?;
    condition.run_lifetime(spec, lifetime, record, observer)
}

/// One lifetime of a controller built by `build`: what every [`Condition`] made of a
/// controller runs. The condition's controller seed seeds the lifetime's streams
/// ([`TrialRng`]): the controller's initial state is drawn from the start stream, trial
/// t from the stream of trial t.
pub fn run_controller_lifetime<C: Controller<PAPER_INPUTS, PAPER_OUTPUTS>>(
    spec: &ExperimentSpec,
    condition: &dyn Condition,
    build: Builder<C>,
    lifetime: u32,
    record: &[u32],
    observer: &dyn Observer,
) -> Result<LifetimeRun, SimError> {
    run_built_lifetime(spec, condition, build, lifetime, record, observer).map(|(run, _)| run)
}

/// [`run_controller_lifetime`], also handing back the controller at the lifetime's end
/// (`sim-host diagnose` reads what its watching controller recorded).
pub fn run_built_lifetime<C: Controller<PAPER_INPUTS, PAPER_OUTPUTS>>(
    spec: &ExperimentSpec,
    condition: &dyn Condition,
    build: Builder<C>,
    lifetime: u32,
    record: &[u32],
    observer: &dyn Observer,
) -> Result<(LifetimeRun, C), SimError> {
    if let TaskKind::Obstacles(_) = spec.kind {
        // Only `diagnose` and the snapshots come here directly: a condition's own
        // lifetimes of the obstacle task go to `run_obstacle_lifetime`.
        return Err(SimError::NoTrajectories);
    }
    let seeds = spec.seeds(lifetime).condition(condition.seed_stream());
    let layout = spec.layout(lifetime);
    let mut world = SimWorld::new(spec.world, layout, DefaultRng::seed_from_u64(seeds.world));
    let mut controller = lifetime_controller(spec, condition, build, seeds.controller)?;
    let watch = LifetimeWatch {
        observer,
        condition: condition.name(),
        lifetime,
        layout,
    };
    let (trials, recorded) = run_trials(
        &mut controller,
        &mut world,
        seeds.controller,
        spec,
        record,
        &watch,
    )?;
    let run = LifetimeRun {
        condition: condition.name(),
        lifetime,
        arena: LifetimeArena::Lights(layout),
        trials,
        recorded,
    };
    observer.lifetime_done(&run);
    Ok((run, controller))
}

/// The lifetime loop, the same for any controller: trial t draws from
/// `DefaultRng::for_trial(seed, t)`.
pub(crate) fn run_trials<C: Controller<PAPER_INPUTS, PAPER_OUTPUTS>>(
    controller: &mut C,
    world: &mut SimWorld,
    seed: u64,
    spec: &ExperimentSpec,
    record: &[u32],
    watch: &LifetimeWatch<'_>,
) -> Result<(Vec<TrialRecord>, Vec<RecordedTrial>), SimError> {
    run_trials_until(controller, world, seed, spec, spec.trials, record, watch)
}

/// [`run_trials`] for trials `0..end` of the lifetime (`end` ≤ its trials). A trial
/// is recorded when `record` holds it or the observer asks for it; only those in
/// `record` are returned (a result does not depend on who watched).
pub(crate) fn run_trials_until<C: Controller<PAPER_INPUTS, PAPER_OUTPUTS>>(
    controller: &mut C,
    world: &mut SimWorld,
    seed: u64,
    spec: &ExperimentSpec,
    end: u32,
    record: &[u32],
    watch: &LifetimeWatch<'_>,
) -> Result<(Vec<TrialRecord>, Vec<RecordedTrial>), SimError> {
    let mut trials = Vec::with_capacity(end as usize);
    let mut recorded = Vec::new();
    let mut progress = Progress::new(watch.observer);
    let mut task = spec.task;
    for trial in 0..end.min(spec.trials) {
        crate::interrupt::check()?;
        let wanted = record.contains(&trial);
        let watched = watch
            .observer
            .wants_poses(watch.condition, watch.lifetime, trial);
        let recording = wanted || watched;
        world.set_recording(recording);
        let mut rng = DefaultRng::for_trial(seed, trial);
        let outcome: TrialOutcome<LightColour, f32> =
            run_trial(&mut task, &spec.limits, controller, world, &mut rng).map_err(loop_error)?;
        let record = TrialRecord {
            reward: outcome.reward,
            reached: outcome.reached,
            collision: false,
            steps: outcome.steps,
        };
        if watched {
            watch.observer.trial_poses(&WatchedTrial {
                condition: watch.condition,
                lifetime: watch.lifetime,
                layout: &watch.layout,
                trial,
                poses: world.trajectory(),
                outcome: record,
            });
        }
        if wanted {
            recorded.push(RecordedTrial {
                trial,
                poses: world.trajectory().to_vec(),
                outcome: record,
                expected_reward: outcome.expected_reward,
            });
        }
        trials.push(record);
        progress.trial_done();
    }
    progress.finish();
    world.set_recording(false);
    Ok((trials, recorded))
}

/// One lifetime of the obstacle task (`spec.kind` is [`TaskKind::Obstacles`]) for a
/// controller built by `build`: the lights' [`run_controller_lifetime`] on the
/// obstacle world. The condition's world seed draws the motor and sensor noise; the
/// lifetime's layout seed draws the trials' start poses, the same for every condition.
/// Its trials are not recorded (no trajectories for this task): `record` must be
/// empty and the observer is told of trials and of the lifetime only.
pub fn run_obstacle_lifetime<C: Controller<OBSTACLE_INPUTS, OBSTACLE_OUTPUTS>>(
    spec: &ExperimentSpec,
    condition: &dyn Condition,
    build: Builder<C>,
    lifetime: u32,
    record: &[u32],
    observer: &dyn Observer,
) -> Result<LifetimeRun, SimError> {
    let TaskKind::Obstacles(setting) = spec.kind else {
        return Err(SimError::WrongTask {
            condition: condition.name(),
            task: spec.kind.name(),
        });
    };
    if !record.is_empty() {
        return Err(SimError::NoTrajectories);
    }
    let lifetime_seeds = spec.seeds(lifetime);
    let seeds = lifetime_seeds.condition(condition.seed_stream());
    let mut world = ObstacleWorld::new(
        setting.world.clone(),
        DefaultRng::seed_from_u64(seeds.world),
        DefaultRng::seed_from_u64(lifetime_seeds.layout),
    )?;
    let mut controller = lifetime_controller(spec, condition, build, seeds.controller)?;
    let mut task = setting.task;
    let mut trials = Vec::with_capacity(spec.trials as usize);
    let mut progress = Progress::new(observer);
    for trial in 0..spec.trials {
        crate::interrupt::check()?;
        let mut rng = DefaultRng::for_trial(seeds.controller, trial);
        let outcome = run_trial(
            &mut task,
            &spec.limits,
            &mut controller,
            &mut world,
            &mut rng,
        )
        .map_err(loop_error)?;
        trials.push(TrialRecord {
            reward: outcome.reward,
            reached: None,
            collision: outcome.reached.is_some(),
            steps: outcome.steps,
        });
        progress.trial_done();
    }
    progress.finish();
    let run = LifetimeRun {
        condition: condition.name(),
        lifetime,
        arena: LifetimeArena::Obstacles {
            change_at: setting.world.change_at,
        },
        trials,
        recorded: Vec::new(),
    };
    observer.lifetime_done(&run);
    Ok(run)
}

/// The controller `build` makes for a lifetime of `condition` in `spec`: at the
/// condition's parameters (`crate::condition::parameters_of`), its initial state drawn
/// from the lifetime's start stream of `controller_seed`. Every lifetime runner and the
/// snapshot export build theirs here.
pub(crate) fn lifetime_controller<C>(
    spec: &ExperimentSpec,
    condition: &dyn Condition,
    build: Builder<C>,
    controller_seed: u64,
) -> Result<C, SimError> {
    let parameters = crate::condition::parameters_of(spec, condition);
    let context = Build {
        config: parameters.config,
        window: parameters.window,
        start: spec.learner_start,
    };
    let mut start = DefaultRng::lifetime_start(controller_seed);
    build(&context, &mut start).map_err(SimError::Controller)
}

/// A control loop's failure: the controller's refusal as itself, any other part's as
/// the loop's message.
fn loop_error<S, A, C, E>(e: LoopError<S, A, C, E>) -> SimError
where
    S: core::fmt::Debug,
    A: core::fmt::Debug,
    C: core::fmt::Debug,
    E: core::fmt::Debug,
{
    match e {
        LoopError::Controller(e) => SimError::Controller(e),
        other => SimError::Loop(other.to_string()),
    }
}

/// Tells an observer of trials done, every [`PROGRESS_EVERY`] trials and at the end.
struct Progress<'a> {
    observer: &'a dyn Observer,
    unreported: u32,
}

impl<'a> Progress<'a> {
    fn new(observer: &'a dyn Observer) -> Progress<'a> {
        Progress {
            observer,
            unreported: 0,
        }
    }
    fn trial_done(&mut self) {
        self.unreported += 1;
        if self.unreported == PROGRESS_EVERY {
            self.observer.trials_done(u64::from(self.unreported));
            self.unreported = 0;
        }
    }
    fn finish(self) {
        self.observer.trials_done(u64::from(self.unreported));
    }
}

/// The stack of each experiment thread. The host's learners and windows are 400 KB
/// values (a window of capacity 100,000); an unoptimised build moves them through
/// stack temporaries on their way into their boxes, which overflows rayon's default
/// 2 MiB stack for the variants' conditions (`cargo run` without `--release`). Only
/// the pages a thread touches are committed.
const WORKER_STACK_BYTES: usize = 64 << 20;

/// Runs `lifetimes` lifetimes of every condition in `conditions` on `jobs` threads.
/// The result is ordered by condition (as given), then lifetime, whatever `jobs` is.
pub fn run_conditions(
    spec: &ExperimentSpec,
    conditions: &[&dyn Condition],
    jobs: usize,
    observer: &dyn Observer,
) -> Result<Vec<LifetimeRun>, SimError> {
    spec.validate()?;
    if jobs == 0 {
        return Err(SimError::ZeroJobs);
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .stack_size(WORKER_STACK_BYTES)
        .build()
        .map_err(|e| SimError::ThreadPool(e.to_string()))?;
    let work: Vec<(&dyn Condition, u32)> = conditions
        .iter()
        .flat_map(|&c| (0..spec.lifetimes).map(move |l| (c, l)))
        .collect();
    pool.install(|| {
        work.par_iter()
            .map(|&(condition, lifetime)| condition.run_lifetime(spec, lifetime, &[], observer))
            .collect()
    })
}
