//! Configuration of one simulated drive, and the faults it can be given.

use crate::config::{ActuatorLimits, LegDrive, WorkspaceLimits};
use crate::drivers::cia402::scaling::LegScaling;
use crate::drivers::cia402::sdo::SdoAbortCode;
use crate::hw::RigTime;

use crate::drivers::cia402::power::PowerState;

/// Mechanical end stops beyond the software stroke, m (the lab rig's ~15 mm).
pub const END_STOP_MARGIN_M: f64 = 0.015;

/// An object the drive refuses with a chosen abort code (to test the master's handling).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SdoAbortRule {
    /// Object index.
    pub index: u16,
    /// Sub-index; `None` for all.
    pub subindex: Option<u8>,
    /// The abort code sent back.
    pub code: SdoAbortCode,
}

/// One simulated CiA 402 drive. Positions in encoder counts, as on the wire.
#[derive(Debug, Clone, PartialEq)]
pub struct MockDriveConfig {
    /// CANopen node id, 1..=127.
    pub node_id: u8,
    /// Position at power-on, counts.
    pub initial_position_counts: i32,
    /// Lower mechanical end stop, counts.
    pub min_position_counts: i32,
    /// Upper mechanical end stop, counts.
    pub max_position_counts: i32,
    /// Natural frequency of the closed position loop, Hz (default 15).
    pub natural_frequency_hz: f64,
    /// Damping ratio of the closed position loop (default 0.9).
    pub damping_ratio: f64,
    /// Velocity feed-forward gain on the demand's slope, 0..=1 (default 1: full, as a CSP
    /// servo drive is tuned; 0: a plain position loop that lags by 2ζ/ω·v).
    pub velocity_feedforward: f64,
    /// Motor speed limit, counts/s.
    pub max_velocity_counts_per_s: f64,
    /// Quick-stop deceleration 0x6085 at power-on, counts/s².
    pub quick_stop_deceleration_counts_per_s2: f64,
    /// Following error window 0x6065 at power-on, counts.
    pub following_error_window_counts: u32,
    /// Following error time-out 0x6066 at power-on, ms.
    pub following_error_timeout_ms: u16,
    /// Time from power-on or NMT reset to the boot-up message, ns (default 5 ms).
    pub boot_delay_ns: u64,
    /// Time the drive stays in Fault reaction active, ns (default 2 ms).
    pub fault_reaction_ns: u64,
    /// Delay before 0x6061 shows a new 0x6060 mode, ns (default 0).
    pub mode_display_delay_ns: u64,
    /// 0x1000 device type (default 0x00020192: CiA 402 servo drive).
    pub device_type: u32,
    /// 0x1018 identity: vendor, product, revision, serial.
    pub identity: [u32; 4],
    /// Objects answered with an abort.
    pub sdo_aborts: Vec<SdoAbortRule>,
}

impl MockDriveConfig {
    /// A drive for `leg` with the rig's stroke: end stops [`END_STOP_MARGIN_M`] beyond the
    /// software limits, a motor speed limit 1.5 × the actuators' (so the daemon's limits
    /// bind first), a quick stop from full speed within 20 mm, starting at `initial_length_m`.
    pub fn for_leg(
        leg: &LegDrive,
        limits: &WorkspaceLimits,
        actuators: &ActuatorLimits,
        initial_length_m: f64,
    ) -> Self {
        let s = LegScaling::new(leg, limits.leg_min_length_m);
        let count = |l: f64| s.counts_from_length_m(l).unwrap_or(0);
        let ends = [
            count(limits.leg_min_length_m - END_STOP_MARGIN_M),
            count(limits.leg_max_length_m + END_STOP_MARGIN_M),
        ];
        let v_max = actuators.max_velocity_m_per_s * leg.counts_per_m;
        Self {
            node_id: leg.node_id,
            initial_position_counts: count(initial_length_m),
            min_position_counts: ends[0].min(ends[1]),
            max_position_counts: ends[0].max(ends[1]),
            natural_frequency_hz: 15.0,
            damping_ratio: 0.9,
            velocity_feedforward: 1.0,
            max_velocity_counts_per_s: 1.5 * v_max,
            // v² / (2 · 0.02 m)
            quick_stop_deceleration_counts_per_s2: v_max * actuators.max_velocity_m_per_s / 0.04,
            following_error_window_counts: (0.01 * leg.counts_per_m) as u32,
            following_error_timeout_ms: 20,
            boot_delay_ns: 5_000_000,
            fault_reaction_ns: 2_000_000,
            mode_display_delay_ns: 0,
            device_type: 0x0002_0192,
            identity: [0x0000_0F00, 0x402, 1, u32::from(leg.node_id)],
            sdo_aborts: Vec::new(),
        }
    }

    /// The same drive with one object answered by `code`.
    #[must_use]
    pub fn with_sdo_abort(mut self, index: u16, subindex: Option<u8>, code: SdoAbortCode) -> Self {
        self.sdo_aborts.push(SdoAbortRule {
            index,
            subindex,
            code,
        });
        self
    }
}

/// A fault given to a drive, at once or at a scheduled time.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DriveInjection {
    /// A drive fault: EMCY with `code`, then Fault reaction active → Fault.
    Fault {
        /// Emergency error code (e.g. 0x3220 DC-link under-voltage).
        code: u16,
    },
    /// A fault whose cause stays: fault resets have no effect until [`DriveInjection::ClearFault`].
    PersistentFault {
        /// Emergency error code.
        code: u16,
    },
    /// The cause of a [`DriveInjection::PersistentFault`] is gone; a reset now works.
    ClearFault,
    /// The drive stops sending anything (heartbeat, TPDO, EMCY, SDO): a dead node.
    Silent,
    /// The drive sends again.
    Resume,
    /// The next `count` RPDOs are lost inside the drive.
    DropRpdos {
        /// How many.
        count: u32,
    },
    /// The encoder reading jumps by `counts`.
    EncoderJump {
        /// Jump, counts.
        counts: i32,
    },
    /// Power cycle: reset node, boot-up after the boot delay.
    PowerCycle,
}

/// A breach of the CiA 402 rules by the master, recorded by the strict fake.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Violation {
    /// An RPDO target different from the position actual while the drive was not in
    /// Operation enabled (enabling would jump).
    TargetBeforeEnabled {
        /// When.
        at: RigTime,
        /// State of the drive.
        state: PowerState,
        /// Target received, counts.
        target: i32,
        /// Position actual at the previous SYNC, counts.
        position: i32,
    },
    /// Operation enabled was entered with a target away from the position.
    JumpOnEnable {
        /// When.
        at: RigTime,
        /// Target, counts.
        target: i32,
        /// Position, counts.
        position: i32,
    },
    /// Operation enabled without CSP selected in 0x6060.
    EnableWithoutCsp {
        /// When.
        at: RigTime,
        /// 0x6060 at the time.
        mode: i8,
    },
    /// A PDO was sent to the drive while it was not NMT operational.
    PdoWhileNotOperational {
        /// When.
        at: RigTime,
        /// The PDO's identifier.
        cob_id: u16,
    },
    /// An RPDO shorter than its mapping (EMCY 0x8210 was sent).
    RpdoTooShort {
        /// When.
        at: RigTime,
        /// Bytes received.
        len: u8,
        /// Bytes mapped.
        expected: u8,
    },
}
