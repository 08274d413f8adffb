//! The control tick's cost on the mock: IK, FK (warm-started), setpoint rules, supervisor,
//! suspension model, comparison statistics, publishing, plus the CiA 402 master's poll and
//! send on the in-process bus. The mock drives, the boom truth and the sensor feed run
//! between ticks and are not timed.
//!
//! Two states: Running a faded sine, and Engaging (the Ruckig engage move sampled each tick).
//! Criterion gives mean and spread; an explicit loop also times every tick into the loop's
//! own fixed-bucket histogram and prints p50 / p99 / max.

// Benchmark set-up: a failure should stop the run right there.
#![allow(clippy::unwrap_used, clippy::print_stdout, dead_code)]

#[path = "../tests/it/control/util.rs"]
mod util;

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{Criterion, criterion_group, criterion_main};
use rigd::control::{ControlState, LatenessHistogram};
use rigd::hw::Clock;

use util::Bench;

/// One tick, timed, then the untimed mock side.
fn timed_tick(b: &mut Bench) -> Duration {
    let now = b.clock.now();
    #[allow(clippy::disallowed_methods)]
    let t0 = Instant::now();
    let r = black_box(b.cl.tick(now));
    let dt = t0.elapsed();
    b.drives.step(r.time);
    let (roll, disp) = b.truth.step(&b.drives);
    let s = b.cl.sensors_mut();
    if r.cycle.is_multiple_of(3) {
        s.set_imu_roll(roll, now);
    }
    if r.cycle.is_multiple_of(2) {
        s.set_lvdt(disp, now);
    }
    b.drain();
    if let Some(next) = b.cl.next_deadline() {
        b.clock.set(next);
    }
    dt
}

fn running_bench() -> Bench {
    let mut b = Bench::parked();
    let run = b.sine_run(3600.0, 0.4, 0.02, 0.01);
    b.run_to_running(run);
    b.step(1000);
    b
}

fn engaging_bench() -> Bench {
    let mut b = Bench::parked();
    let run = b.sine_run(10.0, 0.4, 0.02, 0.01);
    b.start(run);
    b.until(100, |b| {
        b.reports
            .last()
            .is_some_and(|r| r.phase == rigd::control::Phase::EngageMove)
    });
    b
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("tick");
    let mut b = running_bench();
    g.bench_function("running", |bn| {
        bn.iter_custom(|n| (0..n).map(|_| timed_tick(&mut b)).sum())
    });
    let mut b = engaging_bench();
    g.bench_function("engaging", |bn| {
        bn.iter_custom(|n| {
            let mut total = Duration::ZERO;
            for _ in 0..n {
                if b.cl.state() != ControlState::Engaging {
                    b = engaging_bench();
                }
                total += timed_tick(&mut b);
            }
            total
        })
    });
    g.finish();

    // Per-tick durations into the loop's histogram.
    for (name, mut b, ticks) in [
        ("running", running_bench(), 20_000),
        ("engaging", engaging_bench(), 1_500),
    ] {
        let mut h = LatenessHistogram::new();
        let mut sum = 0u128;
        for _ in 0..ticks {
            let d = timed_tick(&mut b);
            sum += d.as_nanos();
            h.record(d.as_nanos() as u64, false);
        }
        let s = h.stats();
        println!(
            "tick/{name} per-tick histogram over {} ticks: mean {:.2} µs, p50 ≤ {:.1} µs, p99 ≤ {:.1} µs, max {:.1} µs (state at end: {:?})",
            s.ticks,
            sum as f64 / s.ticks as f64 / 1e3,
            s.p50_ns as f64 / 1e3,
            s.p99_ns as f64 / 1e3,
            s.max_ns as f64 / 1e3,
            b.cl.state()
        );
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
