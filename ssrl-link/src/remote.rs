//! The host's side of *firmware in the loop* (feature `std`): a world — the robot's
//! body and arena, behind the same four HAL traits the robot's control loop runs on
//! — driven through a remote [`Brain`](crate::brain::Brain)'s answers, one trial at
//! a time, every answer checked, for any task with a [`Referee`]: the camera task's
//! is `PaperTask` itself, the obstacle task's [`ObstacleReferee`].
//!
//! [`drive_trial`] calls the world's seams in exactly the order
//! [`run_trial`](ssrl_nostd::run_trial) does (`begin_trial`; then per step `sense`,
//! and `actuate` + `wait_for_tick` or `raw_value`; `stop`), so a world driven here
//! evolves exactly as it would under the host-only loop *if* the robot computes the
//! same commands: the world's own randomness (motor noise) is drawn in the same
//! order. That is what makes a firmware-in-the-loop run comparable bit for bit with
//! a host-only one.
//!
//! The host trusts nothing the robot says that it can check. Its referee reads every
//! observation itself, so a robot that reports an end the observation does not show
//! (a light not in view, a collision without contact), drives on past one, or runs
//! out of steps early is a [`Disagreement`]; speeds must be finite; and the robot's
//! reward must be the referee's: bit for bit where the host can compute it exactly
//! (the camera task's reward depends only on the trial's end), within a stated bound
//! where it cannot (the obstacle task's fitness is summed over the robot's wheel
//! activations, which the host sees only scaled to speeds). The reward recorded is
//! always the robot's: what its learner learned from.
//!
//! [`drive_trial_recovering`] adds the recovery: when a request is given up
//! ([`HostError::Timeout`]) or refused, the host asks the robot's [`Status`], has the
//! trial abandoned if it is still under way (the robot then leaves its learner
//! untouched), and runs the trial again, at most [`Recovery::max_attempts`] times. A
//! trial whose update happened but whose acknowledgement was lost is recognised from
//! the status, whose [`last_end`](Status::last_end) is that acknowledgement, and
//! counted once. A status or abandon request given up in turn does not end the
//! recovery: it counts as the attempt's, and the next attempt's own requests find
//! the robot where it is.

use std::format;
use std::io::{Read, Write};
use std::string::String;

use ssrl_nostd::hal::{Actuator, Arena, ControlClock, Sensor};
use ssrl_nostd::obstacle::{Collision, ObstacleTask, PROXIMITY_SENSORS, Proximity};
use ssrl_nostd::paper::PaperTask;
use ssrl_nostd::paper::vision::{CameraLine, LightColour};
use ssrl_nostd::{Task, TrialEnd, TrialLimits, TrialOutcome};

use crate::host::{Clock, Host, HostError};
use crate::message::{
    ControllerKind, LinkTask, Refusal, Status, StepAction, TrialEndAck, TrialResult, Update,
    WheelSpeeds,
};
use crate::obstacle::Obstacle;
use crate::paper::Paper;

/// A world the host can drive for task `K`: `K`'s observations in, its commands out,
/// its events. Anything implementing the four HAL traits so is one.
pub trait World<K: LinkTask>:
    Sensor<Observation = K::Sensed>
    + Actuator<Command = K::Actuated>
    + ControlClock
    + Arena<Event = K::Ending, Value = K::Worth>
{
}

impl<K: LinkTask, W> World<K> for W where
    W: Sensor<Observation = K::Sensed>
        + Actuator<Command = K::Actuated>
        + ControlClock
        + Arena<Event = K::Ending, Value = K::Worth>
{
}

/// The host's copy of task `K`, which checks what the robot answers: it reads each
/// observation itself, follows the commands driven, and computes the trial's reward.
pub trait Referee<K: LinkTask> {
    /// A trial begins: resets what the referee keeps of one.
    fn begin_trial(&mut self);
    /// The event this observation ends the trial with, as the host reads it; or why
    /// the world's reading cannot be an input (the world is broken: a robot would
    /// refuse it).
    fn expected_end(&mut self, sensed: &K::Sensed) -> Result<Option<K::Ending>, String>;
    /// Whether the robot's command can be driven (finite).
    fn drivable(&self, command: &K::Command) -> bool;
    /// The robot drove `command` this step.
    fn drove(&mut self, command: &K::Actuated);
    /// The host's reward for the finished trial.
    fn reward(&mut self, end: &TrialEnd<K::Ending, K::Worth>) -> f32;
    /// Whether the robot's reward `robot` is the host's `host`.
    fn agrees(&self, robot: f32, host: f32) -> bool;
}

/// The camera task's referee is its core task: the reward depends on the trial's end
/// only (the light reached, its value, the steps), so the host's is the robot's bit
/// for bit.
impl Referee<Paper> for PaperTask {
    fn begin_trial(&mut self) {
        Task::begin_trial(self);
    }
    fn expected_end(&mut self, line: &CameraLine) -> Result<Option<LightColour>, String> {
        let inputs = self.encode(line).map_err(|e| format!("{e:?}"))?;
        Ok(self.terminal(line, &inputs))
    }
    fn drivable(&self, command: &WheelSpeeds) -> bool {
        command.is_finite()
    }
    fn drove(&mut self, _: &ssrl_nostd::drive::WheelSpeeds) {}
    fn reward(&mut self, end: &TrialEnd<LightColour, f32>) -> f32 {
        Task::reward(self, end)
    }
    fn agrees(&self, robot: f32, host: f32) -> bool {
        robot.to_bits() == host.to_bits()
    }
}

/// How far the robot's obstacle-task reward may be from the host's: the robot sums
/// the fitness Φ = V · (1 − √Δv) · (1 − i) of its activations a, the host of its
/// speeds' a·s/s (s the wheel scale), which may differ from a by an ulp (2⁻²³ near
/// 1). Through the square root of a wheel difference near 0 such an ulp becomes up to
/// √(2⁻²³) ≈ 3.5·10⁻⁴ of a step's Φ, so of the mean over the trial; the bound is
/// about three times that. A wrong reward (another fitness, another t_m, another
/// step count) is off by far more.
pub const OBSTACLE_REWARD_TOLERANCE: f32 = 1e-3;

/// The obstacle task's referee: reads contact from the host's own sensing, and sums
/// the fitness of the speeds the robot drove (see [`OBSTACLE_REWARD_TOLERANCE`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObstacleReferee {
    task: ObstacleTask,
    fitness: f32,
    nearest: f32,
}

impl ObstacleReferee {
    /// The referee of `task` (its wheel scale turns speeds back into activations).
    pub fn new(task: ObstacleTask) -> ObstacleReferee {
        ObstacleReferee {
            task,
            fitness: 0.0,
            nearest: 0.0,
        }
    }
}

impl Referee<Obstacle> for ObstacleReferee {
    fn begin_trial(&mut self) {
        self.fitness = 0.0;
        self.nearest = 0.0;
    }
    fn expected_end(&mut self, sensed: &Proximity) -> Result<Option<Collision>, String> {
        self.nearest = sensed.nearest().map_err(|e| match e {
            ssrl_nostd::Error::InputOutOfRange { index } => format!(
                "proximity reading {index} of {PROXIMITY_SENSORS} is {}, not in [0, 1]",
                sensed.readings[index]
            ),
            other => format!("{other:?}"),
        })?;
        Ok(sensed.contact.then_some(Collision))
    }
    fn drivable(&self, command: &WheelSpeeds) -> bool {
        command.is_finite()
    }
    fn drove(&mut self, speeds: &ssrl_nostd::drive::WheelSpeeds) {
        let scale = self.task.wheel_scale();
        self.fitness +=
            ssrl_nostd::obstacle::fitness(speeds.left / scale, speeds.right / scale, self.nearest);
    }
    fn reward(&mut self, end: &TrialEnd<Collision, ()>) -> f32 {
        ssrl_nostd::obstacle::trial_reward(self.fitness, end)
    }
    fn agrees(&self, robot: f32, host: f32) -> bool {
        (0.0..=1.0).contains(&robot) && (robot - host).abs() <= OBSTACLE_REWARD_TOLERANCE
    }
}

/// What the robot said that cannot be right; the session should end (a robot bug, or
/// a corrupted frame that passed the CRC, about 2⁻³² of corrupted frames).
#[derive(Clone, Debug, PartialEq)]
pub enum Disagreement {
    /// An answer that does not fit the observation or the step.
    Step {
        /// The trial.
        trial: u32,
        /// The step.
        step: u32,
        /// What the robot answered (formatted).
        action: String,
        /// The end the host's own reading of the observation shows, if any
        /// (formatted).
        expected: Option<String>,
    },
    /// The robot's reward differs from the host's.
    Reward {
        /// The trial.
        trial: u32,
        /// The robot's reward.
        robot: f32,
        /// The host's.
        host: f32,
    },
    /// The robot's controller refused the trial's reward.
    UpdateRefused {
        /// The trial.
        trial: u32,
        /// Why.
        code: Refusal,
    },
    /// The robot is at another trial than the host (its completed trials).
    TrialCount {
        /// The trial the host is at.
        host: u32,
        /// Trials the robot has completed.
        robot: u32,
    },
    /// An abandoned trial changed what the robot had learned (its status before and
    /// after the abandon differ in more than the abandoned count).
    AbandonLearned {
        /// The trial.
        trial: u32,
    },
}

impl core::fmt::Display for Disagreement {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Disagreement::Step {
                trial,
                step,
                action,
                expected,
            } => write!(
                f,
                "trial {trial} step {step}: the robot answered {action}, but the host's reading of the observation shows {}",
                match expected {
                    Some(end) => format!("the trial ended by {end}"),
                    None => "no end".into(),
                }
            ),
            Disagreement::Reward { trial, robot, host } => write!(
                f,
                "trial {trial}: the robot's reward {robot} ({:#010x}) is not the host's {host} ({:#010x})",
                robot.to_bits(),
                host.to_bits()
            ),
            Disagreement::UpdateRefused { trial, code } => {
                write!(
                    f,
                    "trial {trial}: the robot's controller refused its reward: {code}"
                )
            }
            Disagreement::TrialCount { host, robot } => write!(
                f,
                "the host is at trial {host}, but the robot has completed {robot} trials"
            ),
            Disagreement::AbandonLearned { trial } => write!(
                f,
                "trial {trial}: abandoning it changed the robot's learned state"
            ),
        }
    }
}

/// Why the host could not drive a trial.
#[derive(Debug)]
pub enum RemoteError {
    /// The link failed and could not be recovered (the robot stopped answering, the
    /// transport closed, a reply of the wrong kind).
    Host(HostError),
    /// The world failed (its error, formatted).
    World(String),
    /// The robot said something that cannot be right.
    Robot(Disagreement),
    /// A trial failed this many times in a row.
    Attempts {
        /// The trial.
        trial: u32,
        /// Attempts made.
        attempts: u32,
        /// The last failure.
        last: HostError,
    },
}

impl core::fmt::Display for RemoteError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            RemoteError::Host(e) => e.fmt(f),
            RemoteError::World(e) => write!(f, "the world failed: {e}"),
            RemoteError::Robot(d) => d.fmt(f),
            RemoteError::Attempts {
                trial,
                attempts,
                last,
            } => write!(
                f,
                "trial {trial} could not be completed in {attempts} attempts (last: {last})"
            ),
        }
    }
}

impl std::error::Error for RemoteError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            RemoteError::Host(e) | RemoteError::Attempts { last: e, .. } => Some(e),
            _ => None,
        }
    }
}

impl From<HostError> for RemoteError {
    fn from(e: HostError) -> Self {
        RemoteError::Host(e)
    }
}

fn world<E: core::fmt::Debug>(e: E) -> RemoteError {
    RemoteError::World(format!("{e:?}"))
}

/// How a driven trial ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Driven<K: LinkTask> {
    /// Completed and learned from: the outcome, its reward the robot's (checked
    /// against the host's), `expected_reward` as the robot said (`None` from the
    /// random control).
    Completed(TrialOutcome<K::Ending, K::Worth>),
    /// Abandoned on purpose (`abandon_at`).
    Abandoned,
}

/// Drives one trial: begins it in the world and on the robot, sends every
/// observation, applies every command, ends it with the arena's verdict and checks
/// the robot's acknowledgement against `referee`. With `abandon_at: Some(step)`, the
/// trial is abandoned at that step instead of sending its observation (a test of the
/// robot's guarantee that an abandoned trial is not learned from).
pub fn drive_trial<K: LinkTask, T: Read + Write, C: Clock, W: World<K>, R: Referee<K>>(
    host: &mut Host<K, T, C>,
    world: &mut W,
    trial: u32,
    limits: &TrialLimits,
    referee: &mut R,
    abandon_at: Option<u32>,
) -> Result<Driven<K>, RemoteError> {
    drive(host, world, trial, limits, referee, abandon_at).map_err(|failed| failed.error)
}

/// A trial's end as the host sent it: t_c, the result, and the host's reward of it.
type Ending<K> = (u32, TrialResult<K>, f32);

/// A failed [`drive`], with the trial's ending if the host had sent it.
struct Failed<K: LinkTask> {
    error: RemoteError,
    ending: Option<Ending<K>>,
}

impl<K: LinkTask> From<RemoteError> for Failed<K> {
    fn from(error: RemoteError) -> Self {
        Failed {
            error,
            ending: None,
        }
    }
}

fn drive<K: LinkTask, T: Read + Write, C: Clock, W: World<K>, R: Referee<K>>(
    host: &mut Host<K, T, C>,
    world: &mut W,
    trial: u32,
    limits: &TrialLimits,
    referee: &mut R,
    abandon_at: Option<u32>,
) -> Result<Driven<K>, Failed<K>> {
    Arena::begin_trial(world).map_err(self::world)?;
    referee.begin_trial();
    let ended = drive_steps(host, world, trial, limits, referee, abandon_at);
    // Stop on every path, as the control loop does.
    let stopped = world.stop().map_err(self::world);
    let ended = ended?;
    stopped?;
    let Some((steps, result)) = ended else {
        return Ok(Driven::Abandoned);
    };
    let host_reward = referee.reward(&result.end(steps, limits.max_steps()));
    let ending = (steps, result, host_reward);
    let ack = host.end_trial(trial, steps, result).map_err(|e| Failed {
        error: e.into(),
        ending: Some(ending),
    })?;
    Ok(Driven::Completed(checked(
        referee, trial, &ending, &ack, limits,
    )?))
}

/// The outcome of trial `trial`, ended as `ending` said, if the robot's
/// acknowledgement `ack` of it is right: applied, its reward the referee's.
fn checked<K: LinkTask, R: Referee<K>>(
    referee: &R,
    trial: u32,
    &(steps, result, host_reward): &Ending<K>,
    ack: &TrialEndAck,
    limits: &TrialLimits,
) -> Result<TrialOutcome<K::Ending, K::Worth>, RemoteError> {
    if let Update::Refused(code) = ack.update {
        return Err(RemoteError::Robot(Disagreement::UpdateRefused {
            trial,
            code,
        }));
    }
    if !referee.agrees(ack.reward, host_reward) {
        return Err(RemoteError::Robot(Disagreement::Reward {
            trial,
            robot: ack.reward,
            host: host_reward,
        }));
    }
    Ok(TrialOutcome {
        reached: result.end(steps, limits.max_steps()).reached,
        reward: ack.reward,
        steps,
        expected_reward: ack.expected_reward,
    })
}

/// The steps of a trial up to its end: t_c and the result, or `None` when abandoned.
fn drive_steps<K: LinkTask, T: Read + Write, C: Clock, W: World<K>, R: Referee<K>>(
    host: &mut Host<K, T, C>,
    world: &mut W,
    trial: u32,
    limits: &TrialLimits,
    referee: &mut R,
    abandon_at: Option<u32>,
) -> Result<Option<(u32, TrialResult<K>)>, RemoteError> {
    host.begin_trial(trial)?;
    let mut step = 0u32;
    loop {
        if abandon_at == Some(step) {
            host.abandon_trial(trial)?;
            return Ok(None);
        }
        let sensed = world.sense().map_err(self::world)?;
        let expected = referee.expected_end(&sensed).map_err(RemoteError::World)?;
        let action = host.step(step, K::observation(&sensed))?;
        match (action, expected) {
            (StepAction::Ended(event), Some(seen)) if K::ending(event) == seen => {
                let value = world.raw_value(seen).map_err(self::world)?;
                return Ok(Some((
                    step,
                    TrialResult::Ended {
                        event,
                        value: K::value(value),
                    },
                )));
            }
            (StepAction::OutOfSteps, None) if step == limits.max_steps() => {
                return Ok(Some((step, TrialResult::TimedOut)));
            }
            (StepAction::Drive(command), None)
                if step < limits.max_steps() && referee.drivable(&command) =>
            {
                let actuated = K::actuated(&command);
                referee.drove(&actuated);
                world.actuate(actuated).map_err(self::world)?;
                world.wait_for_tick().map_err(self::world)?;
                step += 1;
            }
            (action, expected) => {
                return Err(RemoteError::Robot(Disagreement::Step {
                    trial,
                    step,
                    action: format!("{action:?}"),
                    expected: expected.map(|end| format!("{:?}", K::event(end))),
                }));
            }
        }
    }
}

/// How hard the host tries to complete a trial.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Recovery {
    /// Attempts per trial, the first included (≥ 1).
    pub max_attempts: u32,
}

impl Default for Recovery {
    /// 20 attempts: on a line that loses one request in a thousand entirely, a
    /// 300-step trial fails about one attempt in four; twenty in a row do not happen.
    fn default() -> Self {
        Recovery { max_attempts: 20 }
    }
}

/// A trial abandoned on purpose, with the robot's status around it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ForcedAbandon {
    /// The trial.
    pub trial: u32,
    /// The step it was abandoned at.
    pub step: u32,
    /// The robot's status before the trial began.
    pub before: Status,
    /// Its status after the abandon.
    pub after: Status,
}

/// A trial completed, and what it took.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Completed<K: LinkTask> {
    /// Its outcome.
    pub outcome: TrialOutcome<K::Ending, K::Worth>,
    /// Attempts that failed before it completed (the link gave up; each was
    /// abandoned, or never began on the robot).
    pub failed_attempts: u32,
    /// The abandon asked for with `abandon_at`, if any.
    pub forced: Option<ForcedAbandon>,
}

/// What the robot's status says about trial `trial` after a failed attempt.
enum After {
    /// Still under way on the robot.
    UnderWay,
    /// Completed (its acknowledgement was lost).
    Completed,
    /// Not completed and not under way: ready to begin again.
    Ready,
}

fn locate(status: &Status, trial: u32) -> Result<After, RemoteError> {
    let completed = status.trials.saturating_add(status.refused);
    if status.in_trial == Some(trial) {
        Ok(After::UnderWay)
    } else if completed == trial.saturating_add(1) {
        Ok(After::Completed)
    } else if completed == trial && status.in_trial.is_none() {
        Ok(After::Ready)
    } else {
        Err(RemoteError::Robot(Disagreement::TrialCount {
            host: trial,
            robot: completed,
        }))
    }
}

/// Whether a failed request may be recovered from by abandoning the trial.
fn recoverable(e: &HostError) -> bool {
    matches!(e, HostError::Timeout { .. } | HostError::Refused(_))
}

/// [`drive_trial`] until the trial completes, recovering from lost and refused
/// requests (see the [module docs](self)). `abandon_at: Some(step)` abandons the
/// first attempt at `step` and checks, from the robot's status before and after, that
/// nothing was learned from it (for `controller` = the learner: μ and σ unchanged).
#[allow(clippy::too_many_arguments)] // each is one independent choice of the caller
pub fn drive_trial_recovering<
    K: LinkTask,
    T: Read + Write,
    C: Clock,
    W: World<K>,
    R: Referee<K>,
>(
    host: &mut Host<K, T, C>,
    world: &mut W,
    trial: u32,
    limits: &TrialLimits,
    referee: &mut R,
    recovery: &Recovery,
    abandon_at: Option<u32>,
    controller: ControllerKind,
) -> Result<Completed<K>, RemoteError> {
    let forced = match abandon_at {
        Some(step) => Some(forced_abandon(
            host, world, trial, step, limits, referee, controller,
        )?),
        None => None,
    };
    let mut failed_attempts = 0;
    let attempts = recovery.max_attempts.max(1);
    let mut last = HostError::Closed;
    // The trial's end as the host sent it, once an attempt got that far: every
    // attempt drives the same trial, so it is the one its acknowledgement answers.
    let mut ending = None;
    while failed_attempts < attempts {
        let failed = match drive(host, world, trial, limits, referee, None) {
            Ok(Driven::Completed(outcome)) => {
                return Ok(Completed {
                    outcome,
                    failed_attempts,
                    forced,
                });
            }
            Ok(Driven::Abandoned) => {
                return Err(RemoteError::Robot(Disagreement::TrialCount {
                    host: trial,
                    robot: trial,
                }));
            }
            Err(failed) => failed,
        };
        last = match failed.error {
            RemoteError::Host(e) if recoverable(&e) => e,
            other => return Err(other),
        };
        ending = failed.ending.or(ending);
        failed_attempts += 1;
        // Where is the robot? Unknown if the link gave that up too: the next
        // attempt's own requests find out (a robot still in the trial refuses its
        // begin `InTrial`, one past it `OutOfOrder`, and the status is asked again).
        let Some(status) = settle(host, trial)? else {
            continue;
        };
        match (locate(&status, trial)?, &ending, &status.last_end) {
            // The update happened; only its acknowledgement was lost. The status
            // carries it: checked as if it had arrived.
            (After::Completed, Some(ending), Some(ack)) if ack.trial == trial => {
                return Ok(Completed {
                    outcome: checked(referee, trial, ending, ack, limits)?,
                    failed_attempts: failed_attempts - 1,
                    forced,
                });
            }
            (After::Ready, _, _) => {}
            // Completed without the host's ending (or without its acknowledgement),
            // or still under way after the abandon: the robot is not where the host is.
            (After::Completed | After::UnderWay, _, _) => {
                return Err(RemoteError::Robot(Disagreement::TrialCount {
                    host: trial,
                    robot: status.trials.saturating_add(status.refused),
                }));
            }
        }
    }
    Err(RemoteError::Attempts {
        trial,
        attempts,
        last,
    })
}

/// The robot's status after a failed attempt at `trial`, the trial abandoned first
/// if it is still under way there; `None` when the link gave one of these requests
/// up as well (a lost or refused request, as [`recoverable`]), so where the robot
/// stands is not known yet.
fn settle<K: LinkTask, T: Read + Write, C: Clock>(
    host: &mut Host<K, T, C>,
    trial: u32,
) -> Result<Option<Status>, RemoteError> {
    let unknown = |e: HostError| {
        if recoverable(&e) {
            Ok(None)
        } else {
            Err(RemoteError::Host(e))
        }
    };
    let status = match host.status() {
        Ok(status) => status,
        Err(e) => return unknown(e),
    };
    if let After::UnderWay = locate(&status, trial)? {
        match host.abandon_trial(trial) {
            Ok(()) | Err(HostError::Refused(Refusal::NotInTrial)) => {}
            Err(e) => return unknown(e),
        }
        return match host.status() {
            Ok(status) => Ok(Some(status)),
            Err(e) => unknown(e),
        };
    }
    Ok(Some(status))
}

/// Begins trial `trial`, abandons it at `step`, and checks from the robot's status
/// before and after that nothing was learned from it.
fn forced_abandon<K: LinkTask, T: Read + Write, C: Clock, W: World<K>, R: Referee<K>>(
    host: &mut Host<K, T, C>,
    world: &mut W,
    trial: u32,
    step: u32,
    limits: &TrialLimits,
    referee: &mut R,
    controller: ControllerKind,
) -> Result<ForcedAbandon, RemoteError> {
    let before = host.status()?;
    match drive_trial(host, world, trial, limits, referee, Some(step))? {
        Driven::Abandoned => {}
        // The trial ended before the step: nothing to abandon.
        Driven::Completed(_) => {
            return Err(RemoteError::Robot(Disagreement::TrialCount {
                host: trial,
                robot: trial.saturating_add(1),
            }));
        }
    }
    let after = host.status()?;
    let untouched = after.trials == before.trials
        && after.refused == before.refused
        && after.abandoned == before.abandoned.saturating_add(1)
        && after.in_trial.is_none()
        && after.last_end == before.last_end
        && (controller != ControllerKind::Learner || after.digest == before.digest);
    if !untouched {
        return Err(RemoteError::Robot(Disagreement::AbandonLearned { trial }));
    }
    Ok(ForcedAbandon {
        trial,
        step,
        before,
        after,
    })
}
