//! Snapshots: a lifetime saved and continued is the lifetime that never stopped; a
//! damaged, truncated, forged or foreign snapshot is refused and changes nothing.

mod common;

use common::fingerprint;
use proptest::prelude::*;
use ssrl_nostd::learner::{LearnerOptions, SigmaEligibility};
use ssrl_nostd::paper::{PaperLearner, PaperTask};
use ssrl_nostd::self_test::{ScriptedWorld, digest};
use ssrl_nostd::snapshot::{FORMAT_VERSION, Lifetime, MAGIC, SnapshotError, max_len};
use ssrl_nostd::{
    Config, ConfigField, DefaultRng, Learner, MAX_ABS_REWARD, RewardWindow, Synapses, TrialLimits,
    TrialRng, run_trial,
};

type Paper = Lifetime<19, 2, 800>;

fn fresh(seed: u64) -> Paper {
    Paper::start(Config::PAPER, seed).unwrap()
}

fn blank() -> Paper {
    Paper::new(PaperLearner::blank(), 0)
}

/// One trial in the scripted world, on the lifetime's stream for it: its reward's bits
/// and its steps.
fn trial(lifetime: &mut Paper, world: &mut ScriptedWorld) -> (u32, u32) {
    let mut rng = lifetime.trial_rng();
    let outcome = run_trial(
        &mut PaperTask::default(),
        &TrialLimits::PAPER,
        &mut lifetime.learner,
        world,
        &mut rng,
    )
    .expect("the scripted world never fails");
    (outcome.reward.to_bits(), outcome.steps)
}

fn save(lifetime: &Paper) -> Vec<u8> {
    let mut bytes = vec![0u8; max_len::<19, 2, 800>()];
    let n = lifetime.save(&mut bytes).unwrap();
    bytes.truncate(n);
    bytes
}

const TRIALS: u32 = 4000;

#[test]
fn a_lifetime_cut_anywhere_and_continued_is_the_same_lifetime_bit_for_bit() {
    let mut whole = fresh(21);
    let mut world = ScriptedWorld::new();
    let reference: Vec<(u32, u32)> = (0..TRIALS).map(|_| trial(&mut whole, &mut world)).collect();
    for cut in [0, 1, 799, 800, 801, 2000, 3999] {
        let mut first = fresh(21);
        let mut world = ScriptedWorld::new();
        for t in 0..cut {
            assert_eq!(trial(&mut first, &mut world), reference[t as usize]);
        }
        let bytes = save(&first);
        // A new learner in a new world (a reboot): only the snapshot carries over.
        let mut resumed = blank();
        resumed.restore(&bytes).unwrap();
        assert_eq!(resumed.learner.trials(), cut);
        let mut world = ScriptedWorld::new();
        for t in cut..TRIALS {
            assert_eq!(
                trial(&mut resumed, &mut world),
                reference[t as usize],
                "cut at {cut}, trial {t}"
            );
        }
        assert_eq!(
            digest(&resumed.learner),
            digest(&whole.learner),
            "cut at {cut}"
        );
        assert_eq!(resumed.seed, whole.seed, "cut at {cut}");
        assert_eq!(fingerprint(&resumed.learner), fingerprint(&whole.learner));
    }
}

/// A snapshot of a lifetime 1000 trials in: a full window and learned μ, σ.
fn a_real_snapshot() -> (Paper, Vec<u8>) {
    let mut lifetime = fresh(8);
    let mut world = ScriptedWorld::new();
    for _ in 0..1000 {
        trial(&mut lifetime, &mut world);
    }
    let bytes = save(&lifetime);
    (lifetime, bytes)
}

#[test]
fn every_bit_flip_and_every_truncation_of_a_real_snapshot_is_refused() {
    let (_, bytes) = a_real_snapshot();
    let mut target = fresh(99);
    let before = (fingerprint(&target.learner), target.seed);
    let mut flips = 0;
    for i in 0..bytes.len() {
        for bit in 0..8 {
            let mut damaged = bytes.clone();
            damaged[i] ^= 1 << bit;
            assert!(
                target.restore(&damaged).is_err(),
                "byte {i} bit {bit} accepted"
            );
            flips += 1;
        }
    }
    for len in 0..bytes.len() {
        assert!(
            target.restore(&bytes[..len]).is_err(),
            "{len} bytes accepted"
        );
    }
    let mut longer = bytes.clone();
    longer.push(0);
    assert_eq!(target.restore(&longer), Err(SnapshotError::TrailingBytes));
    assert_eq!((fingerprint(&target.learner), target.seed), before);
    assert_eq!(flips, 8 * bytes.len());
    // And the intact one is taken.
    target.restore(&bytes).unwrap();
}

/// `bytes` with its body changed by `edit` and the CRC made right again: a snapshot
/// that is intact but says something invalid.
fn forge(bytes: &[u8], edit: impl FnOnce(&mut Vec<u8>)) -> Vec<u8> {
    let mut forged = bytes[..bytes.len() - 4].to_vec();
    edit(&mut forged);
    let body_len = (forged.len() - 10) as u32;
    forged[6..10].copy_from_slice(&body_len.to_le_bytes());
    let crc = crc::Crc::<u32>::new(&crc::CRC_32_ISCSI).checksum(&forged);
    forged.extend_from_slice(&crc.to_le_bytes());
    forged
}

/// Where the fields start in a paper snapshot's bytes: the header (10); the inputs and
/// outputs (1 + 1 varint bytes for 19, 2), the window kind (1) and length (2 varint
/// bytes for 800); the config (9 × 4), the σ eligibility (1) and the μ bound (4).
const KIND_AT: usize = 10 + 2;
const CONFIG_AT: usize = KIND_AT + 1 + 2;
const ELIGIBILITY_AT: usize = CONFIG_AT + 36;
const MU_LIMIT_AT: usize = ELIGIBILITY_AT + 1;
const MU_AT: usize = MU_LIMIT_AT + 4;
const SIGMA_AT: usize = MU_AT + 38 * 4;
/// The trial count's varint (1000 takes 2 bytes).
const TRIALS_AT: usize = SIGMA_AT + 38 * 4;

#[test]
fn intact_snapshots_that_say_something_invalid_are_refused_by_name() {
    let (lifetime, bytes) = a_real_snapshot();
    assert_eq!(
        forge(&bytes, |_| {}),
        bytes,
        "forging nothing changes nothing"
    );
    let mut target = fresh(3);
    let before = fingerprint(&target.learner);
    let set_f32 =
        |at: usize, v: f32| move |b: &mut Vec<u8>| b[at..at + 4].copy_from_slice(&v.to_le_bytes());
    let set_reward = |k: usize, v: f32| {
        move |b: &mut Vec<u8>| {
            let at = reward_offsets(b)[k];
            b[at..at + 4].copy_from_slice(&v.to_le_bytes());
        }
    };
    let cases: Vec<(Vec<u8>, SnapshotError)> = vec![
        (
            {
                let mut b = bytes.clone();
                b[0] = b'X';
                b
            },
            SnapshotError::BadMagic,
        ),
        (
            {
                let mut b = bytes.clone();
                b[4..6].copy_from_slice(&(FORMAT_VERSION + 1).to_le_bytes());
                b
            },
            SnapshotError::UnknownVersion(FORMAT_VERSION + 1),
        ),
        (
            forge(&bytes, set_f32(MU_AT + 4 * 7, f32::NAN)),
            SnapshotError::NonFiniteMean,
        ),
        (
            forge(&bytes, set_f32(MU_AT, f32::INFINITY)),
            SnapshotError::NonFiniteMean,
        ),
        (
            forge(&bytes, set_f32(SIGMA_AT + 4 * 3, 1.5)),
            SnapshotError::SigmaOutOfBounds,
        ),
        (
            forge(&bytes, set_f32(SIGMA_AT, 0.01)),
            SnapshotError::SigmaOutOfBounds,
        ),
        // η_μ (the config's first field) negative.
        (
            forge(&bytes, set_f32(CONFIG_AT, -1.0)),
            SnapshotError::InvalidConfig(ConfigField::EtaMu),
        ),
        // Version 1 (a generator with a position): refused, not misread.
        (
            forge(&bytes, |b| b[4..6].copy_from_slice(&1u16.to_le_bytes())),
            SnapshotError::UnknownVersion(1),
        ),
        (
            forge(&bytes, |b| b[KIND_AT] = 1),
            SnapshotError::WindowKind(1),
        ),
        (
            forge(&bytes, |b| b[ELIGIBILITY_AT] = 2),
            SnapshotError::InvalidOption,
        ),
        (
            forge(&bytes, set_f32(MU_LIMIT_AT, 0.0)),
            SnapshotError::InvalidOption,
        ),
        (
            forge(&bytes, set_f32(MU_LIMIT_AT, f32::NAN)),
            SnapshotError::InvalidOption,
        ),
        // Another generator's lifetime: its identity sits before the seed (1 varint
        // byte for seed 8) and the CRC.
        (
            forge(&bytes, |b| {
                let at = b.len() - 1 - 4;
                b[at..at + 4].copy_from_slice(b"pcg3");
            }),
            SnapshotError::Generator {
                expected: DefaultRng::IDENTITY,
                found: *b"pcg3",
            },
        ),
        // Trials 1000 → 10 (a one-byte varint): 10 trials imply 10 rewards, the window
        // holds 800.
        (
            forge(&bytes, |b| {
                b.splice(TRIALS_AT..TRIALS_AT + 2, [10u8]);
            }),
            SnapshotError::InconsistentWindow,
        ),
        // The last reward made NaN.
        (
            forge(&bytes, |b| {
                let last_reward = reward_offsets(b).last().copied().unwrap();
                b[last_reward..last_reward + 4].copy_from_slice(&f32::NAN.to_le_bytes());
            }),
            SnapshotError::InvalidReward,
        ),
        // Just outside what a window accepts, at the first reward and the last.
        (
            forge(&bytes, set_reward(0, f32::INFINITY)),
            SnapshotError::InvalidReward,
        ),
        (
            forge(&bytes, set_reward(799, f32::NEG_INFINITY)),
            SnapshotError::InvalidReward,
        ),
        (
            forge(
                &bytes,
                set_reward(0, f32::from_bits(MAX_ABS_REWARD.to_bits() + 1)),
            ),
            SnapshotError::InvalidReward,
        ),
        (
            forge(
                &bytes,
                set_reward(400, -f32::from_bits(MAX_ABS_REWARD.to_bits() + 1)),
            ),
            SnapshotError::InvalidReward,
        ),
        (
            // A NaN with its sign bit set.
            forge(&bytes, set_reward(0, f32::from_bits(0xffc0_0001))),
            SnapshotError::InvalidReward,
        ),
        (forge(&bytes, |b| b.push(0)), SnapshotError::Malformed),
        (
            forge(&bytes, |b| b.truncate(b.len() - 3)),
            SnapshotError::Malformed,
        ),
    ];
    for (bad, expected) in cases {
        assert_eq!(target.restore(&bad), Err(expected));
        assert_eq!(
            fingerprint(&target.learner),
            before,
            "{expected:?} changed the learner"
        );
    }
    // A consistent edit is taken: 999 trials still imply a full 800-reward window.
    let renamed = forge(&bytes, |b| {
        b.splice(TRIALS_AT..TRIALS_AT + 2, [0xe7, 0x07]);
    });
    target.restore(&renamed).unwrap();
    assert_eq!(target.learner.trials(), 999);
    assert_eq!(target.learner.mu(), lifetime.learner.mu());
    // Rewards at the window's limits, and the smallest subnormal, are taken: the
    // restored window's exact sum is the one its contents give, pushed one by one.
    let edges = [
        -MAX_ABS_REWARD,
        MAX_ABS_REWARD,
        f32::from_bits(1),
        -f32::from_bits(1),
    ];
    let edged = forge(&bytes, |b| {
        for (k, v) in [0, 1, 2, 799].into_iter().zip(edges) {
            set_reward(k, v)(b);
        }
    });
    target.restore(&edged).unwrap();
    let window = target.learner.window();
    assert!(window.is_consistent());
    let mut pushed = RewardWindow::<800>::new();
    for r in window.oldest_first() {
        pushed.push(*r).unwrap();
    }
    assert_eq!(window.mean().to_bits(), pushed.mean().to_bits());
    assert_eq!(window.stored().take(3).collect::<Vec<_>>(), edges[..3]);
}

/// Saves `state`, restores it into a blank lifetime, and checks state and bytes.
fn round_trip(state: &Lifetime<6, 2, 16>) -> Result<(), TestCaseError> {
    let mut bytes = vec![0u8; max_len::<6, 2, 16>()];
    let n = state.save(&mut bytes).unwrap();
    let mut back = Lifetime::<6, 2, 16>::new(Learner::blank(), 1);
    back.restore(&bytes[..n]).unwrap();
    prop_assert_eq!(fingerprint(&back.learner), fingerprint(&state.learner));
    prop_assert_eq!(back.learner.window().len(), state.learner.window().len());
    prop_assert_eq!(back.seed, state.seed);
    prop_assert_eq!(
        back.learner.sigma_eligibility(),
        state.learner.sigma_eligibility()
    );
    prop_assert_eq!(
        back.learner.mu_limit().to_bits(),
        state.learner.mu_limit().to_bits()
    );
    prop_assert_eq!(back.trial_rng(), state.trial_rng());
    let mut again = vec![0u8; max_len::<6, 2, 16>()];
    let m = back.save(&mut again).unwrap();
    prop_assert_eq!(&again[..m], &bytes[..n]);
    Ok(())
}

/// Offsets of the 800 rewards in a paper snapshot of 1000 trials: after the trial
/// count (2 bytes) and the rewards' count (800: 2 varint bytes).
fn reward_offsets(body_and_header: &[u8]) -> Vec<usize> {
    let first = TRIALS_AT + 2 + 2;
    assert!(body_and_header.len() > first + 800 * 4);
    (0..800).map(|k| first + 4 * k).collect()
}

#[test]
fn snapshots_of_another_shape_are_refused() {
    let small = Lifetime::<3, 2, 4>::start(Config::PAPER, 4).unwrap();
    let mut bytes = vec![0u8; max_len::<3, 2, 4>()];
    let n = small.save(&mut bytes).unwrap();
    let mut paper = fresh(1);
    assert_eq!(
        paper.restore(&bytes[..n]),
        Err(SnapshotError::Inputs {
            expected: 19,
            found: 3
        })
    );
    // A window longer than the target can hold.
    let (_, big) = a_real_snapshot();
    let mut short = Lifetime::<19, 2, 400>::new(Learner::blank(), 0);
    assert_eq!(
        short.restore(&big),
        Err(SnapshotError::WindowLength {
            capacity: 400,
            found: 800
        })
    );
    // A shorter window fits a larger capacity, and continues the same.
    let mut rng = DefaultRng::lifetime_start(6);
    let mut narrow = Lifetime::<19, 2, 800>::new(
        PaperLearner::new(
            LearnerOptions {
                window: Some(50),
                ..Config::PAPER.into()
            },
            &mut rng,
        )
        .unwrap(),
        6,
    );
    for r in 0..70 {
        narrow.learner.end_trial(r as f32 / 100.0).unwrap();
    }
    let bytes = save(&narrow);
    let mut roomy = Lifetime::<19, 2, 2000>::new(Learner::blank(), 0);
    roomy.restore(&bytes).unwrap();
    assert_eq!(roomy.learner.window().len(), 50);
    assert_eq!(
        roomy.learner.expected_reward().to_bits(),
        narrow.learner.expected_reward().to_bits()
    );
    assert!(
        roomy
            .learner
            .window()
            .oldest_first()
            .eq(narrow.learner.window().oldest_first())
    );
}

#[test]
fn a_buffer_too_small_is_refused_and_max_len_always_suffices() {
    let (lifetime, bytes) = a_real_snapshot();
    let mut short = vec![0u8; bytes.len() - 1];
    assert_eq!(
        lifetime.save(&mut short),
        Err(SnapshotError::BufferTooSmall)
    );
    assert!(bytes.len() <= max_len::<19, 2, 800>());
    assert_eq!(&bytes[..4], &MAGIC);
}

#[test]
fn a_summary_reads_a_snapshot_without_restoring_it() {
    let (lifetime, bytes) = a_real_snapshot();
    let s = Paper::summarise(&bytes).unwrap();
    assert_eq!(
        (s.sizes, s.trials, s.config, s.generator),
        ((19, 2, 800), 1000, Config::PAPER, (*b"x128", 8))
    );
    let mu = lifetime.learner.mu().as_slice();
    let min = mu.iter().copied().fold(f32::INFINITY, f32::min);
    assert_eq!(s.mu_range.0, min);
    assert!((s.expected_reward - lifetime.learner.expected_reward()).abs() < 1e-5);
    assert_eq!(
        Paper::summarise(&bytes[1..]).err(),
        Some(SnapshotError::BadMagic)
    );
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, rng_seed: proptest::test_runner::RngSeed::Fixed(0x55a1), ..ProptestConfig::default() })]

    /// Any valid μ, σ and window contents save and restore to the same state, and
    /// the restored state saves to the same bytes.
    #[test]
    fn any_valid_state_round_trips(
        seed in any::<u64>(),
        mus in proptest::collection::vec(-1.0e3f32..1.0e3, 12),
        sigmas in proptest::collection::vec(0.05f32..=1.0, 12),
        rewards in proptest::collection::vec(-1.0f32..1.0, 0..40),
    ) {
        let learner = Learner::<6, 2, 16>::from_parts(
            Config::PAPER,
            Synapses::from_fn(|i, j| mus[j * 6 + i]),
            Synapses::from_fn(|i, j| sigmas[j * 6 + i]),
        )
        .unwrap();
        let mut state = Lifetime::new(learner, seed);
        for r in &rewards {
            // No step in between: the traces are zero, so μ and σ stay as drawn.
            state.learner.end_trial(*r).unwrap();
        }
        round_trip(&state)?;
    }

    /// Any window length, any seed, any options, any number of trials.
    #[test]
    fn any_window_seed_and_options_round_trip(
        seed in any::<u64>(),
        window in 1usize..=16,
        zero_mean in any::<bool>(),
        mu_limit in prop::sample::select(vec![f32::INFINITY, 2.0, 1e-3, f32::MAX]),
        rewards in proptest::collection::vec(-1.0f32..1.0, 0..40),
    ) {
        let mut rng = DefaultRng::lifetime_start(seed);
        let options = LearnerOptions {
            window: Some(window),
            sigma_eligibility: if zero_mean { SigmaEligibility::ZeroMean } else { SigmaEligibility::Paper },
            mu_limit,
            ..LearnerOptions::PAPER
        };
        let learner = Learner::<6, 2, 16>::new(options, &mut rng).unwrap();
        let mut state = Lifetime::new(learner, seed);
        for r in &rewards {
            state.learner.end_trial(*r).unwrap();
        }
        round_trip(&state)?;
    }

    /// Arbitrary bytes never panic and are never taken (a fuzz of the decoder).
    #[test]
    fn arbitrary_bytes_are_refused_without_a_panic(bytes in proptest::collection::vec(any::<u8>(), 0..4000)) {
        let mut target = fresh(2);
        let before = fingerprint(&target.learner);
        prop_assert!(target.restore(&bytes).is_err());
        prop_assert_eq!(fingerprint(&target.learner), before);
    }

    /// Arbitrary bodies with a right header and CRC: refused, or taken only when they
    /// are exactly what `save` writes for the state they give.
    #[test]
    fn arbitrary_intact_bodies_are_refused_or_canonical(body in proptest::collection::vec(any::<u8>(), 0..600)) {
        let mut framed = MAGIC.to_vec();
        framed.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        framed.extend_from_slice(&(body.len() as u32).to_le_bytes());
        framed.extend_from_slice(&body);
        let crc = crc::Crc::<u32>::new(&crc::CRC_32_ISCSI).checksum(&framed);
        framed.extend_from_slice(&crc.to_le_bytes());
        let mut target = Lifetime::<2, 1, 4>::new(Learner::blank(), 0);
        if target.restore(&framed).is_ok() {
            let mut again = vec![0u8; max_len::<2, 1, 4>()];
            let n = target.save(&mut again).unwrap();
            prop_assert_eq!(&again[..n], &framed[..]);
        }
    }
}

#[test]
fn every_refusal_has_a_name_of_its_own() {
    let all = [
        SnapshotError::BufferTooSmall,
        SnapshotError::Truncated,
        SnapshotError::BadMagic,
        SnapshotError::UnknownVersion(9),
        SnapshotError::TrailingBytes,
        SnapshotError::BadCrc,
        SnapshotError::Malformed,
        SnapshotError::Inputs {
            expected: 19,
            found: 9,
        },
        SnapshotError::Outputs {
            expected: 2,
            found: 3,
        },
        SnapshotError::WindowLength {
            capacity: 800,
            found: 801,
        },
        SnapshotError::InvalidConfig(ConfigField::EtaMu),
        SnapshotError::NonFiniteMean,
        SnapshotError::SigmaOutOfBounds,
        SnapshotError::InvalidReward,
        SnapshotError::InconsistentWindow,
        SnapshotError::WindowKind(7),
        SnapshotError::InvalidOption,
        SnapshotError::Generator {
            expected: *b"xo2a",
            found: *b"pcg1",
        },
    ];
    let names: std::collections::BTreeSet<&str> = all.iter().map(|e| e.name()).collect();
    assert_eq!(
        names.len(),
        all.len(),
        "two refusals share a name: {names:?}"
    );
    for name in names {
        assert!(
            !name.is_empty() && name.bytes().all(|b| b.is_ascii_lowercase() || b == b'_'),
            "{name} is not one snake-case word"
        );
    }
}
