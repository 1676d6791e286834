//! Gaussian and uniform `f32` samplers over any [`rand_core::Rng`].
//!
//! The normal sampler is Marsaglia & Tsang's ziggurat (2000) with 128 layers, in
//! `f32`. On a Cortex-M4F the fast path — taken by ~98.8 % of draws — is one 32-bit
//! draw, an integer compare and one `f32` multiply: no `sinf`/`cosf` (which libm
//! computes in software `f64`, ~1,200 instructions each) and no `sqrtf`. The rare
//! wedge and tail paths are out of line and call libm's `expf`/`logf`.
//!
//! The 32 random bits are split so that no bit is used twice: bits 0–6 pick the
//! layer, bits 8–31 are a signed 24-bit integer whose sign is the sample's sign and
//! whose 23-bit magnitude is its position in the layer (exact in `f32`); bit 7 is
//! unused. This avoids the index/magnitude correlation of the original `RNOR`.
//!
//! Every operation is plain IEEE-754 `f32` arithmetic (Rust never contracts into
//! FMA) or pure-Rust libm, so the same seed gives bit-identical numbers on every
//! target.
//!
//! ```
//! use ssrl_nostd::rand_core::SeedableRng;
//! use ssrl_nostd::{gaussian, DefaultRng};
//!
//! let mut rng = DefaultRng::seed_from_u64(7);
//! let w = gaussian::normal(&mut rng, 0.5, 0.9);
//! assert!(w.is_finite());
//! let mut again = DefaultRng::seed_from_u64(7);
//! assert_eq!(w.to_bits(), gaussian::normal(&mut again, 0.5, 0.9).to_bits());
//! ```

use rand_core::Rng;

use crate::ziggurat_tables::{DENSITY, THRESHOLD, WIDTH};

/// Start of the ziggurat's tail: the x at which the base layer ends.
pub const TAIL_START: f32 = crate::ziggurat_tables::TAIL_START;

const LAYER_MASK: u32 = 0x7f;
/// Per layer, the fast path's acceptance bound as a bias b and the width: |v| < T ⟺
/// (v + b) as u32 ≤ 2b with b = T − 1 (one add and one compare instead of an absolute
/// value and a compare); T = 0 (layer 1, always rejected) gets b = 2³¹, for which
/// 2b wraps to 0 and no |v| < 2²³ passes. Side by side, so one base address serves both.
const LAYERS: [(u32, f32); 128] = {
    let mut layers = [(0, 0.0); 128];
    let mut i = 0;
    while i < 128 {
        let threshold = THRESHOLD[i];
        assert!(threshold <= 1 << 23);
        let bias = if threshold == 0 {
            1 << 31
        } else {
            threshold - 1
        };
        layers[i] = (bias, WIDTH[i]);
        i += 1;
    }
    layers
};

/// The fast path's test |`value`| < T, as `(value + bias) as u32 <= 2·bias` (see
/// [`LAYERS`]); `value` is a signed 24-bit integer.
#[inline(always)]
fn accepted(value: i32, bias: u32) -> bool {
    (value as u32).wrapping_add(bias) <= bias << 1
}
/// 2⁻²⁴: scales a 24-bit integer into [0, 1).
const INV_2_24: f32 = 1.0 / 16_777_216.0;

/// A draw from N(0, 1).
#[inline]
pub fn standard_normal<R: Rng + ?Sized>(rng: &mut R) -> f32 {
    standard_normal_from_bits(rng.next_u32(), rng)
}

/// A draw from N(0, 1) that starts from 32 random bits already drawn, and draws more
/// from `rng` only when the fast path rejects them (~1.2 % of calls).
///
/// Drawing a batch of bits first and converting them afterwards keeps the generator's
/// state in registers through the batch: the network's forward pass
/// does this for the weights of each active input.
#[inline(always)]
pub fn standard_normal_from_bits<R: Rng + ?Sized>(bits: u32, rng: &mut R) -> f32 {
    let (bias, width) = LAYERS[(bits & LAYER_MASK) as usize];
    let value = (bits as i32) >> 8;
    if accepted(value, bias) {
        return value as f32 * width;
    }
    slow_path(bits, rng)
}

/// The wedge and tail tests for `bits`, then fresh draws until one is accepted.
#[cold]
#[inline(never)]
fn slow_path<R: Rng + ?Sized>(mut bits: u32, rng: &mut R) -> f32 {
    loop {
        let layer = (bits & LAYER_MASK) as usize;
        let (bias, width) = LAYERS[layer];
        let value = (bits as i32) >> 8;
        let x = value as f32 * width;
        if accepted(value, bias) {
            return x;
        }
        if layer == 0 {
            let beyond = tail(rng);
            return if value < 0 { -beyond } else { beyond };
        }
        // Wedge: accept when a uniform point under the layer lies under the density.
        let y = DENSITY[layer] + uniform(rng) * (DENSITY[layer - 1] - DENSITY[layer]);
        if y < libm::expf(-0.5 * x * x) {
            return x;
        }
        bits = rng.next_u32();
    }
}

/// A draw from N(`mean`, `sd`²), as `mean + sd · z`.
#[inline]
pub fn normal<R: Rng + ?Sized>(rng: &mut R, mean: f32, sd: f32) -> f32 {
    mean + sd * standard_normal(rng)
}

/// A draw from U[0, 1), with 24 bits of resolution (every value exact in `f32`).
#[inline]
pub fn uniform<R: Rng + ?Sized>(rng: &mut R) -> f32 {
    (rng.next_u32() >> 8) as f32 * INV_2_24
}

/// A draw from U[`low`, `high`).
#[inline]
pub fn uniform_in<R: Rng + ?Sized>(rng: &mut R, low: f32, high: f32) -> f32 {
    low + (high - low) * uniform(rng)
}

/// A draw from U(0, 1]: never 0, so its logarithm is finite.
#[inline]
fn uniform_open_low<R: Rng + ?Sized>(rng: &mut R) -> f32 {
    ((rng.next_u32() >> 8) + 1) as f32 * INV_2_24
}

/// Marsaglia's tail method: a draw from N(0, 1) conditioned on x > `TAIL_START`.
#[cold]
fn tail<R: Rng + ?Sized>(rng: &mut R) -> f32 {
    loop {
        let x = -libm::logf(uniform_open_low(rng)) / TAIL_START;
        let y = -libm::logf(uniform_open_low(rng));
        if y + y > x * x {
            return TAIL_START + x;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_biased_test_is_the_absolute_value_test() {
        // At and around every layer's bounds, and at the ends of the 24-bit range.
        for (layer, &threshold) in THRESHOLD.iter().enumerate() {
            let t = threshold as i32;
            let bias = LAYERS[layer].0;
            for v in [
                -t - 1,
                -t,
                -t + 1,
                -1,
                0,
                1,
                t - 1,
                t,
                t + 1,
                (1 << 23) - 1,
                -(1 << 23),
            ] {
                if !(-(1 << 23)..(1 << 23)).contains(&v) {
                    continue;
                }
                assert_eq!(
                    accepted(v, bias),
                    v.unsigned_abs() < threshold,
                    "layer {layer} v {v}"
                );
            }
            assert_eq!(LAYERS[layer].1.to_bits(), WIDTH[layer].to_bits());
        }
        // Every 24-bit value against two layers (the always-rejecting one included).
        for v in -(1i32 << 23)..(1 << 23) {
            for layer in [1, 77] {
                let ok = v.unsigned_abs() < THRESHOLD[layer];
                assert_eq!(accepted(v, LAYERS[layer].0), ok, "layer {layer} v {v}");
            }
        }
    }
}
