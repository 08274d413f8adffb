//! The sensor gate of the mock rig's [`super::clock::PacedClock`]: before the clock jumps to
//! a tick deadline `D` it waits (wall time) until each sensor's latest sample was received
//! at rig time ≥ `D − lag`, so a rig clock that runs faster than the wall clock, or a
//! control thread that out-runs the sensor tasks on a loaded machine, never makes the
//! sensors look stale to the supervisor (SAF-010/SAF-012).
//!
//! A real fault still shows: each channel's wait is bounded. It times out after `max_wait`
//! of wall time during which the sensors' tokio runtime also ran a heartbeat task at least
//! [`MIN_HEARTBEATS`] times: a machine so loaded that the reader tasks hardly run stretches
//! the wait instead of faking a fault. When it times out (IMU unplugged, DAQ not answering)
//! the gate stops waiting for that channel until it
//! delivers a fresh sample again, so the clock runs on and the supervisor sees the samples
//! age past the stale limit — one timeout per fault, not one per tick. A channel that has
//! never delivered is not waited for either (start-up: the readers are still connecting).
//!
//! The price: a sensor outage shorter than the wait (about a second of wall time) is
//! hidden on this clock — the rig time stands still while the sensor is away, so nothing
//! ages and no rule trips. Fault tests therefore keep a fault on until the rule has
//! tripped; the wall clock (no `--time-scale`) shows short outages as they are.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use crate::config::SafetyLimits;
use crate::drivers::modbus::reader::LvdtSlot;
use crate::drivers::sbg::reader::AttitudeSlot;
use crate::hw::RigTime;

/// Longest wall-clock wait for one channel at one deadline before it counts as a fault.
/// Long enough that a loaded 2-core machine running a debug build does not time out on a
/// healthy sensor (its tasks are late by tens of ms at worst), short enough that a test of
/// a real fault costs only about a second.
pub const DEFAULT_MAX_WAIT: Duration = Duration::from_secs(1);

/// Heartbeats (1 ms ticks of a task on the sensors' runtime) a timed-out wait must have
/// seen: the runtime had a few hundred chances to run the reader, and it delivered nothing.
pub const MIN_HEARTBEATS: u64 = 300;

/// A wait times out after this many `max_wait`s whatever the heartbeat says (a runtime that
/// has stopped must not hold the clock forever).
const HARD_WAIT_FACTOR: u32 = 20;

/// Wall-clock step between two looks at a slot while waiting.
const POLL_STEP: Duration = Duration::from_micros(100);

/// Where a channel's latest sample comes from: its reception time, rig ns (`None`: no
/// sample yet, or the slot was being written and had nothing older to give).
pub trait GateSource: Send + Sync {
    /// Reception time of the latest sample, ns of the rig clock.
    fn latest_received_ns(&self) -> Option<u64>;
}

impl GateSource for AttitudeSlot {
    fn latest_received_ns(&self) -> Option<u64> {
        self.read().ok().flatten().map(|s| s.value.received_ns)
    }
}

impl GateSource for LvdtSlot {
    fn latest_received_ns(&self) -> Option<u64> {
        self.read().ok().flatten().map(|s| s.value.received_ns)
    }
}

/// One channel's gate counters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ChannelStats {
    /// Deadlines at which the gate looked at this channel.
    pub checks: u64,
    /// Of those, deadlines where it had to wait for a fresh sample.
    pub waits: u64,
    /// Waits that timed out (the channel counted as faulted from then on).
    pub timeouts: u64,
    /// Times the channel became gated: its first fresh sample, and each recovery after a
    /// timeout.
    pub armings: u64,
    /// Total wall time spent waiting, ns.
    pub waited_ns: u64,
    /// Longest single wait, ns.
    pub max_wait_ns: u64,
    /// The deadline (rig time, ns) of the last wait that timed out (0: none).
    pub last_timeout_at_ns: u64,
    /// Not gated now (no fresh sample yet, or timed out and not recovered).
    pub ungated: bool,
}

/// The gate's counters, per channel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SensorGateStats {
    /// The IMU's attitude slot.
    pub imu: ChannelStats,
    /// The LVDT reader's sample slot.
    pub lvdt: ChannelStats,
}

struct Channel {
    source: Box<dyn GateSource>,
    lag_ns: u64,
    gated: bool,
    stats: ChannelStats,
}

impl Channel {
    fn new(source: Box<dyn GateSource>, lag_ns: u64) -> Self {
        Self {
            source,
            lag_ns,
            gated: false,
            stats: ChannelStats {
                ungated: true,
                ..ChannelStats::default()
            },
        }
    }

    fn fresh(&self, deadline_ns: u64) -> bool {
        self.source
            .latest_received_ns()
            .is_some_and(|t| t >= deadline_ns.saturating_sub(self.lag_ns))
    }

    /// Waits until fresh for `deadline_ns`, or `max_wait` (wall) and `MIN_HEARTBEATS` of
    /// `heartbeat` (if any) have passed.
    fn wait(&mut self, deadline_ns: u64, max_wait: Duration, heartbeat: Option<&AtomicU64>) {
        self.stats.checks += 1;
        if self.fresh(deadline_ns) {
            if !self.gated {
                self.gated = true;
                self.stats.armings += 1;
                self.stats.ungated = false;
            }
            return;
        }
        if !self.gated {
            return;
        }
        self.stats.waits += 1;
        let start = Instant::now();
        let beats = || heartbeat.map_or(0, |h| h.load(Ordering::Relaxed));
        let beats_at_start = beats();
        let ok = loop {
            std::thread::sleep(POLL_STEP);
            if self.fresh(deadline_ns) {
                break true;
            }
            let runtime_ran =
                heartbeat.is_none() || beats().wrapping_sub(beats_at_start) >= MIN_HEARTBEATS;
            let waited = start.elapsed();
            if (waited >= max_wait && runtime_ran) || waited >= max_wait * HARD_WAIT_FACTOR {
                break false;
            }
        };
        let waited = u64::try_from(start.elapsed().as_nanos()).unwrap_or(u64::MAX);
        self.stats.waited_ns = self.stats.waited_ns.saturating_add(waited);
        self.stats.max_wait_ns = self.stats.max_wait_ns.max(waited);
        if !ok {
            self.gated = false;
            self.stats.timeouts += 1;
            self.stats.last_timeout_at_ns = deadline_ns;
            self.stats.ungated = true;
        }
    }
}

struct Channels {
    imu: Channel,
    lvdt: Channel,
}

/// Holds the rig clock at each deadline until the IMU and LVDT samples have caught up (see
/// the module notes). Used from the control thread only; [`SensorGate::stats`] may be
/// called from anywhere.
pub struct SensorGate {
    channels: Mutex<Channels>,
    max_wait: Duration,
    heartbeat: Option<Arc<AtomicU64>>,
}

impl std::fmt::Debug for SensorGate {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SensorGate")
            .field("max_wait", &self.max_wait)
            .field("stats", &self.stats())
            .finish()
    }
}

impl SensorGate {
    /// A gate on the two channels, each with its own `lag` (how far behind the deadline its
    /// latest sample may be), waiting at most `max_wait` per channel and deadline.
    pub fn new(
        imu: Box<dyn GateSource>,
        imu_lag: Duration,
        lvdt: Box<dyn GateSource>,
        lvdt_lag: Duration,
        max_wait: Duration,
    ) -> Self {
        let ns = |d: Duration| u64::try_from(d.as_nanos()).unwrap_or(u64::MAX);
        Self {
            channels: Mutex::new(Channels {
                imu: Channel::new(imu, ns(imu_lag)),
                lvdt: Channel::new(lvdt, ns(lvdt_lag)),
            }),
            max_wait,
            heartbeat: None,
        }
    }

    /// Counts a heartbeat every millisecond on `runtime` (where the sensor tasks run) and
    /// times out only after [`MIN_HEARTBEATS`] of them as well as `max_wait`. The task ends
    /// with the runtime.
    pub fn with_heartbeat_on(mut self, runtime: &tokio::runtime::Handle) -> Self {
        let beats = Arc::new(AtomicU64::new(0));
        let counter = Arc::clone(&beats);
        runtime.spawn(async move {
            let mut tick = tokio::time::interval(Duration::from_millis(1));
            tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
            loop {
                tick.tick().await;
                counter.fetch_add(1, Ordering::Relaxed);
                // Nobody left to read it: the gate is gone.
                if Arc::strong_count(&counter) == 1 {
                    break;
                }
            }
        });
        self.heartbeat = Some(beats);
        self
    }

    /// The daemon's gate on the readers' slots: each lag half the channel's stale limit
    /// (`safety.imu_stale_ms`, `safety.lvdt_stale_ms`), [`DEFAULT_MAX_WAIT`].
    pub fn for_readers(imu: AttitudeSlot, lvdt: LvdtSlot, safety: &SafetyLimits) -> Self {
        // (The daemon adds the heartbeat on the readers' runtime.)
        let half = |s: f64| Duration::try_from_secs_f64(s / 2.0).unwrap_or(Duration::ZERO);
        Self::new(
            Box::new(imu),
            half(safety.imu_stale_s),
            Box::new(lvdt),
            half(safety.lvdt_stale_s),
            DEFAULT_MAX_WAIT,
        )
    }

    fn lock(&self) -> MutexGuard<'_, Channels> {
        // Plain counters behind the lock: still usable after a panic elsewhere.
        self.channels
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    /// Waits (wall time) until both channels are fresh for `deadline`, each at most the
    /// gate's `max_wait`; channels not gated are not waited for. Allocation-free.
    pub fn wait_for(&self, deadline: RigTime) {
        let mut c = self.lock();
        let d = deadline.as_nanos();
        let beats = self.heartbeat.as_deref();
        c.imu.wait(d, self.max_wait, beats);
        c.lvdt.wait(d, self.max_wait, beats);
    }

    /// Counters so far.
    pub fn stats(&self) -> SensorGateStats {
        let c = self.lock();
        SensorGateStats {
            imu: c.imu.stats,
            lvdt: c.lvdt.stats,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Arc;
    use std::sync::atomic::{AtomicU64, Ordering};

    /// A source whose latest reception time the test sets (0: none yet).
    #[derive(Clone, Default)]
    struct Fake(Arc<AtomicU64>);

    impl GateSource for Fake {
        fn latest_received_ns(&self) -> Option<u64> {
            Some(self.0.load(Ordering::Relaxed)).filter(|&t| t > 0)
        }
    }

    fn gate(imu: &Fake, lvdt: &Fake, max_wait: Duration) -> SensorGate {
        SensorGate::new(
            Box::new(imu.clone()),
            Duration::from_millis(25),
            Box::new(lvdt.clone()),
            Duration::from_millis(25),
            max_wait,
        )
    }

    #[test]
    fn a_channel_is_gated_from_its_first_fresh_sample_and_waited_for() {
        let (imu, lvdt) = (Fake::default(), Fake::default());
        let g = gate(&imu, &lvdt, Duration::from_secs(5));
        // Nothing yet: not waited for.
        g.wait_for(RigTime::from_millis(100));
        assert_eq!(g.stats().imu.waits, 0);
        assert!(g.stats().imu.ungated);
        imu.0.store(90_000_000, Ordering::Relaxed);
        lvdt.0.store(95_000_000, Ordering::Relaxed);
        g.wait_for(RigTime::from_millis(110));
        let s = g.stats();
        assert_eq!((s.imu.armings, s.lvdt.armings), (1, 1));
        assert_eq!((s.imu.waits, s.lvdt.waits), (0, 0));
        // 130 ms needs both at ≥ 105 ms: the LVDT is, the IMU arrives later.
        lvdt.0.store(120_000_000, Ordering::Relaxed);
        let feeder = {
            let imu = imu.clone();
            std::thread::spawn(move || {
                std::thread::sleep(Duration::from_millis(30));
                imu.0.store(106_000_000, Ordering::Relaxed);
            })
        };
        let start = Instant::now();
        g.wait_for(RigTime::from_millis(130));
        let waited = start.elapsed();
        feeder.join().unwrap();
        let s = g.stats();
        assert_eq!((s.imu.waits, s.imu.timeouts), (1, 0));
        assert_eq!(s.lvdt.waits, 0, "{s:?}");
        assert!(waited >= Duration::from_millis(30), "{waited:?}");
        assert!(s.imu.max_wait_ns >= 30_000_000);
    }

    #[test]
    fn a_runtime_that_hardly_runs_stretches_the_wait_instead_of_timing_out() {
        let (imu, lvdt) = (Fake::default(), Fake::default());
        imu.0.store(100_000_000, Ordering::Relaxed);
        lvdt.0.store(100_000_000, Ordering::Relaxed);
        // A runtime that is not driven (no worker thread, nobody blocks on it): its
        // heartbeat never beats, like a runtime starved of CPU.
        let rt = tokio::runtime::Builder::new_current_thread()
            .enable_time()
            .build()
            .unwrap();
        let g = gate(&imu, &lvdt, Duration::from_millis(10)).with_heartbeat_on(rt.handle());
        g.wait_for(RigTime::from_millis(100));
        let start = Instant::now();
        g.wait_for(RigTime::from_millis(130));
        let waited = start.elapsed();
        let s = g.stats();
        assert_eq!(s.imu.timeouts, 1);
        // Not after 10 ms: only at the hard cap of twenty times that.
        assert!(waited >= Duration::from_millis(200), "{waited:?}");
    }

    #[test]
    fn a_running_heartbeat_lets_the_wait_time_out_after_max_wait() {
        let (imu, lvdt) = (Fake::default(), Fake::default());
        imu.0.store(100_000_000, Ordering::Relaxed);
        lvdt.0.store(100_000_000, Ordering::Relaxed);
        let rt = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(1)
            .enable_time()
            .build()
            .unwrap();
        let g = gate(&imu, &lvdt, Duration::from_millis(100)).with_heartbeat_on(rt.handle());
        g.wait_for(RigTime::from_millis(100));
        let start = Instant::now();
        g.wait_for(RigTime::from_millis(130));
        let waited = start.elapsed();
        assert_eq!(g.stats().imu.timeouts, 1);
        // Past the 100 ms: 300 beats of 1 ms take about 0.3 s; well before the 2 s cap.
        assert!(waited >= Duration::from_millis(250), "{waited:?}");
        assert!(waited < Duration::from_millis(1900), "{waited:?}");
    }

    #[test]
    fn a_timeout_ungates_the_channel_until_it_is_fresh_again() {
        let (imu, lvdt) = (Fake::default(), Fake::default());
        imu.0.store(100_000_000, Ordering::Relaxed);
        lvdt.0.store(100_000_000, Ordering::Relaxed);
        let g = gate(&imu, &lvdt, Duration::from_millis(20));
        g.wait_for(RigTime::from_millis(100));
        // The IMU stops; the LVDT goes on.
        let mut timed = Vec::new();
        for k in 1..=50u64 {
            let d = 100 + 2 * k;
            lvdt.0.store(d * 1_000_000, Ordering::Relaxed);
            let start = Instant::now();
            g.wait_for(RigTime::from_millis(d));
            timed.push(start.elapsed());
        }
        let s = g.stats();
        // Waits from 126 ms on: the first times out, then the IMU is not waited for.
        assert_eq!((s.imu.waits, s.imu.timeouts), (1, 1), "{s:?}");
        assert!(s.imu.ungated);
        assert_eq!(s.lvdt.waits, 0);
        let slow = timed.iter().filter(|t| **t >= Duration::from_millis(20));
        assert_eq!(slow.count(), 1, "{timed:?}");
        // Fresh again: gated again.
        imu.0.store(200_000_000, Ordering::Relaxed);
        g.wait_for(RigTime::from_millis(202));
        let s = g.stats();
        assert_eq!(s.imu.armings, 2);
        assert!(!s.imu.ungated);
    }
}
