//! The e-puck's linear camera: 60 pixels over a 60° field of view, mounted on the
//! front rim of the body, looking ahead (Enki's e-puck camera).
//!
//! Pixel i looks along −30° + i·60°/59 relative to the heading (pixel 0 on the
//! robot's right, as [`ssrl_nostd::vision`] documents). A pixel shows a light when its
//! ray meets the north wall within that light's segment; anything else is the
//! neutral wall ([`Pixel::Background`]).
//!
//! The projection is analytic: the arena is convex and the camera inside it, so a ray
//! toward a point of the north wall meets no other wall first; each light's two end
//! points give an interval of bearings, and the pixels whose bearings fall in it are
//! filled. That is six `atan2` per frame instead of 60 ray casts.
//!
//! Trigonometry comes from the pure-Rust `libm` crate, not the platform's C library,
//! so a seed gives the same bits on every machine (as in `ssrl-nostd`).

use std::f32::consts::PI;

use ssrl_nostd::vision::{CAMERA_PIXELS, CameraLine, LightColour, Pixel};

use crate::geometry::{ArenaGeometry, LIGHT_POSITIONS, Pose, Vec2, wrap_angle};

/// Half the field of view (Enki's e-puck camera: π/6).
pub const HALF_FIELD_OF_VIEW: f32 = PI / 6.0;
/// Angle between neighbouring pixels.
pub const PIXEL_SPACING: f32 = 2.0 * HALF_FIELD_OF_VIEW / (CAMERA_PIXELS as f32 - 1.0);

/// The bearing of pixel `i` relative to the heading (positive = to the left).
pub fn pixel_bearing(i: usize) -> f32 {
    -HALF_FIELD_OF_VIEW + i as f32 * PIXEL_SPACING
}

/// Where the camera sits for a body pose: on the rim, `radius` ahead of the centre.
pub fn camera_position(pose: &Pose, radius: f32) -> Vec2 {
    let (sin, cos) = libm::sincosf(pose.heading);
    Vec2::new(
        pose.position.x + radius * cos,
        pose.position.y + radius * sin,
    )
}

/// Fills `line` with what the camera at `pose` sees. `colours[p]` is the colour of
/// the light at position `p` (0 = west).
pub fn render(
    arena: &ArenaGeometry,
    colours: &[LightColour; LIGHT_POSITIONS],
    pose: &Pose,
    radius: f32,
    line: &mut CameraLine,
) {
    line.fill(Pixel::Background);
    // Every ray points strictly south: the light wall, north of the camera, is out of
    // view (a third of all headings; saves the six atan2).
    if pose.heading > -PI + HALF_FIELD_OF_VIEW && pose.heading < -HALF_FIELD_OF_VIEW {
        return;
    }
    let eye = camera_position(pose, radius);
    let height = arena.side - eye.y; // distance from the eye to the light wall, ≥ 0
    for (position, &colour) in colours.iter().enumerate() {
        let (west, east) = arena.light_span(position);
        // Facing north, the east end is on the right: its bearing is the smaller one.
        let right = wrap_angle(libm::atan2f(height, east - eye.x) - pose.heading);
        let left = wrap_angle(libm::atan2f(height, west - eye.x) - pose.heading);
        if right <= left {
            fill_bearings(line, right, left, Pixel::Light(colour));
        } else {
            // The interval runs through the robot's back (±π): two pieces.
            fill_bearings(line, right, PI, Pixel::Light(colour));
            fill_bearings(line, -PI, left, Pixel::Light(colour));
        }
    }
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
    use ssrl_nostd::vision::{PIXELS_PER_REGION, REGION_THRESHOLD};
    let outermost_needed = PIXELS_PER_REGION - REGION_THRESHOLD; // pixel 5
    0.5 * arena.light_width / libm::tanf(-pixel_bearing(outermost_needed))
}
