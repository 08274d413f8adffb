//! The plain, fixed-size data the control thread publishes: one [`TickRecord`] per tick and an
//! [`Event`] whenever something happens. Everything here is `Copy`, holds no heap data and only
//! `&'static str` texts, so filling and sending a record never allocates.

/// Number of legs (actuators) of the hexapod; arrays indexed 0…5 are legs 1…6 of the files.
pub const LEGS: usize = 6;

/// Names of the six pose components of [`TickRecord::commanded_pose`] and
/// [`TickRecord::measured_pose`], in array order (SI units: metres and radians).
pub const POSE_FIELDS: [&str; 6] = [
    "surge_m",
    "sway_m",
    "heave_m",
    "roll_rad",
    "pitch_rad",
    "yaw_rad",
];

/// A small numeric code with a fixed name, e.g. a state-machine state, a fault reaction or a
/// CiA 402 drive state. The control loop maps its own enums onto it; the recorder writes both
/// the number (plottable) and the name (readable).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct NamedCode {
    /// The number written to plot-friendly fields (`…_code`).
    pub code: u8,
    /// The name written next to it, e.g. `"running"`.
    pub name: &'static str,
}

impl NamedCode {
    /// Code 0, `"unknown"`: what a record holds before the control loop fills it.
    pub const UNKNOWN: NamedCode = NamedCode {
        code: 0,
        name: "unknown",
    };

    /// A code with its name.
    pub const fn new(code: u8, name: &'static str) -> Self {
        Self { code, name }
    }
}

impl Default for NamedCode {
    fn default() -> Self {
        Self::UNKNOWN
    }
}

/// The latest IMU sample the tick used (boom attitude from the sbgECom EKF Euler log).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ImuSample {
    /// Boom roll, rad (positive lifts the left side).
    pub roll_rad: f64,
    /// Boom pitch, rad.
    pub pitch_rad: f64,
    /// Whether the sample is usable (solution valid and fresh enough).
    pub valid: bool,
    /// Age of the sample at this tick, s (non-finite values are recorded as null).
    pub age_s: f64,
}

/// The latest LVDT sample the tick used (pendulum-rod displacement from the Modbus DAQ).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LvdtSample {
    /// Boom-centre displacement, mm (calibrated, as the DAQ path delivers it).
    pub disp_mm: f64,
    /// Whether the sample is usable (in range and fresh enough).
    pub valid: bool,
    /// Age of the sample at this tick, s.
    pub age_s: f64,
}

/// What the suspension model predicts for this tick, fed with the measured platform motion.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Prediction {
    /// Predicted boom roll θ, rad.
    pub boom_roll_rad: f64,
    /// Predicted boom-centre displacement u, m.
    pub centre_disp_m: f64,
}

/// Live comparison of measured and predicted boom motion, as the comparator holds it at this
/// tick. Values that are not defined yet (e.g. a correlation over fewer than two samples) should
/// be NaN; they are recorded as null.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LiveMetrics {
    /// RMS of the measured (IMU) boom roll since the run started, rad.
    pub roll_rms_measured_rad: f64,
    /// RMS of the predicted boom roll since the run started, rad.
    pub roll_rms_predicted_rad: f64,
    /// RMS of the measured boom roll over the sliding window, rad.
    pub roll_window_rms_measured_rad: f64,
    /// RMS of the predicted boom roll over the sliding window, rad.
    pub roll_window_rms_predicted_rad: f64,
    /// RMS error predicted − measured roll since the run started, rad.
    pub roll_rmse_rad: f64,
    /// Pearson correlation of predicted and measured roll, 1.
    pub roll_correlation: f64,
    /// RMS of the measured (LVDT) centre displacement since the run started, m.
    pub disp_rms_measured_m: f64,
    /// RMS of the predicted centre displacement since the run started, m.
    pub disp_rms_predicted_m: f64,
    /// RMS of the measured displacement over the sliding window, m.
    pub disp_window_rms_measured_m: f64,
    /// RMS of the predicted displacement over the sliding window, m.
    pub disp_window_rms_predicted_m: f64,
    /// RMS error predicted − measured displacement since the run started, m.
    pub disp_rmse_m: f64,
    /// Pearson correlation of predicted and measured displacement, 1.
    pub disp_correlation: f64,
}

/// How this tick kept its deadline.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct LoopTiming {
    /// Wake-up time minus the tick's absolute deadline, ns (negative if early).
    pub lateness_ns: i64,
    /// Time the tick's work took, ns.
    pub compute_ns: u64,
    /// Deadline overruns since the daemon started.
    pub overruns: u64,
}

/// Everything one control tick did, published once per tick into the record queue.
///
/// Fixed size and `Copy`: the control thread fills a value on its stack and hands it to
/// [`RecordSender::try_send`](super::RecordSender::try_send); nothing here allocates.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TickRecord {
    /// Tick counter since the control loop started.
    pub cycle: u64,
    /// Tick time from the injected clock, ns since daemon start.
    pub tick_time_ns: u64,
    /// Time since the run (playout) started, s; 0 outside a run.
    pub run_time_s: f64,
    /// Motion-base state (parked, engaging, running, …) as the control loop names it.
    pub state: NamedCode,
    /// Commanded platform pose, SI, in [`POSE_FIELDS`] order.
    pub commanded_pose: [f64; 6],
    /// Platform pose measured by forward kinematics from leg feedback, SI, [`POSE_FIELDS`] order.
    pub measured_pose: [f64; 6],
    /// Whether forward kinematics converged this tick (else `measured_pose` is the last good one).
    pub fk_ok: bool,
    /// Leg-length setpoints sent to the drives, m, legs 1…6.
    pub leg_setpoint_m: [f64; LEGS],
    /// Leg lengths reported by the drives, m, legs 1…6.
    pub leg_feedback_m: [f64; LEGS],
    /// Following error (setpoint − feedback as the drives or the supervisor see it), m.
    pub following_error_m: [f64; LEGS],
    /// Per-leg drive state (CiA 402 state as the drivers name it), legs 1…6.
    pub drive_state: [NamedCode; LEGS],
    /// Latest IMU sample.
    pub imu: ImuSample,
    /// Latest LVDT sample.
    pub lvdt: LvdtSample,
    /// Suspension-model prediction.
    pub prediction: Prediction,
    /// Live measured-vs-predicted figures.
    pub metrics: LiveMetrics,
    /// Deadline keeping of this tick.
    pub timing: LoopTiming,
    /// Records the queue had dropped so far, as read from
    /// [`RecordSender::drops`](super::RecordSender::drops) before this tick was sent.
    pub queue_drops: u64,
}

/// Something that happened at a tick: a state change, a fault or an operator command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Event {
    /// Tick counter at which it happened.
    pub cycle: u64,
    /// Tick time, ns since daemon start (injected clock).
    pub tick_time_ns: u64,
    /// What happened.
    pub kind: EventKind,
}

/// The kinds of [`Event`]. Texts are `&'static str` so an event stays `Copy` and free of heap.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EventKind {
    /// The motion-base state machine moved.
    StateChange {
        /// State before.
        from: NamedCode,
        /// State after.
        to: NamedCode,
        /// Why, e.g. `engage_command`, `fault`, `fade_out_done`.
        reason: NamedCode,
    },
    /// A supervisor rule tripped.
    Fault {
        /// The rule's ID, e.g. `"SAF-003"`.
        rule_id: &'static str,
        /// The reaction chosen, e.g. hold, park (category 1/2) or disable (category 0).
        reaction: NamedCode,
        /// The leg concerned, as an index 0…5 (leg 1…6), if the rule is per leg.
        leg_index: Option<u8>,
        /// The value that tripped the rule, in the rule's unit.
        value: f64,
        /// The limit it was compared with, same unit.
        limit: f64,
        /// A short fixed description, e.g. `"IMU sample too old"`.
        detail: &'static str,
    },
    /// An operator command reached the control loop.
    Command {
        /// The command, e.g. `"engage"`, `"park"`, `"estop"`.
        command: &'static str,
        /// Whether the control loop accepted it.
        accepted: bool,
        /// Why it was refused, or a short note (empty if none).
        detail: &'static str,
    },
}

impl EventKind {
    /// The kind as written in the `kind` field of `/events`.
    pub const fn name(&self) -> &'static str {
        match self {
            EventKind::StateChange { .. } => "state_change",
            EventKind::Fault { .. } => "fault",
            EventKind::Command { .. } => "command",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn records_are_copy_and_compact() {
        fn assert_copy<T: Copy + Send + 'static>() {}
        assert_copy::<TickRecord>();
        assert_copy::<Event>();
        // Fixed size, small enough that a few thousand fit a preallocated queue cheaply.
        assert!(std::mem::size_of::<TickRecord>() <= 768);
        assert!(std::mem::size_of::<Event>() <= 96);
    }

    #[test]
    fn default_tick_has_unknown_states() {
        let t = TickRecord::default();
        assert_eq!(t.state, NamedCode::UNKNOWN);
        assert!(t.drive_state.iter().all(|d| d.name == "unknown"));
    }
}
