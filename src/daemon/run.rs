//! `rigd`'s main: the mock rig (or, later, the lab hardware), the readers, the control
//! thread, the recorder per run, and an optional single run submitted by the daemon itself.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use crate::config::{Backend, RigConfig};
use crate::control::{
    Command, ControlEvent, ControlLoop, ControlState, DeadlineClock, PreparedRun, RunEnd,
    RunSummary, RunnerConfig, StatusSlot, command_queue, spawn_control_thread,
};
use crate::drivers::cia402::{Cia402Master, MasterConfig};
use crate::drivers::link::TimeSource;
use crate::drivers::modbus::{LvdtReader, LvdtReaderConfig};
use crate::drivers::sbg::reader::{ImuReader, ImuReaderConfig};
use crate::hw::SystemClock;
use crate::mock::MockRig;
use crate::record::{Recorder, RunMetadata};
use crate::signal::SignalSpec;

use super::clock::{PacedClock, SensorGated};
use super::mock_io::{FaultInbox, MockRigIo, ReleaseCell};
use super::sensors::SlotSensors;
use super::sink::{Telemetry, daemon_sink};

/// How long the drives may take from start-up to Parked.
const STARTUP_TIMEOUT: Duration = Duration::from_secs(30);
/// How long a controlled park may take after a stop.
const PARK_TIMEOUT: Duration = Duration::from_secs(60);
/// Records queued for the recorder thread (a few seconds of ticks at 1 kHz).
const RECORD_QUEUE: usize = 8192;

/// Options of [`run`].
#[derive(Debug, Clone, PartialEq)]
pub struct DaemonOptions {
    /// A signal spec the daemon runs itself, then exits.
    pub run_spec: Option<PathBuf>,
    /// Folder of the MCAP recordings (one file per run).
    pub recording_folder: PathBuf,
    /// Mock rig only: run on a [`PacedClock`] at most this many times faster than real
    /// time (0: as fast as possible) instead of the system clock.
    pub time_scale: Option<f64>,
    /// Mock rig only: faults switched on the rig this long (rig time) after the `--run`
    /// run was submitted (tests, demos).
    pub mock_faults: Vec<(Duration, crate::mock::MockFault)>,
}

impl Default for DaemonOptions {
    fn default() -> Self {
        Self {
            run_spec: None,
            recording_folder: PathBuf::from("runs"),
            time_scale: None,
            mock_faults: Vec::new(),
        }
    }
}

/// How the daemon ended.
#[derive(Debug, Clone, PartialEq)]
pub enum DaemonExit {
    /// Stopped by SIGTERM/SIGINT with no run active.
    Shutdown,
    /// The `--run` run ended (see its summary) and was recorded.
    RunEnded {
        /// The run's figures and how it ended.
        summary: Box<RunSummary>,
        /// The MCAP file.
        recording: PathBuf,
        /// A SIGTERM/SIGINT stopped it.
        interrupted: bool,
        /// The fault latched at the end (an e-stop has code `estop`), if any.
        fault: Option<crate::api::FaultInfo>,
        /// The paced clock's sensor-gate counters (`None` on the system clock).
        sensor_gate: Option<Box<super::gate::SensorGateStats>>,
    },
}

/// Errors of [`run`].
#[derive(Debug, thiserror::Error)]
pub enum DaemonError {
    /// The config could not be read or is invalid.
    #[error(transparent)]
    Config(#[from] crate::config::ConfigError),
    /// The config file could not be read.
    #[error("{path}: {source}")]
    Read {
        /// The file.
        path: String,
        /// Why.
        source: std::io::Error,
    },
    /// The hardware backend is not wired in this build.
    #[error("backend `hardware` is not wired into rigd yet; use a mock config")]
    HardwareNotWired,
    /// Something failed while starting.
    #[error("start-up: {0}")]
    Startup(String),
    /// The drives did not reach Parked with live sensors.
    #[error("the rig did not reach parked with live sensors within {0:?} (state {1})")]
    NotParked(Duration, &'static str),
    /// The run spec failed to load or build.
    #[error(transparent)]
    Signal(#[from] crate::signal::SignalError),
    /// Pre-flight refused the run.
    #[error("run refused: {0}")]
    Refused(String),
    /// The recorder failed.
    #[error(transparent)]
    Record(#[from] crate::record::Error),
    /// The control thread ended unexpectedly.
    #[error("the control thread ended unexpectedly")]
    ControlThread,
}

/// Runs the daemon on the config at `config_path` until a SIGTERM/SIGINT or, with
/// [`DaemonOptions::run_spec`], until that run has ended and the rig is parked again.
pub fn run(config_path: &Path, options: DaemonOptions) -> Result<DaemonExit, DaemonError> {
    let path = config_path.display().to_string();
    let toml_text = std::fs::read_to_string(config_path).map_err(|source| DaemonError::Read {
        path: path.clone(),
        source,
    })?;
    let cfg = RigConfig::from_toml_str(&path, &toml_text)?;
    if !matches!(cfg.backend, Backend::Mock) {
        return Err(DaemonError::HardwareNotWired);
    }
    let startup = |e: &dyn std::fmt::Display| DaemonError::Startup(e.to_string());
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .map_err(|e| startup(&e))?;
    match options.time_scale {
        None => run_on(cfg, toml_text, options, &rt, SystemClock::new()),
        Some(scale) => run_on(cfg, toml_text, options, &rt, PacedClock::new(scale)),
    }
}

/// [`run`] on `clock` (the control loop's and the readers' time).
fn run_on<C>(
    mut cfg: RigConfig,
    toml_text: String,
    options: DaemonOptions,
    rt: &tokio::runtime::Runtime,
    clock: C,
) -> Result<DaemonExit, DaemonError>
where
    C: DeadlineClock + SensorGated + Clone + Send + Sync + 'static,
{
    let startup = |e: &dyn std::fmt::Display| DaemonError::Startup(e.to_string());
    let time = {
        let clock = clock.clone();
        TimeSource::new(move || clock.now().as_nanos())
    };

    let mut rig = MockRig::from_config(&cfg).map_err(|e| startup(&e))?;
    let endpoint = rig
        .take_can_endpoint()
        .ok_or_else(|| DaemonError::Startup("the mock rig's CAN endpoint is taken".into()))?;
    let master =
        Cia402Master::new(endpoint, MasterConfig::from_rig(&cfg)).map_err(|e| startup(&e))?;
    let ports = rig
        .start_sensors(rt.handle(), time.clone())
        .map_err(|e| startup(&e))?;
    ports.apply_to(&mut cfg);
    let (_imu_reader, imu) = ImuReader::spawn(
        rt.handle(),
        &ImuReaderConfig::from_rig(&cfg.imu),
        time.clone(),
    );
    let (_lvdt_reader, lvdt) =
        LvdtReader::spawn(rt.handle(), &LvdtReaderConfig::from_rig(&cfg.lvdt), time);
    clock.gate_on_sensors(&imu.attitude, &lvdt.sample, &cfg.safety, rt.handle());

    let release = ReleaseCell::new();
    let faults = FaultInbox::new();
    let io = MockRigIo::new(master, rig, release.clone()).with_fault_inbox(faults.clone());
    let sensors = SlotSensors::new(imu.attitude.clone(), lvdt.sample.clone());
    let (sink, sink_ctl, telemetry) = daemon_sink(4096);
    let sink = sink.with_release(release);
    let (commands, command_rx) = command_queue(8);
    let status = StatusSlot::new();
    let cl = ControlLoop::new(&cfg, io, sensors, sink, command_rx, status.clone())
        .map_err(|e| startup(&e))?;
    let run_rig = cl.run_rig().clone();
    let runner = RunnerConfig {
        realtime: cfg.realtime,
        ..RunnerConfig::default()
    };
    let thread = spawn_control_thread(cl, clock.clone(), &runner).map_err(|e| startup(&e))?;

    let interrupted = Arc::new(AtomicBool::new(false));
    {
        let flag = Arc::clone(&interrupted);
        rt.spawn(async move {
            wait_for_signal().await;
            flag.store(true, Ordering::Release);
        });
    }

    let drain = || while telemetry.try_recv().is_ok() {};
    let deadline = Instant::now() + STARTUP_TIMEOUT;
    // Up: drives started and parked, IMU and LVDT delivering fresh valid samples.
    let up = |s: &crate::control::StatusSnapshot| {
        s.state == ControlState::Parked && s.readiness.drives_healthy && s.readiness.sensors_live
    };
    while !up(&status.latest()) {
        drain();
        if Instant::now() > deadline || thread.is_finished() {
            let _ = thread.stop();
            return Err(DaemonError::NotParked(
                STARTUP_TIMEOUT,
                status.latest().state.name(),
            ));
        }
        std::thread::sleep(Duration::from_millis(5));
    }

    let Some(spec_path) = options.run_spec else {
        while !interrupted.load(Ordering::Acquire) {
            drain();
            std::thread::sleep(Duration::from_millis(20));
        }
        let _ = thread.stop();
        return Ok(DaemonExit::Shutdown);
    };

    let spec = SignalSpec::load(&spec_path)?;
    let trajectory = spec.build_at(cfg.control_rate_hz)?;
    let poses = (0..trajectory.len())
        .map(|k| trajectory.pose_at(k))
        .collect();
    // The spec's preprocessing has faded the signal in and out already.
    let prepared = match PreparedRun::signal(&run_rig, poses, 0.0) {
        Ok(p) => p,
        Err(e) => {
            let _ = thread.stop();
            return Err(DaemonError::Refused(e.to_string()));
        }
    };
    let spec_text = std::fs::read_to_string(&spec_path).unwrap_or_default();
    let run_name = spec_path
        .file_stem()
        .map_or_else(|| "run".to_string(), |s| s.to_string_lossy().into_owned());
    let (record_tx, record_rx) = crate::record::queue(RECORD_QUEUE);
    let metadata = RunMetadata {
        started_utc_ns: utc_now_ns(),
        clock_at_start_ns: clock.now().as_nanos(),
        rig_config_toml: toml_text,
        signal_spec: spec_text,
        extra: vec![
            ("rig".to_string(), cfg.name.clone()),
            (
                "signal_spec_path".to_string(),
                spec_path.display().to_string(),
            ),
        ],
    };
    let recorder = Recorder::start(&options.recording_folder, &run_name, metadata, record_rx)?;
    sink_ctl.attach(Some(record_tx)).map_err(|e| startup(&e))?;
    commands
        .send(1, Command::StartRun(Box::new(prepared)))
        .map_err(|e| startup(&e))?;
    faults.schedule_from(clock.now(), &options.mock_faults);

    let mut summary = None;
    let mut stop_sent = false;
    let mut park_deadline = None;
    loop {
        while let Ok(item) = telemetry.try_recv() {
            if let Telemetry::Event(ControlEvent::RunFinished { summary: s, .. }) = item {
                summary = Some(s);
            }
            if let Telemetry::Event(ControlEvent::Command {
                command: "start_run",
                outcome,
                ..
            }) = item
                && outcome != crate::control::CommandOutcome::Accepted
            {
                let _ = thread.stop();
                let _ = recorder.finish(Vec::new());
                let st = status.latest();
                let why = match outcome {
                    crate::control::CommandOutcome::EngageRefused(r) => r.name().to_string(),
                    other => format!("{other:?}"),
                };
                let fault = super::status::fault_info(&st)
                    .map(|f| format!(", fault {}: {}", f.code, f.reason))
                    .unwrap_or_default();
                return Err(DaemonError::Refused(format!(
                    "{why} (state {}{fault})",
                    st.state.name()
                )));
            }
        }
        let state = status.latest().state;
        if summary.is_some()
            && matches!(
                state,
                ControlState::Parked | ControlState::Fault | ControlState::EStopped
            )
        {
            break;
        }
        if interrupted.load(Ordering::Acquire) && !stop_sent {
            stop_sent = commands.send(2, Command::Stop).is_ok();
            park_deadline = Some(Instant::now() + PARK_TIMEOUT);
        }
        if park_deadline.is_some_and(|d| Instant::now() > d) || thread.is_finished() {
            break;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    // Give the last ticks a moment to reach the queue, then detach and close the file.
    std::thread::sleep(Duration::from_millis(20));
    let _ = sink_ctl.attach(None);
    std::thread::sleep(Duration::from_millis(20));
    let info = recorder.finish(summary_pairs(summary.as_ref()))?;
    let fault = super::status::fault_info(&status.latest());
    let _ = thread.stop();
    let summary = summary.ok_or(DaemonError::ControlThread)?;
    Ok(DaemonExit::RunEnded {
        summary: Box::new(summary),
        recording: info.path,
        interrupted: interrupted.load(Ordering::Acquire),
        fault,
        sensor_gate: clock.sensor_gate_stats().map(Box::new),
    })
}

/// The run's final figures as the recording's summary key/value pairs (SI units).
fn summary_pairs(summary: Option<&RunSummary>) -> Vec<(String, String)> {
    let Some(s) = summary else {
        return vec![("end".to_string(), "unknown".to_string())];
    };
    let mut out = vec![
        ("end".to_string(), end_name(s.end).to_string()),
        ("played_s".to_string(), s.played_s.to_string()),
    ];
    for (name, c) in [("roll_rad", &s.roll), ("disp_m", &s.disp)] {
        let fields = [
            ("samples", c.samples as f64),
            ("rms_measured", c.rms_measured),
            ("rms_predicted", c.rms_predicted),
            ("std_measured", c.std_measured),
            ("std_predicted", c.std_predicted),
            ("rmse", c.rmse),
            ("correlation", c.correlation.unwrap_or(f64::NAN)),
            ("peak_measured", c.peak_measured),
            ("peak_predicted", c.peak_predicted),
        ];
        for (k, v) in fields {
            out.push((format!("{name}.{k}"), v.to_string()));
        }
    }
    out
}

/// The run end's name.
pub fn end_name(end: RunEnd) -> &'static str {
    match end {
        RunEnd::Completed => "completed",
        RunEnd::Stopped => "stopped",
        RunEnd::Aborted => "aborted",
    }
}

/// Wall-clock UTC, ns since the Unix epoch (names the recording).
fn utc_now_ns() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| u64::try_from(d.as_nanos()).unwrap_or(u64::MAX))
}

/// Resolves on SIGINT or SIGTERM.
async fn wait_for_signal() {
    let term = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut s) => {
                s.recv().await;
            }
            Err(_) => std::future::pending::<()>().await,
        }
    };
    tokio::select! {
        _ = tokio::signal::ctrl_c() => {}
        _ = term => {}
    }
}
