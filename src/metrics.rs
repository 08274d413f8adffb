//! Statistics for comparing predicted and measured boom motion.
//!
//! Two kinds:
//! * **batch** functions over slices (reports, offline runs): [`mean`], [`rms`], [`std_dev`],
//!   [`peak`], and for two series [`rmse`], [`max_abs_error`], [`pearson`], [`r_squared`];
//! * **streaming** accumulators for the live comparison in the daemon, allocation-free per
//!   update: [`RunningStats`] (one series), [`RunningComparison`] (prediction vs
//!   measurement) and [`WindowedRms`] (RMS over the last N samples, fixed-capacity ring).
//!
//! Conventions: the standard deviation is the population one (divide by N), as used for
//! the paper's RMS/σ comparisons. Nothing returns NaN: single-series statistics return
//! `None` for an empty series; two-series statistics return a [`MetricsError`] for empty or
//! mismatched series, and correlation and R² for a series with zero variance. Streaming
//! accumulators skip non-finite samples (so one bad sensor reading cannot poison the live
//! figures) and count them.

/// Why a two-series statistic cannot be computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum MetricsError {
    /// No samples.
    #[error("no samples")]
    Empty,
    /// The two series differ in length.
    #[error("series lengths differ: {left} vs {right}")]
    LengthMismatch {
        /// Length of the first series.
        left: usize,
        /// Length of the second series.
        right: usize,
    },
    /// A series is constant, so correlation or R² is undefined.
    #[error("the {which} series has zero variance")]
    ZeroVariance {
        /// `"predicted"`, `"measured"` or `"first"`/`"second"`.
        which: &'static str,
    },
    /// A window of zero capacity was asked for.
    #[error("window capacity must be at least 1")]
    ZeroCapacity,
}

/// Arithmetic mean; `None` when empty.
pub fn mean(x: &[f64]) -> Option<f64> {
    (!x.is_empty()).then(|| x.iter().sum::<f64>() / x.len() as f64)
}

/// Root mean square √(Σx²/N); `None` when empty.
pub fn rms(x: &[f64]) -> Option<f64> {
    (!x.is_empty()).then(|| (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt())
}

/// Population standard deviation √(Σ(x − x̄)²/N) (two-pass); `None` when empty.
pub fn std_dev(x: &[f64]) -> Option<f64> {
    let m = mean(x)?;
    Some((x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / x.len() as f64).sqrt())
}

/// Largest magnitude max |x|; `None` when empty.
pub fn peak(x: &[f64]) -> Option<f64> {
    x.iter().map(|v| v.abs()).reduce(f64::max)
}

fn check_pair(a: &[f64], b: &[f64]) -> Result<(), MetricsError> {
    if a.len() != b.len() {
        return Err(MetricsError::LengthMismatch {
            left: a.len(),
            right: b.len(),
        });
    }
    if a.is_empty() {
        return Err(MetricsError::Empty);
    }
    Ok(())
}

/// Root-mean-square error √(Σ(a − b)²/N).
pub fn rmse(a: &[f64], b: &[f64]) -> Result<f64, MetricsError> {
    check_pair(a, b)?;
    let ss: f64 = a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum();
    Ok((ss / a.len() as f64).sqrt())
}

/// Largest absolute difference max |a − b|.
pub fn max_abs_error(a: &[f64], b: &[f64]) -> Result<f64, MetricsError> {
    check_pair(a, b)?;
    Ok(a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max))
}

/// Pearson correlation coefficient of `a` and `b` (two-pass), in [−1, 1].
pub fn pearson(a: &[f64], b: &[f64]) -> Result<f64, MetricsError> {
    check_pair(a, b)?;
    let (ma, mb) = (mean(a).unwrap_or(0.0), mean(b).unwrap_or(0.0));
    let (mut saa, mut sbb, mut sab) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        let (dx, dy) = (x - ma, y - mb);
        saa += dx * dx;
        sbb += dy * dy;
        sab += dx * dy;
    }
    correlation_from_moments(saa, sbb, sab, "first", "second")
}

fn correlation_from_moments(
    saa: f64,
    sbb: f64,
    sab: f64,
    which_a: &'static str,
    which_b: &'static str,
) -> Result<f64, MetricsError> {
    if saa <= 0.0 {
        return Err(MetricsError::ZeroVariance { which: which_a });
    }
    if sbb <= 0.0 {
        return Err(MetricsError::ZeroVariance { which: which_b });
    }
    Ok((sab / (saa.sqrt() * sbb.sqrt())).clamp(-1.0, 1.0))
}

/// Coefficient of determination of a prediction, R² = 1 − Σ(m − p)² / Σ(m − m̄)².
///
/// 1 for a perfect prediction, 0 for predicting the measured mean, negative for worse.
pub fn r_squared(predicted: &[f64], measured: &[f64]) -> Result<f64, MetricsError> {
    check_pair(predicted, measured)?;
    let mm = mean(measured).unwrap_or(0.0);
    let ss_tot: f64 = measured.iter().map(|m| (m - mm) * (m - mm)).sum();
    if ss_tot <= 0.0 {
        return Err(MetricsError::ZeroVariance { which: "measured" });
    }
    let ss_res: f64 = predicted
        .iter()
        .zip(measured)
        .map(|(p, m)| (m - p) * (m - p))
        .sum();
    Ok(1.0 - ss_res / ss_tot)
}

/// Streaming mean, standard deviation (Welford), RMS and peak of one series.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RunningStats {
    count: u64,
    mean: f64,
    m2: f64,
    sum_sq: f64,
    peak: f64,
    rejected: u64,
}

impl RunningStats {
    /// An empty accumulator.
    pub const fn new() -> Self {
        Self {
            count: 0,
            mean: 0.0,
            m2: 0.0,
            sum_sq: 0.0,
            peak: 0.0,
            rejected: 0,
        }
    }

    /// Adds a sample; a non-finite one is counted in [`rejected`](Self::rejected) and skipped.
    #[inline]
    pub fn push(&mut self, x: f64) {
        if !x.is_finite() {
            self.rejected += 1;
            return;
        }
        self.count += 1;
        let d = x - self.mean;
        self.mean += d / self.count as f64;
        self.m2 += d * (x - self.mean);
        self.sum_sq += x * x;
        self.peak = self.peak.max(x.abs());
    }

    /// Samples accepted.
    pub fn count(&self) -> u64 {
        self.count
    }

    /// Non-finite samples skipped.
    pub fn rejected(&self) -> u64 {
        self.rejected
    }

    /// Mean; `None` when empty.
    pub fn mean(&self) -> Option<f64> {
        (self.count > 0).then_some(self.mean)
    }

    /// Population standard deviation; `None` when empty.
    pub fn std_dev(&self) -> Option<f64> {
        (self.count > 0).then(|| (self.m2.max(0.0) / self.count as f64).sqrt())
    }

    /// Root mean square; `None` when empty.
    pub fn rms(&self) -> Option<f64> {
        (self.count > 0).then(|| (self.sum_sq / self.count as f64).sqrt())
    }

    /// Largest magnitude; `None` when empty.
    pub fn peak(&self) -> Option<f64> {
        (self.count > 0).then_some(self.peak)
    }

    /// Clears all figures.
    pub fn reset(&mut self) {
        *self = Self::new();
    }
}

/// Streaming comparison of a prediction with a measurement: RMSE, max error, Pearson
/// correlation and R², plus the statistics of each series.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RunningComparison {
    predicted: RunningStats,
    measured: RunningStats,
    co_moment: f64,
    sum_sq_err: f64,
    max_abs_err: f64,
    rejected: u64,
}

impl RunningComparison {
    /// An empty accumulator.
    pub const fn new() -> Self {
        Self {
            predicted: RunningStats::new(),
            measured: RunningStats::new(),
            co_moment: 0.0,
            sum_sq_err: 0.0,
            max_abs_err: 0.0,
            rejected: 0,
        }
    }

    /// Adds one pair; if either value is non-finite the pair is counted and skipped.
    #[inline]
    pub fn push(&mut self, predicted: f64, measured: f64) {
        if !(predicted.is_finite() && measured.is_finite()) {
            self.rejected += 1;
            return;
        }
        // Co-moment update with the predicted mean before and the measured mean after.
        let dp = predicted - self.predicted.mean;
        self.predicted.push(predicted);
        self.measured.push(measured);
        self.co_moment += dp * (measured - self.measured.mean);
        let e = predicted - measured;
        self.sum_sq_err += e * e;
        self.max_abs_err = self.max_abs_err.max(e.abs());
    }

    /// Pairs accepted.
    pub fn count(&self) -> u64 {
        self.measured.count
    }

    /// Pairs skipped because a value was not finite.
    pub fn rejected(&self) -> u64 {
        self.rejected
    }

    /// Statistics of the predicted series.
    pub fn predicted(&self) -> &RunningStats {
        &self.predicted
    }

    /// Statistics of the measured series.
    pub fn measured(&self) -> &RunningStats {
        &self.measured
    }

    /// Root-mean-square error; `None` when empty.
    pub fn rmse(&self) -> Option<f64> {
        (self.count() > 0).then(|| (self.sum_sq_err / self.count() as f64).sqrt())
    }

    /// Largest absolute error; `None` when empty.
    pub fn max_abs_error(&self) -> Option<f64> {
        (self.count() > 0).then_some(self.max_abs_err)
    }

    /// Pearson correlation of prediction and measurement.
    pub fn correlation(&self) -> Result<f64, MetricsError> {
        if self.count() == 0 {
            return Err(MetricsError::Empty);
        }
        correlation_from_moments(
            self.predicted.m2,
            self.measured.m2,
            self.co_moment,
            "predicted",
            "measured",
        )
    }

    /// Coefficient of determination of the prediction, 1 − SS_res / SS_tot.
    pub fn r_squared(&self) -> Result<f64, MetricsError> {
        if self.count() == 0 {
            return Err(MetricsError::Empty);
        }
        if self.measured.m2 <= 0.0 {
            return Err(MetricsError::ZeroVariance { which: "measured" });
        }
        Ok(1.0 - self.sum_sq_err / self.measured.m2)
    }

    /// Clears all figures.
    pub fn reset(&mut self) {
        *self = Self::new();
    }
}

/// RMS over the most recent `capacity` samples, in a ring allocated once at construction.
///
/// The running sum of squares is updated by adding the new and subtracting the evicted
/// square; to keep round-off from building up, it is replaced at the end of every full lap of
/// the ring by a sum of additions only (the squares pushed during that lap, which are exactly
/// the window's contents). Feed it prediction − measurement for a windowed RMSE.
#[derive(Debug, Clone)]
pub struct WindowedRms {
    squares: Box<[f64]>,
    head: usize,
    len: usize,
    sum_sq: f64,
    lap_sum_sq: f64,
    rejected: u64,
}

impl WindowedRms {
    /// A window over the last `capacity` samples (at least 1).
    pub fn new(capacity: usize) -> Result<Self, MetricsError> {
        if capacity == 0 {
            return Err(MetricsError::ZeroCapacity);
        }
        Ok(Self {
            squares: vec![0.0; capacity].into_boxed_slice(),
            head: 0,
            len: 0,
            sum_sq: 0.0,
            lap_sum_sq: 0.0,
            rejected: 0,
        })
    }

    /// Adds a sample, evicting the oldest once full; non-finite samples are counted and skipped.
    #[inline]
    pub fn push(&mut self, x: f64) {
        if !x.is_finite() {
            self.rejected += 1;
            return;
        }
        let sq = x * x;
        let cap = self.squares.len();
        if self.len == cap {
            self.sum_sq -= self.squares[self.head];
        } else {
            self.len += 1;
        }
        self.squares[self.head] = sq;
        self.sum_sq += sq;
        self.lap_sum_sq += sq;
        self.head += 1;
        if self.head == cap {
            self.head = 0;
            // A full lap: the window holds exactly this lap's samples.
            self.sum_sq = self.lap_sum_sq;
            self.lap_sum_sq = 0.0;
        }
    }

    /// RMS of the samples in the window; `None` when empty.
    pub fn rms(&self) -> Option<f64> {
        (self.len > 0).then(|| (self.sum_sq.max(0.0) / self.len as f64).sqrt())
    }

    /// Samples currently in the window.
    pub fn len(&self) -> usize {
        self.len
    }

    /// True when no sample has been taken.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The window length.
    pub fn capacity(&self) -> usize {
        self.squares.len()
    }

    /// Non-finite samples skipped.
    pub fn rejected(&self) -> u64 {
        self.rejected
    }

    /// Empties the window (keeps its storage).
    pub fn clear(&mut self) {
        self.head = 0;
        self.len = 0;
        self.sum_sq = 0.0;
        self.lap_sum_sq = 0.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const X: [f64; 4] = [1.0, 2.0, 3.0, 4.0];

    #[test]
    fn batch_statistics_of_a_small_series() {
        assert_eq!(mean(&X), Some(2.5));
        assert_eq!(rms(&X), Some(7.5_f64.sqrt()));
        assert_eq!(std_dev(&X), Some(1.25_f64.sqrt()));
        assert_eq!(peak(&[1.0, -5.0, 3.0]), Some(5.0));
        assert_eq!(
            (mean(&[]), rms(&[]), std_dev(&[]), peak(&[])),
            (None, None, None, None)
        );
        assert_eq!(std_dev(&[3.0; 5]), Some(0.0));
    }

    #[test]
    fn two_series_statistics() {
        assert_eq!(
            rmse(&[1.0, 2.0, 3.0], &[1.0, 2.0, 5.0]),
            Ok((4.0_f64 / 3.0).sqrt())
        );
        assert_eq!(max_abs_error(&[1.0, 2.0, 3.0], &[1.5, 2.0, 1.0]), Ok(2.0));
        let y: Vec<f64> = X.iter().map(|v| 2.0 * v + 1.0).collect();
        assert!((pearson(&X, &y).unwrap() - 1.0).abs() < 1e-15);
        let neg: Vec<f64> = X.iter().map(|v| -v).collect();
        assert!((pearson(&X, &neg).unwrap() + 1.0).abs() < 1e-15);
        // [1,2,3,4] vs [1,3,2,4]: Σdxdy = 4, Σdx² = Σdy² = 5 → 0.8.
        assert!((pearson(&X, &[1.0, 3.0, 2.0, 4.0]).unwrap() - 0.8).abs() < 1e-15);
        assert_eq!(r_squared(&X, &X), Ok(1.0));
        assert_eq!(r_squared(&[2.5; 4], &X), Ok(0.0));
        // SS_res = 2, SS_tot = 5.
        assert!((r_squared(&[1.0, 3.0, 2.0, 4.0], &X).unwrap() - 0.6).abs() < 1e-15);
        assert_eq!(rmse(&[], &[]), Err(MetricsError::Empty));
        assert_eq!(
            rmse(&[1.0], &[1.0, 2.0]),
            Err(MetricsError::LengthMismatch { left: 1, right: 2 })
        );
        assert_eq!(
            pearson(&X, &[1.0; 4]),
            Err(MetricsError::ZeroVariance { which: "second" })
        );
        assert_eq!(
            r_squared(&X, &[1.0; 4]),
            Err(MetricsError::ZeroVariance { which: "measured" })
        );
    }

    #[test]
    fn running_stats_match_the_batch_functions() {
        let x: Vec<f64> = (0..1000)
            .map(|k| (k as f64 * 0.37).sin() * 3.0 + 0.5)
            .collect();
        let mut s = RunningStats::new();
        assert_eq!(
            (s.mean(), s.rms(), s.std_dev(), s.peak()),
            (None, None, None, None)
        );
        for &v in &x {
            s.push(v);
        }
        s.push(f64::NAN);
        assert_eq!((s.count(), s.rejected()), (1000, 1));
        assert!((s.mean().unwrap() - mean(&x).unwrap()).abs() < 1e-13);
        assert!((s.rms().unwrap() - rms(&x).unwrap()).abs() < 1e-13);
        assert!((s.std_dev().unwrap() - std_dev(&x).unwrap()).abs() < 1e-13);
        assert_eq!(s.peak(), peak(&x));
        s.reset();
        assert_eq!(s.count(), 0);
    }

    #[test]
    fn running_comparison_matches_the_batch_functions() {
        let m: Vec<f64> = (0..500).map(|k| (k as f64 * 0.05).sin()).collect();
        let p: Vec<f64> = m
            .iter()
            .enumerate()
            .map(|(k, v)| 0.9 * v + 0.05 * (k as f64 * 1.7).cos() + 0.01)
            .collect();
        let mut c = RunningComparison::new();
        assert_eq!(c.correlation(), Err(MetricsError::Empty));
        assert_eq!(c.rmse(), None);
        for (a, b) in p.iter().zip(&m) {
            c.push(*a, *b);
        }
        c.push(1.0, f64::INFINITY);
        assert_eq!((c.count(), c.rejected()), (500, 1));
        assert!((c.rmse().unwrap() - rmse(&p, &m).unwrap()).abs() < 1e-14);
        assert_eq!(c.max_abs_error(), max_abs_error(&p, &m).ok());
        assert!((c.correlation().unwrap() - pearson(&p, &m).unwrap()).abs() < 1e-13);
        assert!((c.r_squared().unwrap() - r_squared(&p, &m).unwrap()).abs() < 1e-12);
        assert!((c.measured().rms().unwrap() - rms(&m).unwrap()).abs() < 1e-14);
        let mut flat = RunningComparison::new();
        flat.push(1.0, 2.0);
        flat.push(3.0, 2.0);
        assert_eq!(
            flat.correlation(),
            Err(MetricsError::ZeroVariance { which: "measured" })
        );
        assert!(flat.r_squared().is_err());
    }

    #[test]
    fn windowed_rms_covers_the_last_samples_only() {
        assert_eq!(WindowedRms::new(0).unwrap_err(), MetricsError::ZeroCapacity);
        let mut w = WindowedRms::new(3).unwrap();
        assert_eq!(w.rms(), None);
        w.push(3.0);
        assert_eq!(w.rms(), Some(3.0));
        w.push(4.0);
        assert_eq!(w.rms(), Some(12.5_f64.sqrt()));
        w.push(f64::NAN);
        for v in [100.0, 1.0, 2.0, 2.0] {
            w.push(v);
        }
        // Window holds 1, 2, 2.
        assert!((w.rms().unwrap() - 3.0_f64.sqrt()).abs() < 1e-15);
        assert_eq!((w.len(), w.capacity(), w.rejected()), (3, 3, 1));
        w.clear();
        assert!(w.is_empty());
    }

    #[test]
    fn windowed_rms_does_not_drift_after_a_burst() {
        // A huge burst followed by small values: incremental subtraction alone would leave
        // round-off from 1e12-sized squares; the lap reset removes it.
        let cap = 100;
        let mut w = WindowedRms::new(cap).unwrap();
        for _ in 0..cap {
            w.push(1e6);
        }
        for k in 0..10 * cap {
            w.push(1e-3 * (1.0 + (k % 7) as f64));
        }
        let tail: Vec<f64> = (9 * cap..10 * cap)
            .map(|k| 1e-3 * (1.0 + (k % 7) as f64))
            .collect();
        let exact = rms(&tail).unwrap();
        assert!(
            (w.rms().unwrap() / exact - 1.0).abs() < 1e-12,
            "{:?} {exact}",
            w.rms()
        );
    }
}
