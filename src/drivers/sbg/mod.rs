//! sbgECom, the binary protocol of the SBG Ellipse-D IMU/INS on the boom, as a pure codec
//! by the project's facts sheet (`docs/sbg-ecom.md`, whose errata section overrides SBG's
//! prose): CRC, streaming frame decoder, log payload decoders, status bit fields, time-stamp
//! unwrapping, encoders (for tests, the mock rig's IMU emulator and synthetic captures) and
//! a whole-capture helper for files. All of that is pure; the one I/O loop is [`reader`], the
//! serial reader task that feeds [`Decoder`] and maps attitude to the boom by [`mounting`].
//!
//! Values are SI and in SBG's frames (body X forward, Y right, Z down; NED); conversion to
//! the rig's Z-up frame is the caller's, by the configured mounting.
//!
//! ```
//! use rigd::drivers::sbg::{decode_capture, encode, EkfEuler, Log, SolutionStatus};
//!
//! let euler = EkfEuler {
//!     time_stamp_us: 1_000_000,
//!     roll_rad: 0.1,
//!     pitch_rad: -0.02,
//!     yaw_rad: 1.5,
//!     roll_acc_rad: 0.001,
//!     pitch_acc_rad: 0.001,
//!     yaw_acc_rad: 0.005,
//!     solution_status: SolutionStatus(0x0000_2D34),
//!     mag_declination_rad: 0.05,
//!     mag_inclination_rad: 1.1,
//! };
//! let mut bytes = b"$GPGGA,garbage*00\r\n".to_vec();
//! encode::log_frame(&Log::EkfEuler(euler), &mut bytes);
//! let capture = decode_capture(&bytes);
//! let (time_us, e) = capture.ekf_euler().next().unwrap();
//! assert_eq!(time_us, 1_000_000);
//! assert!(e.solution_status.roll_usable());
//! assert_eq!(e.roll_rad, f64::from(0.1f32));
//! ```

pub mod capture;
pub mod crc;
pub mod encode;
pub mod export;
pub mod frame;
pub mod logs;
pub mod mounting;
pub mod reader;
pub mod status;
pub mod time;

pub use capture::{
    Capture, CaptureError, LogCount, LogCounts, TimedLog, decode_capture, read_capture,
};
pub use frame::{Counters, Decoder, FrameRef, PageHeader};
pub use logs::{
    EkfEuler, EkfNav, EkfQuat, ImuData, ImuShort, Log, LogError, LogKind, ShipMotion, Status,
    UtcTime,
};
pub use status::{
    AidingStatus, ComStatus, ComStatus2, GeneralStatus, ImuStatus, ShipMotionStatus, SolutionMode,
    SolutionStatus, UtcTimeStatus,
};
pub use time::TimeUnwrapper;
