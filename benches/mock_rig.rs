//! Cost of one `MockRig::step` at the 500 Hz control period with the real master driving a
//! moving platform: six drives, FK of the simulated legs, pose rate, boom truth (RK4 with
//! pivot friction, two 1 ms sub-steps) and the sensor truth. The master's own part of the
//! tick is not timed. How much faster than real time a mock run can go follows from it.

// Benchmark set-up: a failure should stop the run right there.
#![allow(clippy::unwrap_used)]

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{Criterion, criterion_group, criterion_main};
use rigd::config::RigConfig;
use rigd::drivers::cia402::{Cia402Master, MasterConfig, MasterPhase, PowerMode};
use rigd::hw::{Clock, MockClock};
use rigd::kinematics::{Hexapod, Pose};
use rigd::mock::{MockCanEndpoint, MockRig, MockRigOptions};

struct Bench {
    clock: MockClock,
    master: Cia402Master<MockCanEndpoint>,
    rig: MockRig,
    hexapod: Hexapod,
    k: u64,
}

impl Bench {
    fn new() -> Self {
        let cfg =
            RigConfig::from_toml_str("mock", include_str!("../rig-configs/mock-rig.toml")).unwrap();
        let mut options = MockRigOptions::from_config(&cfg).unwrap();
        options.initial_pose = Pose::NEUTRAL;
        let mut rig = MockRig::new(&cfg, options).unwrap();
        let master = Cia402Master::new(
            rig.take_can_endpoint().unwrap(),
            MasterConfig::from_rig(&cfg),
        )
        .unwrap();
        let mut b = Self {
            clock: MockClock::new(),
            master,
            rig,
            hexapod: Hexapod::from_config(&cfg),
            k: 0,
        };
        b.master.start(b.clock.now());
        while b.master.phase() == MasterPhase::Starting {
            b.master_tick();
            b.rig_step();
        }
        b.master.enable(b.clock.now()).unwrap();
        while b.master.mode() != PowerMode::Enabled {
            b.master_tick();
            b.rig_step();
        }
        b
    }

    fn master_tick(&mut self) {
        let now = self.clock.now();
        self.master.poll(now);
        while let Some(e) = self.master.pop_event() {
            black_box(e);
        }
        self.k += 1;
        let t = self.k as f64 * 0.002;
        let w = std::f64::consts::TAU * 0.3;
        let pose = Pose {
            sway_m: 0.02 * (w * t).sin(),
            heave_m: 0.05 * (w * t).sin(),
            roll_rad: 0.05 * (w * t).cos(),
            ..Pose::NEUTRAL
        };
        let _ = self.master.write_targets(&self.hexapod.inverse(&pose));
        self.master.send_cycle(now);
    }

    fn rig_step(&mut self) {
        self.rig.step(self.clock.now());
        self.clock.advance_nanos(2_000_000);
    }
}

fn bench(c: &mut Criterion) {
    let mut b = Bench::new();
    c.bench_function(
        "mock rig step (drives + FK + boom + sensor truth)",
        |bench| {
            bench.iter_custom(|iters| {
                let mut total = Duration::ZERO;
                for _ in 0..iters {
                    b.master_tick();
                    #[allow(clippy::disallowed_methods)] // benchmark timing, not control logic
                    let start = Instant::now();
                    b.rig_step();
                    total += start.elapsed();
                }
                total
            });
        },
    );
    assert_eq!(b.master.mode(), PowerMode::Enabled, "enabled throughout");
    assert_eq!(b.rig.platform().fk_failures(), 0);
}

criterion_group!(benches, bench);
criterion_main!(benches);
