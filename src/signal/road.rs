//! ISO 8608 two-track road synthesis and its drive through the sprayer vehicle model
//! (suspension-model notes §10.2–10.4).
//!
//! * Displacement PSD G_d(n) = G_d(n0)·(n/n0)^−2, n0 = 0.1 cycles/m, class A–H.
//! * Left/right coherence of an isotropic surface, exact for w = 2:
//!   γ(n) = 2πnB·K₁(2πnB).
//! * Half-sum z_m and half-difference z_d are uncorrelated with PSDs G_d(1 ± γ)/2; each is a
//!   sum of harmonics n_k = k/L_p with amplitude √(2·G·Δn) and independent seeded uniform
//!   phases; z_L = z_m + z_d, z_R = z_m − z_d.
//! * Tyre enveloping sinc(n·L_c) and the wheelbase filter ½(1 + e^(−i2πnW_b)) per harmonic.
//! * Vehicle response: exact periodic steady state, one 2×2 complex solve per harmonic; the
//!   time series is one inverse FFT. The profile period is the next power-of-two number of
//!   samples at or above the record, so the record is the first part of one period.
//! * Body heave and roll faded in with the 5 s quintic, then the exact mount kinematics.

use nalgebra::Complex;

use super::error::ProcessError;
use super::fft::fft_in_place;
use super::rng::Rng;
use crate::physics::vehicle::SprayerVehicle;

/// Reference wavenumber n0 of ISO 8608, cycles/m.
pub const REFERENCE_WAVENUMBER_PER_M: f64 = 0.1;

/// Default upper end of the synthesised band, cycles/m (ISO 8608 classification band).
pub const DEFAULT_MAX_WAVENUMBER_PER_M: f64 = 2.83;

/// Default fade-in of the body motion, s.
pub const DEFAULT_FADE_IN_S: f64 = 5.0;

/// ISO 8608 road class.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RoadClass {
    /// Very good.
    A,
    /// Good.
    B,
    /// Average.
    C,
    /// Poor.
    D,
    /// Very poor.
    E,
    /// F.
    F,
    /// G.
    G,
    /// H.
    H,
}

impl RoadClass {
    /// Parses a class letter `A`..`H` (upper or lower case).
    pub fn from_letter(s: &str) -> Option<Self> {
        Some(match s.to_ascii_uppercase().as_str() {
            "A" => Self::A,
            "B" => Self::B,
            "C" => Self::C,
            "D" => Self::D,
            "E" => Self::E,
            "F" => Self::F,
            "G" => Self::G,
            "H" => Self::H,
            _ => return None,
        })
    }

    /// G_d(n0), the class's geometric-mean displacement PSD at n0, m³ (16·10⁻⁶ for A, ×4 per
    /// class).
    pub fn psd_at_reference_m3(self) -> f64 {
        16e-6 * 4f64.powi(self as i32)
    }
}

/// Displacement PSD of class `class` at wavenumber `n`, m³.
pub fn displacement_psd_m3(class: RoadClass, n_per_m: f64) -> f64 {
    let r = n_per_m / REFERENCE_WAVENUMBER_PER_M;
    class.psd_at_reference_m3() / (r * r)
}

/// Modified Bessel function of the first kind I₁(x), |x| ≤ 3.75 (Abramowitz & Stegun 9.8.3).
fn bessel_i1_small(x: f64) -> f64 {
    let t = (x / 3.75).powi(2);
    x * (0.5
        + t * (0.878_905_94
            + t * (0.514_988_69
                + t * (0.150_849_34 + t * (0.026_587_33 + t * (0.003_015_32 + t * 0.000_324_11))))))
}

/// Modified Bessel function of the second kind K₁(x), x > 0 (Abramowitz & Stegun 9.8.7 and
/// 9.8.8; relative error below 3·10⁻⁷).
pub fn bessel_k1(x: f64) -> f64 {
    if x <= 2.0 {
        let t = (x / 2.0).powi(2);
        let poly = 1.0
            + t * (0.154_431_44
                + t * (-0.672_785_79
                    + t * (-0.181_568_97
                        + t * (-0.019_194_02 + t * (-0.001_104_04 + t * (-0.000_046_86))))));
        (x * (x / 2.0).ln() * bessel_i1_small(x) + poly) / x
    } else {
        let t = 2.0 / x;
        let poly = 1.253_314_14
            + t * (0.234_986_19
                + t * (-0.036_556_20
                    + t * (0.015_042_68
                        + t * (-0.007_803_53 + t * (0.003_256_14 + t * (-0.000_682_45))))));
        poly * (-x).exp() / x.sqrt()
    }
}

/// Coherence between two wheel tracks `track_m` apart at wavenumber `n`:
/// γ = 2πnB·K₁(2πnB) (1 at n → 0).
pub fn coherence(n_per_m: f64, track_m: f64) -> f64 {
    let x = std::f64::consts::TAU * n_per_m * track_m;
    if x < 1e-9 { 1.0 } else { x * bessel_k1(x) }
}

/// One harmonic of the two-track profile: z(x) = A·cos(2πnx + φ) for the half-sum and the
/// half-difference.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Harmonic {
    /// Wavenumber n, cycles/m.
    pub wavenumber_per_m: f64,
    /// Half-sum amplitude, m.
    pub mean_amplitude_m: f64,
    /// Half-sum phase, rad.
    pub mean_phase_rad: f64,
    /// Half-difference amplitude, m.
    pub diff_amplitude_m: f64,
    /// Half-difference phase, rad.
    pub diff_phase_rad: f64,
}

impl Harmonic {
    /// Complex amplitudes (left, right) of this harmonic: z = Re(Z·e^(i2πnx)).
    pub fn complex_amplitudes(&self) -> (Complex<f64>, Complex<f64>) {
        let m = Complex::from_polar(self.mean_amplitude_m, self.mean_phase_rad);
        let d = Complex::from_polar(self.diff_amplitude_m, self.diff_phase_rad);
        (m + d, m - d)
    }
}

/// A periodic two-track road profile as a sum of harmonics.
#[derive(Debug, Clone, PartialEq)]
pub struct TwoTrackProfile {
    /// Period L_p, m.
    pub length_m: f64,
    /// Track spacing B, m.
    pub track_m: f64,
    /// Harmonics n_k = k / L_p inside the band.
    pub harmonics: Vec<Harmonic>,
}

impl TwoTrackProfile {
    /// Synthesises the profile of `class` with period `length_m` over the wavenumber band
    /// `[min, max]` (harmonics k/L_p inside it), phases fixed by `seed`.
    pub fn synthesize(
        class: RoadClass,
        length_m: f64,
        track_m: f64,
        min_wavenumber_per_m: f64,
        max_wavenumber_per_m: f64,
        seed: u64,
    ) -> Result<Self, ProcessError> {
        if !(length_m > 0.0 && length_m.is_finite()) {
            return Err(ProcessError::new(format!(
                "profile length {length_m} m is not positive"
            )));
        }
        if !(min_wavenumber_per_m > 0.0 && max_wavenumber_per_m > min_wavenumber_per_m) {
            return Err(ProcessError::new(format!(
                "wavenumber band [{min_wavenumber_per_m}, {max_wavenumber_per_m}] cycles/m is empty"
            )));
        }
        let dn = 1.0 / length_m;
        let k_lo = (min_wavenumber_per_m * length_m - 1e-9).ceil().max(1.0) as u64;
        let k_hi = (max_wavenumber_per_m * length_m + 1e-9).floor() as u64;
        if k_hi < k_lo {
            return Err(ProcessError::new(format!(
                "no harmonic of a {length_m:.2} m profile falls in [{min_wavenumber_per_m}, {max_wavenumber_per_m}] cycles/m"
            )));
        }
        let mut rng = Rng::new(seed);
        let harmonics = (k_lo..=k_hi)
            .map(|k| {
                let n = k as f64 * dn;
                let g = displacement_psd_m3(class, n);
                let gamma = coherence(n, track_m);
                Harmonic {
                    wavenumber_per_m: n,
                    mean_amplitude_m: (g * (1.0 + gamma) * dn).sqrt(),
                    mean_phase_rad: rng.phase(),
                    diff_amplitude_m: (g * (1.0 - gamma).max(0.0) * dn).sqrt(),
                    diff_phase_rad: rng.phase(),
                }
            })
            .collect();
        Ok(Self {
            length_m,
            track_m,
            harmonics,
        })
    }

    /// Heights (left, right) at distance `x_m` along the track, m.
    pub fn heights_at(&self, x_m: f64) -> (f64, f64) {
        let (mut l, mut r) = (0.0, 0.0);
        for h in &self.harmonics {
            let arg = std::f64::consts::TAU * h.wavenumber_per_m * x_m;
            let m = h.mean_amplitude_m * (arg + h.mean_phase_rad).cos();
            let d = h.diff_amplitude_m * (arg + h.diff_phase_rad).cos();
            l += m + d;
            r += m - d;
        }
        (l, r)
    }
}

/// A drive over a synthetic ISO 8608 road.
#[derive(Debug, Clone, PartialEq)]
pub struct RoadDrive {
    /// Road class.
    pub class: RoadClass,
    /// Driving speed, m/s.
    pub speed_m_per_s: f64,
    /// Phase seed.
    pub seed: u64,
    /// Vehicle model (track, wheelbase, contact length and mount height come from it).
    pub vehicle: SprayerVehicle,
    /// Lower end of the band, cycles/m; `None` = the second harmonic of the profile period
    /// (k = 2, as in the notes).
    pub min_wavenumber_per_m: Option<f64>,
    /// Upper end of the band, cycles/m.
    pub max_wavenumber_per_m: f64,
    /// Quintic fade-in of the body motion, s.
    pub fade_in_s: f64,
}

impl RoadDrive {
    /// Class `class` at `speed_m_per_s` with the reference vehicle and default band and fade.
    pub fn new(class: RoadClass, speed_m_per_s: f64, seed: u64) -> Self {
        Self {
            class,
            speed_m_per_s,
            seed,
            vehicle: SprayerVehicle::REFERENCE,
            min_wavenumber_per_m: None,
            max_wavenumber_per_m: DEFAULT_MAX_WAVENUMBER_PER_M,
            fade_in_s: DEFAULT_FADE_IN_S,
        }
    }
}

/// Mount motion time series of a [`RoadDrive`], SI.
#[derive(Debug, Clone, PartialEq)]
pub struct MountSeries {
    /// Mount roll φ_v, rad.
    pub roll_rad: Vec<f64>,
    /// Mount lateral displacement y_v, m.
    pub sway_m: Vec<f64>,
    /// Mount vertical displacement z_v, m.
    pub heave_m: Vec<f64>,
}

fn quintic(tau: f64) -> f64 {
    let t = tau.clamp(0.0, 1.0);
    t * t * t * (10.0 + t * (-15.0 + 6.0 * t))
}

fn sinc(x: f64) -> f64 {
    if x.abs() < 1e-12 {
        1.0
    } else {
        (std::f64::consts::PI * x).sin() / (std::f64::consts::PI * x)
    }
}

/// Mount roll, sway and heave for `n` samples at `rate_hz` of a drive over `drive`'s road.
pub fn mount_motion(
    drive: &RoadDrive,
    rate_hz: f64,
    n: usize,
) -> Result<MountSeries, ProcessError> {
    drive.vehicle.validate().map_err(ProcessError::new)?;
    if !(drive.speed_m_per_s > 0.0 && drive.speed_m_per_s.is_finite()) {
        return Err(ProcessError::new(format!(
            "speed {} m/s must be positive",
            drive.speed_m_per_s
        )));
    }
    if drive.fade_in_s.is_nan() || drive.fade_in_s < 0.0 {
        return Err(ProcessError::new(format!(
            "fade_in_s = {} is negative",
            drive.fade_in_s
        )));
    }
    let len = n.max(2).next_power_of_two();
    let period_s = len as f64 / rate_hz;
    let length_m = drive.speed_m_per_s * period_s;
    let n_min = drive.min_wavenumber_per_m.unwrap_or(2.0 / length_m);
    let nyquist_n = 0.5 * rate_hz / drive.speed_m_per_s;
    let n_max = drive.max_wavenumber_per_m.min(nyquist_n * 0.999);
    let profile = TwoTrackProfile::synthesize(
        drive.class,
        length_m,
        drive.vehicle.track_m,
        n_min,
        n_max,
        drive.seed,
    )?;
    let v = &drive.vehicle;
    let mut heave = vec![Complex::new(0.0, 0.0); len];
    let mut roll = vec![Complex::new(0.0, 0.0); len];
    for h in &profile.harmonics {
        let n_k = h.wavenumber_per_m;
        // Bin index of this harmonic on the FFT grid (exact by construction).
        let k = (n_k * length_m).round() as usize;
        if k == 0 || k >= len / 2 {
            continue;
        }
        let filter = sinc(n_k * v.tyre_contact_length_m)
            * 0.5
            * (Complex::new(1.0, 0.0)
                + Complex::from_polar(1.0, -std::f64::consts::TAU * n_k * v.wheelbase_m));
        let (zl, zr) = h.complex_amplitudes();
        let omega = std::f64::consts::TAU * n_k * drive.speed_m_per_s;
        let body = v.response(omega, zl * filter, zr * filter);
        // Re(Z e^{iωt}) = (Z e^{iωt} + conj)/2.
        heave[k] = body.heave_m * 0.5;
        heave[len - k] = body.heave_m.conj() * 0.5;
        roll[k] = body.roll_rad * 0.5;
        roll[len - k] = body.roll_rad.conj() * 0.5;
    }
    fft_in_place(&mut heave, true).map_err(ProcessError::new)?;
    fft_in_place(&mut roll, true).map_err(ProcessError::new)?;
    let mut out = MountSeries {
        roll_rad: Vec::with_capacity(n),
        sway_m: Vec::with_capacity(n),
        heave_m: Vec::with_capacity(n),
    };
    for k in 0..n {
        let t = k as f64 / rate_hz;
        let w = if drive.fade_in_s > 0.0 {
            quintic(t / drive.fade_in_s)
        } else {
            1.0
        };
        let m = v.mount_motion(w * heave[k].re, w * roll[k].re);
        out.roll_rad.push(m.roll_rad);
        out.sway_m.push(m.sway_m);
        out.heave_m.push(m.heave_m);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn k1_matches_numerical_integration() {
        // K₁(x) = ∫₀^∞ e^(−x cosh t) cosh t dt, by the trapezoid rule (spectrally accurate here).
        for x in [0.05, 0.3, 1.0, 1.9, 2.1, 4.0, 8.0] {
            let h = 1e-3;
            let mut s = 0.0;
            let mut t: f64 = 0.0;
            loop {
                let v = (-x * t.cosh()).exp() * t.cosh();
                s += if t == 0.0 { 0.5 * v } else { v };
                if v < 1e-18 && t > 1.0 {
                    break;
                }
                t += h;
            }
            let k = s * h;
            assert!(
                (bessel_k1(x) - k).abs() < 3e-7 * k,
                "K1({x}) = {} vs {k}",
                bessel_k1(x)
            );
        }
    }

    #[test]
    fn coherence_at_two_metres_matches_the_table() {
        let table = [
            (0.02, 0.936),
            (0.05, 0.769),
            (0.1, 0.500),
            (0.2, 0.183),
            (0.3, 0.061),
            (0.5, 0.006),
        ];
        for (n, g) in table {
            let c = coherence(n, 2.0);
            assert!((c - g).abs() < 6e-4, "γ({n}) = {c} vs {g}");
        }
        assert_eq!(coherence(0.0, 2.0), 1.0);
    }

    #[test]
    fn class_levels_quadruple() {
        assert_eq!(RoadClass::A.psd_at_reference_m3(), 16e-6);
        assert!((RoadClass::D.psd_at_reference_m3() - 1024e-6).abs() < 1e-15);
        assert!((RoadClass::H.psd_at_reference_m3() - 262_144e-6).abs() < 1e-12);
        assert_eq!(RoadClass::from_letter("c"), Some(RoadClass::C));
        assert_eq!(RoadClass::from_letter("I"), None);
    }
}
