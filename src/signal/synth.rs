//! Synthetic waveforms (SI units): steps, ramps, sines, chirps, multisines and band-limited
//! Gaussian noise. Each is evaluated on the uniform grid `t_k = k / rate` of its source.

use nalgebra::Complex;

use super::error::ProcessError;
use super::fft::fft_in_place;
use super::rng::Rng;

/// How a chirp's frequency moves from `f0` to `f1`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sweep {
    /// f(t) = f0 + (f1 − f0)·t/T.
    Linear,
    /// f(t) = f0·(f1/f0)^(t/T), equal time per octave.
    Logarithmic,
}

/// One tone of a multisine.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tone {
    /// Amplitude, SI (m or rad).
    pub amplitude: f64,
    /// Frequency, Hz.
    pub frequency_hz: f64,
    /// Phase at t = 0, rad.
    pub phase_rad: f64,
}

/// A synthetic waveform for one DOF, values in SI units.
#[derive(Debug, Clone, PartialEq)]
pub enum Waveform {
    /// 0 until `start_s`, then rises to `amplitude` over `rise_time_s` (smooth: quintic
    /// 10τ³ − 15τ⁴ + 6τ⁵ with zero speed and acceleration at both ends; else linear) and holds.
    Step {
        /// Final value.
        amplitude: f64,
        /// Start of the rise, s.
        start_s: f64,
        /// Rise duration, s (0 = jump).
        rise_time_s: f64,
        /// Quintic instead of linear rise.
        smooth: bool,
    },
    /// 0 until `start_s`, then grows at `slope_per_s` until `end_s` (if given) and holds.
    Ramp {
        /// Rate, SI units per second.
        slope_per_s: f64,
        /// Start, s.
        start_s: f64,
        /// End of the ramp, s; `None` = to the end of the signal.
        end_s: Option<f64>,
    },
    /// `amplitude · sin(2π f t + phase)`.
    Sine(Tone),
    /// A swept sine between `start_s` and `start_s + duration_s`, zero outside.
    Chirp {
        /// Amplitude.
        amplitude: f64,
        /// Start frequency, Hz.
        f0_hz: f64,
        /// End frequency, Hz.
        f1_hz: f64,
        /// Start time, s.
        start_s: f64,
        /// Sweep duration, s.
        duration_s: f64,
        /// Linear or logarithmic.
        sweep: Sweep,
        /// Phase at the start, rad.
        phase_rad: f64,
    },
    /// A sum of tones.
    Multisine(Vec<Tone>),
    /// Gaussian noise with exactly `rms` over the record and its power only between
    /// `low_hz` and `high_hz` (flat in between): random complex Gaussian spectrum lines on a
    /// power-of-two FFT grid, transformed back and scaled. Fixed by `seed`.
    Noise {
        /// RMS over the record, SI.
        rms: f64,
        /// Lower band edge, Hz (≥ 0).
        low_hz: f64,
        /// Upper band edge, Hz (≤ Nyquist).
        high_hz: f64,
        /// PRNG seed.
        seed: u64,
    },
}

fn quintic(tau: f64) -> f64 {
    let t = tau.clamp(0.0, 1.0);
    t * t * t * (10.0 + t * (-15.0 + 6.0 * t))
}

/// Instantaneous frequency of a chirp at `t` seconds after its start, Hz.
pub fn chirp_frequency_hz(f0_hz: f64, f1_hz: f64, duration_s: f64, sweep: Sweep, t: f64) -> f64 {
    let tau = (t / duration_s).clamp(0.0, 1.0);
    match sweep {
        Sweep::Linear => f0_hz + (f1_hz - f0_hz) * tau,
        Sweep::Logarithmic => f0_hz * (f1_hz / f0_hz).powf(tau),
    }
}

/// Phase (cycles) accumulated by a chirp `t` seconds after its start.
fn chirp_cycles(f0: f64, f1: f64, duration_s: f64, sweep: Sweep, t: f64) -> f64 {
    match sweep {
        Sweep::Linear => f0 * t + 0.5 * (f1 - f0) * t * t / duration_s,
        Sweep::Logarithmic => {
            let ln_k = (f1 / f0).ln();
            if ln_k.abs() < 1e-12 {
                f0 * t
            } else {
                f0 * duration_s / ln_k * ((ln_k * t / duration_s).exp() - 1.0)
            }
        }
    }
}

impl Waveform {
    /// Checks the parameters against the sampling rate; the message names the parameter.
    pub fn validate(&self, rate_hz: f64) -> Result<(), ProcessError> {
        let nyquist = 0.5 * rate_hz;
        let bad = |m: String| Err(ProcessError::new(m));
        match self {
            Waveform::Step { rise_time_s, .. } if *rise_time_s < 0.0 => {
                bad(format!("rise_time_s = {rise_time_s} is negative"))
            }
            Waveform::Ramp {
                start_s,
                end_s: Some(e),
                ..
            } if e <= start_s => bad(format!("end_s = {e} is not after start_s = {start_s}")),
            Waveform::Sine(t) => check_frequency("frequency_hz", t.frequency_hz, nyquist),
            Waveform::Multisine(tones) => {
                if tones.is_empty() {
                    return bad("tones is empty".into());
                }
                for (i, t) in tones.iter().enumerate() {
                    check_frequency(&format!("tones[{i}].frequency_hz"), t.frequency_hz, nyquist)?;
                }
                Ok(())
            }
            Waveform::Chirp {
                f0_hz,
                f1_hz,
                duration_s,
                sweep,
                ..
            } => {
                check_frequency("f0_hz", *f0_hz, nyquist)?;
                check_frequency("f1_hz", *f1_hz, nyquist)?;
                if duration_s.is_nan() || *duration_s <= 0.0 {
                    return bad(format!("duration_s = {duration_s} must be positive"));
                }
                if *sweep == Sweep::Logarithmic && (*f0_hz <= 0.0 || *f1_hz <= 0.0) {
                    return bad("a logarithmic sweep needs f0_hz and f1_hz above 0".into());
                }
                Ok(())
            }
            Waveform::Noise {
                rms,
                low_hz,
                high_hz,
                ..
            } => {
                if *rms < 0.0 {
                    return bad(format!("rms = {rms} is negative"));
                }
                if !(*low_hz >= 0.0 && low_hz < high_hz && *high_hz <= nyquist) {
                    return bad(format!(
                        "band [{low_hz}, {high_hz}] Hz must satisfy 0 ≤ low < high ≤ {nyquist} Hz (Nyquist)"
                    ));
                }
                Ok(())
            }
            _ => Ok(()),
        }
    }

    /// The waveform on `n` samples at `rate_hz`.
    pub fn generate(&self, rate_hz: f64, n: usize) -> Result<Vec<f64>, ProcessError> {
        self.validate(rate_hz)?;
        let t = |k: usize| k as f64 / rate_hz;
        let tau = std::f64::consts::TAU;
        Ok(match self {
            Waveform::Step {
                amplitude,
                start_s,
                rise_time_s,
                smooth,
            } => (0..n)
                .map(|k| {
                    let dt = t(k) - start_s;
                    let frac = if dt < 0.0 {
                        0.0
                    } else if *rise_time_s <= 0.0 || dt >= *rise_time_s {
                        1.0
                    } else if *smooth {
                        quintic(dt / rise_time_s)
                    } else {
                        dt / rise_time_s
                    };
                    amplitude * frac
                })
                .collect(),
            Waveform::Ramp {
                slope_per_s,
                start_s,
                end_s,
            } => (0..n)
                .map(|k| {
                    let tk = end_s.map_or(t(k), |e| t(k).min(e));
                    slope_per_s * (tk - start_s).max(0.0)
                })
                .collect(),
            Waveform::Sine(tone) => (0..n)
                .map(|k| tone.amplitude * (tau * tone.frequency_hz * t(k) + tone.phase_rad).sin())
                .collect(),
            Waveform::Multisine(tones) => (0..n)
                .map(|k| {
                    tones
                        .iter()
                        .map(|s| s.amplitude * (tau * s.frequency_hz * t(k) + s.phase_rad).sin())
                        .sum()
                })
                .collect(),
            Waveform::Chirp {
                amplitude,
                f0_hz,
                f1_hz,
                start_s,
                duration_s,
                sweep,
                phase_rad,
            } => (0..n)
                .map(|k| {
                    let dt = t(k) - start_s;
                    if dt < 0.0 || dt > *duration_s {
                        0.0
                    } else {
                        let c = chirp_cycles(*f0_hz, *f1_hz, *duration_s, *sweep, dt);
                        amplitude * (tau * c + phase_rad).sin()
                    }
                })
                .collect(),
            Waveform::Noise {
                rms,
                low_hz,
                high_hz,
                seed,
            } => band_limited_noise(n, rate_hz, *rms, *low_hz, *high_hz, *seed)?,
        })
    }
}

fn check_frequency(key: &str, f: f64, nyquist: f64) -> Result<(), ProcessError> {
    if f.is_finite() && f >= 0.0 && f < nyquist {
        Ok(())
    } else {
        Err(ProcessError::new(format!(
            "{key} = {f} must lie in [0, {nyquist}) Hz (below Nyquist)"
        )))
    }
}

/// Band-limited Gaussian noise: `n` samples at `rate_hz`, RMS exactly `rms` over the
/// record, power confined to `[low_hz, high_hz]`.
pub fn band_limited_noise(
    n: usize,
    rate_hz: f64,
    rms: f64,
    low_hz: f64,
    high_hz: f64,
    seed: u64,
) -> Result<Vec<f64>, ProcessError> {
    if n == 0 {
        return Ok(Vec::new());
    }
    let len = n.next_power_of_two().max(2);
    let df = rate_hz / len as f64;
    let mut rng = Rng::new(seed);
    let mut spec = vec![Complex::new(0.0, 0.0); len];
    let mut lines = 0usize;
    for k in 1..=len / 2 {
        let f = k as f64 * df;
        if f < low_hz || f > high_hz {
            continue;
        }
        let c = Complex::new(rng.gaussian(), rng.gaussian());
        spec[k] = c;
        if k != len / 2 {
            spec[len - k] = c.conj();
        } else {
            spec[k] = Complex::new(c.re, 0.0);
        }
        lines += 1;
    }
    if lines == 0 {
        return Err(ProcessError::new(format!(
            "band [{low_hz}, {high_hz}] Hz holds no frequency line of the {df:.4} Hz grid; widen it or lengthen the signal"
        )));
    }
    fft_in_place(&mut spec, true).map_err(ProcessError::new)?;
    let mut x: Vec<f64> = spec[..n].iter().map(|c| c.re).collect();
    let actual = (x.iter().map(|v| v * v).sum::<f64>() / n as f64).sqrt();
    if actual > 0.0 {
        let g = rms / actual;
        for v in &mut x {
            *v *= g;
        }
    }
    Ok(x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::signal::fft::welch_psd;

    #[test]
    fn smooth_step_reaches_amplitude_with_zero_end_speed() {
        let w = Waveform::Step {
            amplitude: 0.05,
            start_s: 1.0,
            rise_time_s: 2.0,
            smooth: true,
        };
        let x = w.generate(100.0, 500).unwrap();
        assert_eq!(x[99], 0.0);
        assert!((x[200] - 0.025).abs() < 1e-12, "midpoint {}", x[200]);
        assert!((x[300] - 0.05).abs() < 1e-15);
        assert!((x[101] - x[100]).abs() < 1e-6, "speed at start");
        assert!((x[300] - x[299]).abs() < 1e-6, "speed at end");
    }

    #[test]
    fn ramp_holds_after_its_end() {
        let w = Waveform::Ramp {
            slope_per_s: 0.1,
            start_s: 1.0,
            end_s: Some(3.0),
        };
        let x = w.generate(10.0, 50).unwrap();
        assert_eq!(x[5], 0.0);
        assert!((x[20] - 0.1).abs() < 1e-12);
        assert!((x[40] - 0.2).abs() < 1e-12);
    }

    /// (mid-time, frequency) of the period between the upward zero crossings around `around_s`.
    fn zero_crossing_frequency(x: &[f64], rate_hz: f64, around_s: f64) -> (f64, f64) {
        // Mean frequency from the upward zero crossings nearest `around_s`.
        let ups: Vec<f64> = x
            .windows(2)
            .enumerate()
            .filter(|(_, w)| w[0] < 0.0 && w[1] >= 0.0)
            .map(|(k, w)| (k as f64 + w[0] / (w[0] - w[1])) / rate_hz)
            .collect();
        let i = ups
            .iter()
            .position(|&t| t >= around_s)
            .unwrap_or(ups.len() - 1)
            .max(1);
        (0.5 * (ups[i] + ups[i - 1]), 1.0 / (ups[i] - ups[i - 1]))
    }

    #[test]
    fn chirp_instantaneous_frequency_follows_the_law() {
        let fs = 500.0;
        for sweep in [Sweep::Linear, Sweep::Logarithmic] {
            let w = Waveform::Chirp {
                amplitude: 1.0,
                f0_hz: 0.2,
                f1_hz: 3.0,
                start_s: 0.0,
                duration_s: 60.0,
                sweep,
                phase_rad: 0.0,
            };
            let x = w.generate(fs, 30_001).unwrap();
            for t in [15.0, 30.0, 45.0, 58.0] {
                let (mid, measured) = zero_crossing_frequency(&x, fs, t);
                // One period's mean frequency is the instantaneous one at its middle (to
                // first order in the sweep rate).
                let expected = chirp_frequency_hz(0.2, 3.0, 60.0, sweep, mid);
                assert!(
                    (measured - expected).abs() < 0.01 * expected,
                    "{sweep:?} at {t} s: {measured} vs {expected}"
                );
            }
        }
        assert!(
            (chirp_frequency_hz(0.1, 3.0, 100.0, Sweep::Logarithmic, 50.0) - 0.3f64.sqrt()).abs()
                < 1e-12
        );
    }

    #[test]
    fn noise_has_the_rms_and_band_asked_for_and_is_seeded() {
        let fs = 500.0;
        let n = 300_000;
        let x = band_limited_noise(n, fs, 0.02, 0.5, 5.0, 9).unwrap();
        let rms = (x.iter().map(|v| v * v).sum::<f64>() / n as f64).sqrt();
        assert!((rms - 0.02).abs() < 1e-12);
        let (f, p) = welch_psd(&x, fs, 8192).unwrap();
        let total: f64 = p.iter().sum();
        let inside: f64 = f
            .iter()
            .zip(&p)
            .filter(|(f, _)| **f >= 0.4 && **f <= 5.1)
            .map(|(_, p)| p)
            .sum();
        assert!(
            inside / total > 0.995,
            "in-band fraction {}",
            inside / total
        );
        // Flat inside the band: compare the two halves.
        let band = |a: f64, b: f64| {
            f.iter()
                .zip(&p)
                .filter(|(f, _)| **f >= a && **f < b)
                .map(|(_, p)| p)
                .sum::<f64>()
                / f.iter().filter(|f| **f >= a && **f < b).count() as f64
        };
        let ratio = band(1.0, 2.5) / band(3.0, 4.5);
        assert!((ratio - 1.0).abs() < 0.15, "flatness {ratio}");
        // Gaussian: kurtosis ≈ 3.
        let k = x.iter().map(|v| (v / rms).powi(4)).sum::<f64>() / n as f64;
        assert!((k - 3.0).abs() < 0.15, "kurtosis {k}");
        assert_eq!(x, band_limited_noise(n, fs, 0.02, 0.5, 5.0, 9).unwrap());
        assert_ne!(x, band_limited_noise(n, fs, 0.02, 0.5, 5.0, 10).unwrap());
    }

    #[test]
    fn parameters_beyond_nyquist_are_refused() {
        let w = Waveform::Sine(Tone {
            amplitude: 1.0,
            frequency_hz: 300.0,
            phase_rad: 0.0,
        });
        assert!(w.generate(500.0, 10).is_err());
        let w = Waveform::Noise {
            rms: 1.0,
            low_hz: 3.0,
            high_hz: 1.0,
            seed: 0,
        };
        assert!(w.validate(500.0).is_err());
    }
}
