//! Leg length ⇄ encoder counts, per leg (doc section 12):
//! `counts = offset_counts + direction · counts_per_m · (length_m − leg_min_length_m)`.

use crate::config::LegDrive;

/// One leg's scaling, built from its [`LegDrive`] and the shortest leg length.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegScaling {
    counts_per_m: f64,
    offset_counts: f64,
    direction: f64,
    leg_min_length_m: f64,
}

/// A length that has no INTEGER32 count.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum ScalingError {
    /// NaN or infinite length.
    #[error("leg length {length_m} m is not a finite number")]
    NotFinite {
        /// The length given.
        length_m: f64,
    },
    /// The count falls outside the INTEGER32 range of 0x607A.
    #[error("leg length {length_m} m gives {counts} counts, outside the INTEGER32 range")]
    OutOfRange {
        /// The length given.
        length_m: f64,
        /// The unrepresentable count.
        counts: f64,
    },
}

impl LegScaling {
    /// The scaling of `leg` for a rig whose shortest leg is `leg_min_length_m`.
    pub fn new(leg: &LegDrive, leg_min_length_m: f64) -> Self {
        Self {
            counts_per_m: leg.counts_per_m,
            offset_counts: leg.offset_counts as f64,
            direction: if leg.direction < 0 { -1.0 } else { 1.0 },
            leg_min_length_m,
        }
    }

    /// Counts for a leg length, rounded to the nearest count. Allocation-free.
    pub fn counts_from_length_m(&self, length_m: f64) -> Result<i32, ScalingError> {
        if !length_m.is_finite() {
            return Err(ScalingError::NotFinite { length_m });
        }
        let counts = (self.offset_counts
            + self.direction * self.counts_per_m * (length_m - self.leg_min_length_m))
            .round();
        if counts < f64::from(i32::MIN) || counts > f64::from(i32::MAX) {
            return Err(ScalingError::OutOfRange { length_m, counts });
        }
        Ok(counts as i32)
    }

    /// Leg length for a count.
    pub fn length_m_from_counts(&self, counts: i32) -> f64 {
        self.leg_min_length_m
            + (f64::from(counts) - self.offset_counts) / (self.direction * self.counts_per_m)
    }

    /// A length difference in counts (no offset), e.g. a following-error window.
    pub fn counts_from_distance_m(&self, distance_m: f64) -> f64 {
        distance_m * self.counts_per_m
    }

    /// A count difference as metres (positive for either direction), e.g. following error.
    pub fn distance_m_from_counts(&self, counts: f64) -> f64 {
        counts / self.counts_per_m
    }

    /// A count rate as a leg velocity, m/s (sign follows the leg, not the encoder).
    pub fn velocity_m_per_s_from_counts(&self, counts_per_s: f64) -> f64 {
        counts_per_s / (self.direction * self.counts_per_m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn leg(counts_per_m: f64, offset_counts: i64, direction: i8) -> LegDrive {
        LegDrive {
            node_id: 1,
            counts_per_m,
            offset_counts,
            direction,
        }
    }

    #[test]
    fn lab_scaling_17_bit_5_mm_lead() {
        // 26 214.4 counts/mm; 1.70 m is 0.30 m above the 1.40 m minimum.
        let s = LegScaling::new(&leg(26_214_400.0, 0, 1), 1.40);
        assert_eq!(s.counts_from_length_m(1.40), Ok(0));
        assert_eq!(s.counts_from_length_m(1.70), Ok(7_864_320));
        assert_eq!(s.counts_from_length_m(2.00), Ok(15_728_640));
        assert!((s.length_m_from_counts(7_864_320) - 1.70).abs() < 1e-12);
    }

    #[test]
    fn negative_direction_and_offset() {
        let s = LegScaling::new(&leg(1_000_000.0, 500_000, -1), 1.40);
        assert_eq!(s.counts_from_length_m(1.40), Ok(500_000));
        assert_eq!(s.counts_from_length_m(1.50), Ok(400_000));
        assert_eq!(s.counts_from_length_m(1.90), Ok(0));
        assert!((s.length_m_from_counts(400_000) - 1.50).abs() < 1e-12);
        assert!((s.velocity_m_per_s_from_counts(-1_000_000.0) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn out_of_range_and_non_finite_lengths_are_refused() {
        let s = LegScaling::new(&leg(209_715_200.0, 0, 1), 1.40);
        assert!(matches!(
            s.counts_from_length_m(f64::NAN),
            Err(ScalingError::NotFinite { .. })
        ));
        // ±2^31 counts at 209 715 counts/mm is ±10.2 m.
        assert!(s.counts_from_length_m(1.40 + 10.0).is_ok());
        assert!(matches!(
            s.counts_from_length_m(1.40 + 10.5),
            Err(ScalingError::OutOfRange { .. })
        ));
    }
}
