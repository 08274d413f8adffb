//! Per-drive bookkeeping of the master: start-up progress, latest feedback, what was last
//! sent. Nothing here does I/O.

use crate::hw::RigTime;

use super::super::cob::NodeId;
use super::super::emcy::Emergency;
use super::super::error::Error;
use super::super::nmt::NmtState;
use super::super::power::{Controlword, PowerState, Statusword};
use super::super::scaling::LegScaling;
use super::config::SdoStep;

/// Start-up progress of one drive, as reported by [`super::Cia402Master::drive`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StartupStage {
    /// `start` was not called.
    Idle,
    /// NMT reset communication sent (or about to be); waiting for the boot-up message.
    WaitingBootUp,
    /// SDO configuration: `step` of `steps` (0-based) outstanding.
    Configuring {
        /// Current step.
        step: u16,
        /// Number of steps.
        steps: u16,
    },
    /// NMT start sent; waiting for heartbeat "operational".
    WaitingOperational,
    /// Operational; waiting for the first TPDO1.
    WaitingFeedback,
    /// Started: PDOs flow.
    Done,
    /// This drive failed a step.
    Failed(Error),
    /// Another drive failed; this one's start-up was stopped.
    Aborted,
}

/// Internal start-up state with its timing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Startup {
    Idle,
    Reset {
        since: RigTime,
        sent: bool,
    },
    WaitBoot {
        since: RigTime,
    },
    Sdo {
        step: usize,
        sent_at: Option<RigTime>,
        first_at: RigTime,
    },
    Start {
        since: RigTime,
        sent: bool,
    },
    WaitOperational {
        since: RigTime,
    },
    WaitFeedback {
        since: RigTime,
    },
    Done,
    Failed(Error),
    Aborted,
}

/// Fault-reset progress of one drive: 0x0000 while bit 7 was high or the drive is still in
/// Fault reaction active (an edge there would be lost), then 0x0080 held until the drive
/// leaves Fault.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum FaultReset {
    Idle,
    Release { since: RigTime },
    Assert { since: RigTime },
}

/// Latest feedback of one leg.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegFeedback {
    /// At least one TPDO1 arrived since start-up.
    pub valid: bool,
    /// Raw statusword.
    pub statusword: Statusword,
    /// Decoded state; `None` if the statusword matches no state.
    pub state: Option<PowerState>,
    /// Position actual 0x6064, counts.
    pub position_counts: i32,
    /// Position actual as leg length, m.
    pub position_m: f64,
    /// Statusword bit 12: the drive follows the target.
    pub follows_command: bool,
    /// Statusword bit 13: following error.
    pub following_error: bool,
    /// When the TPDO1 was received.
    pub received_at: RigTime,
    /// Number of SYNCs the master had sent when it arrived (the sample answers the latest).
    pub sync_count: u64,
    /// Following error actual 0x60F4 as metres, if TPDO2 is configured and has arrived.
    pub following_error_m: Option<f64>,
    /// Velocity actual 0x606C as leg velocity, m/s, if TPDO2 is configured and has arrived.
    pub velocity_m_per_s: Option<f64>,
}

impl LegFeedback {
    pub(super) const EMPTY: Self = Self {
        valid: false,
        statusword: Statusword(0),
        state: None,
        position_counts: 0,
        position_m: 0.0,
        follows_command: false,
        following_error: false,
        received_at: RigTime::ZERO,
        sync_count: 0,
        following_error_m: None,
        velocity_m_per_s: None,
    };

    /// Nanoseconds from reception to `now`.
    pub fn age_ns(&self, now: RigTime) -> u64 {
        now.nanos_since(self.received_at)
    }
}

/// One drive's status, as reported by [`super::Cia402Master::drive`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriveStatus {
    /// Node id.
    pub node: NodeId,
    /// Start-up progress.
    pub startup: StartupStage,
    /// NMT state of the latest heartbeat.
    pub nmt: Option<NmtState>,
    /// No heartbeat within the timeout.
    pub heartbeat_lost: bool,
    /// Latest EMCY.
    pub last_emergency: Option<Emergency>,
    /// Controlword of the latest RPDO1.
    pub controlword: Controlword,
    /// Target of the latest RPDO1, counts.
    pub target_counts: i32,
    /// SYNCs after which no fresh TPDO1 had arrived by the next poll.
    pub missed_feedback: u64,
}

#[derive(Debug)]
pub(super) struct DriveSlot {
    pub node: NodeId,
    pub scaling: LegScaling,
    pub steps: Vec<SdoStep>,
    pub startup: Startup,
    pub nmt: Option<NmtState>,
    pub heartbeat_watch: bool,
    pub last_heartbeat: RigTime,
    pub heartbeat_lost: bool,
    pub feedback: LegFeedback,
    pub statusword_invalid: bool,
    pub last_cw: Controlword,
    pub last_target: i32,
    pub commanded: Option<i32>,
    pub fault_reset: FaultReset,
    pub last_emergency: Option<Emergency>,
    pub missed_feedback: u64,
}

impl DriveSlot {
    pub fn new(node: NodeId, scaling: LegScaling, steps: Vec<SdoStep>) -> Self {
        Self {
            node,
            scaling,
            steps,
            startup: Startup::Idle,
            nmt: None,
            heartbeat_watch: false,
            last_heartbeat: RigTime::ZERO,
            heartbeat_lost: false,
            feedback: LegFeedback::EMPTY,
            statusword_invalid: false,
            last_cw: Controlword::DISABLE_VOLTAGE,
            last_target: 0,
            commanded: None,
            fault_reset: FaultReset::Idle,
            last_emergency: None,
            missed_feedback: 0,
        }
    }

    /// Back to the state before any start-up.
    pub fn reset(&mut self) {
        let steps = std::mem::take(&mut self.steps);
        *self = Self::new(self.node, self.scaling, steps);
    }

    pub fn stage(&self) -> StartupStage {
        match self.startup {
            Startup::Idle => StartupStage::Idle,
            Startup::Reset { .. } | Startup::WaitBoot { .. } => StartupStage::WaitingBootUp,
            Startup::Sdo { step, .. } => StartupStage::Configuring {
                step: step as u16,
                steps: self.steps.len() as u16,
            },
            Startup::Start { .. } | Startup::WaitOperational { .. } => {
                StartupStage::WaitingOperational
            }
            Startup::WaitFeedback { .. } => StartupStage::WaitingFeedback,
            Startup::Done => StartupStage::Done,
            Startup::Failed(e) => StartupStage::Failed(e),
            Startup::Aborted => StartupStage::Aborted,
        }
    }

    pub fn status(&self) -> DriveStatus {
        DriveStatus {
            node: self.node,
            startup: self.stage(),
            nmt: self.nmt,
            heartbeat_lost: self.heartbeat_lost,
            last_emergency: self.last_emergency,
            controlword: self.last_cw,
            target_counts: self.last_target,
            missed_feedback: self.missed_feedback,
        }
    }

    /// The decoded state if feedback is valid.
    pub fn state(&self) -> Option<PowerState> {
        if self.feedback.valid {
            self.feedback.state
        } else {
            None
        }
    }
}
