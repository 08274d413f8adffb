//! Run preparation, outside the tick: the playout (poses at the control rate, faded in and
//! out), the jerk-limited engage move from the park pose to its first pose and the finish move
//! from its last pose back to park, and the pre-flight of all of it.
//!
//! Pre-flight checks every sample of the three parts as one sequence: finite, inside the pose
//! soft limits, reachable (stroke, joint cones, clearance, σ guard), and leg velocity and
//! acceleration (differences of consecutive IK solutions) within the actuator limits. A run
//! that fails is refused with the place and reason; nothing is clipped at run time. A
//! [`PreparedRun`] carries the fingerprint of the rig config it was checked against; the loop
//! refuses to engage a run checked against another config.

use std::fmt;
use std::hash::{Hash, Hasher};

use crate::config::{ActuatorLimits, LEGS, PoseLimits, RigConfig};
use crate::kinematics::{Hexapod, Pose, ViolationSet};
use crate::physics::{PhysicsError, SuspensionParams};

use super::motion::{MotionState, MoveError, MoveLimits, MovePlanner, PoseMove};

/// Longest playout accepted, s (a field log of an hour at most).
pub const MAX_RUN_S: f64 = 3600.0;

/// Time the platform holds neutral before a release, by default, s.
pub const DEFAULT_RELEASE_SETTLE_S: f64 = 2.0;

/// Recording time after a release, by default, s (three damped roll periods).
pub const DEFAULT_RELEASE_RECORD_S: f64 = 15.0;

/// What a step-release test displaces before the release.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ReleaseTarget {
    /// The boom is tilted by this roll, rad, and released.
    Roll {
        /// Tilt, rad.
        roll_rad: f64,
    },
    /// The boom centre is raised by this much, m, and released.
    Lift {
        /// Lift, m.
        lift_m: f64,
    },
}

/// The kind of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RunKind {
    /// A drive signal.
    Signal,
    /// Hold one pose for a time.
    Hold,
    /// A step-release test, platform at neutral.
    Release(ReleaseTarget),
}

impl RunKind {
    /// Stable short name (`signal`, `hold`, `release`).
    pub const fn name(&self) -> &'static str {
        match self {
            Self::Signal => "signal",
            Self::Hold => "hold",
            Self::Release(_) => "release",
        }
    }
}

/// What the run preparation needs of the rig, derived once from a config.
#[derive(Debug, Clone)]
pub struct RunRig {
    /// Kinematics.
    pub hexapod: Hexapod,
    /// Pose soft limits.
    pub pose_limits: PoseLimits,
    /// Leg rate limits.
    pub actuators: ActuatorLimits,
    /// Control period, s.
    pub period_s: f64,
    /// The park pose.
    pub park: Pose,
    /// Fingerprint of everything in the config a pre-flight depends on.
    pub fingerprint: u64,
}

impl RunRig {
    /// From a validated config.
    pub fn from_config(cfg: &RigConfig) -> Self {
        Self {
            hexapod: Hexapod::from_config(cfg),
            pose_limits: cfg.pose_limits,
            actuators: cfg.actuators,
            period_s: cfg.control_period_s(),
            park: Pose::from_array(cfg.park_pose),
            fingerprint: fingerprint(cfg),
        }
    }
}

/// A hash of the config values a pre-flight depends on: geometry, workspace and actuator
/// limits, pose limits, park pose, control rate. Allocation-free.
pub fn fingerprint(cfg: &RigConfig) -> u64 {
    let mut h = std::collections::hash_map::DefaultHasher::new();
    let mut f = |v: f64| v.to_bits().hash(&mut h);
    let g = &cfg.geometry;
    for i in 0..LEGS {
        for v in [
            &g.base_joints_in_base_m[i],
            &g.platform_joints_in_platform_m[i],
            &g.base_axes_in_base[i],
            &g.platform_axes_in_platform[i],
        ] {
            v.iter().for_each(|c| f(*c));
        }
    }
    f(g.neutral_height_m);
    f(g.characteristic_length_m);
    let l = &cfg.limits;
    for v in [
        l.leg_min_length_m,
        l.leg_max_length_m,
        l.base_cone_limit_rad,
        l.platform_cone_limit_rad,
        l.leg_clearance_m,
        l.sigma_min_norm_guard,
    ] {
        f(v);
    }
    let a = &cfg.actuators;
    for v in [
        a.max_velocity_m_per_s,
        a.max_acceleration_m_per_s2,
        a.max_jerk_m_per_s3,
    ] {
        f(v);
    }
    cfg.pose_limits.min_max.iter().flatten().for_each(|v| f(*v));
    cfg.park_pose.iter().for_each(|v| f(*v));
    f(cfg.control_rate_hz);
    h.finish()
}

/// Which part of a run a pre-flight failure is in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunPart {
    /// The engage move from park to the first pose.
    Engage,
    /// The playout.
    Playout,
    /// The finish move from the last pose to park.
    Finish,
}

impl RunPart {
    /// Name for messages.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Engage => "engage move",
            Self::Playout => "playout",
            Self::Finish => "finish move",
        }
    }
}

/// What failed at a sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PreflightFailure {
    /// No samples.
    Empty,
    /// Longer than a run may be ([`MAX_RUN_S`]).
    TooLong {
        /// The run's length, s.
        duration_s: f64,
        /// The limit, s.
        limit_s: f64,
    },
    /// A parameter out of range.
    BadParameter {
        /// Which parameter.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// A coordinate is NaN or infinite.
    NonFinite,
    /// A DOF outside its soft limit.
    PoseLimit {
        /// The DOF's config key.
        dof: &'static str,
        /// The value (m or rad).
        value: f64,
        /// The limits (m or rad).
        min_max: [f64; 2],
    },
    /// Unreachable: stroke, cones, clearance, or σ guard.
    Workspace {
        /// Violated limits.
        violations: ViolationSet,
        /// σ guard failed.
        near_singular: bool,
    },
    /// A leg faster than the actuator limit.
    LegVelocity {
        /// Leg 1..6.
        leg: u8,
        /// |velocity|, m/s.
        value_m_per_s: f64,
        /// Limit, m/s.
        limit_m_per_s: f64,
    },
    /// A leg accelerating harder than the actuator limit.
    LegAcceleration {
        /// Leg 1..6.
        leg: u8,
        /// |acceleration|, m/s².
        value_m_per_s2: f64,
        /// Limit, m/s².
        limit_m_per_s2: f64,
    },
    /// The engage or finish move could not be planned.
    Move(MoveError),
}

impl PreflightFailure {
    /// A limit checked at every sample (pose, workspace, leg speed and acceleration), as the
    /// trajectory report checks them too.
    pub fn is_sample_limit(&self) -> bool {
        matches!(
            self,
            Self::NonFinite
                | Self::PoseLimit { .. }
                | Self::Workspace { .. }
                | Self::LegVelocity { .. }
                | Self::LegAcceleration { .. }
        )
    }
}

/// Why a run was refused, and where.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("pre-flight failed in the {} at sample {sample} (t = {time_s:.3} s): {failure}", part.name())]
pub struct PreflightError {
    /// The part of the run.
    pub part: RunPart,
    /// Sample index within the part.
    pub sample: usize,
    /// Time of the sample within the part, s.
    pub time_s: f64,
    /// What failed.
    pub failure: PreflightFailure,
}

impl fmt::Display for PreflightFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::Empty => f.write_str("no samples"),
            Self::TooLong {
                duration_s,
                limit_s,
            } => write!(f, "{duration_s:.3} s long, above the {limit_s} s run limit"),
            Self::BadParameter { name, value } => write!(f, "{name} = {value} is out of range"),
            Self::NonFinite => f.write_str("pose is not finite"),
            Self::PoseLimit {
                dof,
                value,
                min_max,
            } => write!(
                f,
                "{dof} = {value} outside its soft limits [{}, {}] (SI units)",
                min_max[0], min_max[1]
            ),
            Self::Workspace {
                violations,
                near_singular,
            } => write!(
                f,
                "unreachable ({violations}{})",
                if near_singular { " J:sigma_min" } else { "" }
            ),
            Self::LegVelocity {
                leg,
                value_m_per_s,
                limit_m_per_s,
            } => write!(
                f,
                "leg {leg} speed {value_m_per_s:.4} m/s above {limit_m_per_s} m/s"
            ),
            Self::LegAcceleration {
                leg,
                value_m_per_s2,
                limit_m_per_s2,
            } => write!(
                f,
                "leg {leg} acceleration {value_m_per_s2:.3} m/s² above {limit_m_per_s2} m/s²"
            ),
            Self::Move(e) => write!(f, "{e}"),
        }
    }
}

/// Largest leg speed and acceleration met in a pre-flight, for the run metadata.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PreflightReport {
    /// Samples checked (engage + playout + finish).
    pub samples: usize,
    /// Largest |leg velocity|, m/s.
    pub max_leg_velocity_m_per_s: f64,
    /// Largest |leg acceleration|, m/s².
    pub max_leg_acceleration_m_per_s2: f64,
}

/// A run ready to be played: the playout, its engage and finish moves, all pre-flighted.
#[derive(Debug, Clone)]
pub struct PreparedRun {
    kind: RunKind,
    poses: Vec<Pose>,
    fade_samples: usize,
    release_sample: Option<usize>,
    engage: PoseMove,
    finish: PoseMove,
    fingerprint: u64,
    report: PreflightReport,
    model_params: Option<SuspensionParams>,
}

/// Quintic fade weight w = 10τ³ − 15τ⁴ + 6τ⁵ (zero slope and curvature at both ends).
pub fn quintic_fade(tau: f64) -> f64 {
    let t = tau.clamp(0.0, 1.0);
    t * t * t * (10.0 + t * (-15.0 + 6.0 * t))
}

/// Fades the excursion of every pose in and out over `fade_samples` samples each, in place.
pub fn apply_fade(poses: &mut [Pose], fade_samples: usize) {
    let n = poses.len();
    if fade_samples == 0 || n == 0 {
        return;
    }
    for (k, p) in poses.iter_mut().enumerate() {
        let from_start = k as f64 / fade_samples as f64;
        let to_end = (n - 1 - k) as f64 / fade_samples as f64;
        let w = quintic_fade(from_start.min(to_end));
        if w < 1.0 {
            *p = Pose::from_array(p.to_array().map(|v| v * w));
        }
    }
}

impl PreparedRun {
    /// A drive-signal run: `poses` at the control rate, faded in and out over `fade_s`
    /// (excursions scaled by the quintic weight), with its engage and finish moves.
    pub fn signal(rig: &RunRig, mut poses: Vec<Pose>, fade_s: f64) -> Result<Self, PreflightError> {
        let bad = |name, value| PreflightError {
            part: RunPart::Playout,
            sample: 0,
            time_s: 0.0,
            failure: PreflightFailure::BadParameter { name, value },
        };
        if !(fade_s.is_finite() && fade_s >= 0.0) {
            return Err(bad("fade_s", fade_s));
        }
        let fade_samples = (fade_s / rig.period_s).round() as usize;
        if 2 * fade_samples > poses.len() {
            return Err(bad("fade_s", fade_s));
        }
        apply_fade(&mut poses, fade_samples);
        Self::build(rig, RunKind::Signal, poses, fade_samples, None)
    }

    /// A drive-signal run whose playout `trajectory_report` has pre-flighted sample by sample
    /// already (the one pre-flight, `control::preflight`): only the run length, the engage
    /// and finish moves and the joins to the playout are checked here. Only for a report of
    /// exactly these poses, which must have passed for the run to be played.
    pub(crate) fn signal_after_report(
        rig: &RunRig,
        poses: Vec<Pose>,
        trajectory_report: &crate::signal::preflight::PreflightReport,
    ) -> Result<Self, PreflightError> {
        let mut run = Self::build_checked(rig, RunKind::Signal, poses, 0, None, false)?;
        // The playout's largest leg speed and acceleration, from the report's margins.
        for m in &trajectory_report.margins {
            let worst = m.limit - m.margin;
            match m.kind {
                crate::signal::preflight::LimitKind::LegVelocity => {
                    let r = &mut run.report.max_leg_velocity_m_per_s;
                    *r = r.max(worst);
                }
                crate::signal::preflight::LimitKind::LegAcceleration => {
                    let r = &mut run.report.max_leg_acceleration_m_per_s2;
                    *r = r.max(worst);
                }
                _ => {}
            }
        }
        run.report.samples += trajectory_report.samples.saturating_sub(2);
        Ok(run)
    }

    /// Hold `pose` for `duration_s`.
    pub fn hold(rig: &RunRig, pose: Pose, duration_s: f64) -> Result<Self, PreflightError> {
        let n = samples_for(rig, "duration_s", duration_s)?;
        Self::build(rig, RunKind::Hold, vec![pose; n], 0, None)
    }

    /// A step-release test: the platform holds neutral for `settle_s`, the release is asked
    /// for (the boom released from `target`), and `record_s` of free response follow.
    pub fn release(
        rig: &RunRig,
        target: ReleaseTarget,
        settle_s: f64,
        record_s: f64,
    ) -> Result<Self, PreflightError> {
        let value = match target {
            ReleaseTarget::Roll { roll_rad } => roll_rad,
            ReleaseTarget::Lift { lift_m } => lift_m,
        };
        if !(value.is_finite() && value != 0.0) {
            return Err(PreflightError {
                part: RunPart::Playout,
                sample: 0,
                time_s: 0.0,
                failure: PreflightFailure::BadParameter {
                    name: "release target",
                    value,
                },
            });
        }
        let settle = samples_for(rig, "settle_s", settle_s)?;
        let record = samples_for(rig, "record_s", record_s)?;
        Self::build(
            rig,
            RunKind::Release(target),
            vec![Pose::NEUTRAL; settle + record],
            0,
            Some(settle),
        )
    }

    /// **Fault injection only**: a run marked as pre-flighted against `rig` without any
    /// check, standing for a pre-flight bug or a corrupted run. It exists so the tick's own
    /// setpoint rules (SAF-001…SAF-005) can be shown to catch what pre-flight should have;
    /// the daemon never builds runs this way.
    pub fn bypass_preflight(rig: &RunRig, kind: RunKind, poses: Vec<Pose>) -> Self {
        let mut planner = MovePlanner::new(rig.period_s);
        let mut engage = PoseMove::new();
        let mut finish = PoseMove::new();
        let first = poses.first().copied().unwrap_or(rig.park);
        let last = poses.last().copied().unwrap_or(rig.park);
        for (from, to, out) in [
            (rig.park, first, &mut engage),
            (last, rig.park, &mut finish),
        ] {
            let from = MotionState::at_rest(from);
            let limits = MoveLimits::for_move(&rig.hexapod, &rig.actuators, &from, &to);
            // A failed plan leaves an empty move: the tick's rules see whatever comes out.
            let _ = planner.plan(&from, &to, &limits, out);
        }
        Self {
            kind,
            poses,
            fade_samples: 0,
            release_sample: None,
            engage,
            finish,
            fingerprint: rig.fingerprint,
            report: PreflightReport::default(),
            model_params: None,
        }
    }

    fn build(
        rig: &RunRig,
        kind: RunKind,
        poses: Vec<Pose>,
        fade_samples: usize,
        release_sample: Option<usize>,
    ) -> Result<Self, PreflightError> {
        Self::build_checked(rig, kind, poses, fade_samples, release_sample, true)
    }

    /// [`Self::build`]; `check_playout` false checks only the playout's first and last
    /// samples (their joins to the engage and finish moves): for a playout pre-flighted
    /// sample by sample already.
    fn build_checked(
        rig: &RunRig,
        kind: RunKind,
        poses: Vec<Pose>,
        fade_samples: usize,
        release_sample: Option<usize>,
        check_playout: bool,
    ) -> Result<Self, PreflightError> {
        let fail = |part, sample, failure| PreflightError {
            part,
            sample,
            time_s: sample as f64 * rig.period_s,
            failure,
        };
        let (Some(&first), Some(&last)) = (poses.first(), poses.last()) else {
            return Err(fail(RunPart::Playout, 0, PreflightFailure::Empty));
        };
        if poses.len() as f64 * rig.period_s > MAX_RUN_S {
            return Err(fail(
                RunPart::Playout,
                0,
                PreflightFailure::TooLong {
                    duration_s: poses.len() as f64 * rig.period_s,
                    limit_s: MAX_RUN_S,
                },
            ));
        }
        let mut planner = MovePlanner::new(rig.period_s);
        let mut engage = PoseMove::new();
        let mut finish = PoseMove::new();
        for (part, from, to, out) in [
            (RunPart::Engage, rig.park, first, &mut engage),
            (RunPart::Finish, last, rig.park, &mut finish),
        ] {
            let from = MotionState::at_rest(from);
            let limits = MoveLimits::for_move(&rig.hexapod, &rig.actuators, &from, &to);
            planner
                .plan(&from, &to, &limits, out)
                .map_err(|e| fail(part, 0, PreflightFailure::Move(e)))?;
        }
        let mut check = SequenceCheck::new(rig);
        check.push_move(&engage, RunPart::Engage)?;
        if check_playout {
            for (k, p) in poses.iter().enumerate() {
                check
                    .push(p)
                    .map_err(|failure| fail(RunPart::Playout, k, failure))?;
            }
            check.push_move(&finish, RunPart::Finish)?;
        } else {
            // The engage move ends at rest on the first sample and the finish move starts
            // at rest from the last: each join is checked as its own sequence.
            check
                .push(&first)
                .map_err(|failure| fail(RunPart::Playout, 0, failure))?;
            let mut tail = SequenceCheck::new(rig);
            tail.push(&last)
                .map_err(|failure| fail(RunPart::Playout, poses.len() - 1, failure))?;
            tail.push_move(&finish, RunPart::Finish)?;
            check.absorb(&tail);
        }
        Ok(Self {
            kind,
            poses,
            fade_samples,
            release_sample,
            engage,
            finish,
            fingerprint: rig.fingerprint,
            report: check.report,
            model_params: None,
        })
    }

    /// The run with the live comparison's model on `params` instead of the rig config's
    /// set, for this run only (a test engineer comparing parameter sets against the same
    /// measured boom). Checked here, so the tick's switch cannot fail.
    pub fn with_model_params(mut self, params: SuspensionParams) -> Result<Self, PhysicsError> {
        params.validate()?;
        self.model_params = Some(params);
        Ok(self)
    }

    /// The model parameters of this run, if not the rig config's.
    pub fn model_params(&self) -> Option<&SuspensionParams> {
        self.model_params.as_ref()
    }

    /// The run's kind.
    pub fn kind(&self) -> RunKind {
        self.kind
    }

    /// The playout poses at the control rate.
    pub fn poses(&self) -> &[Pose] {
        &self.poses
    }

    /// Samples of fade-in (and of fade-out) at the ends of the playout.
    pub fn fade_samples(&self) -> usize {
        self.fade_samples
    }

    /// Playout sample at which a release test asks for the release.
    pub fn release_sample(&self) -> Option<usize> {
        self.release_sample
    }

    /// The engage move (park → first pose).
    pub fn engage_move(&self) -> &PoseMove {
        &self.engage
    }

    /// The finish move (last pose → park).
    pub fn finish_move(&self) -> &PoseMove {
        &self.finish
    }

    /// Fingerprint of the config the run was checked against.
    pub fn fingerprint(&self) -> u64 {
        self.fingerprint
    }

    /// Figures of the pre-flight.
    pub fn report(&self) -> PreflightReport {
        self.report
    }

    /// Playout duration, s, at `period_s` per sample.
    pub fn duration_s(&self, period_s: f64) -> f64 {
        self.poses.len() as f64 * period_s
    }
}

fn samples_for(rig: &RunRig, name: &'static str, seconds: f64) -> Result<usize, PreflightError> {
    if !(seconds.is_finite() && seconds > 0.0 && seconds <= MAX_RUN_S) {
        return Err(PreflightError {
            part: RunPart::Playout,
            sample: 0,
            time_s: 0.0,
            failure: PreflightFailure::BadParameter {
                name,
                value: seconds,
            },
        });
    }
    Ok(((seconds / rig.period_s).round() as usize).max(1))
}

/// Checks a sequence of poses at the control rate, one after the other.
struct SequenceCheck<'a> {
    rig: &'a RunRig,
    prev_lengths: Option<[f64; LEGS]>,
    prev_velocity: [f64; LEGS],
    report: PreflightReport,
}

impl<'a> SequenceCheck<'a> {
    fn new(rig: &'a RunRig) -> Self {
        Self {
            rig,
            prev_lengths: None,
            prev_velocity: [0.0; LEGS],
            report: PreflightReport::default(),
        }
    }

    /// Takes `other`'s counts and maxima into this report.
    fn absorb(&mut self, other: &SequenceCheck<'_>) {
        let (r, o) = (&mut self.report, &other.report);
        r.samples += o.samples;
        r.max_leg_velocity_m_per_s = r.max_leg_velocity_m_per_s.max(o.max_leg_velocity_m_per_s);
        r.max_leg_acceleration_m_per_s2 = r
            .max_leg_acceleration_m_per_s2
            .max(o.max_leg_acceleration_m_per_s2);
    }

    fn push_move(&mut self, m: &PoseMove, part: RunPart) -> Result<(), PreflightError> {
        let n = (m.duration_s() / self.rig.period_s).ceil() as usize;
        for k in 0..=n {
            let pose = m.sample(k as f64 * self.rig.period_s).pose;
            self.push(&pose).map_err(|failure| PreflightError {
                part,
                sample: k,
                time_s: k as f64 * self.rig.period_s,
                failure,
            })?;
        }
        Ok(())
    }

    fn push(&mut self, pose: &Pose) -> Result<(), PreflightFailure> {
        self.report.samples += 1;
        check_pose(self.rig, pose)?;
        let lengths = self.rig.hexapod.inverse(pose);
        let dt = self.rig.period_s;
        if let Some(prev) = self.prev_lengths {
            let a = &self.rig.actuators;
            for i in 0..LEGS {
                let v = (lengths[i] - prev[i]) / dt;
                let acc = (v - self.prev_velocity[i]) / dt;
                self.report.max_leg_velocity_m_per_s =
                    self.report.max_leg_velocity_m_per_s.max(v.abs());
                self.report.max_leg_acceleration_m_per_s2 =
                    self.report.max_leg_acceleration_m_per_s2.max(acc.abs());
                if v.abs() > a.max_velocity_m_per_s {
                    return Err(PreflightFailure::LegVelocity {
                        leg: i as u8 + 1,
                        value_m_per_s: v.abs(),
                        limit_m_per_s: a.max_velocity_m_per_s,
                    });
                }
                if acc.abs() > a.max_acceleration_m_per_s2 {
                    return Err(PreflightFailure::LegAcceleration {
                        leg: i as u8 + 1,
                        value_m_per_s2: acc.abs(),
                        limit_m_per_s2: a.max_acceleration_m_per_s2,
                    });
                }
                self.prev_velocity[i] = v;
            }
        }
        self.prev_lengths = Some(lengths);
        Ok(())
    }
}

/// Finite, inside the pose soft limits, reachable: the per-pose part of pre-flight, also the
/// supervisor's per-setpoint check. Allocation-free.
pub fn check_pose(rig: &RunRig, pose: &Pose) -> Result<(), PreflightFailure> {
    if !pose.is_finite() {
        return Err(PreflightFailure::NonFinite);
    }
    if let Some(f) = pose_limit_failure(&rig.pose_limits, pose) {
        return Err(f);
    }
    let c = rig.hexapod.check(pose);
    if !c.is_reachable() {
        return Err(PreflightFailure::Workspace {
            violations: c.violations,
            near_singular: c.near_singular,
        });
    }
    Ok(())
}

/// The first DOF of `pose` outside `limits`, if any.
pub fn pose_limit_failure(limits: &PoseLimits, pose: &Pose) -> Option<PreflightFailure> {
    let v = pose.to_array();
    (0..6).find_map(|k| {
        let [lo, hi] = limits.min_max[k];
        (!(v[k] >= lo && v[k] <= hi)).then_some(PreflightFailure::PoseLimit {
            dof: PoseLimits::DOF_KEYS[k],
            value: v[k],
            min_max: [lo, hi],
        })
    })
}
