//! Initial states (suspension-model.md section 8.1) and free responses after a release.
//!
//! * static equilibrium: θ = 0, s = s0, at rest;
//! * roll release: θ0 given, at rest, s at the along-rod equilibrium with θ held by a pure
//!   external moment (the lateral absorber, stretched by the tilt, pulls the centre frame up
//!   the rod);
//! * heave release: θ = 0, s = s0 − lift, at rest;
//! * measured: θ and u from the IMU and LVDT at the release instant, at rest — what the
//!   daemon uses, because a real release cable or crane also pushes along the rod.

use crate::csv::CsvWriter;

use super::geometry::lateral_absorber;
use super::stepper::{Interpolation, SuspensionModel};
use super::{BoomState, MountInput, PhysicsError, SuspensionParams};

/// Largest number of steps a free-response run may take (guards against absurd CLI input).
pub const MAX_RUN_STEPS: usize = 20_000_000;

impl BoomState {
    /// Static equilibrium: θ = 0, s = s0, at rest.
    pub fn equilibrium(p: &SuspensionParams) -> Self {
        Self {
            s_m: p.s0_m,
            ..Self::default()
        }
    }

    /// A state from measured boom roll θ (IMU, rad) and centre displacement u (LVDT, m),
    /// boom at rest.
    pub fn from_measured(p: &SuspensionParams, roll_rad: f64, disp_m: f64) -> Self {
        Self {
            theta_rad: roll_rad,
            s_m: p.s0_m - disp_m,
            ..Self::default()
        }
    }
}

/// Residual along-rod force at rest with the frame level, N, and its derivative with
/// respect to s, N/m: m g (cos θ − 1) − K_v (s − s0) − K_l (L − w_A) ∂L/∂s.
fn along_rod_force(p: &SuspensionParams, theta_rad: f64, s_m: f64) -> (f64, f64) {
    let g = lateral_absorber(p, theta_rad, s_m, 0.0);
    let tension = p.k_lat * (g.length_m - p.w_a_m);
    let force = p.mass_kg * p.g_m_per_s2 * (theta_rad.cos() - 1.0)
        - p.k_vert * (s_m - p.s0_m)
        - tension * g.dl_ds;
    // ∂Δ/∂s = e_r, a unit vector, so ∂²L/∂s² = (1 − (∂L/∂s)²) / L.
    let d2l_ds2 = (1.0 - g.dl_ds * g.dl_ds) / g.length_m;
    let slope = -p.k_vert - p.k_lat * g.dl_ds * g.dl_ds - tension * d2l_ds2;
    (force, slope)
}

/// Initial state of a roll release from `theta0_rad` (frame level and fixed, boom at rest),
/// with s solved by Newton's method for along-rod equilibrium with θ held.
pub fn roll_release_state(
    p: &SuspensionParams,
    theta0_rad: f64,
) -> Result<BoomState, PhysicsError> {
    p.validate()?;
    if !(theta0_rad.is_finite() && theta0_rad.abs() < std::f64::consts::FRAC_PI_2) {
        return Err(PhysicsError::InvalidArgument {
            name: "theta0_rad",
            value: theta0_rad,
            reason: "must be finite and within ±90°",
        });
    }
    let mut s = p.s0_m;
    let mut residual = f64::INFINITY;
    for _ in 0..50 {
        let (force, slope) = along_rod_force(p, theta0_rad, s);
        residual = force;
        let step = force / slope;
        s -= step;
        if !s.is_finite() {
            break;
        }
        if step.abs() <= 1e-15 * s.abs() {
            return Ok(BoomState {
                theta_rad: theta0_rad,
                s_m: s,
                ..BoomState::default()
            });
        }
    }
    Err(PhysicsError::NoConvergence {
        what: "roll release initial state",
        residual_n: residual,
    })
}

/// Initial state of a heave release: boom raised by `lift_m` up the rod (s = s0 − lift),
/// θ = 0, at rest.
pub fn heave_release_state(p: &SuspensionParams, lift_m: f64) -> Result<BoomState, PhysicsError> {
    p.validate()?;
    if !(lift_m.is_finite() && lift_m.abs() < p.s0_m) {
        return Err(PhysicsError::InvalidArgument {
            name: "lift_m",
            value: lift_m,
            reason: "must be finite and shorter than s0 in magnitude",
        });
    }
    Ok(BoomState {
        s_m: p.s0_m - lift_m,
        ..BoomState::equilibrium(p)
    })
}

/// A free response sampled at a fixed step.
#[derive(Debug, Clone, PartialEq)]
pub struct FreeResponse {
    /// Time since release, s.
    pub time_s: Vec<f64>,
    /// Boom roll θ, rad.
    pub roll_rad: Vec<f64>,
    /// Boom-centre displacement u, m.
    pub disp_m: Vec<f64>,
}

/// The response from `initial` with the support frame fixed and level, for `duration_s`
/// at step `dt_s` (RK4 on the momentum form, the same stepper the daemon runs).
pub fn free_response(
    p: &SuspensionParams,
    initial: BoomState,
    duration_s: f64,
    dt_s: f64,
) -> Result<FreeResponse, PhysicsError> {
    let mut model = SuspensionModel::new(*p, dt_s, Interpolation::Quadratic)?;
    if !(duration_s.is_finite() && duration_s > 0.0) {
        return Err(PhysicsError::InvalidArgument {
            name: "duration_s",
            value: duration_s,
            reason: "must be greater than 0",
        });
    }
    let steps = (duration_s / dt_s).round();
    if steps > MAX_RUN_STEPS as f64 {
        return Err(PhysicsError::InvalidArgument {
            name: "duration_s",
            value: duration_s,
            reason: "needs more than 20 000 000 steps at this dt_s",
        });
    }
    let n = steps as usize + 1;
    model.reset(initial);
    let mut out = FreeResponse {
        time_s: Vec::with_capacity(n),
        roll_rad: Vec::with_capacity(n),
        disp_m: Vec::with_capacity(n),
    };
    for k in 0..n {
        let y = model
            .step(&MountInput::AT_REST)
            .map_err(|_| PhysicsError::InvalidArgument {
                name: "initial state",
                value: initial.theta_rad,
                reason: "makes the model diverge",
            })?;
        out.time_s.push(k as f64 * dt_s);
        out.roll_rad.push(y.roll_rad);
        out.disp_m.push(y.disp_m);
    }
    Ok(out)
}

/// Column names of a free-response CSV file.
pub const RELEASE_COLUMNS: [&str; 3] = ["time_s", "boom_roll_deg", "boom_disp_mm"];

/// A free response as CSV text with the columns [`RELEASE_COLUMNS`] (degrees, millimetres).
pub fn release_csv(r: &FreeResponse) -> String {
    let mut w = CsvWriter::with_header(&RELEASE_COLUMNS);
    for ((t, theta), u) in r.time_s.iter().zip(&r.roll_rad).zip(&r.disp_m) {
        w.number(*t).number(theta.to_degrees()).number(u * 1e3);
        w.end_row();
    }
    w.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn roll_release_state_is_an_along_rod_equilibrium() {
        let p = SuspensionParams::initial();
        let x = roll_release_state(&p, 0.1).unwrap();
        let (force, _) = along_rod_force(&p, 0.1, x.s_m);
        assert!(force.abs() < 1e-9, "{force}");
        // The stretched absorber pulls the centre frame up the rod.
        assert!(x.displacement_m(&p) > 0.0);
        assert_eq!(
            roll_release_state(&p, 0.0).unwrap(),
            BoomState::equilibrium(&p)
        );
    }

    #[test]
    fn newton_slope_matches_a_finite_difference() {
        let p = SuspensionParams::optimum();
        let (s, h) = (1.07, 1e-6);
        let (_, slope) = along_rod_force(&p, 0.12, s);
        let fd =
            (along_rod_force(&p, 0.12, s + h).0 - along_rod_force(&p, 0.12, s - h).0) / (2.0 * h);
        assert!((slope / fd - 1.0).abs() < 1e-7, "{slope} {fd}");
    }

    #[test]
    fn bad_release_arguments_are_refused() {
        let p = SuspensionParams::initial();
        assert!(roll_release_state(&p, f64::NAN).is_err());
        assert!(roll_release_state(&p, 2.0).is_err());
        assert!(heave_release_state(&p, 2.0).is_err());
        let x = heave_release_state(&p, 0.05).unwrap();
        assert_eq!(x.s_m, 1.1 - 0.05);
        assert!(free_response(&p, x, -1.0, 1e-3).is_err());
        assert!(free_response(&p, x, 1e9, 1e-3).is_err());
    }

    #[test]
    fn csv_has_people_units() {
        let p = SuspensionParams::initial();
        let r = free_response(&p, heave_release_state(&p, 0.05).unwrap(), 0.002, 1e-3).unwrap();
        let text = release_csv(&r);
        let mut lines = text.lines();
        assert_eq!(lines.next(), Some("time_s,boom_roll_deg,boom_disp_mm"));
        assert_eq!(lines.next(), Some("0,0,50.00000000000004"));
        assert_eq!(text.lines().count(), 4);
    }
}
