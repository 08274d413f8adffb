//! The bus-load budget of notes section 11, and its use in config validation.

use rigd::config::bus_load::{self, MAX_WORST_CASE_PERCENT, master_pdo_set};
use rigd::config::{ConfigError, RigConfig};

const LAB: &str = include_str!("../../../rig-configs/lab-hexapod.toml");

#[test]
fn scenario_a_is_1187_nominal_1435_worst_bits_per_cycle() {
    let a = bus_load::bus_load(500.0, 1_000_000, &master_pdo_set(6, None));
    assert_eq!(a.nominal_bits_per_cycle, 1187.0);
    assert_eq!(a.worst_bits_per_cycle, 1435.0);
    assert!((a.nominal_percent() - 59.35).abs() < 1e-9);
    assert!((a.worst_percent() - 71.75).abs() < 1e-9);
    let k = bus_load::check(
        1000.0,
        1_000_000,
        &master_pdo_set(6, None),
        MAX_WORST_CASE_PERCENT,
    );
    let e = k.unwrap_err();
    assert_eq!(e.load.available_bits_per_cycle, 1000.0);
    assert!((e.load.worst_percent() - 143.5).abs() < 1e-9);
}

#[test]
fn the_lab_config_at_1_khz_is_refused_naming_the_numbers() {
    assert!(RigConfig::from_toml_str("lab", LAB).is_ok());
    let text = LAB.replacen("rate_hz = 500.0", "rate_hz = 1000.0", 1);
    let err = RigConfig::from_toml_str("lab.toml", &text).unwrap_err();
    let ConfigError::Invalid { problems, .. } = &err else {
        panic!("{err}")
    };
    assert_eq!(problems.len(), 1, "{err}");
    assert_eq!(problems[0].key, "control.rate_hz");
    let msg = err.to_string();
    for part in [
        "lab.toml: control.rate_hz = 1000",
        "1435 worst-case bits",
        "1000 bits per cycle",
        "143.5 %",
        "80 % limit",
    ] {
        assert!(msg.contains(part), "{part:?} in {msg}");
    }
    // A 500 kbit/s bus cannot carry 500 Hz either.
    let text = LAB.replacen("bitrate = 1000000", "bitrate = 500000", 1);
    let err = RigConfig::from_toml_str("lab.toml", &text)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("control.rate_hz") && err.contains("143.5 %"),
        "{err}"
    );
    // 250 Hz fits the slower bus.
    let text = text.replacen("rate_hz = 500.0", "rate_hz = 250.0", 1);
    assert!(RigConfig::from_toml_str("lab.toml", &text).is_ok());
}

#[test]
fn the_mock_backend_is_not_refused_but_reports_what_the_lab_bus_would_carry() {
    let mock = include_str!("../../../rig-configs/mock-rig.toml").replacen(
        "rate_hz = 500.0",
        "rate_hz = 1000.0",
        1,
    );
    let cfg = RigConfig::from_toml_str("mock", &mock).unwrap();
    let load = cfg.cyclic_bus_load();
    assert_eq!(load.worst_bits_per_cycle, 1435.0);
    assert!((load.worst_percent() - 143.5).abs() < 1e-9);
}
