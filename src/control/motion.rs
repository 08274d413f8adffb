//! Jerk-limited point-to-point moves in pose space (engage, align, park), planned with Ruckig
//! (the `rsruckig` crate, 6 DOF on the stack).
//!
//! A move is planned once ([`MovePlanner::plan`]: one Ruckig calculation, no allocation once
//! the planner and the [`PoseMove`] exist) and then sampled every tick
//! ([`PoseMove::sample`]: pure evaluation). Moves use phase synchronisation, so a move from
//! rest to rest follows the straight line between the two poses in pose coordinates and every
//! DOF arrives at once.
//!
//! Per-DOF limits are derived from the leg limits ([`MoveLimits::for_move`]): with J the pose
//! Jacobian (leg rate per pose rate), leg i moves at `|Σ_k J_ik q̇_k| ≤ Σ_k |J_ik| |q̇_k|`.
//! From rest the move is the straight line q = q0 + s·Δ, so a single path-rate limit
//! `ṡ ≤ f · v_leg / max_i Σ_k |J_ik| |Δ_k|` (per-DOF limits in proportion to |Δ_k|) keeps every
//! leg below `f · v_leg`. From a moving state each of the n DOF that move gets a share
//! `f · v_leg / (n · max |J_·k|)`. Acceleration and jerk likewise (the J̇·q̇ term is what the
//! margin f leaves room for). |J_ik| is bounded by the largest entry of its column over the
//! move's end poses and the neutral pose, times [`JACOBIAN_MARGIN`]. Pre-flight still checks
//! the sampled leg rates; these limits only make it pass by construction.

use rsruckig::prelude::{
    InputParameter, Ruckig, RuckigError, RuckigErrorHandler, RuckigResult, Synchronization,
    Trajectory,
};

use crate::config::ActuatorLimits;
use crate::kinematics::{Hexapod, Pose};

/// Pose-space DOF count (surge, sway, heave, roll, pitch, yaw).
pub const DOF: usize = 6;

/// Fraction of the leg velocity, acceleration and jerk limits a planned move may use.
///
/// A quarter keeps the CSP following error of a move small (a position loop without velocity
/// feed-forward lags by about 2ζ/ω_n · v, ≈ 2.4 mm at 0.125 m/s for a 15 Hz loop), well
/// inside the supervisor's following-error limit, and gives engage moves of a few seconds
/// over the stroke, as rig users ask for.
pub const MOVE_LIMIT_FRACTION: f64 = 0.25;

/// Factor on the largest |J_ik| seen at the move's poses, for how J changes along the move.
pub const JACOBIAN_MARGIN: f64 = 1.25;

/// A DOF whose start and end differ by less than this (m or rad), starting and ending at
/// rest, does not count as moving.
const STILL_EPS: f64 = 1e-9;

/// Smallest per-DOF limit given to Ruckig (it needs positive limits; a DOF this slow is one
/// that hardly moves).
const MIN_DOF_LIMIT: f64 = 1e-9;

/// Pose, pose rate and pose acceleration (componentwise time derivatives of the pose
/// coordinates, in pose order).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MotionState {
    /// The pose.
    pub pose: Pose,
    /// d/dt of each pose coordinate (m/s, rad/s).
    pub velocity: [f64; DOF],
    /// d²/dt² of each pose coordinate (m/s², rad/s²).
    pub acceleration: [f64; DOF],
}

impl MotionState {
    /// At rest at `pose`.
    pub const fn at_rest(pose: Pose) -> Self {
        Self {
            pose,
            velocity: [0.0; DOF],
            acceleration: [0.0; DOF],
        }
    }

    /// Every component is finite.
    pub fn is_finite(&self) -> bool {
        self.pose.is_finite()
            && self.velocity.iter().all(|v| v.is_finite())
            && self.acceleration.iter().all(|v| v.is_finite())
    }
}

/// Per-DOF limits of a move.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MoveLimits {
    /// Largest |pose rate| per DOF.
    pub velocity: [f64; DOF],
    /// Largest |pose acceleration| per DOF.
    pub acceleration: [f64; DOF],
    /// Largest |pose jerk| per DOF.
    pub jerk: [f64; DOF],
}

impl MoveLimits {
    /// Conservative limits for a move between `from` and `to` (see the module notes).
    pub fn for_move(
        hexapod: &Hexapod,
        actuators: &ActuatorLimits,
        from: &MotionState,
        to: &Pose,
    ) -> Self {
        let mut col_max = [0.0_f64; DOF];
        for pose in [&from.pose, to, &Pose::NEUTRAL] {
            let j = hexapod.pose_jacobian(pose);
            for (k, m) in col_max.iter_mut().enumerate() {
                for i in 0..crate::config::LEGS {
                    let v = j[(i, k)].abs();
                    if v.is_finite() {
                        *m = m.max(v);
                    }
                }
            }
        }
        let (a, b) = (from.pose.to_array(), to.to_array());
        let delta: [f64; DOF] = std::array::from_fn(|k| (b[k] - a[k]).abs());
        let at_rest = from
            .velocity
            .iter()
            .chain(&from.acceleration)
            .all(|v| *v == 0.0);
        if at_rest {
            // Rest to rest on a straight line: q̇_k = ṡ·Δ_k, so leg i moves at most at
            // ṡ·Σ_k |J_ik|·|Δ_k|; one path-rate limit for all DOF, shared in proportion.
            let path: f64 = (0..DOF)
                .map(|k| JACOBIAN_MARGIN * col_max[k] * delta[k])
                .sum();
            if path > STILL_EPS {
                let per = |leg_limit: f64, k: usize| {
                    (MOVE_LIMIT_FRACTION * leg_limit / path * delta[k]).max(MIN_DOF_LIMIT)
                };
                return Self {
                    velocity: std::array::from_fn(|k| per(actuators.max_velocity_m_per_s, k)),
                    acceleration: std::array::from_fn(|k| {
                        per(actuators.max_acceleration_m_per_s2, k)
                    }),
                    jerk: std::array::from_fn(|k| per(actuators.max_jerk_m_per_s3, k)),
                };
            }
        }
        let moving = (0..DOF)
            .filter(|&k| {
                delta[k] > STILL_EPS || from.velocity[k] != 0.0 || from.acceleration[k] != 0.0
            })
            .count()
            .max(1) as f64;
        let share = |leg_limit: f64, k: usize| {
            MOVE_LIMIT_FRACTION * leg_limit / (moving * (JACOBIAN_MARGIN * col_max[k]).max(1e-3))
        };
        Self {
            velocity: std::array::from_fn(|k| share(actuators.max_velocity_m_per_s, k)),
            acceleration: std::array::from_fn(|k| share(actuators.max_acceleration_m_per_s2, k)),
            jerk: std::array::from_fn(|k| share(actuators.max_jerk_m_per_s3, k)),
        }
    }
}

/// Why a move could not be planned.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum MoveError {
    /// A start, target or limit value is not finite (or a limit not positive).
    #[error("move input is not finite or a limit is not positive")]
    InvalidInput,
    /// Ruckig found no trajectory.
    #[error("no jerk-limited trajectory found (Ruckig result {0})")]
    NoTrajectory(i32),
}

/// Error handler that neither formats nor stores the message (the calculation result code is
/// what the loop uses).
#[derive(Debug, Default, Clone, Copy)]
pub struct SilentErrors;

impl RuckigErrorHandler for SilentErrors {
    fn handle_validation_error(_message: &str) -> Result<(), RuckigError> {
        Ok(())
    }

    fn handle_calculator_error(_message: &str) -> Result<(), RuckigError> {
        Ok(())
    }
}

/// A planned move, sampled by time since its start.
#[derive(Debug, Clone)]
pub struct PoseMove {
    trajectory: Trajectory<DOF>,
    target: Pose,
    duration_s: f64,
}

impl Default for PoseMove {
    fn default() -> Self {
        Self::new()
    }
}

impl PoseMove {
    /// An empty move (zero duration at the neutral pose). Allocates its section storage:
    /// make it once, outside the tick, and re-plan into it.
    pub fn new() -> Self {
        Self {
            trajectory: Trajectory::new(None),
            target: Pose::NEUTRAL,
            duration_s: 0.0,
        }
    }

    /// Duration, s.
    pub fn duration_s(&self) -> f64 {
        self.duration_s
    }

    /// The target pose.
    pub fn target(&self) -> Pose {
        self.target
    }

    /// The state `t_s` seconds after the start; the target at rest after the end.
    pub fn sample(&self, t_s: f64) -> MotionState {
        if t_s >= self.duration_s {
            return MotionState::at_rest(self.target);
        }
        let mut p = rsruckig::prelude::DataArrayOrVec::<f64, DOF>::Stack([0.0; DOF]);
        let mut v = rsruckig::prelude::DataArrayOrVec::<f64, DOF>::Stack([0.0; DOF]);
        let mut a = rsruckig::prelude::DataArrayOrVec::<f64, DOF>::Stack([0.0; DOF]);
        let mut section = None;
        self.trajectory.at_time(
            t_s.max(0.0),
            &mut Some(&mut p),
            &mut Some(&mut v),
            &mut Some(&mut a),
            &mut None,
            &mut section,
        );
        let get = |d: &rsruckig::prelude::DataArrayOrVec<f64, DOF>| -> [f64; DOF] {
            std::array::from_fn(|k| d[k])
        };
        MotionState {
            pose: Pose::from_array(get(&p)),
            velocity: get(&v),
            acceleration: get(&a),
        }
    }
}

/// Plans [`PoseMove`]s. Holds the Ruckig instance and its input, made once.
#[derive(Debug)]
pub struct MovePlanner {
    otg: Ruckig<DOF, SilentErrors>,
    input: InputParameter<DOF>,
}

impl MovePlanner {
    /// A planner for moves sampled every `period_s`.
    pub fn new(period_s: f64) -> Self {
        let mut input = InputParameter::new(None);
        input.synchronization = Synchronization::Phase;
        Self {
            otg: Ruckig::new(None, period_s),
            input,
        }
    }

    /// Plans the move from `from` to rest at `to` with `limits` into `out`. One Ruckig
    /// calculation; allocation-free once `out` exists.
    pub fn plan(
        &mut self,
        from: &MotionState,
        to: &Pose,
        limits: &MoveLimits,
        out: &mut PoseMove,
    ) -> Result<(), MoveError> {
        let positive = |x: &[f64; DOF]| x.iter().all(|v| v.is_finite() && *v > 0.0);
        if !(from.is_finite()
            && to.is_finite()
            && positive(&limits.velocity)
            && positive(&limits.acceleration)
            && positive(&limits.jerk))
        {
            return Err(MoveError::InvalidInput);
        }
        let start = from.pose.to_array();
        let end = to.to_array();
        for k in 0..DOF {
            self.input.current_position[k] = start[k];
            self.input.current_velocity[k] = from.velocity[k];
            self.input.current_acceleration[k] = from.acceleration[k];
            self.input.target_position[k] = end[k];
            self.input.target_velocity[k] = 0.0;
            self.input.target_acceleration[k] = 0.0;
            self.input.max_velocity[k] = limits.velocity[k];
            self.input.max_acceleration[k] = limits.acceleration[k];
            self.input.max_jerk[k] = limits.jerk[k];
        }
        // Phase synchronisation needs collinear start and end states; a moving start
        // (stop from a run) generally is not, and time synchronisation is the fallback.
        self.input.synchronization = Synchronization::Phase;
        let mut result = self.calculate(out);
        if !matches!(result, Ok(RuckigResult::Working)) {
            self.input.synchronization = Synchronization::Time;
            result = self.calculate(out);
        }
        match result {
            Ok(RuckigResult::Working) => {
                out.target = *to;
                out.duration_s = out.trajectory.get_duration();
                if out.duration_s.is_finite() {
                    Ok(())
                } else {
                    Err(MoveError::NoTrajectory(RuckigResult::Error as i32))
                }
            }
            Ok(r) => Err(MoveError::NoTrajectory(r as i32)),
            Err(_) => Err(MoveError::NoTrajectory(RuckigResult::Error as i32)),
        }
    }

    fn calculate(&mut self, out: &mut PoseMove) -> Result<RuckigResult, RuckigError> {
        self.otg.calculate(&self.input, &mut out.trajectory)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::RigConfig;

    fn rig() -> (Hexapod, ActuatorLimits) {
        let cfg = RigConfig::from_toml_str("mock", include_str!("../../rig-configs/mock-rig.toml"))
            .unwrap();
        (Hexapod::from_config(&cfg), cfg.actuators)
    }

    #[test]
    fn rest_to_rest_move_is_straight_jerk_limited_and_ends_at_rest() {
        let (h, act) = rig();
        let from = MotionState::at_rest(Pose {
            heave_m: -0.38,
            ..Pose::NEUTRAL
        });
        let to = Pose {
            roll_rad: 0.05,
            ..Pose::NEUTRAL
        };
        let limits = MoveLimits::for_move(&h, &act, &from, &to);
        let mut planner = MovePlanner::new(0.002);
        let mut m = PoseMove::new();
        planner.plan(&from, &to, &limits, &mut m).unwrap();
        assert!(
            m.duration_s() > 1.0 && m.duration_s() < 10.0,
            "{}",
            m.duration_s()
        );
        let mut prev = m.sample(0.0);
        assert!((prev.pose.heave_m + 0.38).abs() < 1e-12);
        let mut t = 0.0;
        while t < m.duration_s() {
            t += 0.002;
            let s = m.sample(t);
            // Straight line: roll progress equals heave progress.
            let ph = (s.pose.heave_m + 0.38) / 0.38;
            let pr = s.pose.roll_rad / 0.05;
            assert!((ph - pr).abs() < 1e-6, "{ph} {pr}");
            for k in 0..DOF {
                assert!(s.velocity[k].abs() <= limits.velocity[k] * (1.0 + 1e-9));
                assert!(s.acceleration[k].abs() <= limits.acceleration[k] * (1.0 + 1e-9));
                let jerk = (s.acceleration[k] - prev.acceleration[k]) / 0.002;
                assert!(jerk.abs() <= limits.jerk[k] * 1.01, "{jerk}");
            }
            prev = s;
        }
        let end = m.sample(m.duration_s() + 1.0);
        assert_eq!(end, MotionState::at_rest(to));
    }

    #[test]
    fn leg_rates_of_a_move_stay_within_the_fraction_of_the_leg_limits() {
        let (h, act) = rig();
        let from = MotionState::at_rest(Pose {
            heave_m: -0.38,
            ..Pose::NEUTRAL
        });
        let to = Pose {
            sway_m: 0.1,
            heave_m: 0.1,
            roll_rad: 0.1,
            pitch_rad: -0.05,
            ..Pose::NEUTRAL
        };
        let limits = MoveLimits::for_move(&h, &act, &from, &to);
        let mut planner = MovePlanner::new(0.002);
        let mut m = PoseMove::new();
        planner.plan(&from, &to, &limits, &mut m).unwrap();
        let dt = 0.002;
        let mut l0 = h.inverse(&m.sample(0.0).pose);
        let mut v0 = [0.0; 6];
        let mut t = 0.0;
        while t < m.duration_s() + dt {
            t += dt;
            let l = h.inverse(&m.sample(t).pose);
            for i in 0..6 {
                let v = (l[i] - l0[i]) / dt;
                assert!(v.abs() <= MOVE_LIMIT_FRACTION * act.max_velocity_m_per_s);
                let a = (v - v0[i]) / dt;
                assert!(a.abs() <= MOVE_LIMIT_FRACTION * act.max_acceleration_m_per_s2 * 1.05);
                v0[i] = v;
            }
            l0 = l;
        }
    }

    #[test]
    fn a_moving_start_is_brought_to_rest_at_the_target() {
        let (h, act) = rig();
        let from = MotionState {
            pose: Pose {
                heave_m: 0.02,
                roll_rad: 0.03,
                ..Pose::NEUTRAL
            },
            velocity: [0.0, 0.0, 0.05, 0.02, 0.0, 0.0],
            acceleration: [0.0, 0.0, -0.1, 0.0, 0.0, 0.0],
        };
        let to = Pose {
            heave_m: -0.38,
            ..Pose::NEUTRAL
        };
        let limits = MoveLimits::for_move(&h, &act, &from, &to);
        let mut planner = MovePlanner::new(0.002);
        let mut m = PoseMove::new();
        planner.plan(&from, &to, &limits, &mut m).unwrap();
        let s0 = m.sample(0.0);
        assert!((s0.velocity[2] - 0.05).abs() < 1e-9);
        let end = m.sample(m.duration_s() - 1e-9);
        assert!((end.pose.heave_m + 0.38).abs() < 1e-6);
        assert!(end.velocity.iter().all(|v| v.abs() < 1e-6));
        let bad = MotionState {
            velocity: [f64::NAN; 6],
            ..from
        };
        assert_eq!(
            planner.plan(&bad, &to, &limits, &mut m),
            Err(MoveError::InvalidInput)
        );
    }
}
