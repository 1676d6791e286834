//! The conditions an experiment compares: any controller behind `ssrl_nostd`'s
//! [`Controller`] trait, by name.
//!
//! [`ALL`] is the conditions table: one entry per condition says its name, its seed
//! stream, its parameters' defaults ([`Defaults`]), its figure, and how to build its
//! controller for a lifetime. The stream and the parameters are the condition's own,
//! so adding a condition never changes another's numbers, and a condition run alone
//! gives the same lifetimes as beside any other (tested in `tests/conditions.rs`).
//! Add a condition by adding one [`ControllerCondition`] entry to [`ALL`]; an
//! experiment file then names it in its `conditions` list and may set its parameters
//! in a `[condition.<name>]` table (`--set condition.<name>.eta_mu=0.1`).
//!
//! The learner, its random control and the SSRL variants run at the experiment's
//! `[learner]` parameters ([`Defaults::Learner`]); the baselines at their own
//! ([`SRV_CONFIG`], [`REINFORCE_CONFIG`]), which `[learner]` never changes.
//!
//! The learner is built with the experiment's reward window (`learner.window` of the
//! experiment file: by default 20 % of the lifetime) on storage of
//! [`HOST_WINDOW_CAPACITY`] trials, boxed. A window's numbers do not depend on the
//! capacity of its storage, so with the paper's 800-trial window it gives exactly the
//! lifetimes [`ssrl_nostd::paper::PaperLearner`] gives (tested in `tests/experiment_file.rs`).

use ssrl_nostd::obstacle::{Braitenberg, OBSTACLE_INPUTS, OBSTACLE_OUTPUTS, ObstacleRandomControl};
use ssrl_nostd::paper::{PaperRandomControl, vision::PAPER_INPUTS, vision::PAPER_OUTPUTS};
use ssrl_nostd::{Controller, DefaultRng, LearnerOptions, SigmaEligibility};

use crate::baselines::{build_reinforce, build_srv};
use crate::error::SimError;
use crate::experiment::{run_controller_lifetime, run_obstacle_lifetime};
use crate::exploration::Exploration;
use crate::observe::Observer;
use crate::spec::{ExperimentSpec, LifetimeRun, TaskKind};
use crate::variants::{ExpectationKind, MU_LIMIT, Variant};
use ssrl_nostd::Config;

pub use crate::condition::{Condition, Defaults, parameters_of};
pub use crate::controller::{
    Boxed, Build, Builder, HOST_WINDOW_CAPACITY, HostLearner, ObstacleHostLearner, Unavailable,
};

/// A condition from its controllers, one per task it runs, and how to build each for
/// a lifetime: `C` on the lights task's network (19 × 2), `D` on the obstacle task's
/// (9 × 2). A condition without a controller for a task says so when asked to run it
/// ([`SimError::WrongTask`]), before any trial.
pub struct ControllerCondition<C, D = Unavailable> {
    /// See [`Condition::name`].
    pub name: &'static str,
    /// See [`Condition::description`].
    pub description: &'static str,
    /// See [`Condition::seed_stream`].
    pub seed_stream: u64,
    /// See [`Condition::defaults`].
    pub defaults: Defaults,
    /// See [`Condition::per_trial_figure`].
    pub per_trial_figure: &'static str,
    /// Builds the lifetime's controller for the lights task from the learner
    /// parameters and the window length, drawing its initial state from the
    /// controller's generator; `None`: the condition does not run that task.
    pub lights: Option<Builder<C>>,
    /// The same for the obstacle task.
    pub obstacles: Option<Builder<D>>,
}

/// A condition of the lights task only (the SSRL variants and the baselines are
/// written for its network).
pub type LightsOnly<C> = ControllerCondition<C, Unavailable>;

impl<C, D> Condition for ControllerCondition<C, D>
where
    C: Controller<PAPER_INPUTS, PAPER_OUTPUTS>,
    D: Controller<OBSTACLE_INPUTS, OBSTACLE_OUTPUTS>,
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
    fn defaults(&self) -> Defaults {
        self.defaults
    }
    fn per_trial_figure(&self) -> &'static str {
        self.per_trial_figure
    }
    fn run_lifetime(
        &self,
        spec: &ExperimentSpec,
        lifetime: u32,
        record: &[u32],
        observer: &dyn Observer,
    ) -> Result<LifetimeRun, SimError> {
        let missing = || SimError::WrongTask {
            condition: self.name,
            task: spec.kind.name(),
        };
        match spec.kind {
            TaskKind::Lights => {
                let build = self.lights.ok_or_else(missing)?;
                run_controller_lifetime(spec, self, build, lifetime, record, observer)
            }
            TaskKind::Obstacles(_) => {
                let build = self.obstacles.ok_or_else(missing)?;
                run_obstacle_lifetime(spec, self, build, lifetime, record, observer)
            }
        }
    }
    fn runs(&self, kind: &TaskKind) -> bool {
        match kind {
            TaskKind::Lights => self.lights.is_some(),
            TaskKind::Obstacles(_) => self.obstacles.is_some(),
        }
    }
}

/// The paper's SSRL learner, μ ~ U[μ₀ range] at the start of the lifetime, with the
/// experiment's reward window; on the obstacle task the same learner on that task's
/// network.
pub static LEARNER: ControllerCondition<Boxed<HostLearner>, Boxed<ObstacleHostLearner>> =
    ControllerCondition {
        name: "learner",
        description: "the paper's SSRL learner (Eq. 1-7, reward window of learner.window trials)",
        seed_stream: 0,
        defaults: Defaults::Learner,
        per_trial_figure: "fig3c_learner_per_trial.png",
        lights: Some(build_learner),
        obstacles: Some(|build, rng| {
            if build.start.is_some() {
                // A snapshot is the lights task's network: refused, not misread.
                return Err(ssrl_nostd::Error::InvalidSynapses);
            }
            let options = LearnerOptions {
                window: Some(build.window),
                ..build.config.into()
            };
            ObstacleHostLearner::new(options, rng).map(|l| Boxed(Box::new(l)))
        }),
    };

/// The lights task's learner ([`LEARNER`]): fresh, or from the experiment's start
/// snapshot.
pub fn build_learner(
    build: &Build,
    rng: &mut DefaultRng,
) -> Result<Boxed<HostLearner>, ssrl_nostd::Error> {
    match build.start {
        None => {
            let options = LearnerOptions {
                window: Some(build.window),
                ..build.config.into()
            };
            HostLearner::new(options, rng).map(|l| Boxed(Box::new(l)))
        }
        // Checked when the experiment was resolved: only a changed file gets here.
        Some(bytes) => {
            crate::controller::learner_from(bytes).map_err(|_| ssrl_nostd::Error::InvalidSynapses)
        }
    }
}

/// The paper's control condition: μ and σ redrawn every trial, no learning. The paper
/// does not give the random control's ranges; it reuses the learner's: μ ~
/// U[mu_init_min, mu_init_max), σ ~ U[sigma_min, sigma_max) (the description in
/// `summary.json` says so, so a sweep of the σ bounds visibly changes it too). On the
/// obstacle task the same rule on that task's network.
pub static RANDOM: ControllerCondition<PaperRandomControl, ObstacleRandomControl> =
    ControllerCondition {
        name: "random",
        description: "the paper's random control (no learning: every trial mu ~ U[learner.mu_init_min, learner.mu_init_max) and sigma ~ U[learner.sigma_min, learner.sigma_max), the learner's ranges)",
        seed_stream: 1,
        defaults: Defaults::Learner,
        per_trial_figure: "fig3b_random_per_trial.png",
        lights: Some(|build, _rng| PaperRandomControl::new(build.config)),
        obstacles: Some(|build, _rng| ObstacleRandomControl::new(build.config)),
    };

/// The obstacle task's hand-designed reference: `ssrl_nostd::obstacle::Braitenberg`,
/// fixed weights, no learning, no randomness of its own (the world's noise still acts).
pub static BRAITENBERG: ControllerCondition<Unavailable, Braitenberg> = ControllerCondition {
    name: "braitenberg",
    description: "a hand-designed Braitenberg avoider (obstacle task only): fixed weights from the readings to the wheels, no learning",
    seed_stream: 21,
    defaults: Defaults::Learner,
    per_trial_figure: "fig3c_braitenberg_per_trial.png",
    lights: None,
    obstacles: Some(|_build, _rng| Ok(Braitenberg)),
};

/// The SRV baseline's own parameters: α = `eta_mu` = 0.05, ρ = `eta_sigma` = 0.1,
/// the rest the paper's (d = `discount_mu`, the σ bounds, μ's initial range): the
/// best mean reward of the search in `experiments/baselines-search.toml`.
pub const SRV_CONFIG: Config = Config {
    eta_mu: 0.05,
    eta_sigma: 0.1,
    ..Config::PAPER
};

/// The REINFORCE baseline's own parameters: α = `eta_mu` = 0.05 (the same search),
/// the rest the paper's (d = `discount_mu`, the fixed σ = `sigma_init`, μ's initial
/// range); its baseline window is 20 % of the lifetime.
pub const REINFORCE_CONFIG: Config = Config {
    eta_mu: 0.05,
    ..Config::PAPER
};

/// `all-previous-reexpand-bounded`: r̄ over all previous rewards, σ re-expansion on
/// the change detector, |μ| ≤ 1 — the variant that met the most of issue 24's goal
/// criteria on the training seeds (`docs/beyond.md`), and so `beyond`'s.
pub const BEYOND_VARIANT: Variant = Variant {
    expectation: ExpectationKind::AllPrevious,
    mu_limit: MU_LIMIT,
    exploration: Exploration::REEXPAND,
    ..Variant::PAPER
};

/// `beyond`: [`BEYOND_VARIANT`] at the experiment's `[learner]` parameters (the
/// paper's by default; `experiments/beyond.toml` writes them out), with a seed stream
/// of its own, so its lifetimes are not its source variant's.
pub static BEYOND: ControllerCondition<crate::variants::VariantLearner> = ControllerCondition {
    name: "beyond",
    description: "the variant chosen on training seeds (docs/beyond.md): all-previous-reexpand-bounded, r-bar = mean of all previous rewards, sigma raised to 0.5 when the 50-trial reward average falls 0.1 below the window-age average, mu clamped to [-1, 1]",
    seed_stream: 20,
    defaults: Defaults::Learner,
    per_trial_figure: "fig3c_beyond_per_trial.png",
    lights: Some(|build, rng| BEYOND_VARIANT.build(build, rng)),
    obstacles: None,
};

/// The conditions table: every condition, in output order, each one entry (its
/// name, what it is, its seed stream, its parameters' defaults, its figure, how its
/// controller is built). Seed streams are distinct (tested); a new condition takes the
/// next unused one, so no other condition's numbers change.
pub static ALL: &[&dyn Condition] = &[
    &LEARNER,
    &RANDOM,
    &BRAITENBERG,
    // r̄ = the mean of every previous reward of the lifetime (paper fn. 2).
    &LightsOnly {
        name: "all-previous",
        description: "SSRL, r-bar = mean of all previous rewards of the lifetime (paper fn. 2)",
        seed_stream: 2,
        defaults: Defaults::Learner,
        per_trial_figure: "fig3c_all-previous_per_trial.png",
        lights: Some(|build, rng| {
            Variant {
                expectation: ExpectationKind::AllPrevious,
                ..Variant::PAPER
            }
            .build(build, rng)
        }),
        obstacles: None,
    },
    // r̄ = the previous trial's reward (paper fn. 2).
    &LightsOnly {
        name: "last-reward",
        description: "SSRL, r-bar = the previous trial's reward (paper fn. 2)",
        seed_stream: 3,
        defaults: Defaults::Learner,
        per_trial_figure: "fig3c_last-reward_per_trial.png",
        lights: Some(|build, rng| {
            Variant {
                expectation: ExpectationKind::Last,
                ..Variant::PAPER
            }
            .build(build, rng)
        }),
        obstacles: None,
    },
    // r̄ = an exponential average with the window's mean age (paper fn. 2).
    &LightsOnly {
        name: "discounted",
        description: "SSRL, r-bar = exponential average, lambda = (N-1)/(N+1) for a window of N (paper fn. 2)",
        seed_stream: 4,
        defaults: Defaults::Learner,
        per_trial_figure: "fig3c_discounted_per_trial.png",
        lights: Some(|build, rng| {
            Variant {
                expectation: ExpectationKind::Discounted,
                ..Variant::PAPER
            }
            .build(build, rng)
        }),
        obstacles: None,
    },
    // r̄ = the window mean taken after this trial's reward entered it.
    &LightsOnly {
        name: "after-push",
        description: "SSRL, r-bar = window mean taken after the trial's reward entered it",
        seed_stream: 5,
        defaults: Defaults::Learner,
        per_trial_figure: "fig3c_after-push_per_trial.png",
        lights: Some(|build, rng| {
            Variant {
                expectation: ExpectationKind::WindowAfter,
                ..Variant::PAPER
            }
            .build(build, rng)
        }),
        obstacles: None,
    },
    // The zero-mean σ eligibility e_σ = |w − μ| − σ√(2/π).
    &LightsOnly {
        name: "zero-mean-sigma",
        description: "SSRL with the zero-mean sigma eligibility |w - mu| - sigma*sqrt(2/pi)",
        seed_stream: 6,
        defaults: Defaults::Learner,
        per_trial_figure: "fig3c_zero-mean-sigma_per_trial.png",
        lights: Some(|build, rng| {
            Variant {
                sigma_eligibility: SigmaEligibility::ZeroMean,
                ..Variant::PAPER
            }
            .build(build, rng)
        }),
        obstacles: None,
    },
    // Every μ bounded to ±[`MU_LIMIT`]: the way out of the absorbing saturated spin.
    &LightsOnly {
        name: "bounded-mu",
        description: "SSRL with every mu clamped to [-1, 1] (no saturated spin can absorb)",
        seed_stream: 7,
        defaults: Defaults::Learner,
        per_trial_figure: "fig3c_bounded-mu_per_trial.png",
        lights: Some(|build, rng| {
            Variant {
                mu_limit: MU_LIMIT,
                ..Variant::PAPER
            }
            .build(build, rng)
        }),
        obstacles: None,
    },
    // The zero-mean σ eligibility and bounded μ together.
    &LightsOnly {
        name: "zero-mean-bounded",
        description: "SSRL with the zero-mean sigma eligibility and mu clamped to [-1, 1]",
        seed_stream: 8,
        defaults: Defaults::Learner,
        per_trial_figure: "fig3c_zero-mean-bounded_per_trial.png",
        lights: Some(|build, rng| {
            Variant {
                sigma_eligibility: SigmaEligibility::ZeroMean,
                mu_limit: MU_LIMIT,
                ..Variant::PAPER
            }
            .build(build, rng)
        }),
        obstacles: None,
    },
    // r̄ over all previous rewards and bounded μ: an expectation that equals a run of
    // penalties only if every trial so far was one, and means that cannot saturate.
    &LightsOnly {
        name: "all-previous-bounded",
        description: "SSRL, r-bar = mean of all previous rewards, mu clamped to [-1, 1]",
        seed_stream: 9,
        defaults: Defaults::Learner,
        per_trial_figure: "fig3c_all-previous-bounded_per_trial.png",
        lights: Some(|build, rng| {
            Variant {
                expectation: ExpectationKind::AllPrevious,
                mu_limit: MU_LIMIT,
                ..Variant::PAPER
            }
            .build(build, rng)
        }),
        obstacles: None,
    },
    // The exponential average and bounded μ.
    &LightsOnly {
        name: "discounted-bounded",
        description: "SSRL, r-bar = exponential average (window's mean age), mu clamped to [-1, 1]",
        seed_stream: 10,
        defaults: Defaults::Learner,
        per_trial_figure: "fig3c_discounted-bounded_per_trial.png",
        lights: Some(|build, rng| {
            Variant {
                expectation: ExpectationKind::Discounted,
                mu_limit: MU_LIMIT,
                ..Variant::PAPER
            }
            .build(build, rng)
        }),
        obstacles: None,
    },
    // σ comes back when the rewards drop (`crate::exploration`): the change detector.
    &LightsOnly {
        name: "reexpand",
        description: "SSRL, sigma raised to 0.5 when the 50-trial reward average falls 0.1 below the window-age average (a change detector), then quiet for a window",
        seed_stream: 13,
        defaults: Defaults::Learner,
        per_trial_figure: "fig3c_reexpand_per_trial.png",
        lights: Some(|build, rng| {
            Variant {
                expectation: ExpectationKind::WindowBefore,
                exploration: Exploration::REEXPAND,
                ..Variant::PAPER
            }
            .build(build, rng)
        }),
        obstacles: None,
    },
    &LightsOnly {
        name: "reexpand-bounded",
        description: "SSRL with the change detector's sigma re-expansion (reexpand) and mu clamped to [-1, 1]",
        seed_stream: 14,
        defaults: Defaults::Learner,
        per_trial_figure: "fig3c_reexpand-bounded_per_trial.png",
        lights: Some(|build, rng| {
            Variant {
                expectation: ExpectationKind::WindowBefore,
                mu_limit: MU_LIMIT,
                exploration: Exploration::REEXPAND,
                ..Variant::PAPER
            }
            .build(build, rng)
        }),
        obstacles: None,
    },
    &LightsOnly {
        name: "all-previous-reexpand-bounded",
        description: "SSRL, r-bar = mean of all previous rewards, sigma re-expansion (reexpand), mu clamped to [-1, 1]",
        seed_stream: 15,
        defaults: Defaults::Learner,
        per_trial_figure: "fig3c_all-previous-reexpand-bounded_per_trial.png",
        lights: Some(|build, rng| BEYOND_VARIANT.build(build, rng)),
        obstacles: None,
    },
    &LightsOnly {
        name: "discounted-reexpand-bounded",
        description: "SSRL, r-bar = exponential average (window's mean age), sigma re-expansion (reexpand), mu clamped to [-1, 1]",
        seed_stream: 19,
        defaults: Defaults::Learner,
        per_trial_figure: "fig3c_discounted-reexpand-bounded_per_trial.png",
        lights: Some(|build, rng| {
            Variant {
                expectation: ExpectationKind::Discounted,
                mu_limit: MU_LIMIT,
                exploration: Exploration::REEXPAND,
                ..Variant::PAPER
            }
            .build(build, rng)
        }),
        obstacles: None,
    },
    // σ's floor follows the shortfall from the best reward average (`crate::exploration`).
    &LightsOnly {
        name: "adaptive-floor",
        description: "SSRL, sigma floor = 2 x (best window-age reward average - current), raised to after every update",
        seed_stream: 16,
        defaults: Defaults::Learner,
        per_trial_figure: "fig3c_adaptive-floor_per_trial.png",
        lights: Some(|build, rng| {
            Variant {
                expectation: ExpectationKind::WindowBefore,
                exploration: Exploration::ADAPTIVE_FLOOR,
                ..Variant::PAPER
            }
            .build(build, rng)
        }),
        obstacles: None,
    },
    &LightsOnly {
        name: "adaptive-floor-bounded",
        description: "SSRL with the adaptive sigma floor (adaptive-floor) and mu clamped to [-1, 1]",
        seed_stream: 17,
        defaults: Defaults::Learner,
        per_trial_figure: "fig3c_adaptive-floor-bounded_per_trial.png",
        lights: Some(|build, rng| {
            Variant {
                expectation: ExpectationKind::WindowBefore,
                mu_limit: MU_LIMIT,
                exploration: Exploration::ADAPTIVE_FLOOR,
                ..Variant::PAPER
            }
            .build(build, rng)
        }),
        obstacles: None,
    },
    &LightsOnly {
        name: "all-previous-adaptive-floor-bounded",
        description: "SSRL, r-bar = mean of all previous rewards, the adaptive sigma floor (adaptive-floor), mu clamped to [-1, 1]",
        seed_stream: 18,
        defaults: Defaults::Learner,
        per_trial_figure: "fig3c_all-previous-adaptive-floor-bounded_per_trial.png",
        lights: Some(|build, rng| {
            Variant {
                expectation: ExpectationKind::AllPrevious,
                mu_limit: MU_LIMIT,
                exploration: Exploration::ADAPTIVE_FLOOR,
                ..Variant::PAPER
            }
            .build(build, rng)
        }),
        obstacles: None,
    },
    // The variant chosen on the training seeds (docs/beyond.md), under its own name
    // and seed stream, for the evaluation seeds and for users.
    &BEYOND,
    // Gullapalli's SRV units (`crate::baselines`), on either task's network.
    &ControllerCondition {
        name: "srv",
        description: "Gullapalli's stochastic real-valued units, episodic (its own parameters, condition.srv: alpha = eta_mu, rho = eta_sigma, d = discount_mu, sigma = clamp(sigma_max*(1 - r-hat), sigma_min, sigma_max))",
        seed_stream: 11,
        defaults: Defaults::Own {
            config: SRV_CONFIG,
            window_percent: 20.0,
        },
        per_trial_figure: "fig3c_srv_per_trial.png",
        lights: Some(build_srv),
        obstacles: Some(build_srv),
    },
    // Williams' REINFORCE with a window-mean baseline (`crate::baselines`), on either
    // task's network.
    &ControllerCondition {
        name: "reinforce",
        description: "Williams' REINFORCE, Gaussian units, its own parameters, condition.reinforce: fixed sigma = sigma_init, alpha = eta_mu, d = discount_mu, baseline = mean of the last window rewards",
        seed_stream: 12,
        defaults: Defaults::Own {
            config: REINFORCE_CONFIG,
            window_percent: 20.0,
        },
        per_trial_figure: "fig3c_reinforce_per_trial.png",
        lights: Some(build_reinforce),
        obstacles: Some(build_reinforce),
    },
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
