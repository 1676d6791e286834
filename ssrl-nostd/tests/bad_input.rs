//! Every bad input is refused with its error, and the state is bit-identical afterwards.

mod common;

use common::fingerprint;
use rand_core::SeedableRng;
use ssrl_nostd::paper::{PaperLearner, PaperRandomControl};
use ssrl_nostd::{
    Config, ConfigField, Controller, DefaultRng, Error, Learner, MAX_ABS_REWARD, Synapses,
    TrialLimits,
};

/// A learner in the middle of a lifetime: rewards in its window, traces under way.
fn busy_learner() -> (PaperLearner, DefaultRng) {
    let mut rng = DefaultRng::seed_from_u64(77);
    let mut learner = PaperLearner::new(Config::PAPER, &mut rng).unwrap();
    let mut inputs = [false; 19];
    inputs[3] = true;
    inputs[18] = true;
    for trial in 0..5 {
        for _ in 0..7 {
            learner.step(&inputs, &mut rng, &mut ());
        }
        learner.end_trial(0.1 * trial as f32).unwrap();
    }
    for _ in 0..3 {
        learner.step(&inputs, &mut rng, &mut ());
    }
    (learner, rng)
}

#[test]
fn non_finite_rewards_are_refused_and_change_nothing() {
    let (mut learner, _) = busy_learner();
    let before = fingerprint(&learner);
    for reward in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, -f32::NAN] {
        assert_eq!(learner.end_trial(reward), Err(Error::NonFiniteReward));
        assert_eq!(fingerprint(&learner), before);
    }
    for reward in [MAX_ABS_REWARD * 2.0, -f32::MAX] {
        assert_eq!(learner.end_trial(reward), Err(Error::RewardOutOfRange));
        assert_eq!(fingerprint(&learner), before);
    }
    // A good reward afterwards is taken as if nothing had happened.
    let (mut twin, _) = busy_learner();
    assert_eq!(learner.end_trial(0.5), twin.end_trial(0.5));
    assert_eq!(fingerprint(&learner), fingerprint(&twin));
}

#[test]
fn an_overflowing_update_is_refused_and_changes_nothing() {
    let config = Config {
        eta_mu: f32::MAX,
        ..Config::PAPER
    };
    let mut rng = DefaultRng::seed_from_u64(5);
    let mut learner = Learner::<2, 1, 4>::new(config, &mut rng).unwrap();
    for _ in 0..3 {
        learner.step(&[true, true], &mut rng, &mut ());
    }
    let before = fingerprint(&learner);
    assert_eq!(learner.end_trial(1000.0), Err(Error::NonFiniteUpdate));
    assert_eq!(fingerprint(&learner), before);
}

#[test]
fn the_random_control_refuses_the_same_rewards() {
    let mut rng = DefaultRng::seed_from_u64(1);
    let mut control = PaperRandomControl::new(Config::PAPER).unwrap();
    control.begin_trial(&mut rng);
    let (mu, sigma) = (*control.mu(), *control.sigma());
    assert_eq!(control.end_trial(f32::NAN), Err(Error::NonFiniteReward));
    assert_eq!(
        control.end_trial(f32::INFINITY),
        Err(Error::NonFiniteReward)
    );
    assert_eq!((mu, sigma), (*control.mu(), *control.sigma()));
    let report = control.end_trial(0.2).unwrap();
    assert_eq!(report.expected_reward, None);
}

#[test]
fn each_invalid_config_field_is_named() {
    use ConfigField::*;
    let p = Config::PAPER;
    let cases: Vec<(Config, ConfigField)> = vec![
        (Config { eta_mu: -0.1, ..p }, EtaMu),
        (
            Config {
                eta_mu: f32::NAN,
                ..p
            },
            EtaMu,
        ),
        (
            Config {
                eta_mu: f32::INFINITY,
                ..p
            },
            EtaMu,
        ),
        (
            Config {
                eta_sigma: -1.0,
                ..p
            },
            EtaSigma,
        ),
        (
            Config {
                eta_sigma: f32::NAN,
                ..p
            },
            EtaSigma,
        ),
        (
            Config {
                discount_mu: 1.01,
                ..p
            },
            DiscountMu,
        ),
        (
            Config {
                discount_mu: -0.01,
                ..p
            },
            DiscountMu,
        ),
        (
            Config {
                discount_mu: f32::NAN,
                ..p
            },
            DiscountMu,
        ),
        (
            Config {
                discount_sigma: 2.0,
                ..p
            },
            DiscountSigma,
        ),
        (
            Config {
                discount_sigma: f32::NAN,
                ..p
            },
            DiscountSigma,
        ),
        (
            Config {
                sigma_min: 0.0,
                ..p
            },
            SigmaMin,
        ),
        (
            Config {
                sigma_min: f32::NAN,
                ..p
            },
            SigmaMin,
        ),
        (
            Config {
                sigma_max: 0.01,
                ..p
            },
            SigmaMax,
        ),
        (
            Config {
                sigma_max: f32::INFINITY,
                ..p
            },
            SigmaMax,
        ),
        (
            Config {
                sigma_init: 1.5,
                ..p
            },
            SigmaInit,
        ),
        (
            Config {
                sigma_init: 0.01,
                ..p
            },
            SigmaInit,
        ),
        (
            Config {
                sigma_init: f32::NAN,
                ..p
            },
            SigmaInit,
        ),
        (
            Config {
                mu_init_min: f32::NEG_INFINITY,
                ..p
            },
            MuInitMin,
        ),
        (
            Config {
                mu_init_max: -0.5,
                ..p
            },
            MuInitMax,
        ),
        (
            Config {
                mu_init_max: f32::NAN,
                ..p
            },
            MuInitMax,
        ),
    ];
    for (config, field) in cases {
        let expected = Err(Error::InvalidConfig(field));
        assert_eq!(config.validate(), expected.map(|_: ()| ()), "{config:?}");
        let mut rng = DefaultRng::seed_from_u64(0);
        let state = rng.clone();
        assert_eq!(
            PaperLearner::new(config, &mut rng).err(),
            Some(Error::InvalidConfig(field))
        );
        assert_eq!(rng, state, "a refused config draws no random numbers");
        assert_eq!(
            PaperRandomControl::new(config).err(),
            Some(Error::InvalidConfig(field))
        );
    }
    assert_eq!(Config::PAPER.validate(), Ok(()));
}

#[test]
fn invalid_synapses_are_refused() {
    let ok = Synapses::<2, 1>::splat(0.5);
    let nan_mu = common::column_major::<2, 1>(&[0.5, f32::NAN]);
    let low_sigma = common::column_major::<2, 1>(&[0.5, 0.01]);
    let high_sigma = common::column_major::<2, 1>(&[1.5, 0.5]);
    type L = Learner<2, 1, 4>;
    assert!(L::from_parts(Config::PAPER, ok, ok).is_ok());
    assert_eq!(
        L::from_parts(Config::PAPER, nan_mu, ok).err(),
        Some(Error::InvalidSynapses)
    );
    assert_eq!(
        L::from_parts(Config::PAPER, ok, low_sigma).err(),
        Some(Error::InvalidSynapses)
    );
    assert_eq!(
        L::from_parts(Config::PAPER, ok, high_sigma).err(),
        Some(Error::InvalidSynapses)
    );
}

#[test]
fn invalid_trial_limits_are_named() {
    assert_eq!(
        TrialLimits::new(0),
        Err(Error::InvalidConfig(ConfigField::MaxSteps))
    );
    assert_eq!(TrialLimits::new(1000), Ok(TrialLimits::PAPER));
    assert_eq!(TrialLimits::new(1).map(|l| l.max_steps()), Ok(1));
    assert_eq!(
        TrialLimits::new(u32::MAX).map(|l| l.max_steps()),
        Ok(u32::MAX)
    );
}
