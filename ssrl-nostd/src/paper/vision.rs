//! Camera preprocessing (paper §III-B): a 60-pixel colour line → 18 region bits + bias.
//!
//! Pixel order follows the e-puck camera model: pixel 0 looks 30° to the robot's
//! **right**, pixel 59 30° to its left. The six regions of ten pixels are numbered
//! from the far left (region 0 = pixels 50–59) to the far right (region 5 = pixels
//! 0–9). Input `colour × 6 + region` is 1 when at least 5 of the region's 10 pixels
//! show that colour; input 18 is the bias, always 1.
//!
//! ```
//! use ssrl_nostd::paper::vision::{self, LightColour, Pixel, CAMERA_PIXELS};
//!
//! let mut line = [Pixel::Background; CAMERA_PIXELS];
//! line[50..55].fill(Pixel::RED); // 5 of the far-left region's 10 pixels
//! let inputs = vision::encode(&line);
//! assert!(inputs[vision::input_index(LightColour::Red, 0)]);
//! assert!(inputs[vision::BIAS_INPUT]);
//! assert_eq!(inputs.iter().filter(|&&x| x).count(), 2);
//! assert_eq!(vision::reached_light(&inputs), None);
//! ```

/// Pixels in the camera line.
pub const CAMERA_PIXELS: usize = 60;
/// Regions the line is split into.
pub const REGIONS: usize = 6;
/// Pixels per region.
pub const PIXELS_PER_REGION: usize = CAMERA_PIXELS / REGIONS;
/// A region registers a colour when at least this many of its pixels show it.
pub const REGION_THRESHOLD: usize = 5;
/// Light colours the network tells apart.
pub const COLOURS: usize = 3;
/// Index of the bias input.
pub const BIAS_INPUT: usize = COLOURS * REGIONS;
/// Inputs of the paper's network: 18 camera bits and the bias.
pub const PAPER_INPUTS: usize = BIAS_INPUT + 1;
/// Outputs of the paper's network: the left and the right wheel.
pub const PAPER_OUTPUTS: usize = 2;

/// One light's colour.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum LightColour {
    /// Input block 0.
    Red = 0,
    /// Input block 1.
    Green = 1,
    /// Input block 2.
    Blue = 2,
}

impl LightColour {
    /// All colours, in input-block order.
    pub const ALL: [LightColour; COLOURS] =
        [LightColour::Red, LightColour::Green, LightColour::Blue];
}

/// A classified camera pixel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Pixel {
    /// Walls, floor, anything not a light.
    #[default]
    Background,
    /// A pixel of a light.
    Light(LightColour),
}

impl Pixel {
    /// Shorthand for `Pixel::Light(LightColour::Red)`.
    pub const RED: Pixel = Pixel::Light(LightColour::Red);
    /// Shorthand for `Pixel::Light(LightColour::Green)`.
    pub const GREEN: Pixel = Pixel::Light(LightColour::Green);
    /// Shorthand for `Pixel::Light(LightColour::Blue)`.
    pub const BLUE: Pixel = Pixel::Light(LightColour::Blue);

    /// Classifies an 8-bit RGB pixel: a light when one channel is at least 128 and
    /// exceeds both others by at least 64; background otherwise. A board whose camera
    /// or lights differ classifies pixels itself and fills a line of [`Pixel`]s.
    ///
    /// ```
    /// use ssrl_nostd::paper::vision::{LightColour, Pixel};
    /// assert_eq!(Pixel::from_rgb(220, 40, 30), Pixel::Light(LightColour::Red));
    /// assert_eq!(Pixel::from_rgb(128, 128, 128), Pixel::Background);
    /// ```
    pub const fn from_rgb(r: u8, g: u8, b: u8) -> Pixel {
        const fn dominates(c: u8, o1: u8, o2: u8) -> bool {
            const MIN: u8 = 128;
            const MARGIN: u8 = 64;
            c >= MIN && c - MARGIN >= o1 && c - MARGIN >= o2
        }
        if dominates(r, g, b) {
            Pixel::RED
        } else if dominates(g, r, b) {
            Pixel::GREEN
        } else if dominates(b, r, g) {
            Pixel::BLUE
        } else {
            Pixel::Background
        }
    }
}

/// A camera line of classified pixels, pixel 0 on the robot's right.
pub type CameraLine = [Pixel; CAMERA_PIXELS];

/// The pixels of region `region` (0 = far left … 5 = far right).
pub fn region_pixels(region: usize) -> core::ops::Range<usize> {
    let first = (REGIONS - 1 - region.min(REGIONS - 1)) * PIXELS_PER_REGION;
    first..first + PIXELS_PER_REGION
}

/// The input that says "`colour` fills `region`".
pub const fn input_index(colour: LightColour, region: usize) -> usize {
    colour as usize * REGIONS + region
}

/// The network inputs for one camera line.
pub fn encode(line: &CameraLine) -> [bool; PAPER_INPUTS] {
    let mut inputs = [false; PAPER_INPUTS];
    for region in 0..REGIONS {
        let mut counts = [0usize; COLOURS];
        for pixel in &line[region_pixels(region)] {
            if let Pixel::Light(colour) = pixel {
                counts[*colour as usize] += 1;
            }
        }
        for colour in LightColour::ALL {
            inputs[input_index(colour, region)] = counts[colour as usize] >= REGION_THRESHOLD;
        }
    }
    inputs[BIAS_INPUT] = true;
    inputs
}

/// The light reached, if any: the trial ends when all six regions register the same
/// light. Ties (two colours in all six regions, possible only at exactly 5 + 5 pixels)
/// go to the colour earlier in [`LightColour::ALL`].
pub fn reached_light(inputs: &[bool; PAPER_INPUTS]) -> Option<LightColour> {
    LightColour::ALL
        .into_iter()
        .find(|&colour| (0..REGIONS).all(|region| inputs[input_index(colour, region)]))
}
