//! The messages: what the host (body and arena) asks, and what the robot (brain) answers.
//!
//! Every request gets exactly one reply (stop-and-wait); the table in the
//! [crate docs](crate#protocol) says which reply answers which request. The types
//! here are plain data: encoding and checking are the [`frame`](crate::frame) layer's
//! job, sequence numbers the endpoints'.

use serde::{Deserialize, Serialize};
use ssrl_nostd::TrialEnd;
use ssrl_nostd::paper::vision::{CAMERA_PIXELS, CameraLine, LightColour, Pixel};

/// The protocol version this crate speaks. It is the first byte of every frame and
/// the field of [`Request::Hello`] and [`HelloAck`]; a peer speaking another version
/// is refused with [`Refusal::UnsupportedVersion`].
///
/// Version 2 added lifetimes ([`Request::BeginLifetime`]), abandoned trials
/// ([`Request::AbandonTrial`]), the robot's negative acknowledgement of a damaged
/// frame ([`Reply::Garbled`]) and the lifetime and link counters of [`Status`].
/// Version 3 added the operator's poll of a trial run by a robot with its own body
/// ([`Request::Outcome`], answered by [`Reply::Outcome`]: [`operator`](crate::operator)).
pub const PROTOCOL_VERSION: u8 = 3;

/// The most snapshot bytes one [`SnapshotChunk`] carries. 128 keeps a reply frame
/// under 160 bytes (a robot's RAM) while a 4 KiB learner state still takes only 32
/// round trips.
pub const MAX_CHUNK: usize = 128;

/// Bytes of a [`PackedLine`]: 60 pixels at 2 bits each.
pub const PACKED_LINE_BYTES: usize = CAMERA_PIXELS / 4;

/// serde's stand-in for [`LightColour`], which `ssrl-nostd` keeps free of serde: the
/// colour travels as its variant index (Red 0, Green 1, Blue 2), one byte.
#[derive(Serialize, Deserialize)]
#[serde(remote = "LightColour")]
enum LightColourDef {
    Red,
    Green,
    Blue,
}

/// A camera line of 60 classified pixels packed 2 bits each (15 bytes): pixel `i`
/// is bits `2·(i % 4) ..= 2·(i % 4) + 1` of byte `i / 4`, coded Background 0, Red 1,
/// Green 2, Blue 3. All four codes are pixels, so every 15-byte value is a valid line.
///
/// ```
/// use ssrl_link::PackedLine;
/// use ssrl_nostd::paper::vision::{Pixel, CAMERA_PIXELS};
///
/// let mut line = [Pixel::Background; CAMERA_PIXELS];
/// line[0] = Pixel::RED;
/// line[59] = Pixel::BLUE;
/// let packed = PackedLine::pack(&line);
/// assert_eq!(packed.0[0], 0b01);        // pixel 0: Red in the low bits of byte 0
/// assert_eq!(packed.0[14], 0b11 << 6);  // pixel 59: Blue in the high bits of byte 14
/// assert_eq!(packed.unpack(), line);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
pub struct PackedLine(pub [u8; PACKED_LINE_BYTES]);

impl PackedLine {
    /// Packs a line for the wire.
    pub fn pack(line: &CameraLine) -> PackedLine {
        let mut bytes = [0u8; PACKED_LINE_BYTES];
        for (byte, pixels) in bytes.iter_mut().zip(line.as_chunks::<4>().0) {
            *byte = pixels
                .iter()
                .enumerate()
                .fold(0, |acc, (k, &p)| acc | (pixel_code(p) << (2 * k)));
        }
        PackedLine(bytes)
    }

    /// Unpacks the line the sender packed.
    pub fn unpack(&self) -> CameraLine {
        let mut line = [Pixel::Background; CAMERA_PIXELS];
        for (pixels, &byte) in line.as_chunks_mut::<4>().0.iter_mut().zip(self.0.iter()) {
            for (k, pixel) in pixels.iter_mut().enumerate() {
                *pixel = code_pixel(byte >> (2 * k));
            }
        }
        line
    }
}

/// The 2-bit wire code of a pixel.
const fn pixel_code(pixel: Pixel) -> u8 {
    match pixel {
        Pixel::Background => 0,
        Pixel::Light(LightColour::Red) => 1,
        Pixel::Light(LightColour::Green) => 2,
        Pixel::Light(LightColour::Blue) => 3,
    }
}

/// The pixel of the low two bits of `code`.
const fn code_pixel(code: u8) -> Pixel {
    match code & 0b11 {
        0 => Pixel::Background,
        1 => Pixel::RED,
        2 => Pixel::GREEN,
        _ => Pixel::BLUE,
    }
}

/// Wheel speeds in the robot's unit, cm/s (the e-puck's Enki model clamps at ±12.8).
/// Floats travel bit-exactly (IEEE 754 binary32, little-endian), NaN included: the
/// receiver decides what a non-finite speed means ([`is_finite`](Self::is_finite)).
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct WheelSpeeds {
    /// The left wheel, cm/s, forward positive.
    pub left_cm_s: f32,
    /// The right wheel, cm/s, forward positive.
    pub right_cm_s: f32,
}

impl WheelSpeeds {
    /// Whether both speeds are finite numbers (a host refuses to drive on NaN).
    pub fn is_finite(&self) -> bool {
        self.left_cm_s.is_finite() && self.right_cm_s.is_finite()
    }
}

/// How a trial ended, as the arena saw it: what the robot needs to compute its reward
/// exactly as the host does, r = (t_m − t_c)/t_m · r_v or the timeout penalty.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum TrialResult {
    /// The robot reached the light of `colour`, whose raw reward is `raw_value` (r_v).
    Reached {
        /// The light's colour.
        #[serde(with = "LightColourDef")]
        colour: LightColour,
        /// Its raw reward r_v (paper: 0.9, 0.5 or 0.1).
        raw_value: f32,
    },
    /// No light within t_m steps.
    TimedOut,
}

impl TrialResult {
    /// The finished trial a task scores: this result after `steps` of `max_steps`
    /// steps (a timeout's steps do not change its reward).
    pub fn end(self, steps: u32, max_steps: u32) -> TrialEnd<LightColour, f32> {
        let reached = match self {
            TrialResult::Reached { colour, raw_value } => Some((colour, raw_value)),
            TrialResult::TimedOut => None,
        };
        TrialEnd {
            reached,
            steps,
            max_steps,
        }
    }
}

/// A request, host → robot.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Request {
    /// Opens a session: the robot forgets earlier sequence numbers and answers
    /// [`Reply::HelloAck`]. Sent first, and again after either side restarts.
    Hello {
        /// The host's [`PROTOCOL_VERSION`].
        version: u8,
    },
    /// A trial begins (the host has put the robot at its start pose).
    BeginTrial {
        /// The trial's index in the lifetime, from 0.
        trial: u32,
    },
    /// The camera frame of control step `step` of the current trial.
    Camera {
        /// t, from 0 in each trial.
        step: u32,
        /// The 60 classified pixels.
        line: PackedLine,
    },
    /// The trial is over: the arena's verdict, so the robot can compute the reward
    /// and update its learner.
    EndTrial {
        /// The trial's index, as in its [`BeginTrial`](Request::BeginTrial).
        trial: u32,
        /// t_c: control steps the robot took (t_m on a timeout).
        steps: u32,
        /// The light reached and its r_v, or the timeout.
        result: TrialResult,
    },
    /// Asks for [`Reply::Status`].
    Status,
    /// Asks for the snapshot chunk starting at `offset` (the learner state, opaque).
    Snapshot {
        /// Byte offset into the snapshot.
        offset: u32,
        /// The most bytes wanted (the robot sends at most this, and at most its
        /// [`HelloAck::max_chunk`]): short chunks get through a noisy line.
        max_len: u16,
    },
    /// The session ends: the robot stops its wheels and answers [`Reply::Stopped`].
    Stop,
    /// A lifetime begins: the robot builds a fresh controller of kind `controller`
    /// from a generator seeded with `seed` (the learner draws its μ from it first,
    /// then every weight sample), and answers [`Reply::LifetimeBegun`]. Trials are
    /// then numbered from 0 again. The learner's other parameters are the robot's
    /// (the paper's, `Config::PAPER`).
    BeginLifetime {
        /// Which controller the lifetime runs.
        controller: ControllerKind,
        /// The controller generator's seed.
        #[serde(with = "postcard::fixint::le")]
        seed: u64,
        /// The learner's reward-window length in trials (1 ..= the robot's capacity;
        /// the paper: 20 % of the lifetime). The random control ignores it.
        window: u32,
    },
    /// The host gives the trial under way up (it could not complete it: a request
    /// went unanswered): the robot ends the trial without touching its controller's
    /// learned state and answers [`Reply::TrialAbandoned`]. The host may then begin
    /// the same trial index again.
    AbandonTrial {
        /// The trial to abandon, as in its [`BeginTrial`](Request::BeginTrial).
        trial: u32,
    },
    /// The operator's poll of a trial a robot runs with its own body
    /// ([`operator`](crate::operator)): how did trial `trial` end? The robot reads the
    /// link only between its control steps' local work, once the trial is over from
    /// its side, so the host resends this until it is answered with
    /// [`Reply::Outcome`].
    Outcome {
        /// The trial asked about, as in its [`BeginTrial`](Request::BeginTrial).
        trial: u32,
    },
}

/// How a trial run by a robot with its own body ended, as it answers
/// [`Request::Outcome`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum TrialReport {
    /// All six camera regions show `colour` at step `steps` (t_c): the robot has
    /// stopped and waits for the [`EndTrial`](Request::EndTrial) that says what the
    /// light is worth, or an [`AbandonTrial`](Request::AbandonTrial).
    Reached {
        /// The light the robot sees.
        #[serde(with = "LightColourDef")]
        colour: LightColour,
        /// t_c.
        steps: u32,
    },
    /// No light within t_m = `steps` steps: the robot has already taken the timeout
    /// penalty (the control loop does not ask the arena for it); `ack` is that update.
    TimedOut {
        /// t_m.
        steps: u32,
        /// The update, as an [`EndTrial`](Request::EndTrial) would have been answered.
        ack: TrialEndAck,
    },
}

/// The controller a lifetime runs (paper §III-C: the learner, or the random control
/// it is compared with).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum ControllerKind {
    /// The SSRL learner (Eq. 1–7).
    Learner,
    /// The random control: μ and σ redrawn every trial, no learning.
    RandomControl,
}

/// What a [`Reply::Step`] says the robot did with a camera frame.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum StepAction {
    /// Drive with these speeds for one control period.
    Drive(WheelSpeeds),
    /// All six camera regions show this light: the robot has reached it and waits
    /// for [`Request::EndTrial`] to learn its worth.
    Reached(#[serde(with = "LightColourDef")] LightColour),
    /// The step limit t_m is reached without a light: the robot waits for
    /// [`Request::EndTrial`] with [`TrialResult::TimedOut`].
    OutOfSteps,
}

/// Whether a trial-end update was applied.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Update {
    /// The learner took the reward.
    Applied,
    /// The learner refused it; its state is as before the trial ended.
    Refused(Refusal),
}

/// The answer to [`Request::Hello`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct HelloAck {
    /// The robot's [`PROTOCOL_VERSION`].
    pub version: u8,
    /// The most bytes the robot puts in one [`SnapshotChunk`] (≤ [`MAX_CHUNK`]).
    pub max_chunk: u16,
}

/// The answer to [`Request::BeginLifetime`]: what the robot built, echoed so the host
/// can check it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct LifetimeAck {
    /// The controller built.
    pub controller: ControllerKind,
    /// The seed its generator started from.
    #[serde(with = "postcard::fixint::le")]
    pub seed: u64,
    /// The reward-window length in force (the random control: as requested, unused).
    pub window: u32,
    /// [`digest`](crate::brain::digest) of the controller's μ and σ as built, so the
    /// host can check the robot drew the same initial state it would have.
    #[serde(with = "postcard::fixint::le")]
    pub digest: u64,
}

/// The answer to [`Request::EndTrial`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrialEndAck {
    /// The trial acknowledged.
    pub trial: u32,
    /// The reward r(τ) the robot computed (the host checks it matches its own).
    pub reward: f32,
    /// The expected reward r̄(τ) the update compared it with; `None` for a controller
    /// that does not learn, or when the update was refused.
    pub expected_reward: Option<f32>,
    /// Applied, or refused and why.
    pub update: Update,
}

/// The answer to [`Request::Status`]: where the robot's lifetime and link stand.
///
/// Trials are counted once each: a trial begun ends *updated* (`trials`), *refused*
/// (the controller refused its reward: state unchanged) or *abandoned* (the link
/// could not complete it: state unchanged). The next trial index the robot accepts
/// is `trials + refused`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Status {
    /// The robot's [`PROTOCOL_VERSION`].
    pub version: u8,
    /// The lifetime's controller; `None` before the first
    /// [`BeginLifetime`](Request::BeginLifetime).
    pub controller: Option<ControllerKind>,
    /// The trial under way, if any.
    pub in_trial: Option<u32>,
    /// Trials of this lifetime whose end-of-trial update was applied.
    pub trials: u32,
    /// Trials of this lifetime whose reward the controller refused.
    pub refused: u32,
    /// Trials of this lifetime abandoned before their end (no update).
    pub abandoned: u32,
    /// Control steps driven in this lifetime (abandoned trials' included).
    pub steps: u64,
    /// [`digest`](crate::brain::digest) of the controller's μ and σ: their current
    /// values between trials, their values at the last trial end during one (they
    /// change only there, and at the random control's trial begin).
    #[serde(with = "postcard::fixint::le")]
    pub digest: u64,
    /// Every μ finite and every σ within its bounds (as of `digest`).
    pub healthy: bool,
    /// The robot's link counters since it started.
    pub link: LinkCounters,
}

/// What the robot's [`Link`](crate::Link) counted, as [`Status`] carries it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct LinkCounters {
    /// Frames that passed every check (repeats included).
    pub frames_ok: u32,
    /// Frames refused by the decoder, every reason.
    pub frames_refused: u32,
    /// Repeated requests answered from the cache.
    pub duplicates: u32,
    /// [`Reply::Garbled`] sent.
    pub garbled_sent: u32,
}

/// The answer to [`Request::Snapshot`]: `bytes` are the snapshot's bytes
/// `offset .. offset + bytes.len()` of `total`.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct SnapshotChunk {
    /// Where these bytes start, as requested.
    pub offset: u32,
    /// The snapshot's whole length.
    pub total: u32,
    /// At most [`MAX_CHUNK`] bytes; empty only when `offset == total`.
    pub bytes: heapless::Vec<u8, MAX_CHUNK>,
}

impl SnapshotChunk {
    /// The chunk of `snapshot` at `offset`, at most `max` (≤ [`MAX_CHUNK`]) bytes, or
    /// [`Refusal::OffsetOutOfRange`] past its end, [`Refusal::NoSnapshot`] for a
    /// snapshot too long for a `u32` offset.
    ///
    /// ```
    /// use ssrl_link::{Refusal, SnapshotChunk};
    /// let snapshot = [7u8; 300];
    /// let chunk = SnapshotChunk::of(&snapshot, 256, 128).unwrap();
    /// assert_eq!((chunk.offset, chunk.total, chunk.bytes.len()), (256, 300, 44));
    /// assert_eq!(SnapshotChunk::of(&snapshot, 301, 128), Err(Refusal::OffsetOutOfRange));
    /// ```
    pub fn of(snapshot: &[u8], offset: u32, max: usize) -> Result<SnapshotChunk, Refusal> {
        let total = u32::try_from(snapshot.len()).map_err(|_| Refusal::NoSnapshot)?;
        let start = usize::try_from(offset).map_err(|_| Refusal::OffsetOutOfRange)?;
        let rest = snapshot.get(start..).ok_or(Refusal::OffsetOutOfRange)?;
        let take = rest.len().min(max).min(MAX_CHUNK);
        let bytes = heapless::Vec::from_slice(rest.get(..take).unwrap_or(&[]))
            .map_err(|_| Refusal::NoSnapshot)?;
        Ok(SnapshotChunk {
            offset,
            total,
            bytes,
        })
    }
}

/// Why the robot refused a request (one byte on the wire). The robot's state is as
/// before the request.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Refusal {
    /// The frame or the Hello is of another protocol version.
    UnsupportedVersion,
    /// No Hello yet since the robot started (it may have restarted): say Hello again.
    NoSession,
    /// The application took the request but never answered it (a firmware bug).
    Unanswered,
    /// A well-checked frame of an unknown request kind (a newer host?).
    UnknownRequest,
    /// A well-checked frame whose body does not decode, or not canonically.
    MalformedRequest,
    /// A camera frame or trial end with no trial running.
    NotInTrial,
    /// A trial begin while one runs.
    InTrial,
    /// A trial or step index other than the one expected.
    OutOfOrder,
    /// The trial end contradicts what the robot saw (another light, another step count).
    Mismatch,
    /// The learner refused the reward: not finite.
    NonFiniteReward,
    /// The learner refused the reward: beyond the bound it accepts.
    RewardOutOfRange,
    /// The learner refused the update: it would make a parameter non-finite.
    NonFiniteUpdate,
    /// The robot's configuration or limits are invalid.
    InvalidConfig,
    /// No snapshot can be served.
    NoSnapshot,
    /// A snapshot offset past its end.
    OffsetOutOfRange,
    /// The robot does not implement this request.
    Unsupported,
    /// A camera, wheel or other hardware call failed.
    Hardware,
    /// A trial begun before any [`BeginLifetime`](Request::BeginLifetime).
    NoLifetime,
}

impl Request {
    /// The request's kind, as messages name it.
    pub const fn name(&self) -> &'static str {
        match self {
            Request::Hello { .. } => "Hello",
            Request::BeginTrial { .. } => "BeginTrial",
            Request::Camera { .. } => "Camera",
            Request::EndTrial { .. } => "EndTrial",
            Request::Status => "Status",
            Request::Snapshot { .. } => "Snapshot",
            Request::Stop => "Stop",
            Request::BeginLifetime { .. } => "BeginLifetime",
            Request::AbandonTrial { .. } => "AbandonTrial",
            Request::Outcome { .. } => "Outcome",
        }
    }
}

impl Reply {
    /// The reply's kind, as messages name it.
    pub const fn name(&self) -> &'static str {
        match self {
            Reply::HelloAck(_) => "HelloAck",
            Reply::TrialBegun { .. } => "TrialBegun",
            Reply::Step { .. } => "Step",
            Reply::TrialEnded(_) => "TrialEnded",
            Reply::Status(_) => "Status",
            Reply::Snapshot(_) => "Snapshot",
            Reply::Stopped => "Stopped",
            Reply::Refused(_) => "Refused",
            Reply::LifetimeBegun(_) => "LifetimeBegun",
            Reply::TrialAbandoned { .. } => "TrialAbandoned",
            Reply::Garbled => "Garbled",
            Reply::Outcome { .. } => "Outcome",
        }
    }
}

impl Refusal {
    /// What the refusal says, in words (its `Display`).
    pub const fn describe(self) -> &'static str {
        match self {
            Refusal::UnsupportedVersion => "the frame or the Hello is of another protocol version",
            Refusal::NoSession => "no Hello since the robot started (it may have restarted)",
            Refusal::Unanswered => "the robot took the request but never answered it",
            Refusal::UnknownRequest => "a request of a kind the robot does not know",
            Refusal::MalformedRequest => "a request whose body does not decode",
            Refusal::NotInTrial => "no trial is running",
            Refusal::InTrial => "a trial is already running",
            Refusal::OutOfOrder => "not the trial or step index the robot expects",
            Refusal::Mismatch => "the trial's end contradicts what the robot saw",
            Refusal::NonFiniteReward => "the learner refused the reward: not finite",
            Refusal::RewardOutOfRange => "the learner refused the reward: beyond its bound",
            Refusal::NonFiniteUpdate => {
                "the learner refused the update: a parameter would become non-finite"
            }
            Refusal::InvalidConfig => "the robot's configuration or limits are invalid",
            Refusal::NoSnapshot => "no snapshot can be served",
            Refusal::OffsetOutOfRange => "a snapshot offset past its end",
            Refusal::Unsupported => "the robot does not implement this request",
            Refusal::Hardware => "a camera, wheel or other hardware call failed",
            Refusal::NoLifetime => "no lifetime has begun",
        }
    }
}

impl core::fmt::Display for Refusal {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.describe())
    }
}

impl core::fmt::Display for Update {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Update::Applied => f.write_str("applied"),
            Update::Refused(why) => write!(f, "refused ({why})"),
        }
    }
}

impl From<ssrl_nostd::Error> for Refusal {
    /// The code of a learner's refusal, so a firmware answers
    /// `Update::Refused(err.into())`.
    fn from(err: ssrl_nostd::Error) -> Refusal {
        match err {
            ssrl_nostd::Error::NonFiniteReward => Refusal::NonFiniteReward,
            ssrl_nostd::Error::RewardOutOfRange => Refusal::RewardOutOfRange,
            ssrl_nostd::Error::NonFiniteUpdate => Refusal::NonFiniteUpdate,
            // The configuration, the synapses or the inputs: what the robot was asked
            // to run with is not valid.
            _ => Refusal::InvalidConfig,
        }
    }
}

/// A reply, robot → host. Each answers the request whose sequence number it carries.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Reply {
    /// Answers [`Request::Hello`].
    HelloAck(HelloAck),
    /// Answers [`Request::BeginTrial`]: the robot is ready for step 0.
    TrialBegun {
        /// The trial begun.
        trial: u32,
    },
    /// Answers [`Request::Camera`]: what the robot did at step `step`.
    Step {
        /// The step answered.
        step: u32,
        /// Drive, or the trial is over from the robot's view.
        action: StepAction,
    },
    /// Answers [`Request::EndTrial`].
    TrialEnded(TrialEndAck),
    /// Answers [`Request::Status`].
    Status(Status),
    /// Answers [`Request::Snapshot`].
    Snapshot(SnapshotChunk),
    /// Answers [`Request::Stop`]: the wheels are stopped.
    Stopped,
    /// Answers any request the robot will not carry out; its state is unchanged.
    Refused(Refusal),
    /// Answers [`Request::BeginLifetime`]: the controller is built.
    LifetimeBegun(LifetimeAck),
    /// Answers [`Request::AbandonTrial`]: the trial is over, nothing was learned.
    TrialAbandoned {
        /// The trial abandoned.
        trial: u32,
    },
    /// The robot's negative acknowledgement: a frame arrived damaged (its CRC, COBS
    /// or length failed), so whatever it was, it was not carried out. It answers no
    /// request in particular (its sequence number is the robot's last one); the host
    /// resends its pending request at once instead of waiting for the timeout.
    Garbled,
    /// Answers [`Request::Outcome`].
    Outcome {
        /// The trial reported on.
        trial: u32,
        /// How it ended.
        report: TrialReport,
    },
}

/// Which way a message travels; the second byte of every frame, so a frame echoed
/// back (a loop-back cable, a half-duplex line) is never taken for an answer.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum Direction {
    /// Host → robot: [`Request`]s (`'H'`).
    HostToRobot = b'H',
    /// Robot → host: [`Reply`]s (`'R'`).
    RobotToHost = b'R',
}

mod sealed {
    pub trait Sealed {}
    impl Sealed for super::Request {}
    impl Sealed for super::Reply {}
}

/// A message kind the frame layer carries: [`Request`] or [`Reply`].
pub trait Message: Serialize + for<'de> Deserialize<'de> + sealed::Sealed {
    /// The direction it travels.
    const DIRECTION: Direction;
    /// How many variants (tags `0 .. VARIANTS`) it has; a larger tag is an unknown
    /// message.
    const VARIANTS: u8;

    /// A length field of `body` (the postcard message, its tag first) beyond its
    /// limit: `(declared, limit)`. Checked before decoding, so such a frame is a
    /// typed [`FrameError::OverLimit`](crate::frame::FrameError::OverLimit).
    fn over_limit(_body: &[u8]) -> Option<(u32, u32)> {
        None
    }
}

/// The postcard varint `u32` at the start of `bytes`, and the bytes after it.
fn varint_u32(bytes: &[u8]) -> Option<(u32, &[u8])> {
    let mut value = 0u32;
    for (i, &byte) in bytes.iter().enumerate().take(5) {
        value |= u32::from(byte & 0x7F).checked_shl(7 * i as u32)?;
        if byte & 0x80 == 0 {
            return Some((value, bytes.get(i + 1..)?));
        }
    }
    None
}

/// [`Reply::Snapshot`]'s tag.
const SNAPSHOT_TAG: u8 = 5;

impl Message for Request {
    const DIRECTION: Direction = Direction::HostToRobot;
    const VARIANTS: u8 = 10;
}

impl Message for Reply {
    const DIRECTION: Direction = Direction::RobotToHost;
    const VARIANTS: u8 = 12;

    /// A snapshot chunk's byte count (after its offset and total) above
    /// [`MAX_CHUNK`].
    fn over_limit(body: &[u8]) -> Option<(u32, u32)> {
        let (&tag, rest) = body.split_first()?;
        if tag != SNAPSHOT_TAG {
            return None;
        }
        let (_offset, rest) = varint_u32(rest)?;
        let (_total, rest) = varint_u32(rest)?;
        let (len, _) = varint_u32(rest)?;
        (len > MAX_CHUNK as u32).then_some((len, MAX_CHUNK as u32))
    }
}
