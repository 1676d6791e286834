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
//!   paper's 19 × 2 learner with its 800-trial window
//!   ([`PaperLearner`](paper::PaperLearner)) is under 4 KiB of RAM, and nothing grows
//!   at run time.
//! - **Any robot, any task.** The loop knows nothing of cameras or lights: a [`Task`]
//!   says what the observations mean, which inputs the network gets (binary, or
//!   real-valued in [−1, 1]: [`Inputs`]) and what a finished trial is worth. The
//!   paper's task is one such task, under [`paper`].
//! - **Never panics on accepted input, never half-updates.** Every fallible call
//!   checks first and changes nothing on `Err` ([`Error`]): a NaN reward, a NaN input,
//!   a config out of range or an overflowing update is refused with the learner's
//!   state bit-identical.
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
//! | [`config`] | §II–III | [`Config`]: the learner's parameters, paper values, `validate()` |
//! | [`inputs`] | Eq. 2 | [`Inputs`]: binary ([`InputBits`], `[bool; I]`) or [`RealInputs`] in [−1, 1] |
//! | [`gaussian`] | Eq. 1 | ziggurat N(0, 1), uniform draws |
//! | [`network`] | Eq. 1, 2 | [`Synapses`], drawing the used weights, tanh outputs, [`StepObserver`] |
//! | [`tanh`] | Eq. 2 | the outputs' tanh: error measured over every `f32`, the same bits everywhere |
//! | [`learner`] | Eq. 3–7 | [`Learner`]: traces, end-of-trial update |
//! | [`window`] | §III-C | [`RewardWindow`], the sliding mean r̄ |
//! | [`random_control`] | §III-C | [`RandomControl`], the no-learning condition |
//! | [`rng`] | — | [`TrialRng`]: a random stream per trial; [`DefaultRng`], xoshiro128++ |
//! | [`controller`] | — | the [`Controller`] trait both implement |
//! | [`hal`] | — | the robot: [`Sensor`](hal::Sensor), [`Actuator`](hal::Actuator), [`ControlClock`](hal::ControlClock), [`Arena`](hal::Arena) |
//! | [`control`] | §III-A | [`Task`] (inputs, ending, reward), [`TrialLimits`] (t_m), [`run_trial`] |
//! | [`drive`] | §III-C | [`WheelSpeeds`](drive::WheelSpeeds): a differential drive's command, in cm/s |
//! | [`paper`] | §III | the paper's task: [`PaperTask`](paper::PaperTask) (Eq. 8), [`vision`](paper::vision), the paper-sized types |
//! | [`obstacle`] | — | the second task: obstacle avoidance on the e-puck's 8 IR sensors, real-valued inputs, Floreano & Mondada's fitness as a reward the robot computes |
//! | [`probe`] | — | [`Probed`](probe::Probed): time or count a controller inside the loop |
//! | `self_test` | — | (feature `self-test`) the scripted world and the host = target self-test |
//! | `snapshot` | — | (feature `serde`) a lifetime's whole state, versioned and CRC-checked |
//!
//! ## Features
//!
//! - `defmt`: derives `defmt::Format` for the public types (firmware logging).
//! - `self-test`: the scripted world and self-test the firmware and the tests run.
//! - `serde`: snapshots of a lifetime (learner, options and seed), for flash and files.
//! - `nalgebra`: [`Synapses`] to and from nalgebra's `SMatrix<f32, I, O>`, no copy.
//!
//! ## Choosing η, the reward scale and the trace decay
//!
//! The update of a synapse is η·(r − r̄)·Ê (Eq. 3, 6), so η and the reward's scale
//! act only as their product: doubling every reward is doubling η. What matters is
//! the size of a typical surprise r − r̄ times η against the synapses' own scale
//! (μ ~ U[0, 1], σ ∈ [0.05, 1]). The paper's rewards lie in [−0.25, 0.9] with η = 0.5:
//! a surprise of 0.3 moves a μ by about 0.15·Ê. Scale a new task's rewards into about
//! [−1, 1] and start from η = 0.5; if σ collapses to its floor within a few hundred
//! trials, lower η, and if the reward curve does not move in a thousand trials, raise
//! it. Rewards are refused beyond ±[`MAX_ABS_REWARD`] (10⁶), a bound that only keeps
//! every window sum finite: it is no advice on scale.
//!
//! The trace decay d weighs a step k steps before the end of a trial by d^k: with the
//! paper's d = 0.5, only the last few steps before the light was reached learn (half
//! the credit goes to the last step, 97 % to the last five). That fits a task whose
//! reward is earned by the final approach. A task whose reward is earned over the
//! whole trial (distance covered, obstacles avoided) wants d close to 1 − 1/n, with n
//! the number of steps that earn it: d = 0.99 keeps a step's credit above 1/e for 100
//! steps. A d that is a power of two (½, ¼, …) takes the learner's fast path (lazy
//! decay); any other d decays every trace on every step. The window's length sets how
//! quickly r̄ follows a change in the rewards: the paper's 20 % of a lifetime.
//!
//! ## Example
//!
//! ```
//! use ssrl_nostd::rand_core::SeedableRng;
//! use ssrl_nostd::paper::{vision, PaperLearner, PaperTask};
//! use ssrl_nostd::{Config, DefaultRng, Task};
//!
//! let mut rng = DefaultRng::seed_from_u64(42);
//! let mut learner = PaperLearner::new(Config::PAPER, &mut rng)?;
//! let mut task = PaperTask::PAPER;
//! let mut line = [vision::Pixel::Background; vision::CAMERA_PIXELS];
//! line[20..40].fill(vision::Pixel::GREEN); // a green light ahead
//! let activations = learner.step(&task.encode(&line)?, &mut rng, &mut ());
//! let speeds = task.command(&activations); // cm/s
//! assert!(speeds.left.abs() <= 15.0 && speeds.right.abs() <= 15.0);
//! learner.end_trial(0.5)?;
//! assert_eq!(learner.trials(), 1);
//! # Ok::<(), ssrl_nostd::Error>(())
//! ```
//!
//! A whole trial through a robot is [`run_trial`] (see its example); a robot with
//! real-valued sensors and a reward of its own is `examples/obstacle.rs`.

#![no_std]
#![forbid(unsafe_code)]

pub mod config;
pub mod control;
pub mod controller;
#[cfg(feature = "serde")]
mod crc32c;
pub mod drive;
pub mod error;
pub mod gaussian;
pub mod hal;
pub mod inputs;
pub mod learner;
pub mod network;
pub mod obstacle;
pub mod paper;
pub mod probe;
pub mod random_control;
pub mod rng;
#[cfg(feature = "self-test")]
pub mod self_test;
#[cfg(feature = "serde")]
pub mod snapshot;
pub mod tanh;
pub mod window;
#[rustfmt::skip] // generated; `tests/ziggurat_tables.rs` checks it
mod ziggurat_tables;

pub use config::Config;
pub use control::{
    LoopError, RunError, Task, TrialEnd, TrialLimits, TrialOutcome, run_trial, run_trial_observed,
};
pub use controller::{Controller, MAX_ABS_REWARD, TrialReport};
pub use error::{ConfigField, Error};
pub use inputs::{InputBits, Inputs, RealInputs};
pub use learner::{Learner, LearnerOptions, SigmaEligibility};
pub use network::{StepObserver, StepRecord, Synapses};
pub use rand_core;
pub use random_control::RandomControl;
pub use rng::{DefaultRng, TrialRng};
pub use window::RewardWindow;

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
