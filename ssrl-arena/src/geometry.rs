//! The arena: a square of neutral walls with up to three lights along one of them.
//!
//! World frame: x to the east, y to the north, in centimetres, the origin in the
//! south-west corner; headings in radians, 0 = east, counter-clockwise positive.
//! Points and vectors are nalgebra's `Point2`/`Vector2`. The lights are segments of
//! the light wall (by default the north wall), centred at fractions of the side along
//! it (by default the quarter points: "three positions along one wall", paper §III-A,
//! evenly spaced so that no position is special but the middle one).
//!
//! Each wall has a *wall frame* in which it is the north wall: x along the wall (to
//! the right of a robot facing it), y towards it, the wall at y = side. The north
//! wall's frame is the world frame itself, so the default arena's numbers are the
//! world's, bit for bit; the camera and the figures work in the wall frame.

use serde::{Deserialize, Serialize};

/// A point of the arena plane, cm.
pub type Point = nalgebra::Point2<f32>;
/// A displacement in the arena plane, cm.
pub type Vector = nalgebra::Vector2<f32>;

/// Where the robot is and where it faces.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// The centre of the body.
    pub position: Point,
    /// Heading in radians, 0 = east, counter-clockwise positive, kept in (−π, π].
    pub heading: f32,
}

impl Default for Pose {
    fn default() -> Self {
        Pose {
            position: Point::origin(),
            heading: 0.0,
        }
    }
}

/// Wraps an angle into (−π, π].
pub fn wrap_angle(angle: f32) -> f32 {
    use std::f32::consts::{PI, TAU};
    // `%` is a call to `fmodf`; within (−2π, 2π) it returns its argument, so skip it
    // there (every heading of a step is) and keep the same bits.
    let mut a = if angle.abs() < TAU {
        angle
    } else {
        angle % TAU
    };
    if a > PI {
        a -= TAU;
    } else if a <= -PI {
        a += TAU;
    }
    a
}

/// The largest arena side accepted, cm.
pub const MAX_SIDE: f32 = 1000.0;
/// The narrowest light accepted, cm.
pub const MIN_LIGHT_WIDTH: f32 = 1.0;

/// The most lights an arena holds: one per colour the network tells apart.
pub const MAX_LIGHTS: usize = ssrl_nostd::paper::vision::COLOURS;

/// One of the arena's four walls.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Wall {
    /// y = side.
    North,
    /// x = side.
    East,
    /// y = 0.
    South,
    /// x = 0.
    West,
}

impl Wall {
    /// The direction a robot faces when it faces this wall, rad.
    pub fn facing(self) -> f32 {
        use std::f32::consts::{FRAC_PI_2, PI};
        match self {
            Wall::North => FRAC_PI_2,
            Wall::East => 0.0,
            Wall::South => -FRAC_PI_2,
            Wall::West => PI,
        }
    }

    /// The lower-case name used in the outputs.
    pub fn name(self) -> &'static str {
        match self {
            Wall::North => "north",
            Wall::East => "east",
            Wall::South => "south",
            Wall::West => "west",
        }
    }

    /// A world direction in this wall's frame: [`Wall::to_wall_frame`] without the
    /// translation.
    pub fn direction_to_wall_frame(self, v: Vector) -> Vector {
        match self {
            Wall::North => v,
            Wall::East => Vector::new(-v.y, v.x),
            Wall::South => Vector::new(-v.x, -v.y),
            Wall::West => Vector::new(v.y, -v.x),
        }
    }

    /// A world point in this wall's frame (only sign changes, swaps and `side − c`).
    pub fn to_wall_frame(self, p: Point, side: f32) -> Point {
        match self {
            Wall::North => p,
            Wall::East => Point::new(side - p.y, p.x),
            Wall::South => Point::new(side - p.x, side - p.y),
            Wall::West => Point::new(p.y, side - p.x),
        }
    }

    /// A point of this wall's frame in the world frame (the inverse).
    pub fn to_world_frame(self, p: Point, side: f32) -> Point {
        match self {
            Wall::North => p,
            Wall::East => Point::new(p.y, side - p.x),
            Wall::South => Point::new(side - p.x, side - p.y),
            Wall::West => Point::new(side - p.y, p.x),
        }
    }

    /// A world heading in this wall's frame, wrapped into (−π, π].
    pub fn heading_in_wall_frame(self, heading: f32) -> f32 {
        match self {
            Wall::North => heading,
            _ => wrap_angle(heading + std::f32::consts::FRAC_PI_2 - self.facing()),
        }
    }
}

/// One value per light, for one to [`MAX_LIGHTS`] lights: fixed-size, so the world
/// that holds it stays `Copy` and its defaults `const`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PerLight<T> {
    count: usize,
    items: [T; MAX_LIGHTS],
}

impl<T: Copy> PerLight<T> {
    /// One item per light, 1 to [`MAX_LIGHTS`] of them.
    pub fn new(items: &[T]) -> Result<PerLight<T>, crate::error::ArenaError> {
        let (Some(&first), true) = (items.first(), items.len() <= MAX_LIGHTS) else {
            return Err(crate::error::ArenaError::InvalidGeometry(
                "an arena holds one to three lights",
            ));
        };
        // Slots past `count` are never read; they hold copies of the first item.
        let mut list = PerLight {
            count: items.len(),
            items: [first; MAX_LIGHTS],
        };
        list.items[..items.len()].copy_from_slice(items);
        Ok(list)
    }
}

impl<T> PerLight<T> {
    /// One item for each of [`MAX_LIGHTS`] lights.
    pub const fn all(items: [T; MAX_LIGHTS]) -> PerLight<T> {
        PerLight {
            count: MAX_LIGHTS,
            items,
        }
    }

    /// The items, one per light.
    pub fn as_slice(&self) -> &[T] {
        &self.items[..self.count]
    }

    /// The number of lights.
    pub fn len(&self) -> usize {
        self.count
    }

    /// Always false: there is at least one light.
    pub fn is_empty(&self) -> bool {
        self.count == 0
    }
}

impl<T: Serialize> Serialize for PerLight<T> {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        self.as_slice().serialize(serializer)
    }
}

/// The paper's three lights at the quarter points of their wall, as fractions of the
/// side from the wall's left end (seen facing it; the north wall: west to east).
pub const QUARTER_POINTS: PerLight<f32> = PerLight::all([0.25, 0.5, 0.75]);

/// The arena's size and its lights' placement: the geometry the paper leaves open.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ArenaGeometry {
    /// Side of the square, cm.
    pub side: f32,
    /// Width of each light segment along its wall, cm.
    pub light_width: f32,
    /// The wall the lights stand on.
    pub light_wall: Wall,
    /// Each light's centre along that wall, as a fraction of the side from the wall's
    /// left end as a robot facing it sees it (the north wall: west to east).
    pub lights: PerLight<f32>,
}

impl ArenaGeometry {
    /// The calibrated arena: a 74 cm square, 6 cm lights at the quarter points of the
    /// north wall, at the 1/30 s control period of the calibrated body (`Body::CALIBRATED`).
    ///
    /// The side was chosen on the random control alone (the learner plays no part) by
    /// `sim-host calibrate --bisect-side 60,90 --trials 4000` (see
    /// `ssrl_lab::calibration::bisect_side`): target the paper's random-control mean
    /// 0.23, sides on a 0.5 cm grid (`ssrl_lab::calibration::SIDE_RESOLUTION`), each
    /// step 30 lifetimes × 4000 trials, master seed 1. The mean fell with the side on
    /// every evaluated point; the final bracket was 74 cm (0.2310) / 74.5 cm (0.2274)
    /// and 74 cm is the end nearer 0.23: at full length (30 × 4000) its random control
    /// averages 0.2310 (sd of lifetime means 0.0045), 85.6 % of trials reaching a light.
    /// The lights stay 6 cm wide (the calibration did not need to change them): a 6 cm
    /// light is reached (fills all six regions) from 6.4 cm away, square on.
    ///
    /// The first calibration, at a 0.1 s period, had chosen 120 cm; that world is
    /// still available as `--side 120 --time-step 0.1`.
    pub const CALIBRATED: ArenaGeometry = ArenaGeometry {
        side: 74.0,
        light_width: 6.0,
        light_wall: Wall::North,
        lights: QUARTER_POINTS,
    };

    /// The number of lights.
    pub fn light_count(&self) -> usize {
        self.lights.len()
    }

    /// The centre of light `position` (0 = leftmost seen facing the wall) in the
    /// light wall's frame: x along the wall, y = side.
    pub fn light_centre_in_wall_frame(&self, position: usize) -> Point {
        let along = self.lights.as_slice().get(position).copied().unwrap_or(0.5);
        Point::new(self.side * along, self.side)
    }

    /// The centre of light `position`, in the world frame.
    pub fn light_centre(&self, position: usize) -> Point {
        self.light_wall
            .to_world_frame(self.light_centre_in_wall_frame(position), self.side)
    }

    /// The left and right ends (x in the wall frame) of light `position`.
    pub fn light_span(&self, position: usize) -> (f32, f32) {
        let centre = self.light_centre_in_wall_frame(position).x;
        let half = 0.5 * self.light_width;
        (centre - half, centre + half)
    }

    /// The centre of the arena, where every trial starts.
    pub fn centre(&self) -> Point {
        Point::new(0.5 * self.side, 0.5 * self.side)
    }

    /// Checks that the arena holds the robot and that the lights neither overlap nor
    /// leave the wall.
    pub fn validate(&self, body_radius: f32) -> Result<(), crate::error::ArenaError> {
        let invalid = |why| Err(crate::error::ArenaError::InvalidGeometry(why));
        if !(self.side.is_finite() && self.side > 4.0 * body_radius) {
            return invalid("arena side must exceed four body radii");
        }
        if self.side > MAX_SIDE {
            return invalid(
                "arena side must be at most 1000 cm (10 m): an e-puck's camera sees nothing across more",
            );
        }
        if !(self.light_width.is_finite() && self.light_width >= MIN_LIGHT_WIDTH) {
            return invalid("light width must be at least 1 cm: a thinner light is never reached");
        }
        if !self
            .lights
            .as_slice()
            .iter()
            .all(|a| a.is_finite() && *a > 0.0 && *a < 1.0)
        {
            return invalid("light positions are fractions of the side, strictly inside (0, 1)");
        }
        if self.lights.as_slice().windows(2).any(|w| w[0] >= w[1]) {
            return invalid("light positions must increase along the wall");
        }
        let spans: Vec<(f32, f32)> = (0..self.light_count())
            .map(|p| self.light_span(p))
            .collect();
        if spans.iter().any(|&(l, r)| l <= 0.0 || r >= self.side) {
            return invalid("every light must lie inside its wall, clear of the corners");
        }
        if spans.windows(2).any(|w| w[0].1 >= w[1].0) {
            return invalid("lights may not touch or overlap");
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use std::f32::consts::{PI, TAU};

    use super::*;

    /// [`wrap_angle`] as it was, `fmodf` on every call.
    fn wrapped_by_fmod(angle: f32) -> f32 {
        let mut a = angle % TAU;
        if a > PI {
            a -= TAU;
        } else if a <= -PI {
            a += TAU;
        }
        a
    }

    #[test]
    fn wrap_angle_skips_fmod_with_the_same_bits() {
        let mut angles = vec![f32::NAN, f32::INFINITY, -f32::INFINITY, 0.0, -0.0, 1e-30];
        for edge in [PI, TAU, 2.0 * TAU, 100.0 * TAU] {
            for x in [edge, -edge] {
                angles.extend([x, x.next_up(), x.next_down()]);
            }
        }
        angles.extend((-20_000..=20_000).map(|k| k as f32 * 1.0e-3));
        for angle in angles {
            let (fast, slow) = (wrap_angle(angle), wrapped_by_fmod(angle));
            assert!(
                fast.to_bits() == slow.to_bits() || (fast.is_nan() && slow.is_nan()),
                "{angle}: {fast} against {slow}"
            );
        }
    }
}
