//! The host's end (feature `std`): [`Host`], stop-and-wait requests with bounded
//! retries and timeouts over any `std::io::Read + Write` (a `TcpStream` to QEMU's
//! `-serial tcp:…`, a pty, a serial port), and typed calls for each request.
//!
//! Each request gets a new sequence number. [`Host::request`] writes it and waits up
//! to [`HostConfig::reply_timeout`] for the reply that carries that number, resending
//! the identical frame (same number, so the robot answers a repeat from its cache
//! and never applies it twice) up to [`HostConfig::tries`] times in all, then gives
//! up with [`HostError::Timeout`]. Replies with another number (late repeats of
//! earlier answers) and refused frames are counted and dropped.
//!
//! A try ends early, and the request is resent at once (still within
//! [`HostConfig::tries`]), when the robot says it received a damaged frame
//! ([`Reply::Garbled`]) or a damaged frame arrives from it: either way the exchange
//! is lost, and waiting out the timeout would only cost time. On a clean line
//! neither happens; on a noisy one this turns most retries from a timeout into a
//! round trip.
//!
//! # How long a link loss is survived
//!
//! A request is answered when one of its [`HostConfig::tries`] copies reaches the
//! robot and the reply to that copy reaches the host (the robot answers a copy after
//! the first from its cache: a repeat is never carried out twice). So a cut of the
//! line — nothing gets through, either way — is survived by resends alone while it
//! lasts at most `tries − 1` tries: `(tries − 1) × reply_timeout` (the defaults,
//! 8 × 250 ms: 1.75 s; FIL's 40 × 250 ms: 9.75 s). A longer one gives the request up
//! after [`HostConfig::patience`] (`tries × reply_timeout`) with
//! [`HostError::Timeout`], "the robot is not answering". Nothing is lost with it:
//! the session and the robot's state stand, the same host goes on once the line is
//! back, and [`remote::drive_trial_recovering`](crate::remote::drive_trial_recovering)
//! abandons the trial and runs it again (at most
//! [`Recovery::max_attempts`](crate::remote::Recovery::max_attempts) times, each
//! attempt's requests bounded so). `ssrl-link/tests/brain.rs` tests a cut at the
//! bound and one frame past it, each way.
//!
//! The transport must not block forever in `read`: give it a read timeout
//! (`TcpStream::set_read_timeout`, a serial port's timeout). `read` errors of kind
//! `WouldBlock`, `TimedOut` or `Interrupted` mean "nothing yet"; the deadline is kept
//! with a [`Clock`] ([`StdClock`] by default; a test passes a simulated one).

use std::format;
use std::io::{self, ErrorKind, Read, Write};
use std::string::String;
use std::time::{Duration, Instant};
use std::vec::Vec;

use crate::frame::{self, Fits, FrameError, REQUEST_MAX_FRAME, ReplyDecoder};
use crate::message::{
    ControllerKind, HelloAck, LifetimeAck, LinkTask, PROTOCOL_VERSION, Refusal, Reply, Request,
    Status, StepAction, TrialEndAck, TrialReport, TrialResult,
};
use crate::stats::FrameErrorCounts;
use ssrl_nostd::TrialLimits;

/// A monotonic clock for the host's deadlines.
pub trait Clock {
    /// Time since an arbitrary fixed origin; never decreases.
    fn now(&mut self) -> Duration;
}

/// The system's monotonic clock.
#[derive(Clone, Copy, Debug)]
pub struct StdClock(Instant);

impl Default for StdClock {
    fn default() -> Self {
        StdClock(Instant::now())
    }
}

impl Clock for StdClock {
    fn now(&mut self) -> Duration {
        self.0.elapsed()
    }
}

/// How long to wait and how often to try.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct HostConfig {
    /// How long one try waits for its reply before the request is resent.
    pub reply_timeout: Duration,
    /// Tries per request, the first included (≥ 1; 0 counts as 1).
    pub tries: u32,
}

impl HostConfig {
    /// How long a request waits in all before it is given up: `tries ×
    /// reply_timeout` (see the [module docs](self) for the bound on a link loss).
    pub fn patience(&self) -> Duration {
        self.reply_timeout.saturating_mul(self.tries.max(1))
    }
}

impl Default for HostConfig {
    /// 250 ms per try, 8 tries: a robot in QEMU answers a step in well under a
    /// millisecond, so a reply that takes 250 ms was lost.
    fn default() -> Self {
        HostConfig {
            reply_timeout: Duration::from_millis(250),
            tries: 8,
        }
    }
}

/// Why a request failed.
#[derive(Debug)]
pub enum HostError {
    /// The transport failed.
    Io(io::Error),
    /// The transport reached end of stream (the robot closed the link).
    Closed,
    /// No reply after every try. The robot may or may not have carried the request
    /// out; [`Request::Status`] tells.
    Timeout {
        /// The request's sequence number.
        seq: u16,
        /// How many times it was sent.
        tries: u32,
    },
    /// The robot refused the request; its state is unchanged.
    Refused(Refusal),
    /// The robot answered with a reply of the wrong kind or for the wrong trial/step
    /// (a robot bug, or a robot that restarted into another state).
    Unexpected {
        /// The request's kind ([`Request::name`]).
        request: &'static str,
        /// What came back, in full (its `Debug` form).
        reply: String,
    },
    /// The robot speaks another protocol version (its `HelloAck` said so, or it
    /// answered in a frame of another version).
    Version {
        /// The robot's version.
        robot: u8,
    },
    /// The robot runs another task (it answered in frames of another
    /// [`LinkTask::ID`]).
    Task {
        /// The robot's task id.
        robot: u8,
        /// This host's.
        host: u8,
    },
}

impl core::fmt::Display for HostError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            HostError::Io(e) => write!(f, "link transport failed: {e}"),
            HostError::Closed => f.write_str("the robot closed the link"),
            HostError::Timeout { seq, tries } => write!(
                f,
                "the robot is not answering: no reply to request {seq} after {tries} tries"
            ),
            HostError::Refused(code) => write!(f, "the robot refused: {code} ({code:?})"),
            HostError::Unexpected { request, reply } => write!(
                f,
                "the robot answered {reply} to {request}, which does not answer it (a robot of another build, or out of step with this host)"
            ),
            HostError::Version { robot } => write!(
                f,
                "the robot speaks protocol version {robot}, this host {PROTOCOL_VERSION}"
            ),
            HostError::Task { robot, host } => write!(
                f,
                "the robot runs task {robot}, this host task {host} (another firmware?)"
            ),
        }
    }
}

impl HostError {
    fn unexpected<K: LinkTask>(request: Request<K>, reply: Reply<K>) -> HostError {
        HostError::Unexpected {
            request: request.name(),
            reply: format!("{reply:?}"),
        }
    }
}

impl std::error::Error for HostError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            HostError::Io(e) => Some(e),
            _ => None,
        }
    }
}

impl From<io::Error> for HostError {
    fn from(e: io::Error) -> Self {
        HostError::Io(e)
    }
}

/// What the host counted.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct HostStats {
    /// Requests made (first tries).
    pub requests: u64,
    /// Request frames written, resends included.
    pub frames_sent: u64,
    /// Resends (frames sent beyond each request's first).
    pub resends: u64,
    /// Tries that ran out of time.
    pub timeouts: u64,
    /// Requests given up after every try.
    pub give_ups: u64,
    /// Frames that passed every check, stale ones included.
    pub frames_ok: u64,
    /// Replies taken (one per successful request).
    pub replies: u64,
    /// Sound replies for another sequence number (a late repeat), dropped.
    pub stale: u64,
    /// Frames refused by the decoder, by reason.
    pub frame_errors: FrameErrorCounts,
    /// [`Reply::Garbled`] received (the robot got a damaged frame).
    pub garbled: u64,
    /// Tries ended early by a [`Reply::Garbled`] or a damaged frame, and resent at once.
    pub early_resends: u64,
}

/// What the buffered bytes held.
enum Buffered<K: LinkTask> {
    /// The reply awaited.
    Reply(Reply<K>),
    /// A damaged frame, or the robot's [`Reply::Garbled`].
    Damaged,
    /// Neither (yet).
    Nothing,
}

/// How one try of a request ended.
enum TryEnd<K: LinkTask> {
    /// The reply for the request.
    Reply(Reply<K>),
    /// The exchange was damaged: resend now.
    Damaged,
    /// The reply timeout passed.
    TimedOut,
}

/// The host's end of the link for task `K` (see the [module docs](self)).
///
/// ```
/// use std::time::Duration;
/// use ssrl_link::host::{Host, HostConfig, HostError};
/// use ssrl_link::paper::Paper;
///
/// // A robot that never answers: the request is sent `tries` times, then given up.
/// struct Silent { written: usize }
/// impl std::io::Read for Silent {
///     fn read(&mut self, _: &mut [u8]) -> std::io::Result<usize> {
///         std::thread::sleep(Duration::from_millis(1));
///         Err(std::io::ErrorKind::WouldBlock.into())
///     }
/// }
/// impl std::io::Write for Silent {
///     fn write(&mut self, b: &[u8]) -> std::io::Result<usize> { self.written += b.len(); Ok(b.len()) }
///     fn flush(&mut self) -> std::io::Result<()> { Ok(()) }
/// }
///
/// let config = HostConfig { reply_timeout: Duration::from_millis(5), tries: 3, ..HostConfig::default() };
/// let mut host = Host::<Paper, _>::new(Silent { written: 0 }, config);
/// assert!(matches!(host.status(), Err(HostError::Timeout { tries: 3, .. })));
/// assert_eq!(host.stats().frames_sent, 3);
/// assert_eq!(host.stats().give_ups, 1);
/// ```
pub struct Host<K: LinkTask, T, C = StdClock> {
    io: T,
    clock: C,
    config: HostConfig,
    decoder: ReplyDecoder<K>,
    seq: u16,
    rx: Vec<u8>,
    rx_pos: usize,
    rx_len: usize,
    /// Why a frame for the pending request could not be its reply: the robot speaks
    /// another version or runs another task.
    peer: Option<HostError>,
    stats: HostStats,
}

impl<K: LinkTask, T: Read + Write> Host<K, T, StdClock> {
    /// A host over `io` keeping time with the system clock.
    pub fn new(io: T, config: HostConfig) -> Self {
        Host::with_clock(io, config, StdClock::default())
    }
}

impl<K: LinkTask, T: Read + Write, C: Clock> Host<K, T, C> {
    /// A host over `io` keeping time with `clock`.
    pub fn with_clock(io: T, config: HostConfig, clock: C) -> Self {
        let () = Fits::<K>::CHECK;
        Host {
            io,
            clock,
            config,
            decoder: ReplyDecoder::new(),
            seq: 0,
            rx: std::vec![0; 256],
            rx_pos: 0,
            rx_len: 0,
            peer: None,
            stats: HostStats::default(),
        }
    }

    /// Sends `request` and returns the robot's reply, whatever its kind (a
    /// [`Reply::Refused`] included), retrying as [`HostConfig`] says.
    pub fn request(&mut self, request: &Request<K>) -> Result<Reply<K>, HostError> {
        self.request_with_tries(request, self.config.tries)
    }

    /// [`request`](Self::request) with `tries` tries (≥ 1) instead of the configured
    /// number: for a poll that a robot answers only once it is ready
    /// ([`outcome`](Self::outcome)).
    pub fn request_with_tries(
        &mut self,
        request: &Request<K>,
        tries: u32,
    ) -> Result<Reply<K>, HostError> {
        self.seq = self.seq.wrapping_add(1);
        let seq = self.seq;
        // A leading delimiter ends any partial frame noise left in the robot's decoder.
        let mut wire = [0u8; 1 + REQUEST_MAX_FRAME];
        let n = frame::encode(seq, request, &mut wire[1..])
            .map_err(|_| io::Error::new(ErrorKind::InvalidInput, "request does not fit a frame"))?;
        let wire = &wire[..1 + n];
        self.stats.requests += 1;
        let tries = tries.max(1);
        for attempt in 0..tries {
            if attempt > 0 {
                self.stats.resends += 1;
            }
            self.io.write_all(wire)?;
            self.io.flush()?;
            self.stats.frames_sent += 1;
            let deadline = self.clock.now() + self.config.reply_timeout;
            match self.await_reply(seq, deadline)? {
                TryEnd::Reply(reply) => {
                    self.stats.replies += 1;
                    return Ok(reply);
                }
                TryEnd::Damaged => self.stats.early_resends += 1,
                TryEnd::TimedOut => self.stats.timeouts += 1,
            }
        }
        self.stats.give_ups += 1;
        Err(HostError::Timeout { seq, tries })
    }

    /// Reads until the reply for `seq`, a sign the exchange was damaged, or the
    /// deadline (at least one read). Signs of damage in bytes received before this
    /// try was sent are stale (they may be about an earlier copy): they are counted,
    /// but do not end the try.
    fn await_reply(&mut self, seq: u16, deadline: Duration) -> Result<TryEnd<K>, HostError> {
        let mut read = false;
        loop {
            match self.take_buffered(Some(seq)) {
                Buffered::Reply(reply) => return Ok(TryEnd::Reply(reply)),
                Buffered::Damaged if read => return Ok(TryEnd::Damaged),
                // Stale: decode the rest of what is buffered before reading more.
                Buffered::Damaged => continue,
                Buffered::Nothing => {}
            }
            if let Some(err) = self.peer.take() {
                return Err(err);
            }
            if read && self.clock.now() >= deadline {
                return Ok(TryEnd::TimedOut);
            }
            self.read_more()?;
            read = true;
        }
    }

    /// Decodes buffered bytes up to the reply for `seq`, or up to the first sign of a
    /// damaged exchange (counting everything else); with `None`, decodes them all.
    fn take_buffered(&mut self, seq: Option<u16>) -> Buffered<K> {
        let mut damaged = false;
        while self.rx_pos < self.rx_len && !damaged {
            let pending = self.rx.get(self.rx_pos..self.rx_len).unwrap_or(&[]);
            let (taken, event) = self.decoder.push(pending);
            self.rx_pos += taken;
            match event {
                Some(Ok(frame)) => {
                    self.stats.frames_ok += 1;
                    if matches!(frame.message, Reply::Garbled) {
                        self.stats.garbled += 1;
                        damaged = seq.is_some();
                    } else if Some(frame.seq) == seq {
                        return Buffered::Reply(frame.message);
                    } else {
                        self.stats.stale += 1;
                    }
                }
                Some(Err(err)) => {
                    self.record(&err);
                    // A robot of another version or task answers in its own framing;
                    // its header (whose first bytes every version keeps) says which.
                    let peer = match err {
                        FrameError::WrongVersion { got, seq: s } if Some(s) == seq => {
                            Some(HostError::Version { robot: got })
                        }
                        FrameError::WrongTask { got, seq: s } if Some(s) == seq => {
                            Some(HostError::Task {
                                robot: got,
                                host: K::ID,
                            })
                        }
                        _ => None,
                    };
                    if peer.is_some() {
                        self.peer = peer;
                        return Buffered::Nothing;
                    }
                    damaged = seq.is_some() && err.seq().is_none();
                }
                None => {}
            }
        }
        if damaged {
            Buffered::Damaged
        } else {
            Buffered::Nothing
        }
    }

    /// One read into the buffer; `false` when the transport had nothing (timeout).
    fn read_more(&mut self) -> Result<bool, HostError> {
        match self.io.read(&mut self.rx) {
            Ok(0) => Err(HostError::Closed),
            Ok(n) => {
                self.rx_pos = 0;
                self.rx_len = n.min(self.rx.len());
                Ok(true)
            }
            Err(e)
                if matches!(
                    e.kind(),
                    ErrorKind::WouldBlock | ErrorKind::TimedOut | ErrorKind::Interrupted
                ) =>
            {
                Ok(false)
            }
            Err(e) => Err(HostError::Io(e)),
        }
    }

    /// Counts and drops every frame already received or arriving before the transport
    /// reports nothing more (one read timeout): late answers to earlier requests.
    /// Useful before a new session, and to settle the counters at the end of a run.
    pub fn drain_input(&mut self) -> Result<(), HostError> {
        loop {
            self.take_buffered(None);
            if !self.read_more()? {
                return Ok(());
            }
        }
    }

    fn record(&mut self, err: &FrameError) {
        self.stats.frame_errors.record(err);
    }

    /// Sends `request` and turns a refusal into [`HostError::Refused`].
    fn call(&mut self, request: Request<K>) -> Result<(Request<K>, Reply<K>), HostError> {
        match self.request(&request)? {
            Reply::Refused(code) => Err(HostError::Refused(code)),
            reply => Ok((request, reply)),
        }
    }

    /// Opens a session (do this first, and after either side restarts).
    pub fn hello(&mut self) -> Result<HelloAck, HostError> {
        match self.call(Request::Hello {
            version: PROTOCOL_VERSION,
        })? {
            (_, Reply::HelloAck(ack)) if ack.version == PROTOCOL_VERSION => Ok(ack),
            (_, Reply::HelloAck(ack)) => Err(HostError::Version { robot: ack.version }),
            (request, reply) => Err(HostError::unexpected(request, reply)),
        }
    }

    /// Begins trial `trial`.
    pub fn begin_trial(&mut self, trial: u32) -> Result<(), HostError> {
        match self.call(Request::BeginTrial { trial })? {
            (_, Reply::TrialBegun { trial: t }) if t == trial => Ok(()),
            (request, reply) => Err(HostError::unexpected(request, reply)),
        }
    }

    /// Sends the observation of step `step` and returns what the robot did.
    pub fn step(
        &mut self,
        step: u32,
        observation: K::Observation,
    ) -> Result<StepAction<K>, HostError> {
        match self.call(Request::Observe { step, observation })? {
            (_, Reply::Step { step: s, action }) if s == step => Ok(action),
            (request, reply) => Err(HostError::unexpected(request, reply)),
        }
    }

    /// Ends trial `trial` after `steps` steps with the arena's `result`.
    pub fn end_trial(
        &mut self,
        trial: u32,
        steps: u32,
        result: TrialResult<K>,
    ) -> Result<TrialEndAck, HostError> {
        match self.call(Request::EndTrial {
            trial,
            steps,
            result,
        })? {
            (_, Reply::TrialEnded(ack)) if ack.trial == trial => Ok(ack),
            (request, reply) => Err(HostError::unexpected(request, reply)),
        }
    }

    /// Begins a lifetime of `controller`, its generator seeded with `seed`, with a
    /// reward window of `window` trials and trials of at most `limits`' t_m steps;
    /// checks the robot built what was asked.
    pub fn begin_lifetime(
        &mut self,
        controller: ControllerKind,
        seed: u64,
        window: u32,
        limits: &TrialLimits,
    ) -> Result<LifetimeAck, HostError> {
        let max_steps = limits.max_steps();
        match self.call(Request::BeginLifetime {
            controller,
            seed,
            window,
            max_steps,
        })? {
            (_, Reply::LifetimeBegun(ack))
                if ack.controller == controller
                    && ack.seed == seed
                    && ack.window == window
                    && ack.max_steps == max_steps =>
            {
                Ok(ack)
            }
            (request, reply) => Err(HostError::unexpected(request, reply)),
        }
    }

    /// Abandons trial `trial`: the robot ends it without learning. A robot not in
    /// that trial refuses ([`Refusal::NotInTrial`]), which also means nothing of it
    /// will be learned.
    pub fn abandon_trial(&mut self, trial: u32) -> Result<(), HostError> {
        match self.call(Request::AbandonTrial { trial })? {
            (_, Reply::TrialAbandoned { trial: t }) if t == trial => Ok(()),
            (request, reply) => Err(HostError::unexpected(request, reply)),
        }
    }

    /// How trial `trial` ended on a robot with its own body
    /// ([`operator`](crate::operator)): polls with [`Request::Outcome`] (one sequence
    /// number, resent every [`HostConfig::reply_timeout`]) for up to `patience`, since
    /// the robot reads the link only once the trial is over from its side. Gives up
    /// with [`HostError::Timeout`] after `patience` (at least one try).
    pub fn outcome(&mut self, trial: u32, patience: Duration) -> Result<TrialReport<K>, HostError> {
        let per_try = self.config.reply_timeout.max(Duration::from_millis(1));
        let tries = u32::try_from(patience.as_nanos().div_ceil(per_try.as_nanos()))
            .unwrap_or(u32::MAX)
            .max(1);
        let request = Request::Outcome { trial };
        match self.request_with_tries(&request, tries)? {
            Reply::Outcome { trial: t, report } if t == trial => Ok(report),
            Reply::Refused(code) => Err(HostError::Refused(code)),
            reply => Err(HostError::unexpected(request, reply)),
        }
    }

    /// The robot's status.
    pub fn status(&mut self) -> Result<Status, HostError> {
        match self.call(Request::Status)? {
            (_, Reply::Status(status)) => Ok(status),
            (request, reply) => Err(HostError::unexpected(request, reply)),
        }
    }

    /// Ends the session; the robot stops its wheels.
    pub fn stop(&mut self) -> Result<(), HostError> {
        match self.call(Request::Stop)? {
            (_, Reply::Stopped) => Ok(()),
            (request, reply) => Err(HostError::unexpected(request, reply)),
        }
    }

    /// What the host counted so far.
    pub fn stats(&self) -> &HostStats {
        &self.stats
    }

    /// The transport.
    pub fn transport_mut(&mut self) -> &mut T {
        &mut self.io
    }

    /// The transport, to read its own counters.
    pub fn transport(&self) -> &T {
        &self.io
    }

    /// Gives the transport back.
    pub fn into_inner(self) -> T {
        self.io
    }
}
