//! `rigctl imu decode` end to end, on capture files written here with the library encoder.

// Test helpers outside #[test] fns fail loudly on broken fixtures; that is the point.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};

use crate::support::cli::{rigctl, temp_dir};
use crate::support::sbg_fixtures::*;
use rigd::csv::CsvFile;
use rigd::drivers::sbg::{Log, LogKind, encode};

const N_EULER: u32 = 60;
const START_US: u32 = u32::MAX - 99_999; // 100 ms before the device clock wraps

/// 200 Hz EKF_EULER across the wrap, 50 Hz SHIP_MOTION, one STATUS, all other logs once,
/// NMEA garbage, one corrupted frame and one too-short SHIP_MOTION.
fn write_capture(dir: &Path) -> PathBuf {
    let mut b = b"$PSBGA,boot*00\r\n".to_vec();
    for k in 0..N_EULER {
        let ts = START_US.wrapping_add(k * 5_000);
        encode::log_frame(&Log::EkfEuler(euler(ts, 0.002 * k as f32)), &mut b);
        if k % 4 == 0 {
            encode::log_frame(&Log::ShipMotion(ship(ts, 0.01 * k as f32)), &mut b);
        }
        if k == 30 {
            encode::log_frame(&Log::Status(status(ts)), &mut b);
            let mut bad = log_frame(&Log::EkfEuler(euler(ts, 9.0)));
            bad[20] ^= 0xFF;
            b.extend(bad);
            b.extend(frame(9, 0, &[0u8; 10]));
        }
    }
    for kind in [
        LogKind::UtcTime,
        LogKind::ImuData,
        LogKind::ImuShort,
        LogKind::EkfQuat,
        LogKind::EkfNav,
    ] {
        encode::log_frame(&sample(kind, START_US), &mut b);
    }
    let path = dir.join("capture.bin");
    std::fs::write(&path, b).unwrap();
    path
}

#[test]
fn ekf_euler_csv_to_file() {
    let dir = temp_dir("euler");
    let cap = write_capture(&dir);
    let out = dir.join("euler.csv");
    let o = rigctl(&[
        "imu",
        "decode",
        cap.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains("60 EKF_EULER rows"));

    let csv = CsvFile::read(&out).unwrap();
    assert_eq!(
        csv.headers,
        [
            "time_us",
            "roll_deg",
            "pitch_deg",
            "yaw_deg",
            "roll_acc_deg",
            "pitch_acc_deg",
            "yaw_acc_deg",
            "solution_mode",
            "attitude_valid"
        ]
    );
    assert_eq!(
        csv.rows.len(),
        N_EULER as usize,
        "the corrupted frame is not a row"
    );
    let cols = csv
        .numeric_columns(&[
            "time_us",
            "roll_deg",
            "yaw_deg",
            "solution_mode",
            "attitude_valid",
        ])
        .unwrap();
    for (k, &time_us) in cols[0].iter().enumerate() {
        assert_eq!(
            time_us,
            f64::from(START_US) + 5_000.0 * k as f64,
            "unwrapped time"
        );
        let roll_rad = f64::from(0.002 * k as f32);
        assert!((cols[1][k] - roll_rad.to_degrees()).abs() < 1e-9);
        assert!((cols[2][k] - f64::from(1.5f32).to_degrees()).abs() < 1e-9);
        assert_eq!(cols[3][k], 4.0);
        assert_eq!(cols[4][k], 1.0);
    }
    assert!(cols[0][N_EULER as usize - 1] > 4_294_967_296.0);
}

#[test]
fn other_logs_to_stdout() {
    let dir = temp_dir("others");
    let cap = write_capture(&dir);
    let cap = cap.to_str().unwrap();

    let o = rigctl(&["imu", "decode", cap, "--log", "ship-motion"]);
    assert!(o.status.success());
    let csv = CsvFile::parse("stdout", &String::from_utf8(o.stdout).unwrap()).unwrap();
    assert_eq!(csv.rows.len(), 15);
    let heave = csv
        .numeric_columns(&["heave_down_m", "heave_valid"])
        .unwrap();
    assert!((heave[0][3] - f64::from(0.01 * 12.0f32)).abs() < 1e-12);
    assert!(heave[1].iter().all(|&v| v == 1.0));

    for (kind, rows, column) in [
        ("status", 1, "cpu_usage_percent"),
        ("utc-time", 1, "gps_tow_ms"),
        ("imu-data", 1, "accel_z_m_per_s2"),
        ("imu-short", 1, "gyro_z_rad_per_s"),
        ("ekf-quat", 1, "q0_w"),
        ("ekf-nav", 1, "latitude_deg"),
        ("ship-motion-hp", 0, "heave_down_m"),
    ] {
        let o = rigctl(&["imu", "decode", cap, "--log", kind]);
        assert!(o.status.success(), "{kind}");
        let csv = CsvFile::parse(kind, &String::from_utf8(o.stdout).unwrap()).unwrap();
        assert_eq!(csv.rows.len(), rows, "{kind}");
        assert!(csv.find(column).is_some(), "{kind} has {column}");
    }
    let o = rigctl(&["imu", "decode", cap, "--log", "ekf-nav"]);
    let csv = CsvFile::parse("nav", &String::from_utf8(o.stdout).unwrap()).unwrap();
    let lat = csv.numeric_columns(&["latitude_deg"]).unwrap();
    assert_eq!(lat[0][0], 33.290_123_456_789);
}

#[test]
fn summary_and_json() {
    let dir = temp_dir("summary");
    let cap = write_capture(&dir);
    let cap = cap.to_str().unwrap();

    let o = rigctl(&["imu", "decode", cap, "--summary"]);
    assert!(o.status.success());
    let text = String::from_utf8(o.stdout).unwrap();
    // 60 + 15 + 1 + 1 (short SHIP_MOTION) + 5 frames; one CRC error.
    assert!(text.contains("frames accepted    82"), "{text}");
    assert!(text.contains("crc errors         1"), "{text}");
    assert!(text.contains("log rejections     1"), "{text}");
    assert!(text.contains("EKF_EULER        60 / 0"), "{text}");
    assert!(text.contains("SHIP_MOTION      15 / 1"), "{text}");
    assert!(!text.contains("time_us"), "no CSV mixed into the summary");

    let out = dir.join("x.csv");
    let o = rigctl(&[
        "imu",
        "decode",
        cap,
        "--json",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["file"], cap);
    assert_eq!(v["counters"]["frames_accepted"], 82);
    assert_eq!(v["counters"]["crc_errors"], 1);
    assert_eq!(v["counters"]["bytes_discarded"].as_u64().unwrap(), 16 + 49);
    assert_eq!(v["logs"]["EKF_EULER"]["accepted"], 60);
    assert_eq!(v["logs"]["SHIP_MOTION"]["rejected"], 1);
    assert_eq!(v["logs"]["EKF_NAV"]["accepted"], 1);
    assert_eq!(
        CsvFile::read(&out).unwrap().rows.len(),
        60,
        "--out still written"
    );
}

#[test]
fn unreadable_or_frameless_file_fails() {
    let dir = temp_dir("errors");
    let missing = dir.join("nope.bin");
    let o = rigctl(&["imu", "decode", missing.to_str().unwrap()]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("nope.bin") && err.contains("cannot read"),
        "{err}"
    );

    let junk = dir.join("junk.bin");
    std::fs::write(&junk, garbage(5, 5000)).unwrap();
    let o = rigctl(&["imu", "decode", junk.to_str().unwrap(), "--summary"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no valid sbgECom frame"));

    let o = rigctl(&["imu", "decode", junk.to_str().unwrap(), "--log", "mag"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("expected one of"));

    let cap = write_capture(&dir);
    let bad_out = dir.join("no-such-dir").join("out.csv");
    let o = rigctl(&[
        "imu",
        "decode",
        cap.to_str().unwrap(),
        "--out",
        bad_out.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("cannot write"));
}
