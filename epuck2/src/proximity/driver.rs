//! The proximity sensors' driver: [`SCAN`] run over an ADC
//! ([`ProximityAdc`], this crate's trait: one software-started conversion of a
//! sensor's channel), the four pulse lines (embedded-hal `OutputPin`s) and a delay
//! (embedded-hal `DelayNs`), then [`reading::proximity`].
//!
//! Every path out of [`ProximityDriver::scan`], an error included, switches all four
//! emitters off (it tries each pin even if an earlier one fails), so a failed scan
//! leaves no LED lit — unless a pin itself refuses to switch off, which is reported
//! ([`DriverError::Pin`]).
//!
//! ```
//! # use core::convert::Infallible;
//! use epuck2::proximity::driver::{ProximityAdc, ProximityDriver};
//! use epuck2::proximity::reading::{Calibration, Normalisation};
//! # struct Adc; struct Pin; struct Delay;
//! # impl ProximityAdc for Adc { type Error = Infallible;
//! #     fn sample(&mut self, _: usize) -> Result<u16, Infallible> { Ok(3_000) } }
//! # impl embedded_hal::digital::ErrorType for Pin { type Error = Infallible; }
//! # impl embedded_hal::digital::OutputPin for Pin {
//! #     fn set_low(&mut self) -> Result<(), Infallible> { Ok(()) }
//! #     fn set_high(&mut self) -> Result<(), Infallible> { Ok(()) } }
//! # impl embedded_hal::delay::DelayNs for Delay { fn delay_ns(&mut self, _: u32) {} }
//! let mut ir = ProximityDriver::new(Adc, [Pin, Pin, Pin, Pin], Delay, Calibration::NONE, Normalisation::EPUCK2)?;
//! let seen = ir.read()?; // an ADC that reads 3,000 whatever the LEDs do: no reflection
//! assert_eq!(seen.readings, [0.0; 8]);
//! # Ok::<(), epuck2::proximity::driver::DriverError<Infallible, Infallible>>(())
//! ```

use embedded_hal::delay::DelayNs;
use embedded_hal::digital::OutputPin;
use ssrl_nostd::obstacle::Proximity;

use super::error::ReadingError;
use super::reading::{self, Calibration, CalibrationError, Calibrator, Normalisation, Reflection};
use super::scan::{Action, RawScan, SCAN, Scan};
use super::{PULSES, SENSORS, SETTLE_US};

/// One conversion of a proximity sensor's channel, software-started, blocking.
pub trait ProximityAdc {
    /// Why a conversion failed.
    type Error: core::fmt::Debug;

    /// The 12-bit count of IR`sensor` (0–7; the implementation maps it to its ADC
    /// input, [`ADC_CHANNELS`](super::ADC_CHANNELS)). A count beyond 12 bits is
    /// refused by the driver, not trusted.
    fn sample(&mut self, sensor: usize) -> Result<u16, Self::Error>;
}

impl<T: ProximityAdc + ?Sized> ProximityAdc for &mut T {
    type Error = T::Error;
    fn sample(&mut self, sensor: usize) -> Result<u16, T::Error> {
        T::sample(self, sensor)
    }
}

/// Why the driver gave no reading.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum DriverError<A, P> {
    /// The ADC failed.
    Adc(A),
    /// A pulse pin failed.
    Pin(P),
    /// The samples were refused ([`ReadingError`]).
    Reading(ReadingError),
    /// A calibration was refused.
    Calibration(CalibrationError),
}

impl<A, P> From<ReadingError> for DriverError<A, P> {
    fn from(e: ReadingError) -> Self {
        DriverError::Reading(e)
    }
}

/// The eight sensors behind an ADC, four pulse pins and a delay, with a calibration
/// and a normalisation.
pub struct ProximityDriver<A, P, D> {
    adc: A,
    pulses: [P; PULSES],
    delay: D,
    calibration: Calibration,
    normalisation: Normalisation,
}

impl<A, P, D> ProximityDriver<A, P, D>
where
    A: ProximityAdc,
    P: OutputPin,
    D: DelayNs,
{
    /// The driver, its four emitters switched off first.
    pub fn new(
        adc: A,
        pulses: [P; PULSES],
        delay: D,
        calibration: Calibration,
        normalisation: Normalisation,
    ) -> Result<Self, DriverError<A::Error, P::Error>> {
        let mut driver = ProximityDriver {
            adc,
            pulses,
            delay,
            calibration,
            normalisation,
        };
        driver.all_off()?;
        Ok(driver)
    }

    /// Switches every emitter off, trying each pin; the first failure is returned.
    pub fn all_off(&mut self) -> Result<(), DriverError<A::Error, P::Error>> {
        let mut first = Ok(());
        for pin in &mut self.pulses {
            if let Err(e) = pin.set_low()
                && first.is_ok()
            {
                first = Err(DriverError::Pin(e));
            }
        }
        first
    }

    fn step(
        &mut self,
        action: Action,
        scan: &mut Scan,
    ) -> Result<(), DriverError<A::Error, P::Error>> {
        match action {
            Action::Pulse { pulse, on } => {
                let Some(pin) = self.pulses.get_mut(pulse) else {
                    return Ok(());
                };
                if on { pin.set_high() } else { pin.set_low() }.map_err(DriverError::Pin)
            }
            Action::Settle => {
                self.delay.delay_us(SETTLE_US);
                Ok(())
            }
            Action::Sample { sensor, led_on } => {
                let count = self.adc.sample(sensor).map_err(DriverError::Adc)?;
                Ok(scan.record(sensor, led_on, count)?)
            }
        }
    }

    /// Runs the sequence once: the sixteen counts, each checked as
    /// [`Scan::record`](super::scan::Scan::record) does. Every emitter is switched off
    /// before it returns, whatever it returns; the error is the first: a failed step,
    /// else a pin that refused to switch off.
    pub fn scan(&mut self) -> Result<RawScan, DriverError<A::Error, P::Error>> {
        let mut scan = Scan::new();
        let mut result = Ok(());
        for action in SCAN {
            result = self.step(action, &mut scan);
            if result.is_err() {
                break;
            }
        }
        let off = self.all_off();
        result?;
        off?;
        Ok(scan.finish()?)
    }

    /// One reading for the task: a scan, its reflections, the calibration and the
    /// normalisation ([`reading::proximity`]).
    pub fn read(&mut self) -> Result<Proximity, DriverError<A::Error, P::Error>> {
        let raw = self.scan()?;
        Ok(reading::proximity(
            &raw,
            &self.calibration,
            &self.normalisation,
        )?)
    }

    /// One scan's reflections, before calibration (what a calibration averages).
    pub fn reflections(
        &mut self,
    ) -> Result<[Reflection; SENSORS], DriverError<A::Error, P::Error>> {
        let raw = self.scan()?;
        Ok(reading::reflections(&raw, self.normalisation.tolerance())?)
    }

    /// Calibrates over `samples` scans with nothing in range, calling `between` after
    /// each (the firmware waits a control period and feeds its watchdog there), and
    /// keeps the result. A failed scan or a refused calibration leaves the previous
    /// calibration in place.
    pub fn calibrate(
        &mut self,
        samples: u32,
        mut between: impl FnMut(),
    ) -> Result<Calibration, DriverError<A::Error, P::Error>> {
        let mut calibrator = Calibrator::new(samples).map_err(DriverError::Calibration)?;
        loop {
            let r = self.reflections()?;
            let done = calibrator.add(&r);
            between();
            if done {
                break;
            }
        }
        let calibration = calibrator.finish().map_err(DriverError::Calibration)?;
        self.calibration = calibration;
        Ok(calibration)
    }

    /// The calibration in use.
    pub const fn calibration(&self) -> &Calibration {
        &self.calibration
    }

    /// Replaces the calibration.
    pub fn set_calibration(&mut self, calibration: Calibration) {
        self.calibration = calibration;
    }

    /// The normalisation in use.
    pub const fn normalisation(&self) -> &Normalisation {
        &self.normalisation
    }

    /// The ADC, pins and delay back.
    pub fn release(self) -> (A, [P; PULSES], D) {
        (self.adc, self.pulses, self.delay)
    }
}
