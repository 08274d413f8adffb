//! Kinematic validation, after every key has passed [`super::validate`]: the rig's geometry
//! must be well-conditioned at neutral and the park pose must be reachable.

use super::{Problem, RigConfig};
use crate::kinematics::{Hexapod, Pose};

/// Problems of a config whose keys are individually valid, in key order.
pub(super) fn check(config: &RigConfig) -> Vec<Problem> {
    let hexapod = Hexapod::from_config(config);
    let mut problems = Vec::new();
    let guard = config.limits.sigma_min_norm_guard;
    let neutral = hexapod.conditioning(&Pose::NEUTRAL);
    if neutral.sigma_min_norm.is_nan() || neutral.sigma_min_norm < guard {
        problems.push(Problem {
            key: "geometry".to_string(),
            message: format!(
                "is near-singular at the neutral pose: sigma_min_norm = {:.4} is below \
                 workspace.sigma_min_norm_guard = {guard}",
                neutral.sigma_min_norm
            ),
        });
    }
    let park = Pose::from_array(config.park_pose);
    let check = hexapod.check(&park);
    if !check.is_reachable() {
        let v = park.to_file_units();
        problems.push(Problem {
            key: "park_pose".to_string(),
            message: format!(
                "= (surge_m {}, sway_m {}, heave_m {}, roll_deg {}, pitch_deg {}, yaw_deg {}) \
                 is not reachable: {check}",
                v[0], v[1], v[2], v[3], v[4], v[5]
            ),
        });
    }
    problems
}

#[cfg(test)]
mod tests {
    use super::super::{ConfigError, RigConfig};

    const LAB: &str = include_str!("../../rig-configs/lab-hexapod.toml");

    fn problems(text: &str) -> Vec<String> {
        match RigConfig::from_toml_str("t.toml", text) {
            Err(ConfigError::Invalid { problems, .. }) => {
                problems.iter().map(|p| p.to_string()).collect()
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn shipped_configs_pass() {
        RigConfig::from_toml_str("lab", LAB).unwrap();
        RigConfig::from_toml_str("mock", include_str!("../../rig-configs/mock-rig.toml")).unwrap();
    }

    #[test]
    fn unreachable_park_pose_names_the_violations() {
        // Within the (widened) per-DOF soft limits, but every leg below L_min = 1.40 m.
        let text = LAB
            .replace("heave_m = [-0.39, 0.30]", "heave_m = [-0.5, 0.30]")
            .replace(
                "[park_pose]\nheave_m = -0.38",
                "[park_pose]\nheave_m = -0.45",
            );
        let p = problems(&text);
        assert_eq!(
            p,
            [
                "park_pose = (surge_m 0, sway_m 0, heave_m -0.45, roll_deg 0, pitch_deg 0, \
              yaw_deg 0) is not reachable: L1:min;L2:min;L3:min;L4:min;L5:min;L6:min"
            ]
        );
        let e = RigConfig::from_toml_str("rig.toml", &text).unwrap_err();
        assert!(e.to_string().starts_with("rig.toml: park_pose = ("), "{e}");
    }

    #[test]
    fn near_singular_geometry_is_refused() {
        // β_B + β_P = 59°: the legs are nearly radial, so yaw is barely constrained.
        let (rb, rp, bb, bp) = (1.6_f64, 1.2_f64, 30.0_f64, 29.0_f64);
        let d2 = rb * rb + rp * rp - 2.0 * rb * rp * (60.0 - bb - bp).to_radians().cos();
        let h0 = (1.7_f64 * 1.7 - d2).sqrt();
        let start = LAB.find("[geometry]").unwrap();
        let end = LAB.find("[actuators]").unwrap();
        let geometry = format!(
            "[geometry]\nneutral_height_m = {h0}\n[geometry.layout]\nbase_radius_m = {rb}\n\
             platform_radius_m = {rp}\nbase_pair_half_angle_deg = {bb}\n\
             platform_pair_half_angle_deg = {bp}\n\n"
        );
        let text = format!("{}{geometry}{}", &LAB[..start], &LAB[end..])
            .replace("[park_pose]\nheave_m = -0.38", "[park_pose]\nheave_m = 0.0");
        let p = problems(&text);
        assert_eq!(p.len(), 2, "{p:?}");
        assert!(
            p[0].starts_with("geometry is near-singular at the neutral pose: sigma_min_norm = 0.0"),
            "{p:?}"
        );
        // Parked at neutral, the same guard makes the park pose unreachable.
        assert!(p[1].ends_with("is not reachable: J:sigma_min"), "{p:?}");
    }
}
