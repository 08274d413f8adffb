//! CANopen CiA 402 driver for the six CSP leg drives: pure codecs (NMT, SYNC, SDO, PDO,
//! EMCY, heartbeat, controlword/statusword), the leg scaling, the frame decoder of
//! `rigctl can monitor`, and the [`Cia402Master`] the control thread drives each tick.
//!
//! Facts (COB-IDs, command bytes, masks, sequences) follow the project's CANopen CiA 402
//! notes; section numbers in comments refer to them. Everything is real-time safe except
//! construction of the master and the monitor's text/JSON formatting.

pub mod cob;
pub mod emcy;
pub mod error;
pub mod master;
pub mod monitor;
pub mod nmt;
pub mod pdo;
pub mod power;
pub mod scaling;
pub mod sdo;

/// The bus-load arithmetic (it lives in [`crate::config`] so config validation can use it).
pub use crate::config::bus_load;

pub use cob::{CobKind, NodeId};
pub use emcy::{Emergency, ErrorFamily, ErrorRegister};
pub use error::{Error, Result};
pub use master::{
    Cia402Master, DriveStatus, LegFeedback, MasterConfig, MasterCounters, MasterEvent, MasterPhase,
    PowerMode, StartupStage, TargetError, TargetUse,
};
pub use nmt::{NmtCommand, NmtState};
pub use power::{Command, Controlword, PowerState, Statusword};
pub use scaling::LegScaling;
pub use sdo::{ObjectAddr, SdoAbortCode};
