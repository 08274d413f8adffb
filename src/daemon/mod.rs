//! The daemon's wiring: the adapters between the library modules that run on the control
//! thread (the [`crate::control`] loop) and the readers, the recorder and the API on the
//! tokio side.
//!
//! - [`sensors::SlotSensors`]: the control loop's [`crate::control::SensorInputs`] read from
//!   the IMU and LVDT readers' latest-value slots (unit conversion mm → m here).
//! - [`sink::DaemonSink`]: the control loop's [`crate::control::RecordSink`]; converts each
//!   tick and event to the recorder's types and hands them to the current run's
//!   [`crate::record::RecordSender`], swapped per run without blocking the tick, plus a lossy
//!   telemetry hand-off to the tokio side.
//! - [`mock_io::MockRigIo`]: the mock rig stepped in lock-step with the tick (on simulated
//!   time its IMU and DAQ too, through simulated serial lines into the real decoders), with
//!   the fault inbox of the API's `inject_fault` ([`mock_io::fault_inbox`]).
//! - [`backend::RigBackend`]: the API server's [`crate::api::DaemonBackend`]: status from
//!   the snapshots, runs built and pre-flighted, commands over the bounded queue, e-stop over
//!   the [`crate::control::EStopSwitch`].
//! - [`runs`]: the run book and the run manager thread (a recorder per run, finished with
//!   the summary; telemetry and events to the API); [`recordings`]: the summary written and
//!   runs read back from files (also unfinished ones).
//! - [`notify`]: systemd `READY=1`, `WATCHDOG=1`, `STOPPING=1`.
//! - [`run()`]: the daemon itself; [`clock::PacedClock`], the simulated time of
//!   `--time-scale` (with the holds that make a simulated `--run` reproducible).
//! - [`status`]: the control loop's state as the API's DTOs (e-stop ↦ `fault`/`estop`).
//!
//! Time base: one rig clock. The readers stamp with a [`crate::drivers::link::TimeSource`]
//! built on the clock the control loop ticks on (the system clock), or, on simulated time,
//! with the arrival times the simulated lines give on the loop's own clock, so a reader's
//! `received_ns` is always a [`crate::hw::RigTime`] in nanoseconds.

pub mod backend;
pub mod clock;
pub mod mock_io;
pub mod notify;
pub mod recordings;
pub mod run;
pub mod runs;
pub mod sensors;
pub mod sink;
pub mod status;

pub use backend::RigBackend;
pub use run::{DaemonClock, DaemonError, DaemonExit, DaemonOptions, SensorRates, run};
pub use sensors::SlotSensors;
pub use sink::{DaemonSink, SinkControl, SinkError, Telemetry, TelemetryReceiver, daemon_sink};
