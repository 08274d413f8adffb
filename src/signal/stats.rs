//! Summary statistics of a trajectory, per DOF in file units (m, deg).

use super::dof::Dof;
use super::fft::dominant_frequency_hz;
use super::trajectory::Trajectory;

/// Statistics of one DOF column.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DofStats {
    /// The DOF.
    pub dof: Dof,
    /// Root mean square, file units.
    pub rms: f64,
    /// Largest absolute value, file units.
    pub peak: f64,
    /// Largest absolute rate (central differences at the control rate), file units/s.
    pub peak_velocity: f64,
    /// Largest absolute second difference, file units/s².
    pub peak_acceleration: f64,
    /// Frequency of the largest spectral peak (Welch), Hz; `None` for a constant column.
    pub dominant_frequency_hz: Option<f64>,
}

/// Statistics of every driven DOF, in pose order.
pub fn trajectory_stats(tr: &Trajectory) -> Vec<DofStats> {
    Dof::ALL
        .into_iter()
        .filter(|d| tr.driven[d.index()])
        .map(|d| column_stats(d, tr.column(d), tr.rate_hz))
        .collect()
}

/// Statistics of one SI column sampled at `rate_hz`.
pub fn column_stats(dof: Dof, x_si: &[f64], rate_hz: f64) -> DofStats {
    let k = dof.si_to_file();
    let n = x_si.len().max(1) as f64;
    let rms = (x_si.iter().map(|v| v * v).sum::<f64>() / n).sqrt() * k;
    let peak = x_si.iter().fold(0.0f64, |m, v| m.max(v.abs())) * k;
    let peak_velocity = x_si
        .windows(3)
        .fold(0.0f64, |m, w| m.max(((w[2] - w[0]) * 0.5 * rate_hz).abs()))
        * k;
    let peak_acceleration = x_si.windows(3).fold(0.0f64, |m, w| {
        m.max(((w[2] - 2.0 * w[1] + w[0]) * rate_hz * rate_hz).abs())
    }) * k;
    DofStats {
        dof,
        rms,
        peak,
        peak_velocity,
        peak_acceleration,
        dominant_frequency_hz: dominant_frequency_hz(x_si, rate_hz),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sine_statistics_match_the_closed_form() {
        let fs = 500.0;
        let (a, f) = (2f64.to_radians(), 0.5);
        let x: Vec<f64> = (0..30_000)
            .map(|i| a * (std::f64::consts::TAU * f * i as f64 / fs).sin())
            .collect();
        let s = column_stats(Dof::Roll, &x, fs);
        assert!((s.rms - 2.0 / 2f64.sqrt()).abs() < 1e-3);
        assert!((s.peak - 2.0).abs() < 1e-6);
        let w = std::f64::consts::TAU * f;
        assert!((s.peak_velocity - 2.0 * w).abs() < 1e-3);
        assert!((s.peak_acceleration - 2.0 * w * w).abs() < 1e-3);
        assert!((s.dominant_frequency_hz.unwrap() - 0.5).abs() < 0.01);
    }
}
