//! Learner parameters, with the paper's values as the default.
//!
//! Only what the learner itself uses lives here; how activations become actuator
//! commands is the task's (`paper::PaperTask`), and the length of a trial
//! the control loop's ([`TrialLimits`](crate::TrialLimits)).

use crate::error::{ConfigField, Error};

/// The learner's parameters (paper §II, §III-C).
///
/// ```
/// use ssrl_nostd::{Config, ConfigField, Error};
///
/// assert_eq!(Config::default(), Config::PAPER);
/// let bad = Config { discount_mu: 1.5, ..Config::PAPER };
/// assert_eq!(bad.validate(), Err(Error::InvalidConfig(ConfigField::DiscountMu)));
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Config {
    /// η_μ, the learning rate of the means (Eq. 3).
    pub eta_mu: f32,
    /// η_σ, the learning rate of the standard deviations (Eq. 6).
    pub eta_sigma: f32,
    /// d_μ, the per-step discount of the mean eligibility trace (Eq. 3).
    pub discount_mu: f32,
    /// d_σ, the per-step discount of the standard-deviation eligibility trace (Eq. 6).
    pub discount_sigma: f32,
    /// Lower clamp of every σ (Eq. 5); also the low end of the random control's σ draw.
    pub sigma_min: f32,
    /// Upper clamp of every σ (Eq. 5); also the high end of the random control's σ draw.
    pub sigma_max: f32,
    /// σ of every synapse at the start of a lifetime.
    pub sigma_init: f32,
    /// Low end of the uniform draw of every μ at the start of a lifetime.
    pub mu_init_min: f32,
    /// High end of the uniform draw of every μ at the start of a lifetime.
    pub mu_init_max: f32,
}

impl Config {
    /// The settings of the paper: η_μ = η_σ = d_μ = d_σ = 0.5, σ ∈ [0.05, 1],
    /// σ₀ = 0.9, μ₀ ~ U[0, 1].
    pub const PAPER: Config = Config {
        eta_mu: 0.5,
        eta_sigma: 0.5,
        discount_mu: 0.5,
        discount_sigma: 0.5,
        sigma_min: 0.05,
        sigma_max: 1.0,
        sigma_init: 0.9,
        mu_init_min: 0.0,
        mu_init_max: 1.0,
    };

    /// Checks every field; the error names the first field out of range, in
    /// declaration order.
    pub fn validate(&self) -> Result<(), Error> {
        let fail = |field| Err(Error::InvalidConfig(field));
        let rate = |x: f32| x.is_finite() && x >= 0.0;
        let unit = |x: f32| (0.0..=1.0).contains(&x);
        if !rate(self.eta_mu) {
            return fail(ConfigField::EtaMu);
        }
        if !rate(self.eta_sigma) {
            return fail(ConfigField::EtaSigma);
        }
        if !unit(self.discount_mu) {
            return fail(ConfigField::DiscountMu);
        }
        if !unit(self.discount_sigma) {
            return fail(ConfigField::DiscountSigma);
        }
        if !(self.sigma_min.is_finite() && self.sigma_min > 0.0) {
            return fail(ConfigField::SigmaMin);
        }
        if !(self.sigma_max.is_finite() && self.sigma_max >= self.sigma_min) {
            return fail(ConfigField::SigmaMax);
        }
        if !(self.sigma_min..=self.sigma_max).contains(&self.sigma_init) {
            return fail(ConfigField::SigmaInit);
        }
        if !self.mu_init_min.is_finite() {
            return fail(ConfigField::MuInitMin);
        }
        if !(self.mu_init_max.is_finite() && self.mu_init_max >= self.mu_init_min) {
            return fail(ConfigField::MuInitMax);
        }
        Ok(())
    }
}

impl Default for Config {
    fn default() -> Self {
        Config::PAPER
    }
}
