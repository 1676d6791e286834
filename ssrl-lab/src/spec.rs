//! What an experiment is: its sizes, seeds, world and learner parameters
//! ([`ExperimentSpec`]), how every seed derives from the master seed, and the records a
//! run gives ([`TrialRecord`], [`LifetimeRun`]). The runner is the `experiment`
//! module's; these types are below it, and below the `condition` trait, so that a
//! condition can name them.

use rand_core::{Rng, SeedableRng};
use rand_xoshiro::SplitMix64;
use serde::Serialize;
use ssrl_nostd::paper::PaperTask;
use ssrl_nostd::paper::vision::LightColour;
use ssrl_nostd::{Config, DefaultRng, TrialLimits};

use crate::controller::HOST_WINDOW_CAPACITY;
use crate::error::SimError;
use ssrl_arena::ObstacleWorldConfig;
use ssrl_arena::geometry::Pose;
use ssrl_arena::lifetime::LightLayout;
use ssrl_arena::world::WorldConfig;
use ssrl_nostd::obstacle::ObstacleTask;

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

/// What one condition's controller is built from: learner parameters and a reward
/// window. Each condition has its own (the conditions table's defaults, or the
/// experiment file's `[condition.<name>]`), so a condition gives the same lifetimes
/// whatever runs beside it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Parameters {
    /// The learner parameters (rates, discounts, σ bounds, μ's initial range).
    pub config: Config,
    /// The reward window (or baseline window), trials; at most [`HOST_WINDOW_CAPACITY`].
    pub window: usize,
}

impl Parameters {
    /// Checks both parts.
    pub fn validate(&self) -> Result<(), SimError> {
        self.config.validate().map_err(SimError::Controller)?;
        if !(1..=HOST_WINDOW_CAPACITY).contains(&self.window) {
            return Err(SimError::WindowLength {
                window: self.window,
                max: HOST_WINDOW_CAPACITY,
            });
        }
        Ok(())
    }
}

/// The most conditions an experiment sets parameters of by name
/// ([`ExperimentSpec::condition_parameters`]).
pub const MAX_SET_CONDITIONS: usize = 32;

/// The most lifetimes per condition an experiment takes.
pub const MAX_LIFETIMES: u32 = 10_000;
/// The most trials per lifetime an experiment takes.
pub const MAX_TRIALS: u32 = 1_000_000;

/// Which task an experiment's robot learns: the one choice that decides which world
/// a lifetime runs in, which network its controllers have and which outputs only that
/// task has (the lights' ideal non-learner, classes and trajectories).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TaskKind {
    /// The paper's: the best of three lights by camera, in [`ExperimentSpec::world`]
    /// with [`ExperimentSpec::task`] (19 binary inputs × 2 outputs).
    Lights,
    /// Obstacle avoidance by the eight IR proximity sensors (8 readings + bias × 2
    /// outputs), the robot's own reward: `ssrl_nostd::obstacle`.
    Obstacles(&'static ObstacleSetting),
}

impl TaskKind {
    /// The task's name in messages: "lights" or "obstacle".
    pub fn name(&self) -> &'static str {
        match self {
            TaskKind::Lights => "lights",
            TaskKind::Obstacles(_) => "obstacle",
        }
    }
}

/// The obstacle task's world and task (the experiment file's `[obstacles]` section).
/// Every lifetime of every condition meets the same layouts, the same change trial and
/// the same start poses (drawn from the lifetime's layout stream), so lifetime `i` of
/// two conditions is a fair pair, as the lights' shared layout makes it.
#[derive(Clone, Debug, PartialEq)]
pub struct ObstacleSetting {
    /// The body, the sensors, the layouts before and after the change, the change trial.
    pub world: ObstacleWorldConfig,
    /// The activations' wheel speeds and the trial's fitness.
    pub task: ObstacleTask,
}

/// What the experiment is: sizes, seed, world, task and learner parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExperimentSpec {
    /// Which task: the paper's lights (then `world` and `task` are its world and
    /// task) or the obstacles (its own setting; `world`, `task` and the timeout penalty
    /// are then unused).
    pub kind: TaskKind,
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
    /// Parameters set for conditions by name (the experiment file's
    /// `[condition.<name>]` tables, resolved); a condition not here runs at its
    /// defaults (where those come from is the condition trait's, above this module).
    pub condition_parameters: [Option<(&'static str, Parameters)>; MAX_SET_CONDITIONS],
    /// The experiment file this spec was resolved from, serialised (its keys are the
    /// file's): what `summary.json` records as `parameters.experiment`. `None` for a
    /// spec built in code. (Held as JSON because the file's type is above this module.)
    pub file: Option<&'static serde_json::Value>,
}

impl ExperimentSpec {
    /// The paper's experiment in the calibrated world, with master seed `seed`.
    pub fn paper(seed: u64) -> ExperimentSpec {
        ExperimentSpec {
            kind: TaskKind::Lights,
            lifetimes: 30,
            trials: 4000,
            master_seed: seed,
            world: WorldConfig::CALIBRATED,
            limits: TrialLimits::PAPER,
            task: PaperTask::PAPER,
            config: Config::PAPER,
            window: ssrl_nostd::paper::PAPER_WINDOW,
            learner_start: None,
            condition_parameters: [None; MAX_SET_CONDITIONS],
            file: None,
        }
    }

    /// The parameters set for the condition called `name`, if the experiment sets them.
    pub fn set_parameters(&self, name: &str) -> Option<Parameters> {
        self.condition_parameters
            .iter()
            .flatten()
            .find(|(n, _)| *n == name)
            .map(|&(_, p)| p)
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
        if let TaskKind::Obstacles(setting) = self.kind {
            setting.world.validate()?;
        }
        self.config.validate().map_err(SimError::Controller)?;
        if !(1..=HOST_WINDOW_CAPACITY).contains(&self.window) {
            return Err(SimError::WindowLength {
                window: self.window,
                max: HOST_WINDOW_CAPACITY,
            });
        }
        for (_, parameters) in self.condition_parameters.iter().flatten() {
            parameters.validate()?;
        }
        Ok(())
    }

    /// The trial at which every lifetime's environment changes: the lights' swap or
    /// the obstacles' new layout (`u32::MAX` or beyond the lifetime: never).
    pub fn change_trial(&self) -> u32 {
        match self.kind {
            TaskKind::Lights => self.world.rewards.swap.first_trial(self.trials),
            TaskKind::Obstacles(setting) => setting.world.change_at,
        }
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
    /// The light reached and its raw value, `None` on timeout (the obstacle task:
    /// always `None`).
    pub reached: Option<(LightColour, f32)>,
    /// The obstacle task: the body touched an obstacle, which ended the trial (the
    /// lights task: always `false`).
    pub collision: bool,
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
    /// Which condition (its `name`).
    pub condition: &'static str,
    /// 0-based lifetime index.
    pub lifetime: u32,
    /// Its arena: the lights' layout, or the obstacles' change.
    pub arena: LifetimeArena,
    /// One record per trial, in order.
    pub trials: Vec<TrialRecord>,
    /// The trials asked to be recorded, in order.
    pub recorded: Vec<RecordedTrial>,
}

/// What a lifetime's arena was, per task.
#[derive(Clone, Debug, PartialEq)]
pub enum LifetimeArena {
    /// The paper's task: the lifetime's lights (colours, values, their swap).
    Lights(LightLayout),
    /// The obstacle task: the layout changed at this trial (0-based; the lifetime's
    /// trials or more: it never did).
    Obstacles {
        /// The first trial in the second layout.
        change_at: u32,
    },
}

impl LifetimeArena {
    /// The lights, for the lights task.
    pub fn lights(&self) -> Option<&LightLayout> {
        match self {
            LifetimeArena::Lights(layout) => Some(layout),
            LifetimeArena::Obstacles { .. } => None,
        }
    }

    /// The trial at which the environment changed (the lights' swap, the obstacles'
    /// new layout); `u32::MAX` when it never does, as [`LightLayout::swap_trial`].
    pub fn change_trial(&self) -> u32 {
        match self {
            LifetimeArena::Lights(layout) => layout.swap_trial,
            LifetimeArena::Obstacles { change_at } => *change_at,
        }
    }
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
