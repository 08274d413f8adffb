//! Classic CAN at the frame level: the [`CanFrame`] value type and the non-blocking
//! [`CanTransport`] seam the CiA 402 master is generic over.
//!
//! Why not `embedded_can::nb::Can`: that trait has no way to report the controller state
//! (error-active / error-passive / bus-off) and error counters, which the supervisor must see
//! every tick, and its frame is a trait over 11- and 29-bit ids and remote frames that this
//! rig never uses. The trait here is three methods, all non-blocking and allocation-free;
//! SocketCAN and the in-process mock bus both implement it.

use std::fmt;

/// Largest 11-bit identifier.
pub const MAX_STANDARD_ID: u16 = 0x7FF;

/// A classic CAN data frame with an 11-bit identifier and 0–8 data bytes.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub struct CanFrame {
    id: u16,
    len: u8,
    data: [u8; 8],
}

/// Why a frame could not be built.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum CanFrameError {
    /// The identifier does not fit 11 bits.
    #[error("CAN id 0x{id:X} does not fit 11 bits (max 0x7FF)")]
    IdTooLarge {
        /// The identifier given.
        id: u32,
    },
    /// More than 8 data bytes.
    #[error("CAN frame of {len} data bytes (max 8)")]
    TooLong {
        /// The length given.
        len: usize,
    },
}

impl CanFrame {
    /// A frame from an identifier and up to 8 data bytes, checked.
    pub fn new(id: u16, data: &[u8]) -> Result<Self, CanFrameError> {
        if id > MAX_STANDARD_ID {
            return Err(CanFrameError::IdTooLarge { id: u32::from(id) });
        }
        if data.len() > 8 {
            return Err(CanFrameError::TooLong { len: data.len() });
        }
        let mut bytes = [0u8; 8];
        bytes[..data.len()].copy_from_slice(data);
        Ok(Self {
            id,
            len: data.len() as u8,
            data: bytes,
        })
    }

    /// A frame from parts the caller has already proven valid (`id ≤ 0x7FF`, `len ≤ 8`).
    /// Used by the protocol codecs, whose identifiers are built from checked node ids; out of
    /// range parts are masked rather than trusted.
    pub(crate) const fn from_parts(id: u16, data: [u8; 8], len: u8) -> Self {
        debug_assert!(id <= MAX_STANDARD_ID && len <= 8);
        Self {
            id: id & MAX_STANDARD_ID,
            len: if len > 8 { 8 } else { len },
            data,
        }
    }

    /// The 11-bit identifier (the CANopen COB-ID).
    pub const fn id(&self) -> u16 {
        self.id
    }

    /// Number of data bytes, 0..=8.
    pub const fn len(&self) -> usize {
        self.len as usize
    }

    /// True if the frame carries no data (e.g. a SYNC without counter).
    pub const fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The data bytes.
    pub fn data(&self) -> &[u8] {
        &self.data[..self.len as usize]
    }

    /// All 8 data bytes, zero past `len()`.
    pub const fn data_padded(&self) -> [u8; 8] {
        self.data
    }
}

impl fmt::Debug for CanFrame {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Display::fmt(self, f)
    }
}

/// `candump`-like: `181 [6] 27 02 10 27 00 00`.
impl fmt::Display for CanFrame {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:03X} [{}]", self.id, self.len)?;
        for b in self.data() {
            write!(f, " {b:02X}")?;
        }
        Ok(())
    }
}

/// Why a non-blocking CAN operation did not complete. `Copy`, so it can travel in events.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum CanIoError {
    /// Nothing to receive, or the transmit queue is full: try again next tick.
    #[error("would block")]
    WouldBlock,
    /// The controller is bus-off; nothing can be sent until it recovers.
    #[error("CAN controller is bus-off")]
    BusOff,
    /// The interface is down or gone (`ENETDOWN`, `ENXIO`, `ENODEV`).
    #[error("CAN interface is down (os error {errno})")]
    InterfaceDown {
        /// The operating system's error number.
        errno: i32,
    },
    /// Any other operating-system error.
    #[error("CAN i/o error (os error {errno})")]
    Os {
        /// The operating system's error number (0 if none was given).
        errno: i32,
    },
}

/// CAN controller error state (ISO 11898-1 fault confinement).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub enum BusState {
    /// Normal operation (both error counters below 96).
    #[default]
    ErrorActive,
    /// An error counter reached the warning level (≥ 96); still error-active on the wire.
    ErrorWarning,
    /// An error counter reached 128: the node may only send passive error flags.
    ErrorPassive,
    /// The transmit error counter passed 255: the node is off the bus.
    BusOff,
}

impl BusState {
    /// The state the ISO 11898 fault-confinement rules give for these error counters.
    pub const fn from_counters(tx_error_count: u16, rx_error_count: u16) -> Self {
        if tx_error_count > 255 {
            Self::BusOff
        } else if tx_error_count >= 128 || rx_error_count >= 128 {
            Self::ErrorPassive
        } else if tx_error_count >= 96 || rx_error_count >= 96 {
            Self::ErrorWarning
        } else {
            Self::ErrorActive
        }
    }

    /// Short lowercase name, as in `ip -details link`.
    pub const fn name(self) -> &'static str {
        match self {
            Self::ErrorActive => "error-active",
            Self::ErrorWarning => "error-warning",
            Self::ErrorPassive => "error-passive",
            Self::BusOff => "bus-off",
        }
    }
}

impl fmt::Display for BusState {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Controller state and error counters of one CAN endpoint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct BusStatus {
    /// Current fault-confinement state.
    pub state: BusState,
    /// Transmit error counter (as last reported by the controller).
    pub tx_error_count: u8,
    /// Receive error counter (as last reported by the controller).
    pub rx_error_count: u8,
    /// How many times the controller went bus-off since the transport was opened.
    pub bus_off_count: u32,
    /// Received frames lost because a receive queue was full (controller or socket).
    pub rx_overrun_count: u32,
    /// Error reports seen (SocketCAN error frames, injected faults).
    pub error_report_count: u32,
}

/// A non-blocking classic-CAN endpoint.
///
/// Timing contract for every method: returns at once, never sleeps, never allocates. Called
/// from the control thread several times per tick.
pub trait CanTransport {
    /// Queues one frame for transmission. [`CanIoError::WouldBlock`] when the transmit queue
    /// is full (the frame was not queued), [`CanIoError::BusOff`] when the controller is off
    /// the bus.
    fn try_send(&mut self, frame: &CanFrame) -> Result<(), CanIoError>;

    /// Takes the oldest received data frame. [`CanIoError::WouldBlock`] when none is waiting.
    /// Error reports and frames this rig cannot carry (29-bit ids, remote frames) are consumed
    /// internally: they update [`CanTransport::bus_status`] instead of being returned.
    fn try_recv(&mut self) -> Result<CanFrame, CanIoError>;

    /// The controller's state and counters as last seen.
    fn bus_status(&self) -> BusStatus;
}

impl<T: CanTransport + ?Sized> CanTransport for &mut T {
    fn try_send(&mut self, frame: &CanFrame) -> Result<(), CanIoError> {
        (**self).try_send(frame)
    }
    fn try_recv(&mut self) -> Result<CanFrame, CanIoError> {
        (**self).try_recv()
    }
    fn bus_status(&self) -> BusStatus {
        (**self).bus_status()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_construction_checks_id_and_length() {
        let f = CanFrame::new(0x181, &[0x27, 0x02, 1, 2, 3, 4]).unwrap();
        assert_eq!(f.id(), 0x181);
        assert_eq!(f.len(), 6);
        assert_eq!(f.data(), &[0x27, 0x02, 1, 2, 3, 4]);
        assert_eq!(f.to_string(), "181 [6] 27 02 01 02 03 04");
        assert_eq!(
            CanFrame::new(0x800, &[]),
            Err(CanFrameError::IdTooLarge { id: 0x800 })
        );
        assert_eq!(
            CanFrame::new(0x1, &[0; 9]),
            Err(CanFrameError::TooLong { len: 9 })
        );
        assert!(CanFrame::new(0x080, &[]).unwrap().is_empty());
    }

    #[test]
    fn bus_state_follows_the_fault_confinement_thresholds() {
        assert_eq!(BusState::from_counters(0, 0), BusState::ErrorActive);
        assert_eq!(BusState::from_counters(95, 95), BusState::ErrorActive);
        assert_eq!(BusState::from_counters(96, 0), BusState::ErrorWarning);
        assert_eq!(BusState::from_counters(0, 127), BusState::ErrorWarning);
        assert_eq!(BusState::from_counters(0, 128), BusState::ErrorPassive);
        assert_eq!(BusState::from_counters(255, 0), BusState::ErrorPassive);
        assert_eq!(BusState::from_counters(256, 0), BusState::BusOff);
    }
}
