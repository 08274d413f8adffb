//! Twist and pose Jacobians, and the conditioning measure of the twist Jacobian.

use nalgebra::Matrix3;
use nalgebra::linalg::SVD;

use super::{Hexapod, LEGS, LegSolution, Matrix6, Pose, lu};

/// Iteration cap of the SVD; a 6×6 converges in a few dozen sweeps.
const SVD_MAX_SWEEPS: usize = 1000;

/// Conditioning of the normalised twist Jacobian (rotation columns divided by the
/// characteristic length) at one pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Conditioning {
    /// Smallest singular value (`sigma_min_norm`), dimensionless.
    pub sigma_min_norm: f64,
    /// Largest singular value, dimensionless.
    pub sigma_max_norm: f64,
    /// σ_max / σ_min (infinite when singular). All three are NaN for a non-finite pose.
    pub condition_number: f64,
}

/// The matrix E with ω = E · (roll_rate, pitch_rate, yaw_rate), ω in {B}: columns
/// `Rz·Ry·e_x`, `Rz·e_y`, `e_z`. Singular only at pitch = ±90° (det E = cos pitch).
pub fn euler_rate_matrix(pose: &Pose) -> Matrix3<f64> {
    let (sp, cp) = pose.pitch_rad.sin_cos();
    let (sy, cy) = pose.yaw_rad.sin_cos();
    Matrix3::new(cy * cp, -sy, 0.0, sy * cp, cy, 0.0, -sp, 0.0, 1.0)
}

impl Hexapod {
    /// Twist Jacobian J_t at `pose`: `L̇ = J_t · [v; ω]` with v the velocity of the {P}
    /// origin and ω the angular velocity, both in {B}. Row i = `[u_iᵀ, ((R a_i) × u_i)ᵀ]`.
    pub fn twist_jacobian(&self, pose: &Pose) -> Matrix6 {
        twist_jacobian_of(&self.inverse_full(pose))
    }

    /// Pose Jacobian `J_q = ∂L/∂q = J_t · blockdiag(I₃, E)` at `pose` (angles in rad): the
    /// exact derivative of [`Hexapod::inverse`], the matrix Newton FK uses.
    pub fn pose_jacobian(&self, pose: &Pose) -> Matrix6 {
        pose_jacobian_of(&self.inverse_full(pose), &euler_rate_matrix(pose))
    }

    /// σ_min, σ_max and condition number of J_t at `pose` with its rotation columns divided
    /// by the characteristic length (SVD of a stack matrix).
    pub fn conditioning(&self, pose: &Pose) -> Conditioning {
        self.conditioning_of(&self.inverse_full(pose))
    }

    /// [`Hexapod::conditioning`] from an IK solution already at hand.
    pub fn conditioning_of(&self, solution: &LegSolution) -> Conditioning {
        let j = self.normalised_twist_jacobian(solution);
        // The SVD iteration need not end on non-finite input; bound it and report NaN instead.
        let sv = if j.iter().all(|v| v.is_finite()) {
            SVD::try_new_unordered(j, false, false, f64::EPSILON, SVD_MAX_SWEEPS)
                .map(|svd| svd.singular_values)
        } else {
            None
        };
        let (sigma_min_norm, sigma_max_norm) = match sv {
            Some(sv) => (sv.min(), sv.max()),
            None => (f64::NAN, f64::NAN),
        };
        Conditioning {
            sigma_min_norm,
            sigma_max_norm,
            condition_number: if sigma_min_norm == 0.0 {
                f64::INFINITY
            } else {
                sigma_max_norm / sigma_min_norm
            },
        }
    }

    /// True when σ_min of the normalised J_t at `pose` is below the configured guard
    /// (`sigma_min_norm_guard`), or not a number: refuse the command.
    pub fn is_near_singular(&self, pose: &Pose) -> bool {
        let c = self.conditioning(pose);
        !super::workspace::at_least(c.sigma_min_norm, self.limits.sigma_min_norm_guard)
    }

    /// J_t with its rotation columns divided by the characteristic length.
    pub(super) fn normalised_twist_jacobian(&self, solution: &LegSolution) -> Matrix6 {
        let mut j = twist_jacobian_of(solution);
        let inv = 1.0 / self.characteristic_length_m;
        for r in 0..LEGS {
            for c in 3..6 {
                j[(r, c)] *= inv;
            }
        }
        j
    }

    /// The σ guard without an SVD (Cholesky test), for the FK hot path: true when the
    /// normalised σ_min is at least the guard.
    pub(super) fn passes_sigma_guard(&self, solution: &LegSolution) -> bool {
        lu::smallest_singular_value_above(
            &self.normalised_twist_jacobian(solution),
            self.limits.sigma_min_norm_guard,
        )
    }
}

/// J_t from an IK solution.
pub(super) fn twist_jacobian_of(s: &LegSolution) -> Matrix6 {
    let mut j = Matrix6::zeros();
    for i in 0..LEGS {
        let u = s.unit_legs_in_base[i];
        let moment = (s.platform_joints_in_base_m[i] - s.origin_in_base_m).cross(&u);
        for c in 0..3 {
            j[(i, c)] = u[c];
            j[(i, c + 3)] = moment[c];
        }
    }
    j
}

/// E from R itself for |pitch| < 90° (cos pitch > 0), saving the angles' `sin_cos`: column 1
/// of E is `Rz·Ry·e_x` = column 1 of R, column 2 is `Rz·e_y` = (−sin yaw, cos yaw, 0) with
/// (cos yaw, sin yaw) = (R11, R21) / cos pitch.
pub(super) fn euler_rate_matrix_from_rotation(r: &Matrix3<f64>) -> Matrix3<f64> {
    let cp = (r[(0, 0)] * r[(0, 0)] + r[(1, 0)] * r[(1, 0)]).sqrt();
    let (cy, sy) = (r[(0, 0)] / cp, r[(1, 0)] / cp);
    Matrix3::new(r[(0, 0)], -sy, 0.0, r[(1, 0)], cy, 0.0, r[(2, 0)], 0.0, 1.0)
}

/// J_q from an IK solution and E at the same pose: the rotation part of row i is
/// `Eᵀ·((R a_i) × u_i)`.
pub(super) fn pose_jacobian_of(s: &LegSolution, e: &Matrix3<f64>) -> Matrix6 {
    let e_t = e.transpose();
    let mut j = Matrix6::zeros();
    for i in 0..LEGS {
        let u = s.unit_legs_in_base[i];
        let moment = e_t * (s.platform_joints_in_base_m[i] - s.origin_in_base_m).cross(&u);
        for c in 0..3 {
            j[(i, c)] = u[c];
            j[(i, c + 3)] = moment[c];
        }
    }
    j
}

#[cfg(test)]
mod tests {
    use super::super::testdata::reference;
    use super::*;
    use nalgebra::Vector3;

    fn central_difference(h: &Hexapod, pose: &Pose) -> Matrix6 {
        let q = pose.to_array();
        let step = 1e-6;
        let mut j = Matrix6::zeros();
        for c in 0..6 {
            let (mut plus, mut minus) = (q, q);
            plus[c] += step;
            minus[c] -= step;
            let lp = h.inverse(&Pose::from_array(plus));
            let lm = h.inverse(&Pose::from_array(minus));
            for r in 0..6 {
                j[(r, c)] = (lp[r] - lm[r]) / (2.0 * step);
            }
        }
        j
    }

    #[test]
    fn pose_jacobian_matches_finite_differences() {
        let h = reference();
        for pose in [
            [0.0; 6],
            [0.05, -0.03, 0.08, 5.0, -3.0, 4.0],
            [-0.2, 0.1, -0.15, -12.0, 14.0, -18.0],
        ] {
            let pose = Pose::from_file_units(pose);
            let err = (h.pose_jacobian(&pose) - central_difference(&h, &pose))
                .abs()
                .max();
            assert!(err < 1e-8, "{err}");
        }
    }

    #[test]
    fn twist_jacobian_maps_twists_to_leg_rates() {
        // Move along a pose path, and compare dL/dt with J_t·[v; ω] where ω comes from the
        // rotation matrices themselves (not from E), so this checks J_t independently of E.
        let h = reference();
        let pose_at = |t: f64| {
            Pose::from_array([
                0.03 * t,
                -0.02 * t,
                0.05 * t,
                (6.0 + 2.0 * t).to_radians(),
                (-4.0 + 3.0 * t).to_radians(),
                (7.0 - 5.0 * t).to_radians(),
            ])
        };
        let dt = 1e-6;
        let (p0, p1, pm) = (pose_at(0.0), pose_at(dt), pose_at(-dt));
        let (l1, lm) = (h.inverse(&p1), h.inverse(&pm));
        let v = (p1.origin_in_base(1.0) - pm.origin_in_base(1.0)) / (2.0 * dt);
        let r_dot = (p1.rotation() - pm.rotation()) / (2.0 * dt);
        let w_hat = r_dot * p0.rotation().transpose();
        let omega = Vector3::new(w_hat[(2, 1)], w_hat[(0, 2)], w_hat[(1, 0)]);
        let twist = nalgebra::Vector6::new(v.x, v.y, v.z, omega.x, omega.y, omega.z);
        let rates = h.twist_jacobian(&p0) * twist;
        for i in 0..6 {
            let fd = (l1[i] - lm[i]) / (2.0 * dt);
            assert!(
                (rates[i] - fd).abs() < 1e-8,
                "leg {i}: {} vs {fd}",
                rates[i]
            );
        }
    }

    #[test]
    fn euler_rate_matrix_columns() {
        let pose = Pose::from_file_units([0.0, 0.0, 0.0, 20.0, -30.0, 50.0]);
        let e = euler_rate_matrix(&pose);
        assert!((e.determinant() - pose.pitch_rad.cos()).abs() < 1e-15);
        let rz = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), pose.yaw_rad);
        let ry = nalgebra::Rotation3::from_axis_angle(&Vector3::y_axis(), pose.pitch_rad);
        assert!((e.column(0) - rz * ry * Vector3::x()).norm() < 1e-15);
        assert!((e.column(1) - rz * Vector3::y()).norm() < 1e-15);
        assert_eq!(e.column(2), Vector3::z());
    }

    #[test]
    fn euler_rate_matrix_from_rotation_agrees() {
        for angles in [[20.0, -30.0, 50.0], [-5.0, 88.0, -170.0], [0.0, 0.0, 0.0]] {
            let pose = Pose::from_file_units([0.0, 0.0, 0.0, angles[0], angles[1], angles[2]]);
            let err = (euler_rate_matrix_from_rotation(&pose.rotation())
                - euler_rate_matrix(&pose))
            .abs()
            .max();
            assert!(err < 1e-13, "{angles:?}: {err}");
        }
    }

    #[test]
    fn conditioning_at_the_documented_poses() {
        let h = reference();
        // sigma_min_norm printed to 4 decimals (section 9), condition number to 3 (6.3).
        for (pose, sigma) in [
            ([0.0; 6], 1.0474),
            ([0.0, 0.0, 0.0, 10.0, 0.0, 0.0], 0.9934),
            ([0.05, -0.03, 0.08, 5.0, -3.0, 4.0], 0.9778),
            ([0.0, 0.0, 0.2, 15.0, 0.0, 0.0], 0.8838),
        ] {
            let c = h.conditioning(&Pose::from_file_units(pose));
            assert!(
                (c.sigma_min_norm - sigma).abs() <= 0.5e-4,
                "{pose:?}: {}",
                c.sigma_min_norm
            );
        }
        let c = h.conditioning(&Pose::NEUTRAL);
        assert!((c.condition_number - 1.862).abs() <= 0.5e-3, "{c:?}");
        assert!(!h.is_near_singular(&Pose::NEUTRAL));
    }

    #[test]
    fn yaw_singularity_is_detected() {
        // Pure yaw: σ_min 0.51 at 60°, 0.146 at 80° (section 3).
        let h = reference();
        let at = |deg: f64| h.conditioning(&Pose::from_file_units([0.0, 0.0, 0.0, 0.0, 0.0, deg]));
        assert!((at(60.0).sigma_min_norm - 0.51).abs() < 0.005);
        assert!((at(80.0).sigma_min_norm - 0.146).abs() < 0.0005);
        assert!(at(90.0).sigma_min_norm < 1e-9);
        assert!(h.is_near_singular(&Pose::from_file_units([0.0, 0.0, 0.0, 0.0, 0.0, 80.0])));
    }

    #[test]
    fn cholesky_guard_agrees_with_svd() {
        let h = reference();
        for yaw in [0.0, 30.0, 55.0, 59.0, 61.0, 70.0, 80.0] {
            let pose = Pose::from_file_units([0.0, 0.0, 0.0, 0.0, 0.0, yaw]);
            let s = h.inverse_full(&pose);
            assert_eq!(
                h.passes_sigma_guard(&s),
                !h.is_near_singular(&pose),
                "{yaw}"
            );
        }
    }
}
