//! The whole control loop on the host, over a scripted robot: Eq. 8, the timeout
//! penalty, one update per trial, and HAL faults that leave the learner untouched.

use rand_core::SeedableRng;
use ssrl_nostd::paper::vision::LightColour;
use ssrl_nostd::paper::{PaperLearner, PaperRandomControl, PaperTask};
use ssrl_nostd::{
    Config, Controller, DefaultRng, Error, LoopError, RunError, StepObserver, TrialLimits,
    TrialOutcome, run_trial_observed,
};
use ssrl_tests::{Counting, Fault, Injected, ScriptedRobot};

/// One trial of the paper's task and limits through the real loop.
fn paper_trial<C: Controller<19, 2>, Obs: StepObserver<19, 2>>(
    controller: &mut C,
    robot: &mut ScriptedRobot,
    rng: &mut DefaultRng,
    observer: &mut Obs,
) -> Result<TrialOutcome<LightColour, f32>, RunError<ScriptedRobot>> {
    run_trial_observed(
        &mut PaperTask::default(),
        &TrialLimits::PAPER,
        controller,
        robot,
        rng,
        observer,
    )
}

fn learner(seed: u64) -> (Counting<PaperLearner>, DefaultRng) {
    let mut rng = DefaultRng::seed_from_u64(seed);
    let learner = PaperLearner::new(Config::PAPER, &mut rng).unwrap();
    (Counting::new(learner), rng)
}

#[test]
fn reaching_a_light_at_step_k_earns_eq_8() {
    let (mut ctl, mut rng) = learner(1);
    for (k, raw) in [
        (1u32, 0.9f32),
        (37, 0.5),
        (500, 0.1),
        (999, 0.9),
        (1000, 0.5),
    ] {
        let mut robot = ScriptedRobot::new(Some(k), LightColour::Blue, raw);
        let outcome = paper_trial(&mut ctl, &mut robot, &mut rng, &mut ()).unwrap();
        let expected = (1000 - k) as f32 / 1000.0 * raw;
        assert_eq!(outcome.reward, expected, "k = {k}");
        assert_eq!(outcome.reached, Some((LightColour::Blue, raw)));
        assert_eq!(outcome.steps, k);
        assert_eq!(robot.periods, k);
        assert_eq!(robot.stops, 1, "the wheels are stopped at the end");
    }
    assert_eq!((ctl.begins, ctl.updates, ctl.inner.trials()), (5, 5, 5));
}

#[test]
fn a_trial_that_never_reaches_a_light_gets_the_penalty_after_1000_steps() {
    let (mut ctl, mut rng) = learner(2);
    let mut robot = ScriptedRobot::new(None, LightColour::Red, 0.9);
    let outcome = paper_trial(&mut ctl, &mut robot, &mut rng, &mut ()).unwrap();
    assert_eq!(outcome.reward, -0.25);
    assert_eq!(outcome.reached, None);
    assert_eq!(outcome.steps, 1000);
    assert_eq!((robot.periods, robot.captures), (1000, 1001));
    assert_eq!(robot.commands.len(), 1000, "one command per step");
    assert_eq!((ctl.steps, ctl.updates), (1000, 1));
}

#[test]
fn the_learner_is_updated_once_per_trial_with_the_loop_s_reward() {
    let (mut ctl, mut rng) = learner(3);
    let (mut twin, mut twin_rng) = learner(3);
    let script = [Some(10), None, Some(250), Some(3), None];
    for (trial, reach) in script.into_iter().enumerate() {
        let mut robot = ScriptedRobot::new(reach, LightColour::Green, 0.5);
        let outcome = paper_trial(&mut ctl, &mut robot, &mut rng, &mut ()).unwrap();
        assert_eq!(ctl.updates as usize, trial + 1);
        // The same learner driven by hand through the same inputs ends identical.
        let steps = outcome.steps;
        let mut dark = [false; 19];
        dark[18] = true;
        for _ in 0..steps {
            twin.inner.step(&dark, &mut twin_rng, &mut ());
        }
        twin.inner.end_trial(outcome.reward).unwrap();
        assert_eq!(ctl.inner.mu(), twin.inner.mu(), "trial {trial}");
        assert_eq!(ctl.inner.sigma(), twin.inner.sigma(), "trial {trial}");
        assert_eq!(ctl.inner.expected_reward(), twin.inner.expected_reward());
    }
}

#[test]
fn wheel_commands_are_the_scaled_activations() {
    let (mut ctl, mut rng) = learner(4);
    let mut robot = ScriptedRobot::new(Some(50), LightColour::Red, 0.9);
    paper_trial(&mut ctl, &mut robot, &mut rng, &mut ()).unwrap();
    assert_eq!(robot.commands.len(), 50);
    assert!(
        robot
            .commands
            .iter()
            .all(|c| c.left.abs() <= 15.0 && c.right.abs() <= 15.0)
    );
    // σ = 0.9 on every synapse: the commands vary from step to step.
    assert!(robot.commands.windows(2).any(|w| w[0] != w[1]));
}

#[test]
fn hal_faults_end_the_trial_without_updating_the_learner() {
    for fault in [
        Fault::Sensor(0),
        Fault::Sensor(20),
        Fault::Actuator(0),
        Fault::Actuator(7),
        Fault::Clock(0),
        Fault::Clock(42),
        Fault::BeginTrial,
    ] {
        let (mut ctl, mut rng) = learner(5);
        let (mu, sigma) = (*ctl.inner.mu(), *ctl.inner.sigma());
        let mut robot = ScriptedRobot::new(Some(100), LightColour::Red, 0.9);
        robot.fault = Some(fault);
        let err = paper_trial(&mut ctl, &mut robot, &mut rng, &mut ()).unwrap_err();
        match fault {
            Fault::Sensor(_) => assert_eq!(err, LoopError::Sensor(Injected)),
            Fault::Actuator(_) => assert_eq!(err, LoopError::Actuator(Injected)),
            Fault::Clock(_) => assert_eq!(err, LoopError::Clock(Injected)),
            Fault::BeginTrial => assert_eq!(err, LoopError::Arena(Injected)),
        }
        assert_eq!(ctl.updates, 0);
        assert_eq!(
            (mu, sigma, ctl.inner.trials()),
            (*ctl.inner.mu(), *ctl.inner.sigma(), 0)
        );
        // A fault once the trial has begun still stops the wheels.
        let begun = fault != Fault::BeginTrial;
        assert_eq!(robot.stops, u32::from(begun), "{fault:?}");

        // The next trial's update uses only its own steps: what the abandoned trial
        // accumulated does not leak into it.
        let mut robot = ScriptedRobot::new(Some(3), LightColour::Red, 0.9);
        let mut weights = WeightLog::default();
        let outcome = paper_trial(&mut ctl, &mut robot, &mut rng, &mut weights).unwrap();
        let surprise = outcome.reward - 0.0;
        for k in 0..38 {
            let active = k % 19 == 18; // only the bias sees anything in the dark
            let e = |t: usize| {
                if active {
                    weights.0[t].as_slice()[k] - mu.as_slice()[k]
                } else {
                    0.0
                }
            };
            let trace = 0.5 * (0.5 * e(0) + e(1)) + e(2);
            assert_eq!(
                ctl.inner.mu().as_slice()[k],
                mu.as_slice()[k] + trace * (0.5 * surprise),
                "{fault:?}"
            );
        }
    }
}

/// Records each step's drawn weights (NaN where an inactive input's weight was not
/// drawn).
#[derive(Default)]
struct WeightLog(Vec<ssrl_nostd::Synapses<19, 2>>);

impl ssrl_nostd::StepObserver<19, 2> for WeightLog {
    fn observe(&mut self, record: &ssrl_nostd::StepRecord<'_, 19, 2>) {
        self.0.push(ssrl_nostd::Synapses::from_fn(|i, j| {
            record.weight(i, j).unwrap_or(f32::NAN)
        }));
    }
}

#[test]
fn a_non_finite_light_value_is_refused_and_the_learner_keeps_its_state() {
    let (mut ctl, mut rng) = learner(6);
    let (mu, sigma) = (*ctl.inner.mu(), *ctl.inner.sigma());
    let mut robot = ScriptedRobot::new(Some(5), LightColour::Green, f32::NAN);
    let err = paper_trial(&mut ctl, &mut robot, &mut rng, &mut ()).unwrap_err();
    assert_eq!(err, LoopError::Controller(Error::NonFiniteReward));
    assert_eq!(
        (mu, sigma, ctl.inner.trials()),
        (*ctl.inner.mu(), *ctl.inner.sigma(), 0)
    );
    assert_eq!(ctl.inner.expected_reward(), 0.0);
}

#[test]
fn the_random_control_runs_through_the_same_loop() {
    let mut rng = DefaultRng::seed_from_u64(8);
    let mut ctl = Counting::new(PaperRandomControl::new(Config::PAPER).unwrap());
    let mut mus = Vec::new();
    for reach in [Some(12), None, Some(400)] {
        let mut robot = ScriptedRobot::new(reach, LightColour::Red, 0.1);
        let outcome = paper_trial(&mut ctl, &mut robot, &mut rng, &mut ()).unwrap();
        assert_eq!(outcome.expected_reward, None);
        mus.push(*ctl.inner.mu());
    }
    assert_eq!(ctl.updates, 3);
    // μ is redrawn at the start of every trial.
    assert!(mus[0] != mus[1] && mus[1] != mus[2]);
}

#[test]
fn the_same_seed_replays_the_same_lifetime() {
    let run = || {
        let (mut ctl, mut rng) = learner(9);
        (0..20u32)
            .map(|t| {
                let reach = (t % 3 != 0).then_some(5 + 17 * t);
                let mut robot = ScriptedRobot::new(reach, LightColour::Blue, 0.9);
                paper_trial(&mut ctl, &mut robot, &mut rng, &mut ()).unwrap();
                ctl.inner
                    .mu()
                    .iter()
                    .chain(ctl.inner.sigma().iter())
                    .map(|v| v.to_bits())
                    .collect::<Vec<_>>()
            })
            .collect::<Vec<_>>()
    };
    assert_eq!(run(), run());
}
