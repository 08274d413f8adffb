//! The control loop's [`RecordSink`] in the daemon: each tick and event goes to the current
//! run's recorder queue (converted to [`crate::record`] types) and, lossily, to the tokio side.
//!
//! The recorder sender is swapped per run without blocking the tick: the daemon side puts the
//! new sender (or `None` to detach) into a bounded channel ([`SinkControl::attach`]) that the
//! sink drains with `try_recv` at each publish. Both bounded `std::sync::mpsc` channels are
//! preallocated, so neither side allocates per tick.

use std::sync::mpsc::{Receiver, SyncSender, TrySendError, sync_channel};

use super::mock_io::{AppliedFaults, ReleaseCell};
use crate::control::{CommandOutcome, ControlEvent, LiveFigures, RecordSink, RunEnd, TickSnapshot};
use crate::record::{
    Event, EventKind, ImuSample, LiveMetrics, LoopTiming, LvdtSample, NamedCode, Prediction,
    Record, RecordSender, TickRecord,
};

/// Millimetres per metre (the recorder's LVDT field is in mm, as the DAQ path delivers it).
const MM_PER_M: f64 = 1000.0;

/// Pending sender swaps; more than a couple in one tick period would be a daemon bug.
const SWAP_CAPACITY: usize = 4;

/// What the control thread hands to the tokio side.
#[derive(Debug, Clone, Copy, PartialEq)]
// Sent from the tick through a bounded queue: boxing the tick would allocate there.
#[allow(clippy::large_enum_variant)]
pub enum Telemetry {
    /// One tick (dropped when the tokio side lags).
    Tick(TickSnapshot),
    /// One event.
    Event(ControlEvent),
}

/// The sink owned by the control loop.
#[derive(Debug)]
pub struct DaemonSink {
    swaps: Receiver<Option<RecordSender>>,
    current: Option<RecordSender>,
    telemetry: SyncSender<Telemetry>,
    telemetry_dropped: u64,
    /// Cycle of the tick being run: events come before the tick's own publish.
    next_cycle: u64,
    /// Where release requests go (the mock rig), if anywhere.
    release: Option<ReleaseCell>,
    /// Faults the mock rig applied, recorded as `inject_fault` command events.
    applied: Option<AppliedFaults>,
    /// When the attached recording ends.
    end: EndWatch,
}

/// How long after the loop is at rest a finished run's recording waits for the drives'
/// feedback to show them off (a drive the master cannot hear never will), rig time.
pub const DRIVES_OFF_WAIT_NS: u64 = 200_000_000;

/// Ends the attached run's recording on the control thread, at the first tick the rule
/// holds, so a simulated run's recording ends at the same tick every time (the run manager
/// finishes the file later, on wall time): once the run has finished (or was refused) and
/// the loop is at rest — parked, fault or e-stopped, no quick stop in progress — with every
/// drive reporting off, or [`DRIVES_OFF_WAIT_NS`] after the rest began.
#[derive(Debug, Clone, Copy, Default)]
struct EndWatch {
    finished: bool,
    rest_since: Option<crate::hw::RigTime>,
}

/// The loop is at rest for a run's end: parked, fault or e-stopped, no quick stop in
/// progress (fault is entered as a quick stop begins).
pub(super) fn at_rest(state: crate::control::ControlState, phase: crate::control::Phase) -> bool {
    use crate::control::{ControlState, Phase};
    matches!(
        state,
        ControlState::Parked | ControlState::Fault | ControlState::EStopped
    ) && phase != Phase::QuickStopping
}

/// Every drive reports off (neither enabled nor in quick stop).
pub(super) fn drives_off(drives: &[crate::control::DriveState]) -> bool {
    use crate::control::DriveState;
    drives
        .iter()
        .all(|d| !matches!(d, DriveState::Enabled | DriveState::QuickStop))
}

impl EndWatch {
    /// Whether the recording ends after `tick`.
    fn ends_after(&mut self, tick: &TickSnapshot) -> bool {
        if !self.finished {
            return false;
        }
        if !at_rest(tick.state, tick.phase) {
            self.rest_since = None;
            return false;
        }
        let since = *self.rest_since.get_or_insert(tick.time);
        drives_off(&tick.drive_state) || tick.time.nanos_since(since) >= DRIVES_OFF_WAIT_NS
    }
}

/// The daemon side of a [`DaemonSink`]: attaches and detaches the recorder queue.
#[derive(Debug, Clone)]
pub struct SinkControl {
    swaps: SyncSender<Option<RecordSender>>,
}

/// The tokio side's end of the telemetry hand-off.
pub type TelemetryReceiver = Receiver<Telemetry>;

/// Errors of [`SinkControl`].
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum SinkError {
    /// The control thread has not taken the earlier swaps yet.
    #[error("the control thread has {SWAP_CAPACITY} recorder swaps pending; is it running?")]
    SwapsPending,
    /// The control loop (and its sink) is gone.
    #[error("the control loop's record sink is gone")]
    Gone,
}

impl SinkControl {
    /// From the next tick on, records go to `sender` (`None`: nowhere).
    pub fn attach(&self, sender: Option<RecordSender>) -> Result<(), SinkError> {
        self.swaps.try_send(sender).map_err(|e| match e {
            TrySendError::Full(_) => SinkError::SwapsPending,
            TrySendError::Disconnected(_) => SinkError::Gone,
        })
    }
}

/// A sink, its control and the telemetry receiver holding up to `telemetry_capacity` items.
pub fn daemon_sink(telemetry_capacity: usize) -> (DaemonSink, SinkControl, TelemetryReceiver) {
    let (swap_tx, swap_rx) = sync_channel(SWAP_CAPACITY);
    let (tel_tx, tel_rx) = sync_channel(telemetry_capacity.max(1));
    (
        DaemonSink {
            swaps: swap_rx,
            current: None,
            telemetry: tel_tx,
            telemetry_dropped: 0,
            next_cycle: 0,
            release: None,
            applied: None,
            end: EndWatch::default(),
        },
        SinkControl { swaps: swap_tx },
        tel_rx,
    )
}

impl DaemonSink {
    /// Passes the loop's release requests on to `cell` (the mock rig's boom).
    #[must_use]
    pub fn with_release(mut self, cell: ReleaseCell) -> Self {
        self.release = Some(cell);
        self
    }

    /// Records every fault the mock rig notes in `applied` as an `inject_fault` command
    /// event (detail: the fault's name) at the tick it was applied.
    #[must_use]
    pub fn with_applied_faults(mut self, applied: AppliedFaults) -> Self {
        self.applied = Some(applied);
        self
    }

    /// Telemetry items dropped because the tokio side lagged.
    pub fn telemetry_dropped(&self) -> u64 {
        self.telemetry_dropped
    }

    fn take_swaps(&mut self) {
        while let Ok(s) = self.swaps.try_recv() {
            self.current = s;
            self.end = EndWatch::default();
        }
    }

    fn hand_off(&mut self, item: Telemetry) {
        if self.telemetry.try_send(item).is_err() {
            self.telemetry_dropped += 1;
        }
    }
}

impl RecordSink for DaemonSink {
    fn try_publish(&mut self, tick: &TickSnapshot) -> bool {
        self.take_swaps();
        self.hand_off(Telemetry::Tick(*tick));
        self.next_cycle = tick.cycle.saturating_add(1);
        // Faults applied at the start of this tick's cycle, before its record.
        if let Some(applied) = &self.applied {
            while let Some(f) = applied.take() {
                if let Some(tx) = &self.current {
                    let _ = tx.try_send(Record::Event(Event {
                        cycle: tick.cycle,
                        tick_time_ns: f.at.as_nanos(),
                        kind: EventKind::Command {
                            command: "inject_fault",
                            accepted: f.accepted,
                            detail: f.name,
                        },
                    }));
                }
            }
        }
        let sent = match &self.current {
            Some(tx) => {
                let drops = tx.drops();
                tx.try_send(Record::Tick(tick_record(tick, drops))).is_ok()
            }
            None => true,
        };
        if self.current.is_some() && self.end.ends_after(tick) {
            self.current = None;
        }
        sent
    }

    fn try_event(&mut self, event: &ControlEvent) -> bool {
        self.take_swaps();
        self.hand_off(Telemetry::Event(*event));
        if let (ControlEvent::ReleaseRequested { target, .. }, Some(cell)) = (event, &self.release)
        {
            cell.request(*target);
        }
        match event {
            ControlEvent::RunFinished { .. }
            | ControlEvent::Command {
                command: "start_run",
                outcome: CommandOutcome::EngageRefused(_) | CommandOutcome::InvalidInState(_),
                ..
            } => self.end.finished = true,
            _ => {}
        }
        match &self.current {
            Some(tx) => tx
                .try_send(Record::Event(record_event(event, self.next_cycle)))
                .is_ok(),
            None => true,
        }
    }
}

/// The recorder's tick record of a control tick.
pub fn tick_record(t: &TickSnapshot, queue_drops: u64) -> TickRecord {
    TickRecord {
        cycle: t.cycle,
        tick_time_ns: t.time.as_nanos(),
        run_time_s: t.run_time_s,
        state: NamedCode::new(t.state.code(), t.state.name()),
        commanded_pose: t.commanded_pose,
        measured_pose: t.measured_pose,
        fk_ok: t.fk_ok,
        leg_setpoint_m: t.leg_setpoint_m,
        leg_feedback_m: t.leg_feedback_m,
        following_error_m: t.following_error_m,
        drive_state: t.drive_state.map(|d| NamedCode::new(d as u8, d.name())),
        imu: ImuSample {
            roll_rad: t.imu_roll.value,
            // The control seam carries roll only.
            pitch_rad: f64::NAN,
            valid: t.imu_roll.valid,
            age_s: t.imu_roll.age_s,
        },
        lvdt: LvdtSample {
            disp_mm: t.lvdt_disp.value * MM_PER_M,
            valid: t.lvdt_disp.valid,
            age_s: t.lvdt_disp.age_s,
        },
        prediction: Prediction {
            boom_roll_rad: t.predicted_roll_rad,
            centre_disp_m: t.predicted_disp_m,
        },
        metrics: live_metrics(&t.live),
        timing: LoopTiming {
            lateness_ns: i64::try_from(t.lateness_ns).unwrap_or(i64::MAX),
            compute_ns: t.compute_ns,
            overruns: t.overruns,
        },
        queue_drops,
    }
}

/// The live figures as recorded: running and windowed RMS, RMSE and correlation; a
/// correlation that is not defined yet (no variance) is NaN (`null` in the JSON).
fn live_metrics(f: &LiveFigures) -> LiveMetrics {
    LiveMetrics {
        roll_rms_measured_rad: f.roll.rms_measured,
        roll_rms_predicted_rad: f.roll.rms_predicted,
        roll_window_rms_measured_rad: f.roll.window_rms_measured,
        roll_window_rms_predicted_rad: f.roll.window_rms_predicted,
        roll_rmse_rad: f.roll.rmse,
        roll_correlation: f.roll.correlation.unwrap_or(f64::NAN),
        disp_rms_measured_m: f.disp.rms_measured,
        disp_rms_predicted_m: f.disp.rms_predicted,
        disp_window_rms_measured_m: f.disp.window_rms_measured,
        disp_window_rms_predicted_m: f.disp.window_rms_predicted,
        disp_rmse_m: f.disp.rmse,
        disp_correlation: f.disp.correlation.unwrap_or(f64::NAN),
    }
}

/// The recorder's event of a control event that happened in tick `cycle`. Release requests
/// and run ends are recorded as `command` events (`release`, `run_finished`).
pub fn record_event(e: &ControlEvent, cycle: u64) -> Event {
    let (at, kind) = match *e {
        ControlEvent::StateChanged {
            at,
            from,
            to,
            reason,
        } => (
            at,
            EventKind::StateChange {
                from: NamedCode::new(from.code(), from.name()),
                to: NamedCode::new(to.code(), to.name()),
                reason: NamedCode::new(reason.code(), reason.name()),
            },
        ),
        ControlEvent::Fault { at, fault } => (
            at,
            EventKind::Fault {
                rule_id: fault.id(),
                reaction: NamedCode::new(fault.reaction as u8, fault.reaction.name()),
                leg_index: fault.leg,
                value: fault.value,
                limit: fault.limit,
                detail: fault.rule.rule().title,
            },
        ),
        ControlEvent::Command {
            at,
            command,
            outcome,
            ..
        } => {
            let (accepted, detail) = match outcome {
                CommandOutcome::Accepted => (true, ""),
                CommandOutcome::EngageRefused(r) => (false, r.name()),
                CommandOutcome::InvalidInState(s) => (false, s.name()),
            };
            (
                at,
                EventKind::Command {
                    command,
                    accepted,
                    detail,
                },
            )
        }
        ControlEvent::ReleaseRequested { at, .. } => (
            at,
            EventKind::Command {
                command: "release",
                accepted: true,
                detail: "boom released by the release test",
            },
        ),
        ControlEvent::RunFinished { at, summary } => (
            at,
            EventKind::Command {
                command: "run_finished",
                accepted: summary.end == RunEnd::Completed,
                detail: match summary.end {
                    RunEnd::Completed => "completed",
                    RunEnd::Stopped => "stopped",
                    RunEnd::Aborted => "aborted",
                },
            },
        ),
    };
    Event {
        cycle,
        tick_time_ns: at.as_nanos(),
        kind,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::{ControlState, DriveState, Phase, SensorReading};
    use crate::hw::RigTime;

    fn tick(cycle: u64) -> TickSnapshot {
        TickSnapshot {
            cycle,
            time: RigTime::from_millis(cycle),
            state: ControlState::Running,
            phase: Phase::Steady,
            run_time_s: 0.5,
            commanded_pose: [0.0, 0.0, 1.2, 0.01, 0.0, 0.0],
            measured_pose: [0.0, 0.0, 1.2, 0.01, 0.0, 0.0],
            fk_ok: true,
            leg_setpoint_m: [1.0; 6],
            leg_feedback_m: [1.0; 6],
            following_error_m: [0.0; 6],
            drive_state: [DriveState::Unknown; 6],
            imu_roll: SensorReading {
                value: 0.02,
                valid: true,
                age_s: 0.004,
                rate_hz: 200.0,
            },
            lvdt_disp: SensorReading {
                value: 0.0125,
                valid: true,
                age_s: 0.002,
                rate_hz: 500.0,
            },
            predicted_roll_rad: 0.021,
            predicted_disp_m: 0.012,
            live: LiveFigures::default(),
            lateness_ns: 30_000,
            compute_ns: 80_000,
            overruns: 0,
            records_dropped: 0,
        }
    }

    #[test]
    fn tick_records_carry_the_live_figures_and_an_undefined_correlation_as_nan() {
        let mut t = tick(7);
        t.live.roll.rms_measured = 0.011;
        t.live.roll.window_rms_predicted = 0.013;
        t.live.roll.correlation = Some(0.97);
        t.live.disp.rmse = 0.002;
        let m = tick_record(&t, 0).metrics;
        assert_eq!(m.roll_rms_measured_rad, 0.011);
        assert_eq!(m.roll_window_rms_predicted_rad, 0.013);
        assert_eq!(m.roll_correlation, 0.97);
        assert_eq!(m.disp_rmse_m, 0.002);
        assert!(m.disp_correlation.is_nan(), "no variance yet: not a number");
    }

    #[test]
    fn records_follow_the_attached_sender_and_stop_when_detached() {
        let (mut sink, control, telemetry) = daemon_sink(8);
        // Nothing attached: publishing succeeds and goes to telemetry only.
        assert!(sink.try_publish(&tick(1)));
        let (tx, rx) = crate::record::queue(16);
        control.attach(Some(tx)).unwrap_or_else(|e| panic!("{e}"));
        assert!(sink.try_publish(&tick(2)));
        let ev = ControlEvent::StateChanged {
            at: RigTime::from_millis(3),
            from: ControlState::Running,
            to: ControlState::Parking,
            reason: crate::control::Transition::RunCompleted,
        };
        assert!(sink.try_event(&ev));
        control.attach(None).unwrap_or_else(|e| panic!("{e}"));
        assert!(sink.try_publish(&tick(3)));
        match rx.try_recv() {
            Some(Record::Tick(t)) => {
                assert_eq!(t.cycle, 2);
                assert_eq!(t.state.name, "running");
                // m → mm for the recorder's LVDT field.
                assert!((t.lvdt.disp_mm - 12.5).abs() < 1e-12);
                assert!((t.imu.roll_rad - 0.02).abs() < 1e-15);
            }
            other => panic!("expected tick 2, got {other:?}"),
        }
        match rx.try_recv() {
            Some(Record::Event(e)) => {
                assert_eq!(
                    e.cycle, 3,
                    "an event belongs to the tick after the last publish"
                );
                assert!(matches!(
                    e.kind,
                    EventKind::StateChange { to, reason, .. }
                        if to.name == "parking" && reason.name == "run_completed"
                ));
            }
            other => panic!("expected the state change, got {other:?}"),
        }
        assert!(rx.try_recv().is_none(), "tick 3 went nowhere");
        let handed: Vec<_> = telemetry.try_iter().collect();
        assert_eq!(handed.len(), 4);
    }

    #[test]
    fn an_applied_fault_is_recorded_at_its_tick_before_the_tick_record() {
        use crate::daemon::mock_io::AppliedFault;
        let applied = AppliedFaults::new();
        let notes = applied.notes();
        let (sink, control, _telemetry) = daemon_sink(8);
        let mut sink = sink.with_applied_faults(applied);
        let (tx, rx) = crate::record::queue(16);
        control.attach(Some(tx)).unwrap_or_else(|e| panic!("{e}"));
        assert!(notes.note(AppliedFault {
            at: RigTime::from_millis(7),
            name: "drive_silent",
            accepted: true,
        }));
        assert!(sink.try_publish(&tick(7)));
        match rx.try_recv() {
            Some(Record::Event(e)) => {
                assert_eq!((e.cycle, e.tick_time_ns), (7, 7_000_000));
                assert_eq!(
                    e.kind,
                    EventKind::Command {
                        command: "inject_fault",
                        accepted: true,
                        detail: "drive_silent",
                    }
                );
            }
            other => panic!("expected the inject_fault event, got {other:?}"),
        }
        assert!(matches!(rx.try_recv(), Some(Record::Tick(t)) if t.cycle == 7));
        // Taken once.
        assert!(sink.try_publish(&tick(8)));
        assert!(matches!(rx.try_recv(), Some(Record::Tick(t)) if t.cycle == 8));
    }

    #[test]
    fn telemetry_is_lossy_not_blocking() {
        let (mut sink, _control, telemetry) = daemon_sink(2);
        for c in 0..5 {
            assert!(sink.try_publish(&tick(c)));
        }
        assert_eq!(sink.telemetry_dropped(), 3);
        assert_eq!(telemetry.try_iter().count(), 2);
    }
}
