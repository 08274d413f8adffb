//! DAQ errors, in two layers as tokio-modbus has them: the device answered with an
//! exception ([`ModbusException`], the device said no) versus the link failed
//! ([`LinkFailure`]: no reply in time, an I/O error, a reply that does not match). The
//! supervisor reacts differently: an exception means a configuration or device problem
//! and does not heal by reconnecting; a link failure may.

use std::fmt;
use std::io;

use super::registers::RegisterError;

/// A Modbus exception code (the byte after the function code | 0x80).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ExceptionCode(pub u8);

impl ExceptionCode {
    /// 0x01: function not supported.
    pub const ILLEGAL_FUNCTION: Self = Self(0x01);
    /// 0x02: register address not available.
    pub const ILLEGAL_DATA_ADDRESS: Self = Self(0x02);
    /// 0x03: a value in the request is not allowed (e.g. the quantity).
    pub const ILLEGAL_DATA_VALUE: Self = Self(0x03);
    /// 0x04: unrecoverable error in the device.
    pub const SERVER_DEVICE_FAILURE: Self = Self(0x04);
    /// 0x06: busy with a long command.
    pub const SERVER_DEVICE_BUSY: Self = Self(0x06);

    /// The Modbus specification's name.
    pub fn name(self) -> &'static str {
        match self.0 {
            0x01 => "illegal function",
            0x02 => "illegal data address",
            0x03 => "illegal data value",
            0x04 => "server device failure",
            0x05 => "acknowledge",
            0x06 => "server device busy",
            0x08 => "memory parity error",
            0x0A => "gateway path unavailable",
            0x0B => "gateway target device failed to respond",
            _ => "unknown exception",
        }
    }
}

impl fmt::Display for ExceptionCode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "0x{:02X} ({})", self.0, self.name())
    }
}

impl From<tokio_modbus::ExceptionCode> for ExceptionCode {
    fn from(e: tokio_modbus::ExceptionCode) -> Self {
        Self(u8::from(e))
    }
}

impl From<ExceptionCode> for tokio_modbus::ExceptionCode {
    fn from(e: ExceptionCode) -> Self {
        tokio_modbus::ExceptionCode::new(e.0)
    }
}

/// The device refused the request.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("Modbus exception {code} from slave {slave} to function 0x{function:02X}")]
pub struct ModbusException {
    /// Slave that answered.
    pub slave: u8,
    /// Function code of the request.
    pub function: u8,
    /// Exception code.
    pub code: ExceptionCode,
}

/// The link failed: no valid reply.
#[derive(Debug, thiserror::Error)]
pub enum LinkFailure {
    /// No reply within the timeout (also how a reply garbled beyond its CRC shows up:
    /// the RTU decoder drops the bytes and keeps waiting).
    #[error("no reply from slave {slave} within {timeout_ms} ms")]
    Timeout {
        /// Slave asked.
        slave: u8,
        /// Timeout, ms.
        timeout_ms: u64,
    },
    /// Reading or writing the port failed (port gone, end of file, undecodable bytes).
    #[error("serial I/O error talking to slave {slave}: {source}")]
    Io {
        /// Slave asked.
        slave: u8,
        /// The I/O error.
        source: io::Error,
    },
    /// A reply came that does not answer the request (other slave, other function,
    /// wrong register count).
    #[error("mismatched reply from slave {slave}: {reason}")]
    Protocol {
        /// Slave asked.
        slave: u8,
        /// What did not match.
        reason: String,
    },
}

impl LinkFailure {
    /// The counter this failure goes to.
    pub fn kind(&self) -> LinkFailureKind {
        match self {
            Self::Timeout { .. } => LinkFailureKind::Timeout,
            Self::Io { .. } => LinkFailureKind::Io,
            Self::Protocol { .. } => LinkFailureKind::Protocol,
        }
    }

    pub(crate) fn register(slave: u8, e: RegisterError) -> Self {
        Self::Protocol {
            slave,
            reason: e.to_string(),
        }
    }
}

/// Kinds of [`LinkFailure`], `Copy` for counters and status slots.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LinkFailureKind {
    /// [`LinkFailure::Timeout`].
    Timeout,
    /// [`LinkFailure::Io`].
    Io,
    /// [`LinkFailure::Protocol`].
    Protocol,
}

/// Why one poll gave no reading.
#[derive(Debug, thiserror::Error)]
pub enum DaqError {
    /// The device answered with an exception.
    #[error(transparent)]
    Exception(#[from] ModbusException),
    /// The link failed.
    #[error(transparent)]
    Link(#[from] LinkFailure),
}

impl DaqError {
    /// Whether this is a link failure (not a device refusal).
    pub fn is_link_failure(&self) -> bool {
        matches!(self, Self::Link(_))
    }
}
