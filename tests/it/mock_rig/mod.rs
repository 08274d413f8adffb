//! The mock rig from rig-configs/mock-rig.toml against the real driver layer: the CiA 402
//! master brings up its six drives, commanded leg trajectories move the platform truth, the
//! boom truth answers platform motion like the suspension model, and (in `sensors`, `faults`)
//! the real IMU and DAQ readers read the emulators.

// Helpers outside #[test] functions: a failed set-up step should stop the test right there.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod util;

mod faults_can;
mod faults_sensors;
mod motion;
mod sensors;
