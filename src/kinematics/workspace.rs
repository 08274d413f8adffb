//! Workspace and limit checks (kinematics notes, section 5): leg stroke, base and platform
//! joint cones, leg–leg clearance of the 15 leg pairs, and the σ guard of section 3. All
//! limits are inclusive. Violations are reported by the normative tags, joined by `;` in the
//! normative order, e.g. `L2:max;L3:max`.

use std::fmt;

use nalgebra::Vector3;

use super::{Conditioning, Hexapod, LEGS, LegLengths, Pose};

/// Number of leg pairs checked for clearance.
pub const LEG_PAIRS: usize = LEGS * (LEGS - 1) / 2;

/// The 15 leg pairs (0-based, i < j) in lexicographic order, the reporting order.
pub(super) const PAIRS: [(usize, usize); LEG_PAIRS] = {
    let mut out = [(0, 0); LEG_PAIRS];
    let (mut i, mut k) = (0, 0);
    while i < LEGS {
        let mut j = i + 1;
        while j < LEGS {
            out[k] = (i, j);
            k += 1;
            j += 1;
        }
        i += 1;
    }
    out
};

/// One violated limit. Legs are numbered 1..6 as in files and messages.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Violation {
    /// `Li:min`: leg shorter than L_min.
    LegTooShort {
        /// Leg number 1..6.
        leg: u8,
    },
    /// `Li:max`: leg longer than L_max.
    LegTooLong {
        /// Leg number 1..6.
        leg: u8,
    },
    /// `Bi:angle`: base joint deflected beyond the base cone limit.
    BaseCone {
        /// Leg number 1..6.
        leg: u8,
    },
    /// `Pi:angle`: platform joint deflected beyond the platform cone limit.
    PlatformCone {
        /// Leg number 1..6.
        leg: u8,
    },
    /// `Ci-j:clearance`: legs i < j closer than the clearance limit.
    Clearance {
        /// Lower leg number.
        leg_i: u8,
        /// Higher leg number.
        leg_j: u8,
    },
}

const BASE_BIT: usize = 2 * LEGS;
const PLATFORM_BIT: usize = BASE_BIT + LEGS;
const CLEARANCE_BIT: usize = PLATFORM_BIT + LEGS;
const ALL_BITS: usize = CLEARANCE_BIT + LEG_PAIRS;

impl Violation {
    /// Position in the normative reporting order (0..39), also the bit in a
    /// [`ViolationSet`]. `None` for leg numbers outside 1..6 or pairs that are not i < j.
    fn index(self) -> Option<usize> {
        let leg = |l: u8| (1..=LEGS).contains(&(l as usize)).then(|| l as usize - 1);
        match self {
            Self::LegTooShort { leg: l } => leg(l).map(|i| 2 * i),
            Self::LegTooLong { leg: l } => leg(l).map(|i| 2 * i + 1),
            Self::BaseCone { leg: l } => leg(l).map(|i| BASE_BIT + i),
            Self::PlatformCone { leg: l } => leg(l).map(|i| PLATFORM_BIT + i),
            Self::Clearance { leg_i, leg_j } => {
                let (i, j) = (leg(leg_i)?, leg(leg_j)?);
                PAIRS
                    .iter()
                    .position(|&p| p == (i, j))
                    .map(|k| CLEARANCE_BIT + k)
            }
        }
    }

    fn from_index(bit: usize) -> Self {
        let leg = |i: usize| (i + 1) as u8;
        match bit {
            b if b < BASE_BIT && b % 2 == 0 => Self::LegTooShort { leg: leg(b / 2) },
            b if b < BASE_BIT => Self::LegTooLong { leg: leg(b / 2) },
            b if b < PLATFORM_BIT => Self::BaseCone {
                leg: leg(b - BASE_BIT),
            },
            b if b < CLEARANCE_BIT => Self::PlatformCone {
                leg: leg(b - PLATFORM_BIT),
            },
            b => {
                let (i, j) = PAIRS[(b - CLEARANCE_BIT) % LEG_PAIRS];
                Self::Clearance {
                    leg_i: leg(i),
                    leg_j: leg(j),
                }
            }
        }
    }
}

impl fmt::Display for Violation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::LegTooShort { leg } => write!(f, "L{leg}:min"),
            Self::LegTooLong { leg } => write!(f, "L{leg}:max"),
            Self::BaseCone { leg } => write!(f, "B{leg}:angle"),
            Self::PlatformCone { leg } => write!(f, "P{leg}:angle"),
            Self::Clearance { leg_i, leg_j } => write!(f, "C{leg_i}-{leg_j}:clearance"),
        }
    }
}

/// A set of [`Violation`]s in a fixed-size bit set; iterates and displays in the normative
/// order (legs 1..6 `min` before `max`, base joints, platform joints, clearance pairs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct ViolationSet {
    bits: u64,
}

impl ViolationSet {
    /// The empty set.
    pub const EMPTY: ViolationSet = ViolationSet { bits: 0 };

    /// Adds a violation; violations naming legs outside 1..6 are ignored.
    pub fn insert(&mut self, v: Violation) {
        if let Some(i) = v.index() {
            self.bits |= 1 << i;
        }
    }

    /// True when `v` is in the set.
    pub fn contains(&self, v: Violation) -> bool {
        v.index().is_some_and(|i| self.bits & (1 << i) != 0)
    }

    /// True when no limit is violated.
    pub fn is_empty(&self) -> bool {
        self.bits == 0
    }

    /// Number of violations.
    pub fn len(&self) -> usize {
        self.bits.count_ones() as usize
    }

    /// The violations in the normative reporting order.
    pub fn iter(&self) -> impl Iterator<Item = Violation> + '_ {
        (0..ALL_BITS)
            .filter(|&b| self.bits & (1 << b) != 0)
            .map(Violation::from_index)
    }
}

/// Tags joined by `;`, empty for no violation, e.g. `L2:max;L3:max`.
impl fmt::Display for ViolationSet {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (k, v) in self.iter().enumerate() {
            if k > 0 {
                f.write_str(";")?;
            }
            write!(f, "{v}")?;
        }
        Ok(())
    }
}

/// Tag appended by [`WorkspaceCheck`]'s `Display` when the σ guard fails. Not one of the
/// normative limit tags (the guard is flagged separately), so it always comes last.
pub const SIGMA_GUARD_TAG: &str = "J:sigma_min";

/// The outcome of [`Hexapod::check`] for one pose: the violated limits, the σ guard, and the
/// worst value of each checked quantity so margins can be reported.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorkspaceCheck {
    /// Violated limits (stroke, cones, clearance).
    pub violations: ViolationSet,
    /// σ_min_norm below `sigma_min_norm_guard` (or not a number): refuse the pose.
    pub near_singular: bool,
    /// Leg lengths, m.
    pub lengths_m: LegLengths,
    /// Largest base joint deflection from its mounting axis, rad.
    pub max_base_deflection_rad: f64,
    /// Leg (1..6) with the largest base joint deflection.
    pub max_base_deflection_leg: u8,
    /// Largest platform joint deflection from its mounting axis, rad.
    pub max_platform_deflection_rad: f64,
    /// Leg (1..6) with the largest platform joint deflection.
    pub max_platform_deflection_leg: u8,
    /// Smallest distance between two leg segments, m.
    pub min_clearance_m: f64,
    /// Leg pair (i < j, 1..6) with the smallest distance.
    pub min_clearance_pair: (u8, u8),
    /// Conditioning of the normalised twist Jacobian.
    pub conditioning: Conditioning,
}

impl WorkspaceCheck {
    /// True when no limit is violated and the σ guard passes.
    pub fn is_reachable(&self) -> bool {
        self.violations.is_empty() && !self.near_singular
    }
}

/// The violation tags, then [`SIGMA_GUARD_TAG`] if the σ guard fails; empty when reachable.
impl fmt::Display for WorkspaceCheck {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.violations)?;
        if self.near_singular {
            if !self.violations.is_empty() {
                f.write_str(";")?;
            }
            f.write_str(SIGMA_GUARD_TAG)?;
        }
        Ok(())
    }
}

impl Hexapod {
    /// Checks every limit at `pose`. Computes all quantities (no early exit) so the worst
    /// values are always available. Comparisons are written so that NaN counts as violated.
    pub fn check(&self, pose: &Pose) -> WorkspaceCheck {
        let s = self.inverse_full(pose);
        let l = &self.limits;
        let mut violations = ViolationSet::EMPTY;
        let mut out = WorkspaceCheck {
            violations,
            near_singular: false,
            lengths_m: s.lengths_m,
            max_base_deflection_rad: 0.0,
            max_base_deflection_leg: 1,
            max_platform_deflection_rad: 0.0,
            max_platform_deflection_leg: 1,
            min_clearance_m: f64::INFINITY,
            min_clearance_pair: (1, 2),
            conditioning: self.conditioning_of(&s),
        };
        for i in 0..LEGS {
            let leg = (i + 1) as u8;
            let len = s.lengths_m[i];
            if !at_least(len, l.leg_min_length_m) {
                violations.insert(Violation::LegTooShort { leg });
            }
            if !at_most(len, l.leg_max_length_m) {
                violations.insert(Violation::LegTooLong { leg });
            }
        }
        for i in 0..LEGS {
            let leg = (i + 1) as u8;
            let u = s.unit_legs_in_base[i];
            let base = angle_between(&u, &self.base_axes[i]);
            let platform = angle_between(&-u, &(s.platform_to_base * self.platform_axes[i]));
            if !at_most(base, l.base_cone_limit_rad) {
                violations.insert(Violation::BaseCone { leg });
            }
            if !at_most(platform, l.platform_cone_limit_rad) {
                violations.insert(Violation::PlatformCone { leg });
            }
            if !at_most(base, out.max_base_deflection_rad) {
                out.max_base_deflection_rad = base;
                out.max_base_deflection_leg = leg;
            }
            if !at_most(platform, out.max_platform_deflection_rad) {
                out.max_platform_deflection_rad = platform;
                out.max_platform_deflection_leg = leg;
            }
        }
        for (i, j) in PAIRS {
            let d = segment_distance(
                &self.base_m[i],
                &s.platform_joints_in_base_m[i],
                &self.base_m[j],
                &s.platform_joints_in_base_m[j],
            );
            let (leg_i, leg_j) = ((i + 1) as u8, (j + 1) as u8);
            if !at_least(d, l.leg_clearance_m) {
                violations.insert(Violation::Clearance { leg_i, leg_j });
            }
            if !at_least(d, out.min_clearance_m) {
                out.min_clearance_m = d;
                out.min_clearance_pair = (leg_i, leg_j);
            }
        }
        out.violations = violations;
        out.near_singular = !at_least(out.conditioning.sigma_min_norm, l.sigma_min_norm_guard);
        out
    }

    /// True when `pose` passes every limit and the σ guard.
    pub fn is_reachable(&self, pose: &Pose) -> bool {
        self.check(pose).is_reachable()
    }
}

/// `v ≤ limit`; false for NaN, so a NaN always counts as a violation.
fn at_most(v: f64, limit: f64) -> bool {
    v <= limit
}

/// `v ≥ limit`; false for NaN.
pub(super) fn at_least(v: f64, limit: f64) -> bool {
    v >= limit
}

/// Angle between two vectors, atan2(|a × b|, a · b): accurate near 0 and π, unlike acos.
pub(super) fn angle_between(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    a.cross(b).norm().atan2(a.dot(b))
}

/// Smallest distance between the segments p1–q1 and p2–q2 (closest points of the two
/// supporting lines, clamped to the segments).
pub(super) fn segment_distance(
    p1: &Vector3<f64>,
    q1: &Vector3<f64>,
    p2: &Vector3<f64>,
    q2: &Vector3<f64>,
) -> f64 {
    let d1 = q1 - p1;
    let d2 = q2 - p2;
    let r = p1 - p2;
    let a = d1.dot(&d1);
    let e = d2.dot(&d2);
    let f = d2.dot(&r);
    let tiny = f64::EPSILON * (a + e).max(f64::MIN_POSITIVE);
    let (s, t) = if a <= tiny && e <= tiny {
        (0.0, 0.0)
    } else if a <= tiny {
        (0.0, (f / e).clamp(0.0, 1.0))
    } else {
        let c = d1.dot(&r);
        if e <= tiny {
            ((-c / a).clamp(0.0, 1.0), 0.0)
        } else {
            let b = d1.dot(&d2);
            let denom = a * e - b * b;
            // Parallel segments (denom 0): any s works once t is clamped and s recomputed.
            let s = if denom > tiny * (a + e) {
                ((b * f - c * e) / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let t = (b * s + f) / e;
            if t < 0.0 {
                ((-c / a).clamp(0.0, 1.0), 0.0)
            } else if t > 1.0 {
                (((b - c) / a).clamp(0.0, 1.0), 1.0)
            } else {
                (s, t)
            }
        }
    };
    ((p1 + d1 * s) - (p2 + d2 * t)).norm()
}

#[cfg(test)]
#[path = "workspace_tests.rs"]
mod tests;
