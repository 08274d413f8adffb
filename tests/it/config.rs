//! Rig-config loading: the shipped configs load, and every validation rule rejects a broken
//! file with an error that names the file, the key and the reason.

use rigd::config::{
    Backend, ConfigError, RealtimeConfig, RigConfig, SafetyLimits, SuspensionParameterSet,
};

const LAB: &str = include_str!("../../rig-configs/lab-hexapod.toml");
const MOCK: &str = include_str!("../../rig-configs/mock-rig.toml");
const FILE: &str = "rig-configs/x.toml";

/// The lab config with one exact piece of text replaced (the piece must exist once).
fn edit(from: &str, to: &str) -> String {
    assert_eq!(
        LAB.matches(from).count(),
        1,
        "fixture text {from:?} must occur once"
    );
    LAB.replacen(from, to, 1)
}

/// Loads text that must fail validation; returns the error text.
fn invalid(text: &str) -> String {
    match RigConfig::from_toml_str(FILE, text) {
        Ok(_) => panic!("config was accepted"),
        Err(e @ ConfigError::Invalid { .. }) => e.to_string(),
        Err(e) => panic!("expected a validation error, got: {e}"),
    }
}

/// Asserts that the broken text is refused with a line naming the file, `key` and `reason`.
fn refuses(text: &str, key: &str, reason: &str) {
    let err = invalid(text);
    let hit = err
        .lines()
        .any(|l| l.starts_with(&format!("{FILE}: {key} ")) && l.contains(reason));
    assert!(hit, "expected `{FILE}: {key} … {reason}` in:\n{err}");
}

#[test]
fn shipped_configs_load_with_the_reference_values() {
    let lab = RigConfig::from_toml_str("lab", LAB).unwrap();
    assert_eq!(lab.name, "lab-hexapod");
    assert!(matches!(
        lab.backend,
        Backend::Hardware { ref can_interface, can_bitrate: 1_000_000 } if can_interface == "can0"
    ));
    assert_eq!(lab.geometry.neutral_height_m, 1.353370112562293);
    assert_eq!(lab.limits.leg_min_length_m, 1.40);
    assert_eq!(lab.limits.leg_max_length_m, 2.00);
    assert!((lab.limits.base_cone_limit_rad - 20f64.to_radians()).abs() < 1e-15);
    assert!((lab.limits.platform_cone_limit_rad - 30f64.to_radians()).abs() < 1e-15);
    assert_eq!(lab.limits.leg_clearance_m, 0.22);
    assert_eq!(lab.control_rate_hz, 500.0);
    assert_eq!(lab.suspension.parameters, SuspensionParameterSet::Initial);
    let node_ids: Vec<u8> = lab.legs.iter().map(|l| l.node_id).collect();
    assert_eq!(node_ids, [1, 2, 3, 4, 5, 6]);

    let mock = RigConfig::from_toml_str("mock", MOCK).unwrap();
    assert_eq!(mock.backend, Backend::Mock);
    // The mock rig is the same rig: geometry and limits identical.
    assert_eq!(mock.geometry, lab.geometry);
    assert_eq!(mock.limits, lab.limits);
    assert_eq!(mock.legs, lab.legs);
}

#[test]
fn every_neutral_leg_of_the_reference_rig_is_1_70_m() {
    let lab = RigConfig::from_toml_str("lab", LAB).unwrap();
    let g = &lab.geometry;
    let origin = nalgebra::Vector3::new(0.0, 0.0, g.neutral_height_m);
    for i in 0..6 {
        let len = (origin + g.platform_joints_in_platform_m[i] - g.base_joints_in_base_m[i]).norm();
        assert!((len - 1.70).abs() < 1e-12, "leg {}: {len}", i + 1);
    }
}

#[test]
fn layout_generator_reproduces_the_explicit_reference_joints_and_axes() {
    let start = LAB.find("[geometry.joints]").unwrap();
    let end = LAB.find("[actuators]").unwrap();
    let layout = "[geometry.layout]\nbase_radius_m = 1.6\nplatform_radius_m = 1.2\n\
                  base_pair_half_angle_deg = 8.0\nplatform_pair_half_angle_deg = 12.0\n\n";
    let text = format!("{}{}{}", &LAB[..start], layout, &LAB[end..]);
    let generated = RigConfig::from_toml_str("gen", &text).unwrap().geometry;
    let reference = RigConfig::from_toml_str("lab", LAB).unwrap().geometry;
    for i in 0..6 {
        let pairs = [
            (
                generated.base_joints_in_base_m[i],
                reference.base_joints_in_base_m[i],
            ),
            (
                generated.platform_joints_in_platform_m[i],
                reference.platform_joints_in_platform_m[i],
            ),
            (
                generated.base_axes_in_base[i],
                reference.base_axes_in_base[i],
            ),
            (
                generated.platform_axes_in_platform[i],
                reference.platform_axes_in_platform[i],
            ),
        ];
        for (g, r) in pairs {
            assert!((g - r).norm() < 1e-12, "leg {}: {g:?} vs {r:?}", i + 1);
        }
    }
    assert_eq!(generated.characteristic_length_m, 1.2);
}

#[test]
fn max_length_not_above_min_length_names_both_values() {
    let text = edit(
        "min_length_m = 1.40\nmax_length_m = 2.00",
        "min_length_m = 2.0\nmax_length_m = 1.4",
    );
    let err = invalid(&text);
    assert!(
        err.lines().any(|l| l
            == "rig-configs/x.toml: actuators.max_length_m = 1.4 must be greater than min_length_m = 2"),
        "{err}"
    );
}

#[test]
fn header_rules() {
    refuses(
        &edit("schema = \"rigd-rig/1\"", "schema = \"rigd-rig/0\""),
        "schema",
        "not supported",
    );
    refuses(
        &edit("name = \"lab-hexapod\"", "name = \" \""),
        "name",
        "must not be empty",
    );
}

#[test]
fn backend_rules() {
    refuses(
        &edit("kind = \"hardware\"", "kind = \"simulator\""),
        "backend.kind",
        "unknown",
    );
    refuses(
        &edit("[can]\ninterface = \"can0\"\nbitrate = 1000000\n", ""),
        "can",
        "required with backend.kind = \"hardware\"",
    );
    refuses(
        &edit("kind = \"hardware\"", "kind = \"mock\""),
        "can",
        "must not be set",
    );
    refuses(
        &edit(
            "interface = \"can0\"",
            "interface = \"a-very-long-ifname0\"",
        ),
        "can.interface",
        "1..15 characters",
    );
    refuses(
        &edit("bitrate = 1000000", "bitrate = 999999"),
        "can.bitrate",
        "not a CiA 301 bit rate",
    );
}

#[test]
fn actuator_rules() {
    refuses(
        &edit("min_length_m = 1.40", "min_length_m = 0.0"),
        "actuators.min_length_m",
        "greater than 0",
    );
    refuses(
        &edit("max_velocity_m_per_s = 0.5", "max_velocity_m_per_s = -0.5"),
        "actuators.max_velocity_m_per_s",
        "greater than 0",
    );
    refuses(
        &edit(
            "max_acceleration_m_per_s2 = 6.0",
            "max_acceleration_m_per_s2 = 0.0",
        ),
        "actuators.max_acceleration_m_per_s2",
        "greater than 0",
    );
    refuses(
        &edit("max_jerk_m_per_s3 = 100.0", "max_jerk_m_per_s3 = nan"),
        "actuators.max_jerk_m_per_s3",
        "finite",
    );
}

#[test]
fn workspace_rules() {
    refuses(
        &edit("base_cone_limit_deg = 20.0", "base_cone_limit_deg = 90.0"),
        "workspace.base_cone_limit_deg",
        "less than 90",
    );
    refuses(
        &edit(
            "platform_cone_limit_deg = 30.0",
            "platform_cone_limit_deg = 0.0",
        ),
        "workspace.platform_cone_limit_deg",
        "greater than 0",
    );
    refuses(
        &edit("leg_clearance_m = 0.22", "leg_clearance_m = -0.1"),
        "workspace.leg_clearance_m",
        "at least 0",
    );
    refuses(
        &edit("sigma_min_norm_guard = 0.5", "sigma_min_norm_guard = 1.5"),
        "workspace.sigma_min_norm_guard",
        "at most 1",
    );
}

#[test]
fn geometry_rules() {
    refuses(
        &edit(
            "neutral_height_m = 1.353370112562293",
            "neutral_height_m = -1.0",
        ),
        "geometry.neutral_height_m",
        "greater than 0",
    );
    // Neutral legs must lie inside the stroke.
    refuses(
        &edit(
            "neutral_height_m = 1.353370112562293",
            "neutral_height_m = 2.5",
        ),
        "geometry.neutral_height_m",
        "outside actuators.min_length_m..max_length_m",
    );
    refuses(
        &edit(
            "[geometry.joints]",
            "[geometry.layout]\nbase_radius_m = 1.6\nplatform_radius_m = 1.2\nbase_pair_half_angle_deg = 8.0\nplatform_pair_half_angle_deg = 12.0\n\n[geometry.joints]",
        ),
        "geometry",
        "exactly one of",
    );
    refuses(
        &edit("  [0.37082039324993665, -1.1412678195541843, 0.0],\n]", "]"),
        "geometry.joints.platform_m",
        "has 5 points, expected 6",
    );
    refuses(
        &edit(
            "  [1.5844289099865128, -0.22267696153610472, 0.0],",
            "  [1.5844289099865128, -0.22267696153610472],",
        ),
        "geometry.joints.base_m[0]",
        "expected 3",
    );
    refuses(
        &edit(
            "  [-0.45968951903287264, -0.39358637002162866, 0.7961000662131136],",
            "  [-0.9, -0.39358637002162866, 0.7961000662131136],",
        ),
        "geometry.joints.base_axes[0]",
        "unit vector",
    );
    refuses(
        &edit(
            "  [1.5844289099865128, 0.22267696153610472, 0.0],",
            "  [1.5844289099865128, -0.22267696153610472, 0.0],",
        ),
        "geometry.joints.base_m",
        "coincident joints for legs 1 and 2",
    );
    refuses(
        &edit(
            "characteristic_length_m = 1.2",
            "characteristic_length_m = 0.0",
        ),
        "geometry.joints.characteristic_length_m",
        "greater than 0",
    );
}

#[test]
fn layout_rules() {
    let start = LAB.find("[geometry.joints]").unwrap();
    let end = LAB.find("[actuators]").unwrap();
    let with = |layout: &str| {
        format!(
            "{}[geometry.layout]\n{layout}\n{}",
            &LAB[..start],
            &LAB[end..]
        )
    };
    refuses(
        &with(
            "base_radius_m = 0.0\nplatform_radius_m = 1.2\nbase_pair_half_angle_deg = 8.0\nplatform_pair_half_angle_deg = 12.0",
        ),
        "geometry.layout.base_radius_m",
        "greater than 0",
    );
    refuses(
        &with(
            "base_radius_m = 1.6\nplatform_radius_m = 1.2\nbase_pair_half_angle_deg = 65.0\nplatform_pair_half_angle_deg = 12.0",
        ),
        "geometry.layout.base_pair_half_angle_deg",
        "less than 60",
    );
    refuses(
        &with(
            "base_radius_m = 1.6\nplatform_radius_m = 1.2\nbase_pair_half_angle_deg = 30.0\nplatform_pair_half_angle_deg = 30.0",
        ),
        "geometry.layout.platform_pair_half_angle_deg",
        "radial plane",
    );
}

#[test]
fn leg_rules() {
    let first_leg =
        "[[legs]]\nnode_id = 1\ncounts_per_m = 26214400.0\noffset_counts = 0\ndirection = 1\n\n";
    refuses(&edit(first_leg, ""), "legs", "has 5 entries, expected 6");
    refuses(
        &edit("node_id = 3", "node_id = 128"),
        "legs[2].node_id",
        "node id 1..127",
    );
    refuses(
        &edit("node_id = 3", "node_id = 2"),
        "legs[2].node_id",
        "already used by legs[1]",
    );
    let third = "node_id = 3\ncounts_per_m = 26214400.0\noffset_counts = 0\ndirection = 1";
    refuses(
        &edit(
            third,
            "node_id = 3\ncounts_per_m = 0.0\noffset_counts = 0\ndirection = 1",
        ),
        "legs[2].counts_per_m",
        "greater than 0",
    );
    refuses(
        &edit(
            third,
            "node_id = 3\ncounts_per_m = 26214400.0\noffset_counts = 0\ndirection = 2",
        ),
        "legs[2].direction",
        "1 or -1",
    );
    refuses(
        &edit(
            third,
            "node_id = 3\ncounts_per_m = 1.0e10\noffset_counts = 0\ndirection = 1",
        ),
        "legs[2].counts_per_m",
        "INTEGER32",
    );
}

#[test]
fn control_rate_rules() {
    refuses(
        &edit("rate_hz = 500.0", "rate_hz = 5.0"),
        "control.rate_hz",
        "between 10 and 2000",
    );
    refuses(
        &edit("rate_hz = 500.0", "rate_hz = 300.0"),
        "control.rate_hz",
        "whole number of microseconds",
    );
}

#[test]
fn pose_limit_and_park_rules() {
    refuses(
        &edit("roll_deg = [-15.0, 15.0]", "roll_deg = [-15.0]"),
        "pose_limits.roll_deg",
        "expected [min, max]",
    );
    refuses(
        &edit("roll_deg = [-15.0, 15.0]", "roll_deg = [15.0, -15.0]"),
        "pose_limits.roll_deg",
        "min < max",
    );
    refuses(
        &edit("sway_m = [-0.30, 0.30]", "sway_m = [0.1, 0.30]"),
        "pose_limits.sway_m",
        "min <= 0 <= max",
    );
    refuses(
        &edit("heave_m = -0.38", "heave_m = -0.5"),
        "park_pose.heave_m",
        "outside pose_limits.heave_m",
    );
}

#[test]
fn sensor_rules() {
    refuses(
        &edit("port = \"/dev/ttyUSB0\"", "port = \"\""),
        "sensors.imu.port",
        "serial device",
    );
    refuses(
        &edit("baud_rate = 230400", "baud_rate = 10"),
        "sensors.imu.baud_rate",
        "between 300",
    );
    refuses(
        &edit("baud_rate = 115200", "baud_rate = 0"),
        "sensors.lvdt.baud_rate",
        "between 300",
    );
}

#[test]
fn suspension_rules() {
    refuses(
        &edit("parameters = \"initial\"", "parameters = \"best\""),
        "suspension.parameters",
        "unknown",
    );
    refuses(
        &edit("h_a_m = 1.5", "h_a_m = 0.0"),
        "suspension.h_a_m",
        "greater than 0",
    );
    refuses(
        &edit("w_a_m = 0.5", "w_a_m = -0.5"),
        "suspension.w_a_m",
        "greater than 0",
    );
    refuses(
        &edit(
            "pivot_in_platform_m = [0.0, 0.0, 1.0]",
            "pivot_in_platform_m = [0.0, 1.0]",
        ),
        "suspension.pivot_in_platform_m",
        "expected 3",
    );
    let pivot = "pivot_in_platform_m = [0.0, 0.0, 1.0]";
    refuses(
        &edit(
            pivot,
            &format!("{pivot}\n[suspension.overrides]\nk_lat = -1.0"),
        ),
        "suspension.overrides.k_lat",
        "greater than 0",
    );
    refuses(
        &edit(
            pivot,
            &format!("{pivot}\n[suspension.overrides]\nc_vert = -1.0"),
        ),
        "suspension.overrides.c_vert",
        "at least 0",
    );
    // Overrides that are valid are carried into the typed config.
    let cfg = RigConfig::from_toml_str(
        FILE,
        &edit(
            pivot,
            &format!("{pivot}\n[suspension.overrides]\nk_lat = 21167.0\nc_lat = 0.0"),
        ),
    )
    .unwrap();
    assert_eq!(cfg.suspension.overrides.k_lat, Some(21167.0));
    assert_eq!(cfg.suspension.overrides.c_lat, Some(0.0));
    assert_eq!(cfg.suspension.overrides.k_vert, None);
}

#[test]
fn all_problems_are_reported_together() {
    let text = edit("rate_hz = 500.0", "rate_hz = 5.0").replacen("h_a_m = 1.5", "h_a_m = 0.0", 1);
    let err = invalid(&text);
    assert!(
        err.contains("control.rate_hz") && err.contains("suspension.h_a_m"),
        "{err}"
    );
    assert_eq!(err.lines().count(), 2, "{err}");
}

#[test]
fn unknown_keys_and_wrong_types_name_the_line() {
    let text = edit("rate_hz = 500.0", "rate_hz = 500.0\nrate_khz = 0.5");
    let line = text
        .lines()
        .position(|l| l.starts_with("rate_khz"))
        .unwrap()
        + 1;
    match RigConfig::from_toml_str(FILE, &text) {
        Err(ConfigError::Parse {
            line: l, message, ..
        }) => {
            assert_eq!(l, line);
            assert!(message.contains("unknown field `rate_khz`"), "{message}");
        }
        other => panic!("expected a parse error, got {other:?}"),
    }
    let text = edit("rate_hz = 500.0", "rate_hz = \"fast\"");
    let line = text.lines().position(|l| l.starts_with("rate_hz")).unwrap() + 1;
    let err = RigConfig::from_toml_str(FILE, &text)
        .unwrap_err()
        .to_string();
    assert!(err.starts_with(&format!("{FILE}:{line}:")), "{err}");
    let err = RigConfig::from_toml_str(FILE, "schema = ")
        .unwrap_err()
        .to_string();
    assert!(err.starts_with(&format!("{FILE}:1:")), "{err}");
}

#[test]
fn a_missing_file_is_an_io_error_naming_it() {
    let err = RigConfig::load(std::path::Path::new("/nonexistent/rig.toml")).unwrap_err();
    assert!(matches!(err, ConfigError::Io { .. }));
    assert!(
        err.to_string()
            .starts_with("/nonexistent/rig.toml: cannot read"),
        "{err}"
    );
}

#[test]
fn safety_section_loads_and_defaults_when_absent() {
    let lab = RigConfig::from_toml_str("lab", LAB).unwrap();
    let s = lab.safety;
    assert!((s.boom_roll_limit_rad - 10f64.to_radians()).abs() < 1e-15);
    assert!((s.imu_stale_s - 0.050).abs() < 1e-15);
    assert!((s.lvdt_stale_s - 0.050).abs() < 1e-15);
    assert!((s.lvdt_limit_m - 0.150).abs() < 1e-15);
    assert!((s.following_error_limit_m - 0.004).abs() < 1e-15);
    assert_eq!((s.feedback_stale_cycles, s.overrun_limit), (3, 3));
    assert!((s.park_tolerance_m - 0.002).abs() < 1e-15);
    assert!((s.imu_frozen_s - 0.100).abs() < 1e-15);
    assert!((s.lvdt_frozen_s - 1.0).abs() < 1e-15);
    assert_eq!(lab.realtime, RealtimeConfig::default());
    // A file without the section (written before it existed) gets the documented defaults.
    let start = LAB.find("[safety]").unwrap();
    let without = RigConfig::from_toml_str("lab", &LAB[..start]).unwrap();
    assert_eq!(without.safety, SafetyLimits::default());
    assert_eq!(without.safety, s);
}

#[test]
fn safety_rules() {
    refuses(
        &edit("boom_roll_limit_deg = 10.0", "boom_roll_limit_deg = 0.0"),
        "safety.boom_roll_limit_deg",
        "greater than 0 and at most 45 deg",
    );
    refuses(
        &edit("boom_roll_limit_deg = 10.0", "boom_roll_limit_deg = 90.0"),
        "safety.boom_roll_limit_deg",
        "at most 45",
    );
    refuses(
        &edit("imu_stale_ms = 50.0", "imu_stale_ms = -1.0"),
        "safety.imu_stale_ms",
        "greater than 0",
    );
    refuses(
        &edit("lvdt_stale_ms = 50.0", "lvdt_stale_ms = 5000.0"),
        "safety.lvdt_stale_ms",
        "at most 1000 ms",
    );
    refuses(
        &edit("lvdt_limit_mm = 150.0", "lvdt_limit_mm = nan"),
        "safety.lvdt_limit_mm",
        "= NaN must be greater than 0",
    );
    refuses(
        &edit(
            "following_error_limit_mm = 4.0",
            "following_error_limit_mm = 5.0",
        ),
        "safety.following_error_limit_mm",
        "below the drives' 5 mm following-error window",
    );
    refuses(
        &edit("feedback_stale_cycles = 3", "feedback_stale_cycles = 0"),
        "safety.feedback_stale_cycles",
        "between 1 and 100",
    );
    refuses(
        &edit("overrun_limit = 3", "overrun_limit = 5000"),
        "safety.overrun_limit",
        "between 1 and 1000",
    );
    refuses(
        &edit("park_tolerance_mm = 2.0", "park_tolerance_mm = 60.0"),
        "safety.park_tolerance_mm",
        "at most 50 mm",
    );
    refuses(
        &edit("imu_frozen_ms = 100.0", "imu_frozen_ms = 0.0"),
        "safety.imu_frozen_ms",
        "greater than 0 and at most 60000 ms",
    );
    refuses(
        &edit("lvdt_frozen_ms = 1000.0", "lvdt_frozen_ms = -4.0"),
        "safety.lvdt_frozen_ms",
        "greater than 0",
    );
    let err = RigConfig::from_toml_str(
        FILE,
        &edit("overrun_limit = 3", "overrun_limit = 3\novverun = 1"),
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("unknown field `ovverun`"), "{err}");
}

#[test]
fn realtime_rules() {
    let on = edit(
        "# realtime = { priority = 80, cpu = 3, lock_memory = true }",
        "realtime = { priority = 80, cpu = 3, lock_memory = true }",
    );
    let cfg = RigConfig::from_toml_str("lab", &on).unwrap();
    assert_eq!(
        cfg.realtime,
        RealtimeConfig {
            priority: Some(80),
            cpu: Some(3),
            lock_memory: true
        }
    );
    refuses(
        &on.replace("priority = 80", "priority = 100"),
        "control.realtime.priority",
        "between 1 and 99",
    );
    refuses(
        &on.replace("cpu = 3", "cpu = -1"),
        "control.realtime.cpu",
        "between 0 and 1023",
    );
}

#[test]
fn api_socket_path_rules() {
    let lab = RigConfig::from_toml_str("lab", LAB).unwrap();
    assert_eq!(
        lab.api.socket_path,
        std::path::Path::new("/run/rigd/rigd.sock")
    );
    let mock = RigConfig::from_toml_str("mock", MOCK).unwrap();
    assert_eq!(
        mock.api.socket_path,
        std::path::Path::new("/tmp/rigd-mock/rigd.sock")
    );
    // Without [api] the systemd runtime directory's socket is used.
    let start = LAB.find("\n[api]").unwrap();
    let bare = RigConfig::from_toml_str("bare", &LAB[..start]).unwrap();
    assert_eq!(bare.api, rigd::config::ApiConfig::default());
    assert_eq!(
        bare.api.socket_path,
        std::path::Path::new(rigd::config::ApiConfig::DEFAULT_SOCKET_PATH)
    );

    let path = |p: &str| {
        edit(
            "socket_path = \"/run/rigd/rigd.sock\"",
            &format!("socket_path = \"{p}\""),
        )
    };
    refuses(
        &path("rigd.sock"),
        "api.socket_path",
        "must be an absolute path",
    );
    refuses(&path(""), "api.socket_path", "must name a socket file");
    refuses(
        &path("/run/rigd/"),
        "api.socket_path",
        "must name a file, not a directory",
    );
    let long = format!("/tmp/{}/rigd.sock", "d".repeat(100));
    assert_eq!(long.len(), 115);
    refuses(
        &path(&long),
        "api.socket_path",
        "is 115 bytes long; a Unix socket path may have at most 107 bytes",
    );
    let fits = format!("/tmp/{}.sock", "d".repeat(107 - 10));
    assert_eq!(fits.len(), 107);
    assert!(RigConfig::from_toml_str(FILE, &path(&fits)).is_ok());
    let typo = edit("socket_path = ", "socket = ");
    assert!(matches!(
        RigConfig::from_toml_str(FILE, &typo),
        Err(ConfigError::Parse { message, .. }) if message.contains("unknown field `socket`")
    ));
}

#[test]
fn recording_folder_rules() {
    let lab = RigConfig::from_toml_str("lab", LAB).unwrap();
    assert_eq!(
        lab.recording.folder,
        std::path::Path::new("/var/lib/rigd/runs")
    );
    let mock = RigConfig::from_toml_str("mock", MOCK).unwrap();
    assert_eq!(mock.recording.folder, std::path::Path::new("runs"));
    // Without [recording] the daemon records under `runs` in its working directory.
    let start = LAB.find("\n[recording]").unwrap();
    let bare = RigConfig::from_toml_str("bare", &LAB[..start]).unwrap();
    assert_eq!(bare.recording, rigd::config::RecordingConfig::default());
    assert_eq!(bare.recording.folder, std::path::Path::new("runs"));

    let folder = |f: &str| {
        edit(
            "folder = \"/var/lib/rigd/runs\"",
            &format!("folder = \"{f}\""),
        )
    };
    refuses(&folder(""), "recording.folder", "must name a folder");
    refuses(&folder("  "), "recording.folder", "must name a folder");
    let nul = edit(
        "folder = \"/var/lib/rigd/runs\"",
        "folder = \"runs\\u0000x\"",
    );
    refuses(&nul, "recording.folder", "must not contain a NUL character");
    let typo = edit("folder = ", "dir = ");
    assert!(matches!(
        RigConfig::from_toml_str(FILE, &typo),
        Err(ConfigError::Parse { message, .. }) if message.contains("unknown field `dir`")
    ));
}

#[test]
fn shipped_sensor_settings() {
    use rigd::config::{ImuMounting, RegisterKind, RegisterType, SensorAxis, WordOrder};
    let lab = RigConfig::from_toml_str("lab", LAB).unwrap();
    assert_eq!(lab.imu.link.port, "/dev/ttyUSB0");
    assert_eq!(lab.imu.link.baud_rate, 230_400);
    assert_eq!(lab.imu.silence_timeout_s, 0.1);
    assert_eq!(lab.imu.mounting, ImuMounting::STANDARD);
    assert_eq!(
        lab.imu.mounting.boom_y_in_sensor,
        SensorAxis {
            index: 1,
            negative: true
        }
    );
    let l = &lab.lvdt;
    assert_eq!(
        (l.link.port.as_str(), l.link.baud_rate),
        ("/dev/ttyUSB1", 115_200)
    );
    assert_eq!((l.slave_id, l.register), (1, 0));
    assert_eq!(l.register_kind, RegisterKind::Holding);
    assert_eq!(l.register_type, RegisterType::I16);
    assert_eq!(l.word_order, WordOrder::Abcd);
    assert_eq!((l.poll_rate_hz, l.timeout_s), (200.0, 0.02));
    assert_eq!(l.range_mm, [-125.0, 125.0]);
    // 32000 counts = 10 V = 125 mm.
    let c = l.calibration;
    assert_eq!(c.volts_per_count, Some(0.0003125));
    assert_eq!(
        32000.0 * 0.0003125 * c.gain_mm_per_volt + c.offset_mm,
        125.0
    );
    let mock = RigConfig::from_toml_str("mock", MOCK).unwrap();
    assert_eq!(mock.imu, lab.imu);
    assert_eq!(mock.lvdt, lab.lvdt);
}

#[test]
fn imu_mounting_rules() {
    refuses(
        &edit("boom_x_axis = \"+x\"", "boom_x_axis = \"x\""),
        "sensors.imu.mounting.boom_x_axis",
        "is not a sensor axis",
    );
    refuses(
        &edit("boom_y_axis = \"-y\"", "boom_y_axis = \"-x\""),
        "sensors.imu.mounting.boom_y_axis",
        "must be perpendicular to boom_x_axis = \"+x\"",
    );
    refuses(
        &edit("roll_zero_deg = 0.0", "roll_zero_deg = 200.0"),
        "sensors.imu.mounting.roll_zero_deg",
        "within ±180 degrees",
    );
    refuses(
        &edit("silence_timeout_ms = 100", "silence_timeout_ms = 0"),
        "sensors.imu.silence_timeout_ms",
        "between 1 and 60000",
    );
    // A rotated mounting is accepted and read back.
    let text = edit("boom_x_axis = \"+x\"", "boom_x_axis = \"+y\"")
        .replacen("boom_y_axis = \"-y\"", "boom_y_axis = \"+x\"", 1)
        .replacen("yaw_zero_deg = 0.0", "yaw_zero_deg = -90.0", 1);
    let cfg = RigConfig::from_toml_str(FILE, &text).unwrap();
    assert_eq!(cfg.imu.mounting.boom_x_in_sensor.name(), "+y");
    assert_eq!(cfg.imu.mounting.boom_y_in_sensor.name(), "+x");
    assert_eq!(cfg.imu.mounting.zero_offset_rad[2], (-90f64).to_radians());
}

#[test]
fn lvdt_rules() {
    refuses(
        &edit("slave_id = 1", "slave_id = 248"),
        "sensors.lvdt.slave_id",
        "1..247",
    );
    refuses(
        &edit("register_type = \"i16\"", "register_type = \"u32\""),
        "sensors.lvdt.register_type",
        "unknown",
    );
    refuses(
        &edit("register_kind = \"holding\"", "register_kind = \"coil\""),
        "sensors.lvdt.register_kind",
        "unknown",
    );
    refuses(
        &edit("register = 0", "register = 65536"),
        "sensors.lvdt.register",
        "register address",
    );
    refuses(
        &edit("poll_rate_hz = 200.0", "poll_rate_hz = 0.5"),
        "sensors.lvdt.poll_rate_hz",
        "between 1 and 1000",
    );
    refuses(
        &edit("timeout_ms = 20", "timeout_ms = 0"),
        "sensors.lvdt.timeout_ms",
        "between 1 and 5000",
    );
    refuses(
        &edit("volts_per_count = 0.0003125", "volts_per_count = 0.0"),
        "sensors.lvdt.volts_per_count",
        "other than 0",
    );
    refuses(
        &edit("volts_per_count = 0.0003125\n", ""),
        "sensors.lvdt.volts_per_count",
        "is required with register_type = \"i16\"",
    );
    refuses(
        &edit("register_type = \"i16\"", "register_type = \"f32\""),
        "sensors.lvdt.volts_per_count",
        "must not be set with register_type = \"f32\"",
    );
    refuses(
        &edit(
            "register_type = \"i16\"",
            "register_type = \"i16\"\nword_order = \"badc\"",
        ),
        "sensors.lvdt.word_order",
        "unknown",
    );
    refuses(
        &edit("range_mm = [-125.0, 125.0]", "range_mm = [125.0, -125.0]"),
        "sensors.lvdt.range_mm",
        "min < max",
    );
    refuses(
        &edit("gain_mm_per_volt = 12.5", "gain_mm_per_volt = 0.0"),
        "sensors.lvdt.calibration.gain_mm_per_volt",
        "other than 0",
    );
    refuses(
        &edit(
            "gain_mm_per_volt = 12.5\noffset_mm = 0.0",
            "points = [[-10.0, -125.0]]",
        ),
        "sensors.lvdt.calibration.points",
        "two points",
    );
    refuses(
        &edit(
            "gain_mm_per_volt = 12.5\noffset_mm = 0.0",
            "points = [[1.0, -125.0], [1.0, 125.0]]",
        ),
        "sensors.lvdt.calibration.points",
        "two different voltages",
    );
    refuses(
        &edit(
            "offset_mm = 0.0",
            "offset_mm = 0.0\npoints = [[0.0, 0.0], [1.0, 1.0]]",
        ),
        "sensors.lvdt.calibration",
        "either gain_mm_per_volt",
    );
    // Two points replace gain and offset: 0.5 V → 2 mm, 4.5 V → 102 mm.
    let text = edit(
        "gain_mm_per_volt = 12.5\noffset_mm = 0.0",
        "points = [[0.5, 2.0], [4.5, 102.0]]",
    );
    let cfg = RigConfig::from_toml_str(FILE, &text).unwrap();
    assert_eq!(cfg.lvdt.calibration.gain_mm_per_volt, 25.0);
    assert_eq!(cfg.lvdt.calibration.offset_mm, -10.5);
    // f32 registers need no volts_per_count and take a word order.
    let text = edit(
        "register_type = \"i16\"",
        "register_type = \"f32\"\nword_order = \"cdab\"",
    )
    .replacen("volts_per_count = 0.0003125\n", "", 1);
    let cfg = RigConfig::from_toml_str(FILE, &text).unwrap();
    assert_eq!(cfg.lvdt.calibration.volts_per_count, None);
    assert_eq!(cfg.lvdt.word_order, rigd::config::WordOrder::Cdab);
}
