//! Operator-API costs: decoding a request line, encoding one telemetry push (done per
//! subscriber at 20 Hz), and a full `status` round trip over the Unix socket through the
//! server and the client.
//!
//! Run: `cargo bench --bench api`. Budget: a push well under 50 µs (20 Hz × 32 clients is
//! 640 encodes/s); a round trip well under 1 ms.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::hint::black_box;
use std::sync::Arc;

use criterion::{Criterion, criterion_group, criterion_main};
use rigd::api::protocol::decode_request;
use rigd::api::{
    ApiError, ApiServer, Client, ClientInfo, CommandAck, Comparison, DaemonBackend, Event,
    FilePose, LoopTiming, OperatorCommand, RigState, RunInfo, SensorFreshness, SensorStatus,
    ServerConfig, ServerMessage, StatusSnapshot, Telemetry,
};
use tokio::sync::broadcast;

fn comparison() -> Comparison {
    Comparison {
        samples: 31_000,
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

fn telemetry() -> Telemetry {
    Telemetry {
        t_s: 412.55,
        cycle: 206_275,
        state: RigState::Running,
        run_elapsed_s: Some(26.15),
        run_total_s: Some(62.0),
        commanded: FilePose {
            heave_m: 0.012,
            roll_deg: 1.21,
            ..FilePose::default()
        },
        measured: FilePose {
            heave_m: 0.0119,
            roll_deg: 1.205,
            ..FilePose::default()
        },
        boom_roll_measured_deg: Some(0.41),
        boom_roll_predicted_deg: 0.405,
        disp_measured_mm: Some(48.2),
        disp_predicted_mm: 47.6,
        comparison: Some(comparison()),
    }
}

/// A backend that answers from a fixed snapshot.
struct Fixed {
    status: StatusSnapshot,
    telemetry: broadcast::Sender<Telemetry>,
    events: broadcast::Sender<Event>,
}

impl DaemonBackend for Fixed {
    fn status(&self) -> StatusSnapshot {
        self.status.clone()
    }
    fn submit(&self, _: OperatorCommand, _: &ClientInfo) -> Result<CommandAck, ApiError> {
        Err(ApiError::invalid_state("benchmark backend"))
    }
    fn list_runs(&self) -> Vec<RunInfo> {
        Vec::new()
    }
    fn telemetry(&self) -> broadcast::Receiver<Telemetry> {
        self.telemetry.subscribe()
    }
    fn events(&self) -> broadcast::Receiver<Event> {
        self.events.subscribe()
    }
}

fn status() -> StatusSnapshot {
    let sensor = SensorStatus {
        live: true,
        age_ms: Some(4.9),
        rate_hz: Some(200.0),
    };
    StatusSnapshot {
        rig: "mock-rig".into(),
        t_s: 412.5,
        state: RigState::Running,
        fault: None,
        run: None,
        drives: (1..=6)
            .map(|leg| rigd::api::DriveStatus {
                leg,
                node_id: leg,
                state: "operation_enabled".into(),
                length_m: Some(1.7),
                following_error_mm: Some(0.02),
                fault: None,
            })
            .collect(),
        sensors: SensorFreshness {
            imu: sensor,
            lvdt: sensor,
        },
        loop_timing: LoopTiming {
            rate_hz: 500.0,
            ticks: 206_250,
            p50_us: 41.0,
            p99_us: 88.0,
            max_us: 140.0,
            overruns: 0,
        },
        recording_path: Some("/var/lib/rigd/runs/x.mcap".into()),
    }
}

fn bench(c: &mut Criterion) {
    let line = br#"{"id":4,"type":"start_run","run":{"kind":"signal","spec":"/srv/rig/drive-signals/hongze-synthetic.toml","amplitude_scale":1.0}}"#;
    c.bench_function("decode_request/start_run", |b| {
        b.iter(|| decode_request(black_box(line)).unwrap())
    });

    let push = ServerMessage::Telemetry {
        dropped_frames: 0,
        dropped_events: 0,
        sample: telemetry(),
    };
    c.bench_function("encode/telemetry_push", |b| {
        b.iter(|| black_box(&push).encode())
    });

    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap();
    let dir = std::env::temp_dir().join(format!("rigd-bench-api-{}", std::process::id()));
    let socket = dir.join("rigd.sock");
    let backend: Arc<dyn DaemonBackend> = Arc::new(Fixed {
        status: status(),
        telemetry: broadcast::channel(16).0,
        events: broadcast::channel(16).0,
    });
    let server = runtime
        .block_on(ApiServer::start(ServerConfig::new(&socket), backend))
        .unwrap();
    let mut client = runtime.block_on(Client::connect(&socket, "bench")).unwrap();
    c.bench_function("round_trip/status", |b| {
        b.iter(|| runtime.block_on(client.status()).unwrap())
    });
    drop(client);
    runtime.block_on(server.shutdown());
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group!(benches, bench);
criterion_main!(benches);
