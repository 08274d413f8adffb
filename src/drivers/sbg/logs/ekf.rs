//! EKF_EULER (id 6), EKF_QUAT (id 7) and EKF_NAV (id 8) payloads.

use super::{LogError, LogKind, check_len, f32_at, f64_at, opt_f32_at, u32_at};
use crate::drivers::sbg::status::SolutionStatus;

/// EKF_EULER (doc 6.5): attitude as roll/pitch/yaw in SBG's frame (body X forward, Y right,
/// Z down; NED navigation frame; Z-Y-X sequence). Positive roll puts the right side down.
/// 32 bytes on firmware 2.x, 40 with the magnetic group on firmware 3.x.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EkfEuler {
    /// Device time, µs since power-up (wraps at 2³²).
    pub time_stamp_us: u32,
    /// Roll about body X, rad, [−π, π].
    pub roll_rad: f64,
    /// Pitch about body Y, rad, [−π/2, π/2].
    pub pitch_rad: f64,
    /// Yaw (true heading) about Down, rad, [−π, π], 0 = north.
    pub yaw_rad: f64,
    /// Roll accuracy, 1σ, rad.
    pub roll_acc_rad: f64,
    /// Pitch accuracy, 1σ, rad.
    pub pitch_acc_rad: f64,
    /// Yaw accuracy, 1σ, rad.
    pub yaw_acc_rad: f64,
    /// SOLUTION_STATUS; see [`SolutionStatus::roll_usable`].
    pub solution_status: SolutionStatus,
    /// Magnetic declination, rad, + east; NaN when the group is absent (payload < 40).
    pub mag_declination_rad: f64,
    /// Magnetic inclination, rad, + down; NaN when absent.
    pub mag_inclination_rad: f64,
}

impl EkfEuler {
    /// Minimum payload (firmware 2.x).
    pub const MIN_LEN: usize = 32;
    /// Payload with the magnetic group (firmware 3.x).
    pub const FULL_LEN: usize = 40;

    /// Decodes an EKF_EULER payload.
    pub fn decode(payload: &[u8]) -> Result<Self, LogError> {
        check_len(LogKind::EkfEuler, payload)?;
        Ok(Self::parse(payload))
    }

    pub(super) fn parse(p: &[u8]) -> Self {
        let end = Self::FULL_LEN;
        Self {
            time_stamp_us: u32_at(p, 0),
            roll_rad: f32_at(p, 4),
            pitch_rad: f32_at(p, 8),
            yaw_rad: f32_at(p, 12),
            roll_acc_rad: f32_at(p, 16),
            pitch_acc_rad: f32_at(p, 20),
            yaw_acc_rad: f32_at(p, 24),
            solution_status: SolutionStatus(u32_at(p, 28)),
            mag_declination_rad: opt_f32_at(p, 32, end, f64::NAN),
            mag_inclination_rad: opt_f32_at(p, 36, end, f64::NAN),
        }
    }
}

/// EKF_QUAT (doc 6.6): the same attitude as EKF_EULER as a unit quaternion, scalar first.
/// 36 bytes on firmware 2.x, 44 with the magnetic group.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EkfQuat {
    /// Device time, µs since power-up (wraps at 2³²).
    pub time_stamp_us: u32,
    /// Q0, scalar part W.
    pub q0_w: f64,
    /// Q1, X part.
    pub q1_x: f64,
    /// Q2, Y part.
    pub q2_y: f64,
    /// Q3, Z part.
    pub q3_z: f64,
    /// Roll accuracy, 1σ, rad.
    pub roll_acc_rad: f64,
    /// Pitch accuracy, 1σ, rad.
    pub pitch_acc_rad: f64,
    /// Yaw accuracy, 1σ, rad.
    pub yaw_acc_rad: f64,
    /// SOLUTION_STATUS.
    pub solution_status: SolutionStatus,
    /// Magnetic declination, rad, + east; NaN when the group is absent (payload < 44).
    pub mag_declination_rad: f64,
    /// Magnetic inclination, rad, + down; NaN when absent.
    pub mag_inclination_rad: f64,
}

impl EkfQuat {
    /// Minimum payload (firmware 2.x).
    pub const MIN_LEN: usize = 36;
    /// Payload with the magnetic group (firmware 3.x).
    pub const FULL_LEN: usize = 44;

    /// Decodes an EKF_QUAT payload.
    pub fn decode(payload: &[u8]) -> Result<Self, LogError> {
        check_len(LogKind::EkfQuat, payload)?;
        Ok(Self::parse(payload))
    }

    pub(super) fn parse(p: &[u8]) -> Self {
        let end = Self::FULL_LEN;
        Self {
            time_stamp_us: u32_at(p, 0),
            q0_w: f32_at(p, 4),
            q1_x: f32_at(p, 8),
            q2_y: f32_at(p, 12),
            q3_z: f32_at(p, 16),
            roll_acc_rad: f32_at(p, 20),
            pitch_acc_rad: f32_at(p, 24),
            yaw_acc_rad: f32_at(p, 28),
            solution_status: SolutionStatus(u32_at(p, 32)),
            mag_declination_rad: opt_f32_at(p, 36, end, f64::NAN),
            mag_inclination_rad: opt_f32_at(p, 40, end, f64::NAN),
        }
    }

    /// Roll, pitch, yaw in rad by the standard Z-Y-X relation (the EKF_EULER angles). The
    /// quaternion is normalised first; pitch is clamped at ±π/2 against rounding.
    pub fn roll_pitch_yaw_rad(&self) -> (f64, f64, f64) {
        let (w, x, y, z) = (self.q0_w, self.q1_x, self.q2_y, self.q3_z);
        let n2 = w * w + x * x + y * y + z * z;
        let s = if n2 > 0.0 { 2.0 / n2 } else { 0.0 };
        let roll = (s * (w * x + y * z)).atan2(1.0 - s * (x * x + y * y));
        let pitch = (s * (w * y - z * x)).clamp(-1.0, 1.0).asin();
        let yaw = (s * (w * z + x * y)).atan2(1.0 - s * (y * y + z * z));
        (roll, pitch, yaw)
    }
}

/// EKF_NAV (doc 6.7): velocity (NED) and position. Fixed 72 bytes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EkfNav {
    /// Device time, µs since power-up (wraps at 2³²).
    pub time_stamp_us: u32,
    /// Velocity north, m/s.
    pub velocity_n_m_per_s: f64,
    /// Velocity east, m/s.
    pub velocity_e_m_per_s: f64,
    /// Velocity down, m/s.
    pub velocity_d_m_per_s: f64,
    /// Velocity north accuracy, 1σ, m/s.
    pub velocity_n_acc_m_per_s: f64,
    /// Velocity east accuracy, 1σ, m/s.
    pub velocity_e_acc_m_per_s: f64,
    /// Velocity down accuracy, 1σ, m/s.
    pub velocity_d_acc_m_per_s: f64,
    /// Latitude, degrees, + north.
    pub latitude_deg: f64,
    /// Longitude, degrees, + east.
    pub longitude_deg: f64,
    /// Altitude above mean sea level, m, + up.
    pub altitude_m: f64,
    /// Geoid undulation, m (ellipsoidal height = altitude + undulation).
    pub undulation_m: f64,
    /// Latitude accuracy, 1σ, m.
    pub latitude_acc_m: f64,
    /// Longitude accuracy, 1σ, m.
    pub longitude_acc_m: f64,
    /// Altitude accuracy, 1σ, m.
    pub altitude_acc_m: f64,
    /// SOLUTION_STATUS.
    pub solution_status: SolutionStatus,
}

impl EkfNav {
    /// Fixed payload length.
    pub const LEN: usize = 72;

    /// Decodes an EKF_NAV payload.
    pub fn decode(payload: &[u8]) -> Result<Self, LogError> {
        check_len(LogKind::EkfNav, payload)?;
        Ok(Self::parse(payload))
    }

    pub(super) fn parse(p: &[u8]) -> Self {
        Self {
            time_stamp_us: u32_at(p, 0),
            velocity_n_m_per_s: f32_at(p, 4),
            velocity_e_m_per_s: f32_at(p, 8),
            velocity_d_m_per_s: f32_at(p, 12),
            velocity_n_acc_m_per_s: f32_at(p, 16),
            velocity_e_acc_m_per_s: f32_at(p, 20),
            velocity_d_acc_m_per_s: f32_at(p, 24),
            latitude_deg: f64_at(p, 28),
            longitude_deg: f64_at(p, 36),
            altitude_m: f64_at(p, 44),
            undulation_m: f32_at(p, 52),
            latitude_acc_m: f32_at(p, 56),
            longitude_acc_m: f32_at(p, 60),
            altitude_acc_m: f32_at(p, 64),
            solution_status: SolutionStatus(u32_at(p, 68)),
        }
    }
}
