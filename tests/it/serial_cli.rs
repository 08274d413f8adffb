//! `rigctl imu listen` and `rigctl daq read` against the emulators on pseudo-terminals.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::process::{Command, Output};
use std::sync::Arc;
use std::time::{Duration, Instant};

use rigd::config::{ImuMounting, RegisterType};
use rigd::drivers::link::TimeSource;
use rigd::mock::daq_emulator::{DaqEmulator, DaqEmulatorConfig, DaqFault};
use rigd::mock::imu_emulator::{BoomTruth, ImuEmulator, ImuEmulatorConfig, ImuFault};
use serde_json::Value;
use tokio::runtime::Handle;

const LAB: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/rig-configs/lab-hexapod.toml");

fn clock() -> TimeSource {
    let start = Instant::now();
    TimeSource::new(move || start.elapsed().as_nanos() as u64)
}

/// Runs rigctl off the async runtime (the emulators keep running meanwhile).
async fn rigctl(args: &[&str]) -> Output {
    let args: Vec<String> = args.iter().map(|s| s.to_string()).collect();
    tokio::task::spawn_blocking(move || {
        Command::new(env!("CARGO_BIN_EXE_rigctl"))
            .args(&args)
            .output()
            .unwrap()
    })
    .await
    .unwrap()
}

fn json_lines(out: &Output) -> Vec<Value> {
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{e}: {l}")))
        .collect()
}

/// Boom rolled 2° (left up), pitched 1°, yawed 30°: in SBG's frame roll 2°, pitch −1°,
/// yaw −30°.
fn boom_at_rest_tilted(_t: u64) -> BoomTruth {
    BoomTruth {
        attitude_rad: [2f64.to_radians(), 1f64.to_radians(), 30f64.to_radians()],
        ..BoomTruth::AT_REST
    }
}

fn imu_emulator(time: &TimeSource) -> ImuEmulator {
    let cfg = ImuEmulatorConfig {
        mounting: ImuMounting::STANDARD,
        ..Default::default()
    };
    ImuEmulator::start(
        &Handle::current(),
        cfg,
        Arc::new(boom_at_rest_tilted),
        time.clone(),
    )
    .unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn imu_listen_json_prints_attitude_and_counters() {
    let time = clock();
    let emu = imu_emulator(&time);
    let port = emu.device_path().unwrap();
    let port = port.to_str().unwrap();
    emu.inject(ImuFault::CrcErrors { probability: 0.1 });
    let out = rigctl(&[
        "imu",
        "listen",
        "--port",
        port,
        "--baud",
        "921600",
        "--seconds",
        "0.6",
        "--json",
    ])
    .await;
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let lines = json_lines(&out);
    let (last, eulers) = lines.split_last().unwrap();
    assert!(
        eulers.len() >= 50,
        "{} EKF_EULER lines in 0.6 s at 200 Hz",
        eulers.len()
    );
    for e in eulers {
        assert!((e["roll_deg"].as_f64().unwrap() - 2.0).abs() < 1e-4, "{e}");
        assert!((e["pitch_deg"].as_f64().unwrap() + 1.0).abs() < 1e-4, "{e}");
        assert!((e["yaw_deg"].as_f64().unwrap() + 30.0).abs() < 1e-4, "{e}");
        assert_eq!(e["attitude_valid"], Value::Bool(true));
    }
    let t: Vec<u64> = eulers
        .iter()
        .map(|e| e["time_us"].as_u64().unwrap())
        .collect();
    assert!(t.windows(2).all(|w| w[1] > w[0]), "device time increases");
    assert_eq!(
        last["ekf_euler_logs"].as_u64().unwrap(),
        eulers.len() as u64
    );
    let c = &last["counters"];
    assert!(c["frames_accepted"].as_u64().unwrap() >= eulers.len() as u64);
    assert!(
        c["crc_errors"].as_u64().unwrap() > 0,
        "corrupted frames are counted: {c}"
    );
    emu.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn imu_listen_text_shows_invalid_attitude_and_fails_without_frames() {
    let time = clock();
    let emu = imu_emulator(&time);
    emu.inject(ImuFault::InvalidAttitude(true));
    let port = emu.device_path().unwrap();
    let port = port.to_str().unwrap().to_string();
    let out = rigctl(&["imu", "listen", "--port", &port, "--seconds", "0.4"]).await;
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("roll    2.0000°"), "{text}");
    assert!(text.contains("NOT VALID"), "{text}");
    assert!(
        text.contains("EKF_EULER logs;") && text.contains("0 CRC errors"),
        "{text}"
    );

    // Unplugged: the port is gone.
    emu.inject(ImuFault::Unplug);
    let mut emu = emu;
    tokio::time::timeout(Duration::from_secs(1), emu.wait_unplugged())
        .await
        .unwrap();
    let out = rigctl(&["imu", "listen", "--port", &port, "--seconds", "0.2"]).await;
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("cannot open") && err.contains(&port), "{err}");
    emu.stop().await;

    // A port that delivers nothing.
    let silent = ImuEmulator::start(
        &Handle::current(),
        ImuEmulatorConfig {
            euler_rate_hz: 0.0,
            imu_rate_hz: 0.0,
            ship_motion_rate_hz: 0.0,
            status_rate_hz: 0.0,
            ..Default::default()
        },
        Arc::new(boom_at_rest_tilted),
        time.clone(),
    )
    .unwrap();
    let p = silent.device_path().unwrap();
    let out = rigctl(&[
        "imu",
        "listen",
        "--port",
        p.to_str().unwrap(),
        "--seconds",
        "0.2",
    ])
    .await;
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no EKF_EULER log received"));
    silent.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn daq_read_prints_raw_volts_and_millimetres_with_the_rig_calibration() {
    let time = clock();
    // The lab config: i16 counts, 0.3125 mV/count, 12.5 mm/V. 0.8 V = 2560 counts = 10 mm.
    let emu = DaqEmulator::start(
        &Handle::current(),
        DaqEmulatorConfig {
            register_type: RegisterType::I16,
            ..Default::default()
        },
        Arc::new(|_| 0.8),
        time.clone(),
    )
    .unwrap();
    let port = emu.device_path().unwrap();
    let port = port.to_str().unwrap().to_string();
    let base = [
        "daq",
        "read",
        "--port",
        &port,
        "--slave",
        "1",
        "--register",
        "0",
        "--type",
        "i16",
    ];
    let mut args = base.to_vec();
    args.extend([
        "--count",
        "3",
        "--interval-ms",
        "10",
        "--json",
        "--rig",
        LAB,
    ]);
    let out = rigctl(&args).await;
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let lines = json_lines(&out);
    assert_eq!(lines.len(), 3);
    for (k, l) in lines.iter().enumerate() {
        assert_eq!(l["poll"].as_u64(), Some(k as u64 + 1));
        assert_eq!(l["raw"].as_f64(), Some(2560.0));
        assert!((l["volts"].as_f64().unwrap() - 0.8).abs() < 1e-12, "{l}");
        assert!((l["mm"].as_f64().unwrap() - 10.0).abs() < 1e-9, "{l}");
        assert_eq!(l["in_range"], Value::Bool(true));
    }
    // Text, without a rig: raw counts only.
    let out = rigctl(&base).await;
    assert!(out.status.success());
    assert_eq!(
        String::from_utf8_lossy(&out.stdout).trim(),
        "poll 1: raw 2560"
    );

    // Exception versus link failure.
    emu.inject(DaqFault::Exception(Some(0x02)));
    let mut args = base.to_vec();
    args.push("--json");
    let out = rigctl(&args).await;
    assert_eq!(out.status.code(), Some(1));
    let l = &json_lines(&out)[0];
    assert_eq!(l["error"], "exception");
    assert_eq!(l["code"].as_u64(), Some(2));
    assert!(
        l["message"]
            .as_str()
            .unwrap()
            .contains("illegal data address"),
        "{l}"
    );
    emu.inject(DaqFault::Exception(None));
    emu.inject(DaqFault::NoAnswer(true));
    let mut args = base.to_vec();
    args.extend(["--timeout-ms", "50"]);
    let out = rigctl(&args).await;
    assert_eq!(out.status.code(), Some(1));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("link failure: no reply from slave 1 within 50 ms"),
        "{text}"
    );
    emu.stop().await;
}

#[tokio::test]
async fn daq_read_refuses_bad_arguments_and_missing_ports() {
    let out = rigctl(&[
        "daq",
        "read",
        "--port",
        "/dev/null",
        "--slave",
        "1",
        "--register",
        "0",
        "--type",
        "u32",
    ])
    .await;
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("unknown register type `u32`"));
    let out = rigctl(&[
        "daq",
        "read",
        "--port",
        "/dev/null",
        "--slave",
        "0",
        "--register",
        "0",
    ])
    .await;
    assert_eq!(out.status.code(), Some(2));
    let out = rigctl(&[
        "daq",
        "read",
        "--port",
        "/nonexistent/rigd-daq",
        "--slave",
        "1",
        "--register",
        "0",
    ])
    .await;
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("cannot open /nonexistent/rigd-daq"), "{err}");
}
