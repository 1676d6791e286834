//! The bring-up report: every device checked on its own, figures against their
//! ranges, the band dump the host turns into a picture, the chip IDs.

use epuck2::bringup::{
    DETAILS, DumpError, Expect, F407_DEV_ID, Outcome, Runner, crc32, dump_band,
    expected_half_steps, idcode, is_f407,
};
use std::fmt::Write as _;

fn lines(s: &str) -> Vec<&str> {
    s.split("\r\n\0").filter(|l| !l.is_empty()).collect()
}

#[test]
fn a_failed_device_does_not_stop_the_next_and_the_summary_counts_each() {
    let mut r = Runner::new(String::new());
    let mut ran = Vec::new();
    r.check("mcu", &mut |d| {
        ran.push("mcu");
        let _ = write!(d, "dev_id=0x{:03x}", 0x413);
        Outcome::Ok
    });
    r.check("camera", &mut |d| {
        ran.push("camera");
        let _ = write!(d, "Sensor(Bus)");
        Outcome::Failed
    });
    r.check("wheels", &mut |_| {
        ran.push("wheels");
        Outcome::Ok
    });
    r.check("proximity", &mut |_| {
        ran.push("proximity");
        Outcome::Skipped("not_in_this_firmware")
    });
    let (out, counts) = r.finish();
    assert_eq!(ran, ["mcu", "camera", "wheels", "proximity"]);
    assert_eq!(counts, [2, 1, 1]);
    assert_eq!(
        lines(&out),
        [
            "bringup.mcu=ok dev_id=0x413",
            "bringup.camera=FAIL Sensor(Bus)",
            "bringup.wheels=ok ",
            "bringup.proximity=skipped not_in_this_firmware",
            "bringup=done ok=2 failed=1 skipped=1",
        ]
    );
    assert!(out.ends_with("\r\n\0"));
}

#[test]
fn figures_are_healthy_at_their_range_s_ends_and_fail_one_past_them() {
    let e = Expect::range(100, 200);
    let mut r = Runner::new(String::new());
    assert_eq!(r.figure("a", Some(100), e), Outcome::Ok);
    assert_eq!(r.figure("b", Some(200), e), Outcome::Ok);
    assert_eq!(r.figure("c", Some(99), e), Outcome::Failed);
    assert_eq!(r.figure("d", Some(201), e), Outcome::Failed);
    assert_eq!(r.figure("e", None, e), Outcome::Failed);
    assert_eq!(r.figure("f", Some(0), Expect::exactly(0)), Outcome::Ok);
    assert_eq!(r.figure("g", Some(1), Expect::exactly(0)), Outcome::Failed);
    let (out, counts) = r.finish();
    assert_eq!(counts, [3, 4, 0]);
    let l = lines(&out);
    assert_eq!(l[0], "bringup.a=100 expect=100..200 ok");
    assert_eq!(l[3], "bringup.d=201 expect=100..200 FAIL");
    assert_eq!(l[4], "bringup.e=none expect=100..200 FAIL");
}

#[test]
fn long_details_are_cut_not_overflowed() {
    let mut r = Runner::new(String::new());
    r.check("x", &mut |d| {
        for _ in 0..50 {
            let _ = d.write_str("0123456789");
        }
        Outcome::Ok
    });
    let (out, _) = r.finish();
    let first = lines(&out)[0];
    assert_eq!(first.len(), "bringup.x=ok ".len() + DETAILS);
}

#[test]
fn a_check_s_own_lines_come_before_its_result_line() {
    let mut r = Runner::new(String::new());
    r.check("band", &mut |d| {
        let _ = d.log().write_str("band=begin\r\n\0");
        Outcome::Ok
    });
    let (out, _) = r.finish();
    assert_eq!(lines(&out)[..2], ["band=begin", "bringup.band=ok "]);
}

#[test]
fn the_idcode_of_an_f407_rev_2_is_recognised_and_others_are_not() {
    assert_eq!(idcode(0x1007_6413), (0x413, 0x1007));
    assert!(is_f407(0x1007_6413));
    assert!(is_f407(u32::from(F407_DEV_ID)));
    assert!(!is_f407(0x1000_6419), "an F42x/43x");
    assert!(!is_f407(0), "a debugger-less read of zeros");
}

#[test]
fn crc32_is_zlib_s() {
    // zlib.crc32(b"123456789") == 0xCBF43926, the standard check value.
    assert_eq!(crc32(0, *b"123456789"), 0xCBF4_3926);
    assert_eq!(crc32(0, []), 0);
    // Continuing equals one pass.
    assert_eq!(crc32(crc32(0, *b"1234"), *b"56789"), 0xCBF4_3926);
}

#[test]
fn the_band_dump_is_one_hex_line_a_row_in_bus_order_with_its_crc() {
    // 4 columns × 2 rows: row 0 pixels 0x1234, 0x5678 …, bytes on the bus high first,
    // packed little-endian into words by the DCMI.
    let bytes: Vec<u8> = (0u8..16).collect();
    let words: Vec<u32> = bytes
        .chunks(4)
        .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    let mut out = String::new();
    dump_band(&mut out, &words, 4, 2).unwrap();
    let crc = crc32(0, bytes.iter().copied());
    assert_eq!(
        lines(&out),
        [
            "band=begin columns=4 rows=2 format=rgb565be",
            "band_row=0 0001020304050607",
            "band_row=1 08090a0b0c0d0e0f",
            &format!("band=end crc32={crc:08x}"),
        ]
    );
}

#[test]
fn a_band_of_the_wrong_shape_is_refused_before_anything_is_written() {
    let words = [0u32; 4];
    for (c, r) in [(4, 3), (0, 2), (4, 0), (2, 3), (3, 2), (usize::MAX, 2)] {
        let mut out = String::new();
        assert_eq!(
            dump_band(&mut out, &words, c, r),
            Err(DumpError::Shape),
            "{c}×{r}"
        );
        assert!(out.is_empty());
    }
    // The firmware's band: 160 × 8 in 640 words.
    let mut out = String::new();
    dump_band(&mut out, &[0u32; 640], 160, 8).unwrap();
    assert_eq!(lines(&out).len(), 10);
    assert_eq!(lines(&out)[1].len(), "band_row=0 ".len() + 640);
}

#[test]
fn the_wheel_move_s_expected_half_steps() {
    // 5 cm/s = 776.4 half-steps/s (776,365 milli): 1 s of 50 kHz ticks → 776.
    assert_eq!(expected_half_steps(776_365, 50_000, 50_000), 776);
    // 2000 half-steps/s for 25 ticks of 50 kHz: exactly 1.
    assert_eq!(expected_half_steps(2_000_000, 25, 50_000), 1);
    assert_eq!(expected_half_steps(2_000_000, 24, 50_000), 0);
    assert_eq!(
        expected_half_steps(u32::MAX, u32::MAX, 1),
        u32::MAX,
        "saturates"
    );
    assert_eq!(expected_half_steps(u32::MAX, 1, 1), 4_294_967);
    assert_eq!(expected_half_steps(1, 1, 0), 0);
}
