//! The mock rig's scaled time: a [`MockClock`] that jumps to each tick deadline, paced so it
//! runs at most `scale`× faster than the wall clock (`scale` 0: as fast as the CPU allows),
//! and held at each deadline by a [`SensorGate`] once one is attached.
//!
//! Ticks never look late on it (lateness and compute time are measured on the mock clock),
//! so a slow machine or a debug build runs the rig slower than real time instead of tripping
//! the overrun rule. The sensor emulators and readers run their cycles at instants of the
//! rig clock (woken at least every millisecond of wall time), and the gate keeps the clock
//! from jumping ahead of their samples; a sensor that stops still trips its stale rule
//! after one bounded wait (see [`super::gate`]).

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, OnceLock};
use std::time::{Duration, Instant};

use tokio::runtime::Handle;

use crate::config::SafetyLimits;
use crate::control::DeadlineClock;
use crate::drivers::modbus::reader::LvdtSlot;
use crate::drivers::sbg::reader::AttitudeSlot;
use crate::hw::{Clock, MockClock, RigTime, SystemClock};

use super::gate::{SensorGate, SensorGateStats};

/// A mock clock paced against the wall clock, with an optional sensor gate.
#[derive(Debug, Clone)]
pub struct PacedClock {
    mock: MockClock,
    wall_start: Instant,
    scale: f64,
    gate: Arc<OnceLock<SensorGate>>,
    /// Wall time the gate held the clock, ns: the pacing starts again from there instead of
    /// racing to catch up (which would outrun the sensor emulators).
    held_ns: Arc<AtomicU64>,
}

impl PacedClock {
    /// At rig time zero now; `scale` ≤ 0 or non-finite means unpaced. No gate yet.
    pub fn new(scale: f64) -> Self {
        Self {
            mock: MockClock::new(),
            wall_start: Instant::now(),
            scale: if scale.is_finite() && scale > 0.0 {
                scale
            } else {
                0.0
            },
            gate: Arc::new(OnceLock::new()),
            held_ns: Arc::new(AtomicU64::new(0)),
        }
    }

    /// The mock clock (clones share its time).
    pub fn mock(&self) -> &MockClock {
        &self.mock
    }

    /// Attaches `gate` (to this clock and every clone of it); a clock has one gate, so a
    /// second one is dropped and `false` returned.
    pub fn attach_gate(&self, gate: SensorGate) -> bool {
        self.gate.set(gate).is_ok()
    }

    /// The gate's counters, if one is attached.
    pub fn gate_stats(&self) -> Option<SensorGateStats> {
        self.gate.get().map(SensorGate::stats)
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
            let held = Duration::from_nanos(self.held_ns.load(Ordering::Relaxed));
            let wall_at = Duration::from_secs_f64(deadline.as_secs_f64() / self.scale) + held;
            let elapsed = self.wall_start.elapsed();
            if wall_at > elapsed {
                std::thread::sleep(wall_at - elapsed);
            }
        }
        if let Some(gate) = self.gate.get() {
            let waited_from = Instant::now();
            gate.wait_for(deadline);
            let waited_ns = u64::try_from(waited_from.elapsed().as_nanos()).unwrap_or(u64::MAX);
            self.held_ns.fetch_add(waited_ns, Ordering::Relaxed);
        }
        self.mock.sleep_until(deadline);
    }
}

/// A daemon clock that may hold its deadlines for the sensor readers.
pub trait SensorGated {
    /// Gates the clock on the readers' slots (limits from `safety`); a no-op for a clock
    /// that does not need it.
    /// `runtime` runs the sensor tasks (the gate's heartbeat runs there too).
    fn gate_on_sensors(
        &self,
        imu: &AttitudeSlot,
        lvdt: &LvdtSlot,
        safety: &SafetyLimits,
        runtime: &tokio::runtime::Handle,
    );

    /// The gate's counters, if gated.
    fn sensor_gate_stats(&self) -> Option<SensorGateStats>;
}

/// The wall clock cannot be held: the sensors run on it too.
impl SensorGated for SystemClock {
    fn gate_on_sensors(&self, _: &AttitudeSlot, _: &LvdtSlot, _: &SafetyLimits, _: &Handle) {}

    fn sensor_gate_stats(&self) -> Option<SensorGateStats> {
        None
    }
}

impl SensorGated for PacedClock {
    fn gate_on_sensors(
        &self,
        imu: &AttitudeSlot,
        lvdt: &LvdtSlot,
        safety: &SafetyLimits,
        runtime: &Handle,
    ) {
        let gate =
            SensorGate::for_readers(imu.clone(), lvdt.clone(), safety).with_heartbeat_on(runtime);
        // A second attach keeps the first gate (same slots in the daemon).
        let _ = self.attach_gate(gate);
    }

    fn sensor_gate_stats(&self) -> Option<SensorGateStats> {
        self.gate_stats()
    }
}
