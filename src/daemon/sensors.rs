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
/// the loop judges its age from `received_at`.
///
/// A frozen sensor — samples keep arriving but every value repeats for longer than the
/// configured time (`safety.imu_frozen_ms`, `safety.lvdt_frozen_ms`) while the drives are
/// engaged — carries no measurement: its samples count as received no later than that time
/// after the last change (or the engage), so the supervisor's staleness rules (SAF-010,
/// SAF-012) trip once that is older than the stale limit. At rest a quiet sensor may
/// legitimately repeat itself, so frozen time is not counted there (it would block
/// engaging).
#[derive(Debug)]
pub struct SlotSensors {
    attitude: AttitudeSlot,
    lvdt: LvdtSlot,
    last_imu: Option<ImuRollSample>,
    last_lvdt: Option<LvdtSample>,
    busy_reads: u64,
    imu_frozen: Freeze,
    lvdt_frozen: Freeze,
    engaged: bool,
}

/// When a sensor's values last changed, and how long they may stay the same.
#[derive(Debug, Clone, Copy)]
struct Freeze {
    limit_ns: u64,
    changed_at: Option<RigTime>,
}

impl Freeze {
    fn new(limit_s: f64) -> Self {
        Self {
            limit_ns: (limit_s * 1e9) as u64,
            changed_at: None,
        }
    }

    /// The reception time the loop may count for a sample received at `received_at`, which
    /// the reader counted `repeats` times unchanged and which is `same_as_last` as the
    /// previous sample read here. A sample this read skipped may have been the change, so a
    /// different value counts as one whatever the reader's count; at rest (`!engaged`)
    /// every sample counts as a change.
    fn judge(
        &mut self,
        received_at: RigTime,
        engaged: bool,
        repeats: u32,
        same_as_last: bool,
    ) -> RigTime {
        let changed = !engaged || repeats == 0 || !same_as_last;
        self.fresh_until(received_at, changed)
    }

    /// As [`Freeze::judge`], with the change already decided.
    fn fresh_until(&mut self, received_at: RigTime, changed: bool) -> RigTime {
        let since = match self.changed_at {
            Some(t) if !changed => t,
            _ => {
                self.changed_at = Some(received_at);
                received_at
            }
        };
        let limit = RigTime::from_nanos(since.as_nanos().saturating_add(self.limit_ns));
        received_at.min(limit)
    }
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
            imu_frozen: Freeze::new(d.imu_frozen_s),
            lvdt_frozen: Freeze::new(d.lvdt_frozen_s),
            engaged: true,
        }
    }

    /// With the frozen limits of `safety`.
    pub fn with_frozen_limits(mut self, safety: &crate::config::SafetyLimits) -> Self {
        self.imu_frozen = Freeze::new(safety.imu_frozen_s);
        self.lvdt_frozen = Freeze::new(safety.lvdt_frozen_s);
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

/// A control-loop sensor sample whose reception time the frozen-sensor check may hold back.
trait Judged: Copy {
    /// The measured value, compared with the previous sample's.
    fn value(&self) -> f64;
    /// When the host received it.
    fn received_at_mut(&mut self) -> &mut RigTime;
}

impl Judged for ImuRollSample {
    fn value(&self) -> f64 {
        self.roll_rad
    }
    fn received_at_mut(&mut self) -> &mut RigTime {
        &mut self.received_at
    }
}

impl Judged for LvdtSample {
    fn value(&self) -> f64 {
        self.disp_m
    }
    fn received_at_mut(&mut self) -> &mut RigTime {
        &mut self.received_at
    }
}

/// One sensor's read for the tick: a new slot sample is converted by `convert` (the sample
/// and the reader's repeat count) and its reception time judged by `freeze`; with no new
/// sample, or a busy slot (counted in `busy_reads`), the last good sample stands.
fn read_judged<R, S: Judged>(
    read: Result<Option<Stamped<R>>, SlotBusy>,
    last: &mut Option<S>,
    freeze: &mut Freeze,
    engaged: bool,
    busy_reads: &mut u64,
    convert: impl FnOnce(&R) -> (S, u32),
) -> Option<S> {
    match read {
        Ok(Some(s)) => {
            let (mut fresh, repeats) = convert(&s.value);
            let same = last.is_some_and(|p| p.value() == fresh.value());
            let at = fresh.received_at_mut();
            *at = freeze.judge(*at, engaged, repeats, same);
            *last = Some(fresh);
        }
        Ok(None) => {}
        Err(SlotBusy) => *busy_reads += 1,
    }
    *last
}

impl SensorInputs for SlotSensors {
    fn imu_roll(&mut self) -> Option<ImuRollSample> {
        read_judged(
            self.attitude.read(),
            &mut self.last_imu,
            &mut self.imu_frozen,
            self.engaged,
            &mut self.busy_reads,
            |a| (imu_roll_sample(a), a.unchanged_samples),
        )
    }

    fn lvdt(&mut self) -> Option<LvdtSample> {
        read_judged(
            self.lvdt.read(),
            &mut self.last_lvdt,
            &mut self.lvdt_frozen,
            self.engaged,
            &mut self.busy_reads,
            |l| (lvdt_sample(l), l.unchanged_polls),
        )
    }

    fn note_engaged(&mut self, engaged: bool) {
        self.engaged = engaged;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_frozen_imu_counts_as_received_no_later_than_the_limit_after_its_last_change() {
        let (mut att_w, att_r) = crate::slot::slot::<AttitudeSample, 9>();
        let (_lvdt_w, lvdt_r) = crate::slot::slot::<DaqSample, 7>();
        let limits = crate::config::SafetyLimits {
            imu_frozen_s: 0.012,
            ..Default::default()
        };
        let mut sensors = SlotSensors::new(att_r, lvdt_r).with_frozen_limits(&limits);
        let sample = |roll_rad: f64, unchanged: u32, ms: u64| AttitudeSample {
            roll_rad,
            roll_usable: true,
            unchanged_samples: unchanged,
            received_ns: ms * 1_000_000,
            ..Default::default()
        };
        let mut seen = Vec::new();
        // A change at 5 ms, then the same roll: fresh until 5 + 12 = 17 ms, held there;
        // a new value at 35 ms is fresh again.
        for (k, (roll, unchanged)) in [(0.01, 0), (0.01, 1), (0.01, 2), (0.01, 3), (0.01, 4)]
            .into_iter()
            .chain([(0.02, 0)])
            .enumerate()
        {
            let ms = 5 * (k as u64 + 1);
            att_w.write(sample(roll, unchanged, ms), ms * 1_000_000);
            seen.push(sensors.imu_roll().unwrap().received_at.as_nanos() / 1_000_000);
        }
        assert_eq!(seen, [5, 10, 15, 17, 17, 30]);
    }

    #[test]
    fn at_rest_repeated_values_are_not_frozen_time() {
        let (mut att_w, att_r) = crate::slot::slot::<AttitudeSample, 9>();
        let (_lvdt_w, lvdt_r) = crate::slot::slot::<DaqSample, 7>();
        let limits = crate::config::SafetyLimits {
            imu_frozen_s: 0.012,
            ..Default::default()
        };
        let mut sensors = SlotSensors::new(att_r, lvdt_r).with_frozen_limits(&limits);
        let mut seen = Vec::new();
        // Parked for 5 samples of one value, engaged from the 6th: frozen time counts from
        // the last sample before the engage (25 ms), so the samples are fresh until 37 ms.
        for k in 0..10u64 {
            let ms = 5 * (k + 1);
            sensors.note_engaged(k >= 5);
            let sample = AttitudeSample {
                roll_rad: 0.01,
                roll_usable: true,
                unchanged_samples: k as u32,
                received_ns: ms * 1_000_000,
                ..Default::default()
            };
            att_w.write(sample, ms * 1_000_000);
            seen.push(sensors.imu_roll().unwrap().received_at.as_nanos() / 1_000_000);
        }
        assert_eq!(seen, [5, 10, 15, 20, 25, 30, 35, 37, 37, 37]);
    }

    #[test]
    fn a_frozen_lvdt_counts_as_received_no_later_than_the_limit_after_its_last_change() {
        let (_att_w, att_r) = crate::slot::slot::<AttitudeSample, 9>();
        let (mut lvdt_w, lvdt_r) = crate::slot::slot::<DaqSample, 7>();
        let limits = crate::config::SafetyLimits {
            lvdt_frozen_s: 0.008,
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
        assert_eq!(seen, [5, 10, 13, 13]);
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
