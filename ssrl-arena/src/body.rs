//! The e-puck's body: a disc on two differential wheels (Enki's e-puck constants).
//!
//! One [`Body::step`] is one control period: the commanded wheel speeds
//! ([`WheelSpeeds`], cm/s — the simulator's one conversion is none: it takes cm/s) get
//! Enki's multiplicative motor noise, are clamped to the motors' top speed, and move
//! the body along the arc they define (mid-point heading integration, as Enki does).
//! The walls then push the centre back inside `[r, side − r]` on each axis: the
//! component of motion into a wall is cancelled and the component along it is kept,
//! so the robot stops at a wall and slides along it, never through it.

use rand_core::Rng;
use serde::Serialize;
use ssrl_nostd::drive::WheelSpeeds;
use ssrl_nostd::gaussian;

use crate::geometry::{ArenaGeometry, Pose, Vector, wrap_angle};

/// Body radius of the e-puck (Enki), cm.
pub const BODY_RADIUS: f32 = 3.7;
/// Distance between the two wheels (Enki), cm.
pub const WHEEL_DISTANCE: f32 = 5.1;
/// Top wheel speed (Enki), cm/s; commands beyond it are clamped.
pub const MAX_WHEEL_SPEED: f32 = 12.8;
/// Relative motor noise (Enki): each wheel's speed is multiplied by 1 + U(−n, n).
pub const MOTOR_NOISE: f32 = 0.05;

/// Enki's default simulation step, 1/30 s (as `f32`: 0.033333335).
pub const ENKI_TIME_STEP: f32 = 1.0 / 30.0;

/// The shortest control period accepted, s.
pub const MIN_TIME_STEP: f32 = 0.001;
/// The longest control period accepted, s: beyond it a full-speed turn sweeps more
/// than the whole field of view in one step.
pub const MAX_TIME_STEP: f32 = 1.0;

/// The physical parameters of the robot and its control period.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Body {
    /// Control period, s: one `drive()` of the HAL integrates this long.
    pub time_step: f32,
    /// Relative motor noise amplitude (uniform, multiplicative).
    pub motor_noise: f32,
    /// Wheel speed clamp, cm/s.
    pub max_wheel_speed: f32,
    /// Body radius, cm (the camera sits on the rim, at this distance ahead of the centre).
    pub radius: f32,
    /// Wheel distance, cm.
    pub wheel_distance: f32,
}

impl Body {
    /// Enki's e-puck at Enki's default control period, 1/30 s (as `f32`:
    /// 0.033333335, what experiment files write). At full wheel speed opposite ways a
    /// step turns the robot by 2 · 12.8 / 5.1 · (1/30) rad = 9.6°, about one of the
    /// camera's 10° regions, so the light's bits move one region at a time; at the
    /// 0.1 s of the first calibration it was 29°, three regions a step. The arena side
    /// was then calibrated at this period ([`ArenaGeometry::CALIBRATED`]).
    ///
    /// [`ArenaGeometry::CALIBRATED`]: crate::geometry::ArenaGeometry::CALIBRATED
    pub const CALIBRATED: Body = Body {
        time_step: ENKI_TIME_STEP,
        motor_noise: MOTOR_NOISE,
        max_wheel_speed: MAX_WHEEL_SPEED,
        radius: BODY_RADIUS,
        wheel_distance: WHEEL_DISTANCE,
    };

    /// The same body without motor noise (for the ideal non-learner and for tests).
    pub const fn noiseless(self) -> Body {
        Body {
            motor_noise: 0.0,
            ..self
        }
    }

    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), crate::error::ArenaError> {
        let positive = |x: f32| x.is_finite() && x > 0.0;
        if !(positive(self.time_step) && (MIN_TIME_STEP..=MAX_TIME_STEP).contains(&self.time_step))
        {
            return Err(crate::error::ArenaError::InvalidBody(
                "time step must lie in [0.001, 1] s: a control period of an e-puck-class robot",
            ));
        }
        if !(self.motor_noise.is_finite() && (0.0..1.0).contains(&self.motor_noise)) {
            return Err(crate::error::ArenaError::InvalidBody(
                "motor noise must be in [0, 1)",
            ));
        }
        if !(positive(self.max_wheel_speed)
            && positive(self.radius)
            && positive(self.wheel_distance))
        {
            return Err(crate::error::ArenaError::InvalidBody(
                "speeds and sizes must be positive",
            ));
        }
        Ok(())
    }

    /// The wheel speeds actually applied for `command`: noise, then the clamp.
    /// A non-finite command counts as 0 (the motors cannot run at NaN).
    pub fn wheel_speeds<R: Rng + ?Sized>(&self, command: WheelSpeeds, noise: &mut R) -> (f32, f32) {
        let mut apply = |c: f32| {
            let c = if c.is_finite() { c } else { 0.0 };
            let factor = if self.motor_noise > 0.0 {
                1.0 + gaussian::uniform_in(noise, -self.motor_noise, self.motor_noise)
            } else {
                1.0
            };
            (c * factor).clamp(-self.max_wheel_speed, self.max_wheel_speed)
        };
        let left = apply(command.left);
        let right = apply(command.right);
        (left, right)
    }

    /// Moves `pose` for one time step with the given actual wheel speeds and resolves
    /// the walls of `arena`.
    pub fn integrate(&self, pose: Pose, speeds: (f32, f32), arena: &ArenaGeometry) -> Pose {
        let moved = self.motion(pose, speeds);
        let low = self.radius;
        let high = arena.side - self.radius;
        Pose {
            position: moved.position.map(|c| c.clamp(low, high)),
            ..moved
        }
    }

    /// Where one time step at the actual wheel speeds takes `pose` in open space:
    /// [`integrate`](Self::integrate) before the walls (the obstacle world stops the
    /// move at its first contact instead).
    pub fn motion(&self, pose: Pose, (left, right): (f32, f32)) -> Pose {
        let dt = self.time_step;
        let forward = 0.5 * (left + right);
        let turn_rate = (right - left) / self.wheel_distance;
        let mid_heading = pose.heading + 0.5 * turn_rate * dt;
        let (sin, cos) = libm::sincosf(mid_heading);
        Pose {
            position: pose.position + Vector::new(cos, sin) * forward * dt,
            heading: wrap_angle(pose.heading + turn_rate * dt),
        }
    }

    /// One control period: [`wheel_speeds`](Self::wheel_speeds) then
    /// [`integrate`](Self::integrate).
    pub fn step<R: Rng + ?Sized>(
        &self,
        pose: Pose,
        command: WheelSpeeds,
        arena: &ArenaGeometry,
        noise: &mut R,
    ) -> Pose {
        let speeds = self.wheel_speeds(command, noise);
        self.integrate(pose, speeds, arena)
    }
}
