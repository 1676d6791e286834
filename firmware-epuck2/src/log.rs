//! Logs over USART3 (PD8 TX, 115200 8N1): the UART the e-puck2's programmer passes
//! through to the host as its second USB serial port ("Serial Monitor", mode
//! `UART_407_PASSTHROUGH`).
//!
//! Sources: `GPIOD_UART_TX` PD8 / `GPIOD_UART_RX` PD9, alternate 7, in
//! `ChibiOS_ext/os/hal/boards/epuck2/board.h` and `sdStart(&SD3, …)` at 115200 in
//! `src/serial_comm.c` (e-puck2/e-puck2_main-processor); the programmer's side is
//! `UART_407` at 115200 in `src/communications.c` (e-puck2/e-puck2-programmer), and
//! its USB interface 2 is the "Serial Monitor (SD3)" (`epuck2_port_check.sh` in
//! EPFL-MICRO-315/Create_VSCode_e-puck2).

use core::fmt::{self, Write};
use stm32f4xx_hal::pac::{self, USART3};
use stm32f4xx_hal::serial::Tx;

/// The log: `key=value` lines, each ended by `\r\n` and a NUL. The NUL makes every
/// line a segment of its own between two COBS delimiters, so in mode 2, where the
/// link's frames share this UART, `sim-host operator` (`ssrl_link::textlog`) tells
/// the lines from the frames and shows them; a terminal does not display a NUL.
pub struct Log {
    tx: Tx<USART3>,
}

impl Log {
    /// Wraps USART3's transmitter.
    pub fn new(tx: Tx<USART3>) -> Log {
        Log { tx }
    }

    /// Writes raw bytes (the link's frames), waiting for the transmitter.
    pub fn write_bytes(&mut self, bytes: &[u8]) {
        for &byte in bytes {
            // The transmitter's only error is none (`Infallible` in practice): wait.
            let _ = nb::block!(embedded_hal_nb::serial::Write::write(&mut self.tx, byte));
        }
    }

    /// Waits until the last byte has left the transmitter.
    pub fn flush(&mut self) {
        let _ = nb::block!(embedded_hal_nb::serial::Write::flush(&mut self.tx));
    }
}

impl Write for Log {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        self.tx.write_str(s)
    }
}

/// Writes one log line (errors writing to a UART have nowhere to go: dropped).
#[macro_export]
macro_rules! log {
    ($log:expr, $($arg:tt)*) => {{
        use core::fmt::Write as _;
        let _ = write!($log, $($arg)*);
        let _ = $log.write_str("\r\n\0");
    }};
}

/// A transmitter for the panic handler only: it writes USART3's data register
/// directly, whoever owns the [`Log`].
pub struct PanicWriter {
    usart: USART3,
}

impl PanicWriter {
    /// Takes USART3 without asking its owner.
    ///
    /// # Safety
    ///
    /// Only from the panic handler, with interrupts disabled: the normal log is never
    /// used again, so the two never interleave on the register.
    pub unsafe fn steal() -> PanicWriter {
        // SAFETY: the caller guarantees no other user of USART3 runs from now on.
        PanicWriter {
            usart: unsafe { pac::USART3::steal() },
        }
    }
}

impl Write for PanicWriter {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        // USART3 may not have been set up yet (a panic before the log): then TXE never
        // rises, so give up on a byte after ~1 ms rather than hang.
        for &byte in s.as_bytes() {
            let mut spins = 0u32;
            while self.usart.sr().read().txe().bit_is_clear() {
                spins += 1;
                if spins > 100_000 {
                    return Err(fmt::Error);
                }
            }
            self.usart.dr().write(|w| w.dr().set(u16::from(byte)));
        }
        Ok(())
    }
}
