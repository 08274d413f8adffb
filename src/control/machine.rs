//! The state machine of [`ControlLoop`]: commands, reactions to tripped rules, and the
//! motion each tick commands (moves, playout, park, settle, disable), with the setpoint
//! rules applied before anything is sent.

use crate::config::LEGS;
use crate::hw::RigTime;
use crate::physics::{heave_release_state, roll_release_state};

use super::bridge::{
    CommandEnvelope, CommandOutcome, ControlEvent, EngageRefusal, FaultRecord, RunEnd, RunSummary,
    Transition,
};
use super::control_loop::ControlLoop;
use super::io::{DriveState, IoEvent, PowerCommand, PowerPhase, RigIo};
use super::motion::{MotionState, MoveLimits};
use super::run::{
    PreflightFailure, PreparedRun, ReleaseTarget, RunKind, check_pose, pose_limit_failure,
};
use super::sensors::SensorInputs;
use super::supervisor::{Reaction, RuleId, Trip};
use super::{Command, ControlState, Phase, RecordSink};

/// Time the platform holds the park pose under power before the drives are disabled, s.
pub const SETTLE_S: f64 = 0.25;

/// Longest wait for the drives to report disabled after disable voltage, s.
pub const DISABLE_TIMEOUT_S: f64 = 1.0;

/// Longest wait for the drives to finish a quick stop before voltage is disabled anyway, s.
pub const QUICK_STOP_TIMEOUT_S: f64 = 2.0;

/// Samples of a move planned in the tick (align, stop-park) checked before it starts. The
/// moves are short and smooth and every setpoint is checked again as it is sent.
pub const TICK_MOVE_CHECK_SAMPLES: usize = 16;

/// What follows the enable sequence.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum AfterEnable {
    /// Align onto the park pose, then the run's engage move.
    Engage,
    /// Move to the park pose, settle, disable.
    Park,
}

/// The motion being commanded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Motion {
    Idle,
    Enabling { then: AfterEnable },
    Aligning { t_s: f64, then: AfterEnable },
    Engage { t_s: f64 },
    Playout { k: usize },
    Finish { t_s: f64 },
    ParkMove { t_s: f64 },
    Settling { since: RigTime },
    Disabling { since: RigTime },
    QuickStopping { since: RigTime },
}

fn elapsed_s(now: RigTime, since: RigTime) -> f64 {
    now.nanos_since(since) as f64 * 1e-9
}

impl<IO: RigIo, S: SensorInputs, R: RecordSink> ControlLoop<IO, S, R> {
    pub(super) fn note_io_event(&mut self, e: &IoEvent) {
        if *e == IoEvent::Enabled {
            self.enabled_event = true;
        }
    }

    /// Drives enabled or being enabled under the state machine's control.
    pub(super) fn is_engaged(&self) -> bool {
        matches!(
            self.state,
            ControlState::Engaging | ControlState::Running | ControlState::Parking
        )
    }

    pub(super) fn set_state(&mut self, to: ControlState, reason: Transition) {
        if to != self.state {
            let from = self.state;
            self.state = to;
            self.emit(ControlEvent::StateChanged {
                at: self.now,
                from,
                to,
                reason,
            });
        }
    }

    pub(super) fn handle_command(&mut self, c: CommandEnvelope) {
        let CommandEnvelope { id, command } = c;
        let name = command.name();
        let outcome = match command {
            Command::EStop => {
                self.trip_now(RuleId::EStop);
                CommandOutcome::Accepted
            }
            // A reset queued before an e-stop press that this tick took must not clear it.
            Command::ResetFault if self.estop_this_tick => {
                CommandOutcome::InvalidInState(self.state)
            }
            Command::ResetFault => match self.state {
                ControlState::Fault | ControlState::EStopped
                    if !matches!(self.motion, Motion::QuickStopping { .. }) =>
                {
                    self.resetting = true;
                    self.reset_this_tick = true;
                    if self.health.faulted.iter().any(|&f| f) {
                        self.io.power(PowerCommand::FaultReset, self.now);
                    }
                    CommandOutcome::Accepted
                }
                s => CommandOutcome::InvalidInState(s),
            },
            Command::Stop => self.stop_command(),
            // A refused run is dropped here: freeing is not allocating, and it happens once.
            Command::StartRun(run) => match self.engage_refusal(&run) {
                Some(r) => CommandOutcome::EngageRefused(r),
                None => {
                    self.engage(run);
                    CommandOutcome::Accepted
                }
            },
        };
        self.emit(ControlEvent::Command {
            at: self.now,
            id,
            command: name,
            outcome,
        });
    }

    fn engage_refusal(&self, run: &PreparedRun) -> Option<EngageRefusal> {
        if self.state != ControlState::Parked {
            return Some(EngageRefusal::NotParked);
        }
        let r = self.readiness();
        if run.fingerprint() != self.rig.fingerprint {
            Some(EngageRefusal::PreflightNotForThisRig)
        } else if !r.drives_healthy || self.supervisor.pending().is_some() {
            // A trip pending in Parked is a drive, bus or e-stop rule (sensor rules are not
            // checked there): the drives are not fit to engage.
            Some(EngageRefusal::DrivesNotHealthy)
        } else if !r.sensors_live {
            Some(EngageRefusal::SensorsNotLive)
        } else if !r.at_park || !self.fk_ok {
            Some(EngageRefusal::NotAtPark)
        } else {
            None
        }
    }

    fn engage(&mut self, run: Box<PreparedRun>) {
        // The run's own parameter set, or the config's again after a run that had one. It
        // was validated with the run (`PreparedRun::with_model_params`), so this holds.
        let params = run.model_params().copied().unwrap_or(self.config_params);
        let switched = self.live.set_params(params);
        debug_assert!(
            switched.is_ok(),
            "run parameters not validated: {switched:?}"
        );
        // The boom is at rest while parked: the model starts from what the sensors show.
        if let (Some(i), Some(l)) = (self.imu, self.lvdt) {
            self.live.reset_model_from_measured(i.roll_rad, l.disp_m);
        }
        self.run = Some(run);
        self.io.power(PowerCommand::Enable, self.now);
        self.motion = Motion::Enabling {
            then: AfterEnable::Engage,
        };
        self.set_state(ControlState::Engaging, Transition::RunStarted);
    }

    fn stop_command(&mut self) -> CommandOutcome {
        match self.state {
            ControlState::Engaging | ControlState::Running => {
                self.finish_run(RunEnd::Stopped);
                self.begin_park();
                CommandOutcome::Accepted
            }
            ControlState::Parking => CommandOutcome::Accepted,
            ControlState::Parked => {
                let r = self.readiness();
                if r.at_park {
                    CommandOutcome::Accepted
                } else if r.drives_healthy && self.fk_ok {
                    self.io.power(PowerCommand::Enable, self.now);
                    self.motion = Motion::Enabling {
                        then: AfterEnable::Park,
                    };
                    self.set_state(ControlState::Parking, Transition::StopRequested);
                    CommandOutcome::Accepted
                } else {
                    CommandOutcome::InvalidInState(self.state)
                }
            }
            s => CommandOutcome::InvalidInState(s),
        }
    }

    /// Trips `rule` now (no figures) and reacts.
    fn trip_now(&mut self, rule: RuleId) {
        self.react(Trip {
            rule,
            at: self.now,
            leg: None,
            value: f64::NAN,
            limit: f64::NAN,
        });
    }

    /// Latches `t` if it is the first fault or more severe than the latched one.
    fn latch(&mut self, t: &Trip) {
        let rec = FaultRecord {
            rule: t.rule,
            reaction: t.reaction(),
            at: t.at,
            leg: t.leg,
            value: t.value,
            limit: t.limit,
        };
        if self.fault.is_none_or(|f| rec.reaction > f.reaction) {
            self.fault = Some(rec);
            self.resetting = false;
            self.emit(ControlEvent::Fault {
                at: self.now,
                fault: rec,
            });
        }
    }

    /// The state machine's reaction to a tripped rule.
    pub(super) fn react(&mut self, t: Trip) {
        let estop = t.rule == RuleId::EStop;
        if estop {
            // A press always cancels a reset in progress, even when already e-stopped.
            self.resetting = false;
        }
        match self.state {
            ControlState::EStopped => return,
            ControlState::Fault => {
                if estop {
                    self.latch(&t);
                    self.disable_now(ControlState::EStopped);
                } else if t.reaction() == Reaction::DisableNow
                    && matches!(self.motion, Motion::QuickStopping { .. })
                {
                    self.latch(&t);
                    self.disable_now(ControlState::Fault);
                }
                return;
            }
            ControlState::Initialising | ControlState::Parked => {
                if self.state == ControlState::Initialising {
                    // A restart that fails: its own cause replaces the fault it was to clear.
                    self.fault = None;
                }
                self.latch(&t);
                self.disable_now(if estop {
                    ControlState::EStopped
                } else {
                    ControlState::Fault
                });
                return;
            }
            ControlState::Engaging | ControlState::Running | ControlState::Parking => {}
        }
        self.latch(&t);
        if self.state == ControlState::Running || self.state == ControlState::Engaging {
            self.finish_run(RunEnd::Aborted);
        }
        match t.reaction() {
            Reaction::DisableNow => self.disable_now(if estop {
                ControlState::EStopped
            } else {
                ControlState::Fault
            }),
            Reaction::QuickStop => self.quick_stop_now(),
            Reaction::ControlledPark => match self.motion {
                // Already on the way to park: keep going; the fault shows at the end.
                Motion::Finish { .. }
                | Motion::ParkMove { .. }
                | Motion::Settling { .. }
                | Motion::Disabling { .. }
                | Motion::QuickStopping { .. } => {}
                _ => self.begin_park(),
            },
        }
    }

    fn disable_now(&mut self, to: ControlState) {
        self.io.power(PowerCommand::DisableVoltage, self.now);
        self.motion = Motion::Idle;
        let reason = if to == ControlState::EStopped {
            Transition::EStop
        } else {
            Transition::Fault
        };
        self.set_state(to, reason);
    }

    fn quick_stop_now(&mut self) {
        self.io.power(PowerCommand::QuickStop, self.now);
        self.motion = Motion::QuickStopping { since: self.now };
        self.set_state(ControlState::Fault, Transition::Fault);
    }

    /// Controlled park from the last commanded state (or straight to disable if nothing is
    /// being commanded yet).
    /// Why a park begins: a latched fault, or else the operator's stop.
    fn park_reason(&self) -> Transition {
        if self.fault.is_some() {
            Transition::Fault
        } else {
            Transition::StopRequested
        }
    }

    pub(super) fn begin_park(&mut self) {
        let from = match self.last_cmd {
            Some(m) if self.health.phase == PowerPhase::Enabled => m,
            _ => {
                self.io.power(PowerCommand::DisableVoltage, self.now);
                self.motion = Motion::Disabling { since: self.now };
                self.set_state(ControlState::Parking, self.park_reason());
                return;
            }
        };
        let park = self.rig.park;
        if self.plan_tick_move(&from, &park) {
            self.motion = Motion::ParkMove { t_s: 0.0 };
            self.set_state(ControlState::Parking, self.park_reason());
        } else {
            let t = Trip {
                rule: RuleId::SetpointWorkspace,
                at: self.now,
                leg: None,
                value: f64::NAN,
                limit: f64::NAN,
            };
            self.latch(&t);
            self.quick_stop_now();
        }
    }

    /// Plans `tick_move` from `from` to `to` and checks it at a few samples.
    fn plan_tick_move(&mut self, from: &MotionState, to: &crate::kinematics::Pose) -> bool {
        let limits = MoveLimits::for_move(&self.rig.hexapod, &self.rig.actuators, from, to);
        if self
            .planner
            .plan(from, to, &limits, &mut self.tick_move)
            .is_err()
        {
            return false;
        }
        let d = self.tick_move.duration_s();
        (0..=TICK_MOVE_CHECK_SAMPLES).all(|k| {
            let t = d * k as f64 / TICK_MOVE_CHECK_SAMPLES as f64;
            check_pose(&self.rig, &self.tick_move.sample(t).pose).is_ok()
        })
    }

    /// Ends the playout (if one was running): stops the comparison, keeps the summary.
    fn finish_run(&mut self, end: RunEnd) {
        let Some(run) = &self.run else { return };
        let played_s = match self.motion {
            Motion::Playout { k } => k as f64 * self.rig.period_s,
            _ if end == RunEnd::Completed => run.duration_s(self.rig.period_s),
            _ => 0.0,
        };
        let kind = run.kind();
        let figures = self.live.figures();
        self.live.stop_comparing();
        let summary = RunSummary {
            kind,
            end,
            played_s,
            roll: figures.roll,
            disp: figures.disp,
        };
        self.last_summary = Some(summary);
        self.emit(ControlEvent::RunFinished {
            at: self.now,
            summary,
        });
    }

    /// Advances the motion by one tick; the motion state to command, if any.
    pub(super) fn advance(&mut self) -> Option<MotionState> {
        let dt = self.rig.period_s;
        let now = self.now;
        match self.state {
            ControlState::Initialising => {
                if self.health.phase == PowerPhase::Disabled {
                    // A restart from a fault kept it latched until the drives were up again.
                    self.fault = None;
                    self.set_state(ControlState::Parked, Transition::DrivesStarted);
                }
                return None;
            }
            ControlState::Fault | ControlState::EStopped if self.resetting => {
                self.try_rearm();
            }
            _ => {}
        }
        match self.motion {
            Motion::Idle => None,
            Motion::Enabling { then } => {
                if !(self.enabled_event || self.health.phase == PowerPhase::Enabled) {
                    return None;
                }
                let lengths: [f64; LEGS] = std::array::from_fn(|i| self.feedback[i].position_m);
                let from = MotionState::at_rest(self.measured);
                let park = self.rig.park;
                if !self.fk_ok {
                    // Hold (the drives keep their position) until FK finds the pose; SAF-017
                    // trips if it does not within a few cycles.
                    return None;
                }
                if !self.plan_tick_move(&from, &park) {
                    self.trip_now(RuleId::SetpointWorkspace);
                    return None;
                }
                self.history.restart_at(&lengths);
                self.last_cmd = Some(from);
                self.motion = Motion::Aligning { t_s: 0.0, then };
                self.advance()
            }
            Motion::Aligning { t_s, then } => {
                let t = t_s + dt;
                let s = self.tick_move.sample(t);
                if t >= self.tick_move.duration_s() {
                    self.motion = match then {
                        AfterEnable::Engage => Motion::Engage { t_s: 0.0 },
                        AfterEnable::Park => Motion::Settling { since: now },
                    };
                } else {
                    self.motion = Motion::Aligning { t_s: t, then };
                }
                Some(s)
            }
            Motion::Engage { t_s } => {
                let t = t_s + dt;
                let m = self.run.as_ref().map(|r| r.engage_move().sample(t));
                let done = self
                    .run
                    .as_ref()
                    .is_none_or(|r| t >= r.engage_move().duration_s());
                self.motion = if done {
                    Motion::Playout { k: 0 }
                } else {
                    Motion::Engage { t_s: t }
                };
                m
            }
            Motion::Playout { k } => self.playout(k),
            Motion::Finish { t_s } => {
                let t = t_s + dt;
                let m = self.run.as_ref().map(|r| r.finish_move().sample(t));
                if self
                    .run
                    .as_ref()
                    .is_none_or(|r| t >= r.finish_move().duration_s())
                {
                    self.motion = Motion::Settling { since: now };
                } else {
                    self.motion = Motion::Finish { t_s: t };
                }
                m
            }
            Motion::ParkMove { t_s } => {
                let t = t_s + dt;
                let s = self.tick_move.sample(t);
                self.motion = if t >= self.tick_move.duration_s() {
                    Motion::Settling { since: now }
                } else {
                    Motion::ParkMove { t_s: t }
                };
                Some(s)
            }
            Motion::Settling { since } => {
                if elapsed_s(now, since) >= SETTLE_S {
                    self.io.power(PowerCommand::DisableVoltage, now);
                    self.motion = Motion::Disabling { since: now };
                    return None;
                }
                Some(MotionState::at_rest(self.rig.park))
            }
            Motion::Disabling { since } => {
                let off = self
                    .feedback
                    .iter()
                    .all(|f| !matches!(f.state, DriveState::Enabled | DriveState::QuickStop));
                if off || elapsed_s(now, since) >= DISABLE_TIMEOUT_S {
                    self.motion = Motion::Idle;
                    let (to, reason) = if self.fault.is_some() {
                        (ControlState::Fault, Transition::Fault)
                    } else {
                        (ControlState::Parked, Transition::Parked)
                    };
                    self.set_state(to, reason);
                }
                None
            }
            Motion::QuickStopping { since } => {
                let stopped = self
                    .feedback
                    .iter()
                    .all(|f| !matches!(f.state, DriveState::Enabled | DriveState::QuickStop));
                if stopped || elapsed_s(now, since) >= QUICK_STOP_TIMEOUT_S {
                    self.io.power(PowerCommand::DisableVoltage, now);
                    self.motion = Motion::Idle;
                }
                None
            }
        }
    }

    fn playout(&mut self, k: usize) -> Option<MotionState> {
        let run = self.run.as_ref()?;
        let n = run.poses().len();
        if k >= n {
            self.finish_run(RunEnd::Completed);
            self.motion = Motion::Finish { t_s: 0.0 };
            self.set_state(ControlState::Parking, Transition::RunCompleted);
            return self.advance();
        }
        let pose = run.poses()[k];
        let kind = run.kind();
        let release_at = run.release_sample();
        if k == 0 {
            self.set_state(ControlState::Running, Transition::Engaged);
            if !matches!(kind, RunKind::Release(_)) {
                self.live.start_comparing();
            }
        }
        if let (RunKind::Release(target), Some(at)) = (kind, release_at)
            && k == at
        {
            self.release(target);
        }
        self.motion = Motion::Playout { k: k + 1 };
        Some(MotionState::at_rest(pose))
    }

    /// The release instant: reset the model from the measured boom (or the idealised
    /// initial state if a sensor is not valid), start comparing, tell the world.
    fn release(&mut self, target: ReleaseTarget) {
        let measured = match (self.imu, self.lvdt) {
            (Some(i), Some(l)) if i.valid && l.valid => Some((i.roll_rad, l.disp_m)),
            _ => None,
        };
        let (roll_rad, disp_m) = match measured {
            Some((r, d)) => {
                self.live.reset_model_from_measured(r, d);
                (r, d)
            }
            None => {
                let p = *self.live.params();
                let ideal = match target {
                    ReleaseTarget::Roll { roll_rad } => roll_release_state(&p, roll_rad),
                    ReleaseTarget::Lift { lift_m } => heave_release_state(&p, lift_m),
                };
                match ideal {
                    Ok(s) => {
                        self.live.reset_model(s);
                        (s.theta_rad, s.displacement_m(&p))
                    }
                    Err(_) => (f64::NAN, f64::NAN),
                }
            }
        };
        self.live.start_comparing();
        self.release_now = Some(target);
        self.emit(ControlEvent::ReleaseRequested {
            at: self.now,
            target,
            roll_rad,
            disp_m,
        });
    }

    fn try_rearm(&mut self) {
        if self.reset_this_tick && self.may_restart() {
            // The fault stays latched through Initialising; Parked clears it.
            self.io.power(PowerCommand::Start, self.now);
            self.resetting = false;
            self.supervisor.rearm();
            self.set_state(ControlState::Initialising, Transition::Restart);
            return;
        }
        let drives_off = self
            .feedback
            .iter()
            .all(|f| f.valid && f.state == DriveState::Disabled);
        if self.health.is_healthy() && self.health.phase == PowerPhase::Disabled && drives_off {
            self.fault = None;
            self.resetting = false;
            self.supervisor.rearm();
            self.set_state(ControlState::Parked, Transition::Rearmed);
        }
    }

    /// Whether a reset may start all six drives again, as at boot: after a failed start-up,
    /// or when a drive rebooted (lost its configuration) and every other drive is heard —
    /// heartbeat, fresh feedback — and reports off, since the start-up resets their
    /// communication. Only the tick that accepts a reset restarts: a reset left pending by
    /// an earlier cause never sets it off later. Each drive's own statusword is checked
    /// again at its start-up (`Expect::MotorUnpowered`).
    fn may_restart(&self) -> bool {
        let h = &self.health;
        if h.bus_off {
            return false;
        }
        if h.phase == PowerPhase::StartupFailed {
            return true;
        }
        let stale = u64::from(self.supervisor.limits().feedback_stale_cycles);
        h.any_rebooted()
            && h.phase == PowerPhase::Disabled
            && (0..LEGS).all(|i| {
                let f = &self.feedback[i];
                h.rebooted[i]
                    || (!h.heartbeat_lost[i]
                        && f.valid
                        && f.age_cycles < stale
                        && f.state == DriveState::Disabled)
            })
    }

    /// IK and the setpoint rules (SAF-001…005) for this tick's commanded state; on a trip the
    /// state machine reacts and the park move's first sample is tried instead, else the
    /// drives quick-stop. Returns the leg setpoints to send and the trip, if any.
    pub(super) fn limit_setpoint(
        &mut self,
        setpoint: Option<MotionState>,
    ) -> (Option<[f64; LEGS]>, Option<Trip>) {
        let Some(ms) = setpoint else {
            return (None, None);
        };
        if self.health.phase != PowerPhase::Enabled {
            return (None, None);
        }
        match self.check_setpoint(&ms) {
            Ok(l) => {
                self.note_commanded(&ms);
                (Some(l), None)
            }
            Err(trip) => {
                let parking_already = self.state == ControlState::Parking;
                self.react(trip);
                if !parking_already
                    && matches!(self.motion, Motion::ParkMove { .. })
                    && let Some(ms2) = self.advance()
                    && let Ok(l) = self.check_setpoint(&ms2)
                {
                    self.note_commanded(&ms2);
                    return (Some(l), Some(trip));
                }
                if self.state != ControlState::EStopped
                    && !matches!(self.motion, Motion::QuickStopping { .. } | Motion::Idle)
                {
                    self.quick_stop_now();
                }
                (None, Some(trip))
            }
        }
    }

    fn check_setpoint(&self, ms: &MotionState) -> Result<[f64; LEGS], Trip> {
        let trip = |rule, leg: Option<usize>, value, limit| Trip {
            rule,
            at: self.now,
            leg: leg.map(|l| l as u8),
            value,
            limit,
        };
        let pose = &ms.pose;
        if !pose.is_finite() {
            return Err(trip(RuleId::SetpointNonFinite, None, f64::NAN, f64::NAN));
        }
        if let Some(PreflightFailure::PoseLimit { value, min_max, .. }) =
            pose_limit_failure(&self.rig.pose_limits, pose)
        {
            let limit = if value < min_max[0] {
                min_max[0]
            } else {
                min_max[1]
            };
            return Err(trip(RuleId::PoseSoftLimit, None, value, limit));
        }
        let c = self.rig.hexapod.check(pose);
        let lengths = c.lengths_m;
        if let Some(i) = lengths.iter().position(|l| !l.is_finite()) {
            return Err(trip(RuleId::SetpointNonFinite, Some(i), f64::NAN, f64::NAN));
        }
        if !c.is_reachable() {
            return Err(trip(
                RuleId::SetpointWorkspace,
                None,
                c.conditioning.sigma_min_norm,
                self.rig.hexapod.limits().sigma_min_norm_guard,
            ));
        }
        if let Some([(lv, v), (la, a)]) = self.history.rates(&lengths, self.rig.period_s) {
            let act = &self.rig.actuators;
            if v > act.max_velocity_m_per_s {
                return Err(trip(
                    RuleId::SetpointVelocity,
                    Some(lv),
                    v,
                    act.max_velocity_m_per_s,
                ));
            }
            if a > act.max_acceleration_m_per_s2 {
                return Err(trip(
                    RuleId::SetpointAcceleration,
                    Some(la),
                    a,
                    act.max_acceleration_m_per_s2,
                ));
            }
        }
        Ok(lengths)
    }

    /// Records the commanded state with finite-difference rates (what a stop plans from).
    fn note_commanded(&mut self, ms: &MotionState) {
        let dt = self.rig.period_s;
        let p = ms.pose.to_array();
        self.last_cmd = Some(match self.last_cmd {
            Some(prev) => {
                let q = prev.pose.to_array();
                let v: [f64; 6] = std::array::from_fn(|k| (p[k] - q[k]) / dt);
                MotionState {
                    pose: ms.pose,
                    velocity: v,
                    acceleration: std::array::from_fn(|k| (v[k] - prev.velocity[k]) / dt),
                }
            }
            None => MotionState::at_rest(ms.pose),
        });
    }

    /// The step within the state.
    pub fn phase(&self) -> Phase {
        match self.motion {
            Motion::Idle => Phase::Idle,
            Motion::Enabling { .. } => Phase::Enabling,
            Motion::Aligning { .. } => Phase::Aligning,
            Motion::Engage { .. } => Phase::EngageMove,
            Motion::Playout { k } => self.playout_phase(k),
            Motion::Finish { .. } => Phase::FinishMove,
            Motion::ParkMove { .. } => Phase::ParkMove,
            Motion::Settling { .. } => Phase::Settling,
            Motion::Disabling { .. } => Phase::Disabling,
            Motion::QuickStopping { .. } => Phase::QuickStopping,
        }
    }

    fn playout_phase(&self, next_k: usize) -> Phase {
        let Some(run) = &self.run else {
            return Phase::Steady;
        };
        // `next_k` is the sample the next tick plays; this tick played the one before.
        let k = next_k.saturating_sub(1);
        match run.kind() {
            RunKind::Hold => Phase::Holding,
            RunKind::Release(_) => {
                if run.release_sample().is_some_and(|r| k < r) {
                    Phase::AwaitingRelease
                } else {
                    Phase::Released
                }
            }
            RunKind::Signal => {
                let n = run.poses().len();
                let fade = run.fade_samples();
                if k < fade {
                    Phase::FadeIn
                } else if k + fade >= n {
                    Phase::FadeOut
                } else {
                    Phase::Steady
                }
            }
        }
    }

    /// Playout time of the sample played this tick, s (0 outside the playout).
    pub(super) fn playout_time_s(&self) -> f64 {
        match self.motion {
            Motion::Playout { k } => k.saturating_sub(1) as f64 * self.rig.period_s,
            _ => 0.0,
        }
    }

    /// Playout progress 0..=1.
    pub(super) fn playout_progress(&self) -> f64 {
        match (&self.run, self.motion) {
            (Some(run), Motion::Playout { k }) => k as f64 / run.poses().len().max(1) as f64,
            (Some(_), Motion::Finish { .. }) if self.state == ControlState::Parking => 1.0,
            _ => 0.0,
        }
    }
}
