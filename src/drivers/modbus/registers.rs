//! Pure register decoding and encoding: Modbus registers are 16-bit big-endian words; a
//! u16/i16 value takes one, an IEEE-754 f32 two, in ABCD (high word first) or CDAB (low
//! word first) order. No I/O; the reader and the DAQ emulator both use these.

pub use crate::config::{RegisterType, WordOrder};

/// Registers of the largest value (f32).
pub const MAX_REGISTERS: usize = 2;

/// A decoded register value, before calibration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RawValue {
    /// Integer ADC counts (u16 or i16 register).
    Counts(i32),
    /// Volts from an f32 register (may be NaN or infinite if the DAQ says so).
    Volts(f32),
}

impl RawValue {
    /// The value as a number (counts or volts), for display and records.
    pub fn as_f64(self) -> f64 {
        match self {
            Self::Counts(c) => f64::from(c),
            Self::Volts(v) => f64::from(v),
        }
    }
}

/// The register words of one value, as read (up to [`MAX_REGISTERS`]), without heap.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RegisterWords {
    words: [u16; MAX_REGISTERS],
    len: u8,
}

impl RegisterWords {
    /// Copies `words`; `None` if there are more than [`MAX_REGISTERS`].
    pub fn from_slice(words: &[u16]) -> Option<Self> {
        let mut w = [0; MAX_REGISTERS];
        w.get_mut(..words.len())?.copy_from_slice(words);
        Some(Self {
            words: w,
            len: words.len() as u8,
        })
    }

    /// The words.
    pub fn as_slice(&self) -> &[u16] {
        &self.words[..usize::from(self.len).min(MAX_REGISTERS)]
    }
}

/// A register reply that does not fit the configured type.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("{ty} value needs {expected} register(s), got {got}")]
pub struct RegisterError {
    /// Configured type's name.
    pub ty: &'static str,
    /// Registers it needs.
    pub expected: usize,
    /// Registers received.
    pub got: usize,
}

/// Decodes the words of one value.
pub fn decode(
    words: &[u16],
    ty: RegisterType,
    order: WordOrder,
) -> Result<RawValue, RegisterError> {
    let expected = usize::from(ty.register_count());
    let err = RegisterError {
        ty: ty.name(),
        expected,
        got: words.len(),
    };
    match (ty, words) {
        (RegisterType::U16, &[w]) => Ok(RawValue::Counts(i32::from(w))),
        (RegisterType::I16, &[w]) => Ok(RawValue::Counts(i32::from(w as i16))),
        (RegisterType::F32, &[a, b]) => Ok(RawValue::Volts(f32_from_words([a, b], order))),
        _ => Err(err),
    }
}

/// An f32 from two registers in `order`.
pub fn f32_from_words(words: [u16; 2], order: WordOrder) -> f32 {
    let (hi, lo) = match order {
        WordOrder::Abcd => (words[0], words[1]),
        WordOrder::Cdab => (words[1], words[0]),
    };
    f32::from_bits(u32::from(hi) << 16 | u32::from(lo))
}

/// Two registers holding `v` in `order`.
pub fn f32_to_words(v: f32, order: WordOrder) -> [u16; 2] {
    let bits = v.to_bits();
    let (hi, lo) = ((bits >> 16) as u16, bits as u16);
    match order {
        WordOrder::Abcd => [hi, lo],
        WordOrder::Cdab => [lo, hi],
    }
}

/// Counts saturated to what a register of `ty` holds (an ADC clips at its rails);
/// NaN becomes 0. Meaningless for f32 (returns the rounded value).
pub fn saturate_counts(counts: f64, ty: RegisterType) -> i32 {
    let (lo, hi) = match ty {
        RegisterType::U16 => (0.0, f64::from(u16::MAX)),
        RegisterType::I16 => (f64::from(i16::MIN), f64::from(i16::MAX)),
        RegisterType::F32 => (f64::from(i32::MIN), f64::from(i32::MAX)),
    };
    if counts.is_nan() {
        0
    } else {
        counts.round().clamp(lo, hi) as i32
    }
}

/// The registers of `value` for type `ty` (counts for integer types, saturated; volts
/// for f32): the inverse of [`decode`].
pub fn encode(value: RawValue, ty: RegisterType, order: WordOrder) -> RegisterWords {
    let mut out = RegisterWords::default();
    match ty {
        RegisterType::U16 | RegisterType::I16 => {
            let counts = saturate_counts(value.as_f64(), ty);
            out.words[0] = counts as u16;
            out.len = 1;
        }
        RegisterType::F32 => {
            out.words = f32_to_words(value.as_f64() as f32, order);
            out.len = 2;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sixteen_bit_registers() {
        let d = |w: u16, t| decode(&[w], t, WordOrder::Abcd).unwrap();
        assert_eq!(d(0xFFFF, RegisterType::U16), RawValue::Counts(65_535));
        assert_eq!(d(0xFFFF, RegisterType::I16), RawValue::Counts(-1));
        assert_eq!(d(0x8000, RegisterType::I16), RawValue::Counts(-32_768));
        assert_eq!(d(0x7D00, RegisterType::I16), RawValue::Counts(32_000));
        assert_eq!(d(0x0000, RegisterType::U16), RawValue::Counts(0));
    }

    #[test]
    fn float_registers_in_both_word_orders() {
        // IEEE-754 single: 1.0 = 0x3F80_0000, −2.5 = 0xC020_0000, 123.456 = 0x42F6_E979.
        let cases = [
            (1.0f32, 0x3F80u16, 0x0000u16),
            (-2.5, 0xC020, 0x0000),
            (123.456, 0x42F6, 0xE979),
        ];
        for (v, hi, lo) in cases {
            assert_eq!(
                decode(&[hi, lo], RegisterType::F32, WordOrder::Abcd),
                Ok(RawValue::Volts(v))
            );
            assert_eq!(
                decode(&[lo, hi], RegisterType::F32, WordOrder::Cdab),
                Ok(RawValue::Volts(v))
            );
            assert_eq!(f32_to_words(v, WordOrder::Abcd), [hi, lo]);
            assert_eq!(f32_to_words(v, WordOrder::Cdab), [lo, hi]);
        }
        // The wrong order gives a different number: 0x0000_3F80 is a denormal.
        let swapped = f32_from_words([0x3F80, 0x0000], WordOrder::Cdab);
        assert!(swapped != 1.0 && swapped > 0.0 && swapped < 1e-38);
    }

    #[test]
    fn wrong_register_counts_are_refused() {
        assert_eq!(
            decode(&[1], RegisterType::F32, WordOrder::Abcd),
            Err(RegisterError {
                ty: "f32",
                expected: 2,
                got: 1
            })
        );
        assert_eq!(
            decode(&[1, 2], RegisterType::I16, WordOrder::Abcd)
                .unwrap_err()
                .to_string(),
            "i16 value needs 1 register(s), got 2"
        );
        assert!(decode(&[], RegisterType::U16, WordOrder::Abcd).is_err());
    }

    #[test]
    fn encode_is_the_inverse_and_saturates_like_an_adc() {
        for ty in [RegisterType::U16, RegisterType::I16] {
            let w = encode(RawValue::Counts(1234), ty, WordOrder::Abcd);
            assert_eq!(
                decode(w.as_slice(), ty, WordOrder::Abcd),
                Ok(RawValue::Counts(1234))
            );
        }
        let w = encode(
            RawValue::Counts(-40_000),
            RegisterType::I16,
            WordOrder::Abcd,
        );
        assert_eq!(w.as_slice(), &[0x8000]);
        let w = encode(RawValue::Counts(-5), RegisterType::U16, WordOrder::Abcd);
        assert_eq!(w.as_slice(), &[0]);
        let w = encode(RawValue::Volts(-2.5), RegisterType::F32, WordOrder::Cdab);
        assert_eq!(w.as_slice(), &[0x0000, 0xC020]);
        assert_eq!(saturate_counts(f64::NAN, RegisterType::I16), 0);
        assert_eq!(saturate_counts(1.5, RegisterType::U16), 2);
        assert_eq!(RegisterWords::from_slice(&[1, 2, 3]), None);
    }
}
