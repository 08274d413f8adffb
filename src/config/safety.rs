//! The `[safety]` section (supervisor limits) and the `[control.realtime]` keys (scheduling of
//! the control thread): raw shapes, validated types and their rules.
//!
//! Both are optional in a file: a missing key takes the default documented on its field, so a
//! config written before these keys existed still loads. The shipped configs spell every key
//! out.

use serde::Deserialize;

use super::Problem;

/// Limits the safety supervisor (`control::supervisor`) enforces, SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SafetyLimits {
    /// Largest |boom roll| measured by the IMU while the platform is engaged, rad
    /// (`boom_roll_limit_deg`, default 10°: twice the paper's 5.7° release).
    pub boom_roll_limit_rad: f64,
    /// Oldest usable IMU sample, s (`imu_stale_ms`, default 50 ms: 10 samples at 200 Hz).
    pub imu_stale_s: f64,
    /// Oldest usable LVDT sample, s (`lvdt_stale_ms`, default 50 ms: 5 samples at 100 Hz).
    pub lvdt_stale_s: f64,
    /// Largest |boom-centre displacement| accepted from the LVDT, m (`lvdt_limit_mm`,
    /// default 150 mm: about twice the paper's 70.6 mm RMS).
    pub lvdt_limit_m: f64,
    /// Largest |measured − commanded| leg length, m (`following_error_limit_mm`, default
    /// 4 mm; must be tighter than the drives' own 5 mm window so the daemon reacts first).
    pub following_error_limit_m: f64,
    /// Cycles without fresh drive feedback (TPDO1) before the feedback counts as lost
    /// (`feedback_stale_cycles`, default 3).
    pub feedback_stale_cycles: u32,
    /// Deadline overruns in a row that stop the rig (`overrun_limit`, default 3).
    pub overrun_limit: u32,
    /// Largest distance of a leg from its park length for the platform to count as parked,
    /// m (`park_tolerance_mm`, default 2 mm); engaging needs the platform parked.
    pub park_tolerance_m: f64,
    /// How long the IMU's roll may stay exactly the same while the drives are engaged, s:
    /// past that the IMU counts as frozen and SAF-010 trips (`imu_frozen_ms`, default
    /// 100 ms: 20 samples at 200 Hz; a live EKF never repeats a float).
    pub imu_frozen_s: f64,
    /// How long the LVDT's displacement may stay the same while engaged, s, likewise for
    /// SAF-012 (`lvdt_frozen_ms`, default 1000 ms: a moving boom changes the reading far
    /// sooner; at rest repeats are not counted).
    pub lvdt_frozen_s: f64,
}

impl Default for SafetyLimits {
    fn default() -> Self {
        Self {
            boom_roll_limit_rad: 10f64.to_radians(),
            imu_stale_s: 0.050,
            lvdt_stale_s: 0.050,
            lvdt_limit_m: 0.150,
            following_error_limit_m: 0.004,
            feedback_stale_cycles: 3,
            overrun_limit: 3,
            park_tolerance_m: 0.002,
            imu_frozen_s: 0.100,
            lvdt_frozen_s: 1.0,
        }
    }
}

/// The drives' following-error window (CiA 402 0x6065) the master writes, m; the
/// supervisor's limit must be tighter.
pub const DRIVE_FOLLOWING_ERROR_WINDOW_M: f64 = 0.005;

/// How the control thread asks the OS to schedule it (`[control.realtime]`). Each item is
/// applied only if set; when the OS refuses (no privilege), the daemon warns and runs on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RealtimeConfig {
    /// SCHED_FIFO priority 1..=99 (`priority`; rig practice: 51–98). `None`: normal
    /// scheduling.
    pub priority: Option<u8>,
    /// CPU the control thread is pinned to (`cpu`). `None`: no affinity.
    pub cpu: Option<usize>,
    /// `mlockall(MCL_CURRENT | MCL_FUTURE)` before the loop starts (`lock_memory`, default
    /// false).
    pub lock_memory: bool,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawSafety {
    pub boom_roll_limit_deg: Option<f64>,
    pub imu_stale_ms: Option<f64>,
    pub lvdt_stale_ms: Option<f64>,
    pub lvdt_limit_mm: Option<f64>,
    pub following_error_limit_mm: Option<f64>,
    pub feedback_stale_cycles: Option<i64>,
    pub overrun_limit: Option<i64>,
    pub park_tolerance_mm: Option<f64>,
    pub imu_frozen_ms: Option<f64>,
    pub lvdt_frozen_ms: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawRealtime {
    pub priority: Option<i64>,
    pub cpu: Option<i64>,
    #[serde(default)]
    pub lock_memory: bool,
}

fn fail(problems: &mut Vec<Problem>, key: &str, message: String) {
    problems.push(Problem {
        key: key.to_string(),
        message,
    });
}

/// `v` (file units) within `(low, high]`, converted by `scale`; default when absent.
fn ranged(
    problems: &mut Vec<Problem>,
    key: &str,
    v: Option<f64>,
    (low, high): (f64, f64),
    unit: &str,
    scale: f64,
    default: f64,
) -> f64 {
    match v {
        None => default,
        Some(v) if v.is_finite() && v > low && v <= high => v * scale,
        Some(v) => {
            fail(
                problems,
                key,
                format!("= {v} must be greater than {low} and at most {high} {unit}"),
            );
            default
        }
    }
}

fn count(problems: &mut Vec<Problem>, key: &str, v: Option<i64>, max: i64, default: u32) -> u32 {
    match v {
        None => default,
        Some(v) if (1..=max).contains(&v) => v as u32,
        Some(v) => {
            fail(problems, key, format!("= {v} must be between 1 and {max}"));
            default
        }
    }
}

pub(super) fn safety(problems: &mut Vec<Problem>, raw: Option<&RawSafety>) -> SafetyLimits {
    let d = SafetyLimits::default();
    let Some(r) = raw else { return d };
    let window_mm = DRIVE_FOLLOWING_ERROR_WINDOW_M * 1e3;
    let following_error_limit_m = match r.following_error_limit_mm {
        Some(v) if v.is_finite() && v > 0.0 && v < window_mm => v * 1e-3,
        None => d.following_error_limit_m,
        Some(v) => {
            fail(
                problems,
                "safety.following_error_limit_mm",
                format!(
                    "= {v} must be greater than 0 and below the drives' {window_mm} mm \
                     following-error window"
                ),
            );
            d.following_error_limit_m
        }
    };
    SafetyLimits {
        boom_roll_limit_rad: ranged(
            problems,
            "safety.boom_roll_limit_deg",
            r.boom_roll_limit_deg,
            (0.0, 45.0),
            "deg",
            std::f64::consts::PI / 180.0,
            d.boom_roll_limit_rad,
        ),
        imu_stale_s: ranged(
            problems,
            "safety.imu_stale_ms",
            r.imu_stale_ms,
            (0.0, 1000.0),
            "ms",
            1e-3,
            d.imu_stale_s,
        ),
        lvdt_stale_s: ranged(
            problems,
            "safety.lvdt_stale_ms",
            r.lvdt_stale_ms,
            (0.0, 1000.0),
            "ms",
            1e-3,
            d.lvdt_stale_s,
        ),
        lvdt_limit_m: ranged(
            problems,
            "safety.lvdt_limit_mm",
            r.lvdt_limit_mm,
            (0.0, 1000.0),
            "mm",
            1e-3,
            d.lvdt_limit_m,
        ),
        following_error_limit_m,
        feedback_stale_cycles: count(
            problems,
            "safety.feedback_stale_cycles",
            r.feedback_stale_cycles,
            100,
            d.feedback_stale_cycles,
        ),
        overrun_limit: count(
            problems,
            "safety.overrun_limit",
            r.overrun_limit,
            1000,
            d.overrun_limit,
        ),
        park_tolerance_m: ranged(
            problems,
            "safety.park_tolerance_mm",
            r.park_tolerance_mm,
            (0.0, 50.0),
            "mm",
            1e-3,
            d.park_tolerance_m,
        ),
        imu_frozen_s: ranged(
            problems,
            "safety.imu_frozen_ms",
            r.imu_frozen_ms,
            (0.0, 60_000.0),
            "ms",
            1e-3,
            d.imu_frozen_s,
        ),
        lvdt_frozen_s: ranged(
            problems,
            "safety.lvdt_frozen_ms",
            r.lvdt_frozen_ms,
            (0.0, 60_000.0),
            "ms",
            1e-3,
            d.lvdt_frozen_s,
        ),
    }
}

pub(super) fn realtime(problems: &mut Vec<Problem>, raw: Option<&RawRealtime>) -> RealtimeConfig {
    let Some(r) = raw else {
        return RealtimeConfig::default();
    };
    let priority = match r.priority {
        None => None,
        Some(p) if (1..=99).contains(&p) => Some(p as u8),
        Some(p) => {
            fail(
                problems,
                "control.realtime.priority",
                format!("= {p} must be a SCHED_FIFO priority between 1 and 99"),
            );
            None
        }
    };
    let cpu = match r.cpu {
        None => None,
        Some(c) if (0..=1023).contains(&c) => Some(c as usize),
        Some(c) => {
            fail(
                problems,
                "control.realtime.cpu",
                format!("= {c} must be a CPU number between 0 and 1023"),
            );
            None
        }
    };
    RealtimeConfig {
        priority,
        cpu,
        lock_memory: r.lock_memory,
    }
}
