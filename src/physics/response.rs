//! Figures of a decaying free response: extrema, zero crossings, damped period, logarithmic
//! decrement and settling time (the quantities tabulated in suspension-model.md section 8).
//!
//! Definitions used here:
//! * **extrema**: interior local extrema of the sampled record, refined by a parabola through
//!   the three samples around each one;
//! * **zero crossings**: sign changes, located by linear interpolation;
//! * **damped period**: the time between the first and third zero crossing (one full cycle),
//!   or twice the first half cycle if only two crossings exist;
//! * **logarithmic decrement** δ: over the first full cycle after the release, from the first
//!   overshoot e₁ to the next extremum of the same sign e₃, δ = ln(e₁ / e₃) (or
//!   2 ln|e₁ / e₂| when only two extrema exist), and ζ = δ / √(4π² + δ²); the initial
//!   value itself is not used, since a nonlinear release does not start on the decay curve;
//! * **settling time**: the last instant at which |x| exceeds a band, given as a fraction of
//!   the initial value |x(0)|.

use std::f64::consts::PI;

/// A local extremum of a sampled record.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Extremum {
    /// Time of the extremum, s.
    pub time_s: f64,
    /// Value at the extremum.
    pub value: f64,
}

/// The figures of a free response.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ResponseFigures {
    /// Value at the first sample.
    pub initial_value: f64,
    /// Interior extrema in time order (values below `floor` left out).
    pub extrema: Vec<Extremum>,
    /// Zero crossings in time order, s (only those opening a lobe that reaches `floor`).
    pub zero_crossings_s: Vec<f64>,
    /// Damped period, s.
    pub damped_period_s: Option<f64>,
    /// Logarithmic decrement per full cycle.
    pub log_decrement: Option<f64>,
    /// Damping ratio from the logarithmic decrement.
    pub damping_ratio: Option<f64>,
    /// Last time |x| exceeds `band_fraction · |x(0)|`, s (0 if it never does); `None` if the
    /// record ends outside the band.
    pub settling_time_s: Option<f64>,
}

impl ResponseFigures {
    /// The first extremum after the release (the first overshoot for a release from rest).
    pub fn first_extremum(&self) -> Option<Extremum> {
        self.extrema.first().copied()
    }

    /// The largest-magnitude extremum.
    pub fn peak_extremum(&self) -> Option<Extremum> {
        self.extrema
            .iter()
            .copied()
            .max_by(|a, b| a.value.abs().total_cmp(&b.value.abs()))
    }
}

/// Analyses the record `values` sampled every `dt_s` from t = 0.
///
/// Extrema whose magnitude is below `floor` (in the units of `values`) are ignored, and so
/// are zero crossings into a lobe that stays below `floor`, so wiggles at the end of a long
/// record do not count. The settling
/// band is `band_fraction · |values[0]|`.
pub fn analyse_free_response(
    values: &[f64],
    dt_s: f64,
    floor: f64,
    band_fraction: f64,
) -> ResponseFigures {
    let initial_value = values.first().copied().unwrap_or(0.0);
    let mut extrema = Vec::new();
    let mut zero_crossings_s = Vec::new();
    for (i, w) in values.windows(3).enumerate() {
        let (a, b, c) = (w[0], w[1], w[2]);
        let is_max = b > a && b >= c;
        let is_min = b < a && b <= c;
        if (is_max || is_min) && b.abs() >= floor {
            let curvature = a - 2.0 * b + c;
            let (shift, value) = if curvature != 0.0 {
                (
                    0.5 * (a - c) / curvature,
                    b - (a - c) * (a - c) / (8.0 * curvature),
                )
            } else {
                (0.0, b)
            };
            extrema.push(Extremum {
                time_s: (i as f64 + 1.0 + shift) * dt_s,
                value,
            });
        }
    }
    // A sign change counts if the lobe it opens (up to the next sign change or the end)
    // reaches `floor`; the lobe is tracked while scanning.
    let mut pending: Option<f64> = None;
    let mut lobe_peak = 0.0_f64;
    for (i, w) in values.windows(2).enumerate() {
        let (a, b) = (w[0], w[1]);
        if a != 0.0 && (a > 0.0) != (b > 0.0) {
            if let Some(t) = pending.take()
                && lobe_peak >= floor
            {
                zero_crossings_s.push(t);
            }
            pending = Some((i as f64 + a / (a - b)) * dt_s);
            lobe_peak = 0.0;
        }
        lobe_peak = lobe_peak.max(b.abs());
    }
    if let Some(t) = pending
        && lobe_peak >= floor
    {
        zero_crossings_s.push(t);
    }
    let damped_period_s = match zero_crossings_s.as_slice() {
        [z1, _, z3, ..] => Some(z3 - z1),
        [z1, z2] => Some(2.0 * (z2 - z1)),
        _ => None,
    };
    let log_decrement = match extrema.as_slice() {
        [e1, _, e3, ..] if e1.value * e3.value > 0.0 => Some((e1.value / e3.value).ln()),
        [e1, e2, ..] if e1.value * e2.value < 0.0 => Some(2.0 * (e1.value / e2.value).abs().ln()),
        _ => None,
    };
    let damping_ratio = log_decrement.map(|d| d / (4.0 * PI * PI + d * d).sqrt());
    let band = band_fraction * initial_value.abs();
    let settling_time_s = match values.iter().rposition(|v| v.abs() > band) {
        None => Some(0.0),
        Some(i) if i + 1 == values.len() => None,
        Some(i) => {
            // Interpolate the exit from the band between samples i and i + 1.
            let (a, b) = (values[i].abs(), values[i + 1].abs());
            let frac = if a > b { (a - band) / (a - b) } else { 0.0 };
            Some((i as f64 + frac) * dt_s)
        }
    };
    ResponseFigures {
        initial_value,
        extrema,
        zero_crossings_s,
        damped_period_s,
        log_decrement,
        damping_ratio,
        settling_time_s,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_the_figures_of_a_damped_cosine() {
        // x = e^{−ζωt} cos(ω_d t): crossings at (k + ½)π/ω_d, extrema ratio e^{−ζωπ/ω_d}.
        let (zeta, omega) = (0.2_f64, 2.0_f64);
        let wd = omega * (1.0 - zeta * zeta).sqrt();
        let dt = 1e-3;
        let x: Vec<f64> = (0..20_000)
            .map(|k| {
                let t = k as f64 * dt;
                (-zeta * omega * t).exp() * (wd * t).cos()
            })
            .collect();
        let f = analyse_free_response(&x, dt, 1e-9, 0.05);
        let period = 2.0 * PI / wd;
        assert!((f.damped_period_s.unwrap() - period).abs() < 1e-6);
        assert!((f.zero_crossings_s[0] - 0.25 * period).abs() < 1e-6);
        // The log decrement of e^{−ζωt} per period is 2πζ/√(1−ζ²).
        let delta = 2.0 * PI * zeta / (1.0 - zeta * zeta).sqrt();
        assert!(
            (f.log_decrement.unwrap() - delta).abs() < 1e-3,
            "{:?}",
            f.log_decrement
        );
        assert!((f.damping_ratio.unwrap() - zeta).abs() < 2e-4);
        assert!(f.first_extremum().unwrap().value < 0.0);
        let settle = f.settling_time_s.unwrap();
        assert!(
            x[(settle / dt) as usize + 2..]
                .iter()
                .all(|v| v.abs() <= 0.05)
        );
        assert!(x[..(settle / dt) as usize].iter().any(|v| v.abs() > 0.05));
    }

    #[test]
    fn crossings_into_tiny_lobes_are_ignored() {
        // A slow creep through zero into a real lobe, then a crossing into a tiny one.
        let x = [
            1.0, 0.5, 1e-4, -1e-4, -0.1, -0.2, -0.1, -1e-4, 1e-7, 2e-7, 1e-7,
        ];
        let f = analyse_free_response(&x, 1.0, 1e-3, 0.05);
        assert_eq!(f.zero_crossings_s, vec![2.5]);
        assert_eq!(f.extrema.len(), 1);
        assert!((f.extrema[0].value + 0.2).abs() < 1e-15);
    }

    #[test]
    fn degenerate_records_give_no_figures() {
        let f = analyse_free_response(&[], 1e-3, 0.0, 0.05);
        assert!(f.extrema.is_empty() && f.damped_period_s.is_none());
        let f = analyse_free_response(&[1.0, 0.5, 0.2, 0.1], 1e-3, 0.0, 0.05);
        assert!(f.extrema.is_empty() && f.log_decrement.is_none());
        assert_eq!(f.settling_time_s, None);
        let f = analyse_free_response(&[1.0, 0.5, 0.01, 0.0], 1e-3, 0.0, 0.05);
        // |x| leaves the 0.05 band between 0.5 (1 ms) and 0.01 (2 ms).
        assert!((f.settling_time_s.unwrap() - (1.0 + 0.45 / 0.49) * 1e-3).abs() < 1e-15);
    }
}
