//! SHIP_MOTION (id 9) and SHIP_MOTION_HP (id 32) payloads, same layout.

use super::{LogError, LogKind, check_len, f32_at, opt_f32_at, u16_at, u32_at};
use crate::drivers::sbg::status::ShipMotionStatus;

/// SHIP_MOTION / SHIP_MOTION_HP (doc 6.8). Signs are SBG's, as on the wire: surge + forward,
/// sway + right, **heave + down**, accel and velocity Z + down. Convert to the rig's Z-up
/// frame by negating heave (and the Y/Z channels). An ELLIPSE fills only heave period,
/// heave, accel Z and velocity Z; the rest are 0. 32 bytes before protocol 1.2, else 46.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShipMotion {
    /// Device time, µs (for SHIP_MOTION_HP: the time of validity, ≈ 150 s in the past).
    pub time_stamp_us: u32,
    /// Main heave period, s.
    pub heave_period_s: f64,
    /// Surge, m, + forward.
    pub surge_m: f64,
    /// Sway, m, + right (starboard).
    pub sway_m: f64,
    /// Heave at the configured monitoring point, m, **+ down** (SBG's sign).
    pub heave_m: f64,
    /// Acceleration X, m/s², + forward.
    pub accel_x_m_per_s2: f64,
    /// Acceleration Y, m/s², + right.
    pub accel_y_m_per_s2: f64,
    /// Acceleration Z, m/s², + down.
    pub accel_z_m_per_s2: f64,
    /// Velocity X, m/s; 0 when the velocity/status group is absent (payload < 46).
    pub vel_x_m_per_s: f64,
    /// Velocity Y, m/s; 0 when absent.
    pub vel_y_m_per_s: f64,
    /// Velocity Z, m/s, + down; 0 when absent.
    pub vel_z_m_per_s: f64,
    /// STATUS (u16 at offset 44, doc errata); 0 when absent, so heave reads as not valid.
    pub status: ShipMotionStatus,
}

impl ShipMotion {
    /// Minimum payload (protocol < 1.2).
    pub const MIN_LEN: usize = 32;
    /// Payload with velocity and status.
    pub const FULL_LEN: usize = 46;

    /// Decodes a SHIP_MOTION (or SHIP_MOTION_HP) payload; errors name SHIP_MOTION.
    pub fn decode(payload: &[u8]) -> Result<Self, LogError> {
        check_len(LogKind::ShipMotion, payload)?;
        Ok(Self::parse(payload))
    }

    pub(super) fn parse(p: &[u8]) -> Self {
        let end = Self::FULL_LEN;
        Self {
            time_stamp_us: u32_at(p, 0),
            heave_period_s: f32_at(p, 4),
            surge_m: f32_at(p, 8),
            sway_m: f32_at(p, 12),
            heave_m: f32_at(p, 16),
            accel_x_m_per_s2: f32_at(p, 20),
            accel_y_m_per_s2: f32_at(p, 24),
            accel_z_m_per_s2: f32_at(p, 28),
            vel_x_m_per_s: opt_f32_at(p, 32, end, 0.0),
            vel_y_m_per_s: opt_f32_at(p, 36, end, 0.0),
            vel_z_m_per_s: opt_f32_at(p, 40, end, 0.0),
            status: ShipMotionStatus(if p.len() >= end { u16_at(p, 44) } else { 0 }),
        }
    }
}
