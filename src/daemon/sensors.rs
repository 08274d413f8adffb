//! [`SensorInputs`] from the IMU and LVDT readers' latest-value slots.

use crate::control::{ImuRollSample, LvdtSample, SensorInputs};
use crate::drivers::modbus::LvdtSample as DaqSample;
use crate::drivers::modbus::reader::LvdtSlot;
use crate::drivers::sbg::reader::{AttitudeSample, AttitudeSlot};
use crate::hw::RigTime;

/// Millimetres per metre: the DAQ path reports mm, the control loop works in m.
const MM_PER_M: f64 = 1000.0;

/// The control loop's sensor seam on the reader slots. A read that finds the writer in
/// mid-write (`SlotBusy`) counts as "no new sample": the last good sample is returned, and
/// the loop judges its age from `received_at`.
///
/// A frozen sensor — samples keep arriving but every value repeats, for at least the
/// configured count (`safety.imu_frozen_samples`, `safety.lvdt_frozen_polls`) — carries no
/// measurement: its samples keep the reception time of the sample at which it froze, so
/// the supervisor's staleness rules (SAF-010, SAF-012) trip once that is older than the stale
/// limit.
#[derive(Debug)]
pub struct SlotSensors {
    attitude: AttitudeSlot,
    lvdt: LvdtSlot,
    last_imu: Option<ImuRollSample>,
    last_lvdt: Option<LvdtSample>,
    busy_reads: u64,
    imu_frozen_samples: u32,
    lvdt_frozen_polls: u32,
}

impl SlotSensors {
    /// Reads `attitude` (IMU reader) and `lvdt` (LVDT reader), with the default frozen
    /// limits of [`crate::config::SafetyLimits`].
    pub fn new(attitude: AttitudeSlot, lvdt: LvdtSlot) -> Self {
        let d = crate::config::SafetyLimits::default();
        Self {
            attitude,
            lvdt,
            last_imu: None,
            last_lvdt: None,
            busy_reads: 0,
            imu_frozen_samples: d.imu_frozen_samples,
            lvdt_frozen_polls: d.lvdt_frozen_polls,
        }
    }

    /// With the frozen limits of `safety`.
    pub fn with_frozen_limits(mut self, safety: &crate::config::SafetyLimits) -> Self {
        self.imu_frozen_samples = safety.imu_frozen_samples;
        self.lvdt_frozen_polls = safety.lvdt_frozen_polls;
        self
    }

    /// Reads that found a slot busy (the writer preempted mid-write) so far.
    pub fn busy_reads(&self) -> u64 {
        self.busy_reads
    }
}

/// The control loop's IMU sample of a reader sample.
pub fn imu_roll_sample(a: &AttitudeSample) -> ImuRollSample {
    ImuRollSample {
        roll_rad: a.roll_rad,
        valid: a.roll_usable,
        device_time_ns: a.device_time_us.saturating_mul(1_000),
        received_at: RigTime::from_nanos(a.received_ns),
    }
}

/// The control loop's LVDT sample of a reader sample (mm → m).
pub fn lvdt_sample(s: &DaqSample) -> LvdtSample {
    LvdtSample {
        disp_m: s.displacement_mm / MM_PER_M,
        valid: s.valid && s.displacement_mm.is_finite(),
        received_at: RigTime::from_nanos(s.received_ns),
    }
}

/// `fresh`, unless the sensor has repeated itself `unchanged` ≥ `limit` times in a row:
/// then `fresh` with the reception time the previous sample had (it froze at or before it).
fn unless_frozen<T: Copy>(
    fresh: T,
    previous: Option<T>,
    unchanged: u32,
    limit: u32,
    received_at: impl Fn(&mut T) -> &mut RigTime,
) -> T {
    match previous {
        Some(mut prev) if unchanged >= limit => {
            let mut out = fresh;
            *received_at(&mut out) = *received_at(&mut prev);
            out
        }
        _ => fresh,
    }
}

impl SensorInputs for SlotSensors {
    fn imu_roll(&mut self) -> Option<ImuRollSample> {
        match self.attitude.read() {
            Ok(Some(s)) => {
                let fresh = imu_roll_sample(&s.value);
                self.last_imu = Some(unless_frozen(
                    fresh,
                    self.last_imu,
                    s.value.unchanged_samples,
                    self.imu_frozen_samples,
                    |x| &mut x.received_at,
                ));
            }
            Ok(None) => {}
            Err(_) => self.busy_reads += 1,
        }
        self.last_imu
    }

    fn lvdt(&mut self) -> Option<LvdtSample> {
        match self.lvdt.read() {
            Ok(Some(s)) => {
                let fresh = lvdt_sample(&s.value);
                self.last_lvdt = Some(unless_frozen(
                    fresh,
                    self.last_lvdt,
                    s.value.unchanged_polls,
                    self.lvdt_frozen_polls,
                    |x| &mut x.received_at,
                ));
            }
            Ok(None) => {}
            Err(_) => self.busy_reads += 1,
        }
        self.last_lvdt
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_frozen_imu_keeps_the_reception_time_at_which_it_froze() {
        let (mut att_w, att_r) = crate::slot::slot::<AttitudeSample, 9>();
        let (_lvdt_w, lvdt_r) = crate::slot::slot::<DaqSample, 7>();
        let limits = crate::config::SafetyLimits {
            imu_frozen_samples: 3,
            ..Default::default()
        };
        let mut sensors = SlotSensors::new(att_r, lvdt_r).with_frozen_limits(&limits);
        let sample = |unchanged: u32, ms: u64| AttitudeSample {
            roll_rad: 0.01,
            roll_usable: true,
            unchanged_samples: unchanged,
            received_ns: ms * 1_000_000,
            ..Default::default()
        };
        let mut seen = Vec::new();
        // Unchanged counts 0, 1, 2 are below the limit: each sample is fresh. From 3 on the
        // IMU is frozen: the time stays at the last sample received before the limit.
        for (k, unchanged) in [0, 1, 2, 3, 4, 5, 0].into_iter().enumerate() {
            let ms = 5 * (k as u64 + 1);
            att_w.write(sample(unchanged, ms), ms * 1_000_000);
            seen.push(sensors.imu_roll().unwrap().received_at.as_nanos() / 1_000_000);
        }
        assert_eq!(seen, [5, 10, 15, 15, 15, 15, 35]);
    }

    #[test]
    fn a_frozen_lvdt_keeps_the_reception_time_at_which_it_froze() {
        let (_att_w, att_r) = crate::slot::slot::<AttitudeSample, 9>();
        let (mut lvdt_w, lvdt_r) = crate::slot::slot::<DaqSample, 7>();
        let limits = crate::config::SafetyLimits {
            lvdt_frozen_polls: 2,
            ..Default::default()
        };
        let mut sensors = SlotSensors::new(att_r, lvdt_r).with_frozen_limits(&limits);
        let mut seen = Vec::new();
        for (k, unchanged) in [0, 1, 2, 3].into_iter().enumerate() {
            let ms = 5 * (k as u64 + 1);
            let s = DaqSample {
                displacement_mm: 1.0,
                valid: true,
                unchanged_polls: unchanged,
                received_ns: ms * 1_000_000,
                ..Default::default()
            };
            lvdt_w.write(s, ms * 1_000_000);
            seen.push(sensors.lvdt().unwrap().received_at.as_nanos() / 1_000_000);
        }
        assert_eq!(seen, [5, 10, 10, 10]);
    }

    #[test]
    fn lvdt_millimetres_become_metres_and_keep_the_host_stamp() {
        let s = DaqSample {
            raw: 0.0,
            volts: 0.0,
            position_mm: 112.0,
            displacement_mm: 12.5,
            valid: true,
            unchanged_polls: 0,
            requested_ns: 1_000,
            received_ns: 2_000_000,
        };
        let c = lvdt_sample(&s);
        assert!((c.disp_m - 0.0125).abs() < 1e-15);
        assert!(c.valid);
        assert_eq!(c.received_at, RigTime::from_millis(2));
        let bad = lvdt_sample(&DaqSample {
            displacement_mm: f64::NAN,
            ..s
        });
        assert!(!bad.valid);
    }
}
