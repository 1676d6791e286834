//! The host's side of *firmware in the loop* (feature `std`): a world — the robot's
//! body and arena, behind the same four HAL traits the robot's control loop runs on
//! — driven through a remote [`Brain`](crate::brain::Brain)'s answers, one trial at
//! a time, every answer checked. For the camera task ([`Paper`]); the obstacle
//! task's host side (its world, and the host's checks of a reward only the robot
//! computes) is still to come: its messages and the robot's end are ready.
//!
//! [`drive_trial`] calls the world's seams in exactly the order
//! [`run_trial`](ssrl_nostd::run_trial) does (`begin_trial`; then per step `sense`,
//! and `actuate` + `wait_for_tick` or `raw_value`; `stop`), so a world driven here
//! evolves exactly as it would under the host-only loop *if* the robot computes the
//! same commands: the world's own randomness (motor noise) is drawn in the same
//! order. That is what makes a firmware-in-the-loop run comparable bit for bit with
//! a host-only one.
//!
//! The host trusts nothing the robot says that it can check: it encodes every camera
//! line itself, so a robot that reports a light the line does not show, drives on
//! past a light it shows, or runs out of steps early is a [`Disagreement`]; speeds
//! must be finite; the robot's reward must equal the host's bit for bit.
//!
//! [`drive_trial_recovering`] adds the recovery: when a request is given up
//! ([`HostError::Timeout`]) or refused, the host asks the robot's [`Status`], has the
//! trial abandoned if it is still under way (the robot then leaves its learner
//! untouched), and runs the trial again, at most [`Recovery::max_attempts`] times. A
//! trial whose update happened but whose acknowledgement was lost is recognised from
//! the status and counted once.

use std::format;
use std::io::{Read, Write};
use std::string::{String, ToString};

use ssrl_nostd::hal::{Actuator, Arena, ControlClock, Sensor};
use ssrl_nostd::paper::PaperTask;
use ssrl_nostd::paper::vision::{self, CameraLine, LightColour};
use ssrl_nostd::{Task, TrialLimits, TrialOutcome, drive};

use crate::host::{Clock, HostError};
use crate::message::{ControllerKind, Refusal, Status, Update};
use crate::paper::{Light, PackedLine, Paper, StepAction, TrialResult};

/// The camera task's host.
type Host<T, C> = crate::host::Host<Paper, T, C>;

/// A world the host can drive: the paper's camera line in, wheel speeds in cm/s out,
/// lights as the trial's events. Anything implementing the four HAL traits so is one.
pub trait World:
    Sensor<Observation = CameraLine>
    + Actuator<Command = drive::WheelSpeeds>
    + ControlClock
    + Arena<Event = LightColour, Value = f32>
{
}

impl<W> World for W where
    W: Sensor<Observation = CameraLine>
        + Actuator<Command = drive::WheelSpeeds>
        + ControlClock
        + Arena<Event = LightColour, Value = f32>
{
}

/// What the robot said that cannot be right; the session should end (a robot bug, or
/// a corrupted frame that passed the CRC, about 2⁻³² of corrupted frames).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Disagreement {
    /// An answer that does not fit the camera line or the step: `action` is what the
    /// robot did; `light` what the host's own encoding of the line shows reached.
    Step {
        /// The trial.
        trial: u32,
        /// The step.
        step: u32,
        /// What the robot answered.
        action: StepAction,
        /// The light the line shows in all six regions, if any.
        light: Option<LightColour>,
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
                light,
            } => write!(
                f,
                "trial {trial} step {step}: the robot answered {action:?}, but the camera line shows {}",
                match light {
                    Some(c) => format!("the {c:?} light reached"),
                    None => "no light reached".to_string(),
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
pub enum Driven {
    /// Completed and learned from: the outcome, `expected_reward` as the robot said
    /// (`None` from the random control, or when its acknowledgement was lost and
    /// the update was recognised from the status).
    Completed(TrialOutcome<LightColour, f32>),
    /// Abandoned on purpose (`abandon_at`).
    Abandoned,
}

/// Drives one trial: begins it in the world and on the robot, sends every camera
/// frame, applies every command, ends it with the arena's verdict and checks the
/// robot's acknowledgement. With `abandon_at: Some(step)`, the trial is abandoned
/// at that step instead of sending its frame (a test of the robot's guarantee that
/// an abandoned trial is not learned from).
pub fn drive_trial<T: Read + Write, C: Clock, W: World>(
    host: &mut Host<T, C>,
    world: &mut W,
    trial: u32,
    limits: &TrialLimits,
    task: &PaperTask,
    abandon_at: Option<u32>,
) -> Result<Driven, RemoteError> {
    drive(host, world, trial, limits, task, abandon_at).map_err(|failed| failed.error)
}

/// A failed [`drive`], with the trial's ending if the host had sent it.
struct Failed {
    error: RemoteError,
    ending: Option<(u32, TrialResult)>,
}

impl From<RemoteError> for Failed {
    fn from(error: RemoteError) -> Self {
        Failed {
            error,
            ending: None,
        }
    }
}

fn drive<T: Read + Write, C: Clock, W: World>(
    host: &mut Host<T, C>,
    world: &mut W,
    trial: u32,
    limits: &TrialLimits,
    task: &PaperTask,
    abandon_at: Option<u32>,
) -> Result<Driven, Failed> {
    Arena::begin_trial(world).map_err(self::world)?;
    let ended = drive_steps(host, world, trial, limits, abandon_at);
    // Stop on every path, as the control loop does.
    let stopped = world.stop().map_err(self::world);
    let ended = ended?;
    stopped?;
    let Some((steps, result)) = ended else {
        return Ok(Driven::Abandoned);
    };
    let ack = host.end_trial(trial, steps, result).map_err(|e| Failed {
        error: e.into(),
        ending: Some((steps, result)),
    })?;
    let (reached, reward) = outcome_of(task, limits, steps, result);
    if let Update::Refused(code) = ack.update {
        return Err(RemoteError::Robot(Disagreement::UpdateRefused { trial, code }).into());
    }
    if ack.reward.to_bits() != reward.to_bits() {
        return Err(RemoteError::Robot(Disagreement::Reward {
            trial,
            robot: ack.reward,
            host: reward,
        })
        .into());
    }
    Ok(Driven::Completed(TrialOutcome {
        reached,
        reward,
        steps,
        expected_reward: ack.expected_reward,
    }))
}

/// The reached light and the reward of a trial that ended at `steps` with `result`.
fn outcome_of(
    task: &PaperTask,
    limits: &TrialLimits,
    steps: u32,
    result: TrialResult,
) -> (Option<(LightColour, f32)>, f32) {
    let end = result.end(steps, limits.max_steps());
    (end.reached, { *task }.reward(&end))
}

/// The steps of a trial up to its end: t_c and the result, or `None` when abandoned.
fn drive_steps<T: Read + Write, C: Clock, W: World>(
    host: &mut Host<T, C>,
    world: &mut W,
    trial: u32,
    limits: &TrialLimits,
    abandon_at: Option<u32>,
) -> Result<Option<(u32, TrialResult)>, RemoteError> {
    host.begin_trial(trial)?;
    let mut step = 0u32;
    loop {
        if abandon_at == Some(step) {
            host.abandon_trial(trial)?;
            return Ok(None);
        }
        let line = world.sense().map_err(self::world)?;
        let inputs = vision::encode(&line);
        let light = vision::reached_light(&inputs);
        let action = host.step(step, PackedLine::pack(&line))?;
        match (action, light) {
            (StepAction::Ended(Light(colour)), Some(seen)) if colour == seen => {
                let raw_value = world.raw_value(colour).map_err(self::world)?;
                return Ok(Some((
                    step,
                    TrialResult::Ended {
                        event: Light(colour),
                        value: raw_value,
                    },
                )));
            }
            (StepAction::OutOfSteps, None) if step == limits.max_steps() => {
                return Ok(Some((step, TrialResult::TimedOut)));
            }
            (StepAction::Drive(speeds), None)
                if step < limits.max_steps() && speeds.is_finite() =>
            {
                world
                    .actuate(drive::WheelSpeeds::from(speeds))
                    .map_err(self::world)?;
                world.wait_for_tick().map_err(self::world)?;
                step += 1;
            }
            (action, light) => {
                return Err(RemoteError::Robot(Disagreement::Step {
                    trial,
                    step,
                    action,
                    light,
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
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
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
pub struct Completed {
    /// Its outcome.
    pub outcome: TrialOutcome<LightColour, f32>,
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
pub fn drive_trial_recovering<T: Read + Write, C: Clock, W: World>(
    host: &mut Host<T, C>,
    world: &mut W,
    trial: u32,
    limits: &TrialLimits,
    task: &PaperTask,
    recovery: &Recovery,
    abandon_at: Option<u32>,
    controller: ControllerKind,
) -> Result<Completed, RemoteError> {
    let forced = match abandon_at {
        Some(step) => Some(forced_abandon(
            host, world, trial, step, limits, task, controller,
        )?),
        None => None,
    };
    let mut failed_attempts = 0;
    let attempts = recovery.max_attempts.max(1);
    let mut last = HostError::Closed;
    while failed_attempts < attempts {
        let failed = match drive(host, world, trial, limits, task, None) {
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
        let error = match failed.error {
            RemoteError::Host(e) if recoverable(&e) => e,
            other => return Err(other),
        };
        failed_attempts += 1;
        // Where is the robot? Abandon the trial if it is still under way there.
        let mut status = host.status()?;
        if let After::UnderWay = locate(&status, trial)? {
            match host.abandon_trial(trial) {
                Ok(()) | Err(HostError::Refused(Refusal::NotInTrial)) => {}
                Err(e) => return Err(e.into()),
            }
            status = host.status()?;
        }
        match (locate(&status, trial)?, failed.ending) {
            // The update happened; only its acknowledgement was lost. The outcome is
            // the ending the host sent (the robot's expected reward is unknown).
            (After::Completed, Some((steps, result))) => {
                let (reached, reward) = outcome_of(task, limits, steps, result);
                return Ok(Completed {
                    outcome: TrialOutcome {
                        reached,
                        reward,
                        steps,
                        expected_reward: None,
                    },
                    failed_attempts: failed_attempts - 1,
                    forced,
                });
            }
            (After::Ready, _) => {}
            // Completed without the host's ending, or still under way after the
            // abandon: the robot is not where the host is.
            (After::Completed | After::UnderWay, _) => {
                return Err(RemoteError::Robot(Disagreement::TrialCount {
                    host: trial,
                    robot: status.trials.saturating_add(status.refused),
                }));
            }
        }
        last = error;
    }
    Err(RemoteError::Attempts {
        trial,
        attempts,
        last,
    })
}

/// Begins trial `trial`, abandons it at `step`, and checks from the robot's status
/// before and after that nothing was learned from it.
fn forced_abandon<T: Read + Write, C: Clock, W: World>(
    host: &mut Host<T, C>,
    world: &mut W,
    trial: u32,
    step: u32,
    limits: &TrialLimits,
    task: &PaperTask,
    controller: ControllerKind,
) -> Result<ForcedAbandon, RemoteError> {
    let before = host.status()?;
    match drive_trial(host, world, trial, limits, task, Some(step))? {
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
