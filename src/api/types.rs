//! Plain data the daemon hands to the API: status snapshots, telemetry samples, events and
//! run records. All are serde structs that go on the wire as they are.
//!
//! Units follow the operator's view (this is the UI side of the daemon): angles in degrees,
//! boom displacement in millimetres, platform translation in metres, each with the unit in
//! the field name. Every `f64` is finite; a figure that does not exist yet is `None`
//! (`null` on the wire), never NaN.

use serde::{Deserialize, Serialize};

/// State of the daemon's motion state machine (rig-practice notes, section 1).
///
/// E-stop is not a state of its own: it latches [`RigState::Fault`] with the e-stop as the
/// reason. Reset from `Fault` only re-arms (to `Disabled`); it never restarts motion.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RigState {
    /// Starting up: buses, drives and sensors being brought up.
    Init,
    /// Drives disabled (power removed); the only state a run may be started from.
    Disabled,
    /// Drives enabled, moving jerk-limited to the run's first pose or holding neutral.
    Engaging,
    /// Rate-limited fade-in of the drive signal.
    RampIn,
    /// Playing the drive signal.
    Running,
    /// Fade-out of the drive signal at its end or after a stop request.
    RampOut,
    /// Controlled park: ramp to the park pose, settle under power, then disable.
    Parking,
    /// Category 2 stop: drives in CiA 402 quick stop, holding with power (recoverable).
    QuickStop,
    /// Latched fault (including e-stop); `reset_fault` re-arms to `Disabled`.
    Fault,
}

impl RigState {
    /// Every state, in state-machine order.
    pub const ALL: [RigState; 9] = [
        Self::Init,
        Self::Disabled,
        Self::Engaging,
        Self::RampIn,
        Self::Running,
        Self::RampOut,
        Self::Parking,
        Self::QuickStop,
        Self::Fault,
    ];

    /// The state's name as written on the wire (`ramp_in`, `quick_stop` …).
    pub fn name(self) -> &'static str {
        match self {
            Self::Init => "init",
            Self::Disabled => "disabled",
            Self::Engaging => "engaging",
            Self::RampIn => "ramp_in",
            Self::Running => "running",
            Self::RampOut => "ramp_out",
            Self::Parking => "parking",
            Self::QuickStop => "quick_stop",
            Self::Fault => "fault",
        }
    }

    /// True while the drives are enabled and the platform may move.
    pub fn is_moving(self) -> bool {
        matches!(
            self,
            Self::Engaging | Self::RampIn | Self::Running | Self::RampOut | Self::Parking
        )
    }
}

impl std::fmt::Display for RigState {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A latched fault.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FaultInfo {
    /// Stable short code of the cause, e.g. `estop`, `following_error`, `imu_stale`.
    pub code: String,
    /// Human-readable reason, e.g. `leg 3 following error 4.2 mm > 3.0 mm`.
    pub reason: String,
    /// Daemon time at which the fault latched, s since daemon start.
    pub at_s: f64,
    /// IEC 60204-1 stop category the fault took (0, 1 or 2).
    pub stop_category: u8,
}

/// Live sim-vs-measured figures of a run so far (or final, in [`RunInfo`]): the suspension
/// model's predicted boom roll θ and centre displacement u against the IMU and LVDT.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Comparison {
    /// Samples compared so far.
    pub samples: u64,
    /// RMS of the measured boom roll (IMU), deg.
    pub roll_rms_measured_deg: f64,
    /// RMS of the predicted boom roll (model), deg.
    pub roll_rms_predicted_deg: f64,
    /// RMS of the measured boom-centre displacement (LVDT), mm.
    pub disp_rms_measured_mm: f64,
    /// RMS of the predicted boom-centre displacement (model), mm.
    pub disp_rms_predicted_mm: f64,
    /// RMS error predicted − measured boom roll, deg.
    pub roll_rmse_deg: f64,
    /// RMS error predicted − measured displacement, mm.
    pub disp_rmse_mm: f64,
    /// Pearson correlation of predicted and measured roll; `None` while either series has
    /// no variance.
    pub roll_correlation: Option<f64>,
    /// Pearson correlation of predicted and measured displacement; `None` as above.
    pub disp_correlation: Option<f64>,
}

/// What kind of run a run is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RunKind {
    /// A drive signal from a signal spec (synthetic or a field-log replay).
    Signal,
    /// A step-release test (boom tilted or raised, then released).
    Release,
    /// Hold one pose for a time.
    Hold,
}

impl RunKind {
    /// The kind's wire name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Signal => "signal",
            Self::Release => "release",
            Self::Hold => "hold",
        }
    }
}

/// How a run ended (or that it has not).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RunOutcome {
    /// Still engaging, running or parking.
    Active,
    /// Played to its end and parked.
    Completed,
    /// Ended early by an operator `stop` (controlled park).
    Stopped,
    /// Ended by a fault (see the fault event or status).
    Faulted,
    /// Ended by an e-stop.
    Estopped,
    /// Never ended as far as the recording knows: the daemon was killed or crashed during
    /// the run, so its recording has no summary (it is still readable up to the cut).
    Unfinished,
}

impl RunOutcome {
    /// The outcome's wire name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Active => "active",
            Self::Completed => "completed",
            Self::Stopped => "stopped",
            Self::Faulted => "faulted",
            Self::Estopped => "estopped",
            Self::Unfinished => "unfinished",
        }
    }
}

/// One run the daemon knows of (current or past).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunInfo {
    /// Unique run name, e.g. `20250413-101502-hongze-synthetic`.
    pub name: String,
    /// Kind of run.
    pub kind: RunKind,
    /// Signal spec path for signal runs; a short description otherwise (`roll 5.7 deg`).
    pub source: String,
    /// Start time, RFC 3339 UTC, as the daemon's wall clock had it.
    pub started_utc: String,
    /// Planned length including ramps, s.
    pub total_s: f64,
    /// Time played so far (final length once ended), s.
    pub elapsed_s: f64,
    /// How the run ended, or `active`.
    pub outcome: RunOutcome,
    /// Sim-vs-measured figures (final once ended); `None` before the first sample.
    pub comparison: Option<Comparison>,
    /// The run's recording (MCAP file), if it is being recorded.
    pub recording_path: Option<String>,
}

/// The current run's progress inside a [`StatusSnapshot`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunProgress {
    /// Run name (as in [`RunInfo::name`]).
    pub name: String,
    /// Kind of run.
    pub kind: RunKind,
    /// Signal spec path or short description, as in [`RunInfo::source`].
    pub source: String,
    /// Time played so far, s.
    pub elapsed_s: f64,
    /// Planned length including ramps, s.
    pub total_s: f64,
    /// Live sim-vs-measured figures; `None` before the first compared sample.
    pub comparison: Option<Comparison>,
}

/// One drive (leg) as the supervisor last saw it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DriveStatus {
    /// Leg number 1..6.
    pub leg: u8,
    /// CANopen node id.
    pub node_id: u8,
    /// CiA 402 state name, e.g. `operation_enabled`, `switch_on_disabled`, `fault`.
    pub state: String,
    /// Measured leg length, m (`None` before the first TPDO).
    pub length_m: Option<f64>,
    /// Following error commanded − measured, mm (`None` when not enabled).
    pub following_error_mm: Option<f64>,
    /// Last emergency or fault text from the drive, if any.
    pub fault: Option<String>,
}

/// Freshness of one sensor stream.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SensorStatus {
    /// True while samples arrive within the supervisor's freshness limit.
    pub live: bool,
    /// Age of the newest sample, ms (`None` if none has arrived yet).
    pub age_ms: Option<f64>,
    /// New samples the control loop saw per second over the last whole second, Hz, at most
    /// the loop rate: 0 for a sensor never heard or gone silent (a frozen sensor still
    /// delivers at its rate; the supervisor trips on its values, SAF-010 / SAF-012); `None`
    /// in the loop's first second.
    pub rate_hz: Option<f64>,
}

/// Freshness of both boom sensors.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SensorFreshness {
    /// The SBG IMU on the boom (EKF Euler).
    pub imu: SensorStatus,
    /// The LVDT on the pendulum rod (Modbus DAQ).
    pub lvdt: SensorStatus,
}

/// Control-loop timing: distribution of the tick duration (wake-up to end of the write
/// phase) over the daemon's lifetime, and deadline overruns.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LoopTiming {
    /// Control rate, Hz.
    pub rate_hz: f64,
    /// Ticks run.
    pub ticks: u64,
    /// Median tick duration, µs.
    pub p50_us: f64,
    /// 99th-percentile tick duration, µs.
    pub p99_us: f64,
    /// Longest tick, µs.
    pub max_us: f64,
    /// Ticks that missed their deadline.
    pub overruns: u64,
}

/// Everything `status` reports about the daemon. The daemon builds one on demand from its
/// latest state snapshot (control → API); building it must not block.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StatusSnapshot {
    /// Rig name from the rig config.
    pub rig: String,
    /// Daemon time, s since daemon start.
    pub t_s: f64,
    /// Current state.
    pub state: RigState,
    /// The latched fault, if `state` is `fault` (or the last one, after a reset: `None`).
    pub fault: Option<FaultInfo>,
    /// The current run, if any.
    pub run: Option<RunProgress>,
    /// Drives, legs 1..6.
    pub drives: Vec<DriveStatus>,
    /// Sensor freshness.
    pub sensors: SensorFreshness,
    /// Loop timing.
    pub loop_timing: LoopTiming,
    /// Recording in progress (MCAP path), if any.
    pub recording_path: Option<String>,
}

/// A platform pose in file units: metres and degrees (the rig config's `park_pose` keys).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FilePose {
    /// Surge (X, forward), m.
    #[serde(default)]
    pub surge_m: f64,
    /// Sway (Y, left), m.
    #[serde(default)]
    pub sway_m: f64,
    /// Heave (Z, up), m.
    #[serde(default)]
    pub heave_m: f64,
    /// Roll about X (positive lifts the left side), deg.
    #[serde(default)]
    pub roll_deg: f64,
    /// Pitch about Y (positive puts the nose down), deg.
    #[serde(default)]
    pub pitch_deg: f64,
    /// Yaw about Z, deg.
    #[serde(default)]
    pub yaw_deg: f64,
}

impl FilePose {
    /// The six values in pose order (surge, sway, heave, roll, pitch, yaw).
    pub fn values(&self) -> [f64; 6] {
        [
            self.surge_m,
            self.sway_m,
            self.heave_m,
            self.roll_deg,
            self.pitch_deg,
            self.yaw_deg,
        ]
    }
}

/// One live telemetry sample. `Copy` and heap-free so the daemon can publish it into a
/// `tokio::sync::broadcast` channel without allocating; the API decimates it per subscriber
/// (20 Hz by default) using `t_s`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Telemetry {
    /// Daemon time of the sample, s since daemon start.
    pub t_s: f64,
    /// Control-loop cycle counter.
    pub cycle: u64,
    /// State at the sample.
    pub state: RigState,
    /// Time played of the current run, s (`None` without a run).
    pub run_elapsed_s: Option<f64>,
    /// Planned length of the current run, s (`None` without a run).
    pub run_total_s: Option<f64>,
    /// Commanded platform pose.
    pub commanded: FilePose,
    /// Measured platform pose (forward kinematics of the measured legs).
    pub measured: FilePose,
    /// Boom roll measured by the IMU, deg (`None` while the IMU is stale).
    pub boom_roll_measured_deg: Option<f64>,
    /// Boom roll predicted by the suspension model, deg.
    pub boom_roll_predicted_deg: f64,
    /// Boom-centre displacement measured by the LVDT, mm (`None` while stale).
    pub disp_measured_mm: Option<f64>,
    /// Boom-centre displacement predicted by the model, mm.
    pub disp_predicted_mm: f64,
    /// Running sim-vs-measured figures of the current run.
    pub comparison: Option<Comparison>,
}

/// Something that happened, pushed to subscribers as it happens (never decimated).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Event {
    /// The state machine changed state.
    StateChanged {
        /// Daemon time, s.
        t_s: f64,
        /// Previous state.
        from: RigState,
        /// New state.
        to: RigState,
    },
    /// A fault latched (also sent for an e-stop).
    Fault {
        /// Daemon time, s.
        t_s: f64,
        /// The fault.
        fault: FaultInfo,
    },
    /// A run started (its start was accepted and engaging began).
    RunStarted {
        /// Daemon time, s.
        t_s: f64,
        /// The run, outcome `active`.
        run: RunInfo,
    },
    /// A run ended, with its final figures and recording.
    RunEnded {
        /// Daemon time, s.
        t_s: f64,
        /// The run, with its final outcome and comparison.
        run: RunInfo,
    },
    /// Free-text notice from the daemon (pre-flight warnings, recorder rotation …).
    Notice {
        /// Daemon time, s.
        t_s: f64,
        /// The text.
        message: String,
    },
}
