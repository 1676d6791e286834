//! Gaussian and uniform `f32` samplers over any [`rand_core::Rng`].
//!
//! The normal sampler is Marsaglia & Tsang's ziggurat (2000) with 128 layers, in
//! `f32`. On a Cortex-M4F the fast path — taken by ~98.8 % of draws — is one 32-bit
//! draw, an integer compare and one `f32` multiply: no `sinf`/`cosf` (which libm
//! computes in software `f64`, ~1,200 instructions each) and no `sqrtf`. The rare
//! wedge and tail paths call libm's `expf`/`logf`.
//!
//! The 32 random bits are split so that no bit is used twice: bits 0–6 pick the
//! layer, bit 7 the sign, bits 8–31 the 24-bit magnitude (converted to `f32`
//! exactly). This avoids the index/magnitude correlation of the original `RNOR`.
//!
//! Every operation is plain IEEE-754 `f32` arithmetic (Rust never contracts into
//! FMA) or pure-Rust libm, so the same seed gives bit-identical numbers on every
//! target.
//!
//! ```
//! use rand_core::SeedableRng;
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
const SIGN_BIT: u32 = 0x80;
/// 2⁻²⁴: scales a 24-bit integer into [0, 1).
const INV_2_24: f32 = 1.0 / 16_777_216.0;

/// A draw from N(0, 1).
#[inline]
pub fn standard_normal<R: Rng + ?Sized>(rng: &mut R) -> f32 {
    loop {
        let bits = rng.next_u32();
        let layer = (bits & LAYER_MASK) as usize;
        let magnitude = bits >> 8;
        let x = magnitude as f32 * WIDTH[layer];
        let signed = |v: f32| if bits & SIGN_BIT != 0 { -v } else { v };
        if magnitude < THRESHOLD[layer] {
            return signed(x);
        }
        if layer == 0 {
            return signed(tail(rng));
        }
        // Wedge: accept when a uniform point under the layer lies under the density.
        let y = DENSITY[layer] + uniform(rng) * (DENSITY[layer - 1] - DENSITY[layer]);
        if y < libm::expf(-0.5 * x * x) {
            return signed(x);
        }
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
