//! The faults a [`super::MockRig`] can be given, through one API for the CAN side and the
//! two serial sensors. `src/mock/FAULTS.md` lists what the driver layer reports for each.

use crate::config::LEGS;
use crate::mock::drive::DriveInjection;

/// A controller on the mock CAN bus.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CanNode {
    /// The daemon's endpoint (the one [`super::MockRig::take_can_endpoint`] hands out).
    Master,
    /// The drive of a leg (0-based).
    Drive(usize),
}

/// A fault, switched now ([`super::MockRig::inject`]) or at a time of the injected clock
/// ([`super::MockRig::schedule`]). Legs are 0-based. Switches with a `bool` or an `Option`
/// turn the fault on (`true`/`Some`) and off again.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MockFault {
    /// The drive faults: EMCY with `code` (e.g. 0x3220 DC-link under-voltage), Fault
    /// reaction active, then Fault. A fault reset clears it.
    DriveFault {
        /// Leg.
        leg: usize,
        /// Emergency error code.
        code: u16,
    },
    /// The drive goes silent: no heartbeat, TPDO, EMCY or SDO answer (a dead node).
    DriveSilent {
        /// Leg.
        leg: usize,
    },
    /// A silent drive talks again.
    DriveResume {
        /// Leg.
        leg: usize,
    },
    /// Any other drive injection (persistent fault, dropped RPDOs, encoder jump, power
    /// cycle …).
    Drive {
        /// Leg.
        leg: usize,
        /// What happens to the drive.
        injection: DriveInjection,
    },
    /// A CAN controller goes bus-off: its queues are lost, it sends and receives nothing.
    CanBusOff {
        /// Which controller.
        node: CanNode,
    },
    /// A bus-off controller recovers.
    CanBusRecover {
        /// Which controller.
        node: CanNode,
    },
    /// The IMU's USB adapter is unplugged: the pseudo-terminal closes, its device node and
    /// the stable link disappear.
    ImuUnplug,
    /// The IMU is plugged in again (a new pseudo-terminal behind the same link).
    ImuReplug,
    /// Random bytes between frames: before each frame, with `probability`, a burst of
    /// 1..=`max_len` bytes (probability 0 switches it off).
    ImuGarbage {
        /// Chance per frame.
        probability: f64,
        /// Longest burst, bytes.
        max_len: usize,
    },
    /// Frames with a flipped payload bit (refused by their CRC) at `probability` per frame
    /// (0 switches it off).
    ImuCrcErrors {
        /// Chance per frame.
        probability: f64,
    },
    /// EKF_EULER without ATTITUDE_VALID (`true`) or valid again (`false`).
    ImuInvalidAttitude(bool),
    /// Every IMU value frozen (`true`) while time stamps go on, or released (`false`).
    ImuStuck(bool),
    /// The DAQ stops answering (`true`): every poll times out; or answers again.
    DaqTimeout(bool),
    /// The DAQ answers every read with this Modbus exception code (`Some`, e.g. 0x04
    /// SERVER DEVICE FAILURE), or with data again (`None`).
    DaqException(Option<u8>),
    /// The LVDT value frozen (`true`) while the DAQ keeps answering, or released.
    LvdtStuck(bool),
}

impl MockFault {
    /// A short stable name of the fault (the `kind` of the API's `inject_fault`, e.g.
    /// `drive_fault`, `can_bus_off`, `imu_stuck`), for logs and recordings. Switches carry
    /// one name for on and off, as on the wire.
    pub const fn name(&self) -> &'static str {
        match self {
            Self::DriveFault { .. } => "drive_fault",
            Self::DriveSilent { .. } => "drive_silent",
            Self::DriveResume { .. } => "drive_resume",
            Self::Drive { injection, .. } => match injection {
                DriveInjection::Fault { .. } => "drive_fault",
                DriveInjection::PersistentFault { .. } => "drive_persistent_fault",
                DriveInjection::ClearFault => "drive_clear_fault",
                DriveInjection::Silent => "drive_silent",
                DriveInjection::Resume => "drive_resume",
                DriveInjection::DropRpdos { .. } => "drive_drop_rpdos",
                DriveInjection::EncoderJump { .. } => "drive_encoder_jump",
                DriveInjection::PowerCycle => "drive_power_cycle",
            },
            Self::CanBusOff { .. } => "can_bus_off",
            Self::CanBusRecover { .. } => "can_bus_recover",
            Self::ImuUnplug => "imu_unplug",
            Self::ImuReplug => "imu_replug",
            Self::ImuGarbage { .. } => "imu_garbage",
            Self::ImuCrcErrors { .. } => "imu_crc_errors",
            Self::ImuInvalidAttitude(_) => "imu_invalid_attitude",
            Self::ImuStuck(_) => "imu_stuck",
            Self::DaqTimeout(_) => "daq_timeout",
            Self::DaqException(_) => "daq_exception",
            Self::LvdtStuck(_) => "lvdt_stuck",
        }
    }

    /// The leg the fault names, if any.
    pub fn leg(&self) -> Option<usize> {
        match *self {
            Self::DriveFault { leg, .. }
            | Self::DriveSilent { leg }
            | Self::DriveResume { leg }
            | Self::Drive { leg, .. }
            | Self::CanBusOff {
                node: CanNode::Drive(leg),
            }
            | Self::CanBusRecover {
                node: CanNode::Drive(leg),
            } => Some(leg),
            _ => None,
        }
    }

    /// True for faults of the IMU emulator.
    pub fn is_imu(&self) -> bool {
        matches!(
            self,
            Self::ImuUnplug
                | Self::ImuReplug
                | Self::ImuGarbage { .. }
                | Self::ImuCrcErrors { .. }
                | Self::ImuInvalidAttitude(_)
                | Self::ImuStuck(_)
        )
    }

    /// True for faults of the DAQ emulator.
    pub fn is_daq(&self) -> bool {
        matches!(
            self,
            Self::DaqTimeout(_) | Self::DaqException(_) | Self::LvdtStuck(_)
        )
    }

    /// Checks the fault's own values (leg range, probabilities).
    pub(super) fn check(&self) -> Result<(), super::MockRigError> {
        if let Some(leg) = self.leg()
            && leg >= LEGS
        {
            return Err(super::MockRigError::NoSuchLeg { leg });
        }
        let p = match *self {
            Self::ImuGarbage { probability, .. } | Self::ImuCrcErrors { probability } => {
                probability
            }
            _ => 0.0,
        };
        if !(p.is_finite() && (0.0..=1.0).contains(&p)) {
            return Err(super::MockRigError::InvalidOption {
                name: "probability",
                value: p,
                reason: "must be within 0..=1",
            });
        }
        Ok(())
    }
}
