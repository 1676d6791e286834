//! A robot's text log and the link on one serial line (feature `std`): [`LogLines`]
//! takes the log lines out of the byte stream before the host's frame decoder sees
//! them.
//!
//! A robot that logs on the UART the link uses (the e-puck2's programmer passes one
//! UART through) ends every log line with a `0x00`, so each line is a segment of its
//! own between two delimiters and never runs into a frame. A segment made only of
//! printable ASCII (0x20–0x7E, tab, CR, LF) is a log line: every frame's second byte
//! is the protocol version (4; COBS leaves it in place, since it is not 0), a control
//! character, so no frame is ever taken for a line. Anything else — frames, damaged
//! frames, noise — passes on to the decoder unchanged, delimiter included.
//!
//! ```
//! use std::io::{Cursor, Read};
//! use ssrl_link::frame::{self, ReplyDecoder, REPLY_MAX_FRAME};
//! use ssrl_link::textlog::LogLines;
//! use ssrl_link::paper::{Paper, Reply};
//!
//! let mut wire = b"clocks=ok\r\n\0".to_vec();
//! let mut frame = [0u8; REPLY_MAX_FRAME];
//! let n = frame::encode(4, &Reply::Stopped, &mut frame).unwrap();
//! wire.extend_from_slice(&frame[..n]);
//!
//! let mut lines = Vec::new();
//! let mut link = LogLines::new(Cursor::new(wire), |line: &str| lines.push(line.to_string()));
//! let mut got = [0u8; 64];
//! let k = link.read(&mut got).unwrap();
//! let reply = ReplyDecoder::<Paper>::new().frames(&got[..k]).next().unwrap().unwrap();
//! assert_eq!(reply.message, Reply::Stopped);
//! drop(link);
//! assert_eq!(lines, ["clocks=ok"]);
//! ```

use std::io::{self, ErrorKind, Read, Write};
use std::string::String;
use std::vec::Vec;

/// A segment longer than this is no log line the robot writes: it passes on as is.
pub const MAX_LINE: usize = 512;

/// Whether `segment` (the bytes between two delimiters) is a log line.
pub fn is_log_line(segment: &[u8]) -> bool {
    !segment.is_empty()
        && segment
            .iter()
            .all(|&b| (0x20..=0x7E).contains(&b) || matches!(b, b'\t' | b'\r' | b'\n'))
}

/// A transport with the robot's log lines taken out (see the [module docs](self));
/// each line goes to `sink`, without its line ending.
pub struct LogLines<T, S> {
    inner: T,
    sink: S,
    /// The segment since the last delimiter.
    segment: Vec<u8>,
    /// Whether the segment outgrew [`MAX_LINE`] and is being passed on as it comes.
    passing: bool,
    /// Bytes for the caller, from `at`.
    ready: Vec<u8>,
    at: usize,
    lines: u64,
}

impl<T, S: FnMut(&str)> LogLines<T, S> {
    /// Wraps `inner`; log lines go to `sink`.
    pub fn new(inner: T, sink: S) -> Self {
        LogLines {
            inner,
            sink,
            segment: Vec::new(),
            passing: false,
            ready: Vec::new(),
            at: 0,
            lines: 0,
        }
    }

    /// Log lines taken out so far.
    pub fn lines(&self) -> u64 {
        self.lines
    }

    /// The wrapped transport.
    pub fn get_ref(&self) -> &T {
        &self.inner
    }

    /// The wrapped transport.
    pub fn get_mut(&mut self) -> &mut T {
        &mut self.inner
    }

    fn sort(&mut self, bytes: &[u8]) {
        for &byte in bytes {
            if byte == 0 {
                if self.passing {
                    self.ready.push(0);
                } else if is_log_line(&self.segment) {
                    let text = String::from_utf8_lossy(&self.segment);
                    (self.sink)(text.trim_end_matches(['\r', '\n']));
                    self.lines += 1;
                } else {
                    self.ready.extend_from_slice(&self.segment);
                    self.ready.push(0);
                }
                self.segment.clear();
                self.passing = false;
            } else if self.passing {
                self.ready.push(byte);
            } else {
                self.segment.push(byte);
                if self.segment.len() > MAX_LINE {
                    self.ready.append(&mut self.segment);
                    self.passing = true;
                }
            }
        }
    }
}

impl<T: Read, S: FnMut(&str)> Read for LogLines<T, S> {
    /// Returns frame bytes; `WouldBlock` when what arrived was only log text or a
    /// segment not yet complete (the host's "nothing yet"); `Ok(0)` at end of stream.
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        if self.at >= self.ready.len() {
            self.ready.clear();
            self.at = 0;
            let mut chunk = [0u8; 256];
            let n = self.inner.read(&mut chunk)?;
            if n == 0 {
                return Ok(0);
            }
            self.sort(&chunk[..n]);
            if self.ready.is_empty() {
                return Err(ErrorKind::WouldBlock.into());
            }
        }
        let rest = &self.ready[self.at..];
        let n = rest.len().min(buf.len());
        buf[..n].copy_from_slice(&rest[..n]);
        self.at += n;
        Ok(n)
    }
}

impl<T: Write, S> Write for LogLines<T, S> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.inner.write(buf)
    }
    fn flush(&mut self) -> io::Result<()> {
        self.inner.flush()
    }
}
