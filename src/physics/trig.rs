//! Sine and cosine for the model's small angles.
//!
//! Boom and support-frame roll stay well inside ±17° (0.3 rad). There, Taylor series of
//! degree 13 (sine) and 12 (cosine) are accurate to about one unit in the last place (the
//! first omitted terms are below 1e-19), and evaluating them in Estrin's scheme has a much
//! shorter dependency chain than `f64::sin_cos`. Each RK4 step evaluates the boom-roll trig
//! four times in sequence, so this latency is a large part of a model step
//! (benches/model.rs). Outside the range the standard library is used.

/// Largest |x| evaluated by the series, rad.
const SERIES_LIMIT_RAD: f64 = 0.3;

// Taylor coefficients (−1)^k / (2k+1)! and (−1)^k / (2k)!; const division rounds exactly once.
const S1: f64 = -1.0 / 6.0;
const S2: f64 = 1.0 / 120.0;
const S3: f64 = -1.0 / 5_040.0;
const S4: f64 = 1.0 / 362_880.0;
const S5: f64 = -1.0 / 39_916_800.0;
const S6: f64 = 1.0 / 6_227_020_800.0;

const C1: f64 = -1.0 / 2.0;
const C2: f64 = 1.0 / 24.0;
const C3: f64 = -1.0 / 720.0;
const C4: f64 = 1.0 / 40_320.0;
const C5: f64 = -1.0 / 3_628_800.0;
const C6: f64 = 1.0 / 479_001_600.0;

/// `(sin x, cos x)`; series evaluation for |x| ≤ 0.3 rad, the standard library beyond.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    // NaN also takes this branch and comes back as NaN.
    if x.abs() > SERIES_LIMIT_RAD || x.is_nan() {
        return x.sin_cos();
    }
    let x2 = x * x;
    let x4 = x2 * x2;
    let x8 = x4 * x4;
    // Estrin: pairs first, then pairs of pairs, so the chain is three levels deep.
    let s_tail = (S1 + x2 * S2) + x4 * (S3 + x2 * S4) + x8 * (S5 + x2 * S6);
    let c_tail = (C1 + x2 * C2) + x4 * (C3 + x2 * C4) + x8 * (C5 + x2 * C6);
    (x + x * x2 * s_tail, 1.0 + x2 * c_tail)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_the_standard_library_to_round_off() {
        let mut worst = 0.0_f64;
        let n = 200_000;
        for i in 0..=n {
            let x = -0.5 + f64::from(i) / f64::from(n);
            let (s, c) = sin_cos(x);
            let (s_ref, c_ref) = x.sin_cos();
            worst = worst.max((s - s_ref).abs()).max((c - c_ref).abs());
        }
        assert!(worst <= 2.3e-16, "worst error {worst:e}");
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        assert_eq!(sin_cos(3.0), 3.0_f64.sin_cos());
        assert!(sin_cos(f64::NAN).0.is_nan());
    }
}
