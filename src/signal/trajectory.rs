//! The prepared trajectory: platform poses ({P}-origin excursion and angles) at the control
//! rate, stored column-wise, and the control-point conversion that produces it.

use nalgebra::Vector3;

use super::data::Signal;
use super::dof::Dof;
use super::error::ProcessError;
use super::resample::resample;
use crate::csv::CsvWriter;
use crate::kinematics::Pose;

/// Platform poses at a fixed rate, SI units, one column per DOF in pose order.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// Sample rate, Hz.
    pub rate_hz: f64,
    /// Sample times, s: `k / rate_hz`.
    pub time_s: Vec<f64>,
    /// Per-DOF columns (surge, sway, heave in m; roll, pitch, yaw in rad) of the {P}-origin
    /// pose.
    pub dof: [Vec<f64>; 6],
    /// Which DOF the spec drives (after the control-point conversion, a DOF is also driven
    /// when rotations about an offset control point move it).
    pub driven: [bool; 6],
}

/// The {P}-origin pose that puts control point `c` (fixed in {P}, m) at excursion
/// `excursion_c_m` from its neutral position with the given angles:
/// `p_origin − (0, 0, h0) = c + excursion_C − R·c` (kinematics notes §1).
pub fn origin_pose(
    control_point_m: &Vector3<f64>,
    excursion_c_m: [f64; 3],
    angles_rad: [f64; 3],
) -> Pose {
    let mut pose = Pose {
        roll_rad: angles_rad[0],
        pitch_rad: angles_rad[1],
        yaw_rad: angles_rad[2],
        ..Pose::NEUTRAL
    };
    let e = Vector3::new(excursion_c_m[0], excursion_c_m[1], excursion_c_m[2]);
    let p = control_point_m + e - pose.rotation() * control_point_m;
    pose.surge_m = p.x;
    pose.sway_m = p.y;
    pose.heave_m = p.z;
    pose
}

impl Trajectory {
    /// Builds the trajectory from a processed signal describing the motion of the control
    /// point `control_point_m` (in {P}); resamples to `rate_hz` (cubic spline) unless the
    /// signal already sits on that grid.
    pub fn from_signal(
        signal: &Signal,
        rate_hz: f64,
        control_point_m: [f64; 3],
    ) -> Result<Self, ProcessError> {
        if signal.len() < 2 {
            return Err(ProcessError::new(format!(
                "the chain leaves {} sample(s); a trajectory needs at least 2",
                signal.len()
            )));
        }
        let on_grid = signal
            .uniform_rate_hz()
            .is_some_and(|r| (r - rate_hz).abs() <= 1e-6 * rate_hz)
            && signal.time_s[0] == 0.0;
        let resampled;
        let s = if on_grid {
            signal
        } else {
            resampled = resample(signal, rate_hz)?;
            &resampled
        };
        let n = s.len();
        if n < 2 {
            // Resampling a signal shorter than one period leaves one sample.
            return Err(ProcessError::new(format!(
                "the signal lasts {} s, less than one period at {rate_hz} Hz; a trajectory \
                 needs at least 2 samples",
                signal.duration_s()
            )));
        }
        let column = |d: Dof| s.channel(d).map_or_else(|| vec![0.0; n], <[f64]>::to_vec);
        let mut dof: [Vec<f64>; 6] = Dof::ALL.map(column);
        let mut driven = Dof::ALL.map(|d| s.channel(d).is_some());
        let c = Vector3::from(control_point_m);
        if c.norm() > 0.0 {
            let [surge, sway, heave, roll, pitch, yaw] = &mut dof;
            for k in 0..n {
                let p = origin_pose(
                    &c,
                    [surge[k], sway[k], heave[k]],
                    [roll[k], pitch[k], yaw[k]],
                );
                surge[k] = p.surge_m;
                sway[k] = p.sway_m;
                heave[k] = p.heave_m;
            }
            for (i, col) in dof.iter().enumerate().take(3) {
                driven[i] |= col.iter().any(|v| *v != 0.0);
            }
        }
        for (d, col) in Dof::ALL.iter().zip(&dof) {
            if let Some(k) = col.iter().position(|v| !v.is_finite()) {
                return Err(ProcessError::new(format!(
                    "{d} is not finite at t = {} s",
                    k as f64 / rate_hz
                )));
            }
        }
        Ok(Self {
            rate_hz,
            time_s: (0..n).map(|k| k as f64 / rate_hz).collect(),
            dof,
            driven,
        })
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.time_s.len()
    }

    /// True when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.time_s.is_empty()
    }

    /// Time of the last sample, s.
    pub fn duration_s(&self) -> f64 {
        self.time_s.last().copied().unwrap_or(0.0)
    }

    /// Pose of sample `k` (clamped to the last sample).
    pub fn pose_at(&self, k: usize) -> Pose {
        let k = k.min(self.len().saturating_sub(1));
        Pose::from_array(std::array::from_fn(|i| {
            self.dof[i].get(k).copied().unwrap_or(0.0)
        }))
    }

    /// The column of one DOF, SI.
    pub fn column(&self, dof: Dof) -> &[f64] {
        &self.dof[dof.index()]
    }

    /// The trajectory as CSV text: `time_s,surge_m,sway_m,heave_m,roll_deg,pitch_deg,yaw_deg`.
    pub fn to_csv(&self) -> String {
        let mut header = vec!["time_s"];
        header.extend(Pose::FILE_COLUMNS);
        let mut w = CsvWriter::with_header(&header);
        for k in 0..self.len() {
            w.number(self.time_s[k]);
            for v in self.pose_at(k).to_file_units() {
                w.number(v);
            }
            w.end_row();
        }
        w.finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rolling_about_a_raised_control_point_keeps_it_in_place() {
        let c = Vector3::new(0.0, 0.0, 1.0);
        let roll = 10f64.to_radians();
        let p = origin_pose(&c, [0.0; 3], [roll, 0.0, 0.0]);
        // The {P} origin swings sideways by sin(roll)·c_z and drops by (1 − cos)·c_z.
        assert!((p.sway_m - roll.sin()).abs() < 1e-15, "{}", p.sway_m);
        assert!((p.heave_m - (1.0 - roll.cos())).abs() < 1e-15);
        // The control point itself ends up where the excursion says: here, unmoved.
        let point = p.origin_in_base(0.0) + p.rotation() * c;
        assert!((point - c).norm() < 1e-15);
        // With an excursion and all three angles.
        let e = [0.01, -0.02, 0.03];
        let p = origin_pose(&c, e, [0.05, -0.03, 0.02]);
        let point = p.origin_in_base(0.0) + p.rotation() * c;
        assert!((point - c - Vector3::from(e)).norm() < 1e-15);
    }

    #[test]
    fn trajectory_resamples_and_exports_file_units() {
        let mut s = Signal::uniform(100.0, 101);
        let roll: Vec<f64> = s.time_s.iter().map(|t| 0.01 * t).collect();
        s.set_channel(Dof::Roll, roll).unwrap();
        let tr = Trajectory::from_signal(&s, 500.0, [0.0; 3]).unwrap();
        assert_eq!(tr.len(), 501);
        assert!((tr.pose_at(250).roll_rad - 0.005).abs() < 1e-12);
        assert_eq!(tr.driven, [false, false, false, true, false, false]);
        let csv = tr.to_csv();
        let mut lines = csv.lines();
        assert_eq!(
            lines.next(),
            Some("time_s,surge_m,sway_m,heave_m,roll_deg,pitch_deg,yaw_deg")
        );
        assert_eq!(csv.lines().count(), 502);
        let tr = Trajectory::from_signal(&s, 500.0, [0.0, 0.0, 1.0]).unwrap();
        assert!(tr.driven[1] && tr.driven[2]);
    }
}
