//! Speed of the embedded suspension model and of the live-comparison accumulators.
//!
//! Run with `cargo bench --bench model`. The model figure that matters is the cost of one
//! RK4 step at the control rate; at 1 kHz, real time allows 1 ms per step, so the real-time
//! factor is 1 ms / (time per step). Criterion's throughput line (elements = steps) gives
//! steps per second; a plain timing loop at the end prints the factor directly.

// A benchmark whose set-up fails has nothing to measure: it stops with a message.
#![allow(clippy::panic)]
#![allow(clippy::disallowed_methods)] // a bench measures wall time

use std::hint::black_box;
use std::time::Instant;

use criterion::{Criterion, Throughput};
use rigd::metrics::{RunningComparison, RunningStats, WindowedRms};
use rigd::physics::{Interpolation, MountInput, SuspensionModel, SuspensionParams};

const DT_S: f64 = 1e-3;
const SAMPLES: usize = 4096;

/// A few seconds of combined roll, sway and heave mount motion at 1 kHz.
fn inputs() -> Vec<MountInput> {
    (0..SAMPLES)
        .map(|k| {
            let t = k as f64 * DT_S;
            let w = 2.0 * std::f64::consts::PI * 0.4;
            MountInput {
                roll_rad: 0.03 * (w * t).sin(),
                roll_rate_rad_per_s: 0.03 * w * (w * t).cos(),
                sway_rate_m_per_s: 0.02 * (1.7 * t).cos(),
                heave_rate_m_per_s: 0.05 * (2.9 * t).sin(),
            }
        })
        .collect()
}

fn model() -> SuspensionModel {
    match SuspensionModel::new(SuspensionParams::initial(), DT_S, Interpolation::Quadratic) {
        Ok(m) => m,
        Err(e) => panic!("bench model: {e}"),
    }
}

fn bench_model(c: &mut Criterion) {
    let inputs = inputs();
    let mut g = c.benchmark_group("suspension_model");
    g.throughput(Throughput::Elements(SAMPLES as u64));
    g.bench_function("step_1khz_x4096", |b| {
        let mut m = model();
        b.iter(|| {
            let mut acc = 0.0;
            for input in &inputs {
                if let Ok(y) = m.step(black_box(input)) {
                    acc += y.roll_rad;
                }
            }
            black_box(acc)
        })
    });
    g.finish();
}

fn bench_metrics(c: &mut Criterion) {
    let pred: Vec<f64> = (0..SAMPLES).map(|k| (k as f64 * 0.01).sin()).collect();
    let meas: Vec<f64> = (0..SAMPLES)
        .map(|k| (k as f64 * 0.01 + 0.02).sin())
        .collect();
    let mut g = c.benchmark_group("metrics");
    g.throughput(Throughput::Elements(SAMPLES as u64));
    g.bench_function("running_comparison_push_x4096", |b| {
        let mut acc = RunningComparison::new();
        b.iter(|| {
            for (p, m) in pred.iter().zip(&meas) {
                acc.push(black_box(*p), black_box(*m));
            }
            black_box(acc.rmse())
        })
    });
    g.bench_function("running_stats_push_x4096", |b| {
        let mut acc = RunningStats::new();
        b.iter(|| {
            for p in &pred {
                acc.push(black_box(*p));
            }
            black_box(acc.std_dev())
        })
    });
    g.bench_function("windowed_rms_1000_push_x4096", |b| {
        let mut w = match WindowedRms::new(1000) {
            Ok(w) => w,
            Err(e) => panic!("bench window: {e}"),
        };
        b.iter(|| {
            for p in &pred {
                w.push(black_box(*p));
            }
            black_box(w.rms())
        })
    });
    g.finish();
}

/// Plain timing of the model at 1 kHz, printed as a real-time factor: 30 rounds of 10⁵ steps
/// (100 s of model time each); the fastest round is reported (least disturbed by other load
/// on the machine) next to the median.
fn report_real_time_factor() {
    let inputs = inputs();
    let mut m = model();
    let steps = 100_000;
    let mut ns_per_step: Vec<f64> = (0..30)
        .map(|_| {
            let start = Instant::now();
            let mut acc = 0.0;
            for k in 0..steps {
                if let Ok(y) = m.step(black_box(&inputs[k % SAMPLES])) {
                    acc += y.disp_m;
                }
            }
            black_box(acc);
            start.elapsed().as_secs_f64() / steps as f64 * 1e9
        })
        .collect();
    ns_per_step.sort_by(f64::total_cmp);
    let (best, median) = (ns_per_step[0], ns_per_step[ns_per_step.len() / 2]);
    println!(
        "suspension model at 1 kHz: {best:.1} ns per step (median {median:.1}) → {:.0}× real time (median {:.0}×)",
        DT_S * 1e9 / best,
        DT_S * 1e9 / median
    );
}

fn main() {
    let mut c = Criterion::default().configure_from_args();
    bench_model(&mut c);
    bench_metrics(&mut c);
    c.final_summary();
    report_real_time_factor();
}
