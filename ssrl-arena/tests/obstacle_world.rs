//! The obstacle world through the control loop: a contact ends the trial with the
//! body touching, not inside; the layout changes at its trial; the Braitenberg
//! avoider keeps clear where driving straight does not; bad layouts are refused
//! before any trial.

use rand_core::SeedableRng;
use ssrl_arena::body::Body;
use ssrl_arena::{ArenaError, ObstacleWorld, ObstacleWorldConfig};
use ssrl_nostd::hal::{Arena, ControlClock, Sensor};
use ssrl_nostd::obstacle::{
    Braitenberg, Collision, OBSTACLE_INPUTS, OBSTACLE_OUTPUTS, ObstacleRandomControl, ObstacleTask,
};
use ssrl_nostd::{
    Config, Controller, DefaultRng, Error, Inputs, StepObserver, TrialLimits, TrialReport,
    run_trial,
};
use ssrl_proximity::{BODY_RADIUS, Layout, LayoutError, Obstacle, ProximitySensors};

const SIDE: f32 = 74.0;

/// Four cylinders and a box in the 74 cm arena.
fn cluttered() -> Layout {
    Layout::new(
        SIDE,
        vec![
            Obstacle::cylinder(20.0, 20.0, 4.0, 5.0),
            Obstacle::cylinder(54.0, 20.0, 4.0, 5.0),
            Obstacle::cylinder(20.0, 54.0, 4.0, 5.0),
            Obstacle::cylinder(54.0, 54.0, 4.0, 5.0),
            Obstacle::boxed(37.0, 37.0, 6.0, 3.0, 0.5, 5.0),
        ],
    )
    .unwrap()
}

fn config(before: Layout, after: Layout, change_at: u32) -> ObstacleWorldConfig {
    ObstacleWorldConfig {
        body: Body::CALIBRATED,
        sensors: ProximitySensors::EPUCK,
        before,
        after,
        change_at,
    }
}

fn world(config: ObstacleWorldConfig, seed: u64) -> ObstacleWorld {
    ObstacleWorld::new(
        config,
        DefaultRng::seed_from_u64(seed),
        DefaultRng::seed_from_u64(seed + 1),
    )
    .unwrap()
}

/// Full speed ahead, whatever it senses.
struct Straight;

impl Controller<OBSTACLE_INPUTS, OBSTACLE_OUTPUTS> for Straight {
    fn begin_trial<R: rand_core::Rng + ?Sized>(&mut self, _rng: &mut R) {}
    fn step<
        X: Inputs<OBSTACLE_INPUTS> + ?Sized,
        R: rand_core::Rng + ?Sized,
        Obs: StepObserver<OBSTACLE_INPUTS, OBSTACLE_OUTPUTS>,
    >(
        &mut self,
        _inputs: &X,
        _rng: &mut R,
        _observer: &mut Obs,
    ) -> [f32; OBSTACLE_OUTPUTS] {
        [1.0, 1.0]
    }
    fn end_trial(&mut self, _reward: f32) -> Result<TrialReport, Error> {
        Ok(TrialReport {
            expected_reward: None,
        })
    }
}

/// Mean reward and the trials that ended in a collision, over `trials` trials of
/// up to `max_steps` steps.
fn run<C: Controller<OBSTACLE_INPUTS, OBSTACLE_OUTPUTS>>(
    controller: &mut C,
    world: &mut ObstacleWorld,
    trials: u32,
    max_steps: u32,
) -> (f32, u32) {
    let limits = TrialLimits::new(max_steps).unwrap();
    let mut task = ObstacleTask::EPUCK;
    let mut rng = DefaultRng::seed_from_u64(99);
    let (mut sum, mut collisions) = (0.0, 0);
    for _ in 0..trials {
        let outcome = run_trial(&mut task, &limits, controller, world, &mut rng).unwrap();
        assert!((0.0..=1.0).contains(&outcome.reward), "{outcome:?}");
        sum += outcome.reward;
        if outcome.reached == Some((Collision, ())) {
            collisions += 1;
            assert!(outcome.steps < max_steps);
            // Stopped where it touched: not inside anything (to f32's rounding).
            let clearance = world.layout().clearance(world.pose().position);
            assert!(
                clearance > BODY_RADIUS - 1e-3,
                "{:?}: {clearance}",
                world.pose()
            );
        }
    }
    (sum / trials as f32, collisions)
}

#[test]
fn a_contact_ends_the_trial_with_the_body_touching_not_inside() {
    let mut w = world(config(cluttered(), cluttered(), u32::MAX), 1);
    let (_, collisions) = run(&mut Straight, &mut w, 40, 2000);
    // Straight ahead at 12.8 cm/s crosses the 74 cm arena in under 200 steps.
    assert_eq!(collisions, 40);
}

#[test]
fn the_braitenberg_avoider_keeps_clear_where_straight_ahead_does_not() {
    for seed in [3, 4, 5] {
        let mut w = world(config(cluttered(), cluttered(), u32::MAX), seed);
        let (straight, _) = run(&mut Straight, &mut w, 100, 1000);
        let mut w = world(config(cluttered(), cluttered(), u32::MAX), seed);
        let (avoider, collisions) = run(&mut Braitenberg, &mut w, 100, 1000);
        let mut w = world(config(cluttered(), cluttered(), u32::MAX), seed);
        let mut random = ObstacleRandomControl::new(Config::PAPER).unwrap();
        let (random, _) = run(&mut random, &mut w, 100, 1000);
        assert!(
            avoider > 2.0 * straight && avoider > 2.0 * random,
            "seed {seed}: avoider {avoider}, straight {straight}, random {random}"
        );
        eprintln!(
            "seed {seed}: avoider {avoider} ({collisions} collisions), straight {straight}, random {random}"
        );
        assert!(
            collisions < 20,
            "seed {seed}: {collisions} of 100 trials collided"
        );
    }
}

#[test]
fn the_layout_changes_at_its_trial() {
    let empty = Layout::empty(SIDE).unwrap();
    let mut w = world(config(empty.clone(), cluttered(), 3), 7);
    for trial in 0..6u32 {
        w.begin_trial().unwrap();
        assert_eq!(w.current_trial(), trial);
        let expected = if trial < 3 { 0 } else { 5 };
        assert_eq!(w.layout().obstacles().len(), expected, "trial {trial}");
        // Every start is free in its own layout.
        assert!(w.layout().is_free(w.pose().position));
    }
}

#[test]
fn readings_are_normalised_and_the_contact_is_sensed() {
    let mut w = world(config(cluttered(), cluttered(), u32::MAX), 11);
    w.begin_trial().unwrap();
    let mut steps = 0;
    loop {
        let seen = w.sense().unwrap();
        assert!(
            seen.readings.iter().all(|r| (0.0..=1.0).contains(r)),
            "{seen:?}"
        );
        if seen.contact {
            // Touching: the sensors facing it read close to their maximum.
            assert!(seen.readings.iter().any(|&r| r > 0.5), "{seen:?}");
            break;
        }
        ssrl_nostd::hal::Actuator::actuate(
            &mut w,
            ssrl_nostd::drive::WheelSpeeds {
                left: 12.8,
                right: 12.8,
            },
        )
        .unwrap();
        w.wait_for_tick().unwrap();
        steps += 1;
        assert!(steps < 1000, "never touched anything");
    }
}

#[test]
fn a_layout_without_a_free_start_and_a_wrong_body_are_refused_before_any_trial() {
    // One box filling the arena but for a rim narrower than the body.
    let full = Layout::new(
        SIDE,
        vec![Obstacle::boxed(37.0, 37.0, 34.0, 34.0, 0.0, 5.0)],
    );
    assert!(
        matches!(full, Err(LayoutError::NoFreeStart { .. })),
        "{full:?}"
    );
    let noise = || DefaultRng::seed_from_u64(1);
    let small = ObstacleWorldConfig {
        body: Body {
            radius: 3.0,
            ..Body::CALIBRATED
        },
        ..config(cluttered(), cluttered(), 10)
    };
    assert!(matches!(
        ObstacleWorld::new(small, noise(), noise()),
        Err(ArenaError::InvalidBody(_))
    ));
}
