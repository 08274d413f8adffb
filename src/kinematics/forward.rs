//! Forward kinematics: exact Newton–Raphson in pose coordinates (kinematics notes, section 4).
//!
//! Each iteration computes the residual `f = IK(q) − L_measured`; when `max |f_i| ≤ tol` the
//! pose is returned with `iterations` = the number of updates applied; otherwise
//! `J_q(q)·Δq = −f` is solved by LU with partial pivoting and `q ← q + Δq`. Every failure is
//! an error: a stale or partial pose is never returned as valid.

use std::f64::consts::{PI, TAU};

use super::jacobian::{euler_rate_matrix_from_rotation, pose_jacobian_of};
use super::{Hexapod, LEGS, LegLengths, Pose, lu};

/// Largest |pitch| Newton may pass through: E (and J_q) become singular at ±90°.
pub const PITCH_GUARD_RAD: f64 = 89.0 * PI / 180.0;

/// Convergence tolerance and iteration cap of [`Hexapod::forward`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FkOptions {
    /// Converged when every leg residual is at most this, m.
    pub tol_m: f64,
    /// Largest number of Newton updates.
    pub max_iterations: u32,
}

impl FkOptions {
    /// Reference computations and tests: 1e-11 m, cap 50.
    pub const REFERENCE: FkOptions = FkOptions {
        tol_m: 1e-11,
        max_iterations: 50,
    };
    /// Production monitoring in the control tick: 1e-9 m, cap 10.
    pub const REALTIME: FkOptions = FkOptions {
        tol_m: 1e-9,
        max_iterations: 10,
    };
}

/// A converged FK solution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FkSolution {
    /// The pose; roll and yaw wrapped into (−π, π].
    pub pose: Pose,
    /// Newton updates applied (0 when the start already fits).
    pub iterations: u32,
    /// Largest |IK(pose) − L| at the returned pose, m.
    pub max_residual_m: f64,
}

/// Why FK gave no pose. Legs are numbered 1..6.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum FkError {
    /// A leg length or the start pose is NaN or infinite.
    #[error("leg lengths or start pose contain a non-finite number")]
    NonFiniteInput,
    /// A leg length is zero or negative.
    #[error("leg {leg} has length {length_m} m; a leg must be longer than 0")]
    NonPositiveLength {
        /// Leg number.
        leg: u8,
        /// The length given, m.
        length_m: f64,
    },
    /// Every leg is shorter than R_B − R_P: no pose exists.
    #[error("every leg is shorter than R_B - R_P = {bound_m} m: no pose exists")]
    AllLegsTooShort {
        /// R_B − R_P, m.
        bound_m: f64,
    },
    /// `|L_i − L_j| > |b_i − b_j| + |a_i − a_j|`: no pose exists.
    #[error(
        "legs {leg_i} and {leg_j} differ by {difference_m} m, more than the {bound_m} m their \
         joint spacings allow (triangle inequality): no pose exists"
    )]
    TriangleInequality {
        /// Lower leg number.
        leg_i: u8,
        /// Higher leg number.
        leg_j: u8,
        /// |L_i − L_j|, m.
        difference_m: f64,
        /// |b_i − b_j| + |a_i − a_j|, m.
        bound_m: f64,
    },
    /// `L_i + L_j < ||b_i − b_j| − |a_i − a_j||`: the two legs cannot span the difference of
    /// their joint spacings, no pose exists.
    #[error(
        "legs {leg_i} and {leg_j} add up to {sum_m} m, less than the {bound_m} m difference of \
         their base and platform joint spacings: no pose exists"
    )]
    PairTooShort {
        /// Lower leg number.
        leg_i: u8,
        /// Higher leg number.
        leg_j: u8,
        /// L_i + L_j, m.
        sum_m: f64,
        /// ||b_i − b_j| − |a_i − a_j||, m.
        bound_m: f64,
    },
    /// The pose Jacobian is singular to working precision.
    #[error("singular pose Jacobian at iteration {iteration}")]
    SingularJacobian {
        /// Iteration at which the LU solve failed.
        iteration: u32,
    },
    /// Converged, but onto a pose whose normalised σ_min is below the guard.
    #[error(
        "solution is near-singular: sigma_min_norm {sigma_min_norm} is below the guard {guard}"
    )]
    IllConditioned {
        /// σ_min of the normalised twist Jacobian at the solution.
        sigma_min_norm: f64,
        /// The configured guard.
        guard: f64,
    },
    /// |pitch| reached [`PITCH_GUARD_RAD`].
    #[error("pitch reached {pitch_deg} deg at iteration {iteration}, too close to +-90 deg")]
    PitchSingularity {
        /// Iteration (0 = the start pose).
        iteration: u32,
        /// The pitch, degrees.
        pitch_deg: f64,
    },
    /// A NaN or infinity appeared while iterating.
    #[error("non-finite value at iteration {iteration}")]
    NonFinite {
        /// Iteration at which it appeared.
        iteration: u32,
    },
    /// The iteration cap was reached.
    #[error(
        "not converged after {iterations} iterations (largest leg residual {max_residual_m} m)"
    )]
    NotConverged {
        /// Updates applied.
        iterations: u32,
        /// Largest leg residual left, m.
        max_residual_m: f64,
    },
}

impl FkError {
    /// Newton updates applied before the failure (0 for the up-front checks).
    pub fn iterations(&self) -> u32 {
        match *self {
            Self::SingularJacobian { iteration }
            | Self::PitchSingularity { iteration, .. }
            | Self::NonFinite { iteration } => iteration,
            Self::NotConverged { iterations, .. } => iterations,
            _ => 0,
        }
    }
}

impl Hexapod {
    /// Pose whose leg lengths are `lengths`, by exact Newton from `start` (warm-start from the
    /// previous solution; [`Pose::NEUTRAL`] at start-up).
    ///
    /// Lengths outside the stroke limits are accepted (the geometry may exist even if the
    /// actuators cannot reach it); only geometric impossibility is refused up front, by
    /// [`Hexapod::check_leg_lengths`]. Allocation-free; one iteration is one IK with unit
    /// vectors, one J_q and one 6×6 LU solve.
    pub fn forward(
        &self,
        lengths: &LegLengths,
        start: &Pose,
        opts: &FkOptions,
    ) -> Result<FkSolution, FkError> {
        self.check_leg_lengths(lengths)?;
        if !start.is_finite() {
            return Err(FkError::NonFiniteInput);
        }
        let mut q = start.to_array();
        let mut k = 0;
        loop {
            if q[4].abs() >= PITCH_GUARD_RAD {
                return Err(FkError::PitchSingularity {
                    iteration: k,
                    pitch_deg: q[4].to_degrees(),
                });
            }
            let pose = Pose::from_array(q);
            let s = self.inverse_full(&pose);
            let mut f = [0.0; LEGS];
            let mut max_residual_m = 0.0_f64;
            for i in 0..LEGS {
                f[i] = s.lengths_m[i] - lengths[i];
                max_residual_m = max_residual_m.max(f[i].abs());
            }
            if !max_residual_m.is_finite() {
                return Err(FkError::NonFinite { iteration: k });
            }
            if max_residual_m <= opts.tol_m {
                if !self.passes_sigma_guard(&s) {
                    return Err(FkError::IllConditioned {
                        sigma_min_norm: self.conditioning_of(&s).sigma_min_norm,
                        guard: self.limits.sigma_min_norm_guard,
                    });
                }
                q[3] = wrap_angle(q[3]);
                q[5] = wrap_angle(q[5]);
                return Ok(FkSolution {
                    pose: Pose::from_array(q),
                    iterations: k,
                    max_residual_m,
                });
            }
            if k >= opts.max_iterations {
                return Err(FkError::NotConverged {
                    iterations: k,
                    max_residual_m,
                });
            }
            // |pitch| < 89° here, so E can come from R without new trigonometry.
            let e = euler_rate_matrix_from_rotation(&s.platform_to_base);
            let j = pose_jacobian_of(&s, &e);
            let dq =
                lu::solve(&j, &f.map(|v| -v)).ok_or(FkError::SingularJacobian { iteration: k })?;
            for (qc, d) in q.iter_mut().zip(dq) {
                *qc += d;
            }
            k += 1;
            if !q.iter().all(|v| v.is_finite()) {
                return Err(FkError::NonFinite { iteration: k });
            }
        }
    }

    /// Refuses leg lengths for which no pose exists: non-finite or non-positive lengths,
    /// every leg shorter than R_B − R_P, and for every pair the triangle inequality
    /// `|L_i − L_j| ≤ |b_i − b_j| + |a_i − a_j|` and its counterpart
    /// `L_i + L_j ≥ ||b_i − b_j| − |a_i − a_j||`. Stroke limits are not checked here.
    pub fn check_leg_lengths(&self, lengths: &LegLengths) -> Result<(), FkError> {
        if !lengths.iter().all(|l| l.is_finite()) {
            return Err(FkError::NonFiniteInput);
        }
        if let Some(i) = lengths.iter().position(|&l| l <= 0.0) {
            return Err(FkError::NonPositiveLength {
                leg: (i + 1) as u8,
                length_m: lengths[i],
            });
        }
        if let Some(bound_m) = self.shortest_longest_leg_m
            && lengths.iter().all(|&l| l < bound_m)
        {
            return Err(FkError::AllLegsTooShort { bound_m });
        }
        for i in 0..LEGS {
            for j in i + 1..LEGS {
                let (leg_i, leg_j) = ((i + 1) as u8, (j + 1) as u8);
                let difference_m = (lengths[i] - lengths[j]).abs();
                let bound_m = self.pair_difference_bound_m[i][j];
                if difference_m > bound_m {
                    return Err(FkError::TriangleInequality {
                        leg_i,
                        leg_j,
                        difference_m,
                        bound_m,
                    });
                }
                let sum_m = lengths[i] + lengths[j];
                let bound_m = self.pair_sum_bound_m[i][j];
                if sum_m < bound_m {
                    return Err(FkError::PairTooShort {
                        leg_i,
                        leg_j,
                        sum_m,
                        bound_m,
                    });
                }
            }
        }
        Ok(())
    }
}

/// The same angle in (−π, π].
fn wrap_angle(a: f64) -> f64 {
    if a > -PI && a <= PI {
        return a;
    }
    let w = a - TAU * (a / TAU).round();
    if w <= -PI { w + TAU } else { w }
}

#[cfg(test)]
#[path = "forward_tests.rs"]
mod tests;
