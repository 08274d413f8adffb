//! `rigd`'s main: the rig of the config's backend (the mock rig, or the lab's drives over
//! SocketCAN and its sensors on serial ports), the readers, the control thread, the recorder
//! per run, the API, and an optional single run submitted by the daemon itself.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use crate::api::{ApiServer, DaemonBackend, RunRequest, ServerConfig, SignalRun};
use crate::config::{Backend, RigConfig};
use crate::control::RigIo;
use crate::control::{
    Command, ControlLoop, ControlState, DeadlineClock, EStopSwitch, RunEnd, RunSummary,
    RunnerConfig, StatusSlot, command_queue, spawn_control_thread,
};
use crate::drivers::cia402::{Cia402Master, MasterConfig};
use crate::drivers::link::TimeSource;
use crate::drivers::modbus::{LvdtReader, LvdtReaderConfig};
use crate::drivers::sbg::reader::{ImuReader, ImuReaderConfig};
use crate::hw::socketcan::SocketCanTransport;
use crate::hw::{SystemClock, wall};
use crate::mock::MockRig;

use super::backend::{BackendParts, ClockNow, RigBackend};
use super::clock::PacedClock;
use super::mock_io::{
    AppliedFaults, FaultSchedule, FaultSender, MockRigIo, ReleaseCell, fault_inbox,
};
use super::notify::{self, Watchdog};
use super::runs::{Broadcasts, ManagerParts, RunBook, RunManager, recording_files, scan};
use super::sensors::SlotSensors;
use super::sink::daemon_sink;

/// How long the drives may take from start-up to Parked.
const STARTUP_TIMEOUT: Duration = Duration::from_secs(30);
/// How long a controlled park may take after a stop.
const PARK_TIMEOUT: Duration = Duration::from_secs(60);

/// Options of [`run`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct DaemonOptions {
    /// A signal spec the daemon runs itself (through the same path as an API `start_run`),
    /// then exits.
    pub run_spec: Option<PathBuf>,
    /// Folder of the MCAP recordings (one file per run); `None`: the config's
    /// `[recording] folder`.
    pub recording_folder: Option<PathBuf>,
    /// The API socket; `None`: the config's `[api] socket_path`.
    pub socket: Option<PathBuf>,
    /// Mock rig only: simulate — run on a [`PacedClock`] at most this many times faster
    /// than real time (0: as fast as possible) instead of the system clock, with the mock
    /// rig's sensors in lock-step with the tick.
    pub time_scale: Option<f64>,
    /// Mock rig only: faults switched on the rig this long (rig time) after the `--run`
    /// run was submitted (tests, demos).
    pub mock_faults: Vec<(Duration, crate::mock::MockFault)>,
}

/// How the daemon ended.
#[derive(Debug, Clone, PartialEq)]
pub enum DaemonExit {
    /// Stopped by SIGTERM/SIGINT (a run active then was parked and recorded first).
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
        /// The IMU and LVDT rates the loop saw while the run played.
        sensor_rates: Box<SensorRates>,
        /// Rig time at the end, s.
        rig_time_s: f64,
    },
}

/// The lowest and highest whole-second sample rate the loop saw of each sensor while a run
/// played (from `status`; NaN if none was seen).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorRates {
    /// IMU (EKF_EULER) samples per second: lowest, highest.
    pub imu_hz: (f64, f64),
    /// LVDT readings per second: lowest, highest.
    pub lvdt_hz: (f64, f64),
}

impl Default for SensorRates {
    fn default() -> Self {
        Self {
            imu_hz: (f64::NAN, f64::NAN),
            lvdt_hz: (f64::NAN, f64::NAN),
        }
    }
}

impl SensorRates {
    fn observe(&mut self, imu_hz: f64, lvdt_hz: f64) {
        fn widen(range: &mut (f64, f64), v: f64) {
            if v.is_finite() {
                range.0 = if range.0.is_nan() { v } else { range.0.min(v) };
                range.1 = if range.1.is_nan() { v } else { range.1.max(v) };
            }
        }
        widen(&mut self.imu_hz, imu_hz);
        widen(&mut self.lvdt_hz, lvdt_hz);
    }
}

/// What the daemon needs of its clock beyond the tick: on simulated time, the holds that
/// keep a simulated run reproducible ([`PacedClock`]).
pub trait DaemonClock: DeadlineClock + Clone + Send + Sync + 'static {
    /// The simulated clock, if this is one (then the mock rig runs in lock-step).
    fn simulated(&self) -> Option<&PacedClock>;
}

impl DaemonClock for SystemClock {
    fn simulated(&self) -> Option<&PacedClock> {
        None
    }
}

impl DaemonClock for PacedClock {
    fn simulated(&self) -> Option<&PacedClock> {
        Some(self)
    }
}

/// Up: drives started and parked, IMU and LVDT delivering fresh valid samples (what start-up
/// waits for, and where a simulated `--run` starts).
fn up(s: &crate::control::StatusSnapshot) -> bool {
    s.state == ControlState::Parked && s.readiness.drives_healthy && s.readiness.sensors_live
}

/// Lets a held simulated clock go on (before the control thread is stopped: a hold that has
/// fired must not hold up the join).
fn release_sim<C: DaemonClock>(clock: &C) {
    if let Some(sim) = clock.simulated() {
        sim.release();
    }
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
    /// An option that only the mock rig has was given with a hardware config.
    #[error("{0} is for the mock rig only; this config's backend is hardware")]
    MockOnly(&'static str),
    /// Something failed while starting.
    #[error("start-up: {0}")]
    Startup(String),
    /// The drives did not reach Parked with live sensors in time, or start-up was cut
    /// short; the text says which and what was missing.
    #[error("start-up: {0}")]
    NotParked(String),
    /// The run spec failed to load or build.
    #[error(transparent)]
    Signal(#[from] crate::signal::SignalError),
    /// Pre-flight (or the state machine) refused the run.
    #[error("run refused: {0}")]
    Refused(String),
    /// The API socket could not be served.
    #[error(transparent)]
    Api(#[from] crate::api::ServerError),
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
    let hardware = matches!(cfg.backend, Backend::Hardware { .. });
    if hardware && options.time_scale.is_some() {
        return Err(DaemonError::MockOnly("--time-scale"));
    }
    if hardware && !options.mock_faults.is_empty() {
        return Err(DaemonError::MockOnly("scheduled mock faults"));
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

/// [`run`] on `clock` (the control loop's and the readers' time): brings up the rig of the
/// config's backend, then serves.
fn run_on<C>(
    mut cfg: RigConfig,
    toml_text: String,
    options: DaemonOptions,
    rt: &tokio::runtime::Runtime,
    clock: C,
) -> Result<DaemonExit, DaemonError>
where
    C: DaemonClock,
{
    let time = {
        let clock = clock.clone();
        TimeSource::new(move || clock.now().as_nanos())
    };
    if matches!(cfg.backend, Backend::Hardware { .. }) {
        let master = hardware_master(&cfg)?;
        let sensors = spawn_readers(&cfg, rt, &time);
        return serve(cfg, toml_text, options, rt, clock, master, sensors, None);
    }
    let (io, mock, sensors) = bring_up_mock(&mut cfg, rt, &time, clock.simulated().is_some())?;
    let sensors = match sensors {
        Some(lockstep) => Readers {
            _tasks: None,
            imu: lockstep.imu,
            lvdt: lockstep.lvdt,
        },
        None => spawn_readers(&cfg, rt, &time),
    };
    serve(cfg, toml_text, options, rt, clock, io, sensors, Some(mock))
}

/// The IMU and LVDT readers' outputs: reader tasks on the config's serial ports, stamping
/// with the rig clock, or the mock rig's lock-step readers (no tasks).
struct Readers {
    _tasks: Option<(ImuReader, LvdtReader)>,
    imu: crate::drivers::sbg::reader::ImuOutputs,
    lvdt: crate::drivers::modbus::reader::LvdtOutputs,
}

fn spawn_readers(cfg: &RigConfig, rt: &tokio::runtime::Runtime, time: &TimeSource) -> Readers {
    let (imu_reader, imu) = ImuReader::spawn(
        rt.handle(),
        &ImuReaderConfig::from_rig(&cfg.imu),
        time.clone(),
    );
    let (lvdt_reader, lvdt) = LvdtReader::spawn(
        rt.handle(),
        &LvdtReaderConfig::from_rig(&cfg.lvdt),
        time.clone(),
    );
    Readers {
        _tasks: Some((imu_reader, lvdt_reader)),
        imu,
        lvdt,
    }
}

/// The lab rig: the CiA 402 master on the config's SocketCAN interface (brought up at its
/// bit rate by `rigd-can@.service`).
fn hardware_master(cfg: &RigConfig) -> Result<Cia402Master<SocketCanTransport>, DaemonError> {
    let startup = |e: &dyn std::fmt::Display| DaemonError::Startup(e.to_string());
    let bus = SocketCanTransport::open_backend(&cfg.backend).map_err(|e| {
        // The OS's reason (no such device, permission) is the error's source.
        match std::error::Error::source(&e) {
            Some(why) => DaemonError::Startup(format!("{e}: {why}")),
            None => startup(&e),
        }
    })?;
    Cia402Master::new(bus, MasterConfig::from_rig(cfg)).map_err(|e| startup(&e))
}

/// What only the mock rig has: fault injection and the simulated boom release.
struct MockParts {
    faults: FaultSender,
    applied: AppliedFaults,
    schedule: FaultSchedule,
    release: ReleaseCell,
}

/// The mock rig and the master on its in-process bus, with its sensors in lock-step with the
/// tick (`lockstep`: simulated time; their readers' outputs are returned) or emulated on
/// pseudo-terminals (whose paths replace the config's ports, for the real readers).
fn bring_up_mock(
    cfg: &mut RigConfig,
    rt: &tokio::runtime::Runtime,
    time: &TimeSource,
    lockstep: bool,
) -> Result<(MockRigIo, MockParts, Option<crate::mock::LockstepOutputs>), DaemonError> {
    let startup = |e: &dyn std::fmt::Display| DaemonError::Startup(e.to_string());
    let mut rig = MockRig::from_config(cfg).map_err(|e| startup(&e))?;
    let endpoint = rig
        .take_can_endpoint()
        .ok_or_else(|| DaemonError::Startup("the mock rig's CAN endpoint is taken".into()))?;
    let master =
        Cia402Master::new(endpoint, MasterConfig::from_rig(cfg)).map_err(|e| startup(&e))?;
    let lockstep = if lockstep {
        Some(rig.start_lockstep_sensors().map_err(|e| startup(&e))?)
    } else {
        let ports = rig
            .start_sensors(rt.handle(), time.clone())
            .map_err(|e| startup(&e))?;
        ports.apply_to(cfg);
        None
    };
    let release = ReleaseCell::new();
    let (faults, fault_rx) = fault_inbox();
    let applied = AppliedFaults::new();
    let schedule = FaultSchedule::new();
    let io = MockRigIo::new(master, rig, release.clone())
        .with_fault_inbox(fault_rx)
        .with_applied_faults(applied.notes())
        .with_fault_schedule(schedule.clone());
    Ok((
        io,
        MockParts {
            faults,
            applied,
            schedule,
            release,
        },
        lockstep,
    ))
}

/// The daemon on a rig brought up: the control thread, the run manager, the API server,
/// systemd notification, until a signal or the end of the `--run` run.
#[allow(clippy::too_many_arguments)]
fn serve<C, Io>(
    cfg: RigConfig,
    toml_text: String,
    options: DaemonOptions,
    rt: &tokio::runtime::Runtime,
    clock: C,
    io: Io,
    readers: Readers,
    mock: Option<MockParts>,
) -> Result<DaemonExit, DaemonError>
where
    C: DaemonClock,
    Io: RigIo + Send + 'static,
{
    let startup = |e: &dyn std::fmt::Display| DaemonError::Startup(e.to_string());
    let (imu, lvdt) = (&readers.imu, &readers.lvdt);
    let sensors = SlotSensors::new(imu.attitude.clone(), lvdt.sample.clone());
    let (sink, sink_ctl, telemetry) = daemon_sink(4096);
    let (sink, fault_tx, schedule) = match mock {
        Some(m) => (
            sink.with_release(m.release).with_applied_faults(m.applied),
            Some(m.faults),
            Some(m.schedule),
        ),
        None => (sink, None, None),
    };
    let (commands, command_rx) = command_queue(8);
    let status = StatusSlot::new();
    let estop = EStopSwitch::new();
    let cl = ControlLoop::new(&cfg, io, sensors, sink, command_rx, status.clone())
        .map_err(|e| startup(&e))?
        .with_estop_switch(estop.clone());
    let runner = RunnerConfig {
        realtime: cfg.realtime,
        ..RunnerConfig::default()
    };
    let record_backlog = crate::record::Backlog::new();
    if let Some(sim) = clock.simulated() {
        // Simulated time never outruns the recorder: nothing is dropped, whatever the speed.
        let backlog = record_backlog.clone();
        sim.throttle_while(Box::new(move || {
            backlog.get() > super::backend::RECORD_QUEUE / 2
        }));
        // The `--run` run starts at the first tick parked with live sensors, in every run.
        if options.run_spec.is_some() {
            let status = status.clone();
            sim.hold_when(Box::new(move || up(&status.latest())));
        }
    }
    let thread = spawn_control_thread(cl, clock.clone(), &runner).map_err(|e| startup(&e))?;

    let interrupted = Arc::new(AtomicBool::new(false));
    {
        let flag = Arc::clone(&interrupted);
        rt.spawn(async move {
            wait_for_signal().await;
            flag.store(true, Ordering::Release);
        });
    }

    let folder = options
        .recording_folder
        .clone()
        .unwrap_or_else(|| cfg.recording.folder.clone());
    let socket = options
        .socket
        .clone()
        .unwrap_or_else(|| cfg.api.socket_path.clone());
    let cfg = Arc::new(cfg);
    let book = Arc::new(RunBook::new());
    let broadcasts = Broadcasts::new(TELEMETRY_CAPACITY, EVENT_CAPACITY);
    scan_earlier_runs(&folder, &book);
    let manager = RunManager::spawn(ManagerParts {
        telemetry,
        sink: sink_ctl.clone(),
        status: status.clone(),
        book: Arc::clone(&book),
        broadcasts: broadcasts.clone(),
    })
    .map_err(|e| startup(&e))?;
    let clock_now: ClockNow = {
        let clock = clock.clone();
        Arc::new(move || clock.now().as_nanos())
    };
    let backend = Arc::new(RigBackend::new(BackendParts {
        config: Arc::clone(&cfg),
        config_toml: toml_text,
        status: status.clone(),
        commands: commands.clone(),
        estop,
        faults: fault_tx,
        book: Arc::clone(&book),
        broadcasts,
        sink: sink_ctl,
        recording_folder: folder,
        cwd: std::env::current_dir().unwrap_or_default(),
        clock_now,
        record_backlog,
    }));
    let api: Arc<dyn DaemonBackend> = backend.clone();
    // The API gets a runtime of its own: a client's request (a long pre-flight) must not
    // hold up the sensor readers on `rt`.
    let api_rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(1)
        .thread_name("rigd-api")
        .enable_all()
        .build()
        .map_err(|e| startup(&e))?;
    let server = match api_rt.block_on(ApiServer::start(ServerConfig::new(&socket), api)) {
        Ok(s) => s,
        Err(e) => {
            manager.stop();
            release_sim(&clock);
            let _ = thread.stop();
            return Err(DaemonError::Api(e));
        }
    };

    let mut watch = Supervision {
        status: status.clone(),
        watchdog: Watchdog::from_env(),
    };
    let deadline = wall::now() + STARTUP_TIMEOUT;
    while !up(&status.latest()) {
        // Start-up may take a while (drives, sensor links); a ticking loop is alive.
        watch.poll(thread.is_finished());
        if wall::now() > deadline || thread.is_finished() || interrupted.load(Ordering::Acquire) {
            let s = status.latest();
            let why = if thread.is_finished() {
                "the control thread ended".to_string()
            } else if interrupted.load(Ordering::Acquire) {
                "interrupted by a signal".to_string()
            } else {
                format!("not parked with live sensors within {STARTUP_TIMEOUT:?}")
            };
            let missing: Vec<&str> = [
                (s.state != ControlState::Parked, "parked"),
                (!s.readiness.drives_healthy, "drives healthy"),
                (!s.readiness.sensors_live, "IMU and LVDT live"),
            ]
            .into_iter()
            .filter_map(|(missing, what)| missing.then_some(what))
            .collect();
            api_rt.block_on(server.shutdown());
            manager.stop();
            release_sim(&clock);
            let _ = thread.stop();
            return Err(DaemonError::NotParked(format!(
                "{why} (state {}; not yet: {})",
                s.state.name(),
                missing.join(", ")
            )));
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    notify::ready(&format!("parked, serving {}", socket.display()));
    eprintln!("rigd: ready on {}", socket.display());

    let run_name = match &options.run_spec {
        None => None,
        Some(spec_path) => {
            let spec = spec_path.to_string_lossy().into_owned();
            let request = SignalRun::new(spec, 1.0, None, None)
                .map(RunRequest::Signal)
                .map_err(DaemonError::Refused);
            match request.and_then(|r| {
                backend
                    .start_run(&r, "rigd --run")
                    .map_err(|e| DaemonError::Refused(e.to_string()))
            }) {
                Ok(ack) => {
                    if let Some(schedule) = &schedule {
                        schedule.schedule_from(clock.now(), &options.mock_faults);
                    }
                    // Queued (and its faults scheduled) while the simulated clock stood
                    // still: it starts at the same tick in every run.
                    release_sim(&clock);
                    ack.run.map(|r| r.name)
                }
                Err(e) => {
                    notify::stopping();
                    api_rt.block_on(server.shutdown());
                    manager.stop();
                    release_sim(&clock);
                    let _ = thread.stop();
                    return Err(e);
                }
            }
        }
    };

    // Serve until a signal (or, with --run, until that run has ended).
    let run_ended = |name: &str| book.finished().into_iter().find(|f| f.info.name == name);
    let mut sensor_rates = SensorRates::default();
    loop {
        if run_name.is_some() {
            let s = backend.status();
            if s.state == crate::api::RigState::Running {
                let rate = |r: Option<f64>| r.unwrap_or(f64::NAN);
                sensor_rates.observe(rate(s.sensors.imu.rate_hz), rate(s.sensors.lvdt.rate_hz));
            }
        }
        watch.poll(thread.is_finished());
        if interrupted.load(Ordering::Acquire) || thread.is_finished() {
            break;
        }
        if run_name.as_deref().is_some_and(|n| run_ended(n).is_some()) {
            break;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    // Shutting down from here on (systemd stops expecting READY/WATCHDOG semantics of a
    // running service but keeps the watchdog armed while we park).
    notify::stopping();
    // A signal during a run: controlled park, recording finished with the summary.
    if book.has_active() && !thread.is_finished() {
        let mut stop_sent = false;
        let park_deadline = wall::now() + PARK_TIMEOUT;
        while book.has_active() && wall::now() < park_deadline && !thread.is_finished() {
            if !stop_sent {
                stop_sent = commands.send(u64::MAX - 1, Command::Stop).is_ok();
            }
            watch.poll(thread.is_finished());
            std::thread::sleep(Duration::from_millis(10));
        }
    }
    api_rt.block_on(server.shutdown());
    manager.stop();
    let fault = super::status::fault_info(&status.latest());
    let crashed = thread.is_finished();
    release_sim(&clock);
    let _ = thread.stop();
    if crashed {
        return Err(DaemonError::ControlThread);
    }
    let Some(name) = run_name else {
        return Ok(DaemonExit::Shutdown);
    };
    let finished = run_ended(&name).ok_or(DaemonError::ControlThread)?;
    if let Some(why) = finished.refused {
        return Err(DaemonError::Refused(why));
    }
    let summary = finished.summary.ok_or(DaemonError::ControlThread)?;
    Ok(DaemonExit::RunEnded {
        summary: Box::new(summary),
        recording: finished.recording,
        interrupted: interrupted.load(Ordering::Acquire),
        fault: finished.fault.or(fault),
        sensor_rates: Box::new(sensor_rates),
        rig_time_s: clock.now().as_secs_f64(),
    })
}

/// Capacity of the telemetry broadcast per lagging subscriber (1 s at the highest rate).
const TELEMETRY_CAPACITY: usize = 128;
/// Capacity of the event broadcast per lagging subscriber.
const EVENT_CAPACITY: usize = 256;

/// Feeds the systemd watchdog from the main thread while the daemon waits.
struct Supervision {
    status: StatusSlot,
    watchdog: Watchdog,
}

impl Supervision {
    fn poll(&mut self, thread_finished: bool) {
        self.watchdog.poll(&self.status.latest(), !thread_finished);
    }
}

/// Reads the recordings already in `folder` (earlier lifetimes, runs a killed daemon left
/// unfinished) into `book`, on a thread of its own: long files take a while to read.
fn scan_earlier_runs(folder: &Path, book: &Arc<RunBook>) {
    let files = recording_files(folder);
    if files.is_empty() {
        return;
    }
    let book = Arc::clone(book);
    let spawned = std::thread::Builder::new()
        .name("rigd-run-scan".to_string())
        .spawn(move || book.add_past(scan(&files)));
    if let Err(e) = spawned {
        eprintln!("rigd: cannot read the earlier recordings: {e}");
    }
}

/// The run end's name.
pub fn end_name(end: RunEnd) -> &'static str {
    super::recordings::end_name(end)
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
