//! Validation of the raw config shapes into typed values. Every rule pushes a [`Problem`]
//! naming the key path; all problems are collected so one run of `rigctl config check` shows
//! them all.

use nalgebra::Vector3;

use super::raw::*;
use super::*;

/// Collects problems while values are converted.
pub(super) struct Checker {
    problems: Vec<Problem>,
}

impl Checker {
    pub(super) fn fail(&mut self, key: impl Into<String>, message: impl Into<String>) {
        self.problems.push(Problem {
            key: key.into(),
            message: message.into(),
        });
    }

    /// A finite number strictly above zero.
    pub(super) fn positive(&mut self, key: &str, v: f64) -> bool {
        if !v.is_finite() || v <= 0.0 {
            self.fail(key, format!("= {v} must be a finite number greater than 0"));
            return false;
        }
        true
    }

    pub(super) fn finite(&mut self, key: &str, v: f64) -> bool {
        if !v.is_finite() {
            self.fail(key, format!("= {v} must be a finite number"));
            return false;
        }
        true
    }

    fn vec3(&mut self, key: &str, v: &[f64]) -> Option<Vector3<f64>> {
        if v.len() != 3 {
            self.fail(
                key,
                format!("has {} numbers, expected 3 (x, y, z)", v.len()),
            );
            return None;
        }
        if v.iter().any(|c| !c.is_finite()) {
            self.fail(key, format!("= {v:?} must hold finite numbers"));
            return None;
        }
        Some(Vector3::new(v[0], v[1], v[2]))
    }

    fn points6(&mut self, key: &str, pts: &[Vec<f64>]) -> Option<[Vector3<f64>; LEGS]> {
        if pts.len() != LEGS {
            self.fail(
                key,
                format!("has {} points, expected {LEGS} (legs 1..6)", pts.len()),
            );
            return None;
        }
        let mut out = [Vector3::zeros(); LEGS];
        let mut ok = true;
        for (i, p) in pts.iter().enumerate() {
            match self.vec3(&format!("{key}[{i}]"), p) {
                Some(v) => out[i] = v,
                None => ok = false,
            }
        }
        ok.then_some(out)
    }
}

pub(super) fn validate(raw: RawRig) -> Result<RigConfig, Vec<Problem>> {
    let mut c = Checker {
        problems: Vec::new(),
    };
    if raw.schema != SCHEMA {
        c.fail(
            "schema",
            format!(
                "= \"{}\" is not supported (expected \"{SCHEMA}\")",
                raw.schema
            ),
        );
    }
    if raw.name.trim().is_empty() {
        c.fail("name", "must not be empty");
    }
    let backend = backend(&mut c, &raw.backend, raw.can.as_ref());
    let limits = workspace(&mut c, &raw.actuators, &raw.workspace);
    let actuators = actuator_rates(&mut c, &raw.actuators);
    let geometry = geometry(&mut c, &raw.geometry);
    if let (Some(g), Some(l)) = (&geometry, &limits) {
        neutral_legs(&mut c, g, l);
    }
    let legs = legs(&mut c, &raw.legs, limits.as_ref());
    let before_rate = c.problems.len();
    let control_rate_hz = control_rate(&mut c, raw.control.rate_hz);
    if c.problems.len() == before_rate {
        bus_budget(&mut c, backend.as_ref(), control_rate_hz);
    }
    let pose_limits = pose_limits(&mut c, &raw.pose_limits);
    let park_pose = park_pose(&mut c, &raw.park_pose, pose_limits.as_ref());
    let imu = sensors::imu(&mut c, &raw.sensors.imu);
    let lvdt = sensors::lvdt(&mut c, &raw.sensors.lvdt);
    let suspension = suspension(&mut c, &raw.suspension);
    let mock = super::mock::mock(&mut c, raw.mock.as_ref());
    let safety = super::safety::safety(&mut c.problems, raw.safety.as_ref());
    let realtime = super::safety::realtime(&mut c.problems, raw.control.realtime.as_ref());
    let api = super::service::api(&mut c, raw.api.as_ref());
    let recording = super::service::recording(&mut c, raw.recording.as_ref());

    match (
        backend,
        geometry,
        limits,
        legs,
        pose_limits,
        imu,
        lvdt,
        suspension,
        api,
        recording,
        c.problems.is_empty(),
    ) {
        (
            Some(backend),
            Some(geometry),
            Some(limits),
            Some(legs),
            Some(pose_limits),
            Some(imu),
            Some(lvdt),
            Some(suspension),
            Some(api),
            Some(recording),
            true,
        ) => Ok(RigConfig {
            name: raw.name,
            description: raw.description,
            backend,
            geometry,
            limits,
            actuators,
            legs,
            control_rate_hz,
            pose_limits,
            park_pose,
            imu,
            lvdt,
            suspension,
            mock,
            safety,
            realtime,
            api,
            recording,
        }),
        _ => Err(c.problems),
    }
}

fn backend(c: &mut Checker, b: &RawBackend, can: Option<&RawCan>) -> Option<Backend> {
    match b.kind.as_str() {
        "mock" => {
            if can.is_some() {
                c.fail("can", "must not be set with backend.kind = \"mock\"");
            }
            Some(Backend::Mock)
        }
        "hardware" => {
            let Some(can) = can else {
                c.fail(
                    "can",
                    "section is required with backend.kind = \"hardware\"",
                );
                return None;
            };
            let mut ok = true;
            if can.interface.trim().is_empty() || can.interface.len() > 15 {
                c.fail(
                    "can.interface",
                    format!(
                        "= \"{}\" must be a network interface name of 1..15 characters",
                        can.interface
                    ),
                );
                ok = false;
            }
            const BITRATES: [i64; 8] = [
                10_000, 20_000, 50_000, 125_000, 250_000, 500_000, 800_000, 1_000_000,
            ];
            if !BITRATES.contains(&can.bitrate) {
                c.fail(
                    "can.bitrate",
                    format!("= {} is not a CiA 301 bit rate ({BITRATES:?})", can.bitrate),
                );
                ok = false;
            }
            ok.then(|| Backend::Hardware {
                can_interface: can.interface.clone(),
                can_bitrate: can.bitrate as u32,
            })
        }
        other => {
            c.fail(
                "backend.kind",
                format!("= \"{other}\" is unknown (expected \"hardware\" or \"mock\")"),
            );
            None
        }
    }
}

fn workspace(c: &mut Checker, a: &RawActuators, w: &RawWorkspace) -> Option<WorkspaceLimits> {
    let mut ok = c.positive("actuators.min_length_m", a.min_length_m);
    ok &= c.positive("actuators.max_length_m", a.max_length_m);
    if ok && a.max_length_m <= a.min_length_m {
        c.fail(
            "actuators.max_length_m",
            format!(
                "= {} must be greater than min_length_m = {}",
                a.max_length_m, a.min_length_m
            ),
        );
        ok = false;
    }
    for (key, v) in [
        ("workspace.base_cone_limit_deg", w.base_cone_limit_deg),
        (
            "workspace.platform_cone_limit_deg",
            w.platform_cone_limit_deg,
        ),
    ] {
        if !(v.is_finite() && v > 0.0 && v < 90.0) {
            c.fail(
                key,
                format!("= {v} must be greater than 0 and less than 90 degrees"),
            );
            ok = false;
        }
    }
    if !(w.leg_clearance_m.is_finite() && w.leg_clearance_m >= 0.0) {
        c.fail(
            "workspace.leg_clearance_m",
            format!(
                "= {} must be a finite number of at least 0",
                w.leg_clearance_m
            ),
        );
        ok = false;
    }
    if !(w.sigma_min_norm_guard.is_finite()
        && w.sigma_min_norm_guard > 0.0
        && w.sigma_min_norm_guard <= 1.0)
    {
        c.fail(
            "workspace.sigma_min_norm_guard",
            format!(
                "= {} must be greater than 0 and at most 1",
                w.sigma_min_norm_guard
            ),
        );
        ok = false;
    }
    ok.then(|| WorkspaceLimits {
        leg_min_length_m: a.min_length_m,
        leg_max_length_m: a.max_length_m,
        base_cone_limit_rad: w.base_cone_limit_deg.to_radians(),
        platform_cone_limit_rad: w.platform_cone_limit_deg.to_radians(),
        leg_clearance_m: w.leg_clearance_m,
        sigma_min_norm_guard: w.sigma_min_norm_guard,
    })
}

fn actuator_rates(c: &mut Checker, a: &RawActuators) -> ActuatorLimits {
    c.positive("actuators.max_velocity_m_per_s", a.max_velocity_m_per_s);
    c.positive(
        "actuators.max_acceleration_m_per_s2",
        a.max_acceleration_m_per_s2,
    );
    c.positive("actuators.max_jerk_m_per_s3", a.max_jerk_m_per_s3);
    ActuatorLimits {
        max_velocity_m_per_s: a.max_velocity_m_per_s,
        max_acceleration_m_per_s2: a.max_acceleration_m_per_s2,
        max_jerk_m_per_s3: a.max_jerk_m_per_s3,
    }
}

/// Joint angles of the radius + pair half-angle generator (kinematics notes, section 2).
fn layout_points(l: &RawLayout) -> ([Vector3<f64>; LEGS], [Vector3<f64>; LEGS]) {
    let (bb, bp) = (
        l.base_pair_half_angle_deg.to_radians(),
        l.platform_pair_half_angle_deg.to_radians(),
    );
    let mut base = [Vector3::zeros(); LEGS];
    let mut platform = [Vector3::zeros(); LEGS];
    for (k, (b, p)) in base.iter_mut().zip(platform.iter_mut()).enumerate() {
        let i = k + 1; // leg number 1..6
        let sign = if i % 2 == 0 { 1.0 } else { -1.0 }; // (−1)^i
        let alpha = (120.0 * ((i - 1) / 2) as f64).to_radians() + sign * bb;
        let gamma = (60.0 * (2.0 * (i / 2) as f64 - 1.0)).to_radians() - sign * bp;
        *b = Vector3::new(
            l.base_radius_m * alpha.cos(),
            l.base_radius_m * alpha.sin(),
            0.0,
        );
        *p = Vector3::new(
            l.platform_radius_m * gamma.cos(),
            l.platform_radius_m * gamma.sin(),
            0.0,
        );
    }
    (base, platform)
}

fn unit_axes(c: &mut Checker, key: &str, axes: &[Vec<f64>]) -> Option<[Vector3<f64>; LEGS]> {
    let pts = c.points6(key, axes)?;
    let mut ok = true;
    for (i, a) in pts.iter().enumerate() {
        if (a.norm() - 1.0).abs() > 1e-6 {
            c.fail(
                format!("{key}[{i}]"),
                format!("has length {} but must be a unit vector", a.norm()),
            );
            ok = false;
        }
    }
    ok.then(|| pts.map(|a| a.normalize()))
}

fn geometry(c: &mut Checker, g: &RawGeometry) -> Option<Geometry> {
    let h0_ok = c.positive("geometry.neutral_height_m", g.neutral_height_m);
    let (base, platform, base_axes, platform_axes, char_len) = match (&g.layout, &g.joints) {
        (Some(_), Some(_)) | (None, None) => {
            c.fail(
                "geometry",
                "must have exactly one of [geometry.layout] or [geometry.joints]",
            );
            return None;
        }
        (Some(l), None) => {
            let mut ok = c.positive("geometry.layout.base_radius_m", l.base_radius_m);
            ok &= c.positive("geometry.layout.platform_radius_m", l.platform_radius_m);
            for (key, v) in [
                (
                    "geometry.layout.base_pair_half_angle_deg",
                    l.base_pair_half_angle_deg,
                ),
                (
                    "geometry.layout.platform_pair_half_angle_deg",
                    l.platform_pair_half_angle_deg,
                ),
            ] {
                if !(v.is_finite() && v > 0.0 && v < 60.0) {
                    c.fail(
                        key,
                        format!("= {v} must be greater than 0 and less than 60 degrees"),
                    );
                    ok = false;
                }
            }
            let sum = l.base_pair_half_angle_deg + l.platform_pair_half_angle_deg;
            if ok && (sum - 60.0).abs() < 1e-6 {
                c.fail(
                    "geometry.layout.platform_pair_half_angle_deg",
                    format!(
                        "= {}: the two half-angles add up to 60 degrees, which puts every leg \
                         in a radial plane (singular in yaw everywhere)",
                        l.platform_pair_half_angle_deg
                    ),
                );
                ok = false;
            }
            if !ok {
                return None;
            }
            let (b, p) = layout_points(l);
            (b, p, None, None, l.platform_radius_m)
        }
        (None, Some(j)) => {
            let base = c.points6("geometry.joints.base_m", &j.base_m);
            let platform = c.points6("geometry.joints.platform_m", &j.platform_m);
            let base_axes = j
                .base_axes
                .as_ref()
                .map(|a| unit_axes(c, "geometry.joints.base_axes", a));
            let platform_axes = j
                .platform_axes
                .as_ref()
                .map(|a| unit_axes(c, "geometry.joints.platform_axes", a));
            let (Some(base), Some(platform)) = (base, platform) else {
                return None;
            };
            if matches!(base_axes, Some(None)) || matches!(platform_axes, Some(None)) {
                return None;
            }
            let mean_radius = platform.iter().map(|p| p.xy().norm()).sum::<f64>() / LEGS as f64;
            let char_len = match j.characteristic_length_m {
                Some(v) => {
                    if !c.positive("geometry.joints.characteristic_length_m", v) {
                        return None;
                    }
                    v
                }
                None => mean_radius,
            };
            (
                base,
                platform,
                base_axes.flatten(),
                platform_axes.flatten(),
                char_len,
            )
        }
    };
    let key_of = |which: &str| match (&g.layout, which) {
        (Some(_), _) => "geometry.layout".to_string(),
        (None, w) => format!("geometry.joints.{w}"),
    };
    let mut ok = h0_ok;
    for (name, pts) in [("base_m", &base), ("platform_m", &platform)] {
        for i in 0..LEGS {
            for j in i + 1..LEGS {
                if (pts[i] - pts[j]).norm() < 1e-6 {
                    c.fail(
                        key_of(name),
                        format!("has coincident joints for legs {} and {}", i + 1, j + 1),
                    );
                    ok = false;
                }
            }
        }
    }
    if !ok {
        return None;
    }
    // Mounting axes default to the neutral leg directions.
    let origin = Vector3::new(0.0, 0.0, g.neutral_height_m);
    let mut neutral_dirs = [Vector3::zeros(); LEGS];
    for i in 0..LEGS {
        let d = origin + platform[i] - base[i];
        if d.norm() < 1e-9 {
            c.fail(
                key_of("platform_m"),
                format!("leg {} has zero length at neutral", i + 1),
            );
            return None;
        }
        neutral_dirs[i] = d.normalize();
    }
    Some(Geometry {
        base_joints_in_base_m: base,
        platform_joints_in_platform_m: platform,
        base_axes_in_base: base_axes.unwrap_or(neutral_dirs),
        platform_axes_in_platform: platform_axes.unwrap_or(neutral_dirs.map(|d| -d)),
        neutral_height_m: g.neutral_height_m,
        characteristic_length_m: char_len,
    })
}

fn neutral_legs(c: &mut Checker, g: &Geometry, l: &WorkspaceLimits) {
    let origin = Vector3::new(0.0, 0.0, g.neutral_height_m);
    for i in 0..LEGS {
        let len = (origin + g.platform_joints_in_platform_m[i] - g.base_joints_in_base_m[i]).norm();
        if len < l.leg_min_length_m || len > l.leg_max_length_m {
            c.fail(
                "geometry.neutral_height_m",
                format!(
                    "= {} gives leg {} a neutral length of {len:.6} m, outside \
                     actuators.min_length_m..max_length_m = {}..{}",
                    g.neutral_height_m,
                    i + 1,
                    l.leg_min_length_m,
                    l.leg_max_length_m
                ),
            );
        }
    }
}

fn legs(c: &mut Checker, legs: &[RawLeg], l: Option<&WorkspaceLimits>) -> Option<[LegDrive; LEGS]> {
    if legs.len() != LEGS {
        c.fail(
            "legs",
            format!(
                "has {} entries, expected {LEGS} (legs 1..6 in order)",
                legs.len()
            ),
        );
        return None;
    }
    let mut out = [LegDrive {
        node_id: 1,
        counts_per_m: 1.0,
        offset_counts: 0,
        direction: 1,
    }; LEGS];
    let mut ok = true;
    for (i, leg) in legs.iter().enumerate() {
        let key = |k: &str| format!("legs[{i}].{k}");
        if !(1..=127).contains(&leg.node_id) {
            c.fail(
                key("node_id"),
                format!("= {} must be a CANopen node id 1..127", leg.node_id),
            );
            ok = false;
        } else if let Some(j) = legs[..i].iter().position(|o| o.node_id == leg.node_id) {
            c.fail(
                key("node_id"),
                format!(
                    "= {} is already used by legs[{j}] (leg {})",
                    leg.node_id,
                    j + 1
                ),
            );
            ok = false;
        }
        if !c.positive(&key("counts_per_m"), leg.counts_per_m) {
            ok = false;
        }
        if leg.direction != 1 && leg.direction != -1 {
            c.fail(
                key("direction"),
                format!("= {} must be 1 or -1", leg.direction),
            );
            ok = false;
        }
        if let Some(l) = l {
            // Both stroke ends must be representable as an INTEGER32 position (0x607A/0x6064).
            let span = leg.counts_per_m * (l.leg_max_length_m - l.leg_min_length_m);
            let far = leg.offset_counts as f64 + leg.direction as f64 * span;
            let range = i32::MIN as f64..=i32::MAX as f64;
            if !range.contains(&(leg.offset_counts as f64)) || !range.contains(&far) {
                c.fail(
                    key("counts_per_m"),
                    format!(
                        "= {}: with offset_counts = {} the stroke spans counts {}..{}, outside \
                         the INTEGER32 range of the drive's position objects",
                        leg.counts_per_m, leg.offset_counts, leg.offset_counts, far
                    ),
                );
                ok = false;
            }
        }
        if ok {
            out[i] = LegDrive {
                node_id: leg.node_id as u8,
                counts_per_m: leg.counts_per_m,
                offset_counts: leg.offset_counts,
                direction: leg.direction as i8,
            };
        }
    }
    ok.then_some(out)
}

fn control_rate(c: &mut Checker, rate_hz: f64) -> f64 {
    if !(rate_hz.is_finite() && (10.0..=2000.0).contains(&rate_hz)) {
        c.fail(
            "control.rate_hz",
            format!("= {rate_hz} must be between 10 and 2000 Hz"),
        );
        return rate_hz;
    }
    // The drives take the period in whole microseconds (0x1006) and as value·10^exp (0x60C2).
    let period_us = 1e6 / rate_hz;
    if (period_us - period_us.round()).abs() > 1e-6 {
        c.fail(
            "control.rate_hz",
            format!("= {rate_hz} gives a period of {period_us} µs; it must be a whole number of microseconds"),
        );
    }
    rate_hz
}

/// The hardware bus must carry the master's cyclic PDO set at the control rate with
/// worst-case stuffing below [`bus_load::MAX_WORST_CASE_PERCENT`].
fn bus_budget(c: &mut Checker, backend: Option<&Backend>, rate_hz: f64) {
    let Some(Backend::Hardware { can_bitrate, .. }) = backend else {
        return;
    };
    let frames = bus_load::master_pdo_set(LEGS as u32, None);
    if let Err(e) = bus_load::check(
        rate_hz,
        *can_bitrate,
        &frames,
        bus_load::MAX_WORST_CASE_PERCENT,
    ) {
        c.fail(
            "control.rate_hz",
            format!(
                "= {rate_hz} does not fit the CAN bus (SYNC + {LEGS} × RPDO1 + {LEGS} × TPDO1, 6 bytes each): {e}"
            ),
        );
    }
}

fn pose_limits(c: &mut Checker, p: &RawPoseLimits) -> Option<PoseLimits> {
    let raw = [
        &p.surge_m,
        &p.sway_m,
        &p.heave_m,
        &p.roll_deg,
        &p.pitch_deg,
        &p.yaw_deg,
    ];
    let mut out = [[0.0; 2]; 6];
    let mut ok = true;
    for (k, (v, name)) in raw.iter().zip(PoseLimits::DOF_KEYS).enumerate() {
        let key = format!("pose_limits.{name}");
        if v.len() != 2 {
            c.fail(key, format!("has {} numbers, expected [min, max]", v.len()));
            ok = false;
            continue;
        }
        if !(v.iter().all(|x| x.is_finite()) && v[0] <= 0.0 && 0.0 <= v[1] && v[0] < v[1]) {
            c.fail(
                key,
                format!("= {v:?} must be finite [min, max] with min < max and min <= 0 <= max"),
            );
            ok = false;
            continue;
        }
        let scale = if k >= 3 {
            std::f64::consts::PI / 180.0
        } else {
            1.0
        };
        out[k] = [v[0] * scale, v[1] * scale];
    }
    ok.then_some(PoseLimits { min_max: out })
}

fn park_pose(c: &mut Checker, p: &RawPose, limits: Option<&PoseLimits>) -> [f64; 6] {
    let vals = [
        p.surge_m,
        p.sway_m,
        p.heave_m,
        p.roll_deg,
        p.pitch_deg,
        p.yaw_deg,
    ];
    let mut out = [0.0; 6];
    for (k, (v, name)) in vals.iter().zip(PoseLimits::DOF_KEYS).enumerate() {
        let key = format!("park_pose.{name}");
        if !c.finite(&key, *v) {
            continue;
        }
        out[k] = if k >= 3 { v.to_radians() } else { *v };
        if let Some(l) = limits {
            let [lo, hi] = l.min_max[k];
            if out[k] < lo || out[k] > hi {
                let scale = if k >= 3 {
                    180.0 / std::f64::consts::PI
                } else {
                    1.0
                };
                c.fail(
                    key,
                    format!(
                        "= {v} is outside pose_limits.{name} = [{}, {}]",
                        lo * scale,
                        hi * scale
                    ),
                );
            }
        }
    }
    out
}

/// A serial link's port and baud rate, under `key`.
pub(super) fn serial(
    c: &mut Checker,
    key: &str,
    port: &str,
    baud_rate: i64,
) -> Option<SerialSensor> {
    let mut ok = true;
    if port.trim().is_empty() {
        c.fail(format!("{key}.port"), "must name a serial device");
        ok = false;
    }
    if !(300..=4_000_000).contains(&baud_rate) {
        c.fail(
            format!("{key}.baud_rate"),
            format!("= {baud_rate} must be between 300 and 4000000 bit/s"),
        );
        ok = false;
    }
    ok.then(|| SerialSensor {
        port: port.to_string(),
        baud_rate: baud_rate as u32,
    })
}

fn suspension(c: &mut Checker, s: &RawSuspension) -> Option<SuspensionConfig> {
    let parameters = SuspensionParameterSet::from_name(&s.parameters);
    if parameters.is_none() {
        c.fail(
            "suspension.parameters",
            format!(
                "= \"{}\" is unknown (expected \"initial\" or \"optimum\")",
                s.parameters
            ),
        );
    }
    let mut ok = c.positive("suspension.h_a_m", s.h_a_m);
    ok &= c.positive("suspension.w_a_m", s.w_a_m);
    let pivot = c.vec3("suspension.pivot_in_platform_m", &s.pivot_in_platform_m);
    let overrides = overrides(c, "suspension.overrides", &s.overrides);
    let (Some(parameters), Some(pivot), Some(overrides), true) = (parameters, pivot, overrides, ok)
    else {
        return None;
    };
    Some(SuspensionConfig {
        parameters,
        h_a_m: s.h_a_m,
        w_a_m: s.w_a_m,
        pivot_in_platform_m: [pivot.x, pivot.y, pivot.z],
        overrides,
    })
}

/// Single suspension-parameter overrides under `key` (stiffnesses, masses and lengths
/// positive, dampings at least 0).
pub(super) fn overrides(
    c: &mut Checker,
    key: &str,
    o: &RawSuspensionOverrides,
) -> Option<SuspensionOverrides> {
    let mut ok = true;
    for (name, v) in [
        ("mass_kg", o.mass_kg),
        ("inertia_kg_m2", o.inertia_kg_m2),
        ("s0_m", o.s0_m),
        ("k_lat", o.k_lat),
        ("k_vert", o.k_vert),
    ] {
        if let Some(v) = v {
            ok &= c.positive(&format!("{key}.{name}"), v);
        }
    }
    for (name, v) in [("c_lat", o.c_lat), ("c_vert", o.c_vert)] {
        if let Some(v) = v
            && !(v.is_finite() && v >= 0.0)
        {
            c.fail(
                format!("{key}.{name}"),
                format!("= {v} must be a finite number of at least 0"),
            );
            ok = false;
        }
    }
    ok.then_some(SuspensionOverrides {
        mass_kg: o.mass_kg,
        inertia_kg_m2: o.inertia_kg_m2,
        s0_m: o.s0_m,
        k_lat: o.k_lat,
        c_lat: o.c_lat,
        k_vert: o.k_vert,
        c_vert: o.c_vert,
    })
}
