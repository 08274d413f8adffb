//! The operator API end to end: a real server on a Unix socket in a temp folder, the real
//! client and raw socket clients, against the test double of the daemon.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::os::unix::fs::{FileTypeExt, PermissionsExt};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use crate::support::api_double::{Play, TestDaemon, sample, socket_path};
use rigd::api::{
    ApiError, ApiServer, Client, ClientError, DaemonBackend, ErrorCode, Event, FilePose, HoldRun,
    OperatorCommand, PROTOCOL_VERSION, Push, ReleaseRun, ReleaseTarget, RigState, RunInfo, RunKind,
    RunOutcome, RunRequest, ServerConfig, ServerError, SignalRun,
};
use serde_json::Value;
use tokio::io::{AsyncBufReadExt, AsyncWriteExt, BufReader};
use tokio::net::UnixStream;
use tokio::net::unix::{OwnedReadHalf, OwnedWriteHalf};

const WAIT: Duration = Duration::from_secs(10);

async fn start(daemon: &Arc<TestDaemon>, test: &str) -> (ApiServer, PathBuf) {
    let path = socket_path(test);
    let backend: Arc<dyn DaemonBackend> = daemon.clone();
    let server = ApiServer::start(ServerConfig::new(&path), backend)
        .await
        .unwrap();
    (server, path)
}

async fn client(path: &Path, name: &str) -> Client {
    tokio::time::timeout(WAIT, Client::connect(path, name))
        .await
        .unwrap()
        .unwrap()
}

fn daemon_error(r: Result<impl std::fmt::Debug, ClientError>) -> ApiError {
    match r {
        Err(ClientError::Daemon(e)) => e,
        other => panic!("expected an error answer, got {other:?}"),
    }
}

/// A client that writes raw lines.
struct Raw {
    reader: BufReader<OwnedReadHalf>,
    writer: OwnedWriteHalf,
}

impl Raw {
    async fn connect(path: &Path) -> Self {
        let (r, w) = UnixStream::connect(path).await.unwrap().into_split();
        Self {
            reader: BufReader::new(r),
            writer: w,
        }
    }

    async fn send(&mut self, bytes: &[u8]) {
        self.writer.write_all(bytes).await.unwrap();
        self.writer.write_all(b"\n").await.unwrap();
    }

    /// The next line that is an answer (pushes skipped).
    async fn answer(&mut self) -> Value {
        loop {
            let mut line = String::new();
            let n = tokio::time::timeout(WAIT, self.reader.read_line(&mut line))
                .await
                .expect("an answer in time")
                .unwrap();
            assert!(n > 0, "connection closed");
            let v: Value = serde_json::from_str(&line).unwrap();
            if v["type"] == "ok" || v["type"] == "error" {
                return v;
            }
        }
    }

    async fn error_code(&mut self, bytes: &[u8]) -> (Value, String) {
        self.send(bytes).await;
        let a = self.answer().await;
        assert_eq!(a["type"], "error", "{a}");
        (
            a["id"].clone(),
            a["error"]["code"].as_str().unwrap().to_string(),
        )
    }
}

async fn until(what: &str, mut f: impl FnMut() -> bool) {
    let t0 = Instant::now();
    while !f() {
        assert!(t0.elapsed() < WAIT, "timed out waiting for {what}");
        tokio::time::sleep(Duration::from_millis(5)).await;
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_request_type_round_trips() {
    let daemon = TestDaemon::new(RigState::Disabled);
    let (server, path) = start(&daemon, "round-trip").await;
    let mut c = client(&path, "round-trip-test").await;

    // hello
    let hello = c.hello().clone();
    assert_eq!(hello.protocol, rigd::api::PROTOCOL_VERSION);
    assert_eq!(hello.rig, "mock-rig");
    assert!(hello.server.starts_with("rigd "));
    assert!(hello.client_id >= 1 && hello.control.holder.is_none());

    // status: the backend's snapshot, unchanged, plus control
    let st = c.status().await.unwrap();
    assert_eq!(st.status, daemon.status());
    assert!(!st.control.you);

    // subscribe before starting so the run_started event is seen
    assert_eq!(c.subscribe(Some(5.0)).await.unwrap().rate_hz, 5.0);

    // start_run, signal: the exact command reaches the backend, control taken implicitly
    let signal = RunRequest::Signal(
        SignalRun::new(
            "drive-signals/x.toml",
            0.8,
            Some("optimum".into()),
            Some("k".into()),
        )
        .unwrap(),
    );
    let ack = c.start_run(signal.clone()).await.unwrap();
    let run = ack.run.expect("the started run");
    assert_eq!(
        (run.kind, run.outcome),
        (RunKind::Signal, RunOutcome::Active)
    );
    assert_eq!(daemon.commands(), [OperatorCommand::StartRun(signal)]);
    assert_eq!(
        server.control_holder().map(|h| h.client_id),
        Some(hello.client_id)
    );
    match tokio::time::timeout(WAIT, c.next_push()).await.unwrap() {
        Ok(Some(Push::Event(Event::RunStarted { run: r, .. }))) => assert_eq!(r, run),
        other => panic!("expected run_started, got {other:?}"),
    }

    // stop, estop, reset_fault
    assert!(c.stop().await.unwrap().message.contains("park"));
    assert!(c.estop().await.unwrap().message.contains("e-stop"));
    assert_eq!(daemon.state(), RigState::Fault);
    assert!(c.status().await.unwrap().status.fault.is_some());
    c.reset_fault().await.unwrap();
    assert_eq!(daemon.state(), RigState::Disabled, "reset re-arms only");

    // release and hold
    let release = RunRequest::Release(ReleaseRun::new(ReleaseTarget::LiftMm(50.0), None).unwrap());
    c.start_run(release.clone()).await.unwrap();
    c.stop().await.unwrap();
    let hold = RunRequest::Hold(
        HoldRun::new(
            FilePose {
                heave_m: 0.05,
                roll_deg: 2.0,
                ..FilePose::default()
            },
            10.0,
        )
        .unwrap(),
    );
    c.start_run(hold.clone()).await.unwrap();
    assert_eq!(
        daemon.commands()[4..],
        [
            OperatorCommand::StartRun(release),
            OperatorCommand::Stop,
            OperatorCommand::StartRun(hold)
        ]
    );

    // list_runs: all, and the newest with a limit
    let all = c.list_runs(None).await.unwrap();
    assert_eq!((all.total, all.runs.len()), (3, 3));
    assert_eq!(all.runs, daemon.list_runs());
    let newest = c.list_runs(Some(1)).await.unwrap();
    assert_eq!((newest.total, newest.runs.len()), (3, 1));
    assert_eq!(newest.runs[0], all.runs[2]);

    // take_control (already held: idempotent) and release_control
    assert!(c.take_control().await.unwrap().you);
    let after = c.release_control().await.unwrap();
    assert!(after.holder.is_none() && !after.you);
    assert!(server.control_holder().is_none());
    let e = daemon_error(c.release_control().await);
    assert_eq!(e.code, ErrorCode::NotInControl);

    // the daemon's own errors come back unchanged, with reasons
    let refusal = ApiError::refused(
        "pre-flight failed: 1 finding",
        vec!["sample 1234 (t = 2.468 s): leg 3 length 2.013 m > max 2.000 m".into()],
    );
    daemon.set_state(RigState::Disabled);
    daemon.fail_next(refusal.clone());
    let sig = RunRequest::Signal(SignalRun::new("a.toml", 1.0, None, None).unwrap());
    assert_eq!(daemon_error(c.start_run(sig.clone()).await), refusal);
    // Control was free before the refused request and is free after it.
    assert!(server.control_holder().is_none());
    // A refused request from the holder keeps its control.
    c.take_control().await.unwrap();
    daemon.fail_next(refusal.clone());
    assert_eq!(daemon_error(c.start_run(sig).await), refusal);
    assert_eq!(
        server.control_holder().map(|h| h.client_id),
        Some(hello.client_id)
    );
    server.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn malformed_lines_get_the_right_error_change_nothing_and_keep_the_connection() {
    let daemon = TestDaemon::new(RigState::Disabled);
    let (server, path) = start(&daemon, "malformed").await;
    let mut raw = Raw::connect(&path).await;
    let cases: [(&[u8], Value, &str); 9] = [
        (b"{\"id\":1,\"type\":\"estop\"", Value::Null, "malformed"),
        (b"\xff\xfe not utf-8", Value::Null, "malformed"),
        (b"[\"estop\"]", Value::Null, "malformed"),
        (b"{\"type\":\"estop\"}", Value::Null, "malformed"),
        (b"{\"id\":2,\"type\":\"self_destruct\"}", 2.into(), "unknown_request"),
        (b"{\"id\":3,\"type\":\"start_run\"}", 3.into(), "malformed"),
        (
            b"{\"id\":4,\"type\":\"start_run\",\"run\":{\"kind\":\"signal\",\"spec\":\"x\",\"amplitude_scale\":\"big\"}}",
            4.into(),
            "malformed",
        ),
        (
            b"{\"id\":5,\"type\":\"start_run\",\"run\":{\"kind\":\"release\",\"roll_deg\":0}}",
            5.into(),
            "malformed",
        ),
        (b"{\"id\":6,\"type\":\"estop\",\"now\":true}", 6.into(), "malformed"),
    ];
    for (line, id, code) in cases {
        let (got_id, got_code) = raw.error_code(line).await;
        assert_eq!(
            (got_id, got_code.as_str()),
            (id, code),
            "{}",
            String::from_utf8_lossy(line)
        );
    }
    // One line over 64 KiB, even one that would be a valid request.
    let mut huge = br#"{"id":7,"type":"estop","pad":""#.to_vec();
    huge.resize(64 * 1024 + 10, b'x');
    huge.extend_from_slice(b"\"}");
    let (id, code) = raw.error_code(&huge).await;
    assert_eq!((id, code.as_str()), (Value::Null, "malformed"));
    // Blank lines are ignored; the connection still works.
    raw.send(b"   ").await;
    raw.send(br#"{"id":8,"type":"status"}"#).await;
    let a = raw.answer().await;
    assert_eq!(
        (a["type"].as_str(), a["id"].as_u64()),
        (Some("ok"), Some(8))
    );
    assert!(daemon.commands().is_empty(), "nothing reached the daemon");
    assert!(server.control_holder().is_none(), "nobody took control");
    assert_eq!(daemon.state(), RigState::Disabled);
    server.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_observer_cannot_command_but_can_estop() {
    let daemon = TestDaemon::new(RigState::Disabled);
    let (server, path) = start(&daemon, "observer").await;
    let mut operator = client(&path, "operator").await;
    let mut observer = client(&path, "observer").await;
    let op_id = operator.hello().client_id;
    assert_eq!(
        operator.take_control().await.unwrap().holder.unwrap().name,
        "operator"
    );

    let run = RunRequest::Release(ReleaseRun::new(ReleaseTarget::RollDeg(5.7), None).unwrap());
    for e in [
        daemon_error(observer.start_run(run.clone()).await),
        daemon_error(observer.stop().await),
        daemon_error(observer.reset_fault().await),
    ] {
        assert_eq!(e.code, ErrorCode::NotInControl);
        assert!(
            e.message.contains("operator"),
            "names the holder: {}",
            e.message
        );
    }
    let e = daemon_error(observer.take_control().await);
    assert_eq!(e.code, ErrorCode::Busy);
    let e = daemon_error(observer.release_control().await);
    assert_eq!(e.code, ErrorCode::NotInControl);
    assert!(daemon.commands().is_empty());

    // Observing works.
    let st = observer.status().await.unwrap();
    assert!(!st.control.you && st.control.holder.unwrap().client_id == op_id);
    observer.list_runs(None).await.unwrap();
    observer.subscribe(None).await.unwrap();

    // E-stop from the observer reaches the daemon, attributed to the observer.
    observer.estop().await.unwrap();
    let sent = daemon.commands_from();
    assert_eq!(sent.len(), 1);
    assert_eq!(sent[0].0, OperatorCommand::EStop);
    assert_eq!(sent[0].1.name, "observer");
    assert_eq!(sent[0].1.pid, Some(std::process::id() as i32));
    assert_eq!(daemon.state(), RigState::Fault);
    // Control did not move.
    assert_eq!(server.control_holder().unwrap().client_id, op_id);
    // The operator resets; the observer still cannot.
    assert_eq!(
        daemon_error(observer.reset_fault().await).code,
        ErrorCode::NotInControl
    );
    operator.reset_fault().await.unwrap();
    assert_eq!(daemon.state(), RigState::Disabled);
    server.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn control_is_released_when_the_holder_disconnects() {
    let daemon = TestDaemon::new(RigState::Disabled);
    let (server, path) = start(&daemon, "disconnect").await;
    let mut a = client(&path, "a").await;
    let mut b = client(&path, "b").await;
    // First command from a client with nobody in control takes control implicitly.
    let run = RunRequest::Signal(SignalRun::new("x.toml", 1.0, None, None).unwrap());
    a.start_run(run).await.unwrap();
    assert_eq!(server.control_holder().unwrap().name, "a");
    assert_eq!(daemon_error(b.take_control().await).code, ErrorCode::Busy);
    drop(a);
    until("control to be released", || {
        server.control_holder().is_none()
    })
    .await;
    // The run is not touched by the disconnect.
    assert_eq!(daemon.commands().len(), 1);
    assert_eq!(daemon.state(), RigState::Engaging);
    assert!(b.take_control().await.unwrap().you);
    b.stop().await.unwrap();
    server.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn clients_are_served_concurrently_and_answers_match_their_requests() {
    let daemon = TestDaemon::new(RigState::Disabled);
    let (server, path) = start(&daemon, "concurrent").await;
    let mut tasks = Vec::new();
    for k in 0..4 {
        let path = path.clone();
        tasks.push(tokio::spawn(async move {
            let mut c = Client::connect(&path, &format!("c{k}")).await.unwrap();
            for _ in 0..50 {
                let st = c.status().await.unwrap();
                assert_eq!(st.status.rig, "mock-rig");
                assert_eq!(c.list_runs(Some(1)).await.unwrap().total, 0);
            }
            c.hello().client_id
        }));
    }
    // Raw pipelined requests on one connection come back in order with their ids.
    let mut raw = Raw::connect(&path).await;
    let mut batch = Vec::new();
    for id in 100..120u64 {
        batch.extend_from_slice(format!("{{\"id\":{id},\"type\":\"status\"}}\n").as_bytes());
    }
    raw.writer.write_all(&batch).await.unwrap();
    for id in 100..120u64 {
        assert_eq!(raw.answer().await["id"].as_u64(), Some(id));
    }
    let mut ids = Vec::new();
    for t in tasks {
        ids.push(tokio::time::timeout(WAIT, t).await.unwrap().unwrap());
    }
    ids.sort();
    ids.dedup();
    assert_eq!(ids.len(), 4, "every connection got its own id");
    until("the finished clients to be gone", || {
        server.connected_clients() == 1
    })
    .await;
    server.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_subscriber_gets_telemetry_at_the_decimated_rate_and_every_event() {
    let daemon = TestDaemon::new(RigState::Running);
    let (server, path) = start(&daemon, "subscribe").await;
    let mut c = client(&path, "watcher").await;
    c.subscribe(None).await.unwrap(); // 20 Hz
    until("the subscription", || daemon.telemetry_receivers() == 1).await;
    // 1 s of daemon time at 500 Hz, in bursts the broadcast buffer holds.
    for burst in 0..5u64 {
        for k in 0..100u64 {
            let t = (burst * 100 + k) as f64 * 0.002;
            daemon.publish(sample(t, RigState::Running, Some((t, 60.0))));
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    let mut frames = Vec::new();
    while frames.len() < 20 {
        match tokio::time::timeout(WAIT, c.next_push())
            .await
            .unwrap()
            .unwrap()
        {
            Some(Push::Telemetry {
                sample,
                dropped_frames,
                ..
            }) => {
                assert_eq!(dropped_frames, 0);
                frames.push(sample.t_s);
            }
            other => panic!("expected telemetry, got {other:?}"),
        }
    }
    // No 21st frame: what comes next is the event.
    daemon.publish_event(Event::StateChanged {
        t_s: 1.0,
        from: RigState::Running,
        to: RigState::RampOut,
    });
    let next = tokio::time::timeout(WAIT, c.next_push())
        .await
        .unwrap()
        .unwrap();
    assert!(
        matches!(
            next,
            Some(Push::Event(Event::StateChanged {
                to: RigState::RampOut,
                ..
            }))
        ),
        "{next:?}"
    );
    // 1 s at 20 Hz: samples 0, 0.05, … 0.95.
    assert_eq!(frames.len(), 20, "{frames:?}");
    for w in frames.windows(2) {
        assert!((w[1] - w[0] - 0.05).abs() < 1e-9, "{frames:?}");
    }
    assert_eq!(frames[0], 0.0);
    server.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_slow_subscriber_loses_frames_without_slowing_anyone() {
    let daemon = TestDaemon::new(RigState::Running);
    let (server, path) = start(&daemon, "slow").await;
    // The slow one subscribes at 100 Hz and then does not read at all.
    let mut slow = Raw::connect(&path).await;
    slow.send(br#"{"id":1,"type":"subscribe","rate_hz":100}"#)
        .await;
    assert_eq!(slow.answer().await["type"], "ok");
    let mut fast = client(&path, "fast").await;
    fast.subscribe(Some(100.0)).await.unwrap();
    until("both subscriptions", || daemon.telemetry_receivers() == 2).await;

    // Publish far more 100 Hz frames than the slow client's socket buffer and queue hold,
    // while the fast client keeps reading and asking.
    let publisher = {
        let daemon = daemon.clone();
        std::thread::spawn(move || {
            let t0 = Instant::now();
            for k in 0..20_000u64 {
                daemon.publish(sample(
                    k as f64 * 0.01,
                    RigState::Running,
                    Some((0.0, 200.0)),
                ));
                if k.is_multiple_of(200) {
                    std::thread::sleep(Duration::from_millis(2));
                }
            }
            t0.elapsed()
        })
    };
    let mut got = 0u64;
    let mut worst_answer = Duration::ZERO;
    while !publisher.is_finished() || got < 100 {
        if let Some(Push::Telemetry { .. }) = tokio::time::timeout(WAIT, fast.next_push())
            .await
            .unwrap()
            .unwrap()
        {
            got += 1;
        }
        if got.is_multiple_of(500) {
            let t = Instant::now();
            fast.status().await.unwrap();
            worst_answer = worst_answer.max(t.elapsed());
        }
    }
    let publish_time = publisher.join().unwrap();
    assert!(
        publish_time < Duration::from_secs(5),
        "publishing took {publish_time:?}"
    );
    assert!(
        worst_answer < Duration::from_secs(1),
        "status took {worst_answer:?}"
    );
    assert!(got >= 100, "the fast client got {got} frames");

    // The slow client now reads: its queue was bounded, the rest counted as dropped.
    let mut frames = 0u64;
    let mut last_dropped = 0u64;
    slow.send(br#"{"id":2,"type":"status"}"#).await;
    loop {
        let mut line = String::new();
        tokio::time::timeout(WAIT, slow.reader.read_line(&mut line))
            .await
            .unwrap()
            .unwrap();
        let v: Value = serde_json::from_str(&line).unwrap();
        if v["type"] == "telemetry" {
            frames += 1;
            last_dropped = v["dropped_frames"].as_u64().unwrap();
        } else if v["id"] == 2 {
            break;
        }
    }
    assert!(
        last_dropped > 0,
        "the slow client lost frames ({frames} read)"
    );
    assert!(
        frames + last_dropped <= 20_000,
        "{frames} read + {last_dropped} dropped"
    );
    server.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_socket_is_mode_0660_and_removed_at_shutdown() {
    let daemon = TestDaemon::new(RigState::Disabled);
    let (server, path) = start(&daemon, "mode").await;
    let meta = std::fs::symlink_metadata(&path).unwrap();
    assert!(meta.file_type().is_socket());
    assert_eq!(meta.permissions().mode() & 0o7777, 0o660);
    assert_eq!(server.socket_path(), path);
    let mut c = client(&path, "x").await;
    c.subscribe(None).await.unwrap();
    server.shutdown().await;
    assert!(!path.exists(), "socket file removed");
    // The client sees the connection end.
    let end = tokio::time::timeout(WAIT, c.next_push()).await.unwrap();
    assert!(matches!(end, Ok(None)), "{end:?}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_stale_socket_is_replaced_and_a_live_one_refused() {
    let daemon = TestDaemon::new(RigState::Disabled);
    let path = socket_path("stale");
    let backend = || -> Arc<dyn DaemonBackend> { daemon.clone() };
    // Stale: a socket file nobody listens on (its listener is gone).
    drop(std::os::unix::net::UnixListener::bind(&path).unwrap());
    assert!(path.exists());
    let server = ApiServer::start(ServerConfig::new(&path), backend())
        .await
        .unwrap();
    client(&path, "x").await.status().await.unwrap();

    // Live: a second server on the same path is refused, and the first keeps serving.
    let err = ApiServer::start(ServerConfig::new(&path), backend())
        .await
        .unwrap_err();
    assert!(matches!(err, ServerError::InUse { .. }), "{err}");
    assert!(err.to_string().contains(&path.display().to_string()));
    client(&path, "y").await.status().await.unwrap();
    server.shutdown().await;

    // A plain file is never removed.
    std::fs::write(&path, "not a socket").unwrap();
    let err = ApiServer::start(ServerConfig::new(&path), backend())
        .await
        .unwrap_err();
    assert!(matches!(err, ServerError::NotASocket { .. }), "{err}");
    assert_eq!(std::fs::read_to_string(&path).unwrap(), "not a socket");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_client_names_the_socket_when_no_daemon_runs() {
    let path = socket_path("no-daemon");
    let err = Client::connect(&path, "x").await.unwrap_err();
    assert!(matches!(err, ClientError::Connect { .. }), "{err}");
    let text = err.to_string();
    assert!(text.contains(&path.display().to_string()), "{text}");
    assert!(text.contains("is the daemon running"), "{text}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn hello_with_another_protocol_version_is_refused() {
    let daemon = TestDaemon::new(RigState::Disabled);
    let (server, path) = start(&daemon, "version").await;
    let mut raw = Raw::connect(&path).await;
    let (id, code) = raw
        .error_code(br#"{"id":1,"type":"hello","protocol":99,"client":"future"}"#)
        .await;
    assert_eq!((id, code.as_str()), (1.into(), "refused"));
    let hello = format!(r#"{{"id":2,"type":"hello","protocol":{PROTOCOL_VERSION}}}"#);
    raw.send(hello.as_bytes()).await;
    assert_eq!(raw.answer().await["result"]["protocol"], PROTOCOL_VERSION);
    server.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn over_the_client_limit_only_estop_is_served() {
    let daemon = TestDaemon::new(RigState::Running);
    let path = socket_path("max-clients");
    let config = ServerConfig {
        max_clients: 2,
        ..ServerConfig::new(&path)
    };
    let backend: Arc<dyn DaemonBackend> = daemon.clone();
    let server = ApiServer::start(config, backend).await.unwrap();
    let mut a = client(&path, "a").await;
    let _b = client(&path, "b").await;
    // Two more are served e-stop only: hello works, e-stop works, nothing else.
    let mut c = client(&path, "c").await;
    let _d = client(&path, "d").await;
    assert_eq!(daemon_error(c.status().await).code, ErrorCode::Busy);
    assert_eq!(daemon_error(c.stop().await).code, ErrorCode::Busy);
    assert_eq!(daemon_error(c.subscribe(None).await).code, ErrorCode::Busy);
    assert!(server.control_holder().is_none());
    c.estop().await.unwrap();
    assert_eq!(daemon.commands(), [OperatorCommand::EStop]);
    assert_eq!(daemon.state(), RigState::Fault);
    // Beyond that, a connection is told busy and closed.
    let err = Client::connect(&path, "e").await.unwrap_err();
    assert_eq!(
        err.api_error().map(|e| e.code),
        Some(ErrorCode::Busy),
        "{err}"
    );
    assert_eq!(server.connected_clients(), 4);
    // The fully served clients are unaffected.
    a.status().await.unwrap();
    server.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_played_run_streams_progress_then_ends_with_its_figures() {
    let daemon = TestDaemon::new(RigState::Disabled);
    daemon.play_runs(Play {
        samples: 40,
        step_s: 0.05,
        sleep: Duration::from_millis(2),
    });
    let (server, path) = start(&daemon, "played").await;
    let mut c = client(&path, "w").await;
    c.subscribe(None).await.unwrap();
    let run = RunRequest::Signal(SignalRun::new("x.toml", 1.0, None, None).unwrap());
    let name = c.start_run(run).await.unwrap().run.unwrap().name;
    let mut last_elapsed = 0.0;
    let ended: RunInfo = loop {
        match tokio::time::timeout(WAIT, c.next_push())
            .await
            .unwrap()
            .unwrap()
        {
            Some(Push::Telemetry { sample, .. }) => {
                let e = sample.run_elapsed_s.unwrap();
                assert!(e > last_elapsed, "progress moves forward");
                last_elapsed = e;
            }
            Some(Push::Event(Event::RunEnded { run, .. })) => break run,
            Some(Push::Event(_)) => {}
            None => panic!("closed"),
        }
    };
    assert_eq!(ended.name, name);
    assert_eq!(ended.outcome, RunOutcome::Completed);
    assert_eq!(ended.comparison.unwrap().roll_rmse_deg, 0.0146);
    assert_eq!(ended.elapsed_s, 2.0);
    // Events may overtake the last few frames; most of the run was seen.
    assert!(last_elapsed > 1.0, "{last_elapsed}");
    server.shutdown().await;
}
