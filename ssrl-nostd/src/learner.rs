//! The SSRL learner (paper §II).

use core::num::{NonZeroU8, NonZeroU32};

use rand_core::Rng;

use crate::controller::check_reward;
use crate::error::ConfigField;
use crate::network;
use crate::{
    Config, Controller, Error, Inputs, RewardWindow, StepObserver, StepRecord, Synapses,
    TrialReport, gaussian,
};

mod decay;
use decay::Decay;

/// An SSRL learner over `I` inputs (bias included; binary, or real-valued in [−1, 1]),
/// `O` tanh outputs and a reward window of `W` trials.
///
/// Per step (Eq. 1, 2, 4, 7) it draws the weights of the active inputs' synapses (the
/// only ones that enter the outputs or the traces, see [`network`]),
/// computes the outputs and accumulates both discounted eligibility traces with
/// Ê ← d·Ê + e(t), which is exactly Σ_k e(k) d^(t−k) in O(1) memory. At the end of a
/// trial (Eq. 3, 5, 6) it moves μ and σ along the traces by (r − r̄), clamps σ, resets
/// the traces and pushes r into the window, whose mean r̄ is O(1).
///
/// **Traces without the per-step multiply.** When both discounts are the same power of
/// two (the paper's 0.5), an input's traces are brought up to date only when that input
/// is active again (or when they are read): n steps of Ê ← d·Ê are replayed at once,
/// bit for bit as the n separate multiplications would have rounded them (exact
/// scaling by 2^−pn while the result is normal; a replay of the n roundings once it is
/// subnormal). The result is bit-identical to multiplying every trace on every step,
/// which is what the learner does for any other discount. `tests/trace_property.rs`
/// checks that against a plain per-step reference, subnormal traces included.
///
/// ```
/// use ssrl_nostd::rand_core::SeedableRng;
/// use ssrl_nostd::{Config, DefaultRng};
/// use ssrl_nostd::paper::PaperLearner;
///
/// let mut rng = DefaultRng::seed_from_u64(1);
/// let mut learner = PaperLearner::new(Config::PAPER, &mut rng)?;
/// let mut inputs = [false; 19];
/// inputs[18] = true; // the bias
/// let [left, right] = learner.step(&inputs, &mut rng, &mut ());
/// assert!((-1.0..=1.0).contains(&left) && (-1.0..=1.0).contains(&right));
/// let report = learner.end_trial(0.45)?;
/// assert_eq!(report.expected_reward, Some(0.0)); // the window starts at zeros
/// assert!(learner.end_trial(f32::NAN).is_err()); // refused, nothing changed
/// # Ok::<(), ssrl_nostd::Error>(())
/// ```
#[derive(Clone, Debug)]
pub struct Learner<const I: usize, const O: usize, const W: usize> {
    config: Config,
    mu: Synapses<I, O>,
    sigma: Synapses<I, O>,
    /// The eligibility traces Ê_μ, Ê_σ of input i as they were when written, at decay
    /// time `stamp[i]` (decayed lazily since when the discounts are a power of two,
    /// else always up to date); unused, and stale, while `stamp[i]` = 0.
    /// [`trace_mu`](Self::trace_mu) and [`trace_sigma`](Self::trace_sigma) give the
    /// current values.
    trace_mu: Synapses<I, O>,
    trace_sigma: Synapses<I, O>,
    /// Decay time: 1 at the start of a trial, then p more per step in lazy mode
    /// (d = 2^−p) and 1 more in plain mode, so that p·n = `tau` − `stamp[i]` with no
    /// multiply and (`tau` − 1)/tick is the number of steps of the trial.
    tau: u32,
    /// The decay time at which each input's traces were last written, 0 if not in this
    /// trial.
    stamp: [u32; I],
    /// d_μ = d_σ = 2^−p with p ≥ 1: p, the lazy decay; 0, every trace multiplied on
    /// every step. Derived from `config`.
    shift: u8,
    /// Decay time per step: p in lazy mode, 1 in plain mode. Derived from `config`.
    /// Non-zero by type, so that dividing by it has no panic path on the target.
    tick: NonZeroU8,
    /// An upper bound of every |μ| (derived: max |μ| is always a valid value), for
    /// [`cannot_overflow`](Self::cannot_overflow).
    mu_bound: f32,
    window: RewardWindow<W>,
    trials: u32,
    /// k of the σ eligibility e_σ = |w − μ| − k·σ: 1 for the paper's Eq. 7, √(2/π) for
    /// [`SigmaEligibility::ZeroMean`]. An option of the learner, not of its lifetime:
    /// kept by [`restart`](Self::restart) and by a snapshot's restore.
    sigma_reference: f32,
    /// Every μ is clamped to [−limit, limit] by the update; ∞ for the paper (unbounded).
    /// An option like `sigma_reference`.
    mu_limit: f32,
}

/// The σ eligibility of one synapse, e_σ = |w − μ| − k·σ (Eq. 7 has k = 1).
///
/// Under w ~ N(μ, σ), E|w − μ| = σ·√(2/π) ≈ 0.80σ, so the paper's e_σ has mean
/// −0.20σ: every positive surprise shrinks σ on average, whatever the weights did.
/// [`ZeroMean`](Self::ZeroMean) takes k = √(2/π), so that E(e_σ) = 0 and σ moves only
/// with what the deviations did (`docs/variants.md`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum SigmaEligibility {
    /// The paper's Eq. 7: e_σ = |w − μ| − σ.
    #[default]
    Paper,
    /// e_σ = |w − μ| − σ·√(2/π), zero-mean under N(μ, σ).
    ZeroMean,
}

/// √(2/π), E|z| for z ~ N(0, 1).
pub const SQRT_2_OVER_PI: f32 = 0.797_884_6;

impl SigmaEligibility {
    /// k of e_σ = |w − μ| − k·σ.
    pub const fn reference(self) -> f32 {
        match self {
            SigmaEligibility::Paper => 1.0,
            SigmaEligibility::ZeroMean => SQRT_2_OVER_PI,
        }
    }
}

/// 2¹⁰⁰: the magnitude below which the end-of-trial bounds keep every sum finite.
const LIMIT: f32 = 1.267_650_6e30;

/// Everything a learner is configured by, checked once ([`validate`](Self::validate),
/// which every constructor calls before it changes anything): the parameters of Eq. 3–7,
/// the reward window's length and the two options beyond the paper. The default is
/// the paper's learner.
///
/// A [`Config`] alone is the paper's options with that config (`From<Config>`), so
/// `Learner::new(Config::PAPER, rng)` reads as before.
///
/// ```
/// use ssrl_nostd::learner::{LearnerOptions, SigmaEligibility};
/// use ssrl_nostd::paper::PaperLearner;
/// use ssrl_nostd::{ConfigField, DefaultRng, Error, TrialRng};
///
/// let mut rng = DefaultRng::lifetime_start(1);
/// let options = LearnerOptions {
///     window: Some(400), // a 2000-trial lifetime's 20 %
///     sigma_eligibility: SigmaEligibility::ZeroMean,
///     mu_limit: 2.0,
///     ..LearnerOptions::PAPER
/// };
/// let learner = PaperLearner::new(options, &mut rng)?;
/// assert_eq!((learner.window().len(), learner.mu_limit()), (400, 2.0));
/// assert_eq!(learner.options(), options);
/// let too_long = LearnerOptions { window: Some(801), ..options };
/// assert_eq!(
///     PaperLearner::new(too_long, &mut rng).err(),
///     Some(Error::InvalidConfig(ConfigField::WindowLength))
/// );
/// # Ok::<(), ssrl_nostd::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct LearnerOptions {
    /// η, the discounts, σ's bounds and start, μ's start (the paper's by default).
    pub config: Config,
    /// The reward window's length, 1..=W trials; `None` for all of W (the paper's
    /// learner: 800 of a 4000-trial lifetime, its capacity).
    pub window: Option<usize>,
    /// The σ eligibility (Eq. 7's by default).
    pub sigma_eligibility: SigmaEligibility,
    /// Every |μ| is clamped to this after each update; > 0, ∞ (the paper's, by
    /// default) for unbounded.
    pub mu_limit: f32,
}

impl LearnerOptions {
    /// The paper's learner: [`Config::PAPER`], a window of the whole capacity, Eq. 7,
    /// μ unbounded.
    pub const PAPER: LearnerOptions = LearnerOptions {
        config: Config::PAPER,
        window: None,
        sigma_eligibility: SigmaEligibility::Paper,
        mu_limit: f32::INFINITY,
    };

    /// Checks every field for a learner of window capacity `W`; the error names the
    /// first out of range (the config's fields first).
    pub fn validate<const W: usize>(&self) -> Result<(), Error> {
        self.config.validate()?;
        if !(1..=W).contains(&self.window_len::<W>()) {
            return Err(Error::InvalidConfig(ConfigField::WindowLength));
        }
        if self.mu_limit.is_nan() || self.mu_limit <= 0.0 {
            return Err(Error::InvalidConfig(ConfigField::MuLimit));
        }
        Ok(())
    }

    /// The window's length for capacity `W`.
    const fn window_len<const W: usize>(&self) -> usize {
        match self.window {
            Some(len) => len,
            None => W,
        }
    }
}

impl Default for LearnerOptions {
    fn default() -> Self {
        LearnerOptions::PAPER
    }
}

impl From<Config> for LearnerOptions {
    fn from(config: Config) -> Self {
        LearnerOptions {
            config,
            ..LearnerOptions::PAPER
        }
    }
}

impl<const I: usize, const O: usize, const W: usize> Learner<I, O, W> {
    /// A learner at the start of its lifetime: μ ~ U[`mu_init_min`, `mu_init_max`)
    /// (drawn column by column), σ = `sigma_init`, traces zero, an empty window; the
    /// options checked first ([`LearnerOptions`]: a [`Config`] alone is the paper's
    /// options with it).
    pub fn new<R: Rng + ?Sized>(
        options: impl Into<LearnerOptions>,
        rng: &mut R,
    ) -> Result<Self, Error> {
        let mut learner = Self::blank();
        learner.restart(options, rng)?;
        Ok(learner)
    }

    /// A learner with [`Config::PAPER`], every μ = 0, σ = σ₀, nothing learned;
    /// [`restart`](Self::restart) draws its μ to begin a lifetime.
    ///
    /// Being `const`, it can fill a `static` or a `MaybeUninit` slot in place, so on a
    /// microcontroller the ~3.9 KiB learner never passes through the stack:
    ///
    /// ```
    /// use core::mem::MaybeUninit;
    /// use ssrl_nostd::rand_core::SeedableRng;
    /// use ssrl_nostd::{Config, DefaultRng};
    /// use ssrl_nostd::paper::PaperLearner;
    ///
    /// let mut slot = MaybeUninit::<PaperLearner>::uninit(); // a `static` on the robot
    /// let learner = slot.write(PaperLearner::blank());
    /// learner.restart(Config::PAPER, &mut DefaultRng::seed_from_u64(1))?;
    /// assert!(learner.mu().iter().all(|m| (0.0..1.0).contains(m)));
    /// # Ok::<(), ssrl_nostd::Error>(())
    /// ```
    pub const fn blank() -> Self {
        let config = Config::PAPER;
        Learner {
            config,
            mu: Synapses::splat(0.0),
            sigma: Synapses::splat(config.sigma_init),
            trace_mu: Synapses::splat(0.0),
            trace_sigma: Synapses::splat(0.0),
            tau: 1,
            stamp: [0; I],
            shift: shift_of(&config),
            tick: tick_of(&config),
            mu_bound: 0.0,
            window: RewardWindow::new(),
            trials: 0,
            sigma_reference: 1.0,
            mu_limit: f32::INFINITY,
        }
    }

    /// Starts a new lifetime in place with `options`: μ ~ U[`mu_init_min`,
    /// `mu_init_max`) (drawn column by column), σ = `sigma_init`, traces, window and
    /// counters zero. Options out of range are refused before anything is drawn or
    /// changed; a learner in a `static` changes its window length this way without
    /// passing through the stack.
    ///
    /// ```
    /// use ssrl_nostd::rand_core::SeedableRng;
    /// use ssrl_nostd::learner::LearnerOptions;
    /// use ssrl_nostd::paper::PaperLearner;
    /// use ssrl_nostd::DefaultRng;
    ///
    /// let mut learner = PaperLearner::blank();
    /// let mut rng = DefaultRng::seed_from_u64(2);
    /// let forty = LearnerOptions { window: Some(40), ..LearnerOptions::PAPER };
    /// learner.restart(forty, &mut rng)?;
    /// assert_eq!(learner.window().len(), 40);
    /// let none = LearnerOptions { window: Some(0), ..LearnerOptions::PAPER };
    /// assert!(learner.restart(none, &mut rng).is_err());
    /// assert_eq!(learner.window().len(), 40); // refused: unchanged
    /// # Ok::<(), ssrl_nostd::Error>(())
    /// ```
    pub fn restart<R: Rng + ?Sized>(
        &mut self,
        options: impl Into<LearnerOptions>,
        rng: &mut R,
    ) -> Result<(), Error> {
        let options = options.into();
        options.validate::<W>()?;
        let config = options.config;
        self.set_options(&options);
        for m in self.mu.iter_mut() {
            *m = gaussian::uniform_in(rng, config.mu_init_min, config.mu_init_max);
        }
        self.mu_bound = max_abs(&self.mu);
        self.sigma.fill(config.sigma_init);
        self.reset_traces();
        self.window.set_len(options.window_len::<W>());
        self.trials = 0;
        Ok(())
    }

    /// A learner with the given μ and σ (to resume a saved learner, or to test with
    /// hand-computed values), an empty window. Every μ must be finite and every σ
    /// within the bounds.
    pub fn from_parts(
        options: impl Into<LearnerOptions>,
        mu: Synapses<I, O>,
        sigma: Synapses<I, O>,
    ) -> Result<Self, Error> {
        let options = options.into();
        options.validate::<W>()?;
        let config = options.config;
        let in_bounds = |s: &f32| (config.sigma_min..=config.sigma_max).contains(s);
        if !mu.iter().all(|m| m.is_finite()) || !sigma.iter().all(in_bounds) {
            return Err(Error::InvalidSynapses);
        }
        let mut learner = Self::blank();
        learner.set_options(&options);
        learner.window.set_len(options.window_len::<W>());
        learner.mu = mu;
        learner.sigma = sigma;
        learner.mu_bound = max_abs(&mu);
        Ok(learner)
    }

    /// The options this learner runs with.
    pub fn options(&self) -> LearnerOptions {
        LearnerOptions {
            config: self.config,
            window: Some(self.window.len()),
            sigma_eligibility: self.sigma_eligibility(),
            mu_limit: self.mu_limit,
        }
    }

    /// The config and the two options, and what derives from them (checked by the
    /// caller).
    fn set_options(&mut self, options: &LearnerOptions) {
        self.config = options.config;
        self.shift = shift_of(&options.config);
        self.tick = tick_of(&options.config);
        self.sigma_reference = options.sigma_eligibility.reference();
        self.mu_limit = options.mu_limit;
    }

    /// Decay time per step: p in lazy mode, 1 in plain mode.
    #[inline(always)]
    fn tick(&self) -> u32 {
        u32::from(self.tick.get())
    }

    /// One control step on binary inputs ([`InputBits`](crate::InputBits), the fast
    /// path, or `[bool; I]`) or real-valued ones ([`RealInputs`](crate::RealInputs),
    /// valid by construction). Returns the
    /// activations a_j ∈ [−1, 1].
    ///
    /// Every multiplication by x_i of Eq. 2, 4 and 7 is by the constant 1 for binary
    /// inputs and is compiled away: the binary step is the same code, and bits, as
    /// before real-valued inputs existed.
    pub fn step<X: Inputs<I> + ?Sized, R: Rng + ?Sized, Obs: StepObserver<I, O>>(
        &mut self,
        inputs: &X,
        rng: &mut R,
        observer: &mut Obs,
    ) -> [f32; O] {
        if self.tau > u32::MAX - 256 {
            self.rebase();
        }
        self.tau += self.tick();
        let tau = self.tau;
        // k of e_σ = |w − μ| − k·σ; 1 gives Eq. 7's bits exactly (σ·1 = σ).
        let k = self.sigma_reference;
        // The drawn weights, for the observer (dead code for `()`, removed).
        let mut drawn = Synapses::<I, O>::splat(0.0);
        let mut sums = [0.0f32; O];
        match u32::from(self.shift) {
            p @ 1.. => {
                for (i, x) in inputs.active() {
                    let w: [f32; O] = network::draw(&self.mu, &self.sigma, i, rng);
                    // Ê(t) = d·Ê(t−1) + e(t) (Eq. 4, 7), with d·Ê(t−1) the stored Ê
                    // decayed the n steps since it was written, at once; a first use in
                    // this trial starts from 0 (the stored value is stale).
                    let last = core::mem::replace(&mut self.stamp[i], tau);
                    let decay = Decay::new(p, tau.wrapping_sub(last));
                    // One loop per case, so that the case is tested once per input.
                    macro_rules! traces {
                        ($decayed:expr) => {{
                            let decayed = $decayed;
                            for (j, &w) in w.iter().enumerate() {
                                sums[j] += x * w;
                                let deviation = w - self.mu.columns()[j][i];
                                let e_sigma =
                                    libm::fabsf(deviation) - self.sigma.columns()[j][i] * k;
                                let tm = &mut self.trace_mu.columns_mut()[j][i];
                                *tm = decayed(*tm) + x * deviation;
                                let ts = &mut self.trace_sigma.columns_mut()[j][i];
                                *ts = decayed(*ts) + x * e_sigma;
                                drawn.columns_mut()[j][i] = w;
                            }
                        }};
                    }
                    if last == 0 {
                        traces!(|_: f32| 0.0)
                    } else if decay.is_near()
                        && products_are_normal(
                            self.trace_mu.columns(),
                            self.trace_sigma.columns(),
                            i,
                            decay,
                        )
                    {
                        traces!(|t| t * decay.factor())
                    } else if decay.is_near() {
                        traces!(|t| decay.near(t))
                    } else {
                        traces!(|t| decay.far(t))
                    }
                }
            }
            0 => {
                // Any other discount: Ê ← d·Ê + x·e on every synapse, every step.
                let (d_mu, d_sigma) = (self.config.discount_mu, self.config.discount_sigma);
                for (i, x) in inputs.active() {
                    let w: [f32; O] = network::draw(&self.mu, &self.sigma, i, rng);
                    let fresh = core::mem::replace(&mut self.stamp[i], tau) == 0;
                    for (j, &w) in w.iter().enumerate() {
                        sums[j] += x * w;
                        let deviation = w - self.mu.columns()[j][i];
                        let e_sigma = libm::fabsf(deviation) - self.sigma.columns()[j][i] * k;
                        let tm = &mut self.trace_mu.columns_mut()[j][i];
                        *tm = if fresh { 0.0 } else { d_mu * *tm } + x * deviation;
                        let ts = &mut self.trace_sigma.columns_mut()[j][i];
                        *ts = if fresh { 0.0 } else { d_sigma * *ts } + x * e_sigma;
                        drawn.columns_mut()[j][i] = w;
                    }
                }
                let traces = self.trace_mu.columns_mut().iter_mut();
                for (tm_col, ts_col) in traces.zip(self.trace_sigma.columns_mut().iter_mut()) {
                    for (i, (tm, ts)) in tm_col.iter_mut().zip(ts_col.iter_mut()).enumerate() {
                        if !inputs.is_active(i) {
                            *tm *= d_mu;
                            *ts *= d_sigma;
                        }
                    }
                }
            }
        }
        let outputs = network::activations(&sums);
        // Dead code for the observer `()`, removed with it.
        observer.observe(&StepRecord::new(&inputs.values(), &drawn, &outputs));
        outputs
    }

    /// Ends the trial with reward `reward` (Eq. 3, 5, 6): the paper's expectation.
    ///
    /// r̄ is the window mean *before* `reward` is pushed: [`learn`](Self::learn) with
    /// r̄ = the window mean, then `reward` enters the window. An `Err` leaves the
    /// learner untouched.
    ///
    /// Never inlined: it runs once per trial, and one out-of-line copy keeps a
    /// firmware's flash from carrying one per call site.
    #[inline(never)]
    pub fn end_trial(&mut self, reward: f32) -> Result<TrialReport, Error> {
        check_reward(reward)?;
        let report = self.apply_update(reward, self.window.mean())?;
        // Cannot fail: `reward` was checked above.
        let _ = self.window.push(reward);
        Ok(report)
    }

    /// Ends the trial with reward `reward` judged against an expectation `expected`
    /// that the caller supplies (Eq. 3, 5, 6 with r̄ = `expected`); the learner's own
    /// window is neither read nor written. This is the update every expected-reward
    /// variant shares: the paper's learner is `learn(r, window mean)` then a push.
    ///
    /// μ + Ê_μ·η_μ(r − r̄) and σ + Ê_σ·η_σ(r − r̄) (σ clamped to its bounds, μ to
    /// ±[`mu_limit`](Self::mu_limit)) are committed only when all finite, so an `Err`
    /// leaves the learner untouched. `reward` and `expected` are both checked as
    /// rewards (finite, within ±[`MAX_ABS_REWARD`](crate::MAX_ABS_REWARD)).
    ///
    /// ```
    /// use ssrl_nostd::rand_core::SeedableRng;
    /// use ssrl_nostd::{Config, DefaultRng, Error};
    /// use ssrl_nostd::paper::PaperLearner;
    ///
    /// let mut rng = DefaultRng::seed_from_u64(1);
    /// let mut learner = PaperLearner::new(Config::PAPER, &mut rng)?;
    /// let mut inputs = [false; 19];
    /// inputs[18] = true;
    /// learner.step(&inputs, &mut rng, &mut ());
    /// let report = learner.learn(0.45, 0.3)?; // r − r̄ = 0.15
    /// assert_eq!(report.expected_reward, Some(0.3));
    /// assert_eq!(learner.window().stored().len(), 0); // the window is the caller's
    /// assert_eq!(learner.learn(0.45, f32::NAN), Err(Error::NonFiniteReward));
    /// # Ok::<(), ssrl_nostd::Error>(())
    /// ```
    #[inline(never)]
    pub fn learn(&mut self, reward: f32, expected: f32) -> Result<TrialReport, Error> {
        check_reward(reward)?;
        check_reward(expected)?;
        self.apply_update(reward, expected)
    }

    /// Raises every σ below `floor` to it, the floor first clamped to σ's bounds
    /// (`sigma_min`, `sigma_max`): exploration restored without touching μ, the
    /// traces or the window. Not part of the paper; what a variant that re-expands σ
    /// after a change in the world calls between trials. A NaN floor is refused
    /// ([`Error::NonFiniteUpdate`]) and changes nothing.
    ///
    /// ```
    /// use ssrl_nostd::{Config, DefaultRng, Error, Learner};
    /// use rand_core::SeedableRng;
    ///
    /// let mut learner = Learner::<3, 2, 8>::new(Config::PAPER, &mut DefaultRng::seed_from_u64(1))?;
    /// learner.raise_sigma(0.95)?; // σ starts at sigma_init = 0.9
    /// assert!(learner.sigma().iter().all(|&s| s == 0.95));
    /// learner.raise_sigma(0.5)?; // never lowers σ
    /// learner.raise_sigma(7.0)?; // clamped to sigma_max = 1
    /// assert!(learner.sigma().iter().all(|&s| s == 1.0));
    /// assert_eq!(learner.raise_sigma(f32::NAN), Err(Error::NonFiniteUpdate));
    /// # Ok::<(), ssrl_nostd::Error>(())
    /// ```
    pub fn raise_sigma(&mut self, floor: f32) -> Result<(), Error> {
        if floor.is_nan() {
            return Err(Error::NonFiniteUpdate);
        }
        let floor = floor.clamp(self.config.sigma_min, self.config.sigma_max);
        for sigma in self.sigma.iter_mut() {
            if *sigma < floor {
                *sigma = floor;
            }
        }
        Ok(())
    }

    /// The update of [`learn`](Self::learn) on checked inputs: μ, σ, the traces reset,
    /// the trial counted.
    ///
    /// Cost: O(I·O). No copy of μ and σ is needed to keep the all-or-nothing promise
    /// in the usual case: when bounds on the traces (at most 128·steps·σ_max) and on μ
    /// show that the update cannot overflow, it is written in place in one pass;
    /// otherwise a first pass checks it.
    #[inline(always)]
    fn apply_update(&mut self, reward: f32, expected: f32) -> Result<TrialReport, Error> {
        let surprise = reward - expected;
        let c_mu = self.config.eta_mu * surprise;
        let c_sigma = self.config.eta_sigma * surprise;
        if !(c_mu.is_finite() && c_sigma.is_finite()) {
            // Every synapse would get Ê·∞ = ±∞ or 0·∞ = NaN.
            return Err(Error::NonFiniteUpdate);
        }
        match self.cannot_overflow(c_mu, c_sigma) {
            Some(change) => {
                self.update(c_mu, c_sigma);
                // The bound grows by the largest possible change, rounded up by a margin
                // above f32's roundings (one in a million).
                self.mu_bound = (self.mu_bound + change) * 1.000_001;
            }
            None => {
                if !self.update_is_finite(c_mu, c_sigma) {
                    return Err(Error::NonFiniteUpdate);
                }
                self.update(c_mu, c_sigma);
                self.mu_bound = max_abs(&self.mu);
            }
        }
        if self.mu_limit < f32::INFINITY {
            // A separate pass, so that the paper's update (no bound) pays one compare a
            // trial for the option. Clamping only lowers |μ|: `mu_bound` stays a bound.
            clamp_all(self.mu.as_mut_slice(), self.mu_limit);
        }
        self.reset_traces();
        self.trials = self.trials.saturating_add(1);
        Ok(TrialReport {
            expected_reward: Some(expected),
        })
    }

    /// `Some(bound on every |Ê_μ·c_μ|)` when μ + Ê_μ·c_μ and σ + Ê_σ·c_σ are certainly
    /// finite for every synapse, from bounds alone, in O(1); `None` when the bounds
    /// cannot tell (then a pass checks).
    ///
    /// Every weight drawn is w = μ + σz with |z| < 8.3 (the ziggurat's tail ends at
    /// r + ln(2²⁴)/r), so |w − μ| ≤ 3·8.3·σ_max (w's rounding included) and
    /// |e_σ| = ||w − μ| − σ| ≤ 27σ_max while |μ| ≤ 2¹⁰⁰ keeps w finite. A trace after m
    /// steps is a sum of m such terms under factors d ≤ 1, each rounding adding at most
    /// 2⁻²⁴, so for m ≤ 2²⁴ steps |Ê| ≤ m·27σ_max·e < 128·m·σ_max. If that times |c|,
    /// the bound on |μ| and σ_max are at most 2¹⁰⁰, every sum stays below 2¹⁰², finite.
    fn cannot_overflow(&mut self, c_mu: f32, c_sigma: f32) -> Option<f32> {
        if self.mu_bound.is_nan() || self.mu_bound > LIMIT {
            // Grown past use (after ~10⁸ trials, or a large update): recompute it.
            self.mu_bound = max_abs(&self.mu);
        }
        let steps = (self.tau - 1) / NonZeroU32::from(self.tick);
        let sigma_max = self.config.sigma_max;
        let c = libm::fabsf(c_mu).max(libm::fabsf(c_sigma));
        let change = 128.0 * steps as f32 * sigma_max * c;
        let safe = steps <= 1 << 24 && sigma_max <= LIMIT && self.mu_bound <= LIMIT;
        (safe && change <= LIMIT).then_some(change)
    }

    /// Whether μ + Ê_μ·c_μ and σ + Ê_σ·c_σ (before the clamp) are finite for every
    /// synapse: the update computed but not written. Only run when
    /// [`cannot_overflow`](Self::cannot_overflow) cannot vouch for it.
    #[cold]
    #[inline(never)]
    fn update_is_finite(&self, c_mu: f32, c_sigma: f32) -> bool {
        let (trace_mu, trace_sigma) = (self.trace_mu(), self.trace_sigma());
        // Non-finite values survive `v · 0` as NaN; finite ones become ±0.
        let mut probe = 0.0f32;
        let synapses = self.mu.iter().zip(self.sigma.iter());
        for ((m, s), (tm, ts)) in synapses.zip(trace_mu.iter().zip(trace_sigma.iter())) {
            probe += (m + tm * c_mu) * 0.0 + (s + ts * c_sigma) * 0.0;
        }
        probe == 0.0
    }

    /// The update of Eq. 3, 5, 6, written into μ and σ.
    ///
    /// Inputs unused this trial have Ê = 0: σ + 0 = σ (in bounds) and μ + 0·c = μ,
    /// except −0 + +0 = +0; they are skipped with that one fix-up, the same bits as the
    /// arithmetic.
    fn update(&mut self, c_mu: f32, c_sigma: f32) {
        let (low, high) = (self.config.sigma_min, self.config.sigma_max);
        // Plain mode keeps the traces up to date: p = 0, no decay.
        let p = u32::from(self.shift);
        let tau = self.tau;
        let (trace_mu, trace_sigma) = (self.trace_mu.columns(), self.trace_sigma.columns());
        let (mu, sigma) = (self.mu.columns_mut(), self.sigma.columns_mut());
        for (i, &stamp) in self.stamp.iter().enumerate() {
            if stamp == 0 {
                if c_mu.is_sign_positive() {
                    for column in mu.iter_mut() {
                        if column[i].to_bits() == 0x8000_0000 {
                            column[i] = 0.0;
                        }
                    }
                }
                continue;
            }
            let decay = Decay::new(p, if p == 0 { 0 } else { tau - stamp });
            // One loop per case, so that the case is tested once per input.
            macro_rules! synapses {
                ($decayed:expr) => {{
                    let decayed = $decayed;
                    for j in 0..O {
                        mu[j][i] += decayed(trace_mu[j][i]) * c_mu;
                        let s = sigma[j][i] + decayed(trace_sigma[j][i]) * c_sigma;
                        // Eq. 5, written out: `f32::clamp` would carry an assert (and
                        // its formatting code, ~23 KiB of flash) that `Config::validate`
                        // already makes unreachable.
                        sigma[j][i] = if s < low {
                            low
                        } else if s > high {
                            high
                        } else {
                            s
                        };
                    }
                }};
            }
            if decay.is_near() && products_are_normal(trace_mu, trace_sigma, i, decay) {
                synapses!(|t| t * decay.factor())
            } else if decay.is_near() {
                synapses!(|t| decay.near(t))
            } else {
                synapses!(|t| decay.far_quick(t))
            }
        }
    }

    /// Forgets the trial's traces: every stamp 0, so that every stored trace counts as 0
    /// until its input is next used. O(I): the traces themselves are not touched.
    fn reset_traces(&mut self) {
        self.tau = 1;
        self.stamp = [0; I];
    }

    /// Brings every used input's traces up to date and restamps everything, before the
    /// decay time would wrap (after 2³²/p steps of a lifetime). The new decay time makes
    /// the trial look longer than 2²⁴ steps, more than
    /// [`cannot_overflow`](Self::cannot_overflow) vouches for, until the next trial.
    #[cold]
    #[inline(never)]
    fn rebase(&mut self) {
        let restart = ((1 << 24) + 1) * self.tick() + 1;
        let (now_mu, now_sigma) = (self.trace_mu(), self.trace_sigma());
        self.trace_mu = now_mu;
        self.trace_sigma = now_sigma;
        for stamp in &mut self.stamp {
            if *stamp != 0 {
                *stamp = restart;
            }
        }
        self.tau = restart;
    }

    /// A trace matrix as of now: 0 for inputs unused this trial, the stored value
    /// decayed by the steps since it was written otherwise.
    fn current(&self, stored: &Synapses<I, O>) -> Synapses<I, O> {
        let mut now = *stored;
        let p = u32::from(self.shift);
        for column in now.columns_mut() {
            bring_up_to_date(column, &self.stamp, self.tau, p);
        }
        now
    }

    /// The parameters.
    pub fn config(&self) -> &Config {
        &self.config
    }
    /// The weight means μ.
    pub fn mu(&self) -> &Synapses<I, O> {
        &self.mu
    }
    /// The weight standard deviations σ.
    pub fn sigma(&self) -> &Synapses<I, O> {
        &self.sigma
    }
    /// The mean eligibility traces Ê_μ of the trial under way (computed: see the type's
    /// docs on the lazy decay).
    pub fn trace_mu(&self) -> Synapses<I, O> {
        self.current(&self.trace_mu)
    }
    /// The standard-deviation eligibility traces Ê_σ of the trial under way (computed).
    pub fn trace_sigma(&self) -> Synapses<I, O> {
        self.current(&self.trace_sigma)
    }
    /// The sliding window of recent rewards.
    pub fn window(&self) -> &RewardWindow<W> {
        &self.window
    }
    /// The expected reward r̄ the next trial will be judged against.
    pub fn expected_reward(&self) -> f32 {
        self.window.mean()
    }
    /// Trials completed: the end-of-trial updates this lifetime has made.
    pub fn trials(&self) -> u32 {
        self.trials
    }

    /// The σ eligibility the steps accumulate (the paper's by default).
    pub fn sigma_eligibility(&self) -> SigmaEligibility {
        if self.sigma_reference == 1.0 {
            SigmaEligibility::Paper
        } else {
            SigmaEligibility::ZeroMean
        }
    }

    /// The bound of every |μ| the update keeps (∞, the paper's unbounded μ, by default).
    pub fn mu_limit(&self) -> f32 {
        self.mu_limit
    }
}

/// What a snapshot restores (the snapshot module), field by field after it checked them
/// all. Each leaves the learner between trials: traces zero.
#[cfg(feature = "serde")]
impl<const I: usize, const O: usize, const W: usize> Learner<I, O, W> {
    /// The window a snapshot describes: `len` slots (1..=W), `rewards` oldest first and
    /// their exact sum, all checked by the caller.
    pub(crate) fn restore_window(
        &mut self,
        len: usize,
        rewards: impl Iterator<Item = f32>,
        sum: crate::window::ExactSum,
    ) {
        self.window.refill(len, rewards, sum);
    }
    /// μ and σ, to be written in place.
    pub(crate) fn synapses_mut(&mut self) -> (&mut Synapses<I, O>, &mut Synapses<I, O>) {
        (&mut self.mu, &mut self.sigma)
    }
    /// The options (checked by the caller) and the trial count; the traces zero.
    pub(crate) fn restore_counters(&mut self, options: &LearnerOptions, trials: u32) {
        self.set_options(options);
        self.mu_bound = max_abs(&self.mu);
        self.trials = trials;
        self.reset_traces();
    }
}

impl<const I: usize, const O: usize, const W: usize> Controller<I, O> for Learner<I, O, W> {
    /// Starts from zero traces. They are already zero after [`end_trial`](Self::end_trial);
    /// this also discards what a trial abandoned midway (a HAL fault, a refused
    /// reward) had accumulated, so it never leaks into the next trial's update.
    fn begin_trial<R: Rng + ?Sized>(&mut self, _rng: &mut R) {
        self.reset_traces();
    }

    fn step<X: Inputs<I> + ?Sized, R: Rng + ?Sized, Obs: StepObserver<I, O>>(
        &mut self,
        inputs: &X,
        rng: &mut R,
        observer: &mut Obs,
    ) -> [f32; O] {
        Learner::step(self, inputs, rng, observer)
    }

    fn end_trial(&mut self, reward: f32) -> Result<TrialReport, Error> {
        Learner::end_trial(self, reward)
    }
}

/// Whether every stored trace of input `i` times 2^−pn is normal, ∞ or NaN (so that the
/// product is [`Decay::near`]'s result), in one test: the product of the 2·O exponent
/// fields is 0 when one is (a wrapped product that happens to be 0 only sends the input
/// down the per-value path, which is always right).
#[inline(always)]
fn products_are_normal<const I: usize, const O: usize>(
    trace_mu: &[[f32; I]; O],
    trace_sigma: &[[f32; I]; O],
    i: usize,
    decay: Decay,
) -> bool {
    let f = decay.factor();
    let mut product = 1u32;
    for (m, s) in trace_mu.iter().zip(trace_sigma) {
        let (ym, ys) = ((m[i] * f).to_bits(), (s[i] * f).to_bits());
        product = product
            .wrapping_mul((ym >> 23) & 0xff)
            .wrapping_mul((ys >> 23) & 0xff);
    }
    product != 0
}

/// The largest |v| (0 for none). Over a slice, out of line: a loop, not 38 copies.
fn max_abs<const I: usize, const O: usize>(values: &Synapses<I, O>) -> f32 {
    largest_magnitude(values.as_slice())
}

#[inline(never)]
fn largest_magnitude(values: &[f32]) -> f32 {
    // |v| as bits: for finite values integer order is magnitude order.
    let bits = values.iter().map(|v| v.to_bits() & 0x7fff_ffff).max();
    f32::from_bits(bits.unwrap_or(0))
}

/// Every value clamped to [−`limit`, `limit`]. Out of line: the rare option's loop.
#[inline(never)]
fn clamp_all(values: &mut [f32], limit: f32) {
    for v in values {
        *v = if *v < -limit {
            -limit
        } else if *v > limit {
            limit
        } else {
            *v
        };
    }
}

/// One column of traces as of decay time `tau` (see [`Learner::current`]). Over slices,
/// out of line: accessors and the rare paths, kept small.
#[inline(never)]
fn bring_up_to_date(column: &mut [f32], stamps: &[u32], tau: u32, p: u32) {
    for (t, &stamp) in column.iter_mut().zip(stamps) {
        *t = if stamp == 0 {
            0.0
        } else if p == 0 {
            *t
        } else {
            Decay::new(p, tau - stamp).apply(*t)
        };
    }
}

/// [`Learner::shift`]: p for the lazy decay, 0 for the plain update.
const fn shift_of(config: &Config) -> u8 {
    match decay::shift(config) {
        Some(p) => p,
        None => 0,
    }
}

/// [`Learner::tick`]: p for the lazy decay (1..=126), 1 for the plain update.
const fn tick_of(config: &Config) -> NonZeroU8 {
    let p = match decay::shift(config) {
        Some(p) => p,
        None => 1,
    };
    match NonZeroU8::new(p) {
        Some(p) => p,
        None => NonZeroU8::MIN,
    }
}

#[cfg(test)]
mod tests {
    use rand_core::{Rng, SeedableRng};

    use super::*;
    use crate::DefaultRng;

    type Small = Learner<5, 2, 8>;

    fn small(config: Config) -> Small {
        let mu = Synapses::from_fn(|i, j| 0.3 * i as f32 - 0.4 * j as f32 + 0.05);
        let sigma = Synapses::from_fn(|i, j| (0.07 + 0.19 * i as f32 + 0.11 * j as f32).min(1.0));
        Small::from_parts(config, mu, sigma).unwrap()
    }

    fn bits(s: &Synapses<5, 2>) -> [u32; 10] {
        core::array::from_fn(|k| s.as_slice()[k].to_bits())
    }

    /// Steps both learners with the same inputs and generator seeds; `rebase_at` rebases
    /// the second one before that step. Checks every trace bit and the update.
    fn twins(config: Config, steps: u32, rebase_at: u32) {
        let (mut a, mut b) = (small(config), small(config));
        let (mut ra, mut rb) = (DefaultRng::seed_from_u64(3), DefaultRng::seed_from_u64(3));
        let mut script = DefaultRng::seed_from_u64(4);
        for t in 0..steps {
            if t == rebase_at {
                b.rebase();
                assert_eq!(
                    bits(&a.trace_mu()),
                    bits(&b.trace_mu()),
                    "right after the rebase"
                );
            }
            let x: [bool; 5] =
                core::array::from_fn(|i| script.next_u32() % (2 + 40 * i as u32) == 0);
            assert_eq!(a.step(&x, &mut ra, &mut ()), b.step(&x, &mut rb, &mut ()));
            assert_eq!(bits(&a.trace_mu()), bits(&b.trace_mu()), "Ê_μ, step {t}");
            assert_eq!(
                bits(&a.trace_sigma()),
                bits(&b.trace_sigma()),
                "Ê_σ, step {t}"
            );
        }
        // The rebased twin cannot vouch for its trial any more (it looks longer than
        // 2^24 steps): its update takes the checking pass, and gives the same bits.
        assert!(b.cannot_overflow(0.5, 0.5).is_none() || rebase_at >= steps);
        a.end_trial(0.8).unwrap();
        b.end_trial(0.8).unwrap();
        assert_eq!(bits(a.mu()), bits(b.mu()));
        assert_eq!(bits(a.sigma()), bits(b.sigma()));
    }

    #[test]
    fn a_rebase_mid_trial_changes_no_bit() {
        for rebase_at in [1, 150, 299] {
            twins(Config::PAPER, 600, rebase_at);
        }
        // Plain mode too (d not a power of two).
        let plain = Config {
            discount_mu: 0.7,
            discount_sigma: 0.7,
            ..Config::PAPER
        };
        twins(plain, 400, 200);
    }

    #[test]
    fn the_decay_time_rebases_before_it_wraps() {
        let mut l = small(Config::PAPER);
        let mut rng = DefaultRng::seed_from_u64(9);
        l.step(&[true; 5], &mut rng, &mut ());
        let traces = bits(&l.trace_mu());
        // As if 4·10⁹ steps of one trial had passed, with input 0 used just now.
        l.tau = u32::MAX - 200;
        l.stamp = [u32::MAX - 200, 0, 0, 0, 0];
        l.step(&[false; 5], &mut rng, &mut ());
        assert!(l.tau < u32::MAX / 2, "rebased");
        let mut once = small(Config::PAPER);
        let mut rng = DefaultRng::seed_from_u64(9);
        once.step(&[true; 5], &mut rng, &mut ());
        let mut decayed = once.trace_mu();
        for t in decayed.iter_mut().take(5) {
            *t *= 0.5; // input 0's traces, one step later
        }
        for t in decayed.iter_mut().skip(5).take(5) {
            *t *= 0.5;
        }
        assert_eq!(bits(&l.trace_mu())[0], decayed.as_slice()[0].to_bits());
        assert_eq!(
            bits(&l.trace_mu())[1..5],
            [0; 4],
            "unused inputs count as 0"
        );
        assert_ne!(traces, [0; 10]);
    }

    #[test]
    fn the_overflow_bound_decides_the_path() {
        let mut l = small(Config::PAPER);
        let mut rng = DefaultRng::seed_from_u64(1);
        for _ in 0..1_000 {
            l.step(&[true; 5], &mut rng, &mut ());
        }
        // 1000 steps, σ_max = 1, |c| ≤ 1: 128 · 1000 · 1 · 1 — far below 2^100.
        assert_eq!(l.cannot_overflow(1.0, -0.5), Some(128_000.0));
        assert!(l.cannot_overflow(1e30, 0.0).is_none());
        let bound = l.mu_bound;
        assert!(bound >= max_abs(l.mu()));
        l.end_trial(0.3).unwrap();
        assert!(l.mu_bound >= max_abs(l.mu()) && l.mu_bound > bound);
    }
}
