//! What the master reports to the supervisor: a `Copy` event type and the fixed-capacity
//! queue that holds events between ticks (no allocation, oldest kept, overflow counted).

use std::fmt;

use crate::hw::{BusState, BusStatus, CanIoError};

use super::super::emcy::Emergency;
use super::super::error::Error;
use super::super::nmt::NmtState;
use super::super::power::PowerState;

/// Something the supervisor may have to react to. Leg indices are 0-based (leg 1 = 0);
/// `Display` names legs 1..6.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MasterEvent {
    /// All six drives are configured, NMT operational and sending TPDO1.
    StartupComplete,
    /// A drive failed a start-up step; the start-up of all six was aborted.
    StartupFailed {
        /// Leg index.
        leg: usize,
        /// The failed step.
        error: Error,
    },
    /// A boot-up message from a drive that was already started (it reset; its
    /// configuration is lost).
    DriveRebooted {
        /// Leg index.
        leg: usize,
    },
    /// A started drive's heartbeat shows another NMT state than Operational.
    NmtStateChanged {
        /// Leg index.
        leg: usize,
        /// The state in the heartbeat.
        state: NmtState,
    },
    /// No heartbeat from a drive within 3 × its producer time: the drive is lost.
    HeartbeatLost {
        /// Leg index.
        leg: usize,
    },
    /// Heartbeats from a lost drive arrive again.
    HeartbeatRestored {
        /// Leg index.
        leg: usize,
    },
    /// The decoded power state of a drive changed.
    PowerStateChanged {
        /// Leg index.
        leg: usize,
        /// Previous state (`None`: first sample or previous word undecodable).
        from: Option<PowerState>,
        /// New state.
        to: PowerState,
    },
    /// A statusword that matches no CiA 402 state (protocol error).
    StatuswordInvalid {
        /// Leg index.
        leg: usize,
        /// The word.
        statusword: u16,
    },
    /// Statusword bit 13 (CSP following error) rose (`active`) or fell.
    FollowingError {
        /// Leg index.
        leg: usize,
        /// Bit 13 now.
        active: bool,
    },
    /// An EMCY from a drive.
    Emergency {
        /// Leg index.
        leg: usize,
        /// The drive's node id.
        node: u8,
        /// The decoded message.
        emergency: Emergency,
    },
    /// A drive left Operation enabled while the master held all six enabled.
    LeftOperationEnabled {
        /// Leg index.
        leg: usize,
        /// The state it is in now.
        to: PowerState,
    },
    /// The enable sequence completed: all six in Operation enabled with bit 12 set.
    Enabled,
    /// The enable sequence failed; the master fell back to Shutdown for all six.
    EnableFailed {
        /// First leg that did not make it.
        leg: usize,
        /// Why.
        error: Error,
    },
    /// A fault reset did not bring a drive out of Fault.
    FaultResetFailed {
        /// Leg index.
        leg: usize,
        /// Why.
        error: Error,
    },
    /// The CAN controller changed error state (bus-off is among these).
    BusStateChanged {
        /// Previous state.
        from: BusState,
        /// New state.
        to: BusState,
        /// Counters at the change.
        status: BusStatus,
    },
    /// Received frames were lost (controller or socket queue overrun).
    RxOverrun {
        /// Total overruns since open.
        total: u32,
    },
    /// Frames of this cycle could not be sent; reported once until a cycle sends cleanly.
    TxFailed {
        /// The first error of the cycle.
        error: CanIoError,
        /// Frames not sent in that cycle.
        frames: u32,
    },
    /// Receiving failed with something other than "nothing waiting"; reported once until a
    /// receive succeeds.
    RxFailed {
        /// The error.
        error: CanIoError,
    },
    /// A cycle sent all frames again after [`MasterEvent::TxFailed`].
    TxRecovered,
}

impl MasterEvent {
    /// True for events that mean the motion cannot go on as commanded.
    pub fn is_fault(&self) -> bool {
        match self {
            Self::StartupFailed { .. }
            | Self::DriveRebooted { .. }
            | Self::NmtStateChanged { .. }
            | Self::HeartbeatLost { .. }
            | Self::StatuswordInvalid { .. }
            | Self::EnableFailed { .. }
            | Self::FaultResetFailed { .. }
            | Self::RxOverrun { .. }
            | Self::LeftOperationEnabled { .. }
            | Self::RxFailed { .. }
            | Self::TxFailed { .. } => true,
            Self::FollowingError { active, .. } => *active,
            Self::PowerStateChanged { to, .. } => {
                matches!(to, PowerState::Fault | PowerState::FaultReactionActive)
            }
            Self::Emergency { emergency, .. } => !emergency.is_reset(),
            Self::BusStateChanged { to, .. } => {
                matches!(to, BusState::ErrorPassive | BusState::BusOff)
            }
            Self::StartupComplete
            | Self::HeartbeatRestored { .. }
            | Self::Enabled
            | Self::TxRecovered => false,
        }
    }

    /// The leg concerned, if any (0-based).
    pub fn leg(&self) -> Option<usize> {
        match *self {
            Self::StartupFailed { leg, .. }
            | Self::DriveRebooted { leg }
            | Self::NmtStateChanged { leg, .. }
            | Self::HeartbeatLost { leg }
            | Self::HeartbeatRestored { leg }
            | Self::PowerStateChanged { leg, .. }
            | Self::StatuswordInvalid { leg, .. }
            | Self::FollowingError { leg, .. }
            | Self::Emergency { leg, .. }
            | Self::EnableFailed { leg, .. }
            | Self::LeftOperationEnabled { leg, .. }
            | Self::FaultResetFailed { leg, .. } => Some(leg),
            _ => None,
        }
    }
}

impl fmt::Display for MasterEvent {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::StartupComplete => f.write_str("start-up complete"),
            Self::StartupFailed { leg, error } => {
                write!(f, "start-up failed: {error} (leg {})", leg + 1)
            }
            Self::DriveRebooted { leg } => write!(f, "drive rebooted (leg {})", leg + 1),
            Self::NmtStateChanged { leg, state } => {
                write!(f, "drive NMT state {} (leg {})", state.name(), leg + 1)
            }
            Self::HeartbeatLost { leg } => write!(f, "heartbeat lost (leg {})", leg + 1),
            Self::HeartbeatRestored { leg } => write!(f, "heartbeat restored (leg {})", leg + 1),
            Self::PowerStateChanged { leg, from, to } => match from {
                Some(from) => write!(f, "power state {from} -> {to} (leg {})", leg + 1),
                None => write!(f, "power state {to} (leg {})", leg + 1),
            },
            Self::StatuswordInvalid { leg, statusword } => write!(
                f,
                "statusword 0x{statusword:04X} matches no state (leg {})",
                leg + 1
            ),
            Self::FollowingError { leg, active } => write!(
                f,
                "following error {} (leg {})",
                if *active { "set" } else { "cleared" },
                leg + 1
            ),
            Self::Emergency {
                leg,
                node,
                emergency,
            } => write!(f, "{emergency}: node {node} (leg {})", leg + 1),
            Self::LeftOperationEnabled { leg, to } => {
                write!(f, "left operation enabled for {to} (leg {})", leg + 1)
            }
            Self::Enabled => f.write_str("all drives in operation enabled"),
            Self::EnableFailed { leg, error } => {
                write!(f, "enable failed: {error} (leg {})", leg + 1)
            }
            Self::FaultResetFailed { leg, error } => {
                write!(f, "fault reset failed: {error} (leg {})", leg + 1)
            }
            Self::BusStateChanged { from, to, status } => write!(
                f,
                "CAN {from} -> {to} (tx errors {}, rx errors {})",
                status.tx_error_count, status.rx_error_count
            ),
            Self::RxOverrun { total } => write!(f, "CAN receive overrun ({total} total)"),
            Self::TxFailed { error, frames } => {
                write!(f, "CAN send failed: {error} ({frames} frames)")
            }
            Self::RxFailed { error } => write!(f, "CAN receive failed: {error}"),
            Self::TxRecovered => f.write_str("CAN sending again"),
        }
    }
}

/// Capacity of the event queue: more than one tick's worth of events for six drives.
pub const EVENT_CAPACITY: usize = 64;

/// Fixed-capacity FIFO of events. When full, new events are dropped and counted (the oldest
/// are kept: they explain what started the trouble).
#[derive(Debug)]
pub struct EventQueue {
    buf: [Option<MasterEvent>; EVENT_CAPACITY],
    head: usize,
    len: usize,
    dropped: u64,
}

impl Default for EventQueue {
    fn default() -> Self {
        Self {
            buf: [None; EVENT_CAPACITY],
            head: 0,
            len: 0,
            dropped: 0,
        }
    }
}

impl EventQueue {
    /// Appends an event, or counts it as dropped when full.
    pub fn push(&mut self, e: MasterEvent) {
        if self.len == EVENT_CAPACITY {
            self.dropped += 1;
            return;
        }
        self.buf[(self.head + self.len) % EVENT_CAPACITY] = Some(e);
        self.len += 1;
    }

    /// Removes the oldest event.
    pub fn pop(&mut self) -> Option<MasterEvent> {
        if self.len == 0 {
            return None;
        }
        let e = self.buf[self.head].take();
        self.head = (self.head + 1) % EVENT_CAPACITY;
        self.len -= 1;
        e
    }

    /// Events waiting.
    pub fn len(&self) -> usize {
        self.len
    }

    /// True if no events wait.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Events dropped because the queue was full.
    pub fn dropped(&self) -> u64 {
        self.dropped
    }

    /// Forgets all waiting events.
    pub fn clear(&mut self) {
        while self.pop().is_some() {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn queue_is_fifo_and_counts_overflow() {
        let mut q = EventQueue::default();
        for leg in 0..EVENT_CAPACITY + 3 {
            q.push(MasterEvent::HeartbeatLost { leg });
        }
        assert_eq!(q.len(), EVENT_CAPACITY);
        assert_eq!(q.dropped(), 3);
        assert_eq!(q.pop(), Some(MasterEvent::HeartbeatLost { leg: 0 }));
        q.push(MasterEvent::Enabled);
        let mut last = None;
        while let Some(e) = q.pop() {
            last = Some(e);
        }
        assert_eq!(last, Some(MasterEvent::Enabled));
        assert!(q.is_empty());
    }

    #[test]
    fn faults_are_told_apart_from_information() {
        assert!(MasterEvent::HeartbeatLost { leg: 2 }.is_fault());
        assert!(!MasterEvent::Enabled.is_fault());
        assert!(
            MasterEvent::BusStateChanged {
                from: BusState::ErrorActive,
                to: BusState::BusOff,
                status: BusStatus::default()
            }
            .is_fault()
        );
        assert_eq!(
            MasterEvent::HeartbeatLost { leg: 2 }.to_string(),
            "heartbeat lost (leg 3)"
        );
    }
}
