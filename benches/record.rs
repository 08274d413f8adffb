//! Recorder throughput and the control thread's cost of publishing a record.
//!
//! - `recorder/ticks_*`: ticks per second the recorder thread sustains end to end (queue →
//!   JSON on 13 channels → zstd chunks → file, finish included), for 5 000 realistic ticks
//!   with a state change and a fault. The loop produces 500 ticks/s; the target is "far above".
//! - `try_send/*`: nanoseconds per `RecordSender::try_send` of a full `TickRecord`, into a
//!   queue a consumer drains, and into a full queue (the drop path).
//!
//! Run: `cargo bench --bench record`.
#![allow(clippy::unwrap_used)] // bench set-up: a failure aborts the bench
#![allow(clippy::disallowed_methods)] // a bench measures wall time

use std::hint::black_box;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use rigd::record::{
    Event, EventKind, ImuSample, LiveMetrics, LoopTiming, LvdtSample, NamedCode, Prediction,
    Record, Recorder, RecorderOptions, RunMetadata, TickRecord, queue,
};

const TICKS: u64 = 5_000;

fn tick(k: u64) -> TickRecord {
    let t = k as f64 * 0.002;
    let s = |f: f64| (f * t).sin();
    let pose = [
        0.01 * s(1.0),
        0.005 * s(0.7),
        0.02 * s(2.0),
        0.05 * s(0.5),
        0.01 * s(3.0),
        0.0,
    ];
    let legs =
        [0, 1, 2, 3, 4, 5].map(|i| 1.0 + 0.01 * f64::from(i) + 0.001 * s(1.0 + f64::from(i)));
    TickRecord {
        cycle: k,
        tick_time_ns: k * 2_000_000,
        run_time_s: t,
        state: NamedCode::new(3, "running"),
        commanded_pose: pose,
        measured_pose: pose.map(|p| p + 1e-6 * s(5.0)),
        fk_ok: true,
        leg_setpoint_m: legs,
        leg_feedback_m: legs.map(|l| l - 2e-5 * s(4.0)),
        following_error_m: [2e-5 * s(4.0); 6],
        drive_state: [NamedCode::new(39, "operation_enabled"); 6],
        imu: ImuSample {
            roll_rad: 0.01 * s(1.3),
            pitch_rad: 0.002 * s(0.9),
            valid: true,
            age_s: 0.003,
        },
        lvdt: LvdtSample {
            disp_mm: 60.0 * s(0.7),
            valid: true,
            age_s: 0.002,
        },
        prediction: Prediction {
            boom_roll_rad: 0.0098 * s(1.25),
            centre_disp_m: 0.059 * s(0.69),
        },
        metrics: LiveMetrics {
            roll_rms_measured_rad: 0.0071,
            roll_correlation: 0.97,
            ..LiveMetrics::default()
        },
        timing: LoopTiming {
            lateness_ns: (k % 17) as i64 * 1_000,
            compute_ns: 60_000 + k % 13 * 100,
            overruns: 0,
        },
        queue_drops: 0,
    }
}

fn events(k: u64) -> Option<Event> {
    let kind = match k {
        100 => EventKind::StateChange {
            from: NamedCode::new(2, "engaging"),
            to: NamedCode::new(3, "running"),
            reason: NamedCode::new(2, "at_start_pose"),
        },
        4_000 => EventKind::Fault {
            rule_id: "SAF-003",
            reaction: NamedCode::new(2, "park_cat1"),
            leg_index: None,
            value: 0.12,
            limit: 0.05,
            detail: "IMU sample too old",
        },
        _ => return None,
    };
    Some(Event {
        cycle: k,
        tick_time_ns: k * 2_000_000,
        kind,
    })
}

fn recorder_throughput(c: &mut Criterion) {
    let dir = std::env::temp_dir()
        .join("rigd-record-bench")
        .join(std::process::id().to_string());
    let records: Vec<Record> = (0..TICKS)
        .flat_map(|k| {
            events(k)
                .map(Record::Event)
                .into_iter()
                .chain([Record::Tick(tick(k))])
        })
        .collect();
    let mut group = c.benchmark_group("recorder");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(12));
    group.throughput(Throughput::Elements(TICKS));
    for (name, compress) in [("ticks_zstd", true), ("ticks_uncompressed", false)] {
        group.bench_function(name, |b| {
            b.iter_custom(|iters| {
                let mut total = Duration::ZERO;
                for _ in 0..iters {
                    let _ = std::fs::remove_dir_all(&dir);
                    let (tx, rx) = queue(records.len() + 16);
                    let meta = RunMetadata {
                        started_utc_ns: 1_797_135_300_000_000_000,
                        rig_config_toml: "[rig]\nname = \"bench\"\n".into(),
                        ..RunMetadata::default()
                    };
                    let options = RecorderOptions {
                        compress,
                        ..RecorderOptions::default()
                    };
                    let start = Instant::now();
                    let handle =
                        Recorder::start_with_options(&dir, "bench", meta, rx, options).unwrap();
                    for r in &records {
                        tx.try_send(*r).unwrap();
                    }
                    let info = handle.finish(Vec::new()).unwrap();
                    total += start.elapsed();
                    assert_eq!(info.drops, 0);
                    black_box(info.bytes);
                }
                total
            });
        });
    }
    group.finish();
    let _ = std::fs::remove_dir_all(&dir);
}

fn try_send_cost(c: &mut Criterion) {
    let mut group = c.benchmark_group("try_send");

    // A consumer drains as fast as it can, as the recorder does.
    let (tx, rx) = queue(4_096);
    let stop = Arc::new(AtomicBool::new(false));
    let consumer = {
        let stop = Arc::clone(&stop);
        std::thread::Builder::new()
            .name("bench-consumer".into())
            .spawn(move || {
                let mut n = 0u64;
                while !stop.load(Ordering::Relaxed) {
                    if rx.recv_timeout(Duration::from_millis(10)).is_some() {
                        n += 1;
                    }
                }
                n
            })
            .unwrap()
    };
    let mut t = tick(1);
    group.bench_function("drained_queue", |b| {
        b.iter(|| {
            t.cycle += 1;
            black_box(tx.try_send(Record::Tick(black_box(t))))
        });
    });
    stop.store(true, Ordering::Relaxed);
    black_box(consumer.join().unwrap());

    // Full queue: the drop path.
    let (tx, _rx) = queue(16);
    for k in 0..16 {
        tx.try_send(Record::Tick(tick(k))).unwrap();
    }
    let t = tick(99);
    group.bench_function("full_queue_drop", |b| {
        b.iter(|| black_box(tx.try_send(Record::Tick(black_box(t)))));
    });
    group.finish();
}

criterion_group!(benches, recorder_throughput, try_send_cost);
criterion_main!(benches);
