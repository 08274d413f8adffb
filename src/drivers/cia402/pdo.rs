//! PDO mapping entries and the cyclic payloads of the CSP set (doc sections 4 and 9):
//! RPDO1 = controlword + target position, TPDO1 = statusword + position actual,
//! optional TPDO2 = following error actual + velocity actual.

use crate::hw::CanFrame;

use super::cob::{NodeId, cob_id};
use super::power::{Controlword, Statusword};

/// One mapping entry `index(16) | sub-index(8) | length in bits(8)`, e.g. 0x607A0020.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct MappingEntry {
    /// Mapped object index.
    pub index: u16,
    /// Mapped sub-index.
    pub subindex: u8,
    /// Length in bits.
    pub bits: u8,
}

impl MappingEntry {
    /// An entry.
    pub const fn new(index: u16, subindex: u8, bits: u8) -> Self {
        Self {
            index,
            subindex,
            bits,
        }
    }

    /// The 32-bit value written to 0x16xx/0x1Axx sub 1..8.
    pub const fn raw(self) -> u32 {
        ((self.index as u32) << 16) | ((self.subindex as u32) << 8) | self.bits as u32
    }

    /// The entry for a 32-bit mapping value.
    pub const fn from_raw(raw: u32) -> Self {
        Self {
            index: (raw >> 16) as u16,
            subindex: (raw >> 8) as u8,
            bits: raw as u8,
        }
    }
}

/// Objects mapped by this master.
pub mod mapped {
    use super::MappingEntry;
    /// 0x6040 controlword, 16 bit.
    pub const CONTROLWORD: MappingEntry = MappingEntry::new(0x6040, 0, 16);
    /// 0x607A target position, 32 bit.
    pub const TARGET_POSITION: MappingEntry = MappingEntry::new(0x607A, 0, 32);
    /// 0x6041 statusword, 16 bit.
    pub const STATUSWORD: MappingEntry = MappingEntry::new(0x6041, 0, 16);
    /// 0x6064 position actual value, 32 bit.
    pub const POSITION_ACTUAL: MappingEntry = MappingEntry::new(0x6064, 0, 32);
    /// 0x60F4 following error actual value, 32 bit.
    pub const FOLLOWING_ERROR_ACTUAL: MappingEntry = MappingEntry::new(0x60F4, 0, 32);
    /// 0x606C velocity actual value, 32 bit.
    pub const VELOCITY_ACTUAL: MappingEntry = MappingEntry::new(0x606C, 0, 32);
}

/// The RPDO1 mapping: controlword, target position (6 bytes).
pub const RPDO1_MAPPING: [MappingEntry; 2] = [mapped::CONTROLWORD, mapped::TARGET_POSITION];
/// The TPDO1 mapping: statusword, position actual (6 bytes).
pub const TPDO1_MAPPING: [MappingEntry; 2] = [mapped::STATUSWORD, mapped::POSITION_ACTUAL];
/// The TPDO2 mapping: following error actual, velocity actual (8 bytes).
pub const TPDO2_MAPPING: [MappingEntry; 2] =
    [mapped::FOLLOWING_ERROR_ACTUAL, mapped::VELOCITY_ACTUAL];

/// Bit 31 of a PDO COB-ID entry (sub 1 of 0x14xx/0x18xx): the PDO is not valid.
pub const COB_ID_INVALID: u32 = 0x8000_0000;

/// Data bytes of RPDO1.
pub const RPDO1_LEN: usize = 6;
/// Data bytes of TPDO1.
pub const TPDO1_LEN: usize = 6;
/// Data bytes of TPDO2.
pub const TPDO2_LEN: usize = 8;

/// RPDO1 payload.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rpdo1 {
    /// 0x6040.
    pub controlword: Controlword,
    /// 0x607A, counts.
    pub target_position: i32,
}

impl Rpdo1 {
    /// The frame `200+node [6] cw cw pos pos pos pos`.
    pub fn frame(&self, node: NodeId) -> CanFrame {
        let [c0, c1] = self.controlword.0.to_le_bytes();
        let [p0, p1, p2, p3] = self.target_position.to_le_bytes();
        CanFrame::from_parts(
            node.cob(cob_id::RPDO1),
            [c0, c1, p0, p1, p2, p3, 0, 0],
            RPDO1_LEN as u8,
        )
    }

    /// Decodes an RPDO1 payload; `None` unless exactly 6 bytes.
    pub fn decode(data: &[u8]) -> Option<Self> {
        let d: [u8; RPDO1_LEN] = data.try_into().ok()?;
        Some(Self {
            controlword: Controlword(u16::from_le_bytes([d[0], d[1]])),
            target_position: i32::from_le_bytes([d[2], d[3], d[4], d[5]]),
        })
    }
}

/// TPDO1 payload.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Tpdo1 {
    /// 0x6041.
    pub statusword: Statusword,
    /// 0x6064, counts.
    pub position_actual: i32,
}

impl Tpdo1 {
    /// The frame `180+node [6] sw sw pos pos pos pos`.
    pub fn frame(&self, node: NodeId) -> CanFrame {
        let [s0, s1] = self.statusword.0.to_le_bytes();
        let [p0, p1, p2, p3] = self.position_actual.to_le_bytes();
        CanFrame::from_parts(
            node.cob(cob_id::TPDO1),
            [s0, s1, p0, p1, p2, p3, 0, 0],
            TPDO1_LEN as u8,
        )
    }

    /// Decodes a TPDO1 payload; `None` unless exactly 6 bytes.
    pub fn decode(data: &[u8]) -> Option<Self> {
        let d: [u8; TPDO1_LEN] = data.try_into().ok()?;
        Some(Self {
            statusword: Statusword(u16::from_le_bytes([d[0], d[1]])),
            position_actual: i32::from_le_bytes([d[2], d[3], d[4], d[5]]),
        })
    }
}

/// TPDO2 payload.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Tpdo2 {
    /// 0x60F4, counts.
    pub following_error_actual: i32,
    /// 0x606C, counts per second.
    pub velocity_actual: i32,
}

impl Tpdo2 {
    /// The frame `280+node [8] …`.
    pub fn frame(&self, node: NodeId) -> CanFrame {
        let [f0, f1, f2, f3] = self.following_error_actual.to_le_bytes();
        let [v0, v1, v2, v3] = self.velocity_actual.to_le_bytes();
        CanFrame::from_parts(
            node.cob(cob_id::TPDO2),
            [f0, f1, f2, f3, v0, v1, v2, v3],
            TPDO2_LEN as u8,
        )
    }

    /// Decodes a TPDO2 payload; `None` unless exactly 8 bytes.
    pub fn decode(data: &[u8]) -> Option<Self> {
        let d: [u8; TPDO2_LEN] = data.try_into().ok()?;
        Some(Self {
            following_error_actual: i32::from_le_bytes([d[0], d[1], d[2], d[3]]),
            velocity_actual: i32::from_le_bytes([d[4], d[5], d[6], d[7]]),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mapping_entries_match_the_doc_examples() {
        assert_eq!(mapped::TARGET_POSITION.raw(), 0x607A_0020);
        assert_eq!(mapped::STATUSWORD.raw(), 0x6041_0010);
        assert_eq!(mapped::POSITION_ACTUAL.raw(), 0x6064_0020);
        assert_eq!(mapped::CONTROLWORD.raw(), 0x6040_0010);
        assert_eq!(
            MappingEntry::from_raw(0x60F4_0020),
            mapped::FOLLOWING_ERROR_ACTUAL
        );
        let bytes = |m: &[MappingEntry]| m.iter().map(|e| e.bits as usize / 8).sum::<usize>();
        assert_eq!(bytes(&RPDO1_MAPPING), RPDO1_LEN);
        assert_eq!(bytes(&TPDO1_MAPPING), TPDO1_LEN);
        assert_eq!(bytes(&TPDO2_MAPPING), TPDO2_LEN);
    }

    #[test]
    fn pdo_payloads_are_little_endian_and_round_trip() {
        let n = NodeId::new(3).unwrap();
        let r = Rpdo1 {
            controlword: Controlword(0x000F),
            target_position: -2,
        };
        assert_eq!(r.frame(n).to_string(), "203 [6] 0F 00 FE FF FF FF");
        assert_eq!(Rpdo1::decode(r.frame(n).data()), Some(r));
        let t = Tpdo1 {
            statusword: Statusword(0x1237),
            position_actual: 0x0102_0304,
        };
        assert_eq!(t.frame(n).to_string(), "183 [6] 37 12 04 03 02 01");
        assert_eq!(Tpdo1::decode(t.frame(n).data()), Some(t));
        let t2 = Tpdo2 {
            following_error_actual: -100,
            velocity_actual: 5000,
        };
        assert_eq!(Tpdo2::decode(t2.frame(n).data()), Some(t2));
        assert_eq!(Tpdo1::decode(&[0; 5]), None);
        assert_eq!(Rpdo1::decode(&[0; 8]), None);
    }
}
