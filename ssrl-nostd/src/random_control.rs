//! The paper's control condition: a stochastic-synapse network that never learns.

use rand_core::Rng;

use crate::controller::check_reward;
use crate::network::forward;
use crate::{
    Config, Controller, Error, Inputs, StepObserver, StepRecord, Synapses, TrialReport, gaussian,
};

/// Draws μ ~ U[`mu_init_min`, `mu_init_max`) and σ ~ U[`sigma_min`, `sigma_max`) anew at
/// the start of *every* trial, then draws its weights each step exactly as the
/// learner does (the active inputs' synapses, see [`network`](crate::network)), with no
/// learning (paper §III-C).
///
/// ```
/// use ssrl_nostd::rand_core::SeedableRng;
/// use ssrl_nostd::{Config, Controller, DefaultRng};
/// use ssrl_nostd::paper::PaperRandomControl;
///
/// let mut rng = DefaultRng::seed_from_u64(3);
/// let mut control = PaperRandomControl::new(Config::PAPER)?;
/// control.begin_trial(&mut rng);
/// let first = *control.mu();
/// control.end_trial(-0.25)?;
/// control.begin_trial(&mut rng);
/// assert_ne!(first, *control.mu());
/// # Ok::<(), ssrl_nostd::Error>(())
/// ```
#[derive(Clone, Debug)]
pub struct RandomControl<const I: usize, const O: usize> {
    config: Config,
    mu: Synapses<I, O>,
    sigma: Synapses<I, O>,
}

impl<const I: usize, const O: usize> RandomControl<I, O> {
    /// A random control; its parameters are drawn by [`Controller::begin_trial`].
    /// Until then μ = 0 and σ = `sigma_max`.
    pub fn new(config: Config) -> Result<Self, Error> {
        config.validate()?;
        Ok(RandomControl {
            config,
            mu: Synapses::splat(0.0),
            sigma: Synapses::splat(config.sigma_max),
        })
    }

    /// The weight means of the trial under way.
    pub fn mu(&self) -> &Synapses<I, O> {
        &self.mu
    }
    /// The weight standard deviations of the trial under way.
    pub fn sigma(&self) -> &Synapses<I, O> {
        &self.sigma
    }
    /// The parameters.
    pub fn config(&self) -> &Config {
        &self.config
    }
}

impl<const I: usize, const O: usize> Controller<I, O> for RandomControl<I, O> {
    /// Redraws every μ, then every σ (each column by column).
    fn begin_trial<R: Rng + ?Sized>(&mut self, rng: &mut R) {
        let c = self.config;
        for m in self.mu.iter_mut() {
            *m = gaussian::uniform_in(rng, c.mu_init_min, c.mu_init_max);
        }
        for s in self.sigma.iter_mut() {
            *s = gaussian::uniform_in(rng, c.sigma_min, c.sigma_max);
        }
    }

    fn step<X: Inputs<I> + ?Sized, R: Rng + ?Sized, Obs: StepObserver<I, O>>(
        &mut self,
        inputs: &X,
        rng: &mut R,
        observer: &mut Obs,
    ) -> [f32; O] {
        // The drawn weights, for the observer (dead code for `()`, removed).
        let mut drawn = Synapses::<I, O>::splat(0.0);
        let outputs = forward(&self.mu, &self.sigma, inputs, rng, |i, w| {
            for (column, &w) in drawn.columns_mut().iter_mut().zip(w) {
                column[i] = w;
            }
        });
        observer.observe(&StepRecord::new(&inputs.values(), &drawn, &outputs));
        outputs
    }

    /// Checks the reward; there is nothing to learn.
    fn end_trial(&mut self, reward: f32) -> Result<TrialReport, Error> {
        check_reward(reward)?;
        Ok(TrialReport {
            expected_reward: None,
        })
    }
}
