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
        let sum = ExactSum::of_checked(self.rewards.iter().copied(), check_reward);
        self.rewards.len() <= self.len && sum == Ok(self.sum)
    }

    /// Empty with length `len` (1..=`W`), then `rewards` (oldest first, at most `len`:
    /// all checked by the caller) written in, their exact sum `sum` given by the caller
    /// (a restore computes it while checking them): the window a snapshot describes, in
    /// one pass with no per-reward summing.
    #[cfg_attr(
        not(feature = "serde"),
        allow(dead_code, reason = "only snapshot restore (feature serde) refills")
    )]
    pub(crate) fn refill(&mut self, len: usize, rewards: impl Iterator<Item = f32>, sum: ExactSum) {
        self.set_len(len);
        for r in rewards {
            // At most `len` ≤ `W` by the caller's check; past `W` the deque refuses
            // (nothing panics).
            let _ = self.rewards.push_back(r);
        }
        self.sum = sum;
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

/// Lanes of a bulk exact sum ([`ExactSum::of_checked`]) per sign, one per byte
/// position a value below 2²⁰ can start at: its significand's lowest bit is at most
/// 2¹⁴⁵ · 2⁻¹⁴⁹ (an exponent of 19), so at byte 145 / 8 = 18.
const LANES: usize = 19;

impl ExactSum {
    /// The exact sum of `values`, each first passed to `check` (its first refusal is
    /// returned), for the bulk sums of a restore or a consistency check: 800 rewards in
    /// a restore, where the per-value carry chain of [`add`](Self::add) cost 46
    /// instructions a value. Here a value is one 64-bit addition: its significand
    /// (< 2²⁴), shifted by its bit position within a byte (< 2³¹), goes into the lane
    /// of that byte and its sign. A lane takes at most 2²⁴ values (the largest window)
    /// below 2³¹, so it stays below 2⁵⁵ and never needs a carry until the end, where
    /// the lanes are folded into the words once. Exact for |value| < 2²⁰, like `add`:
    /// `check` must refuse larger ones (their lanes do not exist: they are dropped,
    /// giving a wrong sum; nothing panics).
    #[inline(always)]
    pub(crate) fn of_checked<E>(
        values: impl Iterator<Item = f32>,
        mut check: impl FnMut(f32) -> Result<(), E>,
    ) -> Result<ExactSum, E> {
        let mut lanes = [[0u64; LANES]; 2];
        for value in values {
            check(value)?;
            let bits = value.to_bits();
            let exponent = (bits >> 23) & 0xff;
            let fraction = bits & 0x007f_ffff;
            // value = ±significand · 2^shift · 2⁻¹⁴⁹, as in `add`; without a branch:
            // the implicit leading bit is 1 unless the value is subnormal (exponent 0).
            let implicit = (exponent + 0xff) >> 8;
            let (significand, shift) = (fraction | (implicit << 23), exponent - implicit);
            let sign = (bits >> 31) as usize;
            if let Some(lane) = lanes[sign].get_mut((shift / 8) as usize) {
                *lane += u64::from(significand << (shift % 8));
            }
        }
        Ok(ExactSum::of_lanes(&lanes))
    }

    /// The sum Σₖ (positive[k] − negative[k]) · 2⁸ᵏ, in words: word j takes the four
    /// lanes of its bytes (each below 2⁵⁵, so their sum below 2⁸⁰: an `i128`) and the
    /// carry of the words below.
    #[inline(never)]
    fn of_lanes([positive, negative]: &[[u64; LANES]; 2]) -> ExactSum {
        let mut sum = ExactSum::ZERO;
        let mut carry = 0i128;
        for (j, word) in sum.words.iter_mut().enumerate() {
            let mut total = carry;
            for byte in 0..4 {
                let k = 4 * j + byte;
                if let (Some(up), Some(down)) = (positive.get(k), negative.get(k)) {
                    total += (i128::from(*up) - i128::from(*down)) << (8 * byte);
                }
            }
            *word = total as u32;
            carry = total >> 32; // arithmetic: a negative total borrows
        }
        sum
    }
}

/// 2^`e` for `e` in [−126, 127].
#[inline]
fn pow2(e: i32) -> f32 {
    f32::from_bits(((e + 127) as u32) << 23)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Any `f32` a window accepts: normal, subnormal, zero, of either sign.
    fn accepted() -> impl Strategy<Value = f32> {
        prop_oneof![
            (-1.0e6f32..=1.0e6f32),
            (-1.0f32..=1.0f32),
            any::<u32>().prop_map(|b| f32::from_bits(b & 0x807f_ffff)), // subnormals, ±0
            Just(crate::MAX_ABS_REWARD),
            Just(-crate::MAX_ABS_REWARD),
        ]
    }

    proptest! {
        /// The bulk sum is the incremental one, word for word, whatever the values'
        /// signs and magnitudes (carries and borrows through every word included).
        #[test]
        fn the_bulk_sum_is_the_incremental_exact_sum(values in proptest::collection::vec(accepted(), 0..400)) {
            let mut incremental = ExactSum::ZERO;
            for &v in &values {
                incremental.add(v, false);
            }
            let bulk = ExactSum::of_checked(values.iter().copied(), |_| Ok::<(), ()>(()));
            prop_assert_eq!(bulk, Ok(incremental));
        }
    }

    #[test]
    fn the_bulk_sum_cancels_to_zero_carries_across_words_and_refuses() {
        let tiny = f32::from_bits(1); // 2⁻¹⁴⁹: the lowest word
        let max = crate::MAX_ABS_REWARD;
        // 4000 values: 31 carry propagations, the highest and the lowest word.
        let up = [max, tiny].into_iter().cycle().take(2000);
        let down = [-max, -tiny].into_iter().cycle().take(2000);
        let ok = |_| Ok::<(), ()>(());
        assert_eq!(ExactSum::of_checked(up.chain(down), ok), Ok(ExactSum::ZERO));
        let mut reference = ExactSum::ZERO;
        reference.add(0.25, true);
        assert_eq!(ExactSum::of_checked([-0.25].into_iter(), ok), Ok(reference));
        assert_eq!(reference.to_f32(), -0.25);
        // The first refusal, whatever follows.
        let refuse = |v: f32| if v > 1.0 { Err(v) } else { Ok(()) };
        assert_eq!(
            ExactSum::of_checked([0.5, 2.0, 3.0].into_iter(), refuse),
            Err(2.0)
        );
    }
}
