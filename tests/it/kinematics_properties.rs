//! Property tests of the kinematics over the reference rig's workspace:
//!
//! * IK then FK from neutral returns the pose everywhere in the workspace;
//! * the limit checks agree with an independent brute-force re-computation (nalgebra's own
//!   Euler rotation, acos angles, sampled segment distances, eigenvalues of JᵀJ);
//! * warm-started FK along smooth 500 Hz trajectories converges in at most 3 iterations.

// Test code: a failed unwrap is a failed test.
#![allow(clippy::unwrap_used, clippy::panic)]

use nalgebra::{Matrix6, Rotation3, Vector3};
use proptest::prelude::*;
use rigd::config::RigConfig;
use rigd::kinematics::{FkOptions, Hexapod, Pose};

fn config() -> RigConfig {
    let text = include_str!("../../rig-configs/lab-hexapod.toml");
    RigConfig::from_toml_str("lab-hexapod.toml", text).unwrap()
}

/// Outward extent of the sampling box: a little beyond the single-DOF reach (m, rad).
const BOX: [f64; 6] = [0.6, 0.5, 0.45, 0.33, 0.36, 0.4];

fn direction() -> impl Strategy<Value = [f64; 6]> {
    prop::array::uniform6(-1.0..1.0f64)
}

/// The point `fraction` of the way from neutral to the last reachable pose on the ray
/// through `dir`·BOX (bisection, keeping the inner end reachable).
fn reachable_on_ray(h: &Hexapod, dir: &[f64; 6], fraction: f64) -> Pose {
    let at = |t: f64| Pose::from_array(std::array::from_fn(|k| t * dir[k] * BOX[k]));
    let (mut inside, mut outside) = (0.0, 1.0);
    if h.is_reachable(&at(1.0)) {
        inside = 1.0;
    } else {
        for _ in 0..50 {
            let mid = 0.5 * (inside + outside);
            if h.is_reachable(&at(mid)) {
                inside = mid;
            } else {
                outside = mid;
            }
        }
    }
    at(fraction * inside)
}

/// Limit values recomputed from the config, without the library's kinematics.
struct BruteForce {
    legs_m: [f64; 6],
    base_deg: [f64; 6],
    platform_deg: [f64; 6],
    /// Segment distances of the 15 pairs, lexicographic order.
    clearance_m: [f64; 15],
    sigma_min_norm: f64,
}

fn brute_force(cfg: &RigConfig, pose: &Pose) -> BruteForce {
    let g = &cfg.geometry;
    // nalgebra applies roll, then pitch, then yaw about the fixed axes: Rz·Ry·Rx.
    let r = Rotation3::from_euler_angles(pose.roll_rad, pose.pitch_rad, pose.yaw_rad);
    let p = Vector3::new(pose.surge_m, pose.sway_m, g.neutral_height_m + pose.heave_m);
    let top: [Vector3<f64>; 6] =
        std::array::from_fn(|i| p + r * g.platform_joints_in_platform_m[i]);
    let bottom = g.base_joints_in_base_m;
    let acos_deg = |a: Vector3<f64>, b: Vector3<f64>| {
        (a.dot(&b) / (a.norm() * b.norm()))
            .clamp(-1.0, 1.0)
            .acos()
            .to_degrees()
    };
    let mut out = BruteForce {
        legs_m: [0.0; 6],
        base_deg: [0.0; 6],
        platform_deg: [0.0; 6],
        clearance_m: [0.0; 15],
        sigma_min_norm: 0.0,
    };
    let mut jn = Matrix6::zeros();
    for i in 0..6 {
        let d = top[i] - bottom[i];
        out.legs_m[i] = d.norm();
        out.base_deg[i] = acos_deg(d, g.base_axes_in_base[i]);
        out.platform_deg[i] = acos_deg(-d, r * g.platform_axes_in_platform[i]);
        let u = d / d.norm();
        let m = (top[i] - p).cross(&u) / g.characteristic_length_m;
        for c in 0..3 {
            jn[(i, c)] = u[c];
            jn[(i, c + 3)] = m[c];
        }
    }
    let mut k = 0;
    for i in 0..6 {
        for j in i + 1..6 {
            out.clearance_m[k] = sampled_distance(&bottom[i], &top[i], &bottom[j], &top[j]);
            k += 1;
        }
    }
    let eig = (jn.transpose() * jn).symmetric_eigenvalues();
    out.sigma_min_norm = eig.min().max(0.0).sqrt();
    out
}

/// Minimum distance of two segments by grid sampling with repeated zoom: the distance is
/// convex in the two segment parameters, so the minimum stays within two grid steps of the
/// best sample and each level shrinks the window to a quarter. Plain `f64` arithmetic keeps
/// it quick in debug builds.
fn sampled_distance(
    p1: &Vector3<f64>,
    q1: &Vector3<f64>,
    p2: &Vector3<f64>,
    q2: &Vector3<f64>,
) -> f64 {
    let (p1, d1) = ([p1.x, p1.y, p1.z], [q1.x - p1.x, q1.y - p1.y, q1.z - p1.z]);
    let (p2, d2) = ([p2.x, p2.y, p2.z], [q2.x - p2.x, q2.y - p2.y, q2.z - p2.z]);
    let dist = |s: f64, t: f64| {
        let mut sq = 0.0;
        for k in 0..3 {
            let v = p1[k] + d1[k] * s - p2[k] - d2[k] * t;
            sq += v * v;
        }
        sq.sqrt()
    };
    let n = 16;
    let (mut s0, mut s1, mut t0, mut t1) = (0.0, 1.0, 0.0, 1.0);
    let mut best = (f64::INFINITY, 0.0, 0.0);
    for _ in 0..18 {
        for a in 0..=n {
            let s = s0 + (s1 - s0) * a as f64 / n as f64;
            for b in 0..=n {
                let t = t0 + (t1 - t0) * b as f64 / n as f64;
                let d = dist(s, t);
                if d < best.0 {
                    best = (d, s, t);
                }
            }
        }
        let (ws, wt) = (2.0 * (s1 - s0) / n as f64, 2.0 * (t1 - t0) / n as f64);
        s0 = (best.1 - ws).max(0.0);
        s1 = (best.1 + ws).min(1.0);
        t0 = (best.2 - wt).max(0.0);
        t1 = (best.2 + wt).min(1.0);
    }
    best.0
}

/// Violation tags from the brute-force values, in the normative order; `None` when some value
/// is within `margin` of its limit (then either answer is right to rounding).
fn brute_force_tags(cfg: &RigConfig, b: &BruteForce, margin: f64) -> Option<String> {
    let l = &cfg.limits;
    let mut tags = Vec::new();
    let mut close = false;
    let mut test = |value: f64, limit: f64, above_is_bad: bool, tag: String| {
        close |= (value - limit).abs() < margin;
        if (above_is_bad && value > limit) || (!above_is_bad && value < limit) {
            tags.push(tag);
        }
    };
    for i in 0..6 {
        test(
            b.legs_m[i],
            l.leg_min_length_m,
            false,
            format!("L{}:min", i + 1),
        );
        test(
            b.legs_m[i],
            l.leg_max_length_m,
            true,
            format!("L{}:max", i + 1),
        );
    }
    let base_deg = l.base_cone_limit_rad.to_degrees();
    let platform_deg = l.platform_cone_limit_rad.to_degrees();
    for i in 0..6 {
        test(b.base_deg[i], base_deg, true, format!("B{}:angle", i + 1));
    }
    for i in 0..6 {
        test(
            b.platform_deg[i],
            platform_deg,
            true,
            format!("P{}:angle", i + 1),
        );
    }
    let mut k = 0;
    for i in 1..=6 {
        for j in i + 1..=6 {
            test(
                b.clearance_m[k],
                l.leg_clearance_m,
                false,
                format!("C{i}-{j}:clearance"),
            );
            k += 1;
        }
    }
    test(
        b.sigma_min_norm,
        l.sigma_min_norm_guard,
        false,
        "J:sigma_min".to_string(),
    );
    (!close).then(|| tags.join(";"))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn ik_then_fk_returns_the_pose(dir in direction(), fraction in 0.0..=1.0f64) {
        let h = Hexapod::from_config(&config());
        let pose = reachable_on_ray(&h, &dir, fraction);
        prop_assume!(h.is_reachable(&pose));
        let sol = h.forward(&h.inverse(&pose), &Pose::NEUTRAL, &FkOptions::REFERENCE).unwrap();
        for (a, b) in sol.pose.to_array().iter().zip(pose.to_array()) {
            prop_assert!((a - b).abs() < 1e-9, "{:?} vs {:?}", sol.pose, pose);
        }
        // "4 iterations from neutral anywhere in the workspace", ±1 for the stop test.
        prop_assert!(sol.iterations <= 5, "{} iterations for {:?}", sol.iterations, pose);
        // Real-time settings reach the same pose within their tolerance.
        let rt = h.forward(&h.inverse(&pose), &Pose::NEUTRAL, &FkOptions::REALTIME).unwrap();
        for (a, b) in rt.pose.to_array().iter().zip(pose.to_array()) {
            prop_assert!((a - b).abs() < 1e-7);
        }
    }

}

proptest! {
    // The brute force samples segment distances densely; fewer cases keep debug runs short.
    #![proptest_config(ProptestConfig { cases: 128, ..ProptestConfig::default() })]

    #[test]
    fn reachable_poses_pass_every_limit_rechecked(dir in direction(), fraction in 0.0..=1.0f64) {
        let cfg = config();
        let h = Hexapod::from_config(&cfg);
        let pose = reachable_on_ray(&h, &dir, fraction);
        let check = h.check(&pose);
        prop_assume!(check.is_reachable());
        let b = brute_force(&cfg, &pose);
        let l = &cfg.limits;
        // Tolerances cover the sampling and acos rounding of the brute force only.
        for i in 0..6 {
            prop_assert!(b.legs_m[i] >= l.leg_min_length_m - 1e-12);
            prop_assert!(b.legs_m[i] <= l.leg_max_length_m + 1e-12);
            prop_assert!(b.base_deg[i] <= l.base_cone_limit_rad.to_degrees() + 1e-6);
            prop_assert!(b.platform_deg[i] <= l.platform_cone_limit_rad.to_degrees() + 1e-6);
        }
        for d in b.clearance_m {
            prop_assert!(d >= l.leg_clearance_m - 1e-9);
        }
        prop_assert!(b.sigma_min_norm >= l.sigma_min_norm_guard - 1e-9);
        // And the reported worst values are the brute-force extremes.
        let max_base = b.base_deg.iter().cloned().fold(0.0, f64::max);
        let max_platform = b.platform_deg.iter().cloned().fold(0.0, f64::max);
        let min_clearance = b.clearance_m.iter().cloned().fold(f64::INFINITY, f64::min);
        prop_assert!((check.max_base_deflection_rad.to_degrees() - max_base).abs() < 1e-6);
        prop_assert!((check.max_platform_deflection_rad.to_degrees() - max_platform).abs() < 1e-6);
        prop_assert!((check.min_clearance_m - min_clearance).abs() < 1e-9);
        prop_assert!((check.conditioning.sigma_min_norm - b.sigma_min_norm).abs() < 1e-9);
        // Kinematics notes, section 3: σ_min_norm ≥ 0.854 and condition number ≤ 2.34 over
        // the stroke-limited workspace (printed to 3 digits); section 5: inside the stroke the
        // closest approach of two legs is exactly the base pair spacing 2·R_B·sin β_B.
        prop_assert!(check.conditioning.sigma_min_norm >= 0.8535);
        prop_assert!(check.conditioning.condition_number <= 2.345);
        let spacing = 2.0 * 1.6 * 8f64.to_radians().sin();
        prop_assert!((check.min_clearance_m - spacing).abs() < 1e-9, "{}", check.min_clearance_m);
    }

    #[test]
    fn violation_tags_match_brute_force(dir in direction(), scale in 0.0..=1.6f64) {
        // Poses inside and outside the workspace.
        let cfg = config();
        let h = Hexapod::from_config(&cfg);
        let pose = Pose::from_array(std::array::from_fn(|k| scale * dir[k] * BOX[k]));
        let b = brute_force(&cfg, &pose);
        if let Some(tags) = brute_force_tags(&cfg, &b, 1e-6) {
            prop_assert_eq!(h.check(&pose).to_string(), tags);
        }
    }

    #[test]
    fn far_out_violation_tags_match_brute_force(
        translation in prop::array::uniform3(-1.2..1.2f64),
        roll_pitch in prop::array::uniform2(-0.8..0.8f64),
        yaw in -1.7..1.7f64,
    ) {
        // Far outside the stroke: large yaw and offsets bring legs of different base pairs
        // together (clearance) and approach the yaw singularity (σ guard).
        let cfg = config();
        let h = Hexapod::from_config(&cfg);
        let pose = Pose::from_array([
            translation[0], translation[1], translation[2], roll_pitch[0], roll_pitch[1], yaw,
        ]);
        let b = brute_force(&cfg, &pose);
        if let Some(tags) = brute_force_tags(&cfg, &b, 1e-6) {
            prop_assert_eq!(h.check(&pose).to_string(), tags);
        }
    }

}

proptest! {
    // Each case is a whole second of 500 Hz FK.
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn warm_fk_tracks_a_500_hz_trajectory(
        centre in prop::array::uniform6(-1.0..1.0f64),
        amplitude in prop::array::uniform6(0.0..1.0f64),
        frequency_hz in prop::array::uniform6(0.07..4.4f64),
        phase in prop::array::uniform6(0.0..std::f64::consts::TAU),
    ) {
        let h = Hexapod::from_config(&config());
        // Centre within ±0.1 m / ±5°, amplitude up to 0.05 m / 4°, and peak rates capped at
        // what the actuators allow (0.3 m/s, 20 °/s per DOF).
        let unit = |k: usize| if k < 3 { 1.0 } else { 1f64.to_radians() };
        let c: [f64; 6] = std::array::from_fn(|k| centre[k] * if k < 3 { 0.1 } else { 5.0 } * unit(k));
        let a: [f64; 6] = std::array::from_fn(|k| {
            let (a_max, v_max) = if k < 3 { (0.05, 0.3) } else { (4.0, 20.0) };
            let omega = std::f64::consts::TAU * frequency_hz[k];
            (amplitude[k] * a_max).min(v_max / omega) * unit(k)
        });
        let pose_at = |t: f64| {
            Pose::from_array(std::array::from_fn(|k| {
                c[k] + a[k] * (std::f64::consts::TAU * frequency_hz[k] * t + phase[k]).sin()
            }))
        };
        let dt = 1.0 / 500.0;
        let mut estimate = h
            .forward(&h.inverse(&pose_at(0.0)), &Pose::NEUTRAL, &FkOptions::REFERENCE)
            .unwrap()
            .pose;
        let mut at_most_two = 0;
        let ticks = 500;
        for n in 1..=ticks {
            let truth = pose_at(n as f64 * dt);
            let sol = h.forward(&h.inverse(&truth), &estimate, &FkOptions::REFERENCE).unwrap();
            prop_assert!(sol.iterations <= 3, "tick {}: {} iterations", n, sol.iterations);
            if sol.iterations <= 2 {
                at_most_two += 1;
            }
            for (x, y) in sol.pose.to_array().iter().zip(truth.to_array()) {
                prop_assert!((x - y).abs() < 1e-9);
            }
            estimate = sol.pose;
        }
        prop_assert!(at_most_two * 2 >= ticks, "only {}/{} ticks in ≤ 2 iterations", at_most_two, ticks);
    }
}
