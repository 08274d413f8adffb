//! CRC-16/KERMIT as used by sbgECom frames (doc section 2).
//!
//! Reflected polynomial 0x8408, init 0, no final XOR; check value of `"123456789"` is
//! 0x2189. Table-driven, one lookup per byte; the table is built at compile time from the
//! bitwise definition so it cannot drift from it. Allocation-free, real-time safe.

/// Reflected form of the CCITT polynomial 0x1021.
pub const POLY_REFLECTED: u16 = 0x8408;

/// One step of the bitwise definition: 8 shifts of the register, XOR-ing the polynomial
/// whenever the bit shifted out is set.
const fn crc_of_byte(byte: u8) -> u16 {
    let mut crc = byte as u16;
    let mut bit = 0;
    while bit < 8 {
        crc = if crc & 1 != 0 {
            (crc >> 1) ^ POLY_REFLECTED
        } else {
            crc >> 1
        };
        bit += 1;
    }
    crc
}

const fn build_table() -> [u16; 256] {
    let mut table = [0u16; 256];
    let mut i = 0;
    while i < 256 {
        table[i] = crc_of_byte(i as u8);
        i += 1;
    }
    table
}

/// Lookup table: `TABLE[i]` is the register after feeding byte `i` into a zero register.
pub const TABLE: [u16; 256] = build_table();

/// Continues a CRC over more bytes: `update(update(0, a), b) == crc16(a ++ b)`.
#[inline]
pub fn update(mut crc: u16, bytes: &[u8]) -> u16 {
    for &b in bytes {
        crc = (crc >> 8) ^ TABLE[usize::from((crc ^ u16::from(b)) as u8)];
    }
    crc
}

/// CRC-16/KERMIT of `bytes` (register starts at 0).
#[inline]
pub fn crc16(bytes: &[u8]) -> u16 {
    update(0, bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Bitwise reference straight from the doc's prose definition.
    fn crc_bitwise(bytes: &[u8]) -> u16 {
        let mut crc = 0u16;
        for &b in bytes {
            crc ^= u16::from(b);
            for _ in 0..8 {
                crc = if crc & 1 != 0 {
                    (crc >> 1) ^ 0x8408
                } else {
                    crc >> 1
                };
            }
        }
        crc
    }

    #[test]
    fn check_value_and_table_entries_match_the_doc() {
        assert_eq!(crc16(b"123456789"), 0x2189);
        assert_eq!(TABLE[0], 0);
        assert_eq!(TABLE[1], 0x1189);
        assert_eq!(TABLE[128], 0x8408);
        assert_eq!(TABLE[255], 0x0F78);
    }

    #[test]
    fn ack_frame_register_after_each_byte() {
        let covered = [0x00, 0x10, 0x04, 0x00, 0x01, 0x10, 0x00, 0x00];
        let expected = [
            0x0000, 0x1081, 0xD3B5, 0xE2F5, 0xB149, 0xCFF5, 0xA0ED, 0x3C4B,
        ];
        let mut crc = 0;
        for (b, want) in covered.iter().zip(expected) {
            crc = update(crc, std::slice::from_ref(b));
            assert_eq!(crc, want, "after byte {b:02X}");
        }
    }

    #[test]
    fn residue_is_zero_and_table_matches_bitwise() {
        let data: Vec<u8> = (0..=255u8)
            .chain((0..100u8).map(|i| i.wrapping_mul(7)))
            .collect();
        let crc = crc16(&data);
        assert_eq!(crc, crc_bitwise(&data));
        let mut with_crc = data.clone();
        with_crc.extend_from_slice(&crc.to_le_bytes());
        assert_eq!(crc16(&with_crc), 0);
        let (a, b) = data.split_at(77);
        assert_eq!(update(crc16(a), b), crc);
    }
}
