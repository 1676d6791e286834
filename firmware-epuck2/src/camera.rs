//! The camera on the robot: the PO8030's clock and I²C set-up, then one DCMI
//! snapshot of the line band per control step, by DMA into a static buffer, reduced
//! to the 60-pixel line by `epuck2::camera::line`.
//!
//! Pins and settings are GCtronic's (the table in `epuck2::camera`): MCLK 21 MHz on
//! PA0 (TIM5 CH1), I²C1 on PB8/PB9 at 200 kHz, DCMI on PA4/PA6/PB6/PB7/PC6/PC7/
//! PE0/PE1/PE4/PE5/PE6 (AF13), pixel clock on the rising edge, DMA2 channel 1.

use epuck2::camera::line::{Band, LineReducer};
use epuck2::camera::po8030::{CaptureConfig, Po8030, Po8030Error};
use epuck2::clocks::{TIMCLK1_HZ, TimerPeriod};
use ssrl_nostd::paper::vision::CameraLine;
use stm32f4xx_hal::dma::config::{DmaConfig, FifoThreshold, Priority};
use stm32f4xx_hal::dma::traits::StreamISR;
use stm32f4xx_hal::dma::{PeripheralToMemory, Stream1, StreamsTuple, Transfer};
use stm32f4xx_hal::gpio::{gpioa, gpiob, gpioc, gpioe};
use stm32f4xx_hal::i2c::{self, DutyCycle, I2c, Mode};
use stm32f4xx_hal::pac::{DCMI, DMA2, I2C1, TIM5};
use stm32f4xx_hal::prelude::*;
use stm32f4xx_hal::rcc::Rcc;
use stm32f4xx_hal::timer::PwmHzManager;

/// The capture: the whole width and rows 224–255, ×4 both ways to 160 × 8 (see
/// `CaptureConfig::LINE_BAND`).
pub const CAPTURE: CaptureConfig = CaptureConfig::LINE_BAND;
/// The band's size in 32-bit DMA words: 160 × 8 × 2 B / 4 = 640 (2,560 B of RAM).
pub const BAND_WORDS: usize = CAPTURE.bytes() / 4;
/// The sensor's clock, Hz (`cam_start`: a 42 MHz count, period 2).
pub const MCLK_HZ: u32 = 21_000_000;
/// How long the sensor gets after its clock starts (`cam_start`: "Give time for the
/// clock to be stable and the camera to wake-up", 1000 ms).
const WAKE_CYCLES: u32 = epuck2::clocks::SYSCLK_HZ;
/// A capture that has not finished after this long has failed: 250 ms, over two
/// frames even at a low auto-exposure frame rate (the sensor's frame rate at 21 MHz
/// is not published; the log reports the measured capture time).
const TIMEOUT_CYCLES: u32 = epuck2::clocks::SYSCLK_HZ / 4;

type Band2560 = &'static mut [u32; BAND_WORDS];
type CaptureTransfer = Transfer<Stream1<DMA2>, 1, DCMI, PeripheralToMemory, Band2560>;

/// Why the camera failed.
#[derive(Debug)]
#[allow(dead_code, reason = "the fields are read by Debug, in the log")]
pub enum CameraError {
    /// The MCLK timer cannot make 21 MHz exactly (a firmware constant is wrong).
    Clock(epuck2::clocks::ClockError),
    /// The sensor did not answer or refused its set-up.
    Sensor(Po8030Error<i2c::Error>),
    /// No frame within 250 ms.
    Timeout,
    /// The DCMI's FIFO overflowed (the DMA did not keep up, or the frame was longer
    /// than the buffer).
    Overrun,
    /// The DMA stream reported an error.
    Dma,
    /// The frame ended with this many words of the buffer unfilled (a shorter window
    /// than configured).
    ShortFrame(u16),
    /// The buffer is not the band's shape (a firmware constant is wrong).
    Band(epuck2::camera::line::BandError),
}

/// The pins the camera takes.
pub struct CameraPins {
    /// MCLK, TIM5 CH1.
    pub mclk: gpioa::PA0,
    /// I²C1 SCL.
    pub scl: gpiob::PB8,
    /// I²C1 SDA.
    pub sda: gpiob::PB9,
    /// HSYNC.
    pub hsync: gpioa::PA4,
    /// PIXCLK.
    pub pclk: gpioa::PA6,
    /// VSYNC.
    pub vsync: gpiob::PB7,
    /// D0–D7.
    pub data: (
        gpioc::PC6,
        gpioc::PC7,
        gpioe::PE0,
        gpioe::PE1,
        gpioe::PE4,
        gpiob::PB6,
        gpioe::PE5,
        gpioe::PE6,
    ),
}

/// Timings of one capture, in CPU cycles (DWT).
#[derive(Clone, Copy, Debug, Default)]
pub struct CaptureTimes {
    /// From arming the DCMI to the end of the frame (waiting for the band included).
    pub capture_cycles: u32,
    /// The band → line reduction.
    pub reduce_cycles: u32,
}

/// The camera, set up and ready to capture.
pub struct Camera {
    dcmi: Option<DCMI>,
    stream: Option<Stream1<DMA2>>,
    buffer: Option<Band2560>,
    reducer: LineReducer,
    _mclk: PwmHzManager<TIM5>,
    /// Timings of the last capture.
    pub last: CaptureTimes,
}

fn cycles() -> u32 {
    cortex_m::peripheral::DWT::cycle_count()
}

impl Camera {
    /// Starts the sensor's clock, waits for it to wake, sets it up over I²C, and
    /// prepares the DCMI. Takes about 1 s. `buffer` is the band's static buffer.
    pub fn start(
        pins: CameraPins,
        tim5: TIM5,
        i2c1: I2C1,
        dcmi: DCMI,
        dma2: DMA2,
        buffer: Band2560,
        rcc: &mut Rcc,
    ) -> Result<Camera, CameraError> {
        // MCLK: TIM5 at 84 MHz / 4 = 21 MHz, duty 2/4.
        TimerPeriod::exact(TIMCLK1_HZ, MCLK_HZ, 32).map_err(CameraError::Clock)?;
        let (mclk, (ch1, ..)) = tim5.pwm_hz(MCLK_HZ.Hz(), rcc);
        let mut ch1 = ch1.with(pins.mclk);
        ch1.set_duty(ch1.get_max_duty() / 2);
        ch1.enable();
        cortex_m::asm::delay(WAKE_CYCLES);

        // GCtronic's i2c_start: 16 clock pulses on SCL first, in case a transfer was
        // cut off mid-byte and a device still holds SDA low.
        let mut scl = pins.scl.into_open_drain_output();
        for _ in 0..32 {
            scl.toggle();
            cortex_m::asm::delay(epuck2::clocks::SYSCLK_HZ / 1000);
        }
        scl.set_high();
        let i2c = I2c::new(
            i2c1,
            (scl, pins.sda),
            Mode::fast(200.kHz(), DutyCycle::Ratio2to1),
            rcc,
        );
        let mut sensor = Po8030::new(i2c);
        sensor.init(&CAPTURE).map_err(CameraError::Sensor)?;

        // DCMI: its pins, its clock, and GCtronic's configuration (PCKPOL only),
        // one frame per capture (snapshot mode).
        let _ = (
            pins.hsync.into_alternate::<13>(),
            pins.pclk.into_alternate::<13>(),
            pins.vsync.into_alternate::<13>(),
        );
        let (d0, d1, d2, d3, d4, d5, d6, d7) = pins.data;
        let _ = (
            d0.into_alternate::<13>(),
            d1.into_alternate::<13>(),
            d2.into_alternate::<13>(),
            d3.into_alternate::<13>(),
            d4.into_alternate::<13>(),
            d5.into_alternate::<13>(),
            d6.into_alternate::<13>(),
            d7.into_alternate::<13>(),
        );
        rcc.ahb2enr().modify(|_, w| w.dcmien().set_bit());
        rcc.ahb2rstr().modify(|_, w| w.dcmirst().set_bit());
        rcc.ahb2rstr().modify(|_, w| w.dcmirst().clear_bit());
        dcmi.cr().write(|w| w.pckpol().set_bit().cm().set_bit());
        dcmi.cr().modify(|_, w| w.enable().set_bit());
        let streams = StreamsTuple::new(dma2, rcc);
        Ok(Camera {
            dcmi: Some(dcmi),
            stream: Some(streams.1),
            buffer: Some(buffer),
            reducer: LineReducer::default(),
            _mclk: mclk,
            last: CaptureTimes::default(),
        })
    }

    /// Captures one band and fills `line`. On an error the line is left as it was.
    pub fn capture_line(&mut self, line: &mut CameraLine) -> Result<(), CameraError> {
        let (Some(dcmi), Some(stream), Some(buffer)) =
            (self.dcmi.take(), self.stream.take(), self.buffer.take())
        else {
            // Only after a panic inside a previous capture, which never returns.
            return Err(CameraError::Dma);
        };
        // Clear the DCMI's flags of the last frame (frame, overrun, sync error, VSYNC,
        // line).
        dcmi.icr().write(|w| {
            w.frame_isc().set_bit();
            w.ovr_isc().set_bit();
            w.err_isc().set_bit();
            w.vsync_isc().set_bit();
            w.line_isc().set_bit()
        });
        let config = DmaConfig::default()
            .memory_increment(true)
            .fifo_enable(true)
            .fifo_threshold(FifoThreshold::QuarterFull)
            .priority(Priority::VeryHigh);
        let mut transfer: CaptureTransfer =
            Transfer::init_peripheral_to_memory(stream, dcmi, buffer, None, config);
        let start = cycles();
        transfer.start(|dcmi| {
            dcmi.cr().modify(|_, w| w.capture().set_bit());
        });
        let outcome = loop {
            let ris = dcmi_ris();
            if transfer.is_transfer_error() || transfer.is_fifo_error() {
                break Err(CameraError::Dma);
            }
            if ris.ovr {
                break Err(CameraError::Overrun);
            }
            if ris.frame {
                // The frame is over: the last words may still be in the DMA FIFO.
                let drain = cycles();
                while !transfer.is_transfer_complete() && cycles().wrapping_sub(drain) < 10_000 {}
                break if transfer.is_transfer_complete() {
                    Ok(())
                } else {
                    Err(CameraError::ShortFrame(transfer.number_of_transfers()))
                };
            }
            if cycles().wrapping_sub(start) > TIMEOUT_CYCLES {
                break Err(CameraError::Timeout);
            }
        };
        let capture_cycles = cycles().wrapping_sub(start);
        let (stream, dcmi, buffer, _) = transfer.release();
        // A capture cut short leaves CAPTURE set: clear it so the next one starts clean.
        dcmi.cr().modify(|_, w| w.capture().clear_bit());
        let reduced = outcome.and_then(|()| {
            let t = cycles();
            let band = Band::new(
                &buffer[..],
                usize::from(CAPTURE.columns()),
                usize::from(CAPTURE.rows()),
            )
            .map_err(CameraError::Band)?;
            self.reducer.reduce(&band, line);
            self.last = CaptureTimes {
                capture_cycles,
                reduce_cycles: cycles().wrapping_sub(t),
            };
            Ok(())
        });
        self.dcmi = Some(dcmi);
        self.stream = Some(stream);
        self.buffer = Some(buffer);
        reduced
    }
}

/// The two DCMI raw interrupt flags the capture loop watches.
struct Ris {
    frame: bool,
    ovr: bool,
}

/// Reads DCMI_RIS while the `Transfer` owns the DCMI (the HAL lends it out only
/// for peripherals marked safe to read, and the DCMI is not marked).
fn dcmi_ris() -> Ris {
    // SAFETY: DCMI_RIS is a read-only status register whose read has no side effect;
    // the DMA stream only reads DCMI_DR, and nothing writes the DCMI concurrently (the
    // capture loop runs in thread mode, no interrupt handler touches the DCMI).
    let ris = unsafe { &*DCMI::ptr() }.ris().read();
    Ris {
        frame: ris.frame_ris().bit_is_set(),
        ovr: ris.ovr_ris().bit_is_set(),
    }
}
