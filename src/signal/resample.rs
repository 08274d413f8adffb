//! Resampling onto a uniform grid with a not-a-knot cubic spline (C², exact for cubics,
//! fourth-order accurate, works on unevenly spaced input), plus linear interpolation for gap
//! bridging.

use super::data::Signal;
use super::error::ProcessError;

/// Slopes of the not-a-knot cubic spline through `(x, y)` at every knot.
///
/// `x` must be strictly increasing with the same length as `y` (≥ 2). Two points give the
/// straight line, three the parabola.
pub fn spline_slopes(x: &[f64], y: &[f64]) -> Result<Vec<f64>, ProcessError> {
    let n = x.len();
    if n != y.len() {
        return Err(ProcessError::new("spline: x and y differ in length"));
    }
    if n < 2 {
        return Err(ProcessError::new("spline: needs at least 2 samples"));
    }
    let dx: Vec<f64> = x.windows(2).map(|w| w[1] - w[0]).collect();
    if dx.iter().any(|d| d.is_nan() || *d <= 0.0) {
        return Err(ProcessError::new("spline: times must strictly increase"));
    }
    let slope: Vec<f64> = y
        .windows(2)
        .zip(&dx)
        .map(|(w, d)| (w[1] - w[0]) / d)
        .collect();
    if n == 2 {
        return Ok(vec![slope[0]; 2]);
    }
    if n == 3 {
        // The parabola through three points.
        let c = (slope[1] - slope[0]) / (dx[0] + dx[1]);
        return Ok(vec![
            slope[0] - c * dx[0],
            slope[0] + c * dx[0],
            slope[1] + c * dx[1],
        ]);
    }
    // Tridiagonal system for the slopes: sub[i]·m[i−1] + diag[i]·m[i] + sup[i]·m[i+1] = r[i].
    let mut sub = vec![0.0; n];
    let mut diag = vec![0.0; n];
    let mut sup = vec![0.0; n];
    let mut r = vec![0.0; n];
    for i in 1..n - 1 {
        sub[i] = dx[i];
        diag[i] = 2.0 * (dx[i - 1] + dx[i]);
        sup[i] = dx[i - 1];
        r[i] = 3.0 * (dx[i] * slope[i - 1] + dx[i - 1] * slope[i]);
    }
    // Not-a-knot: the third derivative is continuous at the second and last-but-one knots.
    let d0 = dx[0] + dx[1];
    diag[0] = dx[1];
    sup[0] = d0;
    r[0] = ((dx[0] + 2.0 * d0) * dx[1] * slope[0] + dx[0] * dx[0] * slope[1]) / d0;
    let (h1, h2) = (dx[n - 2], dx[n - 3]);
    let d1 = h1 + h2;
    diag[n - 1] = h2;
    sub[n - 1] = d1;
    r[n - 1] = (h1 * h1 * slope[n - 3] + (2.0 * d1 + h1) * h2 * slope[n - 2]) / d1;
    // Thomas algorithm (forward sweep, back substitution).
    for i in 1..n {
        let w = sub[i] / diag[i - 1];
        diag[i] -= w * sup[i - 1];
        r[i] -= w * r[i - 1];
    }
    let mut m = vec![0.0; n];
    m[n - 1] = r[n - 1] / diag[n - 1];
    for i in (0..n - 1).rev() {
        m[i] = (r[i] - sup[i] * m[i + 1]) / diag[i];
    }
    if m.iter().any(|v| !v.is_finite()) {
        return Err(ProcessError::new(
            "spline: singular system (degenerate time axis)",
        ));
    }
    Ok(m)
}

/// Evaluates the cubic Hermite interpolant with knots `(x, y)` and slopes `m` at the
/// increasing query times `t` (clamped to the knot range), appending to `out`.
pub fn eval_hermite_sorted(x: &[f64], y: &[f64], m: &[f64], t: &[f64], out: &mut Vec<f64>) {
    let n = x.len();
    let mut i = 0;
    for &tq in t {
        let tq = tq.clamp(x[0], x[n - 1]);
        while i + 2 < n && x[i + 1] < tq {
            i += 1;
        }
        let h = x[i + 1] - x[i];
        let s = (tq - x[i]) / h;
        let s2 = s * s;
        let s3 = s2 * s;
        let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
        let h10 = s3 - 2.0 * s2 + s;
        let h01 = -2.0 * s3 + 3.0 * s2;
        let h11 = s3 - s2;
        out.push(h00 * y[i] + h10 * h * m[i] + h01 * y[i + 1] + h11 * h * m[i + 1]);
    }
}

/// Linear interpolation of `(x, y)` at the increasing query times `t` (clamped).
pub fn interp_linear_sorted(x: &[f64], y: &[f64], t: &[f64], out: &mut Vec<f64>) {
    let n = x.len();
    if n == 1 {
        out.extend(t.iter().map(|_| y[0]));
        return;
    }
    let mut i = 0;
    for &tq in t {
        let tq = tq.clamp(x[0], x[n - 1]);
        while i + 2 < n && x[i + 1] < tq {
            i += 1;
        }
        let s = (tq - x[i]) / (x[i + 1] - x[i]);
        out.push(y[i] + s * (y[i + 1] - y[i]));
    }
}

/// Most samples a signal may have: a little over 24 h at the default 500 Hz control rate
/// (43.2 M), 400 MB per channel. Longer grids are refused before they are allocated, so an
/// absurd time axis (a CSV in the wrong unit, `time_scale` by 1e9, a resampling rate of
/// 1 THz) is an error instead of an aborted process.
pub const MAX_SAMPLES: usize = 50_000_000;

/// Refuses a grid of `intervals + 1` samples (`intervals` as computed, before rounding to
/// an integer) when it would exceed [`MAX_SAMPLES`] or is not a number; `what` describes
/// the grid for the message.
pub fn check_grid_len(
    intervals: f64,
    what: impl FnOnce() -> String,
) -> Result<usize, ProcessError> {
    if intervals >= 0.0 && intervals < MAX_SAMPLES as f64 {
        Ok(intervals as usize + 1)
    } else {
        Err(ProcessError::new(format!(
            "{} needs {:.0} samples; at most {MAX_SAMPLES} are allowed",
            what(),
            intervals + 1.0
        )))
    }
}

/// Number of samples of the uniform grid `0, 1/rate, …` covering `[0, duration_s]`.
pub fn grid_len(duration_s: f64, rate_hz: f64) -> Result<usize, ProcessError> {
    // The small tolerance keeps the last sample when duration·rate is an integer.
    check_grid_len((duration_s * rate_hz + 1e-7).floor(), || {
        format!("a grid of {duration_s} s at {rate_hz} Hz")
    })
}

/// The uniform grid `0, 1/rate, …` covering `[0, duration_s]` (at most [`MAX_SAMPLES`]).
pub fn uniform_grid(duration_s: f64, rate_hz: f64) -> Result<Vec<f64>, ProcessError> {
    let n = grid_len(duration_s, rate_hz)?;
    Ok((0..n).map(|k| k as f64 / rate_hz).collect())
}

/// Resamples every channel of `signal` onto the uniform grid at `rate_hz` starting at the
/// first sample's time.
pub fn resample(signal: &Signal, rate_hz: f64) -> Result<Signal, ProcessError> {
    if !(rate_hz.is_finite() && rate_hz > 0.0) {
        return Err(ProcessError::new(format!(
            "rate {rate_hz} Hz is not positive"
        )));
    }
    if signal.len() < 2 {
        return Err(ProcessError::new("needs at least 2 samples to resample"));
    }
    let t0 = signal.time_s[0];
    let grid = uniform_grid(signal.duration_s(), rate_hz)?;
    let query: Vec<f64> = grid.iter().map(|t| t + t0).collect();
    let mut out = Signal {
        time_s: grid,
        channels: Default::default(),
    };
    for d in signal.driven().collect::<Vec<_>>() {
        let y = signal.channel(d).unwrap_or(&[]);
        let m = spline_slopes(&signal.time_s, y)?;
        let mut v = Vec::with_capacity(query.len());
        eval_hermite_sorted(&signal.time_s, y, &m, &query, &mut v);
        out.set_channel(d, v)?;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::signal::dof::Dof;

    #[test]
    fn spline_is_exact_for_cubics_on_uneven_knots() {
        let x: Vec<f64> = (0..30)
            .map(|i| i as f64 * 0.1 + 0.03 * (i as f64).sin())
            .collect();
        let f = |t: f64| 0.5 * t * t * t - t * t + 2.0 * t - 1.0;
        let y: Vec<f64> = x.iter().map(|&t| f(t)).collect();
        let m = spline_slopes(&x, &y).unwrap();
        let q: Vec<f64> = (0..500)
            .map(|i| x[0] + i as f64 * (x[29] - x[0]) / 499.0)
            .collect();
        let mut out = Vec::new();
        eval_hermite_sorted(&x, &y, &m, &q, &mut out);
        for (t, v) in q.iter().zip(&out) {
            assert!((v - f(*t)).abs() < 1e-10, "at {t}: {v} vs {}", f(*t));
        }
    }

    #[test]
    fn resampling_preserves_a_band_limited_sine() {
        let fs_in = 200.0;
        let f0 = 3.0;
        let mut s = Signal::uniform(fs_in, 2001);
        let y: Vec<f64> = s
            .time_s
            .iter()
            .map(|t| (std::f64::consts::TAU * f0 * t).sin())
            .collect();
        s.set_channel(Dof::Roll, y).unwrap();
        let r = resample(&s, 500.0).unwrap();
        assert_eq!(r.len(), 5001);
        assert!((r.time_s[5000] - 10.0).abs() < 1e-12);
        let roll = r.channel(Dof::Roll).unwrap();
        for (t, v) in r.time_s.iter().zip(roll) {
            let e = (std::f64::consts::TAU * f0 * t).sin();
            assert!((v - e).abs() < 2e-6, "at {t}: {v} vs {e}");
        }
    }

    #[test]
    fn linear_interpolation_bridges_between_points() {
        let mut out = Vec::new();
        interp_linear_sorted(
            &[0.0, 1.0, 3.0],
            &[0.0, 2.0, 0.0],
            &[0.5, 2.0, 3.0],
            &mut out,
        );
        assert_eq!(out, vec![1.0, 1.0, 0.0]);
    }
}
