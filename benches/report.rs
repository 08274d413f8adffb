//! Cost of an offline report of a 60 s run at 500 Hz (30 000 ticks, written by the real
//! recorder once at set-up):
//!
//! - `report/read_60s`: `record::reader::read` of the file (decompress, decode, join ticks);
//! - `report/analyse_60s`: `report::analyse` of the recording read (figures, spectrum, lag);
//! - `report/plots_60s`: the four plots as PNG and SVG (`plot::write_plots`).
//!
//! Run: `cargo bench --bench report`.
#![allow(clippy::unwrap_used)] // bench set-up: a failure aborts the bench

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use rigd::record::reader;
use rigd::record::{
    ImuSample, LoopTiming, LvdtSample, NamedCode, Prediction, Record, Recorder, RunMetadata,
    TickRecord, queue,
};
use rigd::report::{self, plot};

const TICKS: u64 = 30_000;

fn tick(k: u64) -> TickRecord {
    let t = k as f64 * 0.002;
    let s = |f: f64, p: f64| (std::f64::consts::TAU * f * t - p).sin();
    let roll = 0.01 * s(0.21, 0.0) + 0.003 * s(1.1, 0.4);
    let pose = [0.0, 0.0, 0.02 * s(1.0, 0.0), 0.03 * s(0.5, 0.0), 0.0, 0.0];
    TickRecord {
        cycle: k,
        tick_time_ns: k * 2_000_000,
        run_time_s: t,
        state: NamedCode::new(4, "running"),
        commanded_pose: pose,
        measured_pose: pose.map(|p| 0.99 * p),
        fk_ok: true,
        imu: ImuSample {
            roll_rad: roll,
            pitch_rad: 0.0,
            valid: !k.is_multiple_of(97),
            age_s: 0.003,
        },
        lvdt: LvdtSample {
            disp_mm: 60.0 * s(1.0, 0.1),
            valid: true,
            age_s: 0.002,
        },
        prediction: Prediction {
            boom_roll_rad: 0.98 * roll,
            centre_disp_m: 0.061 * s(1.0, 0.15),
        },
        timing: LoopTiming {
            lateness_ns: (k % 37) as i64 * 700,
            compute_ns: 60_000,
            overruns: 0,
        },
        ..TickRecord::default()
    }
}

fn bench(c: &mut Criterion) {
    let dir = std::env::temp_dir().join(format!("rigd-report-bench-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let (tx, rx) = queue(TICKS as usize + 16);
    let handle = Recorder::start(&dir, "bench", RunMetadata::default(), rx).unwrap();
    for k in 0..TICKS {
        tx.try_send(Record::Tick(tick(k))).unwrap();
    }
    let path = handle.finish(Vec::new()).unwrap().path;
    let rec = reader::read(&path).unwrap();
    assert_eq!(rec.ticks.len() as u64, TICKS);
    let analysis = report::analyse(&rec).unwrap();
    let plots = dir.join("plots");
    std::fs::create_dir_all(&plots).unwrap();

    let mut g = c.benchmark_group("report");
    g.sample_size(10).measurement_time(Duration::from_secs(20));
    g.bench_function("read_60s", |b| {
        b.iter(|| black_box(reader::read(&path).unwrap()))
    });
    g.bench_function("analyse_60s", |b| {
        b.iter(|| black_box(report::analyse(black_box(&rec)).unwrap()))
    });
    g.bench_function("plots_60s", |b| {
        b.iter(|| {
            plot::write_plots(
                &plots,
                "bench",
                report::WindowBasis::Running,
                analysis.series.as_ref().unwrap(),
                analysis.spectrum.as_ref(),
            )
            .unwrap()
        })
    });
    g.finish();
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group!(benches, bench);
criterion_main!(benches);
