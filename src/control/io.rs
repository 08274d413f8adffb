//! The actuator seam of the control loop: [`RigIo`], five methods the tick calls, and its
//! implementation for the CiA 402 master on any CAN transport.
//!
//! The trait speaks the loop's vocabulary (leg lengths in metres, a coarse drive state, a
//! handful of events), not CANopen's, so the supervisor and the state machine do not depend
//! on the wire protocol. Every method is called from the control thread only and must neither
//! block nor allocate.

use crate::config::LEGS;
use crate::drivers::cia402::{
    Cia402Master, MasterEvent, MasterPhase, PowerMode, PowerState, StartupStage,
};
use crate::hw::{BusState, CanTransport, RigTime};

/// Coarse power state of one drive, as the loop needs it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DriveState {
    /// No valid feedback yet, or an undecodable statusword.
    #[default]
    Unknown,
    /// Not powered (not ready / switch on disabled / ready / switched on).
    Disabled,
    /// Operation enabled: following the targets.
    Enabled,
    /// Quick stop active: ramping down or holding with power.
    QuickStop,
    /// Fault reaction active or fault.
    Fault,
}

impl DriveState {
    /// Short stable name for records (`disabled`, `enabled`, …).
    pub const fn name(self) -> &'static str {
        match self {
            Self::Unknown => "unknown",
            Self::Disabled => "disabled",
            Self::Enabled => "enabled",
            Self::QuickStop => "quick_stop",
            Self::Fault => "fault",
        }
    }

    /// The coarse state of a CiA 402 power state.
    pub const fn from_power_state(state: Option<PowerState>) -> Self {
        match state {
            None => Self::Unknown,
            Some(PowerState::OperationEnabled) => Self::Enabled,
            Some(PowerState::QuickStopActive) => Self::QuickStop,
            Some(PowerState::Fault | PowerState::FaultReactionActive) => Self::Fault,
            Some(_) => Self::Disabled,
        }
    }
}

/// Latest feedback of one leg, as returned by [`RigIo::poll`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LegIo {
    /// At least one position sample arrived since start-up.
    pub valid: bool,
    /// Measured leg length (position actual), m.
    pub position_m: f64,
    /// Control cycles since the sample was taken: 0 if the drive answered the latest SYNC.
    pub age_cycles: u64,
    /// Coarse power state.
    pub state: DriveState,
}

/// What the actuator side reports to the supervisor. Legs are 0-based.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IoEvent {
    /// All drives are configured and sending feedback.
    StartupComplete,
    /// Start-up failed on `leg`.
    StartupFailed {
        /// Leg index.
        leg: u8,
    },
    /// A drive entered fault reaction / fault.
    DriveFault {
        /// Leg index.
        leg: u8,
    },
    /// An emergency message with a non-zero error code.
    Emergency {
        /// Leg index.
        leg: u8,
        /// The CiA 301 emergency error code.
        code: u16,
    },
    /// A drive stopped sending heartbeats, rebooted or left NMT operational.
    DriveLost {
        /// Leg index.
        leg: u8,
    },
    /// A drive left Operation enabled while all were held enabled.
    LeftOperationEnabled {
        /// Leg index.
        leg: u8,
    },
    /// The enable sequence failed at `leg`.
    EnableFailed {
        /// Leg index.
        leg: u8,
    },
    /// The enable sequence completed.
    Enabled,
    /// A fault reset did not clear `leg`.
    FaultResetFailed {
        /// Leg index.
        leg: u8,
    },
    /// The CAN controller went bus-off.
    BusOff,
    /// Frames could not be sent (reported once until a cycle sends cleanly).
    TxFailed,
    /// Anything else (informational).
    Other,
}

/// Power commands to all six drives.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PowerCommand {
    /// Begin the start-up of the drives (configuration, NMT start).
    Start,
    /// Run the enable sequence; completion is reported by [`IoEvent::Enabled`].
    Enable,
    /// CiA 402 quick stop: the drives ramp down on their own quick-stop deceleration.
    QuickStop,
    /// Disable voltage: power off at once (stop category 0 at the drive level).
    DisableVoltage,
    /// Fault reset of every drive in fault.
    FaultReset,
}

/// What the power side looks like as a whole.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PowerPhase {
    /// Start-up not begun or still running.
    #[default]
    Starting,
    /// Start-up failed; the drives are unusable until a new start.
    StartupFailed,
    /// Drives started; no power.
    Disabled,
    /// The enable sequence is running.
    Enabling,
    /// All six enabled and following targets.
    Enabled,
    /// Quick stop commanded.
    QuickStop,
}

/// Health of the actuator side, as returned by [`RigIo::health`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct IoHealth {
    /// Start-up and power phase.
    pub phase: PowerPhase,
    /// The bus is off (nothing can be sent or received).
    pub bus_off: bool,
    /// Per leg: no heartbeat within its timeout.
    pub heartbeat_lost: [bool; LEGS],
    /// Per leg: the drive is in fault reaction or fault.
    pub faulted: [bool; LEGS],
    /// Per leg: the drive rebooted after start-up (a boot-up message, e.g. after a power
    /// cycle) and is no longer configured: only a new start-up brings it back.
    pub rebooted: [bool; LEGS],
}

impl IoHealth {
    /// Started, bus on, no heartbeat lost, no drive in fault or rebooted.
    pub fn is_healthy(&self) -> bool {
        !matches!(self.phase, PowerPhase::Starting | PowerPhase::StartupFailed)
            && !self.bus_off
            && !self.heartbeat_lost.iter().any(|&l| l)
            && !self.faulted.iter().any(|&f| f)
            && !self.any_rebooted()
    }

    /// A drive rebooted since start-up and needs a new one.
    pub fn any_rebooted(&self) -> bool {
        self.rebooted.iter().any(|&r| r)
    }
}

/// The actuator side of the rig, as the control tick sees it. Called once per tick in this
/// order: [`poll`](RigIo::poll), [`pop_event`](RigIo::pop_event) until `None`, then at most
/// one [`power`](RigIo::power), then [`send_cycle`](RigIo::send_cycle). None may block or
/// allocate.
pub trait RigIo {
    /// Receives what arrived since the last tick, advances start-up and power sequences and
    /// writes the latest feedback of every leg into `feedback`. Once per tick, first.
    fn poll(&mut self, now: RigTime, feedback: &mut [LegIo; LEGS]);

    /// The oldest unread event; `None` when drained. Called until `None` after `poll`.
    fn pop_event(&mut self) -> Option<IoEvent>;

    /// Sends this cycle's setpoints (leg lengths, m) and the SYNC that latches them. `None`,
    /// or drives not all enabled: each drive is sent its own position, so enabling never
    /// jumps. Returns true when the setpoints were applied. Once per tick, last.
    fn send_cycle(&mut self, setpoints_m: Option<&[f64; LEGS]>, now: RigTime) -> bool;

    /// Issues a power command to all drives; takes effect with the next `send_cycle`.
    fn power(&mut self, command: PowerCommand, now: RigTime);

    /// Health as of the latest `poll`.
    fn health(&self) -> IoHealth;
}

fn leg_u8(leg: usize) -> u8 {
    leg.min(LEGS - 1) as u8
}

/// The CiA 402 master's events in the loop's vocabulary.
pub fn io_event(e: &MasterEvent) -> IoEvent {
    match *e {
        MasterEvent::StartupComplete => IoEvent::StartupComplete,
        MasterEvent::StartupFailed { leg, .. } => IoEvent::StartupFailed { leg: leg_u8(leg) },
        MasterEvent::DriveRebooted { leg }
        | MasterEvent::NmtStateChanged { leg, .. }
        | MasterEvent::HeartbeatLost { leg } => IoEvent::DriveLost { leg: leg_u8(leg) },
        MasterEvent::PowerStateChanged {
            leg,
            to: PowerState::Fault | PowerState::FaultReactionActive,
            ..
        } => IoEvent::DriveFault { leg: leg_u8(leg) },
        MasterEvent::Emergency { leg, emergency, .. } if !emergency.is_reset() => {
            IoEvent::Emergency {
                leg: leg_u8(leg),
                code: emergency.code,
            }
        }
        MasterEvent::LeftOperationEnabled { leg, .. } => {
            IoEvent::LeftOperationEnabled { leg: leg_u8(leg) }
        }
        MasterEvent::EnableFailed { leg, .. } => IoEvent::EnableFailed { leg: leg_u8(leg) },
        MasterEvent::Enabled => IoEvent::Enabled,
        MasterEvent::FaultResetFailed { leg, .. } => IoEvent::FaultResetFailed { leg: leg_u8(leg) },
        MasterEvent::BusStateChanged {
            to: BusState::BusOff,
            ..
        } => IoEvent::BusOff,
        MasterEvent::TxFailed { .. } => IoEvent::TxFailed,
        _ => IoEvent::Other,
    }
}

impl<T: CanTransport> RigIo for Cia402Master<T> {
    fn poll(&mut self, now: RigTime, feedback: &mut [LegIo; LEGS]) {
        Cia402Master::poll(self, now);
        for (leg, out) in feedback.iter_mut().enumerate() {
            let f = self.leg_feedback(leg);
            *out = LegIo {
                valid: f.valid,
                position_m: f.position_m,
                age_cycles: self.feedback_age_cycles(leg),
                state: if f.valid {
                    DriveState::from_power_state(f.state)
                } else {
                    DriveState::Unknown
                },
            };
        }
    }

    fn pop_event(&mut self) -> Option<IoEvent> {
        Cia402Master::pop_event(self).map(|e| io_event(&e))
    }

    fn send_cycle(&mut self, setpoints_m: Option<&[f64; LEGS]>, now: RigTime) -> bool {
        let applied = match setpoints_m {
            Some(l) => matches!(
                self.write_targets(l),
                Ok(crate::drivers::cia402::TargetUse::Applied)
            ),
            None => false,
        };
        Cia402Master::send_cycle(self, now);
        applied
    }

    fn power(&mut self, command: PowerCommand, now: RigTime) {
        match command {
            PowerCommand::Start => self.start(now),
            // Refused only before start-up; the loop checks the phase first.
            PowerCommand::Enable => {
                let _ = self.enable(now);
            }
            PowerCommand::QuickStop => self.quick_stop(),
            PowerCommand::DisableVoltage => self.disable_voltage(),
            PowerCommand::FaultReset => self.fault_reset(now),
        }
    }

    fn health(&self) -> IoHealth {
        let phase = match (self.phase(), self.mode()) {
            (MasterPhase::Idle | MasterPhase::Starting, _) => PowerPhase::Starting,
            (MasterPhase::Failed { .. }, _) => PowerPhase::StartupFailed,
            (MasterPhase::Started, PowerMode::Enabled) => PowerPhase::Enabled,
            (MasterPhase::Started, PowerMode::Enabling { .. }) => PowerPhase::Enabling,
            (MasterPhase::Started, PowerMode::QuickStop) => PowerPhase::QuickStop,
            (MasterPhase::Started, _) => PowerPhase::Disabled,
        };
        let mut h = IoHealth {
            phase,
            bus_off: self.bus_status().state == BusState::BusOff,
            ..IoHealth::default()
        };
        let started = self.phase() == MasterPhase::Started;
        for leg in 0..LEGS {
            h.heartbeat_lost[leg] = self.drive(leg).heartbeat_lost;
            // A started master aborts a drive's start-up only when the drive booted again.
            h.rebooted[leg] = started && self.drive(leg).startup == StartupStage::Aborted;
            let f = self.leg_feedback(leg);
            h.faulted[leg] = f.valid
                && matches!(
                    f.state,
                    Some(PowerState::Fault | PowerState::FaultReactionActive)
                );
        }
        h
    }
}
