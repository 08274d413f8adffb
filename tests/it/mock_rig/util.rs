//! Test bench: the mock rig of rig-configs/mock-rig.toml with the real CiA 402 master on its
//! CAN endpoint, stepped one control period at a time on a mock clock.

// Test helpers: a failed set-up step should stop the test right there.
#![allow(clippy::unwrap_used)]

use crate::support::master_bench::{EventLog, event_time, has_event, master_cycle};
use rigd::config::{LEGS, RigConfig};
use rigd::drivers::cia402::{Cia402Master, MasterConfig, MasterEvent, MasterPhase, PowerMode};
use rigd::hw::{Clock, MockClock, RigTime};
use rigd::kinematics::{Hexapod, Pose};
use rigd::mock::{MockCanEndpoint, MockRig, MockRigOptions};

pub const MOCK: &str = include_str!("../../../rig-configs/mock-rig.toml");

pub fn rig_config() -> RigConfig {
    RigConfig::from_toml_str("rig-configs/mock-rig.toml", MOCK).unwrap()
}

pub struct Bench {
    pub cfg: RigConfig,
    pub clock: MockClock,
    pub rig: MockRig,
    pub master: Cia402Master<MockCanEndpoint>,
    pub hexapod: Hexapod,
    pub period_ns: u64,
    /// Every master event so far, with the time of the tick that produced it.
    pub events: EventLog,
}

impl Bench {
    /// The shipped mock rig as its config says.
    pub fn new() -> Self {
        Self::with(|_| {})
    }

    /// The shipped mock rig with edited options.
    pub fn with(edit: impl FnOnce(&mut MockRigOptions)) -> Self {
        let cfg = rig_config();
        let mut options = MockRigOptions::from_config(&cfg).unwrap();
        edit(&mut options);
        let mut rig = MockRig::new(&cfg, options).unwrap();
        let endpoint = rig.take_can_endpoint().unwrap();
        let master = Cia402Master::new(endpoint, MasterConfig::from_rig(&cfg)).unwrap();
        Self {
            hexapod: Hexapod::from_config(&cfg),
            period_ns: (1e9 / cfg.control_rate_hz).round() as u64,
            clock: MockClock::new(),
            rig,
            master,
            cfg,
            events: Vec::new(),
        }
    }

    pub fn now(&self) -> RigTime {
        self.clock.now()
    }

    /// One control period as the daemon runs it: master poll, targets, send; rig step;
    /// then time advances.
    pub fn tick(&mut self, targets: Option<&[f64; LEGS]>) {
        let now = self.clock.now();
        master_cycle(&mut self.master, &mut self.events, now, targets);
        self.rig.step(now);
        self.clock.advance_nanos(self.period_ns);
    }

    /// Ticks (holding the latest targets) until `done` or `max` ticks; returns ticks taken.
    pub fn run_until(&mut self, max: usize, mut done: impl FnMut(&Bench) -> bool) -> usize {
        for n in 0..max {
            if done(self) {
                return n;
            }
            self.tick(None);
        }
        assert!(done(self), "condition not met within {max} ticks");
        max
    }

    /// Ticks `n` times holding the targets.
    pub fn run(&mut self, n: usize) {
        for _ in 0..n {
            self.tick(None);
        }
    }

    pub fn start(&mut self) {
        let now = self.now();
        self.master.start(now);
        self.run_until(1500, |b| b.master.phase() != MasterPhase::Starting);
        assert_eq!(
            self.master.phase(),
            MasterPhase::Started,
            "{:?}",
            self.events
        );
    }

    pub fn enable(&mut self) {
        let now = self.now();
        self.master.enable(now).unwrap();
        self.run_until(500, |b| {
            !matches!(b.master.mode(), PowerMode::Enabling { .. })
        });
        assert_eq!(self.master.mode(), PowerMode::Enabled, "{:?}", self.events);
    }

    /// Started and enabled, platform at its initial pose.
    pub fn enabled() -> Self {
        Self::enabled_with(|_| {})
    }

    pub fn enabled_with(edit: impl FnOnce(&mut MockRigOptions)) -> Self {
        let mut b = Self::with(edit);
        b.start();
        b.enable();
        b
    }

    /// Commands `pose_at(t)` (t in s from now) for `seconds`, calling `each` after every
    /// tick with the commanded pose.
    pub fn follow(
        &mut self,
        seconds: f64,
        pose_at: impl Fn(f64) -> Pose,
        mut each: impl FnMut(&Bench, f64, &Pose),
    ) {
        let n = (seconds * self.cfg.control_rate_hz).round() as usize;
        for k in 0..n {
            let t = k as f64 / self.cfg.control_rate_hz;
            let pose = pose_at(t);
            let legs = self.hexapod.inverse(&pose);
            self.tick(Some(&legs));
            each(self, t, &pose);
        }
    }

    pub fn has_event(&self, f: impl Fn(&MasterEvent) -> bool) -> bool {
        has_event(&self.events, f)
    }

    pub fn event_time(&self, f: impl Fn(&MasterEvent) -> bool) -> Option<RigTime> {
        event_time(&self.events, f)
    }
}

/// Quintic fade 10τ³ − 15τ⁴ + 6τ⁵ over `ramp_s` (zero slope at both ends).
pub fn fade(t: f64, ramp_s: f64) -> f64 {
    let tau = (t / ramp_s).clamp(0.0, 1.0);
    tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau)
}

/// The latest value of a slot. A read gives up with `SlotBusy` when the writer was
/// preempted in mid-write (a loaded machine); the control thread would skip a tick, a test
/// just tries again.
pub fn latest<T: rigd::slot::SlotValue<N>, const N: usize>(
    slot: &rigd::slot::SlotReader<T, N>,
) -> Option<rigd::slot::Stamped<T>> {
    slot.read_waiting()
}

/// As [`latest`], only a value newer than `seen_seq`.
pub fn newer<T: rigd::slot::SlotValue<N>, const N: usize>(
    slot: &rigd::slot::SlotReader<T, N>,
    seen_seq: u64,
) -> Option<rigd::slot::Stamped<T>> {
    latest(slot).filter(|s| s.seq > seen_seq)
}

/// The bench with its serial side running: the rig's IMU and DAQ emulators and the real
/// IMU and LVDT readers on their ports, stepped in pace with the wall clock (the emulators
/// and readers run on real time; everything stamps with the rig's mock clock).
pub struct SensorBench {
    pub b: Bench,
    pub imu_reader: Option<rigd::drivers::sbg::reader::ImuReader>,
    pub imu: rigd::drivers::sbg::reader::ImuOutputs,
    pub lvdt_reader: Option<rigd::drivers::modbus::LvdtReader>,
    pub lvdt: rigd::drivers::modbus::LvdtOutputs,
    pub ports: rigd::mock::rig::MockSensorPorts,
    pub time: rigd::drivers::link::TimeSource,
    wall: std::time::Instant,
    sim_ns: u64,
    /// Last field: dropped after the readers and emulators.
    pub rt: tokio::runtime::Runtime,
}

impl SensorBench {
    /// Starts the emulators of `b`'s rig and a reader on each, configured from the rig
    /// config with the ports pointed at the emulators.
    pub fn new(mut b: Bench) -> Self {
        use rigd::drivers::modbus::{LvdtReader, LvdtReaderConfig};
        use rigd::drivers::sbg::reader::{ImuReader, ImuReaderConfig};
        let rt = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(2)
            .enable_all()
            .build()
            .unwrap();
        let clock = b.clock.clone();
        let time = rigd::drivers::link::TimeSource::new(move || clock.now().as_nanos());
        let ports = b.rig.start_sensors(rt.handle(), time.clone()).unwrap();
        ports.apply_to(&mut b.cfg);
        let mut imu_cfg = ImuReaderConfig::from_rig(&b.cfg.imu);
        imu_cfg.backoff.max = std::time::Duration::from_millis(200);
        let (imu_reader, imu) = ImuReader::spawn(rt.handle(), &imu_cfg, time.clone());
        let lvdt_cfg = LvdtReaderConfig::from_rig(&b.cfg.lvdt);
        let (lvdt_reader, lvdt) = LvdtReader::spawn(rt.handle(), &lvdt_cfg, time.clone());
        let sim_ns = b.now().as_nanos();
        Self {
            b,
            imu_reader: Some(imu_reader),
            imu,
            lvdt_reader: Some(lvdt_reader),
            lvdt,
            ports,
            time,
            wall: std::time::Instant::now(),
            sim_ns,
            rt,
        }
    }

    /// One control tick, then waits until the wall clock has caught up with the rig's.
    pub fn tick(&mut self, targets: Option<&[f64; LEGS]>) {
        self.b.tick(targets);
        let sim = std::time::Duration::from_nanos(self.b.now().as_nanos() - self.sim_ns);
        let wall = self.wall.elapsed();
        if sim > wall {
            std::thread::sleep(sim - wall);
        }
    }

    /// Ticks (holding targets) for `seconds` of rig time, calling `each` after every tick.
    pub fn run(&mut self, seconds: f64, mut each: impl FnMut(&SensorBench)) {
        let n = (seconds * self.b.cfg.control_rate_hz).round() as usize;
        for _ in 0..n {
            self.tick(None);
            each(self);
        }
    }

    /// Ticks until `done` or `seconds` of rig time have passed; returns whether it held.
    pub fn run_until(&mut self, seconds: f64, mut done: impl FnMut(&SensorBench) -> bool) -> bool {
        let n = (seconds * self.b.cfg.control_rate_hz).round() as usize;
        for _ in 0..n {
            if done(self) {
                return true;
            }
            self.tick(None);
        }
        done(self)
    }

    /// Waits (ticking) for the first attitude and LVDT samples.
    pub fn wait_for_samples(&mut self) {
        let ok = self.run_until(3.0, |s| {
            latest(&s.imu.attitude).is_some() && latest(&s.lvdt.sample).is_some()
        });
        assert!(ok, "no samples from the emulators within 3 s");
    }

    pub fn attitude(&self) -> rigd::drivers::sbg::reader::AttitudeSample {
        latest(&self.imu.attitude).unwrap().value
    }

    pub fn imu_counters(&self) -> rigd::drivers::sbg::frame::Counters {
        latest(&self.imu.counters).unwrap().value
    }

    pub fn imu_status(&self) -> rigd::drivers::link::ReaderStatus {
        latest(&self.imu.status).unwrap().value
    }

    pub fn lvdt_sample(&self) -> rigd::drivers::modbus::LvdtSample {
        latest(&self.lvdt.sample).unwrap().value
    }

    pub fn daq_counters(&self) -> rigd::drivers::modbus::DaqCounters {
        latest(&self.lvdt.counters).unwrap().value
    }

    pub fn lvdt_status(&self) -> rigd::drivers::link::ReaderStatus {
        latest(&self.lvdt.status).unwrap().value
    }

    /// Stops readers and emulators cleanly.
    pub fn stop(mut self) {
        let imu = self.imu_reader.take();
        let lvdt = self.lvdt_reader.take();
        let rig = &mut self.b.rig;
        self.rt.block_on(async {
            if let Some(r) = imu {
                r.stop().await;
            }
            if let Some(r) = lvdt {
                r.stop().await;
            }
            rig.stop_sensors().await;
        });
    }
}
