//! Radix-2 FFT and Welch power spectral density, for signal statistics, noise synthesis and
//! tests.

use nalgebra::Complex;

/// In-place iterative radix-2 FFT; `inverse` computes the unscaled inverse transform.
///
/// Panics never: a length that is not a power of two is reported as an error.
pub fn fft_in_place(x: &mut [Complex<f64>], inverse: bool) -> Result<(), String> {
    let n = x.len();
    if n <= 1 {
        return Ok(());
    }
    if !n.is_power_of_two() {
        return Err(format!("FFT length {n} is not a power of two"));
    }
    let bits = n.trailing_zeros();
    for i in 0..n {
        let j = i.reverse_bits() >> (usize::BITS - bits);
        if j > i {
            x.swap(i, j);
        }
    }
    let sign = if inverse { 1.0 } else { -1.0 };
    // Twiddles of the largest stage; smaller stages take every (n / len)-th one.
    let twiddles: Vec<Complex<f64>> = (0..n / 2)
        .map(|k| {
            let (s, c) = (sign * std::f64::consts::TAU * k as f64 / n as f64).sin_cos();
            Complex::new(c, s)
        })
        .collect();
    let mut len = 2;
    while len <= n {
        let half = len / 2;
        let stride = n / len;
        for start in (0..n).step_by(len) {
            for k in 0..half {
                let w = twiddles[k * stride];
                let a = x[start + k];
                let b = x[start + k + half] * w;
                x[start + k] = a + b;
                x[start + k + half] = a - b;
            }
        }
        len *= 2;
    }
    Ok(())
}

/// One-sided power spectral density by Welch's method: Hann-windowed segments of
/// `segment_len` (a power of two) with 50 % overlap, mean removed per segment.
///
/// Returns `(frequencies_hz, psd)` with the PSD in unit²/Hz, so that its integral over
/// frequency is the signal's variance.
pub fn welch_psd(
    x: &[f64],
    rate_hz: f64,
    segment_len: usize,
) -> Result<(Vec<f64>, Vec<f64>), String> {
    if segment_len < 2 || !segment_len.is_power_of_two() {
        return Err(format!(
            "segment length {segment_len} is not a power of two ≥ 2"
        ));
    }
    if x.len() < segment_len {
        return Err(format!(
            "{} samples are fewer than one segment of {segment_len}",
            x.len()
        ));
    }
    let window: Vec<f64> = (0..segment_len)
        .map(|i| {
            let s = (std::f64::consts::PI * i as f64 / segment_len as f64).sin();
            s * s
        })
        .collect();
    let window_power: f64 = window.iter().map(|w| w * w).sum();
    let bins = segment_len / 2 + 1;
    let mut psd = vec![0.0; bins];
    let mut buf = vec![Complex::new(0.0, 0.0); segment_len];
    let hop = segment_len / 2;
    let mut segments = 0usize;
    let mut start = 0;
    while start + segment_len <= x.len() {
        let seg = &x[start..start + segment_len];
        let mean = seg.iter().sum::<f64>() / segment_len as f64;
        for ((b, v), w) in buf.iter_mut().zip(seg).zip(&window) {
            *b = Complex::new((v - mean) * w, 0.0);
        }
        fft_in_place(&mut buf, false)?;
        for (p, b) in psd.iter_mut().zip(&buf) {
            *p += b.norm_sqr();
        }
        segments += 1;
        start += hop;
    }
    let scale = 1.0 / (rate_hz * window_power * segments as f64);
    for (k, p) in psd.iter_mut().enumerate() {
        // One-sided: double every bin except DC and Nyquist.
        let twice = if k == 0 || k == bins - 1 { 1.0 } else { 2.0 };
        *p *= scale * twice;
    }
    let freqs = (0..bins)
        .map(|k| k as f64 * rate_hz / segment_len as f64)
        .collect();
    Ok((freqs, psd))
}

/// Frequency of the largest spectral peak above DC (Welch, parabolic interpolation between
/// bins on the log power), or `None` when the signal is (numerically) constant or too short.
pub fn dominant_frequency_hz(x: &[f64], rate_hz: f64) -> Option<f64> {
    const MAX_SEGMENT: usize = 1 << 17;
    if x.len() < 8 {
        return None;
    }
    let mut seg = 1usize << (usize::BITS - 1 - x.len().leading_zeros());
    seg = seg.min(MAX_SEGMENT);
    let (freqs, psd) = welch_psd(x, rate_hz, seg).ok()?;
    let (k, &peak) = psd
        .iter()
        .enumerate()
        .skip(1)
        .max_by(|a, b| a.1.total_cmp(b.1))?;
    let total: f64 = psd.iter().sum();
    if peak.is_nan() || peak <= 0.0 || peak < 1e-12 * total || total < 1e-30 {
        return None;
    }
    let df = freqs[1] - freqs[0];
    if k + 1 < psd.len() && psd[k - 1] > 0.0 && psd[k + 1] > 0.0 {
        let (a, b, c) = (psd[k - 1].ln(), peak.ln(), psd[k + 1].ln());
        let denom = a - 2.0 * b + c;
        if denom < 0.0 {
            let delta = 0.5 * (a - c) / denom;
            return Some(freqs[k] + delta.clamp(-0.5, 0.5) * df);
        }
    }
    Some(freqs[k])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fft_matches_a_direct_dft_and_inverts() {
        let n = 16;
        let x: Vec<Complex<f64>> = (0..n)
            .map(|i| Complex::new((i as f64 * 0.7).sin(), (i as f64 * 0.3).cos()))
            .collect();
        let mut y = x.clone();
        fft_in_place(&mut y, false).unwrap();
        for (k, yk) in y.iter().enumerate() {
            let mut s = Complex::new(0.0, 0.0);
            for (i, xi) in x.iter().enumerate() {
                let a = -std::f64::consts::TAU * (i * k) as f64 / n as f64;
                s += xi * Complex::new(a.cos(), a.sin());
            }
            assert!((s - yk).norm() < 1e-12);
        }
        fft_in_place(&mut y, true).unwrap();
        for (a, b) in x.iter().zip(&y) {
            assert!((a - b / n as f64).norm() < 1e-12);
        }
        assert!(fft_in_place(&mut [Complex::new(0.0, 0.0); 12], false).is_err());
    }

    #[test]
    fn welch_integral_is_the_variance_and_peak_is_found() {
        let fs = 200.0;
        let x: Vec<f64> = (0..40_000)
            .map(|i| 2.0 * (std::f64::consts::TAU * 3.3 * i as f64 / fs).sin())
            .collect();
        let (f, p) = welch_psd(&x, fs, 4096).unwrap();
        let var: f64 = p.iter().sum::<f64>() * (f[1] - f[0]);
        assert!((var - 2.0).abs() < 0.02, "variance {var}");
        let fd = dominant_frequency_hz(&x, fs).unwrap();
        assert!((fd - 3.3).abs() < 0.01, "{fd}");
        assert_eq!(dominant_frequency_hz(&[1.0; 100], fs), None);
    }
}
