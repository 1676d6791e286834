//! An adapter for transports on `embedded-io` 0.6 (feature `embedded-io-06`), such as
//! stm32f4xx-hal 0.23's serial ports; [`Link`](crate::Link) speaks 0.7, as
//! embassy-stm32 0.6 does.
//!
//! ```
//! use ssrl_link::io06::Io06;
//! use ssrl_link::paper::Paper;
//! use ssrl_link::Link;
//! # use embedded_io_06 as eio06;
//! # struct Uart;
//! # impl eio06::ErrorType for Uart { type Error = core::convert::Infallible; }
//! # impl eio06::Read for Uart { fn read(&mut self, _: &mut [u8]) -> Result<usize, Self::Error> { Ok(0) } }
//! # impl eio06::Write for Uart {
//! #     fn write(&mut self, b: &[u8]) -> Result<usize, Self::Error> { Ok(b.len()) }
//! #     fn flush(&mut self) -> Result<(), Self::Error> { Ok(()) }
//! # }
//! let link = Link::<Paper, _>::new(Io06(Uart)); // `Uart` implements embedded-io 0.6 Read + Write
//! # drop(link);
//! ```

use embedded_io_06 as eio06;

/// A 0.6 transport seen through the 0.7 traits.
#[derive(Debug)]
pub struct Io06<T>(pub T);

/// A 0.6 error seen as a 0.7 error.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Io06Error<E>(pub E);

impl<E: core::fmt::Debug> core::fmt::Display for Io06Error<E> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "{:?}", self.0)
    }
}

impl<E: core::fmt::Debug> core::error::Error for Io06Error<E> {}

impl<E: eio06::Error> embedded_io::Error for Io06Error<E> {
    fn kind(&self) -> embedded_io::ErrorKind {
        use eio06::ErrorKind as K6;
        use embedded_io::ErrorKind as K7;
        match self.0.kind() {
            K6::NotFound => K7::NotFound,
            K6::PermissionDenied => K7::PermissionDenied,
            K6::ConnectionRefused => K7::ConnectionRefused,
            K6::ConnectionReset => K7::ConnectionReset,
            K6::ConnectionAborted => K7::ConnectionAborted,
            K6::NotConnected => K7::NotConnected,
            K6::AddrInUse => K7::AddrInUse,
            K6::AddrNotAvailable => K7::AddrNotAvailable,
            K6::BrokenPipe => K7::BrokenPipe,
            K6::AlreadyExists => K7::AlreadyExists,
            K6::InvalidInput => K7::InvalidInput,
            K6::InvalidData => K7::InvalidData,
            K6::TimedOut => K7::TimedOut,
            K6::Interrupted => K7::Interrupted,
            K6::Unsupported => K7::Unsupported,
            K6::OutOfMemory => K7::OutOfMemory,
            K6::WriteZero => K7::WriteZero,
            _ => K7::Other,
        }
    }
}

impl<T: eio06::ErrorType> embedded_io::ErrorType for Io06<T> {
    type Error = Io06Error<T::Error>;
}

impl<T: eio06::Read> embedded_io::Read for Io06<T> {
    fn read(&mut self, buf: &mut [u8]) -> Result<usize, Self::Error> {
        self.0.read(buf).map_err(Io06Error)
    }
}

impl<T: eio06::Write> embedded_io::Write for Io06<T> {
    fn write(&mut self, buf: &[u8]) -> Result<usize, Self::Error> {
        self.0.write(buf).map_err(Io06Error)
    }

    fn flush(&mut self) -> Result<(), Self::Error> {
        self.0.flush().map_err(Io06Error)
    }
}
