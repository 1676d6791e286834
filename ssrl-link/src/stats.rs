//! Counters both ends keep.

use crate::frame::FrameError;

/// Frames refused by a decoder, by reason; each counter saturates.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FrameErrorCounts {
    /// [`FrameError::TooLong`].
    pub too_long: u32,
    /// [`FrameError::BadCobs`].
    pub bad_cobs: u32,
    /// [`FrameError::TooShort`].
    pub too_short: u32,
    /// [`FrameError::BadCrc`].
    pub bad_crc: u32,
    /// [`FrameError::WrongVersion`].
    pub wrong_version: u32,
    /// [`FrameError::WrongDirection`].
    pub wrong_direction: u32,
    /// [`FrameError::UnknownMessage`].
    pub unknown_message: u32,
    /// [`FrameError::Malformed`].
    pub malformed: u32,
    /// [`FrameError::NonCanonical`].
    pub non_canonical: u32,
    /// [`FrameError::WrongTask`].
    pub wrong_task: u32,
}

impl FrameErrorCounts {
    /// Counts one refused frame.
    pub fn record(&mut self, err: &FrameError) {
        let counter = match err {
            FrameError::TooLong => &mut self.too_long,
            FrameError::BadCobs => &mut self.bad_cobs,
            FrameError::TooShort => &mut self.too_short,
            FrameError::BadCrc => &mut self.bad_crc,
            FrameError::WrongVersion { .. } => &mut self.wrong_version,
            FrameError::WrongDirection { .. } => &mut self.wrong_direction,
            FrameError::UnknownMessage { .. } => &mut self.unknown_message,
            FrameError::Malformed { .. } => &mut self.malformed,
            FrameError::NonCanonical { .. } => &mut self.non_canonical,
            FrameError::WrongTask { .. } => &mut self.wrong_task,
        };
        *counter = counter.saturating_add(1);
    }

    /// All refused frames.
    pub fn total(&self) -> u32 {
        [
            self.too_long,
            self.bad_cobs,
            self.too_short,
            self.bad_crc,
            self.wrong_version,
            self.wrong_direction,
            self.unknown_message,
            self.malformed,
            self.non_canonical,
            self.wrong_task,
        ]
        .iter()
        .fold(0u32, |sum, &n| sum.saturating_add(n))
    }
}
