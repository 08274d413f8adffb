//! The seam between the API server and the daemon: [`DaemonBackend`], the commands the
//! server hands it ([`OperatorCommand`]) and the errors it may answer with ([`ApiError`]).
//!
//! The server validates shape and ownership (who may command) and nothing else; the backend
//! owns every rig decision: pre-flight, state checks, and how a command reaches the control
//! thread (a bounded, non-blocking queue).

use serde::{Deserialize, Serialize};
use tokio::sync::broadcast;

use super::fault::FaultRequest;
use super::types::{Event, FilePose, RunInfo, StatusSnapshot, Telemetry};

/// What the daemon implements for the API server.
///
/// Every method is called from tokio worker threads and **must not block**: read the latest
/// snapshot the control thread published, `try_push` onto the command queue. A full queue is
/// answered with [`ErrorCode::Busy`], not by waiting.
pub trait DaemonBackend: Send + Sync + 'static {
    /// The current status, built from the latest state snapshot. Called for every `status`
    /// and `hello` request.
    fn status(&self) -> StatusSnapshot;

    /// Submits an operator command issued by `from`. The server has already checked that
    /// `from` holds control (for everything but [`OperatorCommand::EStop`]).
    ///
    /// Answer `Ok` once the command is accepted (queued for the control thread, or done);
    /// `Err` with [`ErrorCode::Refused`] and reasons when pre-flight fails,
    /// [`ErrorCode::InvalidState`] when the state machine cannot take it now,
    /// [`ErrorCode::Busy`] when the command queue is full, [`ErrorCode::Internal`] otherwise.
    ///
    /// [`OperatorCommand::EStop`] must always be accepted and must not go through anything
    /// that can be full (e.g. set an atomic flag the control thread checks every tick).
    fn submit(&self, cmd: OperatorCommand, from: &ClientInfo) -> Result<CommandAck, ApiError>;

    /// Runs the daemon knows of, oldest first.
    fn list_runs(&self) -> Vec<RunInfo>;

    /// A new receiver of live telemetry. The daemon sends every sample it wants to share
    /// (any rate; the server decimates per subscriber). Lagging receivers lose samples,
    /// which is what telemetry is for.
    fn telemetry(&self) -> broadcast::Receiver<Telemetry>;

    /// A new receiver of events (state changes, faults, run start and end, notices).
    fn events(&self) -> broadcast::Receiver<Event>;
}

/// Who issued a request: the server's id for the connection, the name the client gave in
/// `hello`, and the peer's credentials from the socket (for the run log and audit).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ClientInfo {
    /// Connection id, unique for the server's lifetime, from 1.
    pub client_id: u64,
    /// Name from `hello` (e.g. `rigctl 0.1.0`), empty before `hello`.
    pub name: String,
    /// Peer user id (`SO_PEERCRED`), if the kernel gave it.
    pub uid: Option<u32>,
    /// Peer process id, if the kernel gave it.
    pub pid: Option<i32>,
}

impl std::fmt::Display for ClientInfo {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "client {}", self.client_id)?;
        let mut parts = Vec::new();
        if !self.name.is_empty() {
            parts.push(self.name.clone());
        }
        if let Some(uid) = self.uid {
            parts.push(format!("uid {uid}"));
        }
        if let Some(pid) = self.pid {
            parts.push(format!("pid {pid}"));
        }
        if !parts.is_empty() {
            write!(f, " ({})", parts.join(", "))?;
        }
        Ok(())
    }
}

/// A command for the daemon, already checked for shape and ownership.
#[derive(Debug, Clone, PartialEq)]
pub enum OperatorCommand {
    /// Start a run (engage, ramp in, play, ramp out, park).
    StartRun(RunRequest),
    /// Controlled park: ramp out of the run, park, disable.
    Stop,
    /// Emergency stop (category 1): quick-stop ramp then power off; latches a fault.
    EStop,
    /// Re-arm after a latched fault (`fault` → `disabled`). Never restarts motion.
    ResetFault,
    /// Mock rig only: switch a simulated fault. A daemon on the lab hardware answers
    /// [`ErrorCode::InvalidState`].
    InjectFault(FaultRequest),
}

impl OperatorCommand {
    /// The request name this command came from (`start_run`, `stop`, `estop`, `reset_fault`,
    /// `inject_fault`).
    pub fn request_name(&self) -> &'static str {
        match self {
            Self::StartRun(_) => "start_run",
            Self::Stop => "stop",
            Self::EStop => "estop",
            Self::ResetFault => "reset_fault",
            Self::InjectFault(_) => "inject_fault",
        }
    }
}

/// What run to start. On the wire an object tagged by `kind`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum RunRequest {
    /// Play a drive signal from a signal spec.
    Signal(SignalRun),
    /// Step-release test.
    Release(ReleaseRun),
    /// Hold a pose.
    Hold(HoldRun),
}

/// A drive-signal run. Built only through deserialisation or [`SignalRun::new`], so the
/// values are always valid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RawSignalRun", into = "RawSignalRun")]
pub struct SignalRun {
    spec: String,
    amplitude_scale: f64,
    parameters: Option<String>,
    label: Option<String>,
}

impl SignalRun {
    /// Suspension parameter-set names the daemon knows (the rig config's `parameters`).
    pub const PARAMETER_SETS: [&'static str; 2] = ["initial", "optimum"];

    /// A signal run of `spec` (a signal-spec TOML path as the daemon sees it), with every
    /// sample scaled by `amplitude_scale` (> 0), optionally with another suspension
    /// parameter set for the model and a free-text label for the recording.
    pub fn new(
        spec: impl Into<String>,
        amplitude_scale: f64,
        parameters: Option<String>,
        label: Option<String>,
    ) -> Result<Self, String> {
        Self::try_from(RawSignalRun {
            spec: spec.into(),
            amplitude_scale,
            parameters,
            label,
        })
    }

    /// Signal-spec path.
    pub fn spec(&self) -> &str {
        &self.spec
    }

    /// Factor on every sample of the drive signal (before pre-flight).
    pub fn amplitude_scale(&self) -> f64 {
        self.amplitude_scale
    }

    /// Suspension parameter set for the model (`None`: the rig config's).
    pub fn parameters(&self) -> Option<&str> {
        self.parameters.as_deref()
    }

    /// Free-text label stored with the recording.
    pub fn label(&self) -> Option<&str> {
        self.label.as_deref()
    }
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSignalRun {
    spec: String,
    #[serde(default = "one")]
    amplitude_scale: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    parameters: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    label: Option<String>,
}

fn one() -> f64 {
    1.0
}

impl TryFrom<RawSignalRun> for SignalRun {
    type Error = String;
    fn try_from(r: RawSignalRun) -> Result<Self, String> {
        if r.spec.trim().is_empty() {
            return Err("spec must name a signal-spec file".into());
        }
        if !(r.amplitude_scale.is_finite() && r.amplitude_scale > 0.0) {
            return Err(format!(
                "amplitude_scale = {} must be a finite number greater than 0",
                r.amplitude_scale
            ));
        }
        if let Some(p) = &r.parameters
            && !Self::PARAMETER_SETS.contains(&p.as_str())
        {
            return Err(format!(
                "parameters = \"{p}\" is unknown (expected \"initial\" or \"optimum\")"
            ));
        }
        Ok(Self {
            spec: r.spec,
            amplitude_scale: r.amplitude_scale,
            parameters: r.parameters,
            label: r.label,
        })
    }
}

impl From<SignalRun> for RawSignalRun {
    fn from(s: SignalRun) -> Self {
        Self {
            spec: s.spec,
            amplitude_scale: s.amplitude_scale,
            parameters: s.parameters,
            label: s.label,
        }
    }
}

/// What a step-release test displaces before the release (the source paper's two tests:
/// boom tilted 5.7° and released; raised 50 mm and released).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ReleaseTarget {
    /// Tilt the boom by this roll, deg (non-zero).
    RollDeg(f64),
    /// Raise the boom centre by this much, mm (non-zero).
    LiftMm(f64),
}

/// A step-release run. On the wire exactly one of `roll_deg` or `lift_mm`, plus an optional
/// `record_s`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RawReleaseRun", into = "RawReleaseRun")]
pub struct ReleaseRun {
    target: ReleaseTarget,
    record_s: Option<f64>,
}

impl ReleaseRun {
    /// A release of `target`, recording `record_s` seconds after the release (`None`: the
    /// daemon's default).
    pub fn new(target: ReleaseTarget, record_s: Option<f64>) -> Result<Self, String> {
        let (roll_deg, lift_mm) = match target {
            ReleaseTarget::RollDeg(v) => (Some(v), None),
            ReleaseTarget::LiftMm(v) => (None, Some(v)),
        };
        Self::try_from(RawReleaseRun {
            roll_deg,
            lift_mm,
            record_s,
        })
    }

    /// The displacement released.
    pub fn target(&self) -> ReleaseTarget {
        self.target
    }

    /// Recording time after the release, s (`None`: the daemon's default).
    pub fn record_s(&self) -> Option<f64> {
        self.record_s
    }
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawReleaseRun {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    roll_deg: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    lift_mm: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    record_s: Option<f64>,
}

impl TryFrom<RawReleaseRun> for ReleaseRun {
    type Error = String;
    fn try_from(r: RawReleaseRun) -> Result<Self, String> {
        let nonzero = |key: &str, v: f64| {
            if v.is_finite() && v != 0.0 {
                Ok(v)
            } else {
                Err(format!("{key} = {v} must be a finite number other than 0"))
            }
        };
        let target = match (r.roll_deg, r.lift_mm) {
            (Some(v), None) => ReleaseTarget::RollDeg(nonzero("roll_deg", v)?),
            (None, Some(v)) => ReleaseTarget::LiftMm(nonzero("lift_mm", v)?),
            (Some(_), Some(_)) => return Err("give roll_deg or lift_mm, not both".into()),
            (None, None) => return Err("missing field `roll_deg` or `lift_mm`".into()),
        };
        if let Some(v) = r.record_s
            && !(v.is_finite() && v > 0.0)
        {
            return Err(format!(
                "record_s = {v} must be a finite number greater than 0"
            ));
        }
        Ok(Self {
            target,
            record_s: r.record_s,
        })
    }
}

impl From<ReleaseRun> for RawReleaseRun {
    fn from(r: ReleaseRun) -> Self {
        let (roll_deg, lift_mm) = match r.target {
            ReleaseTarget::RollDeg(v) => (Some(v), None),
            ReleaseTarget::LiftMm(v) => (None, Some(v)),
        };
        Self {
            roll_deg,
            lift_mm,
            record_s: r.record_s,
        }
    }
}

/// Hold one pose (file units) for a time, then park.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RawHoldRun", into = "RawHoldRun")]
pub struct HoldRun {
    pose: FilePose,
    duration_s: f64,
}

impl HoldRun {
    /// Hold `pose` for `duration_s` (> 0) seconds.
    pub fn new(pose: FilePose, duration_s: f64) -> Result<Self, String> {
        Self::try_from(RawHoldRun { pose, duration_s })
    }

    /// The pose to hold.
    pub fn pose(&self) -> FilePose {
        self.pose
    }

    /// How long to hold it, s.
    pub fn duration_s(&self) -> f64 {
        self.duration_s
    }
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawHoldRun {
    pose: FilePose,
    duration_s: f64,
}

impl TryFrom<RawHoldRun> for HoldRun {
    type Error = String;
    fn try_from(r: RawHoldRun) -> Result<Self, String> {
        let keys = [
            "surge_m",
            "sway_m",
            "heave_m",
            "roll_deg",
            "pitch_deg",
            "yaw_deg",
        ];
        for (key, v) in keys.iter().zip(r.pose.values()) {
            if !v.is_finite() {
                return Err(format!("pose.{key} = {v} must be a finite number"));
            }
        }
        if !(r.duration_s.is_finite() && r.duration_s > 0.0) {
            return Err(format!(
                "duration_s = {} must be a finite number greater than 0",
                r.duration_s
            ));
        }
        Ok(Self {
            pose: r.pose,
            duration_s: r.duration_s,
        })
    }
}

impl From<HoldRun> for RawHoldRun {
    fn from(h: HoldRun) -> Self {
        Self {
            pose: h.pose,
            duration_s: h.duration_s,
        }
    }
}

/// The daemon's answer to an accepted command.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CommandAck {
    /// Short human text, e.g. `run 20250413-101502-x queued (62.0 s)`.
    pub message: String,
    /// The run a `start_run` started (outcome `active`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub run: Option<RunInfo>,
}

/// Stable machine-readable error codes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ErrorCode {
    /// Not JSON, not an object, a missing or mistyped field, an invalid value, or a line
    /// longer than the limit.
    Malformed,
    /// The `type` names no request of this protocol.
    UnknownRequest,
    /// The request needs control and another client holds it (or `release_control` from a
    /// client that does not hold it).
    NotInControl,
    /// Temporarily unavailable: control held by another client (`take_control`), the
    /// daemon's command queue is full, or too many clients.
    Busy,
    /// The daemon refused the command, e.g. pre-flight failed; `reasons` says why.
    Refused,
    /// The state machine cannot take the command in its current state.
    InvalidState,
    /// Something failed inside the daemon.
    Internal,
}

impl ErrorCode {
    /// The code as written on the wire.
    pub fn name(self) -> &'static str {
        match self {
            Self::Malformed => "malformed",
            Self::UnknownRequest => "unknown_request",
            Self::NotInControl => "not_in_control",
            Self::Busy => "busy",
            Self::Refused => "refused",
            Self::InvalidState => "invalid_state",
            Self::Internal => "internal",
        }
    }
}

impl std::fmt::Display for ErrorCode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// An error answer: a stable code, a human message and, for `refused`, the reasons.
#[derive(Debug, Clone, PartialEq, thiserror::Error, Serialize, Deserialize)]
#[error("{code}: {message}{}", format_reasons(reasons))]
pub struct ApiError {
    /// Stable code for scripts.
    pub code: ErrorCode,
    /// Human-readable message.
    pub message: String,
    /// Itemised reasons (pre-flight findings …), possibly empty.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub reasons: Vec<String>,
}

fn format_reasons(reasons: &[String]) -> String {
    reasons.iter().map(|r| format!("\n  - {r}")).collect()
}

impl ApiError {
    /// An error with `code` and `message` and no reasons.
    pub fn new(code: ErrorCode, message: impl Into<String>) -> Self {
        Self {
            code,
            message: message.into(),
            reasons: Vec::new(),
        }
    }

    /// `refused` with itemised reasons.
    pub fn refused(message: impl Into<String>, reasons: Vec<String>) -> Self {
        Self {
            code: ErrorCode::Refused,
            message: message.into(),
            reasons,
        }
    }

    /// `invalid_state`.
    pub fn invalid_state(message: impl Into<String>) -> Self {
        Self::new(ErrorCode::InvalidState, message)
    }

    /// `busy`.
    pub fn busy(message: impl Into<String>) -> Self {
        Self::new(ErrorCode::Busy, message)
    }

    /// `internal`.
    pub fn internal(message: impl Into<String>) -> Self {
        Self::new(ErrorCode::Internal, message)
    }

    /// `malformed`.
    pub fn malformed(message: impl Into<String>) -> Self {
        Self::new(ErrorCode::Malformed, message)
    }
}
