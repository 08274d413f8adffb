//! The mock rig's serial side: the IMU emulator (sbgECom) and the DAQ emulator (Modbus RTU)
//! on pseudo-terminals, fed from the boom truth through latest-value slots that
//! [`super::MockRig::step`] writes.
//!
//! The emulators are tokio tasks running on wall-clock intervals (the IMU's 200 Hz main
//! loop, the DAQ answering each poll); they stamp with the injected clock and read the
//! newest truth from the slots. The rig publishes the truth *delayed by the configured
//! sensor latency* (from its truth history), so the emulators' own latency settings stay at
//! zero. Noise, bias and the fault switches are the emulators' own.
//!
//! Timing: a sample stamped t carries the truth of the last step at or before t, minus the
//! latency — up to one step staler than the latency alone. The serial side is meant for a
//! rig stepped at wall-clock pace (the daemon, or a test that paces its steps); stepped
//! faster, the CAN side and the truth stay exact but the emulators sample the truth at
//! their wall-clock rate, skipping steps.
//!
//! Both devices sit behind stable symlinks (`<dir>/imu`, `<dir>/daq`) that survive an
//! unplug/replug, as `/dev/serial/by-id/…` links do; the daemon's readers open those.

use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, PoisonError};

use tokio::runtime::Handle;

use crate::config::{ImuSensor, LvdtSensor, RigConfig};
use crate::drivers::link::TimeSource;
use crate::mock::daq_emulator::{DaqEmulator, DaqEmulatorConfig, DaqEmulatorStats, DaqFault};
use crate::mock::imu_emulator::{
    BoomTruth, ImuBias, ImuEmulator, ImuEmulatorConfig, ImuEmulatorStats, ImuFault, ImuNoise,
};
use crate::slot::{SlotReader, SlotWriter, slot};

use super::{MockFault, MockRigError, MockRigOptions, SensorTruth};

/// Words of a [`SensorTruth`] in a slot.
pub const TRUTH_WORDS: usize = 14;

/// Where the emulated sensors are (stable symlinks to the current pseudo-terminals).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MockSensorPorts {
    /// The IMU (open it as `sensors.imu.port`).
    pub imu: PathBuf,
    /// The LVDT DAQ (open it as `sensors.lvdt.port`).
    pub daq: PathBuf,
}

impl MockSensorPorts {
    /// Points the config's `sensors.imu.port` and `sensors.lvdt.port` at the emulators, so
    /// `ImuReaderConfig::from_rig` / `LvdtReaderConfig::from_rig` open them.
    pub fn apply_to(&self, cfg: &mut RigConfig) {
        cfg.imu.link.port = self.imu.to_string_lossy().into_owned();
        cfg.lvdt.link.port = self.daq.to_string_lossy().into_owned();
    }
}

/// The truth slots the rig writes every step.
#[derive(Debug)]
pub(super) struct TruthFeed {
    imu: SlotWriter<SensorTruth, TRUTH_WORDS>,
    lvdt_volts: SlotWriter<f64, 1>,
    imu_reader: SlotReader<SensorTruth, TRUTH_WORDS>,
    lvdt_reader: SlotReader<f64, 1>,
    /// LVDT volts = (rest position + u − offset) / gain, all mm.
    rest_position_mm: f64,
    offset_mm: f64,
    gain_mm_per_volt: f64,
}

impl TruthFeed {
    pub(super) fn new(lvdt: &LvdtSensor, options: &MockRigOptions) -> Self {
        let (imu, imu_reader) = slot();
        let (lvdt_volts, lvdt_reader) = slot();
        Self {
            imu,
            lvdt_volts,
            imu_reader,
            lvdt_reader,
            rest_position_mm: options.lvdt.rest_position_m * 1e3,
            offset_mm: lvdt.calibration.offset_mm,
            gain_mm_per_volt: lvdt.calibration.gain_mm_per_volt,
        }
    }

    /// The LVDT's voltage for a centre displacement, by the inverse of the calibration.
    pub(super) fn volts_for_disp_m(&self, disp_m: f64) -> f64 {
        (self.rest_position_mm + disp_m * 1e3 - self.offset_mm) / self.gain_mm_per_volt
    }

    /// Publishes the (already delayed) truth for each emulator. Allocation-free.
    pub(super) fn publish(&mut self, imu: &SensorTruth, lvdt: &SensorTruth, now_ns: u64) {
        self.imu.write(*imu, now_ns);
        let volts = self.volts_for_disp_m(lvdt.disp_m);
        self.lvdt_volts.write(volts, now_ns);
    }

    /// The LVDT voltage last published.
    pub(super) fn published_volts(&self) -> Option<f64> {
        self.lvdt_reader.read().ok().flatten().map(|s| s.value)
    }

    fn imu_truth_fn(&self) -> crate::mock::imu_emulator::TruthFn<BoomTruth> {
        let reader = self.imu_reader.clone();
        // A read that keeps overlapping writes (practically never) repeats the last value.
        let last = Mutex::new(BoomTruth::AT_REST);
        Arc::new(move |_t_ns| {
            let mut last = last.lock().unwrap_or_else(PoisonError::into_inner);
            if let Ok(Some(s)) = reader.read() {
                *last = boom_truth(&s.value);
            }
            *last
        })
    }

    fn lvdt_truth_fn(&self) -> crate::mock::imu_emulator::TruthFn<f64> {
        let reader = self.lvdt_reader.clone();
        let at_rest = self.volts_for_disp_m(0.0);
        let last = Mutex::new(at_rest);
        Arc::new(move |_t_ns| {
            let mut last = last.lock().unwrap_or_else(PoisonError::into_inner);
            if let Ok(Some(s)) = reader.read() {
                *last = s.value;
            }
            *last
        })
    }
}

/// What the IMU emulator measures, from the sensor truth.
pub fn boom_truth(s: &SensorTruth) -> BoomTruth {
    BoomTruth {
        attitude_rad: s.attitude_rad,
        rate_rad_per_s: s.rate_rad_per_s,
        accel_m_per_s2: s.accel_m_per_s2,
        heave_up_m: s.heave_up_m,
        heave_velocity_up_m_per_s: s.heave_velocity_up_m_per_s,
        heave_accel_up_m_per_s2: s.heave_accel_up_m_per_s2,
    }
}

/// The IMU emulator's settings for the rig's IMU and `[mock.imu]` (latency zero: the rig
/// hands it the truth already delayed).
pub(super) fn imu_emulator_config(
    imu: &ImuSensor,
    options: &MockRigOptions,
    link_path: Option<PathBuf>,
) -> ImuEmulatorConfig {
    let o = &options.imu;
    ImuEmulatorConfig {
        link_path,
        mounting: imu.mounting,
        noise: ImuNoise {
            attitude_std_rad: o.attitude_noise_std_rad,
            gyro_std_rad_per_s: o.gyro_noise_std_rad_per_s,
            ..ImuNoise::default()
        },
        bias: ImuBias {
            attitude_rad: [o.roll_bias_rad, 0.0, 0.0],
            ..ImuBias::default()
        },
        seed: o.seed,
        ..ImuEmulatorConfig::default()
    }
}

/// The DAQ emulator's settings for the rig's LVDT channel and `[mock.lvdt]` (latency zero,
/// as for the IMU).
pub(super) fn daq_emulator_config(
    lvdt: &LvdtSensor,
    options: &MockRigOptions,
    link_path: Option<PathBuf>,
) -> DaqEmulatorConfig {
    let gain = lvdt.calibration.gain_mm_per_volt.abs();
    DaqEmulatorConfig {
        link_path,
        slave_id: lvdt.slave_id,
        register: lvdt.register,
        register_type: lvdt.register_type,
        word_order: lvdt.word_order,
        volts_per_count: lvdt
            .calibration
            .volts_per_count
            .unwrap_or(DaqEmulatorConfig::default().volts_per_count),
        noise_std_volts: options.lvdt.noise_std_m * 1e3 / gain,
        seed: options.lvdt.seed,
        ..DaqEmulatorConfig::default()
    }
}

/// A mock-rig fault as the emulator it goes to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum SensorFault {
    /// For the IMU.
    Imu(ImuFault),
    /// For the DAQ.
    Daq(DaqFault),
}

impl SensorFault {
    /// The emulator fault of `fault`; `None` if it is not a sensor fault.
    pub(super) fn of(fault: MockFault) -> Option<Self> {
        Some(match fault {
            MockFault::ImuUnplug => Self::Imu(ImuFault::Unplug),
            MockFault::ImuReplug => Self::Imu(ImuFault::Replug),
            MockFault::ImuGarbage {
                probability,
                max_len,
            } => Self::Imu(ImuFault::Garbage {
                probability,
                max_len,
            }),
            MockFault::ImuCrcErrors { probability } => {
                Self::Imu(ImuFault::CrcErrors { probability })
            }
            MockFault::ImuInvalidAttitude(on) => Self::Imu(ImuFault::InvalidAttitude(on)),
            MockFault::ImuStuck(on) => Self::Imu(ImuFault::Stuck(on)),
            MockFault::DaqTimeout(on) => Self::Daq(DaqFault::NoAnswer(on)),
            MockFault::DaqException(code) => Self::Daq(DaqFault::Exception(code)),
            MockFault::LvdtStuck(on) => Self::Daq(DaqFault::Stuck(on)),
            _ => return None,
        })
    }
}

/// The running emulators.
#[derive(Debug)]
pub(super) struct Sensors {
    pub imu: ImuEmulator,
    pub daq: DaqEmulator,
    pub ports: MockSensorPorts,
    /// Removes the link folder if the rig made it (declared last: dropped after the
    /// emulators).
    _dir: DirGuard,
}

/// Removes a folder the rig made when dropped.
#[derive(Debug)]
struct DirGuard(Option<PathBuf>);

impl Drop for DirGuard {
    fn drop(&mut self) {
        if let Some(dir) = &self.0 {
            let _ = std::fs::remove_dir_all(dir);
        }
    }
}

static DIR_COUNTER: AtomicU64 = AtomicU64::new(0);

impl Sensors {
    pub(super) fn start(
        runtime: &Handle,
        time: TimeSource,
        feed: &TruthFeed,
        imu: &ImuSensor,
        lvdt: &LvdtSensor,
        options: &MockRigOptions,
    ) -> Result<Self, MockRigError> {
        let (dir, made_dir) = match &options.sensor_link_dir {
            Some(d) => (d.clone(), None),
            None => {
                let n = DIR_COUNTER.fetch_add(1, Ordering::Relaxed);
                let d = std::env::temp_dir().join(format!("rigd-mock-{}-{n}", std::process::id()));
                (d.clone(), Some(d))
            }
        };
        std::fs::create_dir_all(&dir).map_err(|e| MockRigError::SensorDir {
            dir: dir.clone(),
            reason: e.to_string(),
        })?;
        let ports = MockSensorPorts {
            imu: dir.join("imu"),
            daq: dir.join("daq"),
        };
        let imu_config = imu_emulator_config(imu, options, Some(ports.imu.clone()));
        let daq_config = daq_emulator_config(lvdt, options, Some(ports.daq.clone()));
        // Made before the emulators, so a failed start removes the folder again.
        let dir_guard = DirGuard(made_dir);
        let imu = ImuEmulator::start(runtime, imu_config, feed.imu_truth_fn(), time.clone())?;
        let daq = DaqEmulator::start(runtime, daq_config, feed.lvdt_truth_fn(), time)?;
        Ok(Self {
            imu,
            daq,
            ports,
            _dir: dir_guard,
        })
    }

    /// Switches an emulator fault; `false` if `fault` is not a sensor fault.
    pub(super) fn apply(&self, fault: MockFault) -> bool {
        match SensorFault::of(fault) {
            Some(SensorFault::Imu(f)) => self.imu.inject(f),
            Some(SensorFault::Daq(f)) => self.daq.inject(f),
            None => return false,
        }
        true
    }

    pub(super) fn imu_stats(&self) -> ImuEmulatorStats {
        self.imu.stats()
    }

    pub(super) fn daq_stats(&self) -> DaqEmulatorStats {
        self.daq.stats()
    }

    /// Stops both emulators (their pseudo-terminals close), then removes the folder.
    pub(super) async fn stop(self) {
        let Self { imu, daq, _dir, .. } = self;
        imu.stop().await;
        daq.stop().await;
        drop(_dir);
    }
}
