//! A lifetime's whole state as a versioned, checked artefact (feature `serde`): what
//! a robot saves to flash before its battery dies, and what the simulator hands a
//! robot to continue from.
//!
//! A [`Lifetime`] is a learner and the seed of its random streams: everything a
//! lifetime needs to go on exactly as if it had never stopped — the configuration and
//! the learner's options (the σ eligibility, the μ bound), every μ and σ, the reward
//! window's kind, length and contents, the trial count, and the generator's identity
//! and seed. Trial t draws from its own stream ([`TrialRng::for_trial`]), so the
//! generator needs no position: a restore derives the next trial's generator in a few
//! dozen instructions instead of replaying the words drawn. (The eligibility traces
//! are not in it: a snapshot is taken between trials, when they are zero, and the
//! next trial's `begin_trial` zeroes them anyway.)
//!
//! ```text
//! snapshot = "SSRL" | format version: u16 LE | body length: u32 LE | body | CRC-32C: u32 LE
//! body     = postcard(inputs: u16, outputs: u16, window kind: u8 (0: the sliding mean),
//!                     window length: u32, config, σ eligibility: u8 (0: Eq. 7, 1: zero
//!                     mean), μ bound: f32, μ (I·O f32, column-major), σ (likewise),
//!                     trials: u32, rewards (oldest first, min(trials, window length)
//!                     of them), generator: its 4-byte identity and the u64 lifetime seed)
//! ```
//!
//! The CRC covers everything before it. [`Lifetime::restore`] refuses, with a typed
//! [`SnapshotError`] and without touching the lifetime, anything but a snapshot this
//! code would have written for this learner's shape and generator: a wrong magic, a
//! version other than [`FORMAT_VERSION`] (version 1, whose generator kept a position,
//! is refused, not misread), a length that does not match, a bad CRC, sizes other than
//! `I`, `O` or a window longer than `W`, a window kind this code does not know, a
//! configuration or an option out of range, a non-finite μ, a σ outside its bounds, a
//! reward that is not finite or beyond ±[`MAX_ABS_REWARD`], a window whose contents do
//! not match the trial count, or another generator's identity. It reads the body twice
//! — once to check every field (summing the window's rewards exactly as it goes),
//! once to write them straight from the checked bytes — so a refusal changes nothing
//! and the check needs no second learner-sized buffer (a firmware's stack could not
//! hold one). What a restore costs on the Cortex-M4F is in firmware-example's
//! BUDGETS.md: the CRC, the check and the write are each a tight loop over the bytes.
//!
//! ```
//! use ssrl_nostd::snapshot::{Lifetime, SnapshotError};
//! use ssrl_nostd::{Config, DefaultRng};
//! use ssrl_nostd::paper::PaperLearner;
//!
//! let mut lifetime: Lifetime<19, 2, 800> = Lifetime::start(Config::PAPER, 5)?;
//! lifetime.learner.end_trial(0.4)?;
//!
//! let mut bytes = [0u8; ssrl_nostd::snapshot::max_len::<19, 2, 800>()];
//! let n = lifetime.save(&mut bytes).unwrap();
//! let mut resumed = Lifetime::<19, 2, 800>::new(PaperLearner::blank(), 0);
//! resumed.restore(&bytes[..n]).unwrap();
//! assert_eq!((resumed.learner.trials(), resumed.seed), (1, 5));
//! assert_eq!(resumed.trial_rng(), lifetime.trial_rng()); // trial 1's stream, derived
//!
//! bytes[20] ^= 0x10; // one flipped bit
//! assert_eq!(resumed.restore(&bytes[..n]), Err(SnapshotError::BadCrc));
//! # Ok::<(), ssrl_nostd::Error>(())
//! ```

use core::fmt;
use core::marker::PhantomData;

use serde::ser::{SerializeSeq, SerializeTuple};
use serde::{Deserialize, Serialize, Serializer};

use crate::crc32c;
use crate::learner::{LearnerOptions, SigmaEligibility};
use crate::window::ExactSum;
use crate::{Config, ConfigField, DefaultRng, Learner, MAX_ABS_REWARD, RewardWindow, TrialRng};

/// The first four bytes of every snapshot.
pub const MAGIC: [u8; 4] = *b"SSRL";
/// The format version this code writes and reads.
pub const FORMAT_VERSION: u16 = 2;
/// Magic, version and body length.
const HEADER: usize = 4 + 2 + 4;
/// The CRC at the end.
const TRAILER: usize = 4;
/// The body's fields: inputs, outputs, window kind and length, config, σ eligibility,
/// μ bound, μ, σ, trials, rewards, generator identity, lifetime seed.
const FIELDS: usize = 13;
/// The window kind of [`RewardWindow`]: the mean of the last n rewards.
const SLIDING_MEAN: u8 = 0;

/// The most bytes a snapshot of a `Learner<I, O, W>` can take: a buffer this long
/// always holds one.
pub const fn max_len<const I: usize, const O: usize, const W: usize>() -> usize {
    // Varints: u16 ≤ 3 bytes, u32 ≤ 5, u64 ≤ 10; a u8 and an f32 are 1 and 4; the
    // config 9 f32; the rewards' count a varint; the generator's identity 4 bytes.
    HEADER + 3 + 3 + 1 + 5 + 9 * 4 + 1 + 4 + 2 * I * O * 4 + 5 + 10 + W * 4 + 4 + 10 + TRAILER
}

/// Why a snapshot was refused. Nothing was changed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum SnapshotError {
    /// The output buffer is shorter than the snapshot.
    BufferTooSmall,
    /// Fewer bytes than the header and trailer, or than the header says.
    Truncated,
    /// The bytes do not start with [`MAGIC`].
    BadMagic,
    /// A format version this code does not read (version 1 kept the generator's
    /// position; this code derives a stream per trial and cannot continue it exactly).
    UnknownVersion(u16),
    /// More bytes than the header says.
    TrailingBytes,
    /// The CRC does not match: the bytes were damaged.
    BadCrc,
    /// The body does not decode as a snapshot (a CRC-correct snapshot of another
    /// program, or a format bug).
    Malformed,
    /// A learner of another number of inputs.
    Inputs {
        /// This learner's.
        expected: u16,
        /// The snapshot's.
        found: u16,
    },
    /// A learner of another number of outputs.
    Outputs {
        /// This learner's.
        expected: u16,
        /// The snapshot's.
        found: u16,
    },
    /// A reward window longer than this learner can hold (or of length 0).
    WindowLength {
        /// This learner's capacity, `W`.
        capacity: u32,
        /// The snapshot's window length.
        found: u32,
    },
    /// A configuration field out of range.
    InvalidConfig(ConfigField),
    /// A mean that is not finite.
    NonFiniteMean,
    /// A standard deviation outside the configuration's bounds.
    SigmaOutOfBounds,
    /// A reward in the window that is not finite or beyond ±[`MAX_ABS_REWARD`].
    InvalidReward,
    /// The window holds another number of rewards than the trial count implies.
    InconsistentWindow,
    /// A reward window of a kind this code does not know.
    WindowKind(u8),
    /// A learner option out of range: an unknown σ eligibility, or a μ bound that is
    /// not > 0.
    InvalidOption,
    /// A snapshot of a lifetime driven by another generator (or another derivation
    /// of its streams): continuing it here would draw other numbers.
    Generator {
        /// This lifetime's generator ([`TrialRng::IDENTITY`]).
        expected: [u8; 4],
        /// The snapshot's.
        found: [u8; 4],
    },
}

impl SnapshotError {
    /// The refusal's name, one word in snake case, for a log line or a key (a
    /// firmware's `reason=…`): every variant has its own.
    ///
    /// ```
    /// use ssrl_nostd::snapshot::SnapshotError;
    /// assert_eq!(SnapshotError::BadCrc.name(), "bad_crc");
    /// assert_eq!(SnapshotError::UnknownVersion(7).name(), "unknown_version");
    /// ```
    pub const fn name(&self) -> &'static str {
        match self {
            SnapshotError::BufferTooSmall => "buffer_too_small",
            SnapshotError::Truncated => "truncated",
            SnapshotError::BadMagic => "bad_magic",
            SnapshotError::UnknownVersion(_) => "unknown_version",
            SnapshotError::TrailingBytes => "trailing_bytes",
            SnapshotError::BadCrc => "bad_crc",
            SnapshotError::Malformed => "malformed",
            SnapshotError::Inputs { .. } => "inputs",
            SnapshotError::Outputs { .. } => "outputs",
            SnapshotError::WindowLength { .. } => "window_length",
            SnapshotError::InvalidConfig(_) => "invalid_config",
            SnapshotError::NonFiniteMean => "non_finite_mean",
            SnapshotError::SigmaOutOfBounds => "sigma_out_of_bounds",
            SnapshotError::InvalidReward => "invalid_reward",
            SnapshotError::InconsistentWindow => "inconsistent_window",
            SnapshotError::WindowKind(_) => "window_kind",
            SnapshotError::InvalidOption => "invalid_option",
            SnapshotError::Generator { .. } => "generator",
        }
    }
}

impl fmt::Display for SnapshotError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SnapshotError::BufferTooSmall => {
                f.write_str("the buffer is too small for the snapshot")
            }
            SnapshotError::Truncated => f.write_str("the snapshot is truncated"),
            SnapshotError::BadMagic => f.write_str("not a snapshot (wrong magic)"),
            SnapshotError::UnknownVersion(v) => write!(
                f,
                "snapshot format version {v}: this code reads version {FORMAT_VERSION} only"
            ),
            SnapshotError::TrailingBytes => f.write_str("bytes after the snapshot's end"),
            SnapshotError::BadCrc => f.write_str("the snapshot is damaged (CRC mismatch)"),
            SnapshotError::Malformed => f.write_str("the snapshot's body does not decode"),
            SnapshotError::Inputs { expected, found } => {
                write!(
                    f,
                    "a snapshot of {found} inputs, this learner has {expected}"
                )
            }
            SnapshotError::Outputs { expected, found } => {
                write!(
                    f,
                    "a snapshot of {found} outputs, this learner has {expected}"
                )
            }
            SnapshotError::WindowLength { capacity, found } => write!(
                f,
                "a reward window of {found} trials, this learner holds 1 to {capacity}"
            ),
            SnapshotError::InvalidConfig(field) => {
                write!(
                    f,
                    "the snapshot's configuration field {field:?} is out of range"
                )
            }
            SnapshotError::NonFiniteMean => f.write_str("a mean in the snapshot is not finite"),
            SnapshotError::SigmaOutOfBounds => {
                f.write_str("a standard deviation in the snapshot is outside its bounds")
            }
            SnapshotError::InvalidReward => f.write_str("a reward in the snapshot is not valid"),
            SnapshotError::InconsistentWindow => {
                f.write_str("the snapshot's window does not match its trial count")
            }
            SnapshotError::WindowKind(kind) => {
                write!(f, "a reward window of unknown kind {kind}")
            }
            SnapshotError::InvalidOption => {
                f.write_str("a learner option in the snapshot is out of range")
            }
            SnapshotError::Generator { expected, found } => write!(
                f,
                "a lifetime of generator {:?}, this one is {:?}",
                Tag(found),
                Tag(expected)
            ),
        }
    }
}

impl core::error::Error for SnapshotError {}

/// A generator identity, as text where it is ASCII.
struct Tag<'a>(&'a [u8; 4]);

impl fmt::Debug for Tag<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match core::str::from_utf8(self.0) {
            Ok(text) => write!(f, "{text:?}"),
            Err(_) => write!(f, "{:?}", self.0),
        }
    }
}

/// A learner and the seed of its generator's streams: a lifetime that can be saved
/// and continued. Trial t draws from `R::for_trial(seed, t)`; the next trial is
/// [`trial_rng`](Self::trial_rng)'s.
#[derive(Clone, Debug)]
pub struct Lifetime<const I: usize, const O: usize, const W: usize, R: TrialRng = DefaultRng> {
    /// The learner.
    pub learner: Learner<I, O, W>,
    /// The lifetime's seed: the learner's initial draws came from
    /// `R::lifetime_start(seed)`, trial t's from `R::for_trial(seed, t)`.
    pub seed: u64,
    generator: PhantomData<R>,
}

/// What a snapshot says, without restoring it (for tools that list snapshots).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Summary {
    /// Inputs, outputs and the reward window's length.
    pub sizes: (u16, u16, u32),
    /// The configuration.
    pub config: Config,
    /// Trials completed.
    pub trials: u32,
    /// The expected reward r̄ the next trial will be judged against.
    pub expected_reward: f32,
    /// The smallest and largest μ, and the smallest and largest σ.
    pub mu_range: (f32, f32),
    /// The smallest and largest σ.
    pub sigma_range: (f32, f32),
    /// The generator's identity ([`TrialRng::IDENTITY`]) and the lifetime's seed.
    pub generator: ([u8; 4], u64),
}

impl<const I: usize, const O: usize, const W: usize, R: TrialRng> Lifetime<I, O, W, R> {
    /// A lifetime of `learner` whose streams derive from `seed`.
    pub const fn new(learner: Learner<I, O, W>, seed: u64) -> Self {
        Lifetime {
            learner,
            seed,
            generator: PhantomData,
        }
    }

    /// A new lifetime seeded by `seed`: the learner's μ drawn from
    /// `R::lifetime_start(seed)`.
    pub fn start(config: Config, seed: u64) -> Result<Self, crate::Error> {
        let learner = Learner::new(config, &mut R::lifetime_start(seed))?;
        Ok(Lifetime::new(learner, seed))
    }

    /// The generator of the next trial, trial [`trials`](Learner::trials)`()`.
    pub fn trial_rng(&self) -> R {
        R::for_trial(self.seed, self.learner.trials())
    }

    /// Writes the lifetime's snapshot into `out`; returns its length.
    pub fn save(&self, out: &mut [u8]) -> Result<usize, SnapshotError> {
        save::<I, O, W, R>(&self.learner, self.seed, out)
    }

    /// Continues from the snapshot `bytes`: every field checked first, then all of
    /// them written. On `Err` nothing changed. O(I·O + W): no generator to replay.
    pub fn restore(&mut self, bytes: &[u8]) -> Result<(), SnapshotError> {
        restore::<I, O, W, R>(&mut self.learner, &mut self.seed, bytes)
    }

    /// What the snapshot `bytes` holds, checked as [`restore`](Self::restore) checks
    /// it, without restoring it.
    pub fn summarise(bytes: &[u8]) -> Result<Summary, SnapshotError> {
        summarise::<I, O, W>(bytes)
    }
}

/// [`Lifetime::save`] for a learner and a seed kept apart (a firmware's statics), of
/// a lifetime driven by generator `R`.
pub fn save<const I: usize, const O: usize, const W: usize, R: TrialRng>(
    learner: &Learner<I, O, W>,
    seed: u64,
    out: &mut [u8],
) -> Result<usize, SnapshotError> {
    if out.len() < HEADER + TRAILER {
        return Err(SnapshotError::BufferTooSmall);
    }
    let (head, rest) = out.split_at_mut(HEADER);
    let body_room = rest.len() - TRAILER;
    let body = BodyOut {
        learner,
        generator: (R::IDENTITY, seed),
    };
    let body_len = postcard::to_slice(&body, &mut rest[..body_room])
        .map_err(|_| SnapshotError::BufferTooSmall)?
        .len();
    head[..4].copy_from_slice(&MAGIC);
    head[4..6].copy_from_slice(&FORMAT_VERSION.to_le_bytes());
    head[6..10].copy_from_slice(&(body_len as u32).to_le_bytes());
    let end = HEADER + body_len;
    // `get`, not indexing: postcard's length is at most `body_room`, but the optimiser
    // cannot see it, and an index would leave a panic (with this file's path) in a
    // firmware's flash.
    let crc = crc32c::checksum(out.get(..end).ok_or(SnapshotError::BufferTooSmall)?);
    out.get_mut(end..end + TRAILER)
        .ok_or(SnapshotError::BufferTooSmall)?
        .copy_from_slice(&crc.to_le_bytes());
    Ok(end + TRAILER)
}

/// [`Lifetime::restore`] for a learner and a seed kept apart, of a lifetime driven
/// by generator `R`.
pub fn restore<const I: usize, const O: usize, const W: usize, R: TrialRng>(
    learner: &mut Learner<I, O, W>,
    seed: &mut u64,
    bytes: &[u8],
) -> Result<(), SnapshotError> {
    // Pass 1 reads and checks every field (and sums the window exactly); only then does
    // pass 2 write, straight from the checked bytes: a refusal changes nothing.
    let body = check::<I, O, W>(checked_body(bytes)?, Some(R::IDENTITY))?;
    let (mu, sigma) = learner.synapses_mut();
    for (target, values) in [(mu, body.mu), (sigma, body.sigma)] {
        for (slot, v) in target.as_mut_slice().iter_mut().zip(words(values)) {
            *slot = v;
        }
    }
    learner.restore_window(
        body.options.window.unwrap_or(W),
        words(body.rewards),
        body.sum,
    );
    learner.restore_counters(&body.options, body.trials);
    *seed = body.generator.1;
    Ok(())
}

/// [`Lifetime::summarise`] for a learner of shape `I`, `O`, `W`.
pub fn summarise<const I: usize, const O: usize, const W: usize>(
    bytes: &[u8],
) -> Result<Summary, SnapshotError> {
    // Any generator: a summary restores nothing.
    let body = check::<I, O, W>(checked_body(bytes)?, None)?;
    let range = |values: &[u8]| {
        words(values).fold((f32::INFINITY, f32::NEG_INFINITY), |(low, high), v| {
            (low.min(v), high.max(v))
        })
    };
    let window = body.options.window.unwrap_or(W) as u32;
    Ok(Summary {
        sizes: (I as u16, O as u16, window),
        config: body.options.config,
        trials: body.trials,
        // The window's own arithmetic: the exact sum, rounded once, over its length.
        expected_reward: body.sum.to_f32() / window.max(1) as f32,
        mu_range: range(body.mu),
        sigma_range: range(body.sigma),
        generator: body.generator,
    })
}

/// The body of `bytes`, once magic, version, length and CRC hold. (Slices split by
/// checked lengths, not indexed: no bounds check, so no panic path, is left in it.)
fn checked_body(bytes: &[u8]) -> Result<&[u8], SnapshotError> {
    if bytes.len() < HEADER + TRAILER {
        return Err(SnapshotError::Truncated);
    }
    let Some(([m0, m1, m2, m3, v0, v1, l0, l1, l2, l3], _)) = bytes.split_first_chunk::<HEADER>()
    else {
        return Err(SnapshotError::Truncated);
    };
    if [*m0, *m1, *m2, *m3] != MAGIC {
        return Err(SnapshotError::BadMagic);
    }
    let version = u16::from_le_bytes([*v0, *v1]);
    if version != FORMAT_VERSION {
        return Err(SnapshotError::UnknownVersion(version));
    }
    let body_len = u32::from_le_bytes([*l0, *l1, *l2, *l3]) as usize;
    let end = HEADER
        .checked_add(body_len)
        .ok_or(SnapshotError::Truncated)?;
    let Some((signed, trailer)) = bytes.split_at_checked(end) else {
        return Err(SnapshotError::Truncated);
    };
    let stored = match trailer.len() {
        n if n < TRAILER => return Err(SnapshotError::Truncated),
        TRAILER => trailer.first_chunk().map(|crc| u32::from_le_bytes(*crc)),
        _ => return Err(SnapshotError::TrailingBytes),
    };
    if stored != Some(crc32c::checksum(signed)) {
        return Err(SnapshotError::BadCrc);
    }
    Ok(signed.get(HEADER..).unwrap_or_default())
}

/// A body whose every field was checked; its `f32` arrays still the bytes they were
/// read from (4 little-endian bytes each, as postcard writes an `f32`).
struct Checked<'a> {
    options: LearnerOptions,
    mu: &'a [u8],
    sigma: &'a [u8],
    trials: u32,
    rewards: &'a [u8],
    /// Σ rewards, exactly: the window's running sum.
    sum: ExactSum,
    /// The generator's identity and the lifetime's seed.
    generator: ([u8; 4], u64),
}

/// Reads and checks the whole body against this learner's shape and bounds, refusing
/// a generator other than `generator` (`None`: any); every byte must be used. Scalars
/// are read by postcard (its varints exactly); the arrays, the bulk of a snapshot, are
/// taken as byte runs and checked in one pass each. Never inlined: inlined into
/// [`restore`] its loops lost registers (measured: 4,700 instructions more).
#[inline(never)]
fn check<const I: usize, const O: usize, const W: usize>(
    body: &[u8],
    generator: Option<[u8; 4]>,
) -> Result<Checked<'_>, SnapshotError> {
    let mut body = Reader(body);
    let inputs: u16 = body.take()?;
    if usize::from(inputs) != I {
        return Err(SnapshotError::Inputs {
            expected: I as u16,
            found: inputs,
        });
    }
    let outputs: u16 = body.take()?;
    if usize::from(outputs) != O {
        return Err(SnapshotError::Outputs {
            expected: O as u16,
            found: outputs,
        });
    }
    let kind: u8 = body.take()?;
    if kind != SLIDING_MEAN {
        return Err(SnapshotError::WindowKind(kind));
    }
    let window: u32 = body.take()?;
    if window == 0 || window as usize > W {
        return Err(SnapshotError::WindowLength {
            capacity: W as u32,
            found: window,
        });
    }
    let config: Config = body.take()?;
    if let Err(crate::Error::InvalidConfig(field)) = config.validate() {
        return Err(SnapshotError::InvalidConfig(field));
    }
    let sigma_eligibility = match body.take::<u8>()? {
        0 => SigmaEligibility::Paper,
        1 => SigmaEligibility::ZeroMean,
        _ => return Err(SnapshotError::InvalidOption),
    };
    let mu_limit: f32 = body.take()?;
    // `LearnerOptions`' rule: > 0, ∞ for unbounded.
    if mu_limit.is_nan() || mu_limit <= 0.0 {
        return Err(SnapshotError::InvalidOption);
    }
    let mu = body.words(I * O)?;
    if !words(mu).all(f32::is_finite) {
        return Err(SnapshotError::NonFiniteMean);
    }
    let sigma = body.words(I * O)?;
    let bounds = config.sigma_min..=config.sigma_max;
    if !words(sigma).all(|s| bounds.contains(&s)) {
        return Err(SnapshotError::SigmaOutOfBounds);
    }
    let trials: u32 = body.take()?;
    // The rewards' count, as postcard writes a sequence's length (a varint; read as a
    // u32, the width it has on the 32-bit target).
    let count: u32 = body.take()?;
    if count != trials.min(window) {
        return Err(SnapshotError::InconsistentWindow);
    }
    let rewards = body.words(count as usize)?;
    let sum = window_sum(rewards)?;
    let identity: [u8; 4] = body.take()?;
    if let Some(expected) = generator
        && identity != expected
    {
        return Err(SnapshotError::Generator {
            expected,
            found: identity,
        });
    }
    let lifetime_seed: u64 = body.take()?;
    if !body.0.is_empty() {
        return Err(SnapshotError::Malformed);
    }
    Ok(Checked {
        options: LearnerOptions {
            config,
            window: Some(window as usize),
            sigma_eligibility,
            mu_limit,
        },
        mu,
        sigma,
        trials,
        rewards,
        sum,
        generator: (identity, lifetime_seed),
    })
}

/// The exact sum of the window's rewards, each checked (finite, within
/// ±[`MAX_ABS_REWARD`]). A function of its own so that its loop, the bulk of a
/// restore, keeps its few values in registers (inlined into [`check`] it spilled
/// them: ~55 instructions a reward instead of ~30).
#[inline(never)]
fn window_sum(rewards: &[u8]) -> Result<ExactSum, SnapshotError> {
    // On the bits: finite and |r| ≤ MAX_ABS_REWARD ⟺ |bits| ≤ MAX_ABS_REWARD's bits
    // (positive floats order as their bit patterns do; ∞ and NaN lie above).
    const LIMIT: u32 = MAX_ABS_REWARD.to_bits();
    ExactSum::of_checked(words(rewards), |r| {
        if r.to_bits() & 0x7fff_ffff > LIMIT {
            Err(SnapshotError::InvalidReward)
        } else {
            Ok(())
        }
    })
}

/// The rest of a body, read front to back.
struct Reader<'a>(&'a [u8]);

impl<'a> Reader<'a> {
    /// The next value, decoded by postcard.
    fn take<T: Deserialize<'a>>(&mut self) -> Result<T, SnapshotError> {
        let (value, rest) =
            postcard::take_from_bytes(self.0).map_err(|_| SnapshotError::Malformed)?;
        self.0 = rest;
        Ok(value)
    }

    /// The next `n` `f32`s' bytes.
    fn words(&mut self, n: usize) -> Result<&'a [u8], SnapshotError> {
        let len = n.checked_mul(4).ok_or(SnapshotError::Malformed)?;
        if self.0.len() < len {
            return Err(SnapshotError::Malformed);
        }
        let (run, rest) = self.0.split_at(len);
        self.0 = rest;
        Ok(run)
    }
}

/// The `f32`s of a run of 4-byte little-endian words.
#[inline(always)]
fn words(run: &[u8]) -> impl Iterator<Item = f32> + '_ {
    // `run` is a whole number of words: `Reader::words` cut it so.
    run.as_chunks::<4>()
        .0
        .iter()
        .map(|w| f32::from_le_bytes(*w))
}

/// Serialises a lifetime's body.
struct BodyOut<'a, const I: usize, const O: usize, const W: usize> {
    learner: &'a Learner<I, O, W>,
    /// The generator's identity and the lifetime's seed.
    generator: ([u8; 4], u64),
}

/// `I × O` values as a fixed-length tuple (no length prefix).
struct Values<'a>(&'a [f32]);

impl Serialize for Values<'_> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut tuple = serializer.serialize_tuple(self.0.len())?;
        for v in self.0 {
            tuple.serialize_element(v)?;
        }
        tuple.end()
    }
}

/// The window's rewards, oldest first, as a length-prefixed sequence.
struct Rewards<'a, const W: usize>(&'a RewardWindow<W>);

impl<const W: usize> Serialize for Rewards<'_, W> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let stored = self.0.stored();
        let mut seq = serializer.serialize_seq(Some(stored.len()))?;
        for r in stored {
            seq.serialize_element(&r)?;
        }
        seq.end()
    }
}

impl<const I: usize, const O: usize, const W: usize> Serialize for BodyOut<'_, I, O, W> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let learner = self.learner;
        let eligibility: u8 = match learner.sigma_eligibility() {
            SigmaEligibility::Paper => 0,
            SigmaEligibility::ZeroMean => 1,
        };
        let mut body = serializer.serialize_tuple(FIELDS)?;
        body.serialize_element(&(I as u16))?;
        body.serialize_element(&(O as u16))?;
        body.serialize_element(&SLIDING_MEAN)?;
        body.serialize_element(&(learner.window().len() as u32))?;
        body.serialize_element(learner.config())?;
        body.serialize_element(&eligibility)?;
        body.serialize_element(&learner.mu_limit())?;
        body.serialize_element(&Values(learner.mu().as_slice()))?;
        body.serialize_element(&Values(learner.sigma().as_slice()))?;
        body.serialize_element(&learner.trials())?;
        body.serialize_element(&Rewards(learner.window()))?;
        body.serialize_element(&self.generator.0)?;
        body.serialize_element(&self.generator.1)?;
        body.end()
    }
}
