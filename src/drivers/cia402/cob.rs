//! Node ids and the CiA 301 pre-defined connection set (doc section 1): which COB-ID carries
//! which object for which node, in both directions.

use std::fmt;

/// A CANopen node id, 1..=127.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct NodeId(u8);

impl NodeId {
    /// A node id, if `id` is in 1..=127.
    pub const fn new(id: u8) -> Option<Self> {
        if id >= 1 && id <= 127 {
            Some(Self(id))
        } else {
            None
        }
    }

    /// `id` clamped into 1..=127.
    pub const fn clamped(id: u8) -> Self {
        if id == 0 {
            Self(1)
        } else if id > 127 {
            Self(127)
        } else {
            Self(id)
        }
    }

    /// The raw id, 1..=127.
    pub const fn get(self) -> u8 {
        self.0
    }

    /// `base + id` as an 11-bit COB-ID (`base` is one of the constants in [`cob_id`]).
    pub const fn cob(self, base: u16) -> u16 {
        base + self.0 as u16
    }
}

impl fmt::Display for NodeId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.0)
    }
}

/// Function-code bases of the pre-defined connection set.
pub mod cob_id {
    /// NMT command (master → all).
    pub const NMT: u16 = 0x000;
    /// SYNC; also the EMCY base (EMCY = 0x080 + node).
    pub const SYNC: u16 = 0x080;
    /// EMCY base.
    pub const EMCY: u16 = 0x080;
    /// TIME stamp.
    pub const TIME: u16 = 0x100;
    /// TPDO1 base (drive → master).
    pub const TPDO1: u16 = 0x180;
    /// RPDO1 base (master → drive).
    pub const RPDO1: u16 = 0x200;
    /// TPDO2 base.
    pub const TPDO2: u16 = 0x280;
    /// RPDO2 base.
    pub const RPDO2: u16 = 0x300;
    /// TPDO3 base.
    pub const TPDO3: u16 = 0x380;
    /// RPDO3 base.
    pub const RPDO3: u16 = 0x400;
    /// TPDO4 base.
    pub const TPDO4: u16 = 0x480;
    /// RPDO4 base.
    pub const RPDO4: u16 = 0x500;
    /// SDO response (server → client) base.
    pub const SDO_TX: u16 = 0x580;
    /// SDO request (client → server) base.
    pub const SDO_RX: u16 = 0x600;
    /// Heartbeat / boot-up base.
    pub const HEARTBEAT: u16 = 0x700;
    /// LSS master → slave.
    pub const LSS_MASTER: u16 = 0x7E5;
    /// LSS slave → master.
    pub const LSS_SLAVE: u16 = 0x7E4;
}

/// What a COB-ID carries, by the pre-defined connection set.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CobKind {
    /// NMT command.
    Nmt,
    /// SYNC.
    Sync,
    /// Emergency from a node.
    Emcy(NodeId),
    /// TIME stamp.
    Time,
    /// Transmit PDO `n` (1..=4) of a node.
    Tpdo(u8, NodeId),
    /// Receive PDO `n` (1..=4) of a node.
    Rpdo(u8, NodeId),
    /// SDO response from a node's server.
    SdoResponse(NodeId),
    /// SDO request to a node's server.
    SdoRequest(NodeId),
    /// Heartbeat or boot-up of a node.
    Heartbeat(NodeId),
    /// LSS master → slave.
    LssMaster,
    /// LSS slave → master.
    LssSlave,
    /// Outside the pre-defined connection set.
    Other,
}

impl CobKind {
    /// Classifies an 11-bit identifier.
    pub fn of(id: u16) -> Self {
        match id {
            cob_id::NMT => return Self::Nmt,
            cob_id::SYNC => return Self::Sync,
            cob_id::TIME => return Self::Time,
            cob_id::LSS_MASTER => return Self::LssMaster,
            cob_id::LSS_SLAVE => return Self::LssSlave,
            _ => {}
        }
        let Some(node) = NodeId::new((id & 0x7F) as u8) else {
            return Self::Other;
        };
        match id & 0x780 {
            0x080 => Self::Emcy(node),
            0x180 => Self::Tpdo(1, node),
            0x200 => Self::Rpdo(1, node),
            0x280 => Self::Tpdo(2, node),
            0x300 => Self::Rpdo(2, node),
            0x380 => Self::Tpdo(3, node),
            0x400 => Self::Rpdo(3, node),
            0x480 => Self::Tpdo(4, node),
            0x500 => Self::Rpdo(4, node),
            0x580 => Self::SdoResponse(node),
            0x600 => Self::SdoRequest(node),
            0x700 => Self::Heartbeat(node),
            _ => Self::Other,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn n(id: u8) -> NodeId {
        NodeId::new(id).unwrap()
    }

    #[test]
    fn node_ids_are_1_to_127() {
        assert!(NodeId::new(0).is_none());
        assert!(NodeId::new(128).is_none());
        assert_eq!(NodeId::new(127).unwrap().get(), 127);
        assert_eq!(n(9).cob(cob_id::SDO_RX), 0x609);
    }

    #[test]
    fn the_predefined_connection_set_is_classified() {
        assert_eq!(CobKind::of(0x000), CobKind::Nmt);
        assert_eq!(CobKind::of(0x080), CobKind::Sync);
        assert_eq!(CobKind::of(0x085), CobKind::Emcy(n(5)));
        assert_eq!(CobKind::of(0x100), CobKind::Time);
        assert_eq!(CobKind::of(0x181), CobKind::Tpdo(1, n(1)));
        assert_eq!(CobKind::of(0x206), CobKind::Rpdo(1, n(6)));
        assert_eq!(CobKind::of(0x282), CobKind::Tpdo(2, n(2)));
        assert_eq!(CobKind::of(0x4FF), CobKind::Tpdo(4, n(127)));
        assert_eq!(CobKind::of(0x589), CobKind::SdoResponse(n(9)));
        assert_eq!(CobKind::of(0x609), CobKind::SdoRequest(n(9)));
        assert_eq!(CobKind::of(0x77F), CobKind::Heartbeat(n(127)));
        assert_eq!(CobKind::of(0x7E4), CobKind::LssSlave);
        assert_eq!(CobKind::of(0x7E5), CobKind::LssMaster);
        assert_eq!(CobKind::of(0x180), CobKind::Other);
        assert_eq!(CobKind::of(0x7D0), CobKind::Other);
    }
}
