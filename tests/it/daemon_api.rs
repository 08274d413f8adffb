//! The real `rigd` binary on the mock rig, driven over its API socket with
//! `rigd::api::Client`: status, runs to completion, stop, e-stop and reset, control
//! ownership, bad requests, injected faults, SIGTERM and SIGKILL mid-run, and the runs a
//! restarted daemon finds in its recording folder.
//!
//! Every test starts its own daemon on a socket and recording folder of its own, and waits
//! on states (polling `status` with a generous timeout) rather than for fixed times.

// Test helpers: a failed set-up step should stop the test right there.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::{Mutex, MutexGuard, PoisonError, mpsc};
use std::time::{Duration, Instant};

use rigd::api::{
    Client, ErrorCode, FaultRequest, RigState, RunInfo, RunOutcome, RunRequest, SignalRun,
    StatusSnapshot,
};
use tokio::io::{AsyncBufReadExt, AsyncWriteExt};

/// How long a daemon may take to come up parked with live sensors, and a state to be
/// reached, on a loaded two-core machine.
const READY_TIMEOUT: Duration = Duration::from_secs(60);
const STATE_TIMEOUT: Duration = Duration::from_secs(60);

/// The daemon's clock: simulated time paced at 4× real time (the sensors in lock-step, so a
/// loaded machine slows the rig down instead of making its sensors look stale or its ticks
/// late), slow enough that a client polling `status` sees each state of a 3 s run.
const TIME_SCALE: &str = "4";

use crate::support::sine_spec::{Sine, sine_spec};

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rigd-daemon-api-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The shipped mock-rig config, unchanged.
fn mock_config(_dir: &Path) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("rig-configs/mock-rig.toml")
}

/// A spec file in `dir`: heave 20 mm at 1 Hz with 1 s fades, `duration_s` long (3 s for
/// a whole run; runs that are cut short use 8 s).
fn spec(dir: &Path, name: &str, duration_s: u32) -> PathBuf {
    let path = dir.join(format!("{name}.toml"));
    let heave = Sine::Heave {
        amplitude_m: 0.02,
        frequency_hz: 1.0,
    };
    std::fs::write(&path, sine_spec(f64::from(duration_s), 1.0, &[heave])).unwrap();
    path
}

fn signal(spec: &Path, amplitude_scale: f64) -> RunRequest {
    RunRequest::Signal(SignalRun::new(spec.to_str().unwrap(), amplitude_scale, None, None).unwrap())
}

/// One daemon at a time in this module, whatever `--test-threads` says: each runs a
/// real-time control loop and sensor emulators, and two cores shared with a build do not
/// carry several.
static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

/// A `rigd` child on its own socket and recording folder; killed when dropped.
struct Daemon {
    child: Child,
    socket: PathBuf,
    runs: PathBuf,
    stderr: mpsc::Receiver<String>,
    log: Vec<String>,
    rt: tokio::runtime::Runtime,
    _turn: MutexGuard<'static, ()>,
}

impl Daemon {
    /// Starts rigd in `dir` and waits for `rigd: ready on <socket>`.
    fn start(dir: &Path, extra: &[&str]) -> Self {
        let turn = ONE_AT_A_TIME.lock().unwrap_or_else(PoisonError::into_inner);
        let socket = dir.join("rigd.sock");
        let runs = dir.join("runs");
        let mut child = Command::new(env!("CARGO_BIN_EXE_rigd"))
            .arg("--config")
            .arg(mock_config(dir))
            .arg("--socket")
            .arg(&socket)
            .arg("--recording-folder")
            .arg(&runs)
            .args(["--time-scale", TIME_SCALE])
            .args(extra)
            .current_dir(dir)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let (tx, stderr) = mpsc::channel();
        let err = child.stderr.take().unwrap();
        std::thread::spawn(move || {
            for line in BufReader::new(err).lines().map_while(Result::ok) {
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        let rt = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .unwrap();
        let mut d = Self {
            child,
            socket,
            runs,
            stderr,
            log: Vec::new(),
            rt,
            _turn: turn,
        };
        let ready = format!("rigd: ready on {}", d.socket.display());
        d.wait_stderr(&ready, READY_TIMEOUT);
        d
    }

    /// Waits for a stderr line containing `needle`.
    fn wait_stderr(&mut self, needle: &str, timeout: Duration) {
        let until = Instant::now() + timeout;
        while !self.log.iter().any(|l| l.contains(needle)) {
            let left = until.saturating_duration_since(Instant::now());
            match self.stderr.recv_timeout(left) {
                Ok(line) => self.log.push(line),
                Err(_) => panic!(
                    "no `{needle}` from rigd in {timeout:?}; stderr:\n{:#?}",
                    self.log
                ),
            }
        }
    }

    fn client(&self, name: &str) -> Client {
        let mut c = self
            .rt
            .block_on(Client::connect(&self.socket, name))
            .unwrap();
        // A pre-flight in a debug build on a loaded machine may take a while.
        c.set_timeout(Duration::from_secs(60));
        c
    }

    fn status(&self, c: &mut Client) -> StatusSnapshot {
        self.rt.block_on(c.status()).unwrap().status
    }

    /// Polls status until `want` holds; returns that status.
    fn wait_for(
        &self,
        c: &mut Client,
        what: &str,
        want: impl Fn(&StatusSnapshot) -> bool,
    ) -> StatusSnapshot {
        let until = Instant::now() + STATE_TIMEOUT;
        loop {
            let s = self.status(c);
            if want(&s) {
                return s;
            }
            assert!(
                Instant::now() < until,
                "not {what} within {STATE_TIMEOUT:?}; state {}, fault {:?}, run {:?}; \
                 rigd stderr: {:?}",
                s.state,
                s.fault,
                s.run,
                self.stderr.try_iter().collect::<Vec<_>>()
            );
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    /// Starts `run` once the rig is ready for it (parked, sensors live) and waits until it
    /// has engaged; a refusal at engage fails the test with rigd's reason.
    fn start_run(&self, c: &mut Client, run: RunRequest) -> RunInfo {
        self.wait_for(c, "ready to engage", |s| {
            s.state == RigState::Disabled && s.sensors.imu.live && s.sensors.lvdt.live
        });
        let info = self.rt.block_on(c.start_run(run)).unwrap().run.unwrap();
        let refusal = format!("run {} refused at engage", info.name);
        let until = Instant::now() + STATE_TIMEOUT;
        loop {
            if let Some(line) = self.stderr.try_iter().find(|l| l.contains(&refusal)) {
                panic!("{line}");
            }
            // The run is listed as soon as it is queued; it has engaged once the state
            // leaves `disabled`.
            if self.status(c).state != RigState::Disabled {
                return info;
            }
            assert!(
                Instant::now() < until,
                "run {} neither engaged nor refused",
                info.name
            );
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// Waits until the run is playing (fading in or running).
    fn wait_playing(&self, c: &mut Client) -> StatusSnapshot {
        self.wait_for(c, "playing", |s| {
            matches!(s.state, RigState::RampIn | RigState::Running)
        })
    }

    fn runs(&self, c: &mut Client) -> Vec<RunInfo> {
        self.rt.block_on(c.list_runs(None)).unwrap().runs
    }

    /// Polls list_runs until the run `name` has an outcome other than `active`.
    fn wait_ended(&self, c: &mut Client, name: &str) -> RunInfo {
        let until = Instant::now() + STATE_TIMEOUT;
        loop {
            if let Some(r) = self
                .runs(c)
                .into_iter()
                .find(|r| r.name == name && r.outcome != RunOutcome::Active)
            {
                return r;
            }
            assert!(
                Instant::now() < until,
                "run {name} did not end; rigd stderr: {:?}",
                self.stderr.try_iter().collect::<Vec<_>>()
            );
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    fn signal(&self, sig: &str) {
        let ok = Command::new("kill")
            .arg(format!("-{sig}"))
            .arg(self.child.id().to_string())
            .status()
            .unwrap()
            .success();
        assert!(ok, "kill -{sig} failed");
    }

    /// Waits for the child to exit.
    fn wait_exit(&mut self, timeout: Duration) -> ExitStatus {
        let until = Instant::now() + timeout;
        loop {
            if let Some(status) = self.child.try_wait().unwrap() {
                while let Ok(line) = self.stderr.try_recv() {
                    self.log.push(line);
                }
                return status;
            }
            assert!(Instant::now() < until, "rigd did not exit in {timeout:?}");
            std::thread::sleep(Duration::from_millis(50));
        }
    }
}

impl Drop for Daemon {
    fn drop(&mut self) {
        if let Ok(None) = self.child.try_wait() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

fn summary_of(path: &str) -> std::collections::BTreeMap<String, String> {
    let rec = rigd::record::reader::read(path).unwrap();
    assert!(!rec.truncated, "{path}: {:?}", rec.warnings);
    rec.metadata
        .get("run_summary")
        .cloned()
        .unwrap_or_else(|| panic!("{path} has no run_summary"))
}

#[test]
fn status_is_served_and_a_short_run_completes_and_is_listed_with_its_figures() {
    let dir = temp_dir("complete");
    let d = Daemon::start(&dir, &[]);
    let mut c = d.client("test");
    let s = d.status(&mut c);
    assert_eq!(s.rig, "mock-rig");
    assert_eq!(s.state, RigState::Disabled);
    assert_eq!(s.fault, None);
    assert_eq!(s.drives.len(), 6);
    assert!(s.sensors.imu.live && s.sensors.lvdt.live, "{:?}", s.sensors);
    assert_eq!(s.loop_timing.rate_hz, 500.0);
    // The socket is the operators' group's only.
    let mode = std::os::unix::fs::PermissionsExt::mode(
        &std::fs::metadata(&d.socket).unwrap().permissions(),
    );
    assert_eq!(mode & 0o777, 0o660);

    let run = d.start_run(&mut c, signal(&spec(&dir, "short", 3), 1.0));
    assert_eq!(run.outcome, RunOutcome::Active);
    assert!((run.total_s - 3.0).abs() < 0.01, "{run:?}");
    let during = d.wait_playing(&mut c);
    assert_eq!(
        during.run.as_ref().map(|r| r.name.as_str()),
        Some(&*run.name)
    );
    assert_eq!(during.recording_path, run.recording_path);
    // The mock IMU sends 200 Hz and the DAQ is polled at 200 Hz (mock-rig.toml); a starved
    // emulator on a loaded machine sends fewer, and the loop sees at most one per tick.
    for (name, sensor) in [("imu", during.sensors.imu), ("lvdt", during.sensors.lvdt)] {
        let rate_hz = sensor
            .rate_hz
            .unwrap_or_else(|| panic!("{name}: no rate: {sensor:?}"));
        assert!(rate_hz > 50.0 && rate_hz <= 500.0, "{name}: {sensor:?}");
    }

    let done = d.wait_ended(&mut c, &run.name);
    assert_eq!(done.outcome, RunOutcome::Completed, "{done:?}");
    assert!((done.elapsed_s - 3.0).abs() < 0.05, "{done:?}");
    let cmp = done.comparison.unwrap();
    // The IMU delivers 200 Hz, 600 samples in 3 s; a starved emulator on a loaded machine
    // fewer, but a comparison of a handful would be no comparison.
    assert!(cmp.samples > 100, "{cmp:?}");
    // A 20 mm heave moves the boom centre: measured and predicted displacement both show it.
    assert!(cmp.disp_rms_measured_mm > 1.0, "{cmp:?}");
    assert!(cmp.disp_rms_predicted_mm > 1.0, "{cmp:?}");
    let s = d.wait_for(&mut c, "parked", |s| s.state == RigState::Disabled);
    assert_eq!(s.run, None);
    let summary = summary_of(done.recording_path.as_deref().unwrap());
    assert_eq!(summary["outcome"], "completed");
    assert_eq!(summary["end"], "completed");
    // The model ran on the config's set, and the recording says so.
    let report = rigd::report::open(done.recording_path.as_deref().unwrap()).unwrap();
    assert_eq!(
        report.report.run.model_parameters.as_deref(),
        Some("initial")
    );
}

#[test]
fn a_run_on_another_parameter_set_is_recorded_with_it() {
    let dir = temp_dir("parameters");
    let d = Daemon::start(&dir, &[]);
    let mut c = d.client("test");
    let spec = spec(&dir, "optimum", 3);
    let run = SignalRun::new(spec.to_str().unwrap(), 1.0, Some("optimum".into()), None).unwrap();
    let started = d.start_run(&mut c, RunRequest::Signal(run));
    let done = d.wait_ended(&mut c, &started.name);
    assert_eq!(done.outcome, RunOutcome::Completed, "{done:?}");
    let path = done.recording_path.unwrap();
    let rec = rigd::record::reader::read(&path).unwrap();
    assert_eq!(rec.metadata["run"]["suspension_parameters"], "optimum");
    let report = rigd::report::analyse(&rec).unwrap().report;
    assert_eq!(report.run.model_parameters.as_deref(), Some("optimum"));
    assert!(report.to_text().contains("model set  optimum"));
}

#[test]
fn an_observer_cannot_stop_but_can_estop_and_reset_re_arms_to_parked() {
    let dir = temp_dir("estop");
    let d = Daemon::start(&dir, &[]);
    let mut operator = d.client("operator");
    let mut observer = d.client("observer");
    let run = d.start_run(&mut operator, signal(&spec(&dir, "long", 8), 1.0));
    d.wait_playing(&mut observer);
    let e = d.rt.block_on(observer.stop()).unwrap_err();
    assert_eq!(e.api_error().map(|a| a.code), Some(ErrorCode::NotInControl));
    assert!(
        d.status(&mut observer).state.is_moving(),
        "a refused stop changed nothing"
    );
    d.rt.block_on(observer.estop()).unwrap();
    let s = d.wait_for(&mut operator, "e-stopped", |s| s.state == RigState::Fault);
    assert_eq!(s.fault.as_ref().map(|f| f.code.as_str()), Some("estop"));
    let ended = d.wait_ended(&mut operator, &run.name);
    assert_eq!(ended.outcome, RunOutcome::Estopped);
    assert!(ended.elapsed_s < 8.0, "{ended:?}");
    // Only the holder of control may re-arm.
    let e = d.rt.block_on(observer.reset_fault()).unwrap_err();
    assert_eq!(e.api_error().map(|a| a.code), Some(ErrorCode::NotInControl));
    d.rt.block_on(operator.reset_fault()).unwrap();
    let s = d.wait_for(&mut operator, "re-armed", |s| s.state == RigState::Disabled);
    assert_eq!(s.fault, None);
    assert_eq!(
        summary_of(ended.recording_path.as_deref().unwrap())["outcome"],
        "estopped"
    );
}

#[test]
fn stop_mid_run_parks_and_the_run_is_listed_as_stopped() {
    let dir = temp_dir("stop");
    let d = Daemon::start(&dir, &[]);
    let mut c = d.client("test");
    let run = d.start_run(&mut c, signal(&spec(&dir, "long", 8), 1.0));
    d.wait_playing(&mut c);
    // A second start while one is active is the wrong state, not a queued run.
    let e =
        d.rt.block_on(c.start_run(signal(&spec(&dir, "other", 3), 1.0)))
            .unwrap_err();
    assert_eq!(e.api_error().map(|a| a.code), Some(ErrorCode::InvalidState));
    d.rt.block_on(c.stop()).unwrap();
    let ended = d.wait_ended(&mut c, &run.name);
    assert_eq!(ended.outcome, RunOutcome::Stopped, "{ended:?}");
    assert!(ended.elapsed_s < 8.0, "{ended:?}");
    let s = d.wait_for(&mut c, "parked", |s| s.state == RigState::Disabled);
    assert_eq!(s.fault, None);
    let runs = d.runs(&mut c);
    assert_eq!(runs.len(), 1, "only the stopped run: {runs:?}");
    assert_eq!(
        summary_of(ended.recording_path.as_deref().unwrap())["outcome"],
        "stopped"
    );
}

#[test]
fn a_malformed_request_and_a_refused_pre_flight_change_nothing() {
    let dir = temp_dir("refused");
    let d = Daemon::start(&dir, &[]);
    let mut c = d.client("test");
    // A broken line on a raw connection: `malformed`, the connection stays usable.
    let answers = d.rt.block_on(async {
        let stream = tokio::net::UnixStream::connect(&d.socket).await.unwrap();
        let (r, mut w) = stream.into_split();
        let mut lines = tokio::io::BufReader::new(r).lines();
        w.write_all(b"{\"id\":1,\"type\":\"start_run\"\n{\"id\":2,\"type\":\"status\"}\n")
            .await
            .unwrap();
        let a = lines.next_line().await.unwrap().unwrap();
        let b = lines.next_line().await.unwrap().unwrap();
        (a, b)
    });
    let first: serde_json::Value = serde_json::from_str(&answers.0).unwrap();
    assert_eq!(first["error"]["code"], "malformed", "{}", answers.0);
    let second: serde_json::Value = serde_json::from_str(&answers.1).unwrap();
    assert_eq!(second["result"]["status"]["state"], "disabled");

    // 40 × 20 mm heave is far beyond the 1.40–2.00 m strokes.
    let e =
        d.rt.block_on(c.start_run(signal(&spec(&dir, "short", 3), 40.0)))
            .unwrap_err();
    let api = e.api_error().unwrap();
    assert_eq!(api.code, ErrorCode::Refused, "{api}");
    assert!(!api.reasons.is_empty(), "{api}");
    // A spec that does not exist is refused too.
    let e =
        d.rt.block_on(c.start_run(signal(&dir.join("nope.toml"), 1.0)))
            .unwrap_err();
    assert_eq!(e.api_error().map(|a| a.code), Some(ErrorCode::Refused));
    // Nothing moved, nothing was recorded, nobody holds control.
    let reply = d.rt.block_on(c.status()).unwrap();
    assert_eq!(reply.status.state, RigState::Disabled);
    assert_eq!(reply.status.run, None);
    assert_eq!(reply.control.holder, None);
    assert!(d.runs(&mut c).is_empty());
    let files = std::fs::read_dir(&d.runs).map_or(0, |r| r.count());
    assert_eq!(files, 0, "no recording for a refused run");
}

#[test]
fn an_imu_unplugged_mid_run_trips_the_imu_stale_rule() {
    let dir = temp_dir("unplug");
    let d = Daemon::start(&dir, &[]);
    let mut c = d.client("test");
    let run = d.start_run(&mut c, signal(&spec(&dir, "long", 8), 1.0));
    d.wait_playing(&mut c);
    let ack =
        d.rt.block_on(c.inject_fault(FaultRequest::ImuUnplug {}))
            .unwrap();
    assert!(ack.message.contains("imu_unplug"), "{}", ack.message);
    let s = d.wait_for(&mut c, "faulted", |s| s.state == RigState::Fault);
    let fault = s.fault.unwrap();
    assert_eq!(fault.code, "SAF-010", "{fault:?}");
    assert!(!s.sensors.imu.live, "{:?}", s.sensors);
    let ended = d.wait_ended(&mut c, &run.name);
    assert_eq!(ended.outcome, RunOutcome::Faulted);
    // A bad fault is refused before it reaches the rig.
    let e =
        d.rt.block_on(c.inject_fault(FaultRequest::DriveSilent { leg: 7 }))
            .unwrap_err();
    assert_eq!(e.api_error().map(|a| a.code), Some(ErrorCode::Malformed));
}

#[test]
fn sigterm_mid_run_parks_records_the_summary_and_exits_0() {
    let dir = temp_dir("sigterm");
    let mut d = Daemon::start(&dir, &[]);
    let mut c = d.client("test");
    let run = d.start_run(&mut c, signal(&spec(&dir, "long", 8), 1.0));
    d.wait_playing(&mut c);
    drop(c);
    d.signal("TERM");
    let status = d.wait_exit(Duration::from_secs(90));
    assert!(status.success(), "exit {status:?}; stderr {:#?}", d.log);
    assert!(
        d.log
            .iter()
            .any(|l| l.contains(&format!("run {} ended stopped", run.name))),
        "{:#?}",
        d.log
    );
    let summary = summary_of(run.recording_path.as_deref().unwrap());
    assert_eq!(summary["outcome"], "stopped");
    assert!(!d.socket.exists(), "the socket is removed at exit");
}

#[test]
fn sigterm_while_parked_exits_at_once() {
    let dir = temp_dir("parked-term");
    let mut d = Daemon::start(&dir, &[]);
    let t0 = Instant::now();
    d.signal("INT");
    let status = d.wait_exit(Duration::from_secs(30));
    assert!(status.success(), "exit {status:?}; stderr {:#?}", d.log);
    assert!(t0.elapsed() < Duration::from_secs(10), "{:?}", t0.elapsed());
}

#[test]
fn a_run_cut_by_sigkill_is_listed_unfinished_by_the_next_daemon_and_stays_readable() {
    let dir = temp_dir("sigkill");
    let mut d = Daemon::start(&dir, &[]);
    let mut c = d.client("test");
    let run = d.start_run(&mut c, signal(&spec(&dir, "long", 8), 1.0));
    d.wait_playing(&mut c);
    // Let at least one chunk (flushed every second of tick time) reach the file.
    d.wait_for(&mut c, "played 2 s", |s| {
        s.run.as_ref().is_some_and(|r| r.elapsed_s > 2.0)
    });
    drop(c);
    d.signal("KILL");
    d.wait_exit(Duration::from_secs(30));
    drop(d);

    // The next daemon on the same folder (the killed one left its socket file behind).
    let d = Daemon::start(&dir, &[]);
    let mut c = d.client("test");
    let until = Instant::now() + STATE_TIMEOUT;
    let listed = loop {
        if let Some(r) = d.runs(&mut c).into_iter().find(|r| r.name == run.name) {
            break r;
        }
        assert!(Instant::now() < until, "the killed run is not listed");
        std::thread::sleep(Duration::from_millis(100));
    };
    assert_eq!(listed.outcome, RunOutcome::Unfinished, "{listed:?}");
    assert!(listed.elapsed_s > 1.0, "{listed:?}");
    assert_eq!(listed.recording_path, run.recording_path);
    let rec = rigd::record::reader::read(run.recording_path.as_deref().unwrap()).unwrap();
    assert!(rec.truncated);
    assert!(!rec.metadata.contains_key("run_summary"));
    assert!(rec.ticks.len() > 500, "{} ticks", rec.ticks.len());
}

#[test]
fn rigd_run_serves_the_api_during_the_run_and_prints_the_table() {
    let dir = temp_dir("dash-run");
    let spec = spec(&dir, "short", 3);
    let mut d = Daemon::start(&dir, &["--run", spec.to_str().unwrap()]);
    let mut c = d.client("test");
    let s = d.status(&mut c);
    assert_ne!(s.state, RigState::Fault, "{s:?}");
    drop(c);
    let status = d.wait_exit(Duration::from_secs(90));
    let mut out = String::new();
    std::io::Read::read_to_string(&mut d.child.stdout.take().unwrap(), &mut out).unwrap();
    assert!(status.success(), "exit {status:?}\n{out}\n{:#?}", d.log);
    assert!(out.contains("ended completed"), "{out}");
    assert!(out.contains("centre displacement, mm"), "{out}");
    let path = out
        .lines()
        .find_map(|l| l.strip_prefix("recording: "))
        .unwrap();
    assert_eq!(summary_of(path)["outcome"], "completed");
}
