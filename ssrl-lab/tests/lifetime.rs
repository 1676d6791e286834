//! The lifetime: Eq. 8 and the penalty through the world, the halfway swap, the
//! randomisation of colours and values, and the ideal non-learner's timing.

use std::collections::HashSet;
use std::f32::consts::{FRAC_PI_2, PI};

use rand_core::{Rng, SeedableRng};
use ssrl_arena::body::BODY_RADIUS;
use ssrl_arena::camera::reach_distance;
use ssrl_arena::geometry::{PerLight, Wall};
use ssrl_arena::lifetime::{LightLayout, PAPER_VALUES, Rewards, Swap};
use ssrl_arena::{SimWorld, WorldConfig};
use ssrl_lab::ideal::{self, LearnerClass};
use ssrl_nostd::hal::Arena;
use ssrl_nostd::paper::PaperTask;
use ssrl_nostd::paper::vision::LightColour;
use ssrl_nostd::{
    Controller, DefaultRng, Error, Inputs, LoopError, RunError, StepObserver, TrialLimits,
    TrialOutcome, TrialReport, run_trial,
};

/// A controller that always drives straight ahead at `speed` (activation units).
struct Straight {
    speed: f32,
}

impl Controller<19, 2> for Straight {
    fn begin_trial<R: Rng + ?Sized>(&mut self, _rng: &mut R) {}
    fn step<X: Inputs<19> + ?Sized, R: Rng + ?Sized, Obs: StepObserver<19, 2>>(
        &mut self,
        _: &X,
        _: &mut R,
        _: &mut Obs,
    ) -> [f32; 2] {
        [self.speed, self.speed]
    }
    fn end_trial(&mut self, _reward: f32) -> Result<TrialReport, Error> {
        Ok(TrialReport {
            expected_reward: None,
        })
    }
}

fn straight() -> Straight {
    Straight { speed: 1.0 }
}

/// One trial of the paper's task through the world.
fn trial(world: &mut SimWorld, rng: &mut DefaultRng) -> TrialOutcome<LightColour, f32> {
    let outcome: Result<_, RunError<SimWorld>> = run_trial(
        &mut PaperTask::default(),
        &TrialLimits::PAPER,
        &mut straight(),
        world,
        rng,
    );
    outcome.unwrap_or_else(|e: LoopError<_, _, _, _>| panic!("{e:?}"))
}

/// West blue, middle red, east green; red high, green low, blue medium; swap at 3.
fn layout() -> LightLayout {
    LightLayout::new(
        &[LightColour::Blue, LightColour::Red, LightColour::Green],
        [Some(0.9), Some(0.1), Some(0.5)],
        3,
    )
    .unwrap()
}

#[test]
fn reaching_a_light_pays_eq_8_with_the_arena_value() {
    let config = WorldConfig {
        start_heading: FRAC_PI_2,
        ..WorldConfig::CALIBRATED
    };
    let mut world = SimWorld::new(config, layout(), DefaultRng::seed_from_u64(5));
    let mut rng = DefaultRng::seed_from_u64(6);
    let outcome = trial(&mut world, &mut rng);
    // Facing north from the centre, the middle light (red, worth 0.9) lies ahead.
    assert_eq!(outcome.reached, Some((LightColour::Red, 0.9)));
    let steps = outcome.steps;
    // Full speed is clamped at 12.8 cm/s; the camera starts 60 − 3.7 cm from the wall.
    let travel = 0.5 * config.arena.side - BODY_RADIUS - reach_distance(&config.arena);
    let expected_steps = (travel / (12.8 * config.body.time_step)).ceil() as u32;
    assert_eq!(steps, expected_steps);
    let expected = (1000.0 - steps as f32) / 1000.0 * 0.9;
    assert!(
        (outcome.reward - expected).abs() < 1e-6,
        "{} vs {expected}",
        outcome.reward
    );
}

#[test]
fn reaching_no_light_costs_the_penalty_after_1000_steps() {
    // The calibrated start faces the south wall: straight ahead there is no light.
    let mut world = SimWorld::new(
        WorldConfig::CALIBRATED,
        layout(),
        DefaultRng::seed_from_u64(5),
    );
    let mut rng = DefaultRng::seed_from_u64(6);
    let outcome = trial(&mut world, &mut rng);
    assert_eq!(outcome.reached, None);
    assert_eq!(outcome.reward, -0.25);
    assert_eq!(outcome.steps, 1000);
    assert_eq!(
        world.pose().position.y,
        BODY_RADIUS,
        "stopped by the south wall"
    );
}

#[test]
fn high_and_low_swap_at_the_halfway_trial() {
    let l = LightLayout::random(&mut DefaultRng::seed_from_u64(9), &Rewards::PAPER, 4000);
    assert_eq!(l.swap_trial, 2000);
    for colour in LightColour::ALL {
        let before = l.value(colour, 1999);
        let after = l.value(colour, 2000);
        assert_eq!(before, l.value(colour, 0));
        assert_eq!(after, l.value(colour, 3999));
        let expected = if before == 0.9 {
            0.1
        } else if before == 0.1 {
            0.9
        } else {
            before
        };
        assert_eq!(after, expected, "{colour:?}");
    }
    // The world counts its trials and applies the swap itself.
    let mut world = SimWorld::new(
        WorldConfig::CALIBRATED,
        layout(),
        DefaultRng::seed_from_u64(0),
    );
    let mut seen = Vec::new();
    for _ in 0..5 {
        world.begin_trial().unwrap();
        seen.push(world.raw_value(LightColour::Red).unwrap());
    }
    assert_eq!(seen, [0.9, 0.9, 0.9, 0.1, 0.1]);
    assert_eq!(world.raw_value(LightColour::Blue).unwrap(), 0.5);
}

#[test]
fn randomisation_reaches_all_six_orders_of_colours_and_values() {
    let mut colour_orders = HashSet::new();
    let mut value_orders = HashSet::new();
    let mut rng = DefaultRng::seed_from_u64(2024);
    for _ in 0..300 {
        let l = LightLayout::random(&mut rng, &Rewards::PAPER, 10);
        colour_orders.insert(l.colours.as_slice().to_vec());
        let mut values: Vec<f32> = l.first_half_values.iter().map(|v| v.unwrap()).collect();
        values.sort_by(f32::total_cmp);
        assert_eq!(values, [0.1, 0.5, 0.9], "each value once");
        value_orders.insert(l.first_half_values.map(|v| v.unwrap().to_bits()));
    }
    assert_eq!(colour_orders.len(), 6);
    assert_eq!(value_orders.len(), 6);
    assert_eq!(PAPER_VALUES, [0.9, 0.5, 0.1]);
}

#[test]
fn the_ideal_non_learner_turns_then_goes_straight() {
    let config = WorldConfig::CALIBRATED;
    let steps = ideal::shortest_steps(&config, &TrialLimits::PAPER);
    let body = config.body;
    // The middle light: half a turn at 2·12.8/5.1 rad/s, then straight to the reach distance.
    let turn =
        (PI / (2.0 * body.max_wheel_speed / body.wheel_distance * body.time_step)).ceil() as u32;
    let travel = 0.5 * config.arena.side - body.radius - reach_distance(&config.arena);
    let straight = (travel / (body.max_wheel_speed * body.time_step)).ceil() as u32;
    assert_eq!(steps[1], Some(turn + straight));
    // The outer lights are symmetric and farther.
    assert_eq!(steps[0], steps[2]);
    assert!(steps[0].unwrap() > steps[1].unwrap());

    let halves = ideal::ideal_halves(&steps, &layout(), &TrialLimits::PAPER, &PaperTask::PAPER, 6);
    let limits = TrialLimits::PAPER;
    let value = |s: Option<u32>, v: f32| {
        f64::from(ssrl_nostd::paper::reward_for(
            s.unwrap(),
            limits.max_steps(),
            v,
        ))
    };
    // West blue 0.5, middle red 0.9 → 0.1, east green 0.1 → 0.9.
    let first = (value(steps[0], 0.5) + value(steps[1], 0.9) + value(steps[2], 0.1)) / 3.0;
    let second = (value(steps[0], 0.5) + value(steps[1], 0.1) + value(steps[2], 0.9)) / 3.0;
    assert!((halves.first - first).abs() < 1e-9 && (halves.second - second).abs() < 1e-9);
    assert!(
        halves.first > halves.second,
        "the high light moved away from the middle"
    );
    assert_eq!(
        LearnerClass::classify(first + 0.01, second + 0.01, &halves),
        LearnerClass::Good
    );
    assert_eq!(
        LearnerClass::classify(first + 0.01, second - 0.01, &halves),
        LearnerClass::Moderate
    );
    assert_eq!(
        LearnerClass::classify(first - 0.01, second - 0.01, &halves),
        LearnerClass::Poor
    );
}

#[test]
fn fewer_lights_get_distinct_colours_and_their_own_values() {
    let rewards = Rewards {
        values: PerLight::new(&[0.8, 0.2]).unwrap(),
        swap: Swap::Never,
    };
    let mut rng = DefaultRng::seed_from_u64(3);
    let mut pairs = HashSet::new();
    for _ in 0..200 {
        let l = LightLayout::random(&mut rng, &rewards, 100);
        let colours = l.colours.as_slice();
        assert_eq!(colours.len(), 2);
        assert_ne!(colours[0], colours[1]);
        let mut values: Vec<f32> = colours.iter().map(|&c| l.value(c, 0)).collect();
        values.sort_by(f32::total_cmp);
        assert_eq!(values, [0.2, 0.8]);
        // Never swapped, however late.
        assert_eq!(l.value(colours[0], 99), l.value(colours[0], 0));
        let absent = LightColour::ALL
            .into_iter()
            .find(|c| !colours.contains(c))
            .unwrap();
        assert_eq!(l.first_half_values[absent as usize], None);
        pairs.insert(colours.to_vec());
    }
    assert_eq!(pairs.len(), 6, "every ordered pair of colours occurs");
}

#[test]
fn a_swap_can_come_at_any_trial_or_never() {
    assert_eq!(Swap::Halfway.first_trial(4000), 2000);
    assert_eq!(Swap::AtTrial(10).first_trial(4000), 10);
    assert_eq!(Swap::Never.first_trial(4000), u32::MAX);
    let rewards = Rewards {
        swap: Swap::AtTrial(10),
        ..Rewards::PAPER
    };
    let l = LightLayout::random(&mut DefaultRng::seed_from_u64(1), &rewards, 4000);
    let high = LightColour::ALL
        .into_iter()
        .find(|&c| l.value(c, 0) == 0.9)
        .unwrap();
    assert_eq!((l.value(high, 9), l.value(high, 10)), (0.9, 0.1));
}

#[test]
fn lights_on_another_wall_are_reached_facing_that_wall() {
    for wall in [Wall::East, Wall::South, Wall::West] {
        let mut config = WorldConfig::CALIBRATED;
        config.arena.light_wall = wall;
        config.start_heading = wall.facing();
        config.validate().unwrap();
        let mut world = SimWorld::new(config, layout(), DefaultRng::seed_from_u64(5));
        let outcome = trial(&mut world, &mut DefaultRng::seed_from_u64(6));
        // Straight ahead from the centre is the middle light: red, worth 0.9.
        assert_eq!(outcome.reached, Some((LightColour::Red, 0.9)), "{wall:?}");
        let travel = 0.5 * config.arena.side - BODY_RADIUS - reach_distance(&config.arena);
        let expected = (travel / (12.8 * config.body.time_step)).ceil() as u32;
        assert_eq!(outcome.steps, expected, "{wall:?}");
        // Seen from the centre, the leftmost light of a wall sits to the left.
        let centre = config.arena.centre();
        let left = config.arena.light_centre(0) - centre;
        let ahead = config.arena.light_centre(1) - centre;
        assert!(ahead.perp(&left) > 0.0, "{wall:?}: light 0 is on the left");
    }
}
