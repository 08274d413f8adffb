//! Per-tick cost of the CiA 402 master on the in-process bus with six mock drives:
//! `poll` (drain 6 TPDO1 + heartbeats) + `write_targets` (6 lengths → counts) + `send_cycle`
//! (6 RPDO1 + SYNC + heartbeat). The mock drives' step is timed separately.

// Benchmark set-up: a failure should stop the run right there.
#![allow(clippy::unwrap_used)]

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{Criterion, criterion_group, criterion_main};
use rigd::config::RigConfig;
use rigd::drivers::cia402::{Cia402Master, MasterConfig, MasterPhase, PowerMode};
use rigd::hw::{Clock, MockClock};
use rigd::mock::{MockCanBus, MockCanEndpoint, MockDriveSet};

struct Bench {
    clock: MockClock,
    master: Cia402Master<MockCanEndpoint>,
    drives: MockDriveSet,
    period_ns: u64,
    k: u64,
}

impl Bench {
    fn new() -> Self {
        let cfg =
            RigConfig::from_toml_str("mock", include_str!("../rig-configs/mock-rig.toml")).unwrap();
        let bus = MockCanBus::new();
        let master =
            Cia402Master::new(bus.endpoint("master"), MasterConfig::from_rig(&cfg)).unwrap();
        let drives = MockDriveSet::from_rig(&bus, &cfg, &[1.70; 6]);
        let mut b = Self {
            clock: MockClock::new(),
            master,
            drives,
            period_ns: 2_000_000,
            k: 0,
        };
        b.master.start(b.clock.now());
        while b.master.phase() == MasterPhase::Starting {
            b.tick_untimed();
        }
        b.master.enable(b.clock.now()).unwrap();
        while b.master.mode() != PowerMode::Enabled {
            b.tick_untimed();
        }
        b
    }

    fn targets(&mut self) -> [f64; 6] {
        self.k += 1;
        let t = self.k as f64 * 0.002;
        [1.70 + 0.02 * (2.0 * std::f64::consts::PI * 0.5 * t).sin(); 6]
    }

    /// The master's part of a tick.
    fn master_tick(&mut self) {
        let now = self.clock.now();
        self.master.poll(now);
        while let Some(e) = self.master.pop_event() {
            black_box(e);
        }
        black_box(self.master.feedback());
        let t = self.targets();
        let _ = self.master.write_targets(&t);
        self.master.send_cycle(now);
    }

    fn drives_tick(&mut self) {
        self.drives.step(self.clock.now());
        self.clock.advance_nanos(self.period_ns);
    }

    fn tick_untimed(&mut self) {
        self.master_tick();
        self.drives_tick();
    }
}

fn bench(c: &mut Criterion) {
    let mut b = Bench::new();
    c.bench_function(
        "cia402 master tick (poll + write_targets + send_cycle)",
        |bench| {
            bench.iter_custom(|iters| {
                let mut total = Duration::ZERO;
                for _ in 0..iters {
                    #[allow(clippy::disallowed_methods)] // benchmark timing, not control logic
                    let start = Instant::now();
                    b.master_tick();
                    total += start.elapsed();
                    b.drives_tick();
                }
                total
            });
        },
    );
    c.bench_function("six mock drives step", |bench| {
        bench.iter_custom(|iters| {
            let mut total = Duration::ZERO;
            for _ in 0..iters {
                b.master_tick();
                #[allow(clippy::disallowed_methods)]
                let start = Instant::now();
                b.drives_tick();
                total += start.elapsed();
            }
            total
        });
    });
    assert_eq!(
        b.master.mode(),
        PowerMode::Enabled,
        "the benchmark ran enabled throughout"
    );
}

criterion_group!(benches, bench);
criterion_main!(benches);
