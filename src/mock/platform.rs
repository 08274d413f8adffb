//! The mock rig's platform truth: the pose the six simulated legs actually hold, by forward
//! kinematics of their lengths (warm-started from the previous pose), and its rate from the
//! legs' velocities through the pose Jacobian.
//!
//! This is the "real" platform, not what the daemon measures: it uses the drives' internal
//! positions, not their TPDOs, so it is exact even when a drive is silent or the bus is off.
//! Allocation-free.

use crate::config::{LEGS, RigConfig};
use crate::drivers::cia402::scaling::LegScaling;
use crate::kinematics::{FkError, FkOptions, Hexapod, LegLengths, Pose};

use super::drive::MockDrive;

/// FK settings of the truth: tighter than the control tick's, the truth should be exact.
pub const TRUTH_FK: FkOptions = FkOptions {
    tol_m: 1e-10,
    max_iterations: 20,
};

/// The simulated platform.
#[derive(Debug, Clone)]
pub struct SimulatedPlatform {
    hexapod: Hexapod,
    scalings: [LegScaling; LEGS],
    lengths_m: LegLengths,
    velocities_m_per_s: LegLengths,
    pose: Pose,
    pose_rate: Pose,
    fk_failures: u64,
    last_fk_error: Option<FkError>,
}

impl SimulatedPlatform {
    /// The platform of `cfg`, standing at `pose` (its legs at the IK lengths of it).
    pub fn new(cfg: &RigConfig, pose: Pose) -> Self {
        let hexapod = Hexapod::from_config(cfg);
        let lengths_m = hexapod.inverse(&pose);
        Self {
            scalings: std::array::from_fn(|i| {
                LegScaling::new(&cfg.legs[i], cfg.limits.leg_min_length_m)
            }),
            hexapod,
            lengths_m,
            velocities_m_per_s: [0.0; LEGS],
            pose,
            pose_rate: Pose::default(),
            fk_failures: 0,
            last_fk_error: None,
        }
    }

    /// Updates from the drives' positions and velocities.
    pub fn update_from_drives(&mut self, drives: &[MockDrive; LEGS]) -> Result<(), FkError> {
        let mut lengths = [0.0; LEGS];
        let mut velocities = [0.0; LEGS];
        for i in 0..LEGS {
            let s = &self.scalings[i];
            lengths[i] = s.length_m_from_counts(drives[i].position_counts());
            velocities[i] = s.velocity_m_per_s_from_counts(drives[i].velocity_counts_per_s());
        }
        self.update_from_legs(&lengths, &velocities)
    }

    /// Updates from leg lengths and velocities. If FK fails the previous pose is kept (and
    /// the failure counted), so the truth never jumps to an invalid pose.
    pub fn update_from_legs(
        &mut self,
        lengths_m: &LegLengths,
        velocities_m_per_s: &LegLengths,
    ) -> Result<(), FkError> {
        self.lengths_m = *lengths_m;
        self.velocities_m_per_s = *velocities_m_per_s;
        let solution = match self.hexapod.forward(lengths_m, &self.pose, &TRUTH_FK) {
            Ok(s) => s,
            Err(e) => {
                self.fk_failures += 1;
                self.last_fk_error = Some(e);
                return Err(e);
            }
        };
        self.pose = solution.pose;
        // L̇ = J_q · q̇, with J_q the exact derivative of IK in pose coordinates.
        let j = self.hexapod.pose_jacobian(&self.pose);
        let l_dot = nalgebra::Vector6::from_column_slice(velocities_m_per_s);
        if let Some(q_dot) = j.lu().solve(&l_dot) {
            let q: [f64; 6] = q_dot.into();
            self.pose_rate = Pose::from_array(q);
        }
        Ok(())
    }

    /// The pose the legs hold.
    pub fn pose(&self) -> &Pose {
        &self.pose
    }

    /// Its componentwise time derivative (m/s, rad/s of the Euler angles).
    pub fn pose_rate(&self) -> &Pose {
        &self.pose_rate
    }

    /// Leg lengths, m.
    pub fn leg_lengths_m(&self) -> &LegLengths {
        &self.lengths_m
    }

    /// Leg velocities, m/s.
    pub fn leg_velocities_m_per_s(&self) -> &LegLengths {
        &self.velocities_m_per_s
    }

    /// FK failures so far (the pose was held each time).
    pub fn fk_failures(&self) -> u64 {
        self.fk_failures
    }

    /// The most recent FK failure.
    pub fn last_fk_error(&self) -> Option<FkError> {
        self.last_fk_error
    }

    /// The kinematics used.
    pub fn hexapod(&self) -> &Hexapod {
        &self.hexapod
    }

    /// Leg scalings (length ⇄ counts).
    pub fn scalings(&self) -> &[LegScaling; LEGS] {
        &self.scalings
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg() -> RigConfig {
        RigConfig::from_toml_str("mock", include_str!("../../rig-configs/mock-rig.toml")).unwrap()
    }

    #[test]
    fn fk_recovers_a_pose_and_the_jacobian_its_rate() {
        let cfg = cfg();
        let mut p = SimulatedPlatform::new(&cfg, Pose::NEUTRAL);
        let pose_at = |t: f64| Pose {
            surge_m: 0.02 * t,
            sway_m: -0.01 * t,
            heave_m: 0.05 * t,
            roll_rad: 0.04 * t,
            pitch_rad: -0.02 * t,
            yaw_rad: 0.01 * t,
        };
        let h = 1e-6;
        let ik = |t: f64| p.hexapod().inverse(&pose_at(t));
        let (l, lp, lm) = (ik(1.0), ik(1.0 + h), ik(1.0 - h));
        let v: LegLengths = std::array::from_fn(|i| (lp[i] - lm[i]) / (2.0 * h));
        p.update_from_legs(&l, &v).unwrap();
        let (got, want) = (p.pose().to_array(), pose_at(1.0).to_array());
        for k in 0..6 {
            assert!((got[k] - want[k]).abs() < 1e-9, "{k}: {got:?}");
        }
        let rate = p.pose_rate().to_array();
        let want_rate = [0.02, -0.01, 0.05, 0.04, -0.02, 0.01];
        for k in 0..6 {
            assert!((rate[k] - want_rate[k]).abs() < 1e-6, "{k}: {rate:?}");
        }
    }

    #[test]
    fn impossible_lengths_keep_the_pose_and_are_counted() {
        let cfg = cfg();
        let mut p = SimulatedPlatform::new(&cfg, Pose::NEUTRAL);
        let mut l = *p.leg_lengths_m();
        l[0] = 5.0;
        assert!(p.update_from_legs(&l, &[0.0; LEGS]).is_err());
        assert_eq!(p.fk_failures(), 1);
        assert_eq!(*p.pose(), Pose::NEUTRAL);
        assert!(p.last_fk_error().is_some());
    }
}
