//! The learner's dynamics, trial by trial (`sim-host diagnose`): what each end-of-trial
//! update saw and did, read through the learner's public getters, and the two ways a
//! lifetime stops learning, detected.
//!
//! [`Diagnosed`] wraps the host learner and forwards every call unchanged: it only
//! reads `mu()`, `sigma()`, `trace_mu()`, `window()` and `expected_reward()`, so the
//! trials are the ones `reproduce` gives on the same experiment (tested).
//!
//! Definitions (documented here and in `docs/dynamics.md`):
//! - **Absorbing state**: from trial `t` on, the reward window holds one value only
//!   (every stored reward equal, or no reward stored yet and so all zeros) and every
//!   trial's surprise r − r̄ is exactly 0, to the end of the lifetime, so no update
//!   moves μ or σ again. Reported as the trial `t` it began (`absorbed_from`).
//! - **Lock-in** (per half of the lifetime): the half ends with at least
//!   [`LOCK_IN_TRIALS`] trials in a row that all reached the same light. Reported as
//!   that light's colour and value in that half, and the trial the run began.
//! - **σ collapse**: the first trial after whose update both bias synapses' σ are at
//!   most [`COLLAPSED_SIGMA`] (twice the paper's σ_min).

use std::collections::VecDeque;

use serde::Serialize;
use ssrl_nostd::paper::vision::{BIAS_INPUT, PAPER_INPUTS, PAPER_OUTPUTS};
use ssrl_nostd::rand_core::Rng;
use ssrl_nostd::{Controller, DefaultRng, Inputs, StepObserver, Synapses, TrialReport};

use crate::conditions;
use crate::controller::{Boxed, Build, HostLearner};
use crate::error::SimError;
use crate::experiment::{ExperimentSpec, LifetimeRun, TrialRecord, run_built_lifetime};

/// Trials in a row on one light that make a half locked in.
pub const LOCK_IN_TRIALS: usize = 200;
/// A bias σ at or below this has collapsed (twice the paper's σ_min, 0.05).
pub const COLLAPSED_SIGMA: f32 = 0.1;

/// What one end-of-trial update saw and did.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct UpdateRecord {
    /// The reward r.
    pub reward: f32,
    /// The expectation r̄ this update used (the window's mean before the push).
    pub expected: f32,
    /// r − r̄, as the learner computes it.
    pub surprise: f32,
    /// σ over the 38 synapses after the update: mean, min, max.
    pub sigma_mean: f32,
    /// See `sigma_mean`.
    pub sigma_min: f32,
    /// See `sigma_mean`.
    pub sigma_max: f32,
    /// The bias synapses (one per output) after the update: μ.
    pub bias_mu: [f32; 2],
    /// The bias synapses after the update: σ.
    pub bias_sigma: [f32; 2],
    /// Σ |Δμ| over the two bias synapses.
    pub dmu_bias: f32,
    /// Σ |Δμ| over the 36 light synapses.
    pub dmu_light: f32,
    /// The share of the μ trace's mass (Σ |Ê_μ|) that the trial's last two steps put
    /// there: Σ |Ê(T) − d²Ê(T − 2)| / (that + Σ |d²Ê(T − 2)|); 1 for trials of ≤ 2 steps.
    pub last2_share: f32,
    /// After this trial's push, the window holds one value only.
    pub window_one_value: bool,
}

/// The host learner, watched: every call is forwarded unchanged.
pub struct Diagnosed {
    inner: Boxed<HostLearner>,
    window: usize,
    /// μ traces after the last three steps of the trial, newest first.
    traces: VecDeque<Synapses<PAPER_INPUTS, PAPER_OUTPUTS>>,
    /// One record per completed trial.
    pub updates: Vec<UpdateRecord>,
}

impl Diagnosed {
    fn builder(build: &Build, rng: &mut DefaultRng) -> Result<Diagnosed, ssrl_nostd::Error> {
        Ok(Diagnosed {
            inner: conditions::build_learner(build, rng)?,
            window: build.window,
            traces: VecDeque::with_capacity(4),
            updates: Vec::new(),
        })
    }

    fn last2_share(&self) -> f32 {
        if self.traces.len() < 3 {
            return 1.0;
        }
        let d2 = self.inner.0.config().discount_mu.powi(2);
        let (now, before) = (&self.traces[0], &self.traces[2]);
        let (mut recent, mut older) = (0.0f32, 0.0f32);
        for (n, b) in now.iter().zip(before.iter()) {
            recent += (n - d2 * b).abs();
            older += (d2 * b).abs();
        }
        if recent + older == 0.0 {
            1.0
        } else {
            recent / (recent + older)
        }
    }
}

impl Controller<PAPER_INPUTS, PAPER_OUTPUTS> for Diagnosed {
    fn begin_trial<R: Rng + ?Sized>(&mut self, rng: &mut R) {
        self.traces.clear();
        self.inner.begin_trial(rng);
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
        let out = self.inner.step(inputs, rng, observer);
        self.traces.push_front(self.inner.0.trace_mu());
        self.traces.truncate(3);
        out
    }

    fn end_trial(&mut self, reward: f32) -> Result<TrialReport, ssrl_nostd::Error> {
        let learner = &self.inner.0;
        let expected = learner.expected_reward();
        let mu_before = *learner.mu();
        let last2_share = self.last2_share();
        let report = self.inner.end_trial(reward)?;
        let learner = &self.inner.0;
        let (mu, sigma) = (learner.mu(), learner.sigma());
        let (mut dmu_bias, mut dmu_light) = (0.0f32, 0.0f32);
        for input in 0..PAPER_INPUTS {
            for output in 0..PAPER_OUTPUTS {
                let d = (mu[(input, output)] - mu_before[(input, output)]).abs();
                if input == BIAS_INPUT {
                    dmu_bias += d;
                } else {
                    dmu_light += d;
                }
            }
        }
        let n = sigma.iter().count() as f32;
        let stored: Vec<f32> = learner.window().stored().collect();
        let window_one_value = if stored.len() < self.window {
            stored.iter().all(|&r| r == 0.0)
        } else {
            stored.iter().all(|&r| r == stored[0])
        };
        self.updates.push(UpdateRecord {
            reward,
            expected,
            surprise: reward - expected,
            sigma_mean: sigma.iter().sum::<f32>() / n,
            sigma_min: sigma.iter().copied().fold(f32::INFINITY, f32::min),
            sigma_max: sigma.iter().copied().fold(f32::NEG_INFINITY, f32::max),
            bias_mu: [mu[(BIAS_INPUT, 0)], mu[(BIAS_INPUT, 1)]],
            bias_sigma: [sigma[(BIAS_INPUT, 0)], sigma[(BIAS_INPUT, 1)]],
            dmu_bias,
            dmu_light,
            last2_share,
            window_one_value,
        });
        Ok(report)
    }
}

/// A half of a lifetime that ended locked in on one light.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LockIn {
    /// The light's colour.
    pub colour: String,
    /// Its raw value in that half.
    pub value: f32,
    /// The first trial of the run on it that ends the half.
    pub from: u32,
}

/// One lifetime's dynamics, summarised.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LifetimeDynamics {
    /// 0-based lifetime index.
    pub lifetime: u32,
    /// Mean reward per trial.
    pub mean_reward: f64,
    /// The trial the absorbing state began (none: never absorbed).
    pub absorbed_from: Option<u32>,
    /// The first trial whose update left both bias σ ≤ [`COLLAPSED_SIGMA`].
    pub sigma_collapse: Option<u32>,
    /// Lock-in at the end of each half.
    pub lock_in: [Option<LockIn>; 2],
    /// r̄ used by the first update after the swap (trial trials / 2).
    pub expected_at_swap: Option<f32>,
}

/// One learner lifetime, watched: its trials (as `reproduce` gives them), each
/// update's record, and the summary.
pub struct DiagnosedLifetime {
    /// The trials, as in `trials.csv`.
    pub run: LifetimeRun,
    /// One record per trial.
    pub updates: Vec<UpdateRecord>,
    /// The summary.
    pub summary: LifetimeDynamics,
}

/// Runs learner lifetime `lifetime` of `spec`, watched.
pub fn diagnose_lifetime(
    spec: &ExperimentSpec,
    lifetime: u32,
) -> Result<DiagnosedLifetime, SimError> {
    spec.validate()?;
    let (run, watched) = run_built_lifetime(
        spec,
        &conditions::LEARNER,
        Diagnosed::builder,
        lifetime,
        &[],
        &|_| {},
    )?;
    let summary = summarise(spec, lifetime, &run.trials, &watched.updates);
    Ok(DiagnosedLifetime {
        run,
        updates: watched.updates,
        summary,
    })
}

fn summarise(
    spec: &ExperimentSpec,
    lifetime: u32,
    trials: &[TrialRecord],
    updates: &[UpdateRecord],
) -> LifetimeDynamics {
    let n = updates.len();
    // The final run of exactly-zero surprises, and the window one-valued before it.
    let zero_run = updates
        .iter()
        .rev()
        .take_while(|u| u.surprise == 0.0)
        .count();
    let start = n - zero_run;
    let one_valued_before = start > 0 && updates[start - 1].window_one_value;
    let absorbed_from = (zero_run > 0 && one_valued_before).then_some(start as u32);
    let sigma_collapse = updates
        .iter()
        .position(|u| u.bias_sigma.iter().all(|&s| s <= COLLAPSED_SIGMA))
        .map(|t| t as u32);
    let half = (spec.trials / 2) as usize;
    let lock = |range: std::ops::Range<usize>| -> Option<LockIn> {
        let slice = trials.get(range.clone())?;
        let (colour, value) = slice.last()?.reached?;
        let run = slice
            .iter()
            .rev()
            .take_while(|t| t.reached.map(|r| r.0) == Some(colour))
            .count();
        (run >= LOCK_IN_TRIALS).then(|| LockIn {
            colour: format!("{colour:?}").to_lowercase(),
            value,
            from: (range.end - run) as u32,
        })
    };
    let mean_reward = if n == 0 {
        f64::NAN
    } else {
        trials.iter().map(|t| f64::from(t.reward)).sum::<f64>() / trials.len() as f64
    };
    LifetimeDynamics {
        lifetime,
        mean_reward,
        absorbed_from,
        sigma_collapse,
        lock_in: [lock(0..half), lock(half..trials.len())],
        expected_at_swap: updates.get(half).map(|u| u.expected),
    }
}

/// `dynamics.csv`: one row per learner trial, written by the `csv` crate as
/// `trials.csv` is (every field here is a number or a colour word, so none is quoted).
pub fn csv(lifetimes: &[DiagnosedLifetime]) -> Result<String, csv::Error> {
    let mut writer = csv::Writer::from_writer(Vec::new());
    writer.write_record([
        "lifetime",
        "trial",
        "reward",
        "expected",
        "surprise",
        "sigma_mean",
        "sigma_min",
        "sigma_max",
        "bias_mu_0",
        "bias_mu_1",
        "bias_sigma_0",
        "bias_sigma_1",
        "dmu_bias",
        "dmu_light",
        "last2_share",
        "window_one_value",
        "light_colour",
        "light_value",
        "steps",
    ])?;
    for l in lifetimes {
        for (trial, (u, t)) in l.updates.iter().zip(&l.run.trials).enumerate() {
            let (colour, value) = match t.reached {
                Some((c, v)) => (format!("{c:?}").to_lowercase(), v.to_string()),
                None => ("none".into(), String::new()),
            };
            writer.write_record([
                l.run.lifetime.to_string(),
                trial.to_string(),
                u.reward.to_string(),
                u.expected.to_string(),
                u.surprise.to_string(),
                u.sigma_mean.to_string(),
                u.sigma_min.to_string(),
                u.sigma_max.to_string(),
                u.bias_mu[0].to_string(),
                u.bias_mu[1].to_string(),
                u.bias_sigma[0].to_string(),
                u.bias_sigma[1].to_string(),
                u.dmu_bias.to_string(),
                u.dmu_light.to_string(),
                u.last2_share.to_string(),
                u8::from(u.window_one_value).to_string(),
                colour,
                value,
                t.steps.to_string(),
            ])?;
        }
    }
    let bytes = writer.into_inner().map_err(|e| e.into_error())?;
    // Every field was a `String`, so the bytes are UTF-8.
    Ok(String::from_utf8_lossy(&bytes).into_owned())
}

/// The whole diagnosis, summarised (`dynamics.json`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DynamicsSummary {
    /// Master seed.
    pub master_seed: u64,
    /// Lifetimes.
    pub lifetimes: usize,
    /// Lifetimes that ended absorbed.
    pub absorbed: usize,
    /// The median trial of σ collapse over the lifetimes that collapsed.
    pub median_sigma_collapse: Option<f64>,
    /// Lifetimes whose bias σ collapsed.
    pub sigma_collapsed: usize,
    /// Halves that ended locked in: first half, second half.
    pub locked_in: [usize; 2],
    /// The same, on the light then worth the most (0.9).
    pub locked_on_high: [usize; 2],
    /// Mean r̄ at the swap over the lifetimes locked on the high light in the first
    /// half.
    pub expected_at_swap_high_locked: Option<f64>,
    /// Share of Σ|Δμ| on the bias synapses, over every update of every lifetime.
    pub dmu_bias_share: f64,
    /// Mean of `last2_share` over every trial of every lifetime.
    pub mean_last2_share: f64,
    /// Per lifetime.
    pub per_lifetime: Vec<LifetimeDynamics>,
}

/// Summarises the lifetimes of one diagnosis.
pub fn summary(master_seed: u64, lifetimes: &[DiagnosedLifetime]) -> DynamicsSummary {
    let per: Vec<LifetimeDynamics> = lifetimes.iter().map(|l| l.summary.clone()).collect();
    let mut collapse: Vec<f64> = per
        .iter()
        .filter_map(|l| l.sigma_collapse.map(f64::from))
        .collect();
    collapse.sort_by(f64::total_cmp);
    let median = match collapse.len() {
        0 => None,
        k if k % 2 == 1 => Some(collapse[k / 2]),
        k => Some((collapse[k / 2 - 1] + collapse[k / 2]) / 2.0),
    };
    let count = |f: &dyn Fn(&LifetimeDynamics) -> bool| per.iter().filter(|l| f(l)).count();
    let high =
        |l: &LifetimeDynamics, h: usize| l.lock_in[h].as_ref().is_some_and(|k| k.value >= 0.9);
    let swaps: Vec<f64> = per
        .iter()
        .filter(|l| high(l, 0))
        .filter_map(|l| l.expected_at_swap.map(f64::from))
        .collect();
    let (mut bias, mut all, mut share, mut n) = (0.0f64, 0.0f64, 0.0f64, 0usize);
    for u in lifetimes.iter().flat_map(|l| &l.updates) {
        bias += f64::from(u.dmu_bias);
        all += f64::from(u.dmu_bias + u.dmu_light);
        share += f64::from(u.last2_share);
        n += 1;
    }
    DynamicsSummary {
        master_seed,
        lifetimes: per.len(),
        absorbed: count(&|l| l.absorbed_from.is_some()),
        median_sigma_collapse: median,
        sigma_collapsed: collapse.len(),
        locked_in: [
            count(&|l| l.lock_in[0].is_some()),
            count(&|l| l.lock_in[1].is_some()),
        ],
        locked_on_high: [count(&|l| high(l, 0)), count(&|l| high(l, 1))],
        expected_at_swap_high_locked: (!swaps.is_empty())
            .then(|| swaps.iter().sum::<f64>() / swaps.len() as f64),
        dmu_bias_share: if all > 0.0 { bias / all } else { f64::NAN },
        mean_last2_share: if n > 0 { share / n as f64 } else { f64::NAN },
        per_lifetime: per,
    }
}
