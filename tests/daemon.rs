//! The daemon end to end on the mock rig: `rigd --config mock-rig.toml --run SPEC` brings up
//! the rig, runs the spec, prints the comparison table and leaves a readable recording.

// Test helpers: a failed set-up step should stop the test right there.
#![allow(clippy::unwrap_used)]

use std::path::PathBuf;
use std::process::Command;

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rigd-daemon-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn mock_config() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("rig-configs/mock-rig.toml")
}

/// A 6 s heave sine (20 mm, 1 Hz) with 1.5 s fades: short enough for a test in real time.
const SHORT_SPEC: &str = r#"
description = "Heave sine, 20 mm at 1 Hz, 6 s with 1.5 s fades"
rate_hz = 500
control_point_in_platform_m = [0.0, 0.0, 1.0]

[source]
kind = "synthetic"
duration_s = 6

[[source.components]]
kind = "sine"
dof = "heave"
amplitude_m = 0.02
frequency_hz = 1.0

[[steps]]
kind = "fade"
fade_in_s = 1.5
fade_out_s = 1.5
"#;

// The daemon runs its control loop in real time against wall-clock-paced sensor emulators:
// in a debug build on a loaded 2-core machine it trips SAF-015 (deadline overruns) or SAF-010
// (IMU stale), as seen in CI rehearsal. Run it on a quiet machine with
// `cargo test --test daemon -- --ignored` until the daemon can be stepped on the mock clock.
#[test]
#[ignore = "real-time daemon run: overruns on a loaded debug build (SAF-015); run with --ignored"]
fn a_short_run_on_the_mock_rig_prints_the_table_and_is_recorded() {
    let dir = temp_dir("run");
    let spec = dir.join("short.toml");
    std::fs::write(&spec, SHORT_SPEC).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_rigd"))
        .arg("--config")
        .arg(mock_config())
        .arg("--run")
        .arg(&spec)
        .arg("--recording-folder")
        .arg(dir.join("runs"))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "exit {:?}\n{stdout}\n{stderr}",
        out.status
    );
    assert!(stdout.contains("ended completed"), "{stdout}");
    assert!(stdout.contains("boom roll, deg"), "{stdout}");
    assert!(stdout.contains("centre displacement, mm"), "{stdout}");
    let path = stdout
        .lines()
        .find_map(|l| l.strip_prefix("recording: "))
        .unwrap_or_else(|| panic!("no recording line in\n{stdout}"));
    let rec = rigd::record::reader::read(path).unwrap();
    assert!(!rec.truncated, "{:?}", rec.warnings);
    let running = rec
        .ticks
        .iter()
        .filter(|t| t.state.state == "running")
        .count();
    // 6 s of playout at the control rate, give or take the state-change ticks.
    assert!(running > 1000, "{running} running ticks");
    let summary = rec.metadata.get("run_summary").unwrap();
    assert_eq!(summary.get("end").map(String::as_str), Some("completed"));
    let samples: f64 = summary["disp_m.samples"].parse().unwrap();
    assert!(samples > 100.0, "{summary:?}");
    let rms: f64 = summary["disp_m.rms_measured"].parse().unwrap();
    assert!(rms > 0.0 && rms.is_finite(), "{summary:?}");
}

#[test]
fn a_spec_beyond_the_stroke_is_refused_with_the_reason() {
    let dir = temp_dir("refused");
    let spec = dir.join("too-big.toml");
    std::fs::write(
        &spec,
        SHORT_SPEC
            .replace("amplitude_m = 0.02", "amplitude_m = 0.9")
            .replace("frequency_hz = 1.0", "frequency_hz = 0.05"),
    )
    .unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_rigd"))
        .arg("--config")
        .arg(mock_config())
        .arg("--run")
        .arg(&spec)
        .arg("--recording-folder")
        .arg(dir.join("runs"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("refused") || stderr.contains("pre-flight"),
        "{stderr}"
    );
}
