//! Errors of the CiA 402 driver. All are `Copy` so they can travel in the master's events on
//! the control thread. A drive's refusal (SDO abort, EMCY) is kept apart from a failing link
//! (bus error) and from a drive that does not answer (timeout).

use std::fmt;

use crate::hw::CanIoError;

use super::power::PowerState;
use super::sdo::{SdoAbortCode, SdoDecodeError};

/// What the master was waiting for when a timeout hit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Waiting {
    /// The boot-up message after NMT reset communication.
    BootUp,
    /// A heartbeat with state Operational after NMT start.
    Operational,
    /// The first TPDO1 after NMT start.
    FirstFeedback,
    /// A power state (enable, fault reset).
    PowerState(PowerState),
    /// The next heartbeat (0x1017 is configured).
    Heartbeat,
}

impl fmt::Display for Waiting {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::BootUp => f.write_str("boot-up message"),
            Self::Operational => f.write_str("heartbeat with state operational"),
            Self::FirstFeedback => f.write_str("first TPDO1"),
            Self::PowerState(s) => write!(f, "power state {s}"),
            Self::Heartbeat => f.write_str("heartbeat"),
        }
    }
}

/// A CiA 402 driver error.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum Error {
    /// The drive refused an SDO transfer.
    #[error("SDO abort {code}: node {node}, object 0x{index:04X}:{subindex:02X}")]
    SdoAbort {
        /// Node id.
        node: u8,
        /// Object index.
        index: u16,
        /// Sub-index.
        subindex: u8,
        /// The drive's reason.
        code: SdoAbortCode,
    },
    /// The drive did not answer an SDO request in time.
    #[error("SDO timeout after {timeout_ms} ms: node {node}, object 0x{index:04X}:{subindex:02X}")]
    SdoTimeout {
        /// Node id.
        node: u8,
        /// Object index.
        index: u16,
        /// Sub-index.
        subindex: u8,
        /// The timeout that expired.
        timeout_ms: u32,
    },
    /// An SDO read returned a value other than the one required (e.g. 0x6061 ≠ 8).
    #[error(
        "SDO value {value} where {expected} is required: node {node}, object 0x{index:04X}:{subindex:02X}"
    )]
    SdoUnexpectedValue {
        /// Node id.
        node: u8,
        /// Object index.
        index: u16,
        /// Sub-index.
        subindex: u8,
        /// Value read.
        value: u32,
        /// Value required.
        expected: u32,
    },
    /// The SDO response was malformed or for another object.
    #[error("SDO protocol error ({error}): node {node}, object 0x{index:04X}:{subindex:02X}")]
    SdoProtocol {
        /// Node id.
        node: u8,
        /// Object index of the request.
        index: u16,
        /// Sub-index of the request.
        subindex: u8,
        /// What was wrong.
        error: SdoProtocolError,
    },
    /// A drive did not reach a state in time.
    #[error("timeout after {timeout_ms} ms waiting for {what}: node {node}")]
    Timeout {
        /// Node id.
        node: u8,
        /// What did not arrive.
        what: Waiting,
        /// The timeout that expired.
        timeout_ms: u32,
    },
    /// The CAN link failed.
    #[error("CAN bus error: {0}")]
    Bus(CanIoError),
    /// The drive reported an emergency.
    #[error("emergency 0x{code:04X}: node {node}")]
    Emergency {
        /// Node id.
        node: u8,
        /// Emergency error code.
        code: u16,
    },
    /// The drive is in Fault (or Fault reaction active) where the master needs it healthy.
    #[error("drive in fault: node {node}")]
    DriveFault {
        /// Node id.
        node: u8,
    },
    /// The master configuration cannot be used.
    #[error("invalid CiA 402 master configuration: {0}")]
    Config(ConfigProblem),
    /// A power command was given while the drives are not started (NMT operational).
    #[error("drives are not started: power commands need a completed start-up")]
    NotStarted,
    /// At start-up the drive's statusword (0x6041) shows its motor powered (Operation
    /// enabled, Quick stop active or Fault reaction active): the master configures only
    /// unpowered drives, since a configuration rewrites what a moving drive runs on.
    #[error(
        "drive powered at start-up (statusword 0x{statusword:04X}): node {node}; it must be switched off before it is configured"
    )]
    PoweredAtStartup {
        /// Node id.
        node: u8,
        /// Statusword read.
        statusword: u16,
    },
    /// A drive that had finished its start-up booted again while the others were still
    /// starting.
    #[error("drive rebooted during start-up: node {node}")]
    RebootedDuringStartup {
        /// Node id.
        node: u8,
    },
}

/// Why an SDO response was unusable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SdoProtocolError {
    /// The frame did not decode.
    Decode(SdoDecodeError),
    /// The response named another object than the request.
    WrongObject {
        /// Index in the response.
        index: u16,
        /// Sub-index in the response.
        subindex: u8,
    },
    /// A download was answered with upload data or vice versa.
    WrongKind,
}

impl fmt::Display for SdoProtocolError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Decode(e) => write!(f, "{e}"),
            Self::WrongObject { index, subindex } => {
                write!(f, "response names object 0x{index:04X}:{subindex:02X}")
            }
            Self::WrongKind => f.write_str("response does not match the request kind"),
        }
    }
}

/// A master configuration the drives cannot be given.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ConfigProblem {
    /// The control period has no 0x60C2 encoding (value 1..=255 × 10^exp s) or no whole µs.
    Period {
        /// The period, ns.
        period_ns: u64,
    },
    /// The master's own node id is one of the drives'.
    MasterNodeId {
        /// The clashing id.
        node: u8,
    },
    /// A leg's node id is not 1..=127.
    NodeId {
        /// Leg 1..=6.
        leg: u8,
        /// The id.
        node: u8,
    },
    /// A heartbeat time is 0 or does not fit its object.
    Heartbeat,
}

impl fmt::Display for ConfigProblem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Period { period_ns } => write!(
                f,
                "control period {period_ns} ns has no 0x60C2 encoding (whole µs, value 1..255 × 10^exp s)"
            ),
            Self::MasterNodeId { node } => {
                write!(f, "master node id {node} is also a drive's node id")
            }
            Self::NodeId { leg, node } => write!(f, "leg {leg} node id {node} is not 1..127"),
            Self::Heartbeat => f.write_str("heartbeat times must be 1..65535 ms"),
        }
    }
}

/// Result alias of this module.
pub type Result<T, E = Error> = std::result::Result<T, E>;
