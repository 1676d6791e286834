//! The e-puck's linear camera: 60 pixels over a 60° field of view, mounted on the
//! front rim of the body, looking ahead (Enki's e-puck camera).
//!
//! Pixel i looks along −30° + i·60°/59 relative to the heading (pixel 0 on the
//! robot's right, as [`ssrl_nostd::paper::vision`] documents). A pixel shows a light when its
//! ray meets the light wall within that light's segment; anything else is the
//! neutral wall ([`Pixel::Background`]).
//!
//! The projection is analytic, in the light wall's frame (where the lights stand on
//! the north wall, see [`crate::geometry`]): the arena is convex and the camera inside
//! it, so a ray toward a point of that wall meets no other wall first; each light's
//! two end points give an interval of bearings, and the pixels whose bearings fall in
//! it are filled. That is two `atan2` per light and frame instead of 60 ray casts.
//!
//! Trigonometry comes from the pure-Rust `libm` crate, not the platform's C library,
//! so a seed gives the same bits on every machine (as in `ssrl-nostd`).

use std::f32::consts::PI;

use ssrl_nostd::paper::vision::{CAMERA_PIXELS, CameraLine, LightColour, Pixel};

use crate::geometry::{ArenaGeometry, Point, Pose, Vector, wrap_angle};

/// Half the field of view (Enki's e-puck camera: π/6).
pub const HALF_FIELD_OF_VIEW: f32 = PI / 6.0;
/// Angle between neighbouring pixels.
pub const PIXEL_SPACING: f32 = 2.0 * HALF_FIELD_OF_VIEW / (CAMERA_PIXELS as f32 - 1.0);

/// The bearing of pixel `i` relative to the heading (positive = to the left).
pub fn pixel_bearing(i: usize) -> f32 {
    -HALF_FIELD_OF_VIEW + i as f32 * PIXEL_SPACING
}

/// Where the camera sits for a body pose: on the rim, `radius` ahead of the centre.
pub fn camera_position(pose: &Pose, radius: f32) -> Point {
    let (sin, cos) = libm::sincosf(pose.heading);
    pose.position + Vector::new(cos, sin) * radius
}

/// The camera line seen from `pose`. `colours[p]` is the colour of the light at
/// position `p` (0 = leftmost, seen facing the light wall).
pub fn render(
    arena: &ArenaGeometry,
    colours: &[LightColour],
    pose: &Pose,
    radius: f32,
) -> CameraLine {
    let mut line = [Pixel::Background; CAMERA_PIXELS];
    let wall = arena.light_wall;
    let heading = wall.heading_in_wall_frame(pose.heading);
    // Every ray points away from the light wall: it is out of view (a third of all
    // headings; saves the atan2).
    if heading > -PI + HALF_FIELD_OF_VIEW && heading < -HALF_FIELD_OF_VIEW {
        return line;
    }
    let eye = wall.to_wall_frame(camera_position(pose, radius), arena.side);
    let height = arena.side - eye.y; // distance from the eye to the light wall, ≥ 0
    for (position, &colour) in colours.iter().enumerate().take(arena.light_count()) {
        let (left_end, right_end) = arena.light_span(position);
        // Facing the wall, its right end has the smaller bearing.
        let right = wrap_angle(libm::atan2f(height, right_end - eye.x) - heading);
        let left = wrap_angle(libm::atan2f(height, left_end - eye.x) - heading);
        if right <= left {
            fill_bearings(&mut line, right, left, Pixel::Light(colour));
        } else {
            // The interval runs through the robot's back (±π): two pieces.
            fill_bearings(&mut line, right, PI, Pixel::Light(colour));
            fill_bearings(&mut line, -PI, left, Pixel::Light(colour));
        }
    }
    line
}

/// Sets every pixel whose bearing lies in [`from`, `to`] to `pixel`.
fn fill_bearings(line: &mut CameraLine, from: f32, to: f32, pixel: Pixel) {
    let last = CAMERA_PIXELS as f32 - 1.0;
    let first = ((from + HALF_FIELD_OF_VIEW) / PIXEL_SPACING)
        .ceil()
        .max(0.0);
    let end = ((to + HALF_FIELD_OF_VIEW) / PIXEL_SPACING)
        .floor()
        .min(last);
    if first <= end {
        line[first as usize..=end as usize].fill(pixel);
    }
}

/// The camera's distance from the light wall at which a light straight ahead,
/// seen square on and centred, first fills all six regions and so counts as
/// reached: pixels 5 and 54 (each region's 5th pixel from the centre) must see it,
/// i.e. the light's half width must subtend at least |bearing of pixel 5|.
pub fn reach_distance(arena: &ArenaGeometry) -> f32 {
    use ssrl_nostd::paper::vision::{PIXELS_PER_REGION, REGION_THRESHOLD};
    let outermost_needed = PIXELS_PER_REGION - REGION_THRESHOLD; // pixel 5
    0.5 * arena.light_width / libm::tanf(-pixel_bearing(outermost_needed))
}
