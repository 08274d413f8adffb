//! Host wall time: the one door to the wall clock besides [`super::SystemClock`], for what
//! concerns the host and not the rig — the daemon's start-up and park timeouts, the systemd
//! watchdog's pace, the tick's compute-time measurement, the serial readers' link timeouts
//! on the system clock, the recording's UTC start. Nothing about the rig is decided on it:
//! on simulated time the rig runs on a [`super::MockClock`] and these only bound how long the
//! host may take. `clippy.toml` refuses `Instant::now` and `SystemTime::now` everywhere else.

use std::time::{Instant, SystemTime, UNIX_EPOCH};

/// The host's monotonic clock now (a wall-time measurement or timeout).
#[allow(clippy::disallowed_methods)] // the door itself
pub fn now() -> Instant {
    Instant::now()
}

/// The host's monotonic clock now, as tokio's instant (timeouts of tasks on the system
/// clock).
pub fn tokio_now() -> tokio::time::Instant {
    tokio::time::Instant::from_std(now())
}

/// UTC now, ns since the Unix epoch (0 if the host clock is before 1970).
#[allow(clippy::disallowed_methods)] // the door itself
pub fn utc_now_ns() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| u64::try_from(d.as_nanos()).unwrap_or(u64::MAX))
}
