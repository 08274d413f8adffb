//! What the mock rig's sensors see: the boom truth as the IMU on the boom centre and the
//! LVDT on the rod would measure it without errors ([`SensorTruth`]), and a short history
//! of it so the emulators can be fed with a latency ([`TruthHistory`]).

use crate::hw::RigTime;
use crate::kinematics::Pose;
use crate::physics::{BoomState, PivotMotion, SuspensionParams};
use crate::slot::SlotValue;

/// Standard gravity the accelerometer truth uses, m/s² (the value an Ellipse reports).
pub const ACCEL_GRAVITY_M_PER_S2: f64 = 9.806_65;

/// Entries kept by [`TruthHistory`] (2 s of latency at a 1 kHz step).
pub const HISTORY_LEN: usize = 2048;

/// The error-free measurements at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SensorTruth {
    /// When, ns of the injected clock.
    pub time_ns: u64,
    /// Boom roll (θ), pitch and yaw (the platform's: the pendulum is rigid about those),
    /// rad.
    pub attitude_rad: [f64; 3],
    /// Rates of those angles, rad/s.
    pub rate_rad_per_s: [f64; 3],
    /// Specific force at the boom centre along boom x, y, z, m/s² (+g on z at rest).
    pub accel_m_per_s2: [f64; 3],
    /// Height of the boom centre above where it started, m.
    pub heave_up_m: f64,
    /// Its vertical velocity, m/s.
    pub heave_velocity_up_m_per_s: f64,
    /// Its vertical acceleration, m/s².
    pub heave_accel_up_m_per_s2: f64,
    /// Boom-centre displacement along the rod u = s0 − s, m (positive up the rod).
    pub disp_m: f64,
}

impl SlotValue<14> for SensorTruth {
    fn to_words(&self) -> [u64; 14] {
        let [r, p, y] = self.attitude_rad;
        let [wr, wp, wy] = self.rate_rad_per_s;
        let [ax, ay, az] = self.accel_m_per_s2;
        [
            self.time_ns,
            r.to_bits(),
            p.to_bits(),
            y.to_bits(),
            wr.to_bits(),
            wp.to_bits(),
            wy.to_bits(),
            ax.to_bits(),
            ay.to_bits(),
            az.to_bits(),
            self.heave_up_m.to_bits(),
            self.heave_velocity_up_m_per_s.to_bits(),
            self.heave_accel_up_m_per_s2.to_bits(),
            self.disp_m.to_bits(),
        ]
    }

    fn from_words(w: &[u64; 14]) -> Self {
        let f = |k: usize| f64::from_bits(w[k]);
        Self {
            time_ns: w[0],
            attitude_rad: [f(1), f(2), f(3)],
            rate_rad_per_s: [f(4), f(5), f(6)],
            accel_m_per_s2: [f(7), f(8), f(9)],
            heave_up_m: f(10),
            heave_velocity_up_m_per_s: f(11),
            heave_accel_up_m_per_s2: f(12),
            disp_m: f(13),
        }
    }
}

/// Position and velocity of the boom mass centre P in the roll plane (Y, Z), from the pivot
/// motion and the boom state: P = O + s·e_r, v_P = v_O + ṡ·e_r + s·θ̇·e_t.
pub fn boom_centre(pivot: &PivotMotion, boom: &BoomState) -> ([f64; 2], [f64; 2]) {
    let (sin_t, cos_t) = boom.theta_rad.sin_cos();
    let (s, s_dot, th_dot) = (boom.s_m, boom.s_rate_m_per_s, boom.theta_rate_rad_per_s);
    let position = [pivot.sway_m + s * sin_t, pivot.heave_m - s * cos_t];
    let velocity = [
        pivot.sway_rate_m_per_s + s_dot * sin_t + s * th_dot * cos_t,
        pivot.heave_rate_m_per_s - s_dot * cos_t + s * th_dot * sin_t,
    ];
    (position, velocity)
}

/// Builds [`SensorTruth`] samples step by step; the acceleration of the boom centre is the
/// difference of its velocity over the step.
#[derive(Debug, Clone, Copy, Default)]
pub struct TruthBuilder {
    previous: Option<(u64, [f64; 2])>,
    heave_zero_m: Option<f64>,
}

impl TruthBuilder {
    /// The truth at `now` for the platform `pose`/`pose_rate`, pivot motion and boom state.
    pub fn sample(
        &mut self,
        now: RigTime,
        pose: &Pose,
        pose_rate: &Pose,
        pivot: &PivotMotion,
        boom: &BoomState,
        params: &SuspensionParams,
    ) -> SensorTruth {
        let t = now.as_nanos();
        let (p, v) = boom_centre(pivot, boom);
        let accel = match self.previous {
            Some((t0, v0)) if t > t0 => {
                let dt = (t - t0) as f64 * 1e-9;
                [(v[0] - v0[0]) / dt, (v[1] - v0[1]) / dt]
            }
            _ => [0.0; 2],
        };
        self.previous = Some((t, v));
        let zero = *self.heave_zero_m.get_or_insert(p[1]);
        // Specific force in the roll plane (a − g, with g pointing down), rotated into the
        // boom frame by θ about x.
        let (fy, fz) = (accel[0], accel[1] + ACCEL_GRAVITY_M_PER_S2);
        let (sin_t, cos_t) = boom.theta_rad.sin_cos();
        SensorTruth {
            time_ns: t,
            attitude_rad: [boom.theta_rad, pose.pitch_rad, pose.yaw_rad],
            rate_rad_per_s: [
                boom.theta_rate_rad_per_s,
                pose_rate.pitch_rad,
                pose_rate.yaw_rad,
            ],
            accel_m_per_s2: [0.0, cos_t * fy + sin_t * fz, -sin_t * fy + cos_t * fz],
            heave_up_m: p[1] - zero,
            heave_velocity_up_m_per_s: v[1],
            heave_accel_up_m_per_s2: accel[1],
            disp_m: boom.displacement_m(params),
        }
    }
}

/// The most recent [`HISTORY_LEN`] truth samples (allocated once).
#[derive(Debug, Clone)]
pub struct TruthHistory {
    ring: Vec<SensorTruth>,
    next: usize,
    len: usize,
}

impl Default for TruthHistory {
    fn default() -> Self {
        Self::new()
    }
}

impl TruthHistory {
    /// An empty history.
    pub fn new() -> Self {
        Self {
            ring: vec![SensorTruth::default(); HISTORY_LEN],
            next: 0,
            len: 0,
        }
    }

    /// Adds the newest sample (times must not decrease).
    pub fn push(&mut self, s: SensorTruth) {
        self.ring[self.next] = s;
        self.next = (self.next + 1) % HISTORY_LEN;
        self.len = (self.len + 1).min(HISTORY_LEN);
    }

    /// The newest sample not later than `t_ns`; the oldest kept if all are later; `None`
    /// when empty.
    pub fn at_or_before(&self, t_ns: u64) -> Option<&SensorTruth> {
        let mut oldest = None;
        for k in 1..=self.len {
            let s = &self.ring[(self.next + HISTORY_LEN - k) % HISTORY_LEN];
            if s.time_ns <= t_ns {
                return Some(s);
            }
            oldest = Some(s);
        }
        oldest
    }

    /// The newest sample.
    pub fn latest(&self) -> Option<&SensorTruth> {
        (self.len > 0).then(|| &self.ring[(self.next + HISTORY_LEN - 1) % HISTORY_LEN])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn history_finds_the_sample_a_latency_ago() {
        let mut h = TruthHistory::new();
        assert!(h.at_or_before(5).is_none());
        for k in 0..3000u64 {
            h.push(SensorTruth {
                time_ns: k * 1_000_000,
                disp_m: k as f64,
                ..Default::default()
            });
        }
        assert_eq!(h.latest().unwrap().disp_m, 2999.0);
        assert_eq!(
            h.at_or_before(2_999_000_000 - 5_500_000).unwrap().disp_m,
            2993.0
        );
        // Older than the ring holds: the oldest kept.
        assert_eq!(
            h.at_or_before(0).unwrap().disp_m,
            (3000 - HISTORY_LEN) as f64
        );
    }

    #[test]
    fn sensor_truth_round_trips_through_slot_words() {
        let s = SensorTruth {
            time_ns: 123_456,
            attitude_rad: [0.1, -0.2, 0.3],
            rate_rad_per_s: [1.0, 2.0, -3.0],
            accel_m_per_s2: [0.5, 0.25, 9.8],
            heave_up_m: -0.01,
            heave_velocity_up_m_per_s: 0.02,
            heave_accel_up_m_per_s2: -0.03,
            disp_m: 0.0123,
        };
        assert_eq!(SensorTruth::from_words(&s.to_words()), s);
    }

    #[test]
    fn a_boom_at_rest_feels_gravity_along_its_tilted_axes() {
        let p = SuspensionParams::initial();
        let boom = BoomState {
            theta_rad: 0.1,
            s_m: p.s0_m,
            ..Default::default()
        };
        let mut b = TruthBuilder::default();
        let s = b.sample(
            RigTime::ZERO,
            &Pose::NEUTRAL,
            &Pose::NEUTRAL,
            &PivotMotion::default(),
            &boom,
            &p,
        );
        let g = ACCEL_GRAVITY_M_PER_S2;
        assert!((s.accel_m_per_s2[1] - g * 0.1f64.sin()).abs() < 1e-12);
        assert!((s.accel_m_per_s2[2] - g * 0.1f64.cos()).abs() < 1e-12);
        assert_eq!(s.heave_up_m, 0.0);
        assert_eq!(s.attitude_rad[0], 0.1);
    }

    #[test]
    fn boom_centre_velocity_is_the_derivative_of_its_position() {
        let state = |t: f64| {
            let pivot = PivotMotion {
                sway_m: 0.1 * t,
                heave_m: 0.05 * t * t,
                sway_rate_m_per_s: 0.1,
                heave_rate_m_per_s: 0.1 * t,
                ..Default::default()
            };
            let boom = BoomState {
                theta_rad: 0.2 * t,
                s_m: 1.1 - 0.01 * t,
                theta_rate_rad_per_s: 0.2,
                s_rate_m_per_s: -0.01,
            };
            (pivot, boom)
        };
        let (t, h) = (0.7, 1e-6);
        let (pv, bm) = state(t);
        let (_, v) = boom_centre(&pv, &bm);
        let (pp, bp) = state(t + h);
        let (pm, bmm) = state(t - h);
        let (xp, _) = boom_centre(&pp, &bp);
        let (xm, _) = boom_centre(&pm, &bmm);
        for k in 0..2 {
            assert!(((xp[k] - xm[k]) / (2.0 * h) - v[k]).abs() < 1e-8, "{k}");
        }
    }
}
