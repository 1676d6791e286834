//! The PO8030 set-up against GCtronic's published values, and the driver over a mock
//! I²C bus.

use embedded_hal::i2c::ErrorKind;
use embedded_hal_mock::eh1::i2c::{Mock as I2cMock, Transaction as I2c};
use epuck2::camera::po8030::{
    AE_DISABLE, AWB_DISABLE, Bank, CaptureConfig, Exposure, I2C_ADDRESS, MAX_OPS, Op, Po8030,
    Po8030Error, REG_AUTO_CONTROL_1, REG_BANK, REG_SCALE_TH_H, REG_SCALE_X, REG_SCALE_Y,
    Subsampling, WindowError, init_sequence,
};

fn writes(ops: &[Op]) -> Vec<(Bank, u8, u8)> {
    ops.iter()
        .filter_map(|op| match *op {
            Op::Write { bank, reg, value } => Some((bank, reg, value)),
            Op::Update { .. } => None,
        })
        .collect()
}

#[test]
fn the_line_band_is_160_columns_by_8_rows_in_2560_bytes() {
    let c = CaptureConfig::LINE_BAND;
    assert_eq!((c.columns(), c.rows(), c.bytes()), (160, 8, 2560));
    let s = c.sensor_window().unwrap();
    // ×4 horizontally: 1-based sub-sampled columns 1–160, centre window at 1 + 640/12
    // and 1 + 1280/12; ×4 vertically: rows 224–255 are sub-sampled rows 224/4 + 1 = 57
    // to 57 + 32/4 − 1 = 64, centre at 57 + 32/12 and 57 + 64/12.
    assert_eq!((c.y, c.height), (224, 32));
    assert_eq!(s.window, [1, 160, 57, 64]);
    assert_eq!(s.centre, [54, 107, 59, 62]);
    // GCtronic's constant for a 160-column colour window (po8030_set_scale_buffer_size,
    // QQVGA, non-greyscale) is 0x00F5: the formula gives the same.
    assert_eq!(s.scale_threshold, 0xF5);
}

#[test]
fn gctronic_s_own_windows_give_its_own_register_values() {
    // po8030_start's default: x1 240, y1 180, 160 × 120, ×1 × 1: window 240–399 ×
    // 180–299, centre thirds, and the formula for w = 160 again.
    let start = CaptureConfig {
        x: 240,
        y: 180,
        width: 160,
        height: 120,
        subsample_x: Subsampling::X1,
        subsample_y: Subsampling::X1,
        exposure: Exposure::Auto,
    };
    let s = start.sensor_window().unwrap();
    assert_eq!(s.window, [240, 399, 180, 299]);
    assert_eq!(s.centre, [293, 346, 220, 260]);
    assert_eq!(s.scale_threshold, 0xF5);
    // Full VGA at ×1: w = 640, ((648 − 640)·2)·(1288)/1304 = 15 (GCtronic's fixed VGA
    // value is 0x0A; its advanced_config formula, used here, gives 15).
    let vga = CaptureConfig {
        x: 0,
        y: 0,
        width: 640,
        height: 480,
        ..start
    };
    assert_eq!(vga.sensor_window().unwrap().scale_threshold, 15);
}

#[test]
fn the_sequence_writes_rgb565_the_window_scale_gains_and_auto_exposure() {
    let seq = init_sequence(&CaptureConfig::LINE_BAND).unwrap();
    let ops = seq.as_slice();
    assert_eq!(ops.len(), 37);
    let w = writes(ops);
    let expect = [
        (Bank::A, 0x5B, 0x00), // pads on
        (Bank::B, 0x4E, 0x30), // RGB565
        (Bank::B, 0xB7, 0x00), // sync control for colour
        (Bank::A, 0x11, 0x0A), // VSYNC start row for colour
        // Window X1 = 1, Y1 = 57, X2 = 160, Y2 = 64 at 0x08–0x0F.
        (Bank::A, 0x08, 0x00),
        (Bank::A, 0x09, 0x01),
        (Bank::A, 0x0A, 0x00),
        (Bank::A, 0x0B, 57),
        (Bank::A, 0x0C, 0x00),
        (Bank::A, 0x0D, 160),
        (Bank::A, 0x0E, 0x00),
        (Bank::A, 0x0F, 64),
    ];
    assert_eq!(&w[..expect.len()], &expect);
    assert!(w.contains(&(Bank::B, REG_SCALE_X, 0x80)));
    assert!(w.contains(&(Bank::B, REG_SCALE_Y, 0x80)));
    assert!(w.contains(&(Bank::B, REG_SCALE_TH_H, 0x00)));
    assert!(w.contains(&(Bank::B, REG_SCALE_TH_H + 1, 0xF5)));
    // GCtronic's start-up gains, R 70, G 64, B 80, at 0x23–0x25.
    assert!(w.ends_with(&[
        (Bank::A, 0x23, 70),
        (Bank::A, 0x24, 64),
        (Bank::A, 0x25, 80)
    ]));
    // AWB off, then AE on, as read-modify-writes of bank C 0x04.
    let updates: Vec<_> = ops
        .iter()
        .filter(|op| matches!(op, Op::Update { .. }))
        .collect();
    assert_eq!(
        updates,
        [
            &Op::Update {
                bank: Bank::C,
                reg: REG_AUTO_CONTROL_1,
                clear: 0,
                set: AWB_DISABLE
            },
            &Op::Update {
                bank: Bank::C,
                reg: REG_AUTO_CONTROL_1,
                clear: AE_DISABLE,
                set: 0
            },
        ]
    );
}

#[test]
fn a_fixed_exposure_turns_auto_exposure_off_and_writes_the_integration_time() {
    let config = CaptureConfig {
        exposure: Exposure::Fixed {
            lines: 512,
            fraction: 0,
        },
        ..CaptureConfig::LINE_BAND
    };
    let ops = init_sequence(&config).unwrap();
    assert_eq!(ops.as_slice().len(), MAX_OPS);
    let tail = &ops.as_slice()[MAX_OPS - 4..];
    assert_eq!(
        tail,
        [
            Op::Update {
                bank: Bank::C,
                reg: REG_AUTO_CONTROL_1,
                clear: 0,
                set: AE_DISABLE
            },
            Op::Write {
                bank: Bank::A,
                reg: 0x17,
                value: 0x02
            },
            Op::Write {
                bank: Bank::A,
                reg: 0x18,
                value: 0x00
            },
            Op::Write {
                bank: Bank::A,
                reg: 0x19,
                value: 0x00
            },
        ]
    );
}

#[test]
fn windows_outside_the_array_or_not_a_multiple_of_the_factor_are_refused() {
    let band = CaptureConfig::LINE_BAND;
    let cases = [
        (CaptureConfig { width: 0, ..band }, WindowError::Size),
        (
            CaptureConfig {
                height: 481,
                ..band
            },
            WindowError::Size,
        ),
        (CaptureConfig { x: 4, ..band }, WindowError::Position),
        (CaptureConfig { y: 473, ..band }, WindowError::Position),
        (
            CaptureConfig {
                x: 0,
                width: 638,
                ..band
            },
            WindowError::WidthNotMultiple,
        ),
        (
            CaptureConfig {
                height: 6,
                subsample_y: Subsampling::X4,
                ..band
            },
            WindowError::HeightNotMultiple,
        ),
    ];
    for (config, error) in cases {
        assert_eq!(init_sequence(&config), Err(error), "{config:?}");
    }
    // A bad window is refused before anything reaches the bus.
    let mut bus = I2cMock::new(&[]);
    let mut cam = Po8030::new(bus.clone());
    assert_eq!(
        cam.init(&CaptureConfig { width: 0, ..band }),
        Err(Po8030Error::Window(WindowError::Size))
    );
    bus.done();
}

fn id_reads(id: [u8; 2]) -> [I2c; 2] {
    [
        I2c::write_read(I2C_ADDRESS, vec![0x00], vec![id[0]]),
        I2c::write_read(I2C_ADDRESS, vec![0x01], vec![id[1]]),
    ]
}

#[test]
fn init_checks_the_chip_id_then_writes_every_op_selecting_banks_only_on_change() {
    let config = CaptureConfig::LINE_BAND;
    let seq = init_sequence(&config).unwrap();
    let mut expected: Vec<I2c> = id_reads([0x80, 0x30]).into();
    let mut bank = None;
    let mut selects = 0;
    let mut select = |expected: &mut Vec<I2c>, b: Bank| {
        if bank != Some(b) {
            expected.push(I2c::write(I2C_ADDRESS, vec![REG_BANK, b as u8]));
            bank = Some(b);
            selects += 1;
        }
    };
    for op in seq.as_slice() {
        match *op {
            Op::Write {
                bank: b,
                reg,
                value,
            } => {
                select(&mut expected, b);
                expected.push(I2c::write(I2C_ADDRESS, vec![reg, value]));
            }
            Op::Update {
                bank: b,
                reg,
                clear,
                set,
            } => {
                select(&mut expected, b);
                // The register reads 0x98 (the value the e-puck1 library writes there
                // with AWB and AE on).
                expected.push(I2c::write_read(I2C_ADDRESS, vec![reg], vec![0x98]));
                expected.push(I2c::write(I2C_ADDRESS, vec![reg, (0x98 & !clear) | set]));
            }
        }
    }
    // A (pads), B (format), A (VSYNC, windows), B (scale), C (AWB), A (gains), C (AE).
    assert_eq!(selects, 7);
    let mut bus = I2cMock::new(&expected);
    let mut cam = Po8030::new(bus.clone());
    cam.init(&config).unwrap();
    bus.done();
}

#[test]
fn another_chip_at_the_address_is_refused_before_any_write() {
    let mut bus = I2cMock::new(&id_reads([0x60, 0x30]));
    let mut cam = Po8030::new(bus.clone());
    assert_eq!(
        cam.init(&CaptureConfig::LINE_BAND),
        Err(Po8030Error::WrongChip(0x6030))
    );
    bus.done();
}

#[test]
fn a_bus_error_stops_the_set_up_and_forgets_the_bank() {
    let expected = [
        I2c::write(I2C_ADDRESS, vec![REG_BANK, 1]).with_error(ErrorKind::Other),
        // The bank is unknown after the failure, so the next access selects it again.
        I2c::write(I2C_ADDRESS, vec![REG_BANK, 1]),
        I2c::write(I2C_ADDRESS, vec![0x4E, 0x30]),
    ];
    let mut bus = I2cMock::new(&expected);
    let mut cam = Po8030::new(bus.clone());
    assert_eq!(
        cam.write(Bank::B, 0x4E, 0x30),
        Err(Po8030Error::I2c(ErrorKind::Other))
    );
    cam.write(Bank::B, 0x4E, 0x30).unwrap();
    bus.done();
}
