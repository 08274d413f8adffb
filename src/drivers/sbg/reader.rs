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
use tokio::time::Instant;

pub use samples::{AttitudeSample, HeaveSample, MAX_UNCHANGED, RatesSample, RatesSource};

use super::frame::{Counters, Decoder};
use super::logs::{EkfEuler, ImuData, ImuShort, Log, ShipMotion};
use super::mounting::Mounting;
use super::time::TimeUnwrapper;
use crate::config::{ImuMounting, ImuSensor};
use crate::drivers::link::{
    Backoff, Connector, LinkError, LinkState, ReaderStatus, SerialConnector, StatusSlot, TimeSource,
};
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
        let (attitude_w, attitude) = slot();
        let (rates_w, rates) = slot();
        let (heave_w, heave) = slot();
        let (counters_w, counters) = slot();
        let (status_w, status) = slot();
        let (stop_tx, stop_rx) = watch::channel(false);
        let session = Session {
            decoder: Decoder::new(),
            unwrapper: TimeUnwrapper::new(),
            mounting: Mounting::new(&config.mounting),
            time,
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
        let timing = Timing {
            silence_timeout: config.silence_timeout,
            reopen_after_silence: config.reopen_after_silence,
            backoff: config.backoff,
        };
        let task = runtime.spawn(run(connector, timing, session, stop_rx));
        (
            Self {
                stop: stop_tx,
                task: Some(task),
            },
            ImuOutputs {
                attitude,
                rates,
                heave,
                counters,
                status,
            },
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
    time: TimeSource,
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
    mut stop: watch::Receiver<bool>,
) {
    let mut delay = timing.backoff.initial;
    s.publish_status();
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
                s.set_link(LinkState::Reconnecting);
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
        s.set_link(LinkState::Connected);
        let end = s.read_until_end(&mut stream, &timing, &mut stop).await;
        drop(stream);
        // The bytes after the last complete frame will not be completed by the next link.
        s.decoder.finish();
        s.drain();
        s.publish_counters();
        match end {
            End::Stopped => break,
            End::Lost(e) => s.status.last_error = LinkError::from_io(&e),
            End::SilentTooLong => s.status.last_error = LinkError::TimedOut,
        }
        // Nothing can arrive until the port is open again.
        s.status.silent = true;
        s.status.disconnects += 1;
        s.set_link(LinkState::Reconnecting);
    }
    s.set_link(LinkState::Stopped);
}

impl Session {
    async fn read_until_end<S: tokio::io::AsyncRead + Unpin>(
        &mut self,
        stream: &mut S,
        timing: &Timing,
        stop: &mut watch::Receiver<bool>,
    ) -> End {
        let mut last_frame = Instant::now();
        loop {
            let deadline = if self.status.silent {
                match timing.reopen_after_silence {
                    Some(d) => last_frame + d,
                    // Nothing to do at any deadline; wake now and then only to re-check.
                    None => Instant::now() + Duration::from_secs(3600),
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
                Err(_elapsed) if !self.status.silent => self.set_silent(true),
                Err(_elapsed) => {
                    if timing.reopen_after_silence.is_some() {
                        return End::SilentTooLong;
                    }
                }
                Ok(Ok(0)) => return End::Lost(io::ErrorKind::UnexpectedEof.into()),
                Ok(Err(e)) => return End::Lost(e),
                Ok(Ok(n)) => {
                    self.decoder.commit(n);
                    let before = self.decoder.counters().frames_accepted;
                    self.drain();
                    if self.decoder.counters().frames_accepted > before {
                        last_frame = Instant::now();
                        self.status.last_data_ns = self.time.now_ns();
                        if self.status.silent {
                            self.set_silent(false);
                        }
                    }
                    self.publish_counters();
                }
            }
        }
    }

    /// Takes every complete log out of the decoder and publishes it.
    fn drain(&mut self) {
        let received_ns = self.time.now_ns();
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

    fn set_link(&mut self, link: LinkState) {
        self.status.link = link;
        self.publish_status();
    }

    fn set_silent(&mut self, silent: bool) {
        self.status.silent = silent;
        self.publish_status();
    }

    fn publish_status(&mut self) {
        let now = self.time.now_ns();
        self.status.changed_ns = now;
        self.status_slot.write(self.status, now);
    }

    fn publish_counters(&mut self) {
        self.counters
            .write(self.decoder.counters(), self.time.now_ns());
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
