//! The IMU emulator's main-loop instants on its time source: a grid every period from the
//! first, caught up a few at a time after the task fell behind (a stall), as a timer skips
//! missed ticks.

/// A schedule of instants every `period_ns` on the emulator's time (ns): the first due at
/// the first call of [`CycleSchedule::due`], then on that grid. Instants more than
/// `max_behind` periods in the past are skipped (counted), as a timer skips missed ticks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CycleSchedule {
    period_ns: u64,
    max_behind: u64,
    next_ns: Option<u64>,
    skipped: u64,
}

impl CycleSchedule {
    /// Every `period_ns` (at least 1 ns); at most `max_behind` (at least 1) instants are
    /// caught up when the schedule falls behind.
    pub fn new(period_ns: u64, max_behind: u64) -> Self {
        Self {
            period_ns: period_ns.max(1),
            max_behind: max_behind.max(1),
            next_ns: None,
            skipped: 0,
        }
    }

    /// The next instant due, ns: the first call anchors the grid at `now_ns`.
    pub fn next_due(&mut self, now_ns: u64) -> u64 {
        *self.next_ns.get_or_insert(now_ns)
    }

    /// The instant due at `now_ns`, if one is (and moves on to the next); skips instants
    /// so that at most `max_behind` of them are still owed.
    pub fn due(&mut self, now_ns: u64) -> Option<u64> {
        let next = self.next_due(now_ns);
        if next > now_ns {
            return None;
        }
        let behind = (now_ns - next) / self.period_ns + 1;
        let next = if behind > self.max_behind {
            let skip = behind - self.max_behind;
            self.skipped += skip;
            next + skip * self.period_ns
        } else {
            next
        };
        self.next_ns = Some(next + self.period_ns);
        Some(next)
    }

    /// Instants skipped so far.
    pub fn skipped(&self) -> u64 {
        self.skipped
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_schedule_catches_up_a_few_instants_and_skips_the_rest() {
        let mut s = CycleSchedule::new(5, 3);
        assert_eq!(s.due(100), Some(100));
        assert_eq!(s.due(104), None);
        assert_eq!(s.next_due(104), 105);
        assert_eq!(s.due(112), Some(105));
        assert_eq!(s.due(112), Some(110));
        assert_eq!(s.due(112), None);
        // 115..=150 owed (8 instants): the oldest 5 are skipped, 3 caught up.
        assert_eq!(s.due(150), Some(140));
        assert_eq!(s.skipped(), 5);
        assert_eq!(s.due(150), Some(145));
        assert_eq!(s.due(150), Some(150));
        assert_eq!(s.due(150), None);
    }
}
