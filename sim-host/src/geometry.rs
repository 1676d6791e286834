//! The arena: a square of neutral walls with three lights along its north wall.
//!
//! World frame: x to the east, y to the north, in centimetres, the origin in the
//! south-west corner; headings in radians, 0 = east, counter-clockwise positive.
//! The lights are wall segments of the north wall (y = `side`), centred at the
//! quarter points x = side/4, side/2, 3·side/4 ("three positions along one wall",
//! paper §III-A, evenly spaced so that no position is special but the middle one).

use serde::Serialize;

/// A point or a vector in the arena plane, in centimetres.
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize)]
pub struct Vec2 {
    /// East.
    pub x: f32,
    /// North.
    pub y: f32,
}

impl Vec2 {
    /// A vector from its components.
    pub const fn new(x: f32, y: f32) -> Vec2 {
        Vec2 { x, y }
    }
}

/// Where the robot is and where it faces.
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize)]
pub struct Pose {
    /// The centre of the body.
    pub position: Vec2,
    /// Heading in radians, 0 = east, counter-clockwise positive, kept in (−π, π].
    pub heading: f32,
}

/// Wraps an angle into (−π, π].
pub fn wrap_angle(angle: f32) -> f32 {
    use std::f32::consts::{PI, TAU};
    let mut a = angle % TAU;
    if a > PI {
        a -= TAU;
    } else if a <= -PI {
        a += TAU;
    }
    a
}

/// Number of light positions along the light wall.
pub const LIGHT_POSITIONS: usize = 3;

/// The arena's size and its lights' placement: the geometry the paper leaves open.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ArenaGeometry {
    /// Side of the square, cm.
    pub side: f32,
    /// Width of each light segment along the north wall, cm.
    pub light_width: f32,
}

impl ArenaGeometry {
    /// The calibrated arena: 120 cm square, 6 cm lights (with the 0.1 s control
    /// period of [`crate::body::Body::CALIBRATED`]). Chosen by the sweep of
    /// [`crate::calibration`] as the point nearest the paper's random-control mean
    /// (0.23) among those with a 10 Hz control period, the usual e-puck rate: its
    /// random control averaged 0.229 (30 lifetimes × 100 trials, seed 1), and 83 % of
    /// its trials reached a light. A 6 cm light is reached (fills all six regions)
    /// from 6.4 cm away, square on; a 120 cm square is a common e-puck arena.
    pub const CALIBRATED: ArenaGeometry = ArenaGeometry {
        side: 120.0,
        light_width: 6.0,
    };

    /// The x coordinate of the centre of light position `position` (0 = west).
    pub fn light_centre_x(&self, position: usize) -> f32 {
        self.side * (position as f32 + 1.0) / (LIGHT_POSITIONS as f32 + 1.0)
    }

    /// The west and east ends of light position `position` on the north wall.
    pub fn light_span(&self, position: usize) -> (f32, f32) {
        let centre = self.light_centre_x(position);
        let half = 0.5 * self.light_width;
        (centre - half, centre + half)
    }

    /// The centre of the arena, where every trial starts.
    pub fn centre(&self) -> Vec2 {
        Vec2::new(0.5 * self.side, 0.5 * self.side)
    }

    /// Checks that the arena holds the robot and that the lights neither overlap nor
    /// leave the wall.
    pub fn validate(&self, body_radius: f32) -> Result<(), crate::SimError> {
        let spacing = self.side / (LIGHT_POSITIONS as f32 + 1.0);
        if !(self.side.is_finite() && self.side > 4.0 * body_radius) {
            return Err(crate::SimError::InvalidGeometry(
                "arena side must exceed four body radii",
            ));
        }
        if !(self.light_width.is_finite() && self.light_width > 0.0 && self.light_width < spacing) {
            return Err(crate::SimError::InvalidGeometry(
                "light width must be positive and below side/4 (lights may not touch)",
            ));
        }
        Ok(())
    }
}
