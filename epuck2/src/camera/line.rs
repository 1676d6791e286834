//! From a captured band of RGB565 rows to the controller's 60-pixel classified line.
//!
//! 1. **Bins.** The band's columns are split into 60 bins of (nearly) equal width —
//!    bin *k* holds columns `⌊k·W/60⌋ … ⌊(k+1)·W/60⌋ − 1`, so 160 columns give bins of 2
//!    or 3 — and every pixel of every row of a bin is averaged: 16–24 samples per
//!    output pixel in the [`LINE_BAND`](super::po8030::CaptureConfig::LINE_BAND)
//!    capture, which averages the sensor noise down by 4–5×.
//! 2. **Orientation.** Output pixel 0 is on the robot's *right*
//!    ([`ssrl_nostd::paper::vision`]). An upright, unmirrored image has column 0 on the
//!    robot's left (the e-puck2 firmware sets no mirroring for the PO8030), so the
//!    default [`Orientation::Column0Left`] reverses the bins.
//! 3. **White balance** (optional): per-channel gains measured once on the arena's
//!    neutral wall ([`WhiteBalance::from_neutral`]) undo a colour cast of the light
//!    or the sensor.
//! 4. **Classification** ([`Classifier`]): a pixel is a light of its strongest channel
//!    when that channel reaches `min_level` and leads the second strongest by at least
//!    `max(min_margin, strongest × relative_margin_percent / 100)`; otherwise it is
//!    background.
//!
//! ## Why not [`Pixel::from_rgb`]
//!
//! `from_rgb` (one channel ≥ 128, ahead of both others by ≥ 64) fits the simulator's
//! saturated colours. A real sensor's lights are dimmer or brighter with exposure,
//! and its walls take the colour of the room's light. The [`Classifier::DEFAULT`]
//! thresholds (level 80, margin max(48, 25 %)) accept a light at half the brightness
//! `from_rgb` needs — a dim red (100, 30, 25) — and still call a grey wall background
//! under a ±25 % cast on any channel: a 25 % cast gives a mid-grey wall (≈ 115) a lead
//! of ≈ 30, and 48 leaves four standard deviations of a bin's noise (σ ≈ 4 for 12
//! levels per sample over 16–24 samples). The relative margin is what keeps a bright,
//! tinted wall (250, 200, 200) from passing as red. Casts beyond ±25 % need the white
//! balance. The host tests hold both claims on
//! seeded, noisy, colour-cast synthetic frames. What no threshold fixes: a light so
//! bright it saturates to white (it reads background); auto exposure, which meters the
//! capture window, is the defence.
//!
//! ## Field of view
//!
//! The 60 output pixels span the sensor's whole 640-column width. The simulator models
//! Enki's linear camera, 60° over 60 pixels; Cyberbotics' Webots model of the e-puck
//! and e-puck2 (`E-puck.proto`, `camera_fieldOfView 0.84`) gives the real camera
//! 0.84 rad ≈ 48°. No window can widen a lens: on the robot each pixel sees ≈ 0.8°
//! rather than 1°, so a light looks ≈ 25 % wider than in the simulator at the same
//! distance. The 48° is Cyberbotics' figure, not a measurement of a PO8030 lens.
//!
//! ```
//! use epuck2::camera::line::{Band, LineReducer, rgb565};
//! use ssrl_nostd::paper::vision::{Pixel, CAMERA_PIXELS};
//!
//! // A 160 × 1 band, grey, with a red light in columns 0–39 (the robot's far left).
//! let mut bytes = [0u8; 320];
//! for col in 0..160 {
//!     let px = if col < 40 { rgb565(230, 30, 30) } else { rgb565(110, 110, 110) };
//!     bytes[2 * col..2 * col + 2].copy_from_slice(&px.to_be_bytes());
//! }
//! let words: Vec<u32> = bytes.chunks(4).map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect();
//! let band = Band::new(&words, 160, 1)?;
//! let mut line = [Pixel::Background; CAMERA_PIXELS];
//! LineReducer::default().reduce(&band, &mut line);
//! assert_eq!(line[59], Pixel::RED);        // far left
//! assert_eq!(line[0], Pixel::Background);  // far right
//! # Ok::<(), epuck2::camera::line::BandError>(())
//! ```

use ssrl_nostd::paper::vision::{CAMERA_PIXELS, CameraLine, LightColour, Pixel};

/// An 8-bit-per-channel colour.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Rgb8 {
    /// Red.
    pub r: u8,
    /// Green.
    pub g: u8,
    /// Blue.
    pub b: u8,
}

/// Packs 8-bit channels into RGB565 (R in bits 15–11, G 10–5, B 4–0), truncating.
pub const fn rgb565(r: u8, g: u8, b: u8) -> u16 {
    ((r as u16 >> 3) << 11) | ((g as u16 >> 2) << 5) | (b as u16 >> 3)
}

/// Expands RGB565 to 8 bits per channel, replicating the top bits into the low ones
/// (so 0x1F becomes 255, not 248).
pub const fn rgb565_to_rgb8(pixel: u16) -> Rgb8 {
    let r5 = ((pixel >> 11) & 0x1F) as u8;
    let g6 = ((pixel >> 5) & 0x3F) as u8;
    let b5 = (pixel & 0x1F) as u8;
    Rgb8 {
        r: (r5 << 3) | (r5 >> 2),
        g: (g6 << 2) | (g6 >> 4),
        b: (b5 << 3) | (b5 >> 2),
    }
}

/// Why a buffer is not a band.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum BandError {
    /// Fewer columns than output pixels (60), or no rows.
    TooSmall,
    /// The buffer's length is not `width × rows × 2` bytes.
    Length {
        /// Bytes the shape needs.
        expected: usize,
        /// Bytes the buffer holds.
        found: usize,
    },
}

/// A captured band: `rows` rows of `width` RGB565 pixels in the 32-bit words the DCMI's
/// DMA writes. The DCMI packs four received bytes per word, the first in bits 7–0, so a
/// word's little-endian bytes are the bytes in the order the sensor sent them; each
/// pixel is two bytes, high byte (R, top of G) first.
#[derive(Clone, Copy, Debug)]
pub struct Band<'a> {
    words: &'a [u32],
    width: usize,
    rows: usize,
}

impl<'a> Band<'a> {
    /// Checks the shape against the buffer.
    pub fn new(words: &'a [u32], width: usize, rows: usize) -> Result<Band<'a>, BandError> {
        if width < CAMERA_PIXELS || rows == 0 {
            return Err(BandError::TooSmall);
        }
        let expected = width.saturating_mul(rows).saturating_mul(2);
        let found = words.len().saturating_mul(4);
        if expected != found {
            return Err(BandError::Length { expected, found });
        }
        Ok(Band { words, width, rows })
    }

    /// Columns per row.
    pub const fn width(&self) -> usize {
        self.width
    }

    /// Rows.
    pub const fn rows(&self) -> usize {
        self.rows
    }

    /// The pixel at `row`, `col` as RGB565, or `None` outside the band.
    pub fn pixel(&self, row: usize, col: usize) -> Option<u16> {
        if row >= self.rows || col >= self.width {
            return None;
        }
        let index = row * self.width + col;
        let word = *self.words.get(index / 2)?;
        // Pixel 2k is bytes 0–1 of word k, pixel 2k + 1 bytes 2–3; first byte = high.
        let half = if index.is_multiple_of(2) {
            word
        } else {
            word >> 16
        };
        Some((half as u16).swap_bytes())
    }
}

/// Per-channel gains, 256 = ×1, that map the arena's neutral wall to grey.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct WhiteBalance {
    gains_q8: [u16; 3],
}

/// Why a white balance could not be measured.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum WhiteBalanceError {
    /// A channel of the reference is below 16 of 255: too dark to measure a gain.
    TooDark,
}

impl WhiteBalance {
    /// No correction.
    pub const IDENTITY: WhiteBalance = WhiteBalance { gains_q8: [256; 3] };

    /// The gains that turn `neutral` (the mean colour of the arena's wall, under the
    /// arena's light) into a grey of the same mean level; each gain within ×¼ – ×4.
    pub fn from_neutral(neutral: Rgb8) -> Result<WhiteBalance, WhiteBalanceError> {
        let channels = [neutral.r, neutral.g, neutral.b];
        if channels.iter().any(|&c| c < 16) {
            return Err(WhiteBalanceError::TooDark);
        }
        let sum: u32 = channels.iter().map(|&c| u32::from(c)).sum();
        let mut gains_q8 = [256; 3];
        for (gain, &c) in gains_q8.iter_mut().zip(&channels) {
            // mean / c in Q8, rounded: (sum/3 · 256) / c = sum · 256 / (3c).
            let g = (sum * 256 + 3 * u32::from(c) / 2) / (3 * u32::from(c));
            *gain = g.clamp(64, 1024) as u16;
        }
        Ok(WhiteBalance { gains_q8 })
    }

    /// The gains, Q8 (256 = ×1), R, G, B.
    pub const fn gains_q8(&self) -> [u16; 3] {
        self.gains_q8
    }

    /// Applies the gains, saturating at 255.
    pub fn apply(&self, c: Rgb8) -> Rgb8 {
        let scale = |v: u8, g: u16| ((u32::from(v) * u32::from(g) + 128) >> 8).min(255) as u8;
        Rgb8 {
            r: scale(c.r, self.gains_q8[0]),
            g: scale(c.g, self.gains_q8[1]),
            b: scale(c.b, self.gains_q8[2]),
        }
    }
}

/// The light-or-background decision for one (averaged, balanced) pixel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Classifier {
    /// The strongest channel must reach this (0–255).
    pub min_level: u8,
    /// It must lead the second strongest by at least this …
    pub min_margin: u8,
    /// … and by at least this percentage of its own value.
    pub relative_margin_percent: u8,
}

impl Classifier {
    /// Level 80, margin max(48, 25 % of the strongest channel): see the module docs.
    pub const DEFAULT: Classifier = Classifier {
        min_level: 80,
        min_margin: 48,
        relative_margin_percent: 25,
    };

    /// Classifies one pixel. Ties for the strongest channel are background.
    ///
    /// ```
    /// use epuck2::camera::line::{Classifier, Rgb8};
    /// use ssrl_nostd::paper::vision::Pixel;
    /// let c = Classifier::DEFAULT;
    /// assert_eq!(c.classify(Rgb8 { r: 100, g: 30, b: 25 }), Pixel::RED);   // dim red
    /// assert_eq!(c.classify(Rgb8 { r: 160, g: 128, b: 128 }), Pixel::Background); // +25 % red cast
    /// assert_eq!(c.classify(Rgb8 { r: 250, g: 200, b: 200 }), Pixel::Background); // bright pink wall
    /// ```
    pub fn classify(&self, c: Rgb8) -> Pixel {
        let channels = [
            (c.r, LightColour::Red),
            (c.g, LightColour::Green),
            (c.b, LightColour::Blue),
        ];
        let mut best = channels[0];
        let mut second = 0u8;
        for &(v, colour) in &channels[1..] {
            if v > best.0 {
                second = best.0;
                best = (v, colour);
            } else if v > second {
                second = v;
            }
        }
        let (level, colour) = best;
        let relative =
            (u16::from(level) * u16::from(self.relative_margin_percent) / 100).min(255) as u8;
        let margin = self.min_margin.max(relative);
        // `second` ≤ level, so the subtraction cannot wrap.
        if level >= self.min_level && level - second >= margin && level > second {
            Pixel::Light(colour)
        } else {
            Pixel::Background
        }
    }
}

impl Default for Classifier {
    fn default() -> Classifier {
        Classifier::DEFAULT
    }
}

/// Which side of the robot the band's column 0 is on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Orientation {
    /// Column 0 is on the robot's left (an upright, unmirrored image): the line is the
    /// bins reversed.
    #[default]
    Column0Left,
    /// Column 0 is on the robot's right (a horizontally mirrored image).
    Column0Right,
}

/// The band → line reduction, with its white balance, classifier and orientation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct LineReducer {
    /// Gains applied to each bin's mean before classifying.
    pub white_balance: WhiteBalance,
    /// The decision.
    pub classifier: Classifier,
    /// Where column 0 is.
    pub orientation: Orientation,
}

impl Default for WhiteBalance {
    fn default() -> WhiteBalance {
        WhiteBalance::IDENTITY
    }
}

impl LineReducer {
    /// The mean colour of each of the 60 bins, in line order (pixel 0 on the robot's
    /// right), before white balance.
    pub fn means(&self, band: &Band<'_>) -> [Rgb8; CAMERA_PIXELS] {
        let mut out = [Rgb8::default(); CAMERA_PIXELS];
        for bin in 0..CAMERA_PIXELS {
            let first = bin * band.width / CAMERA_PIXELS;
            let end = (bin + 1) * band.width / CAMERA_PIXELS;
            let (mut r, mut g, mut b, mut n) = (0u32, 0u32, 0u32, 0u32);
            for row in 0..band.rows {
                for col in first..end {
                    if let Some(px) = band.pixel(row, col) {
                        let c = rgb565_to_rgb8(px);
                        r += u32::from(c.r);
                        g += u32::from(c.g);
                        b += u32::from(c.b);
                        n += 1;
                    }
                }
            }
            let line_index = match self.orientation {
                Orientation::Column0Left => CAMERA_PIXELS - 1 - bin,
                Orientation::Column0Right => bin,
            };
            // Band::new guarantees width ≥ 60, so every bin has a column (n ≥ 1); the
            // max(1) only keeps the division total.
            let n = n.max(1);
            let mean = |sum: u32| ((sum + n / 2) / n) as u8;
            if let Some(slot) = out.get_mut(line_index) {
                *slot = Rgb8 {
                    r: mean(r),
                    g: mean(g),
                    b: mean(b),
                };
            }
        }
        out
    }

    /// Fills `line` with the classified band.
    pub fn reduce(&self, band: &Band<'_>, line: &mut CameraLine) {
        let means = self.means(band);
        for (pixel, mean) in line.iter_mut().zip(means.iter()) {
            *pixel = self.classifier.classify(self.white_balance.apply(*mean));
        }
    }
}
