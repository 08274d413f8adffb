//! The platform pose type shared by kinematics, signals, control and recording.

use nalgebra::{Matrix3, Vector3};

/// Platform pose: excursion of the {P} origin from neutral in {B} (metres) and Tait–Bryan
/// angles (radians) with `R = Rz(yaw)·Ry(pitch)·Rx(roll)`.
///
/// Positive roll lifts the left (+Y) side; positive pitch puts the nose (+X) down; positive
/// yaw turns the nose left.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Pose {
    /// Forward excursion, m.
    pub surge_m: f64,
    /// Leftward excursion, m.
    pub sway_m: f64,
    /// Upward excursion from the neutral height, m.
    pub heave_m: f64,
    /// Rotation about X, rad.
    pub roll_rad: f64,
    /// Rotation about Y, rad.
    pub pitch_rad: f64,
    /// Rotation about Z, rad.
    pub yaw_rad: f64,
}

impl Pose {
    /// The neutral pose.
    pub const NEUTRAL: Pose = Pose {
        surge_m: 0.0,
        sway_m: 0.0,
        heave_m: 0.0,
        roll_rad: 0.0,
        pitch_rad: 0.0,
        yaw_rad: 0.0,
    };

    /// Column names of the six DOF in files (metres and degrees), in [`Pose::to_file_units`]
    /// order.
    pub const FILE_COLUMNS: [&'static str; 6] = [
        "surge_m",
        "sway_m",
        "heave_m",
        "roll_deg",
        "pitch_deg",
        "yaw_deg",
    ];

    /// Builds a pose from file units: metres and degrees.
    pub fn from_file_units(v: [f64; 6]) -> Self {
        Self {
            surge_m: v[0],
            sway_m: v[1],
            heave_m: v[2],
            roll_rad: v[3].to_radians(),
            pitch_rad: v[4].to_radians(),
            yaw_rad: v[5].to_radians(),
        }
    }

    /// The pose in file units: metres and degrees, in [`Pose::FILE_COLUMNS`] order.
    pub fn to_file_units(&self) -> [f64; 6] {
        [
            self.surge_m,
            self.sway_m,
            self.heave_m,
            self.roll_rad.to_degrees(),
            self.pitch_rad.to_degrees(),
            self.yaw_rad.to_degrees(),
        ]
    }

    /// The pose as an SI vector (m, m, m, rad, rad, rad).
    pub fn to_array(&self) -> [f64; 6] {
        [
            self.surge_m,
            self.sway_m,
            self.heave_m,
            self.roll_rad,
            self.pitch_rad,
            self.yaw_rad,
        ]
    }

    /// Builds a pose from an SI vector (m, m, m, rad, rad, rad).
    pub fn from_array(v: [f64; 6]) -> Self {
        Self {
            surge_m: v[0],
            sway_m: v[1],
            heave_m: v[2],
            roll_rad: v[3],
            pitch_rad: v[4],
            yaw_rad: v[5],
        }
    }

    /// True when every component is finite.
    pub fn is_finite(&self) -> bool {
        self.to_array().iter().all(|v| v.is_finite())
    }

    /// Rotation matrix `platform → base`, `Rz(yaw)·Ry(pitch)·Rx(roll)`.
    pub fn rotation(&self) -> Matrix3<f64> {
        let (sr, cr) = self.roll_rad.sin_cos();
        let (sp, cp) = self.pitch_rad.sin_cos();
        let (sy, cy) = self.yaw_rad.sin_cos();
        Matrix3::new(
            cy * cp,
            cy * sp * sr - sy * cr,
            cy * sp * cr + sy * sr,
            sy * cp,
            sy * sp * sr + cy * cr,
            sy * sp * cr - cy * sr,
            -sp,
            cp * sr,
            cp * cr,
        )
    }

    /// Position of the {P} origin in {B} for a rig whose neutral height is `neutral_height_m`.
    pub fn origin_in_base(&self, neutral_height_m: f64) -> Vector3<f64> {
        Vector3::new(self.surge_m, self.sway_m, neutral_height_m + self.heave_m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotation_matches_the_normative_matrix_composition() {
        let p = Pose {
            roll_rad: 0.3,
            pitch_rad: -0.2,
            yaw_rad: 0.5,
            ..Pose::NEUTRAL
        };
        let rx = nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), 0.3);
        let ry = nalgebra::Rotation3::from_axis_angle(&Vector3::y_axis(), -0.2);
        let rz = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), 0.5);
        let expected = (rz * ry * rx).into_inner();
        assert!((p.rotation() - expected).abs().max() < 1e-15);
    }

    #[test]
    fn positive_roll_lifts_the_left_side() {
        let p = Pose {
            roll_rad: 0.1,
            ..Pose::NEUTRAL
        };
        let left = p.rotation() * Vector3::new(0.0, 1.0, 0.0);
        assert!(left.z > 0.0);
    }

    #[test]
    fn file_units_round_trip() {
        let v = [0.1, -0.2, 0.05, 5.0, -3.0, 4.0];
        let back = Pose::from_file_units(v).to_file_units();
        for (a, b) in v.iter().zip(back) {
            assert!((a - b).abs() < 1e-12);
        }
    }
}
