//! [`ControlLoop`]: construction, the tick's fixed phases, deadline keeping and publishing.
//! The state machine itself (commands, reactions, motion) is in `machine.rs`.

use crate::config::{LEGS, RigConfig};
use crate::hw::{MockClock, RigTime};
use crate::kinematics::{FkOptions, Pose};
use crate::physics::{PhysicsError, PivotOffset, SuspensionParams};

use super::bridge::{
    Command, CommandEnvelope, CommandReceiver, ControlEvent, ESTOP_SWITCH_ID, EStopSwitch,
    FaultRecord, Readiness, RecordSink, RunSummary, SensorReading, StatusSlot, StatusSnapshot,
    TickSnapshot,
};
use super::compare::LiveComparison;
use super::io::{IoHealth, LegIo, PowerCommand, PowerPhase, RigIo};
use super::machine::Motion;
use super::motion::{MotionState, MovePlanner, PoseMove};
use super::run::{PreparedRun, ReleaseTarget, RunRig};
use super::sensors::{ImuRollSample, LvdtSample, RateMeter, SensorInputs};
use super::supervisor::{SetpointHistory, Supervisor, Trip};
use super::timing::LatenessHistogram;
use super::{ControlState, Phase};

/// Why a control loop could not be built.
#[derive(Debug, thiserror::Error)]
pub enum ControlError {
    /// The suspension model parameters of the config are invalid.
    #[error("suspension model: {0}")]
    Model(#[from] PhysicsError),
}

/// What one tick did, for the caller (runner, tests, the mock rig).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TickReport {
    /// Tick counter (1 for the first tick).
    pub cycle: u64,
    /// Tick time.
    pub time: RigTime,
    /// State after the tick.
    pub state: ControlState,
    /// Step within the state.
    pub phase: Phase,
    /// Setpoints were sent and applied by the drives.
    pub setpoints_applied: bool,
    /// A rule tripped this tick (the most severe).
    pub trip: Option<Trip>,
    /// A release test asked for the release at this tick.
    pub release: Option<ReleaseTarget>,
    /// Lateness of the tick, ns.
    pub lateness_ns: u64,
    /// The tick started a period or more late.
    pub overrun: bool,
}

/// The control loop: owns the actuator side, sensors inputs, sinks, kinematics, model,
/// supervisor, state machine and the current run. See the module notes of [`super`].
pub struct ControlLoop<IO, S, R> {
    pub(super) io: IO,
    pub(super) sensors: S,
    pub(super) sink: R,
    pub(super) commands: CommandReceiver,
    pub(super) status: StatusSlot,
    pub(super) rig: RunRig,
    pub(super) period_ns: u64,
    pub(super) supervisor: Supervisor,
    pub(super) live: LiveComparison,
    pub(super) planner: MovePlanner,
    /// Storage for moves planned in the tick (align, stop-park).
    pub(super) tick_move: PoseMove,
    pub(super) park_lengths_m: [f64; LEGS],
    // State machine.
    pub(super) state: ControlState,
    pub(super) motion: Motion,
    pub(super) fault: Option<FaultRecord>,
    pub(super) resetting: bool,
    /// The e-stop switch fired this tick: a reset queued before the press must not re-arm.
    pub(super) estop_this_tick: bool,
    /// A `ResetFault` was accepted this tick: the only tick that may restart the drives.
    pub(super) reset_this_tick: bool,
    pub(super) run: Option<Box<PreparedRun>>,
    pub(super) last_summary: Option<RunSummary>,
    pub(super) history: SetpointHistory,
    /// Setpoints applied in the last two ticks (newest first), for the following error.
    pub(super) applied: [Option<[f64; LEGS]>; 2],
    /// This tick's following error (setpoint − feedback), m: what SAF-006 judges, recorded
    /// as is (after this tick's setpoint is applied, `applied` is one period further on).
    pub(super) following_m: [f64; LEGS],
    /// Last commanded motion state (pose and finite-difference rates).
    pub(super) last_cmd: Option<MotionState>,
    pub(super) release_now: Option<ReleaseTarget>,
    // Inputs of this tick.
    pub(super) feedback: [LegIo; LEGS],
    pub(super) health: IoHealth,
    pub(super) imu: Option<ImuRollSample>,
    pub(super) lvdt: Option<LvdtSample>,
    /// The rig config's suspension parameters: the model's in runs that name no other set.
    /// After a run on its own set the model stays on that set until the next engage, so
    /// the prediction does not jump while the rig parks.
    pub(super) config_params: SuspensionParams,
    /// New samples per second of each sensor, as the loop sees them.
    imu_rate: RateMeter,
    lvdt_rate: RateMeter,
    pub(super) measured: Pose,
    pub(super) fk_ok: bool,
    pub(super) enabled_event: bool,
    // Timing.
    pub(super) cycle: u64,
    pub(super) now: RigTime,
    next_deadline: Option<RigTime>,
    timing: LatenessHistogram,
    compute_ns: u64,
    records_dropped: u64,
    events_dropped: u64,
    estop_switch: Option<EStopSwitch>,
}

impl<IO: RigIo, S: SensorInputs, R: RecordSink> ControlLoop<IO, S, R> {
    /// A loop for `cfg` on the actuator side `io`, reading `sensors`, publishing to `sink`
    /// and `status`, taking commands from `commands`. Allocates its buffers here; the first
    /// tick starts the drives.
    pub fn new(
        cfg: &RigConfig,
        io: IO,
        sensors: S,
        sink: R,
        commands: CommandReceiver,
        status: StatusSlot,
    ) -> Result<Self, ControlError> {
        let rig = RunRig::from_config(cfg);
        let period_s = cfg.control_period_s();
        let params = SuspensionParams::from_config(&cfg.suspension)?;
        let live =
            LiveComparison::new(params, PivotOffset::from_config(&cfg.suspension), period_s)?;
        let park_lengths_m = rig.hexapod.inverse(&rig.park);
        Ok(Self {
            io,
            sensors,
            sink,
            commands,
            status,
            period_ns: (period_s * 1e9).round() as u64,
            supervisor: Supervisor::new(cfg.safety, period_s),
            live,
            planner: MovePlanner::new(period_s),
            tick_move: PoseMove::new(),
            park_lengths_m,
            state: ControlState::Initialising,
            motion: Motion::Idle,
            fault: None,
            resetting: false,
            estop_this_tick: false,
            reset_this_tick: false,
            run: None,
            last_summary: None,
            history: SetpointHistory::default(),
            applied: [None; 2],
            following_m: [0.0; LEGS],
            last_cmd: None,
            release_now: None,
            feedback: [LegIo::default(); LEGS],
            health: IoHealth::default(),
            imu: None,
            lvdt: None,
            config_params: params,
            imu_rate: RateMeter::default(),
            lvdt_rate: RateMeter::default(),
            measured: rig.park,
            fk_ok: false,
            enabled_event: false,
            cycle: 0,
            now: RigTime::ZERO,
            next_deadline: None,
            timing: LatenessHistogram::new(),
            compute_ns: 0,
            records_dropped: 0,
            events_dropped: 0,
            estop_switch: None,
            rig,
        })
    }

    /// Takes e-stops from `switch` too (checked every tick before the command queue).
    #[must_use]
    pub fn with_estop_switch(mut self, switch: EStopSwitch) -> Self {
        self.estop_switch = Some(switch);
        self
    }

    /// One control tick at `now` (see the module notes for the phases). Never blocks or
    /// allocates.
    pub fn tick(&mut self, now: RigTime) -> TickReport {
        let (lateness_ns, overrun) = self.keep_time(now);
        self.now = now;
        self.cycle += 1;
        self.release_now = None;

        // 1. Read.
        if self.state == ControlState::Initialising && self.cycle == 1 {
            self.io.power(PowerCommand::Start, now);
        }
        self.io.poll(now, &mut self.feedback);
        self.health = self.io.health();
        self.enabled_event = false;
        let supervising = self.state != ControlState::Initialising;
        while let Some(e) = self.io.pop_event() {
            self.note_io_event(&e);
            if supervising || matches!(e, super::io::IoEvent::StartupFailed { .. }) {
                self.supervisor.check_event(&e, now);
            }
        }
        let engaged = self.is_engaged();
        self.sensors.note_engaged(engaged);
        self.imu = self.sensors.imu_roll();
        self.lvdt = self.sensors.lvdt();
        self.imu_rate.observe(now, self.imu.map(|s| s.received_at));
        self.lvdt_rate
            .observe(now, self.lvdt.map(|s| s.received_at));
        self.measure();
        self.live.step(self.fk_ok.then_some(&self.measured));
        let imu = self
            .imu
            .filter(|s| s.valid)
            .map(|s| (s.roll_rad, s.received_at));
        let lvdt = self
            .lvdt
            .filter(|s| s.valid)
            .map(|s| (s.disp_m, s.received_at));
        self.live.compare(imu, lvdt);

        // 2. Supervise. The drives interpolate each setpoint over the period after the SYNC
        // that applies it, so this tick's feedback is to be compared with the setpoint sent
        // two ticks back (the one before the newest).
        let commanded = self.applied[1].or(self.applied[0]);
        self.following_m = match commanded {
            Some(c) => std::array::from_fn(|i| c[i] - self.feedback[i].position_m),
            None => [0.0; LEGS],
        };
        let engaged = self.is_engaged();
        if self.health.phase != PowerPhase::Starting {
            self.supervisor
                .check_drives(&self.health, &self.feedback, now);
        }
        self.supervisor.check_overrun(overrun && engaged, now);
        self.supervisor.check_fk(self.fk_ok, engaged, now);
        if engaged {
            self.supervisor
                .check_sensors(self.imu.as_ref(), self.lvdt.as_ref(), now);
            if let Some(cmd) = commanded {
                self.supervisor.check_following(&self.feedback, &cmd, now);
            }
        } else {
            self.supervisor.note_disengaged();
        }

        // 3. Commands. The e-stop switch first: it must not wait behind a full queue.
        self.estop_this_tick = self.estop_switch.as_ref().is_some_and(EStopSwitch::take);
        if self.estop_this_tick {
            self.handle_command(CommandEnvelope {
                id: ESTOP_SWITCH_ID,
                command: Command::EStop,
            });
        }
        for _ in 0..super::bridge::MAX_COMMANDS_PER_TICK {
            let Some(c) = self.commands.try_next() else {
                break;
            };
            self.handle_command(c);
        }
        self.estop_this_tick = false;

        // 4.–5. State machine, IK and setpoint rules.
        let mut trip = self.supervisor.take();
        if let Some(t) = trip {
            self.react(t);
        }
        let setpoint = self.advance();
        self.reset_this_tick = false;
        let (lengths, setpoint_trip) = self.limit_setpoint(setpoint);
        if trip.is_none() {
            trip = setpoint_trip;
        }

        // 6. Write.
        let applied = self.io.send_cycle(lengths.as_ref(), now);
        self.note_applied(applied, lengths.as_ref());

        // 7. Publish.
        let report = TickReport {
            cycle: self.cycle,
            time: now,
            state: self.state,
            phase: self.phase(),
            setpoints_applied: applied,
            trip,
            release: self.release_now,
            lateness_ns,
            overrun,
        };
        self.publish(&report, lengths.as_ref());
        report
    }

    /// Deadline keeping: lateness against the current deadline, the next deadline (skipping
    /// any that passed without a tick), histogram.
    fn keep_time(&mut self, now: RigTime) -> (u64, bool) {
        let deadline = self.next_deadline.unwrap_or(now);
        let lateness = now.nanos_since(deadline);
        let missed = lateness / self.period_ns;
        let overrun = missed > 0;
        self.timing.record(lateness, overrun);
        if missed > 1 {
            self.timing.record_skipped(missed - 1);
        }
        self.next_deadline = Some(deadline.add_nanos((missed + 1) * self.period_ns));
        (lateness, overrun)
    }

    /// FK of the measured legs, warm-started from the previous pose (and once from neutral
    /// if that fails).
    fn measure(&mut self) {
        self.fk_ok = false;
        if !self.feedback.iter().all(|f| f.valid) {
            return;
        }
        let lengths: [f64; LEGS] = std::array::from_fn(|i| self.feedback[i].position_m);
        let h = &self.rig.hexapod;
        let fk = h
            .forward(&lengths, &self.measured, &FkOptions::REALTIME)
            .or_else(|_| h.forward(&lengths, &Pose::NEUTRAL, &FkOptions::REALTIME));
        if let Ok(sol) = fk {
            self.measured = sol.pose;
            self.fk_ok = true;
        }
    }

    fn note_applied(&mut self, applied: bool, lengths: Option<&[f64; LEGS]>) {
        match (applied, lengths) {
            (true, Some(l)) => {
                self.history.accept(l, self.rig.period_s);
                self.applied = [Some(*l), self.applied[0]];
            }
            _ => {
                self.history.clear();
                self.applied = [None; 2];
                self.last_cmd = None;
            }
        }
    }

    fn publish(&mut self, report: &TickReport, lengths: Option<&[f64; LEGS]>) {
        let feedback_m: [f64; LEGS] = std::array::from_fn(|i| self.feedback[i].position_m);
        let setpoint_m = lengths.copied().unwrap_or(feedback_m);
        let pred = self.live.prediction();
        let commanded = self.last_cmd.map_or(self.measured, |m| m.pose);
        let live = self.live.figures();
        let t = TickSnapshot {
            cycle: self.cycle,
            time: self.now,
            state: self.state,
            phase: report.phase,
            run_time_s: self.playout_time_s(),
            commanded_pose: commanded.to_array(),
            measured_pose: self.measured.to_array(),
            fk_ok: self.fk_ok,
            leg_setpoint_m: setpoint_m,
            leg_feedback_m: feedback_m,
            following_error_m: self.following_m,
            drive_state: std::array::from_fn(|i| self.feedback[i].state),
            imu_roll: self.imu_reading(),
            lvdt_disp: self.lvdt_reading(),
            predicted_roll_rad: pred.roll_rad,
            predicted_disp_m: pred.disp_m,
            live,
            lateness_ns: report.lateness_ns,
            compute_ns: self.compute_ns,
            overruns: self.timing.stats().overruns,
            records_dropped: self.records_dropped,
        };
        if !self.sink.try_publish(&t) {
            self.records_dropped += 1;
        }
        let s = StatusSnapshot {
            cycle: self.cycle,
            time: self.now,
            state: self.state,
            phase: report.phase,
            run_kind: self.run.as_ref().map(|r| r.kind()),
            run_progress: self.playout_progress(),
            fault: self.fault,
            readiness: self.readiness(),
            live,
            last_run: self.last_summary,
            timing: self.timing.stats(),
            commanded_pose: commanded.to_array(),
            measured_pose: self.measured.to_array(),
        };
        self.status.try_publish(&s);
    }

    /// Sends an event to the sink, counting drops.
    pub(super) fn emit(&mut self, e: ControlEvent) {
        if !self.sink.try_event(&e) {
            self.events_dropped += 1;
        }
    }

    fn imu_reading(&self) -> SensorReading {
        match self.imu {
            Some(s) => {
                let age_s = self.now.nanos_since(s.received_at) as f64 * 1e-9;
                SensorReading {
                    value: s.roll_rad,
                    valid: s.valid && age_s <= self.supervisor.limits().imu_stale_s,
                    age_s,
                    rate_hz: self.imu_rate.rate_hz(),
                }
            }
            None => SensorReading {
                value: f64::NAN,
                valid: false,
                age_s: f64::INFINITY,
                rate_hz: 0.0,
            },
        }
    }

    fn lvdt_reading(&self) -> SensorReading {
        match self.lvdt {
            Some(s) => {
                let age_s = self.now.nanos_since(s.received_at) as f64 * 1e-9;
                SensorReading {
                    value: s.disp_m,
                    valid: s.valid && age_s <= self.supervisor.limits().lvdt_stale_s,
                    age_s,
                    rate_hz: self.lvdt_rate.rate_hz(),
                }
            }
            None => SensorReading {
                value: f64::NAN,
                valid: false,
                age_s: f64::INFINITY,
                rate_hz: 0.0,
            },
        }
    }

    /// Whether a run could be engaged now.
    pub fn readiness(&self) -> Readiness {
        let fresh = self.feedback.iter().all(|f| {
            f.valid && f.age_cycles < u64::from(self.supervisor.limits().feedback_stale_cycles)
        });
        let tol = self.supervisor.limits().park_tolerance_m;
        Readiness {
            drives_healthy: self.health.is_healthy()
                && self.health.phase == PowerPhase::Disabled
                && fresh,
            sensors_live: self.supervisor.sensors_live(
                self.imu.as_ref(),
                self.lvdt.as_ref(),
                self.now,
            ),
            at_park: fresh
                && (0..LEGS)
                    .all(|i| (self.feedback[i].position_m - self.park_lengths_m[i]).abs() <= tol),
        }
    }

    /// Tells the loop how long the previous tick's work took (the runner measures it); it is
    /// recorded with the next tick.
    pub fn note_compute_ns(&mut self, ns: u64) {
        self.compute_ns = ns;
    }

    /// The absolute deadline of the next tick (`None` before the first tick).
    pub fn next_deadline(&self) -> Option<RigTime> {
        self.next_deadline
    }

    /// Control period, ns.
    pub fn period_ns(&self) -> u64 {
        self.period_ns
    }

    /// The state.
    pub fn state(&self) -> ControlState {
        self.state
    }

    /// The latched fault, if any.
    pub fn fault(&self) -> Option<FaultRecord> {
        self.fault
    }

    /// Deadline-keeping histogram.
    pub fn timing(&self) -> &LatenessHistogram {
        &self.timing
    }

    /// The live comparison (model and statistics).
    pub fn live(&self) -> &LiveComparison {
        &self.live
    }

    /// Summary of the last finished run.
    pub fn last_summary(&self) -> Option<RunSummary> {
        self.last_summary
    }

    /// The measured platform pose (FK), and whether FK converged in the last tick.
    pub fn measured_pose(&self) -> (Pose, bool) {
        (self.measured, self.fk_ok)
    }

    /// The latest leg feedback.
    pub fn feedback(&self) -> &[LegIo; LEGS] {
        &self.feedback
    }

    /// What the run preparation needs of this rig (the loop's own kinematics and limits).
    pub fn run_rig(&self) -> &RunRig {
        &self.rig
    }

    /// Records the sink dropped; events the sink dropped.
    pub fn drops(&self) -> (u64, u64) {
        (self.records_dropped, self.events_dropped)
    }

    /// The actuator side.
    pub fn io(&self) -> &IO {
        &self.io
    }

    /// The actuator side, mutably (the mock rig steps its drives through it).
    pub fn io_mut(&mut self) -> &mut IO {
        &mut self.io
    }

    /// The sensor inputs.
    pub fn sensors(&self) -> &S {
        &self.sensors
    }

    /// The sensor inputs, mutably (in-process feeders write samples through it).
    pub fn sensors_mut(&mut self) -> &mut S {
        &mut self.sensors
    }

    /// The record sink.
    pub fn sink(&self) -> &R {
        &self.sink
    }

    /// The record sink, mutably.
    pub fn sink_mut(&mut self) -> &mut R {
        &mut self.sink
    }

    /// Steps `ticks` ticks on a mock clock, faster than real time: each tick runs at the
    /// clock's time, then `after` runs (step the mock drives, feed sensors, inject faults),
    /// then the clock is moved to the next deadline (unless `after` moved it further, which
    /// is how tests make a tick late). Returns the last tick's report.
    pub fn step_ticks(
        &mut self,
        clock: &MockClock,
        ticks: usize,
        mut after: impl FnMut(&mut Self, &TickReport),
    ) -> Option<TickReport> {
        use crate::hw::Clock;
        let mut last = None;
        for _ in 0..ticks {
            let report = self.tick(clock.now());
            after(self, &report);
            if let Some(next) = self.next_deadline
                && clock.now() < next
            {
                clock.set(next);
            }
            last = Some(report);
        }
        last
    }
}

impl<IO, S, R> std::fmt::Debug for ControlLoop<IO, S, R> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ControlLoop")
            .field("cycle", &self.cycle)
            .field("state", &self.state)
            .field("fault", &self.fault)
            .finish_non_exhaustive()
    }
}
