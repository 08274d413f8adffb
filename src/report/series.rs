//! The analysed window as plain columns in report units (deg, mm), and the boom-roll power
//! spectrum: what the figures are computed from and the plots draw.
//!
//! Invalid samples stay in place as NaN (an IMU or LVDT sample the tick marked invalid, a
//! pose whose forward kinematics did not converge), so every column has one entry per tick
//! and shares [`WindowSeries::time_s`].

use crate::record::reader::TickRow;
use crate::signal::fft::welch_psd;

/// Pose components in record order, with their report unit and the factor from SI.
pub const DOFS: [(&str, &str, f64); 6] = [
    ("surge", "mm", 1000.0),
    ("sway", "mm", 1000.0),
    ("heave", "mm", 1000.0),
    ("roll", "deg", 180.0 / std::f64::consts::PI),
    ("pitch", "deg", 180.0 / std::f64::consts::PI),
    ("yaw", "deg", 180.0 / std::f64::consts::PI),
];

const DEG_PER_RAD: f64 = 180.0 / std::f64::consts::PI;

/// One column per recorded quantity over the window, one entry per tick.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct WindowSeries {
    /// Tick time since the window's first tick, s.
    pub time_s: Vec<f64>,
    /// Control rate the window was sampled at, Hz.
    pub rate_hz: f64,
    /// Boom roll from the IMU, deg; NaN where the sample was invalid.
    pub roll_measured_deg: Vec<f64>,
    /// Boom roll θ from the model, deg.
    pub roll_predicted_deg: Vec<f64>,
    /// Boom-centre displacement from the LVDT, mm; NaN where the sample was invalid.
    pub disp_measured_mm: Vec<f64>,
    /// Boom-centre displacement u from the model, mm.
    pub disp_predicted_mm: Vec<f64>,
    /// Commanded pose per component ([`DOFS`] order and units).
    pub commanded: [Vec<f64>; 6],
    /// Measured pose (forward kinematics) per component; NaN where FK did not converge.
    pub measured: [Vec<f64>; 6],
}

impl WindowSeries {
    /// Columns of `ticks` (the window), sampled at `rate_hz`.
    pub fn from_ticks(ticks: &[TickRow], rate_hz: f64) -> Self {
        let n = ticks.len();
        let t0 = ticks.first().map_or(0, |t| t.state.tick_time_ns);
        let mut s = WindowSeries {
            time_s: Vec::with_capacity(n),
            rate_hz,
            roll_measured_deg: Vec::with_capacity(n),
            roll_predicted_deg: Vec::with_capacity(n),
            disp_measured_mm: Vec::with_capacity(n),
            disp_predicted_mm: Vec::with_capacity(n),
            commanded: std::array::from_fn(|_| Vec::with_capacity(n)),
            measured: std::array::from_fn(|_| Vec::with_capacity(n)),
        };
        for t in ticks {
            s.time_s
                .push(t.state.tick_time_ns.saturating_sub(t0) as f64 * 1e-9);
            let valid = |ok: bool, v: f64| if ok && v.is_finite() { v } else { f64::NAN };
            s.roll_measured_deg
                .push(valid(t.imu.valid, t.imu.roll_rad) * DEG_PER_RAD);
            s.roll_predicted_deg
                .push(t.prediction.boom_roll_rad * DEG_PER_RAD);
            s.disp_measured_mm.push(valid(t.lvdt.valid, t.lvdt.disp_mm));
            s.disp_predicted_mm
                .push(t.prediction.centre_disp_m * 1000.0);
            let (cmd, meas) = (t.commanded.pose(), t.measured.pose());
            for (i, (_, _, scale)) in DOFS.iter().enumerate() {
                s.commanded[i].push(cmd[i] * scale);
                s.measured[i].push(valid(t.measured.fk_ok, meas[i]) * scale);
            }
        }
        s
    }

    /// Ticks in the window.
    pub fn len(&self) -> usize {
        self.time_s.len()
    }

    /// Whether the window has no tick.
    pub fn is_empty(&self) -> bool {
        self.time_s.is_empty()
    }
}

/// One-sided power spectral density of the boom roll, measured and predicted, deg²/Hz.
#[derive(Debug, Clone, PartialEq)]
pub struct RollSpectrum {
    /// Bin frequencies, Hz (0 to Nyquist).
    pub freqs_hz: Vec<f64>,
    /// Measured (IMU) roll, deg²/Hz.
    pub measured: Vec<f64>,
    /// Predicted (model) roll, deg²/Hz.
    pub predicted: Vec<f64>,
    /// Welch segment length, samples.
    pub segment_len: usize,
}

/// Fewest samples a spectrum is computed from.
pub const MIN_SPECTRUM_SAMPLES: usize = 64;

/// Longest Welch segment, s: 0.025 Hz resolution, enough for the boom's 0.2 Hz roll mode while
/// a long run still averages many segments.
pub const MAX_SEGMENT_S: f64 = 40.0;

impl RollSpectrum {
    /// Welch PSD (Hann, 50 % overlap, mean removed per segment) of the window's roll. The
    /// segment is the largest power of two within half the window and [`MAX_SEGMENT_S`], so
    /// at least three segments are averaged. Invalid IMU samples are bridged linearly. `None`
    /// for fewer than [`MIN_SPECTRUM_SAMPLES`] samples or no valid IMU sample.
    pub fn of(series: &WindowSeries) -> Option<Self> {
        let n = series.len();
        if n < MIN_SPECTRUM_SAMPLES || series.rate_hz.is_nan() || series.rate_hz <= 0.0 {
            return None;
        }
        let longest = ((n / 2) as f64)
            .min(MAX_SEGMENT_S * series.rate_hz)
            .max(2.0) as usize;
        let segment_len = 1usize << (usize::BITS - 1 - longest.leading_zeros());
        let measured = fill_gaps(&series.roll_measured_deg)?;
        let predicted = fill_gaps(&series.roll_predicted_deg)?;
        let (freqs_hz, measured) = welch_psd(&measured, series.rate_hz, segment_len).ok()?;
        let (_, predicted) = welch_psd(&predicted, series.rate_hz, segment_len).ok()?;
        Some(Self {
            freqs_hz,
            measured,
            predicted,
            segment_len,
        })
    }

    /// Frequency of the largest bin above DC of `psd`, Hz; `None` for an all-zero spectrum.
    pub fn peak_hz(&self, psd: &[f64]) -> Option<f64> {
        let (k, p) = psd
            .iter()
            .enumerate()
            .skip(1)
            .max_by(|a, b| a.1.total_cmp(b.1))?;
        (*p > 0.0).then(|| self.freqs_hz[k])
    }
}

/// `x` with every non-finite sample replaced by linear interpolation between its finite
/// neighbours (the nearest one at either end); `None` when no sample is finite.
pub fn fill_gaps(x: &[f64]) -> Option<Vec<f64>> {
    let first = x.iter().position(|v| v.is_finite())?;
    let mut out = x.to_vec();
    let mut last_good = first;
    for v in &mut out[..first] {
        *v = x[first];
    }
    for i in first + 1..x.len() {
        if !x[i].is_finite() {
            continue;
        }
        if i > last_good + 1 {
            let (a, b) = (x[last_good], x[i]);
            let span = (i - last_good) as f64;
            for (j, v) in out[last_good + 1..i].iter_mut().enumerate() {
                *v = a + (b - a) * (j + 1) as f64 / span;
            }
        }
        last_good = i;
    }
    let tail = x[last_good];
    for v in &mut out[last_good + 1..] {
        *v = tail;
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaps_are_bridged_linearly_and_ends_held() {
        let nan = f64::NAN;
        let got = fill_gaps(&[nan, 1.0, nan, nan, 4.0, nan]).unwrap();
        assert_eq!(got, vec![1.0, 1.0, 2.0, 3.0, 4.0, 4.0]);
        assert_eq!(fill_gaps(&[nan, nan]), None);
        assert_eq!(fill_gaps(&[]), None);
    }

    #[test]
    fn spectrum_peaks_at_the_sine_and_segments_fit_the_window() {
        let rate_hz = 500.0;
        let n = 10_000; // 20 s
        let f_hz = 1.25;
        let roll: Vec<f64> = (0..n)
            .map(|k| 0.5 * (std::f64::consts::TAU * f_hz * k as f64 / rate_hz).sin())
            .collect();
        let s = WindowSeries {
            time_s: (0..n).map(|k| k as f64 / rate_hz).collect(),
            rate_hz,
            roll_measured_deg: roll.clone(),
            roll_predicted_deg: roll.iter().map(|v| 0.5 * v).collect(),
            ..WindowSeries::default()
        };
        let sp = RollSpectrum::of(&s).unwrap();
        // Largest power of two within n/2 = 5000.
        assert_eq!(sp.segment_len, 4096);
        let df = rate_hz / 4096.0;
        let peak = sp.peak_hz(&sp.measured).unwrap();
        assert!((peak - f_hz).abs() <= df, "{peak}");
        // Half the amplitude: a quarter of the power.
        let (pm, pp): (f64, f64) = (sp.measured.iter().sum(), sp.predicted.iter().sum());
        assert!((pp / pm - 0.25).abs() < 1e-9, "{}", pp / pm);
        // Variance of a sine of amplitude 0.5 deg is 0.125 deg².
        assert!((pm * df - 0.125).abs() < 0.002, "{}", pm * df);
        let short = WindowSeries {
            time_s: vec![0.0; 10],
            rate_hz,
            roll_measured_deg: vec![0.0; 10],
            roll_predicted_deg: vec![0.0; 10],
            ..WindowSeries::default()
        };
        assert_eq!(RollSpectrum::of(&short), None);
    }
}
