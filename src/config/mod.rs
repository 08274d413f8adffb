//! Rig configuration: TOML file → serde shapes (the private `raw` module) → validated
//! [`RigConfig`].
//!
//! Loading parses, then validates every key; all problems found are reported together, each
//! naming the file, the key path and the reason, e.g.
//! `rig-configs/x.toml: actuators.max_length_m = 1.4 must be greater than min_length_m = 2.0`.
//! Unknown keys are an error. Values are SI inside (metres, radians); files use metres and
//! degrees with the unit in the key name.

pub mod bus_load;
mod error;
mod kinematic;
mod mock;
mod raw;
mod safety;
mod sensors;
mod service;
mod validate;

use std::path::{Path, PathBuf};

use nalgebra::Vector3;

pub use error::{ConfigError, Problem};
pub use mock::{MockBoomConfig, MockConfig, MockImuConfig, MockLvdtConfig};
pub use safety::{DRIVE_FOLLOWING_ERROR_WINDOW_M, RealtimeConfig, SafetyLimits};
pub use sensors::{
    ImuMounting, ImuSensor, LvdtCalibration, LvdtSensor, RegisterKind, RegisterType, SensorAxis,
    WordOrder,
};

/// Number of legs of the hexapod.
pub const LEGS: usize = 6;

/// The schema name every rig config must declare in its `schema` key.
pub const SCHEMA: &str = "rigd-rig/1";

/// A validated rig configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct RigConfig {
    /// Rig name (`name`).
    pub name: String,
    /// Free text (`description`).
    pub description: String,
    /// Which backend drives the rig.
    pub backend: Backend,
    /// Platform geometry (joint centres, mounting axes, neutral height).
    pub geometry: Geometry,
    /// Workspace limits used by the kinematics checks.
    pub limits: WorkspaceLimits,
    /// Actuator rate limits.
    pub actuators: ActuatorLimits,
    /// Per-leg drive: CAN node and encoder scaling, legs 1..6 at indices 0..5.
    pub legs: [LegDrive; LEGS],
    /// Control loop rate, Hz.
    pub control_rate_hz: f64,
    /// Per-DOF pose soft limits.
    pub pose_limits: PoseLimits,
    /// Park pose as SI values (m, rad) in pose order (surge, sway, heave, roll, pitch, yaw).
    pub park_pose: [f64; 6],
    /// The boom IMU: serial link, silence timeout, mounting.
    pub imu: ImuSensor,
    /// The LVDT DAQ: serial link, Modbus register, poll rate, calibration.
    pub lvdt: LvdtSensor,
    /// Embedded boom-suspension model settings.
    pub suspension: SuspensionConfig,
    /// How the mock backend simulates the rig (`[mock]`, defaults when absent).
    pub mock: MockConfig,
    /// Safety-supervisor limits (`[safety]`).
    pub safety: SafetyLimits,
    /// Scheduling of the control thread (`[control.realtime]`).
    pub realtime: RealtimeConfig,
    /// Operator API (`[api]`; optional, defaults to [`ApiConfig::default`]).
    pub api: ApiConfig,
    /// Recordings (`[recording]`; optional, defaults to [`RecordingConfig::default`]).
    pub recording: RecordingConfig,
}

/// How the rig is driven.
#[derive(Debug, Clone, PartialEq)]
pub enum Backend {
    /// Real drives over SocketCAN.
    Hardware {
        /// SocketCAN interface name, e.g. `can0`.
        can_interface: String,
        /// CAN bit rate, bit/s.
        can_bitrate: u32,
    },
    /// The in-process mock rig.
    Mock,
}

/// Joint geometry of the platform, validated.
#[derive(Debug, Clone, PartialEq)]
pub struct Geometry {
    /// Base joint centres b_i in {B}, m.
    pub base_joints_in_base_m: [Vector3<f64>; LEGS],
    /// Platform joint centres a_i in {P}, m.
    pub platform_joints_in_platform_m: [Vector3<f64>; LEGS],
    /// Unit base joint mounting axes n_b,i in {B} (towards the platform at neutral).
    pub base_axes_in_base: [Vector3<f64>; LEGS],
    /// Unit platform joint mounting axes n_p,i in {P} (towards the base at neutral).
    pub platform_axes_in_platform: [Vector3<f64>; LEGS],
    /// Height h0 of the {P} origin above the {B} origin at the neutral pose, m.
    pub neutral_height_m: f64,
    /// Characteristic length dividing the Jacobian's rotation columns for conditioning, m
    /// (the platform radius).
    pub characteristic_length_m: f64,
}

/// Workspace limits (all inclusive).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorkspaceLimits {
    /// Shortest allowed leg, joint centre to joint centre, m.
    pub leg_min_length_m: f64,
    /// Longest allowed leg, m.
    pub leg_max_length_m: f64,
    /// Largest deflection of a leg from its base joint axis, rad.
    pub base_cone_limit_rad: f64,
    /// Largest deflection of a leg from its platform joint axis, rad.
    pub platform_cone_limit_rad: f64,
    /// Smallest distance allowed between two leg axes, m.
    pub leg_clearance_m: f64,
    /// Smallest allowed σ_min of the normalised twist Jacobian.
    pub sigma_min_norm_guard: f64,
}

/// Actuator rate limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActuatorLimits {
    /// Largest leg speed, m/s.
    pub max_velocity_m_per_s: f64,
    /// Largest leg acceleration, m/s².
    pub max_acceleration_m_per_s2: f64,
    /// Largest leg jerk, m/s³.
    pub max_jerk_m_per_s3: f64,
}

/// One leg's drive: CAN node and encoder scaling.
///
/// `counts = offset_counts + direction · counts_per_m · (length_m − leg_min_length_m)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegDrive {
    /// CANopen node id, 1..=127.
    pub node_id: u8,
    /// Encoder counts per metre of stroke.
    pub counts_per_m: f64,
    /// Count reading with the leg at its minimum length.
    pub offset_counts: i64,
    /// +1 if counts grow as the leg extends, −1 otherwise.
    pub direction: i8,
}

/// Inclusive per-DOF soft limits, SI (m, rad), each `[min, max]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseLimits {
    /// `[min, max]` per DOF in pose order (surge, sway, heave, roll, pitch, yaw).
    pub min_max: [[f64; 2]; 6],
}

impl PoseLimits {
    /// Names of the DOF in config keys and messages, in pose order.
    pub const DOF_KEYS: [&'static str; 6] = [
        "surge_m",
        "sway_m",
        "heave_m",
        "roll_deg",
        "pitch_deg",
        "yaw_deg",
    ];
}

/// A serial sensor link.
#[derive(Debug, Clone, PartialEq)]
pub struct SerialSensor {
    /// Device path, e.g. `/dev/ttyUSB0`.
    pub port: String,
    /// Baud rate, bit/s.
    pub baud_rate: u32,
}

/// Named parameter set of the suspension model (the paper's tables).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SuspensionParameterSet {
    /// Table 1 of the source paper.
    Initial,
    /// Table 4 of the source paper.
    Optimum,
}

impl SuspensionParameterSet {
    /// Parses a set name as written in configs and on the command line.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "initial" => Some(Self::Initial),
            "optimum" => Some(Self::Optimum),
            _ => None,
        }
    }

    /// The set's name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Initial => "initial",
            Self::Optimum => "optimum",
        }
    }
}

/// Overrides of single suspension parameters on top of the named set (SI units).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SuspensionOverrides {
    /// Boom + centre-frame mass, kg.
    pub mass_kg: Option<f64>,
    /// Roll inertia about the mass centre, kg·m².
    pub inertia_kg_m2: Option<f64>,
    /// Pivot-to-mass-centre distance at equilibrium, m.
    pub s0_m: Option<f64>,
    /// Lateral absorber stiffness (paper K1), N/m.
    pub k_lat: Option<f64>,
    /// Lateral absorber damping (paper C1), N·s/m.
    pub c_lat: Option<f64>,
    /// Vertical absorber stiffness (paper K2), N/m.
    pub k_vert: Option<f64>,
    /// Vertical absorber damping (paper C2), N·s/m.
    pub c_vert: Option<f64>,
}

/// The suspension model's configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SuspensionConfig {
    /// Parameter set the model starts from.
    pub parameters: SuspensionParameterSet,
    /// Depth below the pivot of the lateral-absorber line at equilibrium, m (assumed).
    pub h_a_m: f64,
    /// Installed (free) length of the lateral absorber, m (assumed).
    pub w_a_m: f64,
    /// Pendulum pivot O in the platform frame {P}, m.
    pub pivot_in_platform_m: [f64; 3],
    /// Single-parameter overrides.
    pub overrides: SuspensionOverrides,
}

impl SuspensionOverrides {
    /// The keys that are set, in file order.
    pub fn set_keys(&self) -> Vec<&'static str> {
        [
            ("mass_kg", self.mass_kg),
            ("inertia_kg_m2", self.inertia_kg_m2),
            ("s0_m", self.s0_m),
            ("k_lat", self.k_lat),
            ("c_lat", self.c_lat),
            ("k_vert", self.k_vert),
            ("c_vert", self.c_vert),
        ]
        .iter()
        .filter(|(_, v)| v.is_some())
        .map(|(k, _)| *k)
        .collect()
    }
}

impl SuspensionConfig {
    /// How the model's parameters are named for `set` (`None`: the config's own set): the
    /// set's name, plus the overrides that change it, e.g. `optimum + overrides (k_lat)`.
    pub fn parameters_label(&self, set: Option<&str>) -> String {
        let name = set.unwrap_or(self.parameters.name());
        let overridden = self.overrides.set_keys();
        if overridden.is_empty() {
            name.to_string()
        } else {
            format!("{name} + overrides ({})", overridden.join(", "))
        }
    }
}

/// The operator API's settings (`[api]`).
#[derive(Debug, Clone, PartialEq)]
pub struct ApiConfig {
    /// Unix stream socket the daemon listens on (absolute, at most
    /// [`ApiConfig::MAX_SOCKET_PATH_BYTES`] bytes).
    pub socket_path: PathBuf,
}

impl ApiConfig {
    /// Socket path used when a config has no `[api]` section: the runtime directory systemd
    /// creates for the service (`RuntimeDirectory=rigd`).
    pub const DEFAULT_SOCKET_PATH: &'static str = "/run/rigd/rigd.sock";

    /// Longest socket path the kernel accepts: `sun_path` holds 108 bytes including the
    /// terminating NUL.
    pub const MAX_SOCKET_PATH_BYTES: usize = 107;
}

impl Default for ApiConfig {
    fn default() -> Self {
        Self {
            socket_path: PathBuf::from(Self::DEFAULT_SOCKET_PATH),
        }
    }
}

/// Where the daemon records its runs (`[recording]`).
#[derive(Debug, Clone, PartialEq)]
pub struct RecordingConfig {
    /// Folder of the MCAP files, one per run; a relative path is relative to the daemon's
    /// working directory (systemd: `WorkingDirectory=`).
    pub folder: PathBuf,
}

impl RecordingConfig {
    /// Folder used when a config has no `[recording]` section.
    pub const DEFAULT_FOLDER: &'static str = "runs";
}

impl Default for RecordingConfig {
    fn default() -> Self {
        Self {
            folder: PathBuf::from(Self::DEFAULT_FOLDER),
        }
    }
}

impl RigConfig {
    /// Reads, parses and validates the rig config at `path`.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| ConfigError::Io {
            file: file.clone(),
            reason: e.to_string(),
        })?;
        Self::from_toml_str(&file, &text)
    }

    /// Parses and validates config text; `file` names it in error messages.
    ///
    /// After every key is valid, the kinematics checks that the geometry passes the σ guard
    /// at neutral (problem key `geometry`) and that the park pose is reachable (key
    /// `park_pose`, naming the violation tags).
    pub fn from_toml_str(file: &str, text: &str) -> Result<Self, ConfigError> {
        let raw: raw::RawRig = toml::from_str(text).map_err(|e| {
            let (line, column) = e
                .span()
                .map(|s| error::line_col(text, s.start))
                .unwrap_or((0, 0));
            ConfigError::Parse {
                file: file.to_string(),
                line,
                column,
                message: e.message().to_string(),
            }
        })?;
        let invalid = |problems| ConfigError::Invalid {
            file: file.to_string(),
            problems,
        };
        let config = validate::validate(raw).map_err(invalid)?;
        // Only a config whose keys are all valid can be checked kinematically.
        let problems = kinematic::check(&config);
        if !problems.is_empty() {
            return Err(invalid(problems));
        }
        Ok(config)
    }

    /// Control period, s.
    pub fn control_period_s(&self) -> f64 {
        1.0 / self.control_rate_hz
    }

    /// Load of the CiA 402 master's cyclic traffic (SYNC, RPDO1, TPDO1 for the six drives)
    /// at the control rate. For the hardware backend on its configured bit rate; for the mock
    /// on [`MOCK_CAN_BITRATE`], so a mock run tells what the lab bus would carry.
    pub fn cyclic_bus_load(&self) -> bus_load::BusLoad {
        let bitrate = match self.backend {
            Backend::Hardware { can_bitrate, .. } => can_bitrate,
            Backend::Mock => MOCK_CAN_BITRATE,
        };
        bus_load::bus_load(
            self.control_rate_hz,
            bitrate,
            &bus_load::master_pdo_set(LEGS as u32, None),
        )
    }
}

/// Bit rate the mock backend's in-process bus stands for (the lab bus's 1 Mbit/s).
pub const MOCK_CAN_BITRATE: u32 = 1_000_000;
