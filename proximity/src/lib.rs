//! The e-puck's eight infrared (IR) proximity sensors and the arena's obstacles, as
//! the Enki simulator models them.
//!
//! # What it is for
//!
//! The host-side arena simulator (`sim-host`) will gain obstacles and the robot's
//! proximity sensors (the project's "second task"). This crate is that piece on its
//! own, so that it can be checked against Enki before it is moved into the arena
//! crate: obstacles and their validation, a random free start pose, exact ray
//! casting, the sensors' readings with Enki's noise, and the disc-against-obstacle
//! collision test.
//!
//! # The Enki sources it follows
//!
//! enki-community/enki at commit `bb486bfb1ea6c038b3eaad847dda91abe363cc5d`
//! (2021-10-07); every constant and rule cites its file and line:
//!
//! * `enki/robots/e-puck/EPuck.cpp` lines 84–91: the eight sensors' placement,
//!   height, range, response parameters and noise;
//! * `enki/interactions/IRSensor.cpp` and `IRSensor.h`: the three rays, the response
//!   function, the rays' combination, the noise and the walls;
//! * `enki/PhysicalEngine.cpp` lines 1044–1113 (`World::step`): the order of a step
//!   (collide and move, then sense);
//! * `enki/Random.h` lines 103–123: the polar method for the Gaussian draw.
//!
//! # Conventions
//!
//! The arena's (`sim-host/src/geometry.rs`): world frame x east, y north, in cm, the
//! origin in the arena's south-west corner, the arena `[0, side]²`; headings in
//! radians, 0 = east, counter-clockwise positive. The robot frame is Enki's: x
//! forward, y to the left. [`Pose`] has the arena's fields, so that moving this crate
//! into the arena is a type swap.
//!
//! # What it may not depend on
//!
//! Only `nalgebra`, `rand_core` and `libm`: not `sim-host`, nor the lab, CLI or
//! firmware crates, nor serde (the obstacles are plain data for now).

pub mod layout;
pub mod obstacle;
pub mod random;
pub mod response;
pub mod sensor;

/// A point of the arena plane, cm (as `sim-host`'s `geometry::Point`).
pub type Point = nalgebra::Point2<f32>;
/// A displacement in the arena plane, cm (as `sim-host`'s `geometry::Vector`).
pub type Vector = nalgebra::Vector2<f32>;

/// The e-puck's body radius, cm: Enki's `setCylindric(3.7, 4.7, 152)`
/// (`EPuck.cpp:128`), `sim-host`'s `body::BODY_RADIUS`.
pub const BODY_RADIUS: f32 = 3.7;

/// Where the robot is and where it faces: the same fields as `sim-host`'s
/// `geometry::Pose`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// The centre of the body.
    pub position: Point,
    /// Heading in radians, 0 = east, counter-clockwise positive.
    pub heading: f32,
}

impl Pose {
    /// A pose at `(x, y)` facing `heading`.
    pub fn new(x: f32, y: f32, heading: f32) -> Pose {
        Pose {
            position: Point::new(x, y),
            heading,
        }
    }
}

pub use layout::{Layout, LayoutError};
pub use obstacle::{BoxObstacle, Cylinder, Obstacle, Ray, Segment};
pub use sensor::{EPUCK_IR, IrSensor, ProximitySensors, SENSOR_COUNT};
