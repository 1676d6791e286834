//! The O(1) trace recurrence Ê ← d·Ê + e(t) equals the explicit Σ_k e(k) d^(t−k).

mod common;

use common::Recorder;
use proptest::prelude::*;
use rand_core::SeedableRng;
use ssrl_nostd::{Config, DefaultRng, InputBits, Learner, RealInputs, Synapses};

type L = Learner<4, 2, 8>;

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, rng_seed: proptest::test_runner::RngSeed::Fixed(0x55e1), ..ProptestConfig::default() })]

    #[test]
    fn recurrence_equals_the_explicit_discounted_sum(
        seed in any::<u64>(),
        discount_mu in 0.0f32..=1.0,
        discount_sigma in 0.0f32..=1.0,
        inputs in prop::collection::vec(prop::array::uniform4(any::<bool>()), 1..120),
    ) {
        let config = Config { discount_mu, discount_sigma, ..Config::PAPER };
        let mut rng = DefaultRng::seed_from_u64(seed);
        let mu = Synapses::<4, 2>::from_fn(|i, j| 0.25 * i as f32 - 0.5 * j as f32);
        let sigma = Synapses::<4, 2>::from_fn(|i, j| 0.1 + 0.2 * i as f32 + 0.05 * j as f32);
        let mut learner = L::from_parts(config, mu, sigma).unwrap();
        let mut rec = Recorder::default();
        for x in &inputs {
            learner.step(x, &mut rng, &mut rec);
        }
        let t = inputs.len();
        for k in 0..8 {
            let i = k % 4;
            let (m, s) = (f64::from(mu.as_slice()[k]), f64::from(sigma.as_slice()[k]));
            let (mut sum_mu, mut sum_sigma) = (0.0f64, 0.0f64);
            for (step, (x, w, _)) in rec.steps.iter().enumerate() {
                if x[i] != 0.0 {
                    let (x, dev) = (f64::from(x[i]), f64::from(w.as_slice()[k]) - m);
                    sum_mu += x * dev * f64::from(discount_mu).powi((t - 1 - step) as i32);
                    sum_sigma += x * (dev.abs() - s) * f64::from(discount_sigma).powi((t - 1 - step) as i32);
                }
            }
            let got_mu = f64::from(learner.trace_mu().as_slice()[k]);
            let got_sigma = f64::from(learner.trace_sigma().as_slice()[k]);
            // f32 recurrence vs f64 sum: the error grows with the number of terms.
            let tol = |sum: f64| 1e-5 * (1.0 + sum.abs()) * t as f64;
            prop_assert!((got_mu - sum_mu).abs() <= tol(sum_mu), "Ê_μ[{}] = {} vs Σ = {}", k, got_mu, sum_mu);
            prop_assert!((got_sigma - sum_sigma).abs() <= tol(sum_sigma), "Ê_σ[{}] = {} vs Σ = {}", k, got_sigma, sum_sigma);
        }
    }
}

/// The plain update every step, as the learner did it before the lazy decay: for each
/// synapse Ê_μ ← d_μ·Ê_μ + x·(w − μ), Ê_σ ← d_σ·Ê_σ + x·(|w − μ| − σ), in `f32`.
struct Plain<const I: usize, const O: usize> {
    trace_mu: Synapses<I, O>,
    trace_sigma: Synapses<I, O>,
}

impl<const I: usize, const O: usize> Plain<I, O> {
    fn new() -> Self {
        Plain {
            trace_mu: Synapses::splat(0.0),
            trace_sigma: Synapses::splat(0.0),
        }
    }

    fn step(
        &mut self,
        config: &Config,
        mu: &Synapses<I, O>,
        sigma: &Synapses<I, O>,
        x: &[f32; I],
        w: &Synapses<I, O>,
    ) {
        for j in 0..O {
            for i in 0..I {
                let (tm, ts) = (&mut self.trace_mu[(i, j)], &mut self.trace_sigma[(i, j)]);
                if x[i] != 0.0 {
                    let deviation = w[(i, j)] - mu[(i, j)];
                    *tm = config.discount_mu * *tm + x[i] * deviation;
                    *ts = config.discount_sigma * *ts + x[i] * (deviation.abs() - sigma[(i, j)]);
                } else {
                    *tm *= config.discount_mu;
                    *ts *= config.discount_sigma;
                }
            }
        }
    }
}

fn bits<const I: usize, const O: usize>(s: &Synapses<I, O>) -> Vec<u32> {
    s.iter().map(|v| v.to_bits()).collect()
}

/// How the inputs of [`lazy_equals_plain`] are given.
#[derive(Clone, Copy, Debug)]
enum Kind {
    /// `[bool; I]`: the binary fast path.
    Binary,
    /// [`RealInputs`]: an active input takes a value in [−1, 1] (never 0).
    Real,
}

/// Runs `steps` steps with inputs from `activity` (input i on with probability
/// activity[i] / 256) and checks the learner's traces against [`Plain`] bit for bit
/// after every step, then the end-of-trial update against the plain formula.
fn lazy_equals_plain(
    config: Config,
    seed: u64,
    steps: usize,
    activity: [u8; 5],
    check_every: usize,
) {
    lazy_equals_plain_with(Kind::Binary, config, seed, steps, activity, check_every)
}

fn lazy_equals_plain_with(
    kind: Kind,
    config: Config,
    seed: u64,
    steps: usize,
    activity: [u8; 5],
    check_every: usize,
) {
    type L5 = Learner<5, 2, 16>;
    let mu = Synapses::<5, 2>::from_fn(|i, j| 0.3 * i as f32 - 0.4 * j as f32 + 0.05);
    let sigma = Synapses::<5, 2>::from_fn(|i, j| 0.07 + 0.19 * i as f32 + 0.11 * j as f32);
    let mut learner = L5::from_parts(config, mu, sigma).unwrap();
    let mut plain = Plain::<5, 2>::new();
    let mut rng = DefaultRng::seed_from_u64(seed);
    let mut inputs_rng = DefaultRng::seed_from_u64(seed ^ 0xa5a5);
    for t in 0..steps {
        let x: [f32; 5] = core::array::from_fn(|i| {
            let draw = rand_core::Rng::next_u32(&mut inputs_rng);
            let on = (draw & 0xff) < u32::from(activity[i]);
            match (on, kind) {
                (false, _) => 0.0,
                (true, Kind::Binary) => 1.0,
                // A value in [−1, 1] \ {0}: 2·(k + 1)/2^16 − 1 − 2^-16, k < 2^16.
                (true, Kind::Real) => ((draw >> 16) as f32 * 2.0 + 1.0) / 65_536.0 - 1.0,
            }
        });
        let mut rec = Recorder::default();
        match kind {
            Kind::Binary => learner.step(&x.map(|x| x != 0.0), &mut rng, &mut rec),
            Kind::Real => learner.step(&RealInputs::new(x).unwrap(), &mut rng, &mut rec),
        };
        assert_eq!(rec.steps[0].0, x, "the observer sees the inputs");
        plain.step(&config, &mu, &sigma, &x, &rec.steps[0].1);
        if t % check_every == 0 || t + 1 == steps {
            assert_eq!(
                bits(&learner.trace_mu()),
                bits(&plain.trace_mu),
                "Ê_μ at step {t}"
            );
            assert_eq!(
                bits(&learner.trace_sigma()),
                bits(&plain.trace_sigma),
                "Ê_σ at step {t}"
            );
        }
    }
    let reward = 0.7f32;
    let surprise = reward - learner.expected_reward();
    learner.end_trial(reward).unwrap();
    for k in 0..10 {
        let m = mu.as_slice()[k] + plain.trace_mu.as_slice()[k] * (config.eta_mu * surprise);
        let s = (sigma.as_slice()[k]
            + plain.trace_sigma.as_slice()[k] * (config.eta_sigma * surprise))
            .clamp(config.sigma_min, config.sigma_max);
        assert_eq!(learner.mu().as_slice()[k].to_bits(), m.to_bits(), "μ[{k}]");
        assert_eq!(
            learner.sigma().as_slice()[k].to_bits(),
            s.to_bits(),
            "σ[{k}]"
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 120, rng_seed: proptest::test_runner::RngSeed::Fixed(0x1a2e), ..ProptestConfig::default() })]

    /// The lazy decay (d_μ = d_σ a power of two) and the plain update (any other) give the
    /// bits of the plain per-step update, over trials long enough for an idle input's
    /// traces to decay through the subnormal range to zero.
    #[test]
    fn the_traces_are_bit_identical_to_the_plain_update(
        seed in any::<u64>(),
        discounts in prop::sample::select(vec![
            (0.5f32, 0.5f32), (0.25, 0.25), (1.0, 1.0), (0.25, 0.5), (0.5, 0.3), (0.9, 0.7),
        ]),
        steps in 1usize..1_500,
        activity in prop::array::uniform5(prop::sample::select(vec![0u8, 1, 3, 40, 128, 250, 255])),
    ) {
        let config = Config { discount_mu: discounts.0, discount_sigma: discounts.1, ..Config::PAPER };
        lazy_equals_plain(config, seed, steps, activity, 7);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 120, rng_seed: proptest::test_runner::RngSeed::Fixed(0x7ea1), ..ProptestConfig::default() })]

    /// Real-valued inputs: the same lazy decay, with e(t) = x·(w − μ) and
    /// x·(|w − μ| − σ), gives the bits of the plain per-step update too.
    #[test]
    fn real_valued_traces_are_bit_identical_to_the_plain_update(
        seed in any::<u64>(),
        discounts in prop::sample::select(vec![(0.5f32, 0.5f32), (0.25, 0.25), (0.9, 0.7), (0.99, 0.99)]),
        steps in 1usize..1_500,
        activity in prop::array::uniform5(prop::sample::select(vec![0u8, 3, 128, 255])),
    ) {
        let config = Config { discount_mu: discounts.0, discount_sigma: discounts.1, ..Config::PAPER };
        lazy_equals_plain_with(Kind::Real, config, seed, steps, activity, 7);
    }
}

#[test]
fn idle_traces_pass_through_the_subnormal_range_bit_for_bit() {
    // Input 0 always on, the others idle for hundreds of steps between rare uses: their
    // traces halve through 2^-126 .. 2^-149 to zero and come back.
    for seed in 0..20 {
        lazy_equals_plain(Config::PAPER, seed, 1_200, [255, 1, 1, 2, 0], 1);
    }
}

#[test]
fn a_long_trial_and_a_careful_update_stay_bit_identical() {
    // 70,000 steps in one trial.
    lazy_equals_plain(Config::PAPER, 9, 70_000, [255, 3, 1, 128, 0], 997);
    // σ_max above 2^100: the overflow bound cannot vouch, the update takes its checking
    // pass first, and still gives the plain formula's bits.
    let wide = Config {
        sigma_max: 2e30,
        ..Config::PAPER
    };
    lazy_equals_plain(wide, 10, 500, [255, 40, 3, 128, 1], 13);
}

/// The promise of `inputs`' docs: real inputs of 0 and 1, and the same inputs as an
/// [`InputBits`], give the binary path's bits — the same activations, traces and
/// updates, step after step, trial after trial.
#[test]
fn real_inputs_of_zero_and_one_give_the_binary_bits() {
    type L19 = Learner<19, 2, 16>;
    for seed in 0..8 {
        let mut rng_b = DefaultRng::seed_from_u64(seed);
        let mut rng_r = rng_b.clone();
        let mut rng_s = rng_b.clone();
        let mut binary = L19::new(Config::PAPER, &mut rng_b).unwrap();
        let mut real = L19::new(Config::PAPER, &mut rng_r).unwrap();
        let mut set = L19::new(Config::PAPER, &mut rng_s).unwrap();
        let mut inputs_rng = DefaultRng::seed_from_u64(seed ^ 0x5eed);
        for trial in 0..20 {
            for _ in 0..50 {
                let x: [bool; 19] = core::array::from_fn(|i| {
                    i == 18 || rand_core::Rng::next_u32(&mut inputs_rng) % 5 == 0
                });
                let as_real = RealInputs::new(x.map(f32::from)).unwrap();
                let a = binary.step(&x, &mut rng_b, &mut ());
                let b = real.step(&as_real, &mut rng_r, &mut ());
                let c = set.step(&InputBits::from_bools(&x), &mut rng_s, &mut ());
                assert_eq!(a.map(f32::to_bits), b.map(f32::to_bits), "seed {seed}");
                assert_eq!(a.map(f32::to_bits), c.map(f32::to_bits), "seed {seed}");
            }
            assert_eq!(bits(&binary.trace_mu()), bits(&real.trace_mu()));
            assert_eq!(bits(&binary.trace_sigma()), bits(&real.trace_sigma()));
            assert_eq!(bits(&binary.trace_mu()), bits(&set.trace_mu()));
            assert_eq!(bits(&binary.trace_sigma()), bits(&set.trace_sigma()));
            let reward = 0.05 * trial as f32 - 0.3;
            let report = binary.end_trial(reward);
            assert_eq!(report, real.end_trial(reward));
            assert_eq!(report, set.end_trial(reward));
            assert_eq!(bits(binary.mu()), bits(real.mu()), "seed {seed}");
            assert_eq!(bits(binary.sigma()), bits(real.sigma()), "seed {seed}");
            assert_eq!(bits(binary.mu()), bits(set.mu()), "seed {seed}");
            assert_eq!(bits(binary.sigma()), bits(set.sigma()), "seed {seed}");
        }
    }
}
