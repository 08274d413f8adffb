//! Running the loop: on a named std thread ticking on absolute deadlines of the injected
//! clock ([`spawn_control_thread`]), or stepped by hand with a mock clock
//! ([`super::ControlLoop::step_ticks`]).
//!
//! The thread sleeps until each deadline ([`DeadlineClock::sleep_until`]: `std::thread::sleep`
//! of the remaining time on the real clock; the mock clock jumps to the deadline, so a
//! threaded run on the mock goes as fast as the CPU allows), ticks, and tells the loop how
//! long the tick took. Lateness, overruns and skipped deadlines are kept by the loop itself.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::sync_channel;
use std::thread::JoinHandle;

use crate::config::RealtimeConfig;
use crate::hw::{Clock, MockClock, RigTime, SystemClock};
use crate::rt::RealtimeOutcome;

use super::bridge::RecordSink;
use super::control_loop::ControlLoop;
use super::io::RigIo;
use super::sensors::SensorInputs;

/// A clock the runner can wait on.
pub trait DeadlineClock: Clock {
    /// Returns at or after `deadline`.
    fn sleep_until(&self, deadline: RigTime);
}

impl DeadlineClock for SystemClock {
    fn sleep_until(&self, deadline: RigTime) {
        let left = deadline.nanos_since(self.now());
        if left > 0 {
            std::thread::sleep(std::time::Duration::from_nanos(left));
        }
    }
}

impl DeadlineClock for MockClock {
    fn sleep_until(&self, deadline: RigTime) {
        if self.now() < deadline {
            self.set(deadline);
        }
    }
}

/// How the control thread is started.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunnerConfig {
    /// Thread name (default `rig-control`).
    pub thread_name: String,
    /// Real-time scheduling requests.
    pub realtime: RealtimeConfig,
}

impl Default for RunnerConfig {
    fn default() -> Self {
        Self {
            thread_name: "rig-control".to_string(),
            realtime: RealtimeConfig::default(),
        }
    }
}

/// A running control thread.
#[derive(Debug)]
pub struct ControlThread<IO, S, R> {
    handle: JoinHandle<ControlLoop<IO, S, R>>,
    stop: Arc<AtomicBool>,
    realtime: RealtimeOutcome,
}

impl<IO, S, R> ControlThread<IO, S, R> {
    /// What the real-time requests came to (warnings for refused ones).
    pub fn realtime(&self) -> &RealtimeOutcome {
        &self.realtime
    }

    /// Whether the thread has ended.
    pub fn is_finished(&self) -> bool {
        self.handle.is_finished()
    }

    /// Asks the thread to stop after its current tick and returns the loop (for its final
    /// statistics). The caller must have parked or stopped the rig first: stopping the
    /// thread stops sending SYNC, and the drives' RPDO timeout then quick-stops them.
    pub fn stop(self) -> std::thread::Result<ControlLoop<IO, S, R>> {
        self.stop.store(true, Ordering::Release);
        self.handle.join()
    }
}

/// Starts `control` on a named thread ticking on `clock`'s absolute deadlines until stopped.
/// The real-time requests of `config` are applied inside the thread before the first tick.
pub fn spawn_control_thread<IO, S, R, C>(
    mut control: ControlLoop<IO, S, R>,
    clock: C,
    config: &RunnerConfig,
) -> std::io::Result<ControlThread<IO, S, R>>
where
    IO: RigIo + Send + 'static,
    S: SensorInputs + Send + 'static,
    R: RecordSink + Send + 'static,
    C: DeadlineClock + Send + 'static,
{
    let stop = Arc::new(AtomicBool::new(false));
    let stop_flag = Arc::clone(&stop);
    let realtime = config.realtime;
    let (rt_tx, rt_rx) = sync_channel(1);
    let handle = std::thread::Builder::new()
        .name(config.thread_name.clone())
        .spawn(move || {
            let _ = rt_tx.send(crate::rt::apply(&realtime));
            while !stop_flag.load(Ordering::Acquire) {
                if let Some(d) = control.next_deadline() {
                    clock.sleep_until(d);
                }
                let t0 = clock.now();
                // Compute time is the tick's wall time on the monotonic clock (preemption
                // included), whatever the loop's clock: a mock clock that jumps between
                // deadlines would always read zero.
                let started = crate::hw::wall::now();
                control.tick(t0);
                let compute_ns = u64::try_from(started.elapsed().as_nanos()).unwrap_or(u64::MAX);
                control.note_compute_ns(compute_ns);
            }
            control
        })?;
    let realtime = rt_rx.recv().unwrap_or_default();
    Ok(ControlThread {
        handle,
        stop,
        realtime,
    })
}
