//! Camera preprocessing (paper §III-B): a 60-pixel colour line → 18 region bits + bias.
//!
//! Pixel order follows the e-puck camera model: pixel 0 looks 30° to the robot's
//! **right**, pixel 59 30° to its left. The six regions of ten pixels are numbered
//! from the far left (region 0 = pixels 50–59) to the far right (region 5 = pixels
//! 0–9). Input `colour × 6 + region` is 1 when at least 5 of the region's 10 pixels
//! show that colour; input 18 is the bias, always 1. The inputs come as an
//! [`InputBits`], bit i for input i: the word the step walks as it is.
//!
//! ```
//! use ssrl_nostd::paper::vision::{self, LightColour, Pixel, CAMERA_PIXELS};
//!
//! let mut line = [Pixel::Background; CAMERA_PIXELS];
//! line[50..55].fill(Pixel::RED); // 5 of the far-left region's 10 pixels
//! let inputs = vision::encode(&line); // an `InputBits`: bit i is input i
//! assert!(inputs.contains(vision::input_index(LightColour::Red, 0)));
//! assert!(inputs.contains(vision::BIAS_INPUT));
//! assert_eq!(inputs.bits().count_ones(), 2);
//! assert_eq!(vision::reached_light(inputs), None);
//! ```

use crate::InputBits;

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
/// Four pixels a 32-bit word and all six regions at once (it runs every control
/// step, beside the learner's step): each word's pixel bits summed per byte lane, a
/// region's lanes added by one multiply, the six regions' counts a nibble each in
/// three words, the eighteen thresholds as SWAR additions, and the inputs' bits
/// gathered from them by five multiplies. Region by region it cost 319 instructions a
/// line with [`reached_light`] on the Cortex-M4F, pixel by pixel 549
/// (firmware-example's BUDGETS.md has today's figure).
#[inline]
pub fn encode(line: &CameraLine) -> InputBits<PAPER_INPUTS> {
    // A pixel's byte: red 0x00, green 0x01, blue 0x02, background 0xFF (the byte
    // rustc stores for `Background` today, so this map compiles to a copy; any other
    // layout is as correct, and slower). So bit 0 is set for green and background,
    // bit 1 for blue and background, bit 4 for background alone.
    let codes = line.map(|pixel| match pixel {
        Pixel::Light(colour) => colour as u8,
        Pixel::Background => 0xFF,
    });
    let (words, _) = codes.as_chunks::<4>();
    // Per pair of neighbouring regions (bytes 20p … 20p + 19: regions 5 − 2p and
    // 4 − 2p), the lane sums of its second region's bits, its first's, and both blue
    // counts (the second's in the low nibble), each added up by a multiply.
    // (Loops, not `array::map` closures: those the host's thin-LTO build left as calls,
    // a quarter of a simulated run's time.)
    let mut sums = [[0u32; 3]; 3];
    for (p, sum) in sums.iter_mut().enumerate() {
        let word = |k: usize| u32::from_le_bytes(words[5 * p + k]);
        let [first, second] = region_sums([word(0), word(1), word(2), word(3), word(4)]);
        *sum = [
            gather(second.bits),
            gather(first.bits),
            gather(second.blue + (first.blue << 4)),
        ];
    }
    // The three pairs' sums in one word: pair 2 (regions 0, 1) in lane 1, pair 0
    // (regions 4, 5) in lane 2, pair 1 (regions 2, 3) in lane 3, the second region of
    // each in the low nibble: a halfword pack and a byte insert, no masking of lane
    // 0, which keeps a partial sum of pair 2's lanes (the counts of some of its
    // pixels: counts like any other, so no borrow or carry in `thresholds`; ignored
    // by `input_bits`). Packed lane by lane it was 4 instructions more.
    let pack = |q: usize| {
        let [m0, m1, m2] = [sums[0][q], sums[1][q], sums[2][q]];
        let halves = (m1 & 0xFFFF_0000) | (m2 >> 16);
        (halves & !0x00FF_0000) | ((m0 >> 8) & 0x00FF_0000)
    };
    let (bits_low, bits_high, blue) = (pack(0), pack(1), pack(2));
    let [red, green, blue] = thresholds(bits_low, bits_high, blue);
    InputBits::from_bits_masked(input_bits(red, green, blue))
}

/// One in each byte lane.
const LANES: u32 = 0x0101_0101;
/// One in each nibble.
const NIBBLES: u32 = 0x1111_1111;
/// The low nibble of each byte.
const LOW_NIBBLES: u32 = 0x0F0F_0F0F;

/// One region's pixel bits summed per byte lane (a lane takes at most 3 of the
/// region's 10 pixels): `bits` counts bit 0 (green or background) in each lane's low
/// nibble and bit 4 (background) in its high nibble, `blue` bit 1 (blue or
/// background) in its low nibble.
struct RegionSums {
    bits: u32,
    blue: u32,
}

/// The lane sums of two neighbouring regions from their five words: the first
/// region is bytes 0–9 (words 0, 1 and the low half of word 2), the second bytes
/// 10–19. Word 2 is masked once and its halves shifted into the lanes of their
/// region's sums (lanes 2–3 for the first region, which then hold 3 of its pixels:
/// the most any lane holds, so a nibble's lane sum is at most 3).
#[inline(always)]
fn region_sums([a, b, c, d, e]: [u32; 5]) -> [RegionSums; 2] {
    let bits = |x: u32| x & NIBBLES;
    let blue = |x: u32| (x >> 1) & LANES;
    [
        RegionSums {
            bits: bits(a) + bits(b) + (bits(c) << 16),
            blue: blue(a) + blue(b) + (blue(c) << 16),
        },
        RegionSums {
            bits: (bits(c) >> 16) + bits(d) + bits(e),
            blue: (blue(c) >> 16) + blue(d) + blue(e),
        },
    ]
}

/// The sum of a word's four byte lanes, in its top byte: every nibble's sum is at
/// most 10 and its partial sums below are smaller, so nothing carries into it.
#[inline(always)]
fn gather(lanes: u32) -> u32 {
    lanes.wrapping_mul(LANES)
}

/// The threshold words of red, green and blue from the regions' counts, a nibble
/// each (regions 0, 1 in nibbles 2, 3; 4, 5 in 4, 5; 2, 3 in 6, 7; see `encode`):
/// bit 3 of a region's nibble set when the colour has at least 5 of its pixels.
///
/// `bits_low` has the bit-0 count (g: green or background) of the even regions in
/// its low nibbles and their background count (k) in the high ones, `bits_high` the
/// same of the odd regions, `blue` the bit-1 count (u: blue or background). Green is
/// g − k, blue u − k, red 10 − (g − k) − u; a count c ≤ 10 is at least 5 exactly when
/// c + 3 sets its nibble's bit 3 (c + 3 ≤ 13: no carry into the next nibble). Lane 0
/// counts some of regions 0 and 1's pixels again: no borrow or carry there either.
#[inline(always)]
fn thresholds(bits_low: u32, bits_high: u32, blue: u32) -> [u32; 3] {
    let green_bits = (bits_low & LOW_NIBBLES) | ((bits_high & LOW_NIBBLES) << 4);
    let background = ((bits_low >> 4) & LOW_NIBBLES) | (bits_high & !LOW_NIBBLES);
    // (Wrapping only to say it: no nibble borrows or carries; see above.)
    let green = green_bits.wrapping_sub(background);
    let blue_at = blue.wrapping_add(0x3333_3333).wrapping_sub(background);
    // 13 − (green + blue bits) = 10 − (g − k + u) + 3.
    let red_at = 0xDDDD_DDDD_u32.wrapping_sub(green.wrapping_add(blue));
    [red_at, green.wrapping_add(0x3333_3333), blue_at]
}

/// The inputs' bits from the threshold words (bit 3 of a region's nibble; see
/// [`thresholds`]), four inputs at a time: a multiply moves a group's threshold bits
/// (the rest masked off) into the top nibble, by 28 + k − (4n + 3) for the group's
/// k-th input in nibble n. Every other partial product lands on a bit of its own below
/// bit 28 or beyond bit 31, so none carries into the group; lane 0 (nibbles 0 and 1,
/// whatever they hold) falls out the same way. The tests check every count of every
/// colour in every region.
#[inline(always)]
fn input_bits(red: u32, green: u32, blue: u32) -> u32 {
    const AT: u32 = 0x8888_8888;
    let (red, green, blue) = (red & AT, green & AT, blue & AT);
    // Regions 0–3 (nibbles 2, 3, 6, 7) to bits 28–31; regions 4–5 (nibbles 4, 5) to
    // bits 28–29; regions 0–1 to bits 30–31.
    const FROM_0: u32 = (1 << 17) | (1 << 14) | (1 << 3) | 1;
    const FROM_4: u32 = (1 << 9) | (1 << 6);
    const FROM_0_TO_2: u32 = (1 << 19) | (1 << 16);
    let group = |x: u32, by: u32| x.wrapping_mul(by) >> 28;
    let red_4_to_5_green_0_to_1 = red
        .wrapping_mul(FROM_4)
        .wrapping_add(green.wrapping_mul(FROM_0_TO_2))
        >> 28;
    // Green 2–5 sit in nibbles 6, 7, 4, 5: region 3 above region 4, which no shift
    // up puts in order within 32 bits. The high word of a 64-bit product does: bits
    // 27, 31, 19 and 23 move by 5, 2, 15 and 12 to bits 32–35 (one `umull`).
    const GREEN_2_TO_5: u64 = (1 << 5) | (1 << 2) | (1 << 15) | (1 << 12);
    let green_2_to_5 = ((u64::from(green) * GREEN_2_TO_5) >> 32) as u32 & 0xF;
    group(red, FROM_0)
        | red_4_to_5_green_0_to_1 << 4
        | green_2_to_5 << 8
        | group(blue, FROM_0) << 12
        | (group(blue, FROM_4) & 0b11) << 16
        | 1 << BIAS_INPUT
}

/// The light reached, if any: the trial ends when all six regions register the same
/// light. Ties (two colours in all six regions, possible only at exactly 5 + 5 pixels)
/// go to the colour earlier in [`LightColour::ALL`].
pub fn reached_light(inputs: InputBits<PAPER_INPUTS>) -> Option<LightColour> {
    const ALL_SIX: u32 = (1 << REGIONS) - 1;
    let regions_of = |colour: LightColour| inputs.bits() >> input_index(colour, 0) & ALL_SIX;
    LightColour::ALL
        .into_iter()
        .find(|&colour| regions_of(colour) == ALL_SIX)
}
