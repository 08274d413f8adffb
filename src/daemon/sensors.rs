//! [`SensorInputs`] from the IMU and LVDT readers' latest-value slots.

use crate::control::{ImuRollSample, LvdtSample, SensorInputs};
use crate::drivers::modbus::LvdtSample as DaqSample;
use crate::drivers::modbus::reader::LvdtSlot;
use crate::drivers::sbg::reader::{AttitudeSample, AttitudeSlot};
use crate::hw::RigTime;
use crate::slot::{SlotBusy, Stamped};

/// Millimetres per metre: the DAQ path reports mm, the control loop works in m.
const MM_PER_M: f64 = 1000.0;

/// The control loop's sensor seam on the reader slots. A read that finds the writer in
/// mid-write (`SlotBusy`) counts as "no new sample": the last good sample is returned, and
/// the loop judges its age from `received_at`. Samples pass as the readers stamped them:
/// whether a sensor is stale or frozen is the supervisor's to judge (SAF-010, SAF-012).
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

/// One sensor's read for the tick: a new slot sample is converted by `convert`; with no new
/// sample, or a busy slot (counted in `busy_reads`), the last good sample stands.
fn read_latest<R, S: Copy>(
    read: Result<Option<Stamped<R>>, SlotBusy>,
    last: &mut Option<S>,
    busy_reads: &mut u64,
    convert: impl FnOnce(&R) -> S,
) -> Option<S> {
    match read {
        Ok(Some(s)) => *last = Some(convert(&s.value)),
        Ok(None) => {}
        Err(SlotBusy) => *busy_reads += 1,
    }
    *last
}

impl SensorInputs for SlotSensors {
    fn imu_roll(&mut self) -> Option<ImuRollSample> {
        read_latest(
            self.attitude.read(),
            &mut self.last_imu,
            &mut self.busy_reads,
            imu_roll_sample,
        )
    }

    fn lvdt(&mut self) -> Option<LvdtSample> {
        read_latest(
            self.lvdt.read(),
            &mut self.last_lvdt,
            &mut self.busy_reads,
            lvdt_sample,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn samples_pass_with_their_reader_stamps_and_the_last_stands_without_a_new_one() {
        let (mut att_w, att_r) = crate::slot::slot::<AttitudeSample, 9>();
        let (_lvdt_w, lvdt_r) = crate::slot::slot::<DaqSample, 7>();
        let mut sensors = SlotSensors::new(att_r, lvdt_r);
        assert_eq!(sensors.imu_roll(), None);
        assert_eq!(sensors.lvdt(), None);
        // A repeated value keeps its own stamp: freezing is the supervisor's to judge.
        for ms in [5u64, 10, 15] {
            let sample = AttitudeSample {
                roll_rad: 0.01,
                roll_usable: true,
                unchanged_samples: 3,
                received_ns: ms * 1_000_000,
                ..Default::default()
            };
            att_w.write(sample, ms * 1_000_000);
            let got = sensors.imu_roll().unwrap();
            assert_eq!(got.received_at, RigTime::from_millis(ms));
            assert_eq!(got.roll_rad, 0.01);
        }
        assert_eq!(
            sensors.imu_roll().unwrap().received_at,
            RigTime::from_millis(15)
        );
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
