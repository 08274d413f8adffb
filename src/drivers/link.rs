//! What the two serial sensor readers (IMU, LVDT DAQ) share: how a port is opened
//! ([`Connector`], [`SerialConnector`]), the reopen backoff, the injected time source, and
//! the reader status published for the supervisor ([`ReaderStatus`]).
//!
//! A reader is a tokio task that owns its port. When the port fails (end of file, an I/O
//! error — an unplugged USB adapter ends its device node) the task closes it and reopens
//! the same path with exponential backoff, forever, until stopped; the path may be absent
//! for a while and reappear.

use std::future::Future;
use std::io;
use std::sync::Arc;
use std::time::Duration;

use tokio::io::{AsyncRead, AsyncWrite};
use tokio_serial::{SerialPort as _, SerialPortBuilderExt as _, SerialStream};

use crate::slot::{SlotReader, SlotValue, pack_flags, unpack_flags};

/// Reader of a sensor reader's link status.
pub type StatusSlot = SlotReader<ReaderStatus, 6>;

/// Where readers get the time they stamp samples with, ns: the rig's injected clock in the
/// daemon (`TimeSource::new(move || clock.now().as_nanos())`, the system clock: the reader
/// tasks serve the real-time path), any monotonic source in tools and tests. Only stamps
/// come from here; I/O timeouts run on tokio's timer.
#[derive(Clone)]
pub struct TimeSource(Arc<dyn Fn() -> u64 + Send + Sync>);

impl TimeSource {
    /// Wraps a function returning the current time in ns.
    pub fn new(now_ns: impl Fn() -> u64 + Send + Sync + 'static) -> Self {
        Self(Arc::new(now_ns))
    }

    /// The current time, ns.
    pub fn now_ns(&self) -> u64 {
        (self.0)()
    }
}

impl std::fmt::Debug for TimeSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("TimeSource")
    }
}

/// Opens the byte stream of a reader, again after every failure. The serial port is
/// [`SerialConnector`]; tests may hand in any other stream (a `tokio::io::duplex`).
pub trait Connector: Send + 'static {
    /// The open link.
    type Stream: AsyncRead + AsyncWrite + Unpin + Send + 'static;

    /// Opens the link.
    fn connect(&mut self) -> impl Future<Output = io::Result<Self::Stream>> + Send;

    /// What is being opened, for messages (e.g. the device path).
    fn describe(&self) -> String;
}

/// A serial port by path: 8N1, no flow control, raw mode; input not yet read is discarded
/// on open (stale bytes from before a reconnect are not taken as fresh data).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SerialConnector {
    /// Device path, e.g. `/dev/ttyUSB0` or a pseudo-terminal; symlinks are followed at
    /// every open, so a `/dev/serial/by-id/…` link survives re-enumeration.
    pub path: String,
    /// Bit rate, bit/s.
    pub baud_rate: u32,
}

impl SerialConnector {
    /// A connector for `path` at `baud_rate`.
    pub fn new(path: impl Into<String>, baud_rate: u32) -> Self {
        Self {
            path: path.into(),
            baud_rate,
        }
    }

    /// Opens the port now (what [`Connector::connect`] does).
    pub fn open(&self) -> io::Result<SerialStream> {
        let port = tokio_serial::new(&self.path, self.baud_rate)
            .data_bits(tokio_serial::DataBits::Eight)
            .parity(tokio_serial::Parity::None)
            .stop_bits(tokio_serial::StopBits::One)
            .flow_control(tokio_serial::FlowControl::None)
            .open_native_async()
            .map_err(io::Error::from)?;
        port.clear(tokio_serial::ClearBuffer::Input)
            .map_err(io::Error::from)?;
        Ok(port)
    }
}

impl Connector for SerialConnector {
    type Stream = SerialStream;

    fn connect(&mut self) -> impl Future<Output = io::Result<SerialStream>> + Send {
        std::future::ready(self.open())
    }

    fn describe(&self) -> String {
        format!("{} at {} bit/s", self.path, self.baud_rate)
    }
}

/// Reopen delays: `initial`, doubled after each failed open up to `max`; back to
/// `initial` after a successful open.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Backoff {
    /// First delay after a failure.
    pub initial: Duration,
    /// Longest delay.
    pub max: Duration,
}

impl Default for Backoff {
    /// 50 ms doubling to 1 s: a replugged adapter is picked up within about a second.
    fn default() -> Self {
        Self {
            initial: Duration::from_millis(50),
            max: Duration::from_secs(1),
        }
    }
}

impl Backoff {
    /// The delay after `delay`.
    pub fn next(&self, delay: Duration) -> Duration {
        delay
            .saturating_mul(2)
            .clamp(self.initial, self.max.max(self.initial))
    }
}

/// State of a reader's link.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LinkState {
    /// First open not done yet.
    #[default]
    Opening,
    /// Port open, reading.
    Connected,
    /// The port failed or could not be opened; retrying with backoff.
    Reconnecting,
    /// The reader was stopped; no more samples.
    Stopped,
}

impl LinkState {
    fn code(self) -> u64 {
        match self {
            Self::Opening => 0,
            Self::Connected => 1,
            Self::Reconnecting => 2,
            Self::Stopped => 3,
        }
    }

    fn from_code(code: u64) -> Self {
        match code {
            1 => Self::Connected,
            2 => Self::Reconnecting,
            3 => Self::Stopped,
            _ => Self::Opening,
        }
    }

    /// Lower-case name for logs and JSON.
    pub fn name(self) -> &'static str {
        match self {
            Self::Opening => "opening",
            Self::Connected => "connected",
            Self::Reconnecting => "reconnecting",
            Self::Stopped => "stopped",
        }
    }
}

/// The kind of the last link failure, kept small and `Copy` for the status slot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LinkError {
    /// No failure yet.
    #[default]
    None,
    /// The device path does not exist (adapter unplugged, wrong path).
    NotFound,
    /// Not allowed to open the device.
    PermissionDenied,
    /// The device closed under the reader (end of file: the adapter went away).
    EndOfFile,
    /// No data or reply within the timeout.
    TimedOut,
    /// Bytes that do not form a valid frame (CRC, framing).
    InvalidData,
    /// Any other I/O error.
    Io,
}

impl LinkError {
    /// Classifies an I/O error.
    pub fn from_io(e: &io::Error) -> Self {
        match e.kind() {
            io::ErrorKind::NotFound => Self::NotFound,
            io::ErrorKind::PermissionDenied => Self::PermissionDenied,
            io::ErrorKind::UnexpectedEof | io::ErrorKind::BrokenPipe => Self::EndOfFile,
            io::ErrorKind::TimedOut => Self::TimedOut,
            io::ErrorKind::InvalidData => Self::InvalidData,
            _ => Self::Io,
        }
    }

    fn code(self) -> u64 {
        match self {
            Self::None => 0,
            Self::NotFound => 1,
            Self::PermissionDenied => 2,
            Self::EndOfFile => 3,
            Self::TimedOut => 4,
            Self::InvalidData => 5,
            Self::Io => 6,
        }
    }

    fn from_code(code: u64) -> Self {
        match code {
            1 => Self::NotFound,
            2 => Self::PermissionDenied,
            3 => Self::EndOfFile,
            4 => Self::TimedOut,
            5 => Self::InvalidData,
            6 => Self::Io,
            _ => Self::None,
        }
    }

    /// Lower-case name for logs and JSON.
    pub fn name(self) -> &'static str {
        match self {
            Self::None => "none",
            Self::NotFound => "not-found",
            Self::PermissionDenied => "permission-denied",
            Self::EndOfFile => "end-of-file",
            Self::TimedOut => "timed-out",
            Self::InvalidData => "invalid-data",
            Self::Io => "io",
        }
    }
}

/// A reader's health, published on every change for the supervisor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ReaderStatus {
    /// Link state.
    pub link: LinkState,
    /// No good data (IMU: accepted frame; DAQ: valid reply) for longer than the reader's
    /// silence timeout, or the link is down (none can arrive), or none yet since the
    /// reader started.
    pub silent: bool,
    /// Successful opens of the port.
    pub connects: u64,
    /// Failed opens (path absent, permission, busy).
    pub open_failures: u64,
    /// Links lost after being open (end of file, read or write error, or closed by the
    /// reader after a long silence).
    pub disconnects: u64,
    /// Time of the last good data, ns (0 = never).
    pub last_data_ns: u64,
    /// Time of the last change of `link` or `silent`, ns.
    pub changed_ns: u64,
    /// Kind of the last open or link failure.
    pub last_error: LinkError,
}

impl SlotValue<6> for ReaderStatus {
    fn to_words(&self) -> [u64; 6] {
        [
            self.link.code() | pack_flags([self.silent]) << 8 | self.last_error.code() << 16,
            self.connects,
            self.open_failures,
            self.disconnects,
            self.last_data_ns,
            self.changed_ns,
        ]
    }

    fn from_words(w: &[u64; 6]) -> Self {
        let [silent] = unpack_flags(w[0] >> 8);
        Self {
            link: LinkState::from_code(w[0] & 0xFF),
            silent,
            connects: w[1],
            open_failures: w[2],
            disconnects: w[3],
            last_data_ns: w[4],
            changed_ns: w[5],
            last_error: LinkError::from_code(w[0] >> 16 & 0xFF),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn backoff_doubles_to_the_cap() {
        let b = Backoff {
            initial: Duration::from_millis(50),
            max: Duration::from_millis(300),
        };
        let mut d = b.initial;
        let mut seen = vec![d];
        for _ in 0..4 {
            d = b.next(d);
            seen.push(d);
        }
        let ms: Vec<u128> = seen.iter().map(Duration::as_millis).collect();
        assert_eq!(ms, [50, 100, 200, 300, 300]);
    }

    #[test]
    fn status_round_trips_through_slot_words() {
        let s = ReaderStatus {
            link: LinkState::Reconnecting,
            silent: true,
            connects: 3,
            open_failures: 17,
            disconnects: 2,
            last_data_ns: 123_456_789,
            changed_ns: 987_654_321,
            last_error: LinkError::NotFound,
        };
        assert_eq!(ReaderStatus::from_words(&s.to_words()), s);
        for link in [
            LinkState::Opening,
            LinkState::Connected,
            LinkState::Reconnecting,
            LinkState::Stopped,
        ] {
            let s = ReaderStatus {
                link,
                last_error: LinkError::Io,
                ..Default::default()
            };
            assert_eq!(ReaderStatus::from_words(&s.to_words()), s);
        }
        for e in [
            LinkError::None,
            LinkError::NotFound,
            LinkError::PermissionDenied,
            LinkError::EndOfFile,
            LinkError::TimedOut,
            LinkError::InvalidData,
            LinkError::Io,
        ] {
            assert_eq!(LinkError::from_code(e.code()), e);
        }
    }

    #[test]
    fn opening_a_missing_port_is_an_os_error() {
        let c = SerialConnector::new("/nonexistent/rigd-test-port", 115_200);
        let e = c.open().unwrap_err();
        assert_eq!(LinkError::from_io(&e), LinkError::NotFound, "{e}");
        assert!(c.describe().contains("/nonexistent/rigd-test-port"));
    }
}
