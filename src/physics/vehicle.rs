//! Roll-plane model of a self-propelled crop sprayer (rigid chassis on its tyres, no axle
//! suspension) and the kinematics of its boom mount, as in the project's suspension-model
//! notes §10.3–10.4. Used to turn two synthetic wheel-track profiles into the mount motion
//! (roll, sway, heave) the rig reproduces.
//!
//! The body heaves (z, up) and rolls (φ, left side up) about a ground-level roll centre; each
//! side's tyres are one spring-damper to the filtered track input u_L, u_R:
//!
//! ```text
//! m z̈ = Σ_{L,R} [k_s (u_i − z ∓ b φ) + c_s (u̇_i − ż ∓ b φ̇)]            (− for L, + for R)
//! (I_x + m h²) φ̈ = b[k_s(u_L − z − bφ) + c_s(…)] − b[k_s(u_R − z + bφ) + c_s(…)] + m g h φ
//! ```
//!
//! Parameter values are plausible, documented numbers, not manufacturer data.

use nalgebra::Complex;

/// Standard gravity used by the model, m/s².
pub const GRAVITY_M_PER_S2: f64 = 9.81;

/// Parameters of the roll-plane sprayer model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SprayerVehicle {
    /// Vehicle mass (tank about half full), kg.
    pub mass_kg: f64,
    /// Roll inertia about the centre of gravity, kg·m².
    pub roll_inertia_kg_m2: f64,
    /// Height of the centre of gravity above the ground-level roll centre, m.
    pub cg_height_m: f64,
    /// Track width B (distance between the left and right wheel tracks), m.
    pub track_m: f64,
    /// Wheelbase, m (front and rear wheels see the same track `wheelbase_m` apart).
    pub wheelbase_m: f64,
    /// Vertical stiffness of one tyre, N/m.
    pub tyre_stiffness_n_per_m: f64,
    /// Vertical damping of one tyre, N·s/m.
    pub tyre_damping_n_s_per_m: f64,
    /// Tyres per side (front + rear).
    pub tyres_per_side: f64,
    /// Tyre contact length (enveloping filter), m.
    pub tyre_contact_length_m: f64,
    /// Height of the boom mount (pendulum pivot O) above the roll centre, on the centre line, m.
    pub mount_height_m: f64,
}

impl Default for SprayerVehicle {
    fn default() -> Self {
        Self::REFERENCE
    }
}

/// Natural frequencies and damping ratios of the two body modes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehicleModes {
    /// Heave natural frequency, Hz.
    pub heave_hz: f64,
    /// Heave damping ratio.
    pub heave_damping_ratio: f64,
    /// Roll natural frequency, Hz.
    pub roll_hz: f64,
    /// Roll damping ratio.
    pub roll_damping_ratio: f64,
}

/// Complex amplitudes of the body response to one harmonic.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyResponse {
    /// Body heave z, m.
    pub heave_m: Complex<f64>,
    /// Body roll φ, rad (left side up).
    pub roll_rad: Complex<f64>,
}

/// Motion of the boom mount (pivot O) in the ground frame, Y left, Z up.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MountMotion {
    /// Mount roll φ_v, rad.
    pub roll_rad: f64,
    /// Lateral mount displacement y_v, m (left positive).
    pub sway_m: f64,
    /// Vertical mount displacement z_v, m (up positive).
    pub heave_m: f64,
}

impl SprayerVehicle {
    /// The self-propelled 4500 L sprayer of the notes (§10.3).
    pub const REFERENCE: SprayerVehicle = SprayerVehicle {
        mass_kg: 11_000.0,
        roll_inertia_kg_m2: 10_000.0,
        cg_height_m: 1.6,
        track_m: 2.0,
        wheelbase_m: 3.5,
        tyre_stiffness_n_per_m: 350_000.0,
        tyre_damping_n_s_per_m: 5_000.0,
        tyres_per_side: 2.0,
        tyre_contact_length_m: 0.35,
        mount_height_m: 2.2,
    };

    /// Checks that every parameter is finite and positive and the roll mode is stable.
    pub fn validate(&self) -> Result<(), String> {
        let positive = [
            ("mass_kg", self.mass_kg),
            ("roll_inertia_kg_m2", self.roll_inertia_kg_m2),
            ("track_m", self.track_m),
            ("tyre_stiffness_n_per_m", self.tyre_stiffness_n_per_m),
            ("tyres_per_side", self.tyres_per_side),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("{name} = {v} must be positive"));
            }
        }
        let non_negative = [
            ("cg_height_m", self.cg_height_m),
            ("wheelbase_m", self.wheelbase_m),
            ("tyre_damping_n_s_per_m", self.tyre_damping_n_s_per_m),
            ("tyre_contact_length_m", self.tyre_contact_length_m),
            ("mount_height_m", self.mount_height_m),
        ];
        for (name, v) in non_negative {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("{name} = {v} must not be negative"));
            }
        }
        if self.effective_roll_stiffness_n_m_per_rad() <= 0.0 {
            return Err(format!(
                "the vehicle tips over: tyre roll stiffness {:.0} N·m/rad is below m·g·h = {:.0}",
                2.0 * self.side_stiffness_n_per_m() * self.half_track_m().powi(2),
                self.mass_kg * GRAVITY_M_PER_S2 * self.cg_height_m
            ));
        }
        Ok(())
    }

    /// Half track b = B/2, m.
    pub fn half_track_m(&self) -> f64 {
        0.5 * self.track_m
    }

    /// Stiffness of one side (all its tyres), N/m.
    pub fn side_stiffness_n_per_m(&self) -> f64 {
        self.tyres_per_side * self.tyre_stiffness_n_per_m
    }

    /// Damping of one side, N·s/m.
    pub fn side_damping_n_s_per_m(&self) -> f64 {
        self.tyres_per_side * self.tyre_damping_n_s_per_m
    }

    /// Roll inertia about the roll centre J = I_x + m h², kg·m².
    pub fn roll_inertia_about_roll_centre_kg_m2(&self) -> f64 {
        self.roll_inertia_kg_m2 + self.mass_kg * self.cg_height_m * self.cg_height_m
    }

    /// Net roll stiffness k_eff = 2 k_s b² − m g h, N·m/rad.
    pub fn effective_roll_stiffness_n_m_per_rad(&self) -> f64 {
        let b = self.half_track_m();
        2.0 * self.side_stiffness_n_per_m() * b * b
            - self.mass_kg * GRAVITY_M_PER_S2 * self.cg_height_m
    }

    /// Stiffness and damping matrices of the (z, φ) system for the left/right side values.
    fn matrices(&self) -> ([[f64; 2]; 2], [[f64; 2]; 2], [f64; 2]) {
        let b = self.half_track_m();
        let (kl, kr) = (self.side_stiffness_n_per_m(), self.side_stiffness_n_per_m());
        let (cl, cr) = (self.side_damping_n_s_per_m(), self.side_damping_n_s_per_m());
        let mgh = self.mass_kg * GRAVITY_M_PER_S2 * self.cg_height_m;
        let k = [
            [kl + kr, b * (kl - kr)],
            [b * (kl - kr), b * b * (kl + kr) - mgh],
        ];
        let c = [[cl + cr, b * (cl - cr)], [b * (cl - cr), b * b * (cl + cr)]];
        let m = [self.mass_kg, self.roll_inertia_about_roll_centre_kg_m2()];
        (k, c, m)
    }

    /// The two body modes. Equal sides decouple heave and roll, so each is a single
    /// mass-spring-damper.
    pub fn modes(&self) -> VehicleModes {
        let (k, c, m) = self.matrices();
        let mode = |i: usize| {
            let omega = (k[i][i] / m[i]).sqrt();
            (
                omega / std::f64::consts::TAU,
                c[i][i] / (2.0 * (k[i][i] * m[i]).sqrt()),
            )
        };
        let (heave_hz, heave_damping_ratio) = mode(0);
        let (roll_hz, roll_damping_ratio) = mode(1);
        VehicleModes {
            heave_hz,
            heave_damping_ratio,
            roll_hz,
            roll_damping_ratio,
        }
    }

    /// Steady-state body response at angular frequency `omega_rad_s` to the complex track
    /// inputs `u_left`, `u_right` (m): one 2×2 complex solve.
    pub fn response(
        &self,
        omega_rad_s: f64,
        u_left: Complex<f64>,
        u_right: Complex<f64>,
    ) -> BodyResponse {
        let (k, c, m) = self.matrices();
        let b = self.half_track_m();
        let jw = Complex::new(0.0, omega_rad_s);
        let (ks, cs) = (self.side_stiffness_n_per_m(), self.side_damping_n_s_per_m());
        let side = |u: Complex<f64>| u * (jw * cs + ks);
        let (fl, fr) = (side(u_left), side(u_right));
        let f = [fl + fr, (fl - fr) * b];
        let a = |i: usize, j: usize| {
            let mass = if i == j { m[i] } else { 0.0 };
            Complex::new(k[i][j] - omega_rad_s * omega_rad_s * mass, 0.0) + jw * c[i][j]
        };
        let (a00, a01, a10, a11) = (a(0, 0), a(0, 1), a(1, 0), a(1, 1));
        let det = a00 * a11 - a01 * a10;
        BodyResponse {
            heave_m: (f[0] * a11 - a01 * f[1]) / det,
            roll_rad: (a00 * f[1] - a10 * f[0]) / det,
        }
    }

    /// Exact rigid-body mount motion for body heave `z` and roll `φ`:
    /// φ_v = φ, y_v = −H sin φ, z_v = z + H (cos φ − 1).
    pub fn mount_motion(&self, heave_m: f64, roll_rad: f64) -> MountMotion {
        let h = self.mount_height_m;
        let (s, c) = roll_rad.sin_cos();
        MountMotion {
            roll_rad,
            sway_m: -h * s,
            heave_m: heave_m + h * (c - 1.0),
        }
    }

    /// Mount velocity by the chain rule: ẏ_v = −H cos φ · φ̇, ż_v = ż − H sin φ · φ̇
    /// (roll rate, lateral and vertical speed).
    pub fn mount_velocity(
        &self,
        roll_rad: f64,
        heave_rate_m_per_s: f64,
        roll_rate_rad_per_s: f64,
    ) -> MountMotion {
        let h = self.mount_height_m;
        let (s, c) = roll_rad.sin_cos();
        MountMotion {
            roll_rad: roll_rate_rad_per_s,
            sway_m: -h * c * roll_rate_rad_per_s,
            heave_m: heave_rate_m_per_s - h * s * roll_rate_rad_per_s,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn modes_match_the_notes() {
        let v = SprayerVehicle::REFERENCE;
        v.validate().unwrap();
        let m = v.modes();
        assert!((m.heave_hz - 1.80).abs() < 0.005, "heave {} Hz", m.heave_hz);
        assert!(
            (m.heave_damping_ratio - 0.081).abs() < 0.0005,
            "{}",
            m.heave_damping_ratio
        );
        assert!((m.roll_hz - 0.90).abs() < 0.005, "roll {} Hz", m.roll_hz);
        assert!(
            (m.roll_damping_ratio - 0.046).abs() < 0.0005,
            "{}",
            m.roll_damping_ratio
        );
        assert!((v.roll_inertia_about_roll_centre_kg_m2() - 38_160.0).abs() < 1e-9);
        assert!((v.effective_roll_stiffness_n_m_per_rad() - 1.227e6).abs() < 1e3);
    }

    #[test]
    fn response_peaks_at_the_modes_and_is_static_at_low_frequency() {
        let v = SprayerVehicle::REFERENCE;
        let one = Complex::new(1.0, 0.0);
        // Equal inputs: pure heave, unit gain at low frequency.
        let r = v.response(1e-4, one, one);
        assert!((r.heave_m - one).norm() < 1e-6 && r.roll_rad.norm() < 1e-12);
        // Opposite inputs ±1 m: static roll = 2 k_s b / k_eff.
        let r = v.response(1e-4, one, -one);
        let expected = 2.0 * v.side_stiffness_n_per_m() * v.half_track_m()
            / v.effective_roll_stiffness_n_m_per_rad();
        assert!((r.roll_rad.re - expected).abs() < 1e-6 && r.heave_m.norm() < 1e-12);
        // Resonant amplification ≈ 1/(2ζ) near the roll mode.
        let m = v.modes();
        let peak = (0..400)
            .map(|i| 0.5 + i as f64 * 0.002)
            .max_by(|a, b| {
                let g = |f: f64| {
                    v.response(std::f64::consts::TAU * f, one, -one)
                        .roll_rad
                        .norm()
                };
                g(*a).total_cmp(&g(*b))
            })
            .unwrap();
        assert!((peak - m.roll_hz).abs() < 0.01, "roll peak at {peak} Hz");
    }

    #[test]
    fn mount_kinematics_is_a_rigid_rotation_about_the_roll_centre() {
        let v = SprayerVehicle::REFERENCE;
        let m = v.mount_motion(0.01, 0.05);
        // Mount O at (0, H) rotated by φ about the ground: (−H sin φ, H cos φ).
        assert!((m.sway_m + 2.2 * 0.05f64.sin()).abs() < 1e-15);
        assert!((m.heave_m - (0.01 + 2.2 * (0.05f64.cos() - 1.0))).abs() < 1e-15);
        let dt = 1e-6;
        let a = v.mount_motion(0.0, 0.05);
        let b = v.mount_motion(0.2 * dt, 0.05 + 0.3 * dt);
        let vel = v.mount_velocity(0.05, 0.2, 0.3);
        assert!(((b.sway_m - a.sway_m) / dt - vel.sway_m).abs() < 1e-6);
        assert!(((b.heave_m - a.heave_m) / dt - vel.heave_m).abs() < 1e-6);
        let mut tipsy = v;
        tipsy.cg_height_m = 20.0;
        assert!(tipsy.validate().is_err());
    }
}
