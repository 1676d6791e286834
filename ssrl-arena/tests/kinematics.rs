//! The e-puck body: straight lines, spinning in place, the speed clamp, motor noise,
//! and the walls (stop, slide, never pass).

use std::f32::consts::{FRAC_PI_2, FRAC_PI_4};

use rand_core::SeedableRng;
use ssrl_arena::body::{BODY_RADIUS, Body, MAX_WHEEL_SPEED, WHEEL_DISTANCE};
use ssrl_arena::geometry::{ArenaGeometry, Point, Pose};
use ssrl_nostd::DefaultRng;
use ssrl_nostd::drive::WheelSpeeds;

const ARENA: ArenaGeometry = ArenaGeometry::CALIBRATED;

fn drive(body: &Body, mut pose: Pose, command: WheelSpeeds, steps: usize, seed: u64) -> Pose {
    let mut rng = DefaultRng::seed_from_u64(seed);
    for _ in 0..steps {
        pose = body.step(pose, command, &ARENA, &mut rng);
    }
    pose
}

fn centre(heading: f32) -> Pose {
    Pose {
        position: ARENA.centre(),
        heading,
    }
}

#[test]
fn equal_wheels_drive_a_straight_line() {
    let body = Body::CALIBRATED.noiseless();
    let start = centre(FRAC_PI_4);
    let end = drive(
        &body,
        start,
        WheelSpeeds {
            left: 10.0,
            right: 10.0,
        },
        20,
        0,
    );
    let distance = 10.0 * body.time_step * 20.0;
    let expected = Point::new(
        start.position.x + distance * FRAC_PI_4.cos(),
        start.position.y + distance * FRAC_PI_4.sin(),
    );
    assert!(
        (end.position.x - expected.x).abs() < 1e-3 && (end.position.y - expected.y).abs() < 1e-3
    );
    assert!((end.heading - FRAC_PI_4).abs() < 1e-6);
}

#[test]
fn opposite_wheels_spin_in_place() {
    let body = Body::CALIBRATED.noiseless();
    let start = centre(0.0);
    let end = drive(
        &body,
        start,
        WheelSpeeds {
            left: -5.0,
            right: 5.0,
        },
        3,
        0,
    );
    assert!((end.position.x - start.position.x).abs() < 1e-5);
    assert!((end.position.y - start.position.y).abs() < 1e-5);
    let expected = 3.0 * 2.0 * 5.0 / WHEEL_DISTANCE * body.time_step;
    assert!(
        (end.heading - expected).abs() < 1e-5,
        "{} vs {expected}",
        end.heading
    );
}

#[test]
fn commands_beyond_top_speed_are_clamped_even_with_noise() {
    // 15 × (1 ± 5 %) ≥ 14.25 > 12.8: every noisy draw is clamped, so the distance is exact.
    let body = Body::CALIBRATED;
    assert!(body.motor_noise > 0.0);
    let start = centre(0.0);
    let end = drive(
        &body,
        start,
        WheelSpeeds {
            left: 15.0,
            right: 15.0,
        },
        10,
        7,
    );
    let expected = start.position.x + MAX_WHEEL_SPEED * body.time_step * 10.0;
    assert!(
        (end.position.x - expected).abs() < 1e-3,
        "{} vs {expected}",
        end.position.x
    );
    let reverse = drive(
        &body,
        start,
        WheelSpeeds {
            left: -40.0,
            right: -40.0,
        },
        10,
        7,
    );
    assert!(
        (reverse.position.x - (start.position.x - MAX_WHEEL_SPEED * body.time_step * 10.0)).abs()
            < 1e-3
    );
}

#[test]
fn motor_noise_is_multiplicative_and_bounded() {
    let body = Body::CALIBRATED;
    let mut rng = DefaultRng::seed_from_u64(3);
    let speeds: Vec<(f32, f32)> = (0..2000)
        .map(|_| {
            body.wheel_speeds(
                WheelSpeeds {
                    left: 10.0,
                    right: -4.0,
                },
                &mut rng,
            )
        })
        .collect();
    assert!(
        speeds
            .iter()
            .all(|&(l, r)| (9.5..=10.5).contains(&l) && (-4.2..=-3.8).contains(&r))
    );
    let spread = |f: fn(&(f32, f32)) -> f32| {
        let v: Vec<f32> = speeds.iter().map(f).collect();
        v.iter().cloned().fold(f32::MIN, f32::max) - v.iter().cloned().fold(f32::MAX, f32::min)
    };
    assert!(spread(|s| s.0) > 0.9, "left spans most of ±5 %");
    assert!(spread(|s| s.1) > 0.36);
    // A stopped motor stays stopped: the noise scales the command.
    assert_eq!(body.wheel_speeds(WheelSpeeds::STOP, &mut rng), (0.0, 0.0));
}

#[test]
fn a_wall_stops_the_robot() {
    // Head-on into the east wall: it stops there, and stays where it hit.
    let body = Body::CALIBRATED.noiseless();
    let end = drive(
        &body,
        centre(0.0),
        WheelSpeeds {
            left: 12.0,
            right: 12.0,
        },
        500,
        1,
    );
    assert_eq!(
        end.position.x,
        ARENA.side - BODY_RADIUS,
        "pressed against the east wall"
    );
    assert_eq!(
        end.position.y,
        ARENA.centre().y,
        "no motion along a wall it meets square on"
    );
    // With motor noise the heading wanders, so the robot slides along the wall, but
    // it never passes it on any step.
    let noisy = Body::CALIBRATED;
    let mut rng = DefaultRng::seed_from_u64(1);
    let mut pose = centre(0.0);
    for _ in 0..500 {
        pose = noisy.step(
            pose,
            WheelSpeeds {
                left: 12.0,
                right: 12.0,
            },
            &ARENA,
            &mut rng,
        );
        assert!(pose.position.x <= ARENA.side - BODY_RADIUS);
    }
    assert_eq!(pose.position.x, ARENA.side - BODY_RADIUS);
}

#[test]
fn at_a_wall_the_robot_slides_along_it() {
    let body = Body::CALIBRATED.noiseless();
    let start = Pose {
        position: Point::new(ARENA.side - BODY_RADIUS, 30.0),
        heading: FRAC_PI_4, // into the east wall, and north
    };
    let end = drive(
        &body,
        start,
        WheelSpeeds {
            left: 10.0,
            right: 10.0,
        },
        10,
        0,
    );
    assert_eq!(end.position.x, ARENA.side - BODY_RADIUS);
    let slid = 10.0 * body.time_step * 10.0 * FRAC_PI_4.sin();
    assert!(
        (end.position.y - (30.0 + slid)).abs() < 1e-3,
        "{} vs {}",
        end.position.y,
        30.0 + slid
    );
}

#[test]
fn no_command_ever_leaves_the_arena() {
    let body = Body::CALIBRATED;
    let mut rng = DefaultRng::seed_from_u64(11);
    let mut pose = centre(FRAC_PI_2);
    for i in 0..20_000u32 {
        let left = ((i * 37) % 31) as f32 - 15.0;
        let right = ((i * 53) % 29) as f32 - 14.0;
        pose = body.step(pose, WheelSpeeds { left, right }, &ARENA, &mut rng);
        let inside = BODY_RADIUS..=ARENA.side - BODY_RADIUS;
        assert!(
            inside.contains(&pose.position.x) && inside.contains(&pose.position.y),
            "{pose:?}"
        );
        assert!(pose.heading.abs() <= std::f32::consts::PI + 1e-6);
    }
    // NaN commands count as a stop.
    let still = body.step(
        pose,
        WheelSpeeds {
            left: f32::NAN,
            right: f32::INFINITY,
        },
        &ARENA,
        &mut rng,
    );
    assert_eq!(still.position, pose.position);
}
