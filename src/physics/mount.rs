//! Model inputs from a platform pose whose reference point is not the pivot O
//! (suspension-model.md section 5.3).
//!
//! The platform reports the motion of its reference point M (the {P} origin); the pendulum
//! pivot O sits at (d_y, d_z) in the platform frame. Rolling the platform about an axis
//! below O moves O sideways, and lateral pivot motion is a strong pendulum input, so this
//! transformation is part of every live model run. Only the roll plane (Y–Z) enters; pitch,
//! yaw and surge are outside the planar model.

use crate::config::SuspensionConfig;
use crate::kinematics::Pose;

use super::MountInput;

/// The pivot O in the platform frame, roll-plane components, m.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PivotOffset {
    /// Lateral coordinate d_y of O in {P} (positive left), m.
    pub d_y_m: f64,
    /// Vertical coordinate d_z of O in {P} (positive up), m.
    pub d_z_m: f64,
}

impl PivotOffset {
    /// The offset from the config's `suspension.pivot_in_platform_m` (its X is not used).
    pub fn from_config(config: &SuspensionConfig) -> Self {
        Self {
            d_y_m: config.pivot_in_platform_m[1],
            d_z_m: config.pivot_in_platform_m[2],
        }
    }
}

/// Roll-plane motion of the platform reference point M.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PlatformRollPlaneMotion {
    /// Lateral position y_M, m.
    pub sway_m: f64,
    /// Vertical position z_M, m.
    pub heave_m: f64,
    /// Platform roll φ_M, rad.
    pub roll_rad: f64,
    /// ẏ_M, m/s.
    pub sway_rate_m_per_s: f64,
    /// ż_M, m/s.
    pub heave_rate_m_per_s: f64,
    /// φ̇_M, rad/s.
    pub roll_rate_rad_per_s: f64,
}

impl PlatformRollPlaneMotion {
    /// The roll-plane part of a platform pose and its componentwise time derivative.
    pub fn from_pose(pose: &Pose, pose_rate: &Pose) -> Self {
        Self {
            sway_m: pose.sway_m,
            heave_m: pose.heave_m,
            roll_rad: pose.roll_rad,
            sway_rate_m_per_s: pose_rate.sway_m,
            heave_rate_m_per_s: pose_rate.heave_m,
            roll_rate_rad_per_s: pose_rate.roll_rad,
        }
    }
}

/// Absolute motion of the pivot O and the support frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PivotMotion {
    /// Support-frame roll φ_v, rad.
    pub roll_rad: f64,
    /// φ̇_v, rad/s.
    pub roll_rate_rad_per_s: f64,
    /// Pivot lateral position y_v, m.
    pub sway_m: f64,
    /// Pivot vertical position z_v, m.
    pub heave_m: f64,
    /// ẏ_v, m/s.
    pub sway_rate_m_per_s: f64,
    /// ż_v, m/s.
    pub heave_rate_m_per_s: f64,
}

impl PivotMotion {
    /// The part the momentum form needs.
    pub fn to_input(&self) -> MountInput {
        MountInput {
            roll_rad: self.roll_rad,
            roll_rate_rad_per_s: self.roll_rate_rad_per_s,
            sway_rate_m_per_s: self.sway_rate_m_per_s,
            heave_rate_m_per_s: self.heave_rate_m_per_s,
        }
    }
}

/// The pivot's motion for a platform whose reference point moves as `m` (section 5.3).
pub fn pivot_motion(offset: &PivotOffset, m: &PlatformRollPlaneMotion) -> PivotMotion {
    let (sin_phi, cos_phi) = m.roll_rad.sin_cos();
    let (dy, dz) = (offset.d_y_m, offset.d_z_m);
    // O − M in base axes and its rate of change under the platform's roll.
    let ry = dy * cos_phi - dz * sin_phi;
    let rz = dy * sin_phi + dz * cos_phi;
    PivotMotion {
        roll_rad: m.roll_rad,
        roll_rate_rad_per_s: m.roll_rate_rad_per_s,
        sway_m: m.sway_m + ry,
        heave_m: m.heave_m + rz,
        sway_rate_m_per_s: m.sway_rate_m_per_s - m.roll_rate_rad_per_s * rz,
        heave_rate_m_per_s: m.heave_rate_m_per_s + m.roll_rate_rad_per_s * ry,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rolling_about_a_point_below_the_pivot_swings_it_sideways() {
        let offset = PivotOffset {
            d_y_m: 0.0,
            d_z_m: 1.0,
        };
        let m = PlatformRollPlaneMotion {
            roll_rad: 0.1,
            roll_rate_rad_per_s: 0.2,
            ..Default::default()
        };
        let o = pivot_motion(&offset, &m);
        // Left side up: O moves right (−Y) and slightly down.
        assert!((o.sway_m + 0.1_f64.sin()).abs() < 1e-15);
        assert!((o.heave_m - 0.1_f64.cos()).abs() < 1e-15);
        assert!((o.sway_rate_m_per_s + 0.2 * 0.1_f64.cos()).abs() < 1e-15);
    }

    #[test]
    fn rates_are_the_time_derivatives_of_the_positions() {
        let offset = PivotOffset {
            d_y_m: 0.3,
            d_z_m: 1.2,
        };
        let motion = |t: f64| PlatformRollPlaneMotion {
            sway_m: 0.05 * (1.3 * t).sin(),
            heave_m: 0.08 * (0.7 * t).cos(),
            roll_rad: 0.09 * (0.9 * t).sin(),
            sway_rate_m_per_s: 0.05 * 1.3 * (1.3 * t).cos(),
            heave_rate_m_per_s: -0.08 * 0.7 * (0.7 * t).sin(),
            roll_rate_rad_per_s: 0.09 * 0.9 * (0.9 * t).cos(),
        };
        let (t, h) = (0.8, 1e-6);
        let o = pivot_motion(&offset, &motion(t));
        let plus = pivot_motion(&offset, &motion(t + h));
        let minus = pivot_motion(&offset, &motion(t - h));
        let dy = (plus.sway_m - minus.sway_m) / (2.0 * h);
        let dz = (plus.heave_m - minus.heave_m) / (2.0 * h);
        assert!((o.sway_rate_m_per_s - dy).abs() < 1e-9, "{dy}");
        assert!((o.heave_rate_m_per_s - dz).abs() < 1e-9, "{dz}");
        assert_eq!(o.to_input().roll_rad, motion(t).roll_rad);
    }
}
