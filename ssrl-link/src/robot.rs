//! The robot's end: [`Link`], a small blocking helper over any `embedded-io` 0.7
//! `Read + Write` byte stream (a UART, a USB CDC port, a test buffer).
//!
//! The firmware asks [`Link::recv`] for the next request and answers it with
//! [`Link::reply`]. Everything that is the link's business happens inside `recv`:
//! a damaged frame is answered with [`Reply::Garbled`] (the host resends at once),
//! a repeated request is answered again from the cached reply without reaching the
//! application (so an update is never applied twice), `Hello` is answered and opens
//! a session, and well-checked frames the robot cannot take (another version, an
//! unknown kind, no session) are refused with a [`Refusal`].
//!
//! The control loop's HAL over the link — which seam waits for which request and
//! answers it how — is [`brain`](crate::brain), built on this.
//!
//! ```
//! use ssrl_link::frame::{self, ReplyDecoder, REQUEST_MAX_FRAME};
//! use ssrl_link::paper::{Paper, Reply, Request};
//! use ssrl_link::{Duplex, Link, PROTOCOL_VERSION};
//!
//! // What a host sends: Hello (seq 1), then a trial begin (seq 2).
//! let mut wire = [0u8; 2 * REQUEST_MAX_FRAME];
//! let n = frame::encode(1, &Request::Hello { version: PROTOCOL_VERSION }, &mut wire).unwrap();
//! let m = frame::encode(2, &Request::BeginTrial { trial: 0 }, &mut wire[n..]).unwrap();
//! let mut out = [0u8; 64];
//! let mut link = Link::<Paper, _>::new(Duplex { rx: &wire[..n + m], tx: &mut out[..] });
//!
//! // The Hello is answered by the link itself; the application sees it and the next request.
//! assert_eq!(link.recv().unwrap(), Request::Hello { version: PROTOCOL_VERSION });
//! assert_eq!(link.recv().unwrap(), Request::BeginTrial { trial: 0 });
//! link.reply(&Reply::TrialBegun { trial: 0 }).unwrap();
//! assert_eq!(link.stats().frames_sent, 2);
//!
//! // The two answers, as the host decodes them.
//! drop(link);
//! let replies: Vec<_> = ReplyDecoder::<Paper>::new().frames(&out).filter_map(Result::ok).collect();
//! assert_eq!(replies[0].seq, 1);
//! assert!(matches!(replies[0].message, Reply::HelloAck(_)));
//! assert_eq!((replies[1].seq, &replies[1].message), (2, &Reply::TrialBegun { trial: 0 }));
//! ```

use embedded_io::{ErrorType, Read, Write};

use crate::frame::{self, Fits, FrameError, REPLY_MAX_FRAME, RequestDecoder};
use crate::message::{HelloAck, LinkCounters, LinkTask, PROTOCOL_VERSION, Refusal, Reply, Request};
use crate::stats::FrameErrorCounts;

/// Bytes read from the transport per call.
const RX_CHUNK: usize = 16;
/// Room for a refusal frame (13 bytes).
const REFUSAL_FRAME: usize = 16;

/// Why the link could not go on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LinkError<E> {
    /// The transport failed.
    Io(E),
    /// The transport reported end of stream (`read` returned 0).
    Closed,
    /// The transport accepted no bytes (`write` returned 0).
    WriteZero,
    /// [`Link::reply`] with no request waiting for an answer.
    NothingToAnswer,
}

/// What the link counted; each counter saturates instead of wrapping.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LinkStats {
    /// Frames that passed every check.
    pub frames_ok: u32,
    /// Frames refused by the decoder, by reason.
    pub frame_errors: FrameErrorCounts,
    /// Requests handed to the application.
    pub delivered: u32,
    /// Repeated requests answered again from the cache.
    pub duplicates: u32,
    /// Requests older than the last one, dropped unanswered.
    pub stale: u32,
    /// Requests whose sequence number skipped ahead (the host gave one up).
    pub gaps: u32,
    /// Sessions opened by a Hello.
    pub sessions: u32,
    /// Refusals the link sent by itself (bad version, unknown kind, no session,
    /// unanswered).
    pub refusals: u32,
    /// Reply frames written, repeats included.
    pub frames_sent: u32,
    /// [`Reply::Garbled`] sent, one per damaged frame.
    pub garbled: u32,
}

impl LinkStats {
    /// The counters a [`Status`](crate::Status) reply carries.
    pub fn counters(&self) -> LinkCounters {
        LinkCounters {
            frames_ok: self.frames_ok,
            frames_refused: self.frame_errors.total(),
            duplicates: self.duplicates,
            garbled_sent: self.garbled,
        }
    }
}

/// The sequence state of an open session.
#[derive(Clone, Copy, Debug)]
struct Session {
    /// The newest request's sequence number.
    last_seq: u16,
    /// Whether that request has been answered (its reply is in the cache).
    answered: bool,
    /// Whether that request was the Hello (a repeated Hello is then a resend).
    last_was_hello: bool,
}

/// The robot's end of the link for task `K` over a transport `T` (see the
/// [module docs](self)).
///
/// Memory: about 265 bytes besides `T` on a 32-bit target (a 48-byte request
/// buffer, a 92-byte reply cache, a 16-byte read buffer, 76 bytes of counters; 280
/// on a 64-bit host; 264 before protocol 5's larger status), no allocation, the same for every task; a call adds a 16-byte
/// refusal buffer on the stack.
pub struct Link<K: LinkTask, T> {
    io: T,
    decoder: RequestDecoder<K>,
    rx: [u8; RX_CHUNK],
    rx_pos: usize,
    rx_len: usize,
    cache: [u8; REPLY_MAX_FRAME],
    cache_len: usize,
    session: Option<Session>,
    stats: LinkStats,
}

/// Adds one, saturating.
fn bump(counter: &mut u32) {
    *counter = counter.saturating_add(1);
}

impl<K: LinkTask, T: Read + Write> Link<K, T> {
    /// A link with no session yet: every request but `Hello` is refused with
    /// [`Refusal::NoSession`] until the host says Hello.
    pub fn new(io: T) -> Self {
        let () = Fits::<K>::CHECK;
        Link {
            io,
            decoder: RequestDecoder::new(),
            rx: [0; RX_CHUNK],
            rx_pos: 0,
            rx_len: 0,
            cache: [0; REPLY_MAX_FRAME],
            cache_len: 0,
            session: None,
            stats: LinkStats::default(),
        }
    }

    /// Blocks until the next new request and returns it; the application answers it
    /// with [`reply`](Self::reply) before it calls `recv` again (if it does not, the
    /// link answers [`Refusal::Unanswered`] for it).
    ///
    /// [`Request::Hello`] is returned too, already answered with a [`HelloAck`]: it
    /// tells the application that a (new) host session began, so a trial in progress
    /// is abandoned. Do not `reply` to it.
    pub fn recv(&mut self) -> Result<Request<K>, LinkError<T::Error>> {
        if let Some(session) = self.session
            && !session.answered
        {
            bump(&mut self.stats.refusals);
            self.reply(&Reply::Refused(Refusal::Unanswered))?;
        }
        loop {
            if self.rx_pos >= self.rx_len {
                let n = self.io.read(&mut self.rx).map_err(LinkError::Io)?;
                if n == 0 {
                    return Err(LinkError::Closed);
                }
                self.rx_pos = 0;
                self.rx_len = n.min(RX_CHUNK);
            }
            let pending = self.rx.get(self.rx_pos..self.rx_len).unwrap_or(&[]);
            let (taken, event) = self.decoder.push(pending);
            self.rx_pos += taken;
            let Some(event) = event else { continue };
            match event {
                Ok(frame) => {
                    bump(&mut self.stats.frames_ok);
                    if let Some(request) = self.accept(frame.seq, frame.message)? {
                        return Ok(request);
                    }
                }
                Err(err) => {
                    self.stats.frame_errors.record(&err);
                    self.refuse_bad_frame(err)?;
                }
            }
        }
    }

    /// Decides what a sound request is: new (returned), repeated, stale, or one the
    /// link answers itself.
    fn accept(
        &mut self,
        seq: u16,
        request: Request<K>,
    ) -> Result<Option<Request<K>>, LinkError<T::Error>> {
        if let Request::Hello { version } = request {
            if let Some(s) = self.session
                && s.last_seq == seq
                && s.last_was_hello
                && s.answered
            {
                bump(&mut self.stats.duplicates);
                self.resend_cached()?;
                return Ok(None);
            }
            if version != PROTOCOL_VERSION {
                return self
                    .refuse_outside(seq, Refusal::UnsupportedVersion)
                    .map(|()| None);
            }
            bump(&mut self.stats.sessions);
            bump(&mut self.stats.delivered);
            self.session = Some(Session {
                last_seq: seq,
                answered: true,
                last_was_hello: true,
            });
            self.answer(
                seq,
                &Reply::<K>::HelloAck(HelloAck {
                    version: PROTOCOL_VERSION,
                    task: K::ID,
                }),
            )?;
            return Ok(Some(request));
        }
        let Some(session) = self.session else {
            return self.refuse_outside(seq, Refusal::NoSession).map(|()| None);
        };
        // Serial-number arithmetic (RFC 1982): ahead by 1 ..= 32767 is new.
        let ahead = seq.wrapping_sub(session.last_seq) as i16;
        if ahead == 0 {
            bump(&mut self.stats.duplicates);
            self.resend_cached()?;
            Ok(None)
        } else if ahead < 0 {
            bump(&mut self.stats.stale);
            Ok(None)
        } else {
            if ahead > 1 {
                bump(&mut self.stats.gaps);
            }
            bump(&mut self.stats.delivered);
            self.session = Some(Session {
                last_seq: seq,
                answered: false,
                last_was_hello: false,
            });
            Ok(Some(request))
        }
    }

    /// Answers a frame that passed the CRC but cannot be taken with a refusal for its
    /// sequence number; answers a damaged one (whose number cannot be trusted) with
    /// [`Reply::Garbled`], so the host resends at once; an echo gets nothing.
    fn refuse_bad_frame(&mut self, err: FrameError) -> Result<(), LinkError<T::Error>> {
        let code = match err {
            FrameError::WrongVersion { .. } => Refusal::UnsupportedVersion,
            FrameError::UnknownMessage { .. } => Refusal::UnknownRequest,
            FrameError::WrongTask { .. } => Refusal::WrongTask,
            FrameError::Malformed { .. } | FrameError::NonCanonical { .. } => {
                Refusal::MalformedRequest
            }
            FrameError::TooLong
            | FrameError::BadCobs
            | FrameError::TooShort
            | FrameError::BadCrc => return self.send_garbled(),
            // An echo of a reply (a loop-back line): nobody to answer.
            FrameError::WrongDirection { .. } => return Ok(()),
        };
        match err.seq() {
            Some(seq) => self.refuse_outside(seq, code),
            None => Ok(()),
        }
    }

    /// Sends [`Reply::Garbled`] with the session's last sequence number, without
    /// touching the reply cache.
    fn send_garbled(&mut self) -> Result<(), LinkError<T::Error>> {
        bump(&mut self.stats.garbled);
        let seq = self.session.map_or(0, |s| s.last_seq);
        let mut frame = [0u8; REFUSAL_FRAME];
        let n = frame::encode(seq, &Reply::<K>::Garbled, &mut frame).unwrap_or(0);
        self.write_frame(n, Some(&frame))
    }

    /// Refuses a frame that is not the session's next request, without touching the
    /// reply cache (which keeps answering repeats of the last request).
    fn refuse_outside(&mut self, seq: u16, code: Refusal) -> Result<(), LinkError<T::Error>> {
        bump(&mut self.stats.refusals);
        let mut frame = [0u8; REFUSAL_FRAME];
        let n = frame::encode(seq, &Reply::<K>::Refused(code), &mut frame).unwrap_or(0);
        self.write_frame(n, Some(&frame))
    }

    /// Answers the request [`recv`](Self::recv) returned last; the reply is cached so
    /// a repeat of the request is answered the same without the application.
    pub fn reply(&mut self, reply: &Reply<K>) -> Result<(), LinkError<T::Error>> {
        match self.session {
            Some(session) if !session.answered => {
                self.session = Some(Session {
                    answered: true,
                    ..session
                });
                self.answer(session.last_seq, reply)
            }
            _ => Err(LinkError::NothingToAnswer),
        }
    }

    /// Answers with a refusal: shorthand for `reply(&Reply::Refused(code))`.
    pub fn refuse(&mut self, code: Refusal) -> Result<(), LinkError<T::Error>> {
        self.reply(&Reply::Refused(code))
    }

    /// Encodes `reply` for `seq` into the cache and sends it.
    fn answer(&mut self, seq: u16, reply: &Reply<K>) -> Result<(), LinkError<T::Error>> {
        // Every reply fits REPLY_MAX_FRAME (the crate's tests check the largest); should
        // one not, a refusal goes out instead, and that always fits.
        self.cache_len = match frame::encode(seq, reply, &mut self.cache) {
            Ok(n) => n,
            Err(_) => frame::encode(
                seq,
                &Reply::<K>::Refused(Refusal::Unsupported),
                &mut self.cache,
            )
            .unwrap_or(0),
        };
        self.resend_cached()
    }

    /// Writes the cached reply frame.
    fn resend_cached(&mut self) -> Result<(), LinkError<T::Error>> {
        self.write_frame(self.cache_len, None)
    }

    /// Writes the first `len` bytes of `frame`, or of the cache when `None`.
    fn write_frame(&mut self, len: usize, frame: Option<&[u8]>) -> Result<(), LinkError<T::Error>> {
        let frame = frame.unwrap_or(&self.cache);
        let mut rest = frame.get(..len).unwrap_or(&[]);
        while !rest.is_empty() {
            match self.io.write(rest) {
                Ok(0) => return Err(LinkError::WriteZero),
                Ok(n) => rest = rest.get(n..).unwrap_or(&[]),
                Err(e) => return Err(LinkError::Io(e)),
            }
        }
        self.io.flush().map_err(LinkError::Io)?;
        bump(&mut self.stats.frames_sent);
        Ok(())
    }

    /// What the link counted so far.
    pub fn stats(&self) -> &LinkStats {
        &self.stats
    }

    /// The transport, e.g. to read its own counters.
    pub fn transport(&self) -> &T {
        &self.io
    }

    /// The transport, e.g. to reconfigure the UART.
    pub fn transport_mut(&mut self) -> &mut T {
        &mut self.io
    }

    /// Gives the transport back.
    pub fn into_inner(self) -> T {
        self.io
    }
}

/// A transport made of a read half and a write half, as a HAL's split UART gives
/// them (`serial.split()`), or a byte slice and a buffer in a test.
#[derive(Debug)]
pub struct Duplex<R, W> {
    /// Where requests come from.
    pub rx: R,
    /// Where replies go.
    pub tx: W,
}

/// The error of a [`Duplex`]: which half failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DuplexError<R, W> {
    /// The read half.
    Read(R),
    /// The write half.
    Write(W),
}

impl<R: core::fmt::Debug, W: core::fmt::Debug> core::fmt::Display for DuplexError<R, W> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            DuplexError::Read(e) => write!(f, "read half: {e:?}"),
            DuplexError::Write(e) => write!(f, "write half: {e:?}"),
        }
    }
}

impl<R: core::fmt::Debug, W: core::fmt::Debug> core::error::Error for DuplexError<R, W> {}

impl<R: embedded_io::Error, W: embedded_io::Error> embedded_io::Error for DuplexError<R, W> {
    fn kind(&self) -> embedded_io::ErrorKind {
        match self {
            DuplexError::Read(e) => e.kind(),
            DuplexError::Write(e) => e.kind(),
        }
    }
}

impl<R: ErrorType, W: ErrorType> ErrorType for Duplex<R, W> {
    type Error = DuplexError<R::Error, W::Error>;
}

impl<R: Read, W: ErrorType> Read for Duplex<R, W> {
    fn read(&mut self, buf: &mut [u8]) -> Result<usize, Self::Error> {
        self.rx.read(buf).map_err(DuplexError::Read)
    }
}

impl<R: ErrorType, W: Write> Write for Duplex<R, W> {
    fn write(&mut self, buf: &[u8]) -> Result<usize, Self::Error> {
        self.tx.write(buf).map_err(DuplexError::Write)
    }

    fn flush(&mut self) -> Result<(), Self::Error> {
        self.tx.flush().map_err(DuplexError::Write)
    }
}
