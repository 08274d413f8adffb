//! Expedited SDO transfers (doc section 3): client requests, server responses, typed abort
//! codes. Both sides are here: the master is the client, the mock drives are servers.
//!
//! Frame layout: byte 0 command, bytes 1–2 index (LE), byte 3 sub-index, bytes 4–7 data.

use std::fmt;

use crate::hw::CanFrame;

use super::cob::{NodeId, cob_id};

/// An object-dictionary address.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ObjectAddr {
    /// Object index, e.g. 0x6060.
    pub index: u16,
    /// Sub-index.
    pub subindex: u8,
}

impl ObjectAddr {
    /// `index:subindex`.
    pub const fn new(index: u16, subindex: u8) -> Self {
        Self { index, subindex }
    }
}

impl fmt::Display for ObjectAddr {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "0x{:04X}:{:02X}", self.index, self.subindex)
    }
}

/// Size of an expedited value.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SdoSize {
    /// 1 byte (U8/I8).
    One,
    /// 2 bytes (U16/I16).
    Two,
    /// 3 bytes (rare).
    Three,
    /// 4 bytes (U32/I32).
    Four,
}

impl SdoSize {
    /// Number of bytes.
    pub const fn bytes(self) -> usize {
        match self {
            Self::One => 1,
            Self::Two => 2,
            Self::Three => 3,
            Self::Four => 4,
        }
    }

    /// The size for 1..=4 bytes.
    pub const fn from_bytes(n: usize) -> Option<Self> {
        Some(match n {
            1 => Self::One,
            2 => Self::Two,
            3 => Self::Three,
            4 => Self::Four,
            _ => return None,
        })
    }

    /// Bits 2–3 of an expedited command byte: `n` = number of unused data bytes.
    const fn unused_bits(self) -> u8 {
        ((4 - self.bytes()) as u8) << 2
    }
}

/// Command bytes (byte 0).
pub mod command {
    /// Download (write) request, expedited, size indicated, 1 byte.
    pub const DOWNLOAD_1: u8 = 0x2F;
    /// … 2 bytes.
    pub const DOWNLOAD_2: u8 = 0x2B;
    /// … 3 bytes.
    pub const DOWNLOAD_3: u8 = 0x27;
    /// … 4 bytes.
    pub const DOWNLOAD_4: u8 = 0x23;
    /// Download confirmed.
    pub const DOWNLOAD_RESPONSE: u8 = 0x60;
    /// Upload (read) request.
    pub const UPLOAD_REQUEST: u8 = 0x40;
    /// Upload response, expedited, size indicated, 1 byte.
    pub const UPLOAD_1: u8 = 0x4F;
    /// … 2 bytes.
    pub const UPLOAD_2: u8 = 0x4B;
    /// … 3 bytes.
    pub const UPLOAD_3: u8 = 0x47;
    /// … 4 bytes.
    pub const UPLOAD_4: u8 = 0x43;
    /// Abort transfer.
    pub const ABORT: u8 = 0x80;
}

/// An SDO abort code (bytes 4–7 of an abort frame), typed where CiA 301 names it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SdoAbortCode {
    /// 0x05030000 toggle bit not alternated.
    ToggleBit,
    /// 0x05040000 SDO protocol timed out.
    ProtocolTimeout,
    /// 0x05040001 client/server command specifier not valid or unknown.
    InvalidCommand,
    /// 0x06010000 unsupported access to an object.
    UnsupportedAccess,
    /// 0x06010001 attempt to read a write-only object.
    WriteOnly,
    /// 0x06010002 attempt to write a read-only object.
    ReadOnly,
    /// 0x06020000 object does not exist in the object dictionary.
    ObjectDoesNotExist,
    /// 0x06040041 object cannot be mapped to the PDO.
    CannotMap,
    /// 0x06040042 number and length of mapped objects exceed the PDO length.
    PdoLengthExceeded,
    /// 0x06040043 general parameter incompatibility.
    ParameterIncompatible,
    /// 0x06060000 access failed due to a hardware error.
    HardwareError,
    /// 0x06070010 data type does not match, length of service parameter does not match.
    LengthMismatch,
    /// 0x06090011 sub-index does not exist.
    SubindexDoesNotExist,
    /// 0x06090030 value range of parameter exceeded.
    ValueRangeExceeded,
    /// 0x06090031 value of parameter written too high.
    ValueTooHigh,
    /// 0x06090032 value of parameter written too low.
    ValueTooLow,
    /// 0x08000000 general error.
    General,
    /// 0x08000020 data cannot be transferred or stored to the application.
    CannotStore,
    /// 0x08000022 … because of the present device state.
    DeviceState,
    /// Any other code.
    Other(u32),
}

impl SdoAbortCode {
    /// The 32-bit wire value.
    pub const fn code(self) -> u32 {
        match self {
            Self::ToggleBit => 0x0503_0000,
            Self::ProtocolTimeout => 0x0504_0000,
            Self::InvalidCommand => 0x0504_0001,
            Self::UnsupportedAccess => 0x0601_0000,
            Self::WriteOnly => 0x0601_0001,
            Self::ReadOnly => 0x0601_0002,
            Self::ObjectDoesNotExist => 0x0602_0000,
            Self::CannotMap => 0x0604_0041,
            Self::PdoLengthExceeded => 0x0604_0042,
            Self::ParameterIncompatible => 0x0604_0043,
            Self::HardwareError => 0x0606_0000,
            Self::LengthMismatch => 0x0607_0010,
            Self::SubindexDoesNotExist => 0x0609_0011,
            Self::ValueRangeExceeded => 0x0609_0030,
            Self::ValueTooHigh => 0x0609_0031,
            Self::ValueTooLow => 0x0609_0032,
            Self::General => 0x0800_0000,
            Self::CannotStore => 0x0800_0020,
            Self::DeviceState => 0x0800_0022,
            Self::Other(c) => c,
        }
    }

    /// The typed code for a wire value.
    pub const fn from_code(code: u32) -> Self {
        match code {
            0x0503_0000 => Self::ToggleBit,
            0x0504_0000 => Self::ProtocolTimeout,
            0x0504_0001 => Self::InvalidCommand,
            0x0601_0000 => Self::UnsupportedAccess,
            0x0601_0001 => Self::WriteOnly,
            0x0601_0002 => Self::ReadOnly,
            0x0602_0000 => Self::ObjectDoesNotExist,
            0x0604_0041 => Self::CannotMap,
            0x0604_0042 => Self::PdoLengthExceeded,
            0x0604_0043 => Self::ParameterIncompatible,
            0x0606_0000 => Self::HardwareError,
            0x0607_0010 => Self::LengthMismatch,
            0x0609_0011 => Self::SubindexDoesNotExist,
            0x0609_0030 => Self::ValueRangeExceeded,
            0x0609_0031 => Self::ValueTooHigh,
            0x0609_0032 => Self::ValueTooLow,
            0x0800_0000 => Self::General,
            0x0800_0020 => Self::CannotStore,
            0x0800_0022 => Self::DeviceState,
            c => Self::Other(c),
        }
    }

    /// CiA 301 description.
    pub const fn description(self) -> &'static str {
        match self {
            Self::ToggleBit => "toggle bit not alternated",
            Self::ProtocolTimeout => "SDO protocol timed out",
            Self::InvalidCommand => "command specifier not valid or unknown",
            Self::UnsupportedAccess => "unsupported access to an object",
            Self::WriteOnly => "attempt to read a write-only object",
            Self::ReadOnly => "attempt to write a read-only object",
            Self::ObjectDoesNotExist => "object does not exist",
            Self::CannotMap => "object cannot be mapped to the PDO",
            Self::PdoLengthExceeded => "mapped objects exceed the PDO length",
            Self::ParameterIncompatible => "general parameter incompatibility",
            Self::HardwareError => "access failed due to a hardware error",
            Self::LengthMismatch => "data type or length does not match",
            Self::SubindexDoesNotExist => "sub-index does not exist",
            Self::ValueRangeExceeded => "value range of parameter exceeded",
            Self::ValueTooHigh => "value of parameter written too high",
            Self::ValueTooLow => "value of parameter written too low",
            Self::General => "general error",
            Self::CannotStore => "data cannot be transferred or stored",
            Self::DeviceState => "not allowed in the present device state",
            Self::Other(_) => "unknown abort code",
        }
    }
}

impl fmt::Display for SdoAbortCode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "0x{:08X} ({})", self.code(), self.description())
    }
}

/// A client request.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SdoRequest {
    /// Expedited download: write `value` (low `size` bytes, LE) to `addr`.
    Download {
        /// Object written.
        addr: ObjectAddr,
        /// Value, little-endian in the low bytes.
        value: u32,
        /// Size of the object.
        size: SdoSize,
    },
    /// Upload: read `addr`.
    Upload {
        /// Object read.
        addr: ObjectAddr,
    },
}

impl SdoRequest {
    /// The object addressed.
    pub const fn addr(&self) -> ObjectAddr {
        match *self {
            Self::Download { addr, .. } | Self::Upload { addr } => addr,
        }
    }

    /// The request frame `600+node [8] …`.
    pub fn frame(&self, node: NodeId) -> CanFrame {
        let addr = self.addr();
        let [i0, i1] = addr.index.to_le_bytes();
        let (cmd, value) = match *self {
            Self::Download { value, size, .. } => {
                (0x23 | size.unused_bits(), mask(value, size).to_le_bytes())
            }
            Self::Upload { .. } => (command::UPLOAD_REQUEST, [0; 4]),
        };
        let [v0, v1, v2, v3] = value;
        CanFrame::from_parts(
            node.cob(cob_id::SDO_RX),
            [cmd, i0, i1, addr.subindex, v0, v1, v2, v3],
            8,
        )
    }

    /// Decodes a request frame's payload (server side). `Err` carries the abort to send back.
    pub fn decode(data: &[u8]) -> Result<Self, (Option<ObjectAddr>, SdoAbortCode)> {
        let Ok(d) = <[u8; 8]>::try_from(data) else {
            return Err((None, SdoAbortCode::InvalidCommand));
        };
        let addr = ObjectAddr::new(u16::from_le_bytes([d[1], d[2]]), d[3]);
        let cmd = d[0];
        let value = u32::from_le_bytes([d[4], d[5], d[6], d[7]]);
        match cmd {
            command::UPLOAD_REQUEST => Ok(Self::Upload { addr }),
            // Expedited (bit 1) with size indicated (bit 0): ccs = 1 in bits 5–7.
            c if c & 0xF3 == 0x23 => {
                let size = SdoSize::from_bytes(4 - ((c >> 2) & 0x3) as usize)
                    .ok_or((Some(addr), SdoAbortCode::InvalidCommand))?;
                Ok(Self::Download {
                    addr,
                    value: mask(value, size),
                    size,
                })
            }
            // Expedited without size: 4 bytes.
            0x22 => Ok(Self::Download {
                addr,
                value,
                size: SdoSize::Four,
            }),
            _ => Err((Some(addr), SdoAbortCode::InvalidCommand)),
        }
    }
}

const fn mask(value: u32, size: SdoSize) -> u32 {
    match size {
        SdoSize::One => value & 0xFF,
        SdoSize::Two => value & 0xFFFF,
        SdoSize::Three => value & 0xFF_FFFF,
        SdoSize::Four => value,
    }
}

/// A server response.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SdoResponse {
    /// The download was confirmed.
    Downloaded {
        /// Object written.
        addr: ObjectAddr,
    },
    /// Upload data.
    Uploaded {
        /// Object read.
        addr: ObjectAddr,
        /// Value, little-endian in the low `size` bytes.
        value: u32,
        /// Number of bytes the server indicated.
        size: SdoSize,
    },
    /// The server refused.
    Aborted {
        /// Object addressed.
        addr: ObjectAddr,
        /// Why.
        code: SdoAbortCode,
    },
}

/// A response the client cannot use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum SdoDecodeError {
    /// Not 8 bytes.
    #[error("SDO response of {len} bytes (expected 8)")]
    Length {
        /// Bytes received.
        len: usize,
    },
    /// A segmented (non-expedited) upload: this client only does expedited transfers.
    #[error("segmented SDO transfer for {addr} is not supported")]
    Segmented {
        /// Object read.
        addr: ObjectAddr,
    },
    /// Unknown server command specifier.
    #[error("unknown SDO server command 0x{command:02X}")]
    Command {
        /// Byte 0.
        command: u8,
    },
}

impl SdoResponse {
    /// The object addressed.
    pub const fn addr(&self) -> ObjectAddr {
        match *self {
            Self::Downloaded { addr }
            | Self::Uploaded { addr, .. }
            | Self::Aborted { addr, .. } => addr,
        }
    }

    /// The response frame `580+node [8] …` (server side).
    pub fn frame(&self, node: NodeId) -> CanFrame {
        let addr = self.addr();
        let [i0, i1] = addr.index.to_le_bytes();
        let (cmd, value) = match *self {
            Self::Downloaded { .. } => (command::DOWNLOAD_RESPONSE, 0),
            Self::Uploaded { value, size, .. } => (0x43 | size.unused_bits(), mask(value, size)),
            Self::Aborted { code, .. } => (command::ABORT, code.code()),
        };
        let [v0, v1, v2, v3] = value.to_le_bytes();
        CanFrame::from_parts(
            node.cob(cob_id::SDO_TX),
            [cmd, i0, i1, addr.subindex, v0, v1, v2, v3],
            8,
        )
    }

    /// Decodes a response frame's payload (client side).
    pub fn decode(data: &[u8]) -> Result<Self, SdoDecodeError> {
        let Ok(d) = <[u8; 8]>::try_from(data) else {
            return Err(SdoDecodeError::Length { len: data.len() });
        };
        let addr = ObjectAddr::new(u16::from_le_bytes([d[1], d[2]]), d[3]);
        let value = u32::from_le_bytes([d[4], d[5], d[6], d[7]]);
        match d[0] {
            command::DOWNLOAD_RESPONSE => Ok(Self::Downloaded { addr }),
            command::ABORT => Ok(Self::Aborted {
                addr,
                code: SdoAbortCode::from_code(value),
            }),
            c if c & 0xF3 == 0x43 => {
                let size = SdoSize::from_bytes(4 - ((c >> 2) & 0x3) as usize)
                    .ok_or(SdoDecodeError::Command { command: c })?;
                Ok(Self::Uploaded {
                    addr,
                    value: mask(value, size),
                    size,
                })
            }
            // Expedited, size not indicated: take all four bytes.
            0x42 => Ok(Self::Uploaded {
                addr,
                value,
                size: SdoSize::Four,
            }),
            0x41 => Err(SdoDecodeError::Segmented { addr }),
            command => Err(SdoDecodeError::Command { command }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn node(id: u8) -> NodeId {
        NodeId::new(id).unwrap()
    }

    #[test]
    fn the_doc_example_upload_of_0x6077_from_node_9() {
        let req = SdoRequest::Upload {
            addr: ObjectAddr::new(0x6077, 0),
        };
        assert_eq!(
            req.frame(node(9)).to_string(),
            "609 [8] 40 77 60 00 00 00 00 00"
        );
        let resp = SdoResponse::decode(&[0x4B, 0x77, 0x60, 0x00, 0x34, 0x12, 0x00, 0x00]).unwrap();
        assert_eq!(
            resp,
            SdoResponse::Uploaded {
                addr: ObjectAddr::new(0x6077, 0),
                value: 0x1234,
                size: SdoSize::Two
            }
        );
        assert_eq!(
            resp.frame(node(9)).to_string(),
            "589 [8] 4B 77 60 00 34 12 00 00"
        );
    }

    #[test]
    fn download_command_bytes_follow_the_size() {
        let a = ObjectAddr::new(0x6060, 0);
        let cmds = [SdoSize::One, SdoSize::Two, SdoSize::Three, SdoSize::Four].map(|size| {
            SdoRequest::Download {
                addr: a,
                value: 0xAABB_CC08,
                size,
            }
            .frame(node(1))
            .data()[0]
        });
        assert_eq!(cmds, [0x2F, 0x2B, 0x27, 0x23]);
        let f = SdoRequest::Download {
            addr: a,
            value: 8,
            size: SdoSize::One,
        }
        .frame(node(1));
        assert_eq!(f.to_string(), "601 [8] 2F 60 60 00 08 00 00 00");
        // The server decodes what the client encodes.
        assert_eq!(
            SdoRequest::decode(f.data()),
            Ok(SdoRequest::Download {
                addr: a,
                value: 8,
                size: SdoSize::One
            })
        );
        // Bytes beyond the indicated size are ignored.
        assert_eq!(
            SdoRequest::decode(&[0x2B, 0x17, 0x10, 0, 0x14, 0x00, 0xFF, 0xFF]),
            Ok(SdoRequest::Download {
                addr: ObjectAddr::new(0x1017, 0),
                value: 20,
                size: SdoSize::Two
            })
        );
    }

    #[test]
    fn upload_response_sizes_and_aborts_decode() {
        for (cmd, size) in [
            (0x4F, SdoSize::One),
            (0x4B, SdoSize::Two),
            (0x47, SdoSize::Three),
            (0x43, SdoSize::Four),
        ] {
            let r = SdoResponse::decode(&[cmd, 0x61, 0x60, 0, 0x08, 0x11, 0x22, 0x33]).unwrap();
            let SdoResponse::Uploaded { size: s, value, .. } = r else {
                panic!("{r:?}")
            };
            assert_eq!(s, size);
            assert_eq!(value, mask(0x3322_1108, size));
        }
        let r = SdoResponse::decode(&[0x80, 0x00, 0x20, 0x00, 0x00, 0x00, 0x02, 0x06]).unwrap();
        assert_eq!(
            r,
            SdoResponse::Aborted {
                addr: ObjectAddr::new(0x2000, 0),
                code: SdoAbortCode::ObjectDoesNotExist
            }
        );
        assert_eq!(
            SdoResponse::decode(&[0x60, 0x17, 0x10, 0, 0, 0, 0, 0]),
            Ok(SdoResponse::Downloaded {
                addr: ObjectAddr::new(0x1017, 0)
            })
        );
        assert_eq!(
            SdoResponse::decode(&[0x41, 0x08, 0x10, 0, 20, 0, 0, 0]),
            Err(SdoDecodeError::Segmented {
                addr: ObjectAddr::new(0x1008, 0)
            })
        );
        assert_eq!(
            SdoResponse::decode(&[0x60, 0, 0]),
            Err(SdoDecodeError::Length { len: 3 })
        );
        assert_eq!(
            SdoResponse::decode(&[0x20, 0, 0, 0, 0, 0, 0, 0]),
            Err(SdoDecodeError::Command { command: 0x20 })
        );
    }

    #[test]
    fn abort_codes_of_the_doc_round_trip() {
        for (code, typed) in [
            (0x0602_0000, SdoAbortCode::ObjectDoesNotExist),
            (0x0609_0011, SdoAbortCode::SubindexDoesNotExist),
            (0x0609_0030, SdoAbortCode::ValueRangeExceeded),
            (0x0800_0022, SdoAbortCode::DeviceState),
            (0x1234_5678, SdoAbortCode::Other(0x1234_5678)),
        ] {
            assert_eq!(SdoAbortCode::from_code(code), typed);
            assert_eq!(typed.code(), code);
        }
        let f = SdoResponse::Aborted {
            addr: ObjectAddr::new(0x6060, 0),
            code: SdoAbortCode::ValueRangeExceeded,
        }
        .frame(node(2));
        assert_eq!(f.to_string(), "582 [8] 80 60 60 00 30 00 09 06");
        assert_eq!(
            SdoAbortCode::ObjectDoesNotExist.to_string(),
            "0x06020000 (object does not exist)"
        );
    }

    #[test]
    fn malformed_requests_get_an_abort() {
        assert_eq!(
            SdoRequest::decode(&[0x40, 0, 0x10]),
            Err((None, SdoAbortCode::InvalidCommand))
        );
        assert_eq!(
            SdoRequest::decode(&[0x21, 0x00, 0x10, 0, 0, 0, 0, 0]),
            Err((
                Some(ObjectAddr::new(0x1000, 0)),
                SdoAbortCode::InvalidCommand
            ))
        );
    }
}
