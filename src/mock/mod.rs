//! The mock rig. CAN side: an in-process CAN bus ([`can_bus`]) and six simulated CiA 402
//! drives on it ([`drive`], [`drives`]). The mock fakes the protocol, not the API: the real
//! [`crate::drivers::cia402::Cia402Master`] runs against it unchanged.
//!
//! Always compiled (not `cfg(test)`): `rigd` with the mock backend, the integration tests and
//! the HIL baselines all use it. Time is injected: every drive is stepped with `step(now)`
//! from a [`crate::hw::MockClock`], so runs go faster than real time. Stepping is
//! allocation-free as long as frame logging is off and no protocol violation is recorded.
//!
//! Serial side: an IMU speaking sbgECom ([`imu_emulator`]) and a DAQ speaking Modbus RTU
//! ([`daq_emulator`]). On simulated time they run in lock-step with the tick and hand their
//! bytes over simulated serial lines ([`serial_line`]) to the real decoders in-process
//! ([`MockRig::start_lockstep_sensors`]); on the system clock each sits on a pseudo-terminal
//! ([`pty`]) that the real readers open exactly as they open real ports.

pub mod boom;
pub mod can_bus;
mod cycle_schedule;
pub mod daq_emulator;
pub mod drive;
pub mod drives;
pub mod imu_emulator;
pub mod platform;
pub mod pty;
pub mod rig;
pub mod rng;
pub mod serial_line;

pub use can_bus::{EndpointId, LoggedFrame, MockCanBus, MockCanEndpoint};
pub use drive::{DriveInjection, MockDrive, MockDriveConfig, SdoAbortRule, Violation};
pub use drives::{Injection, MockDriveSet};
pub use rig::{
    BoomRelease, CanNode, LockstepOutputs, LockstepStats, MockFault, MockRig, MockRigError,
    MockRigOptions, MockSensorPorts, RigTruth, SensorTruth,
};
