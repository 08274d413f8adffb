//! Log payload decoders for class LOG_ECOM_0 (0x00), doc section 6.
//!
//! Rules (doc 6 and 10.7): a payload shorter than the log's minimum (including length 0) is
//! a [`LogError::TooShort`] — the frame itself was valid; optional trailing groups are
//! decoded only when the whole group is present, otherwise the documented default (NaN, 0 or
//! 0xFF) is used; bytes beyond the known layout are ignored (newer firmware appends
//! fields). Multi-byte fields are little-endian and always read from byte slices (EKF_NAV's
//! f64 fields are unaligned). Float fields are widened to f64 (exact) so the rest of rigd
//! works in f64; the encoders narrow them back exactly. Allocation-free.

mod device;
mod ekf;
mod imu;
mod ship;

pub use device::{Status, UtcTime};
pub use ekf::{EkfEuler, EkfNav, EkfQuat};
pub use imu::{ImuData, ImuShort};
pub use ship::ShipMotion;

use std::fmt;

use super::frame::FrameRef;

/// Class LOG_ECOM_0, the class of every binary output log (doc errata: 0x00, not 0x01).
pub const CLASS_LOG_ECOM_0: u8 = 0x00;

/// The logs this decoder understands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum LogKind {
    /// STATUS, id 1.
    Status,
    /// UTC_TIME, id 2.
    UtcTime,
    /// IMU_DATA, id 3 (deprecated but still output).
    ImuData,
    /// EKF_EULER, id 6.
    EkfEuler,
    /// EKF_QUAT, id 7.
    EkfQuat,
    /// EKF_NAV, id 8.
    EkfNav,
    /// SHIP_MOTION, id 9 (real-time heave).
    ShipMotion,
    /// SHIP_MOTION_HP, id 32 (delayed heave; same layout as SHIP_MOTION).
    ShipMotionHp,
    /// IMU_SHORT, id 44.
    ImuShort,
}

impl LogKind {
    /// Every kind, in message-id order.
    pub const ALL: [LogKind; 9] = [
        Self::Status,
        Self::UtcTime,
        Self::ImuData,
        Self::EkfEuler,
        Self::EkfQuat,
        Self::EkfNav,
        Self::ShipMotion,
        Self::ShipMotionHp,
        Self::ImuShort,
    ];

    /// The kind of a standard frame's (class, id), if this decoder handles it.
    pub fn from_ids(class: u8, msg_id: u8) -> Option<Self> {
        if class != CLASS_LOG_ECOM_0 {
            return None;
        }
        Self::ALL.into_iter().find(|k| k.msg_id() == msg_id)
    }

    /// Message id inside class 0x00.
    pub fn msg_id(self) -> u8 {
        match self {
            Self::Status => 1,
            Self::UtcTime => 2,
            Self::ImuData => 3,
            Self::EkfEuler => 6,
            Self::EkfQuat => 7,
            Self::EkfNav => 8,
            Self::ShipMotion => 9,
            Self::ShipMotionHp => 32,
            Self::ImuShort => 44,
        }
    }

    /// Position in [`Self::ALL`], for per-kind tables.
    pub fn index(self) -> usize {
        self as usize
    }

    /// SBG's message name, e.g. `EKF_EULER`.
    pub fn sbg_name(self) -> &'static str {
        match self {
            Self::Status => "STATUS",
            Self::UtcTime => "UTC_TIME",
            Self::ImuData => "IMU_DATA",
            Self::EkfEuler => "EKF_EULER",
            Self::EkfQuat => "EKF_QUAT",
            Self::EkfNav => "EKF_NAV",
            Self::ShipMotion => "SHIP_MOTION",
            Self::ShipMotionHp => "SHIP_MOTION_HP",
            Self::ImuShort => "IMU_SHORT",
        }
    }

    /// Lower-case name with dashes, as used on the command line (`ekf-euler`).
    pub fn cli_name(self) -> &'static str {
        match self {
            Self::Status => "status",
            Self::UtcTime => "utc-time",
            Self::ImuData => "imu-data",
            Self::EkfEuler => "ekf-euler",
            Self::EkfQuat => "ekf-quat",
            Self::EkfNav => "ekf-nav",
            Self::ShipMotion => "ship-motion",
            Self::ShipMotionHp => "ship-motion-hp",
            Self::ImuShort => "imu-short",
        }
    }

    /// Looks a kind up by its [`Self::cli_name`].
    pub fn from_cli_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.cli_name() == name)
    }

    /// Smallest payload accepted (doc table 6.10).
    pub fn min_payload_len(self) -> usize {
        match self {
            Self::Status => Status::MIN_LEN,
            Self::UtcTime => UtcTime::MIN_LEN,
            Self::ImuData => ImuData::LEN,
            Self::EkfEuler => EkfEuler::MIN_LEN,
            Self::EkfQuat => EkfQuat::MIN_LEN,
            Self::EkfNav => EkfNav::LEN,
            Self::ShipMotion | Self::ShipMotionHp => ShipMotion::MIN_LEN,
            Self::ImuShort => ImuShort::LEN,
        }
    }

    /// Payload size of the current (firmware 3.x / protocol 5.x) layout.
    pub fn current_payload_len(self) -> usize {
        match self {
            Self::Status => Status::FULL_LEN,
            Self::UtcTime => UtcTime::FULL_LEN,
            Self::ImuData => ImuData::LEN,
            Self::EkfEuler => EkfEuler::FULL_LEN,
            Self::EkfQuat => EkfQuat::FULL_LEN,
            Self::EkfNav => EkfNav::LEN,
            Self::ShipMotion | Self::ShipMotionHp => ShipMotion::FULL_LEN,
            Self::ImuShort => ImuShort::LEN,
        }
    }
}

impl fmt::Display for LogKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.sbg_name())
    }
}

/// A log payload the log layer refused. The frame carrying it passed ETX and CRC.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum LogError {
    /// The payload is shorter than the log's minimum (doc table 6.10), e.g. length 0.
    #[error("{kind} payload too short: {len} bytes, minimum {min}")]
    TooShort {
        /// Which log.
        kind: LogKind,
        /// Payload bytes received.
        len: usize,
        /// Minimum accepted.
        min: usize,
    },
}

/// One decoded log.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Log {
    /// STATUS.
    Status(Status),
    /// UTC_TIME.
    UtcTime(UtcTime),
    /// IMU_DATA.
    ImuData(ImuData),
    /// IMU_SHORT.
    ImuShort(ImuShort),
    /// EKF_EULER.
    EkfEuler(EkfEuler),
    /// EKF_QUAT.
    EkfQuat(EkfQuat),
    /// EKF_NAV.
    EkfNav(EkfNav),
    /// SHIP_MOTION (real-time heave).
    ShipMotion(ShipMotion),
    /// SHIP_MOTION_HP (delayed heave; time stamp is the time of validity, ≈ 150 s old).
    ShipMotionHp(ShipMotion),
}

impl Log {
    /// Decodes the payload of a log of kind `kind`.
    pub fn decode(kind: LogKind, payload: &[u8]) -> Result<Self, LogError> {
        check_len(kind, payload)?;
        Ok(match kind {
            LogKind::Status => Self::Status(Status::parse(payload)),
            LogKind::UtcTime => Self::UtcTime(UtcTime::parse(payload)),
            LogKind::ImuData => Self::ImuData(ImuData::parse(payload)),
            LogKind::ImuShort => Self::ImuShort(ImuShort::parse(payload)),
            LogKind::EkfEuler => Self::EkfEuler(EkfEuler::parse(payload)),
            LogKind::EkfQuat => Self::EkfQuat(EkfQuat::parse(payload)),
            LogKind::EkfNav => Self::EkfNav(EkfNav::parse(payload)),
            LogKind::ShipMotion => Self::ShipMotion(ShipMotion::parse(payload)),
            LogKind::ShipMotionHp => Self::ShipMotionHp(ShipMotion::parse(payload)),
        })
    }

    /// Decodes a verified frame: `None` for extended frames and for classes/ids this
    /// decoder does not handle (to be ignored, doc 6), else the log or its rejection.
    pub fn from_frame(frame: &FrameRef<'_>) -> Option<Result<Self, LogError>> {
        if frame.is_extended() {
            return None;
        }
        LogKind::from_ids(frame.class, frame.msg_id).map(|k| Self::decode(k, frame.payload))
    }

    /// Which log this is.
    pub fn kind(&self) -> LogKind {
        match self {
            Self::Status(_) => LogKind::Status,
            Self::UtcTime(_) => LogKind::UtcTime,
            Self::ImuData(_) => LogKind::ImuData,
            Self::ImuShort(_) => LogKind::ImuShort,
            Self::EkfEuler(_) => LogKind::EkfEuler,
            Self::EkfQuat(_) => LogKind::EkfQuat,
            Self::EkfNav(_) => LogKind::EkfNav,
            Self::ShipMotion(_) => LogKind::ShipMotion,
            Self::ShipMotionHp(_) => LogKind::ShipMotionHp,
        }
    }

    /// The device time stamp (µs since power-up, wrapping) every log starts with.
    pub fn time_stamp_us(&self) -> u32 {
        match self {
            Self::Status(l) => l.time_stamp_us,
            Self::UtcTime(l) => l.time_stamp_us,
            Self::ImuData(l) => l.time_stamp_us,
            Self::ImuShort(l) => l.time_stamp_us,
            Self::EkfEuler(l) => l.time_stamp_us,
            Self::EkfQuat(l) => l.time_stamp_us,
            Self::EkfNav(l) => l.time_stamp_us,
            Self::ShipMotion(l) | Self::ShipMotionHp(l) => l.time_stamp_us,
        }
    }
}

/// Refuses a payload below the minimum of `kind`.
fn check_len(kind: LogKind, payload: &[u8]) -> Result<(), LogError> {
    let min = kind.min_payload_len();
    if payload.len() < min {
        return Err(LogError::TooShort {
            kind,
            len: payload.len(),
            min,
        });
    }
    Ok(())
}

// Little-endian field readers. Callers check the payload length first; a read past the end
// still cannot panic and yields zero bytes.

fn le<const N: usize>(p: &[u8], off: usize) -> [u8; N] {
    let mut b = [0u8; N];
    if let Some(s) = p.get(off..off + N) {
        b.copy_from_slice(s);
    }
    b
}

fn u8_at(p: &[u8], off: usize) -> u8 {
    p.get(off).copied().unwrap_or(0)
}

fn u16_at(p: &[u8], off: usize) -> u16 {
    u16::from_le_bytes(le(p, off))
}

fn i16_at(p: &[u8], off: usize) -> i16 {
    i16::from_le_bytes(le(p, off))
}

fn u32_at(p: &[u8], off: usize) -> u32 {
    u32::from_le_bytes(le(p, off))
}

fn i32_at(p: &[u8], off: usize) -> i32 {
    i32::from_le_bytes(le(p, off))
}

/// An f32 field widened (exactly) to f64.
fn f32_at(p: &[u8], off: usize) -> f64 {
    f64::from(f32::from_le_bytes(le(p, off)))
}

fn f64_at(p: &[u8], off: usize) -> f64 {
    f64::from_le_bytes(le(p, off))
}

/// An optional f32 field at `off`: decoded only when the payload holds its whole group,
/// i.e. reaches `group_end`; otherwise `default`.
fn opt_f32_at(p: &[u8], off: usize, group_end: usize, default: f64) -> f64 {
    if p.len() >= group_end {
        f32_at(p, off)
    } else {
        default
    }
}
