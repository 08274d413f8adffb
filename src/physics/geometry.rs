//! Geometry of the lateral absorber (suspension-model.md section 4, assumption A2).
//!
//! The absorber runs from A, on the rod axis at distance d = s − s0 + h_A from the pivot O
//! (A slides with the centre frame), to B, fixed in the support frame at body coordinates
//! (−w_A, −h_A) relative to O. Δ = A − B does not depend on the pivot's translation, so only
//! θ, s and the support-frame roll φ_v enter.

use super::SuspensionParams;

/// Length of the lateral absorber and its partial derivatives at one configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AbsorberGeometry {
    /// Absorber length L = |A − B|, m.
    pub length_m: f64,
    /// ∂L/∂θ (boom roll), m/rad.
    pub dl_dtheta_m_per_rad: f64,
    /// ∂L/∂s (slide along the rod), m/m.
    pub dl_ds: f64,
    /// ∂L/∂φ_v (support-frame roll), m/rad.
    pub dl_dphi_m_per_rad: f64,
}

impl AbsorberGeometry {
    /// The absorber's extension rate L̇ for the given boom roll rate, slide rate and
    /// support-frame roll rate, m/s.
    #[inline]
    pub fn length_rate_m_per_s(
        &self,
        theta_rate_rad_per_s: f64,
        s_rate_m_per_s: f64,
        mount_roll_rate_rad_per_s: f64,
    ) -> f64 {
        self.dl_dtheta_m_per_rad * theta_rate_rad_per_s
            + self.dl_ds * s_rate_m_per_s
            + self.dl_dphi_m_per_rad * mount_roll_rate_rad_per_s
    }
}

/// Lateral-absorber geometry at boom roll `theta_rad`, slide `s_m` and support-frame roll
/// `mount_roll_rad`.
pub fn lateral_absorber(
    p: &SuspensionParams,
    theta_rad: f64,
    s_m: f64,
    mount_roll_rad: f64,
) -> AbsorberGeometry {
    let (sin_theta, cos_theta) = theta_rad.sin_cos();
    let (sin_phi, cos_phi) = mount_roll_rad.sin_cos();
    lateral_absorber_trig(p, sin_theta, cos_theta, s_m, sin_phi, cos_phi)
}

/// As [`lateral_absorber`], with the sines and cosines already evaluated (the model's
/// right-hand sides share them).
#[inline]
pub(crate) fn lateral_absorber_trig(
    p: &SuspensionParams,
    sin_theta: f64,
    cos_theta: f64,
    s_m: f64,
    sin_phi: f64,
    cos_phi: f64,
) -> AbsorberGeometry {
    let d = s_m - p.s0_m + p.h_a_m;
    let (w, h) = (p.w_a_m, p.h_a_m);
    let delta_y = d * sin_theta + w * cos_phi - h * sin_phi;
    let delta_z = -d * cos_theta + w * sin_phi + h * cos_phi;
    // Lengths are O(1 m): no overflow risk, so the plain root is enough (hypot is slower).
    // 1/L is formed from 1/L², which the CPU computes alongside the root instead of after it.
    let length_sq = delta_y * delta_y + delta_z * delta_z;
    let length_m = length_sq.sqrt();
    let inv_l = length_m * (1.0 / length_sq);
    // Δ · e_t with e_t = (cos θ, sin θ); Δ · e_r with e_r = (sin θ, −cos θ).
    let delta_dot_et = delta_y * cos_theta + delta_z * sin_theta;
    let delta_dot_er = delta_y * sin_theta - delta_z * cos_theta;
    let dphi_y = -(w * sin_phi + h * cos_phi);
    let dphi_z = w * cos_phi - h * sin_phi;
    AbsorberGeometry {
        length_m,
        dl_dtheta_m_per_rad: d * delta_dot_et * inv_l,
        dl_ds: delta_dot_er * inv_l,
        dl_dphi_m_per_rad: (delta_y * dphi_y + delta_z * dphi_z) * inv_l,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> SuspensionParams {
        SuspensionParams::initial()
    }

    #[test]
    fn equilibrium_is_horizontal_relaxed_with_lever_h_a() {
        let p = params();
        let g = lateral_absorber(&p, 0.0, p.s0_m, 0.0);
        assert!((g.length_m - p.w_a_m).abs() < 1e-15);
        assert!((g.dl_dtheta_m_per_rad - p.h_a_m).abs() < 1e-15);
        assert!(g.dl_ds.abs() < 1e-15);
        assert!((g.dl_dphi_m_per_rad + p.h_a_m).abs() < 1e-15);
    }

    #[test]
    fn rigid_rotation_of_everything_relaxes_the_absorber() {
        let p = params();
        for angle in [-0.3, -0.05, 0.1, 0.4] {
            let g = lateral_absorber(&p, angle, p.s0_m, angle);
            assert!(
                (g.length_m - p.w_a_m).abs() < 1e-14,
                "{angle}: {}",
                g.length_m
            );
            // Rotating both together keeps L at w_A: ∂L/∂θ + ∂L/∂φ = 0.
            assert!((g.dl_dtheta_m_per_rad + g.dl_dphi_m_per_rad).abs() < 1e-14);
        }
    }

    #[test]
    fn derivatives_match_central_differences() {
        let p = params();
        let h = 1e-6;
        for &(theta, s, phi) in &[
            (0.1, 1.08, 0.0),
            (-0.2, 1.15, 0.05),
            (0.05, 1.02, -0.12),
            (0.3, 1.2, 0.25),
        ] {
            let g = lateral_absorber(&p, theta, s, phi);
            let l = |t: f64, s: f64, f: f64| lateral_absorber(&p, t, s, f).length_m;
            let dt = (l(theta + h, s, phi) - l(theta - h, s, phi)) / (2.0 * h);
            let ds = (l(theta, s + h, phi) - l(theta, s - h, phi)) / (2.0 * h);
            let df = (l(theta, s, phi + h) - l(theta, s, phi - h)) / (2.0 * h);
            assert!((g.dl_dtheta_m_per_rad - dt).abs() < 1e-8, "{dt}");
            assert!((g.dl_ds - ds).abs() < 1e-8, "{ds}");
            assert!((g.dl_dphi_m_per_rad - df).abs() < 1e-8, "{df}");
        }
    }
}
