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
    /// the reads, for an implementation that needs it. The default ignores it.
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

/// How many new samples a sensor delivers to the loop per second, counted over whole
/// windows of loop time. A sample is new when its reception stamp moved on since the last
/// tick, so a sensor that has gone silent reads 0 Hz (a frozen one, fresh stamps and the
/// same values, reads its rate: the supervisor judges the values). At most one sample per tick is seen, so the loop
/// rate is the ceiling. Fixed size, no allocation: one per sensor lives in the tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RateMeter {
    window_ns: u64,
    window_start: Option<RigTime>,
    count: u32,
    last_received: Option<RigTime>,
    rate_hz: f64,
}

impl RateMeter {
    /// Window of the daemon's sensor rates, s.
    pub const WINDOW_S: f64 = 1.0;

    /// A meter over windows of `window_s` (at least one nanosecond).
    pub fn new(window_s: f64) -> Self {
        Self {
            window_ns: ((window_s * 1e9) as u64).max(1),
            window_start: None,
            count: 0,
            last_received: None,
            rate_hz: f64::NAN,
        }
    }

    /// Notes the tick at `now`, whose latest sample was received at `received_at` (`None`:
    /// none ever). Returns the rate of the last whole window, Hz: NaN until one has passed.
    pub fn observe(&mut self, now: RigTime, received_at: Option<RigTime>) -> f64 {
        let Some(start) = self.window_start else {
            // The first tick opens the window; its sample belongs to no window counted.
            self.window_start = Some(now);
            self.last_received = received_at;
            return self.rate_hz;
        };
        if received_at.is_some() && received_at != self.last_received {
            self.count = self.count.saturating_add(1);
            self.last_received = received_at;
        }
        let elapsed_ns = now.nanos_since(start);
        if elapsed_ns >= self.window_ns {
            self.rate_hz = f64::from(self.count) / (elapsed_ns as f64 * 1e-9);
            self.window_start = Some(now);
            self.count = 0;
        }
        self.rate_hz
    }

    /// The rate of the last whole window, Hz (NaN until one has passed).
    pub fn rate_hz(&self) -> f64 {
        self.rate_hz
    }
}

impl Default for RateMeter {
    fn default() -> Self {
        Self::new(Self::WINDOW_S)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Ticks a meter at 500 Hz for `ticks`, with a new sample every `every` ticks (0: none).
    fn run(meter: &mut RateMeter, from_tick: u64, ticks: u64, every: u64) -> f64 {
        let mut rate = f64::NAN;
        for k in from_tick..from_tick + ticks {
            let now = RigTime::from_nanos(k * 2_000_000);
            let received =
                (every > 0).then(|| RigTime::from_nanos((k / every) * every * 2_000_000));
            rate = meter.observe(now, received);
        }
        rate
    }

    #[test]
    fn a_sensor_every_fifth_tick_at_500_hz_reads_100_hz_after_a_whole_window() {
        let mut m = RateMeter::new(1.0);
        assert!(run(&mut m, 0, 400, 5).is_nan(), "no whole window yet");
        let rate = run(&mut m, 400, 600, 5);
        assert!((rate - 100.0).abs() <= 1.0, "{rate}");
        // A second window at another rate replaces the first.
        let rate = run(&mut m, 1000, 501, 2);
        assert!((rate - 250.0).abs() <= 1.0, "{rate}");
    }

    #[test]
    fn a_silent_or_held_sensor_reads_zero() {
        let mut m = RateMeter::new(1.0);
        assert_eq!(run(&mut m, 0, 1001, 0), 0.0);
        // A stamp that stops moving on (the same sample read again) is one sample, then
        // none: the next window reads 0.
        let held = Some(RigTime::from_millis(3));
        let mut rate = f64::NAN;
        for k in 1001..2100u64 {
            rate = m.observe(RigTime::from_nanos(k * 2_000_000), held);
        }
        assert_eq!(rate, 0.0);
        assert_eq!(m.rate_hz(), 0.0);
    }
}
