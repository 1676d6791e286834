//! The robot's end over `std::io` (feature `std`): [`FromStd`] lets a [`Link`](crate::Link)
//! (and so a [`Brain`](crate::brain::Brain)) run in a host process or thread, over a
//! socket, a pipe or a serial port — a robot in software, for tests and for
//! developing the host side without a firmware.
//!
//! ```
//! use std::os::unix::net::UnixStream;
//! use ssrl_link::brain::Brain;
//! use ssrl_link::host::{Host, HostConfig};
//! use ssrl_link::stdio::FromStd;
//! use ssrl_link::obstacle::Obstacle;
//! use ssrl_link::Link;
//!
//! let (host_end, robot_end) = UnixStream::pair().unwrap();
//! let robot = std::thread::spawn(move || {
//!     let mut link = Link::new(FromStd(robot_end));
//!     Brain::<Obstacle>::new().serve(&mut link, &mut ()).is_ok()
//! });
//! host_end.set_read_timeout(Some(std::time::Duration::from_millis(5))).unwrap();
//! let mut host = Host::<Obstacle, _>::new(host_end, HostConfig::default());
//! host.hello().unwrap();
//! assert_eq!(host.status().unwrap().controller, None);
//! host.stop().unwrap();
//! assert!(robot.join().unwrap(), "the brain returns once Stop is answered");
//! ```

use std::io;

/// A `std::io` transport seen through `embedded-io` 0.7. Reads block as the wrapped
/// transport's do (give the robot's end no read timeout: a timeout is an error here).
#[derive(Debug)]
pub struct FromStd<T>(pub T);

/// A `std::io::Error` seen as an `embedded-io` error.
#[derive(Debug)]
pub struct StdError(pub io::Error);

impl core::fmt::Display for StdError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        self.0.fmt(f)
    }
}

impl std::error::Error for StdError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        Some(&self.0)
    }
}

impl embedded_io::Error for StdError {
    fn kind(&self) -> embedded_io::ErrorKind {
        use embedded_io::ErrorKind as K;
        match self.0.kind() {
            io::ErrorKind::NotFound => K::NotFound,
            io::ErrorKind::PermissionDenied => K::PermissionDenied,
            io::ErrorKind::ConnectionRefused => K::ConnectionRefused,
            io::ErrorKind::ConnectionReset => K::ConnectionReset,
            io::ErrorKind::ConnectionAborted => K::ConnectionAborted,
            io::ErrorKind::NotConnected => K::NotConnected,
            io::ErrorKind::BrokenPipe => K::BrokenPipe,
            io::ErrorKind::InvalidInput => K::InvalidInput,
            io::ErrorKind::InvalidData => K::InvalidData,
            io::ErrorKind::TimedOut | io::ErrorKind::WouldBlock => K::TimedOut,
            io::ErrorKind::Interrupted => K::Interrupted,
            io::ErrorKind::WriteZero => K::WriteZero,
            _ => K::Other,
        }
    }
}

impl<T> embedded_io::ErrorType for FromStd<T> {
    type Error = StdError;
}

impl<T: io::Read> embedded_io::Read for FromStd<T> {
    fn read(&mut self, buf: &mut [u8]) -> Result<usize, StdError> {
        loop {
            match self.0.read(buf) {
                Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
                other => return other.map_err(StdError),
            }
        }
    }
}

impl<T: io::Write> embedded_io::Write for FromStd<T> {
    fn write(&mut self, buf: &[u8]) -> Result<usize, StdError> {
        self.0.write(buf).map_err(StdError)
    }

    fn flush(&mut self) -> Result<(), StdError> {
        self.0.flush().map_err(StdError)
    }
}
