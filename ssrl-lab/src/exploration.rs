//! Exploration that comes back when the world changes (issue 24; `docs/beyond.md`).
//!
//! The paper's σ only shrinks once the learner has found a path: Eq. 7's mean is
//! −0.2σ, so σ falls to its floor within a few hundred trials (`docs/dynamics.md`),
//! and when the lights swap at the lifetime's midpoint the learner repeats its old
//! path with little noise left to find the new one. A variant's [`Exploration`] acts
//! after each update, through one primitive of the learner,
//! [`Learner::raise_sigma`](ssrl_nostd::Learner::raise_sigma): it raises σ, never
//! lowers it, and touches nothing else.
//!
//! Both rules watch the rewards through two exponential averages of their own, so
//! they work alike whatever r̄ the variant learns from: a short one
//! ([`SHORT_TRIALS`] trials) and a long one (the reward window's mean age). Both
//! averages start at 0 and are divided by 1 − λᵗ (the weight their t rewards carry),
//! so neither is biased towards 0 early. Neither rule acts in the first window of the
//! lifetime, while the learner is still finding its first path.
//!
//! The parameters are fixed here, chosen from the mechanism, not tuned on any seed:
//! the drop is about 2.5 standard deviations of a 50-trial mean of this task's
//! rewards (a reward's sd is about 0.3); the level is halfway between the floor and
//! the paper's σ at the start (0.9); the gain makes a shortfall of 0.1 from the best
//! long average a floor of 0.2. Which rule, with which r̄ and μ bound, was chosen on
//! the training seeds (`docs/beyond.md`).

use ssrl_nostd::Error;

use crate::controller::HostLearner;

/// The short average's time constant, trials.
pub const SHORT_TRIALS: f32 = 50.0;
/// [`Exploration::Reexpand`]'s drop of the short average below the long one.
pub const REEXPAND_DROP: f32 = 0.1;
/// [`Exploration::Reexpand`]'s level σ is raised to.
pub const REEXPAND_LEVEL: f32 = 0.5;
/// [`Exploration::AdaptiveFloor`]'s gain.
pub const FLOOR_GAIN: f32 = 2.0;

/// What a variant does to σ after each update.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Exploration {
    /// The paper's: σ moves only by Eq. 6.
    Paper,
    /// A change detector: when the short average of the rewards falls `drop` below
    /// the long one, every σ is raised to at least `level`; then no second raise for
    /// a window's length of trials.
    Reexpand {
        /// How far below the long average the short one must fall.
        drop: f32,
        /// The σ every synapse gets at least.
        level: f32,
    },
    /// A floor under σ that follows the long average's shortfall from its best so
    /// far: floor = `gain` · (best − long), raised to after every update (σ's own
    /// floor, `sigma_min`, below it).
    AdaptiveFloor {
        /// σ per unit of reward lost.
        gain: f32,
    },
}

impl Exploration {
    /// [`Exploration::Reexpand`] with the module's parameters.
    pub const REEXPAND: Exploration = Exploration::Reexpand {
        drop: REEXPAND_DROP,
        level: REEXPAND_LEVEL,
    };
    /// [`Exploration::AdaptiveFloor`] with the module's gain.
    pub const ADAPTIVE_FLOOR: Exploration = Exploration::AdaptiveFloor { gain: FLOOR_GAIN };
}

/// An exponential average from 0, divided by the weight its values carry.
#[derive(Clone, Copy, Debug)]
struct Average {
    factor: f32,
    value: f32,
    weight: f32,
}

impl Average {
    fn with_mean_age(trials: f32) -> Average {
        // Mean age λ/(1 − λ) = trials (0: the last reward alone).
        Average {
            factor: trials / (trials + 1.0),
            value: 0.0,
            weight: 0.0,
        }
    }

    fn push(&mut self, reward: f32) {
        self.value = self.factor * self.value + (1.0 - self.factor) * reward;
        self.weight = self.factor * self.weight + (1.0 - self.factor);
    }

    fn mean(&self) -> f32 {
        if self.weight > 0.0 {
            self.value / self.weight
        } else {
            0.0
        }
    }
}

/// An [`Exploration`] rule with what it has seen of the lifetime.
#[derive(Clone, Debug)]
pub struct ExplorationState {
    rule: Exploration,
    short: Average,
    long: Average,
    best_long: f32,
    trials: u32,
    window: u32,
    quiet_until: u32,
    raises: u32,
}

impl ExplorationState {
    /// A lifetime's rule for a reward window of `window` trials.
    pub fn new(rule: Exploration, window: usize) -> ExplorationState {
        let window = u32::try_from(window).unwrap_or(u32::MAX).max(1);
        ExplorationState {
            rule,
            short: Average::with_mean_age(SHORT_TRIALS),
            // The window's mean age, (N − 1)/2: λ = (N − 1)/(N + 1), as the
            // discounted expectation's.
            long: Average::with_mean_age((window - 1) as f32 / 2.0),
            best_long: f32::NEG_INFINITY,
            trials: 0,
            window,
            quiet_until: window,
            raises: 0,
        }
    }

    /// How many times [`Exploration::Reexpand`] has raised σ.
    pub fn raises(&self) -> u32 {
        self.raises
    }

    /// Takes in a reward the learner has just learned from (so it is a number the
    /// learner accepted) and raises σ as the rule says.
    pub fn after_update(&mut self, reward: f32, learner: &mut HostLearner) -> Result<(), Error> {
        if self.rule == Exploration::Paper {
            return Ok(());
        }
        self.short.push(reward);
        self.long.push(reward);
        self.trials = self.trials.saturating_add(1);
        if self.trials < self.window {
            return Ok(());
        }
        let long = self.long.mean();
        self.best_long = self.best_long.max(long);
        match self.rule {
            Exploration::Paper => Ok(()),
            Exploration::Reexpand { drop, level } => {
                if self.trials >= self.quiet_until && self.short.mean() < long - drop {
                    self.quiet_until = self.trials.saturating_add(self.window);
                    self.raises += 1;
                    learner.raise_sigma(level)
                } else {
                    Ok(())
                }
            }
            Exploration::AdaptiveFloor { gain } => {
                learner.raise_sigma(gain * (self.best_long - long).max(0.0))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use rand_core::SeedableRng;
    use ssrl_nostd::{Config, DefaultRng, LearnerOptions};

    use super::*;

    fn learner() -> Box<HostLearner> {
        let options = LearnerOptions {
            window: Some(10),
            ..Config::PAPER.into()
        };
        Box::new(HostLearner::new(options, &mut DefaultRng::seed_from_u64(1)).unwrap())
    }

    #[test]
    fn averages_are_unbiased_from_the_first_reward() {
        let mut average = Average::with_mean_age(50.0);
        average.push(0.4);
        assert!((average.mean() - 0.4).abs() < 1e-6);
        for _ in 0..1000 {
            average.push(0.2);
        }
        assert!((average.mean() - 0.2).abs() < 1e-4);
    }

    #[test]
    fn reexpand_raises_sigma_once_after_a_drop_and_not_in_the_first_window() {
        let mut l = learner();
        let rule = Exploration::Reexpand {
            drop: 0.1,
            level: 0.95,
        };
        let mut state = ExplorationState::new(rule, 800);
        // A drop inside the first window (trials 200-399) does nothing.
        for t in 0..800 {
            let r = if (200..400).contains(&t) { 0.0 } else { 0.5 };
            state.after_update(r, &mut l).unwrap();
        }
        assert_eq!(state.raises(), 0);
        assert!(l.sigma().iter().all(|&s| s == 0.9), "σ_init untouched");
        // Steady rewards: no raise.
        for _ in 0..2000 {
            state.after_update(0.5, &mut l).unwrap();
        }
        assert_eq!(state.raises(), 0);
        // The world changes: rewards fall by 0.3. One raise, then quiet for a window.
        for _ in 0..60 {
            state.after_update(0.2, &mut l).unwrap();
        }
        assert_eq!(state.raises(), 1);
        assert!(l.sigma().iter().all(|&s| s == 0.95));
        for _ in 0..600 {
            state.after_update(0.0, &mut l).unwrap();
        }
        assert_eq!(state.raises(), 1, "quiet for a window after a raise");
        // A window later it may raise again: the rewards are still below.
        for _ in 0..300 {
            state.after_update(-0.25, &mut l).unwrap();
        }
        assert_eq!(state.raises(), 2);
    }

    #[test]
    fn the_adaptive_floor_follows_the_shortfall_from_the_best() {
        let mut l = learner();
        let mut state = ExplorationState::new(Exploration::AdaptiveFloor { gain: 2.0 }, 10);
        for _ in 0..2000 {
            state.after_update(0.5, &mut l).unwrap();
        }
        // No shortfall: σ_init stays.
        assert!(l.sigma().iter().all(|&s| s == 0.9));
        for _ in 0..5000 {
            state.after_update(0.0, &mut l).unwrap();
        }
        // Best 0.5, now 0: floor 1.0 = sigma_max.
        assert!(l.sigma().iter().all(|&s| s == 1.0));
    }

    #[test]
    fn the_papers_rule_touches_nothing() {
        let mut l = learner();
        let before = *l.sigma();
        let mut state = ExplorationState::new(Exploration::Paper, 10);
        for t in 0..500 {
            state
                .after_update(if t < 250 { 1.0 } else { -1.0 }, &mut l)
                .unwrap();
        }
        assert_eq!(l.sigma(), &before);
    }
}
