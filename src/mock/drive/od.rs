//! The mock drive's object dictionary and SDO server: the objects the master writes and reads,
//! with sizes, access rights, value ranges and the PDO remapping rules of CiA 301.

use crate::drivers::cia402::cob::{NodeId, cob_id};
use crate::drivers::cia402::pdo::{COB_ID_INVALID, MappingEntry, mapped};
use crate::drivers::cia402::sdo::{ObjectAddr, SdoAbortCode, SdoSize};

/// Values the drive computes (statusword, position …), read through the dictionary.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Live {
    pub statusword: u16,
    pub controlword: u16,
    pub position: i32,
    pub velocity: i32,
    pub following_error: i32,
    pub target: i32,
    pub error_code: u16,
    pub error_register: u8,
    pub mode_display: i8,
}

/// Communication and mapping of one PDO.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct Pdo {
    pub cob_id: u32,
    pub transmission_type: u8,
    pub event_timer_ms: u16,
    pub inhibit_100us: u16,
    pub count: u8,
    pub map: [u32; 8],
}

impl Pdo {
    fn new(cob_id: u32, transmission_type: u8, entries: &[MappingEntry]) -> Self {
        let mut map = [0u32; 8];
        for (m, e) in map.iter_mut().zip(entries) {
            *m = e.raw();
        }
        Self {
            cob_id,
            transmission_type,
            event_timer_ms: 0,
            inhibit_100us: 0,
            count: entries.len() as u8,
            map,
        }
    }

    /// True if bit 31 of the COB-ID is clear.
    pub fn valid(&self) -> bool {
        self.cob_id & COB_ID_INVALID == 0
    }

    /// The 11-bit identifier.
    pub fn id(&self) -> u16 {
        (self.cob_id & 0x7FF) as u16
    }

    /// Mapped entries.
    pub fn entries(&self) -> impl Iterator<Item = MappingEntry> + '_ {
        self.map[..usize::from(self.count.min(8))]
            .iter()
            .map(|r| MappingEntry::from_raw(*r))
    }

    /// Mapped data bytes.
    pub fn len_bytes(&self) -> usize {
        self.entries().map(|e| usize::from(e.bits) / 8).sum()
    }
}

/// Objects that may be mapped into the RPDO.
const RPDO_MAPPABLE: [MappingEntry; 3] = [
    mapped::CONTROLWORD,
    mapped::TARGET_POSITION,
    MappingEntry::new(0x60B1, 0, 32),
];
/// Objects that may be mapped into TPDOs.
const TPDO_MAPPABLE: [MappingEntry; 6] = [
    mapped::STATUSWORD,
    mapped::POSITION_ACTUAL,
    mapped::VELOCITY_ACTUAL,
    mapped::FOLLOWING_ERROR_ACTUAL,
    MappingEntry::new(0x6061, 0, 8),
    MappingEntry::new(0x603F, 0, 16),
];

/// The dictionary's stored values.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Od {
    pub device_type: u32,
    pub identity: [u32; 4],
    pub cycle_period_us: u32,
    pub producer_heartbeat_ms: u16,
    pub consumer_heartbeat: u32,
    pub rpdo1: Pdo,
    pub tpdo: [Pdo; 2],
    pub abort_connection_option: i16,
    pub quick_stop_option: i16,
    pub shutdown_option: i16,
    pub fault_reaction_option: i16,
    pub mode: i8,
    pub following_error_window: u32,
    pub following_error_timeout_ms: u16,
    pub software_limits: [i32; 2],
    pub interpolation: (u8, i8),
    pub quick_stop_deceleration: u32,
    pub velocity_offset: i32,
}

impl Od {
    /// Power-on values: vendor default PDOs (RPDO1 = controlword, event-driven; TPDO1 =
    /// statusword, event-driven; TPDO2 = velocity actual every SYNC), no heartbeat.
    pub fn power_on(
        node: NodeId,
        device_type: u32,
        identity: [u32; 4],
        defaults: &Defaults,
    ) -> Self {
        let mut od = Self {
            device_type,
            identity,
            cycle_period_us: 0,
            producer_heartbeat_ms: 0,
            consumer_heartbeat: 0,
            rpdo1: Pdo::new(0, 0, &[]),
            tpdo: [Pdo::new(0, 0, &[]), Pdo::new(0, 0, &[])],
            abort_connection_option: 1,
            quick_stop_option: 2,
            shutdown_option: 0,
            fault_reaction_option: 2,
            mode: 0,
            following_error_window: defaults.following_error_window,
            following_error_timeout_ms: defaults.following_error_timeout_ms,
            software_limits: [i32::MIN, i32::MAX],
            interpolation: (1, -3),
            quick_stop_deceleration: defaults.quick_stop_deceleration,
            velocity_offset: 0,
        };
        od.reset_communication(node);
        od
    }

    /// Back to the communication-area (0x1000–0x1FFF) defaults (NMT reset communication).
    pub fn reset_communication(&mut self, node: NodeId) {
        let id = |base| u32::from(node.cob(base));
        self.cycle_period_us = 0;
        self.producer_heartbeat_ms = 0;
        self.consumer_heartbeat = 0;
        self.rpdo1 = Pdo::new(id(cob_id::RPDO1), 255, &[mapped::CONTROLWORD]);
        self.tpdo = [
            Pdo::new(id(cob_id::TPDO1), 255, &[mapped::STATUSWORD]),
            Pdo::new(id(cob_id::TPDO2), 1, &[mapped::VELOCITY_ACTUAL]),
        ];
    }

    /// Master heartbeat consumer: `(node, timeout_ms)`, if configured.
    pub fn consumer(&self) -> Option<(u8, u16)> {
        let node = ((self.consumer_heartbeat >> 16) & 0xFF) as u8;
        let ms = (self.consumer_heartbeat & 0xFFFF) as u16;
        (node != 0 && ms != 0).then_some((node, ms))
    }

    /// Interpolation period 0x60C2 in ns (1 ms if not representable).
    pub fn interpolation_period_ns(&self) -> u64 {
        let (v, e) = self.interpolation;
        let ns = f64::from(v) * 10f64.powi(i32::from(e) + 9);
        if ns.is_finite() && ns >= 1.0 {
            ns as u64
        } else {
            1_000_000
        }
    }

    /// SDO upload.
    pub fn read(&self, a: ObjectAddr, live: &Live) -> Result<(u32, SdoSize), SdoAbortCode> {
        use SdoSize::{Four, One, Two};
        let v = match (a.index, a.subindex) {
            (0x1000, 0) => (self.device_type, Four),
            (0x1001, 0) => (u32::from(live.error_register), One),
            (0x1005, 0) => (u32::from(cob_id::SYNC), Four),
            (0x1006, 0) => (self.cycle_period_us, Four),
            (0x1016, 0) => (1, One),
            (0x1016, 1) => (self.consumer_heartbeat, Four),
            (0x1017, 0) => (u32::from(self.producer_heartbeat_ms), Two),
            (0x1018, 0) => (4, One),
            (0x1018, s @ 1..=4) => (self.identity[usize::from(s) - 1], Four),
            (0x1400, s) => pdo_comm_read(&self.rpdo1, s)?,
            (0x1600, s) => pdo_map_read(&self.rpdo1, s)?,
            (0x1800 | 0x1801, s) => pdo_comm_read(&self.tpdo[usize::from(a.index - 0x1800)], s)?,
            (0x1A00 | 0x1A01, s) => pdo_map_read(&self.tpdo[usize::from(a.index - 0x1A00)], s)?,
            (0x603F, 0) => (u32::from(live.error_code), Two),
            (0x6040, 0) => (u32::from(live.controlword), Two),
            (0x6041, 0) => (u32::from(live.statusword), Two),
            (0x6007, 0) => (u32::from(self.abort_connection_option as u16), Two),
            (0x605A, 0) => (u32::from(self.quick_stop_option as u16), Two),
            (0x605B, 0) => (u32::from(self.shutdown_option as u16), Two),
            (0x605E, 0) => (u32::from(self.fault_reaction_option as u16), Two),
            (0x6060, 0) => (u32::from(self.mode as u8), One),
            (0x6061, 0) => (u32::from(live.mode_display as u8), One),
            (0x6064, 0) => (live.position as u32, Four),
            (0x6065, 0) => (self.following_error_window, Four),
            (0x6066, 0) => (u32::from(self.following_error_timeout_ms), Two),
            (0x606C, 0) => (live.velocity as u32, Four),
            (0x607A, 0) => (live.target as u32, Four),
            (0x607D, 0) => (2, One),
            (0x607D, s @ 1..=2) => (self.software_limits[usize::from(s) - 1] as u32, Four),
            (0x6085, 0) => (self.quick_stop_deceleration, Four),
            (0x60B1, 0) => (self.velocity_offset as u32, Four),
            (0x60C2, 0) => (2, One),
            (0x60C2, 1) => (u32::from(self.interpolation.0), One),
            (0x60C2, 2) => (u32::from(self.interpolation.1 as u8), One),
            (0x60F4, 0) => (live.following_error as u32, Four),
            (0x6502, 0) => (1 << 7, Four),
            (i, _) if exists(i) => return Err(SdoAbortCode::SubindexDoesNotExist),
            _ => return Err(SdoAbortCode::ObjectDoesNotExist),
        };
        Ok(v)
    }

    /// SDO download. `operational` is true in NMT Operational, where PDO configuration is
    /// refused. Returns what the drive must act on.
    pub fn write(
        &mut self,
        a: ObjectAddr,
        value: u32,
        size: SdoSize,
        operational: bool,
    ) -> Result<Written, SdoAbortCode> {
        use SdoSize::{Four, One, Two};
        // Size check first: CiA 301 answers a length mismatch before looking at the value.
        let expected = match (a.index, a.subindex) {
            (0x1006 | 0x6065 | 0x6085 | 0x60B1 | 0x607A, 0) | (0x1016, 1) => Four,
            (0x1017 | 0x6007 | 0x605A | 0x605B | 0x605E | 0x6066 | 0x6040, 0) => Two,
            (0x6060, 0) => One,
            (0x1400 | 0x1800 | 0x1801, 1) => Four,
            (0x1400 | 0x1800 | 0x1801, 2) => One,
            (0x1400 | 0x1800 | 0x1801, 3 | 5) => Two,
            (0x1600 | 0x1A00 | 0x1A01, 0) => One,
            (0x1600 | 0x1A00 | 0x1A01, 1..=8) => Four,
            (0x607D, 1..=2) => Four,
            (0x60C2, 1..=2) => One,
            _ => {
                return match self.read(a, &Live::default()) {
                    Ok(_) => Err(SdoAbortCode::ReadOnly),
                    Err(e) => Err(e),
                };
            }
        };
        if size != expected {
            return Err(SdoAbortCode::LengthMismatch);
        }
        let signed16 = value as u16 as i16;
        match (a.index, a.subindex) {
            (0x1006, 0) => self.cycle_period_us = value,
            (0x1016, 1) => self.consumer_heartbeat = value,
            (0x1017, 0) => self.producer_heartbeat_ms = value as u16,
            (0x6007, 0) if (0..=3).contains(&signed16) => self.abort_connection_option = signed16,
            (0x605A, 0) if (0..=8).contains(&signed16) => self.quick_stop_option = signed16,
            (0x605B, 0) => self.shutdown_option = signed16,
            (0x605E, 0) => self.fault_reaction_option = signed16,
            (0x6007 | 0x605A, 0) => return Err(SdoAbortCode::ValueRangeExceeded),
            // This drive only does cyclic synchronous position.
            (0x6060, 0) if value as u8 as i8 == 8 => self.mode = 8,
            (0x6060, 0) => return Err(SdoAbortCode::ValueRangeExceeded),
            (0x6065, 0) => self.following_error_window = value,
            (0x6066, 0) => self.following_error_timeout_ms = value as u16,
            (0x607D, s) => self.software_limits[usize::from(s) - 1] = value as i32,
            (0x6085, 0) => self.quick_stop_deceleration = value,
            (0x60B1, 0) => self.velocity_offset = value as i32,
            (0x60C2, 1) => self.interpolation.0 = value as u8,
            (0x60C2, 2) => self.interpolation.1 = value as u8 as i8,
            (0x6040, 0) => return Ok(Written::Controlword(value as u16)),
            (0x607A, 0) => return Ok(Written::Target(value as i32)),
            (0x1400, s) => pdo_comm_write(&mut self.rpdo1, s, value, operational)?,
            (0x1600, s) => pdo_map_write(&mut self.rpdo1, s, value, operational, &RPDO_MAPPABLE)?,
            (0x1800 | 0x1801, s) => {
                let pdo = &mut self.tpdo[usize::from(a.index - 0x1800)];
                pdo_comm_write(pdo, s, value, operational)?;
            }
            (0x1A00 | 0x1A01, s) => {
                let pdo = &mut self.tpdo[usize::from(a.index - 0x1A00)];
                pdo_map_write(pdo, s, value, operational, &TPDO_MAPPABLE)?;
            }
            _ => return Err(SdoAbortCode::SubindexDoesNotExist),
        }
        Ok(Written::Stored)
    }
}

/// What a download asks the drive to do besides storing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Written {
    Stored,
    Controlword(u16),
    Target(i32),
}

/// Drive defaults for application objects.
#[derive(Debug, Clone, Copy)]
pub(super) struct Defaults {
    pub following_error_window: u32,
    pub following_error_timeout_ms: u16,
    pub quick_stop_deceleration: u32,
}

fn exists(index: u16) -> bool {
    matches!(
        index,
        0x1000
            | 0x1001
            | 0x1005
            | 0x1006
            | 0x1016
            | 0x1017
            | 0x1018
            | 0x1400
            | 0x1600
            | 0x1800
            | 0x1801
            | 0x1A00
            | 0x1A01
            | 0x603F
            | 0x6040
            | 0x6041
            | 0x6007
            | 0x605A
            | 0x605B
            | 0x605E
            | 0x6060
            | 0x6061
            | 0x6064
            | 0x6065
            | 0x6066
            | 0x606C
            | 0x607A
            | 0x607D
            | 0x6085
            | 0x60B1
            | 0x60C2
            | 0x60F4
            | 0x6502
    )
}

fn pdo_comm_read(p: &Pdo, sub: u8) -> Result<(u32, SdoSize), SdoAbortCode> {
    use SdoSize::{Four, One, Two};
    Ok(match sub {
        0 => (5, One),
        1 => (p.cob_id, Four),
        2 => (u32::from(p.transmission_type), One),
        3 => (u32::from(p.inhibit_100us), Two),
        5 => (u32::from(p.event_timer_ms), Two),
        _ => return Err(SdoAbortCode::SubindexDoesNotExist),
    })
}

fn pdo_map_read(p: &Pdo, sub: u8) -> Result<(u32, SdoSize), SdoAbortCode> {
    match sub {
        0 => Ok((u32::from(p.count), SdoSize::One)),
        1..=8 => Ok((p.map[usize::from(sub) - 1], SdoSize::Four)),
        _ => Err(SdoAbortCode::SubindexDoesNotExist),
    }
}

fn pdo_comm_write(p: &mut Pdo, sub: u8, value: u32, operational: bool) -> Result<(), SdoAbortCode> {
    match sub {
        1 => {
            let new_valid = value & COB_ID_INVALID == 0;
            // The identifier of a valid PDO cannot change; disable it first (CiA 301).
            if p.valid() && new_valid && (value & 0x7FF) != u32::from(p.id()) {
                return Err(SdoAbortCode::ParameterIncompatible);
            }
            if operational && new_valid != p.valid() {
                return Err(SdoAbortCode::DeviceState);
            }
            p.cob_id = value;
        }
        2 => p.transmission_type = value as u8,
        3 => p.inhibit_100us = value as u16,
        5 => p.event_timer_ms = value as u16,
        _ => return Err(SdoAbortCode::SubindexDoesNotExist),
    }
    Ok(())
}

fn pdo_map_write(
    p: &mut Pdo,
    sub: u8,
    value: u32,
    operational: bool,
    mappable: &[MappingEntry],
) -> Result<(), SdoAbortCode> {
    // Mapping changes only while the PDO is disabled (bit 31 set), never in Operational.
    if p.valid() || operational {
        return Err(SdoAbortCode::DeviceState);
    }
    match sub {
        0 => {
            let n = value as u8;
            if n > 8 {
                return Err(SdoAbortCode::ValueRangeExceeded);
            }
            let bits: u32 = p.map[..usize::from(n)]
                .iter()
                .map(|r| u32::from(MappingEntry::from_raw(*r).bits))
                .sum();
            if bits > 64 {
                return Err(SdoAbortCode::PdoLengthExceeded);
            }
            p.count = n;
        }
        1..=8 => {
            // Entries may only be written while sub 0 is 0.
            if p.count != 0 {
                return Err(SdoAbortCode::DeviceState);
            }
            if !mappable.contains(&MappingEntry::from_raw(value)) {
                return Err(SdoAbortCode::CannotMap);
            }
            p.map[usize::from(sub) - 1] = value;
        }
        _ => return Err(SdoAbortCode::SubindexDoesNotExist),
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn od() -> Od {
        Od::power_on(
            NodeId::new(1).unwrap(),
            0x0002_0192,
            [1, 2, 3, 4],
            &Defaults {
                following_error_window: 1000,
                following_error_timeout_ms: 10,
                quick_stop_deceleration: 1_000_000,
            },
        )
    }

    const fn a(index: u16, sub: u8) -> ObjectAddr {
        ObjectAddr::new(index, sub)
    }

    #[test]
    fn unknown_objects_sizes_and_read_only_are_refused() {
        let mut od = od();
        let live = Live::default();
        assert_eq!(
            od.read(a(0x2000, 0), &live),
            Err(SdoAbortCode::ObjectDoesNotExist)
        );
        assert_eq!(
            od.read(a(0x1017, 3), &live),
            Err(SdoAbortCode::SubindexDoesNotExist)
        );
        assert_eq!(
            od.write(a(0x1017, 0), 20, SdoSize::Four, false),
            Err(SdoAbortCode::LengthMismatch)
        );
        assert_eq!(
            od.write(a(0x6041, 0), 0, SdoSize::Two, false),
            Err(SdoAbortCode::ReadOnly)
        );
        assert_eq!(
            od.write(a(0x6060, 0), 1, SdoSize::One, false),
            Err(SdoAbortCode::ValueRangeExceeded)
        );
        assert_eq!(
            od.write(a(0x6060, 0), 8, SdoSize::One, false),
            Ok(Written::Stored)
        );
        assert_eq!(od.read(a(0x6060, 0), &live), Ok((8, SdoSize::One)));
    }

    #[test]
    fn remapping_follows_the_cia_301_procedure() {
        let mut od = od();
        let entry = mapped::TARGET_POSITION.raw();
        // Valid PDO: mapping locked.
        assert_eq!(
            od.write(a(0x1600, 0), 0, SdoSize::One, false),
            Err(SdoAbortCode::DeviceState)
        );
        od.write(a(0x1400, 1), COB_ID_INVALID | 0x201, SdoSize::Four, false)
            .unwrap();
        // Entries only with sub 0 = 0.
        assert_eq!(
            od.write(a(0x1600, 2), entry, SdoSize::Four, false),
            Err(SdoAbortCode::DeviceState)
        );
        od.write(a(0x1600, 0), 0, SdoSize::One, false).unwrap();
        assert_eq!(
            od.write(a(0x1600, 1), mapped::STATUSWORD.raw(), SdoSize::Four, false),
            Err(SdoAbortCode::CannotMap)
        );
        od.write(
            a(0x1600, 1),
            mapped::CONTROLWORD.raw(),
            SdoSize::Four,
            false,
        )
        .unwrap();
        od.write(a(0x1600, 2), entry, SdoSize::Four, false).unwrap();
        od.write(a(0x1600, 0), 2, SdoSize::One, false).unwrap();
        assert_eq!(od.rpdo1.len_bytes(), 6);
        // A valid PDO's identifier cannot change.
        od.write(a(0x1400, 1), 0x201, SdoSize::Four, false).unwrap();
        assert_eq!(
            od.write(a(0x1400, 1), 0x202, SdoSize::Four, false),
            Err(SdoAbortCode::ParameterIncompatible)
        );
        assert!(od.rpdo1.valid());
    }

    #[test]
    fn interpolation_period_and_consumer() {
        let mut od = od();
        od.write(a(0x60C2, 1), 2, SdoSize::One, false).unwrap();
        od.write(a(0x60C2, 2), (-3i8) as u8 as u32, SdoSize::One, false)
            .unwrap();
        assert_eq!(od.interpolation_period_ns(), 2_000_000);
        assert_eq!(od.consumer(), None);
        od.write(a(0x1016, 1), (127 << 16) | 30, SdoSize::Four, false)
            .unwrap();
        assert_eq!(od.consumer(), Some((127, 30)));
    }
}
