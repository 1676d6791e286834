//! One lifetime's arena layout (paper §III-A): which colour stands where, what each
//! colour is worth, and the swap of the high and low values at the halfway trial.

use rand_core::Rng;
use ssrl_nostd::vision::LightColour;

use crate::geometry::LIGHT_POSITIONS;

/// The raw reward values r_v: high, medium, low.
pub const RAW_VALUES: [f32; 3] = [0.9, 0.5, 0.1];
/// The high raw value.
pub const HIGH: f32 = RAW_VALUES[0];
/// The low raw value.
pub const LOW: f32 = RAW_VALUES[2];

/// The six orders of three things, in lexicographic order.
pub const PERMUTATIONS: [[usize; 3]; 6] = [
    [0, 1, 2],
    [0, 2, 1],
    [1, 0, 2],
    [1, 2, 0],
    [2, 0, 1],
    [2, 1, 0],
];

/// Draws one of the six permutations uniformly (multiply-shift on a 64-bit draw: the
/// bias, below 2⁻⁶¹, is far under anything a 30-lifetime experiment could see).
fn random_permutation<R: Rng + ?Sized>(rng: &mut R) -> [usize; 3] {
    let index = ((rng.next_u64() as u128 * PERMUTATIONS.len() as u128) >> 64) as usize;
    PERMUTATIONS[index]
}

/// A lifetime's lights.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightLayout {
    /// The colour of the light at each position, west to east.
    pub colours: [LightColour; LIGHT_POSITIONS],
    /// The raw value of each colour (indexed by `LightColour as usize`) before the swap.
    pub first_half_values: [f32; 3],
    /// The first trial (0-based) at which the high and low values are swapped.
    pub swap_trial: u32,
}

impl LightLayout {
    /// A layout drawn at random: colours to positions, then values to colours, each
    /// one of six orders, uniformly. The swap comes at trial `trials / 2` (0-based),
    /// i.e. trial 2000 of 4000 is the first with swapped values.
    pub fn random<R: Rng + ?Sized>(rng: &mut R, trials: u32) -> LightLayout {
        let positions = random_permutation(rng);
        let values = random_permutation(rng);
        LightLayout {
            colours: positions.map(|c| LightColour::ALL[c]),
            first_half_values: values.map(|v| RAW_VALUES[v]),
            swap_trial: trials / 2,
        }
    }

    /// The raw value of `colour` on trial `trial` (0-based).
    pub fn value(&self, colour: LightColour, trial: u32) -> f32 {
        let value = self.first_half_values[colour as usize];
        if trial < self.swap_trial {
            value
        } else if value == HIGH {
            LOW
        } else if value == LOW {
            HIGH
        } else {
            value
        }
    }

    /// The raw value of the light at `position` on trial `trial`.
    pub fn value_at_position(&self, position: usize, trial: u32) -> f32 {
        self.value(self.colours[position], trial)
    }
}

/// The lower-case name of a colour, as written to the outputs.
pub fn colour_name(colour: LightColour) -> &'static str {
    match colour {
        LightColour::Red => "red",
        LightColour::Green => "green",
        LightColour::Blue => "blue",
    }
}
