//! The frame layer: round trips, sizes, and that corrupted frames are refused.

mod common;

use common::{
    encoded, frame_around, largest_status, obstacle_replies, obstacle_requests, replies, requests,
};
use ssrl_link::frame::{
    self, Decoder, EncodeError, Frame, FrameError, MAX_DECODER_PAYLOAD, REPLY_MAX_FRAME,
    REQUEST_MAX_FRAME, ReplyDecoder, RequestDecoder,
};
use ssrl_link::obstacle::{self, Obstacle};
use ssrl_link::paper::{PACKED_LINE_BYTES, PackedLine, Paper, Reply, Request, StepAction};
use ssrl_link::*;

/// Every event `bytes` produce in a fresh decoder.
fn events<M: Message, const N: usize>(bytes: &[u8]) -> Vec<Result<Frame<M>, FrameError>> {
    Decoder::<M, N>::new().frames(bytes).collect()
}

fn request_events(bytes: &[u8]) -> Vec<Result<Frame<Request>, FrameError>> {
    events::<Request, REQUEST_MAX_PAYLOAD>(bytes)
}

fn reply_events(bytes: &[u8]) -> Vec<Result<Frame<Reply>, FrameError>> {
    events::<Reply, REPLY_MAX_PAYLOAD>(bytes)
}

#[test]
fn every_request_round_trips() {
    for (i, request) in requests().into_iter().enumerate() {
        let seq = (i as u16).wrapping_mul(40_503);
        let wire = encoded(seq, &request);
        assert!(
            wire.len() <= REQUEST_MAX_FRAME,
            "{request:?}: {} bytes",
            wire.len()
        );
        assert_eq!(
            wire.iter().filter(|&&b| b == 0).count(),
            1,
            "one delimiter, at the end"
        );
        assert_eq!(
            request_events(&wire),
            vec![Ok(Frame {
                seq,
                message: request
            })]
        );
    }
}

#[test]
fn every_reply_round_trips() {
    for (i, reply) in replies().into_iter().enumerate() {
        let seq = u16::MAX - i as u16;
        let wire = encoded(seq, &reply);
        assert!(
            wire.len() <= REPLY_MAX_FRAME,
            "{reply:?}: {} bytes",
            wire.len()
        );
        assert_eq!(
            reply_events(&wire),
            vec![Ok(Frame {
                seq,
                message: reply
            })]
        );
    }
}

#[test]
fn every_obstacle_message_round_trips() {
    for (i, request) in obstacle_requests().into_iter().enumerate() {
        let seq = (i as u16).wrapping_mul(40_503);
        let wire = encoded(seq, &request);
        assert!(wire.len() <= REQUEST_MAX_FRAME, "{request:?}");
        let got = events::<obstacle::Request, REQUEST_MAX_PAYLOAD>(&wire);
        // NaN is not equal to itself: compare the bits the frame carried.
        let Ok(frame) = &got[0] else {
            panic!("{got:?}")
        };
        assert_eq!(frame.seq, seq);
        assert_eq!(encoded(seq, &frame.message), wire, "{request:?}");
    }
    for (i, reply) in obstacle_replies().into_iter().enumerate() {
        let seq = u16::MAX - i as u16;
        let wire = encoded(seq, &reply);
        assert!(wire.len() <= REPLY_MAX_FRAME, "{reply:?}");
        assert_eq!(
            events::<obstacle::Reply, REPLY_MAX_PAYLOAD>(&wire),
            vec![Ok(Frame {
                seq,
                message: reply
            })]
        );
    }
}

#[test]
fn a_frame_of_one_task_is_never_taken_for_the_other() {
    let paper = Paper::ID;
    let other = Obstacle::ID;
    for request in requests() {
        assert_eq!(
            events::<obstacle::Request, REQUEST_MAX_PAYLOAD>(&encoded(7, &request)),
            vec![Err(FrameError::WrongTask { got: paper, seq: 7 })]
        );
    }
    for reply in replies() {
        assert_eq!(
            events::<obstacle::Reply, REPLY_MAX_PAYLOAD>(&encoded(7, &reply)),
            vec![Err(FrameError::WrongTask { got: paper, seq: 7 })]
        );
    }
    for request in obstacle_requests() {
        assert_eq!(
            request_events(&encoded(8, &request)),
            vec![Err(FrameError::WrongTask { got: other, seq: 8 })]
        );
    }
    for reply in obstacle_replies() {
        assert_eq!(
            reply_events(&encoded(8, &reply)),
            vec![Err(FrameError::WrongTask { got: other, seq: 8 })]
        );
    }
    let mut counts = FrameErrorCounts::default();
    counts.record(&FrameError::WrongTask { got: 2, seq: 0 });
    assert_eq!((counts.wrong_task, counts.total()), (1, 1));
}

#[test]
fn obstacle_readings_travel_bit_exactly() {
    let odd = [
        f32::from_bits(0x7FC0_1234),
        -0.0,
        f32::MIN_POSITIVE / 2.0,
        1.0,
        0.1,
        f32::from_bits(1),
        f32::NEG_INFINITY,
        0.999_999_9,
    ];
    let request = obstacle::Request::Observe {
        step: 3,
        observation: obstacle::Readings {
            readings: odd,
            contact: true,
        },
    };
    let got = events::<obstacle::Request, REQUEST_MAX_PAYLOAD>(&encoded(1, &request));
    let Ok(Frame {
        message: obstacle::Request::Observe { observation, .. },
        ..
    }) = &got[0]
    else {
        panic!("{got:?}")
    };
    assert_eq!(
        observation.readings.map(f32::to_bits),
        odd.map(f32::to_bits)
    );
    assert!(observation.contact);
}

#[test]
fn nan_travels_bit_exactly() {
    let nan = f32::from_bits(0x7FC0_1234);
    let reply = Reply::Step {
        step: 1,
        action: StepAction::Drive(WheelSpeeds {
            left_cm_s: nan,
            right_cm_s: -0.0,
        }),
    };
    let Ok(frame) = &reply_events(&encoded(9, &reply))[0] else {
        panic!("refused")
    };
    let Reply::Step {
        action: StepAction::Drive(speeds),
        ..
    } = frame.message
    else {
        panic!("{:?}", frame.message)
    };
    assert_eq!(speeds.left_cm_s.to_bits(), 0x7FC0_1234);
    assert_eq!(speeds.right_cm_s.to_bits(), (-0.0f32).to_bits());
    assert!(!speeds.is_finite());
}

#[test]
fn variant_counts_match_the_tags() {
    // The body's first byte is the variant tag; the largest tag is VARIANTS - 1.
    let tag = |wire: &[u8]| {
        let mut payload = wire[..wire.len() - 1].to_vec();
        let n = cobs::decode_in_place(&mut payload).unwrap();
        payload.truncate(n);
        payload[frame::HEADER_BYTES]
    };
    let request_tags: Vec<u8> = requests().iter().map(|r| tag(&encoded(1, r))).collect();
    assert_eq!(request_tags.iter().max(), Some(&(Request::VARIANTS - 1)));
    assert_eq!(
        request_tags
            .iter()
            .copied()
            .collect::<std::collections::BTreeSet<_>>()
            .len(),
        usize::from(Request::VARIANTS)
    );
    let reply_tags: Vec<u8> = replies().iter().map(|r| tag(&encoded(1, r))).collect();
    assert_eq!(reply_tags.iter().max(), Some(&(Reply::VARIANTS - 1)));
    assert_eq!(
        reply_tags
            .iter()
            .copied()
            .collect::<std::collections::BTreeSet<_>>()
            .len(),
        usize::from(Reply::VARIANTS)
    );
}

#[test]
fn largest_messages_fit_their_decoders() {
    let largest_request = requests()
        .iter()
        .map(|r| encoded(0, r).len())
        .max()
        .unwrap();
    let largest_reply = replies().iter().map(|r| encoded(0, r).len()).max().unwrap();
    let largest_obstacle_request = obstacle_requests()
        .iter()
        .map(|r| encoded(0, r).len())
        .max()
        .unwrap();
    let largest_obstacle_reply = obstacle_replies()
        .iter()
        .map(|r| encoded(0, r).len())
        .max()
        .unwrap();
    // Frame = payload + 1 COBS byte + delimiter. Each task's bound is attained: the
    // `Wire::MAX_BYTES` figures and the message bounds built on them are exact.
    assert_eq!(largest_request - 2, 30);
    assert_eq!(largest_request - 2, frame::request_payload::<Paper>());
    assert_eq!(largest_obstacle_request - 2, 48);
    assert_eq!(
        largest_obstacle_request - 2,
        frame::request_payload::<Obstacle>()
    );
    assert_eq!(largest_reply - 2, 90);
    assert_eq!(largest_reply - 2, frame::reply_payload::<Paper>());
    assert_eq!(
        largest_obstacle_reply - 2,
        frame::reply_payload::<Obstacle>()
    );
    assert_eq!(REQUEST_MAX_PAYLOAD, 48);
    assert_eq!(REPLY_MAX_PAYLOAD, 90);
    const { assert!(REPLY_MAX_PAYLOAD <= MAX_DECODER_PAYLOAD) };
}

#[test]
fn frame_sizes_of_a_control_step() {
    // The figures the crate docs quote (also printed by `--example frame_sizes`).
    let line = PackedLine([0xA5; PACKED_LINE_BYTES]);
    assert_eq!(
        encoded(
            0x1234,
            &Request::Observe {
                step: 999,
                observation: line
            }
        )
        .len(),
        29
    );
    let readings = obstacle::Readings {
        readings: [0.03; 8],
        contact: false,
    };
    assert_eq!(
        encoded(
            0x1234,
            &obstacle::Request::Observe {
                step: 999,
                observation: readings
            }
        )
        .len(),
        47
    );
    let drive = StepAction::Drive(WheelSpeeds {
        left_cm_s: 12.8,
        right_cm_s: -3.5,
    });
    assert_eq!(
        encoded(
            0x1234,
            &Reply::Step {
                step: 999,
                action: drive
            }
        )
        .len(),
        23
    );
}

#[test]
fn encoder_refuses_small_buffers_at_every_length() {
    for reply in replies() {
        let full = encoded(3, &reply);
        for len in 0..full.len() {
            let mut out = vec![0u8; len];
            assert_eq!(
                frame::encode(3, &reply, &mut out),
                Err(EncodeError::BufferTooSmall)
            );
        }
        let mut out = vec![0u8; full.len()];
        assert_eq!(frame::encode(3, &reply, &mut out), Ok(full.len()));
        assert_eq!(out, full);
    }
}

/// Frames of every message kind of both tasks, requests then replies, as (bytes,
/// is_request).
fn all_frames() -> Vec<(Vec<u8>, bool)> {
    let mut frames: Vec<(Vec<u8>, bool)> = requests()
        .iter()
        .map(|r| (encoded(0xBEEF, r), true))
        .collect();
    frames.extend(
        obstacle_requests()
            .iter()
            .map(|r| (encoded(0xBEEF, r), true)),
    );
    frames.extend(replies().iter().map(|r| (encoded(0xBEEF, r), false)));
    frames.extend(
        obstacle_replies()
            .iter()
            .map(|r| (encoded(0xBEEF, r), false)),
    );
    frames
}

/// Whether any event of `bytes` is a frame accepted by any decoder, of either task
/// and either direction.
fn accepts_any(bytes: &[u8], _is_request: bool) -> bool {
    request_events(bytes).iter().any(Result::is_ok)
        || reply_events(bytes).iter().any(Result::is_ok)
        || events::<obstacle::Request, REQUEST_MAX_PAYLOAD>(bytes)
            .iter()
            .any(Result::is_ok)
        || events::<obstacle::Reply, REPLY_MAX_PAYLOAD>(bytes)
            .iter()
            .any(Result::is_ok)
}

#[test]
fn every_single_bit_flip_is_refused() {
    let mut flips = 0;
    for (wire, is_request) in all_frames() {
        for bit in 0..wire.len() * 8 {
            let mut bad = wire.clone();
            bad[bit / 8] ^= 1 << (bit % 8);
            // A flipped delimiter leaves the frame open: a later delimiter ends it.
            bad.push(0);
            assert!(
                !accepts_any(&bad, is_request),
                "flip of bit {bit} accepted: {bad:02x?}"
            );
            flips += 1;
        }
    }
    assert!(flips > 16000, "{flips} flips");
}

#[test]
fn every_double_bit_flip_of_a_camera_frame_is_refused() {
    let wire = encoded(
        0x0102,
        &Request::Observe {
            step: 999,
            observation: PackedLine([0x6C; 15]),
        },
    );
    let bits = wire.len() * 8;
    for a in 0..bits {
        for b in a + 1..bits {
            let mut bad = wire.clone();
            bad[a / 8] ^= 1 << (a % 8);
            bad[b / 8] ^= 1 << (b % 8);
            bad.push(0);
            assert!(!accepts_any(&bad, true), "flips {a}, {b} accepted");
        }
    }
}

#[test]
fn every_truncation_is_refused() {
    for (wire, is_request) in all_frames() {
        for keep in 0..wire.len() - 1 {
            let mut cut = wire[..keep].to_vec();
            cut.push(0);
            assert!(!accepts_any(&cut, is_request), "prefix of {keep} accepted");
            if keep > 0 {
                let refused = if is_request {
                    events::<obstacle::Request, REQUEST_MAX_PAYLOAD>(&cut)
                        .iter()
                        .filter(|e| e.is_err())
                        .count()
                } else {
                    events::<obstacle::Reply, REPLY_MAX_PAYLOAD>(&cut)
                        .iter()
                        .filter(|e| e.is_err())
                        .count()
                };
                assert_eq!(refused, 1, "a cut frame is one refusal");
            }
        }
    }
}

#[test]
fn garbage_before_a_delimiter_is_skipped() {
    let first = encoded(1, &Request::Status);
    let second = encoded(2, &Request::BeginTrial { trial: 4 });
    let mut stream = Vec::new();
    stream.extend_from_slice(b"\x01\x02\x03 line noise \xff\xfe");
    stream.push(0);
    stream.extend_from_slice(&first);
    stream.extend_from_slice(&[0x55; 300]); // longer than the buffer
    stream.push(0);
    stream.extend_from_slice(&[0, 0, 0]); // empty frames
    stream.extend_from_slice(&second);
    let got = request_events(&stream);
    assert_eq!(
        got,
        vec![
            Err(FrameError::BadCobs),
            Ok(Frame {
                seq: 1,
                message: Request::Status
            }),
            Err(FrameError::TooLong),
            Ok(Frame {
                seq: 2,
                message: Request::BeginTrial { trial: 4 }
            }),
        ]
    );
}

#[test]
fn garbage_run_into_a_frame_costs_that_frame_only() {
    let first = encoded(1, &Request::Status);
    let second = encoded(2, &Request::Stop);
    let mut stream = b"\x07\x07\x07".to_vec(); // no delimiter: runs into the first frame
    stream.extend_from_slice(&first);
    stream.extend_from_slice(&second);
    let got = request_events(&stream);
    assert_eq!(got.len(), 2);
    assert!(got[0].is_err());
    assert_eq!(
        got[1],
        Ok(Frame {
            seq: 2,
            message: Request::Stop
        })
    );
}

#[test]
fn bytes_fed_one_by_one_or_in_chunks_decode_alike() {
    let mut stream = Vec::new();
    for (i, reply) in replies().iter().enumerate() {
        stream.extend_from_slice(&encoded(i as u16, reply));
    }
    let whole = reply_events(&stream);
    assert_eq!(whole.len(), replies().len());
    assert!(whole.iter().all(Result::is_ok));
    for chunk in [1, 2, 3, 7, 64, 1000] {
        let mut decoder = ReplyDecoder::<Paper>::new();
        let mut got = Vec::new();
        for piece in stream.chunks(chunk) {
            got.extend(decoder.frames(piece));
        }
        assert_eq!(got, whole, "chunks of {chunk}");
        let mut decoder = ReplyDecoder::<Paper>::new();
        let one_by_one: Vec<_> = stream.iter().filter_map(|&b| decoder.feed(b)).collect();
        assert_eq!(one_by_one, whole);
    }
}

#[test]
fn sound_frames_with_bad_headers_get_typed_errors() {
    let seq = 0x4321u16;
    let [lo, hi] = seq.to_le_bytes();
    let h = |version: u8, direction: u8| vec![version, direction, Paper::ID, lo, hi];
    let with = |mut header: Vec<u8>, body: &[u8]| {
        header.extend_from_slice(body);
        frame_around(&header)
    };
    let ours = PROTOCOL_VERSION;
    let to_robot = Direction::HostToRobot as u8;
    let to_host = Direction::RobotToHost as u8;
    let cases: Vec<(Vec<u8>, FrameError)> = vec![
        (
            with(h(ours + 1, to_robot), &[5]),
            FrameError::WrongVersion { got: ours + 1, seq },
        ),
        (
            with(h(ours, to_host), &[5]),
            FrameError::WrongDirection { got: to_host, seq },
        ),
        (
            frame_around(&[ours, to_robot, Obstacle::ID, lo, hi, 5]),
            FrameError::WrongTask {
                got: Obstacle::ID,
                seq,
            },
        ),
        (
            frame_around(&[ours, to_robot, 0, lo, hi, 5]),
            FrameError::WrongTask { got: 0, seq },
        ),
        (
            with(h(ours, to_robot), &[Request::VARIANTS]),
            FrameError::UnknownMessage {
                tag: Request::VARIANTS,
                seq,
            },
        ),
        (
            with(h(ours, to_robot), &[0x80, 0x00]),
            FrameError::UnknownMessage { tag: 0x80, seq },
        ),
        // BeginTrial without its trial number.
        (with(h(ours, to_robot), &[1]), FrameError::Malformed { seq }),
        // Hello with a byte too many.
        (
            with(h(ours, to_robot), &[0, 1, 9]),
            FrameError::NonCanonical { seq },
        ),
        // BeginTrial { trial: 1 } with an over-long varint (0x81 0x00 = 1).
        (
            with(h(ours, to_robot), &[1, 0x81, 0x00]),
            FrameError::NonCanonical { seq },
        ),
        // An EndTrial whose colour is no colour.
        (
            with(h(ours, to_robot), &[3, 1, 1, 0, 3, 0, 0, 0, 0]),
            FrameError::Malformed { seq },
        ),
        (
            frame_around(&[ours, to_robot, Paper::ID, lo]),
            FrameError::TooShort,
        ),
    ];
    for (wire, expected) in cases {
        let got = request_events(&wire);
        assert_eq!(got, vec![Err(expected)], "{wire:02x?}");
        assert_eq!(
            expected.seq(),
            if expected == FrameError::TooShort {
                None
            } else {
                Some(seq)
            }
        );
    }
    // The valid twin of the over-long varint case is accepted.
    assert_eq!(
        request_events(&with(h(ours, to_robot), &[1, 0x01])),
        vec![Ok(Frame {
            seq,
            message: Request::BeginTrial { trial: 1 }
        })]
    );
}

#[test]
fn a_request_decoder_refuses_reply_sized_frames_as_too_long() {
    let big = encoded(1, &Reply::Status(largest_status())); // the largest reply
    assert_eq!(
        RequestDecoder::<Paper>::new()
            .frames(&big)
            .collect::<Vec<_>>(),
        vec![Err(FrameError::TooLong)]
    );
}

/// A task whose observation is one byte too many for the fixed request buffer.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum TooBig {}

#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
struct Wide([u8; 32], [u8; 2]);

impl Wire for Wide {
    const MAX_BYTES: usize = 34;
}

impl LinkTask for TooBig {
    const ID: u8 = 99;
    const NAME: &'static str = "too big";
    type Observation = Wide;
    type Command = WheelSpeeds;
    type Event = obstacle::Collided;
    type Value = ();
    type Sensed = Wide;
    type Actuated = WheelSpeeds;
    type Ending = obstacle::Collided;
    type Worth = ();
    fn observation(sensed: &Wide) -> Wide {
        *sensed
    }
    fn sense(observation: &Wide) -> Result<Wide, ssrl_nostd::Error> {
        Ok(*observation)
    }
    fn command(actuated: &WheelSpeeds) -> WheelSpeeds {
        *actuated
    }
    fn actuated(command: &WheelSpeeds) -> WheelSpeeds {
        *command
    }
    fn event(ending: obstacle::Collided) -> obstacle::Collided {
        ending
    }
    fn ending(event: obstacle::Collided) -> obstacle::Collided {
        event
    }
    fn value(_: ()) {}
    fn worth(_: ()) {}
}

#[test]
fn the_buffer_bound_is_exact_one_byte_past_it() {
    // The obstacle task's 33-byte observation fills the request buffer exactly; one
    // byte more is past it, so `Link::<TooBig, _>::new` would not compile (the
    // compile-time check every end evaluates compares these same figures).
    assert_eq!(frame::request_payload::<Obstacle>(), REQUEST_MAX_PAYLOAD);
    assert_eq!(frame::request_payload::<TooBig>(), REQUEST_MAX_PAYLOAD + 1);
    // And its largest request really takes that many bytes: the encoder writes it,
    // the fixed-size decoder refuses it as too long.
    let request = ssrl_link::Request::<TooBig>::Observe {
        step: u32::MAX,
        observation: Wide([0xA5; 32], [0x5A; 2]),
    };
    let mut out = [0u8; 2 * REQUEST_MAX_FRAME];
    let n = frame::encode(1, &request, &mut out).unwrap();
    assert_eq!(n, REQUEST_MAX_PAYLOAD + 1 + 2);
    assert_eq!(
        events::<ssrl_link::Request<TooBig>, REQUEST_MAX_PAYLOAD>(&out[..n]),
        vec![Err(FrameError::TooLong)]
    );
}
