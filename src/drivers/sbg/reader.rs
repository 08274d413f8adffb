//! The IMU reader: a tokio task that reads the Ellipse-D's serial port, runs the bytes
//! through the sbgECom [`Decoder`] and publishes the latest boom attitude, body rates and
//! heave into latest-value slots for the control thread, with the decoder's counters and
//! the reader's link status for the supervisor.
//!
//! * Attitude (EKF_EULER), rates (IMU_SHORT or IMU_DATA) and heave (SHIP_MOTION) go to
//!   their own slots, mapped to the boom frame by the configured [`Mounting`]; each sample
//!   carries the unwrapped device time and the host receive time.
//! * Silence: no accepted frame for `silence_timeout` sets [`ReaderStatus::silent`] (so
//!   does a lost link, at once); the first accepted frame clears it. After `reopen_after_silence` the port is closed and
//!   reopened (a re-enumerated adapter behind a stable symlink is picked up).
//! * Link loss (end of file, read error): the port is closed, the partial frame at the end
//!   of the buffer is counted as truncated, and the path is reopened with [`Backoff`] until
//!   it reappears. Counters are cumulative across reconnects; the device-time unwrapper
//!   too (gaps below ±35 min are bridged correctly).
//!
//! The task allocates its decoder buffer once; the per-frame path allocates nothing.

mod samples;

use std::io;
use std::time::Duration;

use tokio::io::AsyncReadExt as _;
use tokio::runtime::Handle;
use tokio::sync::watch;
use tokio::task::JoinHandle;

pub use samples::{AttitudeSample, HeaveSample, MAX_UNCHANGED, RatesSample, RatesSource};

use super::frame::{Counters, Decoder};
use super::logs::{EkfEuler, ImuData, ImuShort, Log, ShipMotion};
use super::mounting::Mounting;
use super::time::TimeUnwrapper;
use crate::config::{ImuMounting, ImuSensor};
use crate::drivers::link::{
    Backoff, Connector, LinkError, LinkState, ReaderStatus, SerialConnector, StatusSlot, TimeSource,
};
use crate::hw::wall;
use crate::slot::{SlotReader, SlotWriter, slot};

/// Reader of the latest boom attitude.
pub type AttitudeSlot = SlotReader<AttitudeSample, 9>;
/// Reader of the latest body rates.
pub type RatesSlot = SlotReader<RatesSample, 9>;
/// Reader of the latest heave.
pub type HeaveSlot = SlotReader<HeaveSample, 6>;
/// Reader of the decoder's link-health counters.
pub type CountersSlot = SlotReader<Counters, 12>;

/// What the IMU reader needs to know.
#[derive(Debug, Clone, PartialEq)]
pub struct ImuReaderConfig {
    /// Device path (a symlink is followed at every open).
    pub port: String,
    /// Bit rate, bit/s.
    pub baud_rate: u32,
    /// Mounting on the boom.
    pub mounting: ImuMounting,
    /// No accepted frame for this long: silent.
    pub silence_timeout: Duration,
    /// Silent for this long: close and reopen the port (`None`: keep it open).
    pub reopen_after_silence: Option<Duration>,
    /// Reopen delays after failures.
    pub backoff: Backoff,
}

impl ImuReaderConfig {
    /// From the rig config's `[sensors.imu]`; the port is reopened after 2 s of silence
    /// and backoff is [`Backoff::default`].
    pub fn from_rig(imu: &ImuSensor) -> Self {
        Self {
            port: imu.link.port.clone(),
            baud_rate: imu.link.baud_rate,
            mounting: imu.mounting,
            silence_timeout: Duration::from_secs_f64(imu.silence_timeout_s),
            reopen_after_silence: Some(Duration::from_secs(2)),
            backoff: Backoff::default(),
        }
    }
}

/// The reader's outputs; clone freely (every field is a cheap slot reader).
#[derive(Debug, Clone)]
pub struct ImuOutputs {
    /// Boom attitude from EKF_EULER.
    pub attitude: AttitudeSlot,
    /// Body rates from IMU_SHORT / IMU_DATA.
    pub rates: RatesSlot,
    /// Heave from SHIP_MOTION.
    pub heave: HeaveSlot,
    /// Decoder counters (CRC errors, garbage bytes, …), republished after every read.
    pub counters: CountersSlot,
    /// Link status, republished on every change.
    pub status: StatusSlot,
}

/// A running IMU reader task. Dropping it aborts the task; [`Self::stop`] ends it cleanly.
#[derive(Debug)]
pub struct ImuReader {
    stop: watch::Sender<bool>,
    task: Option<JoinHandle<()>>,
}

impl ImuReader {
    /// Starts the reader on `runtime` for the serial port of `config`.
    pub fn spawn(
        runtime: &Handle,
        config: &ImuReaderConfig,
        time: TimeSource,
    ) -> (Self, ImuOutputs) {
        let connector = SerialConnector::new(config.port.clone(), config.baud_rate);
        Self::spawn_with(runtime, connector, config, time)
    }

    /// Starts the reader on `runtime` over any [`Connector`]; the port fields of `config`
    /// are not used.
    pub fn spawn_with<C: Connector>(
        runtime: &Handle,
        connector: C,
        config: &ImuReaderConfig,
        time: TimeSource,
    ) -> (Self, ImuOutputs) {
        let (session, outputs) = Session::new(config);
        let timing = Timing {
            silence_timeout: config.silence_timeout,
            reopen_after_silence: config.reopen_after_silence,
            backoff: config.backoff,
        };
        let (stop_tx, stop_rx) = watch::channel(false);
        let task = runtime.spawn(run(connector, timing, session, time, stop_rx));
        (
            Self {
                stop: stop_tx,
                task: Some(task),
            },
            outputs,
        )
    }

    /// Asks the task to close the port and end, and waits for it.
    pub async fn stop(mut self) {
        let _ = self.stop.send(true);
        if let Some(task) = self.task.take() {
            let _ = task.await;
        }
    }

    /// Whether the task has ended.
    pub fn is_finished(&self) -> bool {
        self.task.as_ref().is_none_or(JoinHandle::is_finished)
    }
}

impl Drop for ImuReader {
    fn drop(&mut self) {
        if let Some(task) = &self.task {
            task.abort();
        }
    }
}

/// The IMU reader without a task or a port, for the mock rig's lock-step simulation: the
/// same sbgECom decoding, mounting, slots and status as [`ImuReader`], fed the bytes of a
/// simulated serial line at their arrival times on rig time. Silence is judged on rig time
/// too ([`ImuLockstepReader::poll`]); a link that comes back is connected at once (the
/// real reader's reopen backoff is wall time and has no place here). Allocation-free.
pub struct ImuLockstepReader {
    session: Session,
    silence_timeout_ns: u64,
    connected: bool,
}

impl std::fmt::Debug for ImuLockstepReader {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ImuLockstepReader")
            .field("status", &self.session.status)
            .finish_non_exhaustive()
    }
}

impl ImuLockstepReader {
    /// A reader with `config`'s mounting and silence timeout (its port is not used), not
    /// connected yet.
    pub fn new(config: &ImuReaderConfig) -> (Self, ImuOutputs) {
        let (mut session, outputs) = Session::new(config);
        session.publish_status(0);
        let reader = Self {
            session,
            silence_timeout_ns: u64::try_from(config.silence_timeout.as_nanos())
                .unwrap_or(u64::MAX),
            connected: false,
        };
        (reader, outputs)
    }

    /// The port is open (again) at `now_ns`; a no-op while connected.
    pub fn connect(&mut self, now_ns: u64) {
        if !self.connected {
            self.connected = true;
            self.session.status.connects += 1;
            self.session.set_link(LinkState::Connected, now_ns);
        }
    }

    /// The line's device went away at `now_ns` (unplugged); a no-op while disconnected.
    pub fn disconnect(&mut self, now_ns: u64) {
        if self.connected {
            self.connected = false;
            self.session.lose_link(
                LinkError::from_io(&io::ErrorKind::UnexpectedEof.into()),
                now_ns,
            );
        }
    }

    /// Bytes that arrived at `received_ns`.
    pub fn receive(&mut self, bytes: &[u8], received_ns: u64) {
        if self.connected {
            self.session.receive(bytes, received_ns);
        }
    }

    /// Judges silence at `now_ns`: no accepted frame for the silence timeout.
    pub fn poll(&mut self, now_ns: u64) {
        let s = &self.session.status;
        if self.connected
            && !s.silent
            && now_ns.saturating_sub(s.last_data_ns) > self.silence_timeout_ns
        {
            self.session.set_silent(true, now_ns);
        }
    }

    /// The decoder's counters.
    pub fn counters(&self) -> Counters {
        self.session.decoder.counters()
    }
}

#[derive(Debug, Clone, Copy)]
struct Timing {
    silence_timeout: Duration,
    reopen_after_silence: Option<Duration>,
    backoff: Backoff,
}

/// Everything the task keeps across connections.
struct Session {
    decoder: Decoder,
    unwrapper: TimeUnwrapper,
    mounting: Mounting,
    attitude: SlotWriter<AttitudeSample, 9>,
    rates: SlotWriter<RatesSample, 9>,
    heave: SlotWriter<HeaveSample, 6>,
    counters: SlotWriter<Counters, 12>,
    status_slot: SlotWriter<ReaderStatus, 6>,
    status: ReaderStatus,
    /// Raw (sensor-frame) Euler angles of the last EKF_EULER, for the unchanged count.
    last_euler: Option<[f64; 3]>,
    unchanged_samples: u32,
}

/// Why a connection ended.
enum End {
    Stopped,
    Lost(io::Error),
    SilentTooLong,
}

async fn run<C: Connector>(
    mut connector: C,
    timing: Timing,
    mut s: Session,
    time: TimeSource,
    mut stop: watch::Receiver<bool>,
) {
    let mut delay = timing.backoff.initial;
    s.publish_status(time.now_ns());
    loop {
        let opened = tokio::select! {
            _ = stop.wait_for(|&v| v) => break,
            r = connector.connect() => r,
        };
        let mut stream = match opened {
            Ok(stream) => stream,
            Err(e) => {
                s.status.open_failures += 1;
                s.status.last_error = LinkError::from_io(&e);
                s.status.silent = true;
                s.set_link(LinkState::Reconnecting, time.now_ns());
                tokio::select! {
                    _ = stop.wait_for(|&v| v) => break,
                    () = tokio::time::sleep(delay) => {}
                }
                delay = timing.backoff.next(delay);
                continue;
            }
        };
        delay = timing.backoff.initial;
        s.status.connects += 1;
        s.set_link(LinkState::Connected, time.now_ns());
        let end = s
            .read_until_end(&mut stream, &timing, &time, &mut stop)
            .await;
        drop(stream);
        let error = match end {
            End::Stopped => {
                s.end_link(time.now_ns());
                break;
            }
            End::Lost(e) => LinkError::from_io(&e),
            End::SilentTooLong => LinkError::TimedOut,
        };
        s.lose_link(error, time.now_ns());
    }
    s.set_link(LinkState::Stopped, time.now_ns());
}

impl Session {
    /// A reader and the slots it publishes into.
    fn new(config: &ImuReaderConfig) -> (Self, ImuOutputs) {
        let (attitude_w, attitude) = slot();
        let (rates_w, rates) = slot();
        let (heave_w, heave) = slot();
        let (counters_w, counters) = slot();
        let (status_w, status) = slot();
        let session = Session {
            decoder: Decoder::new(),
            unwrapper: TimeUnwrapper::new(),
            mounting: Mounting::new(&config.mounting),
            attitude: attitude_w,
            rates: rates_w,
            heave: heave_w,
            counters: counters_w,
            status_slot: status_w,
            status: ReaderStatus {
                silent: true,
                ..ReaderStatus::default()
            },
            last_euler: None,
            unchanged_samples: 0,
        };
        let outputs = ImuOutputs {
            attitude,
            rates,
            heave,
            counters,
            status,
        };
        (session, outputs)
    }

    /// The link closed: the partial frame at the end of the buffer is counted as
    /// truncated (the next link will not complete it), the rest published.
    fn end_link(&mut self, now_ns: u64) {
        self.decoder.finish();
        self.drain_at(now_ns);
        self.publish_counters(now_ns);
    }

    /// The link was lost for `error`: closed, silent and reconnecting.
    fn lose_link(&mut self, error: LinkError, now_ns: u64) {
        self.end_link(now_ns);
        self.status.last_error = error;
        // Nothing can arrive until the port is open again.
        self.status.silent = true;
        self.status.disconnects += 1;
        self.set_link(LinkState::Reconnecting, now_ns);
    }

    /// Bytes read at `received_ns`: decoded, every complete log published with that
    /// stamp. True if a frame was accepted.
    fn receive(&mut self, mut bytes: &[u8], received_ns: u64) -> bool {
        let before = self.decoder.counters().frames_accepted;
        while !bytes.is_empty() {
            let taken = self.decoder.push(bytes);
            bytes = &bytes[taken..];
            self.drain_at(received_ns);
            if taken == 0 {
                // The decoder's buffer is full of an unfinished candidate: let it resync.
                self.decoder.finish();
                self.drain_at(received_ns);
            }
        }
        self.after_read(before, received_ns)
    }

    /// After the logs of a read at `now_ns` were drained (`before`: frames accepted until
    /// then): a newly accepted frame ends silence; the counters are republished. True if a
    /// frame was accepted.
    fn after_read(&mut self, before: u64, now_ns: u64) -> bool {
        let accepted = self.decoder.counters().frames_accepted > before;
        if accepted {
            self.status.last_data_ns = now_ns;
            if self.status.silent {
                self.set_silent(false, now_ns);
            }
        }
        self.publish_counters(now_ns);
        accepted
    }

    async fn read_until_end<S: tokio::io::AsyncRead + Unpin>(
        &mut self,
        stream: &mut S,
        timing: &Timing,
        time: &TimeSource,
        stop: &mut watch::Receiver<bool>,
    ) -> End {
        let mut last_frame = wall::tokio_now();
        loop {
            let deadline = if self.status.silent {
                match timing.reopen_after_silence {
                    Some(d) => last_frame + d,
                    // Nothing to do at any deadline; wake now and then only to re-check.
                    None => wall::tokio_now() + Duration::from_secs(3600),
                }
            } else {
                last_frame + timing.silence_timeout
            };
            let spare = self.decoder.spare_capacity_mut();
            let read = tokio::select! {
                _ = stop.wait_for(|&v| v) => return End::Stopped,
                r = tokio::time::timeout_at(deadline, stream.read(spare)) => r,
            };
            match read {
                Err(_elapsed) if !self.status.silent => self.set_silent(true, time.now_ns()),
                Err(_elapsed) => {
                    if timing.reopen_after_silence.is_some() {
                        return End::SilentTooLong;
                    }
                }
                Ok(Ok(0)) => return End::Lost(io::ErrorKind::UnexpectedEof.into()),
                Ok(Err(e)) => return End::Lost(e),
                Ok(Ok(n)) => {
                    self.decoder.commit(n);
                    let now_ns = time.now_ns();
                    let before = self.decoder.counters().frames_accepted;
                    self.drain_at(now_ns);
                    if self.after_read(before, now_ns) {
                        last_frame = wall::tokio_now();
                    }
                }
            }
        }
    }

    /// Takes every complete log out of the decoder and publishes it, received at
    /// `received_ns`.
    fn drain_at(&mut self, received_ns: u64) {
        while let Some(next) = self.decoder.next_log() {
            // Refused payloads are counted by the decoder (log_rejections).
            if let Ok(log) = next {
                self.handle(&log, received_ns);
            }
        }
    }

    fn handle(&mut self, log: &Log, received_ns: u64) {
        // SHIP_MOTION_HP carries a past time of validity: it would step the clock back.
        if matches!(log, Log::ShipMotionHp(_)) {
            return;
        }
        let device_time_us = self.unwrapper.unwrap_us(log.time_stamp_us());
        match log {
            Log::EkfEuler(e) => {
                let euler = [e.roll_rad, e.pitch_rad, e.yaw_rad];
                self.unchanged_samples = if self.last_euler == Some(euler) {
                    self.unchanged_samples.saturating_add(1).min(MAX_UNCHANGED)
                } else {
                    0
                };
                self.last_euler = Some(euler);
                let sample = self.attitude_sample(e, device_time_us, received_ns);
                self.attitude.write(sample, received_ns);
            }
            Log::ImuShort(d) => {
                let sample = self.rates_short(d, device_time_us, received_ns);
                self.rates.write(sample, received_ns);
            }
            Log::ImuData(d) => {
                let sample = self.rates_data(d, device_time_us, received_ns);
                self.rates.write(sample, received_ns);
            }
            Log::ShipMotion(m) => {
                let sample = heave_sample(m, device_time_us, received_ns);
                self.heave.write(sample, received_ns);
            }
            _ => {}
        }
    }

    fn attitude_sample(
        &self,
        e: &EkfEuler,
        device_time_us: u64,
        received_ns: u64,
    ) -> AttitudeSample {
        let [roll_rad, pitch_rad, yaw_rad] =
            self.mounting
                .boom_attitude(e.roll_rad, e.pitch_rad, e.yaw_rad);
        let [roll_acc_rad, pitch_acc_rad, yaw_acc_rad] =
            self.mounting
                .boom_accuracies([e.roll_acc_rad, e.pitch_acc_rad, e.yaw_acc_rad]);
        AttitudeSample {
            roll_rad,
            pitch_rad,
            yaw_rad,
            roll_acc_rad,
            pitch_acc_rad,
            yaw_acc_rad,
            solution_status: e.solution_status,
            roll_usable: e.solution_status.roll_usable(),
            unchanged_samples: self.unchanged_samples,
            device_time_us,
            received_ns,
        }
    }

    fn rates_short(&self, d: &ImuShort, device_time_us: u64, received_ns: u64) -> RatesSample {
        RatesSample {
            gyro_rad_per_s: self.mounting.boom_vector([
                d.gyro_x_rad_per_s,
                d.gyro_y_rad_per_s,
                d.gyro_z_rad_per_s,
            ]),
            accel_m_per_s2: self.mounting.boom_vector([
                d.accel_x_m_per_s2,
                d.accel_y_m_per_s2,
                d.accel_z_m_per_s2,
            ]),
            imu_status: d.status,
            valid: d.status.all_ok(),
            source: RatesSource::ImuShort,
            device_time_us,
            received_ns,
        }
    }

    fn rates_data(&self, d: &ImuData, device_time_us: u64, received_ns: u64) -> RatesSample {
        RatesSample {
            gyro_rad_per_s: self.mounting.boom_vector([
                d.gyro_x_rad_per_s,
                d.gyro_y_rad_per_s,
                d.gyro_z_rad_per_s,
            ]),
            accel_m_per_s2: self.mounting.boom_vector([
                d.accel_x_m_per_s2,
                d.accel_y_m_per_s2,
                d.accel_z_m_per_s2,
            ]),
            imu_status: d.status,
            valid: d.status.all_ok(),
            source: RatesSource::ImuData,
            device_time_us,
            received_ns,
        }
    }

    fn set_link(&mut self, link: LinkState, now_ns: u64) {
        self.status.link = link;
        self.publish_status(now_ns);
    }

    fn set_silent(&mut self, silent: bool, now_ns: u64) {
        self.status.silent = silent;
        self.publish_status(now_ns);
    }

    fn publish_status(&mut self, now_ns: u64) {
        self.status.changed_ns = now_ns;
        self.status_slot.write(self.status, now_ns);
    }

    fn publish_counters(&mut self, now_ns: u64) {
        self.counters.write(self.decoder.counters(), now_ns);
    }
}

/// SHIP_MOTION is in the navigation frame, down positive: only the sign changes, whatever
/// the mounting.
fn heave_sample(m: &ShipMotion, device_time_us: u64, received_ns: u64) -> HeaveSample {
    HeaveSample {
        heave_up_m: -m.heave_m,
        velocity_up_m_per_s: -m.vel_z_m_per_s,
        accel_up_m_per_s2: -m.accel_z_m_per_s2,
        status: m.status,
        valid: m.status.heave_valid(),
        device_time_us,
        received_ns,
    }
}
