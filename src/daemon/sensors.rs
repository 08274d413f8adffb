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
#[derive(Debug)]
pub struct SlotSensors {
    attitude: AttitudeSlot,
    lvdt: LvdtSlot,
    last_imu: Option<ImuRollSample>,
    last_lvdt: Option<LvdtSample>,
    busy_reads: u64,
}

impl SlotSensors {
    /// Reads `attitude` (IMU reader) and `lvdt` (LVDT reader).
    pub fn new(attitude: AttitudeSlot, lvdt: LvdtSlot) -> Self {
        Self {
            attitude,
            lvdt,
            last_imu: None,
            last_lvdt: None,
            busy_reads: 0,
        }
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

impl SensorInputs for SlotSensors {
    fn imu_roll(&mut self) -> Option<ImuRollSample> {
        match self.attitude.read() {
            Ok(Some(s)) => self.last_imu = Some(imu_roll_sample(&s.value)),
            Ok(None) => {}
            Err(_) => self.busy_reads += 1,
        }
        self.last_imu
    }

    fn lvdt(&mut self) -> Option<LvdtSample> {
        match self.lvdt.read() {
            Ok(Some(s)) => self.last_lvdt = Some(lvdt_sample(&s.value)),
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
