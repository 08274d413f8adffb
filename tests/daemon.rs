//! The daemon end to end on the mock rig: `rigd --config mock-rig.toml --run SPEC` brings up
//! the rig, runs the spec, prints the comparison table and leaves a readable recording.

// Test helpers: a failed set-up step should stop the test right there.
#![allow(clippy::unwrap_used)]

use std::path::PathBuf;
use std::process::Command;
use std::time::Duration;

use rigd::control::RunEnd;
use rigd::daemon::{DaemonExit, DaemonOptions};
use rigd::mock::MockFault;

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rigd-daemon-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn mock_config() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("rig-configs/mock-rig.toml")
}

#[path = "support/sine_spec.rs"]
mod sine_spec;
use sine_spec::{Sine, sine_spec};

/// Heave 20 mm at 1 Hz for `duration_s` with 1.5 s fades (6 s: short enough for a test in
/// real time).
fn short_spec(duration_s: f64) -> String {
    sine_spec(
        duration_s,
        1.5,
        &[Sine::Heave {
            amplitude_m: 0.02,
            frequency_hz: 1.0,
        }],
    )
}

// On the gated clock (`--time-scale 0`): the rig runs as fast as the sensor emulators and
// readers keep up with, and the clock waits for their samples at each tick, so a loaded
// 2-core machine running a debug build neither overruns nor sees stale sensors.
#[test]
fn a_short_run_on_the_mock_rig_prints_the_table_and_is_recorded() {
    let dir = temp_dir("run");
    let spec = dir.join("short.toml");
    std::fs::write(&spec, short_spec(6.0)).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_rigd"))
        .arg("--config")
        .arg(mock_config())
        .arg("--run")
        .arg(&spec)
        .arg("--recording-folder")
        .arg(dir.join("runs"))
        .arg("--time-scale")
        .arg("0")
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
    // The gate held the clock for the sensors and never gave up on a healthy one.
    for name in ["imu", "lvdt"] {
        let line = stdout
            .lines()
            .find(|l| l.starts_with(&format!("sensor gate {name}:")))
            .unwrap_or_else(|| panic!("no gate line for {name} in\n{stdout}"));
        assert!(line.contains(" 0 timeouts"), "{line}");
    }
    // On the mock clock every tick starts on its deadline.
    let late = rec
        .ticks
        .iter()
        .filter(|t| t.timing.lateness_ns != 0)
        .count();
    assert_eq!(late, 0);
}

/// Runs the short spec lengthened to `duration_s` on the gated clock with `faults` switched
/// that long after the run was submitted.
fn gated_run_with(
    name: &str,
    duration_s: u32,
    faults: Vec<(Duration, MockFault)>,
) -> (DaemonExit, rigd::record::reader::Recording) {
    let dir = temp_dir(name);
    let spec = dir.join("spec.toml");
    std::fs::write(&spec, short_spec(f64::from(duration_s))).unwrap();
    let exit = rigd::daemon::run(
        &mock_config(),
        DaemonOptions {
            run_spec: Some(spec),
            recording_folder: Some(dir.join("runs")),
            socket: Some(dir.join("rigd.sock")),
            time_scale: Some(0.0),
            mock_faults: faults,
        },
    )
    .unwrap();
    let DaemonExit::RunEnded { recording, .. } = &exit else {
        panic!("{exit:?}");
    };
    let rec = rigd::record::reader::read(recording).unwrap();
    (exit, rec)
}

/// Rig time the run was accepted at (its first tick out of parked), s; the faults were
/// handed over a few ticks before.
fn accepted_s(rec: &rigd::record::reader::Recording) -> f64 {
    let t = rec
        .ticks
        .iter()
        .find(|t| t.state.state != "parked")
        .unwrap();
    t.state.tick_time_ns as f64 * 1e-9
}

/// Which sensor channel of the gate a fault silences.
#[derive(Clone, Copy)]
enum Silenced {
    Imu,
    Lvdt,
}

/// A sensor fault 2 s into the playout (engaging takes about 3 s of rig time) on the gated
/// clock: the run aborts with `code`; the gate gives up on the silenced channel exactly once
/// (not once per tick), at the deadline half the stale limit after its last sample — about
/// when the fault came — and never on the other one; the trip follows once the last sample
/// is older than the 50 ms limit.
fn a_silenced_sensor_trips_after_one_gate_timeout(
    name: &str,
    fault: MockFault,
    silenced: Silenced,
    code: &str,
) {
    let after = Duration::from_secs(5);
    let (exit, rec) = gated_run_with(name, 20, vec![(after, fault)]);
    let DaemonExit::RunEnded {
        summary,
        fault,
        sensor_gate,
        ..
    } = exit
    else {
        unreachable!()
    };
    assert_eq!(summary.end, RunEnd::Aborted);
    let fault = fault.unwrap();
    assert_eq!(fault.code, code, "{fault:?}");
    let gate = sensor_gate.unwrap();
    let (gave_up, other) = match silenced {
        Silenced::Imu => (&gate.imu, &gate.lvdt),
        Silenced::Lvdt => (&gate.lvdt, &gate.imu),
    };
    assert_eq!(gave_up.timeouts, 1, "{gate:?}");
    assert_eq!(other.timeouts, 0, "{gate:?}");
    let timed_out_s = gave_up.last_timeout_at_ns as f64 * 1e-9;
    let fault_s = accepted_s(&rec) + after.as_secs_f64();
    assert!(
        (fault_s - 0.1..fault_s + 0.1).contains(&timed_out_s),
        "gate timed out at {timed_out_s} s, the sensor silent from about {fault_s} s"
    );
    let trip_after = fault.at_s - timed_out_s;
    assert!(
        (0.020..0.035).contains(&trip_after),
        "tripped {trip_after} s after the timeout"
    );
}

#[test]
fn an_unplugged_imu_still_trips_imu_stale_on_the_gated_clock_after_one_gate_timeout() {
    a_silenced_sensor_trips_after_one_gate_timeout(
        "imu-unplug",
        MockFault::ImuUnplug,
        Silenced::Imu,
        "SAF-010",
    );
}

#[test]
fn a_daq_that_stops_answering_trips_lvdt_stale_on_the_gated_clock() {
    a_silenced_sensor_trips_after_one_gate_timeout(
        "daq-timeout",
        MockFault::DaqTimeout(true),
        Silenced::Lvdt,
        "SAF-012",
    );
}

#[test]
fn a_spec_beyond_the_stroke_is_refused_with_the_reason() {
    let dir = temp_dir("refused");
    let spec = dir.join("too-big.toml");
    let too_big = Sine::Heave {
        amplitude_m: 0.9,
        frequency_hz: 0.05,
    };
    std::fs::write(&spec, sine_spec(6.0, 1.5, &[too_big])).unwrap();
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

/// The lab config brings up the hardware backend. This machine has no CAN support, so
/// start-up must fail cleanly, naming the interface and the OS's reason — and mock-only
/// options are refused before anything is opened.
#[test]
fn the_hardware_backend_names_its_can_interface_and_refuses_mock_only_options() {
    let dir = temp_dir("hardware");
    let lab = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("rig-configs/lab-hexapod.toml");
    let rigd = |extra: &[&str]| {
        let out = Command::new(env!("CARGO_BIN_EXE_rigd"))
            .arg("--config")
            .arg(&lab)
            .arg("--socket")
            .arg(dir.join("rigd.sock"))
            .arg("--recording-folder")
            .arg(dir.join("runs"))
            .args(extra)
            .output()
            .unwrap();
        (
            out.status.code(),
            String::from_utf8_lossy(&out.stderr).into_owned(),
        )
    };
    let (code, stderr) = rigd(&["--time-scale", "0"]);
    assert_eq!(code, Some(1), "{stderr}");
    assert!(
        stderr.contains("--time-scale is for the mock rig only"),
        "{stderr}"
    );
    if std::path::Path::new("/sys/class/net/can0").exists() {
        eprintln!("skipped the start-up half: this machine has a can0");
        return;
    }
    let (code, stderr) = rigd(&[]);
    assert_eq!(code, Some(1), "{stderr}");
    assert!(
        stderr.contains("cannot open SocketCAN interface can0")
            && stderr.contains("No such device"),
        "{stderr}"
    );
    assert!(!dir.join("rigd.sock").exists(), "no socket served");
}
