//! USART1 of the STM32F405/F407 as an `embedded-io` 0.7 byte stream, register by
//! register: the link's transport.
//!
//! QEMU's netduinoplus2 connects its first `-serial` chardev to USART1 (base
//! `0x4001_1000`, IRQ 37). Its model (hw/char/stm32f2xx_usart.c) keeps one received
//! byte in DR and takes the next from the chardev only once DR has been read; it
//! drops what arrives while `UE` and `RE` are clear, and transmits each DR write at
//! once (TXE always set). Registers used (RM0090 §30.6):
//!
//! | register | offset | bits used |
//! |---|---:|---|
//! | SR | 0x00 | RXNE (5): a byte is in DR; TXE (7): DR can take a byte |
//! | DR | 0x04 | the byte |
//! | BRR | 0x08 | the baud-rate divisor |
//! | CR1 | 0x0C | UE (13), TE (3), RE (2) |
//!
//! QEMU has no clock tree and ignores the baud rate; BRR is still programmed for
//! 115 200 baud from the 16 MHz HSI the chip runs on after reset (16 MHz / 115 200 =
//! 138.9 = mantissa 8, fraction 11/16), and RCC's USART1 clock enabled, so the driver
//! is what a board needs too — except the pins: on silicon PA9/PA10 (or the board's
//! pins) must also be put in their USART alternate function, which QEMU does not
//! model and this driver does not do.
//!
//! Receiving polls RXNE (no interrupt: the poll is what an idle robot does, and it
//! keeps the link's instruction count free of interrupt entries) and gathers a
//! whole frame — bytes up to a delimiter — before handing any of it on, as a DMA
//! receive up to an idle line would on a board. The time spent gathering (waiting
//! for the host, and the byte-by-byte register reads) is counted
//! ([`Usart1::waited`]), so what the link's own code costs per frame can be measured
//! without it. A wait longer than [`SILENCE_TICKS`] fails the read: a host that
//! went away (killed, crashed) must not leave QEMU spinning forever.

use core::ptr::{read_volatile, write_volatile};

use super::clock;

const BASE: usize = 0x4001_1000;
const SR: *mut u32 = BASE as *mut u32;
const DR: *mut u32 = (BASE + 0x04) as *mut u32;
const BRR: *mut u32 = (BASE + 0x08) as *mut u32;
const CR1: *mut u32 = (BASE + 0x0C) as *mut u32;
/// RCC_APB2ENR: bit 4 enables USART1's clock.
const RCC_APB2ENR: *mut u32 = 0x4002_3844 as *mut u32;

const SR_RXNE: u32 = 1 << 5;
const SR_TXE: u32 = 1 << 7;
const CR1_UE: u32 = 1 << 13;
const CR1_TE: u32 = 1 << 3;
const CR1_RE: u32 = 1 << 2;
/// 115 200 baud from 16 MHz: mantissa 8, fraction 11.
const BRR_115200_AT_16MHZ: u32 = (8 << 4) | 11;

/// The longest a read waits for a byte: 2²⁷ SysTick ticks, 0.8 s of virtual time
/// (8·10⁸ instructions) under `-icount shift=0`. Measured: QEMU runs this poll loop
/// at about 2.5 million instructions per second of real time (each status-register
/// read is an emulated device access), so that is about five minutes of real time
/// on that machine; a session's host sends its next request within microseconds of
/// virtual time.
pub const SILENCE_TICKS: u64 = 1 << 27;

/// Why the transport failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UsartError {
    /// No byte for [`SILENCE_TICKS`]: the host is gone.
    Silent,
}

impl core::fmt::Display for UsartError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str("no byte from the host for 2^27 SysTick ticks")
    }
}

impl core::error::Error for UsartError {}

impl embedded_io::Error for UsartError {
    fn kind(&self) -> embedded_io::ErrorKind {
        embedded_io::ErrorKind::TimedOut
    }
}

/// Bytes gathered before they are handed on: a request frame and its leading
/// delimiter; a longer run of bytes (noise) is handed on in pieces of this size.
const GATHER: usize = 40;

/// USART1, enabled, 8N1.
pub struct Usart1 {
    waited: u64,
    gathered: [u8; GATHER],
    len: usize,
    pos: usize,
}

impl Usart1 {
    /// Enables USART1's clock, sets 115 200 baud and enables the transmitter and
    /// the receiver. Bytes that arrived before this were dropped by the peripheral.
    pub fn enable() -> Usart1 {
        // SAFETY: RCC_APB2ENR, BRR and CR1 are the STM32F4's memory-mapped RCC and
        // USART1 registers (QEMU maps RCC as an unimplemented device that ignores
        // the write); 32-bit volatile accesses have no effect beyond configuring
        // the peripheral, and nothing else in this firmware touches them.
        unsafe {
            write_volatile(RCC_APB2ENR, read_volatile(RCC_APB2ENR) | (1 << 4));
            write_volatile(BRR, BRR_115200_AT_16MHZ);
            write_volatile(CR1, CR1_UE | CR1_TE | CR1_RE);
        }
        Usart1 {
            waited: 0,
            gathered: [0; GATHER],
            len: 0,
            pos: 0,
        }
    }

    /// Sends one delimiter, an empty frame every decoder ignores: the host waits for
    /// it before its first request, so nothing it sends is dropped by a receiver
    /// not yet enabled.
    pub fn announce_ready(&mut self) {
        self.put(0);
    }

    /// SysTick ticks spent gathering received bytes so far.
    #[inline]
    pub fn waited(&self) -> u64 {
        self.waited
    }

    /// Sends one byte.
    #[inline]
    fn put(&mut self, byte: u8) {
        // SAFETY: SR and DR are USART1's registers; reading SR has no side effect
        // beyond the model's, writing DR when TXE is set sends the byte.
        unsafe {
            while read_volatile(SR) & SR_TXE == 0 {}
            write_volatile(DR, u32::from(byte));
        }
    }
}

impl embedded_io::ErrorType for Usart1 {
    type Error = UsartError;
}

impl embedded_io::Read for Usart1 {
    /// Hands on gathered bytes; when none are left, gathers the next frame first.
    #[inline]
    fn read(&mut self, buf: &mut [u8]) -> Result<usize, UsartError> {
        if buf.is_empty() {
            return Ok(0);
        }
        if self.pos >= self.len {
            self.gather()?;
        }
        let rest = self.gathered.get(self.pos..self.len).unwrap_or(&[]);
        let n = rest.len().min(buf.len());
        for (slot, &byte) in buf.iter_mut().zip(rest) {
            *slot = byte;
        }
        self.pos += n;
        Ok(n)
    }
}

impl Usart1 {
    /// Receives bytes up to and including a delimiter (or [`GATHER`] of them),
    /// counting the ticks it took.
    #[inline(never)]
    fn gather(&mut self) -> Result<(), UsartError> {
        let begin = clock::now();
        let mut polls = 0u32;
        self.len = 0;
        self.pos = 0;
        while self.len < GATHER {
            // SAFETY: reading SR has no side effect beyond the model's; reading DR
            // when RXNE is set takes the received byte.
            let byte = unsafe {
                while read_volatile(SR) & SR_RXNE == 0 {
                    polls = polls.wrapping_add(1);
                    if polls.is_multiple_of(4096)
                        && clock::now().wrapping_sub(begin) > SILENCE_TICKS
                    {
                        return Err(UsartError::Silent);
                    }
                }
                read_volatile(DR) as u8
            };
            if let Some(slot) = self.gathered.get_mut(self.len) {
                *slot = byte;
            }
            self.len += 1;
            if byte == 0 {
                break;
            }
        }
        self.waited = self.waited.saturating_add(clock::now().wrapping_sub(begin));
        Ok(())
    }
}

impl embedded_io::Write for Usart1 {
    #[inline]
    fn write(&mut self, buf: &[u8]) -> Result<usize, UsartError> {
        for &byte in buf {
            self.put(byte);
        }
        Ok(buf.len())
    }

    fn flush(&mut self) -> Result<(), UsartError> {
        Ok(())
    }
}
