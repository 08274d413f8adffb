//! rigd — controller of a 6-DOF Stewart motion simulator that reproduces a crop-sprayer's
//! mounting-point motion under a 28 m spray boom on its pendulum suspension.
//!
//! The library owns all behaviour; the `rigd` and `rigctl` binaries only parse arguments,
//! wire pieces together and map errors to exit codes. Conventions (frames, Euler order, leg
//! numbering, units) follow the project's kinematics and suspension-model notes: X forward,
//! Y left, Z up; `R = Rz(yaw)·Ry(pitch)·Rx(roll)`; SI units and radians inside, degrees only in
//! files meant for people.

pub mod api;
pub mod config;
pub mod control;
pub mod csv;
pub mod daemon;
pub mod drivers;
pub mod hw;
pub mod kinematics;
pub mod metrics;
pub mod mock;
pub mod physics;
pub mod record;
pub mod report;
pub mod rt;
pub mod signal;
pub mod slot;
