//! The camera: what a light straight ahead, to the left or to the right looks like,
//! and the distance at which a light counts as reached.

use std::f32::consts::FRAC_PI_2;

use ssrl_arena::body::BODY_RADIUS;
use ssrl_arena::camera::{self, pixel_bearing, reach_distance};
use ssrl_arena::geometry::{ArenaGeometry, Point, Pose};
use ssrl_nostd::paper::vision::{self, CAMERA_PIXELS, LightColour, Pixel};

const ARENA: ArenaGeometry = ArenaGeometry::CALIBRATED;
/// West, middle, east.
const COLOURS: [LightColour; 3] = [LightColour::Red, LightColour::Green, LightColour::Blue];

fn line_at(pose: Pose) -> [Pixel; CAMERA_PIXELS] {
    camera::render(&ARENA, &COLOURS, &pose, BODY_RADIUS)
}

/// Facing north, centred on the middle light, camera `distance` from the wall.
fn facing_middle(distance: f32) -> Pose {
    Pose {
        position: Point::new(ARENA.light_centre(1).x, ARENA.side - distance - BODY_RADIUS),
        heading: FRAC_PI_2,
    }
}

fn lit(line: &[Pixel; CAMERA_PIXELS], colour: LightColour) -> Vec<usize> {
    (0..CAMERA_PIXELS)
        .filter(|&i| line[i] == Pixel::Light(colour))
        .collect()
}

#[test]
fn pixel_bearings_span_the_field_of_view_right_to_left() {
    assert!((pixel_bearing(0) + 30f32.to_radians()).abs() < 1e-6);
    assert!((pixel_bearing(59) - 30f32.to_radians()).abs() < 1e-6);
    assert!(pixel_bearing(10) < pixel_bearing(11));
}

#[test]
fn a_light_ahead_fills_the_centre_regions() {
    // Half the light's width subtends 10°, so it covers about pixels 20–39: the
    // near-left and near-right regions (2 and 3), nothing else.
    let distance = 0.5 * ARENA.light_width / 10f32.to_radians().tan();
    let line = line_at(facing_middle(distance));
    let green = lit(&line, LightColour::Green);
    assert!(!green.is_empty());
    let (first, last) = (green[0], *green.last().unwrap());
    assert_eq!(
        first + last,
        CAMERA_PIXELS - 1,
        "symmetric about the centre: {green:?}"
    );
    assert!((19..=21).contains(&first), "{green:?}");
    let inputs = vision::encode(&line);
    for region in 0..vision::REGIONS {
        let expected = region == 2 || region == 3;
        assert_eq!(
            inputs.contains(vision::input_index(LightColour::Green, region)),
            expected,
            "region {region}"
        );
    }
    assert_eq!(vision::reached_light(inputs), None);
}

#[test]
fn left_and_right_follow_the_pixel_order() {
    // From the arena's centre facing north, the west light is to the robot's left
    // (high pixel indices, region 0 = far left) and the east light to its right.
    let pose = Pose {
        position: ARENA.centre(),
        heading: FRAC_PI_2,
    };
    let line = line_at(pose);
    let (west, middle, east) = (
        lit(&line, COLOURS[0]),
        lit(&line, COLOURS[1]),
        lit(&line, COLOURS[2]),
    );
    assert!(!west.is_empty() && !middle.is_empty() && !east.is_empty());
    assert!(
        west.iter().all(|&i| i >= 50),
        "west light on the left: {west:?}"
    );
    assert!(
        east.iter().all(|&i| i <= 9),
        "east light on the right: {east:?}"
    );
    assert!(middle.iter().all(|&i| (25..=34).contains(&i)), "{middle:?}");
    // Turning left (counter-clockwise) moves what the camera sees to the right.
    let turned = line_at(Pose {
        heading: FRAC_PI_2 + 0.1,
        ..pose
    });
    let moved = lit(&turned, COLOURS[1]);
    assert!(moved[0] < middle[0], "{moved:?} vs {middle:?}");
}

#[test]
fn facing_away_from_the_lights_sees_only_wall() {
    let line = line_at(Pose {
        position: ARENA.centre(),
        heading: -FRAC_PI_2,
    });
    assert!(line.iter().all(|&p| p == Pixel::Background));
}

#[test]
fn reached_fires_at_the_documented_distance() {
    let d = reach_distance(&ARENA);
    // Pixel 5's bearing is −30° + 5·60°/59; the light's half width must subtend it.
    let expected = 0.5 * ARENA.light_width / (30f32 - 5.0 * 60.0 / 59.0).to_radians().tan();
    assert!((d - expected).abs() < 1e-4, "{d} vs {expected}");
    let near = vision::encode(&line_at(facing_middle(d - 0.01)));
    let far = vision::encode(&line_at(facing_middle(d + 0.01)));
    assert_eq!(vision::reached_light(near), Some(LightColour::Green));
    assert_eq!(vision::reached_light(far), None);
}

#[test]
fn a_light_seen_at_an_angle_from_close_by_is_not_reached() {
    // Right under the west light but facing along the wall to the east: the light
    // is beside the camera, not ahead of it.
    let pose = Pose {
        position: Point::new(ARENA.light_centre(0).x, ARENA.side - BODY_RADIUS),
        heading: 0.0,
    };
    let inputs = vision::encode(&line_at(pose));
    assert_eq!(vision::reached_light(inputs), None);
}
