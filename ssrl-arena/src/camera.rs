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
//! it are filled. That is at most two `atan2` per light and frame instead of 60 ray
//! casts, and mostly fewer: an end point outside the field of view is sorted to its
//! side by two cross products with the field's edge directions, and needs no bearing
//! (a light past one edge is skipped whole; an end past its own edge fills to the
//! line's end). In the default run that took `atan2` from 23 % of the run's CPU time
//! to 8 % (perf), with every line bit for bit the same (the tests hold the camera to
//! the full projection on about a million poses).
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
    on_rim(pose, Vector::new(cos, sin), radius)
}

/// The camera's position for a pose whose heading points along `forward`.
fn on_rim(pose: &Pose, forward: Vector, radius: f32) -> Point {
    pose.position + forward * radius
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
    let (sin, cos) = libm::sincosf(pose.heading);
    let forward = Vector::new(cos, sin);
    let eye = wall.to_wall_frame(on_rim(pose, forward, radius), arena.side);
    let edges = FieldEdges::around(wall.direction_to_wall_frame(forward));
    let height = arena.side - eye.y; // distance from the eye to the light wall, ≥ 0
    for (position, &colour) in colours.iter().enumerate().take(arena.light_count()) {
        let (left_end, right_end) = arena.light_span(position);
        let (to_right, to_left) = (
            Vector::new(right_end - eye.x, height),
            Vector::new(left_end - eye.x, height),
        );
        let (right_side, left_side) = (edges.side_of(to_right), edges.side_of(to_left));
        // Seen from the eye a light spans less than π, from its right end counter-
        // clockwise to its left end: starting past the field's left edge, or ending
        // before its right edge, it misses the field.
        if right_side == Side::Left || left_side == Side::Right {
            continue;
        }
        // Facing the wall, its right end has the smaller bearing. An end past the
        // edge on its own side fills to the line's end whatever its bearing, as ∓π
        // does (both pieces of the wrapped case below included): no atan2 for it.
        let right = match right_side {
            Side::Right => -PI,
            _ => wrap_angle(libm::atan2f(height, to_right.x) - heading),
        };
        let left = match left_side {
            Side::Left => PI,
            _ => wrap_angle(libm::atan2f(height, to_left.x) - heading),
        };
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

/// How far past the half field of view [`FieldEdges`] draws its edges, rad: 0.056
/// of a pixel's spacing, against bearings exact to about 10⁻⁶ rad, so that a
/// direction sorted past an edge is past the field for the exact bearing too.
const EDGE_MARGIN: f32 = 1e-3;
// Well inside a pixel's spacing, so the widened field loses no pixel's bearing.
const _: () = assert!(EDGE_MARGIN > 0.0 && EDGE_MARGIN < 0.1 * PIXEL_SPACING);
/// cos and sin of [`HALF_FIELD_OF_VIEW`] + [`EDGE_MARGIN`] (checked against `libm`
/// in the tests; any value within 10⁻⁵ of these would do).
const EDGE_COS: f32 = 0.865_525;
const EDGE_SIN: f32 = 0.500_865_8;

/// Where a direction lies from the field of view, widened by [`EDGE_MARGIN`].
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Side {
    /// Counter-clockwise past the left edge, less than π − the field from it.
    Left,
    /// Clockwise past the right edge, less than π − the field from it.
    Right,
    /// Inside the widened field, or behind the robot: its bearing is computed.
    Other,
}

/// The widened field of view's two edge directions: the sign of a cross product
/// sorts a direction to one side without its `atan2` (the camera's main cost).
struct FieldEdges {
    left: Vector,
    right: Vector,
}

impl FieldEdges {
    fn around(forward: Vector) -> FieldEdges {
        let (c, s) = (EDGE_COS, EDGE_SIN);
        FieldEdges {
            left: Vector::new(c * forward.x - s * forward.y, s * forward.x + c * forward.y),
            right: Vector::new(c * forward.x + s * forward.y, c * forward.y - s * forward.x),
        }
    }

    fn side_of(&self, direction: Vector) -> Side {
        // Counter-clockwise (> 0) of the left edge and of the right one: (A, π − A)
        // from the heading, A the widened half field; clockwise of both: (A − π, −A).
        let (of_left, of_right) = (self.left.perp(&direction), self.right.perp(&direction));
        if of_left > 0.0 && of_right > 0.0 {
            Side::Left
        } else if of_left < 0.0 && of_right < 0.0 {
            Side::Right
        } else {
            Side::Other
        }
    }
}

/// Sets every pixel whose bearing lies in [`from`, `to`] to `pixel`.
fn fill_bearings(line: &mut CameraLine, from: f32, to: f32, pixel: Pixel) {
    let first = ceil_at_least_zero((from + HALF_FIELD_OF_VIEW) / PIXEL_SPACING);
    let end = floor_at_most((to + HALF_FIELD_OF_VIEW) / PIXEL_SPACING, CAMERA_PIXELS - 1);
    if let (Some(first), Some(end)) = (first, end)
        && first <= end
    {
        line[first..=end].fill(pixel);
    }
}

/// ⌈x⌉ if it is at most [`CAMERA_PIXELS`] (so an index or one past), 0 if it is
/// below 0 or `x` is NaN, `None` beyond: `f32::ceil` without a call to `ceilf`,
/// which is what it is on x86-64 without SSE4.1.
fn ceil_at_least_zero(x: f32) -> Option<usize> {
    if x.is_nan() || x <= 0.0 {
        return Some(0);
    }
    if x > CAMERA_PIXELS as f32 {
        return None;
    }
    let whole = x as usize; // ⌊x⌋, exact: 0 < x ≤ 60
    Some(if (whole as f32) < x { whole + 1 } else { whole })
}

/// min(⌊x⌋, `last`), `last` if `x` is NaN, `None` if it is below 0.
fn floor_at_most(x: f32, last: usize) -> Option<usize> {
    if x.is_nan() || x >= last as f32 {
        return Some(last);
    }
    if x < 0.0 {
        return None;
    }
    Some(x as usize) // ⌊x⌋, exact: 0 ≤ x < last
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

#[cfg(test)]
mod tests {
    use rand_core::Rng;
    use ssrl_nostd::gaussian::uniform_in;
    use ssrl_nostd::{DefaultRng, TrialRng};

    use super::*;
    use crate::geometry::{PerLight, Wall};

    /// The camera as it was before the culling: two `atan2` for every light, and
    /// `f32::ceil`/`floor` for the pixel bounds. [`render`] must give its lines
    /// exactly.
    fn reference(
        arena: &ArenaGeometry,
        colours: &[LightColour],
        pose: &Pose,
        radius: f32,
    ) -> CameraLine {
        let mut line = [Pixel::Background; CAMERA_PIXELS];
        let wall = arena.light_wall;
        let heading = wall.heading_in_wall_frame(pose.heading);
        if heading > -PI + HALF_FIELD_OF_VIEW && heading < -HALF_FIELD_OF_VIEW {
            return line;
        }
        let eye = wall.to_wall_frame(camera_position(pose, radius), arena.side);
        let height = arena.side - eye.y;
        let fill = |line: &mut CameraLine, from: f32, to: f32, pixel| {
            let first = ((from + HALF_FIELD_OF_VIEW) / PIXEL_SPACING)
                .ceil()
                .max(0.0);
            let end = ((to + HALF_FIELD_OF_VIEW) / PIXEL_SPACING)
                .floor()
                .min(CAMERA_PIXELS as f32 - 1.0);
            if first <= end {
                line[first as usize..=end as usize].fill(pixel);
            }
        };
        for (position, &colour) in colours.iter().enumerate().take(arena.light_count()) {
            let (left_end, right_end) = arena.light_span(position);
            let right = wrap_angle(libm::atan2f(height, right_end - eye.x) - heading);
            let left = wrap_angle(libm::atan2f(height, left_end - eye.x) - heading);
            if right <= left {
                fill(&mut line, right, left, Pixel::Light(colour));
            } else {
                fill(&mut line, right, PI, Pixel::Light(colour));
                fill(&mut line, -PI, left, Pixel::Light(colour));
            }
        }
        line
    }

    const COLOURS: [LightColour; 3] = [LightColour::Red, LightColour::Green, LightColour::Blue];

    /// Arenas small and large, narrow and wide lights (one wider than the field of
    /// view seen from close by), lights in corners, on every wall.
    fn arenas() -> Vec<ArenaGeometry> {
        let mut arenas = Vec::new();
        for wall in [Wall::North, Wall::East, Wall::South, Wall::West] {
            for (side, width, lights) in [
                (74.0, 6.0, &[0.25, 0.5, 0.75][..]),
                (20.0, 1.0, &[0.05, 0.5, 0.95][..]),
                (120.0, 40.0, &[0.2, 0.8][..]),
                (1000.0, 2.0, &[0.5][..]),
            ] {
                arenas.push(ArenaGeometry {
                    side,
                    light_width: width,
                    light_wall: wall,
                    lights: PerLight::new(lights).unwrap(),
                });
            }
        }
        arenas
    }

    #[test]
    fn culled_camera_gives_the_full_projections_lines_bit_for_bit() {
        let radius = crate::body::BODY_RADIUS;
        let mut rng = DefaultRng::stream(0x00ca_4e4a, 0);
        let mut lit = 0usize;
        for arena in arenas() {
            let (low, high) = (radius, arena.side - radius);
            for case in 0..60_000 {
                // A third of the poses pressed against a wall, where the eye can
                // touch the light wall and a light can span more than the field.
                let coordinate = |rng: &mut DefaultRng| match rng.next_u32() % 6 {
                    0 => low,
                    1 => high,
                    _ => uniform_in(rng, low, high),
                };
                let position = Point::new(coordinate(&mut rng), coordinate(&mut rng));
                // Every tenth heading sits on a field edge or a pixel's bearing.
                let heading = if case % 10 == 0 {
                    let k = (rng.next_u32() % 64) as f32;
                    wrap_angle(arena.light_wall.facing() + pixel_bearing(0) + k * PIXEL_SPACING)
                } else {
                    uniform_in(&mut rng, -PI, PI)
                };
                let pose = Pose { position, heading };
                let line = render(&arena, &COLOURS, &pose, radius);
                assert_eq!(
                    line,
                    reference(&arena, &COLOURS, &pose, radius),
                    "{arena:?} {pose:?}"
                );
                lit += usize::from(line.iter().any(|&p| p != Pixel::Background));
            }
        }
        // The poses test the projection, not only the empty line.
        assert!(lit > 200_000, "{lit} lines with a light");
    }

    #[test]
    fn pixel_bounds_equal_ceil_and_floor() {
        let last = CAMERA_PIXELS - 1;
        let mut values = vec![f32::NAN, -f32::INFINITY, f32::INFINITY, -0.0, 0.0, 1e-30];
        for k in -80..=80 {
            let k = k as f32;
            values.extend([k, k.next_up(), k.next_down(), k + 0.5]);
        }
        for x in values {
            let ceil = x.ceil().max(0.0);
            let floor = x.floor().min(last as f32);
            let expected_first = (ceil <= last as f32 + 1.0).then_some(ceil as usize);
            let expected_first = if x.is_nan() { Some(0) } else { expected_first };
            assert_eq!(ceil_at_least_zero(x), expected_first, "ceil {x}");
            let expected_end = (floor >= 0.0 || x.is_nan()).then(|| floor.max(0.0) as usize);
            assert_eq!(floor_at_most(x, last), expected_end, "floor {x}");
        }
    }

    #[test]
    fn edge_directions_are_the_widened_half_field() {
        let angle = HALF_FIELD_OF_VIEW + EDGE_MARGIN;
        assert!((EDGE_COS - libm::cosf(angle)).abs() < 1e-6);
        assert!((EDGE_SIN - libm::sinf(angle)).abs() < 1e-6);
    }
}
