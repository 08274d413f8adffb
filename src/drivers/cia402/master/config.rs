//! The master's configuration and the SDO start-up sequence it derives for each drive.

use crate::config::{LEGS, LegDrive, RigConfig};

use super::super::cob::{NodeId, cob_id};
use super::super::error::ConfigProblem;
use super::super::pdo::{COB_ID_INVALID, RPDO1_MAPPING, TPDO1_MAPPING, TPDO2_MAPPING};
use super::super::power::{PowerState, Statusword};
use super::super::scaling::LegScaling;
use super::super::sdo::{ObjectAddr, SdoSize};

/// CiA 402 master settings. [`MasterConfig::from_rig`] fills the drive-independent values
/// with the defaults documented on each field.
#[derive(Debug, Clone, PartialEq)]
pub struct MasterConfig {
    /// Drives of legs 1..6 (node id and scaling).
    pub legs: [LegDrive; LEGS],
    /// Shortest leg length, m (zero of the count scale).
    pub leg_min_length_m: f64,
    /// Longest leg length, m (for the drives' software position limits 0x607D).
    pub leg_max_length_m: f64,
    /// Control period = SYNC period, ns (0x1006 in µs, 0x60C2 as value·10^exp s).
    pub control_period_ns: u64,
    /// The master's own node id for its heartbeat `700+id` (default 127).
    pub master_node_id: u8,
    /// Master heartbeat period, ms (default 10).
    pub master_heartbeat_ms: u16,
    /// Drive heartbeat producer time written to 0x1017, ms (default 20).
    pub drive_heartbeat_ms: u16,
    /// Heartbeat timeouts are this many producer periods, both ways (default 3): a drive is
    /// lost after 3 × 0x1017; drives consume the master's heartbeat with 3 × its period.
    pub heartbeat_timeout_factor: u16,
    /// SDO response timeout, ms (default 100).
    pub sdo_timeout_ms: u32,
    /// Boot-up wait after NMT reset communication, ms (default 2000).
    pub boot_timeout_ms: u32,
    /// Wait for heartbeat "operational" and the first TPDO1 after NMT start, ms (default 500).
    pub start_timeout_ms: u32,
    /// How long 0x6061 may take to show the new mode, ms (default 500).
    pub mode_confirm_timeout_ms: u32,
    /// Enable sequence and fault reset timeout, ms (default 1000).
    pub power_timeout_ms: u32,
    /// 0x605A quick stop option code (default 2: quick-stop ramp, then switch on disabled).
    pub quick_stop_option_code: i16,
    /// 0x6007 abort connection option code (default 3: quick stop).
    pub abort_connection_option_code: i16,
    /// RPDO1 event timer 0x1400:05, used by drives as an RPDO timeout, ms; 0 = off
    /// (default 20 = 10 cycles at 500 Hz).
    pub rpdo_timeout_ms: u16,
    /// Following error window 0x6065, m (default 0.005).
    pub following_error_window_m: f64,
    /// Following error time-out 0x6066, ms (default 20).
    pub following_error_timeout_ms: u16,
    /// TPDO2 (following error + velocity actual) every n-th SYNC; `None` disables TPDO2
    /// (default `None`: scenario A of the bus-load budget).
    pub tpdo2_every_nth_sync: Option<u8>,
    /// Reset drives found in Fault once start-up completes (doc 7.6 step 4; default true).
    pub reset_faults_at_startup: bool,
}

impl MasterConfig {
    /// Settings for a validated rig config.
    pub fn from_rig(cfg: &RigConfig) -> Self {
        Self {
            legs: cfg.legs,
            leg_min_length_m: cfg.limits.leg_min_length_m,
            leg_max_length_m: cfg.limits.leg_max_length_m,
            control_period_ns: (1e9 / cfg.control_rate_hz).round() as u64,
            master_node_id: 127,
            master_heartbeat_ms: 10,
            drive_heartbeat_ms: 20,
            heartbeat_timeout_factor: 3,
            sdo_timeout_ms: 100,
            boot_timeout_ms: 2000,
            start_timeout_ms: 500,
            mode_confirm_timeout_ms: 500,
            power_timeout_ms: 1000,
            quick_stop_option_code: 2,
            abort_connection_option_code: 3,
            rpdo_timeout_ms: 20,
            following_error_window_m: 0.005,
            following_error_timeout_ms: 20,
            tpdo2_every_nth_sync: None,
            reset_faults_at_startup: true,
        }
    }

    /// Checks what the drives cannot be given.
    pub fn validate(&self) -> Result<(), ConfigProblem> {
        if interpolation_period(self.control_period_ns).is_none()
            || !self.control_period_ns.is_multiple_of(1000)
            || self.control_period_ns / 1000 > u64::from(u32::MAX)
        {
            return Err(ConfigProblem::Period {
                period_ns: self.control_period_ns,
            });
        }
        for (i, leg) in self.legs.iter().enumerate() {
            if NodeId::new(leg.node_id).is_none() {
                return Err(ConfigProblem::NodeId {
                    leg: i as u8 + 1,
                    node: leg.node_id,
                });
            }
            if leg.node_id == self.master_node_id {
                return Err(ConfigProblem::MasterNodeId {
                    node: self.master_node_id,
                });
            }
        }
        if NodeId::new(self.master_node_id).is_none() {
            return Err(ConfigProblem::NodeId {
                leg: 0,
                node: self.master_node_id,
            });
        }
        let factor = u32::from(self.heartbeat_timeout_factor);
        if self.master_heartbeat_ms == 0
            || self.drive_heartbeat_ms == 0
            || factor == 0
            || u32::from(self.master_heartbeat_ms) * factor > 0xFFFF
        {
            return Err(ConfigProblem::Heartbeat);
        }
        Ok(())
    }

    /// The scaling of leg `leg` (0-based).
    pub fn scaling(&self, leg: usize) -> LegScaling {
        LegScaling::new(&self.legs[leg % LEGS], self.leg_min_length_m)
    }

    /// Heartbeat timeout for a drive, ns.
    pub(super) fn drive_heartbeat_timeout_ns(&self) -> u64 {
        u64::from(self.drive_heartbeat_ms) * u64::from(self.heartbeat_timeout_factor) * 1_000_000
    }
}

/// 0x60C2 encoding of a period: `value · 10^exponent` seconds with `value` in 1..=255.
pub fn interpolation_period(period_ns: u64) -> Option<(u8, i8)> {
    if period_ns == 0 {
        return None;
    }
    let (mut value, mut exponent) = (period_ns, -9i8);
    while value % 10 == 0 {
        value /= 10;
        exponent += 1;
    }
    u8::try_from(value).ok().map(|v| (v, exponent))
}

/// What a start-up step expects from an SDO upload.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Expect {
    /// The value must be exactly this.
    Equals(u32),
    /// The low 16 bits must be this (0x1000 device profile number).
    LowWord(u16),
    /// A statusword (0x6041) of a drive whose motor is not powered: any state but
    /// Operation enabled, Quick stop active and Fault reaction active.
    MotorUnpowered,
}

impl Expect {
    /// True if `value` satisfies the expectation.
    pub fn accepts(self, value: u32) -> bool {
        match self {
            Self::Equals(v) => value == v,
            Self::LowWord(w) => value & 0xFFFF == u32::from(w),
            Self::MotorUnpowered => matches!(
                Statusword(value as u16).state(),
                Ok(PowerState::NotReadyToSwitchOn
                    | PowerState::SwitchOnDisabled
                    | PowerState::ReadyToSwitchOn
                    | PowerState::SwitchedOn
                    | PowerState::Fault)
            ),
        }
    }

    /// The value reported in an error.
    pub fn expected(self) -> u32 {
        match self {
            Self::Equals(v) => v,
            Self::LowWord(w) => u32::from(w),
            // Switch on disabled, the state a drive boots into.
            Self::MotorUnpowered => 0x0040,
        }
    }
}

/// One SDO transfer of the start-up sequence.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SdoStep {
    /// Expedited download.
    Write {
        /// Object.
        addr: ObjectAddr,
        /// Value (low `size` bytes).
        value: u32,
        /// Object size.
        size: SdoSize,
    },
    /// Upload whose value must satisfy `expect`; re-read until the mode-confirm timeout if
    /// `retry` (0x6061 may lag the 0x6060 write).
    Read {
        /// Object.
        addr: ObjectAddr,
        /// Required value.
        expect: Expect,
        /// Re-read on a mismatch until the timeout.
        retry: bool,
    },
}

impl SdoStep {
    /// The object addressed.
    pub fn addr(&self) -> ObjectAddr {
        match *self {
            Self::Write { addr, .. } | Self::Read { addr, .. } => addr,
        }
    }
}

/// CSP mode of operation (0x6060 value).
pub const MODE_CSP: u32 = 8;
/// CiA 402 device profile number in the low word of 0x1000.
pub const PROFILE_402: u16 = 0x0192;

fn write(index: u16, subindex: u8, value: u32, size: SdoSize) -> SdoStep {
    SdoStep::Write {
        addr: ObjectAddr::new(index, subindex),
        value,
        size,
    }
}

/// The SDO configuration sequence of leg `leg` (0-based), in order. Run in Pre-operational
/// after the boot-up message; NMT start follows the last step.
pub fn startup_steps(cfg: &MasterConfig, leg: usize) -> Vec<SdoStep> {
    use SdoSize::{Four, One, Two};
    let node = u32::from(cfg.legs[leg % LEGS].node_id);
    let scaling = cfg.scaling(leg);
    let (ip_value, ip_exp) = interpolation_period(cfg.control_period_ns).unwrap_or((0, 0));
    let consumer = (u32::from(cfg.master_node_id) << 16)
        | (u32::from(cfg.master_heartbeat_ms) * u32::from(cfg.heartbeat_timeout_factor))
            .min(0xFFFF);
    let window = scaling
        .counts_from_distance_m(cfg.following_error_window_m)
        .round()
        .clamp(0.0, f64::from(u32::MAX)) as u32;
    let ends = [cfg.leg_min_length_m, cfg.leg_max_length_m]
        .map(|l| scaling.counts_from_length_m(l).unwrap_or(0));
    let (lo, hi) = (ends[0].min(ends[1]), ends[0].max(ends[1]));

    let mut steps = vec![
        SdoStep::Read {
            addr: ObjectAddr::new(0x1000, 0),
            expect: Expect::LowWord(PROFILE_402),
            retry: false,
        },
        // Before anything is written: a drive whose motor is powered is not configured.
        SdoStep::Read {
            addr: ObjectAddr::new(0x6041, 0),
            expect: Expect::MotorUnpowered,
            retry: false,
        },
        write(0x6060, 0, MODE_CSP, One),
        SdoStep::Read {
            addr: ObjectAddr::new(0x6061, 0),
            expect: Expect::Equals(MODE_CSP),
            retry: true,
        },
        write(0x60C2, 1, u32::from(ip_value), One),
        write(0x60C2, 2, u32::from(ip_exp as u8), One),
        write(0x1006, 0, (cfg.control_period_ns / 1000) as u32, Four),
        write(0x1017, 0, u32::from(cfg.drive_heartbeat_ms), Two),
        write(0x1016, 1, consumer, Four),
        write(
            0x6007,
            0,
            u32::from(cfg.abort_connection_option_code as u16),
            Two,
        ),
        write(0x605A, 0, u32::from(cfg.quick_stop_option_code as u16), Two),
        write(0x6065, 0, window, Four),
        write(0x6066, 0, u32::from(cfg.following_error_timeout_ms), Two),
        write(0x607D, 1, lo as u32, Four),
        write(0x607D, 2, hi as u32, Four),
    ];
    // Remapping: disable the PDO, clear the count, write entries, set the count, re-enable.
    let rpdo = u32::from(cob_id::RPDO1) + node;
    steps.push(write(0x1400, 1, COB_ID_INVALID | rpdo, Four));
    steps.push(write(0x1600, 0, 0, One));
    for (i, e) in RPDO1_MAPPING.iter().enumerate() {
        steps.push(write(0x1600, i as u8 + 1, e.raw(), Four));
    }
    steps.push(write(0x1600, 0, RPDO1_MAPPING.len() as u32, One));
    steps.push(write(0x1400, 2, 1, One));
    steps.push(write(0x1400, 5, u32::from(cfg.rpdo_timeout_ms), Two));
    steps.push(write(0x1400, 1, rpdo, Four));

    let tpdo = u32::from(cob_id::TPDO1) + node;
    steps.push(write(0x1800, 1, COB_ID_INVALID | tpdo, Four));
    steps.push(write(0x1A00, 0, 0, One));
    for (i, e) in TPDO1_MAPPING.iter().enumerate() {
        steps.push(write(0x1A00, i as u8 + 1, e.raw(), Four));
    }
    steps.push(write(0x1A00, 0, TPDO1_MAPPING.len() as u32, One));
    steps.push(write(0x1800, 2, 1, One));
    steps.push(write(0x1800, 1, tpdo, Four));

    // TPDO2 is always disabled first so a vendor default mapping cannot load the bus.
    let tpdo2 = u32::from(cob_id::TPDO2) + node;
    steps.push(write(0x1801, 1, COB_ID_INVALID | tpdo2, Four));
    if let Some(n) = cfg.tpdo2_every_nth_sync {
        steps.push(write(0x1A01, 0, 0, One));
        for (i, e) in TPDO2_MAPPING.iter().enumerate() {
            steps.push(write(0x1A01, i as u8 + 1, e.raw(), Four));
        }
        steps.push(write(0x1A01, 0, TPDO2_MAPPING.len() as u32, One));
        steps.push(write(0x1801, 2, u32::from(n.clamp(1, 240)), One));
        steps.push(write(0x1801, 1, tpdo2, Four));
    }
    steps
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolation_period_encoding() {
        assert_eq!(interpolation_period(2_000_000), Some((2, -3)));
        assert_eq!(interpolation_period(1_000_000), Some((1, -3)));
        assert_eq!(interpolation_period(4_000_000), Some((4, -3)));
        assert_eq!(interpolation_period(2_500_000), Some((25, -4)));
        assert_eq!(interpolation_period(1_250_000), Some((125, -5)));
        assert_eq!(interpolation_period(10_000_000), Some((1, -2)));
        assert_eq!(interpolation_period(1_999_000), None);
        assert_eq!(interpolation_period(0), None);
    }

    #[test]
    fn expectations() {
        assert!(Expect::LowWord(0x0192).accepts(0x0002_0192));
        assert!(!Expect::LowWord(0x0192).accepts(0x0002_0191));
        assert!(Expect::Equals(8).accepts(8));
        assert!(!Expect::Equals(8).accepts(7));
    }
}
