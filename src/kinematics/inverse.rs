//! Closed-form inverse kinematics: `d_i = p + R a_i − b_i`, `L_i = |d_i|`, `u_i = d_i / L_i`.

use nalgebra::{Matrix3, Vector3};

use super::{Hexapod, LEGS, LegLengths, Pose};

/// Everything IK computes for one pose, for the Jacobians and the limit checks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegSolution {
    /// Leg lengths L_i, joint centre to joint centre, m.
    pub lengths_m: LegLengths,
    /// Unit leg vectors u_i in {B}, from the base joint towards the platform joint.
    pub unit_legs_in_base: [Vector3<f64>; LEGS],
    /// Platform joint centres `p + R a_i` in {B}, m.
    pub platform_joints_in_base_m: [Vector3<f64>; LEGS],
    /// Rotation R mapping {P} coordinates into {B}.
    pub platform_to_base: Matrix3<f64>,
    /// Position p of the {P} origin in {B}, m.
    pub origin_in_base_m: Vector3<f64>,
}

impl Hexapod {
    /// Leg lengths for `pose`, m. Always defined; about 20 flops per leg plus three `sin_cos`.
    #[inline]
    pub fn inverse(&self, pose: &Pose) -> LegLengths {
        let r = pose.rotation();
        let p = pose.origin_in_base(self.neutral_height_m);
        let mut lengths = [0.0; LEGS];
        for (i, l) in lengths.iter_mut().enumerate() {
            *l = (p + r * self.platform_m[i] - self.base_m[i]).norm();
        }
        lengths
    }

    /// Leg lengths plus unit leg vectors, platform joints in {B}, R and p for `pose`.
    ///
    /// A zero-length leg (only possible far outside any real workspace) has a non-finite unit
    /// vector; the checks and FK treat non-finite values as failures.
    #[inline]
    pub fn inverse_full(&self, pose: &Pose) -> LegSolution {
        let r = pose.rotation();
        let p = pose.origin_in_base(self.neutral_height_m);
        let mut out = LegSolution {
            lengths_m: [0.0; LEGS],
            unit_legs_in_base: [Vector3::zeros(); LEGS],
            platform_joints_in_base_m: [Vector3::zeros(); LEGS],
            platform_to_base: r,
            origin_in_base_m: p,
        };
        for i in 0..LEGS {
            let joint = p + r * self.platform_m[i];
            let d = joint - self.base_m[i];
            let len = d.norm();
            out.lengths_m[i] = len;
            out.unit_legs_in_base[i] = d / len;
            out.platform_joints_in_base_m[i] = joint;
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::super::testdata::{EXAMPLES, reference};
    use super::*;

    #[test]
    fn worked_examples_leg_lengths() {
        let h = reference();
        for (n, (pose, legs)) in EXAMPLES.iter().enumerate() {
            let got = h.inverse(&Pose::from_file_units(*pose));
            for i in 0..LEGS {
                // Printed to 6 decimals: the exact value is within half a unit of the last digit.
                assert!(
                    (got[i] - legs[i]).abs() <= 0.5e-6 + 1e-12,
                    "example {}: L{} = {} expected {}",
                    n + 1,
                    i + 1,
                    got[i],
                    legs[i]
                );
            }
        }
    }

    #[test]
    fn heave_example_matches_span_formula() {
        let h = reference();
        let d = 1.02878051_f64;
        let expect = (d * d + (h.neutral_height_m() + 0.1).powi(2)).sqrt();
        let got = h.inverse(&Pose::from_file_units([0.0, 0.0, 0.1, 0.0, 0.0, 0.0]));
        assert!((got[0] - expect).abs() < 1e-8);
    }

    #[test]
    fn roll_mirror_swaps_legs() {
        let h = reference();
        let plus = h.inverse(&Pose::from_file_units([0.0, 0.0, 0.0, 10.0, 0.0, 0.0]));
        let minus = h.inverse(&Pose::from_file_units([0.0, 0.0, 0.0, -10.0, 0.0, 0.0]));
        for (a, b) in [(0, 1), (2, 5), (3, 4)] {
            assert!((plus[a] - minus[b]).abs() < 1e-12);
            assert!((plus[b] - minus[a]).abs() < 1e-12);
        }
    }

    #[test]
    fn full_solution_agrees_with_fast_path() {
        let h = reference();
        let pose = Pose::from_file_units([0.05, -0.03, 0.08, 5.0, -3.0, 4.0]);
        let full = h.inverse_full(&pose);
        let fast = h.inverse(&pose);
        assert_eq!(full.lengths_m, fast);
        for i in 0..LEGS {
            assert!((full.unit_legs_in_base[i].norm() - 1.0).abs() < 1e-15);
            let back = h.base_m[i] + full.unit_legs_in_base[i] * full.lengths_m[i];
            assert!((back - full.platform_joints_in_base_m[i]).norm() < 1e-15);
        }
    }
}
