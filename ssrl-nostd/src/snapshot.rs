//! A lifetime's whole state as a versioned, checked artefact (feature `serde`): what
//! a robot saves to flash before its battery dies, and what the simulator hands a
//! robot to continue from.
//!
//! A [`Lifetime`] is a learner and its generator: everything a lifetime needs to go
//! on exactly as if it had never stopped — the configuration, every μ and σ, the
//! reward window's length and contents, the trial count and the generator's state.
//! (The eligibility traces are not in it: a snapshot is taken between trials, when
//! they are zero, and the next trial's `begin_trial` zeroes them anyway.)
//!
//! ```text
//! snapshot = "SSRL" | format version: u16 LE | body length: u32 LE | body | CRC-32C: u32 LE
//! body     = postcard(inputs: u16, outputs: u16, window length: u32, config,
//!                     μ (I·O f32, column-major), σ (likewise), trials: u32,
//!                     rewards (oldest first, min(trials, window length) of them),
//!                     generator: its 16-byte seed and the u64 count of words it drew)
//! ```
//!
//! The CRC covers everything before it. [`Lifetime::restore`] refuses, with a typed
//! [`SnapshotError`] and without touching the lifetime, anything but a snapshot this
//! code would have written for this learner's shape: a wrong magic, an unknown
//! version, a length that does not match, a bad CRC, sizes other than `I`, `O` or a
//! window longer than `W`, a configuration out of range, a non-finite μ, a σ outside
//! its bounds, a reward that is not finite or beyond ±[`MAX_ABS_REWARD`], or a window
//! whose contents do not match the trial count. It decodes the body twice — once to
//! check every field, once to write them — so a refusal changes nothing and the
//! check needs no second learner-sized buffer (a firmware's stack could not hold one).
//!
//! ```
//! use ssrl_nostd::rand_core::SeedableRng;
//! use ssrl_nostd::snapshot::{Lifetime, SnapshotError};
//! use ssrl_nostd::{Config, DefaultRng};
//! use ssrl_nostd::paper::PaperLearner;
//!
//! let mut rng = DefaultRng::seed_from_u64(5);
//! let learner = PaperLearner::new(Config::PAPER, &mut rng)?;
//! let mut lifetime = Lifetime { learner, rng };
//! lifetime.learner.end_trial(0.4)?;
//!
//! let mut bytes = [0u8; ssrl_nostd::snapshot::max_len::<19, 2, 800>()];
//! let n = lifetime.save(&mut bytes).unwrap();
//! let mut resumed = Lifetime {
//!     learner: PaperLearner::blank(),
//!     rng: DefaultRng::seed_from_u64(0),
//! };
//! resumed.restore(&bytes[..n]).unwrap();
//! assert_eq!(resumed.learner.trials(), 1);
//! assert_eq!(resumed.rng, lifetime.rng);
//!
//! bytes[20] ^= 0x10; // one flipped bit
//! assert_eq!(resumed.restore(&bytes[..n]), Err(SnapshotError::BadCrc));
//! # Ok::<(), ssrl_nostd::Error>(())
//! ```

use core::fmt;

use serde::de::{self, DeserializeSeed, SeqAccess, Visitor};
use serde::ser::{SerializeSeq, SerializeTuple};
use serde::{Deserializer, Serialize, Serializer};

use crate::window::ExactSum;
use crate::{Config, ConfigField, DefaultRng, Learner, MAX_ABS_REWARD, RewardWindow, Synapses};

/// The first four bytes of every snapshot.
pub const MAGIC: [u8; 4] = *b"SSRL";
/// The format version this code writes and reads.
pub const FORMAT_VERSION: u16 = 1;
/// Magic, version and body length.
const HEADER: usize = 4 + 2 + 4;
/// The CRC at the end.
const TRAILER: usize = 4;
/// The body's fields: sizes (3), config, μ, σ, trials, rewards, seed, words drawn.
const FIELDS: usize = 10;

/// CRC-32C (Castagnoli): the check `ssrl-link`'s frames use too.
const CRC: crc::Crc<u32> = crc::Crc::<u32>::new(&crc::CRC_32_ISCSI);

/// The most bytes a snapshot of a `Learner<I, O, W>` can take: a buffer this long
/// always holds one.
pub const fn max_len<const I: usize, const O: usize, const W: usize>() -> usize {
    // Varints: u16 ≤ 3 bytes, u32 ≤ 5, u64 ≤ 10; an f32 is 4; the config 9 f32; the
    // generator's seed 16 bytes; the rewards' count a varint.
    HEADER + 3 + 3 + 5 + 9 * 4 + 2 * I * O * 4 + 5 + 10 + W * 4 + 16 + 10 + TRAILER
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
    /// A format version this code does not read.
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
}

impl fmt::Display for SnapshotError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SnapshotError::BufferTooSmall => {
                f.write_str("the buffer is too small for the snapshot")
            }
            SnapshotError::Truncated => f.write_str("the snapshot is truncated"),
            SnapshotError::BadMagic => f.write_str("not a snapshot (wrong magic)"),
            SnapshotError::UnknownVersion(v) => write!(f, "unknown snapshot format version {v}"),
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
        }
    }
}

impl core::error::Error for SnapshotError {}

/// A learner and its generator: a lifetime that can be saved and continued.
#[derive(Clone, Debug)]
pub struct Lifetime<const I: usize, const O: usize, const W: usize> {
    /// The learner.
    pub learner: Learner<I, O, W>,
    /// The generator that drives it (its initial draws, then every step's weights).
    pub rng: DefaultRng,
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
}

impl<const I: usize, const O: usize, const W: usize> Lifetime<I, O, W> {
    /// Writes the lifetime's snapshot into `out`; returns its length.
    pub fn save(&self, out: &mut [u8]) -> Result<usize, SnapshotError> {
        save(&self.learner, &self.rng, out)
    }

    /// Continues from the snapshot `bytes`: every field checked first, then all of
    /// them written. On `Err` nothing changed.
    pub fn restore(&mut self, bytes: &[u8]) -> Result<(), SnapshotError> {
        restore(&mut self.learner, &mut self.rng, bytes)
    }

    /// What the snapshot `bytes` holds, checked as [`restore`](Self::restore) checks
    /// it, without restoring it.
    pub fn summarise(bytes: &[u8]) -> Result<Summary, SnapshotError> {
        summarise::<I, O, W>(bytes)
    }
}

/// [`Lifetime::save`] for a learner and a generator kept apart (a firmware's statics).
pub fn save<const I: usize, const O: usize, const W: usize>(
    learner: &Learner<I, O, W>,
    rng: &DefaultRng,
    out: &mut [u8],
) -> Result<usize, SnapshotError> {
    if out.len() < HEADER + TRAILER {
        return Err(SnapshotError::BufferTooSmall);
    }
    let (head, rest) = out.split_at_mut(HEADER);
    let body_room = rest.len() - TRAILER;
    let body_len = postcard::to_slice(&BodyOut(learner, rng), &mut rest[..body_room])
        .map_err(|_| SnapshotError::BufferTooSmall)?
        .len();
    head[..4].copy_from_slice(&MAGIC);
    head[4..6].copy_from_slice(&FORMAT_VERSION.to_le_bytes());
    head[6..10].copy_from_slice(&(body_len as u32).to_le_bytes());
    let end = HEADER + body_len;
    let crc = CRC.checksum(&out[..end]);
    out[end..end + TRAILER].copy_from_slice(&crc.to_le_bytes());
    Ok(end + TRAILER)
}

/// [`Lifetime::restore`] for a learner and a generator kept apart.
pub fn restore<const I: usize, const O: usize, const W: usize>(
    learner: &mut Learner<I, O, W>,
    rng: &mut DefaultRng,
    bytes: &[u8],
) -> Result<(), SnapshotError> {
    let body = checked_body(bytes)?;
    // Pass 1: check every field against this learner's shape and bounds.
    let mut check = Sink::<I, O, W>::Check;
    decode(body, &mut check)?;
    // Pass 2: the same decoding, writing.
    let mut write = Sink::Write(learner, rng);
    decode(body, &mut write)
}

/// [`Lifetime::summarise`] for a learner of shape `I`, `O`, `W`.
pub fn summarise<const I: usize, const O: usize, const W: usize>(
    bytes: &[u8],
) -> Result<Summary, SnapshotError> {
    let body = checked_body(bytes)?;
    let mut summary = Sink::<I, O, W>::Summarise(
        Summary {
            sizes: (0, 0, 0),
            config: Config::PAPER,
            trials: 0,
            expected_reward: 0.0,
            mu_range: (f32::INFINITY, f32::NEG_INFINITY),
            sigma_range: (f32::INFINITY, f32::NEG_INFINITY),
        },
        ExactSum::ZERO,
    );
    decode(body, &mut summary)?;
    match summary {
        Sink::Summarise(mut s, sum) => {
            // The window's own arithmetic: the exact sum, rounded once, over its length.
            s.expected_reward = sum.to_f32() / s.sizes.2.max(1) as f32;
            Ok(s)
        }
        _ => Err(SnapshotError::Malformed),
    }
}

/// The body of `bytes`, once magic, version, length and CRC hold.
fn checked_body(bytes: &[u8]) -> Result<&[u8], SnapshotError> {
    if bytes.len() < HEADER + TRAILER {
        return Err(SnapshotError::Truncated);
    }
    if bytes[..4] != MAGIC {
        return Err(SnapshotError::BadMagic);
    }
    let version = u16::from_le_bytes([bytes[4], bytes[5]]);
    if version != FORMAT_VERSION {
        return Err(SnapshotError::UnknownVersion(version));
    }
    let body_len = u32::from_le_bytes([bytes[6], bytes[7], bytes[8], bytes[9]]) as usize;
    let end = HEADER
        .checked_add(body_len)
        .ok_or(SnapshotError::Truncated)?;
    let total = end.checked_add(TRAILER).ok_or(SnapshotError::Truncated)?;
    if bytes.len() < total {
        return Err(SnapshotError::Truncated);
    }
    if bytes.len() > total {
        return Err(SnapshotError::TrailingBytes);
    }
    let stored = u32::from_le_bytes([bytes[end], bytes[end + 1], bytes[end + 2], bytes[end + 3]]);
    if CRC.checksum(&bytes[..end]) != stored {
        return Err(SnapshotError::BadCrc);
    }
    Ok(&bytes[HEADER..end])
}

/// Decodes the whole body into `sink`; every byte must be used.
fn decode<const I: usize, const O: usize, const W: usize>(
    body: &[u8],
    sink: &mut Sink<'_, I, O, W>,
) -> Result<(), SnapshotError> {
    let mut error = None;
    let mut deserializer = postcard::Deserializer::from_bytes(body);
    let seed = BodyIn {
        sink,
        error: &mut error,
    };
    let decoded = seed.deserialize(&mut deserializer);
    if let Some(e) = error {
        return Err(e);
    }
    decoded.map_err(|_| SnapshotError::Malformed)?;
    match deserializer.finalize() {
        Ok([]) => Ok(()),
        _ => Err(SnapshotError::Malformed),
    }
}

/// Where the decoded fields go.
enum Sink<'a, const I: usize, const O: usize, const W: usize> {
    /// Nowhere: only checked.
    Check,
    /// Into a learner and a generator.
    Write(&'a mut Learner<I, O, W>, &'a mut DefaultRng),
    /// Into a summary, with the window's exact sum (the learner's own r̄, bit for bit).
    Summarise(Summary, ExactSum),
}

/// Serialises a lifetime's body.
struct BodyOut<'a, const I: usize, const O: usize, const W: usize>(
    &'a Learner<I, O, W>,
    &'a DefaultRng,
);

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
        let learner = self.0;
        let mut body = serializer.serialize_tuple(FIELDS)?;
        body.serialize_element(&(I as u16))?;
        body.serialize_element(&(O as u16))?;
        body.serialize_element(&(learner.window().len() as u32))?;
        body.serialize_element(learner.config())?;
        body.serialize_element(&Values(learner.mu().as_slice()))?;
        body.serialize_element(&Values(learner.sigma().as_slice()))?;
        body.serialize_element(&learner.trials())?;
        body.serialize_element(&Rewards(learner.window()))?;
        let (seed, words) = self.1.position();
        body.serialize_element(&seed)?;
        body.serialize_element(&words)?;
        body.end()
    }
}

/// Deserialises a body into a [`Sink`], recording the first refusal in `error`.
struct BodyIn<'s, 'a, const I: usize, const O: usize, const W: usize> {
    sink: &'s mut Sink<'a, I, O, W>,
    error: &'s mut Option<SnapshotError>,
}

/// Stops decoding with `refusal` (recorded for the caller).
fn refuse<E: de::Error>(error: &mut Option<SnapshotError>, refusal: SnapshotError) -> E {
    *error = Some(refusal);
    E::custom("refused")
}

impl<'de, const I: usize, const O: usize, const W: usize> DeserializeSeed<'de>
    for BodyIn<'_, '_, I, O, W>
{
    type Value = ();
    fn deserialize<D: Deserializer<'de>>(self, deserializer: D) -> Result<(), D::Error> {
        deserializer.deserialize_tuple(FIELDS, self)
    }
}

impl<'de, const I: usize, const O: usize, const W: usize> Visitor<'de> for BodyIn<'_, '_, I, O, W> {
    type Value = ();

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("an SSRL snapshot body")
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<(), A::Error> {
        let BodyIn { sink, error } = self;
        let missing = || de::Error::custom("a field is missing");
        let inputs: u16 = seq.next_element()?.ok_or_else(missing)?;
        if usize::from(inputs) != I {
            return Err(refuse(
                error,
                SnapshotError::Inputs {
                    expected: I as u16,
                    found: inputs,
                },
            ));
        }
        let outputs: u16 = seq.next_element()?.ok_or_else(missing)?;
        if usize::from(outputs) != O {
            return Err(refuse(
                error,
                SnapshotError::Outputs {
                    expected: O as u16,
                    found: outputs,
                },
            ));
        }
        let window: u32 = seq.next_element()?.ok_or_else(missing)?;
        if window == 0 || window as usize > W {
            return Err(refuse(
                error,
                SnapshotError::WindowLength {
                    capacity: W as u32,
                    found: window,
                },
            ));
        }
        let config: Config = seq.next_element()?.ok_or_else(missing)?;
        if let Err(crate::Error::InvalidConfig(field)) = config.validate() {
            return Err(refuse(error, SnapshotError::InvalidConfig(field)));
        }
        seq.next_element_seed(ValuesIn::<I, O, W> {
            sink: &mut *sink,
            error: &mut *error,
            config,
            which: Which::Mu,
        })?
        .ok_or_else(missing)?;
        seq.next_element_seed(ValuesIn::<I, O, W> {
            sink: &mut *sink,
            error: &mut *error,
            config,
            which: Which::Sigma,
        })?
        .ok_or_else(missing)?;
        let trials: u32 = seq.next_element()?.ok_or_else(missing)?;
        let expected_rewards = (trials as usize).min(window as usize);
        if let Sink::Write(learner, _) = sink {
            learner.restore_window_len(window as usize);
        }
        seq.next_element_seed(RewardsIn::<I, O, W> {
            sink: &mut *sink,
            error: &mut *error,
            expected: expected_rewards,
        })?
        .ok_or_else(missing)?;
        let seed: [u8; 16] = seq.next_element()?.ok_or_else(missing)?;
        let words: u64 = seq.next_element()?.ok_or_else(missing)?;
        match sink {
            Sink::Check => {}
            Sink::Write(learner, rng) => {
                learner.restore_counters(config, trials);
                **rng = DefaultRng::at_position(seed, words);
            }
            Sink::Summarise(summary, _) => {
                summary.sizes = (inputs, outputs, window);
                summary.config = config;
                summary.trials = trials;
            }
        }
        Ok(())
    }
}

#[derive(Clone, Copy)]
enum Which {
    Mu,
    Sigma,
}

/// The `I × O` means or deviations, checked and, when writing, stored.
struct ValuesIn<'s, 'a, const I: usize, const O: usize, const W: usize> {
    sink: &'s mut Sink<'a, I, O, W>,
    error: &'s mut Option<SnapshotError>,
    config: Config,
    which: Which,
}

impl<'de, const I: usize, const O: usize, const W: usize> DeserializeSeed<'de>
    for ValuesIn<'_, '_, I, O, W>
{
    type Value = ();
    fn deserialize<D: Deserializer<'de>>(self, deserializer: D) -> Result<(), D::Error> {
        deserializer.deserialize_tuple(I * O, self)
    }
}

impl<'de, const I: usize, const O: usize, const W: usize> Visitor<'de>
    for ValuesIn<'_, '_, I, O, W>
{
    type Value = ();

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("the synapses' values")
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<(), A::Error> {
        let (low, high) = (self.config.sigma_min, self.config.sigma_max);
        for k in 0..I * O {
            let v: f32 = seq
                .next_element()?
                .ok_or_else(|| de::Error::custom("a value is missing"))?;
            let refusal = match self.which {
                Which::Mu if !v.is_finite() => Some(SnapshotError::NonFiniteMean),
                Which::Sigma if !(low..=high).contains(&v) => Some(SnapshotError::SigmaOutOfBounds),
                _ => None,
            };
            if let Some(r) = refusal {
                return Err(refuse(self.error, r));
            }
            match &mut *self.sink {
                Sink::Check => {}
                Sink::Write(learner, _) => {
                    let (mu, sigma) = learner.synapses_mut();
                    let target: &mut Synapses<I, O> = match self.which {
                        Which::Mu => mu,
                        Which::Sigma => sigma,
                    };
                    target.as_mut_slice()[k] = v;
                }
                Sink::Summarise(s, _) => {
                    let range = match self.which {
                        Which::Mu => &mut s.mu_range,
                        Which::Sigma => &mut s.sigma_range,
                    };
                    range.0 = range.0.min(v);
                    range.1 = range.1.max(v);
                }
            }
        }
        Ok(())
    }
}

/// The window's rewards, checked and, when writing, pushed oldest first.
struct RewardsIn<'s, 'a, const I: usize, const O: usize, const W: usize> {
    sink: &'s mut Sink<'a, I, O, W>,
    error: &'s mut Option<SnapshotError>,
    expected: usize,
}

impl<'de, const I: usize, const O: usize, const W: usize> DeserializeSeed<'de>
    for RewardsIn<'_, '_, I, O, W>
{
    type Value = ();
    fn deserialize<D: Deserializer<'de>>(self, deserializer: D) -> Result<(), D::Error> {
        deserializer.deserialize_seq(self)
    }
}

impl<'de, const I: usize, const O: usize, const W: usize> Visitor<'de>
    for RewardsIn<'_, '_, I, O, W>
{
    type Value = ();

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("the window's rewards")
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<(), A::Error> {
        // postcard gives the count up front: refuse a wrong one before reading any.
        if seq.size_hint() != Some(self.expected) {
            return Err(refuse(self.error, SnapshotError::InconsistentWindow));
        }
        for _ in 0..self.expected {
            let r: f32 = seq
                .next_element()?
                .ok_or_else(|| de::Error::custom("a reward is missing"))?;
            if !(r.is_finite() && r.abs() <= MAX_ABS_REWARD) {
                return Err(refuse(self.error, SnapshotError::InvalidReward));
            }
            match &mut *self.sink {
                Sink::Check => {}
                Sink::Write(learner, _) => learner.restore_push(r),
                Sink::Summarise(_, sum) => sum.add(r, false),
            }
        }
        Ok(())
    }
}
