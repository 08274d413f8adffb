//! Log layer of the sbgECom codec against docs/sbg-ecom.md section 6: every payload size
//! of table 6.10, optional groups and defaults, field-for-field encode/decode, IMU_SHORT
//! scaling, time-stamp unwrapping in captures.

// Test helpers outside #[test] fns fail loudly on broken fixtures; that is the point.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use crate::support::sbg_fixtures::*;
use rigd::drivers::sbg::encode::{
    self, EkfEulerLayout, EkfQuatLayout, ShipMotionLayout, StatusLayout, UtcTimeLayout,
};
use rigd::drivers::sbg::status::ImuStatus;
use rigd::drivers::sbg::{
    Decoder, ImuShort, Log, LogError, LogKind, ShipMotionStatus, Status, decode_capture,
};

const TS: u32 = 123_456;

/// A payload of exactly `len` bytes: the full current layout, cut or padded with 0xA5
/// (bytes a future firmware might append).
fn payload_of_len(kind: LogKind, len: usize) -> Vec<u8> {
    let mut p = Vec::new();
    encode::log_payload(&sample(kind, TS), &mut p);
    p.resize(len, 0xA5);
    p
}

/// Decodes a payload through the whole stack: frame, decoder, log layer.
fn decode_via_frame(kind: LogKind, payload: &[u8]) -> Result<Log, LogError> {
    let mut d = Decoder::new();
    d.push(&frame(kind.msg_id(), 0, payload));
    let r = d.next_log().expect("one frame");
    assert_eq!(
        d.counters().frames_accepted,
        1,
        "the frame itself is always valid"
    );
    r
}

#[test]
fn table_6_10_sizes() {
    use LogKind::*;
    // (log, payload size, accepted) from table 6.10, both firmware columns, "also seen",
    // and the first size of "must reject"; 0 is always rejected.
    let table = [
        (Status, 26, true),
        (Status, 27, true),
        (Status, 22, true),
        (Status, 21, false),
        (UtcTime, 21, true),
        (UtcTime, 33, true),
        (UtcTime, 20, false),
        (ImuData, 58, true),
        (ImuData, 57, false),
        (ImuShort, 32, true),
        (ImuShort, 31, false),
        (EkfEuler, 32, true),
        (EkfEuler, 40, true),
        (EkfEuler, 48, true),
        (EkfEuler, 31, false),
        (EkfQuat, 36, true),
        (EkfQuat, 44, true),
        (EkfQuat, 35, false),
        (EkfNav, 72, true),
        (EkfNav, 71, false),
        (ShipMotion, 46, true),
        (ShipMotion, 32, true),
        (ShipMotion, 31, false),
        (ShipMotionHp, 46, true),
        (ShipMotionHp, 32, true),
        (ShipMotionHp, 31, false),
    ];
    for (kind, len, accepted) in table {
        let r = decode_via_frame(kind, &payload_of_len(kind, len));
        assert_eq!(r.is_ok(), accepted, "{kind} with {len} bytes: {r:?}");
        if let Ok(log) = r {
            assert_eq!(log.kind(), kind);
        }
    }
    for kind in LogKind::ALL {
        assert_eq!(
            decode_via_frame(kind, &[]),
            Err(LogError::TooShort {
                kind,
                len: 0,
                min: kind.min_payload_len()
            })
        );
    }
}

/// Expected decode of `sample(kind)` cut to `len` bytes: fields of groups not wholly
/// present take their documented defaults.
fn expected_at_len(kind: LogKind, len: usize) -> Log {
    let mut log = sample(kind, TS);
    match &mut log {
        Log::Status(s) => {
            if len < 26 {
                s.up_time_s = 0;
            }
            if len < 27 {
                s.cpu_usage_percent = Status::CPU_USAGE_UNKNOWN;
            }
        }
        Log::UtcTime(u) if len < 33 => {
            u.clock_bias_std_s = f64::NAN;
            u.clock_sf_error_std = f64::NAN;
            u.clock_residual_error_s = f64::NAN;
        }
        Log::EkfEuler(e) if len < 40 => {
            e.mag_declination_rad = f64::NAN;
            e.mag_inclination_rad = f64::NAN;
        }
        Log::EkfQuat(q) if len < 44 => {
            q.mag_declination_rad = f64::NAN;
            q.mag_inclination_rad = f64::NAN;
        }
        Log::ShipMotion(s) | Log::ShipMotionHp(s) if len < 46 => {
            s.vel_x_m_per_s = 0.0;
            s.vel_y_m_per_s = 0.0;
            s.vel_z_m_per_s = 0.0;
            s.status = ShipMotionStatus(0);
        }
        _ => {}
    }
    log
}

#[test]
fn every_payload_size_from_0_to_beyond_the_current_layout() {
    for kind in LogKind::ALL {
        let min = kind.min_payload_len();
        for len in 0..=kind.current_payload_len() + 12 {
            let r = decode_via_frame(kind, &payload_of_len(kind, len));
            if len < min {
                assert_eq!(
                    r,
                    Err(LogError::TooShort { kind, len, min }),
                    "{kind} {len}"
                );
            } else {
                // Debug formatting compares NaN defaults too.
                let got = format!("{:?}", r.unwrap());
                let want = format!("{:?}", expected_at_len(kind, len));
                assert_eq!(got, want, "{kind} with {len} bytes");
            }
        }
    }
}

#[test]
fn every_log_round_trips_field_for_field() {
    for kind in LogKind::ALL {
        let log = sample(kind, 987_654_321);
        let bytes = log_frame(&log);
        assert_eq!(
            bytes.len(),
            kind.current_payload_len() + 9,
            "{kind} frame size"
        );
        let capture = decode_capture(&bytes);
        assert_eq!(capture.logs.len(), 1, "{kind}");
        assert_eq!(capture.logs[0].log, log, "{kind}");
        assert_eq!(log_frame(&capture.logs[0].log), bytes, "{kind} re-encodes");
    }
    // Frame sizes of doc section 9.
    let sizes: Vec<usize> = [
        LogKind::Status,
        LogKind::UtcTime,
        LogKind::ImuData,
        LogKind::ImuShort,
        LogKind::EkfEuler,
        LogKind::EkfQuat,
        LogKind::EkfNav,
        LogKind::ShipMotion,
    ]
    .iter()
    .map(|&k| log_frame(&sample(k, 0)).len())
    .collect();
    assert_eq!(sizes, [36, 42, 67, 41, 49, 53, 81, 55]);
}

#[test]
fn legacy_layouts_round_trip() {
    let cases: Vec<(LogKind, Vec<u8>)> = vec![
        (LogKind::Status, {
            let mut p = Vec::new();
            let Log::Status(s) = sample(LogKind::Status, TS) else {
                unreachable!()
            };
            encode::status(&s, StatusLayout::Bytes22, &mut p);
            p
        }),
        (LogKind::Status, {
            let mut p = Vec::new();
            let Log::Status(s) = sample(LogKind::Status, TS) else {
                unreachable!()
            };
            encode::status(&s, StatusLayout::Bytes26, &mut p);
            p
        }),
        (LogKind::UtcTime, {
            let mut p = Vec::new();
            encode::utc_time(&utc(TS), UtcTimeLayout::Bytes21, &mut p);
            p
        }),
        (LogKind::EkfEuler, {
            let mut p = Vec::new();
            encode::ekf_euler(&euler(TS, 0.1), EkfEulerLayout::Bytes32, &mut p);
            p
        }),
        (LogKind::EkfQuat, {
            let mut p = Vec::new();
            encode::ekf_quat(&quat(TS), EkfQuatLayout::Bytes36, &mut p);
            p
        }),
        (LogKind::ShipMotion, {
            let mut p = Vec::new();
            encode::ship_motion(&ship(TS, 0.25), ShipMotionLayout::Bytes32, &mut p);
            p
        }),
    ];
    let layouts = [22, 26, 21, 32, 36, 32];
    for ((kind, payload), len) in cases.into_iter().zip(layouts) {
        assert_eq!(payload.len(), len, "{kind}");
        assert_eq!(
            payload,
            payload_of_len(kind, len)[..],
            "{kind} legacy layout is a prefix"
        );
        let log = Log::decode(kind, &payload).unwrap();
        assert_eq!(
            format!("{log:?}"),
            format!("{:?}", expected_at_len(kind, len))
        );
    }
    assert_eq!(StatusLayout::Bytes26.payload_len(), 26);
    assert_eq!(ShipMotionLayout::Bytes46.payload_len(), 46);
}

#[test]
fn status_fields_sit_at_the_errata_offsets() {
    let mut p = Vec::new();
    let Log::Status(s) = sample(LogKind::Status, 0x0102_0304) else {
        unreachable!()
    };
    encode::status(&s, StatusLayout::Bytes27, &mut p);
    assert_eq!(p[22..26], 3_600u32.to_le_bytes(), "UP_TIME at 22");
    assert_eq!(p[26], 42, "CPU_USAGE at 26, not 23");
    let d = Status::decode(&p).unwrap();
    assert_eq!(d.cpu_usage(), Some(42));
    assert!(d.general.healthy() && d.com.porta_tx_ok());
    // SHIP_MOTION status is a u16 at offset 44.
    let mut p = Vec::new();
    encode::ship_motion(&ship(0, 0.5), ShipMotionLayout::Bytes46, &mut p);
    assert_eq!(p[44..46], [0x13, 0x00]);
    let Ok(Log::ShipMotion(m)) = Log::decode(LogKind::ShipMotion, &p) else {
        panic!()
    };
    assert!(m.status.heave_valid() && m.status.heave_vel_aided() && m.status.period_valid());
    assert_eq!(m.heave_m, 0.5, "heave stays + down as on the wire");
}

#[test]
fn ekf_nav_unaligned_f64_fields() {
    let n = nav(77);
    let mut p = Vec::new();
    encode::ekf_nav(&n, &mut p);
    assert_eq!(p.len(), 72);
    assert_eq!(p[28..36], n.latitude_deg.to_le_bytes());
    // Decode from an odd offset inside a larger buffer.
    let mut shifted = vec![0u8; 3];
    shifted.extend(&p);
    let d = Log::decode(LogKind::EkfNav, &shifted[3..]).unwrap();
    let Log::EkfNav(d) = d else { panic!() };
    assert_eq!(d.latitude_deg, 33.290_123_456_789);
    assert_eq!(d.longitude_deg, 118.812_345_678_901);
    assert!(d.solution_status.velocity_valid() && d.solution_status.position_valid());
}

#[test]
fn imu_short_scaling_honours_the_high_scale_bit() {
    let mut p = Vec::new();
    p.extend(1_000u32.to_le_bytes());
    p.extend(0x03FFu16.to_le_bytes());
    for raw in [1_048_576i32, -2_097_152, -10_289_152] {
        p.extend(raw.to_le_bytes());
    }
    for raw in [67_108_864i32, -33_554_432, i32::MAX] {
        p.extend(raw.to_le_bytes());
    }
    p.extend((-640i16).to_le_bytes());
    let Ok(Log::ImuShort(d)) = Log::decode(LogKind::ImuShort, &p) else {
        panic!()
    };
    assert_eq!(d.accel_x_m_per_s2, 1.0);
    assert_eq!(d.accel_y_m_per_s2, -2.0);
    assert_eq!(d.accel_z_m_per_s2, -9.8125);
    assert_eq!(d.gyro_x_rad_per_s, 1.0);
    assert_eq!(d.gyro_y_rad_per_s, -0.5);
    // Saturation of the standard scale: 2³¹/2²⁶ ≈ 32 rad/s; decoded in f64 without loss.
    assert_eq!(d.gyro_z_rad_per_s, f64::from(i32::MAX) / 67_108_864.0);
    assert_ne!(
        d.gyro_z_rad_per_s,
        f64::from(i32::MAX as f32) / 67_108_864.0
    );
    assert_eq!(d.temperature_c, -2.5);

    // Same raw values with bit 10 set: gyros / 12 304 174.
    p[4..6].copy_from_slice(&0x07FFu16.to_le_bytes());
    let Ok(Log::ImuShort(h)) = Log::decode(LogKind::ImuShort, &p) else {
        panic!()
    };
    assert_eq!(h.accel_x_m_per_s2, 1.0, "accel scale unchanged");
    assert_eq!(h.gyro_x_rad_per_s, 67_108_864.0 / 12_304_174.0);
    // The high scale spans ≈ 10 000 °/s.
    assert!((h.gyro_z_rad_per_s.to_degrees() - 10_000.0).abs() < 1.0);

    for high in [false, true] {
        let s = imu_short(3, high);
        let mut out = Vec::new();
        encode::imu_short(&s, &mut out);
        assert_eq!(Log::decode(LogKind::ImuShort, &out), Ok(Log::ImuShort(s)));
    }
    // Out-of-range values saturate instead of wrapping.
    let wild = ImuShort {
        gyro_x_rad_per_s: 1e9,
        gyro_y_rad_per_s: f64::NAN,
        status: ImuStatus(0),
        ..imu_short(0, false)
    };
    let mut out = Vec::new();
    encode::imu_short(&wild, &mut out);
    assert_eq!(out[18..22], i32::MAX.to_le_bytes());
    assert_eq!(out[22..26], 0i32.to_le_bytes());
}

#[test]
fn quaternion_matches_the_euler_angles() {
    // Build the quaternion of roll 0.3, pitch −0.2, yaw 2.0 (Z-Y-X).
    let (r, p, y) = (0.3f64, -0.2f64, 2.0f64);
    let (cr, sr, cp, sp, cy, sy) = (
        (r / 2.0).cos(),
        (r / 2.0).sin(),
        (p / 2.0).cos(),
        (p / 2.0).sin(),
        (y / 2.0).cos(),
        (y / 2.0).sin(),
    );
    let q = rigd::drivers::sbg::EkfQuat {
        q0_w: cr * cp * cy + sr * sp * sy,
        q1_x: sr * cp * cy - cr * sp * sy,
        q2_y: cr * sp * cy + sr * cp * sy,
        q3_z: cr * cp * sy - sr * sp * cy,
        ..quat(0)
    };
    let (rr, pp, yy) = q.roll_pitch_yaw_rad();
    assert!((rr - r).abs() < 1e-12 && (pp - p).abs() < 1e-12 && (yy - y).abs() < 1e-12);
}

#[test]
fn capture_unwraps_time_across_2_pow_32() {
    // 200 Hz EKF_EULER from 50 ms before the wrap to 50 ms after, with SHIP_MOTION and
    // a delayed SHIP_MOTION_HP (150 s old) interleaved.
    let start = u32::MAX - 49_999;
    let mut bytes = Vec::new();
    for k in 0..21u32 {
        let ts = start.wrapping_add(k * 5_000);
        encode::log_frame(&Log::EkfEuler(euler(ts, 0.01 * k as f32)), &mut bytes);
        if k % 4 == 0 {
            encode::log_frame(&Log::ShipMotion(ship(ts, 0.1)), &mut bytes);
        }
        if k == 10 {
            let old = ts.wrapping_sub(150_000_000);
            encode::log_frame(&Log::ShipMotionHp(ship(old, 0.2)), &mut bytes);
        }
    }
    let capture = decode_capture(&bytes);
    let euler: Vec<u64> = capture.ekf_euler().map(|(t, _)| t).collect();
    assert_eq!(euler.len(), 21);
    for (k, t) in euler.iter().enumerate() {
        assert_eq!(*t, u64::from(start) + 5_000 * k as u64, "sample {k}");
    }
    assert!(euler[20] > 1 << 32);
    let ship: Vec<u64> = capture.ship_motion().map(|(t, _)| t).collect();
    assert_eq!(
        ship,
        [0, 4, 8, 12, 16, 20].map(|k| u64::from(start) + 5_000 * k)
    );
    let hp = capture.logs_of(LogKind::ShipMotionHp).next().unwrap();
    assert_eq!(hp.time_us, u64::from(start) + 50_000 - 150_000_000);
    let counts = capture.log_counts;
    assert_eq!(counts.get(LogKind::EkfEuler).accepted, 21);
    assert_eq!(counts.get(LogKind::ShipMotion).accepted, 6);
    assert_eq!(counts.get(LogKind::ShipMotionHp).accepted, 1);
}

#[test]
fn rejected_logs_are_counted_per_kind() {
    let mut bytes = frame(9, 0, &[0u8; 20]); // SHIP_MOTION, too short
    bytes.extend(frame(1, 0, &[0u8; 21])); // STATUS, too short
    bytes.extend(log_frame(&sample(LogKind::Status, 1)));
    let capture = decode_capture(&bytes);
    assert_eq!(capture.counters.log_rejections, 2);
    assert_eq!(capture.log_counts.get(LogKind::ShipMotion).rejected, 1);
    assert_eq!(capture.log_counts.get(LogKind::Status).rejected, 1);
    assert_eq!(capture.log_counts.get(LogKind::Status).accepted, 1);
    assert_eq!(capture.logs.len(), 1);
}
