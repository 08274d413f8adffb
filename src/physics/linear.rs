//! Linearised modes of the suspension about static equilibrium (suspension-model.md
//! section 6), analytic and from a numerical Jacobian of the nonlinear model.
//!
//! About θ = 0, s = s0 with the base at rest the mass matrix is diagonal and ∂L/∂s vanishes,
//! so roll and slide decouple:
//!
//! * roll: (I + m s0²) θ̈ + C_l h_A² θ̇ + (m g s0 + K_l h_A²) θ = …
//! * vertical: m ü + C_v u̇ + K_v u = −m z̈_v

use std::f64::consts::PI;

use nalgebra::{Complex, Matrix4};

use super::SuspensionParams;
use super::model::{MountInput, StateVector, momentum_rhs};

/// One single-degree-of-freedom mode, `inertia·ẍ + damping·ẋ + stiffness·x = 0`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ModeProperties {
    /// Generalised inertia (kg·m² for roll, kg for the slide).
    pub inertia: f64,
    /// Generalised damping (N·m·s/rad for roll, N·s/m for the slide).
    pub damping: f64,
    /// Generalised stiffness (N·m/rad for roll, N/m for the slide).
    pub stiffness: f64,
    /// Undamped natural angular frequency ω_n, rad/s.
    pub natural_freq_rad_per_s: f64,
    /// Undamped natural frequency f_n, Hz.
    pub natural_freq_hz: f64,
    /// Damping ratio ζ.
    pub damping_ratio: f64,
    /// Damped frequency f_n √(1 − ζ²), Hz; `None` when ζ ≥ 1 (no oscillation).
    pub damped_freq_hz: Option<f64>,
    /// Damped period, s; `None` when ζ ≥ 1.
    pub damped_period_s: Option<f64>,
    /// First overshoot of a release from rest as a fraction of the initial offset,
    /// exp(−ζπ/√(1 − ζ²)); `None` when ζ ≥ 1.
    pub first_overshoot: Option<f64>,
}

impl ModeProperties {
    /// The mode of `inertia·ẍ + damping·ẋ + stiffness·x = 0` (all three positive, damping ≥ 0).
    pub fn from_second_order(inertia: f64, damping: f64, stiffness: f64) -> Self {
        let omega_n = (stiffness / inertia).sqrt();
        let zeta = damping / (2.0 * (stiffness * inertia).sqrt());
        let (damped_freq_hz, damped_period_s, first_overshoot) = if zeta < 1.0 {
            let root = (1.0 - zeta * zeta).sqrt();
            let fd = omega_n * root / (2.0 * PI);
            (Some(fd), Some(1.0 / fd), Some((-zeta * PI / root).exp()))
        } else {
            (None, None, None)
        };
        Self {
            inertia,
            damping,
            stiffness,
            natural_freq_rad_per_s: omega_n,
            natural_freq_hz: omega_n / (2.0 * PI),
            damping_ratio: zeta,
            damped_freq_hz,
            damped_period_s,
            first_overshoot,
        }
    }

    /// The mode's two eigenvalues of the first-order system, rad/s.
    pub fn eigenvalues(&self) -> [Complex<f64>; 2] {
        let w = self.natural_freq_rad_per_s;
        let z = self.damping_ratio;
        let disc = z * z - 1.0;
        if disc < 0.0 {
            let im = w * (-disc).sqrt();
            [Complex::new(-z * w, im), Complex::new(-z * w, -im)]
        } else {
            let r = w * disc.sqrt();
            [Complex::new(-z * w + r, 0.0), Complex::new(-z * w - r, 0.0)]
        }
    }
}

/// The two linear modes.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct LinearModes {
    /// Boom roll about the pivot.
    pub roll: ModeProperties,
    /// Slide of the boom centre along the rod.
    pub vertical: ModeProperties,
}

/// The linear modes from the closed-form coefficients of section 6.
pub fn linear_modes(p: &SuspensionParams) -> LinearModes {
    let h2 = p.h_a_m * p.h_a_m;
    LinearModes {
        roll: ModeProperties::from_second_order(
            p.pivot_inertia_kg_m2(),
            p.c_lat * h2,
            p.gravity_roll_stiffness_n_m_per_rad() + p.k_lat * h2,
        ),
        vertical: ModeProperties::from_second_order(p.mass_kg, p.c_vert, p.k_vert),
    }
}

/// Numerical Jacobian ∂f/∂x of the nonlinear momentum form at static equilibrium with the
/// base at rest; state order `[θ, s, p_θ, p_s]`, central differences.
pub fn equilibrium_jacobian(p: &SuspensionParams) -> Matrix4<f64> {
    let x0: StateVector = [0.0, p.s0_m, 0.0, 0.0];
    // Steps of 1e-6 in θ (rad) and s (m), and the momenta of 1e-6 rad/s and 1e-6 m/s.
    let steps = [1e-6, 1e-6, 1e-6 * p.pivot_inertia_kg_m2(), 1e-6 * p.mass_kg];
    let mut j = Matrix4::zeros();
    for (col, &h) in steps.iter().enumerate() {
        let mut plus = x0;
        let mut minus = x0;
        plus[col] += h;
        minus[col] -= h;
        let fp = momentum_rhs(p, &plus, &MountInput::AT_REST);
        let fm = momentum_rhs(p, &minus, &MountInput::AT_REST);
        for row in 0..4 {
            j[(row, col)] = (fp[row] - fm[row]) / (2.0 * h);
        }
    }
    j
}

/// The linear modes read off a numerical Jacobian of the nonlinear model.
#[derive(Debug, Clone, PartialEq)]
pub struct JacobianModes {
    /// Roll mode from the (θ, p_θ) block.
    pub roll: ModeProperties,
    /// Vertical mode from the (s, p_s) block.
    pub vertical: ModeProperties,
    /// Largest coupling entry between the blocks, scaled by the largest block entry of its
    /// row; zero for exact decoupling.
    pub relative_coupling: f64,
    /// All four eigenvalues of the full Jacobian, rad/s.
    pub eigenvalues: [Complex<f64>; 4],
}

/// Modes from [`equilibrium_jacobian`]. In a block of state (q, p) with q̇ = p / M and
/// ṗ = −K q − (C / M) p, the Jacobian entries give M, K and C directly.
pub fn jacobian_modes(p: &SuspensionParams) -> JacobianModes {
    let j = equilibrium_jacobian(p);
    let block = |q: usize, m: usize| {
        let inertia = 1.0 / j[(q, m)];
        ModeProperties::from_second_order(inertia, -j[(m, m)] * inertia, -j[(m, q)])
    };
    let roll_idx = [0, 2];
    let vert_idx = [1, 3];
    let mut coupling = 0.0_f64;
    for (rows, cols) in [(roll_idx, vert_idx), (vert_idx, roll_idx)] {
        for r in rows {
            let scale = rows.iter().map(|&c| j[(r, c)].abs()).fold(0.0, f64::max);
            for c in cols {
                if scale > 0.0 {
                    coupling = coupling.max(j[(r, c)].abs() / scale);
                }
            }
        }
    }
    let ev = j.complex_eigenvalues();
    JacobianModes {
        roll: block(0, 2),
        vertical: block(1, 3),
        relative_coupling: coupling,
        eigenvalues: [ev[0], ev[1], ev[2], ev[3]],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn second_order_formulas() {
        // ẍ + 0.2 ẋ + 4 x = 0: ω_n = 2, ζ = 0.05.
        let m = ModeProperties::from_second_order(1.0, 0.2, 4.0);
        assert!((m.natural_freq_rad_per_s - 2.0).abs() < 1e-15);
        assert!((m.damping_ratio - 0.05).abs() < 1e-15);
        let wd = 2.0 * (1.0 - 0.0025_f64).sqrt();
        assert!((m.damped_period_s.unwrap() - 2.0 * PI / wd).abs() < 1e-12);
        let over = ModeProperties::from_second_order(1.0, 5.0, 4.0);
        assert_eq!(over.first_overshoot, None);
        let [a, b] = over.eigenvalues();
        assert!((a.re * b.re - 4.0).abs() < 1e-12 && (a.re + b.re + 5.0).abs() < 1e-12);
    }

    #[test]
    fn coefficients_match_section_6() {
        let i = linear_modes(&SuspensionParams::initial());
        assert!((i.roll.stiffness - 67_915.8).abs() < 0.1);
        assert!((i.roll.damping - 25_626.8).abs() < 0.1);
        let o = linear_modes(&SuspensionParams::optimum());
        assert!((o.roll.stiffness - 57_581.5).abs() < 0.1);
        assert!((o.roll.damping - 31_655.25).abs() < 1e-6);
    }
}
