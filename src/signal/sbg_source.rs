//! sbgECom capture source: roll and pitch from EKF_EULER, heave from SHIP_MOTION, mapped from
//! the IMU's z-down frame to the rig's z-up frame and through the configured mounting.
//!
//! Policy for unusable data (documented in the drive-signals README too):
//!
//! * An attitude sample is usable when its SOLUTION_MODE ≥ 1 (vertical gyro or better),
//!   ATTITUDE_VALID is set and roll and pitch are finite. A heave sample is usable when
//!   HEAVE_VALID is set and the value is finite.
//! * The signal spans from the first to the last instant at which every requested channel has
//!   a usable sample (leading unconverged data and trailing junk are dropped).
//! * Inside that span, a *gap* is a stretch between two usable samples more than 1.5 nominal
//!   sample intervals apart (unusable or missing records). A gap of at most `max_gap_s`
//!   (measured between the two bordering usable samples) is bridged by linear interpolation;
//!   a longer one is an error naming the channel, the time it starts and its length.
//! * The output grid is uniform at the median EKF_EULER interval (SHIP_MOTION's when only
//!   heave is requested), starting at the span start; channels are put on it with a cubic
//!   spline through the (bridged) records.
//!
//! Frame mapping (sbg-ecom notes §8, kinematics notes §1): roll unchanged, pitch negated,
//! heave negated (SHIP_MOTION heave is positive down). Then the mounting: optionally swap roll
//! and pitch (IMU turned 90° about the vertical), optionally negate roll and/or pitch, then
//! subtract the offsets (the rig-frame roll and pitch the IMU reads with the vehicle level).
//! Yaw is never used: a vehicle's heading is not a motion the rig can reproduce.

use std::path::Path;

use super::data::Signal;
use super::dof::{Dof, DofSet};
use super::error::SignalError;
use super::resample::{check_grid_len, eval_hermite_sorted, spline_slopes};

/// Default longest bridged gap, s.
pub const DEFAULT_MAX_GAP_S: f64 = 0.25;

/// How the IMU sat on the vehicle, applied after the z-down → z-up conversion.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ImuMounting {
    /// Rig-frame roll the IMU reads with the vehicle level, rad (subtracted).
    pub roll_offset_rad: f64,
    /// Rig-frame pitch the IMU reads with the vehicle level, rad (subtracted).
    pub pitch_offset_rad: f64,
    /// Exchange roll and pitch (IMU mounted with its X axis across the vehicle).
    pub swap_roll_pitch: bool,
    /// Negate roll (after the swap).
    pub invert_roll: bool,
    /// Negate pitch (after the swap).
    pub invert_pitch: bool,
}

impl ImuMounting {
    /// Rig-frame (roll, pitch) from SBG EKF_EULER (roll, pitch), rad.
    pub fn to_rig(&self, roll_sbg_rad: f64, pitch_sbg_rad: f64) -> (f64, f64) {
        // z-down → z-up: roll unchanged, pitch negated.
        let (mut roll, mut pitch) = (roll_sbg_rad, -pitch_sbg_rad);
        if self.swap_roll_pitch {
            std::mem::swap(&mut roll, &mut pitch);
        }
        if self.invert_roll {
            roll = -roll;
        }
        if self.invert_pitch {
            pitch = -pitch;
        }
        (roll - self.roll_offset_rad, pitch - self.pitch_offset_rad)
    }
}

/// Options of an sbg source.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SbgOptions {
    /// Requested channels (subset of roll, pitch, heave).
    pub dofs: DofSet,
    /// Longest gap bridged by linear interpolation, s.
    pub max_gap_s: f64,
    /// Mounting of the IMU.
    pub mounting: ImuMounting,
}

/// One EKF_EULER record, SBG convention (z down).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttitudeRecord {
    /// Device time, s (unwrapped).
    pub time_s: f64,
    /// Roll, rad (positive right side down = left side up).
    pub roll_rad: f64,
    /// Pitch, rad (positive nose up).
    pub pitch_rad: f64,
    /// SOLUTION_MODE ≥ 1 and ATTITUDE_VALID.
    pub usable: bool,
}

/// One SHIP_MOTION record.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeaveRecord {
    /// Device time, s (unwrapped).
    pub time_s: f64,
    /// Heave, m, positive down.
    pub heave_down_m: f64,
    /// HEAVE_VALID.
    pub usable: bool,
}

/// One channel's records before bridging: time, value, usable.
struct Channel {
    name: &'static str,
    log: &'static str,
    t: Vec<f64>,
    v: Vec<f64>,
    ok: Vec<bool>,
}

fn median_interval(t: &[f64]) -> Option<f64> {
    let mut d: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    if d.is_empty() {
        return None;
    }
    d.sort_by(f64::total_cmp);
    Some(d[d.len() / 2])
}

impl Channel {
    fn check_time(&self, file: &str) -> Result<(), SignalError> {
        for w in self.t.windows(2) {
            if w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater) {
                return Err(SignalError::Sbg {
                    file: file.into(),
                    message: format!(
                        "{} time stamps do not increase at t = {:.6} s (after {:.6} s)",
                        self.log, w[1], w[0]
                    ),
                });
            }
        }
        Ok(())
    }

    fn first_usable(&self) -> Option<f64> {
        self.t
            .iter()
            .zip(&self.ok)
            .find(|(_, ok)| **ok)
            .map(|(t, _)| *t)
    }

    fn last_usable(&self) -> Option<f64> {
        self.t
            .iter()
            .zip(&self.ok)
            .rev()
            .find(|(_, ok)| **ok)
            .map(|(t, _)| *t)
    }

    /// Usable records inside [start, end], gaps checked, unusable records in between
    /// replaced by linear interpolation. Returns (times, values) of all records in the span.
    fn bridged(
        &self,
        file: &str,
        start: f64,
        end: f64,
        max_gap_s: f64,
        t_origin: f64,
    ) -> Result<(Vec<f64>, Vec<f64>), SignalError> {
        let nominal = median_interval(&self.t).unwrap_or(0.0);
        let idx: Vec<usize> = (0..self.t.len())
            .filter(|&i| self.t[i] >= start - 1e-9 && self.t[i] <= end + 1e-9)
            .collect();
        let mut t = Vec::with_capacity(idx.len());
        let mut v = Vec::with_capacity(idx.len());
        let mut prev: Option<usize> = None;
        let mut pending: Vec<usize> = Vec::new();
        for &i in &idx {
            if !self.ok[i] {
                pending.push(i);
                continue;
            }
            if let Some(p) = prev {
                let gap = self.t[i] - self.t[p];
                if gap > 1.5 * nominal && gap > max_gap_s + 1e-9 {
                    return Err(SignalError::Sbg {
                        file: file.into(),
                        message: format!(
                            "{} ({}): no usable sample for {:.3} s from t = {:.3} s (longest bridged gap max_gap_s = {} s)",
                            self.name,
                            self.log,
                            gap,
                            self.t[p] - t_origin,
                            max_gap_s
                        ),
                    });
                }
                for &j in &pending {
                    let s = (self.t[j] - self.t[p]) / gap;
                    t.push(self.t[j]);
                    v.push(self.v[p] + s * (self.v[i] - self.v[p]));
                }
            }
            pending.clear();
            t.push(self.t[i]);
            v.push(self.v[i]);
            prev = Some(i);
        }
        Ok((t, v))
    }
}

/// Builds the rig-frame signal from decoded records by the policy of this module.
pub fn signal_from_records(
    file: &str,
    attitude: &[AttitudeRecord],
    heave: &[HeaveRecord],
    options: &SbgOptions,
) -> Result<Signal, SignalError> {
    let fail = |m: String| SignalError::Sbg {
        file: file.into(),
        message: m,
    };
    let want_att = options.dofs.contains(Dof::Roll) || options.dofs.contains(Dof::Pitch);
    let want_heave = options.dofs.contains(Dof::Heave);
    if !want_att && !want_heave {
        return Err(fail(
            "no channel requested (dofs must hold roll, pitch or heave)".into(),
        ));
    }
    let mut channels: Vec<(Dof, Channel)> = Vec::new();
    let att_ok: Vec<bool> = attitude
        .iter()
        .map(|a| a.usable && a.roll_rad.is_finite() && a.pitch_rad.is_finite())
        .collect();
    let att_t: Vec<f64> = attitude.iter().map(|a| a.time_s).collect();
    let mapped: Vec<(f64, f64)> = attitude
        .iter()
        .map(|a| options.mounting.to_rig(a.roll_rad, a.pitch_rad))
        .collect();
    for (dof, pick) in [(Dof::Roll, 0), (Dof::Pitch, 1)] {
        if options.dofs.contains(dof) {
            channels.push((
                dof,
                Channel {
                    name: dof.name(),
                    log: "EKF_EULER",
                    t: att_t.clone(),
                    v: mapped
                        .iter()
                        .map(|m| if pick == 0 { m.0 } else { m.1 })
                        .collect(),
                    ok: att_ok.clone(),
                },
            ));
        }
    }
    if want_heave {
        channels.push((
            Dof::Heave,
            Channel {
                name: "heave",
                log: "SHIP_MOTION",
                t: heave.iter().map(|h| h.time_s).collect(),
                v: heave.iter().map(|h| -h.heave_down_m).collect(),
                ok: heave
                    .iter()
                    .map(|h| h.usable && h.heave_down_m.is_finite())
                    .collect(),
            },
        ));
    }
    let mut start = f64::NEG_INFINITY;
    let mut end = f64::INFINITY;
    for (_, c) in &channels {
        c.check_time(file)?;
        let (Some(a), Some(b)) = (c.first_usable(), c.last_usable()) else {
            return Err(fail(format!(
                "{}: no usable {} record in the capture ({} records)",
                c.name,
                c.log,
                c.t.len()
            )));
        };
        start = start.max(a);
        end = end.min(b);
    }
    let grid_source = &channels[0].1;
    let dt = median_interval(&grid_source.t)
        .filter(|d| *d > 0.0)
        .ok_or_else(|| fail(format!("{}: fewer than 2 records", grid_source.log)))?;
    if end - start < dt {
        return Err(fail(format!(
            "the channels are never usable together for more than one sample (usable from {start:.3} s to {end:.3} s of device time)"
        )));
    }
    let n = check_grid_len(((end - start) / dt + 1e-6).floor(), || {
        format!(
            "{:.3} s of {} at its median interval of {dt} s",
            end - start,
            grid_source.log
        )
    })
    .map_err(|e| fail(e.0))?;
    let grid: Vec<f64> = (0..n).map(|k| start + k as f64 * dt).collect();
    let mut signal = Signal {
        time_s: (0..n).map(|k| k as f64 * dt).collect(),
        channels: Default::default(),
    };
    for (dof, c) in &channels {
        let (t, v) = c.bridged(file, start, end, options.max_gap_s, start)?;
        if t.len() < 2 {
            return Err(fail(format!(
                "{}: fewer than 2 usable records in the span",
                c.name
            )));
        }
        let m = spline_slopes(&t, &v).map_err(|e| fail(format!("{}: {e}", c.name)))?;
        let mut out = Vec::with_capacity(n);
        eval_hermite_sorted(&t, &v, &m, &grid, &mut out);
        signal.set_channel(*dof, out).map_err(|e| fail(e.0))?;
    }
    Ok(signal)
}

/// Reads an sbgECom capture file into a rig-frame signal.
pub fn read_sbg_signal(path: &Path, options: &SbgOptions) -> Result<Signal, SignalError> {
    let file = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| SignalError::Io {
        file: file.clone(),
        action: "read",
        reason: e.to_string(),
    })?;
    let (attitude, heave) = super::sbg_decode::records(&file, &bytes)?;
    signal_from_records(&file, &attitude, &heave, options)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn opts(dofs: &[Dof], max_gap_s: f64) -> SbgOptions {
        SbgOptions {
            dofs: DofSet::of(dofs),
            max_gap_s,
            mounting: ImuMounting::default(),
        }
    }

    fn attitude(n: usize, dt: f64, bad: std::ops::Range<usize>) -> Vec<AttitudeRecord> {
        (0..n)
            .map(|k| {
                let t = 100.0 + k as f64 * dt;
                AttitudeRecord {
                    time_s: t,
                    roll_rad: 0.01 * t,
                    pitch_rad: 0.02,
                    usable: !bad.contains(&k),
                }
            })
            .collect()
    }

    #[test]
    fn sign_mapping_and_mounting() {
        let m = ImuMounting::default();
        // SBG positive roll = left side up = rig positive roll; SBG pitch nose up = rig
        // pitch negative (nose down positive).
        assert_eq!(m.to_rig(0.1, 0.05), (0.1, -0.05));
        let m = ImuMounting {
            swap_roll_pitch: true,
            invert_roll: true,
            roll_offset_rad: 0.01,
            ..Default::default()
        };
        let (r, p) = m.to_rig(0.1, 0.05);
        assert!((r - (0.05 - 0.01)).abs() < 1e-15 && (p - 0.1).abs() < 1e-15);
    }

    #[test]
    fn short_gaps_are_bridged_linearly_and_heave_is_negated() {
        let att = attitude(1000, 0.005, 300..340);
        let heave: Vec<HeaveRecord> = (0..250)
            .map(|k| HeaveRecord {
                time_s: 100.0 + k as f64 * 0.02,
                heave_down_m: 0.05,
                usable: k >= 10,
            })
            .collect();
        let s = signal_from_records(
            "c.sbg",
            &att,
            &heave,
            &opts(&[Dof::Roll, Dof::Pitch, Dof::Heave], 0.25),
        )
        .unwrap();
        // Starts when heave becomes valid (record 10 at 100.2 s).
        assert_eq!(s.time_s[0], 0.0);
        let roll = s.channel(Dof::Roll).unwrap();
        assert!((roll[0] - 0.01 * 100.2).abs() < 1e-9);
        // Inside the bridged gap the line continues (roll is linear in time here).
        let k = ((101.7 - 100.2) / 0.005f64).round() as usize;
        assert!((roll[k] - 0.01 * 101.7).abs() < 1e-9, "{}", roll[k]);
        assert!(
            s.channel(Dof::Pitch)
                .unwrap()
                .iter()
                .all(|p| (p + 0.02).abs() < 1e-12)
        );
        assert!(
            s.channel(Dof::Heave)
                .unwrap()
                .iter()
                .all(|h| (h + 0.05).abs() < 1e-12)
        );
        assert!((s.uniform_rate_hz().unwrap() - 200.0).abs() < 1e-6);
    }

    #[test]
    fn long_gaps_are_an_error_naming_the_time() {
        let att = attitude(1000, 0.005, 300..400);
        let e = signal_from_records("c.sbg", &att, &[], &opts(&[Dof::Roll], 0.25)).unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.starts_with(
                "c.sbg: roll (EKF_EULER): no usable sample for 0.505 s from t = 1.495 s"
            ),
            "{msg}"
        );
        let att = attitude(10, 0.005, 0..10);
        assert!(signal_from_records("c.sbg", &att, &[], &opts(&[Dof::Roll], 0.25)).is_err());
    }
}
