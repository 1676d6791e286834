//! Each equation of paper §II against values computed by hand from the sampled weights.

mod common;

use common::{Recorder, fingerprint};
use rand_core::SeedableRng;
use ssrl_nostd::tanh::tanh;
use ssrl_nostd::{Config, DefaultRng, Learner, Synapses};

type Tiny = Learner<3, 2, 4>;

fn tiny(mu: [f32; 6], sigma: [f32; 6], config: Config) -> Tiny {
    Tiny::from_parts(
        config,
        common::column_major(&mu),
        common::column_major(&sigma),
    )
    .unwrap()
}

const MU: [f32; 6] = [0.2, -0.4, 0.7, 0.1, 0.5, -0.3];
const SIGMA: [f32; 6] = [0.3, 0.6, 0.9, 0.5, 0.05, 1.0];

#[test]
fn eq2_activation_is_tanh_of_the_active_weights() {
    let mut learner = tiny(MU, SIGMA, Config::PAPER);
    let mut rng = DefaultRng::seed_from_u64(11);
    let mut rec = Recorder::default();
    let x = [true, false, true];
    let a = learner.step(&x, &mut rng, &mut rec);
    let w = rec.steps[0].1;
    assert_eq!(a[0], tanh(w[(0, 0)] + w[(2, 0)]));
    assert_eq!(a[1], tanh(w[(0, 1)] + w[(2, 1)]));
    // Input 1 is off: its weights were not drawn.
    assert!(w[(1, 0)].is_nan() && w[(1, 1)].is_nan());
    // No active input: Σ is empty, a = tanh(0) = 0.
    let a = learner.step(&[false; 3], &mut rng, &mut ());
    assert_eq!(a, [0.0, 0.0]);
}

#[test]
fn eq4_eq7_traces_accumulate_with_discount() {
    let mut learner = tiny(MU, SIGMA, Config::PAPER);
    let mut rng = DefaultRng::seed_from_u64(5);
    let mut rec = Recorder::default();
    let inputs = [
        [true, false, true],
        [true, true, false],
        [false, false, true],
    ];
    for x in &inputs {
        learner.step(x, &mut rng, &mut rec);
    }
    let d = 0.5f32;
    for k in 0..6 {
        let (i, mu, sigma) = (k % 3, MU[k], SIGMA[k]);
        let e_mu = |t: usize| {
            if inputs[t][i] {
                rec.steps[t].1.as_slice()[k] - mu
            } else {
                0.0
            }
        };
        let e_sigma = |t: usize| {
            if inputs[t][i] {
                (rec.steps[t].1.as_slice()[k] - mu).abs() - sigma
            } else {
                0.0
            }
        };
        // Ê(3) = e(1) d² + e(2) d + e(3), in the recurrence's order of operations.
        let hand_mu = d * (d * e_mu(0) + e_mu(1)) + e_mu(2);
        let hand_sigma = d * (d * e_sigma(0) + e_sigma(1)) + e_sigma(2);
        assert_eq!(learner.trace_mu().as_slice()[k], hand_mu, "Ê_μ synapse {k}");
        assert_eq!(
            learner.trace_sigma().as_slice()[k],
            hand_sigma,
            "Ê_σ synapse {k}"
        );
    }
}

#[test]
fn eq3_eq5_eq6_update_from_traces_and_surprise() {
    let config = Config {
        eta_mu: 0.3,
        eta_sigma: 0.2,
        ..Config::PAPER
    };
    let mut learner = tiny(MU, SIGMA, config);
    let mut rng = DefaultRng::seed_from_u64(8);
    learner.step(&[true, true, true], &mut rng, &mut ());
    learner.step(&[true, false, true], &mut rng, &mut ());
    let (tm, ts) = (learner.trace_mu(), learner.trace_sigma());

    // Window of 4 zeros: r̄ = 0, so r − r̄ = r.
    let r = 0.6f32;
    let report = learner.end_trial(r).unwrap();
    assert_eq!(report.expected_reward, Some(0.0));
    for k in 0..6 {
        let hand_mu = MU[k] + tm.as_slice()[k] * (0.3 * (r - 0.0));
        let hand_sigma = (SIGMA[k] + ts.as_slice()[k] * (0.2 * (r - 0.0))).clamp(0.05, 1.0);
        assert_eq!(learner.mu().as_slice()[k], hand_mu, "μ synapse {k}");
        assert_eq!(learner.sigma().as_slice()[k], hand_sigma, "σ synapse {k}");
    }

    // Second trial: r̄ = (0.6 + 0 + 0 + 0) / 4 = 0.15, taken before the push.
    let (mu1, sigma1) = (*learner.mu(), *learner.sigma());
    learner.step(&[false, true, false], &mut rng, &mut ());
    let (tm, ts) = (learner.trace_mu(), learner.trace_sigma());
    let r = -0.25f32;
    let report = learner.end_trial(r).unwrap();
    assert_eq!(report.expected_reward, Some(0.15));
    let surprise = r - 0.15;
    for k in 0..6 {
        assert_eq!(
            learner.mu().as_slice()[k],
            mu1.as_slice()[k] + tm.as_slice()[k] * (0.3 * surprise)
        );
        let s = (sigma1.as_slice()[k] + ts.as_slice()[k] * (0.2 * surprise)).clamp(0.05, 1.0);
        assert_eq!(learner.sigma().as_slice()[k], s);
    }
    // Inputs 0 and 2 were inactive in trial 2: their traces were zero, so they did not move.
    for k in [0, 2, 3, 5] {
        assert_eq!(learner.mu().as_slice()[k], mu1.as_slice()[k]);
    }
}

#[test]
fn traces_reset_between_trials() {
    let mut learner = tiny(MU, SIGMA, Config::PAPER);
    let mut rng = DefaultRng::seed_from_u64(1);
    for _ in 0..10 {
        learner.step(&[true, true, true], &mut rng, &mut ());
    }
    assert!(learner.trace_mu().iter().all(|&v| v != 0.0));
    learner.end_trial(0.3).unwrap();
    assert!(
        learner
            .trace_mu()
            .iter()
            .chain(learner.trace_sigma().iter())
            .all(|&v| v == 0.0)
    );
    // An end of trial with no step changes μ and σ by nothing.
    let (mu, sigma) = (*learner.mu(), *learner.sigma());
    learner.end_trial(0.9).unwrap();
    assert_eq!((mu, sigma), (*learner.mu(), *learner.sigma()));
    assert_eq!(learner.trials(), 2);
}

#[test]
fn sigma_is_clamped_at_both_bounds() {
    // Large rates push σ far past both bounds in one update.
    let config = Config {
        eta_sigma: 50.0,
        ..Config::PAPER
    };
    let mut rng = DefaultRng::seed_from_u64(3);
    for reward in [0.9f32, -0.9] {
        let mut learner = tiny([0.0; 6], [0.5; 6], config);
        for _ in 0..20 {
            learner.step(&[true, true, true], &mut rng, &mut ());
        }
        let ts = learner.trace_sigma();
        learner.end_trial(reward).unwrap();
        for k in 0..6 {
            let pushed = 0.5 + ts.as_slice()[k] * (50.0 * reward);
            let s = learner.sigma().as_slice()[k];
            if pushed <= 0.05 {
                assert_eq!(s, 0.05);
            } else if pushed >= 1.0 {
                assert_eq!(s, 1.0);
            }
            assert!((0.05..=1.0).contains(&s));
        }
    }
}

#[test]
fn both_clamps_are_reached() {
    let config = Config {
        eta_sigma: 50.0,
        ..Config::PAPER
    };
    let (mut low, mut high) = (false, false);
    for seed in 0..50 {
        let mut rng = DefaultRng::seed_from_u64(seed);
        let mut learner = tiny([0.0; 6], [0.5; 6], config);
        learner.step(&[true, true, true], &mut rng, &mut ());
        learner.end_trial(0.9).unwrap();
        low |= learner.sigma().iter().any(|&s| s == 0.05);
        high |= learner.sigma().iter().any(|&s| s == 1.0);
    }
    assert!(low && high, "low clamp hit: {low}, high clamp hit: {high}");
}

/// Tables I and II: sign of (r − r̄) × sign of the trace → direction of the change.
#[test]
fn tables_one_and_two_all_eight_rows() {
    // rows: (reward positive?, trace positive?) -> expected change positive?
    let rows = [
        (true, true, true),
        (true, false, false),
        (false, true, false),
        (false, false, true),
    ];
    for (table, use_sigma) in [("I (mean)", false), ("II (std. dev.)", true)] {
        for &(reward_up, trace_up, expect_up) in &rows {
            // Find a seed whose single sample gives the trace sign wanted (deterministic search).
            let (learner_before, learner_after) = (0..1000u64)
                .find_map(|seed| {
                    let mut rng = DefaultRng::seed_from_u64(seed);
                    let mut learner = Learner::<1, 1, 4>::from_parts(
                        Config::PAPER,
                        Synapses::splat(0.5),
                        Synapses::splat(0.5),
                    )
                    .unwrap();
                    learner.step(&[true], &mut rng, &mut ());
                    let trace = if use_sigma {
                        learner.trace_sigma().as_slice()[0]
                    } else {
                        learner.trace_mu().as_slice()[0]
                    };
                    if (trace > 0.0) != trace_up || trace == 0.0 {
                        return None;
                    }
                    let before = learner.clone();
                    learner
                        .end_trial(if reward_up { 0.5 } else { -0.25 })
                        .unwrap();
                    Some((before, learner))
                })
                .unwrap();
            let (old, new) = if use_sigma {
                (
                    learner_before.sigma().as_slice()[0],
                    learner_after.sigma().as_slice()[0],
                )
            } else {
                (
                    learner_before.mu().as_slice()[0],
                    learner_after.mu().as_slice()[0],
                )
            };
            assert_ne!(old, new, "table {table}: no change");
            assert_eq!(
                new > old,
                expect_up,
                "table {table}: r−r̄ {} trace {} should {}",
                if reward_up { "> 0" } else { "< 0" },
                if trace_up { "> 0" } else { "< 0" },
                if expect_up { "increase" } else { "decrease" }
            );
        }
    }
}

#[test]
fn new_draws_mu_uniformly_and_sets_sigma_init() {
    let mut rng = DefaultRng::seed_from_u64(99);
    let learner = ssrl_nostd::paper::PaperLearner::new(Config::PAPER, &mut rng).unwrap();
    assert!(learner.mu().iter().all(|m| (0.0..1.0).contains(m)));
    assert!(learner.sigma().iter().all(|&s| s == 0.9));
    let mean = learner.mu().iter().sum::<f32>() / 38.0;
    assert!(
        (0.3..0.7).contains(&mean),
        "mean of 38 U[0,1) draws: {mean}"
    );
    assert_eq!(learner.expected_reward(), 0.0);
    assert_eq!(learner.window().len(), 800);
    // Same seed, same learner.
    let again =
        ssrl_nostd::paper::PaperLearner::new(Config::PAPER, &mut DefaultRng::seed_from_u64(99))
            .unwrap();
    assert_eq!(fingerprint(&learner), fingerprint(&again));
}

#[test]
fn eq1_sampled_weights_follow_each_synapse_distribution() {
    let mut learner = tiny(MU, SIGMA, Config::PAPER);
    let mut rng = DefaultRng::seed_from_u64(2024);
    let mut rec = Recorder::default();
    let n = 40_000;
    for _ in 0..n {
        learner.step(&[true; 3], &mut rng, &mut rec);
    }
    for k in 0..6 {
        let samples: Vec<f64> = rec
            .steps
            .iter()
            .map(|s| f64::from(s.1.as_slice()[k]))
            .collect();
        let mean = samples.iter().sum::<f64>() / n as f64;
        let var = samples.iter().map(|w| (w - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        let sd = f64::from(SIGMA[k]);
        // 6 standard errors: holds for any reasonable seed, fails for a wrong μ or σ.
        assert!(
            (mean - f64::from(MU[k])).abs() < 6.0 * sd / (n as f64).sqrt(),
            "synapse {k} mean {mean}"
        );
        assert!(
            (var.sqrt() / sd - 1.0).abs() < 0.03,
            "synapse {k} sd {}",
            var.sqrt()
        );
    }
}

#[test]
fn restart_in_place_equals_a_new_learner() {
    let mut rng = DefaultRng::seed_from_u64(4);
    let mut used = ssrl_nostd::paper::PaperLearner::new(Config::PAPER, &mut rng).unwrap();
    let mut inputs = [false; 19];
    inputs[18] = true;
    for _ in 0..10 {
        used.step(&inputs, &mut rng, &mut ());
        used.end_trial(0.4).unwrap();
    }
    used.step(&inputs, &mut rng, &mut ());
    used.restart(Config::PAPER, &mut DefaultRng::seed_from_u64(77))
        .unwrap();
    let fresh =
        ssrl_nostd::paper::PaperLearner::new(Config::PAPER, &mut DefaultRng::seed_from_u64(77))
            .unwrap();
    assert_eq!(fingerprint(&used), fingerprint(&fresh));
    // The blank learner is the paper's configuration with μ = 0 and σ = σ₀.
    let blank = ssrl_nostd::paper::PaperLearner::blank();
    assert!(blank.mu().iter().all(|&m| m == 0.0) && blank.sigma().iter().all(|&s| s == 0.9));
    assert_eq!((blank.trials(), blank.expected_reward()), (0, 0.0));
}
