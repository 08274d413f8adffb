//! Stewart-platform kinematics by the project's normative convention.
//!
//! Frames: base {B} fixed (X forward, Y left, Z up, origin at the base joint-circle centre);
//! platform {P} parallel to {B} at neutral with its origin at `(0, 0, h0)`. A [`Pose`] is the
//! excursion of the {P} origin from neutral plus Tait–Bryan angles, with
//! `R = Rz(yaw)·Ry(pitch)·Rx(roll)` mapping {P} coordinates into {B}. Legs are 0..5 in code and
//! 1..6 in files and messages.
//!
//! Everything is computed by a [`Hexapod`] built once from the validated geometry and limits:
//!
//! * [`Hexapod::inverse`] / [`Hexapod::inverse_full`]: closed-form IK;
//! * [`Hexapod::twist_jacobian`], [`Hexapod::pose_jacobian`], [`Hexapod::conditioning`];
//! * [`Hexapod::forward`]: exact Newton FK in pose coordinates with LU solves;
//! * [`Hexapod::check`]: stroke, joint cones, leg–leg clearance and the σ guard;
//! * [`Hexapod::single_dof_reach`]: the reachable extent of each DOF alone.
//!
//! Per-pose functions are pure and allocation-free (fixed-size `nalgebra` types only), so they
//! can run in the control tick. [`batch`] holds the CSV batch tools built on them.

pub mod batch;
mod forward;
mod hexapod;
mod inverse;
mod jacobian;
mod lu;
mod pose;
mod reach;
#[cfg(test)]
mod testdata;
mod workspace;

pub use forward::{FkError, FkOptions, FkSolution, PITCH_GUARD_RAD};
pub use hexapod::Hexapod;
pub use inverse::LegSolution;
pub use jacobian::{Conditioning, euler_rate_matrix};
pub use pose::Pose;
pub use workspace::{LEG_PAIRS, SIGMA_GUARD_TAG, Violation, ViolationSet, WorkspaceCheck};

/// Number of legs (and of drives) of the hexapod.
pub const LEGS: usize = crate::config::LEGS;

/// One length per leg, joint centre to joint centre, metres.
pub type LegLengths = [f64; LEGS];

/// A 6×6 matrix of `f64` on the stack (Jacobians).
pub type Matrix6 = nalgebra::Matrix6<f64>;
