//! The brain under arbitrary sessions: any sequence of well-formed requests — in any
//! order, with any fields, poisoned rewards, wrong steps and trials, repeats, new
//! sessions — mixed with arbitrary noise, never panics, answers every request it
//! carries out exactly once, and leaves its controller healthy: μ finite, σ within
//! its bounds, and the lifetime's counts consistent with the trials it began. For
//! both tasks: one session builder, one property, each task's strategies (the
//! obstacle task's readings any bits, NaN and out-of-range ones among them).

mod common;

use common::{Drained, MemIo};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use ssrl_link::brain::{Brain, Controllers};
use ssrl_link::frame::{self, REQUEST_MAX_FRAME};
use ssrl_link::obstacle::{self, Collided, Obstacle, Readings};
use ssrl_link::paper::{
    Light, PACKED_LINE_BYTES, PackedLine, Paper, Reply, Request, StepAction, TrialResult,
};
use ssrl_link::*;
use ssrl_nostd::paper::vision::LightColour;

/// A camera line: arbitrary, or one light everywhere (which ends a trial).
fn line() -> impl Strategy<Value = PackedLine> {
    prop_oneof![
        2 => any::<[u8; PACKED_LINE_BYTES]>().prop_map(PackedLine),
        1 => prop_oneof![Just(0x55u8), Just(0xAA), Just(0xFF)]
            .prop_map(|b| PackedLine([b; PACKED_LINE_BYTES])),
    ]
}

fn request() -> impl Strategy<Value = Request> {
    let colour = prop_oneof![
        Just(LightColour::Red),
        Just(LightColour::Green),
        Just(LightColour::Blue)
    ];
    let result = prop_oneof![
        Just(TrialResult::TimedOut),
        (colour.clone(), any::<u32>()).prop_map(|(colour, bits)| TrialResult::Ended {
            event: Light(colour),
            value: f32::from_bits(bits)
        }),
        (colour, prop_oneof![Just(0.9f32), Just(0.5), Just(0.1)]).prop_map(
            |(colour, raw_value)| TrialResult::Ended {
                event: Light(colour),
                value: raw_value
            }
        ),
    ];
    prop_oneof![
        1 => Just(Request::Hello { version: PROTOCOL_VERSION }),
        2 => (
            any::<bool>(),
            any::<u64>(),
            prop_oneof![Just(0u32), 1u32..=900, Just(u32::MAX)],
            prop_oneof![1 => Just(0u32), 1 => 1u32..=3, 14 => Just(1000)],
        )
            .prop_map(|(learner, seed, window, max_steps)| Request::BeginLifetime {
                controller: if learner { ControllerKind::Learner } else { ControllerKind::RandomControl },
                seed,
                window,
                max_steps,
            }),
        4 => (0u32..4).prop_map(|trial| Request::BeginTrial { trial }),
        12 => (0u32..3, line())
            .prop_map(|(step, line)| Request::Observe { step, observation: line }),
        4 => (0u32..4, 0u32..3, result)
            .prop_map(|(trial, steps, result)| Request::EndTrial { trial, steps, result }),
        4 => (0u32..2).prop_map(|trial| Request::AbandonTrial { trial }),
        2 => Just(Request::Status),
    ]
}

/// One thing on the wire: a request with a sequence number step (0: a repeat of
/// the last, 1: the next, more: a gap, `u16::MAX`: an older one), noise, or a
/// whole well-formed trial (the next index since the last lifetime began, `steps`
/// dark frames, then a light, then its ending with `raw_value`), or a well-formed
/// trial abandoned after `steps` dark frames.
#[derive(Clone, Debug)]
enum Item<K: LinkTask> {
    Request(ssrl_link::Request<K>, u16),
    Noise(Vec<u8>),
    /// `steps` quiet observations, then `ending` (which ends the trial), then
    /// `EndTrial` with `result`.
    Trial {
        steps: u32,
        quiet: K::Observation,
        ending: K::Observation,
        result: ssrl_link::TrialResult<K>,
    },
    Abandoned {
        steps: u32,
        quiet: K::Observation,
    },
}

/// The camera line of one light everywhere.
fn lit(colour: LightColour) -> PackedLine {
    PackedLine([[0x55, 0xAA, 0xFF][colour as usize]; PACKED_LINE_BYTES])
}

const DARK: PackedLine = PackedLine([0; PACKED_LINE_BYTES]);

fn item() -> impl Strategy<Value = Item<Paper>> {
    let colour = prop_oneof![
        Just(LightColour::Red),
        Just(LightColour::Green),
        Just(LightColour::Blue)
    ];
    let raw = prop_oneof![
        6 => prop_oneof![Just(0.9f32), Just(0.5), Just(0.1)],
        1 => any::<u32>().prop_map(f32::from_bits),
    ];
    prop_oneof![
        12 => (request(), prop_oneof![8 => Just(1u16), 1 => Just(0u16), 1 => 2u16..5, 1 => Just(u16::MAX)])
            .prop_map(|(r, step)| Item::Request(r, step)),
        1 => proptest::collection::vec(any::<u8>(), 1..40).prop_map(Item::Noise),
        4 => (0u32..5, colour, raw).prop_map(|(steps, colour, raw_value)| Item::Trial {
            steps,
            quiet: DARK,
            ending: lit(colour),
            result: TrialResult::Ended { event: Light(colour), value: raw_value },
        }),
        1 => (0u32..3).prop_map(|steps| Item::Abandoned { steps, quiet: DARK }),
    ]
}

/// Obstacle readings: in range, or any bits (NaN, ±∞, negative, past 1); the
/// contact flag either way.
fn readings() -> impl Strategy<Value = Readings> {
    let reading = prop_oneof![
        4 => 0.0f32..=1.0,
        1 => prop_oneof![Just(0.0f32), Just(1.0), Just(-0.0)],
        1 => any::<u32>().prop_map(f32::from_bits),
    ];
    (
        proptest::array::uniform8(reading),
        prop_oneof![4 => Just(false), 1 => Just(true)],
    )
        .prop_map(|(readings, contact)| Readings { readings, contact })
}

fn obstacle_request() -> impl Strategy<Value = obstacle::Request> {
    let result = prop_oneof![
        Just(obstacle::TrialResult::TimedOut),
        Just(obstacle::TrialResult::Ended {
            event: Collided,
            value: ()
        }),
    ];
    prop_oneof![
        1 => Just(obstacle::Request::Hello { version: PROTOCOL_VERSION }),
        2 => (
            any::<bool>(),
            any::<u64>(),
            prop_oneof![Just(0u32), 1u32..=900, Just(u32::MAX)],
            prop_oneof![1 => Just(0u32), 1 => 1u32..=3, 14 => Just(1000)],
        )
            .prop_map(|(learner, seed, window, max_steps)| obstacle::Request::BeginLifetime {
                controller: if learner { ControllerKind::Learner } else { ControllerKind::RandomControl },
                seed,
                window,
                max_steps,
            }),
        4 => (0u32..4).prop_map(|trial| obstacle::Request::BeginTrial { trial }),
        12 => (0u32..3, readings())
            .prop_map(|(step, observation)| obstacle::Request::Observe { step, observation }),
        4 => (0u32..4, 0u32..3, result)
            .prop_map(|(trial, steps, result)| obstacle::Request::EndTrial { trial, steps, result }),
        4 => (0u32..2).prop_map(|trial| obstacle::Request::AbandonTrial { trial }),
        2 => Just(obstacle::Request::Status),
    ]
}

fn obstacle_item() -> impl Strategy<Value = Item<Obstacle>> {
    let free = Readings::default();
    let touching = Readings {
        readings: [1.0, 0.5, 0.0, 0.0, 0.0, 0.0, 0.25, 1.0],
        contact: true,
    };
    prop_oneof![
        12 => (obstacle_request(), prop_oneof![8 => Just(1u16), 1 => Just(0u16), 1 => 2u16..5, 1 => Just(u16::MAX)])
            .prop_map(|(r, step)| Item::Request(r, step)),
        1 => proptest::collection::vec(any::<u8>(), 1..60).prop_map(Item::Noise),
        4 => (0u32..5).prop_map(move |steps| Item::Trial {
            steps,
            quiet: free,
            ending: touching,
            result: obstacle::TrialResult::Ended { event: Collided, value: () },
        }),
        1 => (0u32..3).prop_map(move |steps| Item::Abandoned { steps, quiet: free }),
    ]
}

/// Runs one session of `items` (after a Hello, before a Stop) through a brain;
/// returns how serving ended, the link's counters, the replies and the brain.
type Session<K> = (
    Result<(), LinkError<Drained>>,
    LinkStats,
    Vec<ssrl_link::Reply<K>>,
    Brain<K>,
);

fn session<K: RobotTask>(items: &[Item<K>]) -> Session<K> {
    use ssrl_link::Request;
    let mut wire = Vec::new();
    let send = |seq: u16, request: &Request<K>, wire: &mut Vec<u8>| {
        let mut frame = [0u8; REQUEST_MAX_FRAME];
        let n = frame::encode(seq, request, &mut frame).unwrap();
        wire.push(0);
        wire.extend_from_slice(&frame[..n]);
    };
    let mut seq = 0u16;
    let hello = Request::Hello {
        version: PROTOCOL_VERSION,
    };
    send(seq, &hello, &mut wire);
    let mut next_trial = 0u32;
    for item in items {
        match item {
            Item::Request(request, step) => {
                seq = seq.wrapping_add(*step);
                if let Request::BeginLifetime { .. } = request {
                    next_trial = 0;
                }
                send(seq, request, &mut wire);
            }
            Item::Noise(bytes) => wire.extend_from_slice(bytes),
            &Item::Abandoned { steps, quiet } => {
                // The same index begins again next.
                let trial = next_trial;
                let dark = quiet;
                let requests = std::iter::once(Request::BeginTrial { trial })
                    .chain((0..steps).map(|step| Request::Observe {
                        step,
                        observation: dark,
                    }))
                    .chain([Request::AbandonTrial { trial }]);
                for request in requests {
                    seq = seq.wrapping_add(1);
                    send(seq, &request, &mut wire);
                }
            }
            &Item::Trial {
                steps,
                quiet,
                ending,
                result,
            } => {
                let trial = next_trial;
                next_trial += 1;
                let (dark, lit) = (quiet, ending);
                let requests = std::iter::once(Request::BeginTrial { trial })
                    .chain((0..steps).map(|step| Request::Observe {
                        step,
                        observation: dark,
                    }))
                    .chain([
                        Request::Observe {
                            step: steps,
                            observation: lit,
                        },
                        Request::EndTrial {
                            trial,
                            steps,
                            result,
                        },
                    ]);
                for request in requests {
                    seq = seq.wrapping_add(1);
                    send(seq, &request, &mut wire);
                }
            }
        }
    }
    // End with Stop, after a delimiter that closes any noise.
    send(seq.wrapping_add(1), &Request::Stop, &mut wire);

    let mut link = Link::<K, _>::new(MemIo {
        rx: wire.into_iter().collect(),
        tx: Vec::new(),
    });
    let mut brain = Brain::<K>::new();
    let served = brain.serve(&mut link, &mut ());
    let stats = *link.stats();
    // Repeats answered from the cache are the same reply again: keep the first.
    let mut seen = std::collections::HashSet::new();
    let replies = common::decode_replies_of::<K>(&link.transport().tx)
        .into_iter()
        .filter(|f| {
            matches!(f.message, ssrl_link::Reply::Garbled)
                || seen.insert((f.seq, format!("{:?}", f.message)))
        })
        .map(|f| f.message)
        .collect();
    (served, stats, replies, brain)
}

/// The property, for any task: serving ends at Stop (or where noise swallowed it),
/// every delivered request got exactly one answer, the learner is healthy.
fn check_sound<K, const I: usize, const O: usize, const W: usize>(
    items: &[Item<K>],
) -> Result<(), TestCaseError>
where
    K: RobotTask<Controllers = Controllers<I, O, W>>,
{
    let (served, stats, _, brain) = session(items);
    // Stop is always reached (a Stop mid-trial is carried out after the trial is
    // abandoned), unless noise swallowed its frame: then the input runs dry.
    prop_assert!(
        matches!(served, Ok(()) | Err(LinkError::Io(Drained))),
        "{served:?}"
    );
    // Every request the link delivered got exactly one answer: the replies are
    // the delivered requests (Hello's included) plus the link's own refusals and
    // Garbled answers, and the repeats answered from the cache (an unanswered
    // request would make the link send one refusal fewer than it counts).
    prop_assert_eq!(
        stats.frames_sent,
        stats.delivered + stats.refusals + stats.garbled + stats.duplicates,
        "{:?}",
        stats
    );
    if let Some(learner) = brain.learner() {
        let config = learner.config();
        prop_assert!(learner.mu().iter().all(|m| m.is_finite()));
        prop_assert!(
            learner
                .sigma()
                .iter()
                .all(|s| (config.sigma_min..=config.sigma_max).contains(s))
        );
        prop_assert!(learner.expected_reward().is_finite());
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 400,
        rng_seed: RngSeed::Fixed(0xB1A1_5E55),
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn any_session_leaves_the_brain_sound(items in proptest::collection::vec(item(), 1..120)) {
        check_sound(&items)?;
    }

    #[test]
    fn any_obstacle_session_leaves_the_brain_sound(
        items in proptest::collection::vec(obstacle_item(), 1..120),
    ) {
        check_sound(&items)?;
    }
}

/// The obstacle sessions reach what they are meant to: trials driven, ended by a
/// collision and updated, readings refused as out of range, trials abandoned.
#[test]
fn sampled_obstacle_sessions_reach_every_outcome() {
    use proptest::strategy::ValueTree;
    use proptest::test_runner::{TestRng, TestRunner};
    let mut runner = TestRunner::new_with_rng(
        ProptestConfig::default(),
        TestRng::from_seed(proptest::test_runner::RngAlgorithm::ChaCha, &[9; 32]),
    );
    let sessions = proptest::collection::vec(obstacle_item(), 1..120);
    let mut counts = std::collections::BTreeMap::<&str, u32>::new();
    // 1000 sessions: a reading refused as out of range takes a sampled Observe of the
    // right step inside a trial, a few in every hundred sessions.
    for _ in 0..1000 {
        let items = sessions.new_tree(&mut runner).unwrap().current();
        let (_, _, replies, _) = session(&items);
        for reply in &replies {
            let kind = match reply {
                obstacle::Reply::Step {
                    action: obstacle::StepAction::Drive(_),
                    ..
                } => "drive",
                obstacle::Reply::Step {
                    action: obstacle::StepAction::Ended(Collided),
                    ..
                } => "collided",
                obstacle::Reply::TrialEnded(TrialEndAck {
                    update: Update::Applied,
                    ..
                }) => "applied",
                obstacle::Reply::TrialAbandoned { .. } => "abandoned",
                obstacle::Reply::Refused(Refusal::ObservationOutOfRange) => "out of range",
                _ => "other",
            };
            *counts.entry(kind).or_default() += 1;
        }
    }
    for kind in ["drive", "collided", "applied", "abandoned", "out of range"] {
        assert!(
            counts.get(kind).copied().unwrap_or(0) > 5,
            "{kind}: {counts:?}"
        );
    }
}

/// The property above is only as good as the sessions it tries: over a fixed sample
/// of them, trials are begun, driven, updated, refused (a poisoned reward) and
/// abandoned, and the learner's trial count equals its applied updates.
#[test]
fn sampled_sessions_reach_every_outcome() {
    use proptest::strategy::ValueTree;
    use proptest::test_runner::{TestRng, TestRunner};
    let mut runner = TestRunner::new_with_rng(
        ProptestConfig::default(),
        TestRng::from_seed(proptest::test_runner::RngAlgorithm::ChaCha, &[7; 32]),
    );
    let sessions = proptest::collection::vec(item(), 1..120);
    let mut counts = std::collections::BTreeMap::<&str, u32>::new();
    for _ in 0..400 {
        let items = sessions.new_tree(&mut runner).unwrap().current();
        let (_, _, replies, brain) = session(&items);
        let mut applied = 0u32;
        let mut since_lifetime = 0u32;
        for reply in &replies {
            let kind = match reply {
                Reply::LifetimeBegun(_) => {
                    since_lifetime = 0;
                    "lifetime"
                }
                Reply::TrialBegun { .. } => "begun",
                Reply::Step {
                    action: StepAction::Drive(_),
                    ..
                } => "drive",
                Reply::Step {
                    action: StepAction::Ended(Light(_)),
                    ..
                } => "reached",
                Reply::TrialEnded(TrialEndAck {
                    update: Update::Applied,
                    ..
                }) => {
                    since_lifetime += 1;
                    "applied"
                }
                Reply::TrialEnded(_) => "refused",
                Reply::TrialAbandoned { .. } => "abandoned",
                Reply::Refused(Refusal::Mismatch) => "mismatch",
                Reply::Refused(Refusal::OutOfOrder) => "out of order",
                Reply::Garbled => "garbled",
                _ => "other",
            };
            *counts.entry(kind).or_default() += 1;
        }
        applied += since_lifetime;
        if let Some(learner) = (brain.controller() == Some(ControllerKind::Learner))
            .then(|| brain.controllers().learner())
        {
            assert_eq!(
                learner.trials(),
                applied,
                "one learner trial per applied update"
            );
        }
    }
    for kind in [
        "lifetime",
        "begun",
        "drive",
        "reached",
        "applied",
        "refused",
        "abandoned",
        "mismatch",
        "out of order",
        "garbled",
    ] {
        assert!(
            counts.get(kind).copied().unwrap_or(0) > 5,
            "{kind}: {counts:?}"
        );
    }
}
