//! The e-puck's eight IR proximity sensors and their readings, as Enki computes them.
//!
//! # One sensor
//!
//! Each sensor casts three rays from its own position, at −15°, 0° and +15° of its
//! axis (right, centre, left: `IRSensor.cpp:54, 74–75`), each [`RANGE`] long. A ray's
//! distance `d` is that of the nearest thing it meets — a wall, or a box or cylinder
//! at least [`HEIGHT`] high — and counts only if `d < RANGE` (Enki starts every ray
//! at `range` and keeps a hit only if nearer, `IRSensor.cpp:90, 271`). The reading
//! before noise is (`IRSensor.cpp:263, 274–276`; `IRSensor.h:68`)
//!
//! ```text
//! F(d_right) + F(d_centre) − 2·F(α·d_centre) + F(d_left),   α = 1/cos 15°
//! ```
//!
//! with [`response`] `F`, and a ray that meets nothing contributing 0. So a flat wall
//! square on at `d` (the side rays meeting it at `α·d`) gives exactly `F(d)`, and a
//! thin object that only the centre ray meets gives `F(d) − 2·F(α·d) < 0`, which
//! the clamp turns into 0. Then one Gaussian draw: `clamp(N(sum, NOISE_SD), 0, M)`
//! (`IRSensor.cpp:264`), so a sensor that sees nothing reads `max(0, N(0, 10))`.
//!
//! A sensor outside the arena (past the boundary wall, strictly) reads nothing but
//! the noise, whatever obstacles it would see: Enki's walls step, which runs after
//! the obstacles' (`PhysicalEngine.cpp:1091–1108`), sets all three rays to 0
//! (`IRSensor.cpp:190–196`). A sensor inside a box or a cylinder, or on its edge,
//! meets it at distance 0 on all three rays, and reads `F(0) − 2·F(0) + 2·F(0) = M`
//! before noise, as in Enki ([`crate::obstacle`]).
//!
//! # Index order
//!
//! Enki's and the e-puck's IR0 … IR7 (`EPuck.cpp:84–91`), clockwise seen from above
//! starting front right: IR0 front right (−18°), IR1 right-front (−45°), IR2 right
//! (−90°), IR3 back right (−142°), IR4 back left (+142°), IR5 left (+90°), IR6
//! left-front (+45°), IR7 front left (+18°).
//!
//! # The order of a step
//!
//! Enki's `World::step` (`PhysicalEngine.cpp:1044–1113`) collides and moves every
//! body first (lines 1048–1082), then senses (lines 1084–1113): the readings of a step
//! are taken at the pose the body has *after* that step's move. This crate does not
//! step anything; the arena calls [`ProximitySensors::read`] on the pose it has just
//! moved to (and resolved against the obstacles, [`crate::Layout::first_contact`]).
//!
//! # The noise
//!
//! [`ProximitySensors::read`] draws its standard normals with this crate's polar
//! method ([`crate::random::standard_normal`], Enki's own); the arena can pass its own
//! sampler to [`ProximitySensors::read_with_normals`] instead. One draw a sensor, in
//! index order, none when the noise's sd is 0.

use rand_core::Rng;

use crate::layout::Layout;
use crate::obstacle::Ray;
use crate::random::standard_normal;
use crate::response::{ALPHA, APERTURE, HEIGHT, M, NOISE_SD, RANGE, response};
use crate::{Point, Pose, Vector};

/// The number of IR sensors on an e-puck.
pub const SENSOR_COUNT: usize = 8;

/// One IR sensor's place on the robot, in the robot frame (x forward, y to the
/// left, cm; the orientation in rad, counter-clockwise from forward).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IrSensor {
    /// Position on the robot, cm.
    pub position: Vector,
    /// Direction of its axis, rad.
    pub orientation: f32,
}

const fn sensor(x: f32, y: f32, degrees: f32) -> IrSensor {
    IrSensor {
        position: Vector::new(x, y),
        orientation: degrees * core::f32::consts::PI / 180.0,
    }
}

/// The e-puck's sensors IR0 … IR7, `EPuck.cpp:84–91` (one line each, in order): all
/// within 3.51 cm of the centre, inside the 3.7 cm body.
pub const EPUCK_IR: [IrSensor; SENSOR_COUNT] = [
    sensor(3.35, -1.05, -18.0),
    sensor(2.3, -2.6, -45.0),
    sensor(0.0, -3.3, -90.0),
    sensor(-3.0, -1.8, -142.0),
    sensor(-3.0, 1.8, 142.0),
    sensor(0.0, 3.3, 90.0),
    sensor(2.3, 2.6, 45.0),
    sensor(3.35, 1.05, 18.0),
];

fn rotate(v: Vector, angle: f32) -> Vector {
    let (sin, cos) = libm::sincosf(angle);
    Vector::new(cos * v.x - sin * v.y, sin * v.x + cos * v.y)
}

impl IrSensor {
    /// Where the sensor is in the world when the robot is at `pose`
    /// (`IRSensor.cpp:94–95`).
    pub fn world_position(&self, pose: Pose) -> Point {
        pose.position + rotate(self.position, pose.heading)
    }

    /// The direction of its axis in the world, rad (`IRSensor.cpp:96`).
    pub fn world_orientation(&self, pose: Pose) -> f32 {
        pose.heading + self.orientation
    }

    /// Its three rays in the world: right (−15°), centre, left (+15°).
    pub fn rays(&self, pose: Pose) -> [Ray; 3] {
        let origin = self.world_position(pose);
        let axis = self.world_orientation(pose);
        [-APERTURE, 0.0, APERTURE].map(|offset| Ray::at_angle(origin, axis + offset))
    }

    /// The distances its three rays (right, centre, left) see, each `None` if it
    /// meets nothing nearer than [`RANGE`]; all `None` if the sensor is outside the
    /// arena.
    pub fn ray_distances(&self, pose: Pose, layout: &Layout) -> [Option<f32>; 3] {
        if !layout.contains(self.world_position(pose)) {
            return [None; 3];
        }
        self.rays(pose)
            .map(|ray| layout.ray_distance(&ray, HEIGHT).filter(|&d| d < RANGE))
    }

    /// The reading before noise and clamp: the rays' responses combined
    /// (`IRSensor.cpp:263, 276`). Negative when the centre ray alone sees something.
    pub fn ray_sum(&self, pose: Pose, layout: &Layout) -> f32 {
        let [right, centre, left] = self.ray_distances(pose, layout);
        let side = |d: Option<f32>| d.map_or(0.0, response);
        let centre = centre.map_or(0.0, |d| response(d) - 2.0 * response(ALPHA * d));
        side(right) + centre + side(left)
    }
}

/// The robot's eight sensors and the noise of their readings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProximitySensors {
    /// The sensors, IR0 … IR7.
    pub sensors: [IrSensor; SENSOR_COUNT],
    /// Standard deviation of each reading's Gaussian noise, Enki units.
    pub noise_sd: f32,
}

impl Default for ProximitySensors {
    fn default() -> Self {
        ProximitySensors::EPUCK
    }
}

impl ProximitySensors {
    /// The e-puck as Enki builds it: [`EPUCK_IR`], noise sd [`NOISE_SD`].
    pub const EPUCK: ProximitySensors = ProximitySensors {
        sensors: EPUCK_IR,
        noise_sd: NOISE_SD,
    };

    /// The e-puck's sensors without noise: readings are the clamped
    /// [`ray_sums`](Self::ray_sums) and draw nothing.
    pub const NOISELESS: ProximitySensors = ProximitySensors {
        sensors: EPUCK_IR,
        noise_sd: 0.0,
    };

    /// Each sensor's reading before noise and clamp ([`IrSensor::ray_sum`]).
    pub fn ray_sums(&self, pose: Pose, layout: &Layout) -> [f32; SENSOR_COUNT] {
        self.sensors.map(|s| s.ray_sum(pose, layout))
    }

    /// The eight raw readings at `pose`, in Enki units, each in `[0, M]`:
    /// `clamp(sum + noise_sd · z, 0, M)` with `z` drawn from `normal` (a source of
    /// standard normals), one a sensor in index order — none if `noise_sd` is 0.
    pub fn read_with_normals(
        &self,
        pose: Pose,
        layout: &Layout,
        mut normal: impl FnMut() -> f32,
    ) -> [f32; SENSOR_COUNT] {
        self.ray_sums(pose, layout).map(|sum| {
            let noisy = if self.noise_sd == 0.0 {
                sum
            } else {
                sum + self.noise_sd * normal()
            };
            // Enki's `max(0, min(m, ·))` (`IRSensor.cpp:264`); a NaN (from a NaN pose
            // or the caller's sampler) reads 0, so a reading is always in [0, M].
            if noisy.is_nan() {
                0.0
            } else {
                noisy.clamp(0.0, M)
            }
        })
    }

    /// The eight raw readings at `pose`, in Enki units, each in `[0, M]`, the noise
    /// drawn from `rng` with [`standard_normal`]: deterministic for a seeded
    /// generator.
    pub fn read<R: Rng + ?Sized>(
        &self,
        pose: Pose,
        layout: &Layout,
        rng: &mut R,
    ) -> [f32; SENSOR_COUNT] {
        self.read_with_normals(pose, layout, || standard_normal(rng))
    }

    /// [`read`](Self::read) divided by `M`: each in `[0, 1]`.
    pub fn normalised<R: Rng + ?Sized>(
        &self,
        pose: Pose,
        layout: &Layout,
        rng: &mut R,
    ) -> [f32; SENSOR_COUNT] {
        normalise(self.read(pose, layout, rng))
    }
}

/// Raw readings divided by `M`, into `[0, 1]`.
pub fn normalise(raw: [f32; SENSOR_COUNT]) -> [f32; SENSOR_COUNT] {
    raw.map(|r| (r / M).clamp(0.0, 1.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sensors_are_inside_the_body_and_mirrored() {
        for (i, s) in EPUCK_IR.iter().enumerate() {
            assert!(s.position.norm() < crate::BODY_RADIUS, "IR{i}");
            let mirror = EPUCK_IR[7 - i];
            assert_eq!(mirror.position, Vector::new(s.position.x, -s.position.y));
            assert_eq!(mirror.orientation, -s.orientation);
        }
        assert!((EPUCK_IR[0].orientation.to_degrees() + 18.0).abs() < 1e-4);
        assert!((EPUCK_IR[3].orientation.to_degrees() + 142.0).abs() < 1e-4);
    }

    #[test]
    fn world_placement() {
        let pose = Pose::new(10.0, 20.0, core::f32::consts::FRAC_PI_2);
        // Facing north: forward is +y, the robot's right is +x.
        let p = EPUCK_IR[2].world_position(pose);
        assert!((p - Point::new(13.3, 20.0)).norm() < 1e-5);
        assert!(EPUCK_IR[2].world_orientation(pose).abs() < 1e-6);
    }
}
