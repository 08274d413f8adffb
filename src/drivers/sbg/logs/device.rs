//! STATUS (id 1) and UTC_TIME (id 2) payloads.

use super::{LogError, LogKind, check_len, opt_f32_at, u8_at, u16_at, u32_at};
use crate::drivers::sbg::status::{
    AidingStatus, ComStatus, ComStatus2, GeneralStatus, UtcTimeStatus,
};

/// STATUS (doc 6.1): device health. 22 bytes before protocol 1.7, 26 on firmware 2.x, 27 on
/// firmware 3.x. The reserved words at offsets 16 and 20 are not kept (encoded as zero).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Status {
    /// Device time, µs since power-up (wraps at 2³²).
    pub time_stamp_us: u32,
    /// GENERAL_STATUS: power, settings, temperature, CPU.
    pub general: GeneralStatus,
    /// COM_STATUS_2: Ethernet rx/tx bits (protocol 4.0+; reserved before).
    pub com_2: ComStatus2,
    /// COM_STATUS: serial ports, Ethernet, CAN.
    pub com: ComStatus,
    /// AIDING_STATUS: aiding data received.
    pub aiding: AidingStatus,
    /// Seconds since power-on; 0 when absent (payload < 26).
    pub up_time_s: u32,
    /// CPU usage in %; [`Status::CPU_USAGE_UNKNOWN`] (0xFF) when not available or absent
    /// (payload < 27).
    pub cpu_usage_percent: u8,
}

impl Status {
    /// Minimum payload (protocol < 1.7).
    pub const MIN_LEN: usize = 22;
    /// Payload with UP_TIME (firmware 2.x).
    pub const UP_TIME_LEN: usize = 26;
    /// Payload with CPU_USAGE (firmware 3.x).
    pub const FULL_LEN: usize = 27;
    /// CPU_USAGE value meaning "not available"; also the default when absent.
    pub const CPU_USAGE_UNKNOWN: u8 = 0xFF;

    /// Decodes a STATUS payload.
    pub fn decode(payload: &[u8]) -> Result<Self, LogError> {
        check_len(LogKind::Status, payload)?;
        Ok(Self::parse(payload))
    }

    pub(super) fn parse(p: &[u8]) -> Self {
        // Each optional field is tested on its own, as in the reference parser.
        Self {
            time_stamp_us: u32_at(p, 0),
            general: GeneralStatus(u16_at(p, 4)),
            com_2: ComStatus2(u16_at(p, 6)),
            com: ComStatus(u32_at(p, 8)),
            aiding: AidingStatus(u32_at(p, 12)),
            up_time_s: if p.len() >= 26 { u32_at(p, 22) } else { 0 },
            cpu_usage_percent: if p.len() >= 27 {
                u8_at(p, 26)
            } else {
                Self::CPU_USAGE_UNKNOWN
            },
        }
    }

    /// CPU usage in %, if the device reports it.
    pub fn cpu_usage(&self) -> Option<u8> {
        (self.cpu_usage_percent != Self::CPU_USAGE_UNKNOWN).then_some(self.cpu_usage_percent)
    }
}

/// UTC_TIME (doc 6.2): pairs a device time stamp with UTC and GPS time of week. 21 bytes on
/// firmware 2.x, 33 with the clock-quality group (protocol 4.0+).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UtcTime {
    /// Device time, µs since power-up (wraps at 2³²).
    pub time_stamp_us: u32,
    /// TIME_STATUS: clock and UTC state.
    pub status: UtcTimeStatus,
    /// Year.
    pub year: u16,
    /// Month, 1..12.
    pub month: u8,
    /// Day of month, 1..31.
    pub day: u8,
    /// Hour, 0..23.
    pub hour: u8,
    /// Minute, 0..59.
    pub minute: u8,
    /// Second, 0..60 (60 only during a leap second).
    pub second: u8,
    /// Nanoseconds within the second (u32 on the wire; signed in SBG's C struct, but the
    /// range 0..10⁹ fits both).
    pub nanosecond: u32,
    /// GPS time of week, ms.
    pub gps_tow_ms: u32,
    /// Clock bias, 1σ, s; NaN when the clock-quality group is absent.
    pub clock_bias_std_s: f64,
    /// Clock scale-factor error, 1σ (SBG documents the unit as "%"); NaN when absent.
    pub clock_sf_error_std: f64,
    /// GNSS PPS vs internal clock residual, s; NaN when absent.
    pub clock_residual_error_s: f64,
}

impl UtcTime {
    /// Minimum payload (firmware 2.x).
    pub const MIN_LEN: usize = 21;
    /// Payload with the clock-quality group.
    pub const FULL_LEN: usize = 33;

    /// Decodes a UTC_TIME payload.
    pub fn decode(payload: &[u8]) -> Result<Self, LogError> {
        check_len(LogKind::UtcTime, payload)?;
        Ok(Self::parse(payload))
    }

    pub(super) fn parse(p: &[u8]) -> Self {
        let end = Self::FULL_LEN;
        Self {
            time_stamp_us: u32_at(p, 0),
            status: UtcTimeStatus(u16_at(p, 4)),
            year: u16_at(p, 6),
            month: u8_at(p, 8),
            day: u8_at(p, 9),
            hour: u8_at(p, 10),
            minute: u8_at(p, 11),
            second: u8_at(p, 12),
            nanosecond: u32_at(p, 13),
            gps_tow_ms: u32_at(p, 17),
            clock_bias_std_s: opt_f32_at(p, 21, end, f64::NAN),
            clock_sf_error_std: opt_f32_at(p, 25, end, f64::NAN),
            clock_residual_error_s: opt_f32_at(p, 29, end, f64::NAN),
        }
    }
}
