//! The IMU's mounting on the boom: SBG attitude and vectors (sensor body x forward, y right,
//! z down; NED) to the boom frame (x forward, y left, z up; Z-up world), and back for the
//! emulator.
//!
//! With `M` the sensor-from-boom rotation (its columns are the boom axes in sensor
//! coordinates, from the configured signed axes) and `D = diag(1, −1, −1)` the NED → Z-up
//! world change (x north, y west, z up):
//!
//! `R_world_from_boom = D · R_ned_from_sensor · M`, vectors `v_boom = Mᵀ · v_sensor`.
//!
//! Both rotations use the Z-Y-X sequence `R = Rz(yaw)·Ry(pitch)·Rx(roll)`. The configured
//! zero offsets are then subtracted angle by angle (they are small levelling corrections),
//! with roll and yaw wrapped into (−π, π]. For the standard mounting (`+x`, `-y`) this is
//! the facts sheet's rule: roll kept, pitch and yaw negated. Allocation-free.

use nalgebra::{Matrix3, Rotation3, Vector3};

use crate::config::ImuMounting;

/// Precomputed mounting transform.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mounting {
    sensor_from_boom: Matrix3<f64>,
    /// Sensor axis index (0..3) along boom x, y, z: which accuracy belongs to which angle.
    axis_of_boom: [usize; 3],
    zero_offset_rad: [f64; 3],
}

/// NED → Z-up world (x north, y west, z up): its own inverse.
fn ned_to_zup() -> Matrix3<f64> {
    Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, -1.0))
}

/// Wraps an angle into (−π, π].
fn wrap_pi(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let w = (a + PI).rem_euclid(TAU) - PI;
    if w <= -PI { w + TAU } else { w }
}

impl Mounting {
    /// From the validated config (boom x and y axes perpendicular, so `M` is a rotation).
    pub fn new(m: &ImuMounting) -> Self {
        let x = Vector3::from(m.boom_x_in_sensor.unit_in_sensor());
        let y = Vector3::from(m.boom_y_in_sensor.unit_in_sensor());
        let z = x.cross(&y);
        let z_index = z.iamax();
        Self {
            sensor_from_boom: Matrix3::from_columns(&[x, y, z]),
            axis_of_boom: [
                usize::from(m.boom_x_in_sensor.index.min(2)),
                usize::from(m.boom_y_in_sensor.index.min(2)),
                z_index,
            ],
            zero_offset_rad: m.zero_offset_rad,
        }
    }

    /// Boom (roll, pitch, yaw), rad, zero offsets removed, from SBG's Euler angles.
    pub fn boom_attitude(
        &self,
        sbg_roll_rad: f64,
        sbg_pitch_rad: f64,
        sbg_yaw_rad: f64,
    ) -> [f64; 3] {
        let d = ned_to_zup();
        let r_sensor =
            Rotation3::from_euler_angles(sbg_roll_rad, sbg_pitch_rad, sbg_yaw_rad).into_inner();
        let r_boom = Rotation3::from_matrix_unchecked(d * r_sensor * self.sensor_from_boom);
        let (roll, pitch, yaw) = r_boom.euler_angles();
        let z = self.zero_offset_rad;
        [wrap_pi(roll - z[0]), pitch - z[1], wrap_pi(yaw - z[2])]
    }

    /// The inverse of [`Self::boom_attitude`]: SBG Euler angles that a sensor mounted like
    /// this reports for boom attitude (roll, pitch, yaw), rad.
    pub fn sensor_attitude(&self, boom_rpy_rad: [f64; 3]) -> [f64; 3] {
        let z = self.zero_offset_rad;
        let r_boom = Rotation3::from_euler_angles(
            boom_rpy_rad[0] + z[0],
            boom_rpy_rad[1] + z[1],
            boom_rpy_rad[2] + z[2],
        )
        .into_inner();
        let d = ned_to_zup();
        let r_sensor =
            Rotation3::from_matrix_unchecked(d * r_boom * self.sensor_from_boom.transpose());
        let (roll, pitch, yaw) = r_sensor.euler_angles();
        [roll, pitch, yaw]
    }

    /// A body-fixed vector (rate, acceleration) from sensor to boom axes.
    pub fn boom_vector(&self, v_sensor: [f64; 3]) -> [f64; 3] {
        let v = self.sensor_from_boom.transpose() * Vector3::from(v_sensor);
        [v.x, v.y, v.z]
    }

    /// A body-fixed vector from boom to sensor axes.
    pub fn sensor_vector(&self, v_boom: [f64; 3]) -> [f64; 3] {
        let v = self.sensor_from_boom * Vector3::from(v_boom);
        [v.x, v.y, v.z]
    }

    /// Index (0 = x, 1 = y, 2 = z) of the sensor axis along boom x, y and z.
    pub fn sensor_axis_of_boom(&self) -> [usize; 3] {
        self.axis_of_boom
    }

    /// Per-angle accuracies (1σ) of the boom's roll, pitch, yaw from SBG's roll, pitch,
    /// yaw accuracies: each boom angle takes the accuracy of the sensor axis along it
    /// (exact for the axis permutations, to first order in the angles).
    pub fn boom_accuracies(&self, sbg_acc_rad: [f64; 3]) -> [f64; 3] {
        self.axis_of_boom.map(|i| sbg_acc_rad[i])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::SensorAxis;

    fn axis(name: &str) -> SensorAxis {
        SensorAxis::from_name(name).unwrap()
    }

    fn mounting(x: &str, y: &str, zero_deg: [f64; 3]) -> Mounting {
        Mounting::new(&ImuMounting {
            boom_x_in_sensor: axis(x),
            boom_y_in_sensor: axis(y),
            zero_offset_rad: zero_deg.map(f64::to_radians),
        })
    }

    fn close(a: [f64; 3], b: [f64; 3]) -> bool {
        a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12)
    }

    #[test]
    fn standard_mounting_keeps_roll_and_negates_pitch_and_yaw() {
        let m = Mounting::new(&ImuMounting::STANDARD);
        let got = m.boom_attitude(0.1, -0.02, 1.5);
        assert!(close(got, [0.1, 0.02, -1.5]), "{got:?}");
        // Heave-like vectors: sensor z down is boom z up.
        assert!(close(m.boom_vector([0.5, 0.25, 2.0]), [0.5, -0.25, -2.0]));
        assert_eq!(m.boom_accuracies([1.0, 2.0, 3.0]), [1.0, 2.0, 3.0]);
    }

    #[test]
    fn sensor_turned_90_degrees_reads_boom_roll_as_its_pitch() {
        // Sensor x along the boom's left (y), sensor y along boom forward (x), z down.
        let m = mounting("+y", "+x", [0.0; 3]);
        // Pure boom roll of 3° (left side up) tilts the sensor's nose (its x, the boom's
        // left) up: sensor pitch +3°, at a sensor heading of −90° from the boom's.
        let s = m.sensor_attitude([3f64.to_radians(), 0.0, 0.0]);
        assert!(
            close(s, [0.0, 3f64.to_radians(), (-90f64).to_radians()]),
            "{s:?}"
        );
        // ... and back.
        let b = m.boom_attitude(s[0], s[1], s[2]);
        assert!(close(b, [3f64.to_radians(), 0.0, 0.0]), "{b:?}");
        // Rates: boom roll rate is the sensor's y rate.
        assert!(close(m.boom_vector([0.0, 0.7, 0.0]), [0.7, 0.0, 0.0]));
        assert_eq!(m.boom_accuracies([1.0, 2.0, 3.0]), [2.0, 1.0, 3.0]);
    }

    #[test]
    fn round_trip_for_every_proper_mounting() {
        let names = ["+x", "-x", "+y", "-y", "+z", "-z"];
        let boom = [0.2, -0.3, 2.5];
        let mut n = 0;
        for x in names {
            for y in names {
                if axis(x).index == axis(y).index {
                    continue;
                }
                let m = mounting(x, y, [1.0, -0.5, 10.0]);
                let s = m.sensor_attitude(boom);
                let b = m.boom_attitude(s[0], s[1], s[2]);
                assert!(close(b, boom), "{x} {y}: {b:?}");
                let v = [0.1, 0.2, 0.3];
                assert!(close(m.boom_vector(m.sensor_vector(v)), v));
                n += 1;
            }
        }
        assert_eq!(n, 24, "the 24 rotations of the cube");
    }

    #[test]
    fn zero_offset_is_subtracted_and_yaw_wraps() {
        let m = mounting("+x", "-y", [0.5, -0.25, 179.0]);
        let b = m.boom_attitude(
            0.5f64.to_radians(),
            0.25f64.to_radians(),
            179f64.to_radians(),
        );
        // SBG yaw 179° is boom yaw −179°, minus the 179° offset: −358° → +2°.
        assert!(close(b, [0.0, 0.0, 2f64.to_radians()]), "{b:?}");
    }
}
