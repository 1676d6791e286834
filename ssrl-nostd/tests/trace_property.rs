//! The O(1) trace recurrence Ê ← d·Ê + e(t) equals the explicit Σ_k e(k) d^(t−k).

mod common;

use common::Recorder;
use proptest::prelude::*;
use rand_core::SeedableRng;
use ssrl_nostd::{Config, DefaultRng, Learner, Synapses};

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
                if x[i] {
                    let dev = f64::from(w.as_slice()[k]) - m;
                    sum_mu += dev * f64::from(discount_mu).powi((t - 1 - step) as i32);
                    sum_sigma += (dev.abs() - s) * f64::from(discount_sigma).powi((t - 1 - step) as i32);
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
