//! SSRL variants beyond the paper (issue 9, part 2; `docs/variants.md`): the paper's
//! learner with another expected reward r̄, a zero-mean σ eligibility, or bounded
//! means, each a named condition (an entry of the conditions table, above).
//!
//! One mechanism: every variant is a [`HostLearner`] whose end-of-trial update is
//! [`Learner::learn`](ssrl_nostd::Learner::learn) with an r̄ the variant's
//! [`Expectation`] supplies (the paper's learner is `learn(r, window mean)` then a
//! push), plus the learner's two options beyond the paper
//! ([`LearnerOptions`]' `sigma_eligibility` and `mu_limit`). No variant copies the SSRL
//! update. What makes a variant (its expectation, eligibility, μ bound) is fixed and
//! documented here, not keys of the experiment file: a condition is one named,
//! reproducible algorithm; its learner parameters are those of its condition.

use rand_core::Rng;
use ssrl_nostd::network::StepObserver;
use ssrl_nostd::paper::vision::{PAPER_INPUTS, PAPER_OUTPUTS};
use ssrl_nostd::{
    Controller, DefaultRng, Error, Inputs, LearnerOptions, RewardWindow, SigmaEligibility,
    TrialReport,
};

use crate::controller::{Build, HOST_WINDOW_CAPACITY, HostLearner};
use crate::exploration::{Exploration, ExplorationState};

/// Where a variant's expected reward r̄ comes from (paper fn. 2 names the first four).
#[derive(Clone, Debug)]
pub enum Expectation {
    /// The paper's: the mean of the learner's window of `learner.window` trials
    /// (zeros at first), taken before this trial's reward enters it.
    WindowBefore,
    /// The same window's mean taken *after* this trial's reward entered it (the
    /// option the paper leaves open). With N slots, r̄_after = r̄_before + (r − oldest)/N,
    /// so the surprise is (r − r̄_before) − (r − oldest)/N: nearly the same for N = 800.
    WindowAfter(Box<RewardWindow<HOST_WINDOW_CAPACITY>>),
    /// The mean of every previous reward of the lifetime (0 before the first trial).
    /// Kept as an `f64` sum of the `f32` rewards: exact for any lifetime this
    /// simulator runs (rewards within ±1, ≤ 10⁶ trials).
    AllPrevious {
        /// Σ of the previous rewards.
        sum: f64,
        /// How many.
        count: u64,
    },
    /// The previous trial's reward (0 before the first trial).
    Last(f32),
    /// An exponential average r̄ ← λ·r̄ + (1 − λ)·r, from 0.
    Discounted {
        /// The current r̄.
        value: f32,
        /// λ.
        factor: f32,
    },
}

impl Expectation {
    /// The discount λ of [`Expectation::Discounted`] matched to a window of `window`
    /// trials: an exponential average's mean age λ/(1 − λ) equals the window's
    /// (N − 1)/2, so λ = (N − 1)/(N + 1) (800 trials: λ = 0.9975, a time constant of
    /// ≈ 400 trials).
    pub fn discount_for_window(window: usize) -> f32 {
        let n = window.max(1) as f64;
        ((n - 1.0) / (n + 1.0)) as f32
    }

    /// The expectation this trial's `reward` is judged against, without changing
    /// anything; `Err` for a reward a window refuses (not finite, or beyond
    /// ±[`MAX_ABS_REWARD`](ssrl_nostd::MAX_ABS_REWARD)). `None` for
    /// [`WindowBefore`](Self::WindowBefore), which the learner's own `end_trial` serves.
    pub fn expected(&self, reward: f32) -> Result<Option<f32>, Error> {
        Ok(Some(match self {
            Expectation::WindowBefore => return Ok(None),
            Expectation::WindowAfter(window) => window.mean_after(reward)?,
            Expectation::AllPrevious { sum, count } => {
                if *count == 0 {
                    0.0
                } else {
                    (*sum / *count as f64) as f32
                }
            }
            Expectation::Last(value) | Expectation::Discounted { value, .. } => *value,
        }))
    }

    /// Takes `reward` in once the update was made (checked before by
    /// [`expected`](Self::expected) or by the learner).
    fn record(&mut self, reward: f32) {
        match self {
            Expectation::WindowBefore => {}
            Expectation::WindowAfter(window) => {
                // Cannot fail: the learner accepted `reward`, as a window does.
                let _ = window.push(reward);
            }
            Expectation::AllPrevious { sum, count } => {
                *sum += f64::from(reward);
                *count += 1;
            }
            Expectation::Last(value) => *value = reward,
            Expectation::Discounted { value, factor } => {
                *value = *factor * *value + (1.0 - *factor) * reward;
            }
        }
    }
}

/// The paper's learner with a variant's expectation and options.
#[derive(Clone, Debug)]
pub struct VariantLearner {
    /// The learner (its own window serves [`Expectation::WindowBefore`] only).
    pub learner: Box<HostLearner>,
    /// Where r̄ comes from.
    pub expectation: Expectation,
    /// What it does to σ after each update.
    pub exploration: ExplorationState,
}

impl Controller<PAPER_INPUTS, PAPER_OUTPUTS> for VariantLearner {
    fn begin_trial<R: Rng + ?Sized>(&mut self, rng: &mut R) {
        self.learner.begin_trial(rng);
    }

    fn step<
        X: Inputs<PAPER_INPUTS> + ?Sized,
        R: Rng + ?Sized,
        Obs: StepObserver<PAPER_INPUTS, PAPER_OUTPUTS>,
    >(
        &mut self,
        inputs: &X,
        rng: &mut R,
        observer: &mut Obs,
    ) -> [f32; PAPER_OUTPUTS] {
        self.learner.step(inputs, rng, observer)
    }

    /// The update with the variant's r̄; a refused reward (or update) changes nothing,
    /// the expectation included.
    fn end_trial(&mut self, reward: f32) -> Result<TrialReport, Error> {
        let report = match self.expectation.expected(reward)? {
            None => self.learner.end_trial(reward)?,
            Some(expected) => self.learner.learn(reward, expected)?,
        };
        self.expectation.record(reward);
        // The learner accepted `reward`: a number within its range. σ raised last, as
        // a change between trials.
        self.exploration.after_update(reward, &mut self.learner)?;
        Ok(report)
    }
}

/// What a variant changes from the paper's learner.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Variant {
    /// Where r̄ comes from.
    pub expectation: ExpectationKind,
    /// The σ eligibility.
    pub sigma_eligibility: SigmaEligibility,
    /// The bound of every |μ| (∞: the paper's unbounded μ).
    pub mu_limit: f32,
    /// What it does to σ after each update (`crate::exploration`).
    pub exploration: Exploration,
}

/// [`Expectation`] without its state: what a condition names.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ExpectationKind {
    /// See [`Expectation::WindowBefore`].
    WindowBefore,
    /// See [`Expectation::WindowAfter`].
    WindowAfter,
    /// See [`Expectation::AllPrevious`].
    AllPrevious,
    /// See [`Expectation::Last`].
    Last,
    /// See [`Expectation::Discounted`], λ from [`Expectation::discount_for_window`].
    Discounted,
}

/// The μ bound of the bounded-μ variants: the magnitude the means start within
/// (μ₀ ~ U[0, 1)). A mean at the bound under full exploration (σ_max = 1) still
/// draws the opposite sign with probability Φ(−1) ≈ 16 %, so no saturated spin can
/// hold forever, while one synapse alone still reaches tanh(1) ≈ 76 % of full speed.
pub const MU_LIMIT: f32 = 1.0;

impl Variant {
    /// The paper's learner.
    pub const PAPER: Variant = Variant {
        expectation: ExpectationKind::WindowBefore,
        sigma_eligibility: SigmaEligibility::Paper,
        mu_limit: f32::INFINITY,
        exploration: Exploration::Paper,
    };

    /// Builds the lifetime's learner: μ drawn as the paper's learner draws it, the
    /// window (for the window expectations) of `build.window` trials. A start snapshot
    /// (`learner.start`) is the paper learner's and is refused here.
    pub fn build(&self, build: &Build, rng: &mut DefaultRng) -> Result<VariantLearner, Error> {
        if build.start.is_some() {
            return Err(Error::InvalidSynapses);
        }
        let own_window = match self.expectation {
            ExpectationKind::WindowBefore => build.window,
            _ => 1,
        };
        let options = LearnerOptions {
            config: build.config,
            window: Some(own_window),
            sigma_eligibility: self.sigma_eligibility,
            mu_limit: self.mu_limit,
        };
        let learner = Box::new(HostLearner::new(options, rng)?);
        let expectation = match self.expectation {
            ExpectationKind::WindowBefore => Expectation::WindowBefore,
            ExpectationKind::WindowAfter => {
                Expectation::WindowAfter(Box::new(RewardWindow::with_len(build.window)?))
            }
            ExpectationKind::AllPrevious => Expectation::AllPrevious { sum: 0.0, count: 0 },
            ExpectationKind::Last => Expectation::Last(0.0),
            ExpectationKind::Discounted => Expectation::Discounted {
                value: 0.0,
                factor: Expectation::discount_for_window(build.window),
            },
        };
        Ok(VariantLearner {
            learner,
            expectation,
            exploration: ExplorationState::new(self.exploration, build.window),
        })
    }
}

#[cfg(test)]
mod tests {
    use rand_core::SeedableRng;
    use ssrl_nostd::Config;

    use super::*;
    use crate::controller::Boxed;

    /// Runs `test` on a thread with a large stack: a test build moves the 400 KB
    /// host learners and windows through stack temporaries that an optimised build
    /// writes in place.
    fn on_a_large_stack(test: fn()) {
        std::thread::Builder::new()
            .stack_size(64 << 20)
            .spawn(test)
            .unwrap()
            .join()
            .unwrap();
    }

    fn build(window: usize) -> Build {
        Build {
            config: Config::PAPER,
            window,
            start: None,
        }
    }

    #[test]
    fn the_expectations_follow_their_definitions() {
        let mut all = Expectation::AllPrevious { sum: 0.0, count: 0 };
        let mut last = Expectation::Last(0.0);
        let mut discounted = Expectation::Discounted {
            value: 0.0,
            factor: 0.5,
        };
        let mut after = Expectation::WindowAfter(Box::new(RewardWindow::with_len(2).unwrap()));
        // Before any trial: 0 for all but the window after the push, (0 + r)/2.
        assert_eq!(all.expected(1.0), Ok(Some(0.0)));
        assert_eq!(last.expected(1.0), Ok(Some(0.0)));
        assert_eq!(discounted.expected(1.0), Ok(Some(0.0)));
        assert_eq!(after.expected(1.0), Ok(Some(0.5)));
        for r in [1.0, 0.5, -0.25] {
            for e in [&mut all, &mut last, &mut discounted, &mut after] {
                e.record(r);
            }
        }
        // By hand: (1 + 0.5 − 0.25)/3; −0.25; λ = ½: 0 → 0.5 → 0.5 → 0.125; the window
        // of 2 holds [0.5, −0.25] and 0.9 pushes 0.5 out.
        assert_eq!(all.expected(0.9), Ok(Some((1.25f64 / 3.0) as f32)));
        assert_eq!(last.expected(0.9), Ok(Some(-0.25)));
        assert_eq!(discounted.expected(0.9), Ok(Some(0.125)));
        assert_eq!(after.expected(0.9), Ok(Some((-0.25 + 0.9) / 2.0)));
        assert!(after.expected(f32::NAN).is_err());
    }

    #[test]
    fn the_discount_matches_the_windows_mean_age() {
        assert_eq!(Expectation::discount_for_window(800), 799.0 / 801.0);
        assert_eq!(Expectation::discount_for_window(1), 0.0);
        let lambda = f64::from(Expectation::discount_for_window(800));
        assert!((lambda / (1.0 - lambda) - 399.5).abs() < 0.1);
    }

    /// Runs `trials` short trials of a controller on a fixed input script; returns the
    /// outputs of every step and the reports.
    fn run<C: Controller<PAPER_INPUTS, PAPER_OUTPUTS>>(
        controller: &mut C,
        trials: u32,
        seed: u64,
    ) -> Vec<[u32; 2]> {
        let mut rng = DefaultRng::seed_from_u64(seed);
        let mut seen = Vec::new();
        for t in 0..trials {
            controller.begin_trial(&mut rng);
            for s in 0..7u32 {
                let mut x = [false; PAPER_INPUTS];
                x[PAPER_INPUTS - 1] = true;
                x[((t * 7 + s) % 18) as usize] = true;
                let out = controller.step(&x, &mut rng, &mut ());
                seen.push([out[0].to_bits(), out[1].to_bits()]);
            }
            let reward = if t % 3 == 0 {
                -0.25
            } else {
                0.1 * (t % 7) as f32
            };
            controller.end_trial(reward).unwrap();
        }
        seen
    }

    #[test]
    fn the_window_before_variant_is_the_papers_learner_bit_for_bit() {
        on_a_large_stack(the_window_before_variant_is_the_papers_learner_bit_for_bit_body);
    }

    /// The paper's learner with a window of `window` trials, μ drawn from `seed`.
    fn paper_learner(window: usize, seed: u64) -> Boxed<HostLearner> {
        let options = LearnerOptions {
            window: Some(window),
            ..Config::PAPER.into()
        };
        let learner = HostLearner::new(options, &mut DefaultRng::seed_from_u64(seed));
        Boxed(Box::new(learner.unwrap()))
    }

    fn the_window_before_variant_is_the_papers_learner_bit_for_bit_body() {
        let mut paper = paper_learner(10, 5);
        let mut rng = DefaultRng::seed_from_u64(5);
        let mut variant = Variant::PAPER.build(&build(10), &mut rng).unwrap();
        assert_eq!(run(&mut paper, 40, 9), run(&mut variant, 40, 9));
        // And one that learns from another r̄ does diverge.
        let mut rng = DefaultRng::seed_from_u64(5);
        let last = Variant {
            expectation: ExpectationKind::Last,
            ..Variant::PAPER
        };
        let mut other = last.build(&build(10), &mut rng).unwrap();
        let mut paper = paper_learner(10, 5);
        assert_ne!(run(&mut paper, 40, 9), run(&mut other, 40, 9));
    }

    #[test]
    fn a_refused_reward_changes_no_variant() {
        on_a_large_stack(a_refused_reward_changes_no_variant_body);
    }

    fn a_refused_reward_changes_no_variant_body() {
        for kind in [
            ExpectationKind::WindowBefore,
            ExpectationKind::WindowAfter,
            ExpectationKind::AllPrevious,
            ExpectationKind::Last,
            ExpectationKind::Discounted,
        ] {
            let variant = Variant {
                expectation: kind,
                sigma_eligibility: SigmaEligibility::ZeroMean,
                mu_limit: MU_LIMIT,
                exploration: Exploration::REEXPAND,
            };
            // Twins built alike (a clone would pass 400 KB learners through the stack).
            let mut a = variant
                .build(&build(10), &mut DefaultRng::seed_from_u64(2))
                .unwrap();
            let mut b = variant
                .build(&build(10), &mut DefaultRng::seed_from_u64(2))
                .unwrap();
            run(&mut a, 5, 3);
            run(&mut b, 5, 3);
            for bad in [f32::NAN, f32::INFINITY, 2.0e6] {
                assert!(a.end_trial(bad).is_err(), "{kind:?} took {bad}");
            }
            // Same future as the twin that never saw the bad rewards.
            assert_eq!(run(&mut a, 10, 4), run(&mut b, 10, 4), "{kind:?}");
        }
    }

    #[test]
    fn a_start_snapshot_is_refused_by_a_variant() {
        let start = Build {
            start: Some(&[]),
            ..build(10)
        };
        let mut rng = DefaultRng::seed_from_u64(1);
        assert_eq!(
            Variant::PAPER.build(&start, &mut rng).err(),
            Some(Error::InvalidSynapses)
        );
    }
}
