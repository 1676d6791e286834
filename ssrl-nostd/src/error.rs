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

impl ConfigField {
    /// Every field, in declaration order.
    pub const ALL: [ConfigField; 14] = [
        ConfigField::EtaMu,
        ConfigField::EtaSigma,
        ConfigField::DiscountMu,
        ConfigField::DiscountSigma,
        ConfigField::SigmaMin,
        ConfigField::SigmaMax,
        ConfigField::SigmaInit,
        ConfigField::MuInitMin,
        ConfigField::MuInitMax,
        ConfigField::WheelScale,
        ConfigField::WindowLength,
        ConfigField::MaxSteps,
        ConfigField::TimeoutPenalty,
        ConfigField::MuLimit,
    ];

    /// The field's name as the Rust structs spell it.
    pub const fn name(self) -> &'static str {
        match self {
            ConfigField::EtaMu => "eta_mu",
            ConfigField::EtaSigma => "eta_sigma",
            ConfigField::DiscountMu => "discount_mu",
            ConfigField::DiscountSigma => "discount_sigma",
            ConfigField::SigmaMin => "sigma_min",
            ConfigField::SigmaMax => "sigma_max",
            ConfigField::SigmaInit => "sigma_init",
            ConfigField::MuInitMin => "mu_init_min",
            ConfigField::MuInitMax => "mu_init_max",
            ConfigField::WheelScale => "wheel_scale",
            ConfigField::WindowLength => "window length",
            ConfigField::MaxSteps => "max_steps",
            ConfigField::TimeoutPenalty => "timeout_penalty",
            ConfigField::MuLimit => "mu_limit",
        }
    }

    /// What the field must be: the allowed range, as a message says it.
    pub const fn requirement(self) -> &'static str {
        match self {
            ConfigField::EtaMu | ConfigField::EtaSigma => "must be finite and >= 0",
            ConfigField::DiscountMu | ConfigField::DiscountSigma => "must lie in [0, 1]",
            ConfigField::SigmaMin => "must be finite and > 0",
            ConfigField::SigmaMax => "must be finite and >= sigma_min",
            ConfigField::SigmaInit => "must lie in [sigma_min, sigma_max]",
            ConfigField::MuInitMin => "must be finite",
            ConfigField::MuInitMax => "must be finite and >= mu_init_min",
            ConfigField::WheelScale => "must be finite and > 0",
            ConfigField::WindowLength => "must lie in 1..=W, the window storage's capacity",
            ConfigField::MaxSteps => "must be at least 1",
            ConfigField::TimeoutPenalty => "must be finite and within +-MAX_ABS_REWARD (1e6)",
            ConfigField::MuLimit => "must be > 0 (infinity for unbounded)",
        }
    }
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
                write!(
                    f,
                    "configuration field {} is out of range: it {}",
                    field.name(),
                    field.requirement()
                )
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

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use std::string::ToString;

    #[test]
    fn a_config_refusal_names_its_field_and_the_allowed_range() {
        for field in ConfigField::ALL {
            let message = Error::InvalidConfig(field).to_string();
            assert!(message.contains(field.name()), "{message}");
            assert!(message.ends_with(field.requirement()), "{message}");
            assert!(!message.contains("InvalidConfig") && !message.contains("EtaMu"));
        }
        let names: std::collections::BTreeSet<_> =
            ConfigField::ALL.iter().map(|f| f.name()).collect();
        assert_eq!(names.len(), ConfigField::ALL.len(), "names are distinct");
        assert_eq!(
            Error::InvalidConfig(ConfigField::DiscountMu).to_string(),
            "configuration field discount_mu is out of range: it must lie in [0, 1]"
        );
    }
}
