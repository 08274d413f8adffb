//! One pre-flight: `rigctl signal check` and the daemon's `start_run` refuse the same specs
//! with the same findings, rule and numbers (`src/control/preflight.rs`).

// Test helpers: a failed set-up step should stop the test right there.
#![allow(clippy::unwrap_used)]

use std::path::PathBuf;
use std::process::Command;

use rigd::daemon::{DaemonError, DaemonOptions};

use crate::support::sine_spec::{Sine, sine_spec};

fn mock_config() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("rig-configs/mock-rig.toml")
}

/// The finding lines `rigctl signal check` prints for `spec` (violation spans, and the run's
/// own failure), with its exit code.
fn signal_check(spec: &std::path::Path) -> (Option<i32>, Vec<String>) {
    let out = Command::new(env!("CARGO_BIN_EXE_rigctl"))
        .args(["signal", "check"])
        .arg(spec)
        .arg("--rig")
        .arg(mock_config())
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    let mut findings = Vec::new();
    let mut in_spans = false;
    for line in stdout.lines() {
        if line.starts_with("FAILED:") {
            in_spans = true;
        } else if in_spans && line.starts_with("  ") {
            findings.push(line.trim().to_string());
        } else {
            in_spans = false;
        }
        if line.starts_with("run: ") && !line.ends_with(" OK") {
            findings.push(line.to_string());
        }
    }
    (out.status.code(), findings)
}

/// The daemon's refusal of `spec` as its `--run`: the reasons it gives.
fn daemon_refusal(name: &str, spec: &std::path::Path) -> String {
    let dir =
        std::env::temp_dir().join(format!("rigd-one-preflight-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let err = rigd::daemon::run(
        &mock_config(),
        DaemonOptions {
            run_spec: Some(spec.to_path_buf()),
            recording_folder: Some(dir.join("runs")),
            socket: Some(dir.join("rigd.sock")),
            time_scale: Some(0.0),
            mock_faults: Vec::new(),
        },
    )
    .unwrap_err();
    match err {
        DaemonError::Refused(why) => why,
        other => panic!("{name}: not a refusal: {other}"),
    }
}

#[test]
fn signal_check_and_the_daemon_refuse_the_same_specs_with_the_same_findings() {
    let dir = std::env::temp_dir().join(format!("rigd-one-preflight-specs-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (name, sines, expect) in [
        // Past the stroke and the heave soft limit.
        (
            "too-high",
            vec![Sine::Heave {
                amplitude_m: 0.9,
                frequency_hz: 0.05,
            }],
            "heave",
        ),
        // Past the roll soft limit (15°).
        (
            "too-much-roll",
            vec![Sine::Roll {
                amplitude_deg: 20.0,
                frequency_hz: 0.05,
            }],
            "roll",
        ),
        // 2π·3 Hz·50 mm = 0.94 m/s of heave: legs faster than 0.5 m/s.
        (
            "too-fast",
            vec![Sine::Heave {
                amplitude_m: 0.05,
                frequency_hz: 3.0,
            }],
            "speed",
        ),
    ] {
        let spec = dir.join(format!("{name}.toml"));
        std::fs::write(&spec, sine_spec(8.0, 1.5, &sines)).unwrap();
        let (code, findings) = signal_check(&spec);
        assert_eq!(code, Some(1), "{name}: signal check passed it");
        assert!(!findings.is_empty(), "{name}: no findings printed");
        assert!(
            findings.iter().any(|f| f.contains(expect)),
            "{name}: {findings:?}"
        );
        let refusal = daemon_refusal(name, &spec);
        // Every finding of signal check is a reason of the daemon's, word for word (limits
        // and worst values with their units), and the daemon gives no other.
        let reasons: Vec<&str> = refusal
            .lines()
            .filter_map(|l| l.trim().strip_prefix("- "))
            .collect();
        // Listed in the same order; past MAX_FINDINGS the daemon counts the rest.
        let max = rigd::control::preflight::MAX_FINDINGS;
        let mut expected: Vec<String> = findings.iter().take(max).cloned().collect();
        if findings.len() > max {
            expected.push(format!("… and {} more", findings.len() - max));
        }
        assert_eq!(
            reasons, expected,
            "{name}: daemon {refusal}\nsignal check {findings:#?}"
        );
    }
}

#[test]
fn a_spec_that_passes_signal_check_is_accepted_by_the_daemon() {
    let dir = std::env::temp_dir().join(format!("rigd-one-preflight-ok-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let spec = dir.join("fine.toml");
    let fine = Sine::Heave {
        amplitude_m: 0.02,
        frequency_hz: 1.0,
    };
    std::fs::write(&spec, sine_spec(3.0, 1.0, &[fine])).unwrap();
    let (code, findings) = signal_check(&spec);
    assert_eq!(code, Some(0), "{findings:?}");
    let runs = dir.join("runs");
    let exit = rigd::daemon::run(
        &mock_config(),
        DaemonOptions {
            run_spec: Some(spec),
            recording_folder: Some(runs),
            socket: Some(dir.join("rigd.sock")),
            time_scale: Some(0.0),
            mock_faults: Vec::new(),
        },
    );
    assert!(exit.is_ok(), "{exit:?}");
}
