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

use rand_core::{Rng, SeedableRng};
use rand_xoshiro::SplitMix64;
use rayon::prelude::*;
use serde::Serialize;
use ssrl_nostd::paper::PaperTask;
use ssrl_nostd::paper::vision::{LightColour, PAPER_INPUTS, PAPER_OUTPUTS};
use ssrl_nostd::{
    Config, Controller, DefaultRng, LoopError, TrialLimits, TrialOutcome, TrialRng, run_trial,
};

use crate::conditions::{Build, Condition, HOST_WINDOW_CAPACITY};
use crate::error::SimError;
use ssrl_arena::geometry::Pose;
use ssrl_arena::lifetime::LightLayout;
use ssrl_arena::world::{SimWorld, WorldConfig};

/// The `index`-th output (0-based) of a SplitMix64 stream started at `seed`: how a
/// lifetime's seed comes from the master seed, and each generator's seed from the
/// lifetime's.
pub fn derive_seed(seed: u64, index: u64) -> u64 {
    let mut stream = SplitMix64::seed_from_u64(seed);
    for _ in 0..index {
        stream.next_u64();
    }
    stream.next_u64()
}

/// The seeds of one lifetime: its own, its layout's, and each condition's.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct LifetimeSeeds {
    /// `derive_seed(master, lifetime)`.
    pub lifetime: u64,
    /// `derive_seed(lifetime, 0)`: the light layout, shared by every condition.
    pub layout: u64,
}

/// The two generators' seeds of one condition in one lifetime.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct ConditionSeeds {
    /// `derive_seed(lifetime, 1 + 2·stream)`: the controller (its initial state, its
    /// weight samples).
    pub controller: u64,
    /// `derive_seed(lifetime, 2 + 2·stream)`: the world (motor noise).
    pub world: u64,
}

impl LifetimeSeeds {
    /// Derives lifetime `lifetime`'s seeds from the master seed.
    pub fn derive(master_seed: u64, lifetime: u32) -> LifetimeSeeds {
        let seed = derive_seed(master_seed, u64::from(lifetime));
        LifetimeSeeds {
            lifetime: seed,
            layout: derive_seed(seed, 0),
        }
    }

    /// The seeds of the condition drawing from `stream` (the paper's learner: 0, its
    /// random control: 1).
    pub fn condition(&self, stream: u64) -> ConditionSeeds {
        ConditionSeeds {
            controller: derive_seed(self.lifetime, 1 + 2 * stream),
            world: derive_seed(self.lifetime, 2 + 2 * stream),
        }
    }
}

/// The most lifetimes per condition an experiment takes.
pub const MAX_LIFETIMES: u32 = 10_000;
/// The most trials per lifetime an experiment takes.
pub const MAX_TRIALS: u32 = 1_000_000;

/// What the experiment is: sizes, seed, world, task and learner parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExperimentSpec {
    /// Lifetimes per condition (paper: 30).
    pub lifetimes: u32,
    /// Trials per lifetime (paper: 4000).
    pub trials: u32,
    /// The seed every other seed derives from.
    pub master_seed: u64,
    /// The simulated world.
    pub world: WorldConfig,
    /// t_m and the timeout penalty (paper: 1000, −0.25).
    pub limits: TrialLimits,
    /// What the camera line and the activations mean (paper: wheel speeds ±15 cm/s).
    pub task: PaperTask,
    /// The learner's and the random control's parameters (paper values).
    pub config: Config,
    /// The learner's reward window, trials (the paper: 20 % of the lifetime, 800 of
    /// 4000); at most [`HOST_WINDOW_CAPACITY`].
    pub window: usize,
    /// A snapshot every learner lifetime starts from (`learner.start`), instead of a
    /// fresh learner; checked when the experiment was resolved.
    pub learner_start: Option<&'static [u8]>,
}

impl ExperimentSpec {
    /// The paper's experiment in the calibrated world, with master seed `seed`.
    pub fn paper(seed: u64) -> ExperimentSpec {
        ExperimentSpec {
            lifetimes: 30,
            trials: 4000,
            master_seed: seed,
            world: WorldConfig::CALIBRATED,
            limits: TrialLimits::PAPER,
            task: PaperTask::PAPER,
            config: Config::PAPER,
            window: ssrl_nostd::paper::PAPER_WINDOW,
            learner_start: None,
        }
    }

    /// The paper's window for a lifetime of `trials` trials: 20 % of it, rounded to
    /// the nearest trial (halves up), at least 1 (see [`window_for`]).
    pub fn paper_window(trials: u32) -> usize {
        window_for(trials, 20.0)
    }

    /// Checks every part; the first problem found is returned.
    pub fn validate(&self) -> Result<(), SimError> {
        if self.lifetimes == 0 {
            return Err(SimError::ZeroLifetimes);
        }
        if self.trials == 0 {
            return Err(SimError::ZeroTrials);
        }
        self.world.validate()?;
        self.config.validate().map_err(SimError::Controller)?;
        if !(1..=HOST_WINDOW_CAPACITY).contains(&self.window) {
            return Err(SimError::WindowLength {
                window: self.window,
                max: HOST_WINDOW_CAPACITY,
            });
        }
        Ok(())
    }

    /// The seeds of lifetime `lifetime`.
    pub fn seeds(&self, lifetime: u32) -> LifetimeSeeds {
        LifetimeSeeds::derive(self.master_seed, lifetime)
    }

    /// The light layout of lifetime `lifetime` (the same for both conditions).
    pub fn layout(&self, lifetime: u32) -> LightLayout {
        let mut rng = DefaultRng::seed_from_u64(self.seeds(lifetime).layout);
        LightLayout::random(&mut rng, &self.world.rewards, self.trials)
    }
}

/// A reward window of `percent` % of a lifetime of `trials` trials: `trials · percent
/// / 100` rounded to the nearest whole trial, halves up, and at least 1 (the paper's
/// 20 %: 4000 → 800, 2000 → 400, 30 → 6, 2 → 1). Computed in `f64`, which holds every
/// product exactly enough that the rounding is the same on every machine.
pub fn window_for(trials: u32, percent: f64) -> usize {
    let exact = f64::from(trials) * percent / 100.0;
    let rounded = (exact + 0.5).floor();
    if rounded.is_finite() && rounded >= 1.0 {
        rounded.min(usize::MAX as f64) as usize
    } else {
        1
    }
}

/// One trial's outcome, as written to `trials.csv`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrialRecord {
    /// The reward of Eq. 8, or the timeout penalty.
    pub reward: f32,
    /// The light reached and its raw value, `None` on timeout.
    pub reached: Option<(LightColour, f32)>,
    /// Control steps taken.
    pub steps: u32,
}

/// A trial whose poses were recorded (paper Fig. 2).
#[derive(Clone, Debug, PartialEq)]
pub struct RecordedTrial {
    /// 0-based trial index.
    pub trial: u32,
    /// Start pose, then the pose after every step.
    pub poses: Vec<Pose>,
    /// How it ended.
    pub outcome: TrialRecord,
    /// The learner's expected reward r̄ before this trial (None for the random control).
    pub expected_reward: Option<f32>,
}

/// One lifetime of one condition.
#[derive(Clone, Debug, PartialEq)]
pub struct LifetimeRun {
    /// Which condition ([`Condition::name`]).
    pub condition: &'static str,
    /// 0-based lifetime index.
    pub lifetime: u32,
    /// Its lights.
    pub layout: LightLayout,
    /// One record per trial, in order.
    pub trials: Vec<TrialRecord>,
    /// The trials asked to be recorded, in order.
    pub recorded: Vec<RecordedTrial>,
}

impl LifetimeRun {
    /// Mean reward over the lifetime.
    pub fn mean_reward(&self) -> f64 {
        mean_of(self.trials.iter().map(|t| f64::from(t.reward)))
    }
    /// Mean reward over trials `[from, to)`.
    pub fn mean_reward_in(&self, from: usize, to: usize) -> f64 {
        mean_of(self.trials[from..to].iter().map(|t| f64::from(t.reward)))
    }
}

fn mean_of(values: impl ExactSizeIterator<Item = f64>) -> f64 {
    let n = values.len();
    if n == 0 {
        return f64::NAN;
    }
    values.sum::<f64>() / n as f64
}

/// How often a long run reports progress, in trials.
const PROGRESS_EVERY: u32 = 50;

/// Runs one lifetime of `condition`, recording the poses of the trials in `record`
/// (0-based indices). `progress` is told how many trials were completed since its
/// last call.
pub fn run_lifetime(
    spec: &ExperimentSpec,
    condition: &dyn Condition,
    lifetime: u32,
    record: &[u32],
    progress: &(dyn Fn(u64) + Sync),
) -> Result<LifetimeRun, SimError> {
    spec.validate()?;
    condition.run_lifetime(spec, lifetime, record, progress)
}

/// One lifetime of a controller built by `build`: what every [`Condition`] made of a
/// controller runs. The condition's controller seed seeds the lifetime's streams
/// ([`TrialRng`]): the controller's initial state is drawn from the start stream, trial
/// t from the stream of trial t.
pub fn run_controller_lifetime<C: Controller<PAPER_INPUTS, PAPER_OUTPUTS>>(
    spec: &ExperimentSpec,
    condition: &dyn Condition,
    build: fn(&Build, &mut DefaultRng) -> Result<C, ssrl_nostd::Error>,
    lifetime: u32,
    record: &[u32],
    progress: &(dyn Fn(u64) + Sync),
) -> Result<LifetimeRun, SimError> {
    run_built_lifetime(spec, condition, build, lifetime, record, progress).map(|(run, _)| run)
}

/// [`run_controller_lifetime`], also handing back the controller at the lifetime's end
/// (`sim-host diagnose` reads what its watching controller recorded).
pub fn run_built_lifetime<C: Controller<PAPER_INPUTS, PAPER_OUTPUTS>>(
    spec: &ExperimentSpec,
    condition: &dyn Condition,
    build: fn(&Build, &mut DefaultRng) -> Result<C, ssrl_nostd::Error>,
    lifetime: u32,
    record: &[u32],
    progress: &(dyn Fn(u64) + Sync),
) -> Result<(LifetimeRun, C), SimError> {
    let seeds = spec.seeds(lifetime).condition(condition.seed_stream());
    let layout = spec.layout(lifetime);
    let mut world = SimWorld::new(spec.world, layout, DefaultRng::seed_from_u64(seeds.world));
    let context = Build {
        config: spec.config,
        window: spec.window,
        start: spec.learner_start,
    };
    let mut start = DefaultRng::lifetime_start(seeds.controller);
    let mut controller = build(&context, &mut start).map_err(SimError::Controller)?;
    let (trials, recorded) = run_trials(
        &mut controller,
        &mut world,
        seeds.controller,
        spec,
        record,
        progress,
    )?;
    let run = LifetimeRun {
        condition: condition.name(),
        lifetime,
        layout,
        trials,
        recorded,
    };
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
    progress: &(dyn Fn(u64) + Sync),
) -> Result<(Vec<TrialRecord>, Vec<RecordedTrial>), SimError> {
    run_trials_until(controller, world, seed, spec, spec.trials, record, progress)
}

/// [`run_trials`] for trials `0..end` of the lifetime (`end` ≤ its trials).
pub(crate) fn run_trials_until<C: Controller<PAPER_INPUTS, PAPER_OUTPUTS>>(
    controller: &mut C,
    world: &mut SimWorld,
    seed: u64,
    spec: &ExperimentSpec,
    end: u32,
    record: &[u32],
    progress: &(dyn Fn(u64) + Sync),
) -> Result<(Vec<TrialRecord>, Vec<RecordedTrial>), SimError> {
    let mut trials = Vec::with_capacity(end as usize);
    let mut recorded = Vec::new();
    let mut unreported = 0;
    let mut task = spec.task;
    for trial in 0..end.min(spec.trials) {
        crate::interrupt::check()?;
        let recording = record.contains(&trial);
        world.set_recording(recording);
        let mut rng = DefaultRng::for_trial(seed, trial);
        let outcome: TrialOutcome<LightColour, f32> =
            run_trial(&mut task, &spec.limits, controller, world, &mut rng).map_err(
                |e| match e {
                    LoopError::Controller(e) => SimError::Controller(e),
                    other => SimError::Loop(other.to_string()),
                },
            )?;
        let record = TrialRecord {
            reward: outcome.reward,
            reached: outcome.reached,
            steps: outcome.steps,
        };
        if recording {
            recorded.push(RecordedTrial {
                trial,
                poses: world.trajectory().to_vec(),
                outcome: record,
                expected_reward: outcome.expected_reward,
            });
        }
        trials.push(record);
        unreported += 1;
        if unreported == PROGRESS_EVERY {
            progress(u64::from(unreported));
            unreported = 0;
        }
    }
    progress(u64::from(unreported));
    world.set_recording(false);
    Ok((trials, recorded))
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
    progress: &(dyn Fn(u64) + Sync),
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
            .map(|&(condition, lifetime)| condition.run_lifetime(spec, lifetime, &[], progress))
            .collect()
    })
}
