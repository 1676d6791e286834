//! The bring-up report: each device checked on its own, each figure beside the range
//! a healthy board gives, and one camera band dumped as hex for the host to save as
//! a picture (`firmware-epuck2/band2png.py`).
//!
//! Every line is `key=value` text, as the rest of the firmware's log:
//!
//! ```text
//! bringup.mcu=ok dev_id=0x413 rev_id=0x1007
//! bringup.camera=FAIL Sensor(Bus(..))
//! bringup.frame_period_us=66700 expect=20000..200000 ok
//! bringup.proximity=skipped not_in_this_firmware
//! bringup=done ok=7 failed=1 skipped=1
//! ```
//!
//! [`Runner`] is what keeps the devices independent: a failed check is reported and
//! the next one runs.

use core::fmt::{self, Write};

/// How one check ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Outcome {
    /// The device answered as a healthy one does.
    Ok,
    /// It did not (the details are on the line).
    Failed,
    /// Not checked, for the reason given.
    Skipped(&'static str),
}

/// The range a healthy board's figure falls in, inclusive.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Expect {
    /// Lowest healthy value.
    pub min: u32,
    /// Highest healthy value.
    pub max: u32,
}

impl Expect {
    /// `min..=max`.
    pub const fn range(min: u32, max: u32) -> Expect {
        Expect { min, max }
    }

    /// Exactly `value`.
    pub const fn exactly(value: u32) -> Expect {
        Expect {
            min: value,
            max: value,
        }
    }

    /// Whether `value` is healthy.
    pub const fn holds(&self, value: u32) -> bool {
        self.min <= value && value <= self.max
    }
}

/// Runs checks one after another and writes one line each, whatever the previous ones
/// did, then a summary.
pub struct Runner<W> {
    out: W,
    ok: u32,
    failed: u32,
    skipped: u32,
}

impl<W: Write> Runner<W> {
    /// A runner writing to `out`.
    pub const fn new(out: W) -> Runner<W> {
        Runner {
            out,
            ok: 0,
            failed: 0,
            skipped: 0,
        }
    }

    /// Runs `check`, which writes its details to the line (after `bringup.NAME=ok `)
    /// and says how it ended. A check that fails or is skipped does not stop the next.
    // Not inlined: a bring-up report calls these a dozen times each, and every copy
    // would carry its own formatting code (flash the firmware pays for).
    #[inline(never)]
    pub fn check(
        &mut self,
        name: &str,
        check: &mut dyn FnMut(&mut Details<'_, W>) -> Outcome,
    ) -> Outcome {
        let mut details = Details {
            out: &mut self.out,
            text: [0; DETAILS],
            len: 0,
        };
        let outcome = check(&mut details);
        let (text, len) = (details.text, details.len);
        let text = core::str::from_utf8(text.get(..len).unwrap_or(&[])).unwrap_or("?");
        let _ = match outcome {
            Outcome::Ok => write!(self.out, "bringup.{name}=ok {text}"),
            Outcome::Failed => write!(self.out, "bringup.{name}=FAIL {text}"),
            Outcome::Skipped(why) => write!(self.out, "bringup.{name}=skipped {why}"),
        };
        let _ = self.out.write_str(LINE_END);
        self.count(outcome);
        outcome
    }

    /// Reports a measured figure against its healthy range: `bringup.NAME=VALUE
    /// expect=MIN..MAX ok|FAIL`; `None` (not measured) is a failure.
    #[inline(never)]
    pub fn figure(&mut self, name: &str, value: Option<u32>, expect: Expect) -> Outcome {
        let outcome = match value {
            Some(v) if expect.holds(v) => Outcome::Ok,
            _ => Outcome::Failed,
        };
        let verdict = if outcome == Outcome::Ok { "ok" } else { "FAIL" };
        let _ = match value {
            Some(v) => write!(
                self.out,
                "bringup.{name}={v} expect={}..{} {verdict}",
                expect.min, expect.max
            ),
            None => write!(
                self.out,
                "bringup.{name}=none expect={}..{} {verdict}",
                expect.min, expect.max
            ),
        };
        let _ = self.out.write_str(LINE_END);
        self.count(outcome);
        outcome
    }

    fn count(&mut self, outcome: Outcome) {
        match outcome {
            Outcome::Ok => self.ok += 1,
            Outcome::Failed => self.failed += 1,
            Outcome::Skipped(_) => self.skipped += 1,
        }
    }

    /// Writes the summary line and gives back the writer and the counts
    /// `(ok, failed, skipped)`.
    pub fn finish(mut self) -> (W, [u32; 3]) {
        let _ = write!(
            self.out,
            "bringup=done ok={} failed={} skipped={}",
            self.ok, self.failed, self.skipped
        );
        let _ = self.out.write_str(LINE_END);
        (self.out, [self.ok, self.failed, self.skipped])
    }

    /// The writer, for lines of the check's own (the band dump).
    pub fn out(&mut self) -> &mut W {
        &mut self.out
    }
}

/// A log line's end: CR LF and the NUL that keeps each line a segment of its own in
/// the link's byte stream (firmware-epuck2's `log!`).
pub const LINE_END: &str = "\r\n\0";

/// The longest details text of a line; longer text is cut there.
pub const DETAILS: usize = 96;

/// The details of one check's line: a bounded text (cut at [`DETAILS`] bytes), and the
/// log itself for checks that write lines of their own first (the band dump).
pub struct Details<'a, W> {
    out: &'a mut W,
    text: [u8; DETAILS],
    len: usize,
}

impl<W: Write> Details<'_, W> {
    /// The log, for whole lines of the check's own, written before its result line.
    pub fn log(&mut self) -> &mut W {
        self.out
    }
}

impl<W> Write for Details<'_, W> {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        for &b in s.as_bytes() {
            let Some(slot) = self.text.get_mut(self.len) else {
                return Ok(());
            };
            *slot = b;
            self.len += 1;
        }
        Ok(())
    }
}

/// The STM32F407's DBGMCU_IDCODE: DEV_ID (bits 11–0) 0x413 for the F405/407/415/417
/// (RM0090 §38.6.1, "DBGMCU_IDCODE"); REV_ID (bits 31–16) 0x1000 (rev A), 0x1001 (Z),
/// 0x1003 (1), 0x1007 (2), 0x100F/0x101F (Y, 4).
pub const F407_DEV_ID: u16 = 0x413;

/// Splits DBGMCU_IDCODE into (DEV_ID, REV_ID).
pub const fn idcode(raw: u32) -> (u16, u16) {
    ((raw & 0xFFF) as u16, (raw >> 16) as u16)
}

/// Whether `raw` is an F405/407/415/417's IDCODE.
pub const fn is_f407(raw: u32) -> bool {
    idcode(raw).0 == F407_DEV_ID
}

/// CRC-32 (IEEE 802.3, reflected, as zlib's `crc32`) of `bytes`, continued from `crc`
/// (0 to start).
pub fn crc32(crc: u32, bytes: impl IntoIterator<Item = u8>) -> u32 {
    let mut c = !crc;
    for b in bytes {
        c ^= u32::from(b);
        for _ in 0..8 {
            c = if c & 1 != 0 {
                (c >> 1) ^ 0xEDB8_8320
            } else {
                c >> 1
            };
        }
    }
    !c
}

/// The bytes of a DMA band in bus order (the DCMI packs the first byte of the bus
/// into a word's lowest byte).
pub fn band_bytes(words: &[u32]) -> impl Iterator<Item = u8> + '_ {
    words.iter().flat_map(|w| w.to_le_bytes())
}

/// Dumps a band of `columns` RGB565 pixels × `rows` from the DMA words, as
///
/// ```text
/// band=begin columns=160 rows=8 format=rgb565be
/// band_row=0 <columns × 4 hex digits: each pixel's two bus bytes, high byte first>
/// …
/// band=end crc32=<8 hex digits of zlib's crc32 over all the bytes>
/// ```
///
/// A band whose words are not `columns × rows × 2` bytes is refused (`Err`, nothing
/// written).
pub fn dump_band(
    out: &mut impl Write,
    words: &[u32],
    columns: usize,
    rows: usize,
) -> Result<(), DumpError> {
    let row_bytes = columns.checked_mul(2).ok_or(DumpError::Shape)?;
    if columns == 0
        || rows == 0
        || row_bytes.checked_mul(rows) != words.len().checked_mul(4)
        || !row_bytes.is_multiple_of(4)
    {
        return Err(DumpError::Shape);
    }
    let row_words = row_bytes / 4;
    if row_words == 0 {
        // Unreachable after the checks above (columns ≥ 1, rows of whole words); said
        // again so that `chunks` has no zero-size panic path.
        return Err(DumpError::Shape);
    }
    let w = |r: fmt::Result| r.map_err(|_| DumpError::Write);
    w(write!(
        out,
        "band=begin columns={columns} rows={rows} format=rgb565be{LINE_END}"
    ))?;
    for (r, row) in words.chunks(row_words).enumerate() {
        w(write!(out, "band_row={r} "))?;
        for b in band_bytes(row) {
            w(write!(out, "{b:02x}"))?;
        }
        w(out.write_str(LINE_END))?;
    }
    let crc = crc32(0, band_bytes(words));
    w(write!(out, "band=end crc32={crc:08x}{LINE_END}"))?;
    Ok(())
}

/// Why a band was not dumped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum DumpError {
    /// The words are not `columns × rows` RGB565 pixels, or a row is not whole words.
    Shape,
    /// The writer failed.
    Write,
}

/// The half-steps a wheel makes at `rate_milli_half_steps` (thousandths of a half-step
/// per second, as `StepRate`) held for `ticks` of a `tick_hz` timer, rounded down:
/// what the bring-up's wheel move is compared with. The stepper's accumulator makes
/// exactly this many, or one more when it starts with a carry.
pub const fn expected_half_steps(rate_milli_half_steps: u32, ticks: u32, tick_hz: u32) -> u32 {
    if tick_hz == 0 {
        return 0;
    }
    // ≤ 2³² × 2³² fits a u64; a quotient beyond u32 saturates.
    let n = rate_milli_half_steps as u64 * ticks as u64 / tick_hz as u64 / 1000;
    if n > u32::MAX as u64 {
        u32::MAX
    } else {
        n as u32
    }
}
