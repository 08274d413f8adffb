//! NMT commands, SYNC and heartbeat (doc section 2), encoded and decoded.

use crate::hw::CanFrame;

use super::cob::{NodeId, cob_id};

/// An NMT command byte.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NmtCommand {
    /// 0x01: to Operational (PDOs active).
    StartRemoteNode,
    /// 0x02: to Stopped (only NMT and heartbeat).
    StopRemoteNode,
    /// 0x80: to Pre-operational (SDO yes, PDO no).
    EnterPreOperational,
    /// 0x81: reset application and communication.
    ResetNode,
    /// 0x82: reset communication.
    ResetCommunication,
}

impl NmtCommand {
    /// The command byte.
    pub const fn byte(self) -> u8 {
        match self {
            Self::StartRemoteNode => 0x01,
            Self::StopRemoteNode => 0x02,
            Self::EnterPreOperational => 0x80,
            Self::ResetNode => 0x81,
            Self::ResetCommunication => 0x82,
        }
    }

    /// The command for a byte, if it is one.
    pub const fn from_byte(b: u8) -> Option<Self> {
        Some(match b {
            0x01 => Self::StartRemoteNode,
            0x02 => Self::StopRemoteNode,
            0x80 => Self::EnterPreOperational,
            0x81 => Self::ResetNode,
            0x82 => Self::ResetCommunication,
            _ => return None,
        })
    }

    /// Name as in CiA 301.
    pub const fn name(self) -> &'static str {
        match self {
            Self::StartRemoteNode => "start",
            Self::StopRemoteNode => "stop",
            Self::EnterPreOperational => "enter pre-operational",
            Self::ResetNode => "reset node",
            Self::ResetCommunication => "reset communication",
        }
    }
}

/// Target of an NMT command: one node or all (node id 0 on the wire).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NmtTarget {
    /// Every node.
    All,
    /// One node.
    Node(NodeId),
}

/// The NMT command frame `000 [2] cmd node`.
pub fn nmt_frame(command: NmtCommand, target: NmtTarget) -> CanFrame {
    let node = match target {
        NmtTarget::All => 0,
        NmtTarget::Node(n) => n.get(),
    };
    CanFrame::from_parts(cob_id::NMT, [command.byte(), node, 0, 0, 0, 0, 0, 0], 2)
}

/// Decodes an NMT command frame's payload; `None` if malformed.
pub fn decode_nmt(data: &[u8]) -> Option<(NmtCommand, NmtTarget)> {
    let [cmd, node] = data else { return None };
    let command = NmtCommand::from_byte(*cmd)?;
    let target = match *node {
        0 => NmtTarget::All,
        id => NmtTarget::Node(NodeId::new(id)?),
    };
    Some((command, target))
}

/// The SYNC frame: no data, or a 1-byte counter when 0x1019 > 0.
pub fn sync_frame(counter: Option<u8>) -> CanFrame {
    match counter {
        None => CanFrame::from_parts(cob_id::SYNC, [0; 8], 0),
        Some(c) => CanFrame::from_parts(cob_id::SYNC, [c, 0, 0, 0, 0, 0, 0, 0], 1),
    }
}

/// NMT state as carried in a heartbeat.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum NmtState {
    /// 0x00: boot-up message (the node has just entered Pre-operational).
    BootUp,
    /// 0x04.
    Stopped,
    /// 0x05.
    Operational,
    /// 0x7F.
    PreOperational,
}

impl NmtState {
    /// The heartbeat byte.
    pub const fn byte(self) -> u8 {
        match self {
            Self::BootUp => 0x00,
            Self::Stopped => 0x04,
            Self::Operational => 0x05,
            Self::PreOperational => 0x7F,
        }
    }

    /// The state for a heartbeat byte. Bit 7 is the node-guarding toggle bit and is ignored.
    pub const fn from_byte(b: u8) -> Option<Self> {
        Some(match b & 0x7F {
            0x00 => Self::BootUp,
            0x04 => Self::Stopped,
            0x05 => Self::Operational,
            0x7F => Self::PreOperational,
            _ => return None,
        })
    }

    /// Lowercase name.
    pub const fn name(self) -> &'static str {
        match self {
            Self::BootUp => "boot-up",
            Self::Stopped => "stopped",
            Self::Operational => "operational",
            Self::PreOperational => "pre-operational",
        }
    }
}

/// A heartbeat (or boot-up) frame `700+id [1] state`.
pub fn heartbeat_frame(node: NodeId, state: NmtState) -> CanFrame {
    CanFrame::from_parts(
        node.cob(cob_id::HEARTBEAT),
        [state.byte(), 0, 0, 0, 0, 0, 0, 0],
        1,
    )
}

/// Decodes a heartbeat payload; `None` unless it is one known state byte.
pub fn decode_heartbeat(data: &[u8]) -> Option<NmtState> {
    let [b] = data else { return None };
    NmtState::from_byte(*b)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nmt_frames_match_the_command_table() {
        let n5 = NodeId::new(5).unwrap();
        let f = nmt_frame(NmtCommand::StartRemoteNode, NmtTarget::Node(n5));
        assert_eq!((f.id(), f.data()), (0x000, &[0x01, 0x05][..]));
        let f = nmt_frame(NmtCommand::ResetCommunication, NmtTarget::All);
        assert_eq!(f.data(), &[0x82, 0x00]);
        for c in [
            NmtCommand::StartRemoteNode,
            NmtCommand::StopRemoteNode,
            NmtCommand::EnterPreOperational,
            NmtCommand::ResetNode,
            NmtCommand::ResetCommunication,
        ] {
            assert_eq!(
                decode_nmt(nmt_frame(c, NmtTarget::Node(n5)).data()),
                Some((c, NmtTarget::Node(n5)))
            );
        }
        assert_eq!(
            [0x01, 0x02, 0x80, 0x81, 0x82].map(|b| NmtCommand::from_byte(b).unwrap().byte()),
            [0x01, 0x02, 0x80, 0x81, 0x82]
        );
        assert_eq!(decode_nmt(&[0x03, 1]), None);
        assert_eq!(decode_nmt(&[0x01, 200]), None);
        assert_eq!(decode_nmt(&[0x01]), None);
    }

    #[test]
    fn heartbeat_states_match_the_doc() {
        let n = NodeId::new(3).unwrap();
        assert_eq!(
            heartbeat_frame(n, NmtState::BootUp).to_string(),
            "703 [1] 00"
        );
        assert_eq!(heartbeat_frame(n, NmtState::Operational).data(), &[0x05]);
        assert_eq!(decode_heartbeat(&[0x7F]), Some(NmtState::PreOperational));
        assert_eq!(decode_heartbeat(&[0x04]), Some(NmtState::Stopped));
        assert_eq!(decode_heartbeat(&[0x85]), Some(NmtState::Operational));
        assert_eq!(decode_heartbeat(&[0x06]), None);
        assert_eq!(decode_heartbeat(&[0x05, 0]), None);
    }

    #[test]
    fn sync_with_and_without_counter() {
        assert_eq!(sync_frame(None).to_string(), "080 [0]");
        assert_eq!(sync_frame(Some(7)).to_string(), "080 [1] 07");
    }
}
