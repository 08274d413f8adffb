//! A test double of the daemon behind the API: records every command it receives, answers
//! with the state the test drives, follows the state-machine rules the real daemon must
//! keep (start only from `disabled`, e-stop always, reset only re-arms), and can play a
//! short run on a thread of its own, publishing telemetry and events.

#![allow(clippy::unwrap_used)]

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, Weak};
use std::time::Duration;

use rigd::api::{
    ApiError, ClientInfo, CommandAck, Comparison, DaemonBackend, DriveStatus, Event, FaultInfo,
    FilePose, LoopTiming, OperatorCommand, RigState, RunInfo, RunKind, RunOutcome, RunProgress,
    RunRequest, SensorFreshness, SensorStatus, StatusSnapshot, Telemetry,
};
use tokio::sync::broadcast;

/// The source paper's figures (Cui et al. 2018): field replay RMS roll 0.629°, displacement
/// 62.3 mm; step-release RMSE 0.0146° and 1.3164 mm; re-tuned RMS roll 0.6001°, 61.8 mm.
pub fn paper_comparison(samples: u64) -> Comparison {
    Comparison {
        samples,
        roll_rms_measured_deg: 0.629,
        roll_rms_predicted_deg: 0.6001,
        disp_rms_measured_mm: 62.3,
        disp_rms_predicted_mm: 61.8,
        roll_rmse_deg: 0.0146,
        disp_rmse_mm: 1.3164,
        roll_correlation: Some(0.998),
        disp_correlation: Some(0.991),
    }
}

/// How a started run is played (if at all).
#[derive(Debug, Clone, Copy)]
pub struct Play {
    /// Telemetry samples to publish before the run completes.
    pub samples: u64,
    /// Daemon time between samples, s.
    pub step_s: f64,
    /// Wall time between samples.
    pub sleep: Duration,
}

struct Inner {
    status: StatusSnapshot,
    runs: Vec<RunInfo>,
    next_error: Option<ApiError>,
    play: Option<Play>,
    t_s: f64,
}

pub struct TestDaemon {
    inner: Mutex<Inner>,
    commands: Mutex<Vec<(OperatorCommand, ClientInfo)>>,
    telemetry: broadcast::Sender<Telemetry>,
    events: broadcast::Sender<Event>,
    halt: Arc<AtomicBool>,
    me: Weak<TestDaemon>,
}

pub fn status(state: RigState) -> StatusSnapshot {
    StatusSnapshot {
        rig: "mock-rig".into(),
        t_s: 0.0,
        state,
        fault: None,
        run: None,
        drives: (1..=6)
            .map(|leg| DriveStatus {
                leg,
                node_id: leg,
                state: "switch_on_disabled".into(),
                length_m: Some(1.42),
                following_error_mm: None,
                fault: None,
            })
            .collect(),
        sensors: SensorFreshness {
            imu: SensorStatus {
                live: true,
                age_ms: Some(4.9),
                rate_hz: Some(200.0),
            },
            lvdt: SensorStatus {
                live: false,
                age_ms: Some(820.0),
                rate_hz: None,
            },
        },
        loop_timing: LoopTiming {
            rate_hz: 500.0,
            ticks: 206_250,
            p50_us: 41.0,
            p99_us: 88.0,
            max_us: 140.0,
            overruns: 2,
        },
        recording_path: None,
    }
}

pub fn sample(t_s: f64, state: RigState, run: Option<(f64, f64)>) -> Telemetry {
    Telemetry {
        t_s,
        cycle: (t_s * 500.0) as u64,
        state,
        run_elapsed_s: run.map(|r| r.0),
        run_total_s: run.map(|r| r.1),
        commanded: FilePose {
            heave_m: 0.01,
            roll_deg: 1.2,
            ..FilePose::default()
        },
        measured: FilePose {
            heave_m: 0.0099,
            roll_deg: 1.19,
            ..FilePose::default()
        },
        boom_roll_measured_deg: Some(0.41),
        boom_roll_predicted_deg: 0.405,
        disp_measured_mm: Some(48.2),
        disp_predicted_mm: 47.6,
        comparison: run.map(|_| paper_comparison((t_s * 500.0) as u64)),
    }
}

impl TestDaemon {
    pub fn new(state: RigState) -> Arc<Self> {
        Arc::new_cyclic(|me| Self {
            me: me.clone(),
            inner: Mutex::new(Inner {
                status: status(state),
                runs: Vec::new(),
                next_error: None,
                play: None,
                t_s: 0.0,
            }),
            commands: Mutex::new(Vec::new()),
            telemetry: broadcast::channel(1024).0,
            events: broadcast::channel(256).0,
            halt: Arc::new(AtomicBool::new(false)),
        })
    }

    /// Started runs are played on a thread.
    pub fn play_runs(&self, play: Play) {
        self.inner.lock().unwrap().play = Some(play);
    }

    pub fn set_state(&self, state: RigState) {
        self.inner.lock().unwrap().status.state = state;
    }

    pub fn state(&self) -> RigState {
        self.inner.lock().unwrap().status.state
    }

    pub fn set_fault(&self, code: &str, reason: &str) {
        let mut i = self.inner.lock().unwrap();
        i.status.state = RigState::Fault;
        i.status.fault = Some(FaultInfo {
            code: code.into(),
            reason: reason.into(),
            at_s: 12.5,
            stop_category: 1,
        });
    }

    /// The next submit fails with `e` (after being recorded).
    pub fn fail_next(&self, e: ApiError) {
        self.inner.lock().unwrap().next_error = Some(e);
    }

    pub fn add_run(&self, run: RunInfo) {
        self.inner.lock().unwrap().runs.push(run);
    }

    /// Commands received so far, in order.
    pub fn commands(&self) -> Vec<OperatorCommand> {
        self.commands
            .lock()
            .unwrap()
            .iter()
            .map(|(c, _)| c.clone())
            .collect()
    }

    /// Commands with who sent them.
    pub fn commands_from(&self) -> Vec<(OperatorCommand, ClientInfo)> {
        self.commands.lock().unwrap().clone()
    }

    pub fn publish(&self, t: Telemetry) -> usize {
        self.telemetry.send(t).unwrap_or(0)
    }

    pub fn publish_event(&self, e: Event) {
        let _ = self.events.send(e);
    }

    pub fn telemetry_receivers(&self) -> usize {
        self.telemetry.receiver_count()
    }

    fn start(&self, run: RunRequest) -> Result<CommandAck, ApiError> {
        let mut i = self.inner.lock().unwrap();
        if i.status.state != RigState::Disabled {
            return Err(ApiError::invalid_state(format!(
                "a run is active (state {}); stop it first",
                i.status.state
            )));
        }
        let (kind, source, total_s) = match &run {
            RunRequest::Signal(s) => (RunKind::Signal, s.spec().to_string(), 3.0),
            RunRequest::Release(_) => (RunKind::Release, "release".to_string(), 2.0),
            RunRequest::Hold(h) => (RunKind::Hold, "hold".to_string(), h.duration_s()),
        };
        let n = i.runs.len() + 1;
        let run = RunInfo {
            name: format!("run-{n:04}"),
            kind,
            source: source.clone(),
            started_utc: "2025-04-13T10:15:02Z".into(),
            total_s,
            elapsed_s: 0.0,
            outcome: RunOutcome::Active,
            comparison: None,
            recording_path: Some(format!("/tmp/rigd-test-runs/run-{n:04}.mcap")),
        };
        i.runs.push(run.clone());
        i.status.state = RigState::Engaging;
        i.status.run = Some(RunProgress {
            name: run.name.clone(),
            kind,
            source,
            elapsed_s: 0.0,
            total_s,
            comparison: None,
        });
        i.status.recording_path = run.recording_path.clone();
        let t_s = i.t_s;
        let play = i.play;
        drop(i);
        self.publish_event(Event::RunStarted {
            t_s,
            run: run.clone(),
        });
        if let (Some(play), Some(me)) = (play, self.me.upgrade()) {
            self.halt.store(false, Ordering::SeqCst);
            let name = run.name.clone();
            std::thread::Builder::new()
                .name("test-daemon-run".into())
                .spawn(move || me.play(&name, play))
                .unwrap();
        }
        Ok(CommandAck {
            message: format!("run {} started ({total_s:.1} s)", run.name),
            run: Some(run),
        })
    }

    /// Plays run `name`: telemetry every `step_s` of daemon time until done or halted.
    fn play(&self, name: &str, play: Play) {
        let total_s = play.samples as f64 * play.step_s;
        self.set_state(RigState::Running);
        for k in 0..play.samples {
            if self.halt.load(Ordering::SeqCst) {
                return; // the stop or e-stop ended the run
            }
            let elapsed = (k + 1) as f64 * play.step_s;
            let t_s = {
                let mut i = self.inner.lock().unwrap();
                i.t_s += play.step_s;
                if let Some(r) = i.status.run.as_mut() {
                    r.elapsed_s = elapsed;
                    r.comparison = Some(paper_comparison(k + 1));
                }
                i.t_s
            };
            self.publish(sample(t_s, RigState::Running, Some((elapsed, total_s))));
            std::thread::sleep(play.sleep);
        }
        self.end_run(name, RunOutcome::Completed, total_s);
    }

    fn end_run(&self, name: &str, outcome: RunOutcome, elapsed_s: f64) {
        let mut i = self.inner.lock().unwrap();
        let samples = (elapsed_s * 500.0) as u64;
        let t_s = i.t_s;
        let Some(run) = i.runs.iter_mut().find(|r| r.name == name) else {
            return;
        };
        run.outcome = outcome;
        run.elapsed_s = elapsed_s;
        run.comparison = Some(paper_comparison(samples));
        let run = run.clone();
        i.status.run = None;
        if outcome != RunOutcome::Estopped {
            i.status.state = RigState::Disabled;
        }
        drop(i);
        self.publish_event(Event::RunEnded { t_s, run });
    }

    fn active_run(&self) -> Option<(String, f64)> {
        let i = self.inner.lock().unwrap();
        i.status.run.as_ref().map(|r| (r.name.clone(), r.elapsed_s))
    }
}

impl DaemonBackend for TestDaemon {
    fn status(&self) -> StatusSnapshot {
        self.inner.lock().unwrap().status.clone()
    }

    fn submit(&self, cmd: OperatorCommand, from: &ClientInfo) -> Result<CommandAck, ApiError> {
        self.commands
            .lock()
            .unwrap()
            .push((cmd.clone(), from.clone()));
        if let Some(e) = self.inner.lock().unwrap().next_error.take() {
            return Err(e);
        }
        let ack = |m: &str| {
            Ok(CommandAck {
                message: m.into(),
                run: None,
            })
        };
        match cmd {
            OperatorCommand::StartRun(run) => self.start(run),
            OperatorCommand::Stop => {
                let state = self.state();
                if !state.is_moving() {
                    return Err(ApiError::invalid_state(format!(
                        "nothing to stop (state {state})"
                    )));
                }
                self.halt.store(true, Ordering::SeqCst);
                if let Some((name, elapsed)) = self.active_run() {
                    self.end_run(&name, RunOutcome::Stopped, elapsed);
                }
                self.set_state(RigState::Disabled);
                ack("stopping: ramp out, then park")
            }
            OperatorCommand::EStop => {
                self.halt.store(true, Ordering::SeqCst);
                self.set_fault("estop", &format!("e-stop from {from}"));
                if let Some((name, elapsed)) = self.active_run() {
                    self.end_run(&name, RunOutcome::Estopped, elapsed);
                }
                ack("e-stop: quick stop, then drives disabled")
            }
            OperatorCommand::ResetFault => {
                let mut i = self.inner.lock().unwrap();
                if i.status.state != RigState::Fault {
                    return Err(ApiError::invalid_state(format!(
                        "no fault to reset (state {})",
                        i.status.state
                    )));
                }
                // Re-arm only: never back into motion.
                i.status.state = RigState::Disabled;
                i.status.fault = None;
                drop(i);
                ack("fault reset; drives disabled")
            }
            // The double stands for a mock rig: the fault is only recorded (in `commands`).
            OperatorCommand::InjectFault(f) => {
                ack(&format!("mock fault {} injected", f.kind_name()))
            }
        }
    }

    fn list_runs(&self) -> Vec<RunInfo> {
        self.inner.lock().unwrap().runs.clone()
    }

    fn telemetry(&self) -> broadcast::Receiver<Telemetry> {
        self.telemetry.subscribe()
    }

    fn events(&self) -> broadcast::Receiver<Event> {
        self.events.subscribe()
    }
}

/// A socket path of its own under the temp folder, unique per test.
pub fn socket_path(test: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("rigd-api-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir.join("rigd.sock")
}
