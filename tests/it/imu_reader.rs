//! The IMU reader against the IMU emulator over real pseudo-terminals: values through the
//! mounting and the f32 wire, decoder counters under corruption, the invalid-attitude flag,
//! a stuck sensor, and unplug / replug with silence detection and reconnection.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use rigd::config::{ImuMounting, SensorAxis};
use rigd::drivers::link::{Backoff, LinkError, LinkState, TimeSource};
use rigd::drivers::sbg::reader::{ImuOutputs, ImuReader, ImuReaderConfig, RatesSource};
use rigd::mock::imu_emulator::{
    BoomTruth, ImuEmulator, ImuEmulatorConfig, ImuFault, ImuRateLog, STANDARD_GRAVITY_M_PER_S2,
};
use tokio::runtime::Handle;

/// Monotonic ns since the test started (the stand-in for the rig clock).
fn clock() -> TimeSource {
    let start = Instant::now();
    TimeSource::new(move || start.elapsed().as_nanos() as u64)
}

/// IMU turned 90° on the boom: sensor x along the boom's left, sensor y forward, z down;
/// with a small levelling offset.
fn rotated_mounting() -> ImuMounting {
    ImuMounting {
        boom_x_in_sensor: SensorAxis::from_name("+y").unwrap(),
        boom_y_in_sensor: SensorAxis::from_name("+x").unwrap(),
        zero_offset_rad: [0.5f64.to_radians(), -0.25f64.to_radians(), 0.0],
    }
}

/// A boom rolling ±3° at 0.5 Hz, pitched 1°, yawed 20°, heaving ±20 mm at 0.5 Hz.
fn truth_at(t_ns: u64) -> BoomTruth {
    let t = t_ns as f64 * 1e-9;
    let w = std::f64::consts::TAU * 0.5;
    BoomTruth {
        attitude_rad: [
            3f64.to_radians() * (w * t).sin(),
            1f64.to_radians(),
            20f64.to_radians(),
        ],
        rate_rad_per_s: [3f64.to_radians() * w * (w * t).cos(), 0.01, -0.02],
        accel_m_per_s2: [0.1, -0.2, STANDARD_GRAVITY_M_PER_S2],
        heave_up_m: 0.02 * (w * t).sin(),
        heave_velocity_up_m_per_s: 0.02 * w * (w * t).cos(),
        heave_accel_up_m_per_s2: -0.02 * w * w * (w * t).sin(),
    }
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("rigd-imu-reader-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

struct Rig {
    emulator: ImuEmulator,
    reader: ImuReader,
    out: ImuOutputs,
}

fn start(emu_cfg: ImuEmulatorConfig, reader_mounting: ImuMounting, time: &TimeSource) -> Rig {
    start_with(emu_cfg, reader_mounting, time, Duration::from_millis(300))
}

fn start_with(
    emu_cfg: ImuEmulatorConfig,
    reader_mounting: ImuMounting,
    time: &TimeSource,
    reopen_after_silence: Duration,
) -> Rig {
    let rt = Handle::current();
    let emulator = ImuEmulator::start(&rt, emu_cfg, Arc::new(truth_at), time.clone()).unwrap();
    let path = emulator.device_path().unwrap();
    let cfg = ImuReaderConfig {
        port: path.to_string_lossy().into_owned(),
        baud_rate: 921_600,
        mounting: reader_mounting,
        silence_timeout: Duration::from_millis(100),
        reopen_after_silence: Some(reopen_after_silence),
        backoff: Backoff {
            initial: Duration::from_millis(20),
            max: Duration::from_millis(100),
        },
    };
    let (reader, out) = ImuReader::spawn(&rt, &cfg, time.clone());
    Rig {
        emulator,
        reader,
        out,
    }
}

/// Polls `f` every 5 ms until it returns `Some`, for at most `limit`.
async fn wait_for<T>(limit: Duration, what: &str, mut f: impl FnMut() -> Option<T>) -> T {
    let deadline = Instant::now() + limit;
    loop {
        if let Some(v) = f() {
            return v;
        }
        assert!(Instant::now() < deadline, "timed out waiting for {what}");
        tokio::time::sleep(Duration::from_millis(5)).await;
    }
}

fn attitude_seq(out: &ImuOutputs) -> u64 {
    out.attitude.writes()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn fresh_samples_carry_the_boom_truth_through_the_mounting() {
    let time = clock();
    // 0.3 s before the device's u32 µs clock wraps.
    let offset_us = u32::MAX - 300_000;
    let cfg = ImuEmulatorConfig {
        mounting: rotated_mounting(),
        device_time_offset_us: offset_us,
        ..Default::default()
    };
    let rig = start(cfg, rotated_mounting(), &time);
    let out = &rig.out;
    let first = wait_for(Duration::from_secs(2), "first attitude", || {
        out.attitude.read_waiting()
    })
    .await;
    let seq0 = first.seq;
    tokio::time::sleep(Duration::from_millis(600)).await;

    let a = out.attitude.read_waiting().unwrap();
    // 200 Hz for 0.6 s is 120; the emulator skips cycles on a loaded machine, so only a
    // floor well above the 50 Hz of SHIP_MOTION is asserted.
    assert!(a.seq - seq0 >= 40, "only {} new samples", a.seq - seq0);
    // Fresh: received within the last 50 ms of the test clock, and stamped by the slot.
    let now = time.now_ns();
    assert!(now - a.value.received_ns < 50_000_000, "stale sample");
    assert_eq!(a.written_ns, a.value.received_ns);
    // The device clock wrapped during the run; the unwrapped time went on past 2³².
    assert!(
        a.value.device_time_us > u64::from(u32::MAX),
        "{}",
        a.value.device_time_us
    );
    // The truth at the sample's own device time (emulator: stamp = offset + clock µs).
    let truth = truth_at((a.value.device_time_us - u64::from(offset_us)) * 1_000);
    let f32_eps = 1e-6;
    assert!(
        (a.value.roll_rad - truth.attitude_rad[0]).abs() < f32_eps,
        "{a:?} vs {truth:?}"
    );
    assert!((a.value.pitch_rad - truth.attitude_rad[1]).abs() < f32_eps);
    assert!((a.value.yaw_rad - truth.attitude_rad[2]).abs() < f32_eps);
    assert!(a.value.roll_usable);
    // The accuracies come back per boom angle (roll/pitch 0.05°, yaw 0.2°).
    assert!((a.value.roll_acc_rad - 0.05f64.to_radians()).abs() < 1e-9);
    assert!((a.value.yaw_acc_rad - 0.2f64.to_radians()).abs() < 1e-9);

    let r = out.rates.read_waiting().unwrap().value;
    assert_eq!(r.source, RatesSource::ImuShort);
    assert!(r.valid);
    let t = truth_at((r.device_time_us - u64::from(offset_us)) * 1_000);
    for k in 0..3 {
        // IMU_SHORT resolution: 2⁻²⁶ rad/s, 2⁻²⁰ m/s².
        assert!(
            (r.gyro_rad_per_s[k] - t.rate_rad_per_s[k]).abs() < 1e-7,
            "gyro {k}: {r:?}"
        );
        assert!(
            (r.accel_m_per_s2[k] - t.accel_m_per_s2[k]).abs() < 2e-6,
            "accel {k}: {r:?}"
        );
    }

    let h = out.heave.read_waiting().unwrap();
    assert!(h.value.valid);
    let t = truth_at((h.value.device_time_us - u64::from(offset_us)) * 1_000);
    assert!((h.value.heave_up_m - t.heave_up_m).abs() < 1e-7, "{h:?}");
    assert!((h.value.velocity_up_m_per_s - t.heave_velocity_up_m_per_s).abs() < 1e-7);
    // 50 Hz heave against 200 Hz attitude.
    let ratio = out.attitude.writes() as f64 / h.seq as f64;
    assert!((3.0..5.5).contains(&ratio), "attitude/heave ratio {ratio}");

    let c = out.counters.read_waiting().unwrap().value;
    assert_eq!(c.crc_errors, 0);
    assert!(c.frames_accepted >= a.seq);
    let s = out.status.read_waiting().unwrap().value;
    assert_eq!(s.link, LinkState::Connected);
    assert!(!s.silent);
    assert_eq!(s.connects, 1);

    rig.reader.stop().await;
    let s = out.status.read_waiting().unwrap().value;
    assert_eq!(s.link, LinkState::Stopped);
    rig.emulator.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn imu_data_log_and_standard_mounting_rates() {
    let time = clock();
    let cfg = ImuEmulatorConfig {
        imu_log: ImuRateLog::ImuData,
        imu_rate_hz: 100.0,
        ..Default::default()
    };
    let rig = start(cfg, ImuMounting::STANDARD, &time);
    let r = wait_for(Duration::from_secs(2), "rates", || {
        rig.out.rates.read_waiting()
    })
    .await
    .value;
    assert_eq!(r.source, RatesSource::ImuData);
    let t = truth_at(r.device_time_us * 1_000);
    for k in 0..3 {
        assert!(
            (r.gyro_rad_per_s[k] - t.rate_rad_per_s[k]).abs() < 1e-6,
            "{r:?}"
        );
    }
    // At rest the boom's z (up) feels +g.
    assert!((r.accel_m_per_s2[2] - STANDARD_GRAVITY_M_PER_S2).abs() < 1e-5);
    rig.reader.stop().await;
    rig.emulator.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn corrupted_bytes_grow_the_counters_and_good_frames_still_arrive() {
    let time = clock();
    let rig = start(ImuEmulatorConfig::default(), ImuMounting::STANDARD, &time);
    let out = &rig.out;
    wait_for(Duration::from_secs(2), "first attitude", || {
        out.attitude.read_waiting()
    })
    .await;
    rig.emulator
        .inject(ImuFault::CrcErrors { probability: 0.3 });
    rig.emulator.inject(ImuFault::Garbage {
        probability: 0.2,
        max_len: 40,
    });
    let seq0 = attitude_seq(out);
    tokio::time::sleep(Duration::from_millis(700)).await;
    let c = out.counters.read_waiting().unwrap().value;
    let stats = rig.emulator.stats();
    assert!(stats.frames_corrupted > 20, "{stats:?}");
    // Every corrupted frame that reached the reader is refused by its CRC (a flipped
    // payload bit cannot pass CRC-16), and the garbage is discarded.
    assert!(c.crc_errors > 10, "{c:?}");
    assert!(c.bytes_discarded > 0 && c.resyncs > 0, "{c:?}");
    let a = out.attitude.read_waiting().unwrap();
    // ≈ 60 % of 140 EKF_EULER frames pass; a loaded machine skips emulator cycles.
    assert!(a.seq - seq0 > 20, "good frames lost: {} new", a.seq - seq0);
    let t = truth_at(a.value.device_time_us * 1_000);
    assert!((a.value.roll_rad - t.attitude_rad[0]).abs() < 1e-6);
    assert!(!out.status.read_waiting().unwrap().value.silent);
    rig.reader.stop().await;
    rig.emulator.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn invalid_attitude_flag_marks_samples_unusable() {
    let time = clock();
    let rig = start(ImuEmulatorConfig::default(), ImuMounting::STANDARD, &time);
    let out = &rig.out;
    wait_for(Duration::from_secs(2), "usable attitude", || {
        out.attitude.read_waiting().filter(|s| s.value.roll_usable)
    })
    .await;
    rig.emulator.inject(ImuFault::InvalidAttitude(true));
    let bad = wait_for(Duration::from_secs(1), "unusable attitude", || {
        out.attitude.read_waiting().filter(|s| !s.value.roll_usable)
    })
    .await;
    assert!(!bad.value.solution_status.attitude_valid());
    assert_eq!(bad.value.solution_status.0 & 0xF, 4, "mode kept");
    rig.emulator.inject(ImuFault::InvalidAttitude(false));
    wait_for(Duration::from_secs(1), "usable again", || {
        out.attitude
            .read_waiting()
            .filter(|s| s.value.roll_usable && s.seq > bad.seq)
    })
    .await;
    rig.reader.stop().await;
    rig.emulator.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn stuck_sensor_keeps_time_stamps_but_freezes_values() {
    let time = clock();
    let cfg = ImuEmulatorConfig {
        noise: rigd::mock::imu_emulator::ImuNoise {
            attitude_std_rad: 1e-4,
            ..Default::default()
        },
        ..Default::default()
    };
    let rig = start(cfg, ImuMounting::STANDARD, &time);
    let out = &rig.out;
    wait_for(Duration::from_secs(2), "attitude", || {
        out.attitude.read_waiting()
    })
    .await;
    rig.emulator.inject(ImuFault::Stuck(true));
    tokio::time::sleep(Duration::from_millis(50)).await;
    let a = out.attitude.read_waiting().unwrap();
    tokio::time::sleep(Duration::from_millis(200)).await;
    let b = out.attitude.read_waiting().unwrap();
    assert!(b.seq > a.seq + 3, "samples keep coming");
    assert!(b.value.device_time_us > a.value.device_time_us);
    assert_eq!(
        (b.value.roll_rad, b.value.pitch_rad, b.value.yaw_rad),
        (a.value.roll_rad, a.value.pitch_rad, a.value.yaw_rad),
        "noisy values frozen"
    );
    assert!(
        b.value.unchanged_samples >= a.value.unchanged_samples + 3,
        "{} then {}",
        a.value.unchanged_samples,
        b.value.unchanged_samples
    );
    rig.emulator.inject(ImuFault::Stuck(false));
    wait_for(Duration::from_secs(1), "moving again", || {
        out.attitude
            .read_waiting()
            .filter(|s| s.value.roll_rad != a.value.roll_rad && s.value.unchanged_samples == 0)
    })
    .await;
    rig.reader.stop().await;
    rig.emulator.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn unplug_is_detected_and_replug_reconnects_at_the_same_path() {
    let time = clock();
    let dir = temp_dir("replug");
    let link = dir.join("ttyIMU");
    let cfg = ImuEmulatorConfig {
        link_path: Some(link.clone()),
        ..Default::default()
    };
    let mut rig = start(cfg, ImuMounting::STANDARD, &time);
    assert_eq!(rig.emulator.device_path().unwrap(), link);
    let out = rig.out.clone();
    wait_for(Duration::from_secs(2), "connected", || {
        out.attitude.read_waiting()
    })
    .await;

    rig.emulator.inject(ImuFault::Unplug);
    tokio::time::timeout(Duration::from_secs(1), rig.emulator.wait_unplugged())
        .await
        .unwrap();
    assert!(
        std::fs::symlink_metadata(&link).is_err(),
        "device path gone"
    );
    let lost = wait_for(Duration::from_secs(1), "link lost", || {
        let s = out.status.read_waiting()?.value;
        (s.link == LinkState::Reconnecting && s.silent).then_some(s)
    })
    .await;
    assert_eq!(lost.disconnects, 1);
    assert!(
        matches!(lost.last_error, LinkError::EndOfFile | LinkError::NotFound),
        "{lost:?}"
    );
    // Retries fail while the path is absent.
    let retrying = wait_for(Duration::from_secs(1), "failed reopen", || {
        let s = out.status.read_waiting()?.value;
        (s.open_failures >= 2).then_some(s)
    })
    .await;
    assert_eq!(retrying.last_error, LinkError::NotFound);
    let seq_at_unplug = out.attitude.writes();
    tokio::time::sleep(Duration::from_millis(100)).await;
    assert_eq!(
        out.attitude.writes(),
        seq_at_unplug,
        "no samples while unplugged"
    );

    rig.emulator.inject(ImuFault::Replug);
    let path = tokio::time::timeout(Duration::from_secs(1), rig.emulator.wait_plugged())
        .await
        .unwrap();
    assert_eq!(path, link);
    let back = wait_for(
        Duration::from_secs(2),
        "reconnected with fresh samples",
        || {
            let s = out.status.read_waiting()?.value;
            (s.link == LinkState::Connected && !s.silent && out.attitude.writes() > seq_at_unplug)
                .then_some(s)
        },
    )
    .await;
    assert_eq!(back.connects, 2);
    assert_eq!(rig.emulator.stats().plugs, 2);
    let a = out.attitude.read_waiting().unwrap();
    assert!(time.now_ns() - a.value.received_ns < 50_000_000);
    rig.reader.stop().await;
    rig.emulator.stop().await;
    let _ = std::fs::remove_dir_all(&dir);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn silence_without_link_loss_is_reported_and_cleared() {
    let time = clock();
    // Only STATUS, at 5 Hz: a frame, then 200 ms without one.
    let cfg = ImuEmulatorConfig {
        euler_rate_hz: 0.0,
        imu_rate_hz: 0.0,
        ship_motion_rate_hz: 0.0,
        status_rate_hz: 5.0,
        ..Default::default()
    };
    let rig = start_with(cfg, ImuMounting::STANDARD, &time, Duration::from_secs(5));
    let out = &rig.out;
    // STATUS frames every 200 ms with a 100 ms silence timeout: silent in between, not
    // silent right after each frame; the link stays up.
    wait_for(Duration::from_secs(2), "a silent gap", || {
        let s = out.status.read_waiting()?.value;
        (s.silent && s.connects == 1 && out.counters.read_waiting()?.value.frames_accepted > 0)
            .then_some(())
    })
    .await;
    wait_for(Duration::from_secs(2), "silence cleared by a frame", || {
        let s = out.status.read_waiting()?.value;
        (!s.silent).then_some(())
    })
    .await;
    let s = out.status.read_waiting().unwrap().value;
    assert_eq!(s.disconnects, 0, "short silences do not reopen the port");
    rig.reader.stop().await;
    rig.emulator.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_scheduled_fault_switches_at_the_injected_time() {
    let time = clock();
    let rig = start(ImuEmulatorConfig::default(), ImuMounting::STANDARD, &time);
    let out = &rig.out;
    wait_for(Duration::from_secs(2), "attitude", || {
        out.attitude.read_waiting()
    })
    .await;
    // On a whole microsecond, so it compares exactly with the device stamps (offset 0:
    // stamp = clock µs).
    let at_ns = (time.now_ns() / 1_000 + 150_000) * 1_000;
    rig.emulator
        .schedule(at_ns, ImuFault::InvalidAttitude(true));
    let mut last_good_us = 0;
    let bad = wait_for(Duration::from_secs(2), "the scheduled fault", || {
        let s = out.attitude.read_waiting()?;
        if s.value.roll_usable {
            last_good_us = s.value.device_time_us;
            None
        } else {
            Some(s)
        }
    })
    .await;
    let bad_ns = bad.value.device_time_us * 1_000;
    assert!(
        bad_ns >= at_ns,
        "switched {} µs early",
        (at_ns - bad_ns) / 1_000
    );
    assert!(
        // The next cycle after the switch time, unless the machine is very loaded.
        bad_ns < at_ns + 500_000_000,
        "switched late: {bad_ns} vs {at_ns}"
    );
    assert!(
        last_good_us * 1_000 < at_ns,
        "a usable sample after the switch"
    );
    rig.reader.stop().await;
    rig.emulator.stop().await;
}

#[test]
fn reader_config_from_the_lab_rig() {
    let lab = rigd::config::RigConfig::load(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/rig-configs/lab-hexapod.toml"
    )))
    .unwrap();
    let c = ImuReaderConfig::from_rig(&lab.imu);
    assert_eq!((c.port.as_str(), c.baud_rate), ("/dev/ttyUSB0", 230_400));
    assert_eq!(c.silence_timeout, Duration::from_millis(100));
    assert_eq!(c.mounting, ImuMounting::STANDARD);
}
