//! The per-unit stochastic learners SSRL is set against (issue 9, part 2;
//! `docs/variants.md`): Gullapalli's stochastic real-valued units ([`Srv`]) and
//! Williams' REINFORCE with a baseline ([`Reinforce`]), host-only, on the paper's
//! 19 × 2 network, each a named condition (an entry of the conditions table, above).
//!
//! Both put the noise on the *output units*, not on the synapses: unit j computes a
//! mean μ_j = Σ_i w_ij x_i, draws its activation a_j ~ N(μ_j, σ_j), and drives its
//! wheel with tanh(a_j) (the same squashing the SSRL network applies to its sum, so
//! the three learners command the same range [−1, 1]). The eligibilities are taken
//! with respect to a_j, before the tanh, which is what the Gaussian's density is of.
//!
//! The task gives one reward per trial, so both adapt episodically: during a trial they
//! accumulate the paper's discounted trace e ← d·e + (per-step eligibility), at its end
//! they make one update from the trial's reward. They are built from a [`Build`]: the
//! parameters their condition owns (its entry in the conditions table, or the
//! experiment file's `[condition.srv]` / `[condition.reinforce]`), so a sweep over
//! `condition.srv.eta_mu` searches them (`experiments/baselines.toml` says which
//! values were chosen and how):
//!
//! | parameter | [`Srv`] | [`Reinforce`] |
//! |---|---|---|
//! | `eta_mu` | α, the rate of the mean weights w | α |
//! | `eta_sigma` | ρ, the rate of the reward-estimate weights v | — |
//! | `discount_mu` | d, the trace discount | d |
//! | `sigma_min`, `sigma_max` | σ's bounds | — |
//! | `sigma_init` | — | the fixed σ |
//! | `mu_init_min`, `mu_init_max` | w's initial range | w's initial range |
//! | `window` | — | the baseline's window |

use rand_core::Rng;
use ssrl_nostd::Inputs;
use ssrl_nostd::gaussian;
use ssrl_nostd::network::StepObserver;
use ssrl_nostd::paper::vision::{PAPER_INPUTS, PAPER_OUTPUTS};
use ssrl_nostd::{
    Config, Controller, DefaultRng, Error, MAX_ABS_REWARD, RewardWindow, StepRecord, Synapses,
    TrialReport,
};

use crate::controller::{Build, HOST_WINDOW_CAPACITY};

/// One weight per synapse, column j feeding output unit j.
type Weights<const I: usize, const O: usize> = [[f32; I]; O];

/// The reward checks every controller makes (`ssrl_nostd`'s own are crate-private):
/// not finite or beyond ±[`MAX_ABS_REWARD`] is refused.
fn check_reward(reward: f32) -> Result<(), Error> {
    if !reward.is_finite() {
        Err(Error::NonFiniteReward)
    } else if reward.abs() > MAX_ABS_REWARD {
        Err(Error::RewardOutOfRange)
    } else {
        Ok(())
    }
}

/// Σ_i w_i x_i over the active inputs.
fn dot<const I: usize>(weights: &[f32; I], inputs: &[f32; I]) -> f32 {
    weights
        .iter()
        .zip(inputs)
        .filter(|(_, x)| **x != 0.0)
        .map(|(w, x)| w * x)
        .sum()
}

/// e ← d·e + g·x for every synapse of `column`.
fn accumulate<const I: usize>(trace: &mut [f32; I], discount: f32, gain: f32, inputs: &[f32; I]) {
    for (e, &x) in trace.iter_mut().zip(inputs) {
        *e = discount * *e + if x != 0.0 { gain * x } else { 0.0 };
    }
}

/// `weights + rate·δ_j·trace` for every synapse, or `Err` if any result is not finite
/// (nothing is written: the caller keeps its weights).
fn updated<const I: usize, const O: usize>(
    weights: &Weights<I, O>,
    rate: f32,
    surprise: [f32; O],
    trace: &Weights<I, O>,
) -> Result<Weights<I, O>, Error> {
    let mut next = *weights;
    for j in 0..O {
        for i in 0..I {
            next[j][i] += rate * surprise[j] * trace[j][i];
            if !next[j][i].is_finite() {
                return Err(Error::NonFiniteUpdate);
            }
        }
    }
    Ok(next)
}

/// The initial mean weights: every w ~ U[mu_init_min, mu_init_max), as the paper's
/// learner draws its μ.
fn initial_weights<const I: usize, const O: usize>(
    config: &Config,
    rng: &mut DefaultRng,
) -> Weights<I, O> {
    let mut w = [[0.0; I]; O];
    for column in &mut w {
        for weight in column.iter_mut() {
            *weight = gaussian::uniform_in(rng, config.mu_init_min, config.mu_init_max);
        }
    }
    w
}

/// Shows `observer` a step: the weights used are the (deterministic) mean weights, the
/// activations the commanded outputs.
fn observe<const I: usize, const O: usize, Obs: StepObserver<I, O>>(
    observer: &mut Obs,
    inputs: &[f32; I],
    weights: &Weights<I, O>,
    outputs: &[f32; O],
) {
    let used = Synapses::from_columns(*weights);
    observer.observe(&StepRecord::new(inputs, &used, outputs));
}

/// Gullapalli's stochastic real-valued (SRV) units (V. Gullapalli, "A stochastic
/// reinforcement learning algorithm for learning real-valued functions", Neural
/// Networks 3:671–692, 1990, doi:10.1016/0893-6080(90)90056-Q), adapted to one reward
/// per trial.
///
/// Per output unit j and step: μ_j = Σ_i w_ij x_i, the reward estimate
/// r̂_j = Σ_i v_ij x_i, σ_j = s(r̂_j), a_j ~ N(μ_j, σ_j), output tanh(a_j). The
/// original updates after every input pattern, Δw = α(r − r̂)·(a − μ)/σ·x and
/// Δv = ρ(r − r̂)·x (the form issue 9 states; the paper's abstract was checked, not
/// its equations' text); here the per-step factors are summed over the trial in the paper's
/// discounted traces e_ij ← d·e_ij + (a_j − μ_j)/σ_j·x_i and f_ij ← d·f_ij + x_i, and at
/// the trial's end, with its reward r,
///
/// Δw_ij = α (r − r̂_j,trial) e_ij,  Δv_ij = ρ (r − r̂_j,trial) f_ij,
///
/// r̂_j,trial being the **mean of unit j's estimates r̂_j over the trial's steps** (0 for
/// a trial without steps, whose traces are zero anyway).
///
/// The exploration s(r̂) = clamp(σ_max·(1 − r̂), σ_min, σ_max): Gullapalli's σ shrinks
/// as the expected reward approaches the best possible; the task's rewards are in
/// [−0.25, 1] and 1 is the goal's, so σ = σ_max while the estimate is 0 or below (at the
/// start, v = 0) and reaches σ_min as it nears 1. See the module docs for which
/// experiment keys are α, ρ, d and the σ bounds.
#[derive(Clone, Debug, PartialEq)]
pub struct Srv<const I: usize = PAPER_INPUTS, const O: usize = PAPER_OUTPUTS> {
    /// w: the means' weights.
    mean_weights: Weights<I, O>,
    /// v: the reward estimate's weights (0 at the start).
    estimate_weights: Weights<I, O>,
    /// e: the means' trace over the trial.
    mean_trace: Weights<I, O>,
    /// f: the estimate's trace over the trial.
    estimate_trace: Weights<I, O>,
    /// Σ over the trial's steps of each unit's r̂_j.
    estimate_sum: [f32; O],
    /// The trial's steps so far.
    steps: u32,
    /// α.
    mean_rate: f32,
    /// ρ.
    estimate_rate: f32,
    /// d.
    discount: f32,
    /// σ_min.
    sigma_min: f32,
    /// σ_max.
    sigma_max: f32,
}

impl<const I: usize, const O: usize> Srv<I, O> {
    /// SRV units with w drawn from `rng` and the rates of `config` (module docs);
    /// `Err` for a config that does not validate.
    pub fn new(config: Config, rng: &mut DefaultRng) -> Result<Self, Error> {
        config.validate()?;
        Ok(Srv {
            mean_weights: initial_weights(&config, rng),
            estimate_weights: [[0.0; I]; O],
            mean_trace: [[0.0; I]; O],
            estimate_trace: [[0.0; I]; O],
            estimate_sum: [0.0; O],
            steps: 0,
            mean_rate: config.eta_mu,
            estimate_rate: config.eta_sigma,
            discount: config.discount_mu,
            sigma_min: config.sigma_min,
            sigma_max: config.sigma_max,
        })
    }

    /// s(r̂): the exploration for a reward estimate (type docs).
    pub fn sigma_for(&self, estimate: f32) -> f32 {
        (self.sigma_max * (1.0 - estimate)).clamp(self.sigma_min, self.sigma_max)
    }

    /// w, column j feeding output j.
    pub fn mean_weights(&self) -> &[[f32; I]; O] {
        &self.mean_weights
    }

    /// v, column j feeding output j's estimate.
    pub fn estimate_weights(&self) -> &[[f32; I]; O] {
        &self.estimate_weights
    }
}

impl<const I: usize, const O: usize> Controller<I, O> for Srv<I, O> {
    fn begin_trial<R: Rng + ?Sized>(&mut self, _rng: &mut R) {
        self.mean_trace = [[0.0; I]; O];
        self.estimate_trace = [[0.0; I]; O];
        self.estimate_sum = [0.0; O];
        self.steps = 0;
    }

    fn step<X: Inputs<I> + ?Sized, R: Rng + ?Sized, Obs: StepObserver<I, O>>(
        &mut self,
        inputs: &X,
        rng: &mut R,
        observer: &mut Obs,
    ) -> [f32; O] {
        // x_i as numbers; for binary inputs each product below is by 1 or skipped: the
        // same bits as before real-valued inputs existed.
        let inputs = &inputs.values();
        let mut outputs = [0.0; O];
        for (j, output) in outputs.iter_mut().enumerate() {
            let mean = dot(&self.mean_weights[j], inputs);
            let estimate = dot(&self.estimate_weights[j], inputs);
            let sigma = self.sigma_for(estimate);
            let z = gaussian::standard_normal(rng);
            // (a − μ)/σ is the draw z itself.
            let activation = mean + sigma * z;
            accumulate(&mut self.mean_trace[j], self.discount, z, inputs);
            accumulate(&mut self.estimate_trace[j], self.discount, 1.0, inputs);
            self.estimate_sum[j] += estimate;
            *output = ssrl_nostd::tanh::tanh(activation);
        }
        self.steps += 1;
        observe(observer, inputs, &self.mean_weights, &outputs);
        outputs
    }

    /// The update of the type docs; a refused reward or an update that would not be
    /// finite changes nothing.
    fn end_trial(&mut self, reward: f32) -> Result<TrialReport, Error> {
        check_reward(reward)?;
        let steps = self.steps.max(1) as f32;
        let trial_estimate = self.estimate_sum.map(|sum| sum / steps);
        let surprise = trial_estimate.map(|estimate| reward - estimate);
        let means = updated(
            &self.mean_weights,
            self.mean_rate,
            surprise,
            &self.mean_trace,
        )?;
        let estimates = updated(
            &self.estimate_weights,
            self.estimate_rate,
            surprise,
            &self.estimate_trace,
        )?;
        self.mean_weights = means;
        self.estimate_weights = estimates;
        // The report's r̄: the units' mean trial estimate.
        let expected = trial_estimate.iter().sum::<f32>() / O as f32;
        Ok(TrialReport {
            expected_reward: Some(expected),
        })
    }
}

/// Williams' REINFORCE with a reinforcement baseline (R. J. Williams, "Simple
/// statistical gradient-following algorithms for connectionist reinforcement
/// learning", Machine Learning 8:229–256, 1992), Gaussian units, episodic.
///
/// Per output unit j and step: μ_j = Σ_i w_ij x_i, a_j ~ N(μ_j, σ) with one **fixed**
/// σ = `learner.sigma_init` (the paper's 0.9: the exploration SSRL's synapses start
/// with), output tanh(a_j). The characteristic eligibility ∂ln π/∂w_ij =
/// (a_j − μ_j)/σ²·x_i is summed in the paper's discounted trace
/// e_ij ← d·e_ij + (a_j − μ_j)/σ²·x_i, and at the trial's end, with its reward r,
///
/// Δw_ij = α (r − b) e_ij,
///
/// the baseline b being the **mean of the window of the last `learner.window` rewards
/// taken before r enters it** (zeros at first): the paper's r̄, so that REINFORCE and
/// SSRL differ in where the noise is and in σ's adaptation, not in the expectation.
#[derive(Clone, Debug)]
pub struct Reinforce<const I: usize = PAPER_INPUTS, const O: usize = PAPER_OUTPUTS> {
    /// w.
    mean_weights: Weights<I, O>,
    /// e over the trial.
    trace: Weights<I, O>,
    /// The baseline's window of past rewards.
    baseline: Box<RewardWindow<HOST_WINDOW_CAPACITY>>,
    /// α.
    rate: f32,
    /// d.
    discount: f32,
    /// σ.
    sigma: f32,
}

impl<const I: usize, const O: usize> Reinforce<I, O> {
    /// REINFORCE units with w drawn from `rng`, the rates of `config` (module docs) and a
    /// baseline window of `window` trials; `Err` for a config or window that does not
    /// validate.
    pub fn new(config: Config, window: usize, rng: &mut DefaultRng) -> Result<Self, Error> {
        config.validate()?;
        let baseline = Box::new(RewardWindow::with_len(window)?);
        Ok(Reinforce {
            mean_weights: initial_weights(&config, rng),
            trace: [[0.0; I]; O],
            baseline,
            rate: config.eta_mu,
            discount: config.discount_mu,
            sigma: config.sigma_init,
        })
    }

    /// w, column j feeding output j.
    pub fn mean_weights(&self) -> &[[f32; I]; O] {
        &self.mean_weights
    }
}

impl<const I: usize, const O: usize> Controller<I, O> for Reinforce<I, O> {
    fn begin_trial<R: Rng + ?Sized>(&mut self, _rng: &mut R) {
        self.trace = [[0.0; I]; O];
    }

    fn step<X: Inputs<I> + ?Sized, R: Rng + ?Sized, Obs: StepObserver<I, O>>(
        &mut self,
        inputs: &X,
        rng: &mut R,
        observer: &mut Obs,
    ) -> [f32; O] {
        // x_i as numbers; for binary inputs each product below is by 1 or skipped: the
        // same bits as before real-valued inputs existed.
        let inputs = &inputs.values();
        let mut outputs = [0.0; O];
        for (j, output) in outputs.iter_mut().enumerate() {
            let mean = dot(&self.mean_weights[j], inputs);
            let z = gaussian::standard_normal(rng);
            let activation = mean + self.sigma * z;
            // (a − μ)/σ² = z/σ.
            accumulate(&mut self.trace[j], self.discount, z / self.sigma, inputs);
            *output = ssrl_nostd::tanh::tanh(activation);
        }
        observe(observer, inputs, &self.mean_weights, &outputs);
        outputs
    }

    /// The update of the type docs; a refused reward or an update that would not be
    /// finite changes nothing (the window included).
    fn end_trial(&mut self, reward: f32) -> Result<TrialReport, Error> {
        check_reward(reward)?;
        let baseline = self.baseline.mean();
        let next = updated(
            &self.mean_weights,
            self.rate,
            [reward - baseline; O],
            &self.trace,
        )?;
        // Cannot fail: `reward` passed the same check.
        self.baseline.push(reward)?;
        self.mean_weights = next;
        Ok(TrialReport {
            expected_reward: Some(baseline),
        })
    }
}

/// Builds the `srv` condition's controller. A start snapshot (`learner.start`) is the
/// SSRL learner's and is refused.
pub fn build_srv<const I: usize, const O: usize>(
    build: &Build,
    rng: &mut DefaultRng,
) -> Result<Srv<I, O>, Error> {
    if build.start.is_some() {
        return Err(Error::InvalidSynapses);
    }
    Srv::new(build.config, rng)
}

/// Builds the `reinforce` condition's controller, its baseline window of
/// `build.window` trials. A start snapshot is refused.
pub fn build_reinforce<const I: usize, const O: usize>(
    build: &Build,
    rng: &mut DefaultRng,
) -> Result<Reinforce<I, O>, Error> {
    if build.start.is_some() {
        return Err(Error::InvalidSynapses);
    }
    Reinforce::new(build.config, build.window, rng)
}

#[cfg(test)]
mod tests {
    use rand_core::SeedableRng;

    use super::*;

    const I: usize = PAPER_INPUTS;
    const O: usize = PAPER_OUTPUTS;

    /// Input 0 and the always-on input 18.
    fn inputs() -> [bool; I] {
        let mut x = [false; I];
        x[0] = true;
        x[I - 1] = true;
        x
    }

    fn config(eta_mu: f32, eta_sigma: f32) -> Config {
        Config {
            eta_mu,
            eta_sigma,
            ..Config::PAPER
        }
    }

    /// The two standard normals a step of two units draws from a generator seeded `seed`
    /// (unit 0 first), after `skip` such pairs.
    fn draws(seed: u64, skip: usize) -> [f32; 2] {
        let mut rng = DefaultRng::seed_from_u64(seed);
        for _ in 0..2 * skip {
            gaussian::standard_normal(&mut rng);
        }
        [
            gaussian::standard_normal(&mut rng),
            gaussian::standard_normal(&mut rng),
        ]
    }

    fn close(a: f32, b: f32) -> bool {
        (a - b).abs() <= 1e-6 * (1.0 + b.abs())
    }

    #[test]
    fn srv_follows_its_update_by_hand() {
        let mut srv: Srv = Srv::new(config(0.2, 0.1), &mut DefaultRng::seed_from_u64(1)).unwrap();
        srv.mean_weights = [[0.0; I]; O];
        srv.mean_weights[0][0] = 0.3;
        srv.mean_weights[1][I - 1] = -0.2;
        let x = inputs();
        let mut rng = DefaultRng::seed_from_u64(7);

        // Trial 1, one step: v = 0, so r̂ = 0, σ = σ_max = 1, a = μ + z.
        srv.begin_trial(&mut rng);
        let out = srv.step(&x, &mut rng, &mut ());
        let [z0, z1] = draws(7, 0);
        assert_eq!(out[0], ssrl_nostd::tanh::tanh(0.3 + z0));
        assert_eq!(out[1], ssrl_nostd::tanh::tanh(-0.2 + z1));
        srv.end_trial(0.5).unwrap();
        // Δw_ij = 0.2 · (0.5 − 0) · z_j at both active inputs; Δv_ij = 0.1 · 0.5 · 1.
        assert!(close(srv.mean_weights[0][0], 0.3 + 0.1 * z0));
        assert!(close(srv.mean_weights[0][I - 1], 0.1 * z0));
        assert!(close(srv.mean_weights[1][0], 0.1 * z1));
        assert!(close(srv.mean_weights[1][I - 1], -0.2 + 0.1 * z1));
        assert_eq!(
            srv.mean_weights[0][1], 0.0,
            "an inactive input's weight moved"
        );
        for j in 0..O {
            assert!(close(srv.estimate_weights[j][0], 0.05));
            assert!(close(srv.estimate_weights[j][I - 1], 0.05));
            assert_eq!(srv.estimate_weights[j][1], 0.0);
        }

        // Trial 2, two steps: r̂_j = 0.05 + 0.05 = 0.1, σ = 1 · (1 − 0.1) = 0.9 on both
        // steps; e = d·z(1) + z(2), f = d + 1 = 1.5 (d = 0.5); r̂_trial = 0.1.
        let w = srv.mean_weights;
        srv.begin_trial(&mut rng);
        srv.step(&x, &mut rng, &mut ());
        let out = srv.step(&x, &mut rng, &mut ());
        let [a0, a1] = draws(7, 1);
        let [b0, b1] = draws(7, 2);
        let mu0 = w[0][0] + w[0][I - 1];
        assert!(close(out[0], ssrl_nostd::tanh::tanh(mu0 + 0.9 * b0)));
        srv.end_trial(-0.25).unwrap();
        let surprise = -0.25 - 0.1;
        for (j, (first, second)) in [(a0, b0), (a1, b1)].into_iter().enumerate() {
            let e = 0.5 * first + second;
            for i in [0, I - 1] {
                assert!(close(srv.mean_weights[j][i], w[j][i] + 0.2 * surprise * e));
                assert!(close(
                    srv.estimate_weights[j][i],
                    0.05 + 0.1 * surprise * 1.5
                ));
            }
        }
    }

    #[test]
    fn srv_sigma_falls_with_the_estimate_within_its_bounds() {
        let srv: Srv = Srv::new(Config::PAPER, &mut DefaultRng::seed_from_u64(1)).unwrap();
        assert_eq!(srv.sigma_for(-0.25), 1.0);
        assert_eq!(srv.sigma_for(0.0), 1.0);
        assert_eq!(srv.sigma_for(0.5), 0.5);
        assert_eq!(srv.sigma_for(1.0), 0.05);
        assert_eq!(srv.sigma_for(3.0), 0.05);
    }

    #[test]
    fn reinforce_follows_its_update_by_hand() {
        let mut learner =
            Reinforce::new(config(0.2, 0.0), 2, &mut DefaultRng::seed_from_u64(1)).unwrap();
        learner.mean_weights = [[0.0; I]; O];
        learner.mean_weights[0][0] = 0.3;
        let x = inputs();
        let mut rng = DefaultRng::seed_from_u64(9);
        let sigma = Config::PAPER.sigma_init;

        // Trial 1, one step, b = 0 (an empty window): Δw = 0.2 · 1 · z/σ.
        learner.begin_trial(&mut rng);
        let out = learner.step(&x, &mut rng, &mut ());
        let [z0, z1] = draws(9, 0);
        assert_eq!(out[0], ssrl_nostd::tanh::tanh(0.3 + sigma * z0));
        let report = learner.end_trial(1.0).unwrap();
        assert_eq!(report.expected_reward, Some(0.0));
        assert!(close(learner.mean_weights[0][0], 0.3 + 0.2 * z0 / sigma));
        assert!(close(learner.mean_weights[1][I - 1], 0.2 * z1 / sigma));

        // Trial 2, two steps, b = (1 + 0)/2 over the window of 2: e = d·z(1)/σ + z(2)/σ.
        let w = learner.mean_weights;
        learner.begin_trial(&mut rng);
        learner.step(&x, &mut rng, &mut ());
        learner.step(&x, &mut rng, &mut ());
        let [a0, a1] = draws(9, 1);
        let [b0, b1] = draws(9, 2);
        let report = learner.end_trial(0.0).unwrap();
        assert_eq!(report.expected_reward, Some(0.5));
        for (j, (first, second)) in [(a0, b0), (a1, b1)].into_iter().enumerate() {
            let e = (0.5 * first + second) / sigma;
            for i in [0, I - 1] {
                assert!(close(learner.mean_weights[j][i], w[j][i] + 0.2 * -0.5 * e));
            }
            assert_eq!(learner.mean_weights[j][1], 0.0);
        }
    }

    /// Runs `trials` three-step trials; returns every output's bits.
    fn run<C: Controller<I, O>>(controller: &mut C, trials: u32, seed: u64) -> Vec<[u32; 2]> {
        let mut rng = DefaultRng::seed_from_u64(seed);
        let mut seen = Vec::new();
        for t in 0..trials {
            controller.begin_trial(&mut rng);
            for s in 0..3u32 {
                let mut x = [false; I];
                x[I - 1] = true;
                x[((t * 3 + s) % 18) as usize] = true;
                let out = controller.step(&x, &mut rng, &mut ());
                seen.push(out.map(f32::to_bits));
            }
            controller
                .end_trial(if t % 2 == 0 { -0.25 } else { 0.7 })
                .unwrap();
        }
        seen
    }

    #[test]
    fn a_refused_reward_changes_neither_baseline() {
        // The 400 KB window passes through the stack in a test build.
        std::thread::Builder::new()
            .stack_size(64 << 20)
            .spawn(|| {
                let mut srv: Srv =
                    Srv::new(Config::PAPER, &mut DefaultRng::seed_from_u64(3)).unwrap();
                let mut srv_twin = srv.clone();
                let mut reinforce =
                    Reinforce::new(Config::PAPER, 10, &mut DefaultRng::seed_from_u64(3)).unwrap();
                let mut reinforce_twin =
                    Reinforce::new(Config::PAPER, 10, &mut DefaultRng::seed_from_u64(3)).unwrap();
                run(&mut srv, 4, 5);
                run(&mut srv_twin, 4, 5);
                run(&mut reinforce, 4, 5);
                run(&mut reinforce_twin, 4, 5);
                let before = srv.clone();
                for bad in [f32::NAN, f32::INFINITY, -2.0e6] {
                    assert!(srv.end_trial(bad).is_err());
                    assert!(reinforce.end_trial(bad).is_err());
                }
                assert_eq!(srv, before);
                assert_eq!(run(&mut srv, 8, 6), run(&mut srv_twin, 8, 6));
                assert_eq!(run(&mut reinforce, 8, 6), run(&mut reinforce_twin, 8, 6));
            })
            .unwrap()
            .join()
            .unwrap();
    }

    #[test]
    fn an_update_that_would_not_be_finite_is_refused_and_changes_nothing() {
        let mut srv: Srv =
            Srv::new(config(f32::MAX, 0.0), &mut DefaultRng::seed_from_u64(3)).unwrap();
        let mut rng = DefaultRng::seed_from_u64(4);
        srv.begin_trial(&mut rng);
        srv.step(&inputs(), &mut rng, &mut ());
        let before = srv.clone();
        assert_eq!(srv.end_trial(1.0e6), Err(Error::NonFiniteUpdate));
        assert_eq!(srv, before);
    }

    #[test]
    fn a_start_snapshot_is_refused_by_both() {
        let build = Build {
            config: Config::PAPER,
            window: 10,
            start: Some(&[]),
        };
        let mut rng = DefaultRng::seed_from_u64(1);
        assert_eq!(
            build_srv::<I, O>(&build, &mut rng).err(),
            Some(Error::InvalidSynapses)
        );
        assert!(matches!(
            build_reinforce::<I, O>(&build, &mut rng),
            Err(Error::InvalidSynapses)
        ));
    }
}
