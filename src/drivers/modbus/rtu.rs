//! Modbus RTU framing for register reads, both ends, as a pure codec: no I/O, no heap.
//!
//! * Master: [`read_request`] builds the 8-byte request (slave, function 0x03/0x04,
//!   address, count, CRC); [`decode_read_reply`] takes the bytes received so far and says
//!   whether they hold a whole reply yet, and if so which: register words or an exception.
//! * Device: [`decode_request`] and [`encode_registers_reply`] / [`encode_exception`], for
//!   the mock rig's lock-step DAQ.
//!
//! CRC-16/MODBUS (reflected polynomial 0xA001, initial 0xFFFF), low byte first on the wire.
//! The lock-step simulation runs these on the control thread, so nothing here allocates.

use super::registers::{MAX_REGISTERS, RegisterWords};

/// Length of a read request (and of every other fixed-size request of functions 1–6).
pub const REQUEST_LEN: usize = 8;
/// Longest register-read reply this codec builds or accepts: slave, function, byte count,
/// [`MAX_REGISTERS`] words, CRC.
pub const MAX_REPLY_LEN: usize = 5 + 2 * MAX_REGISTERS;
/// Length of an exception reply.
pub const EXCEPTION_LEN: usize = 5;

/// CRC-16/MODBUS of `bytes`.
pub fn crc16(bytes: &[u8]) -> u16 {
    let mut crc = 0xFFFFu16;
    for &b in bytes {
        crc ^= u16::from(b);
        for _ in 0..8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ 0xA001
            } else {
                crc >> 1
            };
        }
    }
    crc
}

fn with_crc<const N: usize>(mut frame: [u8; N]) -> [u8; N] {
    let crc = crc16(&frame[..N - 2]).to_le_bytes();
    frame[N - 2] = crc[0];
    frame[N - 1] = crc[1];
    frame
}

fn crc_ok(frame: &[u8]) -> bool {
    let Some(split) = frame.len().checked_sub(2) else {
        return false;
    };
    let (body, crc) = frame.split_at(split);
    crc16(body).to_le_bytes() == [crc[0], crc[1]]
}

/// A register read request.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ReadRequest {
    /// Slave address.
    pub slave: u8,
    /// Function code (0x03 holding, 0x04 input; others are refused by the device).
    pub function: u8,
    /// First register, wire address.
    pub address: u16,
    /// Registers asked for.
    pub count: u16,
}

/// The wire bytes of `request`.
pub fn read_request(request: ReadRequest) -> [u8; REQUEST_LEN] {
    let [ah, al] = request.address.to_be_bytes();
    let [ch, cl] = request.count.to_be_bytes();
    with_crc([request.slave, request.function, ah, al, ch, cl, 0, 0])
}

/// Why received bytes are not the reply to a request.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum RtuError {
    /// The CRC does not match: a corrupted frame.
    #[error("CRC mismatch")]
    Crc,
    /// A reply from another slave.
    #[error("reply from slave {got}, asked slave {expected}")]
    Slave {
        /// Slave asked.
        expected: u8,
        /// Slave that answered.
        got: u8,
    },
    /// A reply to another function.
    #[error("function code mismatch (request {expected:#04x}, reply {got:#04x})")]
    Function {
        /// Function asked.
        expected: u8,
        /// Function in the reply.
        got: u8,
    },
    /// The byte count does not match the registers asked for.
    #[error("byte count {got}, expected {expected}")]
    ByteCount {
        /// Bytes the request implies.
        expected: usize,
        /// Byte count in the reply.
        got: usize,
    },
}

/// What the bytes received so far hold.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReplyStatus {
    /// Not a whole reply yet.
    Incomplete,
    /// The register words.
    Registers(RegisterWords),
    /// The device refused with this exception code.
    Exception(u8),
}

/// Decodes the reply to `request` from `received` (the bytes since the request was sent).
/// `count` must be at most [`MAX_REGISTERS`] (a larger one is a byte-count error).
pub fn decode_read_reply(request: ReadRequest, received: &[u8]) -> Result<ReplyStatus, RtuError> {
    let (Some(&slave), Some(&function)) = (received.first(), received.get(1)) else {
        return Ok(ReplyStatus::Incomplete);
    };
    if slave != request.slave {
        return Err(RtuError::Slave {
            expected: request.slave,
            got: slave,
        });
    }
    if function == request.function | 0x80 {
        let Some(frame) = received.get(..EXCEPTION_LEN) else {
            return Ok(ReplyStatus::Incomplete);
        };
        if !crc_ok(frame) {
            return Err(RtuError::Crc);
        }
        return Ok(ReplyStatus::Exception(frame[2]));
    }
    if function != request.function {
        return Err(RtuError::Function {
            expected: request.function,
            got: function,
        });
    }
    let Some(&byte_count) = received.get(2) else {
        return Ok(ReplyStatus::Incomplete);
    };
    let expected = 2 * usize::from(request.count);
    let byte_count = usize::from(byte_count);
    if byte_count != expected || expected > 2 * MAX_REGISTERS {
        return Err(RtuError::ByteCount {
            expected,
            got: byte_count,
        });
    }
    let Some(frame) = received.get(..5 + byte_count) else {
        return Ok(ReplyStatus::Incomplete);
    };
    if !crc_ok(frame) {
        return Err(RtuError::Crc);
    }
    let mut words = [0u16; MAX_REGISTERS];
    for (k, w) in words
        .iter_mut()
        .take(usize::from(request.count))
        .enumerate()
    {
        *w = u16::from_be_bytes([frame[3 + 2 * k], frame[4 + 2 * k]]);
    }
    let words = RegisterWords::from_slice(&words[..usize::from(request.count)]).ok_or(
        RtuError::ByteCount {
            expected,
            got: byte_count,
        },
    )?;
    Ok(ReplyStatus::Registers(words))
}

/// Device side: the request in `received`, once [`REQUEST_LEN`] bytes are there (`None`
/// before). A CRC error is refused (a device stays silent on it).
pub fn decode_request(received: &[u8]) -> Result<Option<ReadRequest>, RtuError> {
    let Some(frame) = received.get(..REQUEST_LEN) else {
        return Ok(None);
    };
    if !crc_ok(frame) {
        return Err(RtuError::Crc);
    }
    Ok(Some(ReadRequest {
        slave: frame[0],
        function: frame[1],
        address: u16::from_be_bytes([frame[2], frame[3]]),
        count: u16::from_be_bytes([frame[4], frame[5]]),
    }))
}

/// Device side: a register-read reply with `words` (at most [`MAX_REGISTERS`]; more are
/// cut) into `out`; returns its length.
pub fn encode_registers_reply(
    slave: u8,
    function: u8,
    words: &[u16],
    out: &mut [u8; MAX_REPLY_LEN],
) -> usize {
    let words = &words[..words.len().min(MAX_REGISTERS)];
    out[0] = slave;
    out[1] = function;
    out[2] = (2 * words.len()) as u8;
    for (k, w) in words.iter().enumerate() {
        let [h, l] = w.to_be_bytes();
        out[3 + 2 * k] = h;
        out[4 + 2 * k] = l;
    }
    let body = 3 + 2 * words.len();
    let crc = crc16(&out[..body]).to_le_bytes();
    out[body] = crc[0];
    out[body + 1] = crc[1];
    body + 2
}

/// Device side: an exception reply.
pub fn encode_exception(slave: u8, function: u8, code: u8) -> [u8; EXCEPTION_LEN] {
    with_crc([slave, function | 0x80, code, 0, 0])
}

#[cfg(test)]
mod tests {
    use super::*;

    const READ: ReadRequest = ReadRequest {
        slave: 1,
        function: 0x03,
        address: 0,
        count: 1,
    };

    #[test]
    fn the_crc_is_modbus_crc16_low_byte_first() {
        // The specification's example: 01 03 00 00 00 01 → CRC 0x0A84, sent 84 0A.
        assert_eq!(
            read_request(READ),
            [0x01, 0x03, 0x00, 0x00, 0x00, 0x01, 0x84, 0x0A]
        );
        assert_eq!(crc16(b"123456789"), 0x4B37);
    }

    #[test]
    fn a_reply_is_incomplete_until_its_crc_is_in_then_carries_the_words() {
        let mut out = [0; MAX_REPLY_LEN];
        let n = encode_registers_reply(1, 0x03, &[0xFF38], &mut out);
        assert_eq!(n, 7);
        for k in 0..n {
            assert_eq!(
                decode_read_reply(READ, &out[..k]),
                Ok(ReplyStatus::Incomplete)
            );
        }
        let words = RegisterWords::from_slice(&[0xFF38]).unwrap();
        assert_eq!(
            decode_read_reply(READ, &out[..n]),
            Ok(ReplyStatus::Registers(words))
        );
    }

    #[test]
    fn exceptions_mismatches_and_corruption_are_told_apart() {
        let e = encode_exception(1, 0x03, 0x02);
        assert_eq!(
            decode_read_reply(READ, &e),
            Ok(ReplyStatus::Exception(0x02))
        );
        let mut out = [0; MAX_REPLY_LEN];
        let n = encode_registers_reply(2, 0x03, &[7], &mut out);
        assert!(matches!(
            decode_read_reply(READ, &out[..n]),
            Err(RtuError::Slave { got: 2, .. })
        ));
        let n = encode_registers_reply(1, 0x04, &[7], &mut out);
        assert!(matches!(
            decode_read_reply(READ, &out[..n]),
            Err(RtuError::Function { got: 0x04, .. })
        ));
        let n = encode_registers_reply(1, 0x03, &[7, 8], &mut out);
        assert!(matches!(
            decode_read_reply(READ, &out[..n]),
            Err(RtuError::ByteCount { got: 4, .. })
        ));
        let n = encode_registers_reply(1, 0x03, &[7], &mut out);
        out[3] ^= 0x10;
        assert_eq!(decode_read_reply(READ, &out[..n]), Err(RtuError::Crc));
    }

    #[test]
    fn the_device_reads_back_what_the_master_sent() {
        let req = ReadRequest {
            slave: 17,
            function: 0x04,
            address: 0x1234,
            count: 2,
        };
        let bytes = read_request(req);
        assert_eq!(decode_request(&bytes[..7]), Ok(None));
        assert_eq!(decode_request(&bytes), Ok(Some(req)));
        let mut bad = bytes;
        bad[3] ^= 1;
        assert_eq!(decode_request(&bad), Err(RtuError::Crc));
    }
}
