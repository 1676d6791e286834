//! The sensors' readings against values computed here, independently, from Enki's
//! formulas in f64 (`IRSensor.cpp:263–290`, the e-puck's constants written out).

use core::f32::consts::{FRAC_PI_2, PI};

use proptest::prelude::*;
use rand_core::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use ssrl_proximity::response::M;
use ssrl_proximity::{EPUCK_IR, Layout, Obstacle, Pose, ProximitySensors};

const SIDE: f32 = 74.0;

/// Enki's F, f64, m = 3731, x0 = 0.3, c = 0.7, range = 12.
fn f(x: f64) -> f64 {
    if x < 0.3 {
        3731.0
    } else if x > 12.0 {
        0.0
    } else {
        3731.0 * (0.7 - 0.09) / (x * x - 0.6 * x + 0.7)
    }
}

/// A ray's contribution when it meets something at `d`: Enki keeps a hit only nearer
/// than the range.
fn side_ray(d: f64) -> f64 {
    if d < 12.0 { f(d) } else { 0.0 }
}

fn centre_ray(d: f64) -> f64 {
    let alpha = 1.0 / 15f64.to_radians().cos();
    if d < 12.0 {
        f(d) - 2.0 * f(alpha * d)
    } else {
        0.0
    }
}

/// The reading before noise of a sensor whose axis makes `theta` with the normal of
/// a flat wall `d` away: each ray at `phi` meets it at `d / cos(phi)`.
fn flat_wall(d: f64, theta: f64) -> f64 {
    let at = |phi: f64| {
        if phi.cos() > 0.0 {
            d / phi.cos()
        } else {
            f64::INFINITY
        }
    };
    let fifteen = 15f64.to_radians();
    side_ray(at(theta - fifteen)) + centre_ray(at(theta)) + side_ray(at(theta + fifteen))
}

/// The pose that puts IR0 at `sensor` with its axis at `axis` (world frame).
fn pose_for_ir0(sensor_x: f32, sensor_y: f32, axis: f32) -> Pose {
    let heading = axis - EPUCK_IR[0].orientation;
    let (sin, cos) = heading.sin_cos();
    let p = EPUCK_IR[0].position;
    Pose::new(
        sensor_x - (cos * p.x - sin * p.y),
        sensor_y - (sin * p.x + cos * p.y),
        heading,
    )
}

fn noiseless(pose: Pose, layout: &Layout) -> [f32; 8] {
    ProximitySensors::NOISELESS.read_with_normals(pose, layout, || panic!("no draw without noise"))
}

fn close(got: f32, expected: f64) -> bool {
    (f64::from(got) - expected).abs() <= 1e-3 * expected.abs() + 0.05
}

#[test]
fn ir0_square_on_to_a_flat_wall_reads_f_of_d() {
    let empty = Layout::empty(SIDE).unwrap();
    // The arena's east wall, an inner wall and a box's west face, each square on.
    let inner = Layout::new(SIDE, vec![Obstacle::wall(50.0, 20.0, 50.0, 60.0)]).unwrap();
    let block = Layout::new(SIDE, vec![Obstacle::boxed(55.0, 37.0, 5.0, 15.0, 0.0, 5.0)]).unwrap();
    for (layout, wall_x) in [(&empty, SIDE), (&inner, 50.0), (&block, 50.0)] {
        for d in [0.1_f32, 0.5, 1.0, 2.0, 4.0, 6.0, 8.0, 11.0, 11.9] {
            let pose = pose_for_ir0(wall_x - d, 37.0, 0.0);
            let sum = ProximitySensors::NOISELESS.ray_sums(pose, layout)[0];
            let expected = f(f64::from(d));
            assert!(
                close(sum, expected),
                "wall at {wall_x}, d {d}: {sum} vs F(d) {expected}"
            );
            assert!(close(noiseless(pose, layout)[0], expected.min(3731.0)));
            assert!((f64::from(sum) - flat_wall(f64::from(d), 0.0)).abs() < 0.05);
        }
    }
}

#[test]
fn ir0_at_an_angle_to_a_flat_wall() {
    let layout = Layout::empty(SIDE).unwrap();
    let mut checked = 0;
    for d in [0.5_f32, 1.0, 2.0, 3.0, 5.0, 8.0, 10.0] {
        for degrees in [
            -60.0_f32, -40.0, -20.0, -10.0, -5.0, 5.0, 10.0, 25.0, 45.0, 70.0,
        ] {
            let theta = degrees.to_radians();
            // The rays' distances d/cos(θ ∓ 15°), d/cos θ: skip any within 0.05 cm of
            // the range, where the response jumps from 16.6 to 0.
            let rays = [
                theta - 15f32.to_radians(),
                theta,
                theta + 15f32.to_radians(),
            ]
            .map(|phi| f64::from(d) / f64::from(phi).cos());
            if rays.iter().any(|&r| r > 0.0 && (r - 12.0).abs() < 0.05) {
                continue;
            }
            // The wall is the east one (normal along −x), IR0's axis at θ from east.
            let pose = pose_for_ir0(SIDE - d, 37.0, theta);
            let sum = ProximitySensors::NOISELESS.ray_sums(pose, &layout)[0];
            let expected = flat_wall(f64::from(d), f64::from(theta));
            assert!(
                close(sum, expected),
                "d {d}, {degrees}°: {sum} vs {expected}"
            );
            checked += 1;
        }
    }
    assert!(checked >= 60, "{checked}");
}

#[test]
fn a_thin_cylinder_seen_by_the_centre_ray_alone_reads_zero() {
    // IR0 at (40, 37) facing east; a 0.5 mm cylinder 5 cm ahead. The side rays pass
    // it 5·sin 15° = 1.3 cm off.
    let layout = Layout::new(SIDE, vec![Obstacle::cylinder(45.0, 37.0, 0.05, 5.0)]).unwrap();
    let pose = pose_for_ir0(40.0, 37.0, 0.0);
    let [right, centre, left] = EPUCK_IR[0].ray_distances(pose, &layout);
    assert_eq!((right, left), (None, None));
    assert!((centre.unwrap() - 4.95).abs() < 1e-4);
    let sum = EPUCK_IR[0].ray_sum(pose, &layout);
    assert!(close(sum, centre_ray(4.95)), "{sum}");
    assert!(sum < -50.0, "{sum}");
    assert_eq!(noiseless(pose, &layout)[0], 0.0);
}

#[test]
fn obstacles_lower_than_the_sensor_are_not_seen() {
    let at = |height| {
        let layout = Layout::new(
            SIDE,
            vec![Obstacle::boxed(44.0, 37.0, 1.0, 5.0, 0.0, height)],
        )
        .unwrap();
        noiseless(pose_for_ir0(40.0, 37.0, 0.0), &layout)[0]
    };
    // The box's face is 3 cm ahead.
    assert_eq!(at(2.0), 0.0);
    assert_eq!(at(2.49), 0.0);
    assert!(
        close(at(2.5), f(3.0)),
        "exactly the sensor's height is seen"
    );
    assert!(close(at(3.0), f(3.0)));
    // A low cylinder, likewise.
    let low = Layout::new(SIDE, vec![Obstacle::cylinder(45.0, 37.0, 2.0, 2.0)]).unwrap();
    let high = Layout::new(SIDE, vec![Obstacle::cylinder(45.0, 37.0, 2.0, 3.0)]).unwrap();
    let pose = pose_for_ir0(40.0, 37.0, 0.0);
    assert_eq!(noiseless(pose, &low)[0], 0.0);
    // Its near face 3 cm ahead on the axis; the side rays, whose lines pass the
    // centre 5·sin 15° off, meet it 5·cos 15° − √(4 − 25·sin² 15°) away.
    let (s, c) = 15f64.to_radians().sin_cos();
    let side = 5.0 * c - (4.0 - 25.0 * s * s).sqrt();
    let expected = 2.0 * side_ray(side) + centre_ray(3.0);
    assert!(close(noiseless(pose, &high)[0], expected), "{expected}");
}

#[test]
fn a_sensor_outside_the_arena_reads_zero() {
    let layout = Layout::empty(SIDE).unwrap();
    // The robot's centre 5 cm past the west wall, facing east: IR0 at x = −1.65, its
    // rays crossing the wall 1.7 cm ahead — the geometry alone would read ≈ 1000.
    let pose = Pose::new(-5.0, 37.0, 0.0);
    let ir0 = EPUCK_IR[0].world_position(pose);
    assert!(ir0.x < 0.0);
    let ray = EPUCK_IR[0].rays(pose)[1];
    assert!(layout.ray_distance(&ray, 2.5).unwrap() < 2.0);
    assert_eq!(EPUCK_IR[0].ray_distances(pose, &layout), [None; 3]);
    assert_eq!(noiseless(pose, &layout)[0], 0.0);
    // Facing the west wall (heading π) with IR0 0.1 cm inside, every ray meets the
    // wall nearer than x0: M. 0.1 cm outside: nothing.
    let facing_west = |ir0_x: f32| Pose::new(ir0_x + 3.35, 37.0 - 1.05, PI);
    assert!((EPUCK_IR[0].world_position(facing_west(0.1)).x - 0.1).abs() < 1e-5);
    assert_eq!(noiseless(facing_west(0.1), &layout)[0], M);
    assert_eq!(noiseless(facing_west(-0.1), &layout)[0], 0.0);
    // With noise: max(0, N(0, 10)).
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
    let readings: Vec<f32> = (0..4000)
        .map(|_| ProximitySensors::EPUCK.read(pose, &layout, &mut rng)[0])
        .collect();
    assert!(readings.iter().all(|&r| r >= 0.0));
    let zeros = readings.iter().filter(|&&r| r == 0.0).count();
    assert!((1800..2200).contains(&zeros), "{zeros}");
}

#[test]
fn a_sensor_inside_a_box_reads_m() {
    let pose = pose_for_ir0(40.0, 37.0, 0.0);
    let layout = Layout::new(SIDE, vec![Obstacle::boxed(40.5, 37.0, 1.0, 1.0, 0.3, 5.0)]).unwrap();
    assert_eq!(EPUCK_IR[0].ray_distances(pose, &layout), [Some(0.0); 3]);
    assert_eq!(noiseless(pose, &layout)[0], M);
    let cyl = Layout::new(SIDE, vec![Obstacle::cylinder(40.2, 37.0, 1.0, 5.0)]).unwrap();
    assert_eq!(noiseless(pose, &cyl)[0], M);
}

#[test]
fn noise_has_enki_s_mean_and_sd() {
    // IR0 square on to the east wall 4 cm away: F(4) = 159.16.
    let layout = Layout::empty(SIDE).unwrap();
    let pose = pose_for_ir0(SIDE - 4.0, 37.0, 0.0);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(2026);
    let n = 20_000;
    let (mut sum, mut sum2) = (0.0_f64, 0.0_f64);
    for _ in 0..n {
        let r = f64::from(ProximitySensors::EPUCK.read(pose, &layout, &mut rng)[0]);
        sum += r;
        sum2 += r * r;
    }
    let mean = sum / f64::from(n);
    let sd = (sum2 / f64::from(n) - mean * mean).sqrt();
    // sd of the mean 0.07, of the sd 0.05.
    assert!((mean - f(4.0)).abs() < 0.3, "mean {mean} vs {}", f(4.0));
    assert!((sd - 10.0).abs() < 0.25, "sd {sd}");
}

#[test]
fn readings_are_clamped_at_zero_and_m() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(9);
    // Nothing in range: every sensor reads max(0, N(0, 10)), mean 10/√(2π) = 3.99.
    let empty = Layout::empty(SIDE).unwrap();
    let centre = Pose::new(37.0, 37.0, 0.4);
    let (mut zeros, mut total, mut count) = (0, 0.0_f64, 0);
    for _ in 0..5000 {
        for r in ProximitySensors::EPUCK.read(centre, &empty, &mut rng) {
            assert!((0.0..=M).contains(&r));
            zeros += usize::from(r == 0.0);
            total += f64::from(r);
            count += 1;
        }
    }
    assert!((zeros as f64 / f64::from(count) - 0.5).abs() < 0.01);
    assert!((total / f64::from(count) - 10.0 / (2.0 * core::f64::consts::PI).sqrt()).abs() < 0.15);
    // Inside a box: the sum is M; about half the draws are clamped to M.
    let boxed_in =
        Layout::new(SIDE, vec![Obstacle::boxed(40.5, 37.0, 1.0, 1.0, 0.0, 5.0)]).unwrap();
    let pose = pose_for_ir0(40.0, 37.0, 0.0);
    let readings: Vec<f32> = (0..4000)
        .map(|_| ProximitySensors::EPUCK.read(pose, &boxed_in, &mut rng)[0])
        .collect();
    assert!(readings.iter().all(|&r| r <= M && r > M - 60.0));
    let at_m = readings.iter().filter(|&&r| r == M).count();
    assert!((1800..2200).contains(&at_m), "{at_m}");
}

#[test]
fn readings_are_deterministic_for_a_seed_and_take_one_normal_a_sensor() {
    let layout = Layout::new(SIDE, vec![Obstacle::cylinder(45.0, 40.0, 3.0, 5.0)]).unwrap();
    let pose = Pose::new(40.0, 37.0, 0.3);
    let run = |seed| {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        (0..50)
            .map(|_| ProximitySensors::EPUCK.read(pose, &layout, &mut rng))
            .collect::<Vec<_>>()
    };
    assert_eq!(run(17), run(17));
    assert_ne!(run(17), run(18));
    // A caller's sampler: one call a sensor, reading = sum + 10·z.
    let mut calls = 0;
    let sums = ProximitySensors::EPUCK.ray_sums(pose, &layout);
    let shifted = ProximitySensors::EPUCK.read_with_normals(pose, &layout, || {
        calls += 1;
        1.0
    });
    assert_eq!(calls, 8);
    for (s, r) in sums.iter().zip(shifted) {
        assert_eq!(r, (s + 10.0).clamp(0.0, M));
    }
    // Normalised: the same draws divided by M.
    let mut a = Xoshiro256PlusPlus::seed_from_u64(5);
    let mut b = Xoshiro256PlusPlus::seed_from_u64(5);
    let raw = ProximitySensors::EPUCK.read(pose, &layout, &mut a);
    let normalised = ProximitySensors::EPUCK.normalised(pose, &layout, &mut b);
    for (r, n) in raw.iter().zip(normalised) {
        assert_eq!(n, r / M);
    }
}

#[test]
fn the_index_order_is_enki_s() {
    let layout = Layout::empty(SIDE).unwrap();
    let argmax = |pose| {
        let r = noiseless(pose, &layout);
        (0..8).max_by(|&i, &j| r[i].total_cmp(&r[j])).unwrap()
    };
    // The east wall 2 cm from the body: on the right (facing north) IR2, on the left
    // (facing south) IR5, ahead IR0/IR7 (equal: take the symmetric pose), behind
    // IR3/IR4.
    let x = SIDE - 3.7 - 2.0;
    assert_eq!(argmax(Pose::new(x, 37.0, FRAC_PI_2)), 2);
    assert_eq!(argmax(Pose::new(x, 37.0, -FRAC_PI_2)), 5);
    assert_eq!(argmax(Pose::new(x, 37.0, 18f32.to_radians())), 0);
    assert_eq!(argmax(Pose::new(x, 37.0, -18f32.to_radians())), 7);
    assert_eq!(argmax(Pose::new(x, 37.0, PI - 38f32.to_radians())), 3);
    assert_eq!(argmax(Pose::new(x, 37.0, PI + 38f32.to_radians())), 4);
    assert_eq!(
        argmax(Pose::new(x, 37.0, FRAC_PI_2 - 45f32.to_radians())),
        1
    );
    assert_eq!(
        argmax(Pose::new(x, 37.0, 45f32.to_radians() - FRAC_PI_2)),
        6
    );
}

fn obstacle() -> impl Strategy<Value = Obstacle> {
    let at = 0.0_f32..80.0;
    prop_oneof![
        (at.clone(), at.clone(), at.clone(), at.clone())
            .prop_map(|(a, b, c, d)| Obstacle::wall(a, b, c, d)),
        (
            at.clone(),
            at.clone(),
            0.05_f32..10.0,
            0.05_f32..10.0,
            -4.0_f32..4.0,
            0.5_f32..5.0
        )
            .prop_map(|(x, y, hx, hy, angle, h)| Obstacle::boxed(x, y, hx, hy, angle, h)),
        (at.clone(), at, 0.05_f32..8.0, 0.5_f32..5.0)
            .prop_map(|(x, y, r, h)| Obstacle::cylinder(x, y, r, h)),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    /// Any pose (in, on and outside the arena) and any layout: every reading finite
    /// and in [0, M], every normalised one in [0, 1].
    #[test]
    fn readings_are_finite_and_in_range(
        side in 20.0_f32..80.0,
        obstacles in prop::collection::vec(obstacle(), 0..6),
        x in -10.0_f32..90.0,
        y in -10.0_f32..90.0,
        heading in -10.0_f32..10.0,
        seed in any::<u64>(),
    ) {
        // Keep what the layout accepts: drop obstacles one at a time from the end
        // until it does (the empty arena always does).
        let mut obstacles = obstacles;
        let layout = loop {
            match Layout::new(side, obstacles.clone()) {
                Ok(layout) => break layout,
                Err(_) => { obstacles.pop(); }
            }
        };
        let pose = Pose::new(x, y, heading);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        for sensors in [ProximitySensors::EPUCK, ProximitySensors::NOISELESS] {
            for r in sensors.read(pose, &layout, &mut rng) {
                prop_assert!(r.is_finite() && (0.0..=M).contains(&r), "{r}");
            }
            for n in sensors.normalised(pose, &layout, &mut rng) {
                prop_assert!((0.0..=1.0).contains(&n), "{n}");
            }
        }
        for s in ProximitySensors::NOISELESS.ray_sums(pose, &layout) {
            prop_assert!(s.is_finite() && (-M..=3.0 * M).contains(&s), "{s}");
        }
    }

    /// A flat wall square on to IR0 at any distance short of the range reads F(d).
    #[test]
    fn square_on_reads_f_of_d(d in 0.0_f32..11.95, y in 15.0_f32..60.0) {
        let layout = Layout::empty(SIDE).unwrap();
        let sum = ProximitySensors::NOISELESS.ray_sums(pose_for_ir0(SIDE - d, y, 0.0), &layout)[0];
        prop_assert!(close(sum, f(f64::from(d))), "d {}: {} vs {}", d, sum, f(f64::from(d)));
    }
}
