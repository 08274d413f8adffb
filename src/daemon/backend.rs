//! The daemon's [`DaemonBackend`]: what the API server asks of the rig, answered from the
//! control loop's latest snapshot and forwarded over non-blocking hand-offs.
//!
//! - `status`: the [`StatusSlot`] snapshot plus the latest tick (drives, sensors) and the
//!   active run ([`super::status::api_status`]).
//! - `start_run`: the run is built and pre-flighted here, on the caller's thread (findings →
//!   `refused`); the state is checked against the snapshot (`invalid_state`); the recorder
//!   is started and attached to the sink and the run registered with the [`RunBook`] before
//!   the start is queued (`busy` when the command queue is full, and then nothing is left
//!   behind).
//! - `estop`: the [`EStopSwitch`], which cannot be full.
//! - `inject_fault`: the mock rig's fault inbox; `invalid_state` without a mock rig.
//! - `list_runs`, `telemetry`, `events`: the run book and the manager's broadcasts.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use tokio::sync::broadcast;

use crate::api::{
    ApiError, ClientInfo, CommandAck, DaemonBackend, Event, HoldRun, OperatorCommand, ReleaseRun,
    RunInfo, RunKind, RunOutcome, RunRequest, SignalRun, StatusSnapshot, Telemetry,
};
use crate::config::RigConfig;
use crate::control::run::{DEFAULT_RELEASE_RECORD_S, DEFAULT_RELEASE_SETTLE_S};
use crate::control::{
    Command, CommandSender, ControlState, EStopSwitch, PreparedRun, ReleaseTarget, RunRig,
    SendCommandError, StatusSlot,
};
use crate::kinematics::Pose;
use crate::physics::SuspensionParams;
use crate::record::message::metadata;
use crate::record::utc::Utc;
use crate::record::{Recorder, RecorderHandle, RunMetadata};
use crate::signal::SignalSpec;

use super::mock_io::{FaultSendError, FaultSender};
use super::recordings::{KEY_KIND, KEY_SOURCE, KEY_TOTAL_S};
use super::runs::{ActiveRun, Broadcasts, RunBook};
use super::sink::SinkControl;
use super::status;

/// Records queued for the recorder thread (a few seconds of ticks at 1 kHz).
pub const RECORD_QUEUE: usize = 8192;

/// Millimetres per metre.
const MM_PER_M: f64 = 1000.0;

/// The rig clock's reading, ns (anchors a recording's log times).
pub type ClockNow = Arc<dyn Fn() -> u64 + Send + Sync>;

/// Everything the backend is built from.
pub struct BackendParts {
    /// The validated rig config.
    pub config: Arc<RigConfig>,
    /// Its TOML text (stored with every recording).
    pub config_toml: String,
    /// The control loop's status.
    pub status: StatusSlot,
    /// The control loop's command queue.
    pub commands: CommandSender,
    /// The control loop's e-stop switch.
    pub estop: EStopSwitch,
    /// The mock rig's fault inbox (`None` on the lab hardware).
    pub faults: Option<FaultSender>,
    /// Shared with the run manager.
    pub book: Arc<RunBook>,
    /// The run manager's broadcasts.
    pub broadcasts: Broadcasts,
    /// Attaches the recorder queue to the control loop's sink.
    pub sink: SinkControl,
    /// Where runs are recorded.
    pub recording_folder: PathBuf,
    /// Relative signal-spec paths resolve against this (the daemon's working directory).
    pub cwd: PathBuf,
    /// The rig clock.
    pub clock_now: ClockNow,
    /// Counts the records every run's queue holds (a simulated clock waits on it).
    pub record_backlog: crate::record::Backlog,
}

/// The daemon's [`DaemonBackend`].
pub struct RigBackend {
    parts: BackendParts,
    run_rig: RunRig,
    next_id: AtomicU64,
    /// One start at a time: the check, the recorder and the queueing belong together.
    starting: Mutex<()>,
}

impl std::fmt::Debug for RigBackend {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RigBackend")
            .field("rig", &self.parts.config.name)
            .field("recording_folder", &self.parts.recording_folder)
            .finish_non_exhaustive()
    }
}

/// A run built and pre-flighted, not yet recorded or queued.
struct PlannedRun {
    prepared: PreparedRun,
    kind: RunKind,
    source: String,
    name: String,
    spec_text: String,
    extra: Vec<(String, String)>,
}

impl RigBackend {
    /// A backend over `parts`.
    pub fn new(parts: BackendParts) -> Self {
        Self {
            run_rig: RunRig::from_config(&parts.config),
            parts,
            next_id: AtomicU64::new(1),
            starting: Mutex::new(()),
        }
    }

    fn next_id(&self) -> u64 {
        self.next_id.fetch_add(1, Ordering::Relaxed)
    }

    /// Starts `request` as if a client had sent `start_run` (used by `rigd --run` too).
    pub fn start_run(&self, request: &RunRequest, origin: &str) -> Result<CommandAck, ApiError> {
        // One start at a time, and never waited for: a second client must not tie up the
        // API's worker (and with it status and e-stop) behind a long pre-flight.
        let _one = match self.starting.try_lock() {
            Ok(guard) => guard,
            Err(std::sync::TryLockError::Poisoned(p)) => p.into_inner(),
            Err(std::sync::TryLockError::WouldBlock) => {
                return Err(ApiError::busy(
                    "another run is being prepared (pre-flight); try again when it has started",
                ));
            }
        };
        let s = self.parts.status.latest();
        if let Some((run, _)) = self.parts.book.active() {
            return Err(ApiError::invalid_state(format!(
                "run {} is active (state {}); stop it first",
                run.name,
                status::rig_state(s.state, s.phase)
            )));
        }
        match s.state {
            ControlState::Parked => {}
            ControlState::Fault | ControlState::EStopped => {
                return Err(ApiError::invalid_state(format!(
                    "a fault is latched (state {}); reset it first",
                    status::rig_state(s.state, s.phase)
                )));
            }
            _ => {
                return Err(ApiError::invalid_state(format!(
                    "a run can only start from disabled (state {})",
                    status::rig_state(s.state, s.phase)
                )));
            }
        }
        let plan = off_the_runtime(|| self.plan(request))?;
        // The pre-flight may have taken a while: judge readiness as it is now.
        let s = self.parts.status.latest();
        if s.state != ControlState::Parked {
            return Err(ApiError::invalid_state(format!(
                "the rig left disabled during the pre-flight (state {})",
                status::rig_state(s.state, s.phase)
            )));
        }
        if !s.readiness.drives_healthy {
            return Err(ApiError::invalid_state("the drives are not healthy"));
        }
        if !s.readiness.sensors_live {
            return Err(ApiError::invalid_state(
                "the boom sensors (IMU, LVDT) are not live",
            ));
        }
        let playout_s = plan.prepared.duration_s(self.run_rig.period_s);
        let started_utc_ns = utc_now_ns();
        let mut extra = vec![
            ("rig".to_string(), self.parts.config.name.clone()),
            (KEY_KIND.to_string(), plan.kind.name().to_string()),
            (KEY_SOURCE.to_string(), plan.source.clone()),
            (KEY_TOTAL_S.to_string(), playout_s.to_string()),
            ("origin".to_string(), origin.to_string()),
        ];
        extra.extend(plan.extra);
        // Which parameter set the run's model ran on: the run's own, else the config's.
        if !extra.iter().any(|(k, _)| k == metadata::RUN_PARAMETERS_KEY) {
            let label = self.parts.config.suspension.parameters_label(None);
            extra.push((metadata::RUN_PARAMETERS_KEY.to_string(), label));
        }
        let metadata = RunMetadata {
            started_utc_ns,
            clock_at_start_ns: (self.parts.clock_now)(),
            rig_config_toml: self.parts.config_toml.clone(),
            signal_spec: plan.spec_text,
            extra,
        };
        let (record_tx, record_rx) =
            crate::record::queue_with_backlog(RECORD_QUEUE, self.parts.record_backlog.clone());
        let recorder = Recorder::start(
            &self.parts.recording_folder,
            &plan.name,
            metadata,
            record_rx,
        )
        .map_err(|e| ApiError::internal(format!("cannot start the recording: {e}")))?;
        let path = recorder.path().to_path_buf();
        let info = RunInfo {
            name: path
                .file_stem()
                .map_or_else(|| plan.name.clone(), |s| s.to_string_lossy().into_owned()),
            kind: plan.kind,
            source: plan.source,
            started_utc: Utc::from_unix_ns(started_utc_ns).rfc3339(),
            total_s: playout_s,
            elapsed_s: 0.0,
            outcome: RunOutcome::Active,
            comparison: None,
            recording_path: Some(path.display().to_string()),
        };
        let id = self.next_id();
        if let Err(mut run) =
            self.parts
                .book
                .begin(ActiveRun::new(id, info.clone(), playout_s, recorder))
        {
            discard(run.take_recorder(), &path);
            return Err(ApiError::internal("another run was registered meanwhile"));
        }
        let undo = |why: ApiError| {
            let _ = self.parts.sink.attach(None);
            if let Some(mut run) = self.parts.book.abandon(id) {
                discard(run.take_recorder(), &path);
            }
            Err(why)
        };
        if let Err(e) = self.parts.sink.attach(Some(record_tx)) {
            return undo(ApiError::internal(format!(
                "cannot attach the recording: {e}"
            )));
        }
        match self
            .parts
            .commands
            .send(id, Command::StartRun(Box::new(plan.prepared)))
        {
            Ok(()) => Ok(CommandAck {
                message: format!("run {} queued ({playout_s:.1} s)", info.name),
                run: Some(info),
            }),
            Err(SendCommandError::Busy(_)) => undo(ApiError::busy(
                "the control loop's command queue is full; try again",
            )),
            Err(SendCommandError::Stopped(_)) => {
                undo(ApiError::internal("the control loop has stopped"))
            }
        }
    }

    /// Builds and pre-flights `request`.
    fn plan(&self, request: &RunRequest) -> Result<PlannedRun, ApiError> {
        match request {
            RunRequest::Signal(s) => self.plan_signal(s),
            RunRequest::Release(r) => self.plan_release(r),
            RunRequest::Hold(h) => self.plan_hold(h),
        }
    }

    fn plan_signal(&self, s: &SignalRun) -> Result<PlannedRun, ApiError> {
        // Another parameter set for this run's model: the config's geometry and overrides
        // stay, only the named set's values change.
        let suspension = &self.parts.config.suspension;
        let model_params = s
            .parameters()
            .map(|name| {
                SuspensionParams::from_config_with_set(suspension, Some(name)).map_err(|e| {
                    ApiError::refused(
                        format!("suspension parameter set \"{name}\""),
                        vec![e.to_string()],
                    )
                })
            })
            .transpose()?;
        let path = resolve(&self.parts.cwd, Path::new(s.spec()));
        let cannot = |e: &dyn std::fmt::Display| {
            ApiError::refused("cannot build the drive signal", vec![e.to_string()])
        };
        let spec = SignalSpec::load(&path).map_err(|e| cannot(&e))?;
        let trajectory = spec
            .build_at(self.parts.config.control_rate_hz)
            .map_err(|e| cannot(&e))?;
        let scale = s.amplitude_scale();
        // The one pre-flight, as `rigctl signal check` runs it: every finding, each with
        // its limit.
        let verdict = crate::control::preflight::preflight_signal(
            &self.parts.config,
            &self.run_rig,
            &trajectory,
            scale,
        );
        let findings = verdict.findings(crate::control::preflight::MAX_FINDINGS);
        let Some(mut prepared) = verdict.into_run() else {
            return Err(ApiError::refused(
                format!("pre-flight failed (amplitude scale {scale})"),
                findings,
            ));
        };
        if let Some(p) = model_params {
            prepared = prepared.with_model_params(p).map_err(|e| {
                ApiError::refused("suspension parameters for this run", vec![e.to_string()])
            })?;
        }
        let mut extra = vec![
            ("signal_spec_path".to_string(), path.display().to_string()),
            ("amplitude_scale".to_string(), scale.to_string()),
        ];
        if let Some(set) = s.parameters() {
            let label = suspension.parameters_label(Some(set));
            extra.push((metadata::RUN_PARAMETERS_KEY.to_string(), label));
        }
        if let Some(l) = s.label() {
            extra.push(("label".to_string(), l.to_string()));
        }
        Ok(PlannedRun {
            prepared,
            kind: RunKind::Signal,
            source: path.display().to_string(),
            name: path.file_stem().map_or_else(
                || "signal".to_string(),
                |n| n.to_string_lossy().into_owned(),
            ),
            spec_text: std::fs::read_to_string(&path).unwrap_or_default(),
            extra,
        })
    }

    fn plan_release(&self, r: &ReleaseRun) -> Result<PlannedRun, ApiError> {
        let (target, source, name) = match r.target() {
            crate::api::ReleaseTarget::RollDeg(d) => (
                ReleaseTarget::Roll {
                    roll_rad: d.to_radians(),
                },
                format!("roll {d} deg"),
                "release-roll",
            ),
            crate::api::ReleaseTarget::LiftMm(mm) => (
                ReleaseTarget::Lift {
                    lift_m: mm / MM_PER_M,
                },
                format!("lift {mm} mm"),
                "release-lift",
            ),
        };
        let record_s = r.record_s().unwrap_or(DEFAULT_RELEASE_RECORD_S);
        let prepared =
            PreparedRun::release(&self.run_rig, target, DEFAULT_RELEASE_SETTLE_S, record_s)
                .map_err(|e| ApiError::refused("pre-flight failed", vec![e.to_string()]))?;
        Ok(PlannedRun {
            prepared,
            kind: RunKind::Release,
            source,
            name: name.to_string(),
            spec_text: String::new(),
            extra: vec![("record_s".to_string(), record_s.to_string())],
        })
    }

    fn plan_hold(&self, h: &HoldRun) -> Result<PlannedRun, ApiError> {
        let p = h.pose();
        let pose = Pose::from_array([
            p.surge_m,
            p.sway_m,
            p.heave_m,
            p.roll_deg.to_radians(),
            p.pitch_deg.to_radians(),
            p.yaw_deg.to_radians(),
        ]);
        let prepared = PreparedRun::hold(&self.run_rig, pose, h.duration_s())
            .map_err(|e| ApiError::refused("pre-flight failed", vec![e.to_string()]))?;
        Ok(PlannedRun {
            prepared,
            kind: RunKind::Hold,
            source: format!(
                "hold surge {} m, sway {} m, heave {} m, roll {} deg, pitch {} deg, yaw {} deg \
                 for {} s",
                p.surge_m,
                p.sway_m,
                p.heave_m,
                p.roll_deg,
                p.pitch_deg,
                p.yaw_deg,
                h.duration_s()
            ),
            name: "hold".to_string(),
            spec_text: String::new(),
            extra: Vec::new(),
        })
    }

    fn queue(&self, command: Command, message: &str) -> Result<CommandAck, ApiError> {
        match self.parts.commands.send(self.next_id(), command) {
            Ok(()) => Ok(CommandAck {
                message: message.to_string(),
                run: None,
            }),
            Err(SendCommandError::Busy(_)) => Err(ApiError::busy(
                "the control loop's command queue is full; try again",
            )),
            Err(SendCommandError::Stopped(_)) => {
                Err(ApiError::internal("the control loop has stopped"))
            }
        }
    }

    fn stop(&self) -> Result<CommandAck, ApiError> {
        let s = self.parts.status.latest();
        match s.state {
            ControlState::Engaging | ControlState::Running | ControlState::Parking => {
                self.queue(Command::Stop, "stopping: ramp out, then park")
            }
            // From Parked the loop moves a platform left away from park back to it.
            ControlState::Parked if !s.readiness.at_park => {
                self.queue(Command::Stop, "moving back to the park pose")
            }
            _ => Err(ApiError::invalid_state(format!(
                "nothing to stop (state {})",
                status::rig_state(s.state, s.phase)
            ))),
        }
    }

    fn reset_fault(&self) -> Result<CommandAck, ApiError> {
        let s = self.parts.status.latest();
        match s.state {
            ControlState::Fault | ControlState::EStopped => {
                self.queue(Command::ResetFault, "fault reset; drives disabled")
            }
            _ => Err(ApiError::invalid_state(format!(
                "no fault to reset (state {})",
                status::rig_state(s.state, s.phase)
            ))),
        }
    }

    fn inject_fault(&self, fault: &crate::api::FaultRequest) -> Result<CommandAck, ApiError> {
        let Some(inbox) = &self.parts.faults else {
            return Err(ApiError::invalid_state(
                "inject_fault: this daemon drives the lab hardware; faults can only be \
                 injected into the mock rig",
            ));
        };
        fault
            .check()
            .map_err(|m| ApiError::malformed(format!("inject_fault: fault: {m}")))?;
        match inbox.send(fault.to_mock()) {
            Ok(()) => Ok(CommandAck {
                message: format!("mock fault {} injected", fault.kind_name()),
                run: None,
            }),
            Err(FaultSendError::Full) => Err(ApiError::busy(
                "the mock rig's fault inbox is full; try again",
            )),
            Err(FaultSendError::Gone) => Err(ApiError::internal("the mock rig is gone")),
        }
    }
}

impl DaemonBackend for RigBackend {
    fn status(&self) -> StatusSnapshot {
        let s = self.parts.status.latest();
        let tick = self.parts.book.last_tick();
        let active = self.parts.book.active();
        status::api_status(&self.parts.config, &s, tick.as_ref(), active.as_ref())
    }

    fn submit(&self, cmd: OperatorCommand, from: &ClientInfo) -> Result<CommandAck, ApiError> {
        match cmd {
            OperatorCommand::StartRun(run) => self.start_run(&run, &from.to_string()),
            OperatorCommand::Stop => self.stop(),
            OperatorCommand::EStop => {
                self.parts.estop.press();
                Ok(CommandAck {
                    message:
                        "e-stop pressed: the control loop disables the drives at its next tick"
                            .to_string(),
                    run: None,
                })
            }
            OperatorCommand::ResetFault => self.reset_fault(),
            OperatorCommand::InjectFault(f) => self.inject_fault(&f),
        }
    }

    fn list_runs(&self) -> Vec<RunInfo> {
        self.parts.book.list()
    }

    fn telemetry(&self) -> broadcast::Receiver<Telemetry> {
        self.parts.broadcasts.telemetry.subscribe()
    }

    fn events(&self) -> broadcast::Receiver<Event> {
        self.parts.broadcasts.events.subscribe()
    }
}

/// Runs `f` (loading and pre-flighting a run: long for a long signal) so that the tokio
/// worker it is called on hands its other tasks to another worker meanwhile.
fn off_the_runtime<T>(f: impl FnOnce() -> T) -> T {
    match tokio::runtime::Handle::try_current() {
        Ok(h) if h.runtime_flavor() == tokio::runtime::RuntimeFlavor::MultiThread => {
            tokio::task::block_in_place(f)
        }
        _ => f(),
    }
}

/// `path` as the daemon sees it: absolute as given, relative to `cwd` otherwise.
fn resolve(cwd: &Path, path: &Path) -> PathBuf {
    if path.is_absolute() {
        path.to_path_buf()
    } else {
        cwd.join(path)
    }
}

/// Closes and removes the recording of a run that never started.
fn discard(recorder: Option<RecorderHandle>, path: &Path) {
    if let Some(r) = recorder {
        let _ = r.finish(vec![("end".to_string(), "not_started".to_string())]);
    }
    let _ = std::fs::remove_file(path);
}

/// Wall-clock UTC, ns since the Unix epoch (names the recording).
pub fn utc_now_ns() -> u64 {
    crate::hw::wall::utc_now_ns()
}
