//! The pulse/sample sequence of one reading of the eight sensors, and a scan's record
//! of the sixteen samples it takes (each sensor with its emitter off, then on).
//!
//! [`SCAN`] is the sequence as data: for each pulse line in turn, sample its two
//! sensors with every emitter off (ambient), switch it on, wait [`SETTLE_US`], sample
//! the two again (reflected), switch it off. [`Scan`] collects the samples in whatever
//! order they come, refuses a count beyond 12 bits, a sensor beyond IR7 and a sample
//! taken twice, and [`Scan::finish`] refuses a scan that misses one.
//!
//! ```
//! use epuck2::proximity::scan::{Action, Scan, SCAN};
//! let mut scan = Scan::new();
//! for action in SCAN {
//!     if let Action::Sample { sensor, led_on } = action {
//!         // A dim ambient light at 3,900 counts; each LED's reflection takes 500 off.
//!         scan.record(sensor, led_on, if led_on { 3_400 } else { 3_900 })?;
//!     }
//! }
//! let raw = scan.finish()?;
//! assert_eq!((raw.ambient[7], raw.reflected[7]), (3_900, 3_400));
//! # Ok::<(), epuck2::proximity::error::ReadingError>(())
//! ```
//!
//! [`SETTLE_US`]: super::SETTLE_US

use super::error::ReadingError;
use super::{ADC_MAX, PULSE_SENSORS, PULSES, SENSORS};

/// One step of the sequence.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Action {
    /// Drive pulse line `pulse` (0–3) high (`on`) or low.
    Pulse {
        /// PULSE_0 … PULSE_3.
        pulse: usize,
        /// High: the pair's emitters on.
        on: bool,
    },
    /// Wait [`SETTLE_US`](super::SETTLE_US) for the lit phototransistors to settle.
    Settle,
    /// Convert `sensor`'s channel; `led_on` says which of its two samples this is.
    Sample {
        /// IR0 … IR7.
        sensor: usize,
        /// Whether the sensor's emitter is on (the reflected sample) or off (ambient).
        led_on: bool,
    },
}

/// Steps of one pulse line: two ambient samples, on, settle, two reflected, off.
pub const STEPS_PER_PULSE: usize = 7;

/// The whole sequence, 28 steps: PULSE_0's pair, then PULSE_1's, PULSE_2's, PULSE_3's.
pub const SCAN: [Action; PULSES * STEPS_PER_PULSE] = sequence();

const fn sequence() -> [Action; PULSES * STEPS_PER_PULSE] {
    let mut out = [Action::Settle; PULSES * STEPS_PER_PULSE];
    let mut pulse = 0;
    while pulse < PULSES {
        let [a, b] = PULSE_SENSORS[pulse];
        let at = pulse * STEPS_PER_PULSE;
        out[at] = Action::Sample {
            sensor: a,
            led_on: false,
        };
        out[at + 1] = Action::Sample {
            sensor: b,
            led_on: false,
        };
        out[at + 2] = Action::Pulse { pulse, on: true };
        out[at + 3] = Action::Settle;
        out[at + 4] = Action::Sample {
            sensor: a,
            led_on: true,
        };
        out[at + 5] = Action::Sample {
            sensor: b,
            led_on: true,
        };
        out[at + 6] = Action::Pulse { pulse, on: false };
        pulse += 1;
    }
    out
}

/// The sixteen counts of a complete scan, each at most [`ADC_MAX`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct RawScan {
    /// IR0 … IR7 with their emitters off.
    pub ambient: [u16; SENSORS],
    /// IR0 … IR7 with their emitters on, [`SETTLE_US`](super::SETTLE_US) into the pulse.
    pub reflected: [u16; SENSORS],
}

/// A scan in progress: which of the sixteen samples have come, and their counts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Scan {
    ambient: [Option<u16>; SENSORS],
    reflected: [Option<u16>; SENSORS],
}

impl Default for Scan {
    fn default() -> Self {
        Scan::new()
    }
}

impl Scan {
    /// No sample yet.
    pub const fn new() -> Scan {
        Scan {
            ambient: [None; SENSORS],
            reflected: [None; SENSORS],
        }
    }

    /// Records `sensor`'s ambient (`led_on` false) or reflected count. Refused, and
    /// nothing recorded: a sensor beyond IR7 ([`ReadingError::NoSuchSensor`]), a count
    /// beyond 12 bits ([`ReadingError::OutOfRange`]), a sample already recorded
    /// ([`ReadingError::Repeated`]).
    pub fn record(&mut self, sensor: usize, led_on: bool, count: u16) -> Result<(), ReadingError> {
        let slots = if led_on {
            &mut self.reflected
        } else {
            &mut self.ambient
        };
        let Some(slot) = slots.get_mut(sensor) else {
            return Err(ReadingError::NoSuchSensor { sensor });
        };
        if count > ADC_MAX {
            return Err(ReadingError::OutOfRange {
                sensor,
                led_on,
                count,
            });
        }
        if slot.is_some() {
            return Err(ReadingError::Repeated { sensor, led_on });
        }
        *slot = Some(count);
        Ok(())
    }

    /// The complete scan; [`ReadingError::Missing`] names the first sample (in sensor
    /// order, ambient before reflected) that never came.
    pub fn finish(&self) -> Result<RawScan, ReadingError> {
        let mut raw = RawScan {
            ambient: [0; SENSORS],
            reflected: [0; SENSORS],
        };
        for sensor in 0..SENSORS {
            for (led_on, from, to) in [
                (false, &self.ambient, &mut raw.ambient),
                (true, &self.reflected, &mut raw.reflected),
            ] {
                match from[sensor] {
                    Some(count) => to[sensor] = count,
                    None => return Err(ReadingError::Missing { sensor, led_on }),
                }
            }
        }
        Ok(raw)
    }
}
