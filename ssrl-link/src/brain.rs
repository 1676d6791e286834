//! The robot's brain in *firmware in the loop*: the control loop's four HAL seams
//! served over the link, and the session that runs whole lifetimes as the host asks,
//! for any task the link carries ([`RobotTask`]: the paper's camera task, the
//! obstacle task).
//!
//! The firmware runs the very same [`run_trial`] as the
//! host-only simulator; only its HAL is different. Each seam becomes a wait for a
//! request or an answer to one:
//!
//! | seam (called by `run_trial`) | over the link |
//! |---|---|
//! | `Arena::begin_trial` | answers the pending [`BeginTrial`](Request::BeginTrial) with [`TrialBegun`](Reply::TrialBegun) |
//! | `Sensor::sense` | waits for the step's [`Observe`](Request::Observe) frame, keeps it pending, returns its observation ([`LinkTask::sense`]: the paper's unpacked line; an observation the task cannot take is refused [`Refusal::ObservationOutOfRange`] and the trial abandoned) |
//! | `Actuator::actuate` | answers the pending frame with [`StepAction::Drive`] |
//! | `ControlClock::wait_for_tick` | returns at once: the host's world advances when it gets the command |
//! | `Arena::raw_value` | answers the pending frame with [`StepAction::Ended`] (the paper: a light; the obstacle task: a collision), waits for the [`EndTrial`](Request::EndTrial) that must match it, returns its value (the paper's r_v; the obstacle task's `()`) |
//! | `Actuator::stop` at t_m | answers the pending frame with [`StepAction::OutOfSteps`], waits for the matching `EndTrial` |
//! | after `run_trial` returns | [`Brain::serve`] answers the `EndTrial` with [`TrialEnded`](Reply::TrialEnded): the reward, the expected reward, applied or refused |
//!
//! While a seam waits, [`Status`](Request::Status) is answered without disturbing the
//! trial.
//!
//! # A trial that cannot be completed is not learned from
//!
//! Any request that does not fit the trial ends it: an
//! [`AbandonTrial`](Request::AbandonTrial) (answered [`TrialAbandoned`](Reply::TrialAbandoned)),
//! an observation of the wrong step ([`Refusal::OutOfOrder`]) or out of range
//! ([`Refusal::ObservationOutOfRange`]), an `EndTrial` that
//! contradicts what the robot reported ([`Refusal::Mismatch`]), a new `Hello`, or a
//! `BeginTrial`, `BeginLifetime` or `Stop` (carried out next). The seam then
//! returns an error, and the control loop guarantees that a trial ending in an error
//! leaves the controller's learned state (μ, σ, the reward window, its trial count)
//! as it was. The robot counts the trial as *abandoned* ([`Status::abandoned`]) and
//! accepts the same trial index again; a trial asked for again draws the same numbers
//! (its generator is `DefaultRng::for_trial(seed, trial)`).
//!
//! # Lifetimes
//!
//! [`BeginLifetime`](Request::BeginLifetime) builds the controller the host names
//! from a generator seeded with the host's seed, exactly as the host-only runner
//! does (the learner draws its μ first, then every weight sample), with the paper's
//! parameters ([`Config::PAPER`], and the task's [`RobotTask::CORE`]:
//! `PaperTask::PAPER`, `ObstacleTask::EPUCK`; a host whose experiment differs must
//! not use this robot) and the host's reward window and trial limit t_m. Trials are numbered from 0
//! in each lifetime and must come in order: the robot accepts
//! `BeginTrial { trial: trials + refused }` only.
//!
//! ```
//! use ssrl_link::brain::{Brain, digest};
//! use ssrl_link::frame::{self, REQUEST_MAX_FRAME};
//! use ssrl_link::paper::{Paper, Reply, Request};
//! use ssrl_link::{ControllerKind, Duplex, Link, PROTOCOL_VERSION};
//!
//! // A host's first three requests, then Stop.
//! let mut wire = Vec::new();
//! for (seq, request) in [
//!     Request::Hello { version: PROTOCOL_VERSION },
//!     Request::BeginLifetime { controller: ControllerKind::Learner, seed: 7, window: 800, max_steps: 1000 },
//!     Request::Status,
//!     Request::Stop,
//! ]
//! .iter()
//! .enumerate()
//! {
//!     let mut frame = [0u8; REQUEST_MAX_FRAME];
//!     let n = frame::encode(seq as u16 + 1, request, &mut frame).unwrap();
//!     wire.extend_from_slice(&frame[..n]);
//! }
//! let mut out = [0u8; 512];
//! let mut link = Link::new(Duplex { rx: &wire[..], tx: &mut out[..] });
//! let mut brain = Brain::<Paper>::new();
//! brain.serve(&mut link, &mut ()).unwrap(); // returns once Stop is answered
//! drop(link);
//!
//! let replies: Vec<_> = ssrl_link::frame::ReplyDecoder::<Paper>::new()
//!     .frames(&out)
//!     .filter_map(Result::ok)
//!     .map(|f| f.message)
//!     .collect();
//! let Reply::LifetimeBegun(ack) = replies[1] else { panic!("{:?}", replies[1]) };
//! assert_eq!(ack.seed, 7);
//! let Reply::Status(status) = replies[2] else { panic!() };
//! assert_eq!((status.trials, status.abandoned, status.digest), (0, 0, ack.digest));
//! assert!(status.healthy);
//! assert_eq!(replies[3], Reply::Stopped);
//! ```

use embedded_io::{Read, Write};
use ssrl_nostd::hal::{Actuator, Arena, ControlClock, Sensor};
use ssrl_nostd::{DefaultRng, LoopError, TrialEnd, TrialLimits, TrialRng};

pub use crate::controllers::{Controllers, Lifetimes, RobotTask, WorldError, digest};

use crate::message::{
    ControllerKind, LifetimeAck, LinkTask, PROTOCOL_VERSION, Refusal, Reply, Request, Status,
    StepAction, TrialEndAck, TrialResult, Update,
};
use crate::robot::{Link, LinkError, LinkStats};

/// Which part of a control step's link work a [`Meter`] timed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Span {
    /// Receiving the step's observation: `Sensor::sense`, from its call to its return
    /// (decoding, checking, converting, and the wait for the bytes, which a meter
    /// subtracts if it can).
    Observation,
    /// Answering it with the command: `Actuator::actuate` (encoding, sending).
    Command,
}

/// Timing hooks around a control step's link work, for a firmware that measures what
/// the link costs (a cycle counter; [`Link::transport`] to read how long the
/// transport waited for bytes). `()` measures nothing.
pub trait Meter<T> {
    /// A span begins.
    fn begin(&mut self, _io: &T) {}
    /// The span begun last ends.
    fn end(&mut self, _io: &T, _span: Span) {}
}

impl<T> Meter<T> for () {}

/// What the robot counted in the lifetime under way.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Record {
    pub(crate) trials: u32,
    pub(crate) refused: u32,
    pub(crate) abandoned: u32,
    pub(crate) steps: u64,
    pub(crate) digest: u64,
    pub(crate) healthy: bool,
    /// The last trial end's acknowledgement ([`Status::last_end`]).
    pub(crate) last_end: Option<TrialEndAck>,
}

/// A lifetime under way: which controller, the seed of its random streams (trial t
/// draws from `DefaultRng::for_trial(seed, t)`: a trial asked for again draws the
/// same numbers), its counts.
#[derive(Clone, Debug)]
pub(crate) struct Lifetime {
    pub(crate) kind: ControllerKind,
    pub(crate) seed: u64,
    /// t_m, as the lifetime's `BeginLifetime` said.
    pub(crate) limits: TrialLimits,
    pub(crate) record: Record,
}

/// The robot's brain for task `K`: both controllers, the lifetime under way, and what
/// the session carries between trials. About 4.3 KiB for the camera task, 3.9 KiB for
/// the obstacle task (the learner's 800-trial reward window most of either; the
/// static RAM of `firmware-example`'s `fil` and `fil-obstacle`); give it a `static`
/// home on a microcontroller.
#[derive(Clone, Debug)]
pub struct Brain<K: RobotTask> {
    pub(crate) controllers: K::Controllers,
    pub(crate) lifetime: Option<Lifetime>,
    /// A request a trial's seam received but could not carry out itself; the session
    /// carries it out next.
    pub(crate) carried: Option<Request<K>>,
}

impl<K: RobotTask> Default for Brain<K> {
    fn default() -> Self {
        Brain::new()
    }
}

impl<K, const I: usize, const O: usize, const W: usize> Brain<K>
where
    K: RobotTask<Controllers = Controllers<I, O, W>>,
{
    /// The learner, if the lifetime under way is a learner's.
    pub fn learner(&self) -> Option<&ssrl_nostd::Learner<I, O, W>> {
        match self.controller() {
            Some(ControllerKind::Learner) => Some(self.controllers.learner()),
            _ => None,
        }
    }
}

/// Why a seam ended the trial.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SeamError<E> {
    /// The link failed (the session ends with it).
    Link(LinkError<E>),
    /// The trial was abandoned (see the [module docs](self)).
    Abandoned,
    /// A seam was called out of the control loop's order (a bug: never by
    /// `run_trial`).
    Sequence,
}

impl<E> From<LinkError<E>> for SeamError<E> {
    fn from(e: LinkError<E>) -> Self {
        SeamError::Link(e)
    }
}

/// How a trial run by [`Brain::run`] ended.
pub(crate) enum Ran<E> {
    /// Completed: the acknowledgement to give (applied, or refused by the controller).
    Acked(TrialEndAck),
    /// Ended by a world error (counted abandoned).
    Failed(E),
}

impl<K: RobotTask> Brain<K> {
    /// A brain with no lifetime yet.
    pub const fn new() -> Brain<K> {
        Brain {
            controllers: K::BLANK,
            lifetime: None,
            carried: None,
        }
    }

    /// The controller of the lifetime under way, if one began.
    pub fn controller(&self) -> Option<ControllerKind> {
        self.lifetime.as_ref().map(|l| l.kind)
    }

    /// The controllers, as they are now.
    pub fn controllers(&self) -> &K::Controllers {
        &self.controllers
    }

    /// Serves the host until it sends [`Stop`](Request::Stop) (answered, then `Ok`) or
    /// the link fails. Requests outside a trial: `Hello` (the link answers it),
    /// `BeginLifetime`, `BeginTrial` (which runs the whole trial), `Status`; trial
    /// requests with no trial running are refused [`Refusal::NotInTrial`].
    pub fn serve<T: Read + Write, M: Meter<T>>(
        &mut self,
        link: &mut Link<K, T>,
        meter: &mut M,
    ) -> Result<(), LinkError<T::Error>> {
        loop {
            let request = match self.carried.take() {
                Some(request) => request,
                None => link.recv()?,
            };
            match request {
                // A (new) session: the link answered it; nothing is under way here.
                Request::Hello { .. } => {}
                Request::BeginLifetime {
                    controller,
                    seed,
                    window,
                    max_steps,
                } => {
                    let reply = self.begin_lifetime(controller, seed, window, max_steps);
                    link.reply(&reply)?;
                }
                Request::BeginTrial { trial } => self.trial(link, trial, meter)?,
                Request::Observe { .. }
                | Request::EndTrial { .. }
                | Request::AbandonTrial { .. }
                | Request::Outcome { .. } => link.refuse(Refusal::NotInTrial)?,
                Request::Status => {
                    let status = self.status(link.stats());
                    link.reply(&Reply::Status(status))?;
                }
                Request::Stop => {
                    link.reply(&Reply::Stopped)?;
                    return Ok(());
                }
            }
        }
    }

    /// Builds the lifetime's controller; the reply says what was built, or why not
    /// (then nothing changed).
    #[inline(never)]
    pub(crate) fn begin_lifetime(
        &mut self,
        kind: ControllerKind,
        seed: u64,
        window: u32,
        max_steps: u32,
    ) -> Reply<K> {
        // Checked first: a refused request leaves the lifetime under way as it was.
        let Ok(limits) = TrialLimits::new(max_steps) else {
            return Reply::Refused(Refusal::InvalidConfig);
        };
        if let Err(err) = self.controllers.build(kind, seed, window) {
            return Reply::Refused(err.into());
        }
        let (digest, healthy) = self.controllers.state(kind).unwrap_or((0, false));
        self.lifetime = Some(Lifetime {
            kind,
            seed,
            limits,
            record: Record {
                trials: 0,
                refused: 0,
                abandoned: 0,
                steps: 0,
                digest,
                healthy,
                last_end: None,
            },
        });
        Reply::LifetimeBegun(LifetimeAck {
            controller: kind,
            seed,
            window,
            max_steps,
            digest,
        })
    }

    /// The status between trials: the controller's digest as it is now.
    pub(crate) fn status(&self, link: &LinkStats) -> Status {
        let Some(lifetime) = &self.lifetime else {
            return Status {
                version: PROTOCOL_VERSION,
                controller: None,
                in_trial: None,
                trials: 0,
                refused: 0,
                abandoned: 0,
                steps: 0,
                digest: 0,
                healthy: true,
                last_end: None,
                link: link.counters(),
            };
        };
        let (digest, healthy) = self.controllers.state(lifetime.kind).unwrap_or((0, false));
        Status {
            digest,
            healthy,
            ..status_of(lifetime.kind, &lifetime.record, None, link)
        }
    }

    /// Checks that trial `trial` may begin now: the lifetime's kind and seed, or the
    /// refusal to answer its `BeginTrial` with.
    pub(crate) fn may_begin(&self, trial: u32) -> Result<(ControllerKind, u64), Refusal> {
        let lifetime = self.lifetime.as_ref().ok_or(Refusal::NoLifetime)?;
        let record = &lifetime.record;
        if trial != record.trials.saturating_add(record.refused) {
            return Err(Refusal::OutOfOrder);
        }
        if self.controllers.state(lifetime.kind).is_none() {
            return Err(Refusal::NoLifetime);
        }
        Ok((lifetime.kind, lifetime.seed))
    }

    /// Runs trial `trial` of `kind` (checked by [`may_begin`](Self::may_begin)) in
    /// `world`, whose seams record the trial's end in `end` as they see it, and counts
    /// it: updated, refused or abandoned.
    pub(crate) fn run<W>(
        controllers: &mut K::Controllers,
        lifetime: &mut Lifetime,
        trial: u32,
        world: &mut W,
        end: impl FnOnce(&W) -> Option<(u32, TrialResult<K>)>,
    ) -> Ran<WorldError<W>>
    where
        W: Sensor<Observation = K::Sensed>
            + Actuator<Command = K::Actuated>
            + ControlClock
            + Arena<Event = K::Ending, Value = K::Worth>,
    {
        let limits = lifetime.limits;
        let mut task = K::CORE;
        let rng = &mut DefaultRng::for_trial(lifetime.seed, trial);
        let kind = lifetime.kind;
        let result = controllers.run(kind, &mut task, &limits, world, rng);
        let end = end(world);
        let record = &mut lifetime.record;
        let ran = match result {
            Some(Ok(outcome)) => {
                record.trials = record.trials.saturating_add(1);
                (record.digest, record.healthy) = controllers.state(kind).unwrap_or((0, false));
                Ran::Acked(TrialEndAck {
                    trial,
                    reward: outcome.reward,
                    expected_reward: outcome.expected_reward,
                    update: Update::Applied,
                })
            }
            Some(Err(LoopError::Controller(err))) => {
                // The controller refused the reward: its state is as before.
                record.refused = record.refused.saturating_add(1);
                let reward = K::Controllers::reward(&mut task, &trial_end(end, &limits));
                Ran::Acked(TrialEndAck {
                    trial,
                    reward,
                    expected_reward: None,
                    update: Update::Refused(err.into()),
                })
            }
            Some(Err(err)) => {
                record.abandoned = record.abandoned.saturating_add(1);
                Ran::Failed(err)
            }
            // Not reachable: `may_begin` checked the controller is built.
            None => {
                record.abandoned = record.abandoned.saturating_add(1);
                Ran::Acked(TrialEndAck {
                    trial,
                    reward: 0.0,
                    expected_reward: None,
                    update: Update::Refused(Refusal::NoLifetime),
                })
            }
        };
        if let Ran::Acked(ack) = &ran {
            record.last_end = Some(*ack);
        }
        ran
    }

    /// Runs the trial `trial` asked for (its `BeginTrial` is pending) to its end.
    fn trial<T: Read + Write, M: Meter<T>>(
        &mut self,
        link: &mut Link<K, T>,
        trial: u32,
        meter: &mut M,
    ) -> Result<(), LinkError<T::Error>> {
        let kind = match self.may_begin(trial) {
            Ok((kind, _)) => kind,
            Err(code) => return link.refuse(code),
        };
        let Some(lifetime) = self.lifetime.as_mut() else {
            return link.refuse(Refusal::NoLifetime);
        };
        let mut seams = Seams {
            link,
            meter,
            trial,
            next_step: 0,
            pending: None,
            end: None,
            carried: &mut self.carried,
            record: lifetime.record,
            kind,
            max_steps: lifetime.limits.max_steps(),
        };
        let ran = Self::run(&mut self.controllers, lifetime, trial, &mut seams, |s| {
            s.end
        });
        // `run` counted the trial, the seams its steps.
        lifetime.record.steps = seams.record.steps;
        let link = seams.link;
        match ran {
            Ran::Acked(ack) => link.reply(&Reply::TrialEnded(ack)),
            Ran::Failed(
                LoopError::Sensor(e)
                | LoopError::Actuator(e)
                | LoopError::Clock(e)
                | LoopError::Arena(e),
            ) => match e {
                SeamError::Link(e) => Err(e),
                SeamError::Abandoned | SeamError::Sequence => Ok(()),
            },
            // The task refused an observation the link let through, or a loop error
            // of a later version: abandoned all the same.
            Ran::Failed(_) => Ok(()),
        }
    }
}

/// The finished trial the task scores, from what the seams recorded of its end (the
/// reward of a trial whose update the controller refused is still reported).
pub(crate) fn trial_end<K: LinkTask>(
    end: Option<(u32, TrialResult<K>)>,
    limits: &TrialLimits,
) -> TrialEnd<K::Ending, K::Worth> {
    let max_steps = limits.max_steps();
    let (steps, result) = end.unwrap_or((max_steps, TrialResult::TimedOut));
    result.end(steps, max_steps)
}

/// The status from a lifetime's counts.
pub(crate) fn status_of(
    kind: ControllerKind,
    record: &Record,
    in_trial: Option<u32>,
    link: &LinkStats,
) -> Status {
    Status {
        version: PROTOCOL_VERSION,
        controller: Some(kind),
        in_trial,
        trials: record.trials,
        refused: record.refused,
        abandoned: record.abandoned,
        steps: record.steps,
        digest: record.digest,
        healthy: record.healthy,
        last_end: record.last_end,
        link: link.counters(),
    }
}

/// The four seams of one trial, over the link.
struct Seams<'a, K: LinkTask, T: Read + Write, M> {
    link: &'a mut Link<K, T>,
    meter: &'a mut M,
    trial: u32,
    /// The step whose observation comes next.
    next_step: u32,
    /// The observation received and not yet answered: its step.
    pending: Option<u32>,
    /// The trial's end as the host's `EndTrial` said it: t_c and the result.
    end: Option<(u32, TrialResult<K>)>,
    carried: &'a mut Option<Request<K>>,
    /// The lifetime's counts as the trial began, and its steps since.
    record: Record,
    kind: ControllerKind,
    max_steps: u32,
}

impl<K: LinkTask, T: Read + Write, M: Meter<T>> Seams<'_, K, T, M> {
    /// Refuses the pending request with `code` and abandons the trial.
    fn abort<V>(&mut self, code: Refusal) -> Result<V, SeamError<T::Error>> {
        self.link.refuse(code)?;
        Err(SeamError::Abandoned)
    }

    /// Deals with a request other than the one a seam waits for: a query is answered
    /// and the wait goes on (`Ok`); anything else ends the trial.
    fn interject(&mut self, request: Request<K>) -> Result<(), SeamError<T::Error>> {
        match request {
            Request::Status => {
                let status =
                    status_of(self.kind, &self.record, Some(self.trial), self.link.stats());
                self.link.reply(&Reply::Status(status))?;
                Ok(())
            }
            // A new session: the link answered the Hello; this trial is over.
            Request::Hello { .. } => Err(SeamError::Abandoned),
            Request::AbandonTrial { trial } if trial == self.trial => {
                self.link.reply(&Reply::TrialAbandoned { trial })?;
                Err(SeamError::Abandoned)
            }
            Request::AbandonTrial { .. } => self.abort(Refusal::OutOfOrder),
            Request::BeginTrial { .. } | Request::BeginLifetime { .. } | Request::Stop => {
                *self.carried = Some(request);
                Err(SeamError::Abandoned)
            }
            Request::Observe { .. } | Request::EndTrial { .. } => self.abort(Refusal::Mismatch),
            // The host is the body here: nobody runs a trial it has to poll.
            Request::Outcome { .. } => {
                self.link.refuse(Refusal::Unsupported)?;
                Ok(())
            }
        }
    }

    /// Answers the pending observation with `action`.
    fn answer(&mut self, action: StepAction<K>) -> Result<u32, SeamError<T::Error>> {
        let step = self.pending.take().ok_or(SeamError::Sequence)?;
        self.link.reply(&Reply::Step { step, action })?;
        Ok(step)
    }

    /// Waits for the `EndTrial` of a trial that ended at `step` on `event` (or none:
    /// the timeout); returns the event's value (`None` for a timeout).
    fn await_end(
        &mut self,
        step: u32,
        event: Option<K::Event>,
    ) -> Result<Option<K::Value>, SeamError<T::Error>> {
        loop {
            match self.link.recv()? {
                Request::EndTrial {
                    trial,
                    steps,
                    result,
                } => {
                    let value = match (event, result) {
                        (Some(e), TrialResult::Ended { event, value }) if e == event => {
                            Some(Some(value))
                        }
                        (None, TrialResult::TimedOut) => Some(None),
                        _ => None,
                    };
                    match value {
                        Some(value) if trial == self.trial && steps == step => {
                            self.end = Some((steps, result));
                            return Ok(value);
                        }
                        _ => return self.abort(Refusal::Mismatch),
                    }
                }
                other => self.interject(other)?,
            }
        }
    }
}

impl<K: LinkTask, T: Read + Write, M: Meter<T>> Sensor for Seams<'_, K, T, M> {
    type Observation = K::Sensed;
    type Error = SeamError<T::Error>;

    /// Waits for the observation of the next step; refuses one the task cannot take.
    fn sense(&mut self) -> Result<K::Sensed, Self::Error> {
        if self.pending.is_some() || self.end.is_some() {
            return Err(SeamError::Sequence);
        }
        self.meter.begin(self.link.transport());
        loop {
            match self.link.recv()? {
                Request::Observe { step, observation } if step == self.next_step => {
                    let sensed = match K::sense(&observation) {
                        Ok(sensed) => sensed,
                        Err(err) => return self.abort(err.into()),
                    };
                    self.pending = Some(step);
                    self.meter.end(self.link.transport(), Span::Observation);
                    return Ok(sensed);
                }
                Request::Observe { .. } => return self.abort(Refusal::OutOfOrder),
                other => self.interject(other)?,
            }
        }
    }
}

impl<K: LinkTask, T: Read + Write, M: Meter<T>> Actuator for Seams<'_, K, T, M> {
    type Command = K::Actuated;
    type Error = SeamError<T::Error>;

    /// Answers the pending observation with the command.
    fn actuate(&mut self, command: K::Actuated) -> Result<(), Self::Error> {
        self.meter.begin(self.link.transport());
        let step = self.answer(StepAction::Drive(K::command(&command)))?;
        self.next_step = step.saturating_add(1);
        self.record.steps = self.record.steps.saturating_add(1);
        self.meter.end(self.link.transport(), Span::Command);
        Ok(())
    }

    /// At the step limit (an observation pending at t_m), answers it with
    /// `OutOfSteps` and waits for the `EndTrial`; otherwise there is nothing to stop.
    fn stop(&mut self) -> Result<(), Self::Error> {
        match self.pending {
            Some(step) if step == self.max_steps && self.end.is_none() => {
                self.answer(StepAction::OutOfSteps)?;
                self.await_end(step, None).map(|_| ())
            }
            _ => {
                self.pending = None;
                Ok(())
            }
        }
    }
}

impl<K: LinkTask, T: Read + Write, M: Meter<T>> ControlClock for Seams<'_, K, T, M> {
    type Error = SeamError<T::Error>;

    /// Returns at once: time passes in the host's world, which advances one period
    /// under the command as soon as it has it.
    fn wait_for_tick(&mut self) -> Result<(), Self::Error> {
        Ok(())
    }
}

impl<K: LinkTask, T: Read + Write, M: Meter<T>> Arena for Seams<'_, K, T, M> {
    type Event = K::Ending;
    type Value = K::Worth;
    type Error = SeamError<T::Error>;

    /// Answers the pending `BeginTrial`.
    fn begin_trial(&mut self) -> Result<(), Self::Error> {
        self.link.reply(&Reply::TrialBegun { trial: self.trial })?;
        Ok(())
    }

    /// Tells the host the trial ended on `ending` and waits for what it is worth.
    fn raw_value(&mut self, ending: K::Ending) -> Result<K::Worth, Self::Error> {
        let event = K::event(ending);
        let step = self.answer(StepAction::Ended(event))?;
        match self.await_end(step, Some(event))? {
            Some(value) => Ok(K::worth(value)),
            None => Err(SeamError::Sequence),
        }
    }
}
