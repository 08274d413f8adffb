//! The numbers: boom figures (the paper's RMS, standard deviation, RMSE and correlation),
//! platform tracking, loop timing and drops. Statistics come from [`crate::metrics`].

use crate::metrics::{self, MetricsError};
use crate::record::message::metadata;
use crate::record::reader::{Recording, TickRow};

use super::series::{DOFS, RollSpectrum, WindowSeries};
use super::types::{
    Agreement, BoomFigures, DofTracking, DropFigures, QuantityFigures, SeriesStats,
    SpectrumFigures, TimingFigures, TrackingFigures,
};

/// Longest tracking delay searched for by cross-correlation, s. The platform lags its command
/// by a few ticks; a wider search could lock onto the next period of a fast excitation.
pub const MAX_LAG_S: f64 = 0.1;

/// Commanded motion with a smaller standard deviation (mm or deg) has no meaningful lag.
const MIN_LAG_STD: f64 = 1e-6;

/// Statistics of the finite samples of `x`.
pub fn series_stats(x: &[f64]) -> SeriesStats {
    let v: Vec<f64> = x.iter().copied().filter(|v| v.is_finite()).collect();
    SeriesStats {
        samples: v.len(),
        rms: metrics::rms(&v),
        std_dev: metrics::std_dev(&v),
        mean: metrics::mean(&v),
        peak: metrics::peak(&v),
    }
}

/// Prediction vs measurement over the ticks where both are finite; `None` without such a pair.
pub fn agreement(predicted: &[f64], measured: &[f64]) -> Option<Agreement> {
    let (p, m): (Vec<f64>, Vec<f64>) = predicted
        .iter()
        .zip(measured)
        .filter(|(p, m)| p.is_finite() && m.is_finite())
        .map(|(p, m)| (*p, *m))
        .unzip();
    let defined = |r: Result<f64, MetricsError>| r.ok();
    Some(Agreement {
        samples: p.len(),
        rmse: metrics::rmse(&p, &m).ok()?,
        max_error: metrics::max_abs_error(&p, &m).ok()?,
        correlation: defined(metrics::pearson(&p, &m)),
        r_squared: defined(metrics::r_squared(&p, &m)),
    })
}

fn quantity(unit: &'static str, measured: &[f64], predicted: &[f64]) -> QuantityFigures {
    QuantityFigures {
        unit,
        measured: series_stats(measured),
        predicted: series_stats(predicted),
        agreement: agreement(predicted, measured),
    }
}

/// The boom figures of a window.
pub fn boom(series: &WindowSeries, spectrum: Option<&RollSpectrum>) -> BoomFigures {
    BoomFigures {
        roll: quantity("deg", &series.roll_measured_deg, &series.roll_predicted_deg),
        displacement: quantity("mm", &series.disp_measured_mm, &series.disp_predicted_mm),
        roll_spectrum: spectrum.map(|s| SpectrumFigures {
            segment_len: s.segment_len,
            resolution_hz: series.rate_hz / s.segment_len as f64,
            measured_peak_hz: s.peak_hz(&s.measured),
            predicted_peak_hz: s.peak_hz(&s.predicted),
        }),
    }
}

/// Delay of `measured` behind `commanded`, in ticks, searched within ±`max_lag`: the shift
/// that minimises the mean squared difference of the mean-removed series over their overlap
/// (the platform should reproduce its command, so the best shift leaves the least error; unlike
/// a correlation peak, this does not lean towards long lags as the overlap shrinks). `None`
/// when the commanded motion is nearly constant or the best shift is at the edge of the search.
pub fn lag_ticks(commanded: &[f64], measured: &[f64], max_lag: usize) -> Option<i64> {
    let mean_std = |x: &[f64], other: &[f64]| {
        let v: Vec<f64> = x
            .iter()
            .zip(other)
            .filter(|(a, b)| a.is_finite() && b.is_finite())
            .map(|(a, _)| *a)
            .collect();
        metrics::mean(&v).zip(metrics::std_dev(&v))
    };
    let (mc, sc) = mean_std(commanded, measured)?;
    let (mm, sm) = mean_std(measured, commanded)?;
    if sc < MIN_LAG_STD || sm < MIN_LAG_STD {
        return None;
    }
    let n = commanded.len().min(measured.len());
    let max_lag = max_lag.min(n / 2) as i64;
    if max_lag < 1 {
        return None;
    }
    let msd = |lag: i64| {
        let (mut sum, mut count) = (0.0, 0usize);
        let from = (-lag).max(0) as usize;
        let to = (n as i64 - lag.max(0)) as usize;
        for k in from..to {
            let (c, m) = (commanded[k], measured[(k as i64 + lag) as usize]);
            if c.is_finite() && m.is_finite() {
                let d = (m - mm) - (c - mc);
                sum += d * d;
                count += 1;
            }
        }
        (count > 0).then(|| sum / count as f64)
    };
    let mut best: Option<(i64, f64)> = None;
    for lag in -max_lag..=max_lag {
        if let Some(e) = msd(lag)
            && best.is_none_or(|(_, b)| e < b)
        {
            best = Some((lag, e));
        }
    }
    let (lag, _) = best?;
    (lag.abs() < max_lag).then_some(lag)
}

/// Tracking of the measured pose behind the commanded one over a window.
pub fn tracking(series: &WindowSeries) -> TrackingFigures {
    let ok: Vec<bool> = series.measured[0].iter().map(|v| v.is_finite()).collect();
    let samples = ok.iter().filter(|&&o| o).count();
    let max_lag = (MAX_LAG_S * series.rate_hz).round().max(0.0) as usize;
    let tick_ms = if series.rate_hz > 0.0 {
        1000.0 / series.rate_hz
    } else {
        f64::NAN
    };
    let dofs = DOFS
        .iter()
        .enumerate()
        .map(|(i, (dof, unit, _))| {
            let (cmd, meas) = (&series.commanded[i], &series.measured[i]);
            let err: Vec<f64> = cmd
                .iter()
                .zip(meas)
                .filter(|(c, m)| c.is_finite() && m.is_finite())
                .map(|(c, m)| m - c)
                .collect();
            DofTracking {
                dof,
                unit,
                commanded_rms: series_stats(cmd).rms,
                rms_error: metrics::rms(&err),
                max_error: metrics::peak(&err),
                lag_ms: lag_ticks(cmd, meas, max_lag)
                    .map(|l| l as f64 * tick_ms)
                    .filter(|l| l.is_finite()),
            }
        })
        .collect();
    TrackingFigures {
        samples,
        fk_failed: series.len() - samples,
        dofs,
    }
}

/// Nearest-rank percentile `q` (0 < q ≤ 1) of sorted values.
fn percentile<T: Copy>(sorted: &[T], q: f64) -> Option<T> {
    let n = sorted.len();
    let rank = ((q * n as f64).ceil() as usize).clamp(1, n.max(1));
    sorted.get(rank - 1).copied()
}

/// Loop timing over every recorded tick; `None` without ticks.
pub fn timing(ticks: &[TickRow]) -> Option<TimingFigures> {
    let (first, last) = (ticks.first()?, ticks.last()?);
    let mut late: Vec<i64> = ticks.iter().map(|t| t.timing.lateness_ns).collect();
    let mut compute: Vec<u64> = ticks.iter().map(|t| t.timing.compute_ns).collect();
    late.sort_unstable();
    compute.sort_unstable();
    let us_i = |v: Option<i64>| v.unwrap_or(0) as f64 * 1e-3;
    let us_u = |v: Option<u64>| v.unwrap_or(0) as f64 * 1e-3;
    Some(TimingFigures {
        ticks: ticks.len(),
        lateness_p50_us: us_i(percentile(&late, 0.50)),
        lateness_p99_us: us_i(percentile(&late, 0.99)),
        lateness_max_us: us_i(late.last().copied()),
        compute_p50_us: us_u(percentile(&compute, 0.50)),
        compute_p99_us: us_u(percentile(&compute, 0.99)),
        compute_max_us: us_u(compute.last().copied()),
        overruns: last.timing.overruns.saturating_sub(first.timing.overruns),
        overruns_since_start: last.timing.overruns,
    })
}

/// Queue drops (from `/recorder/drops` and the `run_summary`) and missing ticks.
pub fn drops(rec: &Recording) -> DropFigures {
    let counts = rec.drops.iter().map(|d| d.msg.queue_drops);
    let first = counts.clone().next().unwrap_or(0);
    let recorded_last = counts.max().unwrap_or(0);
    let summary = rec
        .metadata
        .get(metadata::RUN_SUMMARY)
        .and_then(|m| m.get("recorder.queue_drops"))
        .and_then(|v| v.trim().parse::<u64>().ok());
    let total = summary.unwrap_or(recorded_last).max(recorded_last);
    let (mut missing_ticks, mut gaps) = (0, 0);
    for w in rec.ticks.windows(2) {
        let step = w[1].cycle().saturating_sub(w[0].cycle());
        if step > 1 {
            missing_ticks += step - 1;
            gaps += 1;
        }
    }
    DropFigures {
        queue_drops: total.saturating_sub(first),
        queue_drops_total: total,
        missing_ticks,
        gaps,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn invalid_samples_are_left_out_of_stats_and_pairs() {
        let nan = f64::NAN;
        let s = series_stats(&[3.0, nan, -4.0]);
        assert_eq!(s.samples, 2);
        assert_eq!(s.rms, Some((12.5f64).sqrt()));
        assert_eq!(s.peak, Some(4.0));
        assert_eq!(s.mean, Some(-0.5));
        let a = agreement(&[1.0, 2.0, 3.0, 9.0], &[1.0, nan, 4.0, 10.0]).unwrap();
        assert_eq!(a.samples, 3);
        assert_eq!(a.max_error, 1.0);
        assert!((a.rmse - (2.0f64 / 3.0).sqrt()).abs() < 1e-15);
        assert!(a.correlation.unwrap() > 0.99);
        // Constant prediction: no correlation, but RMSE still.
        let flat = agreement(&[1.0, 1.0, 1.0], &[0.0, 1.0, 2.0]).unwrap();
        assert_eq!(flat.correlation, None);
        assert!((flat.rmse - (2.0f64 / 3.0).sqrt()).abs() < 1e-15);
        assert_eq!(agreement(&[nan], &[1.0]), None);
        assert_eq!(series_stats(&[nan]).rms, None);
    }

    #[test]
    fn lag_is_found_within_the_search_and_refused_at_its_edge() {
        let n = 2000;
        let x = |k: i64| (k as f64 * 0.05).sin() + 0.3 * (k as f64 * 0.011).cos();
        let commanded: Vec<f64> = (0..n).map(x).collect();
        let measured: Vec<f64> = (0..n).map(|k| x(k - 7) + 0.01).collect();
        assert_eq!(lag_ticks(&commanded, &measured, 20), Some(7));
        // A measurement ahead of its command is reported as a negative lag.
        assert_eq!(lag_ticks(&measured, &commanded, 20), Some(-7));
        // Outside the search: the best shift is at the edge, so no lag.
        assert_eq!(lag_ticks(&commanded, &measured, 5), None);
        // FK gaps are skipped.
        let mut gappy = measured.clone();
        for v in gappy.iter_mut().step_by(13) {
            *v = f64::NAN;
        }
        assert_eq!(lag_ticks(&commanded, &gappy, 20), Some(7));
        assert_eq!(lag_ticks(&[1.0; 100], &measured[..100], 20), None);
    }

    #[test]
    fn percentiles_are_nearest_rank() {
        let v: Vec<i64> = (1..=10).collect();
        assert_eq!(percentile(&v, 0.5), Some(5));
        assert_eq!(percentile(&v, 0.99), Some(10));
        assert_eq!(percentile(&v, 0.01), Some(1));
        assert_eq!(percentile(&[42u64], 0.5), Some(42));
        assert_eq!(percentile::<u64>(&[], 0.5), None);
    }
}
