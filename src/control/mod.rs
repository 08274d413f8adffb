//! The heart of the daemon: the control tick, the motion state machine, the safety
//! supervisor and the live sim-vs-measured comparison.
//!
//! [`ControlLoop::tick`] runs fixed phases, allocation-free and without blocking:
//!
//! 1. **read**: actuator feedback and events ([`RigIo`]), the latest IMU and LVDT samples
//!    ([`SensorInputs`]); FK of the measured legs (warm-started), the suspension model step
//!    and the comparison ([`LiveComparison`]);
//! 2. **supervise**: drive, bus, sensor, timing and pose rules ([`supervisor`]);
//! 3. **commands**: drain the bounded command queue ([`CommandReceiver`]);
//! 4. **state machine**: react to a trip, advance the motion (moves, playout, park);
//! 5. **IK and limits**: leg setpoints, checked by the setpoint rules before they are sent;
//! 6. **write**: setpoints and SYNC ([`RigIo::send_cycle`]);
//! 7. **publish**: one [`TickSnapshot`] to the [`RecordSink`], the [`StatusSnapshot`] to the
//!    [`StatusSlot`].
//!
//! States (rig practice §1, Moog-style): `Initialising → Parked → Engaging → Running →
//! Parking → Parked`, plus the latched `Fault` and `EStopped`, which only an explicit reset
//! leaves (to Parked; a reset never moves the platform). The [`Phase`] names the step within a
//! state. Runs are prepared and pre-flighted outside the tick ([`run::PreparedRun`]);
//! [`runner`] runs the loop on a named thread on absolute deadlines, or steps it with a mock
//! clock faster than real time.
//!
//! Caller: the daemon's wiring (`rigd`), the mock rig and the integration tests.

pub mod bridge;
pub mod compare;
mod control_loop;
pub mod io;
mod machine;
pub mod motion;
pub mod preflight;
pub mod run;
pub mod runner;
pub mod sensors;
pub mod supervisor;
pub mod timing;

pub use bridge::{
    ChannelSink, ChannelSinkReceiver, Command, CommandOutcome, CommandReceiver, CommandSender,
    ControlEvent, ESTOP_SWITCH_ID, EStopSwitch, EngageRefusal, FaultRecord, NullSink, Readiness,
    RecordSink, RunEnd, RunSummary, SendCommandError, SensorReading, StatusSlot, StatusSnapshot,
    TickSnapshot, Transition, channel_sink, command_queue,
};
pub use compare::{LiveComparison, LiveFigures, SeriesComparison};
pub use control_loop::{ControlError, ControlLoop, TickReport};
pub use io::{DriveState, IoEvent, IoHealth, LegIo, PowerCommand, PowerPhase, RigIo};
pub use run::{PreflightError, PreparedRun, ReleaseTarget, RunKind, RunRig};
pub use runner::{DeadlineClock, RunnerConfig, spawn_control_thread};
pub use sensors::{ImuRollSample, LvdtSample, ManualSensors, RateMeter, SensorInputs};
pub use supervisor::{RULES, Reaction, Rule, RuleId, Trip};
pub use timing::{LatenessHistogram, LatenessStats};

/// State of the motion state machine.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ControlState {
    /// Drives being started.
    Initialising,
    /// Drives disabled; a run may be engaged.
    Parked,
    /// Drives enabled; jerk-limited move to the run's first pose.
    Engaging,
    /// Playing the run (faded in and out as prepared).
    Running,
    /// Jerk-limited move to park, settle, disable.
    Parking,
    /// A supervisor rule tripped; latched until reset.
    Fault,
    /// Operator e-stop; drives disabled; latched until reset.
    EStopped,
}

impl ControlState {
    /// Stable short name.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Initialising => "initialising",
            Self::Parked => "parked",
            Self::Engaging => "engaging",
            Self::Running => "running",
            Self::Parking => "parking",
            Self::Fault => "fault",
            Self::EStopped => "estopped",
        }
    }

    /// Small stable number for plots.
    pub const fn code(self) -> u8 {
        self as u8 + 1
    }
}

/// The step within a state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Phase {
    /// Nothing commanded (drives disabled or starting).
    Idle,
    /// Enable sequence running.
    Enabling,
    /// Small move from the measured pose onto the planned start (the park pose).
    Aligning,
    /// The pre-planned engage move.
    EngageMove,
    /// Playout, fade-in part.
    FadeIn,
    /// Playout between the fades.
    Steady,
    /// Playout, fade-out part.
    FadeOut,
    /// Hold run.
    Holding,
    /// Release test, before the release.
    AwaitingRelease,
    /// Release test, after the release.
    Released,
    /// The pre-planned move from the last pose back to park.
    FinishMove,
    /// A move to park planned at a stop.
    ParkMove,
    /// Holding the park pose under power before disabling.
    Settling,
    /// Disable voltage sent; waiting for the drives.
    Disabling,
    /// CiA 402 quick stop; waiting for the drives to stop.
    QuickStopping,
}

impl Phase {
    /// Stable short name.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Idle => "idle",
            Self::Enabling => "enabling",
            Self::Aligning => "aligning",
            Self::EngageMove => "engage_move",
            Self::FadeIn => "fade_in",
            Self::Steady => "steady",
            Self::FadeOut => "fade_out",
            Self::Holding => "holding",
            Self::AwaitingRelease => "awaiting_release",
            Self::Released => "released",
            Self::FinishMove => "finish_move",
            Self::ParkMove => "park_move",
            Self::Settling => "settling",
            Self::Disabling => "disabling",
            Self::QuickStopping => "quick_stopping",
        }
    }
}
