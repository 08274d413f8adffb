//! Mock rig.

pub mod daq_emulator;
pub mod imu_emulator;
pub mod pty;
pub mod rng;
