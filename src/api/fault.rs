//! The wire form of a mock-rig fault (`inject_fault`, mock backend only): one JSON object
//! tagged by `kind` for every [`MockFault`] of `src/mock/FAULTS.md`. Legs are numbered 1..6
//! here, as everywhere on the operator side; [`FaultRequest::to_mock`] gives the mock rig's
//! 0-based form.

use serde::{Deserialize, Serialize};

use crate::config::LEGS;
use crate::mock::drive::DriveInjection;
use crate::mock::{CanNode, MockFault};

/// A fault for the mock rig. On the wire `{"kind": "...", ...fields}`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum FaultRequest {
    /// The drive of `leg` faults with emergency `code` (e.g. 12832 = 0x3220 DC-link
    /// under-voltage); a fault reset clears it.
    DriveFault {
        /// Leg 1..6.
        leg: u8,
        /// CiA 301 emergency error code.
        code: u16,
    },
    /// A fault whose cause stays until `drive_clear_fault`: resets have no effect.
    DrivePersistentFault {
        /// Leg 1..6.
        leg: u8,
        /// Emergency error code.
        code: u16,
    },
    /// The cause of a persistent fault is gone; a reset now works.
    DriveClearFault {
        /// Leg 1..6.
        leg: u8,
    },
    /// The drive sends nothing any more (heartbeat, TPDO, EMCY, SDO).
    DriveSilent {
        /// Leg 1..6.
        leg: u8,
    },
    /// A silent drive talks again.
    DriveResume {
        /// Leg 1..6.
        leg: u8,
    },
    /// The drive loses its next `count` RPDOs.
    DriveDropRpdos {
        /// Leg 1..6.
        leg: u8,
        /// How many.
        count: u32,
    },
    /// The drive's encoder reading jumps by `counts`.
    DriveEncoderJump {
        /// Leg 1..6.
        leg: u8,
        /// Jump, encoder counts.
        counts: i32,
    },
    /// The drive power-cycles (reset, boot-up after its boot delay).
    DrivePowerCycle {
        /// Leg 1..6.
        leg: u8,
    },
    /// A CAN controller goes bus-off: the daemon's own (no `leg`) or a drive's.
    CanBusOff {
        /// Leg 1..6 of the drive; absent for the daemon's controller.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        leg: Option<u8>,
    },
    /// A bus-off controller recovers.
    CanBusRecover {
        /// Leg 1..6 of the drive; absent for the daemon's controller.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        leg: Option<u8>,
    },
    /// The IMU's USB adapter is unplugged.
    ImuUnplug {},
    /// The IMU is plugged in again.
    ImuReplug {},
    /// Random bursts of 1..=`max_len` bytes before frames, at `probability` per frame (0:
    /// off).
    ImuGarbage {
        /// Chance per frame, 0..=1.
        probability: f64,
        /// Longest burst, bytes (≥ 1).
        max_len: usize,
    },
    /// Frames with a flipped payload bit at `probability` per frame (0: off).
    ImuCrcErrors {
        /// Chance per frame, 0..=1.
        probability: f64,
    },
    /// EKF attitude flagged invalid (`on`) or valid again.
    ImuInvalidAttitude {
        /// On or off.
        on: bool,
    },
    /// Every IMU value frozen (`on`) while time stamps go on, or released.
    ImuStuck {
        /// On or off.
        on: bool,
    },
    /// The DAQ stops answering (`on`), or answers again.
    DaqTimeout {
        /// On or off.
        on: bool,
    },
    /// The DAQ answers every read with Modbus exception `code` (e.g. 4, SERVER DEVICE
    /// FAILURE), or with data again (`code` absent).
    DaqException {
        /// Exception code 1..=255; absent: off.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        code: Option<u8>,
    },
    /// The LVDT value frozen (`on`) while the DAQ keeps answering, or released.
    LvdtStuck {
        /// On or off.
        on: bool,
    },
}

impl FaultRequest {
    /// The `kind` as written on the wire.
    pub fn kind_name(&self) -> &'static str {
        match self {
            Self::DriveFault { .. } => "drive_fault",
            Self::DrivePersistentFault { .. } => "drive_persistent_fault",
            Self::DriveClearFault { .. } => "drive_clear_fault",
            Self::DriveSilent { .. } => "drive_silent",
            Self::DriveResume { .. } => "drive_resume",
            Self::DriveDropRpdos { .. } => "drive_drop_rpdos",
            Self::DriveEncoderJump { .. } => "drive_encoder_jump",
            Self::DrivePowerCycle { .. } => "drive_power_cycle",
            Self::CanBusOff { .. } => "can_bus_off",
            Self::CanBusRecover { .. } => "can_bus_recover",
            Self::ImuUnplug {} => "imu_unplug",
            Self::ImuReplug {} => "imu_replug",
            Self::ImuGarbage { .. } => "imu_garbage",
            Self::ImuCrcErrors { .. } => "imu_crc_errors",
            Self::ImuInvalidAttitude { .. } => "imu_invalid_attitude",
            Self::ImuStuck { .. } => "imu_stuck",
            Self::DaqTimeout { .. } => "daq_timeout",
            Self::DaqException { .. } => "daq_exception",
            Self::LvdtStuck { .. } => "lvdt_stuck",
        }
    }

    /// The leg (1..6) the fault names, if any.
    pub fn leg(&self) -> Option<u8> {
        match *self {
            Self::DriveFault { leg, .. }
            | Self::DrivePersistentFault { leg, .. }
            | Self::DriveClearFault { leg }
            | Self::DriveSilent { leg }
            | Self::DriveResume { leg }
            | Self::DriveDropRpdos { leg, .. }
            | Self::DriveEncoderJump { leg, .. }
            | Self::DrivePowerCycle { leg } => Some(leg),
            Self::CanBusOff { leg } | Self::CanBusRecover { leg } => leg,
            _ => None,
        }
    }

    /// Range checks serde cannot express: leg 1..6, probabilities 0..=1, bursts ≥ 1 byte,
    /// exception codes ≥ 1.
    pub fn check(&self) -> Result<(), String> {
        if let Some(leg) = self.leg()
            && !(1..=LEGS).contains(&usize::from(leg))
        {
            return Err(format!("leg = {leg} must be between 1 and {LEGS}"));
        }
        match *self {
            Self::ImuGarbage { probability, .. } | Self::ImuCrcErrors { probability }
                if !(probability.is_finite() && (0.0..=1.0).contains(&probability)) =>
            {
                Err(format!("probability = {probability} must be within 0..=1"))
            }
            Self::ImuGarbage { max_len: 0, .. } => Err("max_len must be at least 1".into()),
            Self::DaqException { code: Some(0) } => {
                Err("code = 0 is not a Modbus exception code (1..=255)".into())
            }
            _ => Ok(()),
        }
    }

    /// The mock rig's fault (0-based legs). Call after [`FaultRequest::check`]; a leg of 0
    /// saturates to leg index 0 rather than wrapping.
    pub fn to_mock(&self) -> MockFault {
        let ix = |leg: u8| usize::from(leg.saturating_sub(1));
        let node = |leg: Option<u8>| leg.map_or(CanNode::Master, |l| CanNode::Drive(ix(l)));
        let drive = |leg: u8, injection| MockFault::Drive {
            leg: ix(leg),
            injection,
        };
        match *self {
            Self::DriveFault { leg, code } => MockFault::DriveFault { leg: ix(leg), code },
            Self::DrivePersistentFault { leg, code } => {
                drive(leg, DriveInjection::PersistentFault { code })
            }
            Self::DriveClearFault { leg } => drive(leg, DriveInjection::ClearFault),
            Self::DriveSilent { leg } => MockFault::DriveSilent { leg: ix(leg) },
            Self::DriveResume { leg } => MockFault::DriveResume { leg: ix(leg) },
            Self::DriveDropRpdos { leg, count } => drive(leg, DriveInjection::DropRpdos { count }),
            Self::DriveEncoderJump { leg, counts } => {
                drive(leg, DriveInjection::EncoderJump { counts })
            }
            Self::DrivePowerCycle { leg } => drive(leg, DriveInjection::PowerCycle),
            Self::CanBusOff { leg } => MockFault::CanBusOff { node: node(leg) },
            Self::CanBusRecover { leg } => MockFault::CanBusRecover { node: node(leg) },
            Self::ImuUnplug {} => MockFault::ImuUnplug,
            Self::ImuReplug {} => MockFault::ImuReplug,
            Self::ImuGarbage {
                probability,
                max_len,
            } => MockFault::ImuGarbage {
                probability,
                max_len,
            },
            Self::ImuCrcErrors { probability } => MockFault::ImuCrcErrors { probability },
            Self::ImuInvalidAttitude { on } => MockFault::ImuInvalidAttitude(on),
            Self::ImuStuck { on } => MockFault::ImuStuck(on),
            Self::DaqTimeout { on } => MockFault::DaqTimeout(on),
            Self::DaqException { code } => MockFault::DaqException(code),
            Self::LvdtStuck { on } => MockFault::LvdtStuck(on),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(json: &str) -> Result<FaultRequest, String> {
        let f: FaultRequest = serde_json::from_str(json).map_err(|e| e.to_string())?;
        f.check()?;
        Ok(f)
    }

    #[test]
    fn wire_legs_are_one_based_and_map_to_the_mock_rigs_zero_based_legs() {
        let f = parse(r#"{"kind":"drive_fault","leg":3,"code":12832}"#).unwrap();
        assert_eq!(
            f.to_mock(),
            MockFault::DriveFault {
                leg: 2,
                code: 0x3220
            }
        );
        let off = parse(r#"{"kind":"can_bus_off"}"#).unwrap();
        assert_eq!(
            off.to_mock(),
            MockFault::CanBusOff {
                node: CanNode::Master
            }
        );
        let drive_off = parse(r#"{"kind":"can_bus_off","leg":6}"#).unwrap();
        assert_eq!(
            drive_off.to_mock(),
            MockFault::CanBusOff {
                node: CanNode::Drive(5)
            }
        );
        let jump = parse(r#"{"kind":"drive_encoder_jump","leg":1,"counts":-500}"#).unwrap();
        assert_eq!(
            jump.to_mock(),
            MockFault::Drive {
                leg: 0,
                injection: DriveInjection::EncoderJump { counts: -500 }
            }
        );
        assert_eq!(
            parse(r#"{"kind":"daq_exception","code":4}"#)
                .unwrap()
                .to_mock(),
            MockFault::DaqException(Some(4))
        );
        assert_eq!(
            parse(r#"{"kind":"daq_exception"}"#).unwrap().to_mock(),
            MockFault::DaqException(None)
        );
        assert_eq!(
            parse(r#"{"kind":"imu_unplug"}"#).unwrap().to_mock(),
            MockFault::ImuUnplug
        );
    }

    #[test]
    fn bad_values_are_refused_with_the_field() {
        for (json, needle) in [
            (r#"{"kind":"drive_silent","leg":0}"#, "leg = 0"),
            (r#"{"kind":"drive_silent","leg":7}"#, "leg = 7"),
            (r#"{"kind":"can_bus_off","leg":9}"#, "leg = 9"),
            (
                r#"{"kind":"imu_crc_errors","probability":1.5}"#,
                "probability",
            ),
            (
                r#"{"kind":"imu_garbage","probability":0.1,"max_len":0}"#,
                "max_len",
            ),
            (r#"{"kind":"daq_exception","code":0}"#, "code = 0"),
            (r#"{"kind":"imu_unplug","leg":1}"#, "unknown field"),
            (r#"{"kind":"drive_fault","leg":1}"#, "missing field `code`"),
            (r#"{"kind":"meteor_strike"}"#, "unknown variant"),
        ] {
            let e = parse(json).unwrap_err();
            assert!(e.contains(needle), "{json}: {e}");
        }
    }

    #[test]
    fn every_kind_round_trips_and_names_itself() {
        let all = [
            FaultRequest::DriveFault { leg: 1, code: 1 },
            FaultRequest::DrivePersistentFault { leg: 2, code: 2 },
            FaultRequest::DriveClearFault { leg: 2 },
            FaultRequest::DriveSilent { leg: 3 },
            FaultRequest::DriveResume { leg: 3 },
            FaultRequest::DriveDropRpdos { leg: 4, count: 5 },
            FaultRequest::DriveEncoderJump { leg: 5, counts: 9 },
            FaultRequest::DrivePowerCycle { leg: 6 },
            FaultRequest::CanBusOff { leg: None },
            FaultRequest::CanBusRecover { leg: Some(2) },
            FaultRequest::ImuUnplug {},
            FaultRequest::ImuReplug {},
            FaultRequest::ImuGarbage {
                probability: 0.25,
                max_len: 8,
            },
            FaultRequest::ImuCrcErrors { probability: 0.5 },
            FaultRequest::ImuInvalidAttitude { on: true },
            FaultRequest::ImuStuck { on: false },
            FaultRequest::DaqTimeout { on: true },
            FaultRequest::DaqException { code: Some(4) },
            FaultRequest::LvdtStuck { on: true },
        ];
        for f in all {
            let json = serde_json::to_value(f).unwrap();
            assert_eq!(json["kind"], f.kind_name(), "{json}");
            let back: FaultRequest = serde_json::from_value(json).unwrap();
            assert_eq!(back, f);
            assert!(f.check().is_ok(), "{f:?}");
        }
    }
}
