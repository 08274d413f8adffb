//! Deadline keeping with a jittered mock clock, and the control thread on the mock clock.

use rigd::config::LEGS;
use rigd::control::{
    ControlLoop, ControlState, IoEvent, IoHealth, LegIo, NullSink, PowerCommand, RigIo,
    RunnerConfig, StatusSlot, command_queue, spawn_control_thread,
};
use rigd::drivers::cia402::{Cia402Master, MasterConfig};
use rigd::hw::{Clock, MockClock, RigTime};
use rigd::kinematics::{Hexapod, Pose};
use rigd::mock::{MockCanBus, MockCanEndpoint, MockDriveSet};

use super::util::{Bench, rig_config};

#[test]
fn lateness_statistics_of_a_jittered_clock() {
    let mut b = Bench::parked();
    let period = b.cl.period_ns();
    let before = b.cl.timing().stats();
    // 1000 ticks: lateness cycles 0, 10, 20, … 90 µs; one tick in 1000 is 300 µs late.
    for k in 0..1000u64 {
        let deadline = b.cl.next_deadline().unwrap();
        let jitter = if k == 500 { 300_000 } else { (k % 10) * 10_000 };
        b.clock.set(deadline.add_nanos(jitter));
        b.step(1);
    }
    let s = b.cl.timing().stats();
    assert_eq!(s.ticks - before.ticks, 1000);
    // The boot ticks were on time (the stepping API sets the clock to each deadline).
    assert_eq!(before.max_ns, 0);
    // Reference: the same lateness values into a fresh histogram.
    let mut h = rigd::control::LatenessHistogram::new();
    for _ in 0..before.ticks {
        h.record(0, false);
    }
    for k in 0..1000u64 {
        h.record(if k == 500 { 300_000 } else { (k % 10) * 10_000 }, false);
    }
    assert_eq!(s, h.stats());
    assert_eq!(s.max_ns, 300_000);
    assert_eq!(s.overruns, 0);
    // Upper bucket edges of the 1000 jittered ticks alone: rank 500 is a 50 µs sample (one
    // 0 µs sample became the 300 µs outlier), rank 990 a 90 µs one.
    let mut j = rigd::control::LatenessHistogram::new();
    for k in 0..1000u64 {
        j.record(if k == 500 { 300_000 } else { (k % 10) * 10_000 }, false);
    }
    assert_eq!((j.stats().p50_ns, j.stats().p99_ns), (51_000, 91_000));
    // A jump of 2.5 periods: one overrun, one deadline skipped, schedule kept on the grid.
    let deadline = b.cl.next_deadline().unwrap();
    b.clock.set(deadline.add_nanos(5 * period / 2));
    b.step(1);
    let s2 = b.cl.timing().stats();
    assert_eq!((s2.overruns, s2.skipped_deadlines), (1, 1));
    let next = b.cl.next_deadline().unwrap();
    assert_eq!(next.nanos_since(deadline), 3 * period);
    assert_eq!(b.reports.last().unwrap().lateness_ns, 5 * period / 2);
    assert!(b.reports.last().unwrap().overrun);
    // Parked: overruns are counted but do not trip SAF-015.
    assert_eq!(b.cl.fault(), None);
}

/// The master with its mock drives stepped inside `send_cycle`: a self-contained actuator
/// side for the threaded runner.
struct MockActuators {
    master: Cia402Master<MockCanEndpoint>,
    drives: MockDriveSet,
}

impl RigIo for MockActuators {
    fn poll(&mut self, now: RigTime, feedback: &mut [LegIo; LEGS]) {
        RigIo::poll(&mut self.master, now, feedback);
    }
    fn pop_event(&mut self) -> Option<IoEvent> {
        RigIo::pop_event(&mut self.master)
    }
    fn send_cycle(&mut self, setpoints_m: Option<&[f64; LEGS]>, now: RigTime) -> bool {
        let applied = RigIo::send_cycle(&mut self.master, setpoints_m, now);
        self.drives.step(now);
        applied
    }
    fn power(&mut self, command: PowerCommand, now: RigTime) {
        RigIo::power(&mut self.master, command, now);
    }
    fn health(&self) -> IoHealth {
        RigIo::health(&self.master)
    }
}

#[test]
fn the_control_thread_ticks_on_deadlines_of_the_mock_clock() {
    let cfg = rig_config();
    let park = Hexapod::from_config(&cfg).inverse(&Pose::from_array(cfg.park_pose));
    let bus = MockCanBus::new();
    let io = MockActuators {
        master: Cia402Master::new(bus.endpoint("master"), MasterConfig::from_rig(&cfg)).unwrap(),
        drives: MockDriveSet::from_rig(&bus, &cfg, &park),
    };
    let (_tx, rx) = command_queue(4);
    let status = StatusSlot::new();
    let cl = ControlLoop::new(
        &cfg,
        io,
        rigd::control::ManualSensors::new(),
        NullSink,
        rx,
        status.clone(),
    )
    .unwrap();
    let clock = MockClock::new();
    let config = RunnerConfig::default();
    let thread = spawn_control_thread(cl, clock.clone(), &config).unwrap();
    assert!(thread.realtime().warnings.is_empty());
    // The mock clock jumps to each deadline: start-up completes in simulated time.
    let mut spins = 0u64;
    while status.latest().state != ControlState::Parked {
        std::thread::yield_now();
        spins += 1;
        assert!(spins < 50_000_000, "never parked: {:?}", status.latest());
    }
    let cl = thread.stop().unwrap();
    let s = cl.timing().stats();
    assert!(s.ticks > 10);
    // On the mock clock every tick starts exactly on its deadline.
    assert_eq!((s.max_ns, s.overruns), (0, 0));
    assert_eq!(
        clock.now().as_nanos() % cl.period_ns(),
        0,
        "ticks stay on the period grid"
    );
}
