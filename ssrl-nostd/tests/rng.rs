//! The default generator: xoshiro128++'s numbers exactly, and a stream per trial
//! derived as the docs say.

use rand_xoshiro::{SplitMix64, Xoshiro128PlusPlus};
use ssrl_nostd::rand_core::{Rng, SeedableRng};
use ssrl_nostd::{DefaultRng, TrialRng};

#[test]
fn it_draws_what_rand_xoshiro_draws() {
    for seed in [0, 1, 42, u64::MAX, 0x55A1_2026] {
        let mut ours = DefaultRng::seed_from_u64(seed);
        let mut theirs = Xoshiro128PlusPlus::seed_from_u64(seed);
        for _ in 0..1000 {
            assert_eq!(ours.next_u32(), theirs.next_u32());
        }
        assert_eq!(ours.next_u64(), theirs.next_u64());
        let (mut a, mut b) = ([0u8; 13], [0u8; 13]);
        ours.fill_bytes(&mut a);
        theirs.fill_bytes(&mut b);
        assert_eq!(a, b);
        assert_eq!(ours.next_u32(), theirs.next_u32());
    }
    // An all-zero seed falls back as rand_xoshiro's does.
    let mut ours = DefaultRng::from_seed([0; 16]);
    let mut theirs = Xoshiro128PlusPlus::from_seed([0; 16]);
    assert_eq!(ours.next_u32(), theirs.next_u32());
}

#[test]
fn stream_s_is_seeded_by_the_splitmix64_sequences_output_s_plus_1() {
    // The documented derivation, checked against rand_xoshiro's own SplitMix64 stepped
    // s + 1 times (the sequence sim-host derives every lifetime's seeds from).
    for seed in [0u64, 1, 0x55A1_2026, u64::MAX] {
        for stream in [0u64, 1, 2, 7, 1000, 4000] {
            let mut sequence = SplitMix64::seed_from_u64(seed);
            let mut output = 0;
            for _ in 0..=stream {
                output = sequence.next_u64();
            }
            let mut ours = DefaultRng::stream(seed, stream);
            let mut theirs = Xoshiro128PlusPlus::seed_from_u64(output);
            for _ in 0..100 {
                assert_eq!(
                    ours.next_u32(),
                    theirs.next_u32(),
                    "seed {seed} stream {stream}"
                );
            }
        }
    }
}

#[test]
fn the_start_and_every_trial_have_streams_of_their_own() {
    let seed = 0x5eed;
    assert_eq!(
        DefaultRng::lifetime_start(seed),
        DefaultRng::stream(seed, 0)
    );
    assert_eq!(DefaultRng::for_trial(seed, 0), DefaultRng::stream(seed, 1));
    assert_eq!(
        DefaultRng::for_trial(seed, u32::MAX),
        DefaultRng::stream(seed, 1 << 32)
    );
    // No two of the first 4001 streams of a lifetime, nor the same trial of two
    // neighbouring seeds, start with the same 64 bits.
    let mut firsts = std::collections::HashSet::new();
    for stream in 0..=4000u64 {
        assert!(
            firsts.insert(DefaultRng::stream(seed, stream).next_u64()),
            "stream {stream}"
        );
    }
    for trial in 0..100 {
        assert!(firsts.insert(DefaultRng::for_trial(seed + 1, trial).next_u64()));
    }
    // Derived again, a stream draws the same numbers: a restore or a retry needs no
    // position.
    let mut once = DefaultRng::for_trial(seed, 1234);
    let drawn: Vec<u32> = (0..50).map(|_| once.next_u32()).collect();
    let mut again = DefaultRng::for_trial(seed, 1234);
    assert_eq!((0..50).map(|_| again.next_u32()).collect::<Vec<_>>(), drawn);
    assert_eq!(DefaultRng::IDENTITY, *b"x128");
}
