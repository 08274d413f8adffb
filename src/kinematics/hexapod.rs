//! The [`Hexapod`]: joint geometry and limits, with everything that does not depend on the
//! pose computed once.

use nalgebra::Vector3;

use super::{LEGS, LegLengths, Pose};
use crate::config::{Geometry, RigConfig, WorkspaceLimits};

/// A 6-6 Stewart platform: joint centres, mounting axes, neutral height, characteristic length
/// and workspace limits, plus pose-independent quantities the per-pose functions need
/// (pair distances for the FK feasibility checks, neutral leg lengths).
///
/// Build it once (it is `Clone` and holds no heap data); every per-pose method is pure and
/// allocation-free.
#[derive(Debug, Clone, PartialEq)]
pub struct Hexapod {
    pub(super) base_m: [Vector3<f64>; LEGS],
    pub(super) platform_m: [Vector3<f64>; LEGS],
    pub(super) base_axes: [Vector3<f64>; LEGS],
    pub(super) platform_axes: [Vector3<f64>; LEGS],
    pub(super) neutral_height_m: f64,
    pub(super) characteristic_length_m: f64,
    pub(super) limits: WorkspaceLimits,
    /// `|b_i − b_j| + |a_i − a_j|`: the largest `|L_i − L_j|` any pose allows.
    pub(super) pair_difference_bound_m: [[f64; LEGS]; LEGS],
    /// `||b_i − b_j| − |a_i − a_j||`: the smallest `L_i + L_j` any pose allows.
    pub(super) pair_sum_bound_m: [[f64; LEGS]; LEGS],
    /// `R_B − R_P` when the base joints surround the origin: some leg is always at least this
    /// long (a weighted mean of the legs is), so all legs shorter means no pose exists.
    pub(super) shortest_longest_leg_m: Option<f64>,
    pub(super) neutral_lengths_m: LegLengths,
}

impl Hexapod {
    /// Builds the hexapod from validated geometry and limits.
    pub fn new(geometry: &Geometry, limits: &WorkspaceLimits) -> Self {
        let base_m = geometry.base_joints_in_base_m;
        let platform_m = geometry.platform_joints_in_platform_m;
        let mut pair_difference_bound_m = [[0.0; LEGS]; LEGS];
        let mut pair_sum_bound_m = [[0.0; LEGS]; LEGS];
        for i in 0..LEGS {
            for j in 0..LEGS {
                let b = (base_m[i] - base_m[j]).norm();
                let a = (platform_m[i] - platform_m[j]).norm();
                pair_difference_bound_m[i][j] = b + a;
                pair_sum_bound_m[i][j] = (b - a).abs();
            }
        }
        let mut hexapod = Self {
            base_m,
            platform_m,
            base_axes: geometry.base_axes_in_base.map(|a| a.normalize()),
            platform_axes: geometry.platform_axes_in_platform.map(|a| a.normalize()),
            neutral_height_m: geometry.neutral_height_m,
            characteristic_length_m: geometry.characteristic_length_m,
            limits: *limits,
            pair_difference_bound_m,
            pair_sum_bound_m,
            shortest_longest_leg_m: shortest_longest_leg(&base_m, &platform_m),
            neutral_lengths_m: [0.0; LEGS],
        };
        hexapod.neutral_lengths_m = hexapod.inverse(&Pose::NEUTRAL);
        hexapod
    }

    /// Builds the hexapod of a validated rig config.
    pub fn from_config(config: &RigConfig) -> Self {
        Self::new(&config.geometry, &config.limits)
    }

    /// The workspace limits the checks use.
    pub fn limits(&self) -> &WorkspaceLimits {
        &self.limits
    }

    /// Base joint centres b_i in {B}, m (legs 1..6 at indices 0..5).
    pub fn base_joints_in_base_m(&self) -> &[Vector3<f64>; LEGS] {
        &self.base_m
    }

    /// Platform joint centres a_i in {P}, m.
    pub fn platform_joints_in_platform_m(&self) -> &[Vector3<f64>; LEGS] {
        &self.platform_m
    }

    /// Height h0 of the {P} origin above the {B} origin at neutral, m.
    pub fn neutral_height_m(&self) -> f64 {
        self.neutral_height_m
    }

    /// The length dividing the Jacobian's rotation columns for conditioning, m.
    pub fn characteristic_length_m(&self) -> f64 {
        self.characteristic_length_m
    }

    /// Leg lengths at the neutral pose, m.
    pub fn neutral_lengths_m(&self) -> &LegLengths {
        &self.neutral_lengths_m
    }
}

/// `min |b_i| − max |a_i|` if the base joints surround the {B} origin in their plane, else
/// `None`.
///
/// Why it bounds the legs: with weights w_i > 0 such that Σ w_i·b̂_i = 0 (they exist when the
/// origin is inside the hull of the directions b̂_i), Σ w_i·L_i ≥ Σ w_i·b̂_i·(b_i − p − R a_i)
/// ≥ (R_B − R_P)·Σ w_i for every pose, so not every leg can be shorter than R_B − R_P.
fn shortest_longest_leg(
    base_m: &[Vector3<f64>; LEGS],
    platform_m: &[Vector3<f64>; LEGS],
) -> Option<f64> {
    let scale = base_m.iter().map(|b| b.norm()).fold(0.0, f64::max);
    if scale <= 0.0 || base_m.iter().any(|b| b.z.abs() > 1e-9 * scale) {
        return None;
    }
    let mut angles = base_m.map(|b| b.y.atan2(b.x));
    angles.sort_by(f64::total_cmp);
    let mut widest_gap = angles[0] + std::f64::consts::TAU - angles[LEGS - 1];
    for k in 1..LEGS {
        widest_gap = widest_gap.max(angles[k] - angles[k - 1]);
    }
    if widest_gap >= std::f64::consts::PI {
        return None;
    }
    let r_base = base_m
        .iter()
        .map(|b| b.norm())
        .fold(f64::INFINITY, f64::min);
    let r_platform = platform_m.iter().map(|a| a.norm()).fold(0.0, f64::max);
    (r_base > r_platform).then_some(r_base - r_platform)
}

#[cfg(test)]
mod tests {
    use super::super::testdata::reference;
    #[test]
    fn neutral_legs_are_all_1_70_m() {
        let h = reference();
        for l in h.neutral_lengths_m() {
            assert!((l - 1.70).abs() < 1e-12, "{l}");
        }
    }

    #[test]
    fn pair_bounds_of_the_reference_rig() {
        let h = reference();
        // Legs 1 and 2 share a base pair (0.4454 m) and sit on different platform pairs.
        let b12 = 2.0 * 1.6 * 8f64.to_radians().sin();
        let a12 = (h.platform_m[0] - h.platform_m[1]).norm();
        assert!((h.pair_difference_bound_m[0][1] - (b12 + a12)).abs() < 1e-12);
        assert!((h.pair_sum_bound_m[0][1] - (b12 - a12).abs()).abs() < 1e-12);
        // R_B − R_P = 1.6 − 1.2.
        let r = h.shortest_longest_leg_m.unwrap();
        assert!((r - 0.4).abs() < 1e-12, "{r}");
    }
}
