//! What a [`super::MockRig`] simulates, and how: [`MockRigOptions`], normally built from the
//! rig config's `[mock]` section ([`MockRigOptions::from_config`]) and then adjusted by
//! tests.

use std::path::PathBuf;

use crate::config::{MockImuConfig, MockLvdtConfig, RigConfig};
use crate::kinematics::Pose;
use crate::physics::{PivotOffset, SuspensionParams};

use super::super::boom::{DEFAULT_MAX_SUBSTEP_S, PivotFriction};
use super::MockRigError;

/// Everything the mock rig can be told. Every field is public; start from
/// [`MockRigOptions::from_config`] and change what a test needs.
#[derive(Debug, Clone, PartialEq)]
pub struct MockRigOptions {
    /// Pose the platform stands at when the rig powers on (default: the config's
    /// `park_pose`, where a parked rig is left).
    pub initial_pose: Pose,
    /// Natural frequency of each drive's closed position loop, Hz
    /// (`mock.drive_natural_frequency_hz`, default 15).
    pub drive_natural_frequency_hz: f64,
    /// Damping ratio of that loop (`mock.drive_damping_ratio`, default 0.9).
    pub drive_damping_ratio: f64,
    /// Velocity feed-forward gain of each drive, 0..=1 (`mock.drive_velocity_feedforward`,
    /// default 1).
    pub drive_velocity_feedforward: f64,
    /// Parameters of the boom truth (default: `[mock.boom]` resolved against
    /// `[suspension]`, i.e. the daemon's model when `[mock.boom]` is absent).
    pub boom_params: SuspensionParams,
    /// Pivot friction of the boom truth (default: `[mock.boom]`, none when absent).
    pub pivot_friction: PivotFriction,
    /// Where the pivot O sits on the platform (`suspension.pivot_in_platform_m`).
    pub pivot_in_platform: PivotOffset,
    /// Longest integration sub-step of the boom truth, s (default 1 ms).
    pub physics_max_substep_s: f64,
    /// Errors of the emulated IMU (`[mock.imu]`, default ideal).
    pub imu: MockImuConfig,
    /// Errors of the emulated LVDT (`[mock.lvdt]`, default ideal).
    pub lvdt: MockLvdtConfig,
    /// Folder for the emulators' stable device links `imu` and `daq` (they survive an
    /// unplug/replug). `None` (default): a fresh folder under the system temp dir, removed
    /// with the rig.
    pub sensor_link_dir: Option<PathBuf>,
}

impl MockRigOptions {
    /// The options the rig config asks for (its `[mock]` section and `[suspension]`).
    pub fn from_config(cfg: &RigConfig) -> Result<Self, MockRigError> {
        let m = &cfg.mock;
        let truth = m.boom.truth_suspension(&cfg.suspension);
        Ok(Self {
            initial_pose: Pose::from_array(cfg.park_pose),
            drive_natural_frequency_hz: m.drive_natural_frequency_hz,
            drive_damping_ratio: m.drive_damping_ratio,
            drive_velocity_feedforward: m.drive_velocity_feedforward,
            boom_params: SuspensionParams::from_config(&truth)?,
            pivot_friction: PivotFriction {
                torque_n_m: m.boom.pivot_friction_torque_n_m,
                smoothing_rad_per_s: m.boom.pivot_friction_smoothing_rad_per_s,
            },
            pivot_in_platform: PivotOffset::from_config(&cfg.suspension),
            physics_max_substep_s: DEFAULT_MAX_SUBSTEP_S,
            imu: m.imu,
            lvdt: m.lvdt,
            sensor_link_dir: None,
        })
    }

    /// The same options with ideal sensors and a frictionless boom equal to `params`: what
    /// tests comparing against the model's reference figures want.
    #[must_use]
    pub fn ideal(mut self, params: SuspensionParams) -> Self {
        self.boom_params = params;
        self.pivot_friction = PivotFriction::NONE;
        self.imu = MockImuConfig::default();
        self.lvdt = MockLvdtConfig::default();
        self
    }

    /// Checks the values a config cannot have checked (options edited in code).
    pub(super) fn validate(&self) -> Result<(), MockRigError> {
        let bad = |name: &'static str, value: f64, reason: &'static str| {
            Err(MockRigError::InvalidOption {
                name,
                value,
                reason,
            })
        };
        if !self.initial_pose.is_finite() {
            return bad("initial_pose", f64::NAN, "must be finite");
        }
        let f = self.drive_natural_frequency_hz;
        if !(f.is_finite() && (0.5..=200.0).contains(&f)) {
            return bad(
                "drive_natural_frequency_hz",
                f,
                "must be within 0.5..=200 Hz",
            );
        }
        let z = self.drive_damping_ratio;
        if !(z.is_finite() && (0.05..=5.0).contains(&z)) {
            return bad("drive_damping_ratio", z, "must be within 0.05..=5");
        }
        let k = self.drive_velocity_feedforward;
        if !(k.is_finite() && (0.0..=1.0).contains(&k)) {
            return bad("drive_velocity_feedforward", k, "must be within 0..=1");
        }
        let o = self.pivot_in_platform;
        if !(o.d_y_m.is_finite() && o.d_z_m.is_finite()) {
            return bad("pivot_in_platform", f64::NAN, "must be finite");
        }
        for (name, v) in [
            (
                "imu.attitude_noise_std_rad",
                self.imu.attitude_noise_std_rad,
            ),
            (
                "imu.gyro_noise_std_rad_per_s",
                self.imu.gyro_noise_std_rad_per_s,
            ),
            ("imu.latency_s", self.imu.latency_s),
            ("lvdt.noise_std_m", self.lvdt.noise_std_m),
            ("lvdt.latency_s", self.lvdt.latency_s),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(name, v, "must be a finite number of at least 0");
            }
        }
        for (name, v) in [
            ("imu.roll_bias_rad", self.imu.roll_bias_rad),
            ("lvdt.rest_position_m", self.lvdt.rest_position_m),
        ] {
            if !v.is_finite() {
                return bad(name, v, "must be finite");
            }
        }
        Ok(())
    }
}
