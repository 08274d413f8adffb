//! The mock rig's CAN side: an in-process CAN bus ([`can_bus`]) and six simulated CiA 402
//! drives on it ([`drive`], [`drives`]). The mock fakes the protocol, not the API: the real
//! [`crate::drivers::cia402::Cia402Master`] runs against it unchanged.
//!
//! Always compiled (not `cfg(test)`): `rigd` with the mock backend, the integration tests and
//! the HIL baselines all use it. Time is injected: every drive is stepped with `step(now)`
//! from a [`crate::hw::MockClock`], so runs go faster than real time. Stepping is
//! allocation-free as long as frame logging is off and no protocol violation is recorded.

pub mod can_bus;
pub mod drive;
pub mod drives;

pub use can_bus::{EndpointId, LoggedFrame, MockCanBus, MockCanEndpoint};
pub use drive::{DriveInjection, MockDrive, MockDriveConfig, SdoAbortRule, Violation};
pub use drives::{Injection, MockDriveSet};
