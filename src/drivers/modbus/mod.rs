//! The LVDT DAQ over Modbus RTU: pure register decoding ([`registers`]), calibration and
//! zeroing ([`lvdt`]), typed errors that keep device exceptions apart from link failures
//! ([`error`]), the RTU framing as a pure codec ([`rtu`]), a one-poll client on tokio-modbus
//! ([`client`]) and the polling reader task
//! that feeds a latest-value slot ([`reader`]).
//!
//! Calibration chain: register words → [`RawValue`] (counts, or volts for f32) → volts
//! (`counts · volts_per_count`) → position mm (`offset_mm + gain_mm_per_volt · volts`) →
//! displacement mm (position − the zero set at rest).

pub mod client;
pub mod error;
pub mod lvdt;
pub mod reader;
pub mod registers;
pub mod rtu;

pub use client::{DaqClient, PollSettings, Reading};
pub use error::{DaqError, ExceptionCode, LinkFailure, LinkFailureKind, ModbusException};
pub use lvdt::{Lvdt, LvdtSample, LvdtZero, ZeroError};
pub use reader::{DaqCounters, LvdtOutputs, LvdtReader, LvdtReaderConfig, PollFault};
pub use registers::{RawValue, RegisterError, RegisterWords};
