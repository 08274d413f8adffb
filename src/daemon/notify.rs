//! systemd integration (`Type=notify`): `READY=1` once the rig is parked with live sensors,
//! `WATCHDOG=1` at half of `WATCHDOG_USEC` while the control loop is healthy, `STOPPING=1`
//! at shutdown. Without `NOTIFY_SOCKET` (not started by systemd) every call does nothing.
//!
//! Healthy means: the control thread still runs, its status snapshots advance (the tick
//! counter grew since the last check), and it is not persistently late (at most half of
//! the ticks since the last check overran their deadline). Scattered overruns are the
//! supervisor's business (SAF-015 judges them in a row and parks the rig); the watchdog
//! only gives up on a loop that has stalled or is starved. Then systemd restarts the
//! service (`Restart=on-failure`); the drives' RPDO timeout has quick-stopped them by then.

use std::time::{Duration, Instant};

use sd_notify::NotifyState;

use crate::control::StatusSnapshot;

/// Tells systemd the daemon is ready.
pub fn ready(status: &str) {
    let _ = sd_notify::notify(&[NotifyState::Ready, NotifyState::Status(status)]);
}

/// Tells systemd the daemon is shutting down.
pub fn stopping() {
    let _ = sd_notify::notify(&[NotifyState::Stopping]);
}

/// Feeds the systemd watchdog while the control loop is healthy.
#[derive(Debug)]
pub struct Watchdog {
    interval: Option<Duration>,
    next_at: Instant,
    last_cycle: u64,
    last_overruns: u64,
}

impl Watchdog {
    /// A watchdog at half of systemd's `WATCHDOG_USEC` (disabled without it).
    pub fn from_env() -> Self {
        Self::with_interval(sd_notify::watchdog_enabled().map(|t| t / 2))
    }

    /// A watchdog fed every `interval` (`None`: never).
    pub fn with_interval(interval: Option<Duration>) -> Self {
        Self {
            interval,
            next_at: crate::hw::wall::now(),
            last_cycle: 0,
            last_overruns: 0,
        }
    }

    /// Whether the loop looks healthy in `s` compared with the previous check (and makes
    /// `s` the reference for the next).
    pub fn healthy(&mut self, s: &StatusSnapshot, thread_alive: bool) -> bool {
        let ticks = s.cycle.saturating_sub(self.last_cycle);
        let overruns = s.timing.overruns.saturating_sub(self.last_overruns);
        let persistently_late = overruns.saturating_mul(2) > ticks;
        self.last_cycle = s.cycle;
        self.last_overruns = s.timing.overruns;
        thread_alive && ticks > 0 && !persistently_late
    }

    /// Call often (every few ms … 100 ms): when an interval has passed and the loop is
    /// healthy, sends `WATCHDOG=1`. Returns whether it was fed.
    pub fn poll(&mut self, s: &StatusSnapshot, thread_alive: bool) -> bool {
        let Some(interval) = self.interval else {
            return false;
        };
        let now = crate::hw::wall::now();
        if now < self.next_at {
            return false;
        }
        self.next_at = now + interval;
        let ok = self.healthy(s, thread_alive);
        if ok {
            let _ = sd_notify::notify(&[NotifyState::Watchdog]);
        }
        ok
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_an_advancing_loop_that_is_not_persistently_late_is_healthy() {
        let mut w = Watchdog::with_interval(None);
        let mut s = StatusSnapshot::INITIAL;
        s.cycle = 100;
        assert!(w.healthy(&s, true));
        // Not advanced: the loop is stuck.
        assert!(!w.healthy(&s, true));
        s.cycle = 200;
        s.timing.overruns = 5;
        assert!(
            w.healthy(&s, true),
            "scattered overruns are SAF-015's business"
        );
        s.cycle = 300;
        s.timing.overruns = 56;
        assert!(!w.healthy(&s, true), "51 of 100 ticks late: starved");
        s.cycle = 400;
        assert!(w.healthy(&s, true));
        s.cycle = 500;
        assert!(!w.healthy(&s, false), "the control thread ended");
        // Without WATCHDOG_USEC nothing is ever sent.
        assert!(!w.poll(&s, true));
    }
}
