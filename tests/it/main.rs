//! rigd's integration tests in one test binary: each module is one area's tests, `support`
//! holds the helpers they share, and the binary is linked once instead of once per area. The
//! allocation tests install a counting global allocator, so they are a binary of their own
//! (`tests/no_alloc`); the scenario suite is another (`hil-tests/scenarios`).
//!
//! `cargo test --test it AREA::` runs one area, e.g. `cargo test --test it cia402::`.
//!
//! proptest keeps the seeds of past failures beside the folder of this `main.rs`, in
//! `tests/proptest-regressions/<module path>.txt` (its default, `SourceParallel`).

// The tests bound their waits in wall time (the daemon under test has its own clock).
#![allow(clippy::disallowed_methods)]

mod support;

mod api;
mod bad_input;
mod bad_input_props;
mod cia402;
mod config;
mod config_mock;
mod control;
mod daemon;
mod daemon_api;
mod daq_reader;
mod imu_cli;
mod imu_reader;
mod kinematics_cli;
mod kinematics_properties;
mod mock_fault_cli;
mod mock_rig;
mod model_cli;
mod ops_cli;
mod physics;
mod preflight_one;
mod record;
mod record_crash;
mod report;
mod report_cli;
mod sbg_frames;
mod sbg_logs;
mod sbg_props;
mod serial_cli;
mod signal;
mod signal_cli;
