//! The sensor seam of the control loop: the latest IMU roll and LVDT displacement samples,
//! read once per tick through [`SensorInputs`].
//!
//! In the daemon the readers (tokio tasks) write latest-value slots and the loop reads them;
//! here the seam is a trait so the loop does not depend on the slot type, and
//! [`ManualSensors`] is the in-process implementation for tests, the mock rig and offline
//! simulation. Freshness is judged by the loop from `received_at` (host time on the injected
//! clock), never by the reader.

use crate::hw::RigTime;

/// The latest boom-roll sample of the IMU (sbgECom EKF Euler).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ImuRollSample {
    /// Boom roll, rad (rig frame: positive lifts the left side).
    pub roll_rad: f64,
    /// The IMU reports its attitude solution valid.
    pub valid: bool,
    /// Device time stamp of the sample, ns (the IMU's own clock; recorded, not compared).
    pub device_time_ns: u64,
    /// When the host received it, on the loop's clock.
    pub received_at: RigTime,
}

/// The latest boom-centre displacement from the LVDT DAQ.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LvdtSample {
    /// Boom-centre displacement u along the rod, m (positive up, zero at rest).
    pub disp_m: f64,
    /// The DAQ reports the reading valid (in its measuring range, no link error).
    pub valid: bool,
    /// When the host received it, on the loop's clock.
    pub received_at: RigTime,
}

/// Where the tick gets the latest sensor samples. Called once per tick each; must not block
/// or allocate. `None` means no sample has ever arrived.
pub trait SensorInputs {
    /// The latest IMU roll sample.
    fn imu_roll(&mut self) -> Option<ImuRollSample>;
    /// The latest LVDT sample.
    fn lvdt(&mut self) -> Option<LvdtSample>;

    /// Whether the drives are engaged (Engaging, Running, Parking) this tick, told before
    /// the reads. Lets an implementation judge things that only make sense while the boom
    /// moves, such as frozen values. The default ignores it.
    fn note_engaged(&mut self, _engaged: bool) {}
}

/// Sensor inputs set by hand: the owner writes samples between ticks (tests, the mock rig's
/// in-process feeder, offline simulation).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ManualSensors {
    /// The latest IMU sample, if any.
    pub imu: Option<ImuRollSample>,
    /// The latest LVDT sample, if any.
    pub lvdt: Option<LvdtSample>,
}

impl ManualSensors {
    /// No samples yet.
    pub const fn new() -> Self {
        Self {
            imu: None,
            lvdt: None,
        }
    }

    /// Stores a valid IMU roll sample received at `now`.
    pub fn set_imu_roll(&mut self, roll_rad: f64, now: RigTime) {
        self.imu = Some(ImuRollSample {
            roll_rad,
            valid: true,
            device_time_ns: now.as_nanos(),
            received_at: now,
        });
    }

    /// Stores a valid LVDT sample received at `now`.
    pub fn set_lvdt(&mut self, disp_m: f64, now: RigTime) {
        self.lvdt = Some(LvdtSample {
            disp_m,
            valid: true,
            received_at: now,
        });
    }
}

impl SensorInputs for ManualSensors {
    fn imu_roll(&mut self) -> Option<ImuRollSample> {
        self.imu
    }

    fn lvdt(&mut self) -> Option<LvdtSample> {
        self.lvdt
    }
}
