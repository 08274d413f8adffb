//! Pre-flight of a whole trajectory against a rig, before anything moves (rig-practice notes
//! §2): every sample through the inverse kinematics and the workspace check (stroke, joint
//! cones, leg clearance, σ guard), leg speed and acceleration from differences of the IK
//! output at the trajectory's rate against the actuator limits, and the per-DOF pose soft
//! limits. The platform is taken to be at rest at the first sample before the run (the
//! engage ramp ends there) and at the last sample after it.
//!
//! Consecutive samples violating the same limit for the same leg, pair or DOF are grouped into
//! one [`ViolationSpan`] with its start and end time and worst value. A clean report carries
//! the smallest remaining margin per limit kind; the daemon refuses a run whose report is not
//! [`PreflightReport::passed`].

use std::collections::HashMap;
use std::fmt;

use nalgebra::Vector3;

use super::dof::Dof;
use super::trajectory::Trajectory;
use crate::config::{ActuatorLimits, PoseLimits, RigConfig};
use crate::kinematics::{Hexapod, LEGS, Violation};

/// One limit for one leg, leg pair or DOF. Legs are 1..6.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Check {
    /// Leg shorter than the minimum length.
    LegMin(u8),
    /// Leg longer than the maximum length.
    LegMax(u8),
    /// Base joint deflected beyond its cone.
    BaseCone(u8),
    /// Platform joint deflected beyond its cone.
    PlatformCone(u8),
    /// Two legs closer than the clearance.
    Clearance(u8, u8),
    /// σ_min of the normalised Jacobian below the guard.
    Conditioning,
    /// Leg faster than the actuator's speed limit.
    LegVelocity(u8),
    /// Leg acceleration above the actuator's limit.
    LegAcceleration(u8),
    /// Pose below its soft minimum.
    PoseMin(Dof),
    /// Pose above its soft maximum.
    PoseMax(Dof),
}

/// The limit families margins are reported for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum LimitKind {
    /// Minimum leg length.
    LegMin,
    /// Maximum leg length.
    LegMax,
    /// Base joint cone.
    BaseCone,
    /// Platform joint cone.
    PlatformCone,
    /// Leg–leg clearance.
    Clearance,
    /// σ guard.
    Conditioning,
    /// Leg speed.
    LegVelocity,
    /// Leg acceleration.
    LegAcceleration,
    /// Soft limits of one DOF.
    Pose(Dof),
}

impl Check {
    /// The limit family.
    pub fn kind(self) -> LimitKind {
        match self {
            Check::LegMin(_) => LimitKind::LegMin,
            Check::LegMax(_) => LimitKind::LegMax,
            Check::BaseCone(_) => LimitKind::BaseCone,
            Check::PlatformCone(_) => LimitKind::PlatformCone,
            Check::Clearance(..) => LimitKind::Clearance,
            Check::Conditioning => LimitKind::Conditioning,
            Check::LegVelocity(_) => LimitKind::LegVelocity,
            Check::LegAcceleration(_) => LimitKind::LegAcceleration,
            Check::PoseMin(d) | Check::PoseMax(d) => LimitKind::Pose(d),
        }
    }

    /// What the limit applies to, for messages: `leg 3`, `legs 1–2`, `roll`, `platform`.
    pub fn subject(self) -> String {
        match self {
            Check::LegMin(l)
            | Check::LegMax(l)
            | Check::BaseCone(l)
            | Check::PlatformCone(l)
            | Check::LegVelocity(l)
            | Check::LegAcceleration(l) => format!("leg {l}"),
            Check::Clearance(i, j) => format!("legs {i}-{j}"),
            Check::Conditioning => "platform".into(),
            Check::PoseMin(d) | Check::PoseMax(d) => d.name().into(),
        }
    }

    /// True when values above the limit violate it (else values below it do).
    fn is_upper(self) -> bool {
        !matches!(
            self,
            Check::LegMin(_) | Check::Clearance(..) | Check::Conditioning | Check::PoseMin(_)
        )
    }
}

impl LimitKind {
    /// Description, unit and SI → display factor.
    fn describe(self) -> (&'static str, &'static str, f64) {
        let deg = 180.0 / std::f64::consts::PI;
        match self {
            LimitKind::LegMin => ("leg length ≥ min", "m", 1.0),
            LimitKind::LegMax => ("leg length ≤ max", "m", 1.0),
            LimitKind::BaseCone => ("base joint cone ≤", "deg", deg),
            LimitKind::PlatformCone => ("platform joint cone ≤", "deg", deg),
            LimitKind::Clearance => ("leg clearance ≥", "m", 1.0),
            LimitKind::Conditioning => ("σ_min (normalised) ≥", "", 1.0),
            LimitKind::LegVelocity => ("leg speed ≤", "m/s", 1.0),
            LimitKind::LegAcceleration => ("leg acceleration ≤", "m/s²", 1.0),
            LimitKind::Pose(d) => (
                match d {
                    Dof::Surge => "surge soft limits",
                    Dof::Sway => "sway soft limits",
                    Dof::Heave => "heave soft limits",
                    Dof::Roll => "roll soft limits",
                    Dof::Pitch => "pitch soft limits",
                    Dof::Yaw => "yaw soft limits",
                },
                d.file_unit(),
                d.si_to_file(),
            ),
        }
    }
}

/// Consecutive samples violating one [`Check`].
#[derive(Debug, Clone, PartialEq)]
pub struct ViolationSpan {
    /// The violated limit.
    pub check: Check,
    /// Time of the first violating sample, s.
    pub start_s: f64,
    /// Time of the last violating sample, s.
    pub end_s: f64,
    /// Number of violating samples.
    pub samples: usize,
    /// The limit, SI.
    pub limit: f64,
    /// The worst value, SI (`None` when the kinematics reports no value for it: a clearance
    /// pair that was never the closest one).
    pub worst: Option<f64>,
    /// Time of the worst value, s.
    pub worst_at_s: f64,
}

/// The smallest remaining margin of one limit family over the whole trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct Margin {
    /// The limit family.
    pub kind: LimitKind,
    /// The limit (for pose soft limits, the bound the margin refers to), SI.
    pub limit: f64,
    /// Smallest margin, SI (negative when violated).
    pub margin: f64,
    /// The leg, pair or DOF where it occurs.
    pub subject: String,
    /// When, s.
    pub at_s: f64,
}

/// The outcome of a pre-flight.
#[derive(Debug, Clone, PartialEq)]
pub struct PreflightReport {
    /// Rig name.
    pub rig: String,
    /// Samples checked.
    pub samples: usize,
    /// Trajectory rate, Hz.
    pub rate_hz: f64,
    /// Trajectory duration, s.
    pub duration_s: f64,
    /// Every violation span, by start time.
    pub violations: Vec<ViolationSpan>,
    /// Smallest margin per limit family, in [`LimitKind`] order.
    pub margins: Vec<Margin>,
}

impl PreflightReport {
    /// True when no limit is violated anywhere.
    pub fn passed(&self) -> bool {
        self.violations.is_empty()
    }
}

#[derive(Debug)]
struct Open {
    span: ViolationSpan,
    last_k: usize,
}

/// Groups violations per check into spans of consecutive samples.
#[derive(Debug, Default)]
struct Spans {
    open: HashMap<Check, Open>,
    closed: Vec<ViolationSpan>,
}

impl Spans {
    fn observe(&mut self, check: Check, k: usize, t: f64, value: Option<f64>, limit: f64) {
        let worse = |a: f64, b: f64| if check.is_upper() { a > b } else { a < b };
        if let Some(o) = self.open.get_mut(&check) {
            if o.last_k + 1 == k {
                o.last_k = k;
                o.span.end_s = t;
                o.span.samples += 1;
                if let Some(v) = value
                    && o.span.worst.is_none_or(|w| worse(v, w))
                {
                    o.span.worst = Some(v);
                    o.span.worst_at_s = t;
                }
                return;
            }
            if let Some(o) = self.open.remove(&check) {
                self.closed.push(o.span);
            }
        }
        self.open.insert(
            check,
            Open {
                span: ViolationSpan {
                    check,
                    start_s: t,
                    end_s: t,
                    samples: 1,
                    limit,
                    worst: value,
                    worst_at_s: t,
                },
                last_k: k,
            },
        );
    }

    fn finish(mut self) -> Vec<ViolationSpan> {
        self.closed.extend(self.open.into_values().map(|o| o.span));
        self.closed
            .sort_by(|a, b| a.start_s.total_cmp(&b.start_s).then(a.check.cmp(&b.check)));
        self.closed
    }
}

/// Smallest margin per family.
#[derive(Debug, Default)]
struct Margins(HashMap<LimitKind, Margin>);

impl Margins {
    fn observe(
        &mut self,
        kind: LimitKind,
        limit: f64,
        margin: f64,
        subject: impl FnOnce() -> String,
        t: f64,
    ) {
        match self.0.get_mut(&kind) {
            Some(m) if margin >= m.margin || margin.is_nan() => {}
            _ => {
                self.0.insert(
                    kind,
                    Margin {
                        kind,
                        limit,
                        margin,
                        subject: subject(),
                        at_s: t,
                    },
                );
            }
        }
    }

    fn finish(self) -> Vec<Margin> {
        let mut v: Vec<Margin> = self.0.into_values().collect();
        v.sort_by_key(|m| m.kind);
        v
    }
}

/// Pre-flight of `trajectory` on the rig of `config`.
pub fn preflight(trajectory: &Trajectory, config: &RigConfig) -> PreflightReport {
    let hexapod = Hexapod::from_config(config);
    preflight_with(
        trajectory,
        &config.name,
        &hexapod,
        &config.geometry.base_axes_in_base,
        &config.geometry.platform_axes_in_platform,
        &config.actuators,
        &config.pose_limits,
    )
}

/// `v > max`, and true for NaN: a NaN always counts as a violation.
fn exceeds(v: f64, max: f64) -> bool {
    v.is_nan() || v > max
}

/// `v < min`, and true for NaN.
fn below(v: f64, min: f64) -> bool {
    v.is_nan() || v < min
}

fn angle_between(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    a.cross(b).norm().atan2(a.dot(b))
}

/// Pre-flight against an explicit hexapod and limits (joint axes are needed to report the
/// deflection of every violating joint, not only the worst one).
pub fn preflight_with(
    trajectory: &Trajectory,
    rig_name: &str,
    hexapod: &Hexapod,
    base_axes: &[Vector3<f64>; LEGS],
    platform_axes: &[Vector3<f64>; LEGS],
    actuators: &ActuatorLimits,
    pose_limits: &PoseLimits,
) -> PreflightReport {
    let lim = *hexapod.limits();
    let rate = trajectory.rate_hz;
    let n = trajectory.len();
    let mut spans = Spans::default();
    let mut margins = Margins::default();
    let mut prev_len: Option<[f64; LEGS]> = None;
    let mut prev_vel = [0.0; LEGS];
    let leg = |i: usize| (i + 1) as u8;
    let vmax = actuators.max_velocity_m_per_s;
    let amax = actuators.max_acceleration_m_per_s2;
    // Acceleration of sample k is known once the velocity of k + 1 is; `accel` records it.
    let accel = |spans: &mut Spans, margins: &mut Margins, k: usize, a: &[f64; LEGS]| {
        let t = k as f64 / rate;
        for (i, &ai) in a.iter().enumerate() {
            if exceeds(ai.abs(), amax) {
                spans.observe(Check::LegAcceleration(leg(i)), k, t, Some(ai.abs()), amax);
            }
            margins.observe(
                LimitKind::LegAcceleration,
                amax,
                amax - ai.abs(),
                || format!("leg {}", i + 1),
                t,
            );
        }
    };
    for k in 0..n {
        let t = trajectory.time_s[k];
        let pose = trajectory.pose_at(k);
        let c = hexapod.check(&pose);
        // Stroke.
        for i in 0..LEGS {
            let l = c.lengths_m[i];
            if c.violations
                .contains(Violation::LegTooShort { leg: leg(i) })
            {
                spans.observe(Check::LegMin(leg(i)), k, t, Some(l), lim.leg_min_length_m);
            }
            if c.violations.contains(Violation::LegTooLong { leg: leg(i) }) {
                spans.observe(Check::LegMax(leg(i)), k, t, Some(l), lim.leg_max_length_m);
            }
            margins.observe(
                LimitKind::LegMin,
                lim.leg_min_length_m,
                l - lim.leg_min_length_m,
                || format!("leg {}", i + 1),
                t,
            );
            margins.observe(
                LimitKind::LegMax,
                lim.leg_max_length_m,
                lim.leg_max_length_m - l,
                || format!("leg {}", i + 1),
                t,
            );
        }
        // Joint cones: per violating joint its own deflection.
        let cone_violated = (1..=LEGS as u8).any(|l| {
            c.violations.contains(Violation::BaseCone { leg: l })
                || c.violations.contains(Violation::PlatformCone { leg: l })
        });
        if cone_violated {
            let s = hexapod.inverse_full(&pose);
            for i in 0..LEGS {
                let u = s.unit_legs_in_base[i];
                if c.violations.contains(Violation::BaseCone { leg: leg(i) }) {
                    let a = angle_between(&u, &base_axes[i].normalize());
                    spans.observe(
                        Check::BaseCone(leg(i)),
                        k,
                        t,
                        Some(a),
                        lim.base_cone_limit_rad,
                    );
                }
                if c.violations
                    .contains(Violation::PlatformCone { leg: leg(i) })
                {
                    let a =
                        angle_between(&-u, &(s.platform_to_base * platform_axes[i].normalize()));
                    spans.observe(
                        Check::PlatformCone(leg(i)),
                        k,
                        t,
                        Some(a),
                        lim.platform_cone_limit_rad,
                    );
                }
            }
        }
        let (bl, pl) = (c.max_base_deflection_leg, c.max_platform_deflection_leg);
        margins.observe(
            LimitKind::BaseCone,
            lim.base_cone_limit_rad,
            lim.base_cone_limit_rad - c.max_base_deflection_rad,
            || format!("leg {bl}"),
            t,
        );
        margins.observe(
            LimitKind::PlatformCone,
            lim.platform_cone_limit_rad,
            lim.platform_cone_limit_rad - c.max_platform_deflection_rad,
            || format!("leg {pl}"),
            t,
        );
        // Clearance: the kinematics reports the distance of the closest pair only.
        for v in c.violations.iter() {
            if let Violation::Clearance { leg_i, leg_j } = v {
                let value = ((leg_i, leg_j) == c.min_clearance_pair).then_some(c.min_clearance_m);
                spans.observe(
                    Check::Clearance(leg_i, leg_j),
                    k,
                    t,
                    value,
                    lim.leg_clearance_m,
                );
            }
        }
        let (ci, cj) = c.min_clearance_pair;
        margins.observe(
            LimitKind::Clearance,
            lim.leg_clearance_m,
            c.min_clearance_m - lim.leg_clearance_m,
            || format!("legs {ci}-{cj}"),
            t,
        );
        // σ guard.
        let sigma = c.conditioning.sigma_min_norm;
        if c.near_singular {
            spans.observe(
                Check::Conditioning,
                k,
                t,
                Some(sigma),
                lim.sigma_min_norm_guard,
            );
        }
        margins.observe(
            LimitKind::Conditioning,
            lim.sigma_min_norm_guard,
            sigma - lim.sigma_min_norm_guard,
            || "platform".into(),
            t,
        );
        // Pose soft limits.
        let q = pose.to_array();
        for d in Dof::ALL {
            let [lo, hi] = pose_limits.min_max[d.index()];
            let v = q[d.index()];
            if below(v, lo) {
                spans.observe(Check::PoseMin(d), k, t, Some(v), lo);
            }
            if exceeds(v, hi) {
                spans.observe(Check::PoseMax(d), k, t, Some(v), hi);
            }
            let (margin, bound) = if v - lo < hi - v {
                (v - lo, lo)
            } else {
                (hi - v, hi)
            };
            margins.observe(LimitKind::Pose(d), bound, margin, || d.name().into(), t);
        }
        // Leg speed (backward difference; at rest before the first sample).
        let len = c.lengths_m;
        let vel: [f64; LEGS] = match prev_len {
            None => [0.0; LEGS],
            Some(p) => std::array::from_fn(|i| (len[i] - p[i]) * rate),
        };
        for (i, &v) in vel.iter().enumerate() {
            if exceeds(v.abs(), vmax) {
                spans.observe(Check::LegVelocity(leg(i)), k, t, Some(v.abs()), vmax);
            }
            margins.observe(
                LimitKind::LegVelocity,
                vmax,
                vmax - v.abs(),
                || format!("leg {}", i + 1),
                t,
            );
        }
        if k > 0 {
            let a: [f64; LEGS] = std::array::from_fn(|i| (vel[i] - prev_vel[i]) * rate);
            accel(&mut spans, &mut margins, k - 1, &a);
        }
        prev_len = Some(len);
        prev_vel = vel;
    }
    if n > 0 {
        // At rest after the last sample: the last velocity must be stopped in one tick.
        let a: [f64; LEGS] = std::array::from_fn(|i| -prev_vel[i] * rate);
        accel(&mut spans, &mut margins, n - 1, &a);
    }
    PreflightReport {
        rig: rig_name.to_string(),
        samples: n,
        rate_hz: rate,
        duration_s: trajectory.duration_s(),
        violations: spans.finish(),
        margins: margins.finish(),
    }
}

fn number(v: f64, unit: &str, scale: f64) -> String {
    let x = v * scale;
    if unit.is_empty() {
        format!("{x:.4}")
    } else {
        format!("{x:.4} {unit}")
    }
}

impl fmt::Display for ViolationSpan {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (what, unit, scale) = self.check.kind().describe();
        let what = match self.check {
            Check::PoseMin(_) => "soft minimum",
            Check::PoseMax(_) => "soft maximum",
            _ => what,
        };
        write!(
            f,
            "{:>10.3} s – {:>10.3} s  {:<9} {} {}: ",
            self.start_s,
            self.end_s,
            self.check.subject(),
            what,
            number(self.limit, unit, scale)
        )?;
        match self.worst {
            Some(w) => write!(
                f,
                "worst {} at {:.3} s",
                number(w, unit, scale),
                self.worst_at_s
            )?,
            None => write!(f, "violated")?,
        }
        write!(
            f,
            " ({} sample{})",
            self.samples,
            if self.samples == 1 { "" } else { "s" }
        )
    }
}

impl fmt::Display for PreflightReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "pre-flight on {}: {} samples, {:.3} s at {} Hz",
            self.rig, self.samples, self.duration_s, self.rate_hz
        )?;
        if self.passed() {
            writeln!(f, "OK: every sample within every limit")?;
        } else {
            writeln!(f, "FAILED: {} violation span(s)", self.violations.len())?;
            for v in &self.violations {
                writeln!(f, "  {v}")?;
            }
        }
        writeln!(f, "smallest margins:")?;
        for m in &self.margins {
            let (what, unit, scale) = m.kind.describe();
            let limit = match m.kind {
                LimitKind::Pose(_) => format!("(nearest bound {})", number(m.limit, unit, scale)),
                _ => number(m.limit, unit, scale),
            };
            writeln!(
                f,
                "  {:<24} {:<29} margin {:>14}  {} at {:.3} s",
                what,
                limit,
                number(m.margin, unit, scale),
                m.subject,
                m.at_s
            )?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::Pose;

    fn lab() -> RigConfig {
        let p =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("rig-configs/lab-hexapod.toml");
        RigConfig::load(&p).unwrap()
    }

    #[test]
    fn own_joint_deflections_agree_with_the_workspace_check() {
        let cfg = lab();
        let hex = Hexapod::from_config(&cfg);
        let g = &cfg.geometry;
        for q in [
            [0.05, -0.03, 0.08, 5.0, -3.0, 4.0],
            [0.0, 0.2, -0.1, -8.0, 6.0, 12.0],
            [-0.1, 0.0, 0.15, 10.0, 0.0, -14.0],
        ] {
            let pose = Pose::from_file_units(q);
            let c = hex.check(&pose);
            let s = hex.inverse_full(&pose);
            let base = (0..LEGS)
                .map(|i| {
                    angle_between(&s.unit_legs_in_base[i], &g.base_axes_in_base[i].normalize())
                })
                .fold(0.0, f64::max);
            let platform = (0..LEGS)
                .map(|i| {
                    angle_between(
                        &-s.unit_legs_in_base[i],
                        &(s.platform_to_base * g.platform_axes_in_platform[i].normalize()),
                    )
                })
                .fold(0.0, f64::max);
            assert!((base - c.max_base_deflection_rad).abs() < 1e-12);
            assert!((platform - c.max_platform_deflection_rad).abs() < 1e-12);
        }
    }

    #[test]
    fn spans_group_consecutive_samples_only() {
        let mut s = Spans::default();
        for k in [3, 4, 5, 9, 10] {
            s.observe(
                Check::LegVelocity(2),
                k,
                k as f64,
                Some(k as f64 * 0.1),
                0.5,
            );
        }
        s.observe(Check::LegMin(1), 4, 4.0, Some(1.3), 1.4);
        s.observe(Check::LegMin(1), 5, 5.0, Some(1.2), 1.4);
        let v = s.finish();
        assert_eq!(v.len(), 3);
        assert_eq!((v[0].start_s, v[0].end_s, v[0].samples), (3.0, 5.0, 3));
        assert_eq!(v[0].worst, Some(0.5));
        assert_eq!(
            (v[1].check, v[1].worst, v[1].worst_at_s),
            (Check::LegMin(1), Some(1.2), 5.0)
        );
        assert_eq!((v[2].start_s, v[2].end_s, v[2].samples), (9.0, 10.0, 2));
    }
}
