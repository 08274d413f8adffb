//! Injected time. The control loop, the CiA 402 master, the mock rig and the sensor readers all
//! take a [`RigTime`] from a [`Clock`], so a whole run can be stepped faster than real time with
//! a [`MockClock`]. Besides [`SystemClock`], only [`super::wall`] reads the wall clock, for host
//! matters (`clippy.toml` refuses it anywhere else).

use std::fmt;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

/// Nanoseconds since daemon start (or since a [`MockClock`] was made).
///
/// 2^64 ns is 584 years, so the arithmetic below saturates instead of wrapping only to stay
/// panic-free on corrupt input, never because a run could overflow it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct RigTime(u64);

impl RigTime {
    /// Time zero: the start of the run.
    pub const ZERO: Self = Self(0);

    /// From nanoseconds since start.
    pub const fn from_nanos(nanos: u64) -> Self {
        Self(nanos)
    }

    /// From microseconds since start.
    pub const fn from_micros(micros: u64) -> Self {
        Self(micros.saturating_mul(1_000))
    }

    /// From milliseconds since start.
    pub const fn from_millis(millis: u64) -> Self {
        Self(millis.saturating_mul(1_000_000))
    }

    /// Nanoseconds since start.
    pub const fn as_nanos(self) -> u64 {
        self.0
    }

    /// Seconds since start (for logs and reports, not for timing decisions).
    pub fn as_secs_f64(self) -> f64 {
        self.0 as f64 * 1e-9
    }

    /// This time plus `nanos`, saturating.
    #[must_use]
    pub const fn add_nanos(self, nanos: u64) -> Self {
        Self(self.0.saturating_add(nanos))
    }

    /// Nanoseconds from `earlier` to `self`; 0 if `earlier` is later.
    pub const fn nanos_since(self, earlier: Self) -> u64 {
        self.0.saturating_sub(earlier.0)
    }
}

impl fmt::Display for RigTime {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}.{:09} s",
            self.0 / 1_000_000_000,
            self.0 % 1_000_000_000
        )
    }
}

/// A source of [`RigTime`].
pub trait Clock {
    /// The current time. Must not block or allocate; called at least once per tick.
    fn now(&self) -> RigTime;
}

/// The real clock: a monotonic `Instant` taken at construction is time zero.
#[derive(Debug, Clone, Copy)]
pub struct SystemClock {
    start: Instant,
}

impl SystemClock {
    /// A clock whose zero is now.
    #[allow(clippy::disallowed_methods)] // the rig's real-time clock
    pub fn new() -> Self {
        Self {
            start: Instant::now(),
        }
    }
}

impl Default for SystemClock {
    fn default() -> Self {
        Self::new()
    }
}

impl Clock for SystemClock {
    #[allow(clippy::disallowed_methods)] // the rig's real-time clock
    fn now(&self) -> RigTime {
        let nanos = Instant::now().duration_since(self.start).as_nanos();
        RigTime(u64::try_from(nanos).unwrap_or(u64::MAX))
    }
}

/// A clock that only moves when told to. Clones share the same time, so a test keeps one
/// clone and hands others to the code under test.
#[derive(Debug, Clone, Default)]
pub struct MockClock {
    nanos: Arc<AtomicU64>,
}

impl MockClock {
    /// A mock clock at [`RigTime::ZERO`].
    pub fn new() -> Self {
        Self::default()
    }

    /// Moves time forward by `nanos` (saturating) and returns the new time.
    pub fn advance_nanos(&self, nanos: u64) -> RigTime {
        let mut current = self.nanos.load(Ordering::Acquire);
        loop {
            let next = current.saturating_add(nanos);
            match self.nanos.compare_exchange_weak(
                current,
                next,
                Ordering::AcqRel,
                Ordering::Acquire,
            ) {
                Ok(_) => return RigTime(next),
                Err(seen) => current = seen,
            }
        }
    }

    /// Sets the time. Moving backwards is allowed here (tests of stale timestamps use it);
    /// code under test must not assume it never happens with a mock clock.
    pub fn set(&self, time: RigTime) {
        self.nanos.store(time.0, Ordering::Release);
    }
}

impl Clock for MockClock {
    fn now(&self) -> RigTime {
        RigTime(self.nanos.load(Ordering::Acquire))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clones_of_a_mock_clock_share_time() {
        let clock = MockClock::new();
        let other = clock.clone();
        assert_eq!(other.now(), RigTime::ZERO);
        assert_eq!(clock.advance_nanos(2_000_000), RigTime::from_millis(2));
        assert_eq!(other.now(), RigTime::from_micros(2_000));
        other.set(RigTime::from_nanos(5));
        assert_eq!(clock.now().as_nanos(), 5);
    }

    #[test]
    fn rig_time_arithmetic_saturates() {
        let t = RigTime::from_nanos(u64::MAX - 1);
        assert_eq!(t.add_nanos(10).as_nanos(), u64::MAX);
        assert_eq!(RigTime::ZERO.nanos_since(t), 0);
        assert_eq!(
            RigTime::from_millis(3).nanos_since(RigTime::from_millis(1)),
            2_000_000
        );
        assert_eq!(
            RigTime::from_nanos(1_500_000_000).to_string(),
            "1.500000000 s"
        );
    }

    #[test]
    fn system_clock_is_monotonic() {
        let clock = SystemClock::new();
        let a = clock.now();
        let b = clock.now();
        assert!(b >= a);
    }
}
