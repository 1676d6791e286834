//! `[obstacles]`: the obstacle task's arena as data — its side, the obstacles before
//! and after the lifetime's change, when the change comes, the wheels' scale and the
//! sensors' noise — and its check into an [`ObstacleSetting`]. A file with this
//! section runs the obstacle task; a file without it, the paper's lights.
//!
//! ```toml
//! [obstacles]
//! side = 100.0            # the square arena, cm, walled all round; x, y in [0, side]
//! change = "halfway"      # the layout changes at trial trials/2; "never"; or a trial
//! [[obstacles.before]]
//! shape = "cylinder"
//! centre = [30.0, 30.0]
//! radius = 5.0
//! [[obstacles.after]]
//! shape = "box"
//! centre = [50.0, 50.0]
//! size = [20.0, 10.0]     # its length and width along its own axes, cm
//! angle_deg = 30.0
//! ```
//!
//! Overlapping obstacles, an obstacle outside the arena, a non-finite or non-positive
//! size and a layout with no free start are refused here, with the obstacle's index
//! and what is wrong, before any trial (`ssrl_proximity::Layout::new`'s checks).

use serde::{Deserialize, Serialize};
use ssrl_arena::ObstacleWorldConfig;
use ssrl_arena::body::Body;
use ssrl_nostd::obstacle::ObstacleTask;
use ssrl_proximity::{
    BoxObstacle, Cylinder, Layout, Obstacle, Point, ProximitySensors, Segment, Vector,
};

use super::sections::SwapSetting;
use super::{Invalid, invalid};
use crate::spec::ObstacleSetting;

/// `[obstacles]`, as a file writes it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ObstaclesSection {
    /// The square arena's side, cm: walls all round, positions in [0, side]².
    pub side: f64,
    /// Wheel speed at full activation, cm/s (the e-puck's top speed, 12.8, by default).
    pub wheel_scale: f64,
    /// Whether the readings carry Enki's Gaussian noise (sd 10 of 3731).
    pub sensor_noise: bool,
    /// When `after` replaces `before`: "halfway" (trial trials/2, 0-based), "never", or
    /// a 0-based trial.
    pub change: SwapSetting,
    /// The obstacles of the trials before the change.
    pub before: Vec<ObstacleEntry>,
    /// The obstacles from the change on.
    pub after: Vec<ObstacleEntry>,
}

impl Default for ObstaclesSection {
    fn default() -> Self {
        ObstaclesSection {
            side: 100.0,
            wheel_scale: f64::from(ObstacleTask::EPUCK.wheel_scale()),
            sensor_noise: true,
            change: SwapSetting::Halfway,
            before: Vec::new(),
            after: Vec::new(),
        }
    }
}

/// The height an obstacle has when the file gives none, cm: taller than the sensors
/// (2.5 cm), as Enki's arena objects are.
pub const DEFAULT_HEIGHT: f64 = 5.0;

fn default_height() -> f64 {
    DEFAULT_HEIGHT
}

/// One obstacle, as a file writes it (`shape = "wall" | "box" | "cylinder"`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "shape", rename_all = "lowercase", deny_unknown_fields)]
pub enum ObstacleEntry {
    /// A wall segment, seen at any height.
    Wall {
        /// One end, cm.
        from: [f64; 2],
        /// The other end, cm.
        to: [f64; 2],
    },
    /// A box.
    Box {
        /// Its centre, cm.
        centre: [f64; 2],
        /// Its length and width along its own axes, cm.
        size: [f64; 2],
        /// Its rotation, degrees counter-clockwise (0 by default).
        #[serde(default)]
        angle_deg: f64,
        /// Its height, cm.
        #[serde(default = "default_height")]
        height: f64,
    },
    /// A cylinder.
    Cylinder {
        /// Its centre, cm.
        centre: [f64; 2],
        /// Its radius, cm.
        radius: f64,
        /// Its height, cm.
        #[serde(default = "default_height")]
        height: f64,
    },
}

impl ObstacleEntry {
    fn obstacle(&self) -> Obstacle {
        let point = |p: [f64; 2]| Point::new(p[0] as f32, p[1] as f32);
        match *self {
            ObstacleEntry::Wall { from, to } => Obstacle::Wall(Segment {
                a: point(from),
                b: point(to),
            }),
            ObstacleEntry::Box {
                centre,
                size,
                angle_deg,
                height,
            } => Obstacle::Box(BoxObstacle {
                centre: point(centre),
                half_extents: Vector::new(size[0] as f32 / 2.0, size[1] as f32 / 2.0),
                angle: (angle_deg as f32).to_radians(),
                height: height as f32,
            }),
            ObstacleEntry::Cylinder {
                centre,
                radius,
                height,
            } => Obstacle::Cylinder(Cylinder {
                centre: point(centre),
                radius: radius as f32,
                height: height as f32,
            }),
        }
    }
}

impl ObstaclesSection {
    /// The setting this section describes for lifetimes of `trials` trials, the robot
    /// `body`: each layout checked, the change trial resolved, the body's radius the
    /// collision model's.
    pub(super) fn check(&self, trials: u32, body: Body) -> Result<ObstacleSetting, Invalid> {
        let side = self.side as f32;
        let layout = |key: &'static str, entries: &[ObstacleEntry]| {
            Layout::new(side, entries.iter().map(ObstacleEntry::obstacle).collect()).or_else(|e| {
                invalid(
                    key,
                    format!("{e} (obstacles are numbered from 0 in the file's order)"),
                )
            })
        };
        if !(side.is_finite() && side > 0.0) {
            return invalid("obstacles.side", "must be finite and > 0");
        }
        let before = layout("obstacles.before", &self.before)?;
        let after = layout("obstacles.after", &self.after)?;
        let change_at = match self.change {
            SwapSetting::Halfway => trials / 2,
            SwapSetting::Never => u32::MAX,
            SwapSetting::AtTrial(t) if (1..trials).contains(&t) => t,
            SwapSetting::AtTrial(_) => {
                return invalid(
                    "obstacles.change",
                    format!(
                        "must be a trial in 1..{trials} so that both parts have trials, or \"halfway\" or \"never\""
                    ),
                );
            }
        };
        let task = ObstacleTask::new(self.wheel_scale as f32)
            .or_else(|_| invalid("obstacles.wheel_scale", "must be finite and > 0"))?;
        let world = ObstacleWorldConfig {
            body,
            sensors: if self.sensor_noise {
                ProximitySensors::EPUCK
            } else {
                ProximitySensors::NOISELESS
            },
            before,
            after,
            change_at,
        };
        if let Err(e) = world.validate() {
            return invalid("robot.radius", e.to_string());
        }
        Ok(ObstacleSetting { world, task })
    }
}
