//! Shared builders for the sbgECom tests: one sample of every log with distinctive values
//! that f32 represents exactly, so a decode → encode round trip can be compared bit for bit.
//! `tests/no_alloc/sbg.rs` includes this file too.

#![allow(clippy::unwrap_used)]

use rigd::drivers::sbg::status::{
    AidingStatus, ComStatus, ComStatus2, GeneralStatus, ImuStatus, ShipMotionStatus,
    SolutionStatus, UtcTimeStatus,
};
use rigd::drivers::sbg::{
    EkfEuler, EkfNav, EkfQuat, ImuData, ImuShort, Log, LogKind, ShipMotion, Status, UtcTime, encode,
};

/// The doc's worked EKF_EULER example (section 1), values as the f32 the wire carries.
pub fn worked_euler() -> EkfEuler {
    let f = |v: f32| f64::from(v);
    EkfEuler {
        time_stamp_us: 1_000_000,
        roll_rad: f(0.1),
        pitch_rad: f(-0.02),
        yaw_rad: f(1.5),
        roll_acc_rad: f(0.001),
        pitch_acc_rad: f(0.001),
        yaw_acc_rad: f(0.005),
        solution_status: SolutionStatus(0x0000_2D34),
        mag_declination_rad: f(0.05),
        mag_inclination_rad: f(1.1),
    }
}

pub fn status(ts: u32) -> Status {
    Status {
        time_stamp_us: ts,
        general: GeneralStatus(0x007F),
        com_2: ComStatus2(0x0003),
        com: ComStatus(0x0000_7FFF),
        aiding: AidingStatus(0x0000_0107),
        up_time_s: 3_600,
        cpu_usage_percent: 42,
    }
}

pub fn utc(ts: u32) -> UtcTime {
    UtcTime {
        time_stamp_us: ts,
        status: UtcTimeStatus(0x00A7),
        year: 2017,
        month: 4,
        day: 12,
        hour: 9,
        minute: 30,
        second: 15,
        nanosecond: 250_000_000,
        gps_tow_ms: 293_433_250,
        clock_bias_std_s: 1.5e-8_f32.into(),
        clock_sf_error_std: 0.25,
        clock_residual_error_s: (-2.0e-9_f32).into(),
    }
}

pub fn imu_data(ts: u32) -> ImuData {
    ImuData {
        time_stamp_us: ts,
        status: ImuStatus(0x03FF),
        accel_x_m_per_s2: 0.125,
        accel_y_m_per_s2: -0.25,
        accel_z_m_per_s2: -9.8125,
        gyro_x_rad_per_s: 0.015625,
        gyro_y_rad_per_s: -0.03125,
        gyro_z_rad_per_s: 0.0625,
        temperature_c: 31.5,
        delta_vel_x_m_per_s2: 0.1875,
        delta_vel_y_m_per_s2: -0.375,
        delta_vel_z_m_per_s2: -9.75,
        delta_angle_x_rad_per_s: 0.5,
        delta_angle_y_rad_per_s: -0.75,
        delta_angle_z_rad_per_s: 1.25,
    }
}

/// IMU_SHORT with values on the integer grid of the chosen gyro scale.
pub fn imu_short(ts: u32, high_scale: bool) -> ImuShort {
    let gyro_lsb = if high_scale {
        ImuShort::GYRO_HIGH_SCALE_LSB_PER_RAD_PER_S
    } else {
        ImuShort::GYRO_LSB_PER_RAD_PER_S
    };
    let a = ImuShort::ACCEL_LSB_PER_M_PER_S2;
    ImuShort {
        time_stamp_us: ts,
        status: ImuStatus(if high_scale { 0x07FF } else { 0x03FF }),
        accel_x_m_per_s2: 123_456.0 / a,
        accel_y_m_per_s2: -654_321.0 / a,
        accel_z_m_per_s2: -10_289_152.0 / a,
        gyro_x_rad_per_s: 33_554_432.0 / gyro_lsb,
        gyro_y_rad_per_s: -1_000_001.0 / gyro_lsb,
        gyro_z_rad_per_s: 2_147_483_647.0 / gyro_lsb,
        temperature_c: 8_000.0 / 256.0,
    }
}

pub fn euler(ts: u32, roll_rad: f32) -> EkfEuler {
    EkfEuler {
        time_stamp_us: ts,
        roll_rad: roll_rad.into(),
        ..worked_euler()
    }
}

pub fn quat(ts: u32) -> EkfQuat {
    EkfQuat {
        time_stamp_us: ts,
        q0_w: 0.5,
        q1_x: 0.5,
        q2_y: -0.5,
        q3_z: 0.5,
        roll_acc_rad: 0.001953125,
        pitch_acc_rad: 0.0009765625,
        yaw_acc_rad: 0.00390625,
        solution_status: SolutionStatus(0x0000_0034),
        mag_declination_rad: 0.046875,
        mag_inclination_rad: 1.09375,
    }
}

pub fn nav(ts: u32) -> EkfNav {
    EkfNav {
        time_stamp_us: ts,
        velocity_n_m_per_s: 1.5,
        velocity_e_m_per_s: -0.25,
        velocity_d_m_per_s: 0.0625,
        velocity_n_acc_m_per_s: 0.03125,
        velocity_e_acc_m_per_s: 0.03125,
        velocity_d_acc_m_per_s: 0.0625,
        latitude_deg: 33.290_123_456_789,
        longitude_deg: 118.812_345_678_901,
        altitude_m: 12.345_678_9,
        undulation_m: -3.5,
        latitude_acc_m: 0.5,
        longitude_acc_m: 0.5,
        altitude_acc_m: 1.25,
        solution_status: SolutionStatus(0x0000_0CF4),
    }
}

pub fn ship(ts: u32, heave_m: f32) -> ShipMotion {
    ShipMotion {
        time_stamp_us: ts,
        heave_period_s: 6.5,
        surge_m: 0.0,
        sway_m: 0.0,
        heave_m: heave_m.into(),
        accel_x_m_per_s2: 0.0,
        accel_y_m_per_s2: 0.0,
        accel_z_m_per_s2: 0.375,
        vel_x_m_per_s: 0.0,
        vel_y_m_per_s: 0.0,
        vel_z_m_per_s: -0.125,
        status: ShipMotionStatus(0x0013),
    }
}

/// One sample of `kind`, every field set.
pub fn sample(kind: LogKind, ts: u32) -> Log {
    match kind {
        LogKind::Status => Log::Status(status(ts)),
        LogKind::UtcTime => Log::UtcTime(utc(ts)),
        LogKind::ImuData => Log::ImuData(imu_data(ts)),
        LogKind::ImuShort => Log::ImuShort(imu_short(ts, false)),
        LogKind::EkfEuler => Log::EkfEuler(euler(ts, 0.1)),
        LogKind::EkfQuat => Log::EkfQuat(quat(ts)),
        LogKind::EkfNav => Log::EkfNav(nav(ts)),
        LogKind::ShipMotion => Log::ShipMotion(ship(ts, 0.25)),
        LogKind::ShipMotionHp => Log::ShipMotionHp(ship(ts, -0.125)),
    }
}

pub fn log_frame(log: &Log) -> Vec<u8> {
    let mut out = Vec::new();
    encode::log_frame(log, &mut out);
    out
}

pub fn frame(msg_id: u8, class: u8, payload: &[u8]) -> Vec<u8> {
    let mut out = Vec::new();
    encode::frame(msg_id, class, payload, &mut out).unwrap();
    out
}

/// Deterministic pseudo-random bytes (xorshift), biased towards the protocol's special
/// bytes so false syncs and phantom ETX bytes are common.
pub fn garbage(seed: u64, len: usize) -> Vec<u8> {
    let mut x = seed | 1;
    (0..len)
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            match x % 8 {
                0 => 0xFF,
                1 => 0x5A,
                2 => 0x33,
                _ => (x >> 24) as u8,
            }
        })
        .collect()
}

/// Parses a hex dump like `"FF 5A 06"` (spaces and `|` ignored).
pub fn hex(s: &str) -> Vec<u8> {
    s.split(|c: char| c.is_whitespace() || c == '|')
        .filter(|t| !t.is_empty())
        .map(|t| u8::from_str_radix(t, 16).unwrap())
        .collect()
}
