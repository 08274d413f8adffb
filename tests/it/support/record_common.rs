//! Shared helpers of the record tests: a deterministic synthetic run and exact comparisons.
#![allow(clippy::unwrap_used, clippy::expect_used)] // shared test helpers

use std::path::PathBuf;

use rigd::record::reader::TickRow;
use rigd::record::{
    Event, EventKind, ImuSample, LiveMetrics, LoopTiming, LvdtSample, NamedCode, Prediction,
    RunMetadata, TickRecord,
};

/// 2026-12-13T04:15:00Z, the brief's example start time.
pub const STARTED_UTC_NS: u64 = 1_797_135_300 * 1_000_000_000;
/// Injected-clock reading at that instant.
pub const CLOCK_AT_START_NS: u64 = 5_000_000_000;
/// 500 Hz.
pub const PERIOD_NS: u64 = 2_000_000;

pub const PARKED: NamedCode = NamedCode::new(1, "parked");
pub const ENGAGING: NamedCode = NamedCode::new(2, "engaging");
pub const RUNNING: NamedCode = NamedCode::new(3, "running");
pub const PARKING: NamedCode = NamedCode::new(4, "parking");
pub const OPERATION_ENABLED: NamedCode = NamedCode::new(39, "operation_enabled");
pub const QUICK_STOP_ACTIVE: NamedCode = NamedCode::new(7, "quick_stop_active");

/// A fresh, empty folder under the system temp dir.
pub fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir()
        .join("rigd-record-tests")
        .join(format!("{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

pub fn rig_config_text() -> String {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/rig-configs/lab-hexapod.toml");
    std::fs::read_to_string(path).unwrap()
}

pub fn metadata() -> RunMetadata {
    RunMetadata {
        started_utc_ns: STARTED_UTC_NS,
        clock_at_start_ns: CLOCK_AT_START_NS,
        rig_config_toml: rig_config_text(),
        signal_spec: "[source]\nkind = \"synthetic\"\nname = \"hongze-synthetic\"\n".to_string(),
        extra: vec![("operator".to_string(), "test".to_string())],
    }
}

/// Tick `k` of a synthetic run at `period_ns`; every field varies with `k`.
pub fn tick(k: u64, period_ns: u64) -> TickRecord {
    let t = k as f64 * period_ns as f64 * 1e-9;
    let commanded = [
        0.01 * t.sin(),
        0.005 * t.cos(),
        0.02 * (2.0 * t).sin(),
        0.05 * (0.5 * t).sin(),
        0.01 * (3.0 * t).cos(),
        1e-3 * t,
    ];
    let mut measured = commanded;
    for (i, m) in measured.iter_mut().enumerate() {
        *m += 1e-5 * ((k + i as u64) % 7) as f64 / 7.0;
    }
    let mut setpoint = [0.0; 6];
    let mut feedback = [0.0; 6];
    let mut error = [0.0; 6];
    for i in 0..6 {
        let fi = i as f64;
        setpoint[i] = 1.0 + 0.01 * fi + 0.001 * (t + fi).sin();
        feedback[i] = setpoint[i] - 1e-5 * (fi + 1.0) * (t * 0.3).cos();
        error[i] = setpoint[i] - feedback[i];
    }
    let mut drives = [OPERATION_ENABLED; 6];
    if k % 500 > 480 {
        drives[(k / 500 % 6) as usize] = QUICK_STOP_ACTIVE;
    }
    TickRecord {
        cycle: k,
        tick_time_ns: CLOCK_AT_START_NS + 1_000_000 + k * period_ns,
        run_time_s: t,
        state: if k < 100 { ENGAGING } else { RUNNING },
        commanded_pose: commanded,
        measured_pose: measured,
        fk_ok: !k.is_multiple_of(97),
        leg_setpoint_m: setpoint,
        leg_feedback_m: feedback,
        following_error_m: error,
        drive_state: drives,
        imu: ImuSample {
            roll_rad: 0.01 * (1.3 * t).sin(),
            pitch_rad: 0.002 * (0.9 * t).cos(),
            valid: k % 50 != 7,
            age_s: if k.is_multiple_of(300) {
                f64::INFINITY
            } else {
                0.001 * (k % 5) as f64
            },
        },
        lvdt: LvdtSample {
            disp_mm: 60.0 * (0.7 * t).sin(),
            valid: k % 90 != 3,
            age_s: 0.002,
        },
        prediction: Prediction {
            boom_roll_rad: 0.0098 * (1.3 * t - 0.1).sin(),
            centre_disp_m: 0.059 * (0.7 * t - 0.05).sin(),
        },
        metrics: LiveMetrics {
            roll_rms_measured_rad: 0.007 + 1e-6 * k as f64,
            roll_rms_predicted_rad: 0.0069,
            roll_window_rms_measured_rad: 0.0071,
            roll_window_rms_predicted_rad: 0.0068,
            roll_rmse_rad: 0.000_25,
            roll_correlation: if k < 10 { f64::NAN } else { 0.97 },
            disp_rms_measured_m: 0.0618,
            disp_rms_predicted_m: 0.0623,
            disp_window_rms_measured_m: 0.061,
            disp_window_rms_predicted_m: 0.062,
            disp_rmse_m: 0.0013,
            disp_correlation: 0.95,
        },
        timing: LoopTiming {
            lateness_ns: (k % 17) as i64 * 1000 - 3000,
            compute_ns: 50_000 + (k % 13) * 100,
            overruns: k / 400,
        },
        queue_drops: 0,
    }
}

/// Events of the synthetic run, sent just before tick `k`.
pub fn event_before(k: u64, period_ns: u64) -> Option<Event> {
    let tick_time_ns = tick(k, period_ns).tick_time_ns;
    let kind = match k {
        0 => EventKind::StateChange {
            from: PARKED,
            to: ENGAGING,
            reason: NamedCode::new(1, "engage_command"),
        },
        50 => EventKind::Command {
            command: "engage",
            accepted: false,
            detail: "already engaging",
        },
        100 => EventKind::StateChange {
            from: ENGAGING,
            to: RUNNING,
            reason: NamedCode::new(2, "at_start_pose"),
        },
        1000 => EventKind::Fault {
            rule_id: "SAF-003",
            reaction: NamedCode::new(2, "park_cat1"),
            leg_index: None,
            value: 0.12,
            limit: 0.05,
            detail: "IMU sample too old",
        },
        1001 => EventKind::Fault {
            rule_id: "SAF-002",
            reaction: NamedCode::new(3, "disable_cat0"),
            leg_index: Some(4),
            value: f64::NAN,
            limit: 0.005,
            detail: "following error",
        },
        1002 => EventKind::StateChange {
            from: RUNNING,
            to: PARKING,
            reason: NamedCode::new(3, "fault"),
        },
        _ => return None,
    };
    Some(Event {
        cycle: k,
        tick_time_ns,
        kind,
    })
}

/// Equal, or both NaN (non-finite values are recorded as null and read back as NaN).
pub fn same(recorded: f64, read: f64) -> bool {
    if recorded.is_finite() {
        recorded.to_bits() == read.to_bits()
    } else {
        read.is_nan()
    }
}

pub fn assert_same(what: &str, recorded: &[f64], read: &[f64]) {
    assert_eq!(recorded.len(), read.len(), "{what}");
    for (i, (a, b)) in recorded.iter().zip(read).enumerate() {
        assert!(same(*a, *b), "{what}[{i}]: wrote {a:e}, read {b:e}");
    }
}

/// Every field of a tick read back equals what was sent.
pub fn assert_tick_matches(row: &TickRow, t: &TickRecord) {
    let c = t.cycle;
    assert_eq!(row.cycle(), c);
    assert_eq!(
        row.log_time_ns,
        STARTED_UTC_NS + (t.tick_time_ns - CLOCK_AT_START_NS),
        "log time {c}"
    );
    for (name, cycle, time) in [
        ("state", row.state.cycle, row.state.tick_time_ns),
        ("commanded", row.commanded.cycle, row.commanded.tick_time_ns),
        ("measured", row.measured.cycle, row.measured.tick_time_ns),
        (
            "setpoint",
            row.leg_setpoint.cycle,
            row.leg_setpoint.tick_time_ns,
        ),
        (
            "feedback",
            row.leg_feedback.cycle,
            row.leg_feedback.tick_time_ns,
        ),
        (
            "error",
            row.following_error.cycle,
            row.following_error.tick_time_ns,
        ),
        ("drives", row.drives.cycle, row.drives.tick_time_ns),
        ("imu", row.imu.cycle, row.imu.tick_time_ns),
        ("lvdt", row.lvdt.cycle, row.lvdt.tick_time_ns),
        (
            "prediction",
            row.prediction.cycle,
            row.prediction.tick_time_ns,
        ),
        ("timing", row.timing.cycle, row.timing.tick_time_ns),
    ] {
        assert_eq!((cycle, time), (c, t.tick_time_ns), "{name} {c}");
    }
    assert_same("run_time_s", &[t.run_time_s], &[row.state.run_time_s]);
    assert_eq!(row.state.state_code, t.state.code);
    assert_eq!(row.state.state, t.state.name);
    assert_same("commanded", &t.commanded_pose, &row.commanded.pose());
    assert_same("measured", &t.measured_pose, &row.measured.pose());
    assert_eq!(row.measured.fk_ok, t.fk_ok);
    assert_same("setpoint", &t.leg_setpoint_m, &row.leg_setpoint.legs_m());
    assert_same("feedback", &t.leg_feedback_m, &row.leg_feedback.legs_m());
    assert_same("error", &t.following_error_m, &row.following_error.legs_m());
    assert_eq!(row.drives.codes(), t.drive_state.map(|d| d.code));
    assert_eq!(row.drives.names(), t.drive_state.map(|d| d.name));
    assert_same(
        "imu",
        &[t.imu.roll_rad, t.imu.pitch_rad, t.imu.age_s],
        &[row.imu.roll_rad, row.imu.pitch_rad, row.imu.age_s],
    );
    assert_eq!(row.imu.valid, t.imu.valid);
    assert_same(
        "lvdt",
        &[t.lvdt.disp_mm, t.lvdt.age_s],
        &[row.lvdt.disp_mm, row.lvdt.age_s],
    );
    assert_eq!(row.lvdt.valid, t.lvdt.valid);
    assert_same(
        "prediction",
        &[t.prediction.boom_roll_rad, t.prediction.centre_disp_m],
        &[row.prediction.boom_roll_rad, row.prediction.centre_disp_m],
    );
    assert_eq!(
        (
            row.timing.lateness_ns,
            row.timing.compute_ns,
            row.timing.overruns
        ),
        (t.timing.lateness_ns, t.timing.compute_ns, t.timing.overruns)
    );
}
