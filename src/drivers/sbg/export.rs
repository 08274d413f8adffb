//! Engineer-facing views of a decoded capture: one CSV table per log kind (degrees in
//! files meant for people, units in every column name) and a summary of the counters, as
//! text or JSON. Used by `rigctl imu decode`; offline, allocates freely.

use std::fmt::Write as _;

use serde::Serialize;

use super::capture::{Capture, LogCounts};
use super::frame::Counters;
use super::logs::{Log, LogKind};
use crate::csv::CsvWriter;

const EKF_EULER_COLUMNS: &[&str] = &[
    "time_us",
    "roll_deg",
    "pitch_deg",
    "yaw_deg",
    "roll_acc_deg",
    "pitch_acc_deg",
    "yaw_acc_deg",
    "solution_mode",
    "attitude_valid",
];
const EKF_QUAT_COLUMNS: &[&str] = &[
    "time_us",
    "q0_w",
    "q1_x",
    "q2_y",
    "q3_z",
    "roll_acc_deg",
    "pitch_acc_deg",
    "yaw_acc_deg",
    "solution_mode",
    "attitude_valid",
];
const EKF_NAV_COLUMNS: &[&str] = &[
    "time_us",
    "velocity_n_m_per_s",
    "velocity_e_m_per_s",
    "velocity_d_m_per_s",
    "velocity_n_acc_m_per_s",
    "velocity_e_acc_m_per_s",
    "velocity_d_acc_m_per_s",
    "latitude_deg",
    "longitude_deg",
    "altitude_m",
    "undulation_m",
    "latitude_acc_m",
    "longitude_acc_m",
    "altitude_acc_m",
    "solution_mode",
    "velocity_valid",
    "position_valid",
];
const IMU_DATA_COLUMNS: &[&str] = &[
    "time_us",
    "imu_status",
    "accel_x_m_per_s2",
    "accel_y_m_per_s2",
    "accel_z_m_per_s2",
    "gyro_x_rad_per_s",
    "gyro_y_rad_per_s",
    "gyro_z_rad_per_s",
    "temperature_c",
    "delta_vel_x_m_per_s2",
    "delta_vel_y_m_per_s2",
    "delta_vel_z_m_per_s2",
    "delta_angle_x_rad_per_s",
    "delta_angle_y_rad_per_s",
    "delta_angle_z_rad_per_s",
];
const IMU_SHORT_COLUMNS: &[&str] = &[
    "time_us",
    "imu_status",
    "accel_x_m_per_s2",
    "accel_y_m_per_s2",
    "accel_z_m_per_s2",
    "gyro_x_rad_per_s",
    "gyro_y_rad_per_s",
    "gyro_z_rad_per_s",
    "temperature_c",
];
/// Heave is + down, as on the wire; the column name says so.
const SHIP_MOTION_COLUMNS: &[&str] = &[
    "time_us",
    "heave_period_s",
    "surge_m",
    "sway_m",
    "heave_down_m",
    "accel_x_m_per_s2",
    "accel_y_m_per_s2",
    "accel_z_m_per_s2",
    "vel_x_m_per_s",
    "vel_y_m_per_s",
    "vel_z_m_per_s",
    "ship_motion_status",
    "heave_valid",
];
const STATUS_COLUMNS: &[&str] = &[
    "time_us",
    "general_status",
    "com_status_2",
    "com_status",
    "aiding_status",
    "up_time_s",
    "cpu_usage_percent",
    "general_healthy",
    "porta_tx_ok",
];
const UTC_TIME_COLUMNS: &[&str] = &[
    "time_us",
    "time_status",
    "year",
    "month",
    "day",
    "hour",
    "minute",
    "second",
    "nanosecond",
    "gps_tow_ms",
    "clock_bias_std_s",
    "clock_sf_error_std",
    "clock_residual_error_s",
];

/// The CSV columns written for `kind`.
pub fn csv_columns(kind: LogKind) -> &'static [&'static str] {
    match kind {
        LogKind::EkfEuler => EKF_EULER_COLUMNS,
        LogKind::EkfQuat => EKF_QUAT_COLUMNS,
        LogKind::EkfNav => EKF_NAV_COLUMNS,
        LogKind::ImuData => IMU_DATA_COLUMNS,
        LogKind::ImuShort => IMU_SHORT_COLUMNS,
        LogKind::ShipMotion | LogKind::ShipMotionHp => SHIP_MOTION_COLUMNS,
        LogKind::Status => STATUS_COLUMNS,
        LogKind::UtcTime => UTC_TIME_COLUMNS,
    }
}

fn flag(w: &mut CsvWriter, b: bool) {
    w.integer(i64::from(b));
}

fn row(w: &mut CsvWriter, time_us: u64, log: &Log) {
    w.integer(i64::try_from(time_us).unwrap_or(i64::MAX));
    match log {
        Log::EkfEuler(e) => {
            for v in [
                e.roll_rad,
                e.pitch_rad,
                e.yaw_rad,
                e.roll_acc_rad,
                e.pitch_acc_rad,
                e.yaw_acc_rad,
            ] {
                w.number(v.to_degrees());
            }
            w.integer(e.solution_status.mode().raw().into());
            flag(w, e.solution_status.attitude_valid());
        }
        Log::EkfQuat(q) => {
            for v in [q.q0_w, q.q1_x, q.q2_y, q.q3_z] {
                w.number(v);
            }
            for v in [q.roll_acc_rad, q.pitch_acc_rad, q.yaw_acc_rad] {
                w.number(v.to_degrees());
            }
            w.integer(q.solution_status.mode().raw().into());
            flag(w, q.solution_status.attitude_valid());
        }
        Log::EkfNav(n) => {
            for v in [
                n.velocity_n_m_per_s,
                n.velocity_e_m_per_s,
                n.velocity_d_m_per_s,
                n.velocity_n_acc_m_per_s,
                n.velocity_e_acc_m_per_s,
                n.velocity_d_acc_m_per_s,
                n.latitude_deg,
                n.longitude_deg,
                n.altitude_m,
                n.undulation_m,
                n.latitude_acc_m,
                n.longitude_acc_m,
                n.altitude_acc_m,
            ] {
                w.number(v);
            }
            w.integer(n.solution_status.mode().raw().into());
            flag(w, n.solution_status.velocity_valid());
            flag(w, n.solution_status.position_valid());
        }
        Log::ImuData(d) => {
            w.integer(d.status.0.into());
            for v in d.payload_floats() {
                w.number(v);
            }
        }
        Log::ImuShort(d) => {
            w.integer(d.status.0.into());
            for v in [
                d.accel_x_m_per_s2,
                d.accel_y_m_per_s2,
                d.accel_z_m_per_s2,
                d.gyro_x_rad_per_s,
                d.gyro_y_rad_per_s,
                d.gyro_z_rad_per_s,
                d.temperature_c,
            ] {
                w.number(v);
            }
        }
        Log::ShipMotion(s) | Log::ShipMotionHp(s) => {
            for v in [
                s.heave_period_s,
                s.surge_m,
                s.sway_m,
                s.heave_m,
                s.accel_x_m_per_s2,
                s.accel_y_m_per_s2,
                s.accel_z_m_per_s2,
                s.vel_x_m_per_s,
                s.vel_y_m_per_s,
                s.vel_z_m_per_s,
            ] {
                w.number(v);
            }
            w.integer(s.status.0.into());
            flag(w, s.status.heave_valid());
        }
        Log::Status(s) => {
            w.integer(s.general.0.into());
            w.integer(s.com_2.0.into());
            w.integer(s.com.0.into());
            w.integer(s.aiding.0.into());
            w.integer(s.up_time_s.into());
            w.integer(s.cpu_usage_percent.into());
            flag(w, s.general.healthy());
            flag(w, s.com.porta_tx_ok());
        }
        Log::UtcTime(u) => {
            for v in [
                u32::from(u.status.0),
                u32::from(u.year),
                u32::from(u.month),
                u32::from(u.day),
                u32::from(u.hour),
                u32::from(u.minute),
                u32::from(u.second),
                u.nanosecond,
                u.gps_tow_ms,
            ] {
                w.integer(v.into());
            }
            w.number(u.clock_bias_std_s);
            w.number(u.clock_sf_error_std);
            w.number(u.clock_residual_error_s);
        }
    }
    w.end_row();
}

/// CSV text with one row per accepted log of `kind`, in stream order. `time_us` is the
/// unwrapped device time; flags are 0/1.
pub fn csv(capture: &Capture, kind: LogKind) -> String {
    let mut w = CsvWriter::with_header(csv_columns(kind));
    for t in capture.logs_of(kind) {
        row(&mut w, t.time_us, &t.log);
    }
    w.finish()
}

/// What `--summary` / `--json` report about a capture.
#[derive(Debug, Clone, Serialize)]
pub struct CaptureSummary {
    /// File name as given.
    pub file: String,
    /// Frame- and log-layer counters.
    pub counters: Counters,
    /// Accepted/rejected counts per log, keyed by SBG name.
    pub logs: LogCounts,
}

impl CaptureSummary {
    /// The summary of `capture`, read from `file`.
    pub fn new(file: &str, capture: &Capture) -> Self {
        Self {
            file: file.to_string(),
            counters: capture.counters,
            logs: capture.log_counts,
        }
    }

    /// Human-readable multi-line text.
    pub fn to_text(&self) -> String {
        let c = &self.counters;
        let mut s = String::new();
        let _ = writeln!(s, "{}:", self.file);
        for (name, v) in [
            ("bytes received", c.bytes_received),
            ("frames accepted", c.frames_accepted),
            ("extended frames", c.extended_frames),
            ("crc errors", c.crc_errors),
            ("bad end bytes", c.bad_end_bytes),
            ("bad lengths", c.bad_lengths),
            ("bad pages", c.bad_pages),
            ("truncated frames", c.truncated_frames),
            ("bytes discarded", c.bytes_discarded),
            ("resyncs", c.resyncs),
            ("unknown messages", c.unknown_messages),
            ("log rejections", c.log_rejections),
        ] {
            let _ = writeln!(s, "  {name:<18} {v}");
        }
        let _ = writeln!(s, "  logs (accepted / rejected):");
        for (kind, n) in self.logs.iter() {
            if n.accepted > 0 || n.rejected > 0 {
                let _ = writeln!(
                    s,
                    "    {:<16} {} / {}",
                    kind.sbg_name(),
                    n.accepted,
                    n.rejected
                );
            }
        }
        s
    }
}
