//! The 16-position selector: four pins, read after their pull resistors have settled,
//! twice, and believed only when both reads agree.
//!
//! | fact | value | source |
//! |---|---|---|
//! | pins | SEL_0 PC13, SEL_1 PC14, SEL_2 PC15, SEL_3 PD4, inputs with **pull-downs** | `ChibiOS_ext/os/hal/boards/epuck2/board.h` (`PIN_PUPDR_PULLDOWN(GPIOC_SEL_0)` …), e-puck2/e-puck2_main-processor |
//! | position | SEL_0 + 2·SEL_1 + 4·SEL_2 + 8·SEL_3 | `get_selector` in `src/selector.c` |
//!
//! GCtronic's board file sets the pulls before `main` runs, so its first read comes
//! long after they settled. Here the pins are configured in `main`, just before the
//! read: an internal pull (40 kΩ typical, DS8626, I/O static characteristics) against the switch's and
//! the trace's capacitance needs microseconds to reach the level, and a read at once
//! can see the reset state. So the firmware waits [`SETTLE_US`], reads, waits again,
//! reads again.

/// How long the firmware waits after configuring the pins, and between the two reads,
/// in µs: 1 ms, hundreds of RC time constants of a 40 kΩ pull on ~100 pF (4 µs).
pub const SETTLE_US: u32 = 1_000;

/// How many pairs of reads the firmware tries before it gives up on a position that
/// keeps changing (a switch turned during boot).
pub const ATTEMPTS: u8 = 5;

/// Why no position was read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum SelectorError {
    /// Every pair of reads disagreed: the last two are given.
    Unstable {
        /// The first read of the last pair.
        first: u8,
        /// The second.
        second: u8,
    },
}

/// The position of one read of the four pins, `[SEL_0, SEL_1, SEL_2, SEL_3]`.
pub const fn position(pins: [bool; 4]) -> u8 {
    (pins[0] as u8) | (pins[1] as u8) << 1 | (pins[2] as u8) << 2 | (pins[3] as u8) << 3
}

/// The position from two reads taken [`SETTLE_US`] apart: the position if they agree.
pub const fn debounce(first: [bool; 4], second: [bool; 4]) -> Result<u8, SelectorError> {
    let (a, b) = (position(first), position(second));
    if a == b {
        Ok(a)
    } else {
        Err(SelectorError::Unstable {
            first: a,
            second: b,
        })
    }
}

/// Reads the selector with `read` (one read of the four pins) and `wait` (waits
/// [`SETTLE_US`]): wait, read, wait, read, up to [`ATTEMPTS`] pairs until a pair agrees.
pub fn read_stable(
    mut read: impl FnMut() -> [bool; 4],
    mut wait: impl FnMut(),
) -> Result<u8, SelectorError> {
    let mut last = SelectorError::Unstable {
        first: 0,
        second: 0,
    };
    for _ in 0..ATTEMPTS {
        wait();
        let first = read();
        wait();
        let second = read();
        match debounce(first, second) {
            Ok(p) => return Ok(p),
            Err(e) => last = e,
        }
    }
    Err(last)
}
