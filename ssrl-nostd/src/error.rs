//! The one error type of the crate.
//!
//! Every fallible call checks its input *before* it changes anything, so an `Err`
//! always means "refused, state untouched".

use core::fmt;

/// A field of [`Config`](crate::Config), [`TrialLimits`](crate::TrialLimits) or
/// a task (the paper's `PaperTask`, the obstacle task), named by [`Error::InvalidConfig`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum ConfigField {
    /// `eta_mu` must be finite and ≥ 0.
    EtaMu,
    /// `eta_sigma` must be finite and ≥ 0.
    EtaSigma,
    /// `discount_mu` must lie in [0, 1].
    DiscountMu,
    /// `discount_sigma` must lie in [0, 1].
    DiscountSigma,
    /// `sigma_min` must be finite and > 0.
    SigmaMin,
    /// `sigma_max` must be finite and ≥ `sigma_min`.
    SigmaMax,
    /// `sigma_init` must lie in [`sigma_min`, `sigma_max`].
    SigmaInit,
    /// `mu_init_min` must be finite.
    MuInitMin,
    /// `mu_init_max` must be finite and ≥ `mu_init_min`.
    MuInitMax,
    /// A task's (`paper::PaperTask`'s, `obstacle::ObstacleTask`'s) wheel speed at full activation must be finite
    /// and > 0.
    WheelScale,
    /// A reward window's length must lie in 1..=W, its storage's capacity.
    WindowLength,
    /// `max_steps` must be ≥ 1.
    MaxSteps,
    /// `paper::PaperTask`'s `timeout_penalty` must be finite and within ±[`MAX_ABS_REWARD`](crate::MAX_ABS_REWARD).
    TimeoutPenalty,
    /// [`LearnerOptions::mu_limit`](crate::LearnerOptions::mu_limit) must be > 0 (∞
    /// for unbounded).
    MuLimit,
}

/// Why a call was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum Error {
    /// A configuration field is out of range.
    InvalidConfig(ConfigField),
    /// The reward is NaN or infinite.
    NonFiniteReward,
    /// The reward is finite but larger in magnitude than
    /// [`MAX_ABS_REWARD`](crate::MAX_ABS_REWARD), which keeps every window sum finite.
    RewardOutOfRange,
    /// The update would have made a mean or a standard deviation non-finite (an
    /// overflow from extreme learning rates); nothing was changed.
    NonFiniteUpdate,
    /// Synapse parameters given to [`Learner::from_parts`](crate::Learner::from_parts)
    /// hold a non-finite mean or a standard deviation outside the configured bounds.
    InvalidSynapses,
    /// A real-valued input is NaN, infinite or beyond ±1
    /// ([`RealInputs::new`](crate::RealInputs::new)); no controller saw it.
    InputOutOfRange {
        /// The first offending input's index.
        index: usize,
    },
    /// An input slice had the wrong number of elements.
    InputLength {
        /// The number of inputs the network has.
        expected: usize,
        /// The number of inputs given.
        found: usize,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::InvalidConfig(field) => {
                write!(f, "configuration field {field:?} is out of range")
            }
            Error::NonFiniteReward => f.write_str("reward is not a finite number"),
            Error::RewardOutOfRange => f.write_str("reward magnitude exceeds MAX_ABS_REWARD"),
            Error::NonFiniteUpdate => {
                f.write_str("update would make a synapse parameter non-finite")
            }
            Error::InvalidSynapses => f.write_str(
                "synapse means must be finite and deviations within the configured bounds",
            ),
            Error::InputOutOfRange { index } => {
                write!(f, "input {index} is not a finite number within [-1, 1]")
            }
            Error::InputLength { expected, found } => {
                write!(f, "expected {expected} inputs, found {found}")
            }
        }
    }
}

impl core::error::Error for Error {}
