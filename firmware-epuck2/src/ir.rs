//! The eight IR proximity sensors on the chip: ADC1 over their analog pins, the four
//! pulse lines, a cycle-counted delay, behind `epuck2::proximity::driver` (which has
//! the facts, their sources in GCtronic's firmware, and the host tests).
//!
//! ADC1, as GCtronic's `proximity_start` starts (`ADCD1`; IN8–IN15 are on ADC1 and
//! ADC2), clocked at PCLK2 / 8 = 10.5 MHz (`STM32_ADC_ADCPRE ADC_CCR_ADCPRE_DIV8` in
//! their `src/mcuconf.h`; stm32f4xx-hal's default, PCLK2 / 2 = 42 MHz, is beyond the
//! ADC's 36 MHz), 12 bits, 112-cycle sampling. One software-started conversion at a
//! time (`Adc::convert`): no timer trigger, no DMA, since TIM2 is this firmware's
//! control tick. `Adc::convert` waits for the end of conversion without a timeout: an
//! ADC that never finishes stalls the loop, and the watchdog resets the robot.

use core::convert::Infallible;

use epuck2::proximity::driver::{ProximityAdc, ProximityDriver};
use epuck2::proximity::reading::{Calibration, Normalisation};
use stm32f4xx_hal::adc::Adc;
use stm32f4xx_hal::adc::config::{AdcConfig, Clock, Resolution, SampleTime};
use stm32f4xx_hal::gpio::{Analog, PB0, PB1, PC0, PC1, PC2, PC3, PC4, PC5};
use stm32f4xx_hal::pac::ADC1;
use stm32f4xx_hal::rcc::Rcc;

use crate::board::IrPulses;

/// The analog inputs of IR0 … IR7 (`epuck2::proximity::SENSOR_PINS`).
pub struct IrPins {
    /// IR0, PC2 (ADC IN12).
    pub ir0: PC2<Analog>,
    /// IR1, PC3 (IN13).
    pub ir1: PC3<Analog>,
    /// IR2, PC4 (IN14).
    pub ir2: PC4<Analog>,
    /// IR3, PC5 (IN15).
    pub ir3: PC5<Analog>,
    /// IR4, PB1 (IN9).
    pub ir4: PB1<Analog>,
    /// IR5, PB0 (IN8).
    pub ir5: PB0<Analog>,
    /// IR6, PC0 (IN10).
    pub ir6: PC0<Analog>,
    /// IR7, PC1 (IN11).
    pub ir7: PC1<Analog>,
}

/// A sensor index beyond IR7 (the driver never asks for one).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NoSuchSensor;

/// ADC1 and the eight analog pins.
pub struct IrAdc {
    adc: Adc<ADC1>,
    pins: IrPins,
}

impl ProximityAdc for IrAdc {
    type Error = NoSuchSensor;
    fn sample(&mut self, sensor: usize) -> Result<u16, NoSuchSensor> {
        const T: SampleTime = SampleTime::Cycles_112;
        let p = &self.pins;
        Ok(match sensor {
            0 => self.adc.convert(&p.ir0, T),
            1 => self.adc.convert(&p.ir1, T),
            2 => self.adc.convert(&p.ir2, T),
            3 => self.adc.convert(&p.ir3, T),
            4 => self.adc.convert(&p.ir4, T),
            5 => self.adc.convert(&p.ir5, T),
            6 => self.adc.convert(&p.ir6, T),
            7 => self.adc.convert(&p.ir7, T),
            _ => return Err(NoSuchSensor),
        })
    }
}

/// A busy-wait delay counted in CPU cycles at 168 MHz (the settle is 260 µs). The
/// step interrupt (50 kHz) and the camera's interrupts can only lengthen it: the
/// reflected samples come at least 260 µs into the pulse, and the pulse a few
/// percent longer than `epuck2::proximity::pulse_on_ns` (still far below the
/// emitters' duty limit at 30 scans a second).
pub struct CycleDelay;

impl embedded_hal::delay::DelayNs for CycleDelay {
    fn delay_ns(&mut self, ns: u32) {
        // 168 cycles per µs: ns × 168 / 1000, rounded up, in u64 (no overflow).
        let cycles =
            (u64::from(ns) * u64::from(epuck2::clocks::SYSCLK_HZ / 1_000_000)).div_ceil(1000);
        cortex_m::asm::delay(u32::try_from(cycles).unwrap_or(u32::MAX));
    }
}

/// The driver on this robot.
pub type Ir =
    ProximityDriver<IrAdc, stm32f4xx_hal::gpio::AnyPin<stm32f4xx_hal::gpio::Output>, CycleDelay>;

/// Why the IR driver gave no reading.
pub type IrError = epuck2::proximity::driver::DriverError<NoSuchSensor, Infallible>;

/// Starts ADC1 (clock, reset, 12 bits, PCLK2 / 8, the HAL's VREFINT calibration) and
/// the driver, its emitters off, uncalibrated (`Calibration::NONE`) and with the
/// default normalisation (`Normalisation::EPUCK2`).
pub fn start(adc1: ADC1, pins: IrPins, pulses: IrPulses, rcc: &mut Rcc) -> Result<Ir, IrError> {
    let config = AdcConfig::default()
        .clock(Clock::Pclk2_div_8)
        .resolution(Resolution::Twelve)
        .default_sample_time(SampleTime::Cycles_112);
    let adc = Adc::new(adc1, true, config, rcc);
    ProximityDriver::new(
        IrAdc { adc, pins },
        pulses,
        CycleDelay,
        Calibration::NONE,
        Normalisation::EPUCK2,
    )
}
