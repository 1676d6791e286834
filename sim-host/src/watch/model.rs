//! What the live view shows, kept apart from the terminal so that it can be tested:
//! per condition, the lifetimes finished and their running mean reward and reward
//! curve; the latest recorded trial with its arena and lights; the run's state.

use ssrl_arena::geometry::{ArenaGeometry, Point};
use ssrl_lab::experiment::{ExperimentSpec, LifetimeRun};
use ssrl_lab::observe::WatchedTrial;
use ssrl_lab::reproduce::Phase;
use ssrl_nostd::paper::vision::LightColour;

/// The most points of a condition's reward curve: a lifetime's trials are averaged in
/// blocks of `trials / CURVE_POINTS` (rounded up), so a chart a terminal wide shows
/// the curve's shape rather than its noise.
pub(crate) const CURVE_POINTS: u32 = 50;

/// Where the run is.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum RunState {
    /// Lifetimes are running.
    Running,
    /// The output phase.
    Writing(Phase),
    /// `q` or Ctrl-C was pressed: the run stops at its next check.
    Stopping,
    /// The run ended and wrote its results; the view waits for `q`.
    Finished,
}

/// One condition's lifetimes so far.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct ConditionProgress {
    /// Its name.
    pub name: &'static str,
    /// Lifetimes finished.
    pub finished: u32,
    /// Lifetimes the run has of it.
    pub lifetimes: u32,
    /// The sum of every finished trial's reward, and their count: the running mean.
    reward_sum: f64,
    trials: u64,
    /// Per block of trials, the sum over finished lifetimes of the block's mean reward.
    block_sums: Vec<f64>,
}

impl ConditionProgress {
    /// The mean reward over the finished lifetimes' trials (`None` before the first).
    pub(crate) fn mean(&self) -> Option<f64> {
        (self.trials > 0).then(|| self.reward_sum / self.trials as f64)
    }
}

/// The latest trial whose poses were recorded, ready to draw (cm, the world frame).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Trajectory {
    /// Its condition.
    pub condition: &'static str,
    /// Its lifetime.
    pub lifetime: u32,
    /// The trial.
    pub trial: u32,
    /// The robot's positions, start first.
    pub path: Vec<(f64, f64)>,
    /// The lights.
    pub lights: Vec<LightSegment>,
    /// The trial's reward.
    pub reward: f32,
    /// Whether it reached a light.
    pub reached: bool,
}

/// A light's segment, 1 cm inside its wall (so that the wall does not draw over it).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct LightSegment {
    /// One end (cm).
    pub from: (f64, f64),
    /// The other end (cm).
    pub to: (f64, f64),
    /// Its colour.
    pub colour: LightColour,
}

/// Everything the view draws.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Model {
    /// What runs (the subcommand and its experiment, or a sweep's cell).
    pub title: String,
    /// The conditions, in the experiment's order.
    pub conditions: Vec<ConditionProgress>,
    /// Trials done, of all conditions.
    pub trials_done: u64,
    /// Trials the run has.
    pub trials_total: u64,
    /// Trials per lifetime.
    pub trials_per_lifetime: u32,
    /// Trials per point of the reward curve.
    pub block: u32,
    /// The arena (for the trajectory's canvas).
    pub arena: ArenaGeometry,
    /// The latest recorded trial.
    pub trajectory: Option<Trajectory>,
    /// Where the run is.
    pub state: RunState,
    /// A line for the user (a sweep's cell, the output folder, …).
    pub note: String,
}

impl Model {
    /// An empty view of a run of `spec` with these conditions.
    pub(crate) fn new(title: String, spec: &ExperimentSpec, conditions: &[&'static str]) -> Model {
        let block = spec.trials.div_ceil(CURVE_POINTS).max(1);
        let blocks = spec.trials.div_ceil(block) as usize;
        Model {
            title,
            conditions: conditions
                .iter()
                .map(|&name| ConditionProgress {
                    name,
                    finished: 0,
                    lifetimes: spec.lifetimes,
                    reward_sum: 0.0,
                    trials: 0,
                    block_sums: vec![0.0; blocks],
                })
                .collect(),
            trials_done: 0,
            trials_total: u64::from(spec.lifetimes)
                * u64::from(spec.trials)
                * conditions.len() as u64,
            trials_per_lifetime: spec.trials,
            block,
            arena: spec.world.arena,
            trajectory: None,
            state: RunState::Running,
            note: String::new(),
        }
    }

    /// A lifetime finished: its rewards join its condition's mean and curve.
    pub(crate) fn lifetime_done(&mut self, run: &LifetimeRun) {
        let block = self.block as usize;
        let Some(c) = self.conditions.iter_mut().find(|c| c.name == run.condition) else {
            return;
        };
        c.finished += 1;
        for (sum, chunk) in c.block_sums.iter_mut().zip(run.trials.chunks(block)) {
            let total: f64 = chunk.iter().map(|t| f64::from(t.reward)).sum();
            *sum += total / chunk.len() as f64;
        }
        c.reward_sum += run.trials.iter().map(|t| f64::from(t.reward)).sum::<f64>();
        c.trials += run.trials.len() as u64;
    }

    /// The reward curve of condition `index` so far: per block, the mean over the
    /// finished lifetimes, at the block's middle (in trials from the lifetime's start).
    pub(crate) fn curve(&self, index: usize) -> Vec<(f64, f64)> {
        let Some(c) = self.conditions.get(index) else {
            return Vec::new();
        };
        if c.finished == 0 {
            return Vec::new();
        }
        let block = f64::from(self.block);
        let last = f64::from(self.trials_per_lifetime);
        c.block_sums
            .iter()
            .enumerate()
            .map(|(i, sum)| {
                let start = i as f64 * block;
                (
                    start + 0.5 * block.min(last - start),
                    sum / f64::from(c.finished),
                )
            })
            .collect()
    }

    /// A recorded trial: the trajectory the view shows from now on.
    pub(crate) fn trial_poses(&mut self, trial: &WatchedTrial<'_>) {
        let arena = &self.arena;
        let lights = trial
            .layout
            .colours
            .as_slice()
            .iter()
            .enumerate()
            .map(|(position, &colour)| {
                let (left, right) = arena.light_span(position);
                let on_wall = |x: f32| {
                    let p = arena
                        .light_wall
                        .to_world_frame(Point::new(x, arena.side - 1.0), arena.side);
                    (f64::from(p.x), f64::from(p.y))
                };
                LightSegment {
                    from: on_wall(left),
                    to: on_wall(right),
                    colour,
                }
            })
            .collect();
        self.trajectory = Some(Trajectory {
            condition: trial.condition,
            lifetime: trial.lifetime,
            trial: trial.trial,
            path: trial
                .poses
                .iter()
                .map(|p| (f64::from(p.position.x), f64::from(p.position.y)))
                .collect(),
            lights,
            reward: trial.outcome.reward,
            reached: trial.outcome.reached.is_some(),
        });
    }
}
