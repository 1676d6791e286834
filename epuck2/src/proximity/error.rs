//! Why a scan gave no reading: one error type for the scan's record (`scan`) and the
//! reading made from it (`reading`), the two modules above this one.

/// Why a scan gave no reading.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum ReadingError {
    /// A sensor index beyond IR7.
    NoSuchSensor {
        /// The index given.
        sensor: usize,
    },
    /// A count beyond the ADC's 12 bits.
    OutOfRange {
        /// IR0 … IR7.
        sensor: usize,
        /// Which sample.
        led_on: bool,
        /// The count.
        count: u16,
    },
    /// The same sample recorded twice in one scan.
    Repeated {
        /// IR0 … IR7.
        sensor: usize,
        /// Which sample.
        led_on: bool,
    },
    /// A sample the scan never took.
    Missing {
        /// IR0 … IR7.
        sensor: usize,
        /// Which sample.
        led_on: bool,
    },
    /// The ambient sample at 0: ambient light saturates the phototransistor, so the
    /// emitter's pulse cannot lower the count.
    AmbientSaturated {
        /// IR0 … IR7.
        sensor: usize,
    },
    /// The reflected sample at 0, with a reflection short of full scale: the true
    /// reflection is larger than the count shows, by an unknown amount.
    ReflectionSaturated {
        /// IR0 … IR7.
        sensor: usize,
    },
    /// The LED-on count above the LED-off one by more than the tolerance: the light
    /// changed between the samples, or a pin is wrong.
    ReflectedAboveAmbient {
        /// IR0 … IR7.
        sensor: usize,
        /// LED off.
        ambient: u16,
        /// LED on.
        reflected: u16,
    },
}

impl core::fmt::Display for ReadingError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        core::fmt::Debug::fmt(self, f)
    }
}

impl core::error::Error for ReadingError {}
