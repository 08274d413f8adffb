//! The mock rig: what `rigd` runs against in CI instead of hardware. It fakes the
//! protocols, not the API — the daemon's real CiA 402 master, sbgECom reader and Modbus
//! reader talk to it unchanged.
//!
//! * **CAN**: six [`MockDrive`]s on a [`MockCanBus`]; the daemon takes the bus endpoint made
//!   for it ([`MockRig::take_can_endpoint`]) and runs its [`crate::drivers::cia402::Cia402Master`]
//!   on it.
//! * **Platform truth**: the pose the simulated legs hold, by forward kinematics of their
//!   lengths ([`SimulatedPlatform`]).
//! * **Boom truth**: a pendulum-suspension simulation with its own parameters and pivot
//!   friction, driven by the platform truth's motion at the pivot
//!   (`suspension.pivot_in_platform_m`, [`SimulatedBoom`]).
//! * **Sensors**: what the IMU on the boom and the LVDT on the rod would measure
//!   ([`SensorTruth`]), kept in a short history and published, delayed by each sensor's
//!   latency, into latest-value slots that feed the IMU emulator (sbgECom) and the DAQ
//!   emulator (Modbus RTU) on pseudo-terminals ([`MockRig::start_sensors`]). The daemon's
//!   real readers open their stable paths ([`MockSensorPorts`]).
//! * **Faults**: one schedule for drive, bus and sensor faults ([`MockFault`]); what the
//!   driver layer reports for each is tabled in `src/mock/FAULTS.md`.
//!
//! # Stepping
//!
//! Time is injected. [`MockRig::step`] advances everything to `now`: due faults, the
//! drives (which answer the frames the master sent), the platform and boom truth, and the
//! sensor truth. Call it once per control period after the master's `send_cycle`, on the
//! same thread, so a test can run the rig faster than real time:
//!
//! ```text
//! master.poll(now); master.write_targets(..); master.send_cycle(now); rig.step(now);
//! ```
//!
//! `step` allocates nothing (drive frame logging off, no master protocol violation);
//! applying a due sensor fault hands it to the emulator task (a short lock and a queue
//! push).

mod fault;
mod lockstep;
mod options;
mod sensors;
mod truth;

pub use fault::{CanNode, MockFault};
pub use lockstep::{LockstepOutputs, LockstepStats};
pub use options::MockRigOptions;
pub use sensors::{MockSensorPorts, TRUTH_WORDS, boom_truth};
pub use truth::{
    ACCEL_GRAVITY_M_PER_S2, HISTORY_LEN, SensorTruth, TruthBuilder, TruthHistory, boom_centre,
};

use std::path::PathBuf;

use tokio::runtime::Handle;

use crate::config::{ImuSensor, LEGS, LvdtSensor, RigConfig};
use crate::drivers::link::TimeSource;
use crate::hw::RigTime;
use crate::mock::daq_emulator::DaqEmulatorStats;
use crate::mock::imu_emulator::{EmulatorError, ImuEmulatorStats};
use crate::physics::{
    BoomState, MountInput, PhysicsError, PivotMotion, PlatformRollPlaneMotion, heave_release_state,
    pivot_motion, roll_release_state,
};

use super::boom::SimulatedBoom;
use super::can_bus::{EndpointId, MockCanBus, MockCanEndpoint};
use super::drive::{DriveInjection, MockDrive, MockDriveConfig};
use super::drives::MockDriveSet;
use super::platform::SimulatedPlatform;
use sensors::{Sensors, TruthFeed};

/// Faults that can wait in the schedule without it growing (more still work, with an
/// allocation when scheduled).
pub const SCHEDULE_CAPACITY: usize = 64;

/// Why the mock rig refused something.
#[derive(Debug, thiserror::Error)]
pub enum MockRigError {
    /// The boom truth's parameters or a release state are unusable.
    #[error("mock rig: {0}")]
    Physics(#[from] PhysicsError),
    /// An option set in code is out of range.
    #[error("mock rig option `{name}` = {value} {reason}")]
    InvalidOption {
        /// Option name.
        name: &'static str,
        /// The value.
        value: f64,
        /// Why it was refused.
        reason: &'static str,
    },
    /// A fault names a leg that does not exist.
    #[error("mock rig: leg index {leg} does not exist (0..=5)")]
    NoSuchLeg {
        /// The index given.
        leg: usize,
    },
    /// A sensor fault was injected before [`MockRig::start_sensors`].
    #[error("mock rig: sensor fault {fault:?} needs the emulators (start_sensors first)")]
    SensorsNotStarted {
        /// The fault.
        fault: MockFault,
    },
    /// The sensors run already, the other way (lock-step or on pseudo-terminals).
    #[error("mock rig: the sensors are started already")]
    SensorsStarted,
    /// The folder for the sensor links could not be made.
    #[error("mock rig: cannot create the sensor link folder {}: {reason}", dir.display())]
    SensorDir {
        /// The folder.
        dir: PathBuf,
        /// The operating system's reason.
        reason: String,
    },
    /// An emulator could not start (pseudo-terminal).
    #[error("mock rig: {0}")]
    Emulator(#[from] EmulatorError),
}

/// A boom release (suspension-model.md section 8.1): the boom is put into the release
/// initial state and left to respond freely.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BoomRelease {
    /// Tilted to `roll_rad` (left side up positive) and let go; the slide starts at its
    /// along-rod equilibrium with the roll held.
    Roll {
        /// Initial boom roll θ0, rad.
        roll_rad: f64,
    },
    /// Raised `lift_m` up the rod and let go, level.
    Lift {
        /// Initial lift, m (0.05 for the paper's 50 mm test).
        lift_m: f64,
    },
}

/// A snapshot of everything the rig simulates, at the time of the last step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigTruth {
    /// Time of the last step.
    pub time: RigTime,
    /// Platform pose the legs hold.
    pub pose: crate::kinematics::Pose,
    /// Its componentwise rate.
    pub pose_rate: crate::kinematics::Pose,
    /// Leg lengths, m.
    pub leg_lengths_m: [f64; LEGS],
    /// Motion of the pivot O and support frame.
    pub pivot: PivotMotion,
    /// The boom (θ, s and their rates).
    pub boom: BoomState,
    /// Boom-centre displacement u = s0 − s, m.
    pub boom_disp_m: f64,
    /// What error-free sensors would read now.
    pub sensors: SensorTruth,
}

/// The mock rig.
#[derive(Debug)]
pub struct MockRig {
    options: MockRigOptions,
    bus: MockCanBus,
    master_endpoint: Option<MockCanEndpoint>,
    master_endpoint_id: EndpointId,
    drives: MockDriveSet,
    platform: SimulatedPlatform,
    boom: SimulatedBoom,
    pivot: PivotMotion,
    truth_builder: TruthBuilder,
    history: TruthHistory,
    schedule: Vec<(RigTime, MockFault)>,
    now: RigTime,
    stepped: bool,
    faults_applied: u64,
    sensor_faults_skipped: u64,
    boom_step_failures: u64,
    imu_sensor: ImuSensor,
    lvdt_sensor: LvdtSensor,
    feed: TruthFeed,
    sensors: Option<Sensors>,
    lockstep: Option<lockstep::Lockstep>,
}

impl MockRig {
    /// The rig `cfg` describes, simulated as its `[mock]` section says.
    pub fn from_config(cfg: &RigConfig) -> Result<Self, MockRigError> {
        Self::new(cfg, MockRigOptions::from_config(cfg)?)
    }

    /// The rig `cfg` describes, simulated with `options`. Powers on at time zero: drives
    /// boot (boot-up after their boot delay), platform at `options.initial_pose`, boom at
    /// rest in equilibrium.
    pub fn new(cfg: &RigConfig, options: MockRigOptions) -> Result<Self, MockRigError> {
        options.validate()?;
        let bus = MockCanBus::new();
        let master_endpoint = bus.endpoint("master");
        let master_endpoint_id = master_endpoint.id();
        let platform = SimulatedPlatform::new(cfg, options.initial_pose);
        let lengths = *platform.leg_lengths_m();
        let configs = std::array::from_fn(|i| {
            let mut d =
                MockDriveConfig::for_leg(&cfg.legs[i], &cfg.limits, &cfg.actuators, lengths[i]);
            d.natural_frequency_hz = options.drive_natural_frequency_hz;
            d.damping_ratio = options.drive_damping_ratio;
            d.velocity_feedforward = options.drive_velocity_feedforward;
            d
        });
        let drives = MockDriveSet::new(&bus, configs);
        let boom = SimulatedBoom::new(
            options.boom_params,
            options.pivot_friction,
            options.physics_max_substep_s,
        )?;
        Ok(Self {
            bus,
            master_endpoint: Some(master_endpoint),
            master_endpoint_id,
            drives,
            platform,
            boom,
            pivot: PivotMotion::default(),
            truth_builder: TruthBuilder::default(),
            history: TruthHistory::new(),
            schedule: Vec::with_capacity(SCHEDULE_CAPACITY),
            now: RigTime::ZERO,
            stepped: false,
            faults_applied: 0,
            sensor_faults_skipped: 0,
            boom_step_failures: 0,
            imu_sensor: cfg.imu.clone(),
            lvdt_sensor: cfg.lvdt.clone(),
            feed: TruthFeed::new(&cfg.lvdt, &options),
            sensors: None,
            lockstep: None,
            options,
        })
    }

    /// The bus endpoint made for the daemon's CiA 402 master (named "master"); handed out
    /// once, `None` afterwards. [`CanNode::Master`] faults act on it.
    pub fn take_can_endpoint(&mut self) -> Option<MockCanEndpoint> {
        self.master_endpoint.take()
    }

    /// The bus, e.g. to attach a monitor endpoint or to start the frame log.
    pub fn can_bus(&self) -> &MockCanBus {
        &self.bus
    }

    /// Advances the rig to `now` (not before the previous step): applies due faults, steps
    /// the drives, then the platform and boom truth and the sensor truth. Allocation-free.
    pub fn step(&mut self, now: RigTime) {
        let now = now.max(self.now);
        let dt_s = now.nanos_since(self.now) as f64 * 1e-9;
        self.apply_due(now);
        self.drives.step(now);
        // An FK failure keeps the previous pose (counted by the platform).
        let _ = self.platform.update_from_drives(self.drives.drives());
        let motion =
            PlatformRollPlaneMotion::from_pose(self.platform.pose(), self.platform.pose_rate());
        self.pivot = pivot_motion(&self.options.pivot_in_platform, &motion);
        let input = self.pivot.to_input();
        if self.stepped {
            if self.boom.advance(dt_s, &input).is_err() {
                self.boom_step_failures += 1;
            }
        } else {
            self.boom.set_input(input);
            self.stepped = true;
        }
        self.now = now;
        let sample = self.truth_builder.sample(
            now,
            self.platform.pose(),
            self.platform.pose_rate(),
            &self.pivot,
            &self.boom.boom_state(),
            self.boom.params(),
        );
        self.history.push(sample);
        let imu = self.sensor_truth_delayed(self.options.imu.latency_s);
        let lvdt = self.sensor_truth_delayed(self.options.lvdt.latency_s);
        self.feed.publish(&imu, &lvdt, now.as_nanos());
        if let Some(sensors) = &mut self.lockstep {
            sensors.step(now.as_nanos(), &self.history, &self.feed);
        }
    }

    /// Runs the IMU and the DAQ in lock-step with [`Self::step`] on rig time, through
    /// simulated serial lines into the real decoders (`lockstep` module), instead of on
    /// pseudo-terminals; returns the readers' slots. Not with [`Self::start_sensors`].
    pub fn start_lockstep_sensors(&mut self) -> Result<LockstepOutputs, MockRigError> {
        if self.sensors.is_some() || self.lockstep.is_some() {
            return Err(MockRigError::SensorsStarted);
        }
        let (sensors, outputs) =
            lockstep::Lockstep::new(&self.imu_sensor, &self.lvdt_sensor, &self.options)?;
        self.lockstep = Some(sensors);
        Ok(outputs)
    }

    /// The lock-step sensors' counters, once started.
    pub fn lockstep_stats(&self) -> Option<LockstepStats> {
        self.lockstep.as_ref().map(lockstep::Lockstep::stats)
    }

    /// Starts the IMU and DAQ emulators on `runtime`, stamping with `time` (the rig clock),
    /// and returns where the readers open them. Calling it again returns the same ports.
    pub fn start_sensors(
        &mut self,
        runtime: &Handle,
        time: TimeSource,
    ) -> Result<MockSensorPorts, MockRigError> {
        if let Some(s) = &self.sensors {
            return Ok(s.ports.clone());
        }
        if self.lockstep.is_some() {
            return Err(MockRigError::SensorsStarted);
        }
        let s = Sensors::start(
            runtime,
            time,
            &self.feed,
            &self.imu_sensor,
            &self.lvdt_sensor,
            &self.options,
        )?;
        let ports = s.ports.clone();
        self.sensors = Some(s);
        Ok(ports)
    }

    /// Stops the emulators: their pseudo-terminals close and the link folder (if the rig
    /// made it) is removed. Dropping the rig does the same without waiting.
    pub async fn stop_sensors(&mut self) {
        if let Some(s) = self.sensors.take() {
            s.stop().await;
        }
    }

    /// Where the emulated sensors are, once started.
    pub fn sensor_ports(&self) -> Option<&MockSensorPorts> {
        self.sensors.as_ref().map(|s| &s.ports)
    }

    /// The IMU emulator's counters (frames sent, corrupted, garbage bytes, plugs …).
    pub fn imu_emulator_stats(&self) -> Option<ImuEmulatorStats> {
        match &self.lockstep {
            Some(l) => Some(l.stats().imu),
            None => self.sensors.as_ref().map(Sensors::imu_stats),
        }
    }

    /// The DAQ emulator's counters (requests, replies, exceptions, unanswered …).
    pub fn daq_emulator_stats(&self) -> Option<DaqEmulatorStats> {
        match &self.lockstep {
            Some(l) => Some(l.stats().daq),
            None => self.sensors.as_ref().map(Sensors::daq_stats),
        }
    }

    /// The LVDT voltage the DAQ emulator serves now (before its noise), V.
    pub fn lvdt_volts(&self) -> Option<f64> {
        self.feed.published_volts()
    }

    /// The LVDT voltage for a boom-centre displacement (inverse of the calibration), V.
    pub fn lvdt_volts_for_disp_m(&self, disp_m: f64) -> f64 {
        self.feed.volts_for_disp_m(disp_m)
    }

    /// Scheduled sensor faults that came due while the emulators were not running.
    pub fn sensor_faults_skipped(&self) -> u64 {
        self.sensor_faults_skipped
    }

    /// Switches `fault` now (at the time of the last step).
    pub fn inject(&mut self, fault: MockFault) -> Result<(), MockRigError> {
        fault.check()?;
        if (fault.is_imu() || fault.is_daq()) && self.sensors.is_none() && self.lockstep.is_none() {
            return Err(MockRigError::SensorsNotStarted { fault });
        }
        self.apply(fault, self.now);
        Ok(())
    }

    /// Switches `fault` at the first step at or after `at`. Faults due at the same step
    /// apply in the order they were scheduled.
    pub fn schedule(&mut self, at: RigTime, fault: MockFault) -> Result<(), MockRigError> {
        fault.check()?;
        // Kept sorted by time (stable for equal times), so due faults pop from the front.
        let pos = self.schedule.partition_point(|(t, _)| *t <= at);
        self.schedule.insert(pos, (at, fault));
        Ok(())
    }

    /// Faults scheduled and not yet due.
    pub fn pending_faults(&self) -> &[(RigTime, MockFault)] {
        &self.schedule
    }

    /// Faults applied so far.
    pub fn faults_applied(&self) -> u64 {
        self.faults_applied
    }

    fn apply_due(&mut self, now: RigTime) {
        while self.schedule.first().is_some_and(|(t, _)| *t <= now) {
            let (_, fault) = self.schedule.remove(0);
            self.apply(fault, now);
        }
    }

    fn apply(&mut self, fault: MockFault, now: RigTime) {
        self.faults_applied += 1;
        let drive = |leg, injection| super::Injection::Drive {
            leg,
            fault: injection,
        };
        match fault {
            MockFault::DriveFault { leg, code } => self
                .drives
                .apply(drive(leg, DriveInjection::Fault { code }), now),
            MockFault::DriveSilent { leg } => {
                self.drives.apply(drive(leg, DriveInjection::Silent), now);
            }
            MockFault::DriveResume { leg } => {
                self.drives.apply(drive(leg, DriveInjection::Resume), now);
            }
            MockFault::Drive { leg, injection } => self.drives.apply(drive(leg, injection), now),
            MockFault::CanBusOff { node } => self.bus.inject_bus_off(self.endpoint_of(node)),
            MockFault::CanBusRecover { node } => self.bus.recover(self.endpoint_of(node)),
            _ => self.apply_sensor_fault(fault),
        }
    }

    fn endpoint_of(&self, node: CanNode) -> EndpointId {
        match node {
            CanNode::Master => self.master_endpoint_id,
            CanNode::Drive(leg) => self.drives.drive(leg).endpoint_id(),
        }
    }

    fn apply_sensor_fault(&mut self, fault: MockFault) {
        let applied = match &mut self.lockstep {
            Some(l) => l.apply(fault),
            None => self.sensors.as_ref().is_some_and(|s| s.apply(fault)),
        };
        if !applied {
            self.faults_applied -= 1;
            self.sensor_faults_skipped += 1;
        }
    }

    /// Releases the boom from the initial state of `release` (section 8.1), so its free
    /// response follows; returns that state. Meant for a platform at rest (the doc's
    /// support frame fixed and level).
    pub fn release(&mut self, release: BoomRelease) -> Result<BoomState, MockRigError> {
        let p = self.boom.params();
        let state = match release {
            BoomRelease::Roll { roll_rad } => roll_release_state(p, roll_rad)?,
            BoomRelease::Lift { lift_m } => heave_release_state(p, lift_m)?,
        };
        self.boom.reset(state);
        Ok(state)
    }

    /// Time of the last step.
    pub fn now(&self) -> RigTime {
        self.now
    }

    /// The options the rig runs with.
    pub fn options(&self) -> &MockRigOptions {
        &self.options
    }

    /// A snapshot of the truth at the last step.
    pub fn truth(&self) -> RigTruth {
        let boom = self.boom.boom_state();
        RigTruth {
            time: self.now,
            pose: *self.platform.pose(),
            pose_rate: *self.platform.pose_rate(),
            leg_lengths_m: *self.platform.leg_lengths_m(),
            pivot: self.pivot,
            boom,
            boom_disp_m: boom.displacement_m(self.boom.params()),
            sensors: self.sensor_truth(),
        }
    }

    /// What error-free sensors read at the last step.
    pub fn sensor_truth(&self) -> SensorTruth {
        self.history.latest().copied().unwrap_or_default()
    }

    /// The sensor truth at `t_ns` of the injected clock: the newest step not later (the
    /// oldest kept if the history does not reach back that far).
    pub fn sensor_truth_at(&self, t_ns: u64) -> SensorTruth {
        self.history.at_or_before(t_ns).copied().unwrap_or_default()
    }

    /// The sensor truth of `latency_s` before the last step (the oldest kept if the history
    /// is shorter).
    pub fn sensor_truth_delayed(&self, latency_s: f64) -> SensorTruth {
        let delay_ns = (latency_s.max(0.0) * 1e9) as u64;
        self.history
            .at_or_before(self.now.as_nanos().saturating_sub(delay_ns))
            .copied()
            .unwrap_or_default()
    }

    /// The simulated platform (pose, rate, leg lengths, FK failures).
    pub fn platform(&self) -> &SimulatedPlatform {
        &self.platform
    }

    /// The simulated boom (state, parameters, friction).
    pub fn boom(&self) -> &SimulatedBoom {
        &self.boom
    }

    /// Mount input the boom truth was last driven with.
    pub fn mount_input(&self) -> &MountInput {
        self.boom.input()
    }

    /// Boom steps refused (non-finite input or divergence); the boom was held each time.
    pub fn boom_step_failures(&self) -> u64 {
        self.boom_step_failures
    }

    /// The six drives.
    pub fn drives(&self) -> &MockDriveSet {
        &self.drives
    }

    /// The six drives, mutably (e.g. to inspect or re-configure one in a test).
    pub fn drives_mut(&mut self) -> &mut MockDriveSet {
        &mut self.drives
    }

    /// The drive of leg `leg` (0-based; out of range gives leg 6).
    pub fn drive(&self, leg: usize) -> &MockDrive {
        self.drives.drive(leg)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rig_can_move_to_the_control_thread() {
        fn send<T: Send>() {}
        send::<MockRig>();
        send::<MockFault>();
    }

    #[test]
    fn faults_due_together_apply_in_schedule_order() {
        let cfg = RigConfig::from_toml_str("mock", include_str!("../../rig-configs/mock-rig.toml"))
            .unwrap();
        let mut rig = MockRig::from_config(&cfg).unwrap();
        let t = RigTime::from_millis(10);
        let off = MockFault::DriveSilent { leg: 0 };
        let on = MockFault::DriveResume { leg: 0 };
        rig.schedule(RigTime::from_millis(20), off).unwrap();
        rig.schedule(t, off).unwrap();
        rig.schedule(t, on).unwrap();
        assert_eq!(rig.pending_faults()[0], (t, off));
        assert_eq!(rig.pending_faults()[1], (t, on));
        rig.step(t);
        // Silent then resumed at 10 ms: the drive talks; the 20 ms one is still pending.
        assert_eq!(rig.faults_applied(), 2);
        // Its boot-up (due at 5 ms) went out: resumed after silenced, not the other way.
        assert_eq!(rig.drive(0).frames_suppressed(), 0);
        assert!(rig.drive(0).nmt_state().is_some());
        assert_eq!(rig.pending_faults(), &[(RigTime::from_millis(20), off)]);
        rig.step(RigTime::from_millis(30));
        assert_eq!(rig.faults_applied(), 3);
        assert!(rig.pending_faults().is_empty());
    }
}
