//! The messages: what the host (body and arena) asks, and what the robot (brain) answers.
//!
//! Every request gets exactly one reply (stop-and-wait); the table in the
//! [crate docs](crate#protocol) says which reply answers which request. The types
//! here are plain data: encoding and checking are the [`frame`](crate::frame) layer's
//! job, sequence numbers the endpoints'.
//!
//! The messages are generic over a [`LinkTask`]: what a task's observation, command,
//! trial-ending event and the arena's word on it are on the wire. The camera task's
//! types are in [`paper`](crate::paper), the obstacle task's in
//! [`obstacle`](crate::obstacle); everything else (framing, CRC, sequence numbers,
//! both ends' state machines) is the same for every task.

use core::fmt::Debug;
use core::hash::Hash;

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use ssrl_nostd::TrialEnd;

/// The protocol version this crate speaks. It is the first byte of every frame and
/// the field of [`Request::Hello`] and [`HelloAck`]; a peer speaking another version
/// is refused with [`Refusal::UnsupportedVersion`].
///
/// Version 2 added lifetimes ([`Request::BeginLifetime`]), abandoned trials
/// ([`Request::AbandonTrial`]), the robot's negative acknowledgement of a damaged
/// frame ([`Reply::Garbled`]) and the lifetime and link counters of [`Status`].
/// Version 3 added the operator's poll of a trial run by a robot with its own body
/// ([`Request::Outcome`], answered by [`Reply::Outcome`]: [`operator`](crate::operator)).
/// Version 4 made the messages task-generic ([`LinkTask`]: the task's id is the third
/// byte of every frame; `Camera` became [`Request::Observe`], `Reached`
/// [`StepAction::Ended`]) and removed the snapshot request, which no robot served.
/// Version 5 added the last trial end's acknowledgement to [`Status`]
/// ([`Status::last_end`]), so a host whose copy of it was lost still learns the reward
/// the robot computed (the obstacle task's robot computes its reward itself), and the
/// trial limit t_m to [`Request::BeginLifetime`] and its [`LifetimeAck`] (the
/// experiment's, not the paper's fixed 1000).
pub const PROTOCOL_VERSION: u8 = 5;

/// A value with a fixed-bound postcard encoding: at most [`MAX_BYTES`](Self::MAX_BYTES)
/// bytes, so the robot's frame buffers can be sized at compile time for every task.
/// The crate's tests encode each type's largest value and check the bound.
pub trait Wire: Copy + Debug + PartialEq + Serialize + DeserializeOwned {
    /// The most bytes its postcard encoding takes.
    const MAX_BYTES: usize;
}

/// An IEEE 754 binary32, carried bit-exactly: 4 bytes, little-endian.
impl Wire for f32 {
    const MAX_BYTES: usize = 4;
}

/// Nothing to say: no bytes.
impl Wire for () {
    const MAX_BYTES: usize = 0;
}

/// A task as the link carries it: its id (in every frame, so a frame of one task is
/// never taken for another's), its wire types, and how they map to the no_std core's
/// types (what `ssrl_nostd::Task` and the HAL traits take).
///
/// The four conversions are the only task-specific code the link's ends run; the
/// robot's [`sense`](Self::sense) is where an observation the task cannot take is
/// refused ([`Refusal::ObservationOutOfRange`]) before any controller sees it.
pub trait LinkTask: Copy + Debug + PartialEq + Eq + Hash + 'static {
    /// The task's id, the third byte of every frame: [`Paper`](crate::paper::Paper)
    /// is 1, [`Obstacle`](crate::obstacle::Obstacle) 2.
    const ID: u8;
    /// The task's name, for messages.
    const NAME: &'static str;

    /// An observation on the wire (host → robot, each control step).
    type Observation: Wire;
    /// A command on the wire (robot → host, each control step).
    type Command: Wire;
    /// The event that ended a trial early, on the wire (robot → host).
    type Event: Wire + Eq;
    /// What the arena says of that event, on the wire (host → robot); `()` for a task
    /// whose robot computes its reward itself.
    type Value: Wire;

    /// What the robot's `Sensor` reads (the core task's observation).
    type Sensed;
    /// What the robot's `Actuator` takes (the core task's command).
    type Actuated;
    /// The core task's event.
    type Ending: Copy + PartialEq;
    /// The core task's value of an event.
    type Worth: Copy;

    /// The host's side: a sensed observation for the wire. A robot's
    /// [`sense`](Self::sense) of it gives back exactly `sensed`.
    fn observation(sensed: &Self::Sensed) -> Self::Observation;
    /// The robot's side: the observation the wire carried, or why the task cannot
    /// take it (`InputOutOfRange` naming the reading).
    fn sense(observation: &Self::Observation) -> Result<Self::Sensed, ssrl_nostd::Error>;
    /// The robot's command for the wire.
    fn command(actuated: &Self::Actuated) -> Self::Command;
    /// The host's side: the command the wire carried.
    fn actuated(command: &Self::Command) -> Self::Actuated;
    /// The core event for the wire.
    fn event(ending: Self::Ending) -> Self::Event;
    /// The core event the wire carried.
    fn ending(event: Self::Event) -> Self::Ending;
    /// The arena's value for the wire.
    fn value(worth: Self::Worth) -> Self::Value;
    /// The value the wire carried.
    fn worth(value: Self::Value) -> Self::Worth;
}

/// Wheel speeds in the robot's unit, cm/s (the e-puck's Enki model clamps at ±12.8):
/// both tasks' [`LinkTask::Command`]. Floats travel bit-exactly (IEEE 754 binary32,
/// little-endian), NaN included: the receiver decides what a non-finite speed means
/// ([`is_finite`](Self::is_finite)).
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

impl Wire for WheelSpeeds {
    const MAX_BYTES: usize = 8;
}

impl From<ssrl_nostd::drive::WheelSpeeds> for WheelSpeeds {
    fn from(speeds: ssrl_nostd::drive::WheelSpeeds) -> Self {
        WheelSpeeds {
            left_cm_s: speeds.left,
            right_cm_s: speeds.right,
        }
    }
}

impl From<WheelSpeeds> for ssrl_nostd::drive::WheelSpeeds {
    fn from(speeds: WheelSpeeds) -> Self {
        ssrl_nostd::drive::WheelSpeeds {
            left: speeds.left_cm_s,
            right: speeds.right_cm_s,
        }
    }
}

/// How a trial ended, as the arena saw it: what the robot needs to compute its reward
/// exactly as the host does (the paper: r = (t_m − t_c)/t_m · r_v, or the timeout
/// penalty).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(bound = "")]
pub enum TrialResult<K: LinkTask> {
    /// The trial ended early on `event` (the paper: a light reached), which the arena
    /// says is worth `value` (the paper: its r_v).
    Ended {
        /// The event, as the robot reported it.
        event: K::Event,
        /// What the arena says it is worth.
        value: K::Value,
    },
    /// No event within t_m steps.
    TimedOut,
}

impl<K: LinkTask> TrialResult<K> {
    /// The finished trial a task scores: this result after `steps` of `max_steps`
    /// steps (a timeout's steps do not change its reward).
    pub fn end(self, steps: u32, max_steps: u32) -> TrialEnd<K::Ending, K::Worth> {
        let reached = match self {
            TrialResult::Ended { event, value } => Some((K::ending(event), K::worth(value))),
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
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(bound = "")]
pub enum Request<K: LinkTask> {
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
    /// The observation of control step `step` of the current trial (the paper: the
    /// camera line).
    Observe {
        /// t, from 0 in each trial.
        step: u32,
        /// What the robot senses.
        observation: K::Observation,
    },
    /// The trial is over: the arena's verdict, so the robot can compute the reward
    /// and update its learner.
    EndTrial {
        /// The trial's index, as in its [`BeginTrial`](Request::BeginTrial).
        trial: u32,
        /// t_c: control steps the robot took (t_m on a timeout).
        steps: u32,
        /// The event and its value (the paper: the light reached and its r_v), or the
        /// timeout.
        result: TrialResult<K>,
    },
    /// Asks for [`Reply::Status`].
    Status,
    /// The session ends: the robot stops its wheels and answers [`Reply::Stopped`].
    Stop,
    /// A lifetime begins: the robot builds a fresh controller of kind `controller`
    /// from a generator seeded with `seed` (the learner draws its μ from it first,
    /// then every weight sample), and answers [`Reply::LifetimeBegun`]. Trials are
    /// then numbered from 0 again. The learner's other parameters are the robot's
    /// (the paper's, `Config::PAPER`, for every task).
    BeginLifetime {
        /// Which controller the lifetime runs.
        controller: ControllerKind,
        /// The controller generator's seed.
        #[serde(with = "postcard::fixint::le")]
        seed: u64,
        /// The learner's reward-window length in trials (1 ..= the robot's capacity;
        /// the paper: 20 % of the lifetime). The random control ignores it.
        window: u32,
        /// The lifetime's trial limit t_m, in control steps (≥ 1; the paper's 1000):
        /// the host's experiment decides it, and a reward such as the obstacle task's
        /// (its fitness summed over the trial, over t_m) depends on it.
        max_steps: u32,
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
#[serde(bound = "")]
pub enum TrialReport<K: LinkTask> {
    /// The trial ended on `event` at step `steps` (t_c; the paper: all six camera
    /// regions show a light): the robot has stopped and waits for the
    /// [`EndTrial`](Request::EndTrial) that says what the event is worth, or an
    /// [`AbandonTrial`](Request::AbandonTrial).
    Ended {
        /// What the robot sensed.
        event: K::Event,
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

/// What a [`Reply::Step`] says the robot did with an observation.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(bound = "")]
pub enum StepAction<K: LinkTask> {
    /// Carry out this command for one control period (both tasks: drive).
    Drive(K::Command),
    /// The observation ends the trial with this event (the paper: all six camera
    /// regions show a light; the obstacle task: a collision): the robot waits for
    /// [`Request::EndTrial`] to learn its worth.
    Ended(K::Event),
    /// The step limit t_m is reached without an event: the robot waits for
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
    /// The robot's task ([`LinkTask::ID`]; every frame's header carries it too).
    pub task: u8,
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
    /// The trial limit t_m in force.
    pub max_steps: u32,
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
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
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
    /// The acknowledgement of this lifetime's last [`Request::EndTrial`] (updated or
    /// refused), as the robot sent it: a host that gave up waiting for it learns
    /// from here what the robot computed. `None` before the lifetime's first end.
    pub last_end: Option<TrialEndAck>,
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
    /// An observation or trial end with no trial running.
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
    /// The robot does not implement this request.
    Unsupported,
    /// A camera, wheel or other hardware call failed.
    Hardware,
    /// A trial begun before any [`BeginLifetime`](Request::BeginLifetime).
    NoLifetime,
    /// A well-checked frame of another task (its header's task id is not the robot's).
    WrongTask,
    /// An observation the task cannot take (a NaN or out-of-range reading): refused
    /// before any controller saw it; the trial is abandoned.
    ObservationOutOfRange,
}

impl<K: LinkTask> Request<K> {
    /// The request's kind, as messages name it.
    pub const fn name(&self) -> &'static str {
        match self {
            Request::Hello { .. } => "Hello",
            Request::BeginTrial { .. } => "BeginTrial",
            Request::Observe { .. } => "Observe",
            Request::EndTrial { .. } => "EndTrial",
            Request::Status => "Status",
            Request::Stop => "Stop",
            Request::BeginLifetime { .. } => "BeginLifetime",
            Request::AbandonTrial { .. } => "AbandonTrial",
            Request::Outcome { .. } => "Outcome",
        }
    }
}

impl<K: LinkTask> Reply<K> {
    /// The reply's kind, as messages name it.
    pub const fn name(&self) -> &'static str {
        match self {
            Reply::HelloAck(_) => "HelloAck",
            Reply::TrialBegun { .. } => "TrialBegun",
            Reply::Step { .. } => "Step",
            Reply::TrialEnded(_) => "TrialEnded",
            Reply::Status(_) => "Status",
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
            Refusal::Unsupported => "the robot does not implement this request",
            Refusal::Hardware => "a camera, wheel or other hardware call failed",
            Refusal::NoLifetime => "no lifetime has begun",
            Refusal::WrongTask => "a frame of another task than the robot's",
            Refusal::ObservationOutOfRange => {
                "an observation the task cannot take (a NaN or out-of-range reading)"
            }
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
            ssrl_nostd::Error::InputOutOfRange { .. } => Refusal::ObservationOutOfRange,
            // The configuration, the synapses or the inputs: what the robot was asked
            // to run with is not valid.
            _ => Refusal::InvalidConfig,
        }
    }
}

/// A reply, robot → host. Each answers the request whose sequence number it carries.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(bound = "")]
pub enum Reply<K: LinkTask> {
    /// Answers [`Request::Hello`].
    HelloAck(HelloAck),
    /// Answers [`Request::BeginTrial`]: the robot is ready for step 0.
    TrialBegun {
        /// The trial begun.
        trial: u32,
    },
    /// Answers [`Request::Observe`]: what the robot did at step `step`.
    Step {
        /// The step answered.
        step: u32,
        /// Drive, or the trial is over from the robot's view.
        action: StepAction<K>,
    },
    /// Answers [`Request::EndTrial`].
    TrialEnded(TrialEndAck),
    /// Answers [`Request::Status`].
    Status(Status),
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
        report: TrialReport<K>,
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
    use super::{LinkTask, Reply, Request};
    pub trait Sealed {}
    impl<K: LinkTask> Sealed for Request<K> {}
    impl<K: LinkTask> Sealed for Reply<K> {}
}

/// A message kind the frame layer carries: a task's [`Request`] or [`Reply`].
pub trait Message: Serialize + DeserializeOwned + sealed::Sealed {
    /// The direction it travels.
    const DIRECTION: Direction;
    /// Its task's [`LinkTask::ID`].
    const TASK: u8;
    /// How many variants (tags `0 .. VARIANTS`) it has; a larger tag is an unknown
    /// message.
    const VARIANTS: u8;
    /// The most bytes its postcard encoding (its tag included) takes.
    const MAX_BODY: usize;
}

/// The most bytes a postcard varint `u32` takes.
const VARINT_U32: usize = 5;

const fn max(a: usize, b: usize) -> usize {
    if a > b { a } else { b }
}

impl<K: LinkTask> Message for Request<K> {
    const DIRECTION: Direction = Direction::HostToRobot;
    const TASK: u8 = K::ID;
    const VARIANTS: u8 = 9;
    /// The tag, then the largest variant: `BeginLifetime` (kind, an 8-byte seed, a
    /// window, t_m: 19 bytes), `Observe` (a step and the observation) or `EndTrial`
    /// (trial, steps, the result's tag, event and value).
    const MAX_BODY: usize = 1 + max(
        max(
            1 + 8 + 2 * VARINT_U32,
            VARINT_U32 + K::Observation::MAX_BYTES,
        ),
        2 * VARINT_U32 + 1 + K::Event::MAX_BYTES + K::Value::MAX_BYTES,
    );
}

/// The largest [`Status`]: version, controller (2), trial under way (6), three trial
/// counts, steps (a 10-byte varint `u64`), the 8-byte digest, health, the last trial
/// end (its tag and acknowledgement), four counters.
const STATUS_MAX_BYTES: usize = 1
    + 2
    + (1 + VARINT_U32)
    + 3 * VARINT_U32
    + 10
    + 8
    + 1
    + (1 + TRIAL_END_ACK_MAX_BYTES)
    + 4 * VARINT_U32;

impl<K: LinkTask> Message for Reply<K> {
    const DIRECTION: Direction = Direction::RobotToHost;
    const TASK: u8 = K::ID;
    const VARIANTS: u8 = 11;
    /// The tag, then the largest variant: a [`Status`], a `Step` (a step, the
    /// action's tag, a command or an event) or an `Outcome` (a trial, the report's
    /// tag, then an event and t_c, or t_m and an 18-byte acknowledgement).
    const MAX_BODY: usize = 1 + max(
        max(
            STATUS_MAX_BYTES,
            VARINT_U32 + 1 + max(K::Command::MAX_BYTES, K::Event::MAX_BYTES),
        ),
        VARINT_U32
            + 1
            + max(
                K::Event::MAX_BYTES + VARINT_U32,
                VARINT_U32 + TRIAL_END_ACK_MAX_BYTES,
            ),
    );
}

/// The largest [`TrialEndAck`]: trial, reward, an optional expected reward, the
/// update's tag and refusal.
const TRIAL_END_ACK_MAX_BYTES: usize = VARINT_U32 + 4 + 5 + 2;
