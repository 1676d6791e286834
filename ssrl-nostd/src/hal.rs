//! The seam between the controller and a robot: what the robot offers, as small
//! traits in the embedded-hal style (one job each, an associated `Error`).
//!
//! The simulator implements them with physics; a firmware implements them on its
//! board; [`run_trial`](crate::run_trial) drives either.

use crate::vision::{CameraLine, LightColour, WheelCommand};

/// The linear colour camera.
pub trait Camera {
    /// Why a frame could not be read.
    type Error: core::fmt::Debug;

    /// Fills `line` with the current frame's 60 classified pixels, pixel 0 on the
    /// robot's right (see [`vision`](crate::vision)).
    fn capture(&mut self, line: &mut CameraLine) -> Result<(), Self::Error>;
}

/// The two drive wheels.
pub trait Wheels {
    /// Why a command could not be applied.
    type Error: core::fmt::Debug;

    /// Drives with `command` for one control period and returns when the period is
    /// over: a firmware waits for its control tick, the simulator advances its world
    /// by one time step. This call is what makes time pass in the control loop.
    fn drive(&mut self, command: WheelCommand) -> Result<(), Self::Error>;

    /// Stops both wheels at once, without waiting for a period.
    fn stop(&mut self) -> Result<(), Self::Error>;
}

/// The arena's side of a trial: what only the arena knows.
pub trait Arena {
    /// Why the arena could not answer.
    type Error: core::fmt::Debug;

    /// Puts the robot at its start pose (the simulator resets it; on a real robot,
    /// returns when the operator or a homing routine has done so).
    fn begin_trial(&mut self) -> Result<(), Self::Error>;

    /// The raw reward r_v of the light the robot reached, whose colour it saw. The
    /// robot sees that it reached a light, but only the arena knows its worth.
    fn light_value(&mut self, colour: LightColour) -> Result<f32, Self::Error>;
}
