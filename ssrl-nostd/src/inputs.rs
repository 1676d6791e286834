//! The network's inputs x(t): binary, as the paper's camera bits, or real-valued in
//! [−1, 1], as a proximity or range sensor gives them.
//!
//! Eq. 2's activation Σ_i x_i w_ij and the eligibilities of Eq. 4 and 7 both multiply
//! by x_i, so an input at exactly 0 enters neither: its weight is not drawn (see
//! [`network`](crate::network)). [`Inputs`] is what a controller's step takes; two
//! kinds implement it:
//!
//! - `[bool; I]`: binary. x_i is 1 or 0, the multiplications by x_i are by the
//!   constant 1 and vanish when the step is compiled, so the step costs what it cost
//!   before real-valued inputs existed.
//! - [`InputBits<I>`]: the same binary inputs as a bit set (I ≤ 32), the fast path:
//!   one word, which a step walks as it is, and an encoder returns in a register.
//!   The paper's camera task encodes into it.
//! - [`RealInputs<I>`]: every x_i finite and within [−1, 1], checked once when it is
//!   built. A reading that is NaN, infinite or out of range never becomes an input:
//!   [`RealInputs::new`] refuses it with [`Error::InputOutOfRange`], so no controller
//!   sees it and no learner's state can be touched by it.
//!
//! Binary inputs and real inputs of 0 and 1 give the same bits: x·e with x = 1 is e.
//!
//! ```
//! use ssrl_nostd::{Error, Inputs, RealInputs};
//!
//! let x = RealInputs::new([0.25, 0.0, -1.0])?;
//! assert_eq!(x.active().collect::<Vec<_>>(), [(0, 0.25), (2, -1.0)]); // 0 is off
//! assert_eq!([true, false, true].active().collect::<Vec<_>>(), [(0, 1.0), (2, 1.0)]);
//! let bits = ssrl_nostd::InputBits::<3>::from_bools(&[true, false, true]);
//! assert_eq!(bits.active().collect::<Vec<_>>(), [(0, 1.0), (2, 1.0)]);
//! assert_eq!(RealInputs::new([0.5, f32::NAN, 0.0]), Err(Error::InputOutOfRange { index: 1 }));
//! assert_eq!(RealInputs::new([1.5, 0.0, 0.0]), Err(Error::InputOutOfRange { index: 0 }));
//! # Ok::<(), ssrl_nostd::Error>(())
//! ```

use crate::Error;
use crate::network::ActiveInputs;

/// What a controller's step takes: the `I` inputs x_i of one step, by their active
/// (non-zero) entries. Implemented by `[bool; I]`, [`InputBits<I>`] and
/// [`RealInputs<I>`] only (sealed):
/// every value it yields is finite and within [−1, 1] by construction.
pub trait Inputs<const I: usize>: sealed::Sealed {
    /// The iterator of [`active`](Self::active).
    type Active<'a>: Iterator<Item = (usize, f32)>
    where
        Self: 'a;

    /// The non-zero inputs as `(i, x_i)`, in increasing `i`.
    fn active(&self) -> Self::Active<'_>;

    /// Whether input `i` is non-zero (`false` outside the network).
    fn is_active(&self, i: usize) -> bool;

    /// Every x_i (binary inputs: 0 or 1).
    fn values(&self) -> [f32; I];
}

mod sealed {
    pub trait Sealed {}
    impl<const I: usize> Sealed for [bool; I] {}
    impl<const I: usize> Sealed for super::InputBits<I> {}
    impl<const I: usize> Sealed for super::RealInputs<I> {}
}

impl<const I: usize> Inputs<I> for [bool; I] {
    type Active<'a> = ActiveInputs<'a, I>;

    #[inline(always)]
    fn active(&self) -> ActiveInputs<'_, I> {
        ActiveInputs::new(self)
    }

    #[inline(always)]
    fn is_active(&self, i: usize) -> bool {
        self.get(i).copied().unwrap_or(false)
    }

    fn values(&self) -> [f32; I] {
        self.map(f32::from)
    }
}

/// Binary inputs as a bit set: bit i set when input i is active (x_i = 1). At most 32
/// inputs, checked when the program is compiled; a bit at or past `I` is refused
/// ([`from_bits`](Self::from_bits)), so every set bit names an input.
///
/// ```
/// use ssrl_nostd::{Error, InputBits, Inputs};
///
/// let x = InputBits::<19>::from_bits(1 << 3 | 1 << 18)?;
/// assert!(x.contains(3) && !x.contains(4) && !x.contains(99));
/// assert_eq!(x.active().collect::<Vec<_>>(), [(3, 1.0), (18, 1.0)]);
/// assert_eq!(InputBits::from_bools(&x.to_bools()), x);
/// assert_eq!(InputBits::<19>::from_bits(1 << 19), Err(Error::InputOutOfRange { index: 19 }));
/// # Ok::<(), ssrl_nostd::Error>(())
/// ```
///
/// 33 inputs do not fit, and the build says so:
///
/// ```compile_fail,E0080
/// let _ = ssrl_nostd::InputBits::<33>::from_bits(0);
/// ```
// No `Default`: every constructor checks that I fits (a derived one would not).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct InputBits<const I: usize> {
    bits: u32,
}

impl<const I: usize> InputBits<I> {
    /// Evaluated wherever `InputBits<I>` is built: more than 32 inputs fail the build.
    const FITS: () = assert!(I <= 32, "InputBits holds at most 32 inputs");
    /// Bits 0 … I − 1.
    const ALL: u32 = if I >= 32 { u32::MAX } else { (1 << I) - 1 };

    /// The inputs whose bits are set in `bits`; a bit at index `I` or beyond is
    /// refused with [`Error::InputOutOfRange`] naming the lowest such index.
    pub const fn from_bits(bits: u32) -> Result<Self, Error> {
        let () = Self::FITS;
        let beyond = bits & !Self::ALL;
        if beyond != 0 {
            return Err(Error::InputOutOfRange {
                index: beyond.trailing_zeros() as usize,
            });
        }
        Ok(InputBits { bits })
    }

    /// The bits of an encoder that sets none past `I` (masked all the same, so that
    /// the type's promise holds whatever the caller passed).
    #[inline(always)]
    pub(crate) const fn from_bits_masked(bits: u32) -> Self {
        let () = Self::FITS;
        InputBits {
            bits: bits & Self::ALL,
        }
    }

    /// The active entries of `inputs`.
    pub fn from_bools(inputs: &[bool; I]) -> Self {
        let () = Self::FITS;
        InputBits {
            bits: crate::network::mask_of(inputs, 0),
        }
    }

    /// Bit i set when input i is active.
    pub const fn bits(self) -> u32 {
        self.bits
    }

    /// Whether input `i` is active (false past the last input).
    #[inline(always)]
    pub const fn contains(self, i: usize) -> bool {
        i < I && self.bits & (1 << i) != 0
    }

    /// The inputs as bools.
    pub fn to_bools(self) -> [bool; I] {
        core::array::from_fn(|i| self.contains(i))
    }
}

/// The active inputs of an [`InputBits`], lowest first.
#[derive(Clone, Debug)]
pub struct ActiveBits<const I: usize> {
    remaining: u32,
}

/// Yields `(i, 1.0)`: x_i = 1 for every active binary input.
impl<const I: usize> Iterator for ActiveBits<I> {
    type Item = (usize, f32);

    #[inline(always)]
    fn next(&mut self) -> Option<(usize, f32)> {
        if self.remaining == 0 {
            return None;
        }
        let i = self.remaining.trailing_zeros() as usize;
        self.remaining &= self.remaining - 1;
        // Always: no bit at or past I is set (see `active`), and the bound lets the
        // caller index without checks.
        (i < I).then_some((i, 1.0))
    }
}

impl<const I: usize> Inputs<I> for InputBits<I> {
    type Active<'a> = ActiveBits<I>;

    #[inline(always)]
    fn active(&self) -> ActiveBits<I> {
        // Masked though no bit past I is ever set: told so, the compiler drops the
        // bound test of every input's turn (one `and` a step instead).
        ActiveBits {
            remaining: self.bits & Self::ALL,
        }
    }

    #[inline(always)]
    fn is_active(&self, i: usize) -> bool {
        self.contains(i)
    }

    // Inline: a step's observer `()` never reads the values, and a call left in place
    // would still build them, every step.
    #[inline]
    fn values(&self) -> [f32; I] {
        core::array::from_fn(|i| f32::from(self.contains(i)))
    }
}

/// `I` real-valued inputs, each finite and within [−1, 1]: a value of this type is a
/// valid network input by construction ([`new`](Self::new) checks).
///
/// Normalise a sensor's reading into [−1, 1] (or [0, 1]) before building it; keep a
/// bias input at 1.0, as the binary tasks do.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct RealInputs<const I: usize> {
    x: [f32; I],
}

impl<const I: usize> RealInputs<I> {
    /// The inputs `x`, refused with [`Error::InputOutOfRange`] naming the first value
    /// that is NaN, infinite or beyond ±1.
    pub fn new(x: [f32; I]) -> Result<Self, Error> {
        match x.iter().position(|v| !(-1.0..=1.0).contains(v)) {
            Some(index) => Err(Error::InputOutOfRange { index }),
            None => Ok(RealInputs { x }),
        }
    }

    /// The values.
    pub const fn get(&self) -> &[f32; I] {
        &self.x
    }
}

/// The non-zero entries of a [`RealInputs`], in increasing index.
#[derive(Clone, Debug)]
pub struct ActiveReal<'a, const I: usize> {
    x: &'a [f32; I],
    next: usize,
}

impl<const I: usize> Iterator for ActiveReal<'_, I> {
    type Item = (usize, f32);

    #[inline(always)]
    fn next(&mut self) -> Option<(usize, f32)> {
        while let Some(&x) = self.x.get(self.next) {
            let i = self.next;
            self.next += 1;
            if x != 0.0 {
                return Some((i, x));
            }
        }
        None
    }
}

impl<const I: usize> Inputs<I> for RealInputs<I> {
    type Active<'a> = ActiveReal<'a, I>;

    #[inline(always)]
    fn active(&self) -> ActiveReal<'_, I> {
        ActiveReal {
            x: &self.x,
            next: 0,
        }
    }

    #[inline(always)]
    fn is_active(&self, i: usize) -> bool {
        self.x.get(i).is_some_and(|&x| x != 0.0)
    }

    fn values(&self) -> [f32; I] {
        self.x
    }
}
