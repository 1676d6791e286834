//! Validation, each refusal just past what is accepted; free poses; collisions.

use core::f32::consts::{FRAC_PI_4, SQRT_2};

use rand_core::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use ssrl_proximity::{BODY_RADIUS, Layout, LayoutError, Obstacle, Point};

const SIDE: f32 = 74.0;

fn layout(obstacles: Vec<Obstacle>) -> Result<Layout, LayoutError> {
    Layout::new(SIDE, obstacles)
}

#[test]
fn the_side_must_be_finite_and_positive() {
    for side in [0.0, -1.0, f32::NAN, f32::INFINITY] {
        match Layout::empty(side) {
            Err(LayoutError::InvalidSide { side: s }) => assert!(s == side || side.is_nan()),
            other => panic!("side {side}: {other:?}"),
        }
    }
    assert!(Layout::empty(SIDE).is_ok());
}

#[test]
fn the_robot_must_fit() {
    // A free position needs a clearance above 3.7 cm from every wall: side > 7.4.
    assert!(matches!(
        Layout::empty(7.4),
        Err(LayoutError::NoFreeStart { .. })
    ));
    assert_eq!(
        Layout::empty(7.5).unwrap().find_free_position().unwrap(),
        Point::new(3.75, 3.75)
    );
}

#[test]
fn non_finite_numbers_are_refused() {
    let cases = [
        (
            Obstacle::boxed(f32::NAN, 10.0, 1.0, 1.0, 0.0, 5.0),
            "centre's x",
        ),
        (
            Obstacle::boxed(10.0, 10.0, 1.0, 1.0, f32::INFINITY, 5.0),
            "angle",
        ),
        (Obstacle::cylinder(10.0, 10.0, f32::INFINITY, 5.0), "radius"),
        (
            Obstacle::wall(10.0, 10.0, 20.0, f32::NEG_INFINITY),
            "second end's y",
        ),
    ];
    for (obstacle, expected) in cases {
        match layout(vec![Obstacle::cylinder(60.0, 60.0, 1.0, 5.0), obstacle]) {
            Err(LayoutError::NonFinite { index, field, .. }) => {
                assert_eq!((index, field), (1, expected));
            }
            other => panic!("{obstacle:?}: {other:?}"),
        }
    }
}

#[test]
fn sizes_must_be_positive_and_the_smallest_positive_is_accepted() {
    let refused = [
        (Obstacle::cylinder(10.0, 10.0, 0.0, 5.0), "radius", 0.0),
        (Obstacle::cylinder(10.0, 10.0, 1.0, 0.0), "height", 0.0),
        (
            Obstacle::boxed(10.0, 10.0, -1.0, 1.0, 0.0, 5.0),
            "half-extent along its x axis",
            -1.0,
        ),
        (
            Obstacle::boxed(10.0, 10.0, 1.0, 0.0, 0.0, 5.0),
            "half-extent along its y axis",
            0.0,
        ),
        (
            Obstacle::boxed(10.0, 10.0, 1.0, 1.0, 0.0, -2.0),
            "height",
            -2.0,
        ),
        (Obstacle::wall(10.0, 10.0, 10.0, 10.0), "length", 0.0),
    ];
    for (obstacle, expected, value) in refused {
        match layout(vec![obstacle]) {
            Err(LayoutError::NonPositive {
                index: 0,
                field,
                value: v,
                ..
            }) => assert_eq!((field, v), (expected, value)),
            other => panic!("{obstacle:?}: {other:?}"),
        }
    }
    let accepted = [
        Obstacle::cylinder(10.0, 10.0, 0.001, 0.001),
        Obstacle::boxed(10.0, 10.0, 0.001, 0.001, 0.0, 0.001),
        Obstacle::wall(10.0, 10.0, 10.001, 10.0),
    ];
    for obstacle in accepted {
        assert!(layout(vec![obstacle]).is_ok(), "{obstacle:?}");
    }
}

#[test]
fn an_obstacle_exactly_at_the_wall_is_accepted_past_it_refused() {
    // Exactly at the wall: a box against the west wall, a cylinder against the north
    // one, a wall along the east boundary, a 45° box whose corner touches the south
    // wall (rounded in f32), a box in the south-west corner.
    let at_the_wall = [
        Obstacle::boxed(2.0, 30.0, 2.0, 1.0, 0.0, 5.0),
        Obstacle::cylinder(30.0, SIDE - 3.0, 3.0, 5.0),
        Obstacle::wall(SIDE, 10.0, SIDE, 20.0),
        Obstacle::boxed(50.0, SQRT_2, 1.0, 1.0, FRAC_PI_4, 5.0),
        Obstacle::boxed(1.0, 1.0, 1.0, 1.0, 0.0, 5.0),
    ];
    assert!(layout(at_the_wall.to_vec()).is_ok());
    let past = [
        (Obstacle::boxed(1.99, 30.0, 2.0, 1.0, 0.0, 5.0), false),
        (Obstacle::cylinder(30.0, SIDE - 2.99, 3.0, 5.0), false),
        (Obstacle::wall(SIDE + 0.01, 10.0, SIDE + 0.01, 20.0), true),
        (Obstacle::wall(SIDE - 1.0, 10.0, SIDE + 0.01, 20.0), false),
        (
            Obstacle::boxed(50.0, SQRT_2 - 0.01, 1.0, 1.0, FRAC_PI_4, 5.0),
            false,
        ),
        (Obstacle::cylinder(-10.0, 30.0, 1.0, 5.0), true),
    ];
    for (obstacle, whole) in past {
        match layout(vec![Obstacle::cylinder(60.0, 60.0, 1.0, 5.0), obstacle]) {
            Err(LayoutError::OutOfArena {
                index: 1,
                wholly,
                side,
                ..
            }) => assert_eq!((wholly, side), (whole, SIDE), "{obstacle:?}"),
            other => panic!("{obstacle:?}: {other:?}"),
        }
    }
}

#[test]
fn touching_obstacles_are_accepted_overlapping_ones_refused() {
    let pairs = [
        // Boxes side by side; then 0.01 cm into each other.
        (
            Obstacle::boxed(10.0, 10.0, 2.0, 2.0, 0.0, 5.0),
            Obstacle::boxed(14.0, 10.0, 2.0, 2.0, 0.0, 5.0),
            Obstacle::boxed(13.99, 10.0, 2.0, 2.0, 0.0, 5.0),
            0.01,
        ),
        // Rotated boxes: two 45° squares touching along an edge (the second moved
        // by 2·half = 2 along the first one's x axis).
        (
            Obstacle::boxed(30.0, 30.0, 1.0, 1.0, FRAC_PI_4, 5.0),
            Obstacle::boxed(30.0 + SQRT_2, 30.0 + SQRT_2, 1.0, 1.0, FRAC_PI_4, 5.0),
            Obstacle::boxed(
                30.0 + 0.99 * SQRT_2,
                30.0 + 0.99 * SQRT_2,
                1.0,
                1.0,
                FRAC_PI_4,
                5.0,
            ),
            0.02,
        ),
        // Tangent cylinders.
        (
            Obstacle::cylinder(10.0, 40.0, 2.0, 5.0),
            Obstacle::cylinder(14.0, 40.0, 2.0, 5.0),
            Obstacle::cylinder(13.99, 40.0, 2.0, 5.0),
            0.01,
        ),
        // A cylinder against a box's edge.
        (
            Obstacle::boxed(40.0, 10.0, 2.0, 2.0, 0.0, 5.0),
            Obstacle::cylinder(45.0, 10.0, 3.0, 5.0),
            Obstacle::cylinder(44.99, 10.0, 3.0, 5.0),
            0.01,
        ),
        // A cylinder against a wall.
        (
            Obstacle::wall(50.0, 40.0, 60.0, 40.0),
            Obstacle::cylinder(55.0, 42.0, 2.0, 5.0),
            Obstacle::cylinder(55.0, 41.99, 2.0, 5.0),
            0.01,
        ),
        // A wall along a box's edge; then 0.01 cm inside it.
        (
            Obstacle::boxed(20.0, 60.0, 2.0, 2.0, 0.0, 5.0),
            Obstacle::wall(22.0, 55.0, 22.0, 65.0),
            Obstacle::wall(21.99, 55.0, 21.99, 65.0),
            0.01,
        ),
        // Walls: a T-junction; then one end 0.01 cm past the other's line.
        (
            Obstacle::wall(40.0, 60.0, 50.0, 60.0),
            Obstacle::wall(45.0, 60.0, 45.0, 70.0),
            Obstacle::wall(45.0, 59.99, 45.0, 70.0),
            0.01,
        ),
        // Walls along one line: end to end; then sharing 0.5 cm.
        (
            Obstacle::wall(5.0, 70.0, 10.0, 70.0),
            Obstacle::wall(10.0, 70.0, 15.0, 70.0),
            Obstacle::wall(9.5, 70.0, 15.0, 70.0),
            0.5,
        ),
    ];
    for (a, touching, overlapping, depth) in pairs {
        let free = Obstacle::cylinder(60.0, 20.0, 1.0, 5.0);
        assert!(
            layout(vec![free, a, touching]).is_ok(),
            "{a:?} and {touching:?}"
        );
        match layout(vec![free, a, overlapping]) {
            Err(LayoutError::Overlap {
                first: 1,
                second: 2,
                depth: d,
                ..
            }) => assert!((d - depth).abs() < 1e-3, "depth {d}, expected {depth}"),
            other => panic!("{a:?} and {overlapping:?}: {other:?}"),
        }
    }
    // Crossing walls.
    assert!(matches!(
        layout(vec![
            Obstacle::wall(10.0, 10.0, 20.0, 20.0),
            Obstacle::wall(10.0, 20.0, 20.0, 10.0)
        ]),
        Err(LayoutError::Overlap {
            first: 0,
            second: 1,
            ..
        })
    ));
}

#[test]
fn messages_name_the_obstacle_and_the_values() {
    let e = layout(vec![
        Obstacle::cylinder(10.0, 10.0, 1.0, 5.0),
        Obstacle::boxed(-3.0, 20.0, 2.0, 1.0, 0.0, 5.0),
    ])
    .unwrap_err();
    assert_eq!(
        e.to_string(),
        "obstacle 1 (box) spans x -5..-1, y 19..21 cm: wholly outside the arena [0, 74]²"
    );
    let e = layout(vec![
        Obstacle::cylinder(10.0, 10.0, 2.0, 5.0),
        Obstacle::cylinder(13.0, 10.0, 2.0, 5.0),
    ])
    .unwrap_err();
    assert_eq!(
        e.to_string(),
        "obstacles 0 (cylinder) and 1 (cylinder) overlap by 1 cm (touching is accepted, overlapping is not)"
    );
    let e = layout(vec![Obstacle::cylinder(10.0, 10.0, -2.0, 5.0)]).unwrap_err();
    assert_eq!(
        e.to_string(),
        "obstacle 0 (cylinder): radius is -2 cm, it must be positive"
    );
    let e = layout(vec![Obstacle::boxed(10.0, f32::NAN, 1.0, 1.0, 0.0, 5.0)]).unwrap_err();
    assert_eq!(
        e.to_string(),
        "obstacle 0 (box): centre's y is NaN, not a finite number"
    );
    let e: Box<dyn std::error::Error> = Box::new(LayoutError::NoFreePose { tries: 3 });
    assert!(e.to_string().contains("3 random tries"));
}

/// A 20 cm arena with a cylinder in the middle: free positions only near the
/// corners, at more than 3.7 cm from both walls and r + 3.7 from (10, 10). The grid's
/// corner point is 3.7 + 12.6/512 from each wall, √2·(10 − 3.7246) = 8.8745 from
/// the centre.
fn corner_pockets(radius: f32) -> Result<Layout, LayoutError> {
    Layout::new(20.0, vec![Obstacle::cylinder(10.0, 10.0, radius, 5.0)])
}

#[test]
fn no_free_start_pose_is_refused() {
    let layout = corner_pockets(5.1).unwrap();
    let p = layout.find_free_position().unwrap();
    assert!(layout.is_free(p));
    assert!((p - Point::new(10.0, 10.0)).norm() > 5.1 + BODY_RADIUS);
    match corner_pockets(5.3) {
        Err(LayoutError::NoFreeStart {
            grid_step,
            candidates,
        }) => {
            assert!((grid_step - 12.6 / 256.0).abs() < 1e-6);
            assert_eq!(candidates, 256 * 256 + 1);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn sampled_poses_on_a_crowded_layout_touch_nothing() {
    // A 4 × 4 grid of cylinders of radius 4, 15 cm apart, and two boxes.
    let mut obstacles: Vec<Obstacle> = (0..16)
        .map(|k| {
            Obstacle::cylinder(
                14.5 + 15.0 * (k % 4) as f32,
                14.5 + 15.0 * (k / 4) as f32,
                4.0,
                5.0,
            )
        })
        .collect();
    obstacles.push(Obstacle::boxed(22.0, 37.0, 2.0, 3.0, 0.3, 3.0));
    obstacles.push(Obstacle::boxed(52.0, 22.0, 3.0, 1.0, -1.0, 1.0));
    let layout = Layout::new(SIDE, obstacles.clone()).unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(42);
    for _ in 0..200 {
        let pose = layout.sample_free_pose(&mut rng, 1000).unwrap();
        let p = pose.position;
        assert!(p.x > BODY_RADIUS && p.y > BODY_RADIUS);
        assert!(p.x < SIDE - BODY_RADIUS && p.y < SIDE - BODY_RADIUS);
        for (k, o) in obstacles.iter().enumerate().take(16) {
            let Obstacle::Cylinder(c) = o else {
                unreachable!()
            };
            assert!(
                (p - c.centre).norm() > c.radius + BODY_RADIUS,
                "cylinder {k}: {p}"
            );
        }
        for o in &obstacles[16..] {
            assert!(o.distance_to(p) > BODY_RADIUS);
        }
        assert!(pose.heading > -core::f32::consts::PI && pose.heading <= core::f32::consts::PI);
    }
}

#[test]
fn sampling_gives_up_with_a_typed_error() {
    let layout = corner_pockets(5.1).unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    assert_eq!(
        layout.sample_free_pose(&mut rng, 20),
        Err(LayoutError::NoFreePose { tries: 20 })
    );
    assert_eq!(
        Layout::empty(SIDE).unwrap().sample_free_pose(&mut rng, 0),
        Err(LayoutError::NoFreePose { tries: 0 })
    );
}

#[test]
fn collisions_and_first_contact() {
    let layout = layout(vec![
        Obstacle::boxed(25.0, 20.0, 2.0, 2.0, 0.0, 5.0),
        Obstacle::wall(40.0, 5.0, 40.0, 35.0),
        Obstacle::cylinder(20.0, 50.0, 3.0, 1.0),
    ])
    .unwrap();
    // The box's west edge is at x = 23: the disc touches it with its centre at 19.3.
    assert!(layout.collides(Point::new(19.31, 20.0)));
    assert!(layout.is_free(Point::new(19.29, 20.0)));
    let t = layout
        .first_contact(Point::new(10.0, 20.0), Point::new(30.0, 20.0))
        .unwrap();
    assert!((t - 9.3 / 20.0).abs() < 1e-5, "{t}");
    let (stop, touched) = layout.move_until_contact(Point::new(10.0, 20.0), Point::new(30.0, 20.0));
    assert!(touched);
    assert!((stop - Point::new(19.3, 20.0)).norm() < 1e-4, "{stop}");
    assert!(((Point::new(30.0, 20.0) - stop).norm() - 10.7).abs() < 1e-4);
    assert_eq!(
        layout.move_until_contact(Point::new(10.0, 60.0), Point::new(30.0, 60.0)),
        (Point::new(30.0, 60.0), false)
    );
    // A thin wall crossed in one move: contact at x = 40 − 3.7.
    let t = layout
        .first_contact(Point::new(30.0, 30.0), Point::new(50.0, 30.0))
        .unwrap();
    assert!((t - 6.3 / 20.0).abs() < 1e-5, "{t}");
    // A low cylinder stops the robot too (heights are for the sensors only): heading
    // north-east at 45° from (10, 40) towards its centre, contact at 6.7 cm off.
    let from = Point::new(20.0 - 8.0 / SQRT_2, 50.0 - 8.0 / SQRT_2);
    let t = layout.first_contact(from, Point::new(20.0, 50.0)).unwrap();
    assert!((t * 8.0 - 1.3).abs() < 1e-4, "{t}");
    // The arena's own walls: from the centre east, contact at x = 74 − 3.7 = 70.3.
    let t = layout
        .first_contact(Point::new(50.0, 60.0), Point::new(80.0, 60.0))
        .unwrap();
    assert!((t * 30.0 - 20.3).abs() < 1e-4, "{t}");
    // Clear moves, a move that grazes the box's top (y = 22 + 3.7 + 0.01) and one
    // that starts in a collision.
    assert_eq!(
        layout.first_contact(Point::new(10.0, 60.0), Point::new(30.0, 60.0)),
        None
    );
    assert_eq!(
        layout.first_contact(Point::new(10.0, 25.71), Point::new(35.0, 25.71)),
        None
    );
    assert_eq!(
        layout.first_contact(Point::new(21.0, 20.0), Point::new(10.0, 20.0)),
        Some(0.0)
    );
    assert_eq!(
        layout.first_contact(Point::new(10.0, 60.0), Point::new(10.0, 60.0)),
        None
    );
}

#[test]
fn a_body_stopped_at_an_obstacle_can_leave_it() {
    let layout = layout(vec![
        Obstacle::boxed(30.0, 30.0, 3.0, 2.0, 0.5, 5.0),
        Obstacle::wall(10.0, 50.0, 30.0, 60.0),
        Obstacle::cylinder(55.0, 55.0, 2.0, 5.0),
    ])
    .unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
    let mut stops = 0;
    for _ in 0..300 {
        let from = layout.sample_free_pose(&mut rng, 1000).unwrap().position;
        let to = layout.sample_free_pose(&mut rng, 1000).unwrap().position;
        let Some(t) = layout.first_contact(from, to) else {
            // A clear move: the straight line touches nothing (checked on 200 points).
            for k in 0..=200 {
                let p = from + (to - from) * (k as f32 / 200.0);
                assert!(!layout.collides(p), "{from} -> {to} collides at {p}");
            }
            continue;
        };
        stops += 1;
        let contact = from + (to - from) * t;
        // At the contact the disc touches (to rounding) and has not collided before.
        let clearance = layout.clearance(contact);
        assert!(
            (clearance - BODY_RADIUS).abs() < 1e-3,
            "{from} -> {to}: {clearance}"
        );
        for k in 0..200 {
            let p = from + (contact - from) * (k as f32 / 200.0);
            assert!(layout.clearance(p) > BODY_RADIUS - 1e-3);
        }
        // Going on into the obstacle is refused at once; going back is free.
        assert_eq!(layout.first_contact(contact, to), Some(0.0));
        assert_eq!(
            layout.first_contact(contact, from),
            None,
            "{from} -> {to} at {t}"
        );
    }
    assert!(stops > 50, "{stops}");
}

fn solid() -> impl proptest::strategy::Strategy<Value = Obstacle> {
    use proptest::prelude::*;
    let at = 8.0_f32..32.0;
    prop_oneof![
        (
            at.clone(),
            at.clone(),
            0.2_f32..5.0,
            0.2_f32..5.0,
            -4.0_f32..4.0
        )
            .prop_map(|(x, y, hx, hy, angle)| Obstacle::boxed(x, y, hx, hy, angle, 5.0)),
        (at.clone(), at, 0.2_f32..5.0).prop_map(|(x, y, r)| Obstacle::cylinder(x, y, r, 5.0)),
    ]
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(400))]

    /// The overlap test against sampling the plane every 0.05 cm: two obstacles the
    /// layout accepts share no point 0.01 cm inside both; two it refuses come within
    /// 0.05 cm of a common point.
    #[test]
    fn overlap_agrees_with_sampling(a in solid(), b in solid()) {
        let (a_min, a_max) = a.bounds();
        let (b_min, b_max) = b.bounds();
        let (min, max) = (a_min.sup(&b_min), a_max.inf(&b_max));
        let samples = || {
            let nx = ((max.x - min.x) / 0.05).ceil().max(0.0) as usize;
            let ny = ((max.y - min.y) / 0.05).ceil().max(0.0) as usize;
            (0..=nx).flat_map(move |i| {
                (0..=ny).map(move |j| Point::new(min.x + 0.05 * i as f32, min.y + 0.05 * j as f32))
            })
        };
        match Layout::new(40.0, vec![a, b]) {
            Ok(_) => {
                if min.x <= max.x && min.y <= max.y {
                    let inside = |o: &Obstacle, p: Point| match *o {
                        Obstacle::Box(q) => {
                            let mut s = q;
                            s.half_extents -= ssrl_proximity::Vector::new(0.01, 0.01);
                            s.contains(p)
                        }
                        Obstacle::Cylinder(c) => (p - c.centre).norm() < c.radius - 0.01,
                        Obstacle::Wall(_) => false,
                    };
                    for p in samples() {
                        proptest::prop_assert!(!(inside(&a, p) && inside(&b, p)), "common point {}", p);
                    }
                }
            }
            Err(LayoutError::Overlap { depth, .. }) => {
                proptest::prop_assert!(depth > 0.0);
                proptest::prop_assert!(min.x <= max.x + 0.05 && min.y <= max.y + 0.05);
                let near = samples().any(|p| a.distance_to(p) < 0.05 && b.distance_to(p) < 0.05);
                proptest::prop_assert!(near, "refused with depth {} but no common point", depth);
            }
            Err(e) => proptest::prop_assert!(false, "{}", e),
        }
    }
}
