//! The sliding window of recent rewards that gives the expected reward r̄ (paper §III-C).

use heapless::Deque;

use crate::controller::check_reward;
use crate::error::{ConfigField, Error};

/// A FIFO of the `len` most recent rewards (`len` ≤ `W`, the storage's capacity; the
/// paper: 20 % of the lifetime), every slot zero at the start of a lifetime; its mean
/// is always taken over all `len` slots, so early expectations stay near 0.
///
/// Slots not yet written are zeros kept implicit: an empty window costs no writes and
/// is built by a `const fn`, and its mean is the same number `len` written zeros
/// would give.
///
/// **r̄ in O(1), exactly.** Beside the rewards the window keeps their sum *exactly*, as
/// a 224-bit integer count of 2⁻¹⁴⁹ (the smallest `f32`): every `f32` within
/// ±[`MAX_ABS_REWARD`](crate::MAX_ABS_REWARD) (< 2²⁰) is an integer multiple of 2⁻¹⁴⁹
/// below 2¹⁶⁹, so a push adds the new reward and subtracts the one dropping out with no
/// rounding at all. The sum is therefore a function of the window's contents alone —
/// not of its history, not of its capacity `W` — and [`is_consistent`](Self::is_consistent)
/// recomputes it from the slots (a snapshot loaded from storage can be checked). The
/// mean rounds twice: the exact sum to the nearest `f32`, then the division by `len`,
/// so it is within 2⁻²³ (relative) of the exact mean Σ r / len (plus 2⁻¹⁴⁹ absolute
/// if it is subnormal); `tests/window.rs` checks that bound against an independent
/// exact sum over long random sequences. Integer work and one `f32` division: the same
/// bits on every target.
///
/// ```
/// use ssrl_nostd::RewardWindow;
///
/// let mut window = RewardWindow::<8>::with_len(4)?; // room for 8, a window of 4
/// assert_eq!(window.mean(), 0.0);
/// window.push(1.0)?;
/// assert_eq!(window.mean(), 0.25); // (1 + 0 + 0 + 0) / 4
/// for r in [2.0, 3.0, 4.0, 5.0] {
///     window.push(r)?;
/// }
/// assert!(window.oldest_first().eq([2.0, 3.0, 4.0, 5.0].iter()));
/// assert_eq!(window.sum(), 14.0);
/// assert!(window.push(f32::NAN).is_err()); // refused, nothing changed
/// assert!(window.is_consistent());
/// assert!(RewardWindow::<8>::with_len(9).is_err());
/// # Ok::<(), ssrl_nostd::Error>(())
/// ```
#[derive(Clone, Debug)]
pub struct RewardWindow<const W: usize> {
    /// The rewards pushed, oldest first; at most `len` of them.
    rewards: Deque<f32, W>,
    len: usize,
    /// Σ `rewards`, exactly.
    sum: ExactSum,
}

impl<const W: usize> RewardWindow<W> {
    /// A window of `W` zeros (`W` = 0, or more than 2²⁴ slots, does not compile).
    pub const fn new() -> Self {
        const {
            assert!(W > 0, "a reward window has at least one slot");
            // `len` converts to f32 exactly, and the exact sum has room to spare.
            assert!(W <= 1 << 24, "a reward window has at most 2^24 slots");
        };
        RewardWindow {
            rewards: Deque::new(),
            len: W,
            sum: ExactSum::ZERO,
        }
    }

    /// A window of `len` zeros, `len` in 1..=`W`.
    pub fn with_len(len: usize) -> Result<Self, Error> {
        if !(1..=W).contains(&len) {
            return Err(Error::InvalidConfig(ConfigField::WindowLength));
        }
        let mut window = Self::new();
        window.len = len;
        Ok(window)
    }

    /// Back to `len` zeros, in place (the length stays).
    pub fn reset(&mut self) {
        self.rewards.clear();
        self.sum = ExactSum::ZERO;
    }

    /// Empty, with a new length `len` (1..=W, checked by the caller).
    pub(crate) fn set_len(&mut self, len: usize) {
        self.reset();
        self.len = len.clamp(1, W);
    }

    /// The rewards written so far and still in the window, oldest first (without the
    /// implicit zeros): `min(trials, len)` of them.
    pub fn stored(&self) -> impl ExactSizeIterator<Item = f32> + '_ {
        self.rewards.iter().copied()
    }

    /// The mean over all `len` slots: the exact sum rounded to `f32`, divided by `len`
    /// (within 2⁻²³ relative of the exact mean). O(1).
    pub fn mean(&self) -> f32 {
        self.sum.to_f32() / self.len as f32
    }

    /// The mean [`mean`](Self::mean) would give once `reward` were pushed (the oldest
    /// slot dropping out), computed without pushing: the same exact sum and the same two
    /// roundings, O(1). For an expectation taken *after* the push; a reward
    /// [`push`](Self::push) would refuse is refused here too.
    ///
    /// ```
    /// use ssrl_nostd::RewardWindow;
    ///
    /// let mut window = RewardWindow::<4>::with_len(2)?;
    /// window.push(1.0)?;
    /// assert_eq!(window.mean_after(3.0)?, 2.0); // (1 + 3) / 2
    /// window.push(5.0)?;
    /// assert_eq!(window.mean_after(3.0)?, 4.0); // 1 drops out: (5 + 3) / 2
    /// assert!(window.mean_after(f32::INFINITY).is_err());
    /// # Ok::<(), ssrl_nostd::Error>(())
    /// ```
    pub fn mean_after(&self, reward: f32) -> Result<f32, Error> {
        check_reward(reward)?;
        let mut sum = self.sum;
        if self.rewards.len() >= self.len
            && let Some(&oldest) = self.rewards.front()
        {
            sum.add(oldest, true);
        }
        sum.add(reward, false);
        Ok(sum.to_f32() / self.len as f32)
    }

    /// The sum of the slots, computed exactly and rounded once to the nearest `f32`. O(1).
    pub fn sum(&self) -> f32 {
        self.sum.to_f32()
    }

    /// Pushes the newest reward; once the window is full, the oldest drops out.
    /// A reward that is not finite, or larger in magnitude than
    /// [`MAX_ABS_REWARD`](crate::MAX_ABS_REWARD), is refused and nothing changes.
    pub fn push(&mut self, reward: f32) -> Result<(), Error> {
        check_reward(reward)?;
        if self.rewards.len() >= self.len
            && let Some(oldest) = self.rewards.pop_front()
        {
            self.sum.add(oldest, true);
        }
        // Cannot fail: there is room for `len` ≤ `W` rewards and at most `len − 1` left.
        let _ = self.rewards.push_back(reward);
        self.sum.add(reward, false);
        Ok(())
    }

    /// Whether the running sum is the exact sum of the slots, recomputed from them (it
    /// always is; for checking a window restored from storage).
    pub fn is_consistent(&self) -> bool {
        let mut sum = ExactSum::ZERO;
        for &r in self.rewards.iter() {
            if check_reward(r).is_err() {
                return false;
            }
            sum.add(r, false);
        }
        self.rewards.len() <= self.len && sum == self.sum
    }

    /// The `len` slots from the oldest to the newest (zeros first until `len`
    /// rewards came).
    pub fn oldest_first(&self) -> impl Iterator<Item = &f32> {
        core::iter::repeat_n(&0.0, self.len - self.rewards.len()).chain(self.rewards.iter())
    }

    /// The number of slots, `len`.
    pub const fn len(&self) -> usize {
        self.len
    }

    /// Always `false`: a window has at least one slot.
    pub const fn is_empty(&self) -> bool {
        false
    }

    /// The most slots a window of this type can have, `W`.
    pub const fn capacity(&self) -> usize {
        W
    }
}

impl<const W: usize> Default for RewardWindow<W> {
    fn default() -> Self {
        Self::new()
    }
}

/// Words of [`ExactSum`]: 224 bits hold 2²⁴ rewards below 2²⁰ in units of 2⁻¹⁴⁹
/// (< 2¹⁹³), signed, with room to spare.
const WORDS: usize = 7;

/// An exact sum of `f32` values of magnitude below 2²⁰, as a two's-complement integer
/// count of 2⁻¹⁴⁹, little-endian 32-bit words (the M4F's native width).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct ExactSum {
    words: [u32; WORDS],
}

impl ExactSum {
    pub(crate) const ZERO: ExactSum = ExactSum { words: [0; WORDS] };

    /// Adds `value` (subtracts it when `negate`). Exact for |`value`| < 2²⁰; the caller
    /// checks that (larger values would lose their top bits, NaN and ∞ are garbage,
    /// nothing panics).
    #[inline]
    pub(crate) fn add(&mut self, value: f32, negate: bool) {
        let bits = value.to_bits();
        let exponent = (bits >> 23) & 0xff;
        let fraction = bits & 0x007f_ffff;
        // value = ±significand · 2^shift · 2⁻¹⁴⁹.
        let (significand, shift) = if exponent == 0 {
            (fraction, 0)
        } else {
            (fraction | 0x0080_0000, exponent - 1)
        };
        if significand == 0 {
            return;
        }
        let negative = (bits >> 31 == 1) != negate;
        let placed = u64::from(significand) << (shift % 32);
        let (low, high) = (placed as u32, (placed >> 32) as u32);
        let first = (shift / 32) as usize;
        let mut carry = false;
        for (k, word) in self.words.iter_mut().enumerate().skip(first) {
            let operand = match k - first {
                0 => low,
                1 => high,
                _ if !carry => break,
                _ => 0,
            };
            if negative {
                let (d, b1) = word.overflowing_sub(operand);
                let (d, b2) = d.overflowing_sub(u32::from(carry));
                *word = d;
                carry = b1 | b2;
            } else {
                let (s, c1) = word.overflowing_add(operand);
                let (s, c2) = s.overflowing_add(u32::from(carry));
                *word = s;
                carry = c1 | c2;
            }
        }
    }

    /// The sum rounded to the nearest `f32` (ties to even), exactly as IEEE 754 would
    /// round the exact value.
    pub(crate) fn to_f32(self) -> f32 {
        let negative = self.words[WORDS - 1] >> 31 == 1;
        let mut magnitude = self.words;
        if negative {
            // Two's-complement negation: invert, add one.
            let mut carry = true;
            for word in &mut magnitude {
                let (s, c) = (!*word).overflowing_add(u32::from(carry));
                *word = s;
                carry = c;
            }
        }
        let Some(top) = magnitude.iter().rposition(|&w| w != 0) else {
            return 0.0;
        };
        // The top 64 bits, left-aligned, and whether anything below them is set.
        let below = if top > 0 { magnitude[top - 1] } else { 0 };
        let pair = (u64::from(magnitude[top]) << 32) | u64::from(below);
        let lz = magnitude[top].leading_zeros();
        let aligned = pair << lz;
        let rest = magnitude
            .iter()
            .take(top.saturating_sub(1))
            .any(|&w| w != 0);
        // 32 bits with the sticky bit in bit 0: converting them to f32 rounds exactly
        // as the whole magnitude would round (24 bits kept, 8 guard bits + sticky).
        let leading = (aligned >> 32) as u32 | u32::from(aligned as u32 != 0 || rest);
        // magnitude ≈ leading · 2^(32·top − lz) units of 2⁻¹⁴⁹.
        let exponent = 32 * top as i32 - lz as i32 - 149; // in [−181, 43]
        // Two exact scalings (the first stays in the normal range, the second lands on
        // a representable value: the rounding happened above, once).
        let result = leading as f32 * pow2(exponent + 64) * pow2(-64);
        if negative { -result } else { result }
    }
}

/// 2^`e` for `e` in [−126, 127].
#[inline]
fn pow2(e: i32) -> f32 {
    f32::from_bits(((e + 127) as u32) << 23)
}
