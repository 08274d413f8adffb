//! The mock rig's scaled time: a [`MockClock`] that jumps to each tick deadline, paced so it
//! runs at most `scale`× faster than the wall clock (`scale` 0: as fast as the CPU allows).
//!
//! Ticks never look late on it (lateness and compute time are measured on the mock clock),
//! so a slow machine or a debug build runs the rig slower than real time instead of tripping
//! the overrun rule. The sensor emulators and readers run on wall-clock timers, so their
//! samples arrive `scale`× less often in rig time; above the rate the staleness limits allow
//! (see the report in `rigd --help`), the sensors look stale.

use std::time::{Duration, Instant};

use crate::control::DeadlineClock;
use crate::hw::{Clock, MockClock, RigTime};

/// A mock clock paced against the wall clock.
#[derive(Debug, Clone)]
pub struct PacedClock {
    mock: MockClock,
    wall_start: Instant,
    scale: f64,
}

impl PacedClock {
    /// At rig time zero now; `scale` ≤ 0 or non-finite means unpaced.
    pub fn new(scale: f64) -> Self {
        Self {
            mock: MockClock::new(),
            wall_start: Instant::now(),
            scale: if scale.is_finite() && scale > 0.0 {
                scale
            } else {
                0.0
            },
        }
    }

    /// The mock clock (clones share its time).
    pub fn mock(&self) -> &MockClock {
        &self.mock
    }
}

impl Clock for PacedClock {
    fn now(&self) -> RigTime {
        self.mock.now()
    }
}

impl DeadlineClock for PacedClock {
    fn sleep_until(&self, deadline: RigTime) {
        if self.scale > 0.0 {
            let wall_at = Duration::from_secs_f64(deadline.as_secs_f64() / self.scale);
            let elapsed = self.wall_start.elapsed();
            if wall_at > elapsed {
                std::thread::sleep(wall_at - elapsed);
            }
        }
        self.mock.sleep_until(deadline);
    }
}
