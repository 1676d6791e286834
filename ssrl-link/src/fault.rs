//! The fault-injecting relay (feature `std`), in the spirit of smoltcp's
//! `phy::FaultInjector`: [`Faulty`] wraps any `Read + Write` and, with a seeded
//! generator, drops bytes, flips bits, drops, duplicates, truncates, reorders and
//! delays frames, in each direction separately (requests and replies), and counts
//! what it did. Besides the rates, faults can be aimed at one frame
//! ([`Faulty::aim`]: drop, duplicate, corrupt, reorder, or cut the line for a run
//! of frames), so a test can lose exactly the reply it means to. It is the one
//! injector of the project: FIL (`ssrl-remote`'s `fil`, `sim-host fil --faults`), the
//! operator's link and every test put it between the host and the robot.
//!
//! It works frame by frame (a frame is the bytes up to and including a `0x00`): a
//! written frame is passed on when its delimiter is written, a read one when its
//! delimiter has arrived. For every frame copy it delivers it knows whether the
//! receiver can decode it: a copy is *clean* when the receiver gets exactly its bytes
//! between two delimiters (nothing changed, nothing ran into it). A receiver must
//! accept exactly the clean copies ([`FaultStats::clean`]) and refuse every other
//! one; the crate's exchange tests check both.

use std::collections::{BTreeMap, VecDeque};
use std::io::{self, Read, Write};
use std::time::{Duration, Instant};
use std::vec::Vec;

use rand_core::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

/// The fault rates of one direction, each a probability in [0, 1].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FaultRates {
    /// Per byte: the byte is lost.
    pub drop_byte: f64,
    /// Per byte (not lost): one of its bits, chosen at random, is flipped.
    pub flip_bit: f64,
    /// Per frame: the frame is delivered twice (each copy faulted independently).
    pub duplicate_frame: f64,
    /// Per non-empty frame: it is cut after a random number of its bytes (at least
    /// one, not all) and its delimiter follows at once, as when a sender resets.
    pub truncate_frame: f64,
    /// Per non-empty frame: the whole frame is lost, delimiter and all (the
    /// receiver sees nothing of it).
    pub drop_frame: f64,
    /// Per non-empty frame: it is held back and delivered after the next frame.
    pub reorder_frame: f64,
    /// Per non-empty frame: it is held back for [`delay`](Self::delay) (delivered
    /// at the first read or write after that).
    pub delay_frame: f64,
    /// How long a delayed frame is held.
    pub delay: Duration,
}

impl FaultRates {
    /// No faults.
    pub const NONE: FaultRates = FaultRates {
        drop_byte: 0.0,
        flip_bit: 0.0,
        duplicate_frame: 0.0,
        truncate_frame: 0.0,
        drop_frame: 0.0,
        reorder_frame: 0.0,
        delay_frame: 0.0,
        delay: Duration::ZERO,
    };

    /// A byte error rate `rate` split between lost bytes (a quarter) and flipped bits
    /// (three quarters), with frames duplicated at `rate` and truncated at `rate / 4`.
    ///
    /// ```
    /// use ssrl_link::fault::FaultRates;
    /// let r = FaultRates::byte_error_rate(0.04);
    /// assert_eq!((r.drop_byte, r.flip_bit, r.duplicate_frame, r.truncate_frame), (0.01, 0.03, 0.04, 0.01));
    /// ```
    pub fn byte_error_rate(rate: f64) -> FaultRates {
        FaultRates {
            drop_byte: rate / 4.0,
            flip_bit: rate * 3.0 / 4.0,
            duplicate_frame: rate,
            truncate_frame: rate / 4.0,
            ..FaultRates::NONE
        }
    }
}

/// A fault aimed at one frame of one direction ([`Faulty::aim`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Aimed {
    /// The frame is lost, delimiter and all.
    Drop,
    /// The frame is delivered twice.
    Duplicate,
    /// One bit of one of its bytes (chosen by the seeded generator) is flipped.
    Corrupt,
    /// The frame is held back and delivered after the next one.
    Reorder,
    /// The line is cut: this frame and the next `frames - 1` that way are lost.
    Cut {
        /// Frames lost, this one included (≥ 1).
        frames: u64,
    },
}

/// A direction through the relay.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Way {
    /// What is written: the host's requests, on the host's side.
    ToPeer,
    /// What is read: the robot's replies, on the host's side.
    FromPeer,
}

/// What the injector did in one direction.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FaultStats {
    /// Non-empty frames that came in (before duplication).
    pub frames: u64,
    /// Non-empty frame copies delivered and settled (duplicates included):
    /// `clean + damaged + run_into`. A copy that lost only its delimiter is settled
    /// by the next byte delivered.
    pub delivered: u64,
    /// Copies the receiver sees exactly, between two delimiters: it must accept
    /// these. (A copy that lost its delimiter is clean when the next byte delivered
    /// is a delimiter, such as the leading one the host sends.)
    pub clean: u64,
    /// Copies with at least one byte lost or changed (its delimiter's loss aside),
    /// or truncated.
    pub damaged: u64,
    /// Untouched copies joined by their neighbour's bytes (the delimiter before them
    /// was lost or changed, or theirs was lost and the next byte is not one).
    pub run_into: u64,
    /// Bytes lost.
    pub bytes_dropped: u64,
    /// Bits flipped.
    pub bits_flipped: u64,
    /// Frames delivered twice.
    pub frames_duplicated: u64,
    /// Frames truncated.
    pub frames_truncated: u64,
    /// Whole frames lost (dropped, or in a cut), delimiter and all.
    pub frames_dropped: u64,
    /// Bytes of the whole frames lost (not in [`bytes_dropped`](Self::bytes_dropped)).
    pub frame_bytes_dropped: u64,
    /// Frames held back and delivered after the next one.
    pub frames_reordered: u64,
    /// Frames held back for the delay.
    pub frames_delayed: u64,
    /// Frames an aimed fault hit.
    pub aimed: u64,
}

/// One direction's state.
struct Lane {
    rates: FaultRates,
    stats: FaultStats,
    /// Bytes of a frame whose delimiter has not come yet.
    partial: Vec<u8>,
    /// Whether the last byte delivered was a delimiter (or nothing was delivered).
    at_boundary: bool,
    /// An untouched copy lost its delimiter: the next byte delivered settles whether
    /// the receiver can still decode it (a delimiter) or not.
    awaiting_delimiter: bool,
    /// Faults aimed at frames by index (non-empty frames that came in, from 0).
    aimed: BTreeMap<u64, Aimed>,
    /// Frames lost to a cut still to come.
    cut_left: u64,
    /// A frame held back until the next one is delivered.
    reordered: Option<Vec<u8>>,
    /// Frames held back until their time.
    delayed: VecDeque<(Instant, Vec<u8>)>,
}

impl Lane {
    fn new(rates: FaultRates) -> Lane {
        Lane {
            rates,
            stats: FaultStats::default(),
            partial: Vec::new(),
            at_boundary: true,
            awaiting_delimiter: false,
            aimed: BTreeMap::new(),
            cut_left: 0,
            reordered: None,
            delayed: VecDeque::new(),
        }
    }

    /// Delivers the delayed frames whose time has come.
    fn release(&mut self, rng: &mut Xoshiro256PlusPlus, now: Instant, out: &mut Vec<u8>) {
        while self.delayed.front().is_some_and(|(due, _)| *due <= now) {
            if let Some((_, frame)) = self.delayed.pop_front() {
                deliver(self, rng, &frame, true, false, out);
            }
        }
    }
}

/// Whether an event of probability `p` happens.
fn chance(rng: &mut Xoshiro256PlusPlus, p: f64) -> bool {
    // 53 random bits as a uniform in [0, 1).
    p > 0.0 && ((rng.next_u64() >> 11) as f64) * (1.0 / (1u64 << 53) as f64) < p
}

/// Takes the complete frames out of `bytes` (appended to `lane.partial`), faults
/// them and appends what is delivered to `out`.
fn process(lane: &mut Lane, rng: &mut Xoshiro256PlusPlus, bytes: &[u8], out: &mut Vec<u8>) {
    for &byte in bytes {
        lane.partial.push(byte);
        if byte != 0 {
            continue;
        }
        let frame = std::mem::take(&mut lane.partial);
        if frame.len() <= 1 {
            deliver(lane, rng, &frame, false, false, out);
            continue;
        }
        let index = lane.stats.frames;
        lane.stats.frames += 1;
        let aimed = lane.aimed.remove(&index);
        if aimed.is_some() {
            lane.stats.aimed += 1;
        }
        if let Some(Aimed::Cut { frames }) = aimed {
            lane.cut_left = frames.max(1);
        }
        if lane.cut_left > 0 || aimed == Some(Aimed::Drop) || chance(rng, lane.rates.drop_frame) {
            lane.cut_left = lane.cut_left.saturating_sub(1);
            lane.stats.frames_dropped += 1;
            lane.stats.frame_bytes_dropped += frame.len() as u64;
            continue;
        }
        if aimed == Some(Aimed::Reorder) || chance(rng, lane.rates.reorder_frame) {
            lane.stats.frames_reordered += 1;
            // A frame already held goes out first: only one is held at a time.
            if let Some(held) = lane.reordered.replace(frame) {
                deliver(lane, rng, &held, true, false, out);
            }
            continue;
        }
        if chance(rng, lane.rates.delay_frame) {
            lane.stats.frames_delayed += 1;
            lane.delayed
                .push_back((Instant::now() + lane.rates.delay, frame));
            continue;
        }
        let copies = if aimed == Some(Aimed::Duplicate) || chance(rng, lane.rates.duplicate_frame) {
            lane.stats.frames_duplicated += 1;
            2
        } else {
            1
        };
        for _ in 0..copies {
            deliver(lane, rng, &frame, true, aimed == Some(Aimed::Corrupt), out);
        }
        if let Some(held) = lane.reordered.take() {
            deliver(lane, rng, &held, true, false, out);
        }
    }
}

/// Passes one byte on, settling a copy that waits for a delimiter.
fn emit(lane: &mut Lane, byte: u8, out: &mut Vec<u8>) {
    if lane.awaiting_delimiter {
        lane.awaiting_delimiter = false;
        lane.stats.delivered += 1;
        if byte == 0 {
            lane.stats.clean += 1;
        } else {
            lane.stats.run_into += 1;
        }
    }
    out.push(byte);
    lane.at_boundary = byte == 0;
}

/// Delivers one copy of `frame` (delimiter last) with faults; `corrupt` flips one
/// bit of one body byte besides.
fn deliver(
    lane: &mut Lane,
    rng: &mut Xoshiro256PlusPlus,
    frame: &[u8],
    non_empty: bool,
    corrupt: bool,
    out: &mut Vec<u8>,
) {
    let body = frame.get(..frame.len().saturating_sub(1)).unwrap_or(&[]);
    let mut damaged = false;
    let flipped: Option<(usize, u8)> = if corrupt && !body.is_empty() {
        let at = (rng.next_u64() % body.len() as u64) as usize;
        Some((at, 1u8 << (rng.next_u64() % 8)))
    } else {
        None
    };
    let flipped_body;
    let body = match flipped {
        Some((at, bit)) => {
            let mut b = body.to_vec();
            if let Some(byte) = b.get_mut(at) {
                *byte ^= bit;
            }
            lane.stats.bits_flipped += 1;
            damaged = true;
            flipped_body = b;
            flipped_body.as_slice()
        }
        None => body,
    };
    let body = if non_empty && body.len() > 1 && chance(rng, lane.rates.truncate_frame) {
        lane.stats.frames_truncated += 1;
        damaged = true;
        let keep = 1 + (rng.next_u64() % (body.len() as u64 - 1)) as usize;
        &body[..keep]
    } else {
        body
    };
    let clean_start = lane.at_boundary;
    for &byte in body {
        if chance(rng, lane.rates.drop_byte) {
            lane.stats.bytes_dropped += 1;
            damaged = true;
        } else if chance(rng, lane.rates.flip_bit) {
            lane.stats.bits_flipped += 1;
            damaged = true;
            emit(lane, byte ^ (1 << (rng.next_u64() % 8)), out);
        } else {
            emit(lane, byte, out);
        }
    }
    // The delimiter: a lost one is harmless if the next byte delivered is one too
    // (a sender's leading delimiter), so such a copy is settled by that next byte.
    let delimiter = if chance(rng, lane.rates.drop_byte) {
        lane.stats.bytes_dropped += 1;
        None
    } else if chance(rng, lane.rates.flip_bit) {
        lane.stats.bits_flipped += 1;
        damaged = true;
        Some(1u8 << (rng.next_u64() % 8))
    } else {
        Some(0)
    };
    if let Some(byte) = delimiter {
        emit(lane, byte, out);
    }
    if !non_empty {
        return;
    }
    if damaged {
        lane.stats.delivered += 1;
        lane.stats.damaged += 1;
    } else if !clean_start {
        lane.stats.delivered += 1;
        lane.stats.run_into += 1;
    } else if delimiter.is_none() {
        lane.awaiting_delimiter = true;
    } else {
        lane.stats.delivered += 1;
        lane.stats.clean += 1;
    }
}

/// A transport that injects faults into what passes through it (see the
/// [module docs](self)).
///
/// ```
/// use std::io::{Read, Write};
/// use ssrl_link::fault::{FaultRates, Faulty};
///
/// // Bits flipped in every byte written, nothing done to what is read.
/// let rates = FaultRates { flip_bit: 1.0, ..FaultRates::NONE };
/// let mut faulty = Faulty::new(Vec::<u8>::new(), 42, rates, FaultRates::NONE);
/// faulty.write_all(&[1, 2, 3, 0]).unwrap();
/// assert_eq!(faulty.to_peer().bits_flipped, 4);
/// assert_eq!(faulty.to_peer().damaged, 1);
/// assert_ne!(faulty.get_ref()[..3], [1, 2, 3]);
/// ```
pub struct Faulty<T> {
    inner: T,
    rng: Xoshiro256PlusPlus,
    tx: Lane,
    rx: Lane,
    rx_ready: VecDeque<u8>,
    scratch: Vec<u8>,
}

impl<T> Faulty<T> {
    /// Wraps `inner`; `to_peer` faults what is written, `from_peer` what is read; the
    /// same `seed` gives the same faults for the same traffic.
    pub fn new(inner: T, seed: u64, to_peer: FaultRates, from_peer: FaultRates) -> Self {
        Faulty {
            inner,
            rng: Xoshiro256PlusPlus::seed_from_u64(seed),
            tx: Lane::new(to_peer),
            rx: Lane::new(from_peer),
            rx_ready: VecDeque::new(),
            scratch: Vec::new(),
        }
    }

    /// Changes the fault rates from here on (the counters go on): e.g. a clean line
    /// for a final exchange whose counters must be read exactly.
    pub fn set_rates(&mut self, to_peer: FaultRates, from_peer: FaultRates) {
        self.tx.rates = to_peer;
        self.rx.rates = from_peer;
    }

    /// Aims `fault` at frame `index` (counting from 0 the non-empty frames that come
    /// in `way`, from the relay's start), on top of the rates. Aiming at a frame
    /// already passed does nothing.
    ///
    /// ```
    /// use std::io::Write;
    /// use ssrl_link::fault::{Aimed, FaultRates, Faulty, Way};
    ///
    /// let mut relay = Faulty::new(Vec::<u8>::new(), 0, FaultRates::NONE, FaultRates::NONE);
    /// relay.aim(Way::ToPeer, 1, Aimed::Drop);
    /// relay.write_all(&[1, 0, 2, 0, 3, 0]).unwrap();
    /// assert_eq!(relay.get_ref(), &[1, 0, 3, 0]);
    /// assert_eq!(relay.to_peer().frames_dropped, 1);
    /// ```
    pub fn aim(&mut self, way: Way, index: u64, fault: Aimed) {
        let lane = match way {
            Way::ToPeer => &mut self.tx,
            Way::FromPeer => &mut self.rx,
        };
        lane.aimed.insert(index, fault);
    }

    /// Non-empty frames that have come in `way` so far (the index the next one
    /// gets in [`aim`](Self::aim)).
    pub fn frames(&self, way: Way) -> u64 {
        match way {
            Way::ToPeer => self.tx.stats.frames,
            Way::FromPeer => self.rx.stats.frames,
        }
    }

    /// What was done to written frames.
    pub fn to_peer(&self) -> &FaultStats {
        &self.tx.stats
    }

    /// What was done to read frames.
    pub fn from_peer(&self) -> &FaultStats {
        &self.rx.stats
    }

    /// The wrapped transport.
    pub fn get_ref(&self) -> &T {
        &self.inner
    }

    /// The wrapped transport, mutably.
    pub fn get_mut(&mut self) -> &mut T {
        &mut self.inner
    }
}

impl<T: Write> Faulty<T> {
    /// Writes the delayed requests whose time has come.
    fn release_tx(&mut self) -> io::Result<()> {
        if self.tx.delayed.is_empty() {
            return Ok(());
        }
        self.scratch.clear();
        self.tx
            .release(&mut self.rng, Instant::now(), &mut self.scratch);
        self.inner.write_all(&self.scratch)
    }
}

impl<T: Write> Write for Faulty<T> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.release_tx()?;
        self.scratch.clear();
        process(&mut self.tx, &mut self.rng, buf, &mut self.scratch);
        self.inner.write_all(&self.scratch)?;
        Ok(buf.len())
    }

    fn flush(&mut self) -> io::Result<()> {
        self.inner.flush()
    }
}

impl<T: Read + Write> Read for Faulty<T> {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        if buf.is_empty() {
            return Ok(0);
        }
        self.release_tx()?;
        let mut chunk = [0u8; 256];
        while self.rx_ready.is_empty() {
            self.scratch.clear();
            self.rx
                .release(&mut self.rng, Instant::now(), &mut self.scratch);
            self.rx_ready.extend(&self.scratch);
            if !self.rx_ready.is_empty() {
                break;
            }
            let n = match self.inner.read(&mut chunk) {
                Ok(n) => n,
                // Nothing yet: a delayed reply may be due by now.
                Err(e) if !self.rx.delayed.is_empty() => {
                    self.scratch.clear();
                    self.rx
                        .release(&mut self.rng, Instant::now(), &mut self.scratch);
                    self.rx_ready.extend(&self.scratch);
                    if self.rx_ready.is_empty() {
                        return Err(e);
                    }
                    break;
                }
                Err(e) => return Err(e),
            };
            if n == 0 {
                return Ok(0);
            }
            self.scratch.clear();
            process(&mut self.rx, &mut self.rng, &chunk[..n], &mut self.scratch);
            self.rx_ready.extend(&self.scratch);
        }
        let n = buf.len().min(self.rx_ready.len());
        for (slot, byte) in buf.iter_mut().zip(self.rx_ready.drain(..n)) {
            *slot = byte;
        }
        Ok(n)
    }
}
