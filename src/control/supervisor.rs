//! The safety supervisor: a table of rules, each with an id (`SAF-001` …), a documented
//! trigger, a reaction (stop category) and a latency budget, and the checks that trip them.
//!
//! Every tick the loop feeds the supervisor what it read (drive events and feedback, sensor
//! samples, deadline keeping) and what it is about to send (the setpoint); the supervisor
//! keeps the most severe trip of the tick and the state machine reacts. Rules and reactions
//! are listed with their reasons in `src/control/SAFETY.md`; a test checks that every id in
//! [`RULES`] is in that file and has a test named after it.
//!
//! Everything here is `Copy` and allocation-free.

use crate::config::{LEGS, SafetyLimits};
use crate::hw::RigTime;

use super::io::{IoEvent, IoHealth, LegIo};
use super::sensors::{ImuRollSample, LvdtSample};

/// How the rig is stopped when a rule trips (IEC 60204-1 stop categories).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Reaction {
    /// Category 1 by the daemon: jerk-limited move to park under power, settle, then
    /// disable. Used when the drives, feedback and timing are sound.
    ControlledPark,
    /// Category 1 by the drives: CiA 402 quick stop (ramp on 0x6085), then disable voltage.
    /// Used when the drives, their feedback or the loop's timing are the problem.
    QuickStop,
    /// Category 0: disable voltage at once.
    DisableNow,
}

impl Reaction {
    /// IEC 60204-1 stop category.
    pub const fn stop_category(self) -> u8 {
        match self {
            Self::ControlledPark | Self::QuickStop => 1,
            Self::DisableNow => 0,
        }
    }

    /// Stable short name.
    pub const fn name(self) -> &'static str {
        match self {
            Self::ControlledPark => "controlled_park",
            Self::QuickStop => "quick_stop",
            Self::DisableNow => "disable_now",
        }
    }
}

/// When a rule is checked.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scope {
    /// In every state after initialisation (also Parked: the fault latches).
    Always,
    /// While the drives are enabled or being enabled (Engaging, Running, Parking).
    Engaged,
    /// On every setpoint before it is sent.
    Setpoint,
}

/// The rules, by name. `RuleId as usize` indexes [`RULES`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum RuleId {
    /// SAF-001.
    SetpointWorkspace,
    /// SAF-002.
    SetpointVelocity,
    /// SAF-003.
    SetpointAcceleration,
    /// SAF-004.
    PoseSoftLimit,
    /// SAF-005.
    SetpointNonFinite,
    /// SAF-006.
    FollowingError,
    /// SAF-007.
    DriveFault,
    /// SAF-008.
    FeedbackLost,
    /// SAF-009.
    BusOff,
    /// SAF-010.
    ImuStale,
    /// SAF-011.
    ImuInvalid,
    /// SAF-012.
    LvdtStale,
    /// SAF-013.
    LvdtRange,
    /// SAF-014.
    BoomRoll,
    /// SAF-015.
    Overruns,
    /// SAF-016.
    EStop,
    /// SAF-017.
    PoseLost,
}

impl RuleId {
    /// The rule's table entry.
    pub fn rule(self) -> &'static Rule {
        &RULES[self as usize]
    }

    /// The rule's id, e.g. `SAF-003`.
    pub fn id(self) -> &'static str {
        self.rule().id
    }

    /// The rule's reaction.
    pub fn reaction(self) -> Reaction {
        self.rule().reaction
    }
}

/// One supervisor rule.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rule {
    /// Stable id, `SAF-nnn`.
    pub id: &'static str,
    /// The rule by name.
    pub rule: RuleId,
    /// Short title.
    pub title: &'static str,
    /// What trips it.
    pub trigger: &'static str,
    /// What the loop does.
    pub reaction: Reaction,
    /// When it is checked.
    pub scope: Scope,
    /// Control cycles from the cause being visible to the loop to the reaction being on the
    /// bus (the SYNC of that tick), at most.
    pub latency_cycles: u32,
}

/// The rule table.
pub const RULES: [Rule; 17] = [
    Rule {
        id: "SAF-001",
        rule: RuleId::SetpointWorkspace,
        title: "setpoint outside the workspace",
        trigger: "IK of the commanded pose: a leg outside [min, max] length, a joint beyond its \
                  cone, two legs closer than the clearance, or the σ guard failing",
        reaction: Reaction::ControlledPark,
        scope: Scope::Setpoint,
        latency_cycles: 0,
    },
    Rule {
        id: "SAF-002",
        rule: RuleId::SetpointVelocity,
        title: "setpoint leg velocity",
        trigger: "|ΔL| / period between consecutive leg setpoints above max_velocity_m_per_s",
        reaction: Reaction::ControlledPark,
        scope: Scope::Setpoint,
        latency_cycles: 0,
    },
    Rule {
        id: "SAF-003",
        rule: RuleId::SetpointAcceleration,
        title: "setpoint leg acceleration",
        trigger: "second difference of the leg setpoints / period² above \
                  max_acceleration_m_per_s2",
        reaction: Reaction::ControlledPark,
        scope: Scope::Setpoint,
        latency_cycles: 0,
    },
    Rule {
        id: "SAF-004",
        rule: RuleId::PoseSoftLimit,
        title: "pose soft limit",
        trigger: "a DOF of the commanded pose outside [pose_limits]",
        reaction: Reaction::ControlledPark,
        scope: Scope::Setpoint,
        latency_cycles: 0,
    },
    Rule {
        id: "SAF-005",
        rule: RuleId::SetpointNonFinite,
        title: "non-finite setpoint",
        trigger: "NaN or infinity in the commanded pose or a leg setpoint",
        reaction: Reaction::ControlledPark,
        scope: Scope::Setpoint,
        latency_cycles: 0,
    },
    Rule {
        id: "SAF-006",
        rule: RuleId::FollowingError,
        title: "following error",
        trigger: "|measured − commanded| leg length above safety.following_error_limit_mm \
                  (tighter than the drives' window) while the drives follow setpoints",
        reaction: Reaction::QuickStop,
        scope: Scope::Engaged,
        latency_cycles: 1,
    },
    Rule {
        id: "SAF-007",
        rule: RuleId::DriveFault,
        title: "drive fault",
        trigger: "a drive in fault, an EMCY with an error code, a drive leaving Operation \
                  enabled, a failed enable, fault reset or start-up",
        reaction: Reaction::QuickStop,
        scope: Scope::Always,
        latency_cycles: 1,
    },
    Rule {
        id: "SAF-008",
        rule: RuleId::FeedbackLost,
        title: "drive feedback lost",
        trigger: "drive heartbeat lost (3 × producer time), drive rebooted, or no TPDO for \
                  safety.feedback_stale_cycles cycles",
        reaction: Reaction::QuickStop,
        scope: Scope::Always,
        latency_cycles: 1,
    },
    Rule {
        id: "SAF-009",
        rule: RuleId::BusOff,
        title: "CAN bus-off",
        trigger: "the CAN controller reports bus-off, or frames cannot be sent",
        reaction: Reaction::DisableNow,
        scope: Scope::Always,
        latency_cycles: 1,
    },
    Rule {
        id: "SAF-010",
        rule: RuleId::ImuStale,
        title: "IMU stale",
        trigger: "no IMU sample, or the latest older than safety.imu_stale_ms, or its roll unchanged for longer than safety.imu_frozen_ms since the engage (frozen)",
        reaction: Reaction::ControlledPark,
        scope: Scope::Engaged,
        latency_cycles: 1,
    },
    Rule {
        id: "SAF-011",
        rule: RuleId::ImuInvalid,
        title: "IMU attitude invalid",
        trigger: "the IMU flags its attitude solution invalid, or the roll is not finite",
        reaction: Reaction::ControlledPark,
        scope: Scope::Engaged,
        latency_cycles: 1,
    },
    Rule {
        id: "SAF-012",
        rule: RuleId::LvdtStale,
        title: "LVDT stale",
        trigger: "no LVDT sample, or the latest older than safety.lvdt_stale_ms, or its displacement unchanged for longer than safety.lvdt_frozen_ms since the engage (frozen)",
        reaction: Reaction::ControlledPark,
        scope: Scope::Engaged,
        latency_cycles: 1,
    },
    Rule {
        id: "SAF-013",
        rule: RuleId::LvdtRange,
        title: "LVDT out of range",
        trigger: "the DAQ flags the reading invalid, or |displacement| above \
                  safety.lvdt_limit_mm",
        reaction: Reaction::ControlledPark,
        scope: Scope::Engaged,
        latency_cycles: 1,
    },
    Rule {
        id: "SAF-014",
        rule: RuleId::BoomRoll,
        title: "boom roll limit",
        trigger: "|IMU boom roll| above safety.boom_roll_limit_deg",
        reaction: Reaction::ControlledPark,
        scope: Scope::Engaged,
        latency_cycles: 1,
    },
    Rule {
        id: "SAF-015",
        rule: RuleId::Overruns,
        title: "deadline overruns",
        trigger: "safety.overrun_limit ticks in a row started a period or more after their \
                  deadline",
        reaction: Reaction::QuickStop,
        scope: Scope::Engaged,
        latency_cycles: 1,
    },
    Rule {
        id: "SAF-016",
        rule: RuleId::EStop,
        title: "operator e-stop",
        trigger: "an EStop command",
        reaction: Reaction::DisableNow,
        scope: Scope::Always,
        latency_cycles: 1,
    },
    Rule {
        id: "SAF-017",
        rule: RuleId::PoseLost,
        title: "measured pose lost",
        trigger: "forward kinematics of the measured legs fails for \
                  safety.feedback_stale_cycles ticks in a row",
        reaction: Reaction::QuickStop,
        scope: Scope::Engaged,
        latency_cycles: 3,
    },
];

/// `value > limit`, and true for NaN: a value that cannot be compared counts as violating.
fn above(value: f64, limit: f64) -> bool {
    !matches!(
        value.partial_cmp(&limit),
        Some(std::cmp::Ordering::Less | std::cmp::Ordering::Equal)
    )
}

/// A tripped rule: which, when, on which leg, the value and the limit it broke (in the
/// rule's SI unit).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trip {
    /// The rule.
    pub rule: RuleId,
    /// When it tripped.
    pub at: RigTime,
    /// Leg index 0..5, if the rule is per leg.
    pub leg: Option<u8>,
    /// The offending value (NaN where there is none, e.g. an event).
    pub value: f64,
    /// The limit (NaN where there is none).
    pub limit: f64,
}

impl Trip {
    /// The reaction of the tripped rule.
    pub fn reaction(&self) -> Reaction {
        self.rule.reaction()
    }
}

/// The supervisor's state between ticks.
#[derive(Debug, Clone)]
pub struct Supervisor {
    limits: SafetyLimits,
    period_s: f64,
    overruns_in_row: u32,
    fk_failures_in_row: u32,
    pending: Option<Trip>,
    imu_frozen: FreezeWatch,
    lvdt_frozen: FreezeWatch,
}

/// How long a sensor's value has stood still while engaged: the frozen half of SAF-010 and
/// SAF-012. Samples keep arriving from a stuck sensor (fresh stamps, the same value), so
/// their age says nothing; the value does. At rest a quiet boom may repeat itself, so the
/// watch starts over at every engage.
#[derive(Debug, Clone, Copy, Default)]
struct FreezeWatch {
    /// The value (bits, so NaN compares equal to itself) and the reception time of the
    /// first sample that carried it since the engage.
    since: Option<(u64, RigTime)>,
}

impl FreezeWatch {
    /// Notes the latest sample; returns how long its value has stood, s.
    fn unchanged_for_s(&mut self, value: f64, received_at: RigTime, now: RigTime) -> f64 {
        let bits = value.to_bits();
        let since = match self.since {
            Some((b, t)) if b == bits => t,
            _ => {
                self.since = Some((bits, received_at));
                received_at
            }
        };
        now.nanos_since(since) as f64 * 1e-9
    }
}

impl Supervisor {
    /// A supervisor with `limits` for a loop of period `period_s`.
    pub fn new(limits: SafetyLimits, period_s: f64) -> Self {
        Self {
            limits,
            period_s,
            overruns_in_row: 0,
            fk_failures_in_row: 0,
            pending: None,
            imu_frozen: FreezeWatch::default(),
            lvdt_frozen: FreezeWatch::default(),
        }
    }

    /// Not engaged this tick: the frozen-sensor watches start over at the next engage.
    pub fn note_disengaged(&mut self) {
        self.imu_frozen = FreezeWatch::default();
        self.lvdt_frozen = FreezeWatch::default();
    }

    /// The limits.
    pub fn limits(&self) -> &SafetyLimits {
        &self.limits
    }

    /// Records a trip; the most severe of the tick is kept (the first of equal severity).
    pub fn trip(&mut self, rule: RuleId, at: RigTime, leg: Option<u8>, value: f64, limit: f64) {
        let t = Trip {
            rule,
            at,
            leg,
            value,
            limit,
        };
        if self.pending.is_none_or(|p| t.reaction() > p.reaction()) {
            self.pending = Some(t);
        }
    }

    /// The most severe trip of this tick so far, without taking it.
    pub fn pending(&self) -> Option<&Trip> {
        self.pending.as_ref()
    }

    /// The most severe trip since the last call.
    pub fn take(&mut self) -> Option<Trip> {
        self.pending.take()
    }

    /// SAF-007, SAF-008, SAF-009 from an actuator event.
    pub fn check_event(&mut self, e: &IoEvent, now: RigTime) {
        let nan = f64::NAN;
        match *e {
            IoEvent::DriveFault { leg }
            | IoEvent::LeftOperationEnabled { leg }
            | IoEvent::EnableFailed { leg }
            | IoEvent::FaultResetFailed { leg }
            | IoEvent::StartupFailed { leg } => {
                self.trip(RuleId::DriveFault, now, Some(leg), nan, nan)
            }
            IoEvent::Emergency { leg, code } => {
                self.trip(RuleId::DriveFault, now, Some(leg), f64::from(code), nan)
            }
            IoEvent::DriveLost { leg } => self.trip(RuleId::FeedbackLost, now, Some(leg), nan, nan),
            IoEvent::BusOff | IoEvent::TxFailed => self.trip(RuleId::BusOff, now, None, nan, nan),
            IoEvent::StartupComplete | IoEvent::Enabled | IoEvent::Other => {}
        }
    }

    /// SAF-007/008/009 from the health and feedback, every tick once the drives are started.
    pub fn check_drives(&mut self, health: &IoHealth, feedback: &[LegIo; LEGS], now: RigTime) {
        if health.bus_off {
            self.trip(RuleId::BusOff, now, None, f64::NAN, f64::NAN);
        }
        let stale = u64::from(self.limits.feedback_stale_cycles);
        for (leg, f) in feedback.iter().enumerate() {
            let leg8 = Some(leg as u8);
            if health.faulted[leg] {
                self.trip(RuleId::DriveFault, now, leg8, f64::NAN, f64::NAN);
            }
            if health.heartbeat_lost[leg] {
                self.trip(RuleId::FeedbackLost, now, leg8, f64::NAN, f64::NAN);
            }
            if !f.valid || f.age_cycles >= stale {
                self.trip(
                    RuleId::FeedbackLost,
                    now,
                    leg8,
                    f.age_cycles as f64,
                    stale as f64,
                );
            }
        }
    }

    /// SAF-010…SAF-014 on the latest sensor samples, while engaged. A sensor is stale when
    /// its latest sample is older than its stale limit, or frozen — its value the same for
    /// longer than its frozen limit (`safety.imu_frozen_ms`, `safety.lvdt_frozen_ms`) since
    /// the engage; a frozen one trips the stale rule with the frozen time and limit.
    pub fn check_sensors(
        &mut self,
        imu: Option<&ImuRollSample>,
        lvdt: Option<&LvdtSample>,
        now: RigTime,
    ) {
        let l = self.limits;
        match imu {
            None => self.trip(RuleId::ImuStale, now, None, f64::INFINITY, l.imu_stale_s),
            Some(s) => {
                let age = now.nanos_since(s.received_at) as f64 * 1e-9;
                let frozen = self
                    .imu_frozen
                    .unchanged_for_s(s.roll_rad, s.received_at, now);
                if age > l.imu_stale_s {
                    self.trip(RuleId::ImuStale, now, None, age, l.imu_stale_s);
                } else if frozen > l.imu_frozen_s {
                    self.trip(RuleId::ImuStale, now, None, frozen, l.imu_frozen_s);
                } else if !s.valid || !s.roll_rad.is_finite() {
                    self.trip(RuleId::ImuInvalid, now, None, s.roll_rad, f64::NAN);
                } else if s.roll_rad.abs() > l.boom_roll_limit_rad {
                    self.trip(
                        RuleId::BoomRoll,
                        now,
                        None,
                        s.roll_rad,
                        l.boom_roll_limit_rad,
                    );
                }
            }
        }
        match lvdt {
            None => self.trip(RuleId::LvdtStale, now, None, f64::INFINITY, l.lvdt_stale_s),
            Some(s) => {
                let age = now.nanos_since(s.received_at) as f64 * 1e-9;
                let frozen = self
                    .lvdt_frozen
                    .unchanged_for_s(s.disp_m, s.received_at, now);
                if age > l.lvdt_stale_s {
                    self.trip(RuleId::LvdtStale, now, None, age, l.lvdt_stale_s);
                } else if frozen > l.lvdt_frozen_s {
                    self.trip(RuleId::LvdtStale, now, None, frozen, l.lvdt_frozen_s);
                } else if !s.valid || above(s.disp_m.abs(), l.lvdt_limit_m) {
                    self.trip(RuleId::LvdtRange, now, None, s.disp_m, l.lvdt_limit_m);
                }
            }
        }
    }

    /// The sensors are live: both fresh, valid and inside their limits (the engage
    /// precondition; the same tests as [`Supervisor::check_sensors`]).
    pub fn sensors_live(
        &self,
        imu: Option<&ImuRollSample>,
        lvdt: Option<&LvdtSample>,
        now: RigTime,
    ) -> bool {
        let mut probe = Supervisor::new(self.limits, self.period_s);
        probe.check_sensors(imu, lvdt, now);
        probe.pending.is_none()
    }

    /// SAF-006: feedback against the setpoint the drives were last given.
    pub fn check_following(
        &mut self,
        feedback: &[LegIo; LEGS],
        commanded_m: &[f64; LEGS],
        now: RigTime,
    ) {
        let limit = self.limits.following_error_limit_m;
        let worst = (0..LEGS)
            .map(|i| (i, (feedback[i].position_m - commanded_m[i]).abs()))
            .fold((0, 0.0_f64), |w, c| if above(c.1, w.1) { c } else { w });
        if above(worst.1, limit) {
            self.trip(
                RuleId::FollowingError,
                now,
                Some(worst.0 as u8),
                worst.1,
                limit,
            );
        }
    }

    /// SAF-015: one tick's deadline keeping.
    pub fn check_overrun(&mut self, overrun: bool, now: RigTime) {
        self.overruns_in_row = if overrun { self.overruns_in_row + 1 } else { 0 };
        if self.overruns_in_row >= self.limits.overrun_limit {
            self.trip(
                RuleId::Overruns,
                now,
                None,
                f64::from(self.overruns_in_row),
                f64::from(self.limits.overrun_limit),
            );
        }
    }

    /// SAF-017: whether forward kinematics found the measured pose this tick.
    pub fn check_fk(&mut self, fk_ok: bool, engaged: bool, now: RigTime) {
        self.fk_failures_in_row = if fk_ok {
            0
        } else {
            self.fk_failures_in_row + 1
        };
        if engaged && self.fk_failures_in_row >= self.limits.feedback_stale_cycles {
            self.trip(
                RuleId::PoseLost,
                now,
                None,
                f64::from(self.fk_failures_in_row),
                f64::from(self.limits.feedback_stale_cycles),
            );
        }
    }

    /// Clears the in-a-row counters (after a reset).
    pub fn rearm(&mut self) {
        self.overruns_in_row = 0;
        self.fk_failures_in_row = 0;
        self.pending = None;
    }
}

/// Setpoint history for SAF-002/003: the last two leg setpoints sent.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SetpointHistory {
    last_m: Option<[f64; LEGS]>,
    last_velocity_m_per_s: [f64; LEGS],
}

impl SetpointHistory {
    /// Starts over at `lengths_m`, at rest (when the drives are enabled at these lengths).
    pub fn restart_at(&mut self, lengths_m: &[f64; LEGS]) {
        self.last_m = Some(*lengths_m);
        self.last_velocity_m_per_s = [0.0; LEGS];
    }

    /// Forgets the history (drives not following setpoints).
    pub fn clear(&mut self) {
        self.last_m = None;
    }

    /// The last setpoint sent, if any.
    pub fn last(&self) -> Option<&[f64; LEGS]> {
        self.last_m.as_ref()
    }

    /// Records a sent setpoint.
    pub fn accept(&mut self, lengths_m: &[f64; LEGS], period_s: f64) {
        if let Some(prev) = self.last_m {
            for i in 0..LEGS {
                self.last_velocity_m_per_s[i] = (lengths_m[i] - prev[i]) / period_s;
            }
        }
        self.last_m = Some(*lengths_m);
    }

    /// The leg (0-based), |velocity| and |acceleration| of the worst leg if `lengths_m` were
    /// sent next: (leg of max velocity, velocity), (leg of max acceleration, acceleration).
    pub fn rates(&self, lengths_m: &[f64; LEGS], period_s: f64) -> Option<[(usize, f64); 2]> {
        let prev = self.last_m?;
        let mut v_worst = (0, 0.0_f64);
        let mut a_worst = (0, 0.0_f64);
        for i in 0..LEGS {
            let v = (lengths_m[i] - prev[i]) / period_s;
            let a = (v - self.last_velocity_m_per_s[i]) / period_s;
            if above(v.abs(), v_worst.1) {
                v_worst = (i, v.abs());
            }
            if above(a.abs(), a_worst.1) {
                a_worst = (i, a.abs());
            }
        }
        Some([v_worst, a_worst])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_ids_are_unique_ordered_and_match_their_names() {
        for (k, r) in RULES.iter().enumerate() {
            assert_eq!(r.id, format!("SAF-{:03}", k + 1));
            assert_eq!(r.rule as usize, k, "{}", r.id);
            assert_eq!(r.rule.rule().id, r.id);
            assert!(!r.trigger.is_empty() && !r.title.is_empty());
        }
    }

    #[test]
    fn the_most_severe_trip_of_a_tick_wins() {
        let mut s = Supervisor::new(SafetyLimits::default(), 0.002);
        let t = RigTime::from_millis(1);
        s.trip(RuleId::ImuStale, t, None, 1.0, 0.05);
        s.trip(RuleId::FollowingError, t, Some(2), 0.01, 0.004);
        s.trip(RuleId::LvdtStale, t, None, 1.0, 0.05);
        assert_eq!(s.take().map(|t| t.rule), Some(RuleId::FollowingError));
        assert_eq!(s.take(), None);
        s.trip(RuleId::BoomRoll, t, None, 0.3, 0.17);
        s.trip(RuleId::BusOff, t, None, f64::NAN, f64::NAN);
        s.trip(RuleId::EStop, t, None, f64::NAN, f64::NAN);
        assert_eq!(s.take().map(|t| t.rule), Some(RuleId::BusOff));
    }

    /// Samples every 5 ms from `from_ms` to `to_ms` with `roll(ms)` and a moving LVDT; the
    /// first trip, if any.
    fn feed(
        s: &mut Supervisor,
        from_ms: u64,
        to_ms: u64,
        roll: impl Fn(u64) -> f64,
    ) -> Option<Trip> {
        feed_both(s, from_ms, to_ms, roll, |ms| ms as f64 * 1e-6)
    }

    /// Samples every 5 ms from `from_ms` to `to_ms` with `roll(ms)` and `disp(ms)`; the
    /// first trip, if any.
    fn feed_both(
        s: &mut Supervisor,
        from_ms: u64,
        to_ms: u64,
        roll: impl Fn(u64) -> f64,
        disp: impl Fn(u64) -> f64,
    ) -> Option<Trip> {
        for ms in (from_ms..=to_ms).step_by(5) {
            let at = RigTime::from_millis(ms);
            let imu = ImuRollSample {
                roll_rad: roll(ms),
                valid: true,
                device_time_ns: 0,
                received_at: at,
            };
            let lvdt = LvdtSample {
                disp_m: disp(ms),
                valid: true,
                received_at: at,
            };
            s.check_sensors(Some(&imu), Some(&lvdt), at);
            if let Some(t) = s.take() {
                return Some(t);
            }
        }
        None
    }

    #[test]
    fn a_frozen_imu_trips_imu_stale_once_its_roll_stood_for_the_frozen_limit() {
        let limits = SafetyLimits {
            imu_frozen_s: 0.100,
            ..SafetyLimits::default()
        };
        let mut s = Supervisor::new(limits, 0.002);
        // Moving until 500 ms, then the same roll with fresh stamps: frozen from 500 ms,
        // tripped at the first sample more than 100 ms later.
        let roll = |ms: u64| if ms <= 500 { ms as f64 * 1e-5 } else { 0.005 };
        let trip = feed(&mut s, 0, 2000, roll).unwrap();
        assert_eq!(trip.rule, RuleId::ImuStale);
        assert_eq!(trip.at, RigTime::from_millis(605));
        assert!((trip.value - 0.105).abs() < 1e-12, "{}", trip.value);
        assert_eq!(trip.limit, 0.100);
    }

    #[test]
    fn a_quiet_sensor_at_rest_is_not_frozen_time_the_watch_starts_at_the_engage() {
        let mut s = Supervisor::new(SafetyLimits::default(), 0.002);
        // The same roll for 80 ms engaged, then a rest (disengaged) and a new engage with
        // the same value for 80 ms again: 160 ms of one value, never 100 ms in one engage.
        assert!(feed(&mut s, 0, 80, |_| 0.001).is_none());
        s.note_disengaged();
        assert!(feed(&mut s, 1000, 1080, |_| 0.001).is_none());
        // Without the rest in between it would have tripped.
        let mut t = Supervisor::new(SafetyLimits::default(), 0.002);
        assert!(feed(&mut t, 0, 80, |_| 0.001).is_none());
        assert!(feed(&mut t, 85, 165, |_| 0.001).is_some());
    }

    #[test]
    fn a_frozen_lvdt_trips_lvdt_stale_after_its_own_limit() {
        let limits = SafetyLimits {
            lvdt_frozen_s: 0.050,
            ..SafetyLimits::default()
        };
        let mut s = Supervisor::new(limits, 0.002);
        // The roll moves, the displacement stands at 2 mm from 0 ms: fine at 50 ms, tripped
        // at 55 ms.
        let roll = |ms: u64| ms as f64 * 1e-5;
        assert!(feed_both(&mut s, 0, 50, roll, |_| 0.002).is_none());
        let trip = feed_both(&mut s, 55, 55, roll, |_| 0.002);
        assert_eq!(trip.map(|t| t.rule), Some(RuleId::LvdtStale));
    }
}
