//! The obstacle-avoidance world (issue 20, the second task): the e-puck's body among
//! obstacles, sensed through its eight IR proximity sensors, behind the `ssrl-nostd`
//! HAL traits, for [`ObstacleTask`](ssrl_nostd::obstacle::ObstacleTask).
//!
//! | HAL trait | here |
//! |---|---|
//! | `Sensor` | the eight readings, normalised to [0, 1] (`ssrl-proximity`, Enki's model and noise), and whether the body touched something |
//! | `Actuator` | keeps the commanded wheel speeds (cm/s) |
//! | `ControlClock` | one time step: Enki's motor noise and clamp ([`Body::wheel_speeds`]), the arc ([`Body::motion`]), stopped at the first contact with an obstacle or a wall |
//! | `Arena` | a random free start pose for each trial; the layout of the lifetime's first part or, from [`ObstacleWorldConfig::change_at`], of its second |
//!
//! A contact ends the trial (the task's terminal event, [`Collision`]), so the body
//! never slides along an obstacle as it slides along the camera arena's walls: it
//! stops where it first touches, and the task's reward is the fitness summed up to
//! there. The layouts (walls, boxes, cylinders) are data: `ssrl-proximity`'s
//! [`Layout`], validated when built: overlaps, obstacles outside the arena, non-finite
//! numbers and a layout with no free start are refused there, before any trial.

use std::convert::Infallible;

use ssrl_nostd::DefaultRng;
use ssrl_nostd::drive::WheelSpeeds;
use ssrl_nostd::hal::{Actuator, Arena, ControlClock, Sensor};
use ssrl_nostd::obstacle::{Collision, PROXIMITY_SENSORS, Proximity};
use ssrl_proximity::{Layout, LayoutError, ProximitySensors};

use crate::body::Body;
use crate::error::ArenaError;
use crate::geometry::Pose;

/// Rejected start positions after which a trial's start is refused
/// ([`LayoutError::NoFreePose`]): with the free part of the arena at least 1 % of it,
/// the chance of that is below 10⁻⁴³.
pub const START_TRIES: u32 = 10_000;

/// What an obstacle world is made of.
#[derive(Clone, Debug, PartialEq)]
pub struct ObstacleWorldConfig {
    /// The robot (its radius must be `ssrl-proximity`'s, the one its collisions use).
    pub body: Body,
    /// The sensors: Enki's e-puck by default, or without noise.
    pub sensors: ProximitySensors,
    /// The obstacles of the lifetime's trials before `change_at`.
    pub before: Layout,
    /// The obstacles from trial `change_at` on (the environmental change, as the
    /// paper's swap of the light values at the midpoint).
    pub after: Layout,
    /// The first trial (0-based) in the `after` layout.
    pub change_at: u32,
}

impl ObstacleWorldConfig {
    /// Checks the body and its radius against the collision model's. The layouts
    /// were checked when built ([`Layout::new`] refuses overlaps, obstacles outside
    /// the arena and a layout with no free start).
    pub fn validate(&self) -> Result<(), ArenaError> {
        self.body.validate()?;
        if self.body.radius != ssrl_proximity::BODY_RADIUS {
            return Err(ArenaError::InvalidBody(
                "the obstacle world's body must have the e-puck's radius, 3.7 cm (its collisions are ssrl-proximity's)",
            ));
        }
        Ok(())
    }

    /// The obstacles of trial `trial` (0-based).
    pub fn layout_for(&self, trial: u32) -> &Layout {
        if trial < self.change_at {
            &self.before
        } else {
            &self.after
        }
    }
}

/// One lifetime in an obstacle world.
#[derive(Clone, Debug)]
pub struct ObstacleWorld {
    config: ObstacleWorldConfig,
    pose: Pose,
    speeds: WheelSpeeds,
    contact: bool,
    noise: DefaultRng,
    starts: DefaultRng,
    trials_begun: u32,
}

impl ObstacleWorld {
    /// A world for a lifetime: `noise` draws the motor and sensor noise, `starts` the
    /// trials' start poses. The configuration is checked first.
    pub fn new(
        config: ObstacleWorldConfig,
        noise: DefaultRng,
        starts: DefaultRng,
    ) -> Result<ObstacleWorld, ArenaError> {
        config.validate()?;
        // Where it stands until the first trial: the first layout's first free place
        // (one there is: `Layout::new` checked it).
        let start = config
            .before
            .find_free_position()
            .map_err(|error| ArenaError::InvalidObstacles(error.to_string()))?;
        Ok(ObstacleWorld {
            pose: Pose {
                position: start,
                heading: 0.0,
            },
            config,
            speeds: WheelSpeeds::STOP,
            contact: false,
            noise,
            starts,
            trials_begun: 0,
        })
    }

    /// Where the robot is.
    pub fn pose(&self) -> Pose {
        self.pose
    }

    /// Whether the body has touched an obstacle or a wall in this trial.
    pub fn contact(&self) -> bool {
        self.contact
    }

    /// The trial being run (0-based; 0 before the first).
    pub fn current_trial(&self) -> u32 {
        self.trials_begun.saturating_sub(1)
    }

    /// The obstacles of the current trial.
    pub fn layout(&self) -> &Layout {
        self.config.layout_for(self.current_trial())
    }

    fn sensor_pose(&self) -> ssrl_proximity::Pose {
        ssrl_proximity::Pose {
            position: self.pose.position,
            heading: self.pose.heading,
        }
    }
}

impl Sensor for ObstacleWorld {
    type Observation = Proximity;
    type Error = Infallible;
    fn sense(&mut self) -> Result<Proximity, Infallible> {
        let pose = self.sensor_pose();
        let layout = self.config.layout_for(self.current_trial());
        let readings: [f32; PROXIMITY_SENSORS] =
            self.config
                .sensors
                .normalised(pose, layout, &mut self.noise);
        Ok(Proximity {
            readings,
            contact: self.contact,
        })
    }
}

impl Actuator for ObstacleWorld {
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

impl ControlClock for ObstacleWorld {
    type Error = Infallible;
    fn wait_for_tick(&mut self) -> Result<(), Infallible> {
        let body = self.config.body;
        let speeds = body.wheel_speeds(self.speeds, &mut self.noise);
        let moved = body.motion(self.pose, speeds);
        let (position, touched) = self
            .layout()
            .move_until_contact(self.pose.position, moved.position);
        self.contact |= touched;
        self.pose = Pose {
            position,
            heading: moved.heading,
        };
        Ok(())
    }
}

impl Arena for ObstacleWorld {
    type Event = Collision;
    type Value = ();
    type Error = LayoutError;
    fn begin_trial(&mut self) -> Result<(), LayoutError> {
        self.trials_begun = self.trials_begun.saturating_add(1);
        let layout = self.config.layout_for(self.current_trial());
        let start = layout.sample_free_pose(&mut self.starts, START_TRIES)?;
        self.pose = Pose {
            position: start.position,
            heading: start.heading,
        };
        self.speeds = WheelSpeeds::STOP;
        self.contact = false;
        Ok(())
    }
    fn raw_value(&mut self, _event: Collision) -> Result<(), LayoutError> {
        Ok(())
    }
}
