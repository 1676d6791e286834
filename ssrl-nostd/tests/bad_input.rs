//! Every bad input is refused with its error, and the state is bit-identical afterwards.

mod common;

use std::convert::Infallible;

use common::fingerprint;
use rand_core::SeedableRng;
use ssrl_nostd::paper::{PaperLearner, PaperRandomControl};
use ssrl_nostd::{
    Config, ConfigField, Controller, DefaultRng, Error, Learner, LoopError, MAX_ABS_REWARD,
    RealInputs, Synapses, Task, TrialEnd, TrialLimits, hal, run_trial,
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

#[test]
fn real_inputs_out_of_range_are_refused_naming_the_input() {
    let just_outside = [
        f32::NAN,
        -f32::NAN,
        f32::INFINITY,
        f32::NEG_INFINITY,
        1.0 + f32::EPSILON,
        -1.0 - f32::EPSILON,
        f32::MAX,
    ];
    for bad in just_outside {
        for index in 0..4 {
            let mut x = [0.5f32, -0.25, 0.0, 1.0];
            x[index] = bad;
            assert_eq!(
                RealInputs::new(x),
                Err(Error::InputOutOfRange { index }),
                "{bad} at {index}"
            );
        }
    }
    // The first offender is named when there are several.
    assert_eq!(
        RealInputs::new([0.0, f32::NAN, 2.0]),
        Err(Error::InputOutOfRange { index: 1 })
    );
    // The bounds themselves, zeros of both signs and subnormals are inputs.
    let edge = [1.0, -1.0, 0.0, -0.0, f32::MIN_POSITIVE / 2.0];
    assert_eq!(RealInputs::new(edge).map(|x| *x.get()), Ok(edge));
    assert!(
        Error::InputOutOfRange { index: 3 }
            .to_string()
            .contains("input 3")
    );
}

/// A robot whose proximity sensor reads `readings[t]` at step t; it counts its stops.
struct Proximity {
    readings: Vec<f32>,
    t: usize,
    stops: u32,
}

impl hal::Sensor for Proximity {
    type Observation = f32;
    type Error = Infallible;
    fn sense(&mut self) -> Result<f32, Infallible> {
        Ok(self.readings[self.t.min(self.readings.len() - 1)])
    }
}
impl hal::Actuator for Proximity {
    type Command = [f32; 2];
    type Error = Infallible;
    fn actuate(&mut self, _: [f32; 2]) -> Result<(), Infallible> {
        Ok(())
    }
    fn stop(&mut self) -> Result<(), Infallible> {
        self.stops += 1;
        Ok(())
    }
}
impl hal::ControlClock for Proximity {
    type Error = Infallible;
    fn wait_for_tick(&mut self) -> Result<(), Infallible> {
        self.t += 1;
        Ok(())
    }
}
impl hal::Arena for Proximity {
    type Event = ();
    type Value = ();
    type Error = Infallible;
    fn begin_trial(&mut self) -> Result<(), Infallible> {
        self.t = 0;
        Ok(())
    }
    fn raw_value(&mut self, _: ()) -> Result<(), Infallible> {
        Ok(())
    }
}

/// One reading in [0, 1] and a bias; never ends early; rewarded by how clear it stayed.
struct Clearance {
    sum: f32,
}

impl Task<2, 2> for Clearance {
    type Observation = f32;
    type Inputs = RealInputs<2>;
    type Event = ();
    type Value = ();
    type Command = [f32; 2];
    fn begin_trial(&mut self) {
        self.sum = 0.0;
    }
    fn encode(&mut self, reading: &f32) -> Result<RealInputs<2>, Error> {
        self.sum += 1.0 - reading;
        RealInputs::new([*reading, 1.0])
    }
    fn terminal(&mut self, _: &f32, _: &RealInputs<2>) -> Option<()> {
        None
    }
    fn command(&mut self, activations: &[f32; 2]) -> [f32; 2] {
        *activations
    }
    fn reward(&mut self, end: &TrialEnd<(), ()>) -> f32 {
        self.sum / (end.steps + 1) as f32
    }
}

#[test]
fn a_sensor_reading_out_of_range_stops_the_trial_and_changes_no_learner_bit() {
    let limits = TrialLimits::new(20).unwrap();
    for bad in [f32::NAN, f32::INFINITY, 1.5, -3.0] {
        for at in [0usize, 1, 7, 19] {
            let mut rng = DefaultRng::seed_from_u64(11);
            let mut learner = Learner::<2, 2, 8>::new(Config::PAPER, &mut rng).unwrap();
            let mut robot = Proximity {
                readings: vec![0.25; 20],
                t: 0,
                stops: 0,
            };
            let mut task = Clearance { sum: 0.0 };
            // A good trial first, so the window and μ hold something.
            run_trial(&mut task, &limits, &mut learner, &mut robot, &mut rng).unwrap();
            let before = fingerprint(&learner);
            robot.readings[at] = bad;
            let refused = run_trial(&mut task, &limits, &mut learner, &mut robot, &mut rng);
            assert!(
                matches!(
                    refused,
                    Err(LoopError::Task(Error::InputOutOfRange { index: 0 }))
                ),
                "{bad} at step {at}: {refused:?}"
            );
            assert_eq!(
                robot.stops, 2,
                "the actuators are stopped on the refusal too"
            );
            // The learner's μ, σ, window and trial count are those of before; the
            // traces of the abandoned steps are discarded by the next trial's start.
            learner.begin_trial(&mut rng);
            assert_eq!(fingerprint(&learner), before, "{bad} at step {at}");
        }
    }
}

#[test]
fn a_loop_error_says_which_part_failed() {
    type E = LoopError<u8, u8, u8, u8>;
    let cases: [(E, &str); 6] = [
        (LoopError::Sensor(1), "the sensor failed: 1"),
        (LoopError::Actuator(2), "the actuators failed: 2"),
        (LoopError::Clock(3), "the control clock failed: 3"),
        (LoopError::Arena(4), "the arena failed: 4"),
        (
            LoopError::Task(Error::InputOutOfRange { index: 5 }),
            "the task refused an observation: input 5 is not a finite number within [-1, 1]",
        ),
        (
            LoopError::Controller(Error::NonFiniteReward),
            "the controller refused the reward: reward is not a finite number",
        ),
    ];
    for (error, text) in cases {
        assert_eq!(error.to_string(), text);
        let _: &dyn std::error::Error = &error;
    }
}

/// `&mut` of a task, a controller and each part of a robot is one too: a loop over
/// borrowed parts runs the same trial, bit for bit, as over owned ones.
#[test]
fn borrowed_parts_run_the_same_trial() {
    let limits = TrialLimits::new(20).unwrap();
    let robot = || Proximity {
        readings: (0..20).map(|t| t as f32 / 20.0).collect(),
        t: 0,
        stops: 0,
    };
    let mut rng = DefaultRng::seed_from_u64(3);
    let mut owned = Learner::<2, 2, 8>::new(Config::PAPER, &mut rng).unwrap();
    let mut borrowed = owned.clone();
    let mut rng_b = rng.clone();
    let (mut task, mut task_b) = (Clearance { sum: 0.0 }, Clearance { sum: 0.0 });
    let (mut bot, mut bot_b) = (robot(), robot());
    let a = run_trial(&mut task, &limits, &mut owned, &mut bot, &mut rng).unwrap();
    // The task is a `&mut Clearance`, the controller a `&mut Learner`, the robot a
    // `&mut Proximity`: each through its blanket impl.
    let (mut t, mut c) = (&mut task_b, &mut borrowed);
    let b = run_trial(&mut t, &limits, &mut c, &mut &mut bot_b, &mut rng_b).unwrap();
    assert_eq!(a.reward.to_bits(), b.reward.to_bits());
    assert_eq!(a.steps, b.steps);
    assert_eq!(fingerprint(&owned), fingerprint(&borrowed));
}
