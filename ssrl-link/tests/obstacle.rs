//! The obstacle task over the link: the brain (`Brain<Obstacle>`, in a thread behind
//! a socket pair) runs whole lifetimes of the learner and of the random control that
//! a host drives through a closed-loop toy world, and every trial's reward, expected
//! reward and the final μ/σ digest are bit for bit those of `run_trial` on the same
//! world without the link, and so are those of a robot with its own body serving an
//! operator (`serve_operated`); a reading the task cannot take is refused before the
//! learner sees it, and the trial is abandoned without learning.

use std::convert::Infallible;
use std::os::unix::net::UnixStream;
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

use ssrl_link::brain::{Brain, digest};
use ssrl_link::host::{Host, HostConfig, HostError};
use ssrl_link::obstacle::{Collided, OBSTACLE_WINDOW, Obstacle, Readings, StepAction, TrialResult};
use ssrl_link::stdio::FromStd;
use ssrl_link::*;
use ssrl_nostd::drive::WheelSpeeds as Speeds;
use ssrl_nostd::hal::{Actuator, Arena, ControlClock, Sensor};
use ssrl_nostd::obstacle::{
    Collision, ObstacleLearner, ObstacleRandomControl, ObstacleTask, Proximity,
};
use ssrl_nostd::{
    Config, DefaultRng, LearnerOptions, TrialLimits, TrialOutcome, TrialRng, run_trial,
};

/// A corridor 40 cm long, walls at both ends, the robot starting in its middle each
/// trial: the front sensors (IR0, IR7) see the front wall, the rear ones (IR3, IR4)
/// the back wall, more as it nears; touching a wall is contact. Closed loop: what the
/// robot senses depends on how it drove.
#[derive(Clone, Debug)]
struct Corridor {
    /// Position, cm from the back wall.
    x: f32,
}

const LENGTH_CM: f32 = 40.0;
const PERIOD_S: f32 = 1.0 / 30.0;

impl Corridor {
    fn new() -> Self {
        Corridor { x: LENGTH_CM / 2.0 }
    }
}

/// How near a wall `distance` cm away looks: 1 touching, falling off over 5 cm.
fn nearness(distance: f32) -> f32 {
    (1.0 - distance / 5.0).clamp(0.0, 1.0)
}

impl Sensor for Corridor {
    type Observation = Proximity;
    type Error = Infallible;
    fn sense(&mut self) -> Result<Proximity, Infallible> {
        let (front, back) = (nearness(LENGTH_CM - self.x), nearness(self.x));
        let mut readings = [0.0; 8];
        readings[0] = front;
        readings[7] = front * 0.75;
        readings[3] = back;
        readings[4] = back * 0.5;
        Ok(Proximity {
            readings,
            contact: self.x <= 0.0 || self.x >= LENGTH_CM,
        })
    }
}

impl Actuator for Corridor {
    type Command = Speeds;
    type Error = Infallible;
    fn actuate(&mut self, speeds: Speeds) -> Result<(), Infallible> {
        self.x = (self.x + (speeds.left + speeds.right) / 2.0 * PERIOD_S).clamp(0.0, LENGTH_CM);
        Ok(())
    }
    fn stop(&mut self) -> Result<(), Infallible> {
        Ok(())
    }
}

impl ControlClock for Corridor {
    type Error = Infallible;
    fn wait_for_tick(&mut self) -> Result<(), Infallible> {
        Ok(())
    }
}

impl Arena for Corridor {
    type Event = Collision;
    type Value = ();
    type Error = Infallible;
    fn begin_trial(&mut self) -> Result<(), Infallible> {
        *self = Corridor::new();
        Ok(())
    }
    fn raw_value(&mut self, _: Collision) -> Result<(), Infallible> {
        Ok(())
    }
}

type TestHost = Host<Obstacle, UnixStream>;

/// An obstacle-task brain in a thread, and a host talking to it.
fn start() -> (TestHost, JoinHandle<Result<(), String>>) {
    let (host_end, robot_end) = UnixStream::pair().expect("a socket pair");
    let robot = std::thread::spawn(move || {
        let mut link = Link::<Obstacle, _>::new(FromStd(robot_end));
        Brain::<Obstacle>::new()
            .serve(&mut link, &mut ())
            .map_err(|e| format!("{e:?}"))
    });
    host_end
        .set_read_timeout(Some(Duration::from_millis(1)))
        .expect("a read timeout");
    let config = HostConfig {
        reply_timeout: Duration::from_secs(5),
        tries: 2,
    };
    (Host::new(host_end, config), robot)
}

/// What a trial came to: its reward's bits, steps, the expected reward's bits.
type Record = (u32, u32, Option<u32>);

fn record(outcome: &TrialOutcome<Collision, ()>) -> Record {
    (
        outcome.reward.to_bits(),
        outcome.steps,
        outcome.expected_reward.map(f32::to_bits),
    )
}

/// The lifetime without the link: `run_trial` on the corridor, trial t on the
/// lifetime's stream for it, the controller built as the brain builds it.
fn host_only(kind: ControllerKind, seed: u64, window: usize, trials: u32) -> (Vec<Record>, u64) {
    let mut world = Corridor::new();
    let (mut task, limits) = (ObstacleTask::EPUCK, TrialLimits::PAPER);
    let mut start = DefaultRng::lifetime_start(seed);
    let rng = |t| DefaultRng::for_trial(seed, t);
    match kind {
        ControllerKind::Learner => {
            let options = LearnerOptions {
                window: Some(window),
                ..Config::PAPER.into()
            };
            let mut c = ObstacleLearner::<OBSTACLE_WINDOW>::new(options, &mut start).unwrap();
            let records = (0..trials)
                .map(|t| {
                    record(&run_trial(&mut task, &limits, &mut c, &mut world, &mut rng(t)).unwrap())
                })
                .collect();
            (records, digest(c.mu(), c.sigma()))
        }
        ControllerKind::RandomControl => {
            let mut c = ObstacleRandomControl::new(Config::PAPER).unwrap();
            let records = (0..trials)
                .map(|t| {
                    record(&run_trial(&mut task, &limits, &mut c, &mut world, &mut rng(t)).unwrap())
                })
                .collect();
            (records, digest(c.mu(), c.sigma()))
        }
    }
}

/// Drives trial `trial` through the brain in `world`, calling the world's seams in
/// `run_trial`'s order; returns the acknowledgement's record.
fn drive(host: &mut TestHost, world: &mut Corridor, trial: u32) -> Result<Record, HostError> {
    let max_steps = TrialLimits::PAPER.max_steps();
    Arena::begin_trial(world).unwrap();
    host.begin_trial(trial)?;
    let mut step = 0;
    let result = loop {
        let sensed = world.sense().unwrap();
        match host.step(step, Obstacle::observation(&sensed))? {
            StepAction::Drive(speeds) => {
                assert!(
                    !sensed.contact && step < max_steps,
                    "drove on at step {step}"
                );
                world.actuate(Obstacle::actuated(&speeds)).unwrap();
                world.wait_for_tick().unwrap();
                step += 1;
            }
            StepAction::Ended(Collided) => {
                assert!(sensed.contact, "a collision the world did not have");
                world.raw_value(Collision).unwrap();
                break TrialResult::Ended {
                    event: Collided,
                    value: (),
                };
            }
            StepAction::OutOfSteps => {
                assert_eq!(step, max_steps);
                break TrialResult::TimedOut;
            }
        }
    };
    world.stop().unwrap();
    let ack = host.end_trial(trial, step, result)?;
    assert_eq!(ack.update, Update::Applied);
    Ok((
        ack.reward.to_bits(),
        step,
        ack.expected_reward.map(f32::to_bits),
    ))
}

#[test]
fn an_obstacle_lifetime_over_the_link_is_the_lifetime_without_it() {
    let trials = 12;
    for (kind, seed, window) in [
        (ControllerKind::Learner, 0x0b57, 4),
        (ControllerKind::RandomControl, 0x0b58, 4),
    ] {
        let (expected, expected_digest) = host_only(kind, seed, window, trials);
        let (mut host, robot) = start();
        let ack = host.hello().unwrap();
        assert_eq!(ack.task, Obstacle::ID);
        host.begin_lifetime(kind, seed, window as u32, &TrialLimits::PAPER)
            .unwrap();
        let mut world = Corridor::new();
        let got: Vec<Record> = (0..trials)
            .map(|t| drive(&mut host, &mut world, t).unwrap())
            .collect();
        assert_eq!(got, expected, "{kind:?}");
        // Both ends ran collisions and (for the learner) updates that moved μ.
        assert!(got.iter().any(|r| r.1 < TrialLimits::PAPER.max_steps()));
        let status = host.status().unwrap();
        assert_eq!((status.trials, status.digest), (trials, expected_digest));
        assert!(status.healthy);
        assert_eq!(
            status.steps,
            got.iter().map(|r| u64::from(r.1)).sum::<u64>()
        );
        host.stop().unwrap();
        assert_eq!(robot.join().unwrap(), Ok(()));
    }
}

#[test]
fn an_unusable_reading_never_reaches_the_learner() {
    let (mut host, robot) = start();
    host.hello().unwrap();
    let lifetime = host
        .begin_lifetime(ControllerKind::Learner, 5, 8, &TrialLimits::PAPER)
        .unwrap();
    let free = Readings::default();
    for (index, bad) in [
        (0, f32::NAN),
        (3, -0.001),
        (7, 1.000_001),
        (5, f32::INFINITY),
    ] {
        let status = host.status().unwrap();
        let trial = status.trials + status.refused;
        host.begin_trial(trial).unwrap();
        assert!(matches!(host.step(0, free).unwrap(), StepAction::Drive(_)));
        let mut readings = free.readings;
        readings[index] = bad;
        let refused = host.step(
            1,
            Readings {
                readings,
                contact: false,
            },
        );
        assert!(
            matches!(
                refused,
                Err(HostError::Refused(Refusal::ObservationOutOfRange))
            ),
            "{refused:?}"
        );
        let after = host.status().unwrap();
        assert_eq!(after.in_trial, None, "the trial is over");
        assert_eq!(after.abandoned, status.abandoned + 1);
        assert_eq!(after.trials, 0, "nothing learned");
        assert_eq!(after.digest, lifetime.digest, "μ and σ as built");
    }
    // The edges of the range are readings: 0 and 1 (and −0) are taken.
    host.begin_trial(0).unwrap();
    let edges = Readings {
        readings: [0.0, 1.0, -0.0, 0.5, 0.0, 0.0, 0.0, 1.0],
        contact: false,
    };
    assert!(matches!(host.step(0, edges).unwrap(), StepAction::Drive(_)));
    host.abandon_trial(0).unwrap();
    host.stop().unwrap();
    assert_eq!(robot.join().unwrap(), Ok(()));
}

/// The corridor as a robot's own body (`Brain::serve_operated`): shared with the test,
/// which puts the robot back at its start, as an operator would, before each trial.
#[derive(Clone)]
struct Body(Arc<Mutex<Corridor>>);

impl Sensor for Body {
    type Observation = Proximity;
    type Error = Infallible;
    fn sense(&mut self) -> Result<Proximity, Infallible> {
        self.0.lock().unwrap().sense()
    }
}

impl Actuator for Body {
    type Command = Speeds;
    type Error = Infallible;
    fn actuate(&mut self, speeds: Speeds) -> Result<(), Infallible> {
        self.0.lock().unwrap().actuate(speeds)
    }
    fn stop(&mut self) -> Result<(), Infallible> {
        Ok(())
    }
}

impl ControlClock for Body {
    type Error = Infallible;
    fn wait_for_tick(&mut self) -> Result<(), Infallible> {
        Ok(())
    }
}

#[test]
fn an_operated_obstacle_lifetime_is_the_lifetime_without_the_link() {
    // The operator's state machine is the same for both tasks: the robot runs each
    // trial on its own body, reports the collision to the operator's poll, and takes
    // the operator's `EndTrial` (worth `()`) before it learns.
    let (kind, seed, window, trials) = (ControllerKind::Learner, 0x0b59, 5, 10);
    let (expected, expected_digest) = host_only(kind, seed, window, trials);
    let world = Arc::new(Mutex::new(Corridor::new()));
    let (host_end, robot_end) = UnixStream::pair().expect("a socket pair");
    let mut body = Body(Arc::clone(&world));
    let robot = std::thread::spawn(move || {
        let mut link = Link::<Obstacle, _>::new(FromStd(robot_end));
        Brain::<Obstacle>::new()
            .serve_operated(&mut link, &mut body)
            .map_err(|e| format!("{e:?}"))
    });
    host_end
        .set_read_timeout(Some(Duration::from_millis(1)))
        .expect("a read timeout");
    let config = HostConfig {
        reply_timeout: Duration::from_secs(5),
        tries: 2,
    };
    let mut host = TestHost::new(host_end, config);
    host.hello().unwrap();
    host.begin_lifetime(kind, seed, window as u32, &TrialLimits::PAPER)
        .unwrap();
    let mut got = Vec::new();
    for trial in 0..trials {
        *world.lock().unwrap() = Corridor::new();
        host.begin_trial(trial).unwrap();
        let ack = match host.outcome(trial, Duration::from_secs(10)).unwrap() {
            ssrl_link::obstacle::TrialReport::Ended {
                event: Collided,
                steps,
            } => {
                assert!(world.lock().unwrap().sense().unwrap().contact);
                let result = TrialResult::Ended {
                    event: Collided,
                    value: (),
                };
                (host.end_trial(trial, steps, result).unwrap(), steps)
            }
            ssrl_link::obstacle::TrialReport::TimedOut { steps, ack } => (ack, steps),
        };
        assert_eq!(ack.0.update, Update::Applied);
        got.push((
            ack.0.reward.to_bits(),
            ack.1,
            ack.0.expected_reward.map(f32::to_bits),
        ));
    }
    assert_eq!(got, expected);
    let status = host.status().unwrap();
    assert_eq!((status.trials, status.digest), (trials, expected_digest));
    host.stop().unwrap();
    assert_eq!(robot.join().unwrap(), Ok(()));
}

/// The host's referee of the obstacle task sums the fitness of the speeds it saw
/// driven, the robot of its activations: over 2000 trials of 200 steps, with wheel
/// pairs equal, an ulp apart and far apart, the two rewards stay within a third of
/// `OBSTACLE_REWARD_TOLERANCE`, while a robot that scores another t_m, one step more
/// or one step less is caught.
#[test]
fn the_obstacle_referee_agrees_with_the_robot_and_catches_a_wrong_reward() {
    use rand_core::{Rng, SeedableRng};
    use ssrl_link::remote::{OBSTACLE_REWARD_TOLERANCE, ObstacleReferee, Referee};
    use ssrl_nostd::{Task, TrialEnd};
    let mut rng = DefaultRng::seed_from_u64(0x0B57);
    let mut unit = move || (rng.next_u32() >> 8) as f32 / (1u32 << 24) as f32;
    let (mut worst, mut caught) = (0.0f32, 0u32);
    const STEPS: u32 = 200;
    for trial in 0..2000u32 {
        let mut robot = ObstacleTask::EPUCK;
        let mut referee = ObstacleReferee::new(ObstacleTask::EPUCK);
        Task::begin_trial(&mut robot);
        Referee::begin_trial(&mut referee);
        let mut last_step = 0.0;
        for _ in 0..STEPS {
            let mut readings = [0.0; 8];
            for r in &mut readings {
                *r = if unit() < 0.5 { 0.0 } else { unit() };
            }
            let sensed = Proximity {
                readings,
                contact: false,
            };
            robot.encode(&sensed).unwrap();
            assert_eq!(referee.expected_end(&sensed), Ok(None));
            let left = 2.0 * unit() - 1.0;
            let right = match trial % 3 {
                0 => left,
                1 => f32::from_bits(left.to_bits() + 1),
                _ => 2.0 * unit() - 1.0,
            };
            let before = robot.fitness_so_far();
            let speeds = robot.command(&[left, right]);
            last_step = robot.fitness_so_far() - before;
            referee.drove(&speeds);
        }
        let end = |max_steps| TrialEnd::<Collision, ()> {
            reached: None,
            steps: STEPS,
            max_steps,
        };
        let (robot_reward, host_reward) = (robot.reward(&end(STEPS)), referee.reward(&end(STEPS)));
        worst = worst.max((robot_reward - host_reward).abs());
        assert!(referee.agrees(robot_reward, host_reward), "trial {trial}");
        // Wrong rewards: another t_m, a step's fitness more or less.
        let wrong = [
            robot.reward(&end(STEPS + 20)),
            robot_reward + (last_step / STEPS as f32).max(0.01),
            robot_reward - (last_step / STEPS as f32).max(0.01),
        ];
        caught += wrong
            .iter()
            .filter(|&&w| !referee.agrees(w, host_reward))
            .count() as u32;
    }
    println!("worst |robot − host| reward difference: {worst:e}");
    assert!(worst <= OBSTACLE_REWARD_TOLERANCE / 3.0, "worst {worst}");
    assert_eq!(caught, 3 * 2000, "a wrong reward was accepted");
    assert!(!referee_agrees_nan());
}

/// A NaN or out-of-range reward is never the referee's.
fn referee_agrees_nan() -> bool {
    use ssrl_link::remote::{ObstacleReferee, Referee};
    let referee = ObstacleReferee::new(ObstacleTask::EPUCK);
    referee.agrees(f32::NAN, 0.5) || referee.agrees(1.0005, 1.0) || referee.agrees(-0.0005, 0.0)
}
