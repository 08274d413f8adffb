//! The CiA 402 power state machine (doc section 7): controlword commands, statusword decoding
//! with the per-state masks, and the drive-side transition rules the mock drives run.

use std::fmt;

/// Controlword 0x6040.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct Controlword(pub u16);

impl Controlword {
    /// Shutdown (transitions 2, 6, 8).
    pub const SHUTDOWN: Self = Self(0x0006);
    /// Switch on (3); also Disable operation (5).
    pub const SWITCH_ON: Self = Self(0x0007);
    /// Enable operation (4, 16); from Ready to switch on also 3 + 4.
    pub const ENABLE_OPERATION: Self = Self(0x000F);
    /// Disable operation (5): same value as Switch on.
    pub const DISABLE_OPERATION: Self = Self(0x0007);
    /// Disable voltage (7, 9, 10, 12).
    pub const DISABLE_VOLTAGE: Self = Self(0x0000);
    /// Quick stop (7, 10, 11).
    pub const QUICK_STOP: Self = Self(0x0002);
    /// Fault reset: acts on the 0 → 1 edge of bit 7 (15).
    pub const FAULT_RESET: Self = Self(0x0080);

    /// Bit 7 (fault reset).
    pub const fn fault_reset_bit(self) -> bool {
        self.0 & 0x0080 != 0
    }

    /// Bit 8 (halt).
    pub const fn halt(self) -> bool {
        self.0 & 0x0100 != 0
    }

    /// The device-control command encoded in bits 0–3 (and 7), per table 7.2.
    ///
    /// `previous` is the controlword before this one: fault reset acts only on the 0 → 1 edge
    /// of bit 7, a level 1 is "no command".
    pub const fn command(self, previous: Self) -> Option<Command> {
        if self.fault_reset_bit() {
            return if previous.fault_reset_bit() {
                None
            } else {
                Some(Command::FaultReset)
            };
        }
        let b = self.0 & 0x000F;
        if b & 0b0010 == 0 {
            Some(Command::DisableVoltage)
        } else if b & 0b0100 == 0 {
            Some(Command::QuickStop)
        } else if b & 0b0001 == 0 {
            Some(Command::Shutdown)
        } else if b & 0b1000 == 0 {
            Some(Command::SwitchOn)
        } else {
            Some(Command::EnableOperation)
        }
    }
}

impl fmt::Display for Controlword {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "0x{:04X}", self.0)
    }
}

/// A device-control command (table 7.2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Command {
    /// 0x0006.
    Shutdown,
    /// 0x0007 (also "disable operation").
    SwitchOn,
    /// 0x000F.
    EnableOperation,
    /// 0x0000.
    DisableVoltage,
    /// 0x0002.
    QuickStop,
    /// 0x0080 (edge).
    FaultReset,
}

impl Command {
    /// The typical controlword of the doc for this command.
    pub const fn controlword(self) -> Controlword {
        match self {
            Self::Shutdown => Controlword::SHUTDOWN,
            Self::SwitchOn => Controlword::SWITCH_ON,
            Self::EnableOperation => Controlword::ENABLE_OPERATION,
            Self::DisableVoltage => Controlword::DISABLE_VOLTAGE,
            Self::QuickStop => Controlword::QUICK_STOP,
            Self::FaultReset => Controlword::FAULT_RESET,
        }
    }
}

/// Statusword 0x6041.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct Statusword(pub u16);

/// Statusword bits.
pub mod status_bit {
    /// Bit 0 ready to switch on.
    pub const READY_TO_SWITCH_ON: u16 = 1 << 0;
    /// Bit 1 switched on.
    pub const SWITCHED_ON: u16 = 1 << 1;
    /// Bit 2 operation enabled.
    pub const OPERATION_ENABLED: u16 = 1 << 2;
    /// Bit 3 fault.
    pub const FAULT: u16 = 1 << 3;
    /// Bit 4 voltage enabled.
    pub const VOLTAGE_ENABLED: u16 = 1 << 4;
    /// Bit 5 quick stop (0 = quick stop active).
    pub const QUICK_STOP: u16 = 1 << 5;
    /// Bit 6 switch on disabled.
    pub const SWITCH_ON_DISABLED: u16 = 1 << 6;
    /// Bit 7 warning.
    pub const WARNING: u16 = 1 << 7;
    /// Bit 9 remote.
    pub const REMOTE: u16 = 1 << 9;
    /// Bit 10 target reached.
    pub const TARGET_REACHED: u16 = 1 << 10;
    /// Bit 11 internal limit active.
    pub const INTERNAL_LIMIT: u16 = 1 << 11;
    /// Bit 12, CSP: the drive follows the command value.
    pub const FOLLOWS_COMMAND: u16 = 1 << 12;
    /// Bit 13, CSP: following error.
    pub const FOLLOWING_ERROR: u16 = 1 << 13;
}

impl Statusword {
    /// The power state, decoded with each state's own mask (table 7.4).
    pub const fn state(self) -> Result<PowerState, UnknownStatusword> {
        let w = self.0;
        let mut i = 0;
        while i < PowerState::ALL.len() {
            let s = PowerState::ALL[i];
            let (mask, value) = s.mask_value();
            if w & mask == value {
                return Ok(s);
            }
            i += 1;
        }
        Err(UnknownStatusword { statusword: w })
    }

    /// Bit 12 in CSP: the drive follows the target (0 = target ignored).
    pub const fn follows_command(self) -> bool {
        self.0 & status_bit::FOLLOWS_COMMAND != 0
    }

    /// Bit 13 in CSP: following error.
    pub const fn following_error(self) -> bool {
        self.0 & status_bit::FOLLOWING_ERROR != 0
    }

    /// Bit 7: warning.
    pub const fn warning(self) -> bool {
        self.0 & status_bit::WARNING != 0
    }

    /// Bit 4: voltage enabled.
    pub const fn voltage_enabled(self) -> bool {
        self.0 & status_bit::VOLTAGE_ENABLED != 0
    }
}

impl fmt::Display for Statusword {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "0x{:04X}", self.0)
    }
}

/// A statusword that matches no row of table 7.4: a protocol error.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("statusword 0x{statusword:04X} matches no CiA 402 state")]
pub struct UnknownStatusword {
    /// The word received.
    pub statusword: u16,
}

/// A CiA 402 power state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PowerState {
    /// Not ready to switch on.
    NotReadyToSwitchOn,
    /// Switch on disabled.
    SwitchOnDisabled,
    /// Ready to switch on.
    ReadyToSwitchOn,
    /// Switched on.
    SwitchedOn,
    /// Operation enabled.
    OperationEnabled,
    /// Quick stop active.
    QuickStopActive,
    /// Fault reaction active.
    FaultReactionActive,
    /// Fault.
    Fault,
}

impl PowerState {
    /// Every state, in the order of table 7.4.
    pub const ALL: [Self; 8] = [
        Self::NotReadyToSwitchOn,
        Self::SwitchOnDisabled,
        Self::ReadyToSwitchOn,
        Self::SwitchedOn,
        Self::OperationEnabled,
        Self::QuickStopActive,
        Self::FaultReactionActive,
        Self::Fault,
    ];

    /// `(mask, value)` of table 7.4.
    pub const fn mask_value(self) -> (u16, u16) {
        match self {
            Self::NotReadyToSwitchOn => (0x004F, 0x0000),
            Self::SwitchOnDisabled => (0x004F, 0x0040),
            Self::ReadyToSwitchOn => (0x006F, 0x0021),
            Self::SwitchedOn => (0x006F, 0x0023),
            Self::OperationEnabled => (0x006F, 0x0027),
            Self::QuickStopActive => (0x006F, 0x0007),
            Self::FaultReactionActive => (0x004F, 0x000F),
            Self::Fault => (0x004F, 0x0008),
        }
    }

    /// Name as in CiA 402.
    pub const fn name(self) -> &'static str {
        match self {
            Self::NotReadyToSwitchOn => "Not ready to switch on",
            Self::SwitchOnDisabled => "Switch on disabled",
            Self::ReadyToSwitchOn => "Ready to switch on",
            Self::SwitchedOn => "Switched on",
            Self::OperationEnabled => "Operation enabled",
            Self::QuickStopActive => "Quick stop active",
            Self::FaultReactionActive => "Fault reaction active",
            Self::Fault => "Fault",
        }
    }

    /// True in states where the drive holds power to the motor (bit 4 voltage enabled in the
    /// mock's statusword).
    pub const fn voltage_enabled(self) -> bool {
        matches!(
            self,
            Self::ReadyToSwitchOn
                | Self::SwitchedOn
                | Self::OperationEnabled
                | Self::QuickStopActive
                | Self::FaultReactionActive
        )
    }

    /// The next state for a controlword command (table 7.5, transitions 2–12, 15, 16).
    /// `quick_stop_holds` is true for 0x605A option codes 5–8 (stay in Quick stop active, so
    /// transition 16 is possible). Returns `self` when the command causes no transition.
    /// Automatic transitions (0, 1, 12 on ramp end, 13, 14) are the drive's own business.
    pub const fn on_command(self, command: Command, quick_stop_holds: bool) -> Self {
        use Command as C;
        match (self, command) {
            (Self::SwitchOnDisabled, C::Shutdown) => Self::ReadyToSwitchOn, // 2
            (Self::ReadyToSwitchOn, C::SwitchOn) => Self::SwitchedOn,       // 3
            (Self::ReadyToSwitchOn, C::EnableOperation) => Self::OperationEnabled, // 3 + 4
            (Self::SwitchedOn, C::EnableOperation) => Self::OperationEnabled, // 4
            (Self::OperationEnabled, C::SwitchOn) => Self::SwitchedOn,      // 5
            (Self::SwitchedOn, C::Shutdown) => Self::ReadyToSwitchOn,       // 6
            (Self::ReadyToSwitchOn, C::DisableVoltage | C::QuickStop) => Self::SwitchOnDisabled, // 7
            (Self::OperationEnabled, C::Shutdown) => Self::ReadyToSwitchOn, // 8
            (Self::OperationEnabled, C::DisableVoltage) => Self::SwitchOnDisabled, // 9
            (Self::SwitchedOn, C::DisableVoltage | C::QuickStop) => Self::SwitchOnDisabled, // 10
            (Self::OperationEnabled, C::QuickStop) => Self::QuickStopActive, // 11
            (Self::QuickStopActive, C::DisableVoltage) => Self::SwitchOnDisabled, // 12
            (Self::Fault, C::FaultReset) => Self::SwitchOnDisabled,         // 15
            (Self::QuickStopActive, C::EnableOperation) if quick_stop_holds => {
                Self::OperationEnabled // 16
            }
            (s, _) => s,
        }
    }
}

impl fmt::Display for PowerState {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn controlword_commands_decode_per_table_7_2() {
        let none = Controlword(0);
        for (cw, cmd) in [
            (0x0006, Command::Shutdown),
            (0x0007, Command::SwitchOn),
            (0x000F, Command::EnableOperation),
            (0x0000, Command::DisableVoltage),
            (0x0002, Command::QuickStop),
            (0x0080, Command::FaultReset),
            // "x" bits do not matter.
            (0x000E, Command::Shutdown),
            (0x000D, Command::DisableVoltage),
            (0x000B, Command::QuickStop),
        ] {
            assert_eq!(Controlword(cw).command(none), Some(cmd), "0x{cw:04X}");
        }
        for c in [
            Command::Shutdown,
            Command::SwitchOn,
            Command::EnableOperation,
            Command::DisableVoltage,
            Command::QuickStop,
            Command::FaultReset,
        ] {
            assert_eq!(c.controlword().command(none), Some(c));
        }
        // Fault reset acts on the edge only.
        assert_eq!(Controlword(0x0080).command(Controlword(0x0080)), None);
        assert_eq!(
            Controlword(0x0080).command(Controlword(0x0006)),
            Some(Command::FaultReset)
        );
    }

    #[test]
    fn transitions_follow_table_7_5() {
        use Command as C;
        use PowerState as S;
        let t = |s: S, c| s.on_command(c, false);
        assert_eq!(t(S::SwitchOnDisabled, C::Shutdown), S::ReadyToSwitchOn);
        assert_eq!(t(S::ReadyToSwitchOn, C::SwitchOn), S::SwitchedOn);
        assert_eq!(t(S::SwitchedOn, C::EnableOperation), S::OperationEnabled);
        assert_eq!(t(S::OperationEnabled, C::SwitchOn), S::SwitchedOn);
        assert_eq!(t(S::SwitchedOn, C::Shutdown), S::ReadyToSwitchOn);
        assert_eq!(t(S::ReadyToSwitchOn, C::QuickStop), S::SwitchOnDisabled);
        assert_eq!(t(S::OperationEnabled, C::Shutdown), S::ReadyToSwitchOn);
        assert_eq!(
            t(S::OperationEnabled, C::DisableVoltage),
            S::SwitchOnDisabled
        );
        assert_eq!(t(S::SwitchedOn, C::QuickStop), S::SwitchOnDisabled);
        assert_eq!(t(S::OperationEnabled, C::QuickStop), S::QuickStopActive);
        assert_eq!(
            t(S::QuickStopActive, C::DisableVoltage),
            S::SwitchOnDisabled
        );
        assert_eq!(t(S::Fault, C::FaultReset), S::SwitchOnDisabled);
        // 16 only with option codes 5–8.
        assert_eq!(
            t(S::QuickStopActive, C::EnableOperation),
            S::QuickStopActive
        );
        assert_eq!(
            S::QuickStopActive.on_command(C::EnableOperation, true),
            S::OperationEnabled
        );
        // Enable operation does not skip Shutdown from Switch on disabled.
        assert_eq!(
            t(S::SwitchOnDisabled, C::EnableOperation),
            S::SwitchOnDisabled
        );
        // Nothing but fault reset leaves Fault.
        for c in [C::Shutdown, C::SwitchOn, C::EnableOperation, C::QuickStop] {
            assert_eq!(t(S::Fault, c), S::Fault);
        }
    }
}
