//! Butterworth low- and high-pass filters, designed here from the analog prototype: poles on
//! the unit circle, cutoff prewarped for the bilinear transform, bilinear map to the z plane,
//! second-order sections normalised to unit gain in the pass band. Zero-phase filtering runs
//! the cascade forward and backward (|H|², no phase lag) over an odd-reflection padded copy,
//! starting each pass from the steady state of its first sample, so edges neither jump nor
//! ring.

use nalgebra::Complex;

use super::error::ProcessError;

/// Highest filter order accepted.
pub const MAX_ORDER: usize = 10;

/// Low-pass or high-pass.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FilterKind {
    /// Passes below the cutoff.
    LowPass,
    /// Passes above the cutoff.
    HighPass,
}

/// One second-order section `(b0 + b1 z⁻¹ + b2 z⁻²) / (1 + a1 z⁻¹ + a2 z⁻²)`, run in
/// transposed direct form II.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Biquad {
    /// Numerator b0, b1, b2.
    pub b: [f64; 3],
    /// Denominator a1, a2 (a0 = 1).
    pub a: [f64; 2],
}

impl Biquad {
    /// DC gain H(1).
    fn dc_gain(&self) -> f64 {
        (self.b[0] + self.b[1] + self.b[2]) / (1.0 + self.a[0] + self.a[1])
    }

    /// Steady-state states (z1, z2) for a constant input `x`.
    fn steady_state(&self, x: f64) -> [f64; 2] {
        let y = self.dc_gain() * x;
        [
            (self.b[1] + self.b[2]) * x - (self.a[0] + self.a[1]) * y,
            self.b[2] * x - self.a[1] * y,
        ]
    }

    /// Filters `x` in place starting from state `z`.
    fn run(&self, x: &mut [f64], mut z: [f64; 2]) {
        let [b0, b1, b2] = self.b;
        let [a1, a2] = self.a;
        for v in x.iter_mut() {
            let xin = *v;
            let y = b0 * xin + z[0];
            z[0] = b1 * xin - a1 * y + z[1];
            z[1] = b2 * xin - a2 * y;
            *v = y;
        }
    }

    fn response(&self, z_inv: Complex<f64>) -> Complex<f64> {
        let num = self.b[0] + z_inv * (self.b[1] + z_inv * self.b[2]);
        let den = 1.0 + z_inv * (self.a[0] + z_inv * self.a[1]);
        num / den
    }
}

/// A digital Butterworth filter as a cascade of second-order sections.
#[derive(Debug, Clone, PartialEq)]
pub struct Butterworth {
    /// Low- or high-pass.
    pub kind: FilterKind,
    /// Filter order (number of poles).
    pub order: usize,
    /// −3.01 dB frequency of one pass, Hz.
    pub cutoff_hz: f64,
    /// Sampling rate, Hz.
    pub rate_hz: f64,
    /// The sections, first applied first.
    pub sections: Vec<Biquad>,
}

impl Butterworth {
    /// Designs an `order`-pole Butterworth filter with its −3.01 dB point at `cutoff_hz`.
    pub fn design(
        kind: FilterKind,
        order: usize,
        cutoff_hz: f64,
        rate_hz: f64,
    ) -> Result<Self, ProcessError> {
        if !(1..=MAX_ORDER).contains(&order) {
            return Err(ProcessError::new(format!(
                "order {order} is outside 1..={MAX_ORDER}"
            )));
        }
        if !(rate_hz.is_finite() && rate_hz > 0.0) {
            return Err(ProcessError::new(format!(
                "sampling rate {rate_hz} Hz is not positive"
            )));
        }
        if !(cutoff_hz > 0.0 && cutoff_hz < 0.5 * rate_hz) {
            return Err(ProcessError::new(format!(
                "cutoff {cutoff_hz} Hz must lie strictly between 0 and the Nyquist frequency {} Hz",
                0.5 * rate_hz
            )));
        }
        let k2 = 2.0 * rate_hz;
        // Prewarped analog cutoff: the bilinear map puts it exactly at cutoff_hz.
        let omega_c = k2 * (std::f64::consts::PI * cutoff_hz / rate_hz).tan();
        let analog_pole = |k: usize| {
            let theta = std::f64::consts::PI * (2 * k + order + 1) as f64 / (2 * order) as f64;
            let p = Complex::new(theta.cos(), theta.sin());
            match kind {
                FilterKind::LowPass => p * omega_c,
                FilterKind::HighPass => Complex::new(omega_c, 0.0) / p,
            }
        };
        let bilinear = |s: Complex<f64>| (k2 + s) / (k2 - s);
        let mut sections = Vec::with_capacity(order.div_ceil(2));
        for k in 0..order / 2 {
            let zp = bilinear(analog_pole(k));
            let a = [-2.0 * zp.re, zp.norm_sqr()];
            let b = match kind {
                FilterKind::LowPass => {
                    let g = (1.0 + a[0] + a[1]) / 4.0;
                    [g, 2.0 * g, g]
                }
                FilterKind::HighPass => {
                    let g = (1.0 - a[0] + a[1]) / 4.0;
                    [g, -2.0 * g, g]
                }
            };
            sections.push(Biquad { b, a });
        }
        if order % 2 == 1 {
            // The real pole of an odd order, at s = −ω_c.
            let zp = bilinear(analog_pole(order / 2)).re;
            let a = [-zp, 0.0];
            let b = match kind {
                FilterKind::LowPass => {
                    let g = (1.0 - zp) / 2.0;
                    [g, g, 0.0]
                }
                FilterKind::HighPass => {
                    let g = (1.0 + zp) / 2.0;
                    [g, -g, 0.0]
                }
            };
            sections.push(Biquad { b, a });
        }
        Ok(Self {
            kind,
            order,
            cutoff_hz,
            rate_hz,
            sections,
        })
    }

    /// Complex frequency response of one (causal) pass at `f_hz`.
    pub fn response(&self, f_hz: f64) -> Complex<f64> {
        let w = std::f64::consts::TAU * f_hz / self.rate_hz;
        let z_inv = Complex::new(w.cos(), -w.sin());
        self.sections
            .iter()
            .fold(Complex::new(1.0, 0.0), |acc, s| acc * s.response(z_inv))
    }

    /// One causal pass over `x` in place, from rest (zero state).
    pub fn filter_in_place(&self, x: &mut [f64]) {
        for s in &self.sections {
            s.run(x, [0.0; 2]);
        }
    }

    /// Causal pass starting from the steady state of a constant input equal to `x[0]`.
    fn filter_from_steady_state(&self, x: &mut [f64]) {
        let Some(&first) = x.first() else { return };
        let mut level = first;
        for s in &self.sections {
            let z = s.steady_state(level);
            level *= s.dc_gain();
            s.run(x, z);
        }
    }

    /// Number of padding samples used on each side by [`Butterworth::filtfilt`].
    pub fn pad_len(&self, n: usize) -> usize {
        let minimum = 3 * (2 * self.sections.len() + 1);
        // A few cutoff periods, so the start-up transient dies out inside the padding.
        let settle = (6.0 * self.rate_hz / self.cutoff_hz).ceil() as usize;
        minimum.max(settle).min(n.saturating_sub(1))
    }

    /// Zero-phase filtering (forward then backward): magnitude |H|², no phase shift.
    ///
    /// Needs at least 2 samples; shorter input is returned unchanged.
    pub fn filtfilt(&self, x: &[f64]) -> Vec<f64> {
        let n = x.len();
        if n < 2 {
            return x.to_vec();
        }
        let pad = self.pad_len(n);
        let mut buf = Vec::with_capacity(n + 2 * pad);
        let (first, last) = (x[0], x[n - 1]);
        buf.extend((1..=pad).rev().map(|i| 2.0 * first - x[i]));
        buf.extend_from_slice(x);
        buf.extend((1..=pad).map(|i| 2.0 * last - x[n - 1 - i]));
        self.filter_from_steady_state(&mut buf);
        buf.reverse();
        self.filter_from_steady_state(&mut buf);
        buf.reverse();
        buf.drain(..pad);
        buf.truncate(n);
        buf
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn db(x: f64) -> f64 {
        20.0 * x.log10()
    }

    #[test]
    fn single_pass_is_minus_3_01_db_at_the_cutoff() {
        for kind in [FilterKind::LowPass, FilterKind::HighPass] {
            for order in 1..=8 {
                for (fc, fs) in [(5.0, 500.0), (0.1, 500.0), (40.0, 200.0)] {
                    let f = Butterworth::design(kind, order, fc, fs).unwrap();
                    let g = db(f.response(fc).norm());
                    assert!(
                        (g + 3.0103).abs() < 1e-3,
                        "{kind:?} n={order} fc={fc}: {g} dB"
                    );
                }
            }
        }
    }

    #[test]
    fn butterworth_magnitude_is_monotone_and_flat_in_the_pass_band() {
        let lp = Butterworth::design(FilterKind::LowPass, 4, 5.0, 500.0).unwrap();
        let hp = Butterworth::design(FilterKind::HighPass, 3, 0.5, 500.0).unwrap();
        let mut prev_lp = f64::INFINITY;
        let mut prev_hp = 0.0;
        for i in 0..=2000 {
            let f = 249.9 * i as f64 / 2000.0;
            let m = lp.response(f).norm();
            assert!(m <= prev_lp + 1e-12, "low-pass rises at {f} Hz");
            assert!(m <= 1.0 + 1e-12);
            prev_lp = m;
            let h = hp.response(f).norm();
            assert!(h >= prev_hp - 1e-12, "high-pass falls at {f} Hz");
            prev_hp = h;
        }
        assert!((lp.response(0.0).norm() - 1.0).abs() < 1e-12);
        assert!(lp.response(0.5).norm() > 0.999_999);
        // 4th order: −80 dB/decade, so one decade above the cutoff ≈ −80 dB.
        assert!(db(lp.response(50.0).norm()) < -75.0);
        assert!((hp.response(250.0).norm() - 1.0).abs() < 1e-9);
    }

    #[test]
    fn zero_phase_filtering_squares_the_magnitude_and_keeps_the_peak_in_place() {
        let fs = 500.0;
        let lp = Butterworth::design(FilterKind::LowPass, 4, 5.0, fs).unwrap();
        let f0 = 5.0;
        let n = 20_000;
        let x: Vec<f64> = (0..n)
            .map(|i| (std::f64::consts::TAU * f0 * i as f64 / fs).sin())
            .collect();
        let y = lp.filtfilt(&x);
        // Away from the edges the output is x · |H(f0)|² = 0.5 with no phase shift.
        let mid = &y[5000..15000];
        let amp = mid.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!((amp - 0.5).abs() < 1e-3, "amplitude {amp}");
        for (i, v) in y.iter().enumerate().take(15000).skip(5000) {
            assert!(
                (v - 0.5 * x[i]).abs() < 1e-3,
                "sample {i}: {v} vs {}",
                0.5 * x[i]
            );
        }
        // A single causal pass lags.
        let mut causal = x.clone();
        lp.filter_in_place(&mut causal);
        let lag = (5000..5100)
            .max_by(|&a, &b| causal[a].total_cmp(&causal[b]))
            .unwrap()
            - (5000..5100).max_by(|&a, &b| y[a].total_cmp(&y[b])).unwrap();
        assert!(lag > 5, "causal pass should lag, lag = {lag} samples");
    }

    #[test]
    fn zero_phase_edges_do_not_jump() {
        let fs = 200.0;
        let lp = Butterworth::design(FilterKind::LowPass, 4, 2.0, fs).unwrap();
        // Ramp plus offset: odd reflection makes edges exact for a straight line.
        let x: Vec<f64> = (0..2000).map(|i| 3.0 + 0.01 * i as f64).collect();
        let y = lp.filtfilt(&x);
        for (a, b) in x.iter().zip(&y) {
            assert!((a - b).abs() < 1e-6, "{a} vs {b}");
        }
        let hp = Butterworth::design(FilterKind::HighPass, 2, 0.1, fs).unwrap();
        let y = hp.filtfilt(&vec![5.0; 3000]);
        assert!(y.iter().all(|v| v.abs() < 1e-9));
    }

    #[test]
    fn bad_designs_are_refused() {
        assert!(Butterworth::design(FilterKind::LowPass, 0, 5.0, 500.0).is_err());
        assert!(Butterworth::design(FilterKind::LowPass, 11, 5.0, 500.0).is_err());
        assert!(Butterworth::design(FilterKind::LowPass, 2, 250.0, 500.0).is_err());
        assert!(Butterworth::design(FilterKind::HighPass, 2, 0.0, 500.0).is_err());
    }
}
