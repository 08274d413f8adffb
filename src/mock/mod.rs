//! The mock rig. CAN side: an in-process CAN bus ([`can_bus`]) and six simulated CiA 402
//! drives on it ([`drive`], [`drives`]). The mock fakes the protocol, not the API: the real
//! [`crate::drivers::cia402::Cia402Master`] runs against it unchanged.
//!
//! Always compiled (not `cfg(test)`): `rigd` with the mock backend, the integration tests and
//! the HIL baselines all use it. Time is injected: every drive is stepped with `step(now)`
//! from a [`crate::hw::MockClock`], so runs go faster than real time. Stepping is
//! allocation-free as long as frame logging is off and no protocol violation is recorded.
//!
//! Serial side: an IMU emulator speaking sbgECom ([`imu_emulator`]) and a DAQ emulator
//! speaking Modbus RTU ([`daq_emulator`]), each on a pseudo-terminal ([`pty`]) that the real
//! readers open exactly as they open real ports.

pub mod can_bus;
pub mod daq_emulator;
pub mod drive;
pub mod drives;
pub mod imu_emulator;
pub mod pty;
pub mod rng;

pub use can_bus::{EndpointId, LoggedFrame, MockCanBus, MockCanEndpoint};
pub use drive::{DriveInjection, MockDrive, MockDriveConfig, SdoAbortRule, Violation};
pub use drives::{Injection, MockDriveSet};
