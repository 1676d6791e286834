//! One lifetime's lights (paper §III-A): which colour stands where, what each colour
//! is worth, and the swap of the high and low values during the lifetime.

use rand_core::Rng;
use serde::Serialize;
use ssrl_nostd::paper::vision::{COLOURS, LightColour};

use crate::error::ArenaError;
use crate::geometry::{MAX_LIGHTS, PerLight};

/// The paper's raw reward values r_v: high, medium, low.
pub const PAPER_VALUES: [f32; 3] = [0.9, 0.5, 0.1];

/// When the highest and the lowest raw values swap.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Swap {
    /// At trial `trials / 2` (0-based): trial 2000 of 4000 is the first with swapped
    /// values (the paper: "half way through the robot's lifetime").
    Halfway,
    /// From this 0-based trial on.
    AtTrial(u32),
    /// Never: the values stay all lifetime.
    Never,
}

impl Swap {
    /// The first swapped trial of a lifetime of `trials` trials (`u32::MAX`: never).
    pub fn first_trial(self, trials: u32) -> u32 {
        match self {
            Swap::Halfway => trials / 2,
            Swap::AtTrial(t) => t,
            Swap::Never => u32::MAX,
        }
    }
}

/// What the lights are worth over a lifetime: one raw value per light, shuffled onto
/// the colours at the start of each lifetime, and when the high and low ones swap.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Rewards {
    /// The raw values r_v, one per light (the paper: 0.9, 0.5, 0.1).
    pub values: PerLight<f32>,
    /// When the highest and the lowest swap.
    pub swap: Swap,
}

impl Rewards {
    /// The paper's: 0.9, 0.5 and 0.1, high and low swapped halfway.
    pub const PAPER: Rewards = Rewards {
        values: PerLight::all(PAPER_VALUES),
        swap: Swap::Halfway,
    };

    /// Checks the values (finite, within ±[`ssrl_nostd::MAX_ABS_REWARD`]) and that
    /// there is one per light.
    pub fn validate(&self, lights: usize) -> Result<(), ArenaError> {
        if self.values.len() != lights {
            return Err(ArenaError::InvalidRewards(
                "give one raw value per light".into(),
            ));
        }
        if !self
            .values
            .as_slice()
            .iter()
            .all(|v| v.is_finite() && v.abs() <= ssrl_nostd::MAX_ABS_REWARD)
        {
            return Err(ArenaError::InvalidRewards(format!(
                "raw values must be finite and within ±{}",
                ssrl_nostd::MAX_ABS_REWARD
            )));
        }
        Ok(())
    }

    /// The highest and the lowest raw value: the two that swap.
    pub fn high_and_low(&self) -> (f32, f32) {
        let values = self.values.as_slice();
        let high = values.iter().copied().fold(f32::NEG_INFINITY, f32::max);
        let low = values.iter().copied().fold(f32::INFINITY, f32::min);
        (high, low)
    }
}

/// `n!` for the few lights an arena holds.
fn factorial(n: usize) -> u64 {
    (1..=n as u64).product()
}

/// The `k`-th permutation of `0..n` in lexicographic order (`k < n!`, `n ≤ 3`).
fn nth_permutation(n: usize, mut k: u64) -> [usize; MAX_LIGHTS] {
    let mut left: Vec<usize> = (0..n).collect();
    let mut out = [0; MAX_LIGHTS];
    for (i, slot) in out.iter_mut().enumerate().take(n) {
        let block = factorial(n - 1 - i);
        let pick = (k / block) as usize;
        k %= block;
        *slot = left.remove(pick);
    }
    out
}

/// Draws one of the `n!` permutations of `0..n` uniformly (multiply-shift on a 64-bit
/// draw: the bias, below 2⁻⁶¹, is far under anything an experiment could see).
fn random_permutation<R: Rng + ?Sized>(rng: &mut R, n: usize) -> [usize; MAX_LIGHTS] {
    let count = factorial(n);
    let k = ((u128::from(rng.next_u64()) * u128::from(count)) >> 64) as u64;
    nth_permutation(n, k)
}

/// A lifetime's lights.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightLayout {
    /// The colour of the light at each position (0 = leftmost seen facing the light
    /// wall; the north wall: west to east).
    pub colours: PerLight<LightColour>,
    /// The raw value of each colour (indexed by `LightColour as usize`) before the
    /// swap; `None` for a colour no light has.
    pub first_half_values: [Option<f32>; COLOURS],
    /// The first trial (0-based) at which the high and low values are swapped
    /// (`u32::MAX`: never).
    pub swap_trial: u32,
    /// The highest and the lowest raw value, which swap.
    pub high_and_low: (f32, f32),
}

impl LightLayout {
    /// A layout from its parts (tests, and lifetimes chosen by hand).
    pub fn new(
        colours: &[LightColour],
        first_half_values: [Option<f32>; COLOURS],
        swap_trial: u32,
    ) -> Result<LightLayout, ArenaError> {
        let present: Vec<f32> = colours
            .iter()
            .filter_map(|&c| first_half_values[c as usize])
            .collect();
        if present.len() != colours.len() {
            return Err(ArenaError::InvalidRewards(
                "every light's colour needs a value".into(),
            ));
        }
        let rewards = Rewards {
            values: PerLight::new(&present)?,
            swap: Swap::AtTrial(swap_trial),
        };
        rewards.validate(colours.len())?;
        Ok(LightLayout {
            colours: PerLight::new(colours)?,
            first_half_values,
            swap_trial,
            high_and_low: rewards.high_and_low(),
        })
    }

    /// A layout drawn at random for a lifetime of `trials` trials: colours to positions
    /// (an ordered choice of as many of the three colours as there are lights), then
    /// the values to those colours, each a uniform draw among the possible orders.
    pub fn random<R: Rng + ?Sized>(rng: &mut R, rewards: &Rewards, trials: u32) -> LightLayout {
        let n = rewards.values.len();
        let positions = random_permutation(rng, COLOURS);
        let values = random_permutation(rng, n);
        let mut colours = [LightColour::Red; MAX_LIGHTS];
        for (slot, &c) in colours.iter_mut().zip(&positions).take(n) {
            *slot = LightColour::ALL[c];
        }
        let mut present: Vec<LightColour> = colours[..n].to_vec();
        present.sort();
        let mut first_half_values = [None; COLOURS];
        for (j, colour) in present.into_iter().enumerate() {
            first_half_values[colour as usize] = Some(rewards.values.as_slice()[values[j]]);
        }
        LightLayout {
            colours: PerLight::new(&colours[..n]).expect("1 to 3 lights, checked by the world"),
            first_half_values,
            swap_trial: rewards.swap.first_trial(trials),
            high_and_low: rewards.high_and_low(),
        }
    }

    /// The raw value of `colour` on trial `trial` (0-based); 0 for a colour no light has.
    pub fn value(&self, colour: LightColour, trial: u32) -> f32 {
        let Some(value) = self.first_half_values[colour as usize] else {
            return 0.0;
        };
        let (high, low) = self.high_and_low;
        if trial < self.swap_trial {
            value
        } else if value == high {
            low
        } else if value == low {
            high
        } else {
            value
        }
    }

    /// The raw value of the light at `position` on trial `trial`.
    pub fn value_at_position(&self, position: usize, trial: u32) -> f32 {
        match self.colours.as_slice().get(position) {
            Some(&colour) => self.value(colour, trial),
            None => 0.0,
        }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn permutations_are_lexicographic() {
        let all: Vec<[usize; 3]> = (0..6).map(|k| nth_permutation(3, k)).collect();
        assert_eq!(
            all,
            [
                [0, 1, 2],
                [0, 2, 1],
                [1, 0, 2],
                [1, 2, 0],
                [2, 0, 1],
                [2, 1, 0]
            ]
        );
        assert_eq!(nth_permutation(2, 1)[..2], [1, 0]);
        assert_eq!(nth_permutation(1, 0)[..1], [0]);
    }
}
