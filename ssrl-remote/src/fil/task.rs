//! What a firmware-in-the-loop run keeps on the host for each task ([`FilTask`]): the
//! world the firmware's body lives in, the referee that checks its answers, what the
//! firmware must agree with to give the host-only run's trials, and how a trial
//! becomes a row of `trials.csv`. The camera task ([`Paper`]) runs in [`SimWorld`],
//! the obstacle task ([`Obstacle`]) in [`ObstacleWorld`].

use rand_core::SeedableRng;
use ssrl_arena::geometry::Pose;
use ssrl_arena::lifetime::LightLayout;
use ssrl_arena::{ObstacleWorld, SimWorld};
use ssrl_lab::error::SimError;
use ssrl_lab::experiment::{
    ConditionSeeds, ExperimentSpec, LifetimeArena, LifetimeSeeds, ObstacleSetting, TaskKind,
    TrialRecord,
};
use ssrl_link::ControllerKind;
use ssrl_link::LinkTask;
use ssrl_link::brain::digest;
use ssrl_link::obstacle::{OBSTACLE_WINDOW, Obstacle};
use ssrl_link::paper::Paper;
use ssrl_link::remote::{ObstacleReferee, Referee, World};
use ssrl_nostd::hal::{Actuator, Arena, ControlClock, Sensor};
use ssrl_nostd::obstacle::ObstacleTask;
use ssrl_nostd::paper::{PAPER_WINDOW, PaperTask};
use ssrl_nostd::{
    Config, DefaultRng, Learner, LearnerOptions, RandomControl, TrialOutcome, TrialRng,
};

use super::FilError;

/// A task a firmware-in-the-loop run can drive (sealed: the camera and obstacle tasks).
pub trait FilTask: LinkTask + sealed::Sealed {
    /// The host's world of one lifetime.
    type World: World<Self> + Clone;
    /// The host's referee of the robot's answers.
    type Referee: Referee<Self> + Clone;
    /// The firmware binary that serves this task (`firmware-example`'s).
    const BINARY: &'static str;
    /// The most trials the firmware's learner holds in its reward window.
    const WINDOW_CAPACITY: usize;

    /// The referee of `spec`'s task, or why the firmware cannot run it (a task of
    /// another kind, other wheel scales).
    fn referee(spec: &ExperimentSpec) -> Result<Self::Referee, FilError>;
    /// Lifetime `lifetime`'s world for a condition with seeds `seeds`.
    fn world(
        spec: &ExperimentSpec,
        lifetime: &LifetimeSeeds,
        seeds: &ConditionSeeds,
        lights: &LightLayout,
    ) -> Result<Self::World, FilError>;
    /// The row of `trials.csv` a trial's outcome is, as the host-only run writes it.
    fn record(outcome: &TrialOutcome<Self::Ending, Self::Worth>) -> TrialRecord;
    /// What `summary.json` records of the lifetime's arena.
    fn arena(spec: &ExperimentSpec, lights: LightLayout) -> Result<LifetimeArena, FilError>;
    /// Records the robot's poses in the trials to come (`on`), or not.
    fn set_recording(world: &mut Self::World, on: bool);
    /// The poses of the trial just driven, if the world records them.
    fn trajectory(world: &Self::World) -> Option<&[Pose]>;
    /// The digest of the controller the host-only run builds for a lifetime: what the
    /// firmware's `LifetimeAck::digest` must be.
    fn initial_digest(kind: ControllerKind, seed: u64, window: u32) -> Option<u64>;
}

mod sealed {
    pub trait Sealed {}
    impl Sealed for ssrl_link::paper::Paper {}
    impl Sealed for ssrl_link::obstacle::Obstacle {}
}

/// The digest of the learner or the random control of `I` inputs and `O` outputs, its
/// window of at most `W` trials, built from `seed` as the lab builds it.
fn digest_of<const I: usize, const O: usize, const W: usize>(
    kind: ControllerKind,
    seed: u64,
    window: u32,
) -> Option<u64> {
    let mut rng = DefaultRng::lifetime_start(seed);
    match kind {
        ControllerKind::Learner => {
            let options = LearnerOptions {
                window: Some(window as usize),
                ..Config::PAPER.into()
            };
            let c = Learner::<I, O, W>::new(options, &mut rng).ok()?;
            Some(digest(c.mu(), c.sigma()))
        }
        ControllerKind::RandomControl => {
            let c = RandomControl::<I, O>::new(Config::PAPER).ok()?;
            Some(digest(c.mu(), c.sigma()))
        }
    }
}

impl FilTask for Paper {
    type World = SimWorld;
    type Referee = PaperTask;
    const BINARY: &'static str = "fil";
    const WINDOW_CAPACITY: usize = PAPER_WINDOW;

    fn referee(spec: &ExperimentSpec) -> Result<PaperTask, FilError> {
        if spec.kind != TaskKind::Lights {
            return Err(FilError::NotTheFirmwares {
                what: "task (this experiment is the obstacle task's)",
            });
        }
        if spec.task != PaperTask::PAPER {
            return Err(FilError::NotTheFirmwares {
                what: "wheel scale (PaperTask::PAPER)",
            });
        }
        Ok(spec.task)
    }
    fn world(
        spec: &ExperimentSpec,
        _: &LifetimeSeeds,
        seeds: &ConditionSeeds,
        lights: &LightLayout,
    ) -> Result<SimWorld, FilError> {
        Ok(SimWorld::new(
            spec.world,
            *lights,
            DefaultRng::seed_from_u64(seeds.world),
        ))
    }
    fn record(outcome: &TrialOutcome<ssrl_nostd::paper::vision::LightColour, f32>) -> TrialRecord {
        TrialRecord {
            reward: outcome.reward,
            reached: outcome.reached,
            collision: false,
            steps: outcome.steps,
        }
    }
    fn arena(_: &ExperimentSpec, lights: LightLayout) -> Result<LifetimeArena, FilError> {
        Ok(LifetimeArena::Lights(lights))
    }
    fn set_recording(world: &mut SimWorld, on: bool) {
        world.set_recording(on);
    }
    fn trajectory(world: &SimWorld) -> Option<&[Pose]> {
        Some(world.trajectory())
    }
    fn initial_digest(kind: ControllerKind, seed: u64, window: u32) -> Option<u64> {
        digest_of::<{ ssrl_nostd::paper::vision::PAPER_INPUTS }, 2, PAPER_WINDOW>(
            kind, seed, window,
        )
    }
}

impl FilTask for Obstacle {
    type World = ObstacleWorld;
    type Referee = ObstacleReferee;
    const BINARY: &'static str = "fil-obstacle";
    const WINDOW_CAPACITY: usize = OBSTACLE_WINDOW;

    fn referee(spec: &ExperimentSpec) -> Result<ObstacleReferee, FilError> {
        let setting = obstacle_setting(spec)?;
        if setting.task != ObstacleTask::EPUCK {
            return Err(FilError::NotTheFirmwares {
                what: "wheel scale (ObstacleTask::EPUCK, 12.8 cm/s)",
            });
        }
        Ok(ObstacleReferee::new(setting.task))
    }
    fn world(
        spec: &ExperimentSpec,
        lifetime: &LifetimeSeeds,
        seeds: &ConditionSeeds,
        _: &LightLayout,
    ) -> Result<ObstacleWorld, FilError> {
        let setting = obstacle_setting(spec)?;
        // As the lab's obstacle runner: the condition's stream draws the noise, the
        // lifetime's layout stream the start poses, the same for every condition.
        ObstacleWorld::new(
            setting.world.clone(),
            DefaultRng::seed_from_u64(seeds.world),
            DefaultRng::seed_from_u64(lifetime.layout),
        )
        .map_err(|e| FilError::Sim(SimError::from(e)))
    }
    fn record(outcome: &TrialOutcome<ssrl_nostd::obstacle::Collision, ()>) -> TrialRecord {
        TrialRecord {
            reward: outcome.reward,
            reached: None,
            collision: outcome.reached.is_some(),
            steps: outcome.steps,
        }
    }
    fn arena(spec: &ExperimentSpec, _: LightLayout) -> Result<LifetimeArena, FilError> {
        Ok(LifetimeArena::Obstacles {
            change_at: obstacle_setting(spec)?.world.change_at,
        })
    }
    fn set_recording(_: &mut ObstacleWorld, _: bool) {}
    fn trajectory(_: &ObstacleWorld) -> Option<&[Pose]> {
        None
    }
    fn initial_digest(kind: ControllerKind, seed: u64, window: u32) -> Option<u64> {
        digest_of::<{ ssrl_nostd::obstacle::OBSTACLE_INPUTS }, 2, OBSTACLE_WINDOW>(
            kind, seed, window,
        )
    }
}

/// The obstacle setting of `spec`, or the refusal of a camera-task experiment.
fn obstacle_setting(spec: &ExperimentSpec) -> Result<&'static ObstacleSetting, FilError> {
    match spec.kind {
        TaskKind::Obstacles(setting) => Ok(setting),
        TaskKind::Lights => Err(FilError::NotTheFirmwares {
            what: "task (this experiment is the camera task's)",
        }),
    }
}

/// One lifetime's world, with the trial under way. A trial run again (its first
/// attempt given up or abandoned on purpose) starts from the world as it was when
/// that trial first began: the noise and the start pose the failed attempt drew are
/// drawn again, and the world's own count of trials begun (the light layout's swap,
/// the obstacles' change) is where it was, so the trial — and every trial after it —
/// is the host-only run's, bit for bit.
pub(crate) struct TrialWorld<W> {
    pub(crate) world: W,
    pub(crate) trial: u32,
    /// The world just before trial `.0` first began.
    start: Option<(u32, W)>,
}

impl<W: Clone> TrialWorld<W> {
    pub(crate) fn new(world: W) -> TrialWorld<W> {
        TrialWorld {
            world,
            trial: 0,
            start: None,
        }
    }
}

impl<W: Sensor> Sensor for TrialWorld<W> {
    type Observation = W::Observation;
    type Error = W::Error;
    fn sense(&mut self) -> Result<W::Observation, W::Error> {
        self.world.sense()
    }
}

impl<W: Actuator> Actuator for TrialWorld<W> {
    type Command = W::Command;
    type Error = W::Error;
    fn actuate(&mut self, command: W::Command) -> Result<(), W::Error> {
        self.world.actuate(command)
    }
    fn stop(&mut self) -> Result<(), W::Error> {
        self.world.stop()
    }
}

impl<W: ControlClock> ControlClock for TrialWorld<W> {
    type Error = W::Error;
    fn wait_for_tick(&mut self) -> Result<(), W::Error> {
        self.world.wait_for_tick()
    }
}

impl<W: Arena + Clone> Arena for TrialWorld<W> {
    type Event = W::Event;
    type Value = W::Value;
    type Error = W::Error;
    fn begin_trial(&mut self) -> Result<(), W::Error> {
        match &self.start {
            Some((trial, world)) if *trial == self.trial => self.world = world.clone(),
            _ => self.start = Some((self.trial, self.world.clone())),
        }
        self.world.begin_trial()
    }
    fn raw_value(&mut self, event: W::Event) -> Result<W::Value, W::Error> {
        self.world.raw_value(event)
    }
}
