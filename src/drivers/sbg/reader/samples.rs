//! The samples the IMU reader publishes, in the boom frame (x forward, y left, z up), and
//! their latest-value-slot word layouts.

use crate::drivers::sbg::frame::Counters;
use crate::drivers::sbg::status::{ImuStatus, ShipMotionStatus, SolutionStatus};
use crate::slot::{SlotValue, pack_flags, unpack_flags};

/// Largest [`AttitudeSample::unchanged_samples`] (31 bits in the slot word).
pub const MAX_UNCHANGED: u32 = (1 << 31) - 1;

/// Boom attitude from one EKF_EULER log, mounting applied.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AttitudeSample {
    /// Boom roll θ, rad (positive = left side up), zero offset removed.
    pub roll_rad: f64,
    /// Boom pitch, rad (positive = nose down in the Z-up convention), zero offset removed.
    pub pitch_rad: f64,
    /// Boom yaw, rad (positive = counter-clockwise seen from above), zero offset removed.
    pub yaw_rad: f64,
    /// Roll accuracy, 1σ, rad.
    pub roll_acc_rad: f64,
    /// Pitch accuracy, 1σ, rad.
    pub pitch_acc_rad: f64,
    /// Yaw accuracy, 1σ, rad.
    pub yaw_acc_rad: f64,
    /// The EKF's SOLUTION_STATUS word as received.
    pub solution_status: SolutionStatus,
    /// `solution_status.roll_usable()`: mode ≥ vertical gyro and ATTITUDE_VALID. A sample
    /// with `false` must not be compared against the model.
    pub roll_usable: bool,
    /// Consecutive earlier EKF_EULER logs with exactly the same roll, pitch and yaw (0 when
    /// any changed; saturates at 2³¹ − 1). A live EKF's output moves in its last bits;
    /// the supervisor flags a stuck IMU when this exceeds its threshold.
    pub unchanged_samples: u32,
    /// Device time, µs since power-up, unwrapped past the 71.6 min wrap of the u32 stamp.
    pub device_time_us: u64,
    /// Host time the bytes completing the frame were read, ns (the reader's time source).
    pub received_ns: u64,
}

impl SlotValue<9> for AttitudeSample {
    fn to_words(&self) -> [u64; 9] {
        [
            self.roll_rad.to_bits(),
            self.pitch_rad.to_bits(),
            self.yaw_rad.to_bits(),
            self.roll_acc_rad.to_bits(),
            self.pitch_acc_rad.to_bits(),
            self.yaw_acc_rad.to_bits(),
            u64::from(self.solution_status.0)
                | pack_flags([self.roll_usable]) << 32
                | u64::from(self.unchanged_samples.min(MAX_UNCHANGED)) << 33,
            self.device_time_us,
            self.received_ns,
        ]
    }

    fn from_words(w: &[u64; 9]) -> Self {
        let [roll_usable] = unpack_flags(w[6] >> 32);
        Self {
            roll_rad: f64::from_bits(w[0]),
            pitch_rad: f64::from_bits(w[1]),
            yaw_rad: f64::from_bits(w[2]),
            roll_acc_rad: f64::from_bits(w[3]),
            pitch_acc_rad: f64::from_bits(w[4]),
            yaw_acc_rad: f64::from_bits(w[5]),
            solution_status: SolutionStatus(w[6] as u32),
            roll_usable,
            unchanged_samples: (w[6] >> 33) as u32,
            device_time_us: w[7],
            received_ns: w[8],
        }
    }
}

/// Which IMU log a [`RatesSample`] came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RatesSource {
    /// IMU_SHORT (id 44), fixed-point.
    #[default]
    ImuShort,
    /// IMU_DATA (id 3), f32.
    ImuData,
}

/// Body rates and specific force from one IMU_SHORT or IMU_DATA log, in boom axes.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RatesSample {
    /// Angular rate about boom x, y, z, rad/s (x = roll rate).
    pub gyro_rad_per_s: [f64; 3],
    /// Specific force along boom x, y, z, m/s² (≈ +9.81 on z at rest, Z up).
    pub accel_m_per_s2: [f64; 3],
    /// IMU_STATUS as received.
    pub imu_status: ImuStatus,
    /// `imu_status.all_ok()`: every sensor self-test passed and in range.
    pub valid: bool,
    /// Source log.
    pub source: RatesSource,
    /// Device time, µs, unwrapped.
    pub device_time_us: u64,
    /// Host receive time, ns.
    pub received_ns: u64,
}

impl SlotValue<9> for RatesSample {
    fn to_words(&self) -> [u64; 9] {
        let g = self.gyro_rad_per_s.map(f64::to_bits);
        let a = self.accel_m_per_s2.map(f64::to_bits);
        let source = matches!(self.source, RatesSource::ImuData);
        [
            g[0],
            g[1],
            g[2],
            a[0],
            a[1],
            a[2],
            u64::from(self.imu_status.0) | pack_flags([self.valid, source]) << 16,
            self.device_time_us,
            self.received_ns,
        ]
    }

    fn from_words(w: &[u64; 9]) -> Self {
        let [valid, imu_data] = unpack_flags(w[6] >> 16);
        Self {
            gyro_rad_per_s: [w[0], w[1], w[2]].map(f64::from_bits),
            accel_m_per_s2: [w[3], w[4], w[5]].map(f64::from_bits),
            imu_status: ImuStatus(w[6] as u16),
            valid,
            source: if imu_data {
                RatesSource::ImuData
            } else {
                RatesSource::ImuShort
            },
            device_time_us: w[7],
            received_ns: w[8],
        }
    }
}

/// Real-time heave from one SHIP_MOTION log, Z up (SBG's down-positive values negated).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct HeaveSample {
    /// Heave, m, positive up.
    pub heave_up_m: f64,
    /// Vertical velocity, m/s, positive up.
    pub velocity_up_m_per_s: f64,
    /// Vertical acceleration, m/s², positive up.
    pub accel_up_m_per_s2: f64,
    /// SHIP_MOTION STATUS as received.
    pub status: ShipMotionStatus,
    /// `status.heave_valid()`.
    pub valid: bool,
    /// Device time, µs, unwrapped.
    pub device_time_us: u64,
    /// Host receive time, ns.
    pub received_ns: u64,
}

impl SlotValue<6> for HeaveSample {
    fn to_words(&self) -> [u64; 6] {
        [
            self.heave_up_m.to_bits(),
            self.velocity_up_m_per_s.to_bits(),
            self.accel_up_m_per_s2.to_bits(),
            u64::from(self.status.0) | pack_flags([self.valid]) << 16,
            self.device_time_us,
            self.received_ns,
        ]
    }

    fn from_words(w: &[u64; 6]) -> Self {
        let [valid] = unpack_flags(w[3] >> 16);
        Self {
            heave_up_m: f64::from_bits(w[0]),
            velocity_up_m_per_s: f64::from_bits(w[1]),
            accel_up_m_per_s2: f64::from_bits(w[2]),
            status: ShipMotionStatus(w[3] as u16),
            valid,
            device_time_us: w[4],
            received_ns: w[5],
        }
    }
}

impl SlotValue<12> for Counters {
    fn to_words(&self) -> [u64; 12] {
        [
            self.bytes_received,
            self.frames_accepted,
            self.extended_frames,
            self.crc_errors,
            self.bad_end_bytes,
            self.bad_lengths,
            self.bad_pages,
            self.truncated_frames,
            self.bytes_discarded,
            self.resyncs,
            self.unknown_messages,
            self.log_rejections,
        ]
    }

    fn from_words(w: &[u64; 12]) -> Self {
        Self {
            bytes_received: w[0],
            frames_accepted: w[1],
            extended_frames: w[2],
            crc_errors: w[3],
            bad_end_bytes: w[4],
            bad_lengths: w[5],
            bad_pages: w[6],
            truncated_frames: w[7],
            bytes_discarded: w[8],
            resyncs: w[9],
            unknown_messages: w[10],
            log_rejections: w[11],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn samples_round_trip_through_slot_words() {
        let a = AttitudeSample {
            roll_rad: 0.1,
            pitch_rad: -0.2,
            yaw_rad: 3.0,
            roll_acc_rad: 1e-3,
            pitch_acc_rad: 2e-3,
            yaw_acc_rad: f64::INFINITY,
            solution_status: SolutionStatus(0xFFFF_FFFF),
            roll_usable: true,
            unchanged_samples: MAX_UNCHANGED,
            device_time_us: 1 << 40,
            received_ns: 77,
        };
        assert_eq!(AttitudeSample::from_words(&a.to_words()), a);
        let r = RatesSample {
            gyro_rad_per_s: [0.1, -0.2, 0.3],
            accel_m_per_s2: [0.0, 0.5, 9.81],
            imu_status: ImuStatus(0xFFFF),
            valid: false,
            source: RatesSource::ImuData,
            device_time_us: 5,
            received_ns: 6,
        };
        assert_eq!(RatesSample::from_words(&r.to_words()), r);
        let h = HeaveSample {
            heave_up_m: -0.05,
            velocity_up_m_per_s: 0.1,
            accel_up_m_per_s2: -0.2,
            status: ShipMotionStatus(0xFFFF),
            valid: true,
            device_time_us: 9,
            received_ns: 10,
        };
        assert_eq!(HeaveSample::from_words(&h.to_words()), h);
        let c = Counters {
            bytes_received: 1,
            frames_accepted: 2,
            extended_frames: 3,
            crc_errors: 4,
            bad_end_bytes: 5,
            bad_lengths: 6,
            bad_pages: 7,
            truncated_frames: 8,
            bytes_discarded: 9,
            resyncs: 10,
            unknown_messages: 11,
            log_rejections: 12,
        };
        assert_eq!(Counters::from_words(&c.to_words()), c);
    }
}
