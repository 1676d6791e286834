//! The obstacle task on the link ([`Obstacle`]): the e-puck's eight proximity
//! readings and its contact flag in ([`Readings`], 33 bytes), wheel speeds out, a
//! collision ([`Collided`]) as the event that ends a trial, and nothing from the
//! arena (`()`): the robot computes its own reward.
//!
//! **The readings travel as `f32`, bit for bit** (IEEE 754 binary32, little-endian,
//! 4 bytes each): what the robot decodes is exactly what the host's world sensed, so
//! a firmware-in-the-loop run can be bit-identical to a host-only one. A quantised
//! `u16` would halve the frame but change the learner's inputs. The wire takes any
//! bits; the robot's [`LinkTask::sense`] refuses a reading outside [0, 1] (NaN, ±∞,
//! negative, beyond 1) with `InputOutOfRange`, which the brain answers
//! [`Refusal::ObservationOutOfRange`](crate::Refusal::ObservationOutOfRange) before
//! any controller sees it.
//!
//! ```
//! use ssrl_link::obstacle::{Obstacle, Readings};
//! use ssrl_link::LinkTask;
//! use ssrl_nostd::obstacle::Proximity;
//!
//! let sensed = Proximity { readings: [0.0, 0.25, 1.0, 0.0, 0.0, 0.0, 0.0, 1e-9], contact: false };
//! let wire = Obstacle::observation(&sensed);
//! assert_eq!(Obstacle::sense(&wire), Ok(sensed));
//! let nan = Readings { readings: [f32::NAN; 8], contact: false };
//! assert_eq!(Obstacle::sense(&nan), Err(ssrl_nostd::Error::InputOutOfRange { index: 0 }));
//! ```

use serde::{Deserialize, Serialize};
use ssrl_nostd::obstacle::{
    Collision, OBSTACLE_INPUTS, OBSTACLE_OUTPUTS, ObstacleTask, PROXIMITY_SENSORS, Proximity,
};
use ssrl_nostd::paper::PAPER_WINDOW;

use crate::controllers::{Controllers, RobotTask};
use crate::message::{LinkTask, WheelSpeeds, Wire};

/// The obstacle task: the [`LinkTask`] and [`RobotTask`] of
/// `ssrl_nostd::obstacle::ObstacleTask`. Uninhabited: it names a task, it holds
/// nothing.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Obstacle {}

/// The obstacle task's requests.
pub type Request = crate::message::Request<Obstacle>;
/// The obstacle task's replies.
pub type Reply = crate::message::Reply<Obstacle>;
/// What the robot did with a reading.
pub type StepAction = crate::message::StepAction<Obstacle>;
/// The end of a trial: a collision (worth nothing the arena could say), or the
/// timeout.
pub type TrialResult = crate::message::TrialResult<Obstacle>;
/// How a trial run by a robot with its own body ended.
pub type TrialReport = crate::message::TrialReport<Obstacle>;
/// The brain for the obstacle task.
pub type Brain = crate::brain::Brain<Obstacle>;

/// The reward window the brain's obstacle learner can hold: the paper's 800 trials,
/// the same capacity as the camera task's (a lifetime asks for its window length).
pub const OBSTACLE_WINDOW: usize = PAPER_WINDOW;
/// The obstacle task's controllers: a learner of up to [`OBSTACLE_WINDOW`] trials
/// and the random control.
pub type ObstacleControllers = Controllers<OBSTACLE_INPUTS, OBSTACLE_OUTPUTS, OBSTACLE_WINDOW>;

/// One step's reading on the wire: the eight proximity readings (e-puck order,
/// IR0 … IR7), each an `f32` carried bit for bit, and the contact flag (one byte,
/// 0 or 1; any other byte is a malformed frame). 33 bytes.
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct Readings {
    /// The readings, as the host's world sensed them; the robot takes [0, 1] only.
    pub readings: [f32; PROXIMITY_SENSORS],
    /// Whether the body touches an obstacle.
    pub contact: bool,
}

impl Wire for Readings {
    const MAX_BYTES: usize = 4 * PROXIMITY_SENSORS + 1;
}

/// A collision on the wire: the obstacle task's event (no bytes).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
pub struct Collided;

impl Wire for Collided {
    const MAX_BYTES: usize = 0;
}

impl LinkTask for Obstacle {
    const ID: u8 = 2;
    const NAME: &'static str = "obstacle";

    type Observation = Readings;
    type Command = WheelSpeeds;
    type Event = Collided;
    type Value = ();

    type Sensed = Proximity;
    type Actuated = ssrl_nostd::drive::WheelSpeeds;
    type Ending = Collision;
    type Worth = ();

    fn observation(sensed: &Proximity) -> Readings {
        Readings {
            readings: sensed.readings,
            contact: sensed.contact,
        }
    }
    /// The readings as sent; one outside [0, 1] is refused, naming the first.
    fn sense(observation: &Readings) -> Result<Proximity, ssrl_nostd::Error> {
        let sensed = Proximity {
            readings: observation.readings,
            contact: observation.contact,
        };
        sensed.nearest()?;
        Ok(sensed)
    }
    fn command(actuated: &ssrl_nostd::drive::WheelSpeeds) -> WheelSpeeds {
        (*actuated).into()
    }
    fn actuated(command: &WheelSpeeds) -> ssrl_nostd::drive::WheelSpeeds {
        (*command).into()
    }
    fn event(_: Collision) -> Collided {
        Collided
    }
    fn ending(_: Collided) -> Collision {
        Collision
    }
    fn value(_: ()) {}
    fn worth(_: ()) {}
}

impl RobotTask for Obstacle {
    type Core = ObstacleTask;
    const CORE: ObstacleTask = ObstacleTask::EPUCK;
    type Controllers = ObstacleControllers;
    const BLANK: ObstacleControllers = ObstacleControllers::blank();
}
