//! The mock rig's boom truth: the pendulum suspension driven by the simulated platform's
//! motion at the pivot, with its own parameters and an optional pivot friction that the
//! daemon's model does not have.
//!
//! It integrates the same momentum-form equations as [`crate::physics::SuspensionModel`]
//! ([`crate::physics::model::momentum_rhs`], classic RK4) with one addition: a Coulomb-like
//! friction torque at the pivot, smoothed so the right-hand side stays continuous,
//!
//! ```text
//! τ_f = −T_f · tanh((θ̇ − φ̇_v) / ω_s)
//! ```
//!
//! acting on the roll of the rod relative to the support frame. The relative rotation θ − φ_v
//! is what the pivot bearing sees, so its virtual work is τ_f·δθ with φ_v prescribed: τ_f
//! enters as an extra generalised force Q_θ, i.e. it is added to ṗ_θ. With T_f = 0 the
//! right-hand side is exactly the model's. The physics stepper itself is untouched.
//!
//! Unlike the daemon's streaming model, the truth knows its input at both ends of a step
//! (the platform truth before and after the drives moved), so it interpolates linearly over
//! the step instead of running a sample behind; a long step is split into sub-steps of at
//! most [`SimulatedBoom::max_substep_s`]. Allocation-free.

use crate::physics::integrate::rk4_step;
use crate::physics::model::{StateVector, momentum_rhs};
use crate::physics::{
    BoomOutput, BoomState, MomentumState, MountInput, PhysicsError, StepFault, SuspensionParams,
};

/// Default longest integration sub-step, s (1 kHz; RK4 is accurate to ≈ 1e-9 there).
pub const DEFAULT_MAX_SUBSTEP_S: f64 = 1e-3;

/// Most sub-steps one [`SimulatedBoom::advance`] takes (bounds the work of a huge step).
pub const MAX_SUBSTEPS: u32 = 100_000;

/// Smoothed Coulomb friction of the pendulum pivot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PivotFriction {
    /// Friction torque at full slip, N·m (0: none).
    pub torque_n_m: f64,
    /// Relative roll rate at which tanh reaches 76 % of the full torque, rad/s (> 0).
    pub smoothing_rad_per_s: f64,
}

impl PivotFriction {
    /// No friction (the model's assumption).
    pub const NONE: Self = Self {
        torque_n_m: 0.0,
        smoothing_rad_per_s: 1.0,
    };

    /// The friction torque on θ for a rod roll rate `relative_rate_rad_per_s` relative to
    /// the support frame, N·m (opposes the relative motion).
    #[inline]
    pub fn torque_on_roll_n_m(&self, relative_rate_rad_per_s: f64) -> f64 {
        if self.torque_n_m == 0.0 {
            return 0.0;
        }
        -self.torque_n_m * (relative_rate_rad_per_s / self.smoothing_rad_per_s).tanh()
    }

    fn validate(&self) -> Result<(), PhysicsError> {
        if !(self.torque_n_m.is_finite() && self.torque_n_m >= 0.0) {
            return Err(PhysicsError::InvalidArgument {
                name: "pivot_friction_torque_n_m",
                value: self.torque_n_m,
                reason: "must be a finite number of at least 0",
            });
        }
        if !(self.smoothing_rad_per_s.is_finite() && self.smoothing_rad_per_s > 0.0) {
            return Err(PhysicsError::InvalidArgument {
                name: "pivot_friction_smoothing_rad_per_s",
                value: self.smoothing_rad_per_s,
                reason: "must be a finite number greater than 0",
            });
        }
        Ok(())
    }
}

/// Right-hand side of the momentum form plus the pivot friction torque.
#[inline]
pub fn momentum_rhs_with_friction(
    p: &SuspensionParams,
    friction: &PivotFriction,
    x: &StateVector,
    input: &MountInput,
) -> StateVector {
    let mut d = momentum_rhs(p, x, input);
    // d[0] is θ̇, recovered from the momenta.
    d[2] += friction.torque_on_roll_n_m(d[0] - input.roll_rate_rad_per_s);
    d
}

/// The simulated boom.
#[derive(Debug, Clone)]
pub struct SimulatedBoom {
    params: SuspensionParams,
    friction: PivotFriction,
    max_substep_s: f64,
    /// Momentum-form state `[θ, s, p_θ, p_s]`.
    state: StateVector,
    /// The mount input at the state's time.
    input: MountInput,
}

impl SimulatedBoom {
    /// A boom at static equilibrium (θ = 0, s = s0, at rest) on a level support frame at
    /// rest.
    pub fn new(
        params: SuspensionParams,
        friction: PivotFriction,
        max_substep_s: f64,
    ) -> Result<Self, PhysicsError> {
        params.validate()?;
        friction.validate()?;
        if !(max_substep_s.is_finite() && max_substep_s > 0.0 && max_substep_s <= 0.01) {
            return Err(PhysicsError::InvalidArgument {
                name: "max_substep_s",
                value: max_substep_s,
                reason: "must be greater than 0 and at most 0.01 s",
            });
        }
        let input = MountInput::AT_REST;
        Ok(Self {
            state: BoomState::equilibrium(&params)
                .to_momentum(&params, &input)
                .to_array(),
            params,
            friction,
            max_substep_s,
            input,
        })
    }

    /// Puts the boom into `boom` (velocity form: absolute roll rate, slide rate relative to
    /// the rod) under the current mount input.
    pub fn reset(&mut self, boom: BoomState) {
        self.state = boom.to_momentum(&self.params, &self.input).to_array();
    }

    /// Replaces the mount input without integrating (e.g. at start-up, when the platform
    /// truth first becomes known); the boom's velocities are kept.
    pub fn set_input(&mut self, input: MountInput) {
        let boom = self.boom_state();
        self.input = input;
        self.reset(boom);
    }

    /// Integrates over `dt_s` with the mount input moving linearly from the current one to
    /// `end`. A refused step leaves the boom as it was.
    pub fn advance(&mut self, dt_s: f64, end: &MountInput) -> Result<(), StepFault> {
        if !end.is_finite() {
            return Err(StepFault::NonFiniteInput);
        }
        if !(dt_s.is_finite() && dt_s > 0.0) {
            self.set_input(*end);
            return Ok(());
        }
        let n = (dt_s / self.max_substep_s)
            .ceil()
            .clamp(1.0, f64::from(MAX_SUBSTEPS)) as u32;
        let h = dt_s / f64::from(n);
        let start = self.input;
        let mut x = self.state;
        for k in 0..n {
            let (f0, f1) = (f64::from(k) / f64::from(n), f64::from(k + 1) / f64::from(n));
            x = rk4_step(&x, h, |point, x| {
                let f = f0 + (f1 - f0) * point.fraction();
                let input = lerp(&start, end, f);
                momentum_rhs_with_friction(&self.params, &self.friction, x, &input)
            });
        }
        if !x.iter().all(|v| v.is_finite()) {
            return Err(StepFault::Diverged);
        }
        self.state = x;
        self.input = *end;
        Ok(())
    }

    /// The boom in velocity form.
    pub fn boom_state(&self) -> BoomState {
        MomentumState::from_array(&self.state).to_boom_state(&self.params, &self.input)
    }

    /// Boom roll θ and centre displacement u = s0 − s.
    pub fn output(&self) -> BoomOutput {
        BoomOutput {
            roll_rad: self.state[0],
            disp_m: self.params.s0_m - self.state[1],
        }
    }

    /// The friction torque acting now, N·m.
    pub fn friction_torque_n_m(&self) -> f64 {
        let b = self.boom_state();
        self.friction
            .torque_on_roll_n_m(b.theta_rate_rad_per_s - self.input.roll_rate_rad_per_s)
    }

    /// The mount input at the boom's time.
    pub fn input(&self) -> &MountInput {
        &self.input
    }

    /// The truth's parameters.
    pub fn params(&self) -> &SuspensionParams {
        &self.params
    }

    /// The pivot friction.
    pub fn friction(&self) -> &PivotFriction {
        &self.friction
    }

    /// Longest integration sub-step, s.
    pub fn max_substep_s(&self) -> f64 {
        self.max_substep_s
    }
}

#[inline]
fn lerp(a: &MountInput, b: &MountInput, f: f64) -> MountInput {
    MountInput {
        roll_rad: a.roll_rad + (b.roll_rad - a.roll_rad) * f,
        roll_rate_rad_per_s: a.roll_rate_rad_per_s
            + (b.roll_rate_rad_per_s - a.roll_rate_rad_per_s) * f,
        sway_rate_m_per_s: a.sway_rate_m_per_s + (b.sway_rate_m_per_s - a.sway_rate_m_per_s) * f,
        heave_rate_m_per_s: a.heave_rate_m_per_s
            + (b.heave_rate_m_per_s - a.heave_rate_m_per_s) * f,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::{Interpolation, SuspensionModel, roll_release_state};

    /// Roll-plus-heave input that is linear within each 2 ms sample, so the stepper's linear
    /// interpolation and the truth's see the same input function.
    fn input_at(t: f64) -> MountInput {
        let w = std::f64::consts::TAU * 0.4;
        MountInput {
            roll_rad: 0.03 * (w * t).sin(),
            roll_rate_rad_per_s: 0.03 * w * (w * t).cos(),
            sway_rate_m_per_s: -0.03 * w * (w * t).cos(),
            heave_rate_m_per_s: 0.02 * (1.3 * t).cos(),
        }
    }

    #[test]
    fn without_friction_it_is_the_model() {
        let p = SuspensionParams::initial();
        let dt = 2e-3;
        let mut model = SuspensionModel::new(p, dt, Interpolation::Linear).unwrap();
        let mut truth = SimulatedBoom::new(p, PivotFriction::NONE, dt).unwrap();
        model.step(&input_at(0.0)).unwrap();
        truth.set_input(input_at(0.0));
        for k in 1..=5000 {
            let u = input_at(f64::from(k) * dt);
            let m = model.step(&u).unwrap();
            truth.advance(dt, &u).unwrap();
            let t = truth.output();
            assert!((m.roll_rad - t.roll_rad).abs() < 1e-12, "{k}");
            assert!((m.disp_m - t.disp_m).abs() < 1e-12, "{k}");
        }
    }

    #[test]
    fn substeps_converge_to_the_fine_solution() {
        let p = SuspensionParams::optimum();
        let start = roll_release_state(&p, 0.05).unwrap();
        let run = |substep: f64| {
            let mut b = SimulatedBoom::new(p, PivotFriction::NONE, substep).unwrap();
            b.reset(start);
            for _ in 0..100 {
                b.advance(0.02, &MountInput::AT_REST).unwrap();
            }
            b.output().roll_rad
        };
        let coarse = run(0.01);
        let fine = run(1e-3);
        // 2 s in: RK4 at 10 ms is already within 1e-8 rad of 1 ms.
        assert!((coarse - fine).abs() < 1e-8, "{coarse} {fine}");
    }

    #[test]
    fn friction_dissipates_and_leaves_a_dead_band() {
        let p = SuspensionParams::initial();
        let start = roll_release_state(&p, 0.0995).unwrap();
        let run = |friction: PivotFriction| {
            let mut b = SimulatedBoom::new(p, friction, 1e-3).unwrap();
            b.reset(start);
            let mut peak_after_first = 0.0_f64;
            for k in 0..15_000 {
                b.advance(1e-3, &MountInput::AT_REST).unwrap();
                if k > 1_500 {
                    peak_after_first = peak_after_first.max(b.output().roll_rad.abs());
                }
            }
            (peak_after_first, b.output().roll_rad)
        };
        let (free_peak, _) = run(PivotFriction::NONE);
        let f = PivotFriction {
            torque_n_m: 300.0,
            smoothing_rad_per_s: 1e-3,
        };
        let (rubbing_peak, rest) = run(f);
        // Doc section 8.2: the frictionless first overshoot is −2.378° (0.0415 rad).
        assert!(
            (free_peak - 2.378f64.to_radians()).abs() < 2e-4,
            "{free_peak}"
        );
        // During the first half swing friction shifts the centre of the motion by
        // c = T/k_θ towards the start, so the overshoot |θ1| = r·(θ0 − c) − c with the
        // frictionless ratio r = |θ1|/θ0: friction costs c·(1 + r).
        let k_theta = p.gravity_roll_stiffness_n_m_per_rad() + p.k_lat * p.h_a_m * p.h_a_m;
        let c = 300.0 / k_theta;
        let r = free_peak / start.theta_rad;
        let loss = free_peak - rubbing_peak;
        assert!(
            (loss / (c * (1.0 + r)) - 1.0).abs() < 0.03,
            "{loss} vs {}",
            c * (1.0 + r)
        );
        // It stops inside the dead band ±T/k_θ instead of at zero.
        assert!(rest.abs() <= 1.05 * 300.0 / k_theta, "{rest}");
    }

    #[test]
    fn friction_torque_opposes_relative_motion_and_is_bounded() {
        let f = PivotFriction {
            torque_n_m: 20.0,
            smoothing_rad_per_s: 0.01,
        };
        assert!(f.torque_on_roll_n_m(0.1) < 0.0);
        assert!(f.torque_on_roll_n_m(-0.1) > 0.0);
        assert_eq!(f.torque_on_roll_n_m(0.0), 0.0);
        assert!((f.torque_on_roll_n_m(1.0) + 20.0).abs() < 1e-9);
        assert_eq!(PivotFriction::NONE.torque_on_roll_n_m(5.0), 0.0);
        let bad = PivotFriction {
            torque_n_m: 1.0,
            smoothing_rad_per_s: 0.0,
        };
        assert!(SimulatedBoom::new(SuspensionParams::initial(), bad, 1e-3).is_err());
    }
}
