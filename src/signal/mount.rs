//! The suspension pivot's motion along a prepared trajectory: what the embedded boom model
//! takes as input when a drive signal is simulated offline (`rigctl model simulate SPEC`).

use nalgebra::Vector3;

use super::trajectory::Trajectory;
use crate::physics::{MountSeries, PhysicsError};

/// The motion of the pendulum pivot O, fixed at `pivot_in_platform_m` in {P}, as the platform
/// follows `trajectory`: support-frame roll = platform roll, and the pivot's lateral and
/// vertical excursion from its neutral position in {B}. The model is planar (roll plane), so
/// pitch and yaw enter only through how they move the pivot.
pub fn pivot_motion(
    trajectory: &Trajectory,
    pivot_in_platform_m: [f64; 3],
    source_name: &str,
) -> Result<MountSeries, PhysicsError> {
    let c = Vector3::from(pivot_in_platform_m);
    let n = trajectory.len();
    let (mut roll, mut sway, mut heave) = (
        Vec::with_capacity(n),
        Vec::with_capacity(n),
        Vec::with_capacity(n),
    );
    for k in 0..n {
        let pose = trajectory.pose_at(k);
        // Excursion of O from neutral: (surge, sway, heave) + R·c − c.
        let o = Vector3::new(pose.surge_m, pose.sway_m, pose.heave_m) + pose.rotation() * c - c;
        roll.push(pose.roll_rad);
        sway.push(o.y);
        heave.push(o.z);
    }
    MountSeries::from_samples(
        source_name,
        0.0,
        1.0 / trajectory.rate_hz,
        roll,
        sway,
        heave,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::Pose;
    use crate::signal::trajectory::origin_pose;

    fn trajectory(poses: &[Pose], rate_hz: f64) -> Trajectory {
        let mut dof: [Vec<f64>; 6] = Default::default();
        for p in poses {
            for (col, v) in dof.iter_mut().zip(p.to_array()) {
                col.push(v);
            }
        }
        Trajectory {
            rate_hz,
            time_s: (0..poses.len()).map(|k| k as f64 / rate_hz).collect(),
            dof,
            driven: [true; 6],
        }
    }

    #[test]
    fn rolling_about_the_pivot_leaves_the_pivot_in_place() {
        let pivot = [0.0, 0.0, 1.0];
        let poses: Vec<Pose> = (0..50)
            .map(|k| {
                origin_pose(
                    &Vector3::from(pivot),
                    [0.0; 3],
                    [0.002 * k as f64, 0.0, 0.0],
                )
            })
            .collect();
        let m = pivot_motion(&trajectory(&poses, 500.0), pivot, "t").unwrap();
        for k in 0..poses.len() {
            assert!((m.roll_rad[k] - 0.002 * k as f64).abs() < 1e-15);
            assert!(m.sway_m[k].abs() < 1e-12 && m.heave_m[k].abs() < 1e-12);
        }
    }

    #[test]
    fn rolling_about_the_platform_origin_swings_a_raised_pivot_sideways() {
        // Positive roll lifts the left side: a pivot 1 m above the joint plane moves right
        // (−Y) by sin(roll) and down by 1 − cos(roll).
        let roll = 0.05_f64;
        let rolled = Pose {
            roll_rad: roll,
            ..Pose::NEUTRAL
        };
        let poses = [Pose::NEUTRAL, rolled, rolled];
        let m = pivot_motion(&trajectory(&poses, 500.0), [0.0, 0.0, 1.0], "t");
        let m = m.unwrap();
        assert!((m.sway_m[1] + roll.sin()).abs() < 1e-15);
        assert!((m.heave_m[1] - (roll.cos() - 1.0)).abs() < 1e-15);
        assert_eq!(m.dt_s, 1.0 / 500.0);
    }
}
