//! Classic fourth-order Runge–Kutta steps for both forms of the model.
//!
//! The inputs are given at the three instants an RK4 step evaluates: the start, the half
//! step and the end. Where they come from (analytic functions, or interpolation of a sample
//! stream) is the caller's business; see [`super::SuspensionModel`] for the streaming case.
//! Allocation-free.

use super::SuspensionParams;
use super::model::{
    MountAccelInput, MountInput, PreparedInput, StateVector, acceleration_rhs, momentum_rhs_trig,
    sin_cos_near,
};

/// Mount inputs at the start, middle and end of one step (momentum form).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepInputs {
    /// At the start of the step.
    pub start: MountInput,
    /// At the half step.
    pub half: MountInput,
    /// At the end of the step.
    pub end: MountInput,
}

/// Mount inputs at the start, middle and end of one step (acceleration form).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AccelStepInputs {
    /// At the start of the step.
    pub start: MountAccelInput,
    /// At the half step.
    pub half: MountAccelInput,
    /// At the end of the step.
    pub end: MountAccelInput,
}

/// The instant within a step at which RK4 evaluates the right-hand side.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepPoint {
    /// The start of the step.
    Start,
    /// The half step (stages 2 and 3).
    Half,
    /// The end of the step.
    End,
}

impl StepPoint {
    /// The instant as a fraction of the step: 0, ½ or 1.
    pub fn fraction(self) -> f64 {
        match self {
            Self::Start => 0.0,
            Self::Half => 0.5,
            Self::End => 1.0,
        }
    }

    #[inline]
    fn pick<'a, T>(self, start: &'a T, half: &'a T, end: &'a T) -> &'a T {
        match self {
            Self::Start => start,
            Self::Half => half,
            Self::End => end,
        }
    }
}

/// One RK4 step of size `h` for `ẋ = f(point, x)`.
#[inline]
pub fn rk4_step<F>(x: &StateVector, h: f64, mut f: F) -> StateVector
where
    F: FnMut(StepPoint, &StateVector) -> StateVector,
{
    let k1 = f(StepPoint::Start, x);
    let x2 = axpy(x, 0.5 * h, &k1);
    let k2 = f(StepPoint::Half, &x2);
    let x3 = axpy(x, 0.5 * h, &k2);
    let k3 = f(StepPoint::Half, &x3);
    let x4 = axpy(x, h, &k3);
    let k4 = f(StepPoint::End, &x4);
    let w = h / 6.0;
    std::array::from_fn(|i| x[i] + w * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]))
}

#[inline]
fn axpy(x: &StateVector, a: f64, k: &StateVector) -> StateVector {
    std::array::from_fn(|i| x[i] + a * k[i])
}

/// One RK4 step of the momentum form, state `[θ, s, p_θ, p_s]`.
#[inline]
pub fn rk4_momentum_step(
    p: &SuspensionParams,
    x: &StateVector,
    h: f64,
    inputs: &StepInputs,
) -> StateVector {
    let start = PreparedInput::new(inputs.start);
    let half = PreparedInput::new(inputs.half);
    let end = PreparedInput::new(inputs.end);
    rk4_momentum_step_prepared(p, x, h, &start, &half, &end)
}

#[inline]
pub(crate) fn rk4_momentum_step_prepared(
    p: &SuspensionParams,
    x: &StateVector,
    h: f64,
    start: &PreparedInput,
    half: &PreparedInput,
    end: &PreparedInput,
) -> StateVector {
    // Every stage's sin θ / cos θ comes from the step's start by angle addition (one libm
    // call per step instead of four).
    let theta0 = x[0];
    let (sin0, cos0) = theta0.sin_cos();
    rk4_step(x, h, |point, xs| {
        let (sin_t, cos_t) = if point == StepPoint::Start {
            (sin0, cos0)
        } else {
            sin_cos_near(xs[0], theta0, sin0, cos0)
        };
        momentum_rhs_trig(p, xs, sin_t, cos_t, point.pick(start, half, end))
    })
}

/// One RK4 step of the acceleration form, state `[θ, s, θ̇, ṡ]`.
#[inline]
pub fn rk4_acceleration_step(
    p: &SuspensionParams,
    x: &StateVector,
    h: f64,
    inputs: &AccelStepInputs,
) -> StateVector {
    rk4_step(x, h, |point, x| {
        acceleration_rhs(p, x, point.pick(&inputs.start, &inputs.half, &inputs.end))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rk4_is_fourth_order_on_a_linear_oscillator() {
        // ẍ = −x from x = 1: error after t = 1 shrinks by 2⁴ when h halves.
        let f = |_: StepPoint, x: &StateVector| [x[1], -x[0], 0.0, 0.0];
        let err = |n: u32| {
            let h = 1.0 / f64::from(n);
            let mut x = [1.0, 0.0, 0.0, 0.0];
            for _ in 0..n {
                x = rk4_step(&x, h, f);
            }
            (x[0] - 1.0_f64.cos()).abs()
        };
        let ratio = err(20) / err(40);
        assert!((ratio - 16.0).abs() < 0.5, "{ratio}");
    }

    #[test]
    fn at_rest_at_equilibrium_nothing_moves() {
        let p = SuspensionParams::optimum();
        let x = [0.0, p.s0_m, 0.0, 0.0];
        assert_eq!(rk4_momentum_step(&p, &x, 1e-3, &StepInputs::default()), x);
        assert_eq!(
            rk4_acceleration_step(&p, &x, 1e-3, &AccelStepInputs::default()),
            x
        );
    }
}
