//! The learner's lower-level update (`learn`) and its two variant options (the
//! zero-mean σ eligibility, bounded μ) against values computed by hand.

mod common;

use common::{Recorder, fingerprint};
use rand_core::SeedableRng;
use ssrl_nostd::learner::SQRT_2_OVER_PI;
use ssrl_nostd::{
    Config, ConfigField, Controller, DefaultRng, Error, Learner, LearnerOptions, SigmaEligibility,
};

type Tiny = Learner<3, 2, 4>;

const MU: [f32; 6] = [0.2, -0.4, 0.7, 0.1, 0.5, -0.3];
const SIGMA: [f32; 6] = [0.3, 0.6, 0.9, 0.5, 0.05, 1.0];

fn tiny() -> Tiny {
    tiny_with(LearnerOptions::PAPER)
}

/// [`tiny`] with `options`' σ eligibility and μ bound.
fn tiny_with(options: LearnerOptions) -> Tiny {
    let config = Config {
        eta_mu: 0.3,
        eta_sigma: 0.2,
        ..Config::PAPER
    };
    Tiny::from_parts(
        LearnerOptions { config, ..options },
        common::column_major(&MU),
        common::column_major(&SIGMA),
    )
    .unwrap()
}

#[test]
fn end_trial_is_learn_with_the_window_mean_then_a_push() {
    let (mut a, mut b) = (tiny(), tiny());
    let (mut ra, mut rb) = (DefaultRng::seed_from_u64(3), DefaultRng::seed_from_u64(3));
    // b keeps its own copy of what a's window does: 4 slots, zeros first.
    let mut window = ssrl_nostd::RewardWindow::<4>::new();
    for (t, r) in [0.6f32, -0.25, 0.9, 0.1, 0.45, -0.25]
        .into_iter()
        .enumerate()
    {
        let x = [true, t % 2 == 0, t % 3 != 1];
        a.step(&x, &mut ra, &mut ());
        b.step(&x, &mut rb, &mut ());
        let expected = window.mean();
        assert_eq!(a.end_trial(r), b.learn(r, expected));
        window.push(r).unwrap();
        assert_eq!(a.mu(), b.mu());
        assert_eq!(a.sigma(), b.sigma());
    }
    assert_eq!(a.trials(), b.trials());
    assert_eq!(
        b.window().stored().len(),
        0,
        "learn leaves the window alone"
    );
}

#[test]
fn learn_moves_along_the_traces_by_the_given_surprise() {
    let mut learner = tiny();
    let mut rng = DefaultRng::seed_from_u64(8);
    learner.step(&[true, false, true], &mut rng, &mut ());
    let (tm, ts) = (learner.trace_mu(), learner.trace_sigma());
    let (r, expected) = (0.5f32, 0.8f32);
    let report = learner.learn(r, expected).unwrap();
    assert_eq!(report.expected_reward, Some(0.8));
    let surprise = r - expected;
    for k in 0..6 {
        let hand_mu = MU[k] + tm.as_slice()[k] * (0.3 * surprise);
        let hand_sigma = (SIGMA[k] + ts.as_slice()[k] * (0.2 * surprise)).clamp(0.05, 1.0);
        assert_eq!(learner.mu().as_slice()[k], hand_mu, "μ synapse {k}");
        assert_eq!(learner.sigma().as_slice()[k], hand_sigma, "σ synapse {k}");
    }
    assert_eq!(learner.trials(), 1);
}

#[test]
fn learn_refuses_a_bad_reward_or_expectation_and_changes_nothing() {
    let mut learner = tiny();
    let mut rng = DefaultRng::seed_from_u64(2);
    learner.step(&[true, true, true], &mut rng, &mut ());
    let before = fingerprint(&learner);
    for (r, e, error) in [
        (f32::NAN, 0.0, Error::NonFiniteReward),
        (0.1, f32::NAN, Error::NonFiniteReward),
        (0.1, f32::NEG_INFINITY, Error::NonFiniteReward),
        (0.1, 2.0e6, Error::RewardOutOfRange),
        (-3.0e6, 0.0, Error::RewardOutOfRange),
    ] {
        assert_eq!(learner.learn(r, e), Err(error), "r = {r}, r̄ = {e}");
        assert_eq!(fingerprint(&learner), before);
    }
}

#[test]
fn the_zero_mean_sigma_eligibility_subtracts_sigma_times_sqrt_2_over_pi() {
    let zero_mean = LearnerOptions {
        sigma_eligibility: SigmaEligibility::ZeroMean,
        ..LearnerOptions::PAPER
    };
    let mut learner = tiny_with(zero_mean);
    let mut rng = DefaultRng::seed_from_u64(5);
    let mut rec = Recorder::default();
    let inputs = [[true, false, true], [true, true, false]];
    for x in &inputs {
        learner.step(x, &mut rng, &mut rec);
    }
    let k = 0.797_884_6f32; // √(2/π)
    assert_eq!(SQRT_2_OVER_PI, k);
    assert!((f64::from(k) - (2.0 / std::f64::consts::PI).sqrt()).abs() < 1e-7);
    for s in 0..6 {
        let i = s % 3;
        let e = |t: usize| {
            if inputs[t][i] {
                (rec.steps[t].1.as_slice()[s] - MU[s]).abs() - SIGMA[s] * k
            } else {
                0.0
            }
        };
        assert_eq!(
            learner.trace_sigma().as_slice()[s],
            0.5 * e(0) + e(1),
            "Ê_σ synapse {s}"
        );
    }
    // The option is the learner's, a restart's options say it again; the paper's is
    // the default.
    assert_eq!(
        learner.options().sigma_eligibility,
        SigmaEligibility::ZeroMean
    );
    learner
        .restart(zero_mean, &mut DefaultRng::seed_from_u64(1))
        .unwrap();
    assert_eq!(learner.sigma_eligibility(), SigmaEligibility::ZeroMean);
    learner
        .restart(Config::PAPER, &mut DefaultRng::seed_from_u64(1))
        .unwrap();
    assert_eq!(learner.sigma_eligibility(), SigmaEligibility::Paper);
    assert_eq!(Tiny::blank().sigma_eligibility(), SigmaEligibility::Paper);
}

#[test]
fn the_zero_mean_eligibility_averages_to_zero_and_the_papers_does_not() {
    // Many one-step trials of one synapse: the mean of e_σ/σ estimates E|z| − k.
    let mut sums = [0.0f64; 2];
    for (n, eligibility) in [SigmaEligibility::Paper, SigmaEligibility::ZeroMean]
        .into_iter()
        .enumerate()
    {
        let options = LearnerOptions {
            sigma_eligibility: eligibility,
            ..LearnerOptions::PAPER
        };
        let mut learner = Learner::<1, 1, 4>::from_parts(
            options,
            ssrl_nostd::Synapses::splat(0.0),
            ssrl_nostd::Synapses::splat(0.5),
        )
        .unwrap();
        let mut rng = DefaultRng::seed_from_u64(17);
        for _ in 0..20_000 {
            learner.begin_trial(&mut rng);
            learner.step(&[true], &mut rng, &mut ());
            sums[n] += f64::from(learner.trace_sigma().as_slice()[0]) / 0.5;
        }
    }
    let means = sums.map(|s| s / 20_000.0);
    // Paper: E|z| − 1 = −0.2021; zero-mean: 0. The sd of |z| is 0.60, so the standard
    // error of 20,000 draws is 0.0043: a margin of 0.02 is > 4.5 standard errors.
    assert!((means[0] + 0.2021).abs() < 0.02, "{means:?}");
    assert!(means[1].abs() < 0.02, "{means:?}");
}

#[test]
fn a_mu_limit_clamps_every_mean_after_the_update() {
    let mut learner = tiny_with(LearnerOptions {
        mu_limit: 0.35,
        ..LearnerOptions::PAPER
    });
    let mut rng = DefaultRng::seed_from_u64(8);
    learner.step(&[true, false, true], &mut rng, &mut ());
    let tm = learner.trace_mu();
    // A large surprise sends every touched μ far out: each lands on ±0.35 or stays
    // within; input 1 was not used, and its μ = −0.4 is clamped too.
    learner.learn(1.0e5, 0.0).unwrap();
    for (s, &mu) in MU.iter().enumerate() {
        let free = mu + tm.as_slice()[s] * (0.3 * 1.0e5);
        let hand = free.clamp(-0.35, 0.35);
        if s % 3 == 1 {
            assert_eq!(free, mu, "unused this trial");
        }
        assert_eq!(learner.mu().as_slice()[s], hand, "μ synapse {s}");
    }
    assert_eq!(learner.mu_limit(), 0.35);
}

#[test]
fn a_mu_limit_must_be_positive() {
    let mut learner = tiny();
    let before = fingerprint(&learner);
    let mut rng = DefaultRng::seed_from_u64(4);
    let untouched = rng.clone();
    for bad in [0.0, -1.0, -0.0, f32::NAN, f32::NEG_INFINITY] {
        let options = LearnerOptions {
            mu_limit: bad,
            ..LearnerOptions::PAPER
        };
        let refused = Err(Error::InvalidConfig(ConfigField::MuLimit));
        assert_eq!(learner.restart(options, &mut rng), refused);
        assert_eq!(
            Tiny::from_parts(options, *learner.mu(), *learner.sigma()).err(),
            refused.err()
        );
        // Refused before anything was drawn or changed.
        assert_eq!((fingerprint(&learner), &rng), (before.clone(), &untouched));
        assert_eq!(learner.mu_limit(), f32::INFINITY);
    }
    let smallest = LearnerOptions {
        mu_limit: f32::MIN_POSITIVE,
        ..LearnerOptions::PAPER
    };
    assert!(learner.restart(smallest, &mut rng).is_ok());
}
