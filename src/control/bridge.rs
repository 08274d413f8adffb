//! The boundary between the control thread and the rest of the daemon: the bounded command
//! queue (API → control), the record sink (control → recorder and telemetry), the status
//! slot (control → API) and the plain data that crosses them.
//!
//! The control thread only ever calls non-blocking operations here: `try_recv` on the
//! command queue, `try_send` on the sinks, `try_lock` on the status slot. Everything it sends
//! is `Copy` and holds only `&'static str` texts.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, TrySendError, sync_channel};
use std::sync::{Arc, Mutex, PoisonError};

use crate::config::LEGS;
use crate::hw::RigTime;

use super::compare::{LiveFigures, SeriesComparison};
use super::io::DriveState;
use super::run::{PreparedRun, ReleaseTarget, RunKind};
use super::supervisor::{Reaction, RuleId};
use super::timing::LatenessStats;
use super::{ControlState, Phase};

/// Commands the loop takes at most per tick (the rest wait for the next tick).
pub const MAX_COMMANDS_PER_TICK: usize = 4;

/// An operator command for the control loop.
#[derive(Debug)]
pub enum Command {
    /// Engage and play a prepared run (only from Parked).
    StartRun(Box<PreparedRun>),
    /// Controlled stop: jerk-limited move to park, then disable. From Parked with the
    /// platform away from park, moves it back to park.
    Stop,
    /// Emergency stop: drives disabled at once, latched.
    EStop,
    /// Re-arm after a fault or e-stop (to Parked); never restarts motion.
    ResetFault,
}

impl Command {
    /// Stable short name.
    pub fn name(&self) -> &'static str {
        match self {
            Self::StartRun(_) => "start_run",
            Self::Stop => "stop",
            Self::EStop => "estop",
            Self::ResetFault => "reset_fault",
        }
    }
}

/// A command with the id its sender gave it (echoed in [`ControlEvent::Command`]).
#[derive(Debug)]
pub struct CommandEnvelope {
    /// Sender-chosen id.
    pub id: u64,
    /// The command.
    pub command: Command,
}

/// Why a command could not be queued.
#[derive(Debug, thiserror::Error)]
pub enum SendCommandError {
    /// The queue is full: the control loop is behind; try again.
    #[error("control command queue is full")]
    Busy(Command),
    /// The control loop has stopped.
    #[error("control loop has stopped")]
    Stopped(Command),
}

/// The API side of the command queue. Cloneable; never blocks.
#[derive(Debug, Clone)]
pub struct CommandSender {
    tx: SyncSender<CommandEnvelope>,
}

impl CommandSender {
    /// Queues `command` with `id`.
    pub fn send(&self, id: u64, command: Command) -> Result<(), SendCommandError> {
        self.tx
            .try_send(CommandEnvelope { id, command })
            .map_err(|e| match e {
                TrySendError::Full(c) => SendCommandError::Busy(c.command),
                TrySendError::Disconnected(c) => SendCommandError::Stopped(c.command),
            })
    }
}

/// The control side of the command queue, drained by the tick.
#[derive(Debug)]
pub struct CommandReceiver {
    rx: Receiver<CommandEnvelope>,
}

impl CommandReceiver {
    /// The next command, if one is waiting. Never blocks, never allocates.
    pub fn try_next(&self) -> Option<CommandEnvelope> {
        // Empty and disconnected are both "nothing to do this tick".
        self.rx.try_recv().ok()
    }
}

/// A bounded command queue of `capacity` (at least 1).
pub fn command_queue(capacity: usize) -> (CommandSender, CommandReceiver) {
    let (tx, rx) = sync_channel(capacity.max(1));
    (CommandSender { tx }, CommandReceiver { rx })
}

/// Command id the loop reports for an e-stop that came through an [`EStopSwitch`].
pub const ESTOP_SWITCH_ID: u64 = u64::MAX;

/// An e-stop path that cannot be full: a shared flag the tick takes before it drains the
/// command queue ([`crate::control::ControlLoop::with_estop_switch`]). Cloneable; pressing
/// it never blocks or allocates, and pressing it twice before a tick is one e-stop.
#[derive(Debug, Clone, Default)]
pub struct EStopSwitch {
    pressed: Arc<AtomicBool>,
}

impl EStopSwitch {
    /// A switch not pressed.
    pub fn new() -> Self {
        Self::default()
    }

    /// Asks for an e-stop at the next tick.
    pub fn press(&self) {
        self.pressed.store(true, Ordering::Release);
    }

    /// Control side: true once per press.
    pub fn take(&self) -> bool {
        self.pressed.swap(false, Ordering::AcqRel)
    }
}

/// Why the loop refused to engage a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EngageRefusal {
    /// Not in Parked.
    NotParked,
    /// Drives not started, in fault, lost, or the bus is off.
    DrivesNotHealthy,
    /// IMU or LVDT not fresh, not valid or out of range.
    SensorsNotLive,
    /// The platform is not at its park pose (within the park tolerance).
    NotAtPark,
    /// The run was pre-flighted against a different rig config.
    PreflightNotForThisRig,
}

impl EngageRefusal {
    /// Stable short text.
    pub const fn name(self) -> &'static str {
        match self {
            Self::NotParked => "not parked",
            Self::DrivesNotHealthy => "drives not healthy",
            Self::SensorsNotLive => "sensors not live",
            Self::NotAtPark => "platform not at park pose",
            Self::PreflightNotForThisRig => "run pre-flighted against another rig config",
        }
    }
}

/// What became of a command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CommandOutcome {
    /// Accepted and acted on.
    Accepted,
    /// Start refused for this reason.
    EngageRefused(EngageRefusal),
    /// Not possible in the current state.
    InvalidInState(ControlState),
}

/// Why the state machine moved (recorded with each state change).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Transition {
    /// The drives finished their start-up (Initialising → Parked).
    DrivesStarted,
    /// A run was accepted: the drives enable and the engage move begins.
    RunStarted,
    /// The engage move reached the run's first pose: the playout begins.
    Engaged,
    /// The playout reached its end: the finish move to park begins.
    RunCompleted,
    /// An operator stop: ramp out and park.
    StopRequested,
    /// A supervisor rule tripped (the fault event before it names the rule).
    Fault,
    /// The operator e-stop (SAF-016).
    EStop,
    /// The park move (or the disable after it) finished.
    Parked,
    /// A reset re-armed the rig after a fault.
    Rearmed,
    /// A reset restarts drives whose start-up had failed.
    Restart,
}

impl Transition {
    /// Stable code (≥ 1; 0 is "unknown" in the recording).
    pub fn code(self) -> u8 {
        self as u8 + 1
    }

    /// Stable short name.
    pub fn name(self) -> &'static str {
        match self {
            Self::DrivesStarted => "drives_started",
            Self::RunStarted => "run_started",
            Self::Engaged => "engaged",
            Self::RunCompleted => "run_completed",
            Self::StopRequested => "stop_requested",
            Self::Fault => "fault",
            Self::EStop => "estop",
            Self::Parked => "parked",
            Self::Rearmed => "rearmed",
            Self::Restart => "restart",
        }
    }
}

/// Something that happened at a tick.
// Events are Copy and go through a bounded queue; boxing the large summary would allocate
// in the tick.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ControlEvent {
    /// The state machine moved.
    StateChanged {
        /// Tick time.
        at: RigTime,
        /// Previous state.
        from: ControlState,
        /// New state.
        to: ControlState,
        /// Why.
        reason: Transition,
    },
    /// A supervisor rule tripped (the first trip latches; later ones are reported too).
    Fault {
        /// Tick time.
        at: RigTime,
        /// The record of the trip.
        fault: FaultRecord,
    },
    /// A command was handled.
    Command {
        /// Tick time.
        at: RigTime,
        /// The sender's id.
        id: u64,
        /// The command's name.
        command: &'static str,
        /// What became of it.
        outcome: CommandOutcome,
    },
    /// A release test asks for the boom to be released now (the mock rig's boom truth
    /// releases on this; on the lab rig the operator does).
    ReleaseRequested {
        /// Tick time.
        at: RigTime,
        /// What is released.
        target: ReleaseTarget,
        /// Boom roll the model was reset to, rad.
        roll_rad: f64,
        /// Centre displacement the model was reset to, m.
        disp_m: f64,
    },
    /// A run ended (completed, stopped or aborted).
    RunFinished {
        /// Tick time.
        at: RigTime,
        /// The summary.
        summary: RunSummary,
    },
}

/// A latched fault: the tripped rule and its figures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FaultRecord {
    /// The rule.
    pub rule: RuleId,
    /// The reaction taken.
    pub reaction: Reaction,
    /// When it tripped.
    pub at: RigTime,
    /// Leg index 0..5, for per-leg rules.
    pub leg: Option<u8>,
    /// The offending value (rule's SI unit; NaN if none).
    pub value: f64,
    /// The limit (NaN if none).
    pub limit: f64,
}

impl FaultRecord {
    /// The rule's id, e.g. `SAF-006`.
    pub fn id(&self) -> &'static str {
        self.rule.id()
    }
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunEnd {
    /// Played to the end.
    Completed,
    /// Stopped by the operator.
    Stopped,
    /// Aborted by a fault or e-stop.
    Aborted,
}

/// The summary of a run: the sim-vs-measured figures over the compared part (a release test:
/// from the release on).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunSummary {
    /// The run's kind.
    pub kind: RunKind,
    /// How it ended.
    pub end: RunEnd,
    /// Playout time covered, s.
    pub played_s: f64,
    /// Boom roll θ, rad.
    pub roll: SeriesComparison,
    /// Boom-centre displacement u, m.
    pub disp: SeriesComparison,
}

/// The latest IMU/LVDT values the tick used, with their age.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SensorReading {
    /// Value (roll rad or displacement m); NaN if none.
    pub value: f64,
    /// Valid and fresh.
    pub valid: bool,
    /// Age at the tick, s (infinite if none).
    pub age_s: f64,
    /// New samples per second over the last whole second (NaN before the first; 0 for a
    /// silent or frozen sensor). See [`crate::control::sensors::RateMeter`].
    pub rate_hz: f64,
}

/// Everything one tick did: published once per tick to the record sink. `Copy`, fixed size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TickSnapshot {
    /// Tick counter.
    pub cycle: u64,
    /// Tick time.
    pub time: RigTime,
    /// State after the tick.
    pub state: ControlState,
    /// Step within the state.
    pub phase: Phase,
    /// Playout time, s (0 outside the playout).
    pub run_time_s: f64,
    /// Commanded pose (SI, pose order) — the measured pose while not commanding.
    pub commanded_pose: [f64; 6],
    /// Measured pose by FK (SI, pose order).
    pub measured_pose: [f64; 6],
    /// FK converged this tick.
    pub fk_ok: bool,
    /// Leg setpoints sent, m (the measured lengths while not commanding).
    pub leg_setpoint_m: [f64; LEGS],
    /// Leg feedback, m.
    pub leg_feedback_m: [f64; LEGS],
    /// Setpoint the drives last followed minus feedback, m (0 while not commanding).
    pub following_error_m: [f64; LEGS],
    /// Drive states.
    pub drive_state: [DriveState; LEGS],
    /// IMU roll.
    pub imu_roll: SensorReading,
    /// LVDT displacement.
    pub lvdt_disp: SensorReading,
    /// Model boom roll, rad.
    pub predicted_roll_rad: f64,
    /// Model centre displacement, m.
    pub predicted_disp_m: f64,
    /// Live sim-vs-measured figures of the run so far (zero before the comparison starts).
    pub live: LiveFigures,
    /// Lateness of this tick, ns.
    pub lateness_ns: u64,
    /// Compute time of the previous tick, ns (as noted by the runner).
    pub compute_ns: u64,
    /// Overruns so far.
    pub overruns: u64,
    /// Records the sink dropped so far.
    pub records_dropped: u64,
}

/// Where the tick publishes. Both calls must not block or allocate; return false when the
/// record was dropped (queue full).
pub trait RecordSink {
    /// One tick's record.
    fn try_publish(&mut self, tick: &TickSnapshot) -> bool;
    /// An event.
    fn try_event(&mut self, event: &ControlEvent) -> bool;
}

/// A sink that drops everything.
#[derive(Debug, Clone, Copy, Default)]
pub struct NullSink;

impl RecordSink for NullSink {
    fn try_publish(&mut self, _tick: &TickSnapshot) -> bool {
        true
    }
    fn try_event(&mut self, _event: &ControlEvent) -> bool {
        true
    }
}

/// A sink into two bounded queues (ticks, events); full queues drop.
#[derive(Debug)]
pub struct ChannelSink {
    ticks: SyncSender<TickSnapshot>,
    events: SyncSender<ControlEvent>,
}

/// The receiving ends of a [`ChannelSink`].
#[derive(Debug)]
pub struct ChannelSinkReceiver {
    /// Tick records.
    pub ticks: Receiver<TickSnapshot>,
    /// Events.
    pub events: Receiver<ControlEvent>,
}

/// A channel sink with room for `ticks` records and `events` events.
pub fn channel_sink(ticks: usize, events: usize) -> (ChannelSink, ChannelSinkReceiver) {
    let (tt, tr) = sync_channel(ticks.max(1));
    let (et, er) = sync_channel(events.max(1));
    (
        ChannelSink {
            ticks: tt,
            events: et,
        },
        ChannelSinkReceiver {
            ticks: tr,
            events: er,
        },
    )
}

impl RecordSink for ChannelSink {
    fn try_publish(&mut self, tick: &TickSnapshot) -> bool {
        self.ticks.try_send(*tick).is_ok()
    }
    fn try_event(&mut self, event: &ControlEvent) -> bool {
        self.events.try_send(*event).is_ok()
    }
}

/// Whether a run could be engaged now, and why not.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Readiness {
    /// Drives started, no fault, no lost drive, bus on.
    pub drives_healthy: bool,
    /// IMU and LVDT fresh, valid and in range.
    pub sensors_live: bool,
    /// Platform at the park pose.
    pub at_park: bool,
}

/// The loop's state for the API, published every tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StatusSnapshot {
    /// Tick counter.
    pub cycle: u64,
    /// Tick time.
    pub time: RigTime,
    /// State.
    pub state: ControlState,
    /// Step within the state.
    pub phase: Phase,
    /// Kind of the active run.
    pub run_kind: Option<RunKind>,
    /// Playout progress 0..=1 (0 outside the playout).
    pub run_progress: f64,
    /// The latched fault, if any.
    pub fault: Option<FaultRecord>,
    /// Engage readiness.
    pub readiness: Readiness,
    /// Live comparison of the active (or last) run.
    pub live: LiveFigures,
    /// Summary of the last finished run.
    pub last_run: Option<RunSummary>,
    /// Deadline keeping.
    pub timing: LatenessStats,
    /// Commanded pose (SI).
    pub commanded_pose: [f64; 6],
    /// Measured pose (SI).
    pub measured_pose: [f64; 6],
}

impl StatusSnapshot {
    /// The snapshot before the first tick.
    pub const INITIAL: StatusSnapshot = StatusSnapshot {
        cycle: 0,
        time: RigTime::ZERO,
        state: ControlState::Initialising,
        phase: Phase::Idle,
        run_kind: None,
        run_progress: 0.0,
        fault: None,
        readiness: Readiness {
            drives_healthy: false,
            sensors_live: false,
            at_park: false,
        },
        live: LiveFigures {
            roll: ZERO_SERIES,
            disp: ZERO_SERIES,
        },
        last_run: None,
        timing: LatenessStats {
            ticks: 0,
            p50_ns: 0,
            p99_ns: 0,
            max_ns: 0,
            overruns: 0,
            skipped_deadlines: 0,
        },
        commanded_pose: [0.0; 6],
        measured_pose: [0.0; 6],
    };
}

const ZERO_SERIES: SeriesComparison = SeriesComparison {
    samples: 0,
    rms_measured: 0.0,
    rms_predicted: 0.0,
    std_measured: 0.0,
    std_predicted: 0.0,
    peak_measured: 0.0,
    peak_predicted: 0.0,
    rmse: 0.0,
    max_abs_error: 0.0,
    correlation: None,
    window_rms_measured: 0.0,
    window_rms_predicted: 0.0,
};

/// The latest [`StatusSnapshot`], shared between the control thread (writer, `try_lock`
/// only: a busy slot skips this tick's update) and any number of readers.
#[derive(Debug, Clone)]
pub struct StatusSlot {
    inner: Arc<Mutex<StatusSnapshot>>,
}

impl Default for StatusSlot {
    fn default() -> Self {
        Self::new()
    }
}

impl StatusSlot {
    /// A slot holding [`StatusSnapshot::INITIAL`].
    pub fn new() -> Self {
        Self {
            inner: Arc::new(Mutex::new(StatusSnapshot::INITIAL)),
        }
    }

    /// Writer side: stores `s` unless a reader holds the slot right now. Never blocks.
    pub fn try_publish(&self, s: &StatusSnapshot) -> bool {
        match self.inner.try_lock() {
            Ok(mut g) => {
                *g = *s;
                true
            }
            Err(std::sync::TryLockError::Poisoned(p)) => {
                *p.into_inner() = *s;
                true
            }
            Err(std::sync::TryLockError::WouldBlock) => false,
        }
    }

    /// Reader side: the latest snapshot (waits at most for one copy by the writer).
    pub fn latest(&self) -> StatusSnapshot {
        *self.inner.lock().unwrap_or_else(PoisonError::into_inner)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_estop_switch_press_is_taken_once_by_any_clone() {
        let api_side = EStopSwitch::new();
        let control_side = api_side.clone();
        assert!(!control_side.take());
        api_side.press();
        api_side.press();
        assert!(control_side.take(), "pressed");
        assert!(
            !control_side.take(),
            "two presses before a tick are one e-stop"
        );
    }
}
