//! The scenario suite: the operator's view of the rig, through the API socket only.
//!
//! Written once, run against two backends ([`rig::RigUnderTest`]):
//!
//! - **mock** (plain `cargo test --test scenarios`): each test spawns its own `rigd` on
//!   `rig-configs/mock-rig.toml` with a temporary socket and recording folder, on simulated
//!   time (`--time-scale 0`: the mock rig's sensors in lock-step with the tick, as fast as
//!   the machine runs), and talks to it with [`rigd::api::Client`]; scenarios declared with
//!   `clock = system` run the daemon in real time, its serial readers on pseudo-terminals.
//! - **lab** (the lab machine): the same scenarios against the daemon named by
//!   `RIGD_HIL_CONFIG` and `RIGD_HIL_SOCKET`; without them every lab test prints
//!   `skipped: <VAR> is not set` and returns.
//!
//! Every wait polls the daemon's status with a timeout; nothing sleeps for a fixed time.
//! See `hil-tests/README.md` for what each scenario checks and the fault table.

// Test code: a failed set-up step should stop the test right there, with its message.
#![allow(clippy::unwrap_used, clippy::expect_used)]
// The suite bounds its waits in wall time (the daemon under test has its own clock).
#![allow(clippy::disallowed_methods)]

mod basic;
mod check;
mod faults;
mod rig;
#[path = "../../tests/it/support/sine_spec.rs"]
mod sine_spec;
mod soak;
mod wait;

/// Declares a scenario's two tests, `<name>::mock` and `<name>::lab`, both running
/// `$body(&mut dyn RigUnderTest)` (an `async fn`), optionally `#[ignore]`d with a reason.
macro_rules! scenario {
    // On the mock rig's system clock: the sensor emulators on pseudo-terminals, read by the
    // daemon's serial reader tasks as on the lab machine (the real-time path).
    ($name:ident, $body:ident, clock = system) => {
        mod $name {
            #[test]
            fn mock() {
                crate::rig::run_on_mock_system_clock(stringify!($name), |rig| {
                    Box::pin(super::$body(rig))
                });
            }

            #[test]
            fn lab() {
                crate::rig::run_on_lab(stringify!($name), |rig| Box::pin(super::$body(rig)));
            }
        }
    };
    ($name:ident, $body:ident $(, ignore = $why:literal)?) => {
        mod $name {
            #[test]
            $(#[ignore = $why])?
            fn mock() {
                crate::rig::run_on_mock(stringify!($name), |rig| Box::pin(super::$body(rig)));
            }

            #[test]
            $(#[ignore = $why])?
            fn lab() {
                crate::rig::run_on_lab(stringify!($name), |rig| Box::pin(super::$body(rig)));
            }
        }
    };
}
pub(crate) use scenario;
