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

use crate::support::sine_spec::{Sine, sine_spec};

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

// On simulated time (`--time-scale 0`): the rig's sensors run in lock-step with the tick,
// so the loop sees the configured rates however fast the machine runs the simulation.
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
    // The configured rates, every whole second of the run: IMU 200 Hz, LVDT polled at 200.
    assert!(
        stdout.contains("sensor rates while running: imu 200.0 Hz, lvdt 200.0 Hz"),
        "{stdout}"
    );
    let path = stdout
        .lines()
        .find_map(|l| l.strip_prefix("recording: "))
        .unwrap_or_else(|| panic!("no recording line in\n{stdout}"));
    let rec = rigd::record::reader::read(path).unwrap();
    assert!(!rec.truncated, "{:?}", rec.warnings);
    let running: Vec<_> = rec
        .ticks
        .iter()
        .filter(|t| t.state.state == "running")
        .collect();
    // 6 s of playout at the control rate, give or take the state-change ticks.
    assert!(running.len() > 1000, "{} running ticks", running.len());
    let summary = rec.metadata.get("run_summary").unwrap();
    assert_eq!(summary.get("end").map(String::as_str), Some("completed"));
    let samples: f64 = summary["disp_m.samples"].parse().unwrap();
    assert!(samples > 100.0, "{summary:?}");
    let rms: f64 = summary["disp_m.rms_measured"].parse().unwrap();
    assert!(rms > 0.0 && rms.is_finite(), "{summary:?}");
    // Every IMU and LVDT sample the loop used, by its reception time (tick − age): 200 a
    // second. The IMU's line at 230 400 bit/s is 84 % busy (EKF_EULER and IMU_SHORT every
    // cycle, SHIP_MOTION every fourth), so a frame queued behind a SHIP_MOTION arrives up to
    // 1.3 ms late and the spacing varies from 3.9 to 6.3 ms, as on the real port.
    let received = |t: &rigd::record::reader::TickRow, age_s: f64| {
        t.state.tick_time_ns as i64 - (age_s * 1e9).round() as i64
    };
    for (name, ages) in [
        (
            "imu",
            running
                .iter()
                .map(|t| (received(t, t.imu.age_s), t.imu.age_s))
                .collect::<Vec<_>>(),
        ),
        (
            "lvdt",
            running
                .iter()
                .map(|t| (received(t, t.lvdt.age_s), t.lvdt.age_s))
                .collect(),
        ),
    ] {
        let mut stamps: Vec<i64> = ages.iter().map(|a| a.0).collect();
        stamps.dedup();
        let span_s = (stamps[stamps.len() - 1] - stamps[0]) as f64 * 1e-9;
        let rate = (stamps.len() - 1) as f64 / span_s;
        assert!((rate - 200.0).abs() < 0.5, "{name}: {rate} Hz");
        let gaps: Vec<i64> = stamps.windows(2).map(|w| w[1] - w[0]).collect();
        let odd: Vec<_> = gaps
            .iter()
            .filter(|&&g| !(3_500_000..=8_000_000).contains(&g))
            .collect();
        assert!(odd.is_empty(), "{name}: gaps {odd:?}");
        let oldest = ages.iter().map(|a| a.1).fold(0.0, f64::max);
        assert!(oldest < 0.0071, "{name}: oldest sample used {oldest} s");
    }
    // On the mock clock every tick starts on its deadline.
    let late = rec
        .ticks
        .iter()
        .filter(|t| t.timing.lateness_ns != 0)
        .count();
    assert_eq!(late, 0);
}

/// Runs the short spec lengthened to `duration_s` on simulated time with `faults` switched
/// that long after the run was submitted, on `config` (default: the shipped mock rig).
fn simulated_run_with(
    name: &str,
    duration_s: u32,
    faults: Vec<(Duration, MockFault)>,
    config: Option<PathBuf>,
) -> (DaemonExit, rigd::record::reader::Recording) {
    let dir = temp_dir(name);
    // One spec file per length, shared: the recording names its path.
    let specs = std::env::temp_dir().join(format!("rigd-daemon-specs-{}", std::process::id()));
    std::fs::create_dir_all(&specs).unwrap();
    let spec = specs.join(format!("spec-{duration_s}s.toml"));
    let scratch = dir.join("spec.toml");
    std::fs::write(&scratch, short_spec(f64::from(duration_s))).unwrap();
    std::fs::rename(&scratch, &spec).unwrap();
    let exit = rigd::daemon::run(
        &config.unwrap_or_else(mock_config),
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
/// handed over at the tick before.
fn accepted_s(rec: &rigd::record::reader::Recording) -> f64 {
    let t = rec
        .ticks
        .iter()
        .find(|t| t.state.state != "parked")
        .unwrap();
    t.state.tick_time_ns as f64 * 1e-9
}

/// A sensor fault 5 s after the run was submitted (engaging takes about 3 s of rig time): the
/// run aborts with `code` once the sensor's last sample is older than its 50 ms stale limit
/// — within a sample period and a tick of that, on rig time, at any speed.
fn a_silenced_sensor_trips_its_stale_rule_on_rig_time(name: &str, fault: MockFault, code: &str) {
    let after = Duration::from_secs(5);
    let (exit, rec) = simulated_run_with(name, 20, vec![(after, fault)], None);
    let DaemonExit::RunEnded { summary, fault, .. } = exit else {
        unreachable!()
    };
    assert_eq!(summary.end, RunEnd::Aborted);
    let fault = fault.unwrap();
    assert_eq!(fault.code, code, "{fault:?}");
    let fault_s = accepted_s(&rec) - 0.002 + after.as_secs_f64();
    let trip_after = fault.at_s - fault_s;
    assert!(
        (0.045..0.060).contains(&trip_after),
        "tripped {trip_after} s after the fault"
    );
}

#[test]
fn an_unplugged_imu_trips_imu_stale_on_rig_time() {
    a_silenced_sensor_trips_its_stale_rule_on_rig_time(
        "imu-unplug",
        MockFault::ImuUnplug,
        "SAF-010",
    );
}

#[test]
fn a_daq_that_stops_answering_trips_lvdt_stale_on_rig_time() {
    a_silenced_sensor_trips_its_stale_rule_on_rig_time(
        "daq-timeout",
        MockFault::DaqTimeout(true),
        "SAF-012",
    );
}

/// An outage lasts what it lasts in rig time: 30 ms of a silent DAQ is inside the 50 ms
/// stale limit and the run completes; 80 ms is not and SAF-012 trips — every time.
#[test]
fn a_short_outage_rides_through_and_a_long_one_trips_exactly_as_the_rule_says() {
    let outage = |name: &str, ms: u64| {
        let on = Duration::from_secs(5);
        let faults = vec![
            (on, MockFault::DaqTimeout(true)),
            (on + Duration::from_millis(ms), MockFault::DaqTimeout(false)),
        ];
        let (exit, _) = simulated_run_with(name, 8, faults, None);
        let DaemonExit::RunEnded { summary, fault, .. } = exit else {
            unreachable!()
        };
        (summary.end, fault.map(|f| f.code))
    };
    assert_eq!(outage("outage-30", 30), (RunEnd::Completed, None));
    assert_eq!(
        outage("outage-80", 80),
        (RunEnd::Aborted, Some("SAF-012".to_string()))
    );
}

/// Everything a recording holds that a simulated run decides, in file order: each message's
/// topic, log time from the first message, and content — less the fields that measure wall
/// time (`/timing/loop` `compute_ns`, named so in its schema) or repeat the UTC-based log
/// time (`/log` `timestamp`) — and the metadata less the wall-clock start
/// (`run.started_utc*`, and the file name made from it).
fn simulated_content(path: &std::path::Path) -> Vec<String> {
    use rigd::record::reader::{Item, Reader, Row};
    let mut out = Vec::new();
    let mut t0 = None;
    for item in Reader::open(path).unwrap() {
        match item.unwrap() {
            Item::Message {
                topic,
                log_time_ns,
                mut row,
            } => {
                let t0 = *t0.get_or_insert(log_time_ns);
                match &mut row {
                    Row::Timing(t) => t.compute_ns = 0,
                    // Foxglove's log time stamp is the message's log time: from the UTC start.
                    Row::Log(l) => {
                        let ns = u64::from(l.timestamp.sec) * 1_000_000_000
                            + u64::from(l.timestamp.nsec);
                        assert_eq!(ns, log_time_ns);
                        l.timestamp.sec = 0;
                        l.timestamp.nsec = 0;
                    }
                    _ => {}
                }
                out.push(format!("{topic} {} {row:?}", log_time_ns - t0));
            }
            Item::Metadata { name, mut pairs } => {
                pairs.retain(|k, _| {
                    !(name == "run" && (k.starts_with("started_utc") || k == "file"))
                });
                out.push(format!("{name} {pairs:?}"));
            }
        }
    }
    out
}

/// Same config, spec, fault schedule and seeds: the same recording, message for message;
/// another IMU noise seed: a different one.
#[test]
fn identical_simulated_runs_record_identically_and_another_seed_differs() {
    let faults = || {
        vec![(
            Duration::from_secs(4),
            MockFault::ImuCrcErrors { probability: 0.2 },
        )]
    };
    let (_, a) = simulated_run_with("same-a", 4, faults(), None);
    let (_, b) = simulated_run_with("same-b", 4, faults(), None);
    let (a, b) = (simulated_content(&a.path), simulated_content(&b.path));
    assert!(a.len() > 10_000, "{} items", a.len());
    if let Some(k) = (0..a.len().min(b.len())).find(|&k| a[k] != b[k]) {
        panic!("item {k} differs:\n{}\n{}", a[k], b[k]);
    }
    assert_eq!(a.len(), b.len());

    let dir = temp_dir("seed");
    let text = std::fs::read_to_string(mock_config()).unwrap();
    let at = text.find("[mock.imu]").unwrap();
    let reseeded = format!(
        "{}{}",
        &text[..at],
        text[at..].replacen("seed = 1", "seed = 7", 1)
    );
    assert_ne!(reseeded, text);
    let config = dir.join("mock-rig-seed-7.toml");
    std::fs::write(&config, reseeded).unwrap();
    let (_, c) = simulated_run_with("seed-7", 4, faults(), Some(config));
    let c = simulated_content(&c.path);
    let differ = a.iter().zip(&c).filter(|(x, y)| x != y).count();
    assert!(differ > 1_000, "{differ} of {} items differ", a.len());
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
