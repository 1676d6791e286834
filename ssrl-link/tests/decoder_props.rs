//! Properties of the decoder over arbitrary input: it never panics, and it accepts a
//! frame only as the exact bytes the encoder writes for it.

mod common;

use common::{encoded, frame_around, obstacle_replies, obstacle_requests, replies, requests};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use ssrl_link::frame::{Decoder, Frame, FrameError};
use ssrl_link::obstacle::{self, Obstacle, Readings};
use ssrl_link::paper::{Light, Paper, Reply, Request, StepAction, TrialReport};
use ssrl_link::*;
use ssrl_nostd::paper::vision::LightColour;

fn config(cases: u32, seed: u64) -> ProptestConfig {
    ProptestConfig {
        cases,
        rng_seed: RngSeed::Fixed(seed),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

/// Feeds `bytes` in pieces of the given sizes; checks every accepted frame is exactly
/// the bytes since the previous delimiter; returns the events.
fn check_stream<M: Message + PartialEq + std::fmt::Debug, const N: usize>(
    bytes: &[u8],
    pieces: &[usize],
) -> Vec<Result<Frame<M>, FrameError>> {
    let mut decoder = Decoder::<M, N>::new();
    let mut events = Vec::new();
    let mut frame_start = 0;
    let mut at = 0;
    let mut sizes = pieces.iter().cycle();
    while at < bytes.len() {
        let size = (*sizes.next().unwrap_or(&1)).clamp(1, bytes.len() - at);
        let mut piece = &bytes[at..at + size];
        let mut piece_at = at;
        while !piece.is_empty() {
            let (taken, event) = decoder.push(piece);
            assert!(taken >= 1 && taken <= piece.len());
            let end = piece_at + taken; // one past the last byte taken
            if let Some(event) = event {
                assert_eq!(bytes[end - 1], 0, "events come at delimiters only");
                if let Ok(frame) = &event {
                    assert_eq!(encoded(frame.seq, &frame.message), bytes[frame_start..end]);
                }
                events.push(event);
            }
            for (i, &b) in bytes[piece_at..end].iter().enumerate() {
                if b == 0 {
                    frame_start = piece_at + i + 1;
                }
            }
            piece = &piece[taken..];
            piece_at = end;
        }
        at += size;
    }
    events
}

/// Checks `bytes` in every decoder: both directions of both tasks; whether any
/// accepted a frame.
fn check_both(bytes: &[u8], pieces: &[usize]) -> bool {
    let a = check_stream::<Request, REQUEST_MAX_PAYLOAD>(bytes, pieces)
        .iter()
        .any(Result::is_ok);
    let b = check_stream::<Reply, REPLY_MAX_PAYLOAD>(bytes, pieces)
        .iter()
        .any(Result::is_ok);
    let c = check_stream::<obstacle::Request, REQUEST_MAX_PAYLOAD>(bytes, pieces)
        .iter()
        .any(Result::is_ok);
    let d = check_stream::<obstacle::Reply, REPLY_MAX_PAYLOAD>(bytes, pieces)
        .iter()
        .any(Result::is_ok);
    a || b || c || d
}

/// Bytes biased towards what frames are made of: zeros, small codes, header bytes.
fn frameish_byte() -> impl Strategy<Value = u8> {
    prop_oneof![
        4 => any::<u8>(),
        2 => Just(0u8),
        1 => 1u8..=8,
        1 => prop_oneof![Just(PROTOCOL_VERSION), Just(b'H'), Just(b'R'), Just(Paper::ID), Just(Obstacle::ID)],
    ]
}

proptest! {
    #![proptest_config(config(3000, 0x114e_c0de))]

    #[test]
    fn arbitrary_bytes_never_panic_nor_pass(
        bytes in proptest::collection::vec(any::<u8>(), 0..700),
        pieces in proptest::collection::vec(1usize..80, 1..8),
    ) {
        check_both(&bytes, &pieces);
    }

    #[test]
    fn frameish_bytes_never_panic_nor_pass(
        bytes in proptest::collection::vec(frameish_byte(), 0..400),
        pieces in proptest::collection::vec(1usize..40, 1..8),
    ) {
        check_both(&bytes, &pieces);
    }
}

proptest! {
    #![proptest_config(config(20_000, 0xC4C_B0D1))]

    /// Frames with a correct CRC around arbitrary bodies reach the body decoder; it
    /// accepts only canonical bodies.
    #[test]
    fn sound_frames_with_arbitrary_bodies(
        version in prop_oneof![8 => Just(PROTOCOL_VERSION), 1 => any::<u8>()],
        direction in prop_oneof![Just(b'H'), Just(b'R'), any::<u8>()],
        task in prop_oneof![4 => Just(Paper::ID), 4 => Just(Obstacle::ID), 1 => any::<u8>()],
        seq in any::<u16>(),
        tag in 0u8..12,
        rest in proptest::collection::vec(frameish_byte(), 0..44),
    ) {
        let [lo, hi] = seq.to_le_bytes();
        let mut payload = vec![version, direction, task, lo, hi, tag];
        payload.extend_from_slice(&rest);
        let wire = frame_around(&payload);
        for events in [
            check_stream::<Request, REQUEST_MAX_PAYLOAD>(&wire, &[wire.len()])
                .into_iter().map(|e| e.map(|f| f.seq)).collect::<Vec<_>>(),
            check_stream::<Reply, REPLY_MAX_PAYLOAD>(&wire, &[3])
                .into_iter().map(|e| e.map(|f| f.seq)).collect(),
            check_stream::<obstacle::Request, REQUEST_MAX_PAYLOAD>(&wire, &[wire.len()])
                .into_iter().map(|e| e.map(|f| f.seq)).collect::<Vec<_>>(),
            check_stream::<obstacle::Reply, REPLY_MAX_PAYLOAD>(&wire, &[3])
                .into_iter().map(|e| e.map(|f| f.seq)).collect(),
        ] {
            prop_assert_eq!(events.len(), 1);
            match events[0] {
                Ok(s) => prop_assert_eq!(s, seq),
                Err(e) => prop_assert!(matches!(e, FrameError::TooLong) || e.seq() == Some(seq)),
            }
        }
    }

    /// Up to five bit flips anywhere in a real frame never make it accepted as
    /// anything (CRC-32C has Hamming distance 6 at these lengths; flips in COBS code
    /// bytes are caught by the COBS structure or the CRC).
    #[test]
    fn few_bit_flips_are_refused(
        which in 0usize..1000,
        flips in proptest::collection::btree_set(any::<u16>(), 1..=5),
    ) {
        let all: Vec<Vec<u8>> = requests().iter().map(|r| encoded(7, r))
            .chain(replies().iter().map(|r| encoded(7, r)))
            .chain(obstacle_requests().iter().map(|r| encoded(7, r)))
            .chain(obstacle_replies().iter().map(|r| encoded(7, r))).collect();
        let wire = &all[which % all.len()];
        let bits = wire.len() * 8;
        let positions: std::collections::BTreeSet<usize> =
            flips.iter().map(|&f| f as usize % bits).collect();
        let mut bad = wire.clone();
        for p in &positions {
            bad[p / 8] ^= 1 << (p % 8);
        }
        bad.push(0);
        let accepted = check_both(&bad, &[5]);
        prop_assert!(!accepted, "flips {:?} of {:02x?} accepted", positions, wire);
    }
}

/// Arbitrary replies (floats and byte strings included).
fn reply_strategy() -> impl Strategy<Value = Reply> {
    let speeds = (any::<u32>(), any::<u32>()).prop_map(|(l, r)| WheelSpeeds {
        left_cm_s: f32::from_bits(l),
        right_cm_s: f32::from_bits(r),
    });
    let report = prop_oneof![
        (0u8..3, any::<u32>()).prop_map(|(c, steps)| TrialReport::Ended {
            event: Light([LightColour::Red, LightColour::Green, LightColour::Blue][usize::from(c)]),
            steps
        }),
        (
            any::<u32>(),
            any::<u32>(),
            any::<u32>(),
            proptest::option::of(any::<u32>())
        )
            .prop_map(|(steps, trial, reward, expected)| TrialReport::TimedOut {
                steps,
                ack: TrialEndAck {
                    trial,
                    reward: f32::from_bits(reward),
                    expected_reward: expected.map(f32::from_bits),
                    update: Update::Applied,
                },
            }),
    ];
    prop_oneof![
        (any::<u32>(), report).prop_map(|(trial, report)| Reply::Outcome { trial, report }),
        (any::<u32>(), speeds).prop_map(|(step, s)| Reply::Step {
            step,
            action: StepAction::Drive(s)
        }),
        (
            (any::<u32>(), any::<u32>(), any::<u32>()),
            any::<u64>(),
            any::<u8>(),
            any::<u64>(),
            proptest::option::of(any::<u32>()),
            (
                any::<bool>(),
                proptest::option::of((any::<u32>(), any::<u32>()))
            ),
            [any::<u32>(), any::<u32>(), any::<u32>(), any::<u32>()],
        )
            .prop_map(
                |(
                    (trials, refused, abandoned),
                    steps,
                    version,
                    digest,
                    in_trial,
                    (healthy, last),
                    l,
                )| {
                    Reply::Status(Status {
                        version,
                        controller: Some(ControllerKind::Learner),
                        in_trial,
                        trials,
                        refused,
                        abandoned,
                        steps,
                        digest,
                        healthy,
                        last_end: last.map(|(trial, bits)| TrialEndAck {
                            trial,
                            reward: f32::from_bits(bits),
                            expected_reward: None,
                            update: Update::Applied,
                        }),
                        link: LinkCounters {
                            frames_ok: l[0],
                            frames_refused: l[1],
                            duplicates: l[2],
                            garbled_sent: l[3],
                        },
                    })
                }
            ),
        (any::<u64>(), any::<u32>(), any::<u64>(), any::<u32>()).prop_map(
            |(seed, window, digest, max_steps)| {
                Reply::LifetimeBegun(LifetimeAck {
                    controller: ControllerKind::RandomControl,
                    seed,
                    window,
                    max_steps,
                    digest,
                })
            }
        ),
        (
            any::<u32>(),
            any::<u32>(),
            proptest::option::of(any::<u32>())
        )
            .prop_map(|(trial, r, e)| {
                Reply::TrialEnded(TrialEndAck {
                    trial,
                    reward: f32::from_bits(r),
                    expected_reward: e.map(f32::from_bits),
                    update: Update::Applied,
                })
            }),
    ]
}

proptest! {
    #![proptest_config(config(2000, 0x5EED))]

    /// A stream of arbitrary replies, cut anywhere, decodes to the same replies.
    #[test]
    fn arbitrary_replies_round_trip_in_any_chunking(
        replies in proptest::collection::vec((any::<u16>(), reply_strategy()), 1..12),
        pieces in proptest::collection::vec(1usize..50, 1..6),
    ) {
        let mut wire = Vec::new();
        for (seq, reply) in &replies {
            wire.extend_from_slice(&encoded(*seq, reply));
        }
        let events = check_stream::<Reply, REPLY_MAX_PAYLOAD>(&wire, &pieces);
        prop_assert_eq!(events.len(), replies.len());
        for (event, (seq, reply)) in events.iter().zip(&replies) {
            let frame = event.as_ref().expect("a sound frame is accepted");
            prop_assert_eq!(frame.seq, *seq);
            // Compare encodings: NaN != NaN, but its bits travel exactly.
            prop_assert_eq!(encoded(0, &frame.message), encoded(0, reply));
        }
    }
}

/// The sound-frame property above is only as good as the bodies it tries: over a
/// fixed sample of bodies behind a correct CRC, every outcome of the body check
/// occurs, and every accepted frame re-encodes to its own bytes.
#[test]
fn sound_random_bodies_reach_every_outcome() {
    let mut x = 0x2545_f491_4f6c_dd1du64;
    let mut next = move || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        x
    };
    let mut counts = std::collections::BTreeMap::<&str, u32>::new();
    for _ in 0..50_000 {
        let len = (next() % 24) as usize;
        let tag = (next() % (u64::from(Reply::VARIANTS) + 2)) as u8;
        let mut payload = vec![PROTOCOL_VERSION, b'R', Paper::ID, 1, 0, tag];
        payload.extend((0..len).map(|_| match next() % 4 {
            0 => 0,
            1 => 1,
            _ => next() as u8,
        }));
        let wire = frame_around(&payload);
        let events = check_stream::<Reply, REPLY_MAX_PAYLOAD>(&wire, &[wire.len()]);
        let kind = match events.as_slice() {
            [Ok(_)] => "accepted",
            [Err(FrameError::UnknownMessage { .. })] => "unknown",
            [Err(FrameError::Malformed { .. })] => "malformed",
            [Err(FrameError::NonCanonical { .. })] => "non-canonical",
            other => panic!("{other:?}"),
        };
        *counts.entry(kind).or_default() += 1;
    }
    for kind in ["accepted", "unknown", "malformed", "non-canonical"] {
        assert!(counts.get(kind).copied().unwrap_or(0) > 100, "{counts:?}");
    }
}

/// Arbitrary obstacle-task observations: any bits in every reading.
fn obstacle_request_strategy() -> impl Strategy<Value = obstacle::Request> {
    let readings =
        (proptest::array::uniform8(any::<u32>()), any::<bool>()).prop_map(|(bits, contact)| {
            Readings {
                readings: bits.map(f32::from_bits),
                contact,
            }
        });
    prop_oneof![
        (any::<u32>(), readings)
            .prop_map(|(step, observation)| obstacle::Request::Observe { step, observation }),
        (any::<u32>(), any::<u32>(), any::<bool>()).prop_map(|(trial, steps, collided)| {
            obstacle::Request::EndTrial {
                trial,
                steps,
                result: if collided {
                    obstacle::TrialResult::Ended {
                        event: obstacle::Collided,
                        value: (),
                    }
                } else {
                    obstacle::TrialResult::TimedOut
                },
            }
        }),
    ]
}

proptest! {
    #![proptest_config(config(2000, 0x0b57_ac1e))]

    /// A stream of arbitrary obstacle requests, cut anywhere, decodes to the very
    /// bits sent; the robot takes a reading exactly when it is in [0, 1], and then
    /// as sent; the camera task's decoder refuses every frame as another task's.
    #[test]
    fn arbitrary_obstacle_requests_round_trip_bit_for_bit(
        requests in proptest::collection::vec((any::<u16>(), obstacle_request_strategy()), 1..10),
        pieces in proptest::collection::vec(1usize..60, 1..6),
    ) {
        let mut wire = Vec::new();
        for (seq, request) in &requests {
            wire.extend_from_slice(&encoded(*seq, request));
        }
        let events = check_stream::<obstacle::Request, REQUEST_MAX_PAYLOAD>(&wire, &pieces);
        prop_assert_eq!(events.len(), requests.len());
        for (event, (seq, request)) in events.iter().zip(&requests) {
            let frame = event.as_ref().expect("a sound frame is accepted");
            prop_assert_eq!(frame.seq, *seq);
            prop_assert_eq!(encoded(0, &frame.message), encoded(0, request));
            if let (obstacle::Request::Observe { observation: got, .. },
                    obstacle::Request::Observe { observation: sent, .. }) = (&frame.message, request) {
                prop_assert_eq!(got.readings.map(f32::to_bits), sent.readings.map(f32::to_bits));
                let in_range = sent.readings.iter().all(|r| (0.0..=1.0).contains(r));
                match Obstacle::sense(got) {
                    Ok(p) => {
                        prop_assert!(in_range);
                        prop_assert_eq!(p.readings.map(f32::to_bits), sent.readings.map(f32::to_bits));
                        prop_assert_eq!(p.contact, sent.contact);
                    }
                    Err(ssrl_nostd::Error::InputOutOfRange { index }) => {
                        prop_assert!(!(0.0..=1.0).contains(&sent.readings[index]));
                        prop_assert!(sent.readings[..index].iter().all(|r| (0.0..=1.0).contains(r)));
                    }
                    Err(other) => prop_assert!(false, "{other:?}"),
                }
            }
        }
        let paper = check_stream::<Request, REQUEST_MAX_PAYLOAD>(&wire, &pieces);
        let wrong_task = |e: &Result<Frame<Request>, FrameError>| {
            matches!(e, Err(FrameError::WrongTask { got: 2, .. }))
        };
        prop_assert!(paper.iter().all(wrong_task));
    }
}
