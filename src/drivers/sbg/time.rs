//! Device time stamps (doc section 8): a u32 µs counter since power-up that wraps every
//! 2³² µs ≈ 71.6 min, shared by all logs.
//!
//! Intervals are taken modulo 2³² and read as signed 32-bit values, which is correct for
//! gaps below ±35.8 min; [`TimeUnwrapper`] accumulates them into a 64-bit count. Logs that
//! carry a past time of validity (SHIP_MOTION_HP, ≈ 150 s old) step the count backwards
//! and the next current log steps it forwards again, so one unwrapper serves a whole
//! stream. Allocation-free.

/// µs per wrap of the device counter.
pub const WRAP_US: u64 = 1 << 32;

/// GPS week length, ms.
pub const GPS_WEEK_MS: f64 = 604_800_000.0;

/// Signed interval `later − earlier` in µs, modulo 2³².
#[inline]
pub fn delta_us(later: u32, earlier: u32) -> i32 {
    later.wrapping_sub(earlier) as i32
}

/// Keeps a 64-bit unwrapped µs count across wraps of the u32 device time stamp.
///
/// The first stamp seen is taken as is (so the count equals the device time until the
/// first wrap); every later stamp moves the count by its signed 32-bit difference to the
/// previous one.
#[derive(Debug, Clone, Copy, Default)]
pub struct TimeUnwrapper {
    last_us: Option<u32>,
    unwrapped_us: i64,
}

impl TimeUnwrapper {
    /// An unwrapper that has seen no stamp yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Feeds the next device stamp and returns its unwrapped value in µs. A stamp before the
    /// first one seen by more than the first stamp's value (only possible within the first
    /// ≈ 35 min after power-up, with a delayed log) would be negative and is clamped to 0;
    /// [`Self::unwrap_signed_us`] gives the unclamped value.
    pub fn unwrap_us(&mut self, time_stamp_us: u32) -> u64 {
        self.unwrap_signed_us(time_stamp_us).max(0) as u64
    }

    /// As [`Self::unwrap_us`], without clamping.
    pub fn unwrap_signed_us(&mut self, time_stamp_us: u32) -> i64 {
        self.unwrapped_us = match self.last_us {
            None => i64::from(time_stamp_us),
            Some(last) => self.unwrapped_us + i64::from(delta_us(time_stamp_us, last)),
        };
        self.last_us = Some(time_stamp_us);
        self.unwrapped_us
    }

    /// The last unwrapped value, if any stamp was fed.
    pub fn last_unwrapped_us(&self) -> Option<i64> {
        self.last_us.map(|_| self.unwrapped_us)
    }

    /// Forgets all history (e.g. after the device rebooted).
    pub fn reset(&mut self) {
        *self = Self::default();
    }
}

/// GPS time of week in ms at device stamp `time_stamp_us`, from a UTC_TIME log that paired
/// `utc_time_stamp_us` with `utc_gps_tow_ms` (doc section 8); wrapped into [0, 604 800 000).
pub fn gps_tow_ms_at(time_stamp_us: u32, utc_time_stamp_us: u32, utc_gps_tow_ms: u32) -> f64 {
    let tow =
        f64::from(utc_gps_tow_ms) + f64::from(delta_us(time_stamp_us, utc_time_stamp_us)) / 1000.0;
    tow.rem_euclid(GPS_WEEK_MS)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unwraps_across_2_pow_32() {
        let mut u = TimeUnwrapper::new();
        let start = u32::MAX - 9_999; // 10 ms before the wrap
        assert_eq!(u.unwrap_us(start), u64::from(start));
        // 5 ms steps through the wrap.
        let mut expected = u64::from(start);
        let mut ts = start;
        for _ in 0..10 {
            ts = ts.wrapping_add(5_000);
            expected += 5_000;
            assert_eq!(u.unwrap_us(ts), expected);
        }
        assert!(expected > WRAP_US);
        assert_eq!(expected % WRAP_US, u64::from(ts));
    }

    #[test]
    fn several_wraps_and_backward_steps() {
        let mut u = TimeUnwrapper::new();
        let step = 1u32 << 30; // 17.9 min, below the 35.8 min limit
        let mut ts = 0u32;
        u.unwrap_us(ts);
        for k in 1..=12u64 {
            ts = ts.wrapping_add(step);
            assert_eq!(u.unwrap_us(ts), k * u64::from(step));
        }
        assert_eq!(u.last_unwrapped_us(), Some(3 * (1 << 32)));
        // A delayed log 150 s in the past, then the current time again.
        let back = ts.wrapping_sub(150_000_000);
        assert_eq!(u.unwrap_us(back), 3 * (1 << 32) - 150_000_000);
        assert_eq!(u.unwrap_us(ts.wrapping_add(5_000)), 3 * (1 << 32) + 5_000);
    }

    #[test]
    fn negative_start_is_clamped_and_signed_value_kept() {
        let mut u = TimeUnwrapper::new();
        u.unwrap_us(100);
        let mut v = u;
        assert_eq!(u.unwrap_us(50u32.wrapping_sub(100)), 0);
        assert_eq!(v.unwrap_signed_us(50u32.wrapping_sub(100)), -50);
        u.reset();
        assert_eq!(u.last_unwrapped_us(), None);
    }

    #[test]
    fn gps_tow_follows_the_device_clock_and_wraps_the_week() {
        // UTC log at device 1 s with TOW 10 s; a log 2.5 ms later.
        assert_eq!(gps_tow_ms_at(1_002_500, 1_000_000, 10_000), 10_002.5);
        // Across the device wrap.
        assert_eq!(gps_tow_ms_at(1_000, u32::MAX - 999, 10_000), 10_002.0);
        // Across the end of the GPS week.
        assert_eq!(gps_tow_ms_at(3_000_000, 1_000_000, 604_799_000), 1_000.0);
    }
}
