//! The robot's brain in *firmware in the loop*: the control loop's four HAL seams
//! served over the link, and the session that runs whole lifetimes as the host asks.
//!
//! The firmware runs the very same [`run_trial`] as the
//! host-only simulator; only its HAL is different. Each seam becomes a wait for a
//! request or an answer to one:
//!
//! | seam (called by `run_trial`) | over the link |
//! |---|---|
//! | `Arena::begin_trial` | answers the pending [`BeginTrial`](Request::BeginTrial) with [`TrialBegun`](Reply::TrialBegun) |
//! | `Sensor::sense` | waits for the step's [`Camera`](Request::Camera) frame, keeps it pending, returns its unpacked line |
//! | `Actuator::actuate` | answers the pending frame with [`StepAction::Drive`] |
//! | `ControlClock::wait_for_tick` | returns at once: the host's world advances when it gets the command |
//! | `Arena::raw_value` | answers the pending frame with [`StepAction::Reached`], waits for the [`EndTrial`](Request::EndTrial) that must match it, returns its r_v |
//! | `Actuator::stop` at t_m | answers the pending frame with [`StepAction::OutOfSteps`], waits for the matching `EndTrial` |
//! | after `run_trial` returns | [`Brain::serve`] answers the `EndTrial` with [`TrialEnded`](Reply::TrialEnded): the reward, the expected reward, applied or refused |
//!
//! While a seam waits, [`Status`](Request::Status) is answered and
//! [`Snapshot`](Request::Snapshot) refused ([`Refusal::Unsupported`]: uploading and
//! downloading the learned state is not part of this protocol yet) without
//! disturbing the trial.
//!
//! # A trial that cannot be completed is not learned from
//!
//! Any request that does not fit the trial ends it: an
//! [`AbandonTrial`](Request::AbandonTrial) (answered [`TrialAbandoned`](Reply::TrialAbandoned)),
//! a camera frame of the wrong step ([`Refusal::OutOfOrder`]), an `EndTrial` that
//! contradicts what the robot reported ([`Refusal::Mismatch`]), a new `Hello`, or a
//! `BeginTrial`, `BeginLifetime` or `Stop` (carried out next). The seam then
//! returns an error, and the control loop guarantees that a trial ending in an error
//! leaves the controller's learned state (μ, σ, the reward window, its trial count)
//! as it was. The robot counts the trial as *abandoned* ([`Status::abandoned`]) and
//! accepts the same trial index again. The controller's generator has moved on, so a
//! retried trial draws other weights than the first attempt did.
//!
//! # Lifetimes
//!
//! [`BeginLifetime`](Request::BeginLifetime) builds the controller the host names
//! from a generator seeded with the host's seed, exactly as the host-only runner
//! does (the learner draws its μ first, then every weight sample), with the paper's
//! parameters ([`Config::PAPER`], [`TrialLimits::PAPER`], [`PaperTask::PAPER`]): a
//! host whose experiment differs must not use this robot. Trials are numbered from 0
//! in each lifetime and must come in order: the robot accepts
//! `BeginTrial { trial: trials + refused }` only.
//!
//! ```
//! use ssrl_link::brain::{Brain, digest};
//! use ssrl_link::frame::{self, REQUEST_MAX_FRAME};
//! use ssrl_link::{ControllerKind, Duplex, Link, Reply, Request, PROTOCOL_VERSION};
//!
//! // A host's first three requests, then Stop.
//! let mut wire = Vec::new();
//! for (seq, request) in [
//!     Request::Hello { version: PROTOCOL_VERSION },
//!     Request::BeginLifetime { controller: ControllerKind::Learner, seed: 7, window: 800 },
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
//! let mut brain = Brain::new();
//! brain.serve(&mut link, &mut ()).unwrap(); // returns once Stop is answered
//! drop(link);
//!
//! let replies: Vec<_> = ssrl_link::frame::ReplyDecoder::new()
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
use ssrl_nostd::paper::vision::{CameraLine, LightColour};
use ssrl_nostd::paper::{PaperLearner, PaperRandomControl, PaperTask};
use ssrl_nostd::{
    Config, DefaultRng, LearnerOptions, LoopError, Synapses, Task, TrialEnd, TrialLimits, TrialRng,
    run_trial,
};

use crate::message::{
    ControllerKind, LifetimeAck, PROTOCOL_VERSION, Refusal, Reply, Request, Status, StepAction,
    TrialEndAck, TrialResult, Update, WheelSpeeds,
};
use crate::robot::{Link, LinkError, LinkStats};

/// FNV-1a (64-bit) over the bits of every μ, then every σ, column-major: the same
/// number `ssrl_nostd::self_test::digest` gives for a learner, so a digest means the
/// same wherever the project prints one.
///
/// ```
/// use ssrl_link::brain::digest;
/// use ssrl_nostd::Synapses;
/// let a = digest(&Synapses::<3, 2>::splat(0.5), &Synapses::splat(0.9));
/// assert_ne!(a, digest(&Synapses::<3, 2>::splat(0.5), &Synapses::splat(0.8)));
/// ```
pub fn digest<const I: usize, const O: usize>(mu: &Synapses<I, O>, sigma: &Synapses<I, O>) -> u64 {
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    for value in mu.iter().chain(sigma.iter()) {
        for byte in value.to_bits().to_le_bytes() {
            hash = (hash ^ u64::from(byte)).wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    hash
}

/// Whether every μ is finite and every σ within `config`'s bounds.
fn healthy<const I: usize, const O: usize>(
    config: &Config,
    mu: &Synapses<I, O>,
    sigma: &Synapses<I, O>,
) -> bool {
    mu.iter().all(|m| m.is_finite())
        && sigma
            .iter()
            .all(|s| (config.sigma_min..=config.sigma_max).contains(s))
}

/// Which part of a control step's link work a [`Meter`] timed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Span {
    /// Receiving the step's camera frame: `Sensor::sense`, from its call to its return
    /// (decoding, checking, unpacking, and the wait for the bytes, which a meter
    /// subtracts if it can).
    Camera,
    /// Answering it with the wheel command: `Actuator::actuate` (encoding, sending).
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

/// [`digest`] of a controller's μ and σ, and whether they are healthy.
pub(crate) fn state_of<const I: usize, const O: usize>(
    config: &Config,
    mu: &Synapses<I, O>,
    sigma: &Synapses<I, O>,
) -> (u64, bool) {
    (digest(mu, sigma), healthy(config, mu, sigma))
}

/// What the robot counted in the lifetime under way.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Record {
    pub(crate) trials: u32,
    pub(crate) refused: u32,
    pub(crate) abandoned: u32,
    pub(crate) steps: u64,
    pub(crate) digest: u64,
    pub(crate) healthy: bool,
}

/// A lifetime under way: which controller, the seed of its random streams (trial t
/// draws from `DefaultRng::for_trial(seed, t)`: a trial asked for again draws the
/// same numbers), its counts.
#[derive(Clone, Debug)]
pub(crate) struct Lifetime {
    pub(crate) kind: ControllerKind,
    pub(crate) seed: u64,
    pub(crate) record: Record,
}

/// The robot's brain: both controllers, the lifetime under way, and what the
/// session carries between trials. About 4.3 KiB (the learner); give it a `static`
/// home on a microcontroller. The learner has its own place: every lifetime restarts
/// it there, whatever its window length (`Learner::restart` with its options), so the
/// ~3.9 KiB learner never passes through the stack.
#[derive(Clone, Debug)]
pub struct Brain {
    pub(crate) learner: PaperLearner,
    pub(crate) random: Option<PaperRandomControl>,
    pub(crate) lifetime: Option<Lifetime>,
    /// A request a trial's seam received but could not carry out itself; the session
    /// carries it out next.
    pub(crate) carried: Option<Request>,
}

impl Default for Brain {
    fn default() -> Self {
        Brain::new()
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

impl Brain {
    /// A brain with no lifetime yet.
    pub const fn new() -> Brain {
        Brain {
            learner: PaperLearner::blank(),
            random: None,
            lifetime: None,
            carried: None,
        }
    }

    /// The controller of the lifetime under way, if one began.
    pub fn controller(&self) -> Option<ControllerKind> {
        self.lifetime.as_ref().map(|l| l.kind)
    }

    /// The learner, if the lifetime under way is a learner's.
    pub fn learner(&self) -> Option<&PaperLearner> {
        match self.controller() {
            Some(ControllerKind::Learner) => Some(&self.learner),
            _ => None,
        }
    }

    /// The digest and health of `kind`'s controller as it is now.
    pub(crate) fn state(&self, kind: ControllerKind) -> (u64, bool) {
        match (kind, &self.random) {
            (ControllerKind::Learner, _) => {
                let c = &self.learner;
                state_of(c.config(), c.mu(), c.sigma())
            }
            (ControllerKind::RandomControl, Some(c)) => state_of(c.config(), c.mu(), c.sigma()),
            (ControllerKind::RandomControl, None) => (0, false),
        }
    }

    /// Serves the host until it sends [`Stop`](Request::Stop) (answered, then `Ok`) or
    /// the link fails. Requests outside a trial: `Hello` (the link answers it),
    /// `BeginLifetime`, `BeginTrial` (which runs the whole trial), `Status`; `Snapshot`
    /// is refused [`Refusal::Unsupported`], trial requests with no trial running
    /// [`Refusal::NotInTrial`].
    pub fn serve<T: Read + Write, M: Meter<T>>(
        &mut self,
        link: &mut Link<T>,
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
                } => {
                    let reply = self.begin_lifetime(controller, seed, window);
                    link.reply(&reply)?;
                }
                Request::BeginTrial { trial } => self.trial(link, trial, meter)?,
                Request::Camera { .. }
                | Request::EndTrial { .. }
                | Request::AbandonTrial { .. }
                | Request::Outcome { .. } => link.refuse(Refusal::NotInTrial)?,
                Request::Status => {
                    let status = self.status(link.stats());
                    link.reply(&Reply::Status(status))?;
                }
                Request::Snapshot { .. } => link.refuse(Refusal::Unsupported)?,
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
    pub(crate) fn begin_lifetime(&mut self, kind: ControllerKind, seed: u64, window: u32) -> Reply {
        let mut rng = DefaultRng::lifetime_start(seed);
        let built = match kind {
            // Restarted in place, whatever the window's length.
            ControllerKind::Learner => match usize::try_from(window) {
                Ok(w) => self.learner.restart(
                    LearnerOptions {
                        window: Some(w),
                        ..Config::PAPER.into()
                    },
                    &mut rng,
                ),
                Err(_) => Err(ssrl_nostd::Error::InvalidConfig(
                    ssrl_nostd::ConfigField::WindowLength,
                )),
            },
            ControllerKind::RandomControl => {
                PaperRandomControl::new(Config::PAPER).map(|c| self.random = Some(c))
            }
        };
        if let Err(err) = built {
            return Reply::Refused(err.into());
        }
        let (digest, healthy) = self.state(kind);
        self.lifetime = Some(Lifetime {
            kind,
            seed,
            record: Record {
                trials: 0,
                refused: 0,
                abandoned: 0,
                steps: 0,
                digest,
                healthy,
            },
        });
        Reply::LifetimeBegun(LifetimeAck {
            controller: kind,
            seed,
            window,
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
                link: link.counters(),
            };
        };
        let (digest, healthy) = self.state(lifetime.kind);
        Status {
            digest,
            healthy,
            ..status_of(lifetime.kind, &lifetime.record, None, link)
        }
    }

    /// Runs the trial `trial` asked for (its `BeginTrial` is pending) to its end.
    fn trial<T: Read + Write, M: Meter<T>>(
        &mut self,
        link: &mut Link<T>,
        trial: u32,
        meter: &mut M,
    ) -> Result<(), LinkError<T::Error>> {
        let Some(lifetime) = self.lifetime.as_mut() else {
            return link.refuse(Refusal::NoLifetime);
        };
        if trial
            != lifetime
                .record
                .trials
                .saturating_add(lifetime.record.refused)
        {
            return link.refuse(Refusal::OutOfOrder);
        }
        let limits = TrialLimits::PAPER;
        let kind = lifetime.kind;
        if kind == ControllerKind::RandomControl && self.random.is_none() {
            return link.refuse(Refusal::NoLifetime);
        }
        let mut seams = Seams {
            link,
            meter,
            trial,
            next_step: 0,
            pending: None,
            end: None,
            carried: &mut self.carried,
            record: &mut lifetime.record,
            kind,
            max_steps: limits.max_steps(),
        };
        let mut task = PaperTask::PAPER;
        let rng = &mut DefaultRng::for_trial(lifetime.seed, trial);
        let result = match (kind, &mut self.random) {
            (ControllerKind::Learner, _) => {
                run_trial(&mut task, &limits, &mut self.learner, &mut seams, rng)
            }
            (ControllerKind::RandomControl, Some(c)) => {
                run_trial(&mut task, &limits, c, &mut seams, rng)
            }
            // Not reachable: a random-control lifetime begins only once it is built
            // (checked above).
            (ControllerKind::RandomControl, None) => Err(LoopError::Arena(SeamError::Sequence)),
        };
        let end = seams.end;
        let record = &mut lifetime.record;
        match result {
            Ok(outcome) => {
                record.trials = record.trials.saturating_add(1);
                (record.digest, record.healthy) = match (kind, &self.random) {
                    (ControllerKind::RandomControl, Some(c)) => {
                        state_of(c.config(), c.mu(), c.sigma())
                    }
                    _ => state_of(
                        self.learner.config(),
                        self.learner.mu(),
                        self.learner.sigma(),
                    ),
                };
                link.reply(&Reply::TrialEnded(TrialEndAck {
                    trial,
                    reward: outcome.reward,
                    expected_reward: outcome.expected_reward,
                    update: Update::Applied,
                }))
            }
            Err(LoopError::Controller(err)) => {
                // The controller refused the reward: its state is as before.
                record.refused = record.refused.saturating_add(1);
                let reward = task.reward(&trial_end(end, &limits));
                link.reply(&Reply::TrialEnded(TrialEndAck {
                    trial,
                    reward,
                    expected_reward: None,
                    update: Update::Refused(err.into()),
                }))
            }
            Err(
                LoopError::Sensor(e)
                | LoopError::Actuator(e)
                | LoopError::Clock(e)
                | LoopError::Arena(e),
            ) => {
                record.abandoned = record.abandoned.saturating_add(1);
                match e {
                    SeamError::Link(e) => Err(e),
                    SeamError::Abandoned | SeamError::Sequence => Ok(()),
                }
            }
            // The paper's task refuses no camera line (`LoopError::Task`), and the loop
            // has no other error: counted as an abandoned trial all the same.
            Err(_) => {
                record.abandoned = record.abandoned.saturating_add(1);
                Ok(())
            }
        }
    }
}

/// The finished trial the task scores, from what the seams recorded of its end (the
/// reward of a trial whose update the controller refused is still reported).
pub(crate) fn trial_end(
    end: Option<(u32, TrialResult)>,
    limits: &TrialLimits,
) -> TrialEnd<LightColour, f32> {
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
        link: link.counters(),
    }
}

/// The four seams of one trial, over the link.
struct Seams<'a, T: Read + Write, M> {
    link: &'a mut Link<T>,
    meter: &'a mut M,
    trial: u32,
    /// The step whose camera frame comes next.
    next_step: u32,
    /// The camera frame received and not yet answered: its step.
    pending: Option<u32>,
    /// The trial's end as the host's `EndTrial` said it: t_c and the result.
    end: Option<(u32, TrialResult)>,
    carried: &'a mut Option<Request>,
    record: &'a mut Record,
    kind: ControllerKind,
    max_steps: u32,
}

impl<T: Read + Write, M: Meter<T>> Seams<'_, T, M> {
    /// Refuses the pending request with `code` and abandons the trial.
    fn abort<V>(&mut self, code: Refusal) -> Result<V, SeamError<T::Error>> {
        self.link.refuse(code)?;
        Err(SeamError::Abandoned)
    }

    /// Deals with a request other than the one a seam waits for: a query is answered
    /// and the wait goes on (`Ok`); anything else ends the trial.
    fn interject(&mut self, request: Request) -> Result<(), SeamError<T::Error>> {
        match request {
            Request::Status => {
                let status = status_of(self.kind, self.record, Some(self.trial), self.link.stats());
                self.link.reply(&Reply::Status(status))?;
                Ok(())
            }
            Request::Snapshot { .. } => {
                self.link.refuse(Refusal::Unsupported)?;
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
            Request::Camera { .. } | Request::EndTrial { .. } => self.abort(Refusal::Mismatch),
            // The host is the body here: nobody runs a trial it has to poll.
            Request::Outcome { .. } => {
                self.link.refuse(Refusal::Unsupported)?;
                Ok(())
            }
        }
    }

    /// Answers the pending camera frame with `action`.
    fn answer(&mut self, action: StepAction) -> Result<u32, SeamError<T::Error>> {
        let step = self.pending.take().ok_or(SeamError::Sequence)?;
        self.link.reply(&Reply::Step { step, action })?;
        Ok(step)
    }

    /// Waits for the `EndTrial` of a trial that ended at `step` with the light
    /// `colour` (or none: the timeout); returns its r_v (0 for a timeout).
    fn await_end(
        &mut self,
        step: u32,
        colour: Option<LightColour>,
    ) -> Result<f32, SeamError<T::Error>> {
        loop {
            match self.link.recv()? {
                Request::EndTrial {
                    trial,
                    steps,
                    result,
                } => {
                    let fits = trial == self.trial
                        && steps == step
                        && match (colour, result) {
                            (Some(c), TrialResult::Reached { colour, .. }) => c == colour,
                            (None, TrialResult::TimedOut) => true,
                            _ => false,
                        };
                    if !fits {
                        return self.abort(Refusal::Mismatch);
                    }
                    self.end = Some((steps, result));
                    return Ok(match result {
                        TrialResult::Reached { raw_value, .. } => raw_value,
                        TrialResult::TimedOut => 0.0,
                    });
                }
                other => self.interject(other)?,
            }
        }
    }
}

impl<T: Read + Write, M: Meter<T>> Sensor for Seams<'_, T, M> {
    type Observation = CameraLine;
    type Error = SeamError<T::Error>;

    /// Waits for the camera frame of the next step.
    fn sense(&mut self) -> Result<CameraLine, Self::Error> {
        if self.pending.is_some() || self.end.is_some() {
            return Err(SeamError::Sequence);
        }
        self.meter.begin(self.link.transport());
        loop {
            match self.link.recv()? {
                Request::Camera { step, line } if step == self.next_step => {
                    self.pending = Some(step);
                    let line = line.unpack();
                    self.meter.end(self.link.transport(), Span::Camera);
                    return Ok(line);
                }
                Request::Camera { .. } => return self.abort(Refusal::OutOfOrder),
                other => self.interject(other)?,
            }
        }
    }
}

impl<T: Read + Write, M: Meter<T>> Actuator for Seams<'_, T, M> {
    type Command = ssrl_nostd::drive::WheelSpeeds;
    type Error = SeamError<T::Error>;

    /// Answers the pending frame with the command.
    fn actuate(&mut self, speeds: ssrl_nostd::drive::WheelSpeeds) -> Result<(), Self::Error> {
        self.meter.begin(self.link.transport());
        let step = self.answer(StepAction::Drive(WheelSpeeds {
            left_cm_s: speeds.left,
            right_cm_s: speeds.right,
        }))?;
        self.next_step = step.saturating_add(1);
        self.record.steps = self.record.steps.saturating_add(1);
        self.meter.end(self.link.transport(), Span::Command);
        Ok(())
    }

    /// At the step limit (a frame pending at t_m), answers it with `OutOfSteps` and
    /// waits for the `EndTrial`; otherwise there is nothing to stop.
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

impl<T: Read + Write, M: Meter<T>> ControlClock for Seams<'_, T, M> {
    type Error = SeamError<T::Error>;

    /// Returns at once: time passes in the host's world, which advances one period
    /// under the command as soon as it has it.
    fn wait_for_tick(&mut self) -> Result<(), Self::Error> {
        Ok(())
    }
}

impl<T: Read + Write, M: Meter<T>> Arena for Seams<'_, T, M> {
    type Event = LightColour;
    type Value = f32;
    type Error = SeamError<T::Error>;

    /// Answers the pending `BeginTrial`.
    fn begin_trial(&mut self) -> Result<(), Self::Error> {
        self.link.reply(&Reply::TrialBegun { trial: self.trial })?;
        Ok(())
    }

    /// Tells the host the light is reached and waits for what it is worth.
    fn raw_value(&mut self, colour: LightColour) -> Result<f32, Self::Error> {
        let step = self.answer(StepAction::Reached(colour))?;
        self.await_end(step, Some(colour))
    }
}
