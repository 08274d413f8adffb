//! Test bench: the control loop on the CiA 402 master with six mock drives on the in-process
//! bus, stepped one control period at a time on a mock clock, with a boom "truth" (a second
//! suspension model driven by the mock platform's actual motion) feeding the IMU and LVDT
//! inputs. `tests/no_alloc/control.rs` and `benches/tick.rs` include this file too.

// Test helpers: a failed set-up step should stop the test right there.
#![allow(clippy::unwrap_used)]

use rigd::config::{LEGS, RigConfig};
use rigd::control::{
    ChannelSink, ChannelSinkReceiver, Command, CommandSender, ControlEvent, ControlLoop,
    ControlState, ManualSensors, PreparedRun, StatusSlot, TickReport, TickSnapshot, channel_sink,
    command_queue,
};
use rigd::drivers::cia402::{Cia402Master, LegScaling, MasterConfig};
use rigd::hw::{Clock, MockClock, RigTime};
use rigd::kinematics::{FkOptions, Hexapod, Pose};
use rigd::mock::{MockCanBus, MockCanEndpoint, MockDriveConfig, MockDriveSet};
use rigd::physics::{
    BoomState, Interpolation, PivotOffset, PlatformRollPlaneMotion, SuspensionModel,
    SuspensionParams, pivot_motion,
};

pub const MOCK: &str = include_str!("../../../rig-configs/mock-rig.toml");

pub fn rig_config() -> RigConfig {
    RigConfig::from_toml_str("mock-rig.toml", MOCK).unwrap()
}

pub type Loop = ControlLoop<Cia402Master<MockCanEndpoint>, ManualSensors, ChannelSink>;

/// The boom as the mock rig's physics: a suspension model driven by the platform's true
/// motion (FK of the mock drives' positions), held at a release state until released.
pub struct BoomTruth {
    pub model: SuspensionModel,
    pub hexapod: Hexapod,
    pub scaling: [LegScaling; LEGS],
    pub offset: PivotOffset,
    pub pose: Pose,
    pub prev_pose: Option<Pose>,
    pub period_s: f64,
    /// Held here until a release is requested.
    pub hold: Option<BoomState>,
}

impl BoomTruth {
    pub fn new(cfg: &RigConfig, params: SuspensionParams) -> Self {
        let period_s = cfg.control_period_s();
        Self {
            model: SuspensionModel::new(params, period_s, Interpolation::Quadratic).unwrap(),
            hexapod: Hexapod::from_config(cfg),
            scaling: std::array::from_fn(|i| {
                LegScaling::new(&cfg.legs[i], cfg.limits.leg_min_length_m)
            }),
            offset: PivotOffset::from_config(&cfg.suspension),
            pose: Pose::from_array(cfg.park_pose),
            prev_pose: None,
            period_s,
            hold: None,
        }
    }

    /// Advances by one period with the drives' true positions; returns (θ, u).
    pub fn step(&mut self, drives: &MockDriveSet) -> (f64, f64) {
        let lengths: [f64; LEGS] = std::array::from_fn(|i| {
            self.scaling[i].length_m_from_counts(drives.drive(i).position_counts())
        });
        if let Ok(s) = self
            .hexapod
            .forward(&lengths, &self.pose, &FkOptions::REFERENCE)
        {
            self.pose = s.pose;
        }
        let prev = self.prev_pose.unwrap_or(self.pose);
        let rate = Pose::from_array(std::array::from_fn(|k| {
            (self.pose.to_array()[k] - prev.to_array()[k]) / self.period_s
        }));
        self.prev_pose = Some(self.pose);
        if let Some(h) = self.hold {
            return (h.theta_rad, h.displacement_m(self.model.params()));
        }
        let m = PlatformRollPlaneMotion::from_pose(&self.pose, &rate);
        let out = self
            .model
            .step(&pivot_motion(&self.offset, &m).to_input())
            .unwrap();
        (out.roll_rad, out.disp_m)
    }

    /// The release: the boom starts moving freely from the held state.
    pub fn release(&mut self) {
        if let Some(h) = self.hold.take() {
            self.model.reset(h);
        }
    }
}

/// What the sensor feeder does.
#[derive(Debug, Clone, Copy)]
pub struct Feed {
    pub imu_on: bool,
    pub lvdt_on: bool,
    pub imu_valid: bool,
    pub lvdt_valid: bool,
    /// Added to the truth's roll (rad) and displacement (m).
    pub roll_offset_rad: f64,
    pub disp_offset_m: f64,
    pub imu_period_ns: u64,
    pub lvdt_period_ns: u64,
    /// A least-significant dither (±1e-15) on each sample, alternating: a live sensor's
    /// value never stands exactly still (noise), the bench's truth does while the boom is
    /// held, and the supervisor would read that as a frozen sensor (SAF-010 / SAF-012).
    pub dither: bool,
}

impl Default for Feed {
    fn default() -> Self {
        Self {
            imu_on: true,
            lvdt_on: true,
            imu_valid: true,
            lvdt_valid: true,
            roll_offset_rad: 0.0,
            disp_offset_m: 0.0,
            imu_period_ns: 5_000_000,
            lvdt_period_ns: 4_000_000,
            dither: true,
        }
    }
}

pub struct Bench {
    pub cfg: RigConfig,
    pub clock: MockClock,
    pub bus: MockCanBus,
    pub drives: MockDriveSet,
    pub cl: Loop,
    pub records: ChannelSinkReceiver,
    pub commands: CommandSender,
    pub status: StatusSlot,
    pub truth: BoomTruth,
    pub feed: Feed,
    pub last_imu: Option<RigTime>,
    pub last_lvdt: Option<RigTime>,
    pub reports: Vec<TickReport>,
    pub events: Vec<ControlEvent>,
    pub ticks: Vec<TickSnapshot>,
    pub keep_ticks: bool,
    /// The loop's e-stop switch (what the daemon's API presses).
    pub estop: rigd::control::EStopSwitch,
    next_id: u64,
}

/// Changes one leg's (0-based) mock drive configuration.
pub type DriveEdit = Box<dyn Fn(usize, &mut MockDriveConfig)>;

pub struct BenchBuilder {
    pub cfg: RigConfig,
    pub initial_lengths_m: Option<[f64; LEGS]>,
    pub edit_drive: DriveEdit,
    pub truth_params: SuspensionParams,
}

impl BenchBuilder {
    pub fn new() -> Self {
        Self {
            cfg: rig_config(),
            initial_lengths_m: None,
            edit_drive: Box::new(|_, _| {}),
            // The truth has the optimum set, the loop's model the config's initial set.
            truth_params: SuspensionParams::optimum(),
        }
    }

    pub fn build(self) -> Bench {
        let cfg = self.cfg;
        let hexapod = Hexapod::from_config(&cfg);
        let park = hexapod.inverse(&Pose::from_array(cfg.park_pose));
        let initial = self.initial_lengths_m.unwrap_or(park);
        let bus = MockCanBus::new();
        let master =
            Cia402Master::new(bus.endpoint("master"), MasterConfig::from_rig(&cfg)).unwrap();
        let configs = std::array::from_fn(|i| {
            let mut d =
                MockDriveConfig::for_leg(&cfg.legs[i], &cfg.limits, &cfg.actuators, initial[i]);
            (self.edit_drive)(i, &mut d);
            d
        });
        let drives = MockDriveSet::new(&bus, configs);
        let (sink, records) = channel_sink(1 << 16, 4096);
        let (commands, rx) = command_queue(8);
        let status = StatusSlot::new();
        let estop = rigd::control::EStopSwitch::new();
        let cl = ControlLoop::new(&cfg, master, ManualSensors::new(), sink, rx, status.clone())
            .unwrap()
            .with_estop_switch(estop.clone());
        let truth = BoomTruth::new(&cfg, self.truth_params);
        Bench {
            cfg,
            clock: MockClock::new(),
            bus,
            drives,
            cl,
            records,
            commands,
            status,
            truth,
            feed: Feed::default(),
            last_imu: None,
            last_lvdt: None,
            reports: Vec::new(),
            events: Vec::new(),
            ticks: Vec::new(),
            keep_ticks: false,
            estop,
            next_id: 1,
        }
    }
}

impl Bench {
    pub fn new() -> Self {
        BenchBuilder::new().build()
    }

    /// A bench booted to Parked with live sensors.
    pub fn parked() -> Self {
        let mut b = Self::new();
        b.boot();
        b
    }

    pub fn now(&self) -> RigTime {
        self.clock.now()
    }

    pub fn state(&self) -> ControlState {
        self.cl.state()
    }

    /// Steps `n` ticks: tick, drives, truth and sensor feed, records drained.
    pub fn step(&mut self, n: usize) {
        let Bench {
            cl,
            clock,
            drives,
            truth,
            feed,
            last_imu,
            last_lvdt,
            reports,
            ..
        } = self;
        cl.step_ticks(clock, n, |cl, r| {
            drives.step(r.time);
            if r.release.is_some() {
                truth.release();
            }
            let (roll, disp) = truth.step(drives);
            let now = r.time;
            let due = |last: &Option<RigTime>, p: u64| last.is_none_or(|l| now.nanos_since(l) >= p);
            let s = cl.sensors_mut();
            // ±1e-15 by the parity of the sample's period count: one sign, then the other.
            let dither = |period_ns: u64| match (feed.dither, (now.as_nanos() / period_ns) % 2) {
                (false, _) => 0.0,
                (true, 0) => 1e-15,
                (true, _) => -1e-15,
            };
            if feed.imu_on && due(last_imu, feed.imu_period_ns) {
                s.set_imu_roll(
                    roll + feed.roll_offset_rad + dither(feed.imu_period_ns),
                    now,
                );
                if let Some(i) = &mut s.imu {
                    i.valid = feed.imu_valid;
                }
                *last_imu = Some(now);
            }
            if feed.lvdt_on && due(last_lvdt, feed.lvdt_period_ns) {
                s.set_lvdt(disp + feed.disp_offset_m + dither(feed.lvdt_period_ns), now);
                if let Some(l) = &mut s.lvdt {
                    l.valid = feed.lvdt_valid;
                }
                *last_lvdt = Some(now);
            }
            reports.push(*r);
        });
        self.drain();
    }

    pub fn drain(&mut self) {
        while let Ok(e) = self.records.events.try_recv() {
            self.events.push(e);
        }
        while let Ok(t) = self.records.ticks.try_recv() {
            if self.keep_ticks {
                self.ticks.push(t);
            }
        }
    }

    /// Steps until `done` (checked after every tick) or `max` ticks; returns the ticks taken.
    pub fn until(&mut self, max: usize, mut done: impl FnMut(&Bench) -> bool) -> usize {
        for n in 0..max {
            if done(self) {
                return n;
            }
            self.step(1);
        }
        assert!(
            done(self),
            "condition not met within {max} ticks; state {:?} phase {:?} fault {:?}",
            self.cl.state(),
            self.reports.last().map(|r| r.phase),
            self.cl.fault()
        );
        max
    }

    pub fn until_state(&mut self, max: usize, s: ControlState) -> usize {
        self.until(max, |b| b.state() == s)
    }

    pub fn boot(&mut self) {
        self.until_state(2000, ControlState::Parked);
        // Let sensors and feedback settle.
        self.step(20);
    }

    pub fn send(&mut self, c: Command) -> u64 {
        let id = self.next_id;
        self.next_id += 1;
        self.commands.send(id, c).unwrap();
        id
    }

    pub fn start(&mut self, run: PreparedRun) -> u64 {
        self.send(Command::StartRun(Box::new(run)))
    }

    /// A faded sine run: heave and roll at `f_hz` for `seconds`.
    pub fn sine_run(&self, seconds: f64, f_hz: f64, heave_m: f64, roll_rad: f64) -> PreparedRun {
        let dt = self.cfg.control_period_s();
        let n = (seconds / dt) as usize;
        let w = 2.0 * std::f64::consts::PI * f_hz;
        let poses = (0..n)
            .map(|k| {
                let t = k as f64 * dt;
                Pose {
                    heave_m: heave_m * (w * t).sin(),
                    roll_rad: roll_rad * (w * t).sin(),
                    ..Pose::NEUTRAL
                }
            })
            .collect();
        PreparedRun::signal(self.cl.run_rig(), poses, (seconds / 4.0).min(1.5)).unwrap()
    }

    /// Engages `run` and steps until Running.
    pub fn run_to_running(&mut self, run: PreparedRun) {
        self.start(run);
        self.until_state(6000, ControlState::Running);
    }

    pub fn outcome_of(&self, id: u64) -> Option<rigd::control::CommandOutcome> {
        self.events.iter().find_map(|e| match e {
            ControlEvent::Command { id: i, outcome, .. } if *i == id => Some(*outcome),
            _ => None,
        })
    }

    pub fn states(&self) -> Vec<ControlState> {
        let mut out = vec![ControlState::Initialising];
        for e in &self.events {
            if let ControlEvent::StateChanged { to, .. } = e {
                out.push(*to);
            }
        }
        out
    }

    /// The reason of every state change, in order.
    pub fn transitions(&self) -> Vec<rigd::control::Transition> {
        self.events
            .iter()
            .filter_map(|e| match e {
                ControlEvent::StateChanged { reason, .. } => Some(*reason),
                _ => None,
            })
            .collect()
    }

    /// Leg lengths of the mock drives, m.
    pub fn drive_lengths(&self) -> [f64; LEGS] {
        std::array::from_fn(|i| {
            self.truth.scaling[i].length_m_from_counts(self.drives.drive(i).position_counts())
        })
    }

    pub fn park_lengths(&self) -> [f64; LEGS] {
        Hexapod::from_config(&self.cfg).inverse(&Pose::from_array(self.cfg.park_pose))
    }
}
