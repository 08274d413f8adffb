//! Hardware seams: the small types and traits the control loop sees, with no I/O policy.
//!
//! * [`clock`]: time as [`RigTime`] (u64 nanoseconds since daemon start), the [`Clock`] trait,
//!   the [`SystemClock`] and the [`MockClock`] that tests advance by hand.
//! * [`can`]: the classic-CAN frame ([`CanFrame`], `Copy`, 11-bit id, ≤ 8 bytes) and the
//!   non-blocking transport trait [`CanTransport`] with controller state reporting.
//! * [`socketcan`]: the Linux SocketCAN implementation of [`CanTransport`].
//! * [`wall`]: host wall time, for host matters only (timeouts, compute time, UTC names).
//!
//! Everything here is real-time safe: no call blocks, none allocates.

pub mod can;
pub mod clock;
pub mod socketcan;
pub mod wall;

pub use can::{BusState, BusStatus, CanFrame, CanFrameError, CanIoError, CanTransport};
pub use clock::{Clock, MockClock, RigTime, SystemClock};
