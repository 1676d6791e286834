//! The PixelPlus PO8030 image sensor: its I²C register set-up for a band of rows in
//! RGB565, and a driver over any [`embedded_hal::i2c::I2c`].
//!
//! ## Sources
//!
//! PixelPlus's datasheet for the PO8030 is not public in any copy reachable here; the
//! published documentation of the sensor *as mounted on the e-puck2* is GCtronic's
//! drivers, and every address and value below comes from them:
//!
//! - **[po8030.c]**: `src/camera/po8030.c` in e-puck2/e-puck2_main-processor
//!   (register names and addresses, `po8030_advanced_config`, `po8030_start`,
//!   `po8030_set_awb`, `po8030_set_rgb_gain`, `po8030_set_ae`, `po8030_is_connected`);
//! - **[po8030.h]**: `src/camera/po8030.h`, same repository (format codes, 640 × 480);
//! - **[camera.h]**: `src/camera/camera.h`, same repository (sub-sampling codes);
//! - **[e-puck1 lib]**: `library/camera/fast_2_timer/e_po8030d_registers.c` in
//!   gctronic/e-puck-library (the same sensor on the first e-puck: `DEVICE_ID 0xDC`, the
//!   8-bit write address of 7-bit 0x6E; the pad-control bits).
//!
//! The sensor's registers are banked: register 0x03 selects bank A, B, C or D, and
//! every other address is within the selected bank ([po8030.c] `REG_BANK`).
//!
//! ```
//! use epuck2::camera::po8030::{CaptureConfig, init_sequence, Op, Bank, REG_FORMAT, FORMAT_RGB565};
//! let ops = init_sequence(&CaptureConfig::LINE_BAND)?;
//! assert!(ops.as_slice().contains(&Op::Write { bank: Bank::B, reg: REG_FORMAT, value: FORMAT_RGB565 }));
//! # Ok::<(), epuck2::camera::po8030::WindowError>(())
//! ```

use embedded_hal::i2c::I2c;

/// The sensor's 7-bit I²C address ([po8030.c] `PO8030_ADDR 0x6E`; [e-puck1 lib]
/// `DEVICE_ID 0xDC`, the same address shifted left for the write bit).
pub const I2C_ADDRESS: u8 = 0x6E;
/// What registers 0x00 (high) and 0x01 (low) read on a PO8030 ([po8030.c]
/// `po8030_is_connected`).
pub const CHIP_ID: u16 = 0x8030;
/// Full array width the windows are expressed in ([po8030.h] `PO8030_MAX_WIDTH`).
pub const MAX_WIDTH: u16 = 640;
/// Full array height ([po8030.h] `PO8030_MAX_HEIGHT`).
pub const MAX_HEIGHT: u16 = 480;

/// Device ID, high byte (any bank) ([po8030.c] `REG_DEVICE_ID_H`).
pub const REG_DEVICE_ID_H: u8 = 0x00;
/// Device ID, low byte ([po8030.c] `REG_DEVICE_ID_L`).
pub const REG_DEVICE_ID_L: u8 = 0x01;
/// Bank select ([po8030.c] `REG_BANK`).
pub const REG_BANK: u8 = 0x03;
/// Bank A: window X1, high byte; X1 L, Y1 H/L, X2 H/L, Y2 H/L follow at 0x09–0x0F
/// ([po8030.c] `PO8030_REG_WINDOWX1_H` … `WINDOWY2_L`).
pub const REG_WINDOW_X1_H: u8 = 0x08;
/// Bank A: VSYNC start row, low byte ([po8030.c] `PO8030_REG_VSYNCSTARTROW_L`).
pub const REG_VSYNC_START_ROW_L: u8 = 0x11;
/// Bank A: white-balance gains R, G, B at 0x23–0x25 ([po8030.c] `PO8030_REG_WB_RGAIN`…).
pub const REG_WB_RGAIN: u8 = 0x23;
/// Bank A: auto-exposure full window X1 H … Y2 L at 0x35–0x3C ([po8030.c]
/// `PO8030_REG_AUTO_FWX1_H` …).
pub const REG_AUTO_FW_X1_H: u8 = 0x35;
/// Bank A: auto-exposure centre window X1 H … Y2 L at 0x3D–0x44 ([po8030.c]
/// `PO8030_REG_AUTO_CWX1_H` …).
pub const REG_AUTO_CW_X1_H: u8 = 0x3D;
/// Bank A: pad control ([po8030.c] `PO8030_REG_PAD_CONTROL`; written 0x00, which
/// clears the bits 7, 6 and 3 that [e-puck1 lib] `enablePO8030` clears to enable the
/// output pads).
pub const REG_PAD_CONTROL: u8 = 0x5B;
/// Bank B: output format ([po8030.c] `PO8030_REG_FORMAT`).
pub const REG_FORMAT: u8 = 0x4E;
/// Bank B: horizontal scale ([po8030.c] `PO8030_REG_SCALE_X`).
pub const REG_SCALE_X: u8 = 0x93;
/// Bank B: vertical scale ([po8030.c] `PO8030_REG_SCALE_Y`).
pub const REG_SCALE_Y: u8 = 0x94;
/// Bank B: scale buffer threshold, high byte; low byte at 0x96 ([po8030.c]
/// `PO8030_REG_SCALE_TH_H`/`_L`).
pub const REG_SCALE_TH_H: u8 = 0x95;
/// Bank B: sync control 0 ([po8030.c] `PO8030_REG_SYNC_CONTROL0`).
pub const REG_SYNC_CONTROL0: u8 = 0xB7;
/// Bank C: auto control 1 — bit 2 set disables auto white balance, bits 1–0 set
/// disable auto exposure ([po8030.c] `po8030_set_awb`, `po8030_set_ae`).
pub const REG_AUTO_CONTROL_1: u8 = 0x04;
/// Bank A: integration time, high, middle (whole line times) and low (1/256 line)
/// bytes at 0x17–0x19 ([po8030.c] `PO8030_REG_INTTIME_H/M/L`, `po8030_set_exposure`).
pub const REG_INTTIME_H: u8 = 0x17;

/// RGB565, the first byte of a pixel holding R4–R0 and G5–G3 ([po8030.h]
/// `PO8030_FORMAT_RGB565`; byte order as decoded in `src/main.c`, same repository).
pub const FORMAT_RGB565: u8 = 0x30;
/// VSYNC start row for every format but greyscale ([po8030.c] `po8030_set_format`).
pub const VSYNC_START_ROW_COLOUR: u8 = 0x0A;
/// Sync control 0 for every format but greyscale ([po8030.c] `po8030_set_format`).
pub const SYNC_CONTROL0_COLOUR: u8 = 0x00;
/// Auto-control-1 bit that disables auto white balance.
pub const AWB_DISABLE: u8 = 0x04;
/// Auto-control-1 bits that disable auto exposure.
pub const AE_DISABLE: u8 = 0x03;
/// White-balance gains GCtronic writes at start-up, R, G, B, gain = value / 64
/// ([po8030.c] `po8030_start`: "Some PO8030 cameras need the following configuration
/// to get a better color image", `po8030_set_rgb_gain(70, 64, 80)`).
pub const WB_GAINS: [u8; 3] = [70, 64, 80];

/// A register bank (value written to [`REG_BANK`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Bank {
    /// Bank A: windows, timing, gains, pads.
    A = 0,
    /// Bank B: format, scaler, image processing.
    B = 1,
    /// Bank C: auto exposure and white balance.
    C = 2,
    /// Bank D.
    D = 3,
}

/// Sub-sampling along one axis ([camera.h] `subsampling_t`, the value written to the
/// scale register).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Subsampling {
    /// Every pixel.
    X1 = 0x20,
    /// One pixel in two.
    X2 = 0x40,
    /// One pixel in four.
    X4 = 0x80,
}

impl Subsampling {
    /// Sensor pixels per output pixel.
    pub const fn factor(self) -> u16 {
        match self {
            Subsampling::X1 => 1,
            Subsampling::X2 => 2,
            Subsampling::X4 => 4,
        }
    }
}

/// Exposure control.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Exposure {
    /// The sensor's auto exposure (GCtronic's default, `po8030_set_ae(1)` in
    /// `po8030_start`); in dim light it lengthens the frame.
    Auto,
    /// A fixed integration time, whole line times plus 1/256 line (GCtronic's
    /// `po8030_set_exposure`; its demo 15 uses 512 lines "to have a stable framerate").
    Fixed {
        /// Line times.
        lines: u16,
        /// 1/256 line times.
        fraction: u8,
    },
}

/// What to capture: a window of the array, sub-sampled, in RGB565.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct CaptureConfig {
    /// First column, in full-array pixels.
    pub x: u16,
    /// First row, in full-array pixels.
    pub y: u16,
    /// Width, in full-array pixels (a multiple of the horizontal factor).
    pub width: u16,
    /// Height, in full-array pixels (a multiple of the vertical factor).
    pub height: u16,
    /// Horizontal sub-sampling.
    pub subsample_x: Subsampling,
    /// Vertical sub-sampling.
    pub subsample_y: Subsampling,
    /// Exposure control.
    pub exposure: Exposure,
}

impl CaptureConfig {
    /// The camera line's band: the whole 640-pixel width (the whole horizontal field)
    /// and the 32 rows 224–255 around the optical centre (row 240), where a light at
    /// the camera's height appears, both sub-sampled ×4: 160 columns × 8 rows,
    /// 160 × 8 × 2 B = 2,560 B per frame. The factors are the ones GCtronic runs the
    /// sensor at (below); the rows are centred on the optical axis. Chosen because:
    ///
    /// - **The 60-pixel line** needs at least 60 columns across the whole width: ×4
    ///   gives 160 (bins of 2–3 columns); ×1 and ×2 only add bytes (640, 320), and the
    ///   sensor has no ×8 (`Subsampling`).
    /// - **DCMI bandwidth**: the DCMI and the DMA move only the window's output, 2,560 B
    ///   a frame — the same as the earlier 8 full-resolution rows at ×4/×1 — so the
    ///   vertical ×4 costs nothing: ≈ 77 KB/s at 30 frames/s, a rounding error for the
    ///   DMA (its bursts follow the 21 MHz pixel clock).
    /// - **Frame period**: the sensor scans its whole array every frame whatever the
    ///   window (GCtronic fixes the exposure, not the window, "to have a stable
    ///   framerate", demo 15 in `src/main.c`), so the window's height decides only how
    ///   long the band's rows take to pass: 32 sensor rows, a few hundred µs, against a
    ///   frame period of tens of ms. The capture into two buffers
    ///   (`camera::capture`) means the control loop never waits for either.
    /// - **What the lens sees**: 8 rows are ≈ 0.6° of the vertical field (48° over 640
    ///   square pixels), so a camera tilted by a third of a degree loses a thin light;
    ///   32 rows averaged ×4 by the sensor are ≈ 2.4° for the same bytes.
    /// - **Known to work**: GCtronic only runs the PO8030's scaler with both axes
    ///   equal (`po8030_config`'s default `SCALE_X = SCALE_Y = 0x80`, ×4/×4, and demo
    ///   15's `cam_advanced_config(FORMAT_COLOR, 0, 0, 640, 480, SUBSAMPLING_X4,
    ///   SUBSAMPLING_X4)`, `src/camera/po8030.c` and `src/main.c`,
    ///   e-puck2/e-puck2_main-processor); ×4/×1 has not run on this sensor.
    pub const LINE_BAND: CaptureConfig = CaptureConfig {
        x: 0,
        y: 224,
        width: 640,
        height: 32,
        subsample_x: Subsampling::X4,
        subsample_y: Subsampling::X4,
        exposure: Exposure::Auto,
    };

    /// Output pixels per row.
    pub const fn columns(&self) -> u16 {
        self.width / self.subsample_x.factor()
    }

    /// Output rows.
    pub const fn rows(&self) -> u16 {
        self.height / self.subsample_y.factor()
    }

    /// Bytes of one captured window (2 per RGB565 pixel).
    pub const fn bytes(&self) -> usize {
        self.columns() as usize * self.rows() as usize * 2
    }
}

/// Why a capture window was refused (the checks of [po8030.c]
/// `po8030_advanced_config`, plus the ones its arithmetic silently needs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum WindowError {
    /// Width or height is zero or beyond 640 × 480.
    Size,
    /// The window runs past the array's right or bottom edge.
    Position,
    /// Width is not a multiple of the horizontal factor.
    WidthNotMultiple,
    /// Height is not a multiple of the vertical factor.
    HeightNotMultiple,
}

/// The sensor-side window registers, in the sensor's coordinates.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct SensorWindow {
    /// X1, X2, Y1, Y2 of the window.
    pub window: [u16; 4],
    /// X1, X2, Y1, Y2 of the auto-exposure centre window.
    pub centre: [u16; 4],
    /// The scale buffer threshold.
    pub scale_threshold: u16,
}

/// One axis of [po8030.c] `po8030_advanced_config`: ×1 keeps full-array coordinates;
/// ×2 and ×4 express the window in sub-sampled coordinates, 1-based
/// (`x1 = x1/f + 1; x2 = x1 + width/f − 1`), and put the centre window's ends at
/// 1/3 and 2/3 of the output width (`x1 + width/(3f)`, `x1 + 2·width/(3f)`).
const fn axis(start: u16, length: u16, factor: u16) -> (u16, u16, u16, u16) {
    if factor == 1 {
        let end = start + length - 1;
        (start, end, start + length / 3, start + length * 2 / 3)
    } else {
        let first = start / factor + 1;
        let last = first + length / factor - 1;
        (
            first,
            last,
            first + length / (3 * factor),
            first + length * 2 / (3 * factor),
        )
    }
}

impl CaptureConfig {
    /// Checks the window and computes its sensor registers.
    pub const fn sensor_window(&self) -> Result<SensorWindow, WindowError> {
        let (fx, fy) = (self.subsample_x.factor(), self.subsample_y.factor());
        if self.width == 0 || self.height == 0 || self.width > MAX_WIDTH || self.height > MAX_HEIGHT
        {
            return Err(WindowError::Size);
        }
        // x + width ≤ 640 and y + height ≤ 480: both fit u16 and the ends stay inside.
        if self.x > MAX_WIDTH - self.width || self.y > MAX_HEIGHT - self.height {
            return Err(WindowError::Position);
        }
        if !self.width.is_multiple_of(fx) {
            return Err(WindowError::WidthNotMultiple);
        }
        if !self.height.is_multiple_of(fy) {
            return Err(WindowError::HeightNotMultiple);
        }
        let (x1, x2, cx1, cx2) = axis(self.x, self.width, fx);
        let (y1, y2, cy1, cy2) = axis(self.y, self.height, fy);
        // [po8030.c], colour formats: ((648 − w)·2)·(w·2 + 8) / 1304, w = x2 − x1 + 1
        // (w ≤ 640, so the product, ≤ 1,296 × 1,288, fits a u32).
        let w = (x2 - x1 + 1) as u32;
        let scale_threshold = ((648 - w) * 2 * (w * 2 + 8) / 1304) as u16;
        Ok(SensorWindow {
            window: [x1, x2, y1, y2],
            centre: [cx1, cx2, cy1, cy2],
            scale_threshold,
        })
    }
}

/// One step of the set-up.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Op {
    /// Write `value` to `reg` of `bank`.
    Write {
        /// The register's bank.
        bank: Bank,
        /// Its address.
        reg: u8,
        /// The value.
        value: u8,
    },
    /// Read `reg` of `bank`, clear the `clear` bits, set the `set` bits, write it back.
    Update {
        /// The register's bank.
        bank: Bank,
        /// Its address.
        reg: u8,
        /// Bits to clear.
        clear: u8,
        /// Bits to set.
        set: u8,
    },
}

/// Most operations a set-up takes.
pub const MAX_OPS: usize = 40;

/// The operations of one set-up, in order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct InitSequence {
    ops: [Op; MAX_OPS],
    len: usize,
}

impl InitSequence {
    const EMPTY: Op = Op::Write {
        bank: Bank::A,
        reg: REG_BANK,
        value: 0,
    };

    /// The operations.
    pub fn as_slice(&self) -> &[Op] {
        self.ops.get(..self.len).unwrap_or(&[])
    }

    // Every caller pushes a fixed count, under MAX_OPS (checked by a test).
    fn push(&mut self, op: Op) {
        if let Some(slot) = self.ops.get_mut(self.len) {
            *slot = op;
            self.len += 1;
        }
    }

    fn push_u16(&mut self, bank: Bank, reg_high: u8, value: u16) {
        let [high, low] = value.to_be_bytes();
        self.push(Op::Write {
            bank,
            reg: reg_high,
            value: high,
        });
        self.push(Op::Write {
            bank,
            reg: reg_high.wrapping_add(1),
            value: low,
        });
    }
}

/// The set-up for `config`, in GCtronic's order: [po8030.c] `po8030_advanced_config`
/// with the colour format (pads on, RGB565, window, auto-exposure windows, scale,
/// scale buffer), then `po8030_start`'s colour settings (auto white balance off,
/// [`WB_GAINS`]), then the exposure.
pub fn init_sequence(config: &CaptureConfig) -> Result<InitSequence, WindowError> {
    use Bank::{A, B, C};
    let sensor = config.sensor_window()?;
    let mut seq = InitSequence {
        ops: [InitSequence::EMPTY; MAX_OPS],
        len: 0,
    };
    let write = |seq: &mut InitSequence, bank, reg, value| seq.push(Op::Write { bank, reg, value });
    write(&mut seq, A, REG_PAD_CONTROL, 0x00);
    write(&mut seq, B, REG_FORMAT, FORMAT_RGB565);
    write(&mut seq, B, REG_SYNC_CONTROL0, SYNC_CONTROL0_COLOUR);
    write(&mut seq, A, REG_VSYNC_START_ROW_L, VSYNC_START_ROW_COLOUR);
    let [x1, x2, y1, y2] = sensor.window;
    let [cx1, cx2, cy1, cy2] = sensor.centre;
    // Window: X1, Y1, X2, Y2 at 0x08–0x0F.
    for (i, v) in [x1, y1, x2, y2].into_iter().enumerate() {
        seq.push_u16(A, REG_WINDOW_X1_H + 2 * i as u8, v);
    }
    // Auto-exposure windows: X1, X2, Y1, Y2 (note the order differs from the window's).
    for (i, v) in [x1, x2, y1, y2].into_iter().enumerate() {
        seq.push_u16(A, REG_AUTO_FW_X1_H + 2 * i as u8, v);
    }
    for (i, v) in [cx1, cx2, cy1, cy2].into_iter().enumerate() {
        seq.push_u16(A, REG_AUTO_CW_X1_H + 2 * i as u8, v);
    }
    write(&mut seq, B, REG_SCALE_X, config.subsample_x as u8);
    write(&mut seq, B, REG_SCALE_Y, config.subsample_y as u8);
    seq.push_u16(B, REG_SCALE_TH_H, sensor.scale_threshold);
    seq.push(Op::Update {
        bank: C,
        reg: REG_AUTO_CONTROL_1,
        clear: 0,
        set: AWB_DISABLE,
    });
    for (i, gain) in WB_GAINS.into_iter().enumerate() {
        write(&mut seq, A, REG_WB_RGAIN + i as u8, gain);
    }
    match config.exposure {
        Exposure::Auto => seq.push(Op::Update {
            bank: C,
            reg: REG_AUTO_CONTROL_1,
            clear: AE_DISABLE,
            set: 0,
        }),
        Exposure::Fixed { lines, fraction } => {
            seq.push(Op::Update {
                bank: C,
                reg: REG_AUTO_CONTROL_1,
                clear: 0,
                set: AE_DISABLE,
            });
            seq.push_u16(A, REG_INTTIME_H, lines);
            write(&mut seq, A, REG_INTTIME_H + 2, fraction);
        }
    }
    Ok(seq)
}

/// Why the sensor could not be set up.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Po8030Error<E> {
    /// The I²C transfer failed.
    I2c(E),
    /// Something answered at 0x6E, but not a PO8030.
    WrongChip(u16),
    /// The capture window is invalid.
    Window(WindowError),
}

/// The PO8030 on an I²C bus.
#[derive(Debug)]
pub struct Po8030<I> {
    i2c: I,
    bank: Option<Bank>,
}

impl<I: I2c> Po8030<I> {
    /// Takes the bus. Nothing is sent; the bank is unknown until the first access.
    pub const fn new(i2c: I) -> Po8030<I> {
        Po8030 { i2c, bank: None }
    }

    /// Gives the bus back.
    pub fn release(self) -> I {
        self.i2c
    }

    fn select(&mut self, bank: Bank) -> Result<(), Po8030Error<I::Error>> {
        if self.bank != Some(bank) {
            // Unknown until the write is acknowledged.
            self.bank = None;
            self.i2c
                .write(I2C_ADDRESS, &[REG_BANK, bank as u8])
                .map_err(Po8030Error::I2c)?;
            self.bank = Some(bank);
        }
        Ok(())
    }

    /// Reads one register.
    pub fn read(&mut self, bank: Bank, reg: u8) -> Result<u8, Po8030Error<I::Error>> {
        self.select(bank)?;
        let mut value = [0];
        self.i2c
            .write_read(I2C_ADDRESS, &[reg], &mut value)
            .map_err(Po8030Error::I2c)?;
        Ok(value[0])
    }

    /// Writes one register.
    pub fn write(&mut self, bank: Bank, reg: u8, value: u8) -> Result<(), Po8030Error<I::Error>> {
        self.select(bank)?;
        self.i2c
            .write(I2C_ADDRESS, &[reg, value])
            .map_err(Po8030Error::I2c)
    }

    /// Reads the chip ID (registers 0x00, 0x01; they answer in any bank).
    pub fn chip_id(&mut self) -> Result<u16, Po8030Error<I::Error>> {
        let mut id = [0; 2];
        self.i2c
            .write_read(I2C_ADDRESS, &[REG_DEVICE_ID_H], &mut id[..1])
            .map_err(Po8030Error::I2c)?;
        self.i2c
            .write_read(I2C_ADDRESS, &[REG_DEVICE_ID_L], &mut id[1..])
            .map_err(Po8030Error::I2c)?;
        Ok(u16::from_be_bytes(id))
    }

    /// Runs `ops` in order, stopping at the first failure.
    pub fn apply(&mut self, ops: &[Op]) -> Result<(), Po8030Error<I::Error>> {
        for op in ops {
            match *op {
                Op::Write { bank, reg, value } => self.write(bank, reg, value)?,
                Op::Update {
                    bank,
                    reg,
                    clear,
                    set,
                } => {
                    let value = self.read(bank, reg)?;
                    self.write(bank, reg, (value & !clear) | set)?;
                }
            }
        }
        Ok(())
    }

    /// Checks that the chip is a PO8030, then sets it up for `config`. The window is
    /// checked before anything is written.
    pub fn init(&mut self, config: &CaptureConfig) -> Result<(), Po8030Error<I::Error>> {
        let seq = init_sequence(config).map_err(Po8030Error::Window)?;
        let id = self.chip_id()?;
        if id != CHIP_ID {
            return Err(Po8030Error::WrongChip(id));
        }
        self.apply(seq.as_slice())
    }
}
