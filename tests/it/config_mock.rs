//! The `[mock]` rig-config section: the shipped mock rig carries sensible values, a config
//! without the section gets the documented defaults, every rule refuses a broken value with
//! the file, the key and the reason, and the boom truth's parameters resolve against
//! `[suspension]` as documented.

use rigd::config::{
    ConfigError, MockConfig, RigConfig, SuspensionOverrides, SuspensionParameterSet,
};
use rigd::physics::SuspensionParams;

const LAB: &str = include_str!("../../rig-configs/lab-hexapod.toml");
const MOCK: &str = include_str!("../../rig-configs/mock-rig.toml");
const FILE: &str = "rig-configs/x.toml";

/// The lab config (no `[mock]` section) with `section` appended.
fn lab_with(section: &str) -> String {
    format!("{LAB}\n{section}\n")
}

fn load(text: &str) -> RigConfig {
    RigConfig::from_toml_str(FILE, text).unwrap_or_else(|e| panic!("{e}"))
}

/// Asserts that the text is refused with a line naming the file, `key` and `reason`.
fn refuses(text: &str, key: &str, reason: &str) {
    let err = match RigConfig::from_toml_str(FILE, text) {
        Ok(_) => panic!("config was accepted"),
        Err(e @ ConfigError::Invalid { .. }) => e.to_string(),
        Err(e) => panic!("expected a validation error, got: {e}"),
    };
    let hit = err
        .lines()
        .any(|l| l.starts_with(&format!("{FILE}: {key} ")) && l.contains(reason));
    assert!(hit, "expected `{FILE}: {key} … {reason}` in:\n{err}");
}

#[test]
fn the_shipped_mock_rig_carries_its_simulation_settings_in_si() {
    let cfg = load(MOCK);
    let m = cfg.mock;
    assert_eq!(m.drive_natural_frequency_hz, 15.0);
    assert_eq!(m.drive_damping_ratio, 0.9);
    assert_eq!(m.drive_velocity_feedforward, 1.0);
    assert_eq!(m.boom.parameters, None);
    assert_eq!(m.boom.overrides.k_lat, Some(27_048.0));
    assert_eq!(m.boom.pivot_friction_torque_n_m, 20.0);
    assert!((m.boom.pivot_friction_smoothing_rad_per_s - 0.3f64.to_radians()).abs() < 1e-15);
    assert!((m.imu.attitude_noise_std_rad - 0.01f64.to_radians()).abs() < 1e-15);
    assert!((m.imu.gyro_noise_std_rad_per_s - 0.05f64.to_radians()).abs() < 1e-15);
    assert!((m.imu.roll_bias_rad - 0.02f64.to_radians()).abs() < 1e-15);
    assert!((m.imu.latency_s - 0.005).abs() < 1e-15);
    assert_eq!((m.imu.seed, m.lvdt.seed), (1, 2));
    assert!((m.lvdt.noise_std_m - 5e-5).abs() < 1e-15);
    assert!((m.lvdt.latency_s - 0.002).abs() < 1e-15);

    // The truth differs from the model exactly by the 5 % stiffer lateral absorber.
    let model = SuspensionParams::from_config(&cfg.suspension).unwrap();
    let truth = SuspensionParams::from_config(&m.boom.truth_suspension(&cfg.suspension)).unwrap();
    assert!((truth.k_lat / model.k_lat - 1.05).abs() < 1e-12);
    assert_eq!(
        SuspensionParams {
            k_lat: model.k_lat,
            ..truth
        },
        model
    );
}

#[test]
fn without_the_section_the_defaults_apply_and_the_truth_is_the_model() {
    let cfg = load(LAB);
    assert_eq!(cfg.mock, MockConfig::default());
    assert_eq!(cfg.mock.drive_natural_frequency_hz, 15.0);
    assert_eq!(cfg.mock.boom.pivot_friction_torque_n_m, 0.0);
    assert_eq!(cfg.mock.imu.attitude_noise_std_rad, 0.0);
    assert_eq!(cfg.mock.lvdt.latency_s, 0.0);
    assert_eq!(
        cfg.mock.boom.truth_suspension(&cfg.suspension),
        cfg.suspension
    );
    // An empty section is the same as none.
    assert_eq!(load(&lab_with("[mock]")).mock, MockConfig::default());
}

#[test]
fn the_boom_truth_inherits_the_model_unless_it_names_its_own_set() {
    let pivot = "pivot_in_platform_m = [0.0, 0.0, 1.0]";
    let with_model_override = LAB.replacen(
        pivot,
        &format!("{pivot}\n[suspension.overrides]\nc_vert = 6000.0"),
        1,
    );
    // Inherit: the model's set and its c_vert override, the mock's k_lat on top, and the
    // mock's own geometry.
    let cfg = load(&format!(
        "{with_model_override}\n[mock.boom]\nh_a_m = 1.6\n[mock.boom.overrides]\nk_lat = 30000.0\n"
    ));
    let t = cfg.mock.boom.truth_suspension(&cfg.suspension);
    assert_eq!(t.parameters, SuspensionParameterSet::Initial);
    assert_eq!((t.h_a_m, t.w_a_m), (1.6, 0.5));
    assert_eq!(t.pivot_in_platform_m, cfg.suspension.pivot_in_platform_m);
    assert_eq!(
        t.overrides,
        SuspensionOverrides {
            k_lat: Some(30_000.0),
            c_vert: Some(6000.0),
            ..Default::default()
        }
    );
    // Own set: the model's overrides are dropped.
    let cfg = load(&format!(
        "{with_model_override}\n[mock.boom]\nparameters = \"optimum\"\n"
    ));
    let t = cfg.mock.boom.truth_suspension(&cfg.suspension);
    assert_eq!(t.parameters, SuspensionParameterSet::Optimum);
    assert_eq!(t.overrides, SuspensionOverrides::default());
    assert_eq!(
        SuspensionParams::from_config(&t).unwrap(),
        SuspensionParams::optimum()
    );
}

#[test]
fn drive_rules() {
    refuses(
        &lab_with("[mock]\ndrive_natural_frequency_hz = 0.1"),
        "mock.drive_natural_frequency_hz",
        "between 0.5 and 200 Hz",
    );
    refuses(
        &lab_with("[mock]\ndrive_natural_frequency_hz = nan"),
        "mock.drive_natural_frequency_hz",
        "between 0.5 and 200 Hz",
    );
    refuses(
        &lab_with("[mock]\ndrive_damping_ratio = 0.0"),
        "mock.drive_damping_ratio",
        "between 0.05 and 5",
    );
    refuses(
        &lab_with("[mock]\ndrive_velocity_feedforward = 1.5"),
        "mock.drive_velocity_feedforward",
        "between 0 and 1",
    );
    let plain = load(&lab_with("[mock]\ndrive_velocity_feedforward = 0.0"));
    assert_eq!(plain.mock.drive_velocity_feedforward, 0.0);
}

#[test]
fn boom_rules() {
    refuses(
        &lab_with("[mock.boom]\nparameters = \"best\""),
        "mock.boom.parameters",
        "unknown",
    );
    refuses(
        &lab_with("[mock.boom]\nh_a_m = 0.0"),
        "mock.boom.h_a_m",
        "greater than 0",
    );
    refuses(
        &lab_with("[mock.boom]\nw_a_m = -1.0"),
        "mock.boom.w_a_m",
        "greater than 0",
    );
    refuses(
        &lab_with("[mock.boom]\npivot_friction_torque_n_m = -5.0"),
        "mock.boom.pivot_friction_torque_n_m",
        "at least 0",
    );
    refuses(
        &lab_with("[mock.boom]\npivot_friction_smoothing_deg_per_s = 0.0"),
        "mock.boom.pivot_friction_smoothing_deg_per_s",
        "greater than 0",
    );
    refuses(
        &lab_with("[mock.boom.overrides]\nk_lat = 0.0"),
        "mock.boom.overrides.k_lat",
        "greater than 0",
    );
    refuses(
        &lab_with("[mock.boom.overrides]\nc_lat = -1.0"),
        "mock.boom.overrides.c_lat",
        "at least 0",
    );
}

#[test]
fn sensor_error_rules() {
    refuses(
        &lab_with("[mock.imu]\nattitude_noise_deg = -0.1"),
        "mock.imu.attitude_noise_deg",
        "at least 0",
    );
    refuses(
        &lab_with("[mock.imu]\ngyro_noise_deg_per_s = inf"),
        "mock.imu.gyro_noise_deg_per_s",
        "at least 0",
    );
    refuses(
        &lab_with("[mock.imu]\nroll_bias_deg = 12.0"),
        "mock.imu.roll_bias_deg",
        "within ±10 degrees",
    );
    refuses(
        &lab_with("[mock.imu]\nlatency_ms = 1500.0"),
        "mock.imu.latency_ms",
        "between 0 and 1000 ms",
    );
    refuses(
        &lab_with("[mock.imu]\nseed = -1"),
        "mock.imu.seed",
        "at least 0",
    );
    refuses(
        &lab_with("[mock.lvdt]\nnoise_mm = -0.01"),
        "mock.lvdt.noise_mm",
        "at least 0",
    );
    refuses(
        &lab_with("[mock.lvdt]\nrest_position_mm = 2000.0"),
        "mock.lvdt.rest_position_mm",
        "within ±1000 mm",
    );
    refuses(
        &lab_with("[mock.lvdt]\nlatency_ms = -1.0"),
        "mock.lvdt.latency_ms",
        "between 0 and 1000 ms",
    );
}

#[test]
fn mock_problems_are_reported_with_the_others() {
    let text = lab_with("[mock]\ndrive_damping_ratio = 9.0\n[mock.lvdt]\nnoise_mm = -1.0")
        .replacen("rate_hz = 500.0", "rate_hz = 5.0", 1);
    let err = RigConfig::from_toml_str(FILE, &text)
        .unwrap_err()
        .to_string();
    for key in [
        "control.rate_hz",
        "mock.drive_damping_ratio",
        "mock.lvdt.noise_mm",
    ] {
        assert!(err.contains(&format!("{FILE}: {key} ")), "{key} in:\n{err}");
    }
}

#[test]
fn an_unknown_mock_key_names_its_line() {
    let text = lab_with("[mock.imu]\nlatency_s = 0.005");
    match RigConfig::from_toml_str(FILE, &text) {
        Err(ConfigError::Parse {
            line, ref message, ..
        }) => {
            let expected = text
                .lines()
                .position(|l| l.starts_with("latency_s"))
                .unwrap()
                + 1;
            assert_eq!(line, expected);
            assert!(message.contains("latency_s"), "{message}");
        }
        other => panic!("expected a parse error, got {other:?}"),
    }
}
