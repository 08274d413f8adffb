//! Deadline keeping: a fixed-bucket histogram of wake-up lateness (how long after its absolute
//! deadline a tick started), with percentiles, maximum and overrun count. Allocation-free;
//! recording is a few integer operations.
//!
//! Buckets: 1 µs wide up to 100 µs, 10 µs wide up to 1 ms, 100 µs wide up to 10 ms, 1 ms wide
//! up to 100 ms, then one overflow bucket. A percentile is reported as the upper edge of its
//! bucket (never optimistic), capped at the exact maximum.

/// Number of histogram buckets (including the overflow bucket).
pub const BUCKETS: usize = 100 + 90 + 90 + 90 + 1;

/// Bucket index of a lateness in ns.
fn bucket(lateness_ns: u64) -> usize {
    let us = lateness_ns / 1_000;
    match us {
        0..100 => us as usize,
        100..1_000 => 100 + ((us - 100) / 10) as usize,
        1_000..10_000 => 190 + ((us - 1_000) / 100) as usize,
        10_000..100_000 => 280 + ((us - 10_000) / 1_000) as usize,
        _ => BUCKETS - 1,
    }
}

/// Upper edge of bucket `b`, ns.
fn bucket_upper_ns(b: usize) -> u64 {
    let us = match b {
        0..100 => b as u64 + 1,
        100..190 => 100 + (b as u64 - 99) * 10,
        190..280 => 1_000 + (b as u64 - 189) * 100,
        280..370 => 10_000 + (b as u64 - 279) * 1_000,
        _ => u64::MAX / 1_000,
    };
    us * 1_000
}

/// Summary of the lateness seen so far.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct LatenessStats {
    /// Ticks recorded.
    pub ticks: u64,
    /// Median lateness (bucket upper edge, capped at the maximum), ns.
    pub p50_ns: u64,
    /// 99th percentile, ns.
    pub p99_ns: u64,
    /// Largest lateness, ns.
    pub max_ns: u64,
    /// Ticks that started a whole period or more after their deadline.
    pub overruns: u64,
    /// Deadlines skipped entirely after an overrun (no tick ran for them).
    pub skipped_deadlines: u64,
}

/// The histogram.
#[derive(Debug, Clone)]
pub struct LatenessHistogram {
    counts: [u64; BUCKETS],
    ticks: u64,
    max_ns: u64,
    overruns: u64,
    skipped: u64,
}

impl Default for LatenessHistogram {
    fn default() -> Self {
        Self::new()
    }
}

impl LatenessHistogram {
    /// Empty.
    pub const fn new() -> Self {
        Self {
            counts: [0; BUCKETS],
            ticks: 0,
            max_ns: 0,
            overruns: 0,
            skipped: 0,
        }
    }

    /// Records one tick's lateness; `overrun` if it started a period or more late.
    pub fn record(&mut self, lateness_ns: u64, overrun: bool) {
        self.counts[bucket(lateness_ns)] += 1;
        self.ticks += 1;
        self.max_ns = self.max_ns.max(lateness_ns);
        if overrun {
            self.overruns += 1;
        }
    }

    /// Counts deadlines skipped after an overrun.
    pub fn record_skipped(&mut self, deadlines: u64) {
        self.skipped += deadlines;
    }

    /// The lateness below which a fraction `q` (0..=1) of ticks fall, ns.
    pub fn percentile_ns(&self, q: f64) -> u64 {
        if self.ticks == 0 {
            return 0;
        }
        let rank = ((q.clamp(0.0, 1.0) * self.ticks as f64).ceil() as u64).max(1);
        let mut seen = 0;
        for (b, &c) in self.counts.iter().enumerate() {
            seen += c;
            if seen >= rank {
                return bucket_upper_ns(b).min(self.max_ns);
            }
        }
        self.max_ns
    }

    /// Summary.
    pub fn stats(&self) -> LatenessStats {
        LatenessStats {
            ticks: self.ticks,
            p50_ns: self.percentile_ns(0.50),
            p99_ns: self.percentile_ns(0.99),
            max_ns: self.max_ns,
            overruns: self.overruns,
            skipped_deadlines: self.skipped,
        }
    }

    /// Back to empty.
    pub fn clear(&mut self) {
        *self = Self::new();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bucket_edges_are_contiguous_and_monotonic() {
        let mut prev_upper = 0;
        for b in 0..BUCKETS - 1 {
            let upper = bucket_upper_ns(b);
            assert!(upper > prev_upper);
            // Everything just below the upper edge lands in b, the edge itself in b + 1.
            assert_eq!(bucket(upper - 1), b, "{b}");
            assert_eq!(bucket(upper), b + 1, "{b}");
            prev_upper = upper;
        }
        assert_eq!(bucket(u64::MAX), BUCKETS - 1);
    }

    #[test]
    fn percentiles_of_a_known_distribution() {
        let mut h = LatenessHistogram::new();
        // 98 ticks at 3.5 µs, one at 250 µs, one at 4 ms (an overrun at 500 Hz is 2 ms).
        for _ in 0..98 {
            h.record(3_500, false);
        }
        h.record(250_000, false);
        h.record(4_000_000, true);
        let s = h.stats();
        assert_eq!(s.ticks, 100);
        assert_eq!(s.p50_ns, 4_000);
        assert_eq!(s.p99_ns, 260_000);
        assert_eq!(s.max_ns, 4_000_000);
        assert_eq!(s.overruns, 1);
        assert_eq!(h.percentile_ns(1.0), 4_000_000);
        assert_eq!(LatenessHistogram::new().stats(), LatenessStats::default());
    }
}
