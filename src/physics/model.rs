//! Equations of motion of the planar 2-DOF pendulum suspension (suspension-model.md
//! sections 4 and 5).
//!
//! Generalised coordinates: θ, the absolute roll of rod + centre frame + boom (positive left
//! side up), and s, the distance from the pivot O to the mass centre P along the rod
//! (downwards). Base inputs: support-frame roll φ_v and pivot translation (y_v, z_v).
//!
//! Two equivalent first-order forms are provided:
//! * the **momentum form** (state θ, s, p_θ, p_s), which needs only φ_v, φ̇_v, ẏ_v and ż_v —
//!   this is what the real-time stepper integrates;
//! * the **acceleration form** (state θ, s, θ̇, ṡ), which needs ÿ_v and z̈_v instead of the
//!   translation rates; kept as an independent check of the momentum form.
//!
//! All functions here are allocation-free.

use super::SuspensionParams;
use super::geometry::{AbsorberGeometry, lateral_absorber_trig};

/// A first-order state vector; the meaning of the entries depends on the form (see
/// [`MomentumState`] and [`BoomState`]).
pub type StateVector = [f64; 4];

/// Support-frame motion at one instant, as the momentum form needs it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MountInput {
    /// Support-frame roll φ_v, rad (positive left side up).
    pub roll_rad: f64,
    /// Support-frame roll rate φ̇_v, rad/s.
    pub roll_rate_rad_per_s: f64,
    /// Lateral pivot velocity ẏ_v (positive left), m/s.
    pub sway_rate_m_per_s: f64,
    /// Vertical pivot velocity ż_v (positive up), m/s.
    pub heave_rate_m_per_s: f64,
}

impl MountInput {
    /// The support frame at rest and level.
    pub const AT_REST: MountInput = MountInput {
        roll_rad: 0.0,
        roll_rate_rad_per_s: 0.0,
        sway_rate_m_per_s: 0.0,
        heave_rate_m_per_s: 0.0,
    };

    /// True when every component is finite.
    pub fn is_finite(&self) -> bool {
        self.roll_rad.is_finite()
            && self.roll_rate_rad_per_s.is_finite()
            && self.sway_rate_m_per_s.is_finite()
            && self.heave_rate_m_per_s.is_finite()
    }

    /// Componentwise mean of two samples (linear interpolation at the half step).
    #[inline]
    pub(crate) fn midpoint(a: &Self, b: &Self) -> Self {
        Self {
            roll_rad: 0.5 * (a.roll_rad + b.roll_rad),
            roll_rate_rad_per_s: 0.5 * (a.roll_rate_rad_per_s + b.roll_rate_rad_per_s),
            sway_rate_m_per_s: 0.5 * (a.sway_rate_m_per_s + b.sway_rate_m_per_s),
            heave_rate_m_per_s: 0.5 * (a.heave_rate_m_per_s + b.heave_rate_m_per_s),
        }
    }

    /// Componentwise weighted sum `a·x + b·y + c·z` (interpolation helper).
    #[inline]
    pub(crate) fn combine(a: f64, x: &Self, b: f64, y: &Self, c: f64, z: &Self) -> Self {
        Self {
            roll_rad: a * x.roll_rad + b * y.roll_rad + c * z.roll_rad,
            roll_rate_rad_per_s: a * x.roll_rate_rad_per_s
                + b * y.roll_rate_rad_per_s
                + c * z.roll_rate_rad_per_s,
            sway_rate_m_per_s: a * x.sway_rate_m_per_s
                + b * y.sway_rate_m_per_s
                + c * z.sway_rate_m_per_s,
            heave_rate_m_per_s: a * x.heave_rate_m_per_s
                + b * y.heave_rate_m_per_s
                + c * z.heave_rate_m_per_s,
        }
    }
}

/// Support-frame motion at one instant, as the acceleration form needs it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MountAccelInput {
    /// Support-frame roll φ_v, rad.
    pub roll_rad: f64,
    /// Support-frame roll rate φ̇_v, rad/s.
    pub roll_rate_rad_per_s: f64,
    /// Lateral pivot acceleration ÿ_v, m/s².
    pub sway_accel_m_per_s2: f64,
    /// Vertical pivot acceleration z̈_v, m/s².
    pub heave_accel_m_per_s2: f64,
}

/// Model state in momentum form.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MomentumState {
    /// Boom roll θ, rad.
    pub theta_rad: f64,
    /// Pivot-to-mass-centre distance s along the rod, m.
    pub s_m: f64,
    /// Generalised momentum p_θ = (I + m s²) θ̇ + m s v_t, kg·m²/s.
    pub p_theta_kg_m2_per_s: f64,
    /// Generalised momentum p_s = m ṡ + m v_r, kg·m/s.
    pub p_s_kg_m_per_s: f64,
}

impl MomentumState {
    /// As a state vector `[θ, s, p_θ, p_s]`.
    pub fn to_array(&self) -> StateVector {
        [
            self.theta_rad,
            self.s_m,
            self.p_theta_kg_m2_per_s,
            self.p_s_kg_m_per_s,
        ]
    }

    /// From a state vector `[θ, s, p_θ, p_s]`.
    pub fn from_array(x: &StateVector) -> Self {
        Self {
            theta_rad: x[0],
            s_m: x[1],
            p_theta_kg_m2_per_s: x[2],
            p_s_kg_m_per_s: x[3],
        }
    }

    /// The velocities recovered from the momenta for the given mount motion.
    pub fn to_boom_state(&self, p: &SuspensionParams, input: &MountInput) -> BoomState {
        let (sin_t, cos_t) = self.theta_rad.sin_cos();
        let (v_t, v_r) = pivot_velocity_on_rod(sin_t, cos_t, input);
        let m = p.mass_kg;
        let s = self.s_m;
        BoomState {
            theta_rad: self.theta_rad,
            s_m: s,
            theta_rate_rad_per_s: (self.p_theta_kg_m2_per_s - m * s * v_t)
                / (p.inertia_kg_m2 + m * s * s),
            s_rate_m_per_s: self.p_s_kg_m_per_s / m - v_r,
        }
    }
}

/// Model state in velocity form (what is measured or prescribed).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BoomState {
    /// Boom roll θ, rad (absolute, from the gravity vertical; positive left side up).
    pub theta_rad: f64,
    /// Pivot-to-mass-centre distance s along the rod, m.
    pub s_m: f64,
    /// Boom roll rate θ̇, rad/s.
    pub theta_rate_rad_per_s: f64,
    /// Slide rate ṡ along the rod (relative to the rod), m/s.
    pub s_rate_m_per_s: f64,
}

impl BoomState {
    /// As a state vector `[θ, s, θ̇, ṡ]`.
    pub fn to_array(&self) -> StateVector {
        [
            self.theta_rad,
            self.s_m,
            self.theta_rate_rad_per_s,
            self.s_rate_m_per_s,
        ]
    }

    /// From a state vector `[θ, s, θ̇, ṡ]`.
    pub fn from_array(x: &StateVector) -> Self {
        Self {
            theta_rad: x[0],
            s_m: x[1],
            theta_rate_rad_per_s: x[2],
            s_rate_m_per_s: x[3],
        }
    }

    /// Boom-centre displacement u = s0 − s, m (positive up the rod; the LVDT reading).
    pub fn displacement_m(&self, p: &SuspensionParams) -> f64 {
        p.s0_m - self.s_m
    }

    /// The generalised momenta of this state for the given mount motion.
    pub fn to_momentum(&self, p: &SuspensionParams, input: &MountInput) -> MomentumState {
        let (sin_t, cos_t) = self.theta_rad.sin_cos();
        let (v_t, v_r) = pivot_velocity_on_rod(sin_t, cos_t, input);
        let m = p.mass_kg;
        let s = self.s_m;
        MomentumState {
            theta_rad: self.theta_rad,
            s_m: s,
            p_theta_kg_m2_per_s: (p.inertia_kg_m2 + m * s * s) * self.theta_rate_rad_per_s
                + m * s * v_t,
            p_s_kg_m_per_s: m * self.s_rate_m_per_s + m * v_r,
        }
    }
}

/// Pivot velocity components (v_t, v_r) along e_t = (cos θ, sin θ) and e_r = (sin θ, −cos θ).
#[inline]
fn pivot_velocity_on_rod(sin_t: f64, cos_t: f64, input: &MountInput) -> (f64, f64) {
    let (yd, zd) = (input.sway_rate_m_per_s, input.heave_rate_m_per_s);
    (yd * cos_t + zd * sin_t, yd * sin_t - zd * cos_t)
}

/// A mount input with its roll sine and cosine evaluated once (RK4 stages 2 and 3 share one).
#[derive(Debug, Clone, Copy)]
pub(crate) struct PreparedInput {
    pub sin_phi: f64,
    pub cos_phi: f64,
    pub input: MountInput,
}

impl PreparedInput {
    #[inline]
    pub fn new(input: MountInput) -> Self {
        let (sin_phi, cos_phi) = input.roll_rad.sin_cos();
        Self {
            sin_phi,
            cos_phi,
            input,
        }
    }

    /// Like [`PreparedInput::new`], with the roll's sine and cosine derived from a nearby
    /// input whose trigonometry is already known (the half-step input from the step's start).
    #[inline]
    pub fn near(input: MountInput, known: &PreparedInput) -> Self {
        let (sin_phi, cos_phi) = sin_cos_near(
            input.roll_rad,
            known.input.roll_rad,
            known.sin_phi,
            known.cos_phi,
        );
        Self {
            sin_phi,
            cos_phi,
            input,
        }
    }
}

/// sin and cos of `angle`, from those of a nearby angle `known` by the angle-addition
/// formulas with Taylor series of the small difference.
///
/// Inside one RK4 step the stage angles differ by h·θ̇ (≈ 1e-3 rad at 1 kHz); for
/// |δ| ≤ 1e-2 the truncated series (δ⁷ term dropped) is exact to ≈ 2e-18, far below the f64
/// resolution, and it replaces a libm call that dominates the step's cost. Larger
/// differences fall back to the direct evaluation.
#[inline]
pub(crate) fn sin_cos_near(angle: f64, known: f64, sin_known: f64, cos_known: f64) -> (f64, f64) {
    let d = angle - known;
    if d.abs() > 1e-2 {
        return angle.sin_cos();
    }
    let d2 = d * d;
    let sin_d = d * (1.0 - d2 / 6.0 * (1.0 - d2 / 20.0));
    let cos_d = 1.0 - d2 / 2.0 * (1.0 - d2 / 12.0 * (1.0 - d2 / 30.0));
    (
        sin_known * cos_d + cos_known * sin_d,
        cos_known * cos_d - sin_known * sin_d,
    )
}

/// Lateral-absorber tension F = K_l (L − w_A) + C_l L̇ (positive in tension), N.
#[inline]
fn absorber_tension_n(
    p: &SuspensionParams,
    g: &AbsorberGeometry,
    theta_rate: f64,
    s_rate: f64,
    mount_roll_rate: f64,
) -> f64 {
    p.k_lat * (g.length_m - p.w_a_m)
        + p.c_lat * g.length_rate_m_per_s(theta_rate, s_rate, mount_roll_rate)
}

/// Right-hand side of the momentum form: d/dt `[θ, s, p_θ, p_s]` (section 5.2).
pub fn momentum_rhs(p: &SuspensionParams, x: &StateVector, input: &MountInput) -> StateVector {
    momentum_rhs_prepared(p, x, &PreparedInput::new(*input))
}

#[inline]
pub(crate) fn momentum_rhs_prepared(
    p: &SuspensionParams,
    x: &StateVector,
    prepared: &PreparedInput,
) -> StateVector {
    let (sin_t, cos_t) = x[0].sin_cos();
    momentum_rhs_trig(p, x, sin_t, cos_t, prepared)
}

/// [`momentum_rhs`] with the state's sin θ and cos θ already evaluated.
#[inline]
pub(crate) fn momentum_rhs_trig(
    p: &SuspensionParams,
    x: &StateVector,
    sin_t: f64,
    cos_t: f64,
    prepared: &PreparedInput,
) -> StateVector {
    let [_, s, p_theta, p_s] = *x;
    let input = &prepared.input;
    let m = p.mass_kg;
    let mg = m * p.g_m_per_s2;
    let (v_t, v_r) = pivot_velocity_on_rod(sin_t, cos_t, input);
    let theta_rate = (p_theta - m * s * v_t) / (p.inertia_kg_m2 + m * s * s);
    let s_rate = p_s / m - v_r;
    let g = lateral_absorber_trig(p, sin_t, cos_t, s, prepared.sin_phi, prepared.cos_phi);
    let f = absorber_tension_n(p, &g, theta_rate, s_rate, input.roll_rate_rad_per_s);
    let q_theta = -f * g.dl_dtheta_m_per_rad;
    let q_s = -f * g.dl_ds - p.c_vert * s_rate;
    let (yd, zd) = (input.sway_rate_m_per_s, input.heave_rate_m_per_s);
    let p_theta_rate = m * s_rate * v_t + m * s * theta_rate * (zd * cos_t - yd * sin_t)
        - mg * s * sin_t
        + q_theta;
    // The vertical-spring preload m g has cancelled against the static weight.
    let p_s_rate = m * s * theta_rate * theta_rate + m * theta_rate * v_t + mg * (cos_t - 1.0)
        - p.k_vert * (s - p.s0_m)
        + q_s;
    [theta_rate, s_rate, p_theta_rate, p_s_rate]
}

/// Right-hand side of the acceleration form: d/dt `[θ, s, θ̇, ṡ]` (section 5.1).
pub fn acceleration_rhs(
    p: &SuspensionParams,
    x: &StateVector,
    input: &MountAccelInput,
) -> StateVector {
    let [theta, s, theta_rate, s_rate] = *x;
    let m = p.mass_kg;
    let mg = m * p.g_m_per_s2;
    let (sin_t, cos_t) = theta.sin_cos();
    let (sin_phi, cos_phi) = input.roll_rad.sin_cos();
    let g = lateral_absorber_trig(p, sin_t, cos_t, s, sin_phi, cos_phi);
    let f = absorber_tension_n(p, &g, theta_rate, s_rate, input.roll_rate_rad_per_s);
    let q_theta = -f * g.dl_dtheta_m_per_rad;
    let q_s = -f * g.dl_ds - p.c_vert * s_rate;
    let (ydd, zdd) = (input.sway_accel_m_per_s2, input.heave_accel_m_per_s2);
    let theta_acc =
        (-2.0 * m * s * s_rate * theta_rate - m * s * (ydd * cos_t + zdd * sin_t) - mg * s * sin_t
            + q_theta)
            / (p.inertia_kg_m2 + m * s * s);
    let s_acc = (m * s * theta_rate * theta_rate - m * (ydd * sin_t - zdd * cos_t)
        + mg * (cos_t - 1.0)
        - p.k_vert * (s - p.s0_m)
        + q_s)
        / m;
    [theta_rate, s_rate, theta_acc, s_acc]
}

/// Total energy with the support frame fixed and level, J: kinetic energy, gravity, the
/// preloaded vertical spring and the lateral spring, T + V + ½ K_l (L − w_A)².
///
/// Conserved when both dampers are zero (suspension-model.md section 5.4).
pub fn fixed_base_energy_j(p: &SuspensionParams, state: &BoomState) -> f64 {
    let m = p.mass_kg;
    let (sin_t, cos_t) = state.theta_rad.sin_cos();
    let s = state.s_m;
    let kinetic = 0.5
        * (m * (state.s_rate_m_per_s * state.s_rate_m_per_s
            + s * s * state.theta_rate_rad_per_s * state.theta_rate_rad_per_s)
            + p.inertia_kg_m2 * state.theta_rate_rad_per_s * state.theta_rate_rad_per_s);
    let spring_stretch = s - p.s0_m + p.vertical_preload_deflection_m();
    let gravity_and_vertical =
        -m * p.g_m_per_s2 * s * cos_t + 0.5 * p.k_vert * spring_stretch * spring_stretch;
    let g = lateral_absorber_trig(p, sin_t, cos_t, s, 0.0, 1.0);
    let lateral = 0.5 * p.k_lat * (g.length_m - p.w_a_m) * (g.length_m - p.w_a_m);
    kinetic + gravity_and_vertical + lateral
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equilibrium_at_rest_has_zero_rates_in_both_forms() {
        for p in [SuspensionParams::initial(), SuspensionParams::optimum()] {
            let x = [0.0, p.s0_m, 0.0, 0.0];
            assert_eq!(momentum_rhs(&p, &x, &MountInput::AT_REST), [0.0; 4]);
            assert_eq!(
                acceleration_rhs(&p, &x, &MountAccelInput::default()),
                [0.0; 4]
            );
        }
    }

    #[test]
    fn signs_follow_section_5_1() {
        let p = SuspensionParams::initial();
        let x = [0.0, p.s0_m, 0.0, 0.0];
        // Base accelerating up: the boom lags, s grows (u negative).
        let up = MountAccelInput {
            heave_accel_m_per_s2: 1.0,
            ..Default::default()
        };
        assert!(acceleration_rhs(&p, &x, &up)[3] > 0.0);
        // Base accelerating left: P swings right, θ̈ < 0.
        let left = MountAccelInput {
            sway_accel_m_per_s2: 1.0,
            ..Default::default()
        };
        assert!(acceleration_rhs(&p, &x, &left)[2] < 0.0);
        // Boom tilted left side up: gravity and the lateral absorber pull it back.
        let tilted = [0.1, p.s0_m, 0.0, 0.0];
        assert!(acceleration_rhs(&p, &tilted, &MountAccelInput::default())[2] < 0.0);
    }

    #[test]
    fn momentum_and_velocity_states_round_trip() {
        let p = SuspensionParams::optimum();
        let input = MountInput {
            roll_rad: 0.02,
            roll_rate_rad_per_s: -0.1,
            sway_rate_m_per_s: 0.3,
            heave_rate_m_per_s: -0.2,
        };
        let b = BoomState {
            theta_rad: 0.05,
            s_m: 1.08,
            theta_rate_rad_per_s: 0.2,
            s_rate_m_per_s: -0.04,
        };
        let back = b.to_momentum(&p, &input).to_boom_state(&p, &input);
        for (a, c) in b.to_array().iter().zip(back.to_array()) {
            assert!((a - c).abs() < 1e-15, "{a} {c}");
        }
        assert!((b.displacement_m(&p) - 0.02).abs() < 1e-15);
    }

    #[test]
    fn energy_at_equilibrium_is_its_minimum() {
        let p = SuspensionParams::initial();
        let eq = BoomState {
            s_m: p.s0_m,
            ..Default::default()
        };
        let e0 = fixed_base_energy_j(&p, &eq);
        for (dt, ds) in [(0.01, 0.0), (-0.01, 0.0), (0.0, 0.01), (0.0, -0.01)] {
            let x = BoomState {
                theta_rad: dt,
                s_m: p.s0_m + ds,
                ..Default::default()
            };
            assert!(fixed_base_energy_j(&p, &x) > e0);
        }
        // Linear stiffnesses: ½ k_θ θ² and ½ K_v δs².
        let k_theta = p.gravity_roll_stiffness_n_m_per_rad() + p.k_lat * p.h_a_m * p.h_a_m;
        let tilt = BoomState {
            theta_rad: 1e-3,
            ..eq
        };
        let de = fixed_base_energy_j(&p, &tilt) - e0;
        assert!((de / (0.5 * k_theta * 1e-6) - 1.0).abs() < 1e-5, "{de}");
    }
}
