//! The IMU emulator: an Ellipse-D seen through its serial port. It opens a pseudo-terminal
//! pair, exposes the slave path, and writes real sbgECom frames built with the library's
//! encoder from a truth source (boom attitude, rates and heave as a function of time):
//! EKF_EULER, IMU_SHORT or IMU_DATA, SHIP_MOTION and STATUS at configurable rates, with
//! seeded Gaussian noise, constant biases and a latency, mapped into the sensor's frame by
//! the same mounting the reader undoes.
//!
//! Faults, each switched now ([`ImuEmulator::inject`]) or at a time of the injected clock
//! ([`ImuEmulator::schedule`]), are applied at the start of the next main-loop cycle:
//! unplug (the pair is closed and its device node disappears) and replug (a new pair, the
//! managed symlink re-pointed at it), garbage bursts and CRC-corrupted frames at a rate,
//! the invalid-attitude flag, and a stuck sensor (fresh time stamps, frozen values).
//!
//! Like a UART with nobody listening, the emulator never waits for the reader: bytes that
//! do not fit into the pseudo-terminal's buffer are dropped and counted.

use std::collections::VecDeque;
use std::path::PathBuf;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Duration;

use tokio::runtime::Handle;
use tokio::sync::watch;
use tokio::task::JoinHandle;

use super::cycle_schedule::CycleSchedule;
use super::pty::PtyPort;
use super::rng::NoiseRng;
use crate::config::ImuMounting;
use crate::drivers::link::TimeSource;
use crate::drivers::sbg::mounting::Mounting;
use crate::drivers::sbg::status::{
    AidingStatus, ComStatus, ComStatus2, GeneralStatus, ImuStatus, ShipMotionStatus, SolutionStatus,
};
use crate::drivers::sbg::{EkfEuler, ImuData, ImuShort, Log, ShipMotion, Status, encode};

/// Main-loop cycles caught up at once after the task fell behind (a stall, or a clock
/// jump): 50 ms at 200 Hz; older ones are skipped, as a timer skips missed ticks.
const MAX_CYCLES_BEHIND: u64 = 10;

/// Standard gravity, m/s².
pub const STANDARD_GRAVITY_M_PER_S2: f64 = 9.806_65;

/// What the emulated IMU measures at one instant, in the boom frame (x forward, y left,
/// z up).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoomTruth {
    /// Boom roll, pitch, yaw, rad.
    pub attitude_rad: [f64; 3],
    /// Angular rate about boom x, y, z, rad/s.
    pub rate_rad_per_s: [f64; 3],
    /// Specific force along boom x, y, z, m/s² (+g on z at rest).
    pub accel_m_per_s2: [f64; 3],
    /// Heave of the monitoring point, m, up.
    pub heave_up_m: f64,
    /// Vertical velocity, m/s, up.
    pub heave_velocity_up_m_per_s: f64,
    /// Vertical acceleration, m/s², up.
    pub heave_accel_up_m_per_s2: f64,
}

impl BoomTruth {
    /// Level and at rest.
    pub const AT_REST: Self = Self {
        attitude_rad: [0.0; 3],
        rate_rad_per_s: [0.0; 3],
        accel_m_per_s2: [0.0, 0.0, STANDARD_GRAVITY_M_PER_S2],
        heave_up_m: 0.0,
        heave_velocity_up_m_per_s: 0.0,
        heave_accel_up_m_per_s2: 0.0,
    };
}

/// The truth source: boom motion at a time of the injected clock, ns.
pub type TruthFn<T> = Arc<dyn Fn(u64) -> T + Send + Sync>;

/// Which IMU log carries the rates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ImuRateLog {
    /// IMU_SHORT (id 44), the current log.
    ImuShort,
    /// IMU_DATA (id 3), deprecated but still output by many setups.
    ImuData,
}

/// Noise standard deviations (1σ), added independently per sample and axis.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ImuNoise {
    /// On each attitude angle, rad.
    pub attitude_std_rad: f64,
    /// On each gyro axis, rad/s.
    pub gyro_std_rad_per_s: f64,
    /// On each accelerometer axis, m/s².
    pub accel_std_m_per_s2: f64,
    /// On heave, m.
    pub heave_std_m: f64,
}

/// Constant biases, boom frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ImuBias {
    /// On roll, pitch, yaw, rad.
    pub attitude_rad: [f64; 3],
    /// On the gyro axes, rad/s.
    pub gyro_rad_per_s: [f64; 3],
}

/// Emulator settings.
#[derive(Debug, Clone, PartialEq)]
pub struct ImuEmulatorConfig {
    /// A symlink to keep pointed at the current slave (stable path across replugs);
    /// `None`: readers use [`ImuEmulator::device_path`], which changes on replug.
    pub link_path: Option<PathBuf>,
    /// How the emulated sensor is mounted on the boom.
    pub mounting: ImuMounting,
    /// Main loop, Hz (the Ellipse's 200 Hz); every output rate must divide it.
    pub main_loop_hz: f64,
    /// EKF_EULER rate, Hz (0 = off).
    pub euler_rate_hz: f64,
    /// IMU log rate, Hz (0 = off).
    pub imu_rate_hz: f64,
    /// Which IMU log.
    pub imu_log: ImuRateLog,
    /// SHIP_MOTION rate, Hz (0 = off).
    pub ship_motion_rate_hz: f64,
    /// STATUS rate, Hz (0 = off).
    pub status_rate_hz: f64,
    /// Noise.
    pub noise: ImuNoise,
    /// Biases.
    pub bias: ImuBias,
    /// Measurement latency: a frame sent at t carries the truth of t − latency.
    pub latency: Duration,
    /// Reported attitude accuracies (roll, pitch, yaw), 1σ, rad.
    pub accuracy_rad: [f64; 3],
    /// SOLUTION_STATUS while healthy (the invalid-attitude fault clears ATTITUDE_VALID).
    pub solution_status: SolutionStatus,
    /// Device time stamp at injected time 0, µs (to exercise the 2³² wrap).
    pub device_time_offset_us: u32,
    /// Noise and fault-rate seed.
    pub seed: u64,
}

impl Default for ImuEmulatorConfig {
    /// The standard mounting; EKF_EULER and IMU_SHORT at 200 Hz, SHIP_MOTION at 50 Hz,
    /// STATUS at 1 Hz; no noise, bias or latency; an Ellipse-D's typical accuracies
    /// (0.05° roll/pitch, 0.2° heading) and a navigation-mode status with valid attitude.
    fn default() -> Self {
        Self {
            link_path: None,
            mounting: ImuMounting::STANDARD,
            main_loop_hz: 200.0,
            euler_rate_hz: 200.0,
            imu_rate_hz: 200.0,
            imu_log: ImuRateLog::ImuShort,
            ship_motion_rate_hz: 50.0,
            status_rate_hz: 1.0,
            noise: ImuNoise::default(),
            bias: ImuBias::default(),
            latency: Duration::ZERO,
            accuracy_rad: [
                0.05f64.to_radians(),
                0.05f64.to_radians(),
                0.2f64.to_radians(),
            ],
            solution_status: SolutionStatus(0x0000_2D34),
            device_time_offset_us: 0,
            seed: 1,
        }
    }
}

/// A fault switch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ImuFault {
    /// Close the pseudo-terminal: the device node (and the managed symlink) disappear.
    Unplug,
    /// Open a new pseudo-terminal (and re-point the symlink) if unplugged.
    Replug,
    /// Before each frame, with `probability`, a burst of 1..=`max_len` random bytes
    /// (probability 0 switches it off).
    Garbage {
        /// Chance per frame.
        probability: f64,
        /// Longest burst, bytes.
        max_len: usize,
    },
    /// Each frame, with `probability`, gets one payload bit flipped, so the decoder
    /// refuses it by its CRC (0 switches it off).
    CrcErrors {
        /// Chance per frame.
        probability: f64,
    },
    /// Clear (true) or restore (false) ATTITUDE_VALID in EKF_EULER.
    InvalidAttitude(bool),
    /// Freeze (true) or release (false) every measured value; time stamps keep going.
    Stuck(bool),
}

/// What the emulator did so far.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ImuEmulatorStats {
    /// Main-loop cycles run while plugged in.
    pub cycles: u64,
    /// Main-loop cycles skipped because the task fell more than a few cycles behind.
    pub cycles_skipped: u64,
    /// Frames handed to the pseudo-terminal (including corrupted ones).
    pub frames_sent: u64,
    /// Of those, with a flipped payload bit.
    pub frames_corrupted: u64,
    /// Garbage bytes written.
    pub garbage_bytes: u64,
    /// Bytes that did not fit the pseudo-terminal buffer (no reader) and were dropped.
    pub bytes_dropped: u64,
    /// Pseudo-terminals opened (1 + replugs).
    pub plugs: u64,
}

/// Why the emulator could not start.
#[derive(Debug, thiserror::Error)]
pub enum EmulatorError {
    /// An output rate that is not the main-loop rate divided by a whole number.
    #[error("{log} rate {rate_hz} Hz does not divide the {main_loop_hz} Hz main loop")]
    BadRate {
        /// Which log.
        log: &'static str,
        /// Rate asked for.
        rate_hz: f64,
        /// Main-loop rate.
        main_loop_hz: f64,
    },
    /// The pseudo-terminal could not be opened.
    #[error("cannot open a pseudo-terminal: {0}")]
    Pty(#[from] std::io::Error),
}

/// Active faults.
#[derive(Debug, Clone, Copy, Default)]
struct Faults {
    unplugged: bool,
    garbage_probability: f64,
    garbage_max_len: usize,
    crc_probability: f64,
    invalid_attitude: bool,
    stuck: bool,
}

#[derive(Debug, Default)]
struct Shared {
    pending: VecDeque<(u64, ImuFault)>,
    stats: ImuEmulatorStats,
}

fn lock(shared: &Mutex<Shared>) -> MutexGuard<'_, Shared> {
    // A panic while holding this lock leaves plain counters behind: still usable.
    shared
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// A running IMU emulator. Dropping it stops the task and closes the pseudo-terminal.
#[derive(Debug)]
pub struct ImuEmulator {
    shared: Arc<Mutex<Shared>>,
    path: watch::Receiver<Option<PathBuf>>,
    stop: watch::Sender<bool>,
    task: Option<JoinHandle<()>>,
}

/// Output dividers of the main loop (0 = off).
#[derive(Debug, Clone, Copy)]
struct Dividers {
    euler: u64,
    imu: u64,
    ship: u64,
    status: u64,
}

fn divider(log: &'static str, rate_hz: f64, main_loop_hz: f64) -> Result<u64, EmulatorError> {
    if rate_hz == 0.0 {
        return Ok(0);
    }
    let d = main_loop_hz / rate_hz;
    if !(d.is_finite() && d >= 1.0 && (d - d.round()).abs() < 1e-9) {
        return Err(EmulatorError::BadRate {
            log,
            rate_hz,
            main_loop_hz,
        });
    }
    Ok(d.round() as u64)
}

impl ImuEmulator {
    /// Opens the pseudo-terminal and starts emulating on `runtime`.
    pub fn start(
        runtime: &Handle,
        config: ImuEmulatorConfig,
        truth: TruthFn<BoomTruth>,
        time: TimeSource,
    ) -> Result<Self, EmulatorError> {
        let link_path = config.link_path.clone();
        let device = ImuDevice::new(config)?;
        let _entered = runtime.enter();
        let port = PtyPort::open(link_path.as_deref())?;
        let shared = Arc::new(Mutex::new(Shared {
            stats: ImuEmulatorStats {
                plugs: 1,
                ..Default::default()
            },
            ..Default::default()
        }));
        let (path_tx, path) = watch::channel(Some(port.device_path().to_path_buf()));
        let (stop, stop_rx) = watch::channel(false);
        let emu = Emu {
            device,
            truth,
            time,
            shared: Arc::clone(&shared),
            path_tx,
            link_path,
            port: Some(port),
            out: Vec::with_capacity(1024),
        };
        let task = runtime.spawn(emu.run(stop_rx));
        Ok(Self {
            shared,
            path,
            stop,
            task: Some(task),
        })
    }

    /// The path a reader should open now; `None` while unplugged.
    pub fn device_path(&self) -> Option<PathBuf> {
        self.path.borrow().clone()
    }

    /// Waits until the device is plugged in and returns its path.
    pub async fn wait_plugged(&mut self) -> PathBuf {
        loop {
            if let Some(p) = self.path.borrow_and_update().clone() {
                return p;
            }
            if self.path.changed().await.is_err() {
                // The task ended; nothing will plug in. Report the last path known.
                return self.path.borrow().clone().unwrap_or_default();
            }
        }
    }

    /// Waits until the device is unplugged.
    pub async fn wait_unplugged(&mut self) {
        while self.path.borrow_and_update().is_some() {
            if self.path.changed().await.is_err() {
                return;
            }
        }
    }

    /// Switches a fault at the start of the next cycle.
    pub fn inject(&self, fault: ImuFault) {
        self.schedule(0, fault);
    }

    /// Switches a fault at the first cycle at or after `at_ns` of the injected clock.
    /// Faults due at the same cycle apply in the order they were scheduled.
    pub fn schedule(&self, at_ns: u64, fault: ImuFault) {
        let mut s = lock(&self.shared);
        let pos = s.pending.partition_point(|(t, _)| *t <= at_ns);
        s.pending.insert(pos, (at_ns, fault));
    }

    /// Counters so far.
    pub fn stats(&self) -> ImuEmulatorStats {
        lock(&self.shared).stats
    }

    /// Stops the task and closes the pseudo-terminal.
    pub async fn stop(mut self) {
        let _ = self.stop.send(true);
        if let Some(task) = self.task.take() {
            let _ = task.await;
        }
    }
}

impl Drop for ImuEmulator {
    fn drop(&mut self) {
        if let Some(task) = &self.task {
            task.abort();
        }
    }
}

/// What the sensor outputs in one cycle, in its own frame (kept while stuck).
#[derive(Debug, Clone, Copy)]
struct Measured {
    euler_rad: [f64; 3],
    gyro_rad_per_s: [f64; 3],
    accel_m_per_s2: [f64; 3],
    heave_up_m: f64,
    heave_velocity_up_m_per_s: f64,
    heave_accel_up_m_per_s2: f64,
}

/// The emulator task's state: the device behind a pseudo-terminal.
struct Emu {
    device: ImuDevice,
    truth: TruthFn<BoomTruth>,
    time: TimeSource,
    shared: Arc<Mutex<Shared>>,
    path_tx: watch::Sender<Option<PathBuf>>,
    link_path: Option<PathBuf>,
    port: Option<PtyPort>,
    out: Vec<u8>,
}

impl Emu {
    async fn run(mut self, mut stop: watch::Receiver<bool>) {
        // Main-loop cycles at instants of the injected clock (the system clock: this task
        // serves the daemon's real-time path); every cycle due when the task wakes runs,
        // each with its own time stamp and truth.
        let period_ns = (1e9 / self.device.config.main_loop_hz).round() as u64;
        let mut schedule = CycleSchedule::new(period_ns, MAX_CYCLES_BEHIND);
        loop {
            let due_ns = schedule.next_due(self.time.now_ns());
            tokio::select! {
                _ = stop.wait_for(|&v| v) => break,
                () = tokio::time::sleep(Duration::from_nanos(
                    due_ns.saturating_sub(self.time.now_ns()),
                )) => {}
            }
            while let Some(t_ns) = schedule.due(self.time.now_ns()) {
                self.one_cycle(t_ns);
            }
            lock(&self.shared).stats.cycles_skipped = schedule.skipped();
        }
        self.port = None;
        let _ = self.path_tx.send(None);
    }

    /// One main-loop cycle at `t_ns` of the injected clock: due faults, plug state, frames.
    fn one_cycle(&mut self, t_ns: u64) {
        {
            let mut s = lock(&self.shared);
            while s.pending.front().is_some_and(|(t, _)| *t <= t_ns) {
                let Some((_, fault)) = s.pending.pop_front() else {
                    break;
                };
                self.device.apply(fault);
            }
        }
        self.plug_state();
        if self.port.is_none() {
            return;
        }
        self.out.clear();
        let truth = &self.truth;
        let out = &mut self.out;
        self.device
            .cycle(t_ns, |t| truth(t), |segment| out.extend_from_slice(segment));
        let written = match self.port.as_mut() {
            Some(port) if !self.out.is_empty() => port.master().try_write(&self.out).unwrap_or(0),
            _ => 0,
        };
        let mut s = lock(&self.shared);
        let d = self.device.stats();
        s.stats.cycles = d.cycles;
        s.stats.frames_sent = d.frames_sent;
        s.stats.frames_corrupted = d.frames_corrupted;
        s.stats.garbage_bytes = d.garbage_bytes;
        s.stats.bytes_dropped += (self.out.len() - written.min(self.out.len())) as u64;
    }

    fn plug_state(&mut self) {
        match (self.device.unplugged(), self.port.is_some()) {
            (true, true) => {
                self.port = None;
                let _ = self.path_tx.send(None);
            }
            (false, false) => {
                // Retried every cycle until it works (e.g. the pty limit was hit).
                if let Ok(port) = PtyPort::open(self.link_path.as_deref()) {
                    let _ = self.path_tx.send(Some(port.device_path().to_path_buf()));
                    self.port = Some(port);
                    lock(&self.shared).stats.plugs += 1;
                }
            }
            _ => {}
        }
    }
}

/// The Ellipse's output logic without a port: main-loop cycles, output dividers, noise,
/// biases, mounting, faults and the sbgECom encoding. The pseudo-terminal emulator runs it
/// on a tokio task; the mock rig's lock-step sensors call [`ImuDevice::cycle`] on the rig's
/// time and put its frames on a simulated serial line. Allocation-free per cycle.
#[derive(Debug, Clone)]
pub struct ImuDevice {
    config: ImuEmulatorConfig,
    dividers: Dividers,
    mounting: Mounting,
    rng: NoiseRng,
    faults: Faults,
    held: Option<Measured>,
    cycle: u64,
    frame: Vec<u8>,
    segment: Vec<u8>,
    stats: ImuEmulatorStats,
}

impl ImuDevice {
    /// A device as `config` describes (its link path is not used); refuses output rates
    /// that do not divide the main loop.
    pub fn new(config: ImuEmulatorConfig) -> Result<Self, EmulatorError> {
        let main = config.main_loop_hz;
        if !(main.is_finite() && main > 0.0) {
            return Err(EmulatorError::BadRate {
                log: "main loop",
                rate_hz: main,
                main_loop_hz: main,
            });
        }
        let dividers = Dividers {
            euler: divider("EKF_EULER", config.euler_rate_hz, main)?,
            imu: divider("IMU", config.imu_rate_hz, main)?,
            ship: divider("SHIP_MOTION", config.ship_motion_rate_hz, main)?,
            status: divider("STATUS", config.status_rate_hz, main)?,
        };
        Ok(Self {
            mounting: Mounting::new(&config.mounting),
            rng: NoiseRng::new(config.seed),
            config,
            dividers,
            faults: Faults::default(),
            held: None,
            cycle: 0,
            frame: Vec::with_capacity(128),
            segment: Vec::with_capacity(512),
            stats: ImuEmulatorStats {
                plugs: 1,
                ..ImuEmulatorStats::default()
            },
        })
    }

    /// Its settings.
    pub fn config(&self) -> &ImuEmulatorConfig {
        &self.config
    }

    /// Main-loop period, ns.
    pub fn period_ns(&self) -> u64 {
        (1e9 / self.config.main_loop_hz).round() as u64
    }

    /// The unplug fault is on.
    pub fn unplugged(&self) -> bool {
        self.faults.unplugged
    }

    /// Counters so far (plugs and skipped cycles are the port's business).
    pub fn stats(&self) -> ImuEmulatorStats {
        self.stats
    }

    /// Switches `fault` for the next cycle.
    pub fn apply(&mut self, fault: ImuFault) {
        let f = &mut self.faults;
        match fault {
            ImuFault::Unplug => f.unplugged = true,
            ImuFault::Replug => f.unplugged = false,
            ImuFault::Garbage {
                probability,
                max_len,
            } => {
                f.garbage_probability = probability;
                f.garbage_max_len = max_len;
            }
            ImuFault::CrcErrors { probability } => f.crc_probability = probability,
            ImuFault::InvalidAttitude(on) => f.invalid_attitude = on,
            ImuFault::Stuck(on) => {
                f.stuck = on;
                if !on {
                    self.held = None;
                }
            }
        }
    }

    /// One main-loop cycle at `now_ns`: measures `truth` at the frame's time stamp less
    /// the latency, and hands each frame due this cycle (with a garbage burst before it,
    /// if the fault fires) to `on_segment`, in output order.
    pub fn cycle(
        &mut self,
        now_ns: u64,
        truth: impl FnOnce(u64) -> BoomTruth,
        mut on_segment: impl FnMut(&[u8]),
    ) {
        let ts = self
            .config
            .device_time_offset_us
            .wrapping_add((now_ns / 1_000) as u32);
        let m = self.measure(now_ns, truth);
        let due = |d: u64, k: u64| d != 0 && k.is_multiple_of(d);
        let k = self.cycle;
        self.cycle += 1;
        self.stats.cycles += 1;
        if due(self.dividers.euler, k) {
            let log = Log::EkfEuler(self.euler(ts, &m));
            self.push(&log, &mut on_segment);
        }
        if due(self.dividers.imu, k) {
            let log = self.imu(ts, &m);
            self.push(&log, &mut on_segment);
        }
        if due(self.dividers.ship, k) {
            let log = Log::ShipMotion(ship(ts, &m));
            self.push(&log, &mut on_segment);
        }
        if due(self.dividers.status, k) {
            let log = Log::Status(status(ts, now_ns));
            self.push(&log, &mut on_segment);
        }
    }

    fn measure(&mut self, now_ns: u64, truth: impl FnOnce(u64) -> BoomTruth) -> Measured {
        if self.faults.stuck
            && let Some(m) = self.held
        {
            return m;
        }
        let latency_ns = u64::try_from(self.config.latency.as_nanos()).unwrap_or(u64::MAX);
        // Truth at the whole microsecond the frame's time stamp names.
        let t_ns = now_ns.saturating_sub(latency_ns) / 1_000 * 1_000;
        let t = truth(t_ns);
        let n = self.config.noise;
        let b = self.config.bias;
        let mut boom_rpy = t.attitude_rad;
        for (k, a) in boom_rpy.iter_mut().enumerate() {
            *a += b.attitude_rad[k] + self.rng.gaussian(n.attitude_std_rad);
        }
        let mut gyro = t.rate_rad_per_s;
        let mut accel = t.accel_m_per_s2;
        for k in 0..3 {
            gyro[k] += b.gyro_rad_per_s[k] + self.rng.gaussian(n.gyro_std_rad_per_s);
            accel[k] += self.rng.gaussian(n.accel_std_m_per_s2);
        }
        let m = Measured {
            euler_rad: self.mounting.sensor_attitude(boom_rpy),
            gyro_rad_per_s: self.mounting.sensor_vector(gyro),
            accel_m_per_s2: self.mounting.sensor_vector(accel),
            heave_up_m: t.heave_up_m + self.rng.gaussian(n.heave_std_m),
            heave_velocity_up_m_per_s: t.heave_velocity_up_m_per_s,
            heave_accel_up_m_per_s2: t.heave_accel_up_m_per_s2,
        };
        self.held = Some(m);
        m
    }

    /// One frame, with the garbage and CRC faults applied, as one segment.
    fn push(&mut self, log: &Log, on_segment: &mut impl FnMut(&[u8])) {
        let f = self.faults;
        self.segment.clear();
        if self.rng.chance(f.garbage_probability) && f.garbage_max_len > 0 {
            let len = 1 + (self.rng.next_u64() % f.garbage_max_len as u64) as usize;
            for _ in 0..len {
                self.segment.push(self.rng.next_u64() as u8);
            }
            self.stats.garbage_bytes += len as u64;
        }
        self.frame.clear();
        encode::log_frame(log, &mut self.frame);
        let payload_len = self.frame.len().saturating_sub(9);
        if payload_len > 0 && self.rng.chance(f.crc_probability) {
            let at = 6 + (self.rng.next_u64() % payload_len as u64) as usize;
            let bit = (self.rng.next_u64() % 8) as u32;
            self.frame[at] ^= 1 << bit;
            self.stats.frames_corrupted += 1;
        }
        self.segment.extend_from_slice(&self.frame);
        self.stats.frames_sent += 1;
        on_segment(&self.segment);
    }
    fn euler(&self, ts: u32, m: &Measured) -> EkfEuler {
        let mut status = self.config.solution_status;
        if self.faults.invalid_attitude {
            status.0 &= !SolutionStatus::ATTITUDE_VALID;
        }
        // Accuracies are configured per boom angle; the sensor reports them per its own.
        let acc = self.config.accuracy_rad;
        let mut sensor_acc = [0.0; 3];
        for (boom_k, sensor_k) in self.mounting.sensor_axis_of_boom().into_iter().enumerate() {
            sensor_acc[sensor_k] = acc[boom_k];
        }
        EkfEuler {
            time_stamp_us: ts,
            roll_rad: m.euler_rad[0],
            pitch_rad: m.euler_rad[1],
            yaw_rad: m.euler_rad[2],
            roll_acc_rad: sensor_acc[0],
            pitch_acc_rad: sensor_acc[1],
            yaw_acc_rad: sensor_acc[2],
            solution_status: status,
            mag_declination_rad: 0.0,
            mag_inclination_rad: 1.1,
        }
    }

    fn imu(&self, ts: u32, m: &Measured) -> Log {
        let [gx, gy, gz] = m.gyro_rad_per_s;
        let [ax, ay, az] = m.accel_m_per_s2;
        let status = ImuStatus(ImuStatus::ALL_OK);
        match self.config.imu_log {
            ImuRateLog::ImuShort => Log::ImuShort(ImuShort {
                time_stamp_us: ts,
                status,
                accel_x_m_per_s2: ax,
                accel_y_m_per_s2: ay,
                accel_z_m_per_s2: az,
                gyro_x_rad_per_s: gx,
                gyro_y_rad_per_s: gy,
                gyro_z_rad_per_s: gz,
                temperature_c: 35.0,
            }),
            ImuRateLog::ImuData => Log::ImuData(ImuData {
                time_stamp_us: ts,
                status,
                accel_x_m_per_s2: ax,
                accel_y_m_per_s2: ay,
                accel_z_m_per_s2: az,
                gyro_x_rad_per_s: gx,
                gyro_y_rad_per_s: gy,
                gyro_z_rad_per_s: gz,
                temperature_c: 35.0,
                delta_vel_x_m_per_s2: ax,
                delta_vel_y_m_per_s2: ay,
                delta_vel_z_m_per_s2: az,
                delta_angle_x_rad_per_s: gx,
                delta_angle_y_rad_per_s: gy,
                delta_angle_z_rad_per_s: gz,
            }),
        }
    }
}

/// SHIP_MOTION: heave, velocity and acceleration Z are down-positive on the wire.
fn ship(ts: u32, m: &Measured) -> ShipMotion {
    ShipMotion {
        time_stamp_us: ts,
        heave_period_s: 0.0,
        surge_m: 0.0,
        sway_m: 0.0,
        heave_m: -m.heave_up_m,
        accel_x_m_per_s2: 0.0,
        accel_y_m_per_s2: 0.0,
        accel_z_m_per_s2: -m.heave_accel_up_m_per_s2,
        vel_x_m_per_s: 0.0,
        vel_y_m_per_s: 0.0,
        vel_z_m_per_s: -m.heave_velocity_up_m_per_s,
        status: ShipMotionStatus(ShipMotionStatus::HEAVE_VALID | 0x0002),
    }
}

/// A healthy STATUS.
fn status(ts: u32, now_ns: u64) -> Status {
    Status {
        time_stamp_us: ts,
        general: GeneralStatus(0x007F),
        com_2: ComStatus2(0x0003),
        com: ComStatus(0x0000_7FFF),
        aiding: AidingStatus(0x0000_0107),
        up_time_s: (now_ns / 1_000_000_000) as u32,
        cpu_usage_percent: 12,
    }
}
