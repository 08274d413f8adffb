//! Serde shapes that mirror the rig-config TOML file one to one. Nothing here is validated;
//! [`super::validate`] turns these into the typed [`super::RigConfig`].

use serde::Deserialize;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawRig {
    pub schema: String,
    pub name: String,
    #[serde(default)]
    pub description: String,
    pub backend: RawBackend,
    pub can: Option<RawCan>,
    pub geometry: RawGeometry,
    pub actuators: RawActuators,
    pub workspace: RawWorkspace,
    pub legs: Vec<RawLeg>,
    pub control: RawControl,
    pub pose_limits: RawPoseLimits,
    #[serde(default)]
    pub park_pose: RawPose,
    pub sensors: RawSensors,
    pub suspension: RawSuspension,
    /// `[mock]`: the mock rig's simulation settings (optional; defaults without it).
    pub mock: Option<RawMock>,
    pub safety: Option<super::safety::RawSafety>,
    pub api: Option<RawApi>,
    /// `[recording]`: where the daemon writes its MCAP files (optional).
    pub recording: Option<RawRecording>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawBackend {
    pub kind: String,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawCan {
    pub interface: String,
    pub bitrate: i64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawGeometry {
    pub neutral_height_m: f64,
    pub layout: Option<RawLayout>,
    pub joints: Option<RawJoints>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawLayout {
    pub base_radius_m: f64,
    pub platform_radius_m: f64,
    pub base_pair_half_angle_deg: f64,
    pub platform_pair_half_angle_deg: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawJoints {
    pub base_m: Vec<Vec<f64>>,
    pub platform_m: Vec<Vec<f64>>,
    pub base_axes: Option<Vec<Vec<f64>>>,
    pub platform_axes: Option<Vec<Vec<f64>>>,
    pub characteristic_length_m: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawActuators {
    pub min_length_m: f64,
    pub max_length_m: f64,
    pub max_velocity_m_per_s: f64,
    pub max_acceleration_m_per_s2: f64,
    pub max_jerk_m_per_s3: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawWorkspace {
    pub base_cone_limit_deg: f64,
    pub platform_cone_limit_deg: f64,
    pub leg_clearance_m: f64,
    #[serde(default = "default_sigma_guard")]
    pub sigma_min_norm_guard: f64,
}

fn default_sigma_guard() -> f64 {
    0.5
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawLeg {
    pub node_id: i64,
    pub counts_per_m: f64,
    #[serde(default)]
    pub offset_counts: i64,
    #[serde(default = "default_direction")]
    pub direction: i64,
}

fn default_direction() -> i64 {
    1
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawControl {
    pub rate_hz: f64,
    pub realtime: Option<super::safety::RawRealtime>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawPoseLimits {
    pub surge_m: Vec<f64>,
    pub sway_m: Vec<f64>,
    pub heave_m: Vec<f64>,
    pub roll_deg: Vec<f64>,
    pub pitch_deg: Vec<f64>,
    pub yaw_deg: Vec<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawPose {
    #[serde(default)]
    pub surge_m: f64,
    #[serde(default)]
    pub sway_m: f64,
    #[serde(default)]
    pub heave_m: f64,
    #[serde(default)]
    pub roll_deg: f64,
    #[serde(default)]
    pub pitch_deg: f64,
    #[serde(default)]
    pub yaw_deg: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSensors {
    pub imu: RawImu,
    pub lvdt: RawLvdt,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawImu {
    pub port: String,
    pub baud_rate: i64,
    pub silence_timeout_ms: Option<i64>,
    pub mounting: RawImuMounting,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawImuMounting {
    pub boom_x_axis: String,
    pub boom_y_axis: String,
    #[serde(default)]
    pub roll_zero_deg: f64,
    #[serde(default)]
    pub pitch_zero_deg: f64,
    #[serde(default)]
    pub yaw_zero_deg: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawLvdt {
    pub port: String,
    pub baud_rate: i64,
    pub slave_id: i64,
    pub register: i64,
    pub register_kind: Option<String>,
    pub register_type: String,
    pub word_order: Option<String>,
    pub poll_rate_hz: f64,
    pub timeout_ms: i64,
    pub volts_per_count: Option<f64>,
    pub range_mm: Option<Vec<f64>>,
    pub calibration: RawLvdtCalibration,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawLvdtCalibration {
    pub gain_mm_per_volt: Option<f64>,
    pub offset_mm: Option<f64>,
    pub points: Option<Vec<Vec<f64>>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSuspension {
    pub parameters: String,
    pub h_a_m: f64,
    pub w_a_m: f64,
    pub pivot_in_platform_m: Vec<f64>,
    #[serde(default)]
    pub overrides: RawSuspensionOverrides,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSuspensionOverrides {
    pub mass_kg: Option<f64>,
    pub inertia_kg_m2: Option<f64>,
    pub s0_m: Option<f64>,
    pub k_lat: Option<f64>,
    pub c_lat: Option<f64>,
    pub k_vert: Option<f64>,
    pub c_vert: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawMock {
    pub drive_natural_frequency_hz: Option<f64>,
    pub drive_damping_ratio: Option<f64>,
    pub drive_velocity_feedforward: Option<f64>,
    #[serde(default)]
    pub boom: RawMockBoom,
    #[serde(default)]
    pub imu: RawMockImu,
    #[serde(default)]
    pub lvdt: RawMockLvdt,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawMockBoom {
    pub parameters: Option<String>,
    pub h_a_m: Option<f64>,
    pub w_a_m: Option<f64>,
    pub pivot_friction_torque_n_m: Option<f64>,
    pub pivot_friction_smoothing_deg_per_s: Option<f64>,
    #[serde(default)]
    pub overrides: RawSuspensionOverrides,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawMockImu {
    pub attitude_noise_deg: Option<f64>,
    pub gyro_noise_deg_per_s: Option<f64>,
    pub roll_bias_deg: Option<f64>,
    pub latency_ms: Option<f64>,
    pub seed: Option<i64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawMockLvdt {
    pub noise_mm: Option<f64>,
    pub rest_position_mm: Option<f64>,
    pub latency_ms: Option<f64>,
    pub seed: Option<i64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawApi {
    pub socket_path: String,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawRecording {
    pub folder: String,
}
