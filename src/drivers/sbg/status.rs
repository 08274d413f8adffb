//! Bit fields of the sbgECom logs (doc section 7), as `Copy` newtypes over the raw word.
//!
//! The raw value is kept (`.0`, public) so nothing is lost on re-encoding; the accessors name
//! the bits the rig reads. Pure, allocation-free.

use serde::Serialize;

/// SOLUTION_MODE (bits 0-3 of [`SolutionStatus`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum SolutionMode {
    /// 0: the Kalman filter is not initialised; data invalid.
    Uninitialized,
    /// 1: roll and pitch only; heading and navigation drift.
    VerticalGyro,
    /// 2: full attitude; navigation drifts.
    Ahrs,
    /// 3: velocity-aided navigation (deprecated by SBG).
    NavVelocity,
    /// 4: nominal INS with position aiding.
    NavPosition,
    /// 5..15: not defined by SBG; the raw value is kept.
    Unknown(u8),
}

impl SolutionMode {
    /// Decodes the 4-bit mode field value.
    pub fn from_raw(raw: u8) -> Self {
        match raw {
            0 => Self::Uninitialized,
            1 => Self::VerticalGyro,
            2 => Self::Ahrs,
            3 => Self::NavVelocity,
            4 => Self::NavPosition,
            other => Self::Unknown(other),
        }
    }

    /// The 4-bit value on the wire.
    pub fn raw(self) -> u8 {
        match self {
            Self::Uninitialized => 0,
            Self::VerticalGyro => 1,
            Self::Ahrs => 2,
            Self::NavVelocity => 3,
            Self::NavPosition => 4,
            Self::Unknown(v) => v,
        }
    }
}

/// Tests bit `n` of a word.
#[inline]
fn bit(word: u32, n: u32) -> bool {
    word >> n & 1 != 0
}

/// SOLUTION_STATUS (u32) of EKF_EULER, EKF_QUAT and EKF_NAV (doc 7.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct SolutionStatus(pub u32);

impl SolutionStatus {
    /// Bit 4, ATTITUDE_VALID.
    pub const ATTITUDE_VALID: u32 = 1 << 4;
    /// Bit 5, HEADING_VALID.
    pub const HEADING_VALID: u32 = 1 << 5;
    /// Bit 6, VELOCITY_VALID.
    pub const VELOCITY_VALID: u32 = 1 << 6;
    /// Bit 7, POSITION_VALID.
    pub const POSITION_VALID: u32 = 1 << 7;

    /// Builds a status word from a mode and the other bits (mode bits of `flags` are replaced).
    pub fn from_mode_and_flags(mode: SolutionMode, flags: u32) -> Self {
        Self(flags & !0xF | u32::from(mode.raw() & 0xF))
    }

    /// SOLUTION_MODE, bits 0-3.
    pub fn mode(self) -> SolutionMode {
        SolutionMode::from_raw((self.0 & 0xF) as u8)
    }
    /// Bit 4: roll/pitch error below the configured threshold (default 0.5°).
    pub fn attitude_valid(self) -> bool {
        bit(self.0, 4)
    }
    /// Bit 5: heading error below threshold (default 1°).
    pub fn heading_valid(self) -> bool {
        bit(self.0, 5)
    }
    /// Bit 6: velocity error below threshold (default 1.5 m/s).
    pub fn velocity_valid(self) -> bool {
        bit(self.0, 6)
    }
    /// Bit 7: position error below threshold (default 10 m).
    pub fn position_valid(self) -> bool {
        bit(self.0, 7)
    }
    /// Bit 8: vertical reference (gravity) used.
    pub fn vert_ref_used(self) -> bool {
        bit(self.0, 8)
    }
    /// Bit 9: magnetometer used.
    pub fn mag_ref_used(self) -> bool {
        bit(self.0, 9)
    }
    /// Bit 10: GNSS 1 velocity used.
    pub fn gps1_vel_used(self) -> bool {
        bit(self.0, 10)
    }
    /// Bit 11: GNSS 1 position used.
    pub fn gps1_pos_used(self) -> bool {
        bit(self.0, 11)
    }
    /// Bit 13: GNSS 1 dual-antenna true heading used (the Ellipse-D's heading source).
    pub fn gps1_hdt_used(self) -> bool {
        bit(self.0, 13)
    }
    /// Bit 27: sensor alignment and residual errors converged.
    pub fn align_valid(self) -> bool {
        bit(self.0, 27)
    }

    /// The rig rule (doc 7.1): roll may be used only when SOLUTION_MODE ≥ 1 and
    /// ATTITUDE_VALID is set. The comparison is on the raw mode value, as the rule is
    /// written, so modes SBG has not defined (5..15) pass when the attitude bit is set.
    pub fn roll_usable(self) -> bool {
        self.0 & 0xF >= 1 && self.attitude_valid()
    }
}

/// IMU_STATUS (u16) of IMU_DATA and IMU_SHORT (doc 7.2). A healthy ELLIPSE reports 0x03FF.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct ImuStatus(pub u16);

impl ImuStatus {
    /// Bit 10: IMU_SHORT gyro values use the high scale (value / 12 304 174 rad/s).
    pub const GYROS_USE_HIGH_SCALE: u16 = 1 << 10;
    /// Bits 0-9 all set: every built-in test passed and the sensors are in range.
    pub const ALL_OK: u16 = 0x03FF;

    /// Bit 0: communication with the IMU is fine.
    pub fn com_ok(self) -> bool {
        bit(self.0.into(), 0)
    }
    /// Bit 1: IMU built-in test (calibration, CPU) passed.
    pub fn status_ok(self) -> bool {
        bit(self.0.into(), 1)
    }
    /// Bits 2-4: accelerometer X/Y/Z built-in tests passed (`axis` 0, 1, 2).
    pub fn accel_ok(self, axis: usize) -> bool {
        axis < 3 && bit(self.0.into(), 2 + axis as u32)
    }
    /// Bits 5-7: gyroscope X/Y/Z built-in tests passed (`axis` 0, 1, 2).
    pub fn gyro_ok(self, axis: usize) -> bool {
        axis < 3 && bit(self.0.into(), 5 + axis as u32)
    }
    /// Bit 8: accelerometers within their range.
    pub fn accels_in_range(self) -> bool {
        bit(self.0.into(), 8)
    }
    /// Bit 9: gyroscopes within their range.
    pub fn gyros_in_range(self) -> bool {
        bit(self.0.into(), 9)
    }
    /// Bit 10: IMU_SHORT gyro high scale in use (protocol 5.1+).
    pub fn gyros_use_high_scale(self) -> bool {
        bit(self.0.into(), 10)
    }
    /// Bits 0-9 all set.
    pub fn all_ok(self) -> bool {
        self.0 & Self::ALL_OK == Self::ALL_OK
    }
}

/// SHIP_MOTION STATUS (u16, doc 7.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct ShipMotionStatus(pub u16);

impl ShipMotionStatus {
    /// Bit 0, HEAVE_VALID.
    pub const HEAVE_VALID: u16 = 1;

    /// Bit 0: the heave filter has converged.
    pub fn heave_valid(self) -> bool {
        bit(self.0.into(), 0)
    }
    /// Bit 1: heave velocity aided (compensated for transient accelerations).
    pub fn heave_vel_aided(self) -> bool {
        bit(self.0.into(), 1)
    }
    /// Bit 2: surge and sway are included in the log.
    pub fn surge_sway_included(self) -> bool {
        bit(self.0.into(), 2)
    }
    /// Bit 3: the heave period is included.
    pub fn period_included(self) -> bool {
        bit(self.0.into(), 3)
    }
    /// Bit 4: the heave period is valid.
    pub fn period_valid(self) -> bool {
        bit(self.0.into(), 4)
    }
    /// Bit 5: swell mode (protocol 1.10+).
    pub fn swell_mode(self) -> bool {
        bit(self.0.into(), 5)
    }
}

/// STATUS GENERAL_STATUS (u16, doc 7.4). All seven bits set = 0x007F.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct GeneralStatus(pub u16);

impl GeneralStatus {
    /// Bit 0: main power OK.
    pub fn main_power_ok(self) -> bool {
        bit(self.0.into(), 0)
    }
    /// Bit 1: IMU power OK.
    pub fn imu_power_ok(self) -> bool {
        bit(self.0.into(), 1)
    }
    /// Bit 2: GNSS power OK.
    pub fn gps_power_ok(self) -> bool {
        bit(self.0.into(), 2)
    }
    /// Bit 3: settings loaded correctly.
    pub fn settings_ok(self) -> bool {
        bit(self.0.into(), 3)
    }
    /// Bit 4: temperature within the specified range.
    pub fn temperature_ok(self) -> bool {
        bit(self.0.into(), 4)
    }
    /// Bit 5: data logger OK.
    pub fn datalogger_ok(self) -> bool {
        bit(self.0.into(), 5)
    }
    /// Bit 6: CPU OK.
    pub fn cpu_ok(self) -> bool {
        bit(self.0.into(), 6)
    }
    /// The bits the rig cares about (doc 7.4): main and IMU power, settings, temperature,
    /// CPU. GNSS power and data logger are deliberately not required.
    pub fn healthy(self) -> bool {
        self.main_power_ok()
            && self.imu_power_ok()
            && self.settings_ok()
            && self.temperature_ok()
            && self.cpu_ok()
    }
}

/// CAN bus state, bits 28-30 of [`ComStatus`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum CanBusState {
    /// 0: bus off / not used.
    Off,
    /// 1: transmit or receive error.
    TxRxError,
    /// 2: OK.
    Ok,
    /// 3: general error.
    Error,
    /// 4..7: not defined by SBG.
    Unknown(u8),
}

/// STATUS COM_STATUS (u32, doc 7.4). Ports are numbered 0 = A .. 4 = E.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct ComStatus(pub u32);

impl ComStatus {
    /// Bits 0-4: port A..E valid (`port` 0..=4).
    pub fn port_valid(self, port: usize) -> bool {
        port < 5 && bit(self.0, port as u32)
    }
    /// Bits 5, 7, 9, 11, 13: port A..E receive OK (0 = saturation or error).
    pub fn port_rx_ok(self, port: usize) -> bool {
        port < 5 && bit(self.0, 5 + 2 * port as u32)
    }
    /// Bits 6, 8, 10, 12, 14: port A..E transmit OK. Port A TX clear means the device is
    /// dropping output because the configured logs exceed the baud rate.
    pub fn port_tx_ok(self, port: usize) -> bool {
        port < 5 && bit(self.0, 6 + 2 * port as u32)
    }
    /// Bit 6: PORTA_TX_OK, the bit to watch on the rig's link.
    pub fn porta_tx_ok(self) -> bool {
        self.port_tx_ok(0)
    }
    /// Bits 15-19: Ethernet interface 0..4 valid.
    pub fn eth_valid(self, iface: usize) -> bool {
        iface < 5 && bit(self.0, 15 + iface as u32)
    }
    /// Bit 25: CAN interface valid.
    pub fn can_valid(self) -> bool {
        bit(self.0, 25)
    }
    /// Bit 26: CAN receive OK.
    pub fn can_rx_ok(self) -> bool {
        bit(self.0, 26)
    }
    /// Bit 27: CAN transmit OK.
    pub fn can_tx_ok(self) -> bool {
        bit(self.0, 27)
    }
    /// Bits 28-30: CAN bus state.
    pub fn can_bus_state(self) -> CanBusState {
        match (self.0 >> 28 & 0x7) as u8 {
            0 => CanBusState::Off,
            1 => CanBusState::TxRxError,
            2 => CanBusState::Ok,
            3 => CanBusState::Error,
            other => CanBusState::Unknown(other),
        }
    }
}

/// STATUS COM_STATUS_2 (u16, protocol 4.0+; reserved before).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct ComStatus2(pub u16);

impl ComStatus2 {
    /// Bits 0, 2, 4, 6, 8: Ethernet interface 0..4 receive OK.
    pub fn eth_rx_ok(self, iface: usize) -> bool {
        iface < 5 && bit(self.0.into(), 2 * iface as u32)
    }
    /// Bits 1, 3, 5, 7, 9: Ethernet interface 0..4 transmit OK.
    pub fn eth_tx_ok(self, iface: usize) -> bool {
        iface < 5 && bit(self.0.into(), 1 + 2 * iface as u32)
    }
}

/// Aiding sources of [`AidingStatus`] ("received", not necessarily "used").
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AidingSource {
    /// Bit 0.
    Gps1Pos,
    /// Bit 1.
    Gps1Vel,
    /// Bit 2.
    Gps1Hdt,
    /// Bit 3.
    Gps1Utc,
    /// Bit 4.
    Gps2Pos,
    /// Bit 5.
    Gps2Vel,
    /// Bit 6.
    Gps2Hdt,
    /// Bit 7.
    Gps2Utc,
    /// Bit 8.
    Mag,
    /// Bit 9.
    Odo,
    /// Bit 10.
    Dvl,
    /// Bit 11.
    Usbl,
    /// Bit 12.
    Depth,
    /// Bit 13.
    AirData,
}

/// STATUS AIDING_STATUS (u32, doc 7.4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct AidingStatus(pub u32);

impl AidingStatus {
    /// Whether data from `source` has been received recently.
    pub fn received(self, source: AidingSource) -> bool {
        bit(self.0, source as u32)
    }
}

/// CLOCK_STATE of [`UtcTimeStatus`] (bits 1-4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum ClockState {
    /// 0: error.
    Error,
    /// 1: free running.
    FreeRunning,
    /// 2: being disciplined to the PPS.
    Steering,
    /// 3: valid, disciplined.
    Valid,
    /// Not defined by SBG.
    Unknown(u8),
}

/// UTC_STATUS of [`UtcTimeStatus`] (bits 6-9).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum UtcStatus {
    /// 0: UTC invalid.
    Invalid,
    /// 1: no leap-second information yet.
    NoLeapSec,
    /// 2: initialised and valid.
    Initialized,
    /// Not defined by SBG.
    Unknown(u8),
}

/// UTC_TIME TIME_STATUS (u16, doc 7.5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct UtcTimeStatus(pub u16);

impl UtcTimeStatus {
    /// Bit 0: a PPS clock input has been seen.
    pub fn has_clock_input(self) -> bool {
        bit(self.0.into(), 0)
    }
    /// Bits 1-4: internal clock state.
    pub fn clock_state(self) -> ClockState {
        match (self.0 >> 1 & 0xF) as u8 {
            0 => ClockState::Error,
            1 => ClockState::FreeRunning,
            2 => ClockState::Steering,
            3 => ClockState::Valid,
            other => ClockState::Unknown(other),
        }
    }
    /// Bit 5: UTC aligned with the PPS.
    pub fn utc_is_accurate(self) -> bool {
        bit(self.0.into(), 5)
    }
    /// Bits 6-9: UTC status.
    pub fn utc_status(self) -> UtcStatus {
        match (self.0 >> 6 & 0xF) as u8 {
            0 => UtcStatus::Invalid,
            1 => UtcStatus::NoLeapSec,
            2 => UtcStatus::Initialized,
            other => UtcStatus::Unknown(other),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn worked_example_solution_status() {
        // 0x00002D34 from the doc's worked EKF_EULER frame.
        let s = SolutionStatus(0x0000_2D34);
        assert_eq!(s.mode(), SolutionMode::NavPosition);
        assert!(s.attitude_valid() && s.heading_valid());
        assert!(!s.velocity_valid() && !s.position_valid());
        assert!(s.vert_ref_used() && !s.mag_ref_used());
        assert!(s.gps1_vel_used() && s.gps1_pos_used() && s.gps1_hdt_used());
        assert!(s.roll_usable());
    }

    #[test]
    fn roll_rule_needs_mode_and_attitude_bit() {
        assert!(
            !SolutionStatus(0x10).roll_usable(),
            "mode 0 with attitude bit"
        );
        assert!(
            !SolutionStatus(0x04).roll_usable(),
            "mode 4 without attitude bit"
        );
        assert!(SolutionStatus(0x11).roll_usable());
        assert_eq!(SolutionStatus(0x1F).mode(), SolutionMode::Unknown(15));
        for raw in 0..16 {
            assert_eq!(SolutionMode::from_raw(raw).raw(), raw);
        }
        let s = SolutionStatus::from_mode_and_flags(SolutionMode::Ahrs, 0xFFFF_FFF0 | 7);
        assert_eq!(s.mode(), SolutionMode::Ahrs);
        assert_eq!(s.0 >> 4, 0x0FFF_FFFF);
    }

    #[test]
    fn imu_ship_general_com_utc_bits() {
        let imu = ImuStatus(0x03FF);
        assert!(imu.all_ok() && imu.com_ok() && imu.accel_ok(2) && imu.gyro_ok(0));
        assert!(!imu.accel_ok(3) && !imu.gyros_use_high_scale());
        assert!(!ImuStatus(0x03FE).all_ok());
        assert!(ImuStatus(0x0400).gyros_use_high_scale());

        let sm = ShipMotionStatus(0b10_0001);
        assert!(sm.heave_valid() && sm.swell_mode() && !sm.heave_vel_aided());

        assert!(GeneralStatus(0x007F).healthy());
        assert!(
            GeneralStatus(0x007B).healthy(),
            "GNSS power is not required"
        );
        assert!(!GeneralStatus(0x006F).healthy(), "temperature bit cleared");

        let com = ComStatus(1 | 1 << 5 | 1 << 6 | 1 << 14 | 2 << 28);
        assert!(com.port_valid(0) && com.port_rx_ok(0) && com.porta_tx_ok());
        assert!(com.port_tx_ok(4) && !com.port_rx_ok(4) && !com.port_valid(5));
        assert_eq!(com.can_bus_state(), CanBusState::Ok);
        assert!(!ComStatus(1 | 1 << 5).porta_tx_ok());

        assert!(AidingStatus(1 << 13).received(AidingSource::AirData));
        assert!(!AidingStatus(1 << 13).received(AidingSource::Depth));

        let utc = UtcTimeStatus(1 | 3 << 1 | 1 << 5 | 2 << 6);
        assert!(utc.has_clock_input() && utc.utc_is_accurate());
        assert_eq!(utc.clock_state(), ClockState::Valid);
        assert_eq!(utc.utc_status(), UtcStatus::Initialized);
        assert!(ComStatus2(0b10).eth_tx_ok(0) && !ComStatus2(0b10).eth_rx_ok(0));
    }
}
