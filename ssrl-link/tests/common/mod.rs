//! Shared test material: one of every message of both tasks, and helpers.
#![allow(dead_code)]

use ssrl_link::frame::{self, REPLY_MAX_FRAME};
use ssrl_link::obstacle::{Collided, Obstacle, Readings};
use ssrl_link::paper::{Light, PACKED_LINE_BYTES, PackedLine, Paper, Reply, Request};
use ssrl_link::*;
use ssrl_nostd::paper::vision::LightColour;

/// Every request variant that is the same for every task, with field values from
/// small to extreme.
pub fn shared_requests<K: LinkTask>() -> Vec<ssrl_link::Request<K>> {
    use ssrl_link::Request;
    vec![
        Request::Hello {
            version: PROTOCOL_VERSION,
        },
        Request::BeginTrial { trial: 0 },
        Request::BeginTrial { trial: u32::MAX },
        Request::EndTrial {
            trial: 3,
            steps: 1000,
            result: ssrl_link::TrialResult::TimedOut,
        },
        Request::Status,
        Request::Stop,
        Request::BeginLifetime {
            controller: ControllerKind::Learner,
            seed: 0,
            window: 1,
            max_steps: 1,
        },
        Request::BeginLifetime {
            controller: ControllerKind::RandomControl,
            seed: u64::MAX,
            window: u32::MAX,
            max_steps: u32::MAX,
        },
        Request::AbandonTrial { trial: 0 },
        Request::AbandonTrial { trial: u32::MAX },
        Request::Outcome { trial: 0 },
        Request::Outcome { trial: u32::MAX },
    ]
}

/// Every camera-task request variant, with field values from small to extreme.
pub fn requests() -> Vec<Request> {
    let line = PackedLine([0x1B; PACKED_LINE_BYTES]);
    let mut out = shared_requests::<Paper>();
    out.extend([
        Request::Observe {
            step: 0,
            observation: PackedLine::default(),
        },
        Request::Observe {
            step: 999,
            observation: line,
        },
        Request::Observe {
            step: u32::MAX,
            observation: PackedLine([0xFF; PACKED_LINE_BYTES]),
        },
        Request::EndTrial {
            trial: 17,
            steps: 512,
            result: paper::TrialResult::Ended {
                event: Light(LightColour::Blue),
                value: 0.1,
            },
        },
        Request::EndTrial {
            trial: u32::MAX,
            steps: u32::MAX,
            result: paper::TrialResult::Ended {
                event: Light(LightColour::Red),
                value: f32::MIN,
            },
        },
    ]);
    out
}

/// Every obstacle-task request variant, with field values from small to extreme
/// (readings the robot refuses among them: the wire carries any bits).
pub fn obstacle_requests() -> Vec<obstacle::Request> {
    let mut out = shared_requests::<Obstacle>();
    out.extend([
        obstacle::Request::Observe {
            step: 0,
            observation: Readings::default(),
        },
        obstacle::Request::Observe {
            step: 999,
            observation: Readings {
                readings: [0.0, 0.125, 0.5, 1.0, 1e-30, 0.999, 0.25, 0.75],
                contact: true,
            },
        },
        obstacle::Request::Observe {
            step: u32::MAX,
            observation: Readings {
                readings: [
                    f32::NAN,
                    f32::INFINITY,
                    -0.0,
                    f32::MIN,
                    f32::MAX,
                    2.0,
                    -1.0,
                    0.5,
                ],
                contact: false,
            },
        },
        obstacle::Request::EndTrial {
            trial: u32::MAX,
            steps: u32::MAX,
            result: obstacle::TrialResult::Ended {
                event: Collided,
                value: (),
            },
        },
    ]);
    out
}

/// Every reply variant that is the same for every task (every refusal code among
/// them), small to extreme.
pub fn shared_replies<K: LinkTask<Command = WheelSpeeds>>() -> Vec<ssrl_link::Reply<K>> {
    use ssrl_link::Reply;
    let mut out = vec![
        Reply::HelloAck(HelloAck {
            version: PROTOCOL_VERSION,
            task: K::ID,
        }),
        Reply::HelloAck(HelloAck {
            version: u8::MAX,
            task: u8::MAX,
        }),
        Reply::TrialBegun { trial: 0 },
        Reply::TrialBegun { trial: u32::MAX },
        Reply::Step {
            step: 999,
            action: ssrl_link::StepAction::Drive(WheelSpeeds {
                left_cm_s: 12.8,
                right_cm_s: -12.8,
            }),
        },
        Reply::Step {
            step: u32::MAX,
            action: ssrl_link::StepAction::Drive(WheelSpeeds {
                left_cm_s: f32::MAX,
                right_cm_s: f32::MIN,
            }),
        },
        Reply::Step {
            step: 1000,
            action: ssrl_link::StepAction::OutOfSteps,
        },
        Reply::TrialEnded(TrialEndAck {
            trial: 5,
            reward: 0.45,
            expected_reward: Some(0.25),
            update: Update::Applied,
        }),
        Reply::TrialEnded(TrialEndAck {
            trial: u32::MAX,
            reward: -0.25,
            expected_reward: None,
            update: Update::Refused(Refusal::Mismatch),
        }),
        Reply::Status(Status {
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
            link: LinkCounters::default(),
        }),
        Reply::Status(largest_status()),
        Reply::Stopped,
        Reply::LifetimeBegun(LifetimeAck {
            controller: ControllerKind::Learner,
            seed: 0,
            window: 800,
            max_steps: 1000,
            digest: 0,
        }),
        Reply::LifetimeBegun(LifetimeAck {
            controller: ControllerKind::RandomControl,
            seed: u64::MAX,
            window: u32::MAX,
            max_steps: u32::MAX,
            digest: u64::MAX,
        }),
        Reply::TrialAbandoned { trial: 0 },
        Reply::TrialAbandoned { trial: u32::MAX },
        Reply::Garbled,
        Reply::Outcome {
            trial: u32::MAX,
            report: ssrl_link::TrialReport::TimedOut {
                steps: u32::MAX,
                ack: TrialEndAck {
                    trial: u32::MAX,
                    reward: f32::MIN,
                    expected_reward: Some(f32::MAX),
                    update: Update::Refused(Refusal::ObservationOutOfRange),
                },
            },
        },
    ];
    out.extend(all_refusals().into_iter().map(Reply::Refused));
    out
}

/// The widest status: every counter at its largest.
pub fn largest_status() -> Status {
    Status {
        version: u8::MAX,
        controller: Some(ControllerKind::RandomControl),
        in_trial: Some(u32::MAX),
        trials: u32::MAX,
        refused: u32::MAX,
        abandoned: u32::MAX,
        steps: u64::MAX,
        digest: u64::MAX,
        healthy: false,
        last_end: Some(TrialEndAck {
            trial: u32::MAX,
            reward: f32::MIN,
            expected_reward: Some(f32::MAX),
            update: Update::Refused(Refusal::ObservationOutOfRange),
        }),
        link: LinkCounters {
            frames_ok: u32::MAX,
            frames_refused: u32::MAX,
            duplicates: u32::MAX,
            garbled_sent: u32::MAX,
        },
    }
}

/// Every camera-task reply variant, small to extreme.
pub fn replies() -> Vec<Reply> {
    let mut out = shared_replies::<Paper>();
    out.extend([
        Reply::Step {
            step: 3,
            action: paper::StepAction::Ended(Light(LightColour::Green)),
        },
        Reply::Outcome {
            trial: u32::MAX,
            report: paper::TrialReport::Ended {
                event: Light(LightColour::Red),
                steps: u32::MAX,
            },
        },
    ]);
    out
}

/// Every obstacle-task reply variant, small to extreme.
pub fn obstacle_replies() -> Vec<obstacle::Reply> {
    let mut out = shared_replies::<Obstacle>();
    out.extend([
        obstacle::Reply::Step {
            step: u32::MAX,
            action: obstacle::StepAction::Ended(Collided),
        },
        obstacle::Reply::Outcome {
            trial: u32::MAX,
            report: obstacle::TrialReport::Ended {
                event: Collided,
                steps: u32::MAX,
            },
        },
    ]);
    out
}

/// Every refusal code.
pub fn all_refusals() -> Vec<Refusal> {
    use Refusal::*;
    vec![
        UnsupportedVersion,
        NoSession,
        Unanswered,
        UnknownRequest,
        MalformedRequest,
        NotInTrial,
        InTrial,
        OutOfOrder,
        Mismatch,
        NonFiniteReward,
        RewardOutOfRange,
        NonFiniteUpdate,
        InvalidConfig,
        Unsupported,
        Hardware,
        NoLifetime,
        WrongTask,
        ObservationOutOfRange,
    ]
}

/// `message` with `seq` as one frame.
pub fn encoded<M: Message>(seq: u16, message: &M) -> Vec<u8> {
    let mut out = [0u8; REPLY_MAX_FRAME];
    let n = frame::encode(seq, message, &mut out).expect("fits");
    out[..n].to_vec()
}

/// A frame around an arbitrary payload (header and body given, CRC computed).
pub fn frame_around(header_and_body: &[u8]) -> Vec<u8> {
    let mut payload = header_and_body.to_vec();
    payload.extend_from_slice(&frame::CRC32C.checksum(header_and_body).to_le_bytes());
    let mut out = vec![0u8; cobs::max_encoding_length(payload.len()) + 1];
    let n = cobs::encode(&payload, &mut out);
    out.truncate(n);
    out.push(0);
    out
}

/// An in-memory embedded-io transport for the robot's [`Link`]: reads what was put
/// in `rx` and reports [`Drained`] when it is empty (where a UART would block).
#[derive(Default)]
pub struct MemIo {
    pub rx: std::collections::VecDeque<u8>,
    pub tx: Vec<u8>,
}

/// `MemIo` has nothing more to read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Drained;

impl std::fmt::Display for Drained {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("no more bytes")
    }
}

impl std::error::Error for Drained {}

impl embedded_io::Error for Drained {
    fn kind(&self) -> embedded_io::ErrorKind {
        embedded_io::ErrorKind::TimedOut
    }
}

impl embedded_io::ErrorType for MemIo {
    type Error = Drained;
}

impl embedded_io::Read for MemIo {
    fn read(&mut self, buf: &mut [u8]) -> Result<usize, Drained> {
        if self.rx.is_empty() {
            return Err(Drained);
        }
        let n = buf.len().min(self.rx.len());
        for (slot, b) in buf.iter_mut().zip(self.rx.drain(..n)) {
            *slot = b;
        }
        Ok(n)
    }
}

impl embedded_io::Write for MemIo {
    fn write(&mut self, buf: &[u8]) -> Result<usize, Drained> {
        self.tx.extend_from_slice(buf);
        Ok(buf.len())
    }

    fn flush(&mut self) -> Result<(), Drained> {
        Ok(())
    }
}

/// The camera task's replies in `bytes`, in order (refused frames dropped).
pub fn decode_replies(bytes: &[u8]) -> Vec<frame::Frame<Reply>> {
    decode_replies_of::<Paper>(bytes)
}

/// Task `K`'s replies in `bytes`, in order (refused frames dropped).
pub fn decode_replies_of<K: LinkTask>(bytes: &[u8]) -> Vec<frame::Frame<ssrl_link::Reply<K>>> {
    frame::ReplyDecoder::<K>::new()
        .frames(bytes)
        .filter_map(Result::ok)
        .collect()
}

pub mod sim;
