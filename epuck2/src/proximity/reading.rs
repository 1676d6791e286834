//! From a scan's counts to the task's reading: ambient subtraction ([`reflections`]),
//! the calibration offset ([`Calibration`], [`Calibrator`]), normalisation and contact
//! ([`Normalisation`], [`proximity`]). The module docs of [`super`] say where each
//! rule comes from and which are this firmware's choices.
//!
//! ```
//! use epuck2::proximity::reading::{proximity, Calibration, Normalisation};
//! use epuck2::proximity::scan::RawScan;
//! let mut raw = RawScan { ambient: [3_900; 8], reflected: [3_880; 8] }; // 20 counts of reflection
//! raw.reflected[0] = 3_900 - 1_000; // something ahead on the right: 1,000 counts
//! let calibration = Calibration::new([20.0; 8])?; // what each sensor reads with nothing near
//! let p = proximity(&raw, &calibration, &Normalisation::EPUCK2)?;
//! assert_eq!(p.readings[1], 0.0);
//! assert!((p.readings[0] - 980.0 / 3731.0).abs() < 1e-6);
//! assert!(!p.contact);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use ssrl_nostd::obstacle::Proximity;

use super::SENSORS;
use super::error::ReadingError;
use super::scan::RawScan;

/// One sensor's reflection, ADC counts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Reflection {
    /// ambient − reflected, 0 when the difference is negative within the tolerance.
    pub counts: u16,
    /// The reflected sample was at 0: the reflection is at least `counts`.
    pub saturated: bool,
}

/// The reflection of one sensor from its two counts (each ≤ 4095, as a
/// [`Scan`](super::scan::Scan) keeps them): ambient − reflected; a negative difference
/// of at most `tolerance` counts is 0, a larger one is refused; an ambient count of 0 is
/// refused ([`ReadingError::AmbientSaturated`]); a reflected count of 0 is kept, marked
/// [`saturated`](Reflection::saturated) (for [`proximity`] to judge).
pub fn reflection(
    sensor: usize,
    ambient: u16,
    reflected: u16,
    tolerance: u16,
) -> Result<Reflection, ReadingError> {
    if ambient == 0 {
        return Err(ReadingError::AmbientSaturated { sensor });
    }
    if reflected > ambient {
        if reflected - ambient > tolerance {
            return Err(ReadingError::ReflectedAboveAmbient {
                sensor,
                ambient,
                reflected,
            });
        }
        return Ok(Reflection {
            counts: 0,
            saturated: false,
        });
    }
    Ok(Reflection {
        counts: ambient - reflected,
        saturated: reflected == 0,
    })
}

/// The eight reflections of a scan, or the first sensor's refusal.
pub fn reflections(raw: &RawScan, tolerance: u16) -> Result<[Reflection; SENSORS], ReadingError> {
    let mut out = [Reflection {
        counts: 0,
        saturated: false,
    }; SENSORS];
    for (sensor, slot) in out.iter_mut().enumerate() {
        *slot = reflection(
            sensor,
            raw.ambient[sensor],
            raw.reflected[sensor],
            tolerance,
        )?;
    }
    Ok(out)
}

/// The largest calibration offset accepted, counts: a quarter of [`FULL_SCALE`]. A
/// sensor with nothing in range reads noise (Enki's sd is 10 units); an offset this
/// high means something was in range while calibrating. A choice.
pub const MAX_OFFSET: f32 = FULL_SCALE / 4.0;

/// Why a calibration was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum CalibrationError {
    /// An offset that is NaN or infinite.
    NonFinite {
        /// IR0 … IR7.
        sensor: usize,
    },
    /// An offset below 0.
    Negative {
        /// IR0 … IR7.
        sensor: usize,
    },
    /// An offset above [`MAX_OFFSET`].
    TooHigh {
        /// IR0 … IR7.
        sensor: usize,
    },
    /// A calibration of no samples.
    NoSamples,
    /// A calibrator finished before its samples were all in.
    Incomplete {
        /// Samples added.
        added: u32,
        /// Samples wanted.
        wanted: u32,
    },
}

impl core::fmt::Display for CalibrationError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        core::fmt::Debug::fmt(self, f)
    }
}

impl core::error::Error for CalibrationError {}

/// What each sensor reads with nothing in range, counts (GCtronic's `initValue`): a
/// calibrated reflection is the reflection minus it, at least 0.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Calibration {
    offsets: [f32; SENSORS],
}

impl Calibration {
    /// No offsets: the reflection as it is.
    pub const NONE: Calibration = Calibration {
        offsets: [0.0; SENSORS],
    };

    /// Offsets for IR0 … IR7, each finite and in [0, [`MAX_OFFSET`]].
    pub fn new(offsets: [f32; SENSORS]) -> Result<Calibration, CalibrationError> {
        for (sensor, &o) in offsets.iter().enumerate() {
            if !o.is_finite() {
                return Err(CalibrationError::NonFinite { sensor });
            }
            if o < 0.0 {
                return Err(CalibrationError::Negative { sensor });
            }
            if o > MAX_OFFSET {
                return Err(CalibrationError::TooHigh { sensor });
            }
        }
        Ok(Calibration { offsets })
    }

    /// The offsets, counts.
    pub const fn offsets(&self) -> &[f32; SENSORS] {
        &self.offsets
    }
}

/// GCtronic's sample count for a calibration (`calibrationNumSamples == 100`).
pub const CALIBRATION_SAMPLES: u32 = 100;

/// The calibration in progress: the sum of each sensor's reflections over a number of
/// scans with nothing in range; [`finish`](Self::finish) gives their mean.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Calibrator {
    sums: [u32; SENSORS],
    added: u32,
    wanted: u32,
}

impl Calibrator {
    /// A calibration over `samples` scans (≥ 1: [`CalibrationError::NoSamples`]).
    pub const fn new(samples: u32) -> Result<Calibrator, CalibrationError> {
        if samples == 0 {
            return Err(CalibrationError::NoSamples);
        }
        Ok(Calibrator {
            sums: [0; SENSORS],
            added: 0,
            wanted: samples,
        })
    }

    /// Adds one scan's reflections; returns whether all the samples are in. A scan
    /// past the last is ignored (the sums stay those of the samples wanted).
    pub fn add(&mut self, reflections: &[Reflection; SENSORS]) -> bool {
        if self.added < self.wanted {
            for (sum, r) in self.sums.iter_mut().zip(reflections) {
                // ≤ 4095 per scan: a u32 holds a million scans' sum.
                *sum = sum.saturating_add(u32::from(r.counts));
            }
            self.added += 1;
        }
        self.is_complete()
    }

    /// Whether every sample is in.
    pub const fn is_complete(&self) -> bool {
        self.added >= self.wanted
    }

    /// The mean reflection of each sensor as its offset, validated as
    /// [`Calibration::new`] does; [`CalibrationError::Incomplete`] before every sample
    /// is in.
    pub fn finish(&self) -> Result<Calibration, CalibrationError> {
        if !self.is_complete() {
            return Err(CalibrationError::Incomplete {
                added: self.added,
                wanted: self.wanted,
            });
        }
        let n = self.wanted as f32;
        let mut offsets = [0.0; SENSORS];
        for (o, &sum) in offsets.iter_mut().zip(&self.sums) {
            *o = sum as f32 / n;
        }
        Calibration::new(offsets)
    }
}

/// The counts of calibrated reflection that read 1 by default: Enki's maximum
/// response `m` (`ssrl-proximity`'s `M`), one count taken as one Enki unit.
pub const FULL_SCALE: f32 = 3731.0;

/// The reading at and above which the robot counts as touching, by default (module
/// docs of [`super`]: ~0.4 cm from touching under Enki's response).
pub const CONTACT_THRESHOLD: f32 = 0.9;

/// A negative difference (LED on above LED off) still taken as 0, counts, by default:
/// 64 (1.6 % of the range, six times Enki's noise sd). A choice.
pub const AMBIENT_TOLERANCE: u16 = 64;

/// Why a normalisation was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum NormalisationError {
    /// `full_scale` not finite, or not above 0 and at most 4095.
    FullScale,
    /// `contact` not in (0, 1].
    Contact,
}

impl core::fmt::Display for NormalisationError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        core::fmt::Debug::fmt(self, f)
    }
}

impl core::error::Error for NormalisationError {}

/// How calibrated counts become the task's reading: `min(counts / full_scale, 1)`,
/// contact at `contact` and above, negative differences up to `tolerance` taken as 0.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Normalisation {
    full_scale: f32,
    contact: f32,
    tolerance: u16,
}

impl Normalisation {
    /// [`FULL_SCALE`], [`CONTACT_THRESHOLD`], [`AMBIENT_TOLERANCE`].
    pub const EPUCK2: Normalisation = Normalisation {
        full_scale: FULL_SCALE,
        contact: CONTACT_THRESHOLD,
        tolerance: AMBIENT_TOLERANCE,
    };

    /// A normalisation with `full_scale` counts reading 1 (finite, in (0, 4095]),
    /// contact from `contact` (in (0, 1]) and a tolerance of `tolerance` counts.
    pub fn new(
        full_scale: f32,
        contact: f32,
        tolerance: u16,
    ) -> Result<Normalisation, NormalisationError> {
        if !(full_scale.is_finite() && full_scale > 0.0 && full_scale <= f32::from(super::ADC_MAX))
        {
            return Err(NormalisationError::FullScale);
        }
        if !(contact > 0.0 && contact <= 1.0) {
            return Err(NormalisationError::Contact);
        }
        Ok(Normalisation {
            full_scale,
            contact,
            tolerance,
        })
    }

    /// The counts that read 1.
    pub const fn full_scale(&self) -> f32 {
        self.full_scale
    }

    /// The contact threshold.
    pub const fn contact(&self) -> f32 {
        self.contact
    }

    /// The tolerance, counts.
    pub const fn tolerance(&self) -> u16 {
        self.tolerance
    }

    /// One sensor's reading from its reflection and offset, in [0, 1]: a saturated
    /// reflection is refused unless it already reads 1.
    pub fn reading(
        &self,
        sensor: usize,
        reflection: Reflection,
        offset: f32,
    ) -> Result<f32, ReadingError> {
        let calibrated = (f32::from(reflection.counts) - offset).max(0.0);
        let reading = calibrated / self.full_scale;
        if reflection.saturated && reading < 1.0 {
            return Err(ReadingError::ReflectionSaturated { sensor });
        }
        Ok(reading.min(1.0))
    }
}

/// The task's observation from a scan: every reading in [0, 1], contact when one is
/// at or above the threshold; the first sensor's refusal otherwise.
pub fn proximity(
    raw: &RawScan,
    calibration: &Calibration,
    normalisation: &Normalisation,
) -> Result<Proximity, ReadingError> {
    let found = reflections(raw, normalisation.tolerance)?;
    let mut readings = [0.0; SENSORS];
    for (sensor, ((reading, &r), &offset)) in readings
        .iter_mut()
        .zip(&found)
        .zip(calibration.offsets())
        .enumerate()
    {
        *reading = normalisation.reading(sensor, r, offset)?;
    }
    let contact = readings.iter().any(|&r| r >= normalisation.contact);
    Ok(Proximity { readings, contact })
}
