//! `rigctl status | run | release | hold | stop | estop | reset | runs` against a real API
//! server with the daemon test double, both in this test process; rigctl runs as a child.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::Arc;
use std::time::{Duration, Instant};

use crate::support::api_double::{Play, TestDaemon, paper_comparison, socket_path};
use crate::support::cli::text;
use rigd::api::{
    ApiError, ApiServer, Client, CommandAck, DaemonBackend, ErrorCode, FilePose, HoldRun,
    OperatorCommand, ReleaseRun, ReleaseTarget, RigState, RunInfo, RunKind, RunList, RunOutcome,
    RunRequest, ServerConfig, StatusReply,
};
use serde_json::Value;

struct Rig {
    runtime: tokio::runtime::Runtime,
    daemon: Arc<TestDaemon>,
    server: Option<ApiServer>,
    socket: PathBuf,
}

impl Rig {
    fn new(test: &str, state: RigState) -> Self {
        let runtime = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(2)
            .enable_all()
            .build()
            .unwrap();
        let daemon = TestDaemon::new(state);
        let socket = socket_path(&format!("cli-{test}"));
        let backend: Arc<dyn DaemonBackend> = daemon.clone();
        let server = runtime
            .block_on(ApiServer::start(ServerConfig::new(&socket), backend))
            .unwrap();
        Self {
            runtime,
            daemon,
            server: Some(server),
            socket,
        }
    }

    fn rigctl(&self, args: &[&str]) -> Output {
        self.rigctl_in(args, &std::env::temp_dir())
    }

    fn rigctl_in(&self, args: &[&str], dir: &Path) -> Output {
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_rigctl"));
        cmd.args(args)
            .arg("--socket")
            .arg(&self.socket)
            .current_dir(dir);
        cmd.output().unwrap()
    }
}

impl Drop for Rig {
    fn drop(&mut self) {
        if let Some(s) = self.server.take() {
            self.runtime.block_on(s.shutdown());
        }
    }
}

fn code(o: &Output) -> i32 {
    o.status.code().expect("exited")
}

#[test]
fn status_prints_a_table_and_json() {
    let rig = Rig::new("status", RigState::Disabled);
    let o = rig.rigctl(&["status"]);
    let out = text(&o.stdout);
    assert_eq!(code(&o), 0, "{}", text(&o.stderr));
    assert!(out.contains("rig        mock-rig"), "{out}");
    assert!(out.contains("state      disabled"), "{out}");
    assert!(out.contains("control    nobody"), "{out}");
    assert!(out.contains("lvdt       STALE"), "{out}");
    assert!(
        out.contains("p99 88 µs") && out.contains("2 overruns in 206250 ticks"),
        "{out}"
    );
    let legs = out
        .lines()
        .filter(|l| l.contains("switch_on_disabled"))
        .count();
    assert_eq!(legs, 6, "{out}");

    let o = rig.rigctl(&["status", "--json"]);
    assert_eq!(code(&o), 0);
    let reply: StatusReply = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(reply.status, rig.daemon.status());
}

#[test]
fn run_sends_the_absolute_spec_and_prints_the_ack() {
    let rig = Rig::new("run", RigState::Disabled);
    let dir = std::env::temp_dir().join(format!("rigd-cli-spec-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("drive-signals")).unwrap();
    std::fs::write(dir.join("drive-signals/step.toml"), "# spec\n").unwrap();
    let o = rig.rigctl_in(
        &[
            "run",
            "drive-signals/step.toml",
            "--amplitude-scale",
            "0.5",
            "--parameters",
            "optimum",
        ],
        &dir,
    );
    assert_eq!(code(&o), 0, "{}", text(&o.stderr));
    let out = text(&o.stdout);
    assert!(out.contains("run run-0001 started (3.0 s)"), "{out}");
    assert!(
        out.contains("recording: /tmp/rigd-test-runs/run-0001.mcap"),
        "{out}"
    );
    let abs = std::fs::canonicalize(dir.join("drive-signals/step.toml")).unwrap();
    let [OperatorCommand::StartRun(RunRequest::Signal(s))] = &rig.daemon.commands()[..] else {
        panic!("{:?}", rig.daemon.commands());
    };
    assert_eq!(s.spec(), abs.to_str().unwrap());
    assert_eq!(
        (s.amplitude_scale(), s.parameters()),
        (0.5, Some("optimum"))
    );

    // A spec that does not exist here goes as written (the daemon may know it).
    rig.daemon.set_state(RigState::Disabled);
    let o = rig.rigctl(&["run", "drive-signals/only-on-the-daemon.toml", "--json"]);
    assert_eq!(code(&o), 0, "{}", text(&o.stderr));
    let ack: CommandAck = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(
        ack.run.unwrap().source,
        "drive-signals/only-on-the-daemon.toml"
    );
}

#[test]
fn run_watch_shows_progress_then_the_final_figures_and_recording() {
    let rig = Rig::new("watch", RigState::Disabled);
    rig.daemon.play_runs(Play {
        samples: 60,
        step_s: 0.05,
        sleep: Duration::from_millis(3),
    });
    let o = rig.rigctl(&["run", "drive-signals/x.toml", "--watch"]);
    let out = text(&o.stdout);
    assert_eq!(code(&o), 0, "{out}\n{}", text(&o.stderr));
    // Not a terminal: plain progress lines, about one per second of the 3 s run.
    let progress: Vec<&str> = out.lines().filter(|l| l.contains(" s left")).collect();
    assert!(
        (2..=4).contains(&progress.len()),
        "{} progress lines:\n{out}",
        progress.len()
    );
    assert!(
        !out.contains('\r') && !out.contains("\x1b["),
        "no redraws off a TTY"
    );
    assert!(progress.iter().all(|l| l.starts_with("running")), "{out}");
    assert!(progress[0].contains("RMSE 0.0146 deg 1.32 mm"), "{out}");
    // The final table: the figures the daemon reported, at full precision.
    let c = paper_comparison(1500);
    assert!(
        out.contains("run run-0001 (signal drive-signals/x.toml) completed after 3.0 of 3.0 s"),
        "{out}"
    );
    let roll = out
        .lines()
        .find(|l| l.starts_with("boom roll, deg"))
        .unwrap();
    let nums: Vec<&str> = roll.split_whitespace().skip(3).collect();
    assert_eq!(
        nums,
        [
            format!("{:.4}", c.roll_rms_measured_deg),
            format!("{:.4}", c.roll_rms_predicted_deg),
            format!("{:.4}", c.roll_rmse_deg),
            "0.998".to_string()
        ]
    );
    let disp = out
        .lines()
        .find(|l| l.starts_with("centre displacement"))
        .unwrap();
    assert!(
        disp.contains("62.3000") && disp.contains("61.8000") && disp.contains("1.3164"),
        "{disp}"
    );
    assert!(out.contains("(1500 samples compared)"), "{out}");
    assert!(
        out.trim_end()
            .ends_with("recording: /tmp/rigd-test-runs/run-0001.mcap"),
        "{out}"
    );
}

#[test]
fn run_watch_json_is_one_object_per_line_ending_with_run_ended() {
    let rig = Rig::new("watch-json", RigState::Disabled);
    rig.daemon.play_runs(Play {
        samples: 20,
        step_s: 0.05,
        sleep: Duration::from_millis(2),
    });
    let o = rig.rigctl(&["release", "--lift-mm", "50", "--watch", "--json"]);
    assert_eq!(code(&o), 0, "{}", text(&o.stderr));
    let lines: Vec<Value> = text(&o.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let ack: CommandAck = serde_json::from_value(lines[0].clone()).unwrap();
    assert_eq!(ack.run.unwrap().kind, RunKind::Release);
    assert!(lines.iter().any(|l| l["type"] == "telemetry"));
    let last = lines.last().unwrap();
    assert_eq!(last["event"]["kind"], "run_ended");
    let run: RunInfo = serde_json::from_value(last["event"]["run"].clone()).unwrap();
    assert_eq!(run.outcome, RunOutcome::Completed);
}

#[test]
fn a_refusal_exits_1_with_the_reasons() {
    let rig = Rig::new("refused", RigState::Disabled);
    let reasons = vec![
        "sample 1234 (t = 2.468 s): leg 3 length 2.013 m > max 2.000 m".to_string(),
        "sample 1240 (t = 2.480 s): leg 3 velocity 0.52 m/s > max 0.50 m/s".to_string(),
    ];
    rig.daemon.fail_next(ApiError::refused(
        "pre-flight failed: 2 findings",
        reasons.clone(),
    ));
    let o = rig.rigctl(&["run", "sweep.toml"]);
    assert_eq!(code(&o), 1);
    let err = text(&o.stderr);
    assert!(
        err.contains("refused: pre-flight failed: 2 findings"),
        "{err}"
    );
    for r in &reasons {
        assert!(err.contains(r.as_str()), "{err}");
    }
    rig.daemon.fail_next(ApiError::refused(
        "pre-flight failed: 2 findings",
        reasons.clone(),
    ));
    let o = rig.rigctl(&["run", "sweep.toml", "--json"]);
    assert_eq!(code(&o), 1);
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["error"]["code"], "refused");
    assert_eq!(v["error"]["reasons"], serde_json::json!(reasons));
    // A start in the wrong state is the daemon's error too.
    rig.daemon.set_state(RigState::Running);
    let o = rig.rigctl(&["hold", "--heave-m", "0.05", "--duration-s", "10"]);
    assert_eq!(code(&o), 1);
    assert!(
        text(&o.stderr).contains("invalid_state"),
        "{}",
        text(&o.stderr)
    );
}

#[test]
fn release_and_hold_send_what_was_asked() {
    let rig = Rig::new("release-hold", RigState::Disabled);
    let o = rig.rigctl(&["release", "--roll-deg", "-5.7", "--record-s", "20"]);
    assert_eq!(code(&o), 0, "{}", text(&o.stderr));
    rig.daemon.set_state(RigState::Disabled);
    let o = rig.rigctl(&[
        "hold",
        "--heave-m",
        "-0.05",
        "--roll-deg",
        "2",
        "--duration-s",
        "10",
    ]);
    assert_eq!(code(&o), 0, "{}", text(&o.stderr));
    assert_eq!(
        rig.daemon.commands(),
        [
            OperatorCommand::StartRun(RunRequest::Release(
                ReleaseRun::new(ReleaseTarget::RollDeg(-5.7), Some(20.0)).unwrap()
            )),
            OperatorCommand::StartRun(RunRequest::Hold(
                HoldRun::new(
                    FilePose {
                        heave_m: -0.05,
                        roll_deg: 2.0,
                        ..FilePose::default()
                    },
                    10.0
                )
                .unwrap()
            )),
        ]
    );
}

#[test]
fn stop_estop_and_reset() {
    let rig = Rig::new("stop-estop-reset", RigState::Running);
    let o = rig.rigctl(&["stop"]);
    assert_eq!(code(&o), 0, "{}", text(&o.stderr));
    assert!(text(&o.stdout).contains("park"));
    rig.daemon.set_state(RigState::Running);
    let o = rig.rigctl(&["estop"]);
    assert_eq!(code(&o), 0, "{}", text(&o.stderr));
    assert_eq!(rig.daemon.state(), RigState::Fault);
    let o = rig.rigctl(&["status"]);
    assert!(
        text(&o.stdout).contains("fault      e-stop from client"),
        "{}",
        text(&o.stdout)
    );
    let o = rig.rigctl(&["reset", "--json"]);
    assert_eq!(code(&o), 0);
    let ack: CommandAck = serde_json::from_slice(&o.stdout).unwrap();
    assert!(ack.message.contains("reset"));
    assert_eq!(
        rig.daemon.state(),
        RigState::Disabled,
        "reset never restarts motion"
    );
    let o = rig.rigctl(&["reset"]);
    assert_eq!(code(&o), 1);
    assert!(
        text(&o.stderr).contains("invalid_state: no fault to reset"),
        "{}",
        text(&o.stderr)
    );
    assert_eq!(
        rig.daemon.commands(),
        [
            OperatorCommand::Stop,
            OperatorCommand::EStop,
            OperatorCommand::ResetFault,
            OperatorCommand::ResetFault
        ]
    );
}

#[test]
fn while_another_client_holds_control_only_estop_goes_through() {
    let rig = Rig::new("observer", RigState::Running);
    let mut holder = rig
        .runtime
        .block_on(Client::connect(&rig.socket, "console"))
        .unwrap();
    rig.runtime.block_on(holder.take_control()).unwrap();
    for args in [&["stop"][..], &["reset"], &["run", "x.toml"]] {
        let o = rig.rigctl(args);
        assert_eq!(code(&o), 1, "{args:?}");
        let err = text(&o.stderr);
        assert!(
            err.contains("not_in_control") && err.contains("console"),
            "{err}"
        );
    }
    assert!(rig.daemon.commands().is_empty());
    let o = rig.rigctl(&["estop"]);
    assert_eq!(code(&o), 0, "{}", text(&o.stderr));
    assert_eq!(rig.daemon.commands(), [OperatorCommand::EStop]);
    let o = rig.rigctl(&["status"]);
    assert!(
        text(&o.stdout).contains("control    client 1 (console"),
        "{}",
        text(&o.stdout)
    );
    drop(holder);
}

#[test]
fn runs_lists_a_table_and_json() {
    let rig = Rig::new("runs", RigState::Disabled);
    let o = rig.rigctl(&["runs"]);
    assert_eq!(code(&o), 0);
    assert_eq!(text(&o.stdout), "no runs\n");
    for (k, outcome) in [(1, RunOutcome::Completed), (2, RunOutcome::Estopped)] {
        rig.daemon.add_run(RunInfo {
            name: format!("20250413-10150{k}-hongze"),
            kind: RunKind::Signal,
            source: "drive-signals/hongze.toml".into(),
            started_utc: format!("2025-04-13T10:15:0{k}Z"),
            total_s: 62.0,
            elapsed_s: 62.0 / k as f64,
            outcome,
            comparison: (k == 1).then(|| paper_comparison(31_000)),
            recording_path: Some(format!("/var/lib/rigd/runs/{k}.mcap")),
        });
    }
    let o = rig.rigctl(&["runs"]);
    let out = text(&o.stdout);
    let rows: Vec<&str> = out.lines().collect();
    assert_eq!(rows.len(), 3, "{out}");
    assert!(
        rows[0].starts_with("run") && rows[0].contains("RMSE roll deg"),
        "{out}"
    );
    assert!(
        rows[1].contains("completed") && rows[1].contains("0.0146") && rows[1].contains("1.3164"),
        "{out}"
    );
    assert!(
        rows[2].contains("estopped") && rows[2].contains("31.0"),
        "{out}"
    );
    let o = rig.rigctl(&["runs", "--limit", "1", "--json"]);
    let list: RunList = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!((list.total, list.runs.len()), (2, 1));
    assert_eq!(list.runs[0].outcome, RunOutcome::Estopped);
}

#[test]
fn no_daemon_and_bad_usage_exit_2() {
    let socket = socket_path("cli-none");
    for args in [&["status"][..], &["estop"], &["runs", "--json"]] {
        let o = Command::new(env!("CARGO_BIN_EXE_rigctl"))
            .args(args)
            .arg("--socket")
            .arg(&socket)
            .output()
            .unwrap();
        assert_eq!(code(&o), 2, "{args:?}");
        let err = text(&o.stderr);
        assert!(
            err.contains(&format!("cannot connect to rigd at {}", socket.display())),
            "{err}"
        );
        assert!(o.stdout.is_empty());
    }
    let rig = Rig::new("usage", RigState::Disabled);
    for args in [
        &["release", "--roll-deg", "5", "--lift-mm", "50"][..],
        &["release"],
        &["run", "x.toml", "--amplitude-scale", "-1"],
        &["hold", "--duration-s", "0"],
        &["run", "x.toml", "--parameters", "best"],
        &["runs", "--limit", "0"],
    ] {
        let o = rig.rigctl(args);
        assert_eq!(code(&o), 2, "{args:?}: {}", text(&o.stderr));
    }
    assert!(rig.daemon.commands().is_empty());
}

#[test]
fn ctrl_c_while_watching_asks_for_a_controlled_stop() {
    let rig = Rig::new("ctrl-c", RigState::Disabled);
    rig.daemon.play_runs(Play {
        samples: 1_000_000,
        step_s: 0.05,
        sleep: Duration::from_millis(5),
    });
    let mut child = Command::new(env!("CARGO_BIN_EXE_rigctl"))
        .args(["run", "long.toml", "--watch", "--socket"])
        .arg(&rig.socket)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(child.stdout.take().unwrap()).lines();
    // Wait for the first progress line: the run is playing and rigctl is watching.
    let t0 = Instant::now();
    loop {
        let line = lines.next().unwrap().unwrap();
        if line.contains(" s left") {
            break;
        }
        assert!(t0.elapsed() < Duration::from_secs(10));
    }
    let ok = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(ok.success());
    let rest: Vec<String> = lines.map(|l| l.unwrap()).collect();
    let status = child.wait().unwrap();
    let rest = rest.join("\n");
    assert_eq!(
        status.code(),
        Some(1),
        "a stopped run is not a completed one\n{rest}"
    );
    assert!(rest.contains("stopping: ramp out, then park"), "{rest}");
    assert!(
        rest.contains("run run-0001 (signal long.toml) stopped after"),
        "{rest}"
    );
    assert!(
        rest.contains("recording: /tmp/rigd-test-runs/run-0001.mcap"),
        "{rest}"
    );
    let cmds = rig.daemon.commands();
    assert!(
        matches!(
            cmds[..],
            [OperatorCommand::StartRun(_), OperatorCommand::Stop]
        ),
        "{cmds:?}"
    );
    assert_eq!(rig.daemon.state(), RigState::Disabled);
}

#[test]
fn error_codes_in_json_are_the_protocol_codes() {
    let rig = Rig::new("codes", RigState::Disabled);
    rig.daemon.fail_next(ApiError::busy("command queue full"));
    let o = rig.rigctl(&["stop", "--json"]);
    assert_eq!(code(&o), 1);
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["error"]["code"], ErrorCode::Busy.name());
    assert_eq!(v["error"]["message"], "command queue full");
}
