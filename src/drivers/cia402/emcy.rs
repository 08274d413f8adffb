//! Emergency objects (doc section 6): error code, error register 0x1001, vendor bytes.

use std::fmt;

use crate::hw::CanFrame;

use super::cob::{NodeId, cob_id};

/// Error register 0x1001 (EMCY byte 2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct ErrorRegister(pub u8);

impl ErrorRegister {
    /// Bit 0 generic error.
    pub const GENERIC: u8 = 1 << 0;
    /// Bit 1 current.
    pub const CURRENT: u8 = 1 << 1;
    /// Bit 2 voltage.
    pub const VOLTAGE: u8 = 1 << 2;
    /// Bit 3 temperature.
    pub const TEMPERATURE: u8 = 1 << 3;
    /// Bit 4 communication error (overrun, error state).
    pub const COMMUNICATION: u8 = 1 << 4;
    /// Bit 5 device-profile specific.
    pub const DEVICE_PROFILE: u8 = 1 << 5;
    /// Bit 7 manufacturer specific.
    pub const MANUFACTURER: u8 = 1 << 7;

    /// Names of the set bits, in bit order (bit 6 is reserved and named as such).
    pub fn names(self) -> impl Iterator<Item = &'static str> {
        const NAMES: [&str; 8] = [
            "generic",
            "current",
            "voltage",
            "temperature",
            "communication",
            "device profile",
            "reserved",
            "manufacturer",
        ];
        (0..8)
            .filter(move |b| self.0 & (1 << b) != 0)
            .map(|b| NAMES[b])
    }

    /// True if every bit of `bits` is set.
    pub const fn contains(self, bits: u8) -> bool {
        self.0 & bits == bits
    }
}

/// The family of an emergency error code (the high nibble, and 0x81xx/0x82xx/0x86xx/0xFFxx).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ErrorFamily {
    /// 0x0000: error reset / no error.
    NoError,
    /// 0x1xxx generic.
    Generic,
    /// 0x2xxx current.
    Current,
    /// 0x3xxx voltage.
    Voltage,
    /// 0x4xxx temperature.
    Temperature,
    /// 0x5xxx device hardware.
    DeviceHardware,
    /// 0x6xxx device software.
    DeviceSoftware,
    /// 0x7xxx additional modules (e.g. 0x7300 sensor/encoder).
    AdditionalModules,
    /// 0x81xx communication (overrun, error passive, heartbeat, bus-off recovery).
    Communication,
    /// 0x82xx protocol error (PDO length, SYNC length, RPDO timeout).
    ProtocolError,
    /// 0x86xx CiA 402 position control (0x8611 following error).
    PositionControl,
    /// Other 0x8xxx monitoring codes.
    Monitoring,
    /// 0x9xxx external error.
    External,
    /// 0xFFxx device specific.
    DeviceSpecific,
    /// Anything else (0xFxxx additional functions, reserved ranges).
    Other,
}

impl ErrorFamily {
    /// The family of `code`.
    pub const fn of(code: u16) -> Self {
        match code {
            0x0000 => Self::NoError,
            0xFF00..=0xFFFF => Self::DeviceSpecific,
            0x8100..=0x81FF => Self::Communication,
            0x8200..=0x82FF => Self::ProtocolError,
            0x8600..=0x86FF => Self::PositionControl,
            _ => match code >> 12 {
                0x1 => Self::Generic,
                0x2 => Self::Current,
                0x3 => Self::Voltage,
                0x4 => Self::Temperature,
                0x5 => Self::DeviceHardware,
                0x6 => Self::DeviceSoftware,
                0x7 => Self::AdditionalModules,
                0x8 => Self::Monitoring,
                0x9 => Self::External,
                _ => Self::Other,
            },
        }
    }

    /// Lowercase name.
    pub const fn name(self) -> &'static str {
        match self {
            Self::NoError => "no error",
            Self::Generic => "generic",
            Self::Current => "current",
            Self::Voltage => "voltage",
            Self::Temperature => "temperature",
            Self::DeviceHardware => "device hardware",
            Self::DeviceSoftware => "device software",
            Self::AdditionalModules => "additional modules",
            Self::Communication => "communication",
            Self::ProtocolError => "protocol error",
            Self::PositionControl => "position control",
            Self::Monitoring => "monitoring",
            Self::External => "external",
            Self::DeviceSpecific => "device specific",
            Self::Other => "other",
        }
    }
}

/// Well-known emergency codes used by the master and the mock drives.
pub mod code {
    /// Error reset / no error.
    pub const NO_ERROR: u16 = 0x0000;
    /// CAN overrun (object lost).
    pub const CAN_OVERRUN: u16 = 0x8110;
    /// CAN in error-passive mode.
    pub const CAN_ERROR_PASSIVE: u16 = 0x8120;
    /// Life-guard or heartbeat error.
    pub const HEARTBEAT: u16 = 0x8130;
    /// Recovered from bus-off.
    pub const BUS_OFF_RECOVERED: u16 = 0x8140;
    /// RPDO timeout (0x8251..0x8254 name the PDO).
    pub const RPDO_TIMEOUT: u16 = 0x8250;
    /// Following error (CiA 402).
    pub const FOLLOWING_ERROR: u16 = 0x8611;
    /// DC-link over-voltage.
    pub const DC_LINK_OVER_VOLTAGE: u16 = 0x3210;
    /// DC-link under-voltage.
    pub const DC_LINK_UNDER_VOLTAGE: u16 = 0x3220;
    /// Sensor / encoder.
    pub const ENCODER: u16 = 0x7300;
}

/// A decoded emergency message.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Emergency {
    /// Emergency error code.
    pub code: u16,
    /// Error register 0x1001.
    pub register: ErrorRegister,
    /// Manufacturer-specific bytes 3–7.
    pub vendor: [u8; 5],
}

/// An EMCY frame too short to carry a code and register.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("EMCY frame of {len} bytes (needs at least 3: code, register)")]
pub struct EmcyTooShort {
    /// Bytes received.
    pub len: usize,
}

impl Emergency {
    /// Decodes an EMCY payload. CiA 301 sends 8 bytes; shorter frames with at least code and
    /// register are accepted with the missing vendor bytes as zero.
    pub fn decode(data: &[u8]) -> Result<Self, EmcyTooShort> {
        if data.len() < 3 {
            return Err(EmcyTooShort { len: data.len() });
        }
        let mut vendor = [0u8; 5];
        let n = data.len().min(8) - 3;
        vendor[..n].copy_from_slice(&data[3..3 + n]);
        Ok(Self {
            code: u16::from_le_bytes([data[0], data[1]]),
            register: ErrorRegister(data[2]),
            vendor,
        })
    }

    /// The frame `080+node [8] …`.
    pub fn frame(&self, node: NodeId) -> CanFrame {
        let [c0, c1] = self.code.to_le_bytes();
        let v = self.vendor;
        CanFrame::from_parts(
            node.cob(cob_id::EMCY),
            [c0, c1, self.register.0, v[0], v[1], v[2], v[3], v[4]],
            8,
        )
    }

    /// The code's family.
    pub const fn family(&self) -> ErrorFamily {
        ErrorFamily::of(self.code)
    }

    /// True for code 0x0000 (the node's errors were reset).
    pub const fn is_reset(&self) -> bool {
        self.code == code::NO_ERROR
    }

    /// The RPDO number (1..=4) for an RPDO-timeout code 0x8251..0x8254, `Some(0)` for the
    /// generic 0x8250.
    pub const fn rpdo_timeout(&self) -> Option<u8> {
        match self.code {
            0x8250..=0x8254 => Some((self.code - 0x8250) as u8),
            _ => None,
        }
    }

    /// A short meaning for codes the doc names, else the family name.
    pub const fn meaning(&self) -> &'static str {
        match self.code {
            code::NO_ERROR => "error reset / no error",
            code::CAN_OVERRUN => "CAN overrun (object lost)",
            code::CAN_ERROR_PASSIVE => "CAN in error-passive mode",
            code::HEARTBEAT => "life-guard or heartbeat error",
            code::BUS_OFF_RECOVERED => "recovered from bus-off",
            0x8150 => "CAN-ID collision",
            0x8210..=0x8214 => "PDO not processed due to length error",
            0x8220..=0x8224 => "PDO length exceeded",
            0x8240 => "unexpected SYNC data length",
            0x8250..=0x8254 => "RPDO timeout",
            code::FOLLOWING_ERROR => "following error",
            code::DC_LINK_OVER_VOLTAGE => "DC-link over-voltage",
            code::DC_LINK_UNDER_VOLTAGE => "DC-link under-voltage",
            code::ENCODER => "sensor / encoder",
            0x9000 => "external error",
            _ => self.family().name(),
        }
    }

    /// The error-register bits a drive sets for `code`: generic plus the family's bit.
    pub const fn register_for(code: u16) -> ErrorRegister {
        if code == code::NO_ERROR {
            return ErrorRegister(0);
        }
        let family = match ErrorFamily::of(code) {
            ErrorFamily::Current => ErrorRegister::CURRENT,
            ErrorFamily::Voltage => ErrorRegister::VOLTAGE,
            ErrorFamily::Temperature => ErrorRegister::TEMPERATURE,
            ErrorFamily::Communication | ErrorFamily::ProtocolError => ErrorRegister::COMMUNICATION,
            ErrorFamily::PositionControl => ErrorRegister::DEVICE_PROFILE,
            ErrorFamily::DeviceSpecific => ErrorRegister::MANUFACTURER,
            _ => 0,
        };
        ErrorRegister(ErrorRegister::GENERIC | family)
    }
}

impl fmt::Display for Emergency {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "EMCY 0x{:04X} {} (register 0x{:02X})",
            self.code,
            self.meaning(),
            self.register.0
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn emcy_bytes_decode_into_code_register_and_vendor() {
        let e = Emergency::decode(&[0x11, 0x86, 0x21, 1, 2, 3, 4, 5]).unwrap();
        assert_eq!(e.code, 0x8611);
        assert_eq!(e.family(), ErrorFamily::PositionControl);
        assert!(
            e.register
                .contains(ErrorRegister::GENERIC | ErrorRegister::DEVICE_PROFILE)
        );
        assert_eq!(
            e.register.names().collect::<Vec<_>>(),
            ["generic", "device profile"]
        );
        assert_eq!(e.vendor, [1, 2, 3, 4, 5]);
        assert_eq!(e.meaning(), "following error");
        let n = NodeId::new(4).unwrap();
        assert_eq!(e.frame(n).to_string(), "084 [8] 11 86 21 01 02 03 04 05");
        assert_eq!(Emergency::decode(e.frame(n).data()), Ok(e));
        assert_eq!(
            Emergency::decode(&[0x00, 0x00]),
            Err(EmcyTooShort { len: 2 })
        );
        let short = Emergency::decode(&[0x20, 0x32, 0x05]).unwrap();
        assert_eq!(short.code, 0x3220);
        assert_eq!(short.vendor, [0; 5]);
    }

    #[test]
    fn families_of_the_doc_codes() {
        for (c, fam) in [
            (0x0000, ErrorFamily::NoError),
            (0x2310, ErrorFamily::Current),
            (0x3210, ErrorFamily::Voltage),
            (0x3220, ErrorFamily::Voltage),
            (0x4310, ErrorFamily::Temperature),
            (0x5530, ErrorFamily::DeviceHardware),
            (0x6100, ErrorFamily::DeviceSoftware),
            (0x7300, ErrorFamily::AdditionalModules),
            (0x8110, ErrorFamily::Communication),
            (0x8130, ErrorFamily::Communication),
            (0x8140, ErrorFamily::Communication),
            (0x8250, ErrorFamily::ProtocolError),
            (0x8611, ErrorFamily::PositionControl),
            (0x8400, ErrorFamily::Monitoring),
            (0x9000, ErrorFamily::External),
            (0xFF01, ErrorFamily::DeviceSpecific),
            (0x1000, ErrorFamily::Generic),
        ] {
            assert_eq!(ErrorFamily::of(c), fam, "0x{c:04X}");
        }
        let rpdo = |c| Emergency {
            code: c,
            register: ErrorRegister(0x11),
            vendor: [0; 5],
        };
        assert_eq!(rpdo(0x8250).rpdo_timeout(), Some(0));
        assert_eq!(rpdo(0x8251).rpdo_timeout(), Some(1));
        assert_eq!(rpdo(0x8255).rpdo_timeout(), None);
        assert!(rpdo(0).is_reset());
    }

    #[test]
    fn register_bits_per_family() {
        assert_eq!(Emergency::register_for(0x3220).0, 0x05);
        assert_eq!(Emergency::register_for(0x8130).0, 0x11);
        assert_eq!(Emergency::register_for(0x8250).0, 0x11);
        assert_eq!(Emergency::register_for(0x8611).0, 0x21);
        assert_eq!(Emergency::register_for(0x2310).0, 0x03);
        assert_eq!(Emergency::register_for(0x4210).0, 0x09);
        assert_eq!(Emergency::register_for(0x7300).0, 0x01);
        assert_eq!(Emergency::register_for(0xFF10).0, 0x81);
        assert_eq!(Emergency::register_for(0).0, 0);
    }
}
