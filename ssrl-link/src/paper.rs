//! The paper's camera task on the link ([`Paper`]): a camera line of 60 classified
//! pixels in ([`PackedLine`], 15 bytes), wheel speeds out, a light reached
//! ([`Light`]) as the event that ends a trial, and its raw reward r_v (an `f32`) as
//! what the arena says of it.
//!
//! The aliases name the generic messages for this task: `paper::Request` is
//! [`Request<Paper>`](crate::Request), and so on.

use serde::{Deserialize, Serialize};
use ssrl_nostd::paper::vision::{
    CAMERA_PIXELS, CameraLine, LightColour, PAPER_INPUTS, PAPER_OUTPUTS, Pixel,
};
use ssrl_nostd::paper::{PAPER_WINDOW, PaperTask};

use crate::controllers::{Controllers, RobotTask};
use crate::message::{LinkTask, WheelSpeeds, Wire};

/// The camera task (paper §III): the [`LinkTask`] and [`RobotTask`] of
/// `ssrl_nostd::paper::PaperTask`. Uninhabited: it names a task, it holds nothing.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Paper {}

/// The camera task's requests.
pub type Request = crate::message::Request<Paper>;
/// The camera task's replies.
pub type Reply = crate::message::Reply<Paper>;
/// What the robot did with a camera line.
pub type StepAction = crate::message::StepAction<Paper>;
/// The arena's verdict on a trial: the light reached and its r_v, or the timeout.
pub type TrialResult = crate::message::TrialResult<Paper>;
/// How a trial run by a robot with its own body ended.
pub type TrialReport = crate::message::TrialReport<Paper>;
/// The brain for the camera task.
pub type Brain = crate::brain::Brain<Paper>;
/// The camera task's controllers: the paper's learner (800-trial window) and the
/// random control.
pub type PaperControllers = Controllers<PAPER_INPUTS, PAPER_OUTPUTS, PAPER_WINDOW>;

/// Bytes of a [`PackedLine`]: 60 pixels at 2 bits each.
pub const PACKED_LINE_BYTES: usize = CAMERA_PIXELS / 4;

/// serde's stand-in for [`LightColour`], which `ssrl-nostd` keeps free of serde: the
/// colour travels as its variant index (Red 0, Green 1, Blue 2), one byte.
#[derive(Serialize, Deserialize)]
#[serde(remote = "LightColour")]
enum LightColourDef {
    Red,
    Green,
    Blue,
}

/// A light on the wire: the camera task's event (one byte, Red 0, Green 1, Blue 2;
/// any other byte is a malformed frame).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Light(#[serde(with = "LightColourDef")] pub LightColour);

impl Wire for Light {
    const MAX_BYTES: usize = 1;
}

/// A camera line of 60 classified pixels packed 2 bits each (15 bytes): pixel `i`
/// is bits `2·(i % 4) ..= 2·(i % 4) + 1` of byte `i / 4`, coded Background 0, Red 1,
/// Green 2, Blue 3. All four codes are pixels, so every 15-byte value is a valid line.
///
/// ```
/// use ssrl_link::paper::PackedLine;
/// use ssrl_nostd::paper::vision::{Pixel, CAMERA_PIXELS};
///
/// let mut line = [Pixel::Background; CAMERA_PIXELS];
/// line[0] = Pixel::RED;
/// line[59] = Pixel::BLUE;
/// let packed = PackedLine::pack(&line);
/// assert_eq!(packed.0[0], 0b01);        // pixel 0: Red in the low bits of byte 0
/// assert_eq!(packed.0[14], 0b11 << 6);  // pixel 59: Blue in the high bits of byte 14
/// assert_eq!(packed.unpack(), line);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
pub struct PackedLine(pub [u8; PACKED_LINE_BYTES]);

impl Wire for PackedLine {
    const MAX_BYTES: usize = PACKED_LINE_BYTES;
}

impl PackedLine {
    /// Packs a line for the wire.
    pub fn pack(line: &CameraLine) -> PackedLine {
        let mut bytes = [0u8; PACKED_LINE_BYTES];
        for (byte, pixels) in bytes.iter_mut().zip(line.as_chunks::<4>().0) {
            *byte = pixels
                .iter()
                .enumerate()
                .fold(0, |acc, (k, &p)| acc | (pixel_code(p) << (2 * k)));
        }
        PackedLine(bytes)
    }

    /// Unpacks the line the sender packed.
    pub fn unpack(&self) -> CameraLine {
        let mut line = [Pixel::Background; CAMERA_PIXELS];
        for (pixels, &byte) in line.as_chunks_mut::<4>().0.iter_mut().zip(self.0.iter()) {
            for (k, pixel) in pixels.iter_mut().enumerate() {
                *pixel = code_pixel(byte >> (2 * k));
            }
        }
        line
    }
}

/// The 2-bit wire code of a pixel.
const fn pixel_code(pixel: Pixel) -> u8 {
    match pixel {
        Pixel::Background => 0,
        Pixel::Light(LightColour::Red) => 1,
        Pixel::Light(LightColour::Green) => 2,
        Pixel::Light(LightColour::Blue) => 3,
    }
}

/// The pixel of the low two bits of `code`.
const fn code_pixel(code: u8) -> Pixel {
    match code & 0b11 {
        0 => Pixel::Background,
        1 => Pixel::RED,
        2 => Pixel::GREEN,
        _ => Pixel::BLUE,
    }
}

impl LinkTask for Paper {
    const ID: u8 = 1;
    const NAME: &'static str = "paper";

    type Observation = PackedLine;
    type Command = WheelSpeeds;
    type Event = Light;
    type Value = f32;

    type Sensed = CameraLine;
    type Actuated = ssrl_nostd::drive::WheelSpeeds;
    type Ending = LightColour;
    type Worth = f32;

    fn observation(sensed: &CameraLine) -> PackedLine {
        PackedLine::pack(sensed)
    }
    /// Every packed line is a line: never refused.
    fn sense(observation: &PackedLine) -> Result<CameraLine, ssrl_nostd::Error> {
        Ok(observation.unpack())
    }
    fn command(actuated: &ssrl_nostd::drive::WheelSpeeds) -> WheelSpeeds {
        (*actuated).into()
    }
    fn actuated(command: &WheelSpeeds) -> ssrl_nostd::drive::WheelSpeeds {
        (*command).into()
    }
    fn event(ending: LightColour) -> Light {
        Light(ending)
    }
    fn ending(event: Light) -> LightColour {
        event.0
    }
    fn value(worth: f32) -> f32 {
        worth
    }
    fn worth(value: f32) -> f32 {
        value
    }
}

impl RobotTask for Paper {
    type Core = PaperTask;
    const CORE: PaperTask = PaperTask::PAPER;
    type Controllers = PaperControllers;
    const BLANK: PaperControllers = PaperControllers::blank();
}
