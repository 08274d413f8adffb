//! Test rig: master + six mock drives on one bus, stepped one control period at a time.

// Test helpers: a failed set-up step should stop the test right there.
#![allow(clippy::unwrap_used)]

use crate::support::master_bench::{EventLog, event_time, has_event, master_cycle};
use rigd::config::{LEGS, RigConfig};
use rigd::drivers::cia402::{Cia402Master, MasterConfig, MasterEvent, MasterPhase, PowerMode};
use rigd::hw::{CanFrame, Clock, MockClock, RigTime};
use rigd::mock::{LoggedFrame, MockCanBus, MockCanEndpoint, MockDriveConfig, MockDriveSet};

pub const MOCK: &str = include_str!("../../../rig-configs/mock-rig.toml");

/// Neutral leg length of the reference rig, m.
pub const NEUTRAL_M: f64 = 1.70;

pub fn rig_config(text: &str) -> RigConfig {
    RigConfig::from_toml_str("mock-rig.toml", text).unwrap()
}

pub struct Rig {
    pub clock: MockClock,
    pub bus: MockCanBus,
    pub master: Cia402Master<MockCanEndpoint>,
    pub drives: MockDriveSet,
    pub cfg: RigConfig,
    pub period_ns: u64,
    /// Every event popped so far, with the time of the tick that produced it.
    pub events: EventLog,
}

/// Changes one leg's (0-based) mock drive configuration.
pub type DriveEdit = Box<dyn Fn(usize, &mut MockDriveConfig)>;

pub struct RigBuilder {
    pub cfg: RigConfig,
    pub initial_lengths_m: [f64; LEGS],
    pub edit_drive: DriveEdit,
    pub edit_master: Box<dyn Fn(&mut MasterConfig)>,
}

impl RigBuilder {
    pub fn new() -> Self {
        Self {
            cfg: rig_config(MOCK),
            initial_lengths_m: [NEUTRAL_M; LEGS],
            edit_drive: Box::new(|_, _| {}),
            edit_master: Box::new(|_| {}),
        }
    }

    pub fn build(self) -> Rig {
        let bus = MockCanBus::new();
        bus.start_log();
        let endpoint = bus.endpoint("master");
        let mut mcfg = MasterConfig::from_rig(&self.cfg);
        (self.edit_master)(&mut mcfg);
        let master = Cia402Master::new(endpoint, mcfg).unwrap();
        let configs = std::array::from_fn(|i| {
            let mut d = MockDriveConfig::for_leg(
                &self.cfg.legs[i],
                &self.cfg.limits,
                &self.cfg.actuators,
                self.initial_lengths_m[i],
            );
            (self.edit_drive)(i, &mut d);
            d
        });
        let drives = MockDriveSet::new(&bus, configs);
        let period_ns = (1e9 / self.cfg.control_rate_hz).round() as u64;
        Rig {
            clock: MockClock::new(),
            bus,
            master,
            drives,
            cfg: self.cfg,
            period_ns,
            events: Vec::new(),
        }
    }
}

impl Rig {
    pub fn new() -> Self {
        RigBuilder::new().build()
    }

    pub fn now(&self) -> RigTime {
        self.clock.now()
    }

    /// One control period: master poll, targets, send; drives step; time advances.
    pub fn tick(&mut self, targets: Option<&[f64; LEGS]>) {
        let now = self.clock.now();
        master_cycle(&mut self.master, &mut self.events, now, targets);
        self.drives.step(now);
        self.clock.advance_nanos(self.period_ns);
    }

    /// Ticks until `done` or `max` ticks; returns the ticks taken.
    pub fn run_until(&mut self, max: usize, mut done: impl FnMut(&Rig) -> bool) -> usize {
        for n in 0..max {
            if done(self) {
                return n;
            }
            self.tick(None);
        }
        assert!(done(self), "condition not met within {max} ticks");
        max
    }

    pub fn start(&mut self) -> usize {
        let now = self.now();
        self.master.start(now);
        let n = self.run_until(1000, |r| r.master.phase() != MasterPhase::Starting);
        assert_eq!(
            self.master.phase(),
            MasterPhase::Started,
            "{:?}",
            self.events
        );
        n
    }

    pub fn enable(&mut self) -> usize {
        let now = self.now();
        self.master.enable(now).unwrap();
        let n = self.run_until(500, |r| {
            !matches!(r.master.mode(), PowerMode::Enabling { .. })
        });
        assert_eq!(self.master.mode(), PowerMode::Enabled, "{:?}", self.events);
        n
    }

    pub fn started_and_enabled() -> Self {
        let mut r = Self::new();
        r.start();
        r.enable();
        r
    }

    /// Moves every leg linearly from its latest target to `lengths` over `seconds` (the
    /// pose pipeline's rate limiting, simplified), then holds for `settle_ticks`.
    pub fn move_to(&mut self, lengths: &[f64; LEGS], seconds: f64, settle_ticks: usize) {
        let from: [f64; LEGS] = std::array::from_fn(|i| self.master.last_target_m(i));
        let n = (seconds * self.cfg.control_rate_hz).round() as usize;
        for k in 1..=n {
            let s = k as f64 / n as f64;
            let l: [f64; LEGS] = std::array::from_fn(|i| from[i] + (lengths[i] - from[i]) * s);
            self.tick(Some(&l));
        }
        for _ in 0..settle_ticks {
            self.tick(Some(lengths));
        }
    }

    /// Applies a drive fault now.
    pub fn inject(&mut self, leg: usize, injection: rigd::mock::DriveInjection) {
        let now = self.now();
        self.drives.drive_mut(leg).inject(injection, now);
    }

    pub fn has_event(&self, f: impl Fn(&MasterEvent) -> bool) -> bool {
        has_event(&self.events, f)
    }

    pub fn event_time(&self, f: impl Fn(&MasterEvent) -> bool) -> Option<RigTime> {
        event_time(&self.events, f)
    }

    /// The frames on the wire so far (log emptied).
    pub fn take_log(&self) -> Vec<LoggedFrame> {
        self.bus.take_log()
    }
}

/// Frames with `id`, in wire order.
pub fn with_id(log: &[LoggedFrame], id: u16) -> Vec<CanFrame> {
    log.iter()
        .filter(|l| l.frame.id() == id)
        .map(|l| l.frame)
        .collect()
}

/// Controlwords of the RPDO1 frames of `node`, consecutive repeats removed.
pub fn controlwords(log: &[LoggedFrame], node: u16) -> Vec<u16> {
    let mut out: Vec<u16> = Vec::new();
    for f in with_id(log, 0x200 + node) {
        let cw = u16::from_le_bytes([f.data()[0], f.data()[1]]);
        if out.last() != Some(&cw) {
            out.push(cw);
        }
    }
    out
}

/// Parses `candump`-like text `601 [8] 40 00 10 00 00 00 00 00` into a frame.
pub fn frame(text: &str) -> CanFrame {
    let mut parts = text.split_whitespace();
    let id = u16::from_str_radix(parts.next().unwrap(), 16).unwrap();
    let len: usize = parts
        .next()
        .unwrap()
        .trim_matches(['[', ']'])
        .parse()
        .unwrap();
    let data: Vec<u8> = parts.map(|b| u8::from_str_radix(b, 16).unwrap()).collect();
    assert_eq!(data.len(), len, "{text}");
    CanFrame::new(id, &data).unwrap()
}
