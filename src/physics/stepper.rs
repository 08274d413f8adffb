//! The streaming, real-time suspension model (suspension-model.md section 9).
//!
//! [`SuspensionModel`] runs RK4 on the momentum form at a fixed step, the control period.
//! Sample k of the mount motion belongs to t_k = t_0 + k·dt; when it arrives the model
//! advances from t_{k−1} to t_k (one sample of latency), evaluating the inputs at the half
//! step by quadratic interpolation over samples k−2, k−1, k (linear between k−1 and k for
//! the first step, or always if so configured). [`SuspensionModel::step`] is allocation-free
//! and does a fixed amount of work; it is meant to be called once per control tick.

use super::integrate::rk4_momentum_step_prepared;
use super::model::{BoomState, MomentumState, MountInput, PreparedInput, StateVector};
use super::{PhysicsError, SuspensionParams};

/// Largest accepted model step, s. The model's fastest mode is ≈ 4 rad/s, so RK4 would be
/// stable far beyond this; the bound only catches unit mistakes (ms given as s).
pub const MAX_DT_S: f64 = 0.05;

/// How the stepper reconstructs the inputs at the half step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Interpolation {
    /// Quadratic through samples k−2, k−1, k (the recommended scheme, ≈ 1e-9 relative).
    #[default]
    Quadratic,
    /// Linear between samples k−1 and k (≈ 5e-7 relative at 1 kHz).
    Linear,
}

/// The model's outputs at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BoomOutput {
    /// Boom roll θ, rad (absolute; what the boom IMU measures).
    pub roll_rad: f64,
    /// Boom-centre displacement u = s0 − s, m (positive up the rod; what the LVDT measures).
    pub disp_m: f64,
}

/// Why a sample was refused by [`SuspensionModel::step`]. The model state is unchanged.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum StepFault {
    /// A component of the input sample is NaN or infinite.
    #[error("suspension model: mount input sample is not finite")]
    NonFiniteInput,
    /// The step produced a non-finite state (inputs far outside the model's range).
    #[error("suspension model: state diverged")]
    Diverged,
}

/// The streaming pendulum-suspension model.
#[derive(Debug, Clone)]
pub struct SuspensionModel {
    params: SuspensionParams,
    dt_s: f64,
    interpolation: Interpolation,
    /// Momentum-form state at the time of the last accepted sample.
    state: StateVector,
    /// Initial state in velocity form, converted when the first sample (t_0) arrives.
    initial: BoomState,
    /// Sample k−2 (valid once two samples have been taken).
    older: MountInput,
    /// Sample k−1 with its roll trig.
    last: PreparedInput,
    samples: u64,
}

impl SuspensionModel {
    /// A model at static equilibrium (θ = 0, s = s0, at rest), stepping every `dt_s` seconds.
    pub fn new(
        params: SuspensionParams,
        dt_s: f64,
        interpolation: Interpolation,
    ) -> Result<Self, PhysicsError> {
        params.validate()?;
        if !(dt_s.is_finite() && dt_s > 0.0 && dt_s <= MAX_DT_S) {
            return Err(PhysicsError::InvalidArgument {
                name: "dt_s",
                value: dt_s,
                reason: "must be greater than 0 and at most 0.05 s",
            });
        }
        let initial = BoomState {
            s_m: params.s0_m,
            ..BoomState::default()
        };
        Ok(Self {
            params,
            dt_s,
            interpolation,
            state: initial
                .to_momentum(&params, &MountInput::AT_REST)
                .to_array(),
            initial,
            older: MountInput::AT_REST,
            last: PreparedInput::new(MountInput::AT_REST),
            samples: 0,
        })
    }

    /// Restarts the model from `initial` (velocity form); the next sample becomes t_0.
    ///
    /// The momenta are formed with the mount velocity of that first sample, so `initial`'s
    /// rates are the boom's own (absolute roll rate, slide rate relative to the rod).
    pub fn reset(&mut self, initial: BoomState) {
        self.initial = initial;
        self.samples = 0;
    }

    /// Restarts from a measured boom roll and centre displacement (IMU θ, LVDT u), boom at
    /// rest; the next sample becomes t_0. Use this at a release instant on the rig.
    pub fn reset_from_measured(&mut self, roll_rad: f64, disp_m: f64) {
        self.reset(BoomState::from_measured(&self.params, roll_rad, disp_m));
    }

    /// Replaces the parameters, keeping the boom's position and velocities.
    pub fn set_params(&mut self, params: SuspensionParams) -> Result<(), PhysicsError> {
        params.validate()?;
        let boom = self.boom_state();
        self.params = params;
        if self.samples == 0 {
            self.initial = boom;
        } else {
            self.state = boom.to_momentum(&params, &self.last.input).to_array();
        }
        Ok(())
    }

    /// Takes mount sample k and returns the model outputs at t_k.
    ///
    /// The first sample after construction or [`reset`](Self::reset) only fixes t_0 and the
    /// initial momenta. A refused sample leaves the model as it was, so the caller can step
    /// again with a substitute (e.g. the previous sample) to keep the time base.
    pub fn step(&mut self, sample: &MountInput) -> Result<BoomOutput, StepFault> {
        if !sample.is_finite() {
            return Err(StepFault::NonFiniteInput);
        }
        let end = PreparedInput::new(*sample);
        if self.samples == 0 {
            self.state = self.initial.to_momentum(&self.params, sample).to_array();
        } else {
            let start = &self.last.input;
            let half_input = if self.samples >= 2 && self.interpolation == Interpolation::Quadratic
            {
                // Lagrange weights at t_{k−1} + h/2 for nodes t_{k−2}, t_{k−1}, t_k.
                MountInput::combine(-0.125, &self.older, 0.75, start, 0.375, sample)
            } else {
                MountInput::midpoint(start, sample)
            };
            let half = PreparedInput::near(half_input, &self.last);
            let next = rk4_momentum_step_prepared(
                &self.params,
                &self.state,
                self.dt_s,
                &self.last,
                &half,
                &end,
            );
            if !next.iter().all(|v| v.is_finite()) {
                return Err(StepFault::Diverged);
            }
            self.state = next;
            self.older = self.last.input;
        }
        self.last = end;
        self.samples += 1;
        Ok(self.output())
    }

    /// The outputs at the time of the last accepted sample.
    pub fn output(&self) -> BoomOutput {
        if self.samples == 0 {
            return BoomOutput {
                roll_rad: self.initial.theta_rad,
                disp_m: self.initial.displacement_m(&self.params),
            };
        }
        BoomOutput {
            roll_rad: self.state[0],
            disp_m: self.params.s0_m - self.state[1],
        }
    }

    /// The full state in velocity form at the time of the last accepted sample.
    pub fn boom_state(&self) -> BoomState {
        if self.samples == 0 {
            return self.initial;
        }
        MomentumState::from_array(&self.state).to_boom_state(&self.params, &self.last.input)
    }

    /// The momentum-form state (θ, s, p_θ, p_s); `None` before the first sample.
    pub fn momentum_state(&self) -> Option<MomentumState> {
        (self.samples > 0).then(|| MomentumState::from_array(&self.state))
    }

    /// Samples accepted since construction or the last reset.
    pub fn samples_taken(&self) -> u64 {
        self.samples
    }

    /// Time of the last accepted sample since t_0, s (0 before the second sample).
    pub fn time_s(&self) -> f64 {
        self.samples.saturating_sub(1) as f64 * self.dt_s
    }

    /// The fixed step, s.
    pub fn dt_s(&self) -> f64 {
        self.dt_s
    }

    /// The interpolation scheme in use.
    pub fn interpolation(&self) -> Interpolation {
        self.interpolation
    }

    /// The model parameters.
    pub fn params(&self) -> &SuspensionParams {
        &self.params
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_bad_steps() {
        let p = SuspensionParams::initial();
        for dt in [0.0, -1e-3, f64::NAN, 1.0] {
            assert!(
                SuspensionModel::new(p, dt, Interpolation::Quadratic).is_err(),
                "{dt}"
            );
        }
    }

    #[test]
    fn first_sample_fixes_t0_and_later_samples_advance() {
        let p = SuspensionParams::initial();
        let mut m = SuspensionModel::new(p, 1e-3, Interpolation::Quadratic).unwrap();
        m.reset(BoomState {
            theta_rad: 0.05,
            s_m: p.s0_m,
            ..Default::default()
        });
        let out0 = m.step(&MountInput::AT_REST).unwrap();
        assert_eq!(out0.roll_rad, 0.05);
        assert_eq!(m.time_s(), 0.0);
        let out1 = m.step(&MountInput::AT_REST).unwrap();
        assert!(out1.roll_rad < 0.05);
        assert_eq!(m.samples_taken(), 2);
        assert!((m.time_s() - 1e-3).abs() < 1e-18);
    }

    #[test]
    fn refused_sample_leaves_the_state_alone() {
        let p = SuspensionParams::optimum();
        let mut m = SuspensionModel::new(p, 2e-3, Interpolation::Linear).unwrap();
        m.reset_from_measured(0.02, 0.01);
        m.step(&MountInput::AT_REST).unwrap();
        let before = m.boom_state();
        let bad = MountInput {
            heave_rate_m_per_s: f64::NAN,
            ..MountInput::AT_REST
        };
        assert_eq!(m.step(&bad), Err(StepFault::NonFiniteInput));
        assert_eq!(m.boom_state(), before);
        assert_eq!(m.samples_taken(), 1);
    }

    #[test]
    fn set_params_keeps_position_and_velocity() {
        let p = SuspensionParams::initial();
        let mut m = SuspensionModel::new(p, 1e-3, Interpolation::Quadratic).unwrap();
        m.reset_from_measured(0.05, 0.0);
        let moving = MountInput {
            sway_rate_m_per_s: 0.1,
            ..MountInput::AT_REST
        };
        for _ in 0..100 {
            m.step(&moving).unwrap();
        }
        let before = m.boom_state();
        m.set_params(SuspensionParams::optimum()).unwrap();
        let after = m.boom_state();
        for (a, b) in before.to_array().iter().zip(after.to_array()) {
            assert!((a - b).abs() < 1e-12);
        }
    }
}
