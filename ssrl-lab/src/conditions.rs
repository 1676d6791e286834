//! The conditions an experiment compares: any controller behind `ssrl_nostd`'s
//! [`Controller`] trait, by name.
//!
//! A condition says how to build its controller for a lifetime and which seed stream
//! its generators draw from. The stream is the condition's own, fixed in the registry,
//! so adding a condition never changes another's numbers, and a condition run alone
//! gives the same lifetimes as in a full experiment. Add a condition by adding a
//! `static` [`ControllerCondition`] and listing it in [`ALL`]; an experiment file then
//! names it in its `conditions` list.
//!
//! The learner is built with the experiment's reward window (`learner.window` of the
//! experiment file: by default 20 % of the lifetime) on storage of
//! [`HOST_WINDOW_CAPACITY`] trials, boxed. A window's numbers do not depend on the
//! capacity of its storage, so with the paper's 800-trial window it gives exactly the
//! lifetimes [`ssrl_nostd::paper::PaperLearner`] gives (tested in `tests/experiment_file.rs`).

use ssrl_nostd::paper::{PaperRandomControl, vision::PAPER_INPUTS, vision::PAPER_OUTPUTS};
use ssrl_nostd::{Controller, DefaultRng, LearnerOptions, SigmaEligibility};

use crate::baselines::{Reinforce, Srv, build_reinforce, build_srv};
use crate::error::SimError;
use crate::experiment::run_controller_lifetime;
use crate::spec::{ExperimentSpec, LifetimeRun};
use crate::variants::{ExpectationKind, MU_LIMIT, Variant, VariantLearner};

pub use crate::condition::Condition;
pub use crate::controller::{Boxed, Build, HOST_WINDOW_CAPACITY, HostLearner};

/// A condition from a controller type and how to build one for a lifetime.
pub struct ControllerCondition<C> {
    /// See [`Condition::name`].
    pub name: &'static str,
    /// See [`Condition::description`].
    pub description: &'static str,
    /// See [`Condition::seed_stream`].
    pub seed_stream: u64,
    /// See [`Condition::per_trial_figure`].
    pub per_trial_figure: &'static str,
    /// Builds the lifetime's controller from the learner parameters and the window
    /// length, drawing its initial state from the controller's generator.
    pub build: fn(&Build, &mut DefaultRng) -> Result<C, ssrl_nostd::Error>,
}

impl<C> Condition for ControllerCondition<C>
where
    C: Controller<PAPER_INPUTS, PAPER_OUTPUTS>,
{
    fn name(&self) -> &'static str {
        self.name
    }
    fn description(&self) -> &'static str {
        self.description
    }
    fn seed_stream(&self) -> u64 {
        self.seed_stream
    }
    fn per_trial_figure(&self) -> &'static str {
        self.per_trial_figure
    }
    fn run_lifetime(
        &self,
        spec: &ExperimentSpec,
        lifetime: u32,
        record: &[u32],
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<LifetimeRun, SimError> {
        run_controller_lifetime(spec, self, self.build, lifetime, record, progress)
    }
}

/// The paper's SSRL learner, μ ~ U[μ₀ range] at the start of the lifetime, with the
/// experiment's reward window.
pub static LEARNER: ControllerCondition<Boxed<HostLearner>> = ControllerCondition {
    name: "learner",
    description: "the paper's SSRL learner (Eq. 1-7, reward window of learner.window trials)",
    seed_stream: 0,
    per_trial_figure: "fig3c_learner_per_trial.png",
    build: |build, rng| match build.start {
        None => {
            let options = LearnerOptions {
                window: Some(build.window),
                ..build.config.into()
            };
            HostLearner::new(options, rng).map(|l| Boxed(Box::new(l)))
        }
        Some(bytes) => crate::controller::learner_from(bytes).map_err(|e| {
            // Checked when the experiment was resolved: only a changed file gets here.
            let _ = e;
            ssrl_nostd::Error::InvalidSynapses
        }),
    },
};

/// The paper's control condition: μ and σ redrawn every trial, no learning. The paper
/// does not give the random control's ranges; it reuses the learner's: μ ~
/// U[mu_init_min, mu_init_max), σ ~ U[sigma_min, sigma_max) (the description in
/// `summary.json` says so, so a sweep of the σ bounds visibly changes it too).
pub static RANDOM: ControllerCondition<PaperRandomControl> = ControllerCondition {
    name: "random",
    description: "the paper's random control (no learning: every trial mu ~ U[learner.mu_init_min, learner.mu_init_max) and sigma ~ U[learner.sigma_min, learner.sigma_max), the learner's ranges)",
    seed_stream: 1,
    per_trial_figure: "fig3b_random_per_trial.png",
    build: |build, _rng| PaperRandomControl::new(build.config),
};

/// A variant of the paper's learner (`crate::variants`, `docs/variants.md`).
type VariantCondition = ControllerCondition<VariantLearner>;

/// r̄ = the mean of every previous reward of the lifetime (paper fn. 2).
pub static ALL_PREVIOUS: VariantCondition = ControllerCondition {
    name: "all-previous",
    description: "SSRL, r-bar = mean of all previous rewards of the lifetime (paper fn. 2)",
    seed_stream: 2,
    per_trial_figure: "fig3c_all-previous_per_trial.png",
    build: |build, rng| {
        Variant {
            expectation: ExpectationKind::AllPrevious,
            ..Variant::PAPER
        }
        .build(build, rng)
    },
};

/// r̄ = the previous trial's reward (paper fn. 2).
pub static LAST_REWARD: VariantCondition = ControllerCondition {
    name: "last-reward",
    description: "SSRL, r-bar = the previous trial's reward (paper fn. 2)",
    seed_stream: 3,
    per_trial_figure: "fig3c_last-reward_per_trial.png",
    build: |build, rng| {
        Variant {
            expectation: ExpectationKind::Last,
            ..Variant::PAPER
        }
        .build(build, rng)
    },
};

/// r̄ = an exponential average with the window's mean age (paper fn. 2).
pub static DISCOUNTED: VariantCondition = ControllerCondition {
    name: "discounted",
    description: "SSRL, r-bar = exponential average, lambda = (N-1)/(N+1) for a window of N (paper fn. 2)",
    seed_stream: 4,
    per_trial_figure: "fig3c_discounted_per_trial.png",
    build: |build, rng| {
        Variant {
            expectation: ExpectationKind::Discounted,
            ..Variant::PAPER
        }
        .build(build, rng)
    },
};

/// r̄ = the window mean taken after this trial's reward entered it.
pub static AFTER_PUSH: VariantCondition = ControllerCondition {
    name: "after-push",
    description: "SSRL, r-bar = window mean taken after the trial's reward entered it",
    seed_stream: 5,
    per_trial_figure: "fig3c_after-push_per_trial.png",
    build: |build, rng| {
        Variant {
            expectation: ExpectationKind::WindowAfter,
            ..Variant::PAPER
        }
        .build(build, rng)
    },
};

/// The zero-mean σ eligibility e_σ = |w − μ| − σ√(2/π).
pub static ZERO_MEAN_SIGMA: VariantCondition = ControllerCondition {
    name: "zero-mean-sigma",
    description: "SSRL with the zero-mean sigma eligibility |w - mu| - sigma*sqrt(2/pi)",
    seed_stream: 6,
    per_trial_figure: "fig3c_zero-mean-sigma_per_trial.png",
    build: |build, rng| {
        Variant {
            sigma_eligibility: SigmaEligibility::ZeroMean,
            ..Variant::PAPER
        }
        .build(build, rng)
    },
};

/// Every μ bounded to ±[`MU_LIMIT`]: the way out of the absorbing saturated spin.
pub static BOUNDED_MU: VariantCondition = ControllerCondition {
    name: "bounded-mu",
    description: "SSRL with every mu clamped to [-1, 1] (no saturated spin can absorb)",
    seed_stream: 7,
    per_trial_figure: "fig3c_bounded-mu_per_trial.png",
    build: |build, rng| {
        Variant {
            mu_limit: MU_LIMIT,
            ..Variant::PAPER
        }
        .build(build, rng)
    },
};

/// The zero-mean σ eligibility and bounded μ together.
pub static ZERO_MEAN_BOUNDED: VariantCondition = ControllerCondition {
    name: "zero-mean-bounded",
    description: "SSRL with the zero-mean sigma eligibility and mu clamped to [-1, 1]",
    seed_stream: 8,
    per_trial_figure: "fig3c_zero-mean-bounded_per_trial.png",
    build: |build, rng| {
        Variant {
            sigma_eligibility: SigmaEligibility::ZeroMean,
            mu_limit: MU_LIMIT,
            ..Variant::PAPER
        }
        .build(build, rng)
    },
};

/// r̄ over all previous rewards and bounded μ: an expectation that equals a run of
/// penalties only if every trial so far was one, and means that cannot saturate.
pub static ALL_PREVIOUS_BOUNDED: VariantCondition = ControllerCondition {
    name: "all-previous-bounded",
    description: "SSRL, r-bar = mean of all previous rewards, mu clamped to [-1, 1]",
    seed_stream: 9,
    per_trial_figure: "fig3c_all-previous-bounded_per_trial.png",
    build: |build, rng| {
        Variant {
            expectation: ExpectationKind::AllPrevious,
            mu_limit: MU_LIMIT,
            ..Variant::PAPER
        }
        .build(build, rng)
    },
};

/// The exponential average and bounded μ.
pub static DISCOUNTED_BOUNDED: VariantCondition = ControllerCondition {
    name: "discounted-bounded",
    description: "SSRL, r-bar = exponential average (window's mean age), mu clamped to [-1, 1]",
    seed_stream: 10,
    per_trial_figure: "fig3c_discounted-bounded_per_trial.png",
    build: |build, rng| {
        Variant {
            expectation: ExpectationKind::Discounted,
            mu_limit: MU_LIMIT,
            ..Variant::PAPER
        }
        .build(build, rng)
    },
};

/// Gullapalli's SRV units on the paper's network (`crate::baselines`).
pub static SRV: ControllerCondition<Srv> = ControllerCondition {
    name: "srv",
    description: "Gullapalli's stochastic real-valued units, episodic (alpha = learner.eta_mu, rho = learner.eta_sigma, d = learner.discount_mu, sigma = clamp(sigma_max*(1 - r-hat), sigma_min, sigma_max))",
    seed_stream: 11,
    per_trial_figure: "fig3c_srv_per_trial.png",
    build: build_srv,
};

/// Williams' REINFORCE with a window-mean baseline (`crate::baselines`).
pub static REINFORCE: ControllerCondition<Reinforce> = ControllerCondition {
    name: "reinforce",
    description: "Williams' REINFORCE, Gaussian units, fixed sigma = learner.sigma_init, alpha = learner.eta_mu, d = learner.discount_mu, baseline = mean of the last learner.window rewards",
    seed_stream: 12,
    per_trial_figure: "fig3c_reinforce_per_trial.png",
    build: build_reinforce,
};

/// Every condition, in output order. Seed streams are distinct.
pub static ALL: [&dyn Condition; 13] = [
    &LEARNER,
    &RANDOM,
    &ALL_PREVIOUS,
    &LAST_REWARD,
    &DISCOUNTED,
    &AFTER_PUSH,
    &ZERO_MEAN_SIGMA,
    &BOUNDED_MU,
    &ZERO_MEAN_BOUNDED,
    &ALL_PREVIOUS_BOUNDED,
    &DISCOUNTED_BOUNDED,
    &SRV,
    &REINFORCE,
];

/// The paper's two conditions, the default experiment.
pub static PAPER: [&dyn Condition; 2] = [&LEARNER, &RANDOM];

/// The name of the condition the others are compared with (the paper's random control).
pub const BASELINE: &str = "random";

/// The condition called `name`.
pub fn by_name(name: &str) -> Option<&'static dyn Condition> {
    ALL.iter().copied().find(|c| c.name() == name)
}

/// Every condition's name, for help texts and errors.
pub fn names() -> Vec<&'static str> {
    ALL.iter().map(|c| c.name()).collect()
}
