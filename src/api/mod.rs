//! The operator API: the protocol rigctl and the daemon speak over a Unix stream socket,
//! the daemon-side server, and the client rigctl uses.
//!
//! - [`protocol`]: newline-delimited JSON requests and answers, each request with an `id`
//!   echoed in its answer, plus pushed telemetry and events. Written down with an example
//!   exchange for every request in `src/api/PROTOCOL.md` (the [`protocol`] module's docs).
//! - [`server`]: [`ApiServer`] serves any number of clients on the tokio runtime, enforces
//!   control ownership, and talks to the daemon only through the [`DaemonBackend`] trait.
//! - [`client`]: [`Client`], async, used by `rigctl`.
//! - [`fault`]: [`FaultRequest`], the wire form of a mock-rig fault (`inject_fault`).
//! - [`types`] and [`backend`]: the plain serde data both sides share ([`StatusSnapshot`],
//!   [`Telemetry`], [`Event`], [`RunInfo`], [`OperatorCommand`], [`ApiError`] …).
//!
//! Threading (DESIGN.md): everything here runs on tokio. The daemon's backend must answer
//! without blocking, from the latest state snapshot the control thread published, and
//! forward commands over its bounded, non-blocking command queue (`busy` when full). The
//! control thread never sees this module.

pub mod backend;
pub mod client;
pub mod fault;
pub(crate) mod line;
pub mod protocol;
pub mod server;
pub mod types;

pub use backend::{
    ApiError, ClientInfo, CommandAck, DaemonBackend, ErrorCode, HoldRun, OperatorCommand,
    ReleaseRun, ReleaseTarget, RunRequest, SignalRun,
};
pub use client::{Client, ClientError, Push};
pub use fault::FaultRequest;
pub use protocol::{
    ControlInfo, HelloReply, PROTOCOL_VERSION, Request, RunList, ServerMessage, StatusReply,
    SubscribeReply,
};
pub use server::{ApiServer, ServerConfig, ServerError};
pub use types::{
    Comparison, DriveStatus, Event, FaultInfo, FilePose, LoopTiming, RigState, RunInfo, RunKind,
    RunOutcome, RunProgress, SensorFreshness, SensorStatus, StatusSnapshot, Telemetry,
};
