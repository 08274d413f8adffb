//! The mock rig's simulated time: a [`MockClock`] that jumps to each tick deadline, paced so
//! it runs at most `scale`× faster than the wall clock (`scale` 0: as fast as the CPU
//! allows). On it the mock rig's sensors run in lock-step with the tick (the mock rig's
//! `lockstep` module), so nothing waits for anything on the wall clock and the speed changes
//! nothing in what the loop sees.
//!
//! Two holds keep a simulated run reproducible, both decided on the control thread's own
//! results and so at the same tick in every run:
//! - [`PacedClock::hold_when`]: the clock stops before the first tick at which a condition
//!   on the published status holds (the daemon's `--run`: parked with live sensors) until
//!   [`PacedClock::release`]; the run is queued meanwhile and starts at that tick.
//! - [`PacedClock::throttle_while`]: the clock waits while a condition holds (the record
//!   queue more than half full), so the simulation never outruns its recorder and drops
//!   nothing.
//!
//! Both are bounded in wall time (a minute for a hold; two seconds for the recorder, after
//! which the clock stops waiting for it), so nothing that goes wrong around them stops the
//! control thread for good. While held the control thread runs no tick — commands and the
//! e-stop switch wait for the next one — which is why these exist on the mock rig's
//! simulated time only (the daemon refuses `--time-scale` on hardware), where rig time
//! stands still meanwhile.
//!
//! Ticks never look late on it (lateness and compute time are measured on the mock clock),
//! so a slow machine or a debug build runs the rig slower than real time instead of tripping
//! the overrun rule.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};
use std::time::{Duration, Instant};

use crate::control::DeadlineClock;
use crate::hw::{Clock, MockClock, RigTime};

/// A condition the clock checks before each deadline (on the control thread).
pub type ClockCondition = Box<dyn Fn() -> bool + Send + Sync>;

/// Wall-time step of a held or throttled clock between two looks.
const HOLD_POLL: Duration = Duration::from_micros(200);

/// Longest wall-time hold: a hold the daemon never releases (it failed between the hold and
/// the release) must not stop the control thread for good.
const MAX_HOLD: Duration = Duration::from_secs(60);

/// Longest wall-time wait for the recorder at one deadline: a recorder that died with
/// records in its queue must not stop the control thread; past it records drop and are
/// counted, as in real time.
const MAX_THROTTLE: Duration = Duration::from_secs(2);

#[derive(Default)]
struct Holds {
    hold_when: OnceLock<ClockCondition>,
    /// Latched by `hold_when`, cleared by `release`.
    held: AtomicBool,
    /// `hold_when` fired once and is spent.
    spent: AtomicBool,
    released: AtomicBool,
    throttle: OnceLock<ClockCondition>,
    /// The throttle waited its bound once: the recorder is gone or far behind, records now
    /// drop (and are counted) rather than the clock crawling at one tick per bound.
    throttle_off: AtomicBool,
}

/// A mock clock paced against the wall clock, with the holds above.
#[derive(Clone)]
pub struct PacedClock {
    mock: MockClock,
    wall_start: Instant,
    scale: f64,
    holds: Arc<Holds>,
}

impl std::fmt::Debug for PacedClock {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PacedClock")
            .field("now", &self.mock.now())
            .field("scale", &self.scale)
            .finish_non_exhaustive()
    }
}

impl PacedClock {
    /// At rig time zero now; `scale` ≤ 0 or non-finite means unpaced.
    pub fn new(scale: f64) -> Self {
        Self {
            mock: MockClock::new(),
            wall_start: crate::hw::wall::now(),
            scale: if scale.is_finite() && scale > 0.0 {
                scale
            } else {
                0.0
            },
            holds: Arc::new(Holds::default()),
        }
    }

    /// The mock clock (clones share its time).
    pub fn mock(&self) -> &MockClock {
        &self.mock
    }

    /// Holds the clock before the first deadline at which `condition` is true, until
    /// [`Self::release`] (once; a second condition is refused with `false`).
    pub fn hold_when(&self, condition: ClockCondition) -> bool {
        self.holds.hold_when.set(condition).is_ok()
    }

    /// Whether the clock stands held by [`Self::hold_when`].
    pub fn is_held(&self) -> bool {
        self.holds.held.load(Ordering::Acquire)
    }

    /// Lets a held clock go on (and a hold that has not fired yet never fire).
    pub fn release(&self) {
        self.holds.released.store(true, Ordering::Release);
        self.holds.held.store(false, Ordering::Release);
    }

    /// Makes the clock wait before each deadline while `condition` is true (once).
    pub fn throttle_while(&self, condition: ClockCondition) -> bool {
        self.holds.throttle.set(condition).is_ok()
    }

    fn wait_for_holds(&self) {
        let h = &self.holds;
        if !h.released.load(Ordering::Acquire)
            && !h.spent.load(Ordering::Acquire)
            && h.hold_when.get().is_some_and(|c| c())
        {
            h.spent.store(true, Ordering::Release);
            h.held.store(true, Ordering::Release);
        }
        let started = crate::hw::wall::now();
        while h.held.load(Ordering::Acquire) && !h.released.load(Ordering::Acquire) {
            if started.elapsed() > MAX_HOLD {
                eprintln!(
                    "rigd: the simulated clock's hold was not released within {MAX_HOLD:?}; going on (this run may not be reproducible)"
                );
                self.release();
                break;
            }
            std::thread::sleep(HOLD_POLL);
        }
        if let Some(throttle) = h.throttle.get()
            && !h.throttle_off.load(Ordering::Acquire)
        {
            let started = crate::hw::wall::now();
            while throttle() {
                if started.elapsed() >= MAX_THROTTLE {
                    eprintln!(
                        "rigd: the recorder has not caught up within {MAX_THROTTLE:?}; the simulated clock no longer waits for it (records may drop, counted)"
                    );
                    h.throttle_off.store(true, Ordering::Release);
                    break;
                }
                std::thread::sleep(HOLD_POLL);
            }
        }
    }
}

impl Clock for PacedClock {
    fn now(&self) -> RigTime {
        self.mock.now()
    }
}

impl DeadlineClock for PacedClock {
    fn sleep_until(&self, deadline: RigTime) {
        self.wait_for_holds();
        if self.scale > 0.0 {
            let wall_at = Duration::from_secs_f64(deadline.as_secs_f64() / self.scale);
            let elapsed = crate::hw::wall::now().duration_since(self.wall_start);
            if wall_at > elapsed {
                std::thread::sleep(wall_at - elapsed);
            }
        }
        self.mock.sleep_until(deadline);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::AtomicU64;

    #[test]
    fn a_hold_stops_the_clock_at_the_first_deadline_its_condition_holds_until_released() {
        let clock = PacedClock::new(0.0);
        let ticks = Arc::new(AtomicU64::new(0));
        let seen = Arc::clone(&ticks);
        assert!(clock.hold_when(Box::new(move || seen.load(Ordering::Acquire) >= 3)));
        let runner = {
            let clock = clock.clone();
            let ticks = Arc::clone(&ticks);
            std::thread::spawn(move || {
                for k in 1..=10u64 {
                    clock.sleep_until(RigTime::from_millis(2 * k));
                    ticks.fetch_add(1, Ordering::AcqRel);
                }
            })
        };
        while !clock.is_held() {
            std::thread::sleep(Duration::from_millis(1));
        }
        std::thread::sleep(Duration::from_millis(20));
        // Three ticks done; the fourth deadline not reached while held.
        assert_eq!(ticks.load(Ordering::Acquire), 3);
        assert_eq!(clock.now(), RigTime::from_millis(6));
        clock.release();
        runner.join().unwrap();
        assert_eq!(ticks.load(Ordering::Acquire), 10);
        assert_eq!(clock.now(), RigTime::from_millis(20));
    }

    #[test]
    fn a_recorder_that_never_catches_up_holds_a_deadline_for_at_most_the_bound() {
        let clock = PacedClock::new(0.0);
        assert!(clock.throttle_while(Box::new(|| true)));
        let started = crate::hw::wall::now();
        clock.sleep_until(RigTime::from_millis(2));
        let waited = started.elapsed();
        assert!(waited >= MAX_THROTTLE, "{waited:?}");
        assert!(waited < MAX_THROTTLE + Duration::from_secs(1), "{waited:?}");
        assert_eq!(clock.now(), RigTime::from_millis(2));
        // From then on it does not wait for the recorder any more (records drop, counted).
        let again = crate::hw::wall::now();
        clock.sleep_until(RigTime::from_millis(4));
        assert!(again.elapsed() < Duration::from_millis(500));
    }
}
