//! The LVDT's calibration (raw → volts → millimetres), its measuring range, the zero set at
//! rest, and the sample the reader publishes.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use super::registers::RawValue;
use crate::config::{LvdtCalibration, LvdtSensor};
use crate::slot::{SlotReader, SlotValue, pack_flags, unpack_flags};

/// Calibration and range of one LVDT channel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lvdt {
    /// Raw → volts → mm.
    pub calibration: LvdtCalibration,
    /// Valid range of the calibrated position, `[min, max]`, mm.
    pub range_mm: [f64; 2],
}

impl Lvdt {
    /// From the rig config's `[sensors.lvdt]`.
    pub fn from_rig(s: &LvdtSensor) -> Self {
        Self {
            calibration: s.calibration,
            range_mm: s.range_mm,
        }
    }

    /// Volts of a raw value: counts × volts_per_count, or the f32 itself. Counts without a
    /// `volts_per_count` (a config for f32 registers) give NaN: not a usable reading.
    pub fn volts(&self, raw: RawValue) -> f64 {
        match raw {
            RawValue::Counts(c) => self
                .calibration
                .volts_per_count
                .map_or(f64::NAN, |k| f64::from(c) * k),
            RawValue::Volts(v) => f64::from(v),
        }
    }

    /// Calibrated position, mm (before the zero set at rest).
    pub fn position_mm(&self, volts: f64) -> f64 {
        self.calibration.offset_mm + self.calibration.gain_mm_per_volt * volts
    }

    /// Whether a position is a finite value inside the LVDT's measuring range.
    pub fn in_range(&self, position_mm: f64) -> bool {
        position_mm.is_finite()
            && position_mm >= self.range_mm[0]
            && position_mm <= self.range_mm[1]
    }
}

/// One LVDT reading.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LvdtSample {
    /// The register value as read (counts, or volts for f32 registers).
    pub raw: f64,
    /// Volts.
    pub volts: f64,
    /// Calibrated position, mm.
    pub position_mm: f64,
    /// Displacement from the zero set at rest, mm: `position_mm − zero`. This is what the
    /// comparator uses.
    pub displacement_mm: f64,
    /// Finite and inside the measuring range; an invalid sample must not be compared.
    pub valid: bool,
    /// Consecutive earlier replies with exactly the same register words (0 when the value
    /// changed). A live LVDT with ADC noise rarely repeats for long; the supervisor flags a
    /// stuck sensor when this exceeds its threshold.
    pub unchanged_polls: u32,
    /// Time the request was sent, ns.
    pub requested_ns: u64,
    /// Time the reply was decoded, ns.
    pub received_ns: u64,
}

impl SlotValue<7> for LvdtSample {
    fn to_words(&self) -> [u64; 7] {
        [
            self.raw.to_bits(),
            self.volts.to_bits(),
            self.position_mm.to_bits(),
            self.displacement_mm.to_bits(),
            u64::from(self.unchanged_polls) | pack_flags([self.valid]) << 32,
            self.requested_ns,
            self.received_ns,
        ]
    }

    fn from_words(w: &[u64; 7]) -> Self {
        let [valid] = unpack_flags(w[4] >> 32);
        Self {
            raw: f64::from_bits(w[0]),
            volts: f64::from_bits(w[1]),
            position_mm: f64::from_bits(w[2]),
            displacement_mm: f64::from_bits(w[3]),
            valid,
            unchanged_polls: w[4] as u32,
            requested_ns: w[5],
            received_ns: w[6],
        }
    }
}

/// Why the zero could not be set.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum ZeroError {
    /// No reading yet.
    #[error("LVDT zeroing: no reading yet")]
    NoSample,
    /// The latest reading is out of range or not a number.
    #[error("LVDT zeroing: the latest reading ({position_mm} mm) is not valid")]
    Invalid {
        /// Its position.
        position_mm: f64,
    },
    /// The latest reading is older than allowed.
    #[error("LVDT zeroing: the latest reading is {age_ns} ns old (limit {max_age_ns} ns)")]
    Stale {
        /// Its age.
        age_ns: u64,
        /// The limit given.
        max_age_ns: u64,
    },
    /// The slot was busy (a write overlapped every read attempt).
    #[error("LVDT zeroing: sample slot busy")]
    Busy,
}

/// The zero of the displacement, shared by the reader task (which subtracts it) and the
/// daemon (which sets it with the boom at rest). Lock-free.
#[derive(Debug, Clone)]
pub struct LvdtZero {
    zero_mm_bits: Arc<AtomicU64>,
    samples: SlotReader<LvdtSample, 7>,
}

impl LvdtZero {
    pub(super) fn new(samples: SlotReader<LvdtSample, 7>) -> Self {
        Self {
            zero_mm_bits: Arc::new(AtomicU64::new(0f64.to_bits())),
            samples,
        }
    }

    /// The zero in force, mm (0 until set).
    pub fn zero_mm(&self) -> f64 {
        f64::from_bits(self.zero_mm_bits.load(Ordering::Acquire))
    }

    /// Sets the zero explicitly (e.g. restored from a previous session), mm.
    pub fn set_zero_mm(&self, zero_mm: f64) {
        self.zero_mm_bits
            .store(zero_mm.to_bits(), Ordering::Release);
    }

    /// Zeroing at rest: the latest reading's position becomes the zero, so the following
    /// samples read 0 mm there. The reading must be valid and at most `max_age_ns` old at
    /// `now_ns`. Returns the new zero, mm. Takes effect from the next sample on.
    pub fn zero_at_rest(&self, now_ns: u64, max_age_ns: u64) -> Result<f64, ZeroError> {
        let s = self
            .samples
            .read()
            .map_err(|_| ZeroError::Busy)?
            .ok_or(ZeroError::NoSample)?
            .value;
        if !s.valid {
            return Err(ZeroError::Invalid {
                position_mm: s.position_mm,
            });
        }
        let age_ns = now_ns.saturating_sub(s.received_ns);
        if age_ns > max_age_ns {
            return Err(ZeroError::Stale { age_ns, max_age_ns });
        }
        self.set_zero_mm(s.position_mm);
        Ok(s.position_mm)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::slot::slot;

    fn lab() -> Lvdt {
        Lvdt {
            calibration: LvdtCalibration {
                volts_per_count: Some(10.0 / 32_000.0),
                gain_mm_per_volt: 12.5,
                offset_mm: 0.0,
            },
            range_mm: [-125.0, 125.0],
        }
    }

    #[test]
    fn counts_to_volts_to_millimetres() {
        let l = lab();
        // 16000 counts of ±32000 = 5 V = 62.5 mm on a ±10 V / ±125 mm LVDT.
        let v = l.volts(RawValue::Counts(16_000));
        assert_eq!(v, 5.0);
        assert_eq!(l.position_mm(v), 62.5);
        assert_eq!(l.position_mm(l.volts(RawValue::Counts(-32_000))), -125.0);
        assert!(l.in_range(125.0) && l.in_range(-125.0));
        assert!(!l.in_range(125.1) && !l.in_range(f64::NAN));
        // An f32 register holds volts directly.
        assert_eq!(l.volts(RawValue::Volts(-2.5)), -2.5);
        let f32_cfg = Lvdt {
            calibration: LvdtCalibration {
                volts_per_count: None,
                ..lab().calibration
            },
            ..lab()
        };
        assert!(f32_cfg.volts(RawValue::Counts(3)).is_nan());
    }

    #[test]
    fn zero_at_rest_takes_the_latest_valid_fresh_position() {
        let (mut w, r) = slot::<LvdtSample, 7>();
        let zero = LvdtZero::new(r);
        assert_eq!(zero.zero_at_rest(0, 1), Err(ZeroError::NoSample));
        let mut s = LvdtSample {
            position_mm: 3.25,
            valid: true,
            received_ns: 1_000,
            ..Default::default()
        };
        w.write(s, 1_000);
        assert_eq!(
            zero.zero_at_rest(10_000, 5_000),
            Err(ZeroError::Stale {
                age_ns: 9_000,
                max_age_ns: 5_000
            })
        );
        assert_eq!(zero.zero_at_rest(2_000, 5_000), Ok(3.25));
        assert_eq!(zero.clone().zero_mm(), 3.25, "clones share the zero");
        s.valid = false;
        s.position_mm = 200.0;
        w.write(s, 3_000);
        assert!(matches!(
            zero.zero_at_rest(3_000, 5_000),
            Err(ZeroError::Invalid { .. })
        ));
        assert_eq!(zero.zero_mm(), 3.25, "unchanged after a refusal");
    }

    #[test]
    fn sample_round_trips_through_slot_words() {
        let s = LvdtSample {
            raw: -1234.0,
            volts: -0.385_625,
            position_mm: -4.8,
            displacement_mm: -5.0,
            valid: true,
            unchanged_polls: 17,
            requested_ns: 5,
            received_ns: 9,
        };
        assert_eq!(LvdtSample::from_words(&s.to_words()), s);
    }
}
