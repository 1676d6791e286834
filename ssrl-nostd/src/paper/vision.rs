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
///
/// Four pixels at a time (it runs every control step, beside the learner's step):
/// each pixel becomes a 2-bit colour code, four codes a 32-bit word, and a word's
/// low bits, high bits and both-bits, summed over a region's words, count its
/// pixels of each code; a byte-wise multiply adds the four lanes. Counting
/// pixels one by one cost 549 instructions a line on the Cortex-M4F (firmware-example's
/// BUDGETS.md has today's figure).
pub fn encode(line: &CameraLine) -> [bool; PAPER_INPUTS] {
    // Codes in a byte's two low bits: red 0, green 1, blue 2, background 3 (as 0xFF:
    // the byte rustc stores for `Background` today, so this map compiles to a copy;
    // any other layout is as correct, and slower).
    let codes = line.map(|pixel| match pixel {
        Pixel::Light(colour) => colour as u8,
        Pixel::Background => 0xFF,
    });
    let mut inputs = [false; PAPER_INPUTS];
    // Region `region` is chunk 5 − region (region 0, far left, is pixels 50–59).
    let (chunks, _) = codes.as_chunks::<PIXELS_PER_REGION>();
    for (chunk, region) in chunks.iter().zip((0..REGIONS).rev()) {
        // Byte c is 1 when colour c has REGION_THRESHOLD pixels or more in the region.
        let registers = at_threshold(region_counts(chunk));
        for (colour, byte) in LightColour::ALL.into_iter().zip(registers.to_le_bytes()) {
            inputs[input_index(colour, region)] = byte != 0;
        }
    }
    inputs[BIAS_INPUT] = true;
    inputs
}

/// One in each byte lane.
const LANES: u32 = 0x0101_0101;

/// A region's red, green and blue pixel counts, in bytes 0, 1 and 2, from its ten
/// codes: only each byte's two low bits are read.
#[inline(always)]
fn region_counts(&[a0, a1, a2, a3, b0, b1, b2, b3, c0, c1]: &[u8; PIXELS_PER_REGION]) -> u32 {
    // The last word's two missing pixels are code 0: no low bit, no high bit.
    let words = [
        u32::from_le_bytes([a0, a1, a2, a3]),
        u32::from_le_bytes([b0, b1, b2, b3]),
        u32::from_le_bytes([c0, c1, 0, 0]),
    ];
    // Per byte lane: low bits (+ 16 × high bits), and pixels with both bits set. A
    // lane takes at most 3 of each, so the lanes' sums (≤ 10, ≤ 10 × 16 + 10) stay in
    // the byte the multiply gathers them into.
    let (mut low_high, mut both) = (0u32, 0u32);
    for w in words {
        let (low, high) = (w & LANES, (w >> 1) & LANES);
        low_high += low | (high << 4);
        both += low & high;
    }
    let gather = |lanes: u32| lanes.wrapping_mul(LANES) >> 24;
    let (low_high, background) = (gather(low_high), gather(both));
    // Low bits: green (01) and background (11); high bits: blue (10) and background.
    let (odd, high) = (low_high & 0x0f, low_high >> 4);
    // (Wrapping only to say it: each difference counts pixels, so it is ≥ 0.)
    let (green, blue) = (odd.wrapping_sub(background), high.wrapping_sub(background));
    let red = (PIXELS_PER_REGION as u32).wrapping_sub(green + blue + background);
    red | (green << 8) | (blue << 16)
}

/// Each byte lane of `counts` (each ≤ 10) as 1 when it is at least REGION_THRESHOLD,
/// else 0: adding 128 − threshold carries into the lane's top bit exactly then.
#[inline(always)]
fn at_threshold(counts: u32) -> u32 {
    const OFFSET: u32 = (128 - REGION_THRESHOLD as u32) * LANES;
    (counts.wrapping_add(OFFSET) >> 7) & LANES
}

/// The light reached, if any: the trial ends when all six regions register the same
/// light. Ties (two colours in all six regions, possible only at exactly 5 + 5 pixels)
/// go to the colour earlier in [`LightColour::ALL`].
pub fn reached_light(inputs: &[bool; PAPER_INPUTS]) -> Option<LightColour> {
    LightColour::ALL
        .into_iter()
        .find(|&colour| (0..REGIONS).all(|region| inputs[input_index(colour, region)]))
}
