//! IMU_DATA (id 3) and IMU_SHORT (id 44) payloads: body-frame specific force and rates
//! (X forward, Y right, Z down; a level unit at rest reads accel Z ≈ −9.8 m/s²).

use super::{LogError, LogKind, check_len, f32_at, i16_at, i32_at, u16_at, u32_at};
use crate::drivers::sbg::status::ImuStatus;

/// IMU_DATA (doc 6.3), fixed 58 bytes; deprecated by SBG in favour of IMU_SHORT.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuData {
    /// Device time, µs since power-up (wraps at 2³²).
    pub time_stamp_us: u32,
    /// IMU_STATUS.
    pub status: ImuStatus,
    /// Specific force X, m/s².
    pub accel_x_m_per_s2: f64,
    /// Specific force Y, m/s².
    pub accel_y_m_per_s2: f64,
    /// Specific force Z, m/s².
    pub accel_z_m_per_s2: f64,
    /// Rate about X, rad/s.
    pub gyro_x_rad_per_s: f64,
    /// Rate about Y, rad/s.
    pub gyro_y_rad_per_s: f64,
    /// Rate about Z, rad/s.
    pub gyro_z_rad_per_s: f64,
    /// Sensor temperature, °C.
    pub temperature_c: f64,
    /// "Delta velocity" X, m/s² (current firmware: identical to accel X).
    pub delta_vel_x_m_per_s2: f64,
    /// "Delta velocity" Y, m/s².
    pub delta_vel_y_m_per_s2: f64,
    /// "Delta velocity" Z, m/s².
    pub delta_vel_z_m_per_s2: f64,
    /// "Delta angle" X, rad/s (current firmware: identical to gyro X).
    pub delta_angle_x_rad_per_s: f64,
    /// "Delta angle" Y, rad/s.
    pub delta_angle_y_rad_per_s: f64,
    /// "Delta angle" Z, rad/s.
    pub delta_angle_z_rad_per_s: f64,
}

impl ImuData {
    /// Fixed payload length.
    pub const LEN: usize = 58;

    /// Decodes an IMU_DATA payload.
    pub fn decode(payload: &[u8]) -> Result<Self, LogError> {
        check_len(LogKind::ImuData, payload)?;
        Ok(Self::parse(payload))
    }

    /// The 13 float fields in payload order (after time stamp and status): accel XYZ,
    /// gyro XYZ, temperature, delta velocity XYZ, delta angle XYZ.
    pub fn payload_floats(&self) -> [f64; 13] {
        [
            self.accel_x_m_per_s2,
            self.accel_y_m_per_s2,
            self.accel_z_m_per_s2,
            self.gyro_x_rad_per_s,
            self.gyro_y_rad_per_s,
            self.gyro_z_rad_per_s,
            self.temperature_c,
            self.delta_vel_x_m_per_s2,
            self.delta_vel_y_m_per_s2,
            self.delta_vel_z_m_per_s2,
            self.delta_angle_x_rad_per_s,
            self.delta_angle_y_rad_per_s,
            self.delta_angle_z_rad_per_s,
        ]
    }

    pub(super) fn parse(p: &[u8]) -> Self {
        Self {
            time_stamp_us: u32_at(p, 0),
            status: ImuStatus(u16_at(p, 4)),
            accel_x_m_per_s2: f32_at(p, 6),
            accel_y_m_per_s2: f32_at(p, 10),
            accel_z_m_per_s2: f32_at(p, 14),
            gyro_x_rad_per_s: f32_at(p, 18),
            gyro_y_rad_per_s: f32_at(p, 22),
            gyro_z_rad_per_s: f32_at(p, 26),
            temperature_c: f32_at(p, 30),
            delta_vel_x_m_per_s2: f32_at(p, 34),
            delta_vel_y_m_per_s2: f32_at(p, 38),
            delta_vel_z_m_per_s2: f32_at(p, 42),
            delta_angle_x_rad_per_s: f32_at(p, 46),
            delta_angle_y_rad_per_s: f32_at(p, 50),
            delta_angle_z_rad_per_s: f32_at(p, 54),
        }
    }
}

/// IMU_SHORT (doc 6.4), fixed 32 bytes of scaled integers, converted here in f64 (an
/// i32 → f32 conversion would lose precision above 2²⁴ LSB).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuShort {
    /// Device time, µs since power-up (wraps at 2³²).
    pub time_stamp_us: u32,
    /// IMU_STATUS; bit 10 selects the gyro scale.
    pub status: ImuStatus,
    /// Specific force X, m/s².
    pub accel_x_m_per_s2: f64,
    /// Specific force Y, m/s².
    pub accel_y_m_per_s2: f64,
    /// Specific force Z, m/s².
    pub accel_z_m_per_s2: f64,
    /// Rate about X, rad/s.
    pub gyro_x_rad_per_s: f64,
    /// Rate about Y, rad/s.
    pub gyro_y_rad_per_s: f64,
    /// Rate about Z, rad/s.
    pub gyro_z_rad_per_s: f64,
    /// Sensor temperature, °C.
    pub temperature_c: f64,
}

impl ImuShort {
    /// Fixed payload length.
    pub const LEN: usize = 32;
    /// Accelerometer LSB per m/s² (2²⁰).
    pub const ACCEL_LSB_PER_M_PER_S2: f64 = 1_048_576.0;
    /// Gyro LSB per rad/s at the standard scale (2²⁶; saturates at 32 rad/s).
    pub const GYRO_LSB_PER_RAD_PER_S: f64 = 67_108_864.0;
    /// Gyro LSB per rad/s at the high scale (IMU_STATUS bit 10; ≈ 10 000 °/s full scale).
    pub const GYRO_HIGH_SCALE_LSB_PER_RAD_PER_S: f64 = 12_304_174.0;
    /// Temperature LSB per °C.
    pub const TEMPERATURE_LSB_PER_C: f64 = 256.0;

    /// Decodes an IMU_SHORT payload.
    pub fn decode(payload: &[u8]) -> Result<Self, LogError> {
        check_len(LogKind::ImuShort, payload)?;
        Ok(Self::parse(payload))
    }

    /// Gyro LSB per rad/s selected by `status`.
    pub fn gyro_lsb_per_rad_per_s(status: ImuStatus) -> f64 {
        if status.gyros_use_high_scale() {
            Self::GYRO_HIGH_SCALE_LSB_PER_RAD_PER_S
        } else {
            Self::GYRO_LSB_PER_RAD_PER_S
        }
    }

    pub(super) fn parse(p: &[u8]) -> Self {
        let status = ImuStatus(u16_at(p, 4));
        let accel = |off| f64::from(i32_at(p, off)) / Self::ACCEL_LSB_PER_M_PER_S2;
        let gyro_scale = Self::gyro_lsb_per_rad_per_s(status);
        let gyro = |off| f64::from(i32_at(p, off)) / gyro_scale;
        Self {
            time_stamp_us: u32_at(p, 0),
            status,
            accel_x_m_per_s2: accel(6),
            accel_y_m_per_s2: accel(10),
            accel_z_m_per_s2: accel(14),
            gyro_x_rad_per_s: gyro(18),
            gyro_y_rad_per_s: gyro(22),
            gyro_z_rad_per_s: gyro(26),
            temperature_c: f64::from(i16_at(p, 30)) / Self::TEMPERATURE_LSB_PER_C,
        }
    }
}
