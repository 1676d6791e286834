//! Random streams: one per trial of a lifetime, so that resuming needs no position.
//!
//! A lifetime is seeded once (a `u64`); its learner's initial μ draw from the
//! lifetime's *start* stream, and trial t draws its weights from the stream of *trial
//! t*, each a generator of its own derived from (seed, stream) in a few dozen
//! instructions ([`TrialRng`]). A saved lifetime is then its learner and its seed: the
//! next trial's generator is derived again, not replayed — a restore costs no jump
//! however far the lifetime went, and a trial run again (after a fault, or a retried
//! request) draws the very same numbers.
//!
//! [`DefaultRng`] is rand_xoshiro's xoshiro128++ (small — 16 bytes of state — fast on
//! 32-bit cores, the same stream on every target). Its streams are seeded with the
//! outputs of one SplitMix64 sequence started at the lifetime's seed, which is how
//! xoshiro's authors recommend seeding it: stream s is seeded by that sequence's
//! (s + 1)-th output, computed directly (SplitMix64's state after n steps is
//! seed + n·γ) instead of by stepping.
//!
//! ```
//! use ssrl_nostd::rand_core::Rng;
//! use ssrl_nostd::{DefaultRng, TrialRng};
//!
//! let seed = 0x5eed;
//! let mut trial_7 = DefaultRng::for_trial(seed, 7);
//! let first = trial_7.next_u32();
//! // Derived again — after a reboot, a restore, a retry — it draws the same numbers.
//! assert_eq!(DefaultRng::for_trial(seed, 7).next_u32(), first);
//! assert_ne!(DefaultRng::for_trial(seed, 8).next_u32(), first);
//! assert_ne!(DefaultRng::lifetime_start(seed).next_u32(), first);
//! ```

use core::convert::Infallible;

use rand_core::{Rng, SeedableRng, TryRng};
use rand_xoshiro::Xoshiro128PlusPlus;

/// A generator that derives an independent stream for each part of a lifetime: its
/// start (the learner's initial draws) and each of its trials.
///
/// Implement it for another generator (a hardware TRNG cannot: its numbers do not
/// repeat, so a lifetime driven by one cannot be resumed exactly — use it to choose
/// the seed). [`IDENTITY`](Self::IDENTITY) names the generator and its derivation; a
/// snapshot records it and refuses to continue with another.
pub trait TrialRng: Rng + Sized {
    /// Four bytes naming the generator and how it derives its streams.
    const IDENTITY: [u8; 4];

    /// Stream `stream` of the lifetime seeded by `seed`: stream 0 is the lifetime's
    /// start, stream t + 1 is trial t.
    fn stream(seed: u64, stream: u64) -> Self;

    /// The stream the learner's initial state is drawn from.
    fn lifetime_start(seed: u64) -> Self {
        Self::stream(seed, 0)
    }

    /// The stream of trial `trial` (0-based) of the lifetime: every draw of that trial
    /// (the random control's parameters, every step's weights).
    fn for_trial(seed: u64, trial: u32) -> Self {
        Self::stream(seed, u64::from(trial) + 1)
    }
}

/// SplitMix64's increment γ (2⁶⁴/φ, odd).
const GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

/// The `n`-th output (1-based) of the SplitMix64 sequence started at `seed`.
const fn splitmix64(seed: u64, n: u64) -> u64 {
    let mut z = seed.wrapping_add(n.wrapping_mul(GAMMA));
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seeded generator used by default: xoshiro128++, its numbers bit for bit
/// `Xoshiro128PlusPlus`'s, with streams per trial ([`TrialRng`]).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DefaultRng {
    inner: Xoshiro128PlusPlus,
}

impl TrialRng for DefaultRng {
    /// "x128": xoshiro128++ seeded by `seed_from_u64` of SplitMix64 output s + 1.
    const IDENTITY: [u8; 4] = *b"x128";

    #[inline]
    fn stream(seed: u64, stream: u64) -> DefaultRng {
        DefaultRng::seed_from_u64(splitmix64(seed, stream.wrapping_add(1)))
    }
}

impl TryRng for DefaultRng {
    type Error = Infallible;

    #[inline]
    fn try_next_u32(&mut self) -> Result<u32, Infallible> {
        Ok(self.inner.next_u32())
    }

    #[inline]
    fn try_next_u64(&mut self) -> Result<u64, Infallible> {
        Ok(self.inner.next_u64())
    }

    #[inline]
    fn try_fill_bytes(&mut self, dst: &mut [u8]) -> Result<(), Infallible> {
        self.inner.fill_bytes(dst);
        Ok(())
    }
}

impl SeedableRng for DefaultRng {
    type Seed = [u8; 16];

    fn from_seed(seed: [u8; 16]) -> DefaultRng {
        DefaultRng {
            inner: Xoshiro128PlusPlus::from_seed(seed),
        }
    }

    /// `Xoshiro128PlusPlus::seed_from_u64`: the same numbers.
    fn seed_from_u64(state: u64) -> DefaultRng {
        DefaultRng {
            inner: Xoshiro128PlusPlus::seed_from_u64(state),
        }
    }
}
