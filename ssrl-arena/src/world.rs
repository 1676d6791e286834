//! The simulated world of one lifetime, behind the `ssrl-nostd` HAL traits: the arena,
//! the lifetime's lights, the robot's body and camera, and the motor-noise generator.
//!
//! | HAL trait | here |
//! |---|---|
//! | `Sensor` | renders the camera line from the current pose |
//! | `Actuator` | keeps the commanded [`WheelSpeeds`] (cm/s) |
//! | `ControlClock` | one time step of physics under those speeds |
//! | `Arena` | puts the robot at its start pose; a light's value on this trial |

use std::convert::Infallible;

use serde::Serialize;
use ssrl_nostd::DefaultRng;
use ssrl_nostd::drive::WheelSpeeds;
use ssrl_nostd::hal::{Actuator, Arena, ControlClock, Sensor};
use ssrl_nostd::paper::vision::{CameraLine, LightColour};

use crate::body::Body;
use crate::camera;
use crate::geometry::{ArenaGeometry, Pose};
use crate::lifetime::{LightLayout, Rewards};

/// Everything fixed about the simulated world: the arena, the robot, the start pose,
/// what the lights are worth.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct WorldConfig {
    /// The arena.
    pub arena: ArenaGeometry,
    /// The robot.
    pub body: Body,
    /// Heading at the start of every trial, rad. The paper: "from the center of the
    /// arena facing a neutral wall"; we face the south wall, the one opposite the
    /// lights, so that no light is favoured by the start (the two side walls would
    /// each put one outer light closer to the initial field of view than the other).
    pub start_heading: f32,
    /// The lights' raw values and when the high and low ones swap.
    pub rewards: Rewards,
}

impl WorldConfig {
    /// The calibrated world (see `ssrl_lab::calibration`, the sweeps that chose it).
    pub const CALIBRATED: WorldConfig = WorldConfig {
        arena: ArenaGeometry::CALIBRATED,
        body: Body::CALIBRATED,
        start_heading: -std::f32::consts::FRAC_PI_2,
        rewards: Rewards::PAPER,
    };

    /// Checks arena, body and rewards.
    pub fn validate(&self) -> Result<(), crate::error::ArenaError> {
        self.body.validate()?;
        self.arena.validate(self.body.radius)?;
        self.rewards.validate(self.arena.light_count())?;
        if !self.start_heading.is_finite() {
            return Err(crate::error::ArenaError::InvalidBody(
                "start heading must be finite",
            ));
        }
        Ok(())
    }

    /// The pose every trial starts from.
    pub fn start_pose(&self) -> Pose {
        Pose {
            position: self.arena.centre(),
            heading: self.start_heading,
        }
    }
}

/// One lifetime's world. `begin_trial` counts the trials, so the world knows on its
/// own when the high and low values swap.
#[derive(Clone, Debug)]
pub struct SimWorld {
    config: WorldConfig,
    layout: LightLayout,
    pose: Pose,
    speeds: WheelSpeeds,
    noise: DefaultRng,
    trials_begun: u32,
    trajectory: Option<Vec<Pose>>,
}

impl SimWorld {
    /// A world for one lifetime; `noise` drives the motor noise.
    pub fn new(config: WorldConfig, layout: LightLayout, noise: DefaultRng) -> SimWorld {
        SimWorld {
            pose: config.start_pose(),
            config,
            layout,
            speeds: WheelSpeeds::STOP,
            noise,
            trials_begun: 0,
            trajectory: None,
        }
    }

    /// The robot's pose now.
    pub fn pose(&self) -> Pose {
        self.pose
    }
    /// Puts the robot somewhere (tests, the ideal agent).
    pub fn set_pose(&mut self, pose: Pose) {
        self.pose = pose;
    }
    /// The lifetime's lights.
    pub fn layout(&self) -> &LightLayout {
        &self.layout
    }
    /// The fixed parameters.
    pub fn config(&self) -> &WorldConfig {
        &self.config
    }
    /// The 0-based index of the trial under way (the last one begun).
    pub fn current_trial(&self) -> u32 {
        self.trials_begun.saturating_sub(1)
    }

    /// Starts or stops recording poses: when on, `begin_trial` clears the record and
    /// stores the start pose, and each control period appends the pose it ends in.
    pub fn set_recording(&mut self, on: bool) {
        self.trajectory = if on { Some(Vec::new()) } else { None };
    }
    /// The poses recorded so far (empty when recording is off).
    pub fn trajectory(&self) -> &[Pose] {
        self.trajectory.as_deref().unwrap_or(&[])
    }

    /// What the camera sees from the current pose.
    pub fn render(&self) -> CameraLine {
        camera::render(
            &self.config.arena,
            self.layout.colours.as_slice(),
            &self.pose,
            self.config.body.radius,
        )
    }

    /// One simulated time step under `speeds`: physics with motor noise (no camera).
    pub fn advance(&mut self, speeds: WheelSpeeds) {
        self.pose = self
            .config
            .body
            .step(self.pose, speeds, &self.config.arena, &mut self.noise);
        if let Some(record) = &mut self.trajectory {
            record.push(self.pose);
        }
    }
}

impl Sensor for SimWorld {
    type Observation = CameraLine;
    type Error = Infallible;
    fn sense(&mut self) -> Result<CameraLine, Infallible> {
        Ok(self.render())
    }
}

impl Actuator for SimWorld {
    type Command = WheelSpeeds;
    type Error = Infallible;
    fn actuate(&mut self, speeds: WheelSpeeds) -> Result<(), Infallible> {
        self.speeds = speeds;
        Ok(())
    }
    fn stop(&mut self) -> Result<(), Infallible> {
        self.speeds = WheelSpeeds::STOP;
        Ok(())
    }
}

impl ControlClock for SimWorld {
    type Error = Infallible;
    /// One time step of physics under the speeds in force.
    fn wait_for_tick(&mut self) -> Result<(), Infallible> {
        self.advance(self.speeds);
        Ok(())
    }
}

impl Arena for SimWorld {
    type Event = LightColour;
    type Value = f32;
    type Error = Infallible;
    fn begin_trial(&mut self) -> Result<(), Infallible> {
        self.trials_begun = self.trials_begun.saturating_add(1);
        self.pose = self.config.start_pose();
        self.speeds = WheelSpeeds::STOP;
        if let Some(record) = &mut self.trajectory {
            record.clear();
            record.push(self.pose);
        }
        Ok(())
    }
    fn raw_value(&mut self, colour: LightColour) -> Result<f32, Infallible> {
        Ok(self.layout.value(colour, self.current_trial()))
    }
}
