//! A synthetic stand-in for the Hongze Lake Farm field log: what an Ellipse on a sprayer
//! driving an ISO 8608 class D track at 7 km/h would record, with the imperfections the
//! preprocessing chain has to deal with.
//!
//! * Truth: mount roll and heave of the roll-plane sprayer model (§10.3–10.4) over a class D
//!   road (seeded).
//! * EKF_EULER at 200 Hz: roll = truth + bias + slow linear drift + white noise; pitch and yaw
//!   small noise around constants (pitch is neglected by the vehicle model). SBG convention:
//!   roll positive left side up (same as the rig), pitch positive nose up.
//! * SHIP_MOTION at 50 Hz: heave positive **down** = −(truth + slow drift) + noise;
//!   HEAVE_VALID only after a convergence time at the start.
//! * STATUS at 1 Hz.
//! * One short stretch with ATTITUDE_VALID cleared (and a wrong roll value in it, so a reader
//!   that ignored the flag would notice).
//! * Device time stamps start at an arbitrary power-up offset.
//!
//! Nothing here is measured data: files written from it are named as synthetic.

use super::error::ProcessError;
use super::rng::Rng;
use super::road::{RoadClass, RoadDrive, mount_motion};
use crate::drivers::sbg::{
    AidingStatus, ComStatus, ComStatus2, EkfEuler, GeneralStatus, Log, ShipMotion,
    ShipMotionStatus, SolutionStatus, Status, encode,
};

/// Parameters of the synthetic log.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldLogConfig {
    /// Record length, s.
    pub seconds: f64,
    /// Seed of the road and of the noise.
    pub seed: u64,
    /// Road class.
    pub class: RoadClass,
    /// Driving speed, m/s.
    pub speed_m_per_s: f64,
    /// Roll measurement noise (1σ, white at 200 Hz), rad.
    pub roll_noise_rad: f64,
    /// Pitch noise, rad.
    pub pitch_noise_rad: f64,
    /// Heave noise (1σ at 50 Hz), m.
    pub heave_noise_m: f64,
    /// Constant roll bias (mounting misalignment), rad.
    pub roll_bias_rad: f64,
    /// Roll drift, rad/s (linear over the record).
    pub roll_drift_rad_per_s: f64,
    /// Heave drift, m/s (linear over the record).
    pub heave_drift_m_per_s: f64,
    /// Start of the invalid-attitude stretch, s from the first record.
    pub attitude_gap_start_s: f64,
    /// Length of the invalid-attitude stretch, s.
    pub attitude_gap_s: f64,
    /// Time until SHIP_MOTION reports HEAVE_VALID, s.
    pub heave_convergence_s: f64,
    /// Device time stamp of the first record, µs since power-up.
    pub first_time_us: u64,
}

impl FieldLogConfig {
    /// The documented stand-in: class D at 7 km/h, 120 s by default.
    pub fn hongze_stand_in(seconds: f64, seed: u64) -> Self {
        Self {
            seconds,
            seed,
            class: RoadClass::D,
            speed_m_per_s: 7.0 / 3.6,
            roll_noise_rad: 0.03f64.to_radians(),
            pitch_noise_rad: 0.03f64.to_radians(),
            heave_noise_m: 0.002,
            roll_bias_rad: 0.4f64.to_radians(),
            roll_drift_rad_per_s: (0.3f64 / 60.0).to_radians(),
            heave_drift_m_per_s: 0.01 / 60.0,
            attitude_gap_start_s: 0.4 * seconds,
            attitude_gap_s: 0.15,
            heave_convergence_s: 2.0,
            // 30 s before the u32 µs counter wraps (71.6 min after power-up), so every
            // reader of the file must unwrap device time.
            first_time_us: (1u64 << 32) - 30_000_000,
        }
    }
}

/// Rate of the EKF_EULER log, Hz.
pub const EKF_RATE_HZ: f64 = 200.0;
/// Rate of the SHIP_MOTION log, Hz (every fourth EKF cycle).
pub const SHIP_MOTION_DECIMATION: usize = 4;
/// STATUS every this many EKF cycles (1 Hz).
pub const STATUS_DECIMATION: usize = 200;

/// One EKF_EULER record in SBG units and convention.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EulerRecord {
    /// Device time, µs.
    pub time_us: u64,
    /// Roll, rad.
    pub roll_rad: f32,
    /// Pitch, rad.
    pub pitch_rad: f32,
    /// Yaw, rad.
    pub yaw_rad: f32,
    /// SOLUTION_STATUS word.
    pub solution_status: u32,
}

/// One SHIP_MOTION record.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShipMotionRecord {
    /// Device time, µs.
    pub time_us: u64,
    /// Heave, m, positive down.
    pub heave_m: f32,
    /// Vertical acceleration, m/s², positive down.
    pub accel_z_m_per_s2: f32,
    /// Vertical velocity, m/s, positive down.
    pub vel_z_m_per_s: f32,
    /// STATUS word.
    pub status: u16,
}

/// The generated log plus the truth it was made from.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldLog {
    /// EKF_EULER records at 200 Hz.
    pub euler: Vec<EulerRecord>,
    /// SHIP_MOTION records at 50 Hz.
    pub ship_motion: Vec<ShipMotionRecord>,
    /// STATUS time stamps (1 Hz), µs.
    pub status_times_us: Vec<u64>,
    /// True mount roll at the EKF times, rad.
    pub truth_roll_rad: Vec<f64>,
    /// True mount heave (up) at the EKF times, m.
    pub truth_heave_m: Vec<f64>,
}

/// SOLUTION_STATUS of a healthy Ellipse-D in AHRS/INS use: mode 4 (NAV_POSITION), attitude,
/// heading, velocity and position valid, vertical reference and GNSS aids used.
pub const STATUS_NOMINAL: u32 = 0x0000_2DF4;
/// ATTITUDE_VALID bit of SOLUTION_STATUS.
pub const ATTITUDE_VALID: u32 = 1 << 4;
/// HEAVE_VALID bit of the SHIP_MOTION status.
pub const HEAVE_VALID: u16 = 1;

/// Generates the synthetic log.
pub fn synthetic_field_log(cfg: &FieldLogConfig) -> Result<FieldLog, ProcessError> {
    if !(cfg.seconds.is_finite() && cfg.seconds >= 1.0 && cfg.seconds <= 3600.0) {
        return Err(ProcessError::new(format!(
            "seconds = {} must lie in [1, 3600]",
            cfg.seconds
        )));
    }
    let n = (cfg.seconds * EKF_RATE_HZ).round() as usize;
    let drive = RoadDrive::new(cfg.class, cfg.speed_m_per_s, cfg.seed);
    let truth = mount_motion(&drive, EKF_RATE_HZ, n)?;
    // The noise stream is independent of the road's phases.
    let mut rng = Rng::new(cfg.seed ^ 0x5EED_F1E1_D106_0000);
    let dt_us = (1e6 / EKF_RATE_HZ) as u64;
    let gap = cfg.attitude_gap_start_s..cfg.attitude_gap_start_s + cfg.attitude_gap_s;
    let mut euler = Vec::with_capacity(n);
    let mut ship_motion = Vec::with_capacity(n / SHIP_MOTION_DECIMATION + 1);
    let mut status_times_us = Vec::new();
    let mut prev_heave = 0.0f64;
    let mut prev_vel = 0.0f64;
    let ship_dt = SHIP_MOTION_DECIMATION as f64 / EKF_RATE_HZ;
    for k in 0..n {
        let t = k as f64 / EKF_RATE_HZ;
        let time_us = cfg.first_time_us + k as u64 * dt_us;
        let mut roll = truth.roll_rad[k]
            + cfg.roll_bias_rad
            + cfg.roll_drift_rad_per_s * t
            + cfg.roll_noise_rad * rng.gaussian();
        let mut status = STATUS_NOMINAL;
        if gap.contains(&t) {
            status &= !ATTITUDE_VALID;
            // A re-aligning filter reports nonsense meanwhile.
            roll += 3f64.to_radians();
        }
        euler.push(EulerRecord {
            time_us,
            roll_rad: roll as f32,
            pitch_rad: (0.8f64.to_radians() + cfg.pitch_noise_rad * rng.gaussian()) as f32,
            yaw_rad: (1.2 + 0.002 * rng.gaussian()) as f32,
            solution_status: status,
        });
        if k % SHIP_MOTION_DECIMATION == 0 {
            let heave_up =
                truth.heave_m[k] + cfg.heave_drift_m_per_s * t + cfg.heave_noise_m * rng.gaussian();
            let heave_down = -heave_up;
            let vel = (heave_down - prev_heave) / ship_dt;
            let acc = (vel - prev_vel) / ship_dt;
            prev_heave = heave_down;
            prev_vel = vel;
            ship_motion.push(ShipMotionRecord {
                time_us,
                heave_m: heave_down as f32,
                accel_z_m_per_s2: acc as f32,
                vel_z_m_per_s: vel as f32,
                status: if t >= cfg.heave_convergence_s {
                    HEAVE_VALID | 0b10
                } else {
                    0
                },
            });
        }
        if k % STATUS_DECIMATION == 0 {
            status_times_us.push(time_us);
        }
    }
    Ok(FieldLog {
        euler,
        ship_motion,
        status_times_us,
        truth_roll_rad: truth.roll_rad,
        truth_heave_m: truth.heave_m,
    })
}

impl FieldLog {
    /// The log as raw sbgECom bytes in stream order (firmware 3.x layouts): per EKF cycle
    /// STATUS (1 Hz), then EKF_EULER, then SHIP_MOTION (every fourth cycle), as an Ellipse
    /// emits logs of one processing cycle with one time stamp.
    pub fn to_sbg_bytes(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(self.euler.len() * 49 + self.ship_motion.len() * 55);
        let mut ship = self.ship_motion.iter().peekable();
        let mut status = self.status_times_us.iter().peekable();
        // Ports A valid with rx/tx OK; GNSS position, velocity and heading received.
        let com = ComStatus(1 | 1 << 5 | 1 << 6);
        let aiding = AidingStatus(0b111);
        for e in &self.euler {
            if let Some(&&t) = status.peek()
                && t == e.time_us
            {
                status.next();
                let up_time_s = (t / 1_000_000) as u32;
                encode::log_frame(
                    &Log::Status(Status {
                        time_stamp_us: t as u32,
                        general: GeneralStatus(0x007F),
                        com_2: ComStatus2(0),
                        com,
                        aiding,
                        up_time_s,
                        cpu_usage_percent: 38,
                    }),
                    &mut out,
                );
            }
            encode::log_frame(
                &Log::EkfEuler(EkfEuler {
                    // The device counter is 32 bits: it wraps.
                    time_stamp_us: e.time_us as u32,
                    roll_rad: f64::from(e.roll_rad),
                    pitch_rad: f64::from(e.pitch_rad),
                    yaw_rad: f64::from(e.yaw_rad),
                    roll_acc_rad: 0.0005,
                    pitch_acc_rad: 0.0005,
                    yaw_acc_rad: 0.004,
                    solution_status: SolutionStatus(e.solution_status),
                    mag_declination_rad: -0.105,
                    mag_inclination_rad: 0.89,
                }),
                &mut out,
            );
            if let Some(s) = ship.next_if(|s| s.time_us == e.time_us) {
                encode::log_frame(
                    &Log::ShipMotion(ShipMotion {
                        time_stamp_us: s.time_us as u32,
                        heave_period_s: 0.0,
                        surge_m: 0.0,
                        sway_m: 0.0,
                        heave_m: f64::from(s.heave_m),
                        accel_x_m_per_s2: 0.0,
                        accel_y_m_per_s2: 0.0,
                        accel_z_m_per_s2: f64::from(s.accel_z_m_per_s2),
                        vel_x_m_per_s: 0.0,
                        vel_y_m_per_s: 0.0,
                        vel_z_m_per_s: f64::from(s.vel_z_m_per_s),
                        status: ShipMotionStatus(s.status),
                    }),
                    &mut out,
                );
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_has_the_rates_gap_and_convergence_asked_for() {
        let cfg = FieldLogConfig::hongze_stand_in(20.0, 3);
        let log = synthetic_field_log(&cfg).unwrap();
        assert_eq!(log.euler.len(), 4000);
        assert_eq!(log.ship_motion.len(), 1000);
        assert_eq!(log.status_times_us.len(), 20);
        assert_eq!(log.euler[1].time_us - log.euler[0].time_us, 5000);
        let invalid = log
            .euler
            .iter()
            .filter(|e| e.solution_status & ATTITUDE_VALID == 0)
            .count();
        assert_eq!(invalid, 30, "0.15 s at 200 Hz");
        let unconverged = log
            .ship_motion
            .iter()
            .filter(|s| s.status & HEAVE_VALID == 0)
            .count();
        assert_eq!(unconverged, 100, "2 s at 50 Hz");
        // Roll carries the bias: its mean sits near +0.4° plus half the drift.
        let mean = log.euler.iter().map(|e| e.roll_rad as f64).sum::<f64>() / 4000.0;
        assert!(
            (mean.to_degrees() - 0.4).abs() < 0.3,
            "{}",
            mean.to_degrees()
        );
        assert_eq!(synthetic_field_log(&cfg).unwrap(), log);
    }

    #[test]
    fn bytes_decode_back_with_unwrapped_time() {
        let cfg = FieldLogConfig::hongze_stand_in(40.0, 1);
        let log = synthetic_field_log(&cfg).unwrap();
        let bytes = log.to_sbg_bytes();
        assert_eq!(bytes.len(), 8000 * 49 + 2000 * 55 + 40 * 36);
        let cap = crate::drivers::sbg::decode_capture(&bytes);
        let euler: Vec<_> = cap.ekf_euler().collect();
        assert_eq!(euler.len(), 8000);
        assert_eq!(cap.ship_motion().count(), 2000);
        // The counter wrapped 30 s in; the unwrapped time keeps increasing.
        assert!(euler.windows(2).all(|w| w[1].0 == w[0].0 + 5000));
        assert_eq!(euler[7999].0, cfg.first_time_us + 7999 * 5000);
        assert_eq!(euler[10].1.roll_rad, f64::from(log.euler[10].roll_rad));
    }
}
