//! The obstacle-avoidance task: Floreano & Mondada's fitness, the trial's reward, and
//! every bad reading refused before it reaches a learner.

mod common;

use std::convert::Infallible;

use common::fingerprint;
use ssrl_nostd::drive::WheelSpeeds;
use ssrl_nostd::obstacle::{
    Collision, OBSTACLE_INPUTS, ObstacleLearner, ObstacleTask, PROXIMITY_SENSORS, Proximity,
    fitness,
};
use ssrl_nostd::{
    Config, DefaultRng, Error, LoopError, Task, TrialLimits, TrialRng, hal, run_trial,
};

/// Φ computed here from its definition, in f64: V · (1 − √Δv) · (1 − i).
fn reference(left: f64, right: f64, nearest: f64) -> f64 {
    let speed = (left.abs() + right.abs()) / 2.0;
    let difference = (left - right).abs() / 2.0;
    speed * (1.0 - difference.sqrt()) * (1.0 - nearest)
}

#[test]
fn the_fitness_is_floreano_and_mondadas() {
    let cases = [
        (1.0, 1.0, 0.0),
        (1.0, 1.0, 1.0),
        (-1.0, -1.0, 0.0),
        (1.0, -1.0, 0.0),
        (0.8, 0.2, 0.3),
        (-0.4, 0.9, 0.75),
        (0.0, 0.0, 0.0),
        (0.3, 0.3, 0.5),
    ];
    for (left, right, nearest) in cases {
        let got = fitness(left, right, nearest);
        let want = reference(left as f64, right as f64, nearest as f64);
        assert!(
            (f64::from(got) - want).abs() < 1e-6,
            "Φ({left}, {right}, {nearest}) = {got}, want {want}"
        );
        assert!((0.0..=1.0).contains(&got));
    }
    // Just outside the activations' range: clamped; not finite: no speed.
    assert_eq!(fitness(1.5, 1.5, 0.0), 1.0);
    assert_eq!(fitness(f32::NAN, f32::INFINITY, 0.0), 0.0);
}

/// A robot whose proximity sensors read `script[t]` at step t; the wheel speeds it was
/// given and its stops are counted.
struct Scripted {
    script: Vec<Proximity>,
    t: usize,
    commands: Vec<WheelSpeeds>,
    stops: u32,
}

impl Scripted {
    fn new(script: Vec<Proximity>) -> Self {
        Scripted {
            script,
            t: 0,
            commands: Vec::new(),
            stops: 0,
        }
    }
}

impl hal::Sensor for Scripted {
    type Observation = Proximity;
    type Error = Infallible;
    fn sense(&mut self) -> Result<Proximity, Infallible> {
        Ok(self.script[self.t.min(self.script.len() - 1)])
    }
}
impl hal::Actuator for Scripted {
    type Command = WheelSpeeds;
    type Error = Infallible;
    fn actuate(&mut self, command: WheelSpeeds) -> Result<(), Infallible> {
        self.commands.push(command);
        Ok(())
    }
    fn stop(&mut self) -> Result<(), Infallible> {
        self.stops += 1;
        Ok(())
    }
}
impl hal::ControlClock for Scripted {
    type Error = Infallible;
    fn wait_for_tick(&mut self) -> Result<(), Infallible> {
        self.t += 1;
        Ok(())
    }
}
impl hal::Arena for Scripted {
    type Event = Collision;
    type Value = ();
    type Error = Infallible;
    fn begin_trial(&mut self) -> Result<(), Infallible> {
        self.t = 0;
        Ok(())
    }
    fn raw_value(&mut self, _: Collision) -> Result<(), Infallible> {
        Ok(())
    }
}

fn reading(nearest: f32, contact: bool) -> Proximity {
    let mut readings = [0.0; PROXIMITY_SENSORS];
    readings[1] = nearest;
    readings[6] = nearest / 2.0;
    Proximity { readings, contact }
}

fn learner(seed: u64) -> ObstacleLearner<50> {
    ObstacleLearner::new(Config::PAPER, &mut DefaultRng::lifetime_start(seed)).unwrap()
}

#[test]
fn a_trials_reward_is_the_mean_fitness_over_t_m_and_a_collision_ends_it() {
    // Readings rise towards an obstacle, touched at step 6 of a 10-step budget.
    let nearest = [0.0, 0.1, 0.2, 0.4, 0.6, 0.9];
    let mut script: Vec<_> = nearest.iter().map(|&i| reading(i, false)).collect();
    script.push(reading(1.0, true));
    let mut robot = Scripted::new(script);
    let mut task = ObstacleTask::EPUCK;
    let mut controller = learner(3);
    let limits = TrialLimits::new(10).unwrap();
    let mut rng = DefaultRng::for_trial(3, 0);
    let outcome = run_trial(&mut task, &limits, &mut controller, &mut robot, &mut rng).unwrap();
    assert_eq!(outcome.reached, Some((Collision, ())));
    assert_eq!(outcome.steps, 6);
    // ΣΦ over the six commanded steps, recomputed here from the speeds and readings.
    assert_eq!(robot.commands.len(), 6);
    let sum: f64 = robot
        .commands
        .iter()
        .zip(nearest)
        .map(|(c, i)| {
            reference(
                f64::from(c.left) / 12.8,
                f64::from(c.right) / 12.8,
                f64::from(i),
            )
        })
        .sum();
    let reward = outcome.reward;
    assert!(
        (f64::from(reward) - sum / 10.0).abs() < 1e-6,
        "reward {reward}, ΣΦ/t_m {}",
        sum / 10.0
    );
    assert!(
        (0.0..=0.6).contains(&reward),
        "at most 6 of 10 steps' worth"
    );
    assert!(robot.stops >= 1, "the actuators are stopped at the end");

    // The next trial starts from a zero sum: the same script gives the same reward.
    let mut again = Scripted::new(robot.script.clone());
    let mut twin = learner(3);
    let mut rng = DefaultRng::for_trial(3, 0);
    let repeat = run_trial(&mut task, &limits, &mut twin, &mut again, &mut rng).unwrap();
    assert_eq!(repeat.reward.to_bits(), reward.to_bits());
}

#[test]
fn a_timeout_is_rewarded_the_same_way() {
    let mut robot = Scripted::new(vec![reading(0.0, false)]);
    let mut task = ObstacleTask::new(10.0).unwrap();
    let mut controller = learner(8);
    let limits = TrialLimits::new(20).unwrap();
    let outcome = run_trial(
        &mut task,
        &limits,
        &mut controller,
        &mut robot,
        &mut DefaultRng::for_trial(8, 0),
    )
    .unwrap();
    assert_eq!(outcome.reached, None);
    assert_eq!(outcome.steps, 20);
    let sum: f64 = robot
        .commands
        .iter()
        .map(|c| reference(f64::from(c.left) / 10.0, f64::from(c.right) / 10.0, 0.0))
        .sum();
    assert!((f64::from(outcome.reward) - sum / 20.0).abs() < 1e-6);
}

#[test]
fn every_bad_reading_is_refused_by_index_and_changes_nothing() {
    let bad = [
        f32::NAN,
        -f32::NAN,
        f32::INFINITY,
        f32::NEG_INFINITY,
        -1.0e-7,
        -0.0 - f32::MIN_POSITIVE,
        1.0 + f32::EPSILON,
        2.0,
    ];
    for (k, value) in bad.into_iter().enumerate() {
        let index = k % PROXIMITY_SENSORS;
        let mut observation = reading(0.3, false);
        observation.readings[index] = value;
        let mut task = ObstacleTask::EPUCK;
        task.begin_trial();
        task.encode(&reading(0.5, false)).unwrap();
        let before = task;
        assert_eq!(
            task.encode(&observation),
            Err(Error::InputOutOfRange { index }),
            "{value} at {index}"
        );
        assert_eq!(task, before, "{value} changed the task");
    }
    // The bounds themselves are readings.
    let mut edge = reading(1.0, false);
    edge.readings[0] = 0.0;
    edge.readings[7] = -0.0;
    let inputs = ObstacleTask::default().encode(&edge).unwrap();
    assert_eq!(inputs.get()[1], 1.0);
    assert_eq!(inputs.get()[OBSTACLE_INPUTS - 1], 1.0);
}

#[test]
fn a_bad_reading_mid_trial_stops_the_robot_and_leaves_the_learner_as_it_was() {
    for at in [0, 1, 4] {
        let mut script: Vec<_> = (0..6).map(|_| reading(0.2, false)).collect();
        script[at].readings[3] = f32::NAN;
        let mut robot = Scripted::new(script);
        let mut controller = learner(11);
        let before = fingerprint(&controller);
        let mut task = ObstacleTask::EPUCK;
        let result = run_trial(
            &mut task,
            &TrialLimits::new(10).unwrap(),
            &mut controller,
            &mut robot,
            &mut DefaultRng::for_trial(11, 0),
        );
        assert!(
            matches!(
                result,
                Err(LoopError::Task(Error::InputOutOfRange { index: 3 }))
            ),
            "{result:?}"
        );
        assert!(
            robot.stops >= 1,
            "stopped after a refused reading at step {at}"
        );
        // Its traces are reset by the next begin_trial; μ, σ, window and trials are
        // the learner's own, untouched by a trial that never ended.
        let after = fingerprint(&controller);
        let learned = |f: &[u32]| [&f[..2 * 18], &f[4 * 18..]].concat();
        assert_eq!(learned(&after), learned(&before), "at step {at}");
    }
    // A task with a wheel scale that is no speed is refused.
    for scale in [0.0, -1.0, f32::NAN, f32::INFINITY] {
        assert!(ObstacleTask::new(scale).is_err(), "{scale}");
    }
}
