//! sbgECom encoders: frames and log payloads, the exact inverse of the decoders.
//!
//! Used by the tests, the mock rig's IMU emulator and the synthetic field-log generator.
//! Every function appends to a caller-owned `Vec<u8>`, so an emulator that reuses its
//! buffer allocates nothing per frame. f64 fields are narrowed to the wire's f32 (exact for
//! values that came from a decoder); IMU_SHORT values are scaled, rounded to nearest and
//! saturated to the integer range (NaN encodes as 0). Reserved words are written as zero.

use super::crc::crc16;
use super::frame::{
    ETX, EXTENDED_CLASS_FLAG, HEADER_LEN, MAX_PAGE_DATA_LEN, MAX_PAYLOAD_LEN, PageHeader, SYNC1,
    SYNC2,
};
use super::logs::{
    CLASS_LOG_ECOM_0, EkfEuler, EkfNav, EkfQuat, ImuData, ImuShort, Log, ShipMotion, Status,
    UtcTime,
};

/// Why a frame could not be encoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum EncodeError {
    /// DATA longer than the 4086-byte limit.
    #[error("payload of {len} bytes exceeds the frame limit of 4086")]
    PayloadTooLong {
        /// Bytes of DATA.
        len: usize,
    },
    /// Page data longer than the 4081-byte page limit.
    #[error("page data of {len} bytes exceeds the page limit of 4081")]
    PageTooLong {
        /// Bytes of page data.
        len: usize,
    },
    /// PAGE_IDX not below NR_PAGES.
    #[error("page index {page_idx} is not below the page count {nr_pages}")]
    BadPage {
        /// Page index asked for.
        page_idx: u16,
        /// Page count asked for.
        nr_pages: u16,
    },
}

/// Appends a standard frame: `FF 5A`, `msg_id`, `class` (written as given), LENGTH, the
/// payload, CRC, ETX.
pub fn frame(msg_id: u8, class: u8, payload: &[u8], out: &mut Vec<u8>) -> Result<(), EncodeError> {
    frame_with(msg_id, class, out, |o| o.extend_from_slice(payload))
}

/// Appends a frame whose payload `write_payload` appends to `out` in place (no temporary
/// buffer). On error `out` is left as it was.
pub fn frame_with(
    msg_id: u8,
    class: u8,
    out: &mut Vec<u8>,
    write_payload: impl FnOnce(&mut Vec<u8>),
) -> Result<(), EncodeError> {
    let start = out.len();
    out.extend_from_slice(&[SYNC1, SYNC2, msg_id, class, 0, 0]);
    write_payload(out);
    let len = out.len() - start - HEADER_LEN;
    if len > MAX_PAYLOAD_LEN {
        out.truncate(start);
        return Err(EncodeError::PayloadTooLong { len });
    }
    out[start + 4..start + 6].copy_from_slice(&(len as u16).to_le_bytes());
    let crc = crc16(&out[start + 2..]);
    out.extend_from_slice(&crc.to_le_bytes());
    out.push(ETX);
    Ok(())
}

/// Appends one page of an extended frame: CLASS gets bit 7, DATA is the 5-byte page header
/// followed by `page_data`.
pub fn extended_frame(
    msg_id: u8,
    class: u8,
    page: PageHeader,
    page_data: &[u8],
    out: &mut Vec<u8>,
) -> Result<(), EncodeError> {
    if page_data.len() > MAX_PAGE_DATA_LEN {
        return Err(EncodeError::PageTooLong {
            len: page_data.len(),
        });
    }
    if page.page_idx >= page.nr_pages {
        return Err(EncodeError::BadPage {
            page_idx: page.page_idx,
            nr_pages: page.nr_pages,
        });
    }
    frame_with(msg_id, class | EXTENDED_CLASS_FLAG, out, |o| {
        o.push(page.tx_id);
        put_u16(o, page.page_idx);
        put_u16(o, page.nr_pages);
        o.extend_from_slice(page_data);
    })
}

/// Appends a class-0x00 frame holding `log` in its current (firmware 3.x) layout.
pub fn log_frame(log: &Log, out: &mut Vec<u8>) {
    // Log payloads are at most 72 bytes, far below the frame limit, so this cannot fail.
    let _ = frame_with(log.kind().msg_id(), CLASS_LOG_ECOM_0, out, |o| {
        log_payload(log, o)
    });
}

/// Appends the payload of `log` in its current (firmware 3.x) layout.
pub fn log_payload(log: &Log, out: &mut Vec<u8>) {
    match log {
        Log::Status(l) => status(l, StatusLayout::Bytes27, out),
        Log::UtcTime(l) => utc_time(l, UtcTimeLayout::Bytes33, out),
        Log::ImuData(l) => imu_data(l, out),
        Log::ImuShort(l) => imu_short(l, out),
        Log::EkfEuler(l) => ekf_euler(l, EkfEulerLayout::Bytes40, out),
        Log::EkfQuat(l) => ekf_quat(l, EkfQuatLayout::Bytes44, out),
        Log::EkfNav(l) => ekf_nav(l, out),
        Log::ShipMotion(l) | Log::ShipMotionHp(l) => ship_motion(l, ShipMotionLayout::Bytes46, out),
    }
}

/// STATUS payload layouts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StatusLayout {
    /// Protocol < 1.7: no UP_TIME, no CPU_USAGE.
    Bytes22,
    /// Firmware 2.x: with UP_TIME.
    Bytes26,
    /// Firmware 3.x: with UP_TIME and CPU_USAGE.
    Bytes27,
}

/// UTC_TIME payload layouts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UtcTimeLayout {
    /// Firmware 2.x: no clock-quality group.
    Bytes21,
    /// Protocol 4.0+: with the clock-quality group.
    Bytes33,
}

/// EKF_EULER payload layouts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EkfEulerLayout {
    /// Firmware 2.x: no magnetic group.
    Bytes32,
    /// Firmware 3.x: with MAG_DECL and MAG_INCL.
    Bytes40,
}

/// EKF_QUAT payload layouts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EkfQuatLayout {
    /// Firmware 2.x: no magnetic group.
    Bytes36,
    /// Firmware 3.x: with MAG_DECL and MAG_INCL.
    Bytes44,
}

/// SHIP_MOTION / SHIP_MOTION_HP payload layouts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ShipMotionLayout {
    /// Protocol < 1.2: no velocity, no status.
    Bytes32,
    /// With velocity X/Y/Z and STATUS.
    Bytes46,
}

fn put_u16(o: &mut Vec<u8>, v: u16) {
    o.extend_from_slice(&v.to_le_bytes());
}
fn put_u32(o: &mut Vec<u8>, v: u32) {
    o.extend_from_slice(&v.to_le_bytes());
}
fn put_f32(o: &mut Vec<u8>, v: f64) {
    o.extend_from_slice(&(v as f32).to_le_bytes());
}
fn put_f64(o: &mut Vec<u8>, v: f64) {
    o.extend_from_slice(&v.to_le_bytes());
}
/// `v · lsb` rounded to nearest; `as` saturates and maps NaN to 0.
fn put_scaled_i32(o: &mut Vec<u8>, v: f64, lsb: f64) {
    o.extend_from_slice(&((v * lsb).round() as i32).to_le_bytes());
}

/// Appends a STATUS payload.
pub fn status(s: &Status, layout: StatusLayout, out: &mut Vec<u8>) {
    put_u32(out, s.time_stamp_us);
    put_u16(out, s.general.0);
    put_u16(out, s.com_2.0);
    put_u32(out, s.com.0);
    put_u32(out, s.aiding.0);
    put_u32(out, 0); // RESERVED_2
    put_u16(out, 0); // RESERVED_3
    if layout != StatusLayout::Bytes22 {
        put_u32(out, s.up_time_s);
    }
    if layout == StatusLayout::Bytes27 {
        out.push(s.cpu_usage_percent);
    }
}

/// Appends a UTC_TIME payload.
pub fn utc_time(u: &UtcTime, layout: UtcTimeLayout, out: &mut Vec<u8>) {
    put_u32(out, u.time_stamp_us);
    put_u16(out, u.status.0);
    put_u16(out, u.year);
    out.extend_from_slice(&[u.month, u.day, u.hour, u.minute, u.second]);
    put_u32(out, u.nanosecond);
    put_u32(out, u.gps_tow_ms);
    if layout == UtcTimeLayout::Bytes33 {
        put_f32(out, u.clock_bias_std_s);
        put_f32(out, u.clock_sf_error_std);
        put_f32(out, u.clock_residual_error_s);
    }
}

/// Appends an IMU_DATA payload (58 bytes).
pub fn imu_data(d: &ImuData, out: &mut Vec<u8>) {
    put_u32(out, d.time_stamp_us);
    put_u16(out, d.status.0);
    for v in d.payload_floats() {
        put_f32(out, v);
    }
}

/// Appends an IMU_SHORT payload (32 bytes); the gyro scale follows `d.status` bit 10.
pub fn imu_short(d: &ImuShort, out: &mut Vec<u8>) {
    put_u32(out, d.time_stamp_us);
    put_u16(out, d.status.0);
    for v in [d.accel_x_m_per_s2, d.accel_y_m_per_s2, d.accel_z_m_per_s2] {
        put_scaled_i32(out, v, ImuShort::ACCEL_LSB_PER_M_PER_S2);
    }
    let gyro_lsb = ImuShort::gyro_lsb_per_rad_per_s(d.status);
    for v in [d.gyro_x_rad_per_s, d.gyro_y_rad_per_s, d.gyro_z_rad_per_s] {
        put_scaled_i32(out, v, gyro_lsb);
    }
    let t = (d.temperature_c * ImuShort::TEMPERATURE_LSB_PER_C).round() as i16;
    out.extend_from_slice(&t.to_le_bytes());
}

/// Appends an EKF_EULER payload.
pub fn ekf_euler(e: &EkfEuler, layout: EkfEulerLayout, out: &mut Vec<u8>) {
    put_u32(out, e.time_stamp_us);
    for v in [
        e.roll_rad,
        e.pitch_rad,
        e.yaw_rad,
        e.roll_acc_rad,
        e.pitch_acc_rad,
        e.yaw_acc_rad,
    ] {
        put_f32(out, v);
    }
    put_u32(out, e.solution_status.0);
    if layout == EkfEulerLayout::Bytes40 {
        put_f32(out, e.mag_declination_rad);
        put_f32(out, e.mag_inclination_rad);
    }
}

/// Appends an EKF_QUAT payload.
pub fn ekf_quat(q: &EkfQuat, layout: EkfQuatLayout, out: &mut Vec<u8>) {
    put_u32(out, q.time_stamp_us);
    for v in [
        q.q0_w,
        q.q1_x,
        q.q2_y,
        q.q3_z,
        q.roll_acc_rad,
        q.pitch_acc_rad,
        q.yaw_acc_rad,
    ] {
        put_f32(out, v);
    }
    put_u32(out, q.solution_status.0);
    if layout == EkfQuatLayout::Bytes44 {
        put_f32(out, q.mag_declination_rad);
        put_f32(out, q.mag_inclination_rad);
    }
}

/// Appends an EKF_NAV payload (72 bytes).
pub fn ekf_nav(n: &EkfNav, out: &mut Vec<u8>) {
    put_u32(out, n.time_stamp_us);
    for v in [
        n.velocity_n_m_per_s,
        n.velocity_e_m_per_s,
        n.velocity_d_m_per_s,
        n.velocity_n_acc_m_per_s,
        n.velocity_e_acc_m_per_s,
        n.velocity_d_acc_m_per_s,
    ] {
        put_f32(out, v);
    }
    put_f64(out, n.latitude_deg);
    put_f64(out, n.longitude_deg);
    put_f64(out, n.altitude_m);
    for v in [
        n.undulation_m,
        n.latitude_acc_m,
        n.longitude_acc_m,
        n.altitude_acc_m,
    ] {
        put_f32(out, v);
    }
    put_u32(out, n.solution_status.0);
}

/// Appends a SHIP_MOTION / SHIP_MOTION_HP payload.
pub fn ship_motion(s: &ShipMotion, layout: ShipMotionLayout, out: &mut Vec<u8>) {
    put_u32(out, s.time_stamp_us);
    for v in [
        s.heave_period_s,
        s.surge_m,
        s.sway_m,
        s.heave_m,
        s.accel_x_m_per_s2,
        s.accel_y_m_per_s2,
        s.accel_z_m_per_s2,
    ] {
        put_f32(out, v);
    }
    if layout == ShipMotionLayout::Bytes46 {
        put_f32(out, s.vel_x_m_per_s);
        put_f32(out, s.vel_y_m_per_s);
        put_f32(out, s.vel_z_m_per_s);
        put_u16(out, s.status.0);
    }
}

impl StatusLayout {
    /// Payload bytes of this layout.
    pub fn payload_len(self) -> usize {
        match self {
            Self::Bytes22 => 22,
            Self::Bytes26 => 26,
            Self::Bytes27 => 27,
        }
    }
}

impl UtcTimeLayout {
    /// Payload bytes of this layout.
    pub fn payload_len(self) -> usize {
        match self {
            Self::Bytes21 => 21,
            Self::Bytes33 => 33,
        }
    }
}

impl EkfEulerLayout {
    /// Payload bytes of this layout.
    pub fn payload_len(self) -> usize {
        match self {
            Self::Bytes32 => 32,
            Self::Bytes40 => 40,
        }
    }
}

impl EkfQuatLayout {
    /// Payload bytes of this layout.
    pub fn payload_len(self) -> usize {
        match self {
            Self::Bytes36 => 36,
            Self::Bytes44 => 44,
        }
    }
}

impl ShipMotionLayout {
    /// Payload bytes of this layout.
    pub fn payload_len(self) -> usize {
        match self {
            Self::Bytes32 => 32,
            Self::Bytes46 => 46,
        }
    }
}
