//! Framing: a message with its header and CRC, COBS-stuffed, ended by `0x00`.
//!
//! ```text
//! payload = version:u8 | direction:u8 | task:u8 | seq:u16 LE | postcard(message) | crc32c(everything before):u32 LE
//! frame   = COBS(payload) | 0x00
//! ```
//!
//! The [`Decoder`] takes bytes one at a time ([`Decoder::feed`]) or in chunks
//! ([`Decoder::push`], [`Decoder::frames`]) into a fixed buffer and yields a
//! [`Frame`] or a typed [`FrameError`] at each delimiter. Every `0x00` byte ends
//! whatever came before it, so after garbage, a lost byte or an overflow the decoder
//! is back in step at the next delimiter. Nothing on this path allocates, formats or
//! panics, whatever the bytes.
//!
//! ```
//! use ssrl_link::frame::{self, Decoder, REQUEST_MAX_FRAME};
//! use ssrl_link::paper::Request;
//! use ssrl_link::REQUEST_MAX_PAYLOAD;
//!
//! let mut wire = [0u8; REQUEST_MAX_FRAME];
//! let n = frame::encode(7, &Request::BeginTrial { trial: 3 }, &mut wire).unwrap();
//!
//! let mut decoder = Decoder::<Request, REQUEST_MAX_PAYLOAD>::new();
//! let mut got = None;
//! for &byte in b"\x13\x37garbage\x00".iter().chain(&wire[..n]) {
//!     if let Some(Ok(frame)) = decoder.feed(byte) {
//!         got = Some(frame);
//!     }
//! }
//! let frame = got.unwrap();
//! assert_eq!((frame.seq, frame.message), (7, Request::BeginTrial { trial: 3 }));
//! ```

use core::marker::PhantomData;

use crc::{CRC_32_ISCSI, Crc, Digest};
use postcard::ser_flavors::Flavor;

use crate::message::LinkTask;
use crate::message::{Message, PROTOCOL_VERSION, Reply, Request};

/// The frame check: CRC-32C (Castagnoli, as iSCSI, SCTP and ext4 use), table-driven
/// (a 1 KiB table in flash). See the [crate docs](crate#integrity) for why 32 bits
/// and why this polynomial.
pub static CRC32C: Crc<u32> = Crc::<u32>::new(&CRC_32_ISCSI);

/// Bytes before the message: version, direction, task, sequence number.
pub const HEADER_BYTES: usize = 5;
/// Bytes of the CRC at the end of the payload.
pub const CRC_BYTES: usize = 4;
/// The shortest payload a frame can have: header, a one-byte message tag, CRC.
pub const MIN_PAYLOAD: usize = HEADER_BYTES + 1 + CRC_BYTES;

/// The largest payload (decoded bytes, header and CRC included) of a [`Request`] of
/// any task; the robot's decoder buffer, the same for every task so it stays fixed.
/// The largest request, the obstacle task's `Observe` (eight `f32` readings and the
/// contact flag), takes 48; the paper's camera line 30. A task whose requests would
/// not fit fails to compile ([`request_payload`]).
pub const REQUEST_MAX_PAYLOAD: usize = 48;
/// The largest payload of a [`Reply`] of any task; the host's decoder buffer and the
/// robot's reply cache. The largest reply, a [`Status`](crate::Status) with every
/// counter at its widest and its last trial end's acknowledgement, takes 90 (73
/// before protocol 5 added that acknowledgement).
pub const REPLY_MAX_PAYLOAD: usize = 90;
/// Room one encoded request needs: COBS adds one byte per 254, plus the delimiter.
pub const REQUEST_MAX_FRAME: usize = max_frame(REQUEST_MAX_PAYLOAD);
/// Room one encoded reply needs.
pub const REPLY_MAX_FRAME: usize = max_frame(REPLY_MAX_PAYLOAD);

/// The largest payload of a message of kind `M`: header, body, CRC.
pub const fn payload<M: Message>() -> usize {
    HEADER_BYTES + M::MAX_BODY + CRC_BYTES
}

/// The largest request payload of task `K`.
pub const fn request_payload<K: LinkTask>() -> usize {
    payload::<Request<K>>()
}

/// The largest reply payload of task `K`.
pub const fn reply_payload<K: LinkTask>() -> usize {
    payload::<Reply<K>>()
}

/// Task `K`'s messages fit the fixed buffers: evaluated (at compile time) by every
/// end built for `K`, so a task whose messages would overflow a buffer does not
/// compile.
pub(crate) struct Fits<K>(PhantomData<K>);

impl<K: LinkTask> Fits<K> {
    pub(crate) const CHECK: () = assert!(
        request_payload::<K>() <= REQUEST_MAX_PAYLOAD && reply_payload::<K>() <= REPLY_MAX_PAYLOAD,
        "a task's largest request and reply fit REQUEST_MAX_PAYLOAD and REPLY_MAX_PAYLOAD"
    );
}

/// The longest payload a decoder may buffer. At most 253 payload bytes COBS-encode to
/// at most 254 bytes, so no valid frame holds a 0xFF code byte, and every payload has
/// exactly one encoding: a frame is accepted only as the very bytes the encoder
/// writes for it.
pub const MAX_DECODER_PAYLOAD: usize = 253;

/// The room a payload of `payload` bytes needs on the wire.
pub const fn max_frame(payload: usize) -> usize {
    cobs::max_encoding_length(payload) + 1
}

/// A decoded frame: a message and its sequence number.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame<M> {
    /// The sequence number: a request's, or in a reply the request's it answers.
    pub seq: u16,
    /// The message.
    pub message: M,
}

/// Why a frame was refused. Variants with a `seq` passed the CRC, so their header
/// can be trusted and a robot can answer them with a refusal.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FrameError {
    /// More bytes than the decoder's buffer before a delimiter; they were dropped.
    TooLong,
    /// The bytes are not valid COBS (a code byte points past the delimiter).
    BadCobs,
    /// Fewer payload bytes than a header, a tag and a CRC.
    TooShort,
    /// The CRC does not match: the frame was corrupted.
    BadCrc,
    /// Another protocol version.
    WrongVersion {
        /// The version byte received.
        got: u8,
        /// Its sequence number.
        seq: u16,
    },
    /// A frame travelling the other way (an echo of one's own frame).
    WrongDirection {
        /// The direction byte received.
        got: u8,
        /// Its sequence number.
        seq: u16,
    },
    /// A frame of another task (its task byte is not this decoder's
    /// [`LinkTask::ID`]): never decoded as this task's message.
    WrongTask {
        /// The task byte received.
        got: u8,
        /// Its sequence number.
        seq: u16,
    },
    /// A message tag this side does not know.
    UnknownMessage {
        /// The tag byte received.
        tag: u8,
        /// Its sequence number.
        seq: u16,
    },
    /// The body does not decode as the message (a bad field, missing bytes).
    Malformed {
        /// Its sequence number.
        seq: u16,
    },
    /// The body decodes but is not in canonical form (trailing bytes, an over-long
    /// varint): it is not what an encoder writes, so it is refused.
    NonCanonical {
        /// Its sequence number.
        seq: u16,
    },
}

impl FrameError {
    /// The sequence number of a frame that passed the CRC (its header is sound).
    pub fn seq(&self) -> Option<u16> {
        match *self {
            FrameError::WrongVersion { seq, .. }
            | FrameError::WrongDirection { seq, .. }
            | FrameError::WrongTask { seq, .. }
            | FrameError::UnknownMessage { seq, .. }
            | FrameError::Malformed { seq }
            | FrameError::NonCanonical { seq } => Some(seq),
            FrameError::TooLong
            | FrameError::BadCobs
            | FrameError::TooShort
            | FrameError::BadCrc => None,
        }
    }
}

/// Why a message could not be encoded.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum EncodeError {
    /// The output buffer is too small for the frame: give it
    /// [`REQUEST_MAX_FRAME`]/[`REPLY_MAX_FRAME`] bytes.
    BufferTooSmall,
}

/// Writes `message` with sequence number `seq` as one frame (delimiter included) into
/// `out`, returns the frame's length. Allocation-free, one pass: the message is
/// serialised straight through the CRC and the COBS stuffer.
///
/// ```
/// use ssrl_link::frame::{encode, EncodeError, REPLY_MAX_FRAME};
/// use ssrl_link::paper::Reply;
/// let mut out = [0u8; REPLY_MAX_FRAME];
/// let n = encode(1, &Reply::Stopped, &mut out).unwrap();
/// assert_eq!(n, 12); // 10 payload bytes, 1 COBS byte, 1 delimiter
/// assert_eq!(out[n - 1], 0);
/// assert!(out[..n - 1].iter().all(|&b| b != 0));
/// assert_eq!(encode(1, &Reply::Stopped, &mut out[..11]), Err(EncodeError::BufferTooSmall));
/// ```
pub fn encode<M: Message>(seq: u16, message: &M, out: &mut [u8]) -> Result<usize, EncodeError> {
    let mut sink = FrameSink {
        cobs: cobs::CobsEncoder::new(out),
        crc: CRC32C.digest(),
    };
    let [lo, hi] = seq.to_le_bytes();
    sink.try_extend(&[PROTOCOL_VERSION, M::DIRECTION as u8, M::TASK, lo, hi])
        .map_err(|_| EncodeError::BufferTooSmall)?;
    let len =
        postcard::serialize_with_flavor(message, sink).map_err(|_| EncodeError::BufferTooSmall)?;
    // `CobsEncoder::finalize` skips its last code byte when that falls outside the
    // buffer; that byte lies before `len`, so `len < out.len()` proves it was written.
    *out.get_mut(len).ok_or(EncodeError::BufferTooSmall)? = 0;
    Ok(len + 1)
}

/// The encoder's postcard flavor: every byte goes into the CRC and the COBS encoder;
/// finishing appends the CRC and the delimiter.
struct FrameSink<'a> {
    cobs: cobs::CobsEncoder<'a>,
    crc: Digest<'static, u32>,
}

impl Flavor for FrameSink<'_> {
    type Output = usize;

    fn try_extend(&mut self, data: &[u8]) -> postcard::Result<()> {
        self.crc.update(data);
        self.cobs
            .push(data)
            .map_err(|_| postcard::Error::SerializeBufferFull)
    }

    fn try_push(&mut self, data: u8) -> postcard::Result<()> {
        self.try_extend(&[data])
    }

    fn finalize(mut self) -> postcard::Result<usize> {
        let crc = self.crc.finalize().to_le_bytes();
        self.cobs
            .push(&crc)
            .map_err(|_| postcard::Error::SerializeBufferFull)?;
        Ok(self.cobs.finalize())
    }
}

/// A postcard flavor that writes nothing and compares: it checks the serialisation
/// of a decoded message against the bytes it was decoded from, byte by byte.
struct Compare<'a> {
    expected: &'a [u8],
    at: usize,
}

impl Flavor for Compare<'_> {
    type Output = bool;

    fn try_push(&mut self, data: u8) -> postcard::Result<()> {
        if self.expected.get(self.at) == Some(&data) {
            self.at += 1;
            Ok(())
        } else {
            Err(postcard::Error::SerializeBufferFull)
        }
    }

    fn finalize(self) -> postcard::Result<bool> {
        Ok(self.at == self.expected.len())
    }
}

/// Whether `message` serialises to exactly `body`.
fn is_canonical<M: Message>(message: &M, body: &[u8]) -> bool {
    postcard::serialize_with_flavor(
        message,
        Compare {
            expected: body,
            at: 0,
        },
    )
    .unwrap_or(false)
}

/// Checks a complete payload (COBS already undone) and decodes its message.
pub fn decode_payload<M: Message>(payload: &[u8]) -> Result<Frame<M>, FrameError> {
    if payload.len() < MIN_PAYLOAD {
        return Err(FrameError::TooShort);
    }
    let (checked, crc) = payload.split_at(payload.len() - CRC_BYTES);
    let crc = u32::from_le_bytes(crc.try_into().map_err(|_| FrameError::TooShort)?);
    if CRC32C.checksum(checked) != crc {
        return Err(FrameError::BadCrc);
    }
    let (header, body) = checked.split_at(HEADER_BYTES);
    let &[version, direction, task, lo, hi] = header else {
        return Err(FrameError::TooShort);
    };
    let seq = u16::from_le_bytes([lo, hi]);
    if version != PROTOCOL_VERSION {
        return Err(FrameError::WrongVersion { got: version, seq });
    }
    if direction != M::DIRECTION as u8 {
        return Err(FrameError::WrongDirection {
            got: direction,
            seq,
        });
    }
    if task != M::TASK {
        return Err(FrameError::WrongTask { got: task, seq });
    }
    // A tag below 128 is one varint byte; anything else is no tag this side knows.
    let tag = body.first().copied().ok_or(FrameError::TooShort)?;
    if tag >= M::VARIANTS {
        return Err(FrameError::UnknownMessage { tag, seq });
    }
    let (message, rest) =
        postcard::take_from_bytes::<M>(body).map_err(|_| FrameError::Malformed { seq })?;
    if !rest.is_empty() || !is_canonical(&message, body) {
        return Err(FrameError::NonCanonical { seq });
    }
    Ok(Frame { seq, message })
}

/// A streaming frame decoder over a fixed buffer of `N` payload bytes (no allocation),
/// for messages of kind `M` (a task's [`Request`] on the robot, its [`Reply`] on the
/// host).
///
/// It undoes COBS as the bytes arrive, so the buffer holds payload bytes only, and
/// checks the frame at its delimiter. `N` is at most [`MAX_DECODER_PAYLOAD`] (checked
/// at compile time); [`RequestDecoder`] and [`ReplyDecoder`] are the sizes the
/// protocol needs.
pub struct Decoder<M, const N: usize> {
    buf: [u8; N],
    len: usize,
    overflow: bool,
    cobs: cobs::DecoderState,
    _message: PhantomData<fn() -> M>,
}

/// The robot's decoder: task `K`'s requests, [`REQUEST_MAX_PAYLOAD`] bytes of buffer.
pub type RequestDecoder<K> = Decoder<Request<K>, REQUEST_MAX_PAYLOAD>;
/// The host's decoder: task `K`'s replies, [`REPLY_MAX_PAYLOAD`] bytes of buffer.
pub type ReplyDecoder<K> = Decoder<Reply<K>, REPLY_MAX_PAYLOAD>;

impl<M: Message, const N: usize> Default for Decoder<M, N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<M: Message, const N: usize> Decoder<M, N> {
    const FITS: () = assert!(
        N >= MIN_PAYLOAD && N <= MAX_DECODER_PAYLOAD,
        "a decoder holds MIN_PAYLOAD ..= MAX_DECODER_PAYLOAD bytes"
    );

    /// An empty decoder, waiting for a frame.
    pub fn new() -> Self {
        let () = Self::FITS;
        Decoder {
            buf: [0; N],
            len: 0,
            overflow: false,
            cobs: cobs::DecoderState::Idle,
            _message: PhantomData,
        }
    }

    /// Forgets any partial frame.
    pub fn reset(&mut self) {
        self.len = 0;
        self.overflow = false;
        self.cobs = cobs::DecoderState::Idle;
    }

    /// Takes one byte; at a delimiter that ends a non-empty frame, yields the frame or
    /// why it was refused. Empty frames (consecutive delimiters) yield nothing.
    pub fn feed(&mut self, byte: u8) -> Option<Result<Frame<M>, FrameError>> {
        match self.cobs.feed(byte) {
            Ok(cobs::DecodeResult::NoData) | Ok(cobs::DecodeResult::DataStart) => None,
            Ok(cobs::DecodeResult::DataContinue(data)) => {
                match self.buf.get_mut(self.len) {
                    Some(slot) if !self.overflow => {
                        *slot = data;
                        self.len += 1;
                    }
                    _ => self.overflow = true,
                }
                None
            }
            Ok(cobs::DecodeResult::DataComplete) => Some(self.finish(Ok(()))),
            // The state machine errs only at a 0x00, and is idle again after it.
            Err(_) => Some(self.finish(Err(FrameError::BadCobs))),
        }
    }

    /// Ends the current frame at its delimiter.
    fn finish(&mut self, cobs: Result<(), FrameError>) -> Result<Frame<M>, FrameError> {
        let result = if self.overflow {
            Err(FrameError::TooLong)
        } else {
            cobs.and_then(|()| decode_payload(self.buf.get(..self.len).unwrap_or(&[])))
        };
        self.len = 0;
        self.overflow = false;
        result
    }

    /// Takes bytes from `bytes` up to and including the first delimiter that yields
    /// something; returns how many it took and what they yielded. Call again with the
    /// rest (`&bytes[taken..]`).
    pub fn push(&mut self, bytes: &[u8]) -> (usize, Option<Result<Frame<M>, FrameError>>) {
        for (i, &byte) in bytes.iter().enumerate() {
            if let Some(event) = self.feed(byte) {
                return (i + 1, Some(event));
            }
        }
        (bytes.len(), None)
    }

    /// Every frame (or refusal) that `bytes` complete, in order; a partial frame at the
    /// end stays in the decoder for the next chunk.
    ///
    /// ```
    /// use ssrl_link::frame::{self, FrameError, ReplyDecoder, REPLY_MAX_FRAME};
    /// use ssrl_link::paper::{Paper, Reply};
    /// let mut wire = [0u8; 2 * REPLY_MAX_FRAME];
    /// let n = frame::encode(1, &Reply::Stopped, &mut wire).unwrap();
    /// let m = frame::encode(2, &Reply::Stopped, &mut wire[n..]).unwrap();
    /// wire[3] ^= 0x10; // corrupt the first frame
    /// let mut decoder = ReplyDecoder::<Paper>::new();
    /// let events: Vec<_> = decoder.frames(&wire[..n + m]).collect();
    /// assert_eq!(events.len(), 2);
    /// assert_eq!(events[0], Err(FrameError::BadCrc));
    /// assert_eq!(events[1].as_ref().unwrap().seq, 2);
    /// ```
    pub fn frames<'d, 'b>(&'d mut self, bytes: &'b [u8]) -> Frames<'d, 'b, M, N> {
        Frames {
            decoder: self,
            bytes,
        }
    }
}

/// The iterator of [`Decoder::frames`].
pub struct Frames<'d, 'b, M, const N: usize> {
    decoder: &'d mut Decoder<M, N>,
    bytes: &'b [u8],
}

impl<M: Message, const N: usize> Iterator for Frames<'_, '_, M, N> {
    type Item = Result<Frame<M>, FrameError>;

    fn next(&mut self) -> Option<Self::Item> {
        let (taken, event) = self.decoder.push(self.bytes);
        self.bytes = self.bytes.get(taken..).unwrap_or(&[]);
        event
    }
}
