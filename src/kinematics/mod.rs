//! Stewart-platform kinematics by the project's normative convention.
//!
//! Frames: base {B} fixed (X forward, Y left, Z up, origin at the base joint-circle centre);
//! platform {P} parallel to {B} at neutral with its origin at `(0, 0, h0)`. A [`Pose`] is the
//! excursion of the {P} origin from neutral plus Tait–Bryan angles, with
//! `R = Rz(yaw)·Ry(pitch)·Rx(roll)` mapping {P} coordinates into {B}. Legs are 0..5 in code and
//! 1..6 in files and messages.

mod pose;

pub use pose::Pose;

/// Number of legs (and of drives) of the hexapod.
pub const LEGS: usize = crate::config::LEGS;

/// One length per leg, joint centre to joint centre, metres.
pub type LegLengths = [f64; LEGS];
