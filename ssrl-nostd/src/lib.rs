//! # ssrl-nostd
//!
//! **Stochastic Synapse Reinforcement Learning** (Shah & Hougen) for microcontroller
//! robots: a learner whose every synapse is a Gaussian N(μ, σ), sampled afresh on each
//! control step, with discounted eligibility traces for both μ and σ and an expected
//! reward from a sliding window of recent rewards.
//!
//! ## Design goals
//!
//! - **Fits an e-puck.** `#![no_std]`, no allocator, every size a const generic: the
//!   paper's 19 × 2 learner with its 800-trial window ([`PaperLearner`]) is under
//!   4 KiB of RAM, and nothing grows at run time.
//! - **Never panics on accepted input, never half-updates.** Every fallible call
//!   checks first and changes nothing on `Err` ([`Error`]): a NaN reward, a config
//!   out of range or an overflowing update is refused with the learner's state
//!   bit-identical.
//! - **One loop for robot and simulator.** [`run_trial`] drives any controller
//!   through the [`hal`] traits; the simulator and the firmware implement those
//!   traits, never the loop.
//! - **Same seed, same numbers, everywhere.** The [`gaussian`] sampler is a float-only
//!   ziggurat (no libm trigonometry: it costs ~35× more on a Cortex-M4F), generic over
//!   any [`rand_core::Rng`]; plain `f32` arithmetic and pure-Rust libm give the same
//!   bits on the host and on the target.
//!
//! ## Layout
//!
//! | module | paper | what |
//! |---|---|---|
//! | [`config`] | §II–III | [`Config`] with the paper's values, `validate()` |
//! | [`gaussian`] | Eq. 1 | ziggurat N(0, 1), uniform draws |
//! | [`network`] | Eq. 1, 2 | weight sampling, tanh outputs, [`StepObserver`] |
//! | [`learner`] | Eq. 3–7 | [`Learner`]: traces, end-of-trial update |
//! | [`window`] | §III-C | [`RewardWindow`], the sliding mean r̄ |
//! | [`random_control`] | §III-C | [`RandomControl`], the no-learning condition |
//! | [`vision`] | §III-B | camera line → 18 bits + bias, "reached", wheel scaling |
//! | [`hal`] | — | [`Camera`](hal::Camera), [`Wheels`](hal::Wheels), [`Arena`](hal::Arena) |
//! | [`control`] | §III-A | [`run_trial`], Eq. 8, the timeout penalty |
//!
//! ## Example
//!
//! ```
//! use rand_core::SeedableRng;
//! use ssrl_nostd::{Config, DefaultRng, PaperLearner, vision};
//!
//! let mut rng = DefaultRng::seed_from_u64(42);
//! let mut learner = PaperLearner::new(Config::PAPER, &mut rng)?;
//! let mut line = [vision::Pixel::Background; vision::CAMERA_PIXELS];
//! line[20..40].fill(vision::Pixel::GREEN); // a green light ahead
//! let activations = learner.step(&vision::encode(&line), &mut rng, &mut ());
//! let command = vision::WheelCommand::from_activations(activations, learner.config().wheel_scale);
//! assert!(command.left.abs() <= 15.0 && command.right.abs() <= 15.0);
//! learner.end_trial(0.5)?;
//! assert_eq!(learner.trials(), 1);
//! # Ok::<(), ssrl_nostd::Error>(())
//! ```
#![no_std]
#![forbid(unsafe_code)]

pub mod config;
pub mod control;
pub mod controller;
pub mod error;
pub mod gaussian;
pub mod hal;
pub mod learner;
pub mod network;
pub mod random_control;
pub mod scripted;
pub mod vision;
pub mod window;
#[rustfmt::skip] // generated; `tests/ziggurat_tables.rs` checks it
mod ziggurat_tables;

pub use config::Config;
pub use control::{LoopError, RunError, TrialLimits, TrialOutcome, run_trial};
pub use controller::{Controller, MAX_ABS_REWARD, TrialReport};
pub use error::{ConfigField, Error};
pub use learner::Learner;
pub use network::{StepObserver, StepRecord, Synapses};
pub use random_control::RandomControl;
pub use window::RewardWindow;

/// The seeded generator used by default: small (16 bytes), fast on 32-bit cores,
/// and the same stream on every target.
pub type DefaultRng = rand_xoshiro::Xoshiro128PlusPlus;

/// Reward-window length of the paper: 20 % of a 4000-trial lifetime.
pub const PAPER_WINDOW: usize = 800;

/// The paper's learner: 18 camera bits + bias, 2 wheels, an 800-trial window.
pub type PaperLearner = Learner<{ vision::PAPER_INPUTS }, { vision::PAPER_OUTPUTS }, PAPER_WINDOW>;

/// The paper's random control, sized like [`PaperLearner`].
pub type PaperRandomControl = RandomControl<{ vision::PAPER_INPUTS }, { vision::PAPER_OUTPUTS }>;

/// Copies a slice of inputs into the array a network takes, refusing a wrong length.
///
/// ```
/// assert!(ssrl_nostd::inputs_from_slice::<3>(&[true, false, true]).is_ok());
/// assert_eq!(
///     ssrl_nostd::inputs_from_slice::<3>(&[true]),
///     Err(ssrl_nostd::Error::InputLength { expected: 3, found: 1 })
/// );
/// ```
pub fn inputs_from_slice<const I: usize>(inputs: &[bool]) -> Result<[bool; I], Error> {
    inputs.try_into().map_err(|_| Error::InputLength {
        expected: I,
        found: inputs.len(),
    })
}
