//! The live sim-vs-measured comparison: the embedded suspension model fed with the
//! platform's measured motion, and the running statistics of its predictions against the
//! IMU roll and the LVDT displacement.
//!
//! Model inputs (suspension-model.md §5.3, §9): the measured platform pose comes from FK of
//! the actual leg lengths; its roll-plane rates are a first difference filtered by a
//! first-order low-pass ([`RATE_FILTER_CUTOFF_HZ`]) so encoder quantisation and CAN jitter do
//! not reach the model; [`crate::physics::pivot_motion`] moves the reference point to the
//! pendulum pivot O. The model steps once per tick (RK4, momentum form, quadratic input
//! interpolation, one sample of latency).
//!
//! Comparisons are pushed when a **new** sensor sample arrives (the IMU at ≈ 200 Hz, the DAQ at
//! 100–500 Hz), against the model's output at that tick, so a sample repeated over several
//! ticks is counted once. Everything here is allocation-free after construction.

use crate::hw::RigTime;
use crate::kinematics::Pose;
use crate::metrics::{RunningComparison, RunningStats, WindowedRms};
use crate::physics::{
    BoomOutput, Interpolation, PhysicsError, PivotOffset, PlatformRollPlaneMotion, SuspensionModel,
    SuspensionParams, pivot_motion,
};

/// Cut-off of the low-pass on the measured pose rates, Hz. Well above the boom's modes
/// (0.2–0.6 Hz) and the drive signals' band (≤ 3 Hz), so its lag is negligible there.
pub const RATE_FILTER_CUTOFF_HZ: f64 = 25.0;

/// Length of the sliding RMS windows, s.
pub const WINDOW_S: f64 = 10.0;

/// Comparison figures of one quantity (SI: rad or m).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SeriesComparison {
    /// Samples compared.
    pub samples: u64,
    /// RMS of the measured series.
    pub rms_measured: f64,
    /// RMS of the predicted series.
    pub rms_predicted: f64,
    /// Standard deviation (population) of the measured series.
    pub std_measured: f64,
    /// Standard deviation of the predicted series.
    pub std_predicted: f64,
    /// Largest |measured|.
    pub peak_measured: f64,
    /// Largest |predicted|.
    pub peak_predicted: f64,
    /// RMS of predicted − measured.
    pub rmse: f64,
    /// Largest |predicted − measured|.
    pub max_abs_error: f64,
    /// Pearson correlation; `None` while either series has no variance.
    pub correlation: Option<f64>,
    /// RMS of the measured series over the last [`WINDOW_S`].
    pub window_rms_measured: f64,
    /// RMS of the predicted series over the last [`WINDOW_S`].
    pub window_rms_predicted: f64,
}

/// Running comparison of one quantity.
#[derive(Debug, Clone)]
struct Series {
    cmp: RunningComparison,
    window_measured: WindowedRms,
    window_predicted: WindowedRms,
}

impl Series {
    fn new(window: usize) -> Result<Self, PhysicsError> {
        let w = || {
            WindowedRms::new(window.max(1)).map_err(|_| PhysicsError::InvalidArgument {
                name: "window",
                value: window as f64,
                reason: "must hold at least one sample",
            })
        };
        Ok(Self {
            cmp: RunningComparison::new(),
            window_measured: w()?,
            window_predicted: w()?,
        })
    }

    fn push(&mut self, predicted: f64, measured: f64) {
        if predicted.is_finite() && measured.is_finite() {
            self.window_measured.push(measured);
            self.window_predicted.push(predicted);
        }
        self.cmp.push(predicted, measured);
    }

    fn reset(&mut self) {
        self.cmp.reset();
        self.window_measured.clear();
        self.window_predicted.clear();
    }

    fn summary(&self) -> SeriesComparison {
        let stat = |s: &RunningStats, f: fn(&RunningStats) -> Option<f64>| f(s).unwrap_or(0.0);
        let (m, p) = (self.cmp.measured(), self.cmp.predicted());
        SeriesComparison {
            samples: self.cmp.count(),
            rms_measured: stat(m, RunningStats::rms),
            rms_predicted: stat(p, RunningStats::rms),
            std_measured: stat(m, RunningStats::std_dev),
            std_predicted: stat(p, RunningStats::std_dev),
            peak_measured: stat(m, RunningStats::peak),
            peak_predicted: stat(p, RunningStats::peak),
            rmse: self.cmp.rmse().unwrap_or(0.0),
            max_abs_error: self.cmp.max_abs_error().unwrap_or(0.0),
            correlation: self.cmp.correlation().ok(),
            window_rms_measured: self.window_measured.rms().unwrap_or(0.0),
            window_rms_predicted: self.window_predicted.rms().unwrap_or(0.0),
        }
    }
}

/// Live figures of both quantities.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LiveFigures {
    /// Boom roll θ, rad (model vs IMU).
    pub roll: SeriesComparison,
    /// Boom-centre displacement u, m (model vs LVDT).
    pub disp: SeriesComparison,
}

/// The model, its input reconstruction and the comparison.
#[derive(Debug, Clone)]
pub struct LiveComparison {
    model: SuspensionModel,
    offset: PivotOffset,
    period_s: f64,
    alpha: f64,
    last_pose: Option<Pose>,
    rate: [f64; 3],
    output: BoomOutput,
    model_ok: bool,
    roll: Series,
    disp: Series,
    last_imu_at: Option<RigTime>,
    last_lvdt_at: Option<RigTime>,
    comparing: bool,
}

impl LiveComparison {
    /// A comparison with the model of `params`, the pivot at `offset`, stepping every
    /// `period_s`. Allocates the sliding windows.
    pub fn new(
        params: SuspensionParams,
        offset: PivotOffset,
        period_s: f64,
    ) -> Result<Self, PhysicsError> {
        let model = SuspensionModel::new(params, period_s, Interpolation::Quadratic)?;
        let window = (WINDOW_S / period_s).ceil() as usize;
        let tau = 1.0 / (2.0 * std::f64::consts::PI * RATE_FILTER_CUTOFF_HZ);
        Ok(Self {
            model,
            offset,
            period_s,
            alpha: period_s / (tau + period_s),
            last_pose: None,
            rate: [0.0; 3],
            output: BoomOutput::default(),
            model_ok: true,
            roll: Series::new(window)?,
            disp: Series::new(window)?,
            last_imu_at: None,
            last_lvdt_at: None,
            comparing: false,
        })
    }

    /// Steps the model with this tick's measured platform pose (`None` when FK failed: the
    /// previous pose is held so the model keeps its time base).
    pub fn step(&mut self, measured: Option<&Pose>) -> BoomOutput {
        let pose = match (measured, self.last_pose) {
            (Some(p), _) => *p,
            (None, Some(p)) => p,
            (None, None) => Pose::NEUTRAL,
        };
        if let Some(prev) = self.last_pose {
            let raw = [
                (pose.sway_m - prev.sway_m) / self.period_s,
                (pose.heave_m - prev.heave_m) / self.period_s,
                (pose.roll_rad - prev.roll_rad) / self.period_s,
            ];
            for (r, x) in self.rate.iter_mut().zip(raw) {
                *r += self.alpha * (x - *r);
            }
        }
        self.last_pose = Some(pose);
        let m = PlatformRollPlaneMotion {
            sway_m: pose.sway_m,
            heave_m: pose.heave_m,
            roll_rad: pose.roll_rad,
            sway_rate_m_per_s: self.rate[0],
            heave_rate_m_per_s: self.rate[1],
            roll_rate_rad_per_s: self.rate[2],
        };
        match self.model.step(&pivot_motion(&self.offset, &m).to_input()) {
            Ok(out) => {
                self.output = out;
                self.model_ok = true;
            }
            Err(_) => self.model_ok = false,
        }
        self.output
    }

    /// Pushes new sensor samples into the comparison (if comparing): `imu` = (roll, received
    /// at), `lvdt` = (displacement, received at); a sample already seen is skipped.
    pub fn compare(&mut self, imu: Option<(f64, RigTime)>, lvdt: Option<(f64, RigTime)>) {
        if let Some((roll, at)) = imu
            && self.last_imu_at != Some(at)
        {
            self.last_imu_at = Some(at);
            if self.comparing {
                self.roll.push(self.output.roll_rad, roll);
            }
        }
        if let Some((disp, at)) = lvdt
            && self.last_lvdt_at != Some(at)
        {
            self.last_lvdt_at = Some(at);
            if self.comparing {
                self.disp.push(self.output.disp_m, disp);
            }
        }
    }

    /// Clears the statistics and starts comparing.
    pub fn start_comparing(&mut self) {
        self.roll.reset();
        self.disp.reset();
        self.comparing = true;
    }

    /// Stops comparing (statistics kept for the summary).
    pub fn stop_comparing(&mut self) {
        self.comparing = false;
    }

    /// Whether samples are being compared.
    pub fn is_comparing(&self) -> bool {
        self.comparing
    }

    /// Restarts the model from a measured boom roll and displacement, boom at rest.
    pub fn reset_model_from_measured(&mut self, roll_rad: f64, disp_m: f64) {
        self.model.reset_from_measured(roll_rad, disp_m);
    }

    /// Restarts the model from `state` (velocity form); the next step is t_0.
    pub fn reset_model(&mut self, state: crate::physics::BoomState) {
        self.model.reset(state);
    }

    /// The model's latest output.
    pub fn prediction(&self) -> BoomOutput {
        self.output
    }

    /// The model accepted its latest input.
    pub fn model_ok(&self) -> bool {
        self.model_ok
    }

    /// The model's parameters.
    pub fn params(&self) -> &SuspensionParams {
        self.model.params()
    }

    /// Puts the model on `params` (a new model at rest: reset it before use). No allocation:
    /// the model is plain data. On invalid `params` the current model stays.
    pub fn set_params(&mut self, params: SuspensionParams) -> Result<(), PhysicsError> {
        if params != *self.model.params() {
            self.model = SuspensionModel::new(params, self.period_s, Interpolation::Quadratic)?;
        }
        Ok(())
    }

    /// Figures so far.
    pub fn figures(&self) -> LiveFigures {
        LiveFigures {
            roll: self.roll.summary(),
            disp: self.disp.summary(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fed_with_the_truths_motion_the_model_predicts_the_truth() {
        // The "measured" boom is the same model driven by the exact pivot motion; the live
        // comparison sees only platform poses (finite differences, filtered) and must agree.
        let p = SuspensionParams::initial();
        let dt = 0.002;
        let offset = PivotOffset {
            d_y_m: 0.0,
            d_z_m: 1.0,
        };
        let mut live = LiveComparison::new(p, offset, dt).unwrap();
        let mut truth = SuspensionModel::new(p, dt, Interpolation::Quadratic).unwrap();
        live.start_comparing();
        let (w, a_roll, a_heave) = (2.0 * std::f64::consts::PI * 0.3, 0.03, 0.02);
        for k in 0..15_000 {
            let t = k as f64 * dt;
            let fade = crate::control::run::quintic_fade(t / 5.0);
            let pose = Pose {
                heave_m: fade * a_heave * (w * t).sin(),
                roll_rad: fade * a_roll * (w * t).sin(),
                ..Pose::NEUTRAL
            };
            // Exact rates (fade derivative ignored after 5 s; before, it is small).
            let rate = Pose {
                heave_m: fade * a_heave * w * (w * t).cos(),
                roll_rad: fade * a_roll * w * (w * t).cos(),
                ..Pose::NEUTRAL
            };
            let m = PlatformRollPlaneMotion::from_pose(&pose, &rate);
            let out = truth.step(&pivot_motion(&offset, &m).to_input()).unwrap();
            live.step(Some(&pose));
            let now = RigTime::from_nanos((t * 1e9) as u64);
            live.compare(Some((out.roll_rad, now)), Some((out.disp_m, now)));
        }
        let f = live.figures();
        assert_eq!(f.roll.samples, 15_000);
        assert!(f.roll.rms_measured > 0.01, "{:?}", f.roll);
        // The filtered-difference inputs lag a little: the error stays a few % of the RMS.
        assert!(f.roll.rmse < 0.05 * f.roll.rms_measured, "{:?}", f.roll);
        assert!(f.disp.rmse < 0.05 * f.disp.rms_measured, "{:?}", f.disp);
        assert!(f.roll.correlation.unwrap() > 0.99);
        assert!(f.disp.correlation.unwrap() > 0.99);
        // A sample seen twice is compared once.
        let now = RigTime::from_millis(100_000);
        live.compare(Some((0.0, now)), None);
        live.compare(Some((0.0, now)), None);
        assert_eq!(live.figures().roll.samples, 15_001);
    }
}
