//! The power sequence of the master: which controlword each drive gets, the lock-step
//! enable, fault reset, and their timeouts.

use crate::config::LEGS;
use crate::hw::{CanTransport, RigTime};

use super::super::error::{Error, Waiting};
use super::super::power::{Controlword, PowerState};
use super::drive::{DriveSlot, FaultReset};
use super::{Cia402Master, MasterEvent, PowerMode};

impl<T: CanTransport> Cia402Master<T> {
    /// Enable-sequence completion and timeouts, fault-reset completion and timeouts.
    pub(super) fn advance_power(&mut self, now: RigTime) {
        let timeout_ns = u64::from(self.config.power_timeout_ms) * 1_000_000;
        for leg in 0..LEGS {
            let d = &mut self.drives[leg];
            let (since, asserting) = match d.fault_reset {
                FaultReset::Idle => continue,
                FaultReset::Release { since } => (since, false),
                FaultReset::Assert { since } => (since, true),
            };
            let state = d.state();
            if !matches!(
                state,
                Some(PowerState::Fault | PowerState::FaultReactionActive)
            ) {
                d.fault_reset = FaultReset::Idle;
            } else if now.nanos_since(since) > timeout_ns {
                d.fault_reset = FaultReset::Idle;
                self.events.push(MasterEvent::FaultResetFailed {
                    leg,
                    error: Error::Timeout {
                        node: d.node.get(),
                        what: Waiting::PowerState(PowerState::SwitchOnDisabled),
                        timeout_ms: self.config.power_timeout_ms,
                    },
                });
            } else if !asserting && state == Some(PowerState::Fault) && !d.last_cw.fault_reset_bit()
            {
                d.fault_reset = FaultReset::Assert { since };
            } else {
                d.fault_reset = if asserting {
                    FaultReset::Assert { since }
                } else {
                    FaultReset::Release { since }
                };
            }
        }
        let PowerMode::Enabling { since } = self.mode else {
            return;
        };
        let enabled = |d: &DriveSlot| {
            d.state() == Some(PowerState::OperationEnabled) && d.feedback.follows_command
        };
        if self.drives.iter().all(enabled) {
            self.mode = PowerMode::Enabled;
            self.events.push(MasterEvent::Enabled);
            return;
        }
        let faulted = self.drives.iter().enumerate().find(|(_, d)| {
            matches!(
                d.state(),
                Some(PowerState::Fault | PowerState::FaultReactionActive)
            )
        });
        let failure = if let Some((leg, d)) = faulted {
            Some((leg, Error::DriveFault { node: d.node.get() }))
        } else if now.nanos_since(since) > timeout_ns {
            self.drives
                .iter()
                .enumerate()
                .find(|(_, d)| !enabled(d))
                .map(|(leg, d)| {
                    (
                        leg,
                        Error::Timeout {
                            node: d.node.get(),
                            what: Waiting::PowerState(PowerState::OperationEnabled),
                            timeout_ms: self.config.power_timeout_ms,
                        },
                    )
                })
        } else {
            None
        };
        if let Some((leg, error)) = failure {
            self.set_mode(PowerMode::Shutdown);
            self.events.push(MasterEvent::EnableFailed { leg, error });
        }
    }

    /// Lowest enable stage over the six drives (−1 if any is outside the sequence), for the
    /// lock-step: no drive takes the next step before all have reached its current one.
    pub(super) fn min_enable_stage(&self) -> i8 {
        self.drives
            .iter()
            .map(|d| enable_stage(d.state()))
            .min()
            .unwrap_or(-1)
    }

    pub(super) fn controlword_for(&mut self, leg: usize, min_stage: i8) -> Controlword {
        let d = &mut self.drives[leg];
        match d.fault_reset {
            FaultReset::Release { .. } => return Controlword::DISABLE_VOLTAGE,
            FaultReset::Assert { .. } => return Controlword::FAULT_RESET,
            FaultReset::Idle => {}
        }
        match self.mode {
            PowerMode::DisableVoltage => Controlword::DISABLE_VOLTAGE,
            PowerMode::Shutdown => Controlword::SHUTDOWN,
            PowerMode::QuickStop => Controlword::QUICK_STOP,
            PowerMode::Enabled => Controlword::ENABLE_OPERATION,
            PowerMode::Enabling { .. } => {
                let state = d.state();
                let stage = enable_stage(state);
                match state {
                    Some(PowerState::OperationEnabled) => Controlword::ENABLE_OPERATION,
                    Some(
                        PowerState::SwitchOnDisabled
                        | PowerState::ReadyToSwitchOn
                        | PowerState::SwitchedOn,
                    ) => {
                        let next = stage <= min_stage;
                        match (stage, next) {
                            (0, _) => Controlword::SHUTDOWN,
                            (1, true) => Controlword::SWITCH_ON,
                            (1, false) => Controlword::SHUTDOWN,
                            (_, true) => Controlword::ENABLE_OPERATION,
                            (_, false) => Controlword::SWITCH_ON,
                        }
                    }
                    // Quick stop active, not ready, fault, unknown: leave through Switch on
                    // disabled.
                    _ => Controlword::DISABLE_VOLTAGE,
                }
            }
        }
    }
}

/// Position in the enable sequence: Switch on disabled 0, Ready 1, Switched on 2, Operation
/// enabled 3; −1 for every other state.
fn enable_stage(state: Option<PowerState>) -> i8 {
    match state {
        Some(PowerState::SwitchOnDisabled) => 0,
        Some(PowerState::ReadyToSwitchOn) => 1,
        Some(PowerState::SwitchedOn) => 2,
        Some(PowerState::OperationEnabled) => 3,
        _ => -1,
    }
}
