//! The paper's experiment (§III): lifetimes of trials for two conditions, the SSRL
//! learner and the random control, with every seed derived from one master seed.
//!
//! Lifetime `i` of both conditions shares one light layout (drawn from the lifetime's
//! layout stream), so the learner's lifetime `i` and the random control's lifetime `i`
//! are a fair pair. Each condition's controller and world (motor noise) have their
//! own generators, seeded from the lifetime's seed. A lifetime depends on nothing but
//! its seeds, so the results are the same for any number of threads.

use rayon::prelude::*;
use serde::Serialize;
use ssrl_nostd::vision::{LightColour, PAPER_INPUTS, PAPER_OUTPUTS};
use ssrl_nostd::{
    Config, Controller, DefaultRng, LoopError, PaperLearner, PaperRandomControl, TrialLimits,
    run_trial,
};

use rand_core::SeedableRng;

use crate::SimError;
use crate::geometry::Pose;
use crate::lifetime::LightLayout;
use crate::world::{SimWorld, WorldConfig};

/// The two conditions of the paper.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, PartialOrd, Ord)]
#[serde(rename_all = "lowercase")]
pub enum Condition {
    /// The SSRL learner with the paper's settings.
    Learner,
    /// μ and σ redrawn every trial, no learning.
    Random,
}

impl Condition {
    /// Both, in output order.
    pub const ALL: [Condition; 2] = [Condition::Learner, Condition::Random];

    /// The name used in files and tables.
    pub fn name(self) -> &'static str {
        match self {
            Condition::Learner => "learner",
            Condition::Random => "random",
        }
    }
}

impl std::fmt::Display for Condition {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

const GOLDEN_GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

/// SplitMix64's output function: a bijective mix of a 64-bit state.
fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The `index`-th output of a SplitMix64 stream started at `seed`: how a lifetime's
/// seed comes from the master seed, and each generator's seed from the lifetime's.
pub fn derive_seed(seed: u64, index: u64) -> u64 {
    mix64(seed.wrapping_add(GOLDEN_GAMMA.wrapping_mul(index.wrapping_add(1))))
}

/// Every seed of one lifetime.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct LifetimeSeeds {
    /// `derive_seed(master, lifetime)`.
    pub lifetime: u64,
    /// The light layout, shared by both conditions.
    pub layout: u64,
    /// The learner's controller generator (μ init, weight samples).
    pub learner_controller: u64,
    /// The learner's world generator (motor noise).
    pub learner_world: u64,
    /// The random control's controller generator (per-trial μ, σ, weight samples).
    pub random_controller: u64,
    /// The random control's world generator (motor noise).
    pub random_world: u64,
}

impl LifetimeSeeds {
    /// Derives lifetime `lifetime`'s seeds from the master seed.
    pub fn derive(master_seed: u64, lifetime: u32) -> LifetimeSeeds {
        let seed = derive_seed(master_seed, u64::from(lifetime));
        LifetimeSeeds {
            lifetime: seed,
            layout: derive_seed(seed, 0),
            learner_controller: derive_seed(seed, 1),
            learner_world: derive_seed(seed, 2),
            random_controller: derive_seed(seed, 3),
            random_world: derive_seed(seed, 4),
        }
    }

    /// The (controller, world) seeds of `condition`.
    pub fn for_condition(&self, condition: Condition) -> (u64, u64) {
        match condition {
            Condition::Learner => (self.learner_controller, self.learner_world),
            Condition::Random => (self.random_controller, self.random_world),
        }
    }
}

/// What the experiment is: sizes, seed, world and learner parameters.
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
    /// The learner's and the random control's parameters (paper values).
    pub config: Config,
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
            config: Config::PAPER,
        }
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
        self.limits.validate().map_err(SimError::Controller)?;
        self.config.validate().map_err(SimError::Controller)?;
        Ok(())
    }

    /// The seeds of lifetime `lifetime`.
    pub fn seeds(&self, lifetime: u32) -> LifetimeSeeds {
        LifetimeSeeds::derive(self.master_seed, lifetime)
    }

    /// The light layout of lifetime `lifetime` (the same for both conditions).
    pub fn layout(&self, lifetime: u32) -> LightLayout {
        let mut rng = DefaultRng::seed_from_u64(self.seeds(lifetime).layout);
        LightLayout::random(&mut rng, self.trials)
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
    /// Which condition.
    pub condition: Condition,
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
    condition: Condition,
    lifetime: u32,
    record: &[u32],
    progress: &(dyn Fn(u64) + Sync),
) -> Result<LifetimeRun, SimError> {
    spec.validate()?;
    let seeds = spec.seeds(lifetime);
    let layout = spec.layout(lifetime);
    let (controller_seed, world_seed) = seeds.for_condition(condition);
    let mut rng = DefaultRng::seed_from_u64(controller_seed);
    let mut world = SimWorld::new(spec.world, layout, DefaultRng::seed_from_u64(world_seed));
    let (trials, recorded) = match condition {
        Condition::Learner => {
            let mut learner =
                PaperLearner::new(spec.config, &mut rng).map_err(SimError::Controller)?;
            run_trials(&mut learner, &mut world, &mut rng, spec, record, progress)?
        }
        Condition::Random => {
            let mut control = PaperRandomControl::new(spec.config).map_err(SimError::Controller)?;
            run_trials(&mut control, &mut world, &mut rng, spec, record, progress)?
        }
    };
    Ok(LifetimeRun {
        condition,
        lifetime,
        layout,
        trials,
        recorded,
    })
}

/// The lifetime loop, the same for any controller.
fn run_trials<C: Controller<PAPER_INPUTS, PAPER_OUTPUTS>>(
    controller: &mut C,
    world: &mut SimWorld,
    rng: &mut DefaultRng,
    spec: &ExperimentSpec,
    record: &[u32],
    progress: &(dyn Fn(u64) + Sync),
) -> Result<(Vec<TrialRecord>, Vec<RecordedTrial>), SimError> {
    let mut trials = Vec::with_capacity(spec.trials as usize);
    let mut recorded = Vec::new();
    let mut unreported = 0;
    for trial in 0..spec.trials {
        let recording = record.contains(&trial);
        world.set_recording(recording);
        let outcome =
            run_trial(controller, world, rng, &spec.limits, &mut ()).map_err(|e| match e {
                LoopError::Controller(e) => SimError::Controller(e),
                LoopError::Camera(never) | LoopError::Wheels(never) | LoopError::Arena(never) => {
                    match never {}
                }
            })?;
        let record = TrialRecord {
            reward: outcome.report.reward,
            reached: outcome.reached,
            steps: outcome.report.steps,
        };
        if recording {
            recorded.push(RecordedTrial {
                trial,
                poses: world.trajectory().to_vec(),
                outcome: record,
                expected_reward: outcome.report.expected_reward,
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

/// Runs `lifetimes` lifetimes of every condition in `conditions` on `jobs` threads.
/// The result is ordered by condition (as given), then lifetime, whatever `jobs` is.
pub fn run_conditions(
    spec: &ExperimentSpec,
    conditions: &[Condition],
    jobs: usize,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<Vec<LifetimeRun>, SimError> {
    spec.validate()?;
    if jobs == 0 {
        return Err(SimError::ZeroJobs);
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| SimError::ThreadPool(e.to_string()))?;
    let work: Vec<(Condition, u32)> = conditions
        .iter()
        .flat_map(|&c| (0..spec.lifetimes).map(move |l| (c, l)))
        .collect();
    pool.install(|| {
        work.par_iter()
            .map(|&(condition, lifetime)| run_lifetime(spec, condition, lifetime, &[], progress))
            .collect()
    })
}
