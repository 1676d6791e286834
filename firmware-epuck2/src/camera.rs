//! The camera on the robot: the PO8030's clock and I²C set-up, then a continuous
//! DCMI capture of the line band by DMA into two static buffers (double-buffer mode),
//! so the control loop takes the newest complete band without waiting for a frame, and
//! reduces it to the 60-pixel line with `epuck2::camera::line`.
//!
//! Pins and settings are GCtronic's (the table in `epuck2::camera`): MCLK 21 MHz on
//! PA0 (TIM5 CH1) at the highest output speed, I²C1 on PB8/PB9 at 200 kHz, DCMI on
//! PA4/PA6/PB6/PB7/PC6/PC7/PE0/PE1/PE4/PE5/PE6 (AF13), pixel clock on the rising edge,
//! DMA2 channel 1, FIFO on at ¼ (`dcmi_lld_start`, `dcmi_lld.c`).
//!
//! The interrupts: DMA2 stream 1 counts transfer-completes (one a band) and classifies
//! its error flags (`epuck2::camera::capture::classify`: TEIF and DMEIF fatal as in
//! GCtronic's `dcmi_lld_serve_dma_rx_interrupt`, FEIF counted); the DCMI's counts frame
//! ends and overruns. The loop reads the counters (`FrameBook`): overruns, stale takes,
//! dropped and torn frames are counters in the log, never one line each.

use core::cell::UnsafeCell;
use core::sync::atomic::{AtomicU32, Ordering};

use epuck2::camera::capture::{DmaFlags, DmaVerdict, FrameBook, FrameCounts, Take, classify};
use epuck2::camera::line::{Band, LineReducer};
use epuck2::camera::po8030::{CaptureConfig, Po8030, Po8030Error};
use epuck2::clocks::{TIMCLK1_HZ, TimerPeriod};
use ssrl_nostd::paper::vision::{CAMERA_PIXELS, CameraLine, Pixel};
use stm32f4xx_hal::gpio::{Speed, gpioa, gpiob, gpioc, gpioe};
use stm32f4xx_hal::i2c::{self, DutyCycle, I2c, Mode};
use stm32f4xx_hal::pac::{self, DCMI, DMA2, I2C1, Interrupt, TIM5, interrupt};
use stm32f4xx_hal::prelude::*;
use stm32f4xx_hal::rcc::Rcc;
use stm32f4xx_hal::timer::PwmHzManager;

/// The capture: the whole width and rows 224–255, ×4 both ways to 160 × 8 (see
/// `CaptureConfig::LINE_BAND`).
pub const CAPTURE: CaptureConfig = CaptureConfig::LINE_BAND;
/// The band's size in 32-bit DMA words: 160 × 8 × 2 B / 4 = 640 (2,560 B of RAM each).
pub const BAND_WORDS: usize = CAPTURE.bytes() / 4;
/// The sensor's clock, Hz (`cam_start`: a 42 MHz count, period 2).
pub const MCLK_HZ: u32 = 21_000_000;
/// How long the sensor gets after its clock starts (`cam_start`: "Give time for the
/// clock to be stable and the camera to wake-up", 1000 ms).
const WAKE_CYCLES: u32 = epuck2::clocks::SYSCLK_HZ;
/// The first frame must arrive within 250 ms of the capture's start (over two frames
/// even at a low auto-exposure frame rate).
const FIRST_FRAME_CYCLES: u32 = epuck2::clocks::SYSCLK_HZ / 4;
/// Takes in a row without a fresh frame before the camera counts as stopped: 15 control
/// periods, 0.5 s (a healthy sensor gives one every one to three periods).
pub const MAX_STALE_TAKES: u32 = 15;

/// Why the camera failed.
#[derive(Debug)]
#[allow(dead_code, reason = "the fields are read by Debug, in the log")]
pub enum CameraError {
    /// The MCLK timer cannot make 21 MHz exactly (a firmware constant is wrong).
    Clock(epuck2::clocks::ClockError),
    /// The sensor did not answer or refused its set-up.
    Sensor(Po8030Error<i2c::Error>),
    /// No frame within 250 ms of the start, or none for `MAX_STALE_TAKES` takes.
    Timeout,
    /// The buffer is not the band's shape (a firmware constant is wrong).
    Band(epuck2::camera::line::BandError),
}

/// The two DMA buffers (DMA2 stream 1's M0AR and M1AR).
struct Buffers(UnsafeCell<[[u32; BAND_WORDS]; 2]>);
// SAFETY: the DMA writes the buffers; the CPU only reads them, word by word with
// volatile reads, from the one thread (`Camera::take_band`), and a read that overlaps a
// DMA write is detected and discarded (`FrameBook::finish`).
unsafe impl Sync for Buffers {}
static BUFFERS: Buffers = Buffers(UnsafeCell::new([[0; BAND_WORDS]; 2]));

static TRANSFERS: AtomicU32 = AtomicU32::new(0);
static FRAMES: AtomicU32 = AtomicU32::new(0);
static FIFO_ERRORS: AtomicU32 = AtomicU32::new(0);
static DMA_ERRORS: AtomicU32 = AtomicU32::new(0);
static DCMI_OVERRUNS: AtomicU32 = AtomicU32::new(0);
/// DWT cycle count at the last transfer-complete, and the interval before it.
static LAST_TC_CYCLES: AtomicU32 = AtomicU32::new(0);
static FRAME_PERIOD_CYCLES: AtomicU32 = AtomicU32::new(0);

// DMA_SxCR (RM0090 §10.5.5): CHSEL 27:25, DBM 18, PL 17:16, MSIZE 14:13, PSIZE 12:11,
// MINC 10, CIRC 8, DIR 7:6 (00 peripheral → memory), TCIE 4, TEIE 2, DMEIE 1, EN 0.
const DMA_CR: u32 = (1 << 25)
    | (1 << 18)
    | (0b11 << 16)
    | (0b10 << 13)
    | (0b10 << 11)
    | (1 << 10)
    | (1 << 8)
    | (1 << 4)
    | (1 << 2)
    | (1 << 1);
const DMA_CR_EN: u32 = 1;
// DMA_SxFCR: DMDIS (bit 2) = FIFO mode, FTH 00 = ¼ full, FEIE (bit 7) off: GCtronic's
// `dmaStreamSetFIFO(dcmip->dmastp, STM32_DMA_FCR_DMDIS)`.
const DMA_FCR: u32 = 1 << 2;
// DMA_LISR/LIFCR, stream 1: FEIF1 6, DMEIF1 8, TEIF1 9, HTIF1 10, TCIF1 11.
const S1_FEIF: u32 = 1 << 6;
const S1_DMEIF: u32 = 1 << 8;
const S1_TEIF: u32 = 1 << 9;
const S1_HTIF: u32 = 1 << 10;
const S1_TCIF: u32 = 1 << 11;
const S1_ALL: u32 = S1_FEIF | S1_DMEIF | S1_TEIF | S1_HTIF | S1_TCIF;
// DCMI_CR: CAPTURE 0, CM 1 (0: continuous), PCKPOL 5, ENABLE 14. DCMI_IER/ICR: FRAME 0,
// OVR 1, ERR 2, VSYNC 3, LINE 4.
const DCMI_CR_CAPTURE: u32 = 1;
const DCMI_CR_PCKPOL: u32 = 1 << 5;
const DCMI_CR_ENABLE: u32 = 1 << 14;
const DCMI_FRAME: u32 = 1;
const DCMI_OVR: u32 = 1 << 1;
const DCMI_ALL: u32 = 0x1F;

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

/// Timings of the last take, in CPU cycles (DWT).
#[derive(Clone, Copy, Debug, Default)]
pub struct CaptureTimes {
    /// Copying the newest complete band out of the DMA buffer (the loop's only wait).
    pub capture_cycles: u32,
    /// The band → line reduction.
    pub reduce_cycles: u32,
}

/// The camera, set up and capturing continuously.
pub struct Camera {
    dcmi: DCMI,
    dma: DMA2,
    book: FrameBook,
    reducer: LineReducer,
    line: CameraLine,
    stale_in_a_row: u32,
    fresh_once: bool,
    _mclk: PwmHzManager<TIM5>,
    /// The sensor's ID registers, as read before its set-up.
    pub chip_id: u16,
    /// Timings of the last fresh take.
    pub last: CaptureTimes,
}

fn cycles() -> u32 {
    cortex_m::peripheral::DWT::cycle_count()
}

impl Camera {
    /// Starts the sensor's clock, waits for it to wake, reads its ID, sets it up over
    /// I²C, then starts the continuous capture. Takes about 1 s.
    pub fn start(
        pins: CameraPins,
        tim5: TIM5,
        i2c1: I2C1,
        dcmi: DCMI,
        dma: DMA2,
        rcc: &mut Rcc,
    ) -> Result<Camera, CameraError> {
        // MCLK: TIM5 at 84 MHz / 4 = 21 MHz, duty 2/4. GCtronic's board file drives
        // PA0 at the highest output speed (`PIN_OSPEED_HIGH(GPIOA_CAM_MCLK)`, OSPEEDR
        // 0b11, in `ChibiOS_ext/os/hal/boards/epuck2/board.h`): the HAL's `VeryHigh`.
        // At the reset speed (low, ≈ 2 MHz rated) a 21 MHz clock's edges degrade and
        // the sensor may not start.
        TimerPeriod::exact(TIMCLK1_HZ, MCLK_HZ, 32).map_err(CameraError::Clock)?;
        let (mclk, (ch1, ..)) = tim5.pwm_hz(MCLK_HZ.Hz(), rcc);
        let mut ch1 = ch1.with(pins.mclk.into_alternate::<2>().speed(Speed::VeryHigh));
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
        let chip_id = sensor.chip_id().map_err(CameraError::Sensor)?;
        sensor.init(&CAPTURE).map_err(CameraError::Sensor)?;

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
        rcc.ahb1enr().modify(|_, w| w.dma2en().set_bit());
        let mut camera = Camera {
            dcmi,
            dma,
            book: FrameBook::new(),
            reducer: LineReducer::default(),
            line: [Pixel::Background; CAMERA_PIXELS],
            stale_in_a_row: 0,
            fresh_once: false,
            _mclk: mclk,
            chip_id,
            last: CaptureTimes::default(),
        };
        camera.restart();
        // SAFETY: both handlers touch only the DMA2 stream 1 flags, the DCMI's
        // interrupt flags and the atomics; no critical section is open here.
        unsafe {
            cortex_m::peripheral::NVIC::unmask(Interrupt::DMA2_STREAM1);
            cortex_m::peripheral::NVIC::unmask(Interrupt::DCMI);
        }
        Ok(camera)
    }

    /// (Re)starts the continuous capture from buffer 0, counters at 0.
    fn restart(&mut self) {
        let st = self.dma.st(1);
        self.dcmi.cr().write(|w| w.capture().clear_bit());
        // SAFETY (all `bits` writes below): raw values of RM0090's DMA and DCMI
        // registers, documented at their constants; the stream is disabled (EN = 0 and
        // read back) before any of its registers is written, as RM0090 requires.
        st.cr().write(|w| unsafe { w.bits(0) });
        while st.cr().read().bits() & DMA_CR_EN != 0 {}
        self.dma.lifcr().write(|w| unsafe { w.bits(S1_ALL) });
        self.dcmi.icr().write(|w| unsafe { w.bits(DCMI_ALL) });
        TRANSFERS.store(0, Ordering::Relaxed);
        FRAMES.store(0, Ordering::Relaxed);
        self.book.restarted();
        let buffers = BUFFERS.0.get() as *mut [u32; BAND_WORDS];
        st.par()
            .write(|w| unsafe { w.bits(self.dcmi.dr().as_ptr() as u32) });
        st.m0ar().write(|w| unsafe { w.bits(buffers as u32) });
        st.m1ar()
            .write(|w| unsafe { w.bits(buffers.wrapping_add(1) as u32) });
        st.ndtr().write(|w| unsafe { w.bits(BAND_WORDS as u32) });
        st.fcr().write(|w| unsafe { w.bits(DMA_FCR) });
        st.cr().write(|w| unsafe { w.bits(DMA_CR) });
        st.cr().write(|w| unsafe { w.bits(DMA_CR | DMA_CR_EN) });
        // GCtronic's DCMI configuration (PCKPOL only, `dcmicfg` in dcmi_camera.c), in
        // continuous mode (CM = 0), with the frame-end and overrun interrupts on.
        self.dcmi
            .ier()
            .write(|w| unsafe { w.bits(DCMI_FRAME | DCMI_OVR) });
        self.dcmi
            .cr()
            .write(|w| unsafe { w.bits(DCMI_CR_PCKPOL | DCMI_CR_ENABLE) });
        self.dcmi
            .cr()
            .write(|w| unsafe { w.bits(DCMI_CR_PCKPOL | DCMI_CR_ENABLE | DCMI_CR_CAPTURE) });
    }

    /// The counters so far (the DMA's and the DCMI's, gathered from the interrupts).
    pub fn counts(&self) -> FrameCounts {
        FrameCounts {
            fifo_errors: FIFO_ERRORS.load(Ordering::Relaxed),
            dma_errors: DMA_ERRORS.load(Ordering::Relaxed),
            dcmi_overruns: DCMI_OVERRUNS.load(Ordering::Relaxed),
            ..self.book.counts
        }
    }

    /// The interval between the last two bands, in CPU cycles: the frame period.
    pub fn frame_period_cycles(&self) -> u32 {
        FRAME_PERIOD_CYCLES.load(Ordering::Relaxed)
    }

    /// Gives the newest line: reduced from a band that completed since the last call,
    /// or, if none has, the last line again (counted as stale). Waits only for the very
    /// first frame (≤ 250 ms). An error after `MAX_STALE_TAKES` takes in a row without
    /// a fresh frame, or when the capture had to be restarted and has no line yet.
    pub fn capture_line(&mut self, line: &mut CameraLine) -> Result<(), CameraError> {
        if !self.fresh_once {
            let start = cycles();
            while TRANSFERS.load(Ordering::Acquire) == 0 {
                if cycles().wrapping_sub(start) > FIRST_FRAME_CYCLES {
                    return Err(CameraError::Timeout);
                }
            }
        }
        if self.dma.st(1).cr().read().bits() & DMA_CR_EN == 0 {
            // A transfer error disabled the stream (RM0090: EN cleared by hardware).
            self.restart();
        }
        let mut band = [0u32; BAND_WORDS];
        match self.take_band(&mut band) {
            Some(capture_cycles) => {
                let t = cycles();
                let b = Band::new(
                    &band[..],
                    usize::from(CAPTURE.columns()),
                    usize::from(CAPTURE.rows()),
                )
                .map_err(CameraError::Band)?;
                self.reducer.reduce(&b, &mut self.line);
                self.last = CaptureTimes {
                    capture_cycles,
                    reduce_cycles: cycles().wrapping_sub(t),
                };
                self.stale_in_a_row = 0;
                self.fresh_once = true;
            }
            None => {
                self.stale_in_a_row = self.stale_in_a_row.saturating_add(1);
                if self.stale_in_a_row > MAX_STALE_TAKES || !self.fresh_once {
                    return Err(CameraError::Timeout);
                }
            }
        }
        *line = self.line;
        Ok(())
    }

    /// Copies the newest complete band into `out`; `None` if no band completed since
    /// the last take, or the one taken was overwritten while copied. The cycles spent.
    pub fn take_band(&mut self, out: &mut [u32; BAND_WORDS]) -> Option<u32> {
        let start = cycles();
        let transfers = TRANSFERS.load(Ordering::Acquire);
        let frames = FRAMES.load(Ordering::Relaxed);
        match self.book.take(transfers, frames) {
            Take::Stale => None,
            Take::OutOfStep => {
                self.restart();
                None
            }
            Take::Fresh { buffer, frame } => {
                let src = (BUFFERS.0.get() as *const [u32; BAND_WORDS]).wrapping_add(buffer & 1);
                for (i, word) in out.iter_mut().enumerate() {
                    // SAFETY: `src` points at one of the two static buffers, `i` <
                    // BAND_WORDS; a volatile read of a word the DMA may be writing is
                    // well defined on this core (aligned 32-bit accesses are single-copy
                    // atomic), and a band overwritten meanwhile is refused just below.
                    *word = unsafe { core::ptr::read_volatile((src as *const u32).add(i)) };
                }
                let after = TRANSFERS.load(Ordering::Acquire);
                self.book
                    .finish(frame, after)
                    .then(|| cycles().wrapping_sub(start))
            }
        }
    }
}

#[interrupt]
fn DMA2_STREAM1() {
    // SAFETY: this handler reads DMA2's LISR and writes LIFCR for stream 1's flags
    // only (write-1-to-clear, no other stream's bits); the thread-mode owner
    // (`Camera`) writes LIFCR only in `restart` with this interrupt's source disabled
    // (EN = 0), so the two never clear each other's flags.
    let dma = unsafe { pac::DMA2::steal() };
    let raw = dma.lisr().read().bits() & S1_ALL;
    dma.lifcr().write(|w| unsafe { w.bits(raw) });
    let flags = DmaFlags {
        tcif: raw & S1_TCIF != 0,
        teif: raw & S1_TEIF != 0,
        dmeif: raw & S1_DMEIF != 0,
        feif: raw & S1_FEIF != 0,
    };
    match classify(flags, false) {
        DmaVerdict::Ok | DmaVerdict::Benign => {}
        DmaVerdict::Count => {
            FIFO_ERRORS.fetch_add(1, Ordering::Relaxed);
        }
        DmaVerdict::Fatal => {
            DMA_ERRORS.fetch_add(1, Ordering::Relaxed);
        }
    }
    if flags.tcif {
        let now = cycles();
        let last = LAST_TC_CYCLES.swap(now, Ordering::Relaxed);
        FRAME_PERIOD_CYCLES.store(now.wrapping_sub(last), Ordering::Relaxed);
        TRANSFERS.fetch_add(1, Ordering::Release);
    }
}

#[interrupt]
fn DCMI() {
    // SAFETY: DCMI_MIS is read-only and DCMI_ICR write-1-to-clear; thread mode clears
    // them only in `Camera::restart`, where a stray clear loses at most one count.
    let dcmi = unsafe { pac::DCMI::steal() };
    let mis = dcmi.mis().read().bits() & DCMI_ALL;
    dcmi.icr().write(|w| unsafe { w.bits(mis) });
    if mis & DCMI_FRAME != 0 {
        FRAMES.fetch_add(1, Ordering::Relaxed);
    }
    if mis & DCMI_OVR != 0 {
        DCMI_OVERRUNS.fetch_add(1, Ordering::Relaxed);
    }
}
