//! The e-puck's eight infrared (IR) proximity sensors and the arena's obstacles, as
//! the Enki simulator models them.
//!
//! # What it is for
//!
//! The arena's sensor for the project's second task (obstacle avoidance): obstacles
//! and their validation, a random free start pose, exact ray casting, the e-puck's
//! eight proximity readings with Enki's noise, and the disc-against-obstacle collision
//! test — a piece of its own, as Enki keeps its sensors apart from its world, checked
//! against Enki here. `ssrl-arena`'s obstacle world (`ObstacleWorld`) is built on it;
//! the second task's experiment and link are still to come.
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
//! # The pieces
//!
//! * [`response`]: the constants and the response `F(x)` of one ray;
//! * [`obstacle`]: wall segments, rotated boxes and cylinders, exact `f32` ray
//!   casting against them;
//! * [`layout`]: the square arena and its obstacles, validated ([`LayoutError`]);
//!   free start poses; the robot's collisions and the first contact of a move;
//! * [`sensor`]: the eight sensors' placement ([`EPUCK_IR`]) and their readings
//!   ([`ProximitySensors`]);
//! * [`random`]: a uniform draw and the polar-method standard normal.
//!
//! ```
//! use rand_core::SeedableRng;
//! use ssrl_proximity::{Layout, Obstacle, Pose, ProximitySensors};
//!
//! let layout = Layout::new(74.0, vec![Obstacle::cylinder(50.0, 37.0, 2.0, 5.0)])?;
//! let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
//! let pose = layout.sample_free_pose(&mut rng, 1000)?;
//! let raw = ProximitySensors::EPUCK.read(pose, &layout, &mut rng); // [0, 3731]
//! assert!(raw.iter().all(|r| (0.0..=3731.0).contains(r)));
//! // Facing the cylinder from 10 cm: IR0 and IR7, at ±18°, see it.
//! let facing = Pose::new(38.0, 37.0, 0.0);
//! let near = ProximitySensors::NOISELESS.read(facing, &layout, &mut rng);
//! assert!(near[0] > 20.0 && near[7] > 20.0 && near[3] == 0.0);
//! # Ok::<(), ssrl_proximity::LayoutError>(())
//! ```
//!
//! # Where it differs from Enki, and why
//!
//! * `f32` throughout, as the arena, where Enki computes in `double`.
//! * Enki's cylinder test (`IRSensor.cpp:128–149`) uses only `sin²` of the angle
//!   between a ray and the cylinder's centre, so it also sees a cylinder just behind
//!   the sensor (within its `smartRadius` pre-filter, lines 116–120); this crate casts
//!   rays forward only, the exact geometry.
//! * Enki's only walls are the world's square boundary (`IRSensor.cpp:184–225`);
//!   here inner walls are zero-thickness segments, seen from both sides at any
//!   height, like the boundary's. In Enki they would be thin boxes.
//! * Enki's pre-filters (the interaction radius, `PhysicalEngine.cpp:662–684`, and
//!   the `smartRadius` circle, `IRSensor.cpp:76–81, 116–120, 186–188`) only skip
//!   work; they are not reproduced (with the cylinder exception above they change no
//!   reading).
//! * The noise's uniform numbers come from the caller's `rand_core::Rng`, not Enki's
//!   own generator: the same distribution, not the same numbers. A sensor with no
//!   noise draws nothing (Enki draws with `sd = 0`).
//! * No other robots: an e-puck seen by another is a cylinder of radius 3.7 and
//!   height 4.7 (`EPuck.cpp:128`), which the arena can add as an obstacle.
//!
//! # Conventions
//!
//! The arena's (`ssrl-arena/src/geometry.rs`): world frame x east, y north, in cm, the
//! origin in the arena's south-west corner, the arena `[0, side]²`; headings in
//! radians, 0 = east, counter-clockwise positive. The robot frame is Enki's: x
//! forward, y to the left. [`Pose`] has the arena's fields, so that moving this crate
//! into the arena is a type swap.
//!
//! # What it may not depend on
//!
//! Only `nalgebra`, `rand_core` and `libm`: no other crate of this repository (it is
//! below `ssrl-arena`), nor serde (the obstacles are plain data for now).

pub mod layout;
pub mod obstacle;
pub mod random;
pub mod response;
pub mod sensor;

/// A point of the arena plane, cm (as `ssrl-arena`'s `geometry::Point`).
pub type Point = nalgebra::Point2<f32>;
/// A displacement in the arena plane, cm (as `ssrl-arena`'s `geometry::Vector`).
pub type Vector = nalgebra::Vector2<f32>;

/// The e-puck's body radius, cm: Enki's `setCylindric(3.7, 4.7, 152)`
/// (`EPuck.cpp:128`), `ssrl-arena`'s `body::BODY_RADIUS`.
pub const BODY_RADIUS: f32 = 3.7;

/// Where the robot is and where it faces: the same fields as `ssrl-arena`'s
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
