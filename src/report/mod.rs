//! Offline run reports from an MCAP recording: the source paper's figures, platform tracking,
//! loop timing, drops, run metadata and events, as a text table, JSON and plots.
//!
//! [`open`] reads a recording with [`record::reader::read`](crate::record::reader::read) and
//! [`analyse`]s it into an [`Analysis`]: the [`Report`] (serde data, what `report.json`
//! holds), the analysed window as columns ([`WindowSeries`]) and the boom-roll power spectrum
//! ([`RollSpectrum`]). [`Report::to_text`] renders the table `rigctl report` prints;
//! [`write_dir`] writes `report.json`, `report.txt` and the plots (PNG and SVG, [`plot`]);
//! [`compare`] sets two reports side by side with the percent change of every figure (the
//! paper's 0.704° → 0.6001° is −14.76 %).
//!
//! **Which ticks**: the boom and tracking figures cover the running part of the run, or the
//! release window of a release test (see [`window`] for the rule); loop timing, drops and
//! events cover the whole recording. Measured samples the tick marked invalid are left out of
//! the measured statistics and of the comparison; predicted statistics use every tick of the
//! window; RMSE, max error, correlation and R² use the ticks where both are valid. RMS is
//! about zero, the standard deviation about the mean (population, as in [`crate::metrics`]).
//!
//! A recording cut short by a killed daemon is reported as far as it goes, with a warning
//! first; a recording without a running part says so and still reports metadata, timing,
//! drops and events. Not real-time code: it allocates freely and runs in report tools.
//! Depends on `record`, `metrics` and `signal::fft`.

mod compare;
mod error;
mod figures;
mod meta;
mod output;
pub mod plot;
mod series;
mod text;
mod types;
pub mod window;

use std::path::Path;

use crate::record::reader::{self, Recording};

pub use compare::{
    ComparedFigure, ComparedRun, Comparison, Figure, compare, figures, percent_change,
};
pub use error::{Error, Result};
pub use figures::{MAX_LAG_S, agreement, lag_ticks, series_stats};
pub use output::{REPORT_JSON, REPORT_TXT, default_out_dir, write_dir};
pub use series::{
    DOFS, MAX_SEGMENT_S, MIN_SPECTRUM_SAMPLES, RollSpectrum, WindowSeries, fill_gaps,
};
pub use types::{
    Agreement, BoomFigures, DofTracking, DropFigures, EventLine, QuantityFigures, Report, RunInfo,
    SeriesStats, SpectrumFigures, StateSpan, TimingFigures, TrackingFigures, Window, WindowBasis,
};

/// A recording analysed: the report and the data its plots are drawn from.
#[derive(Debug, Clone, PartialEq)]
pub struct Analysis {
    /// The figures.
    pub report: Report,
    /// The analysed window as columns; `None` when the run has no running part.
    pub series: Option<WindowSeries>,
    /// Power spectrum of the boom roll over the window; `None` without a window or for one
    /// shorter than [`MIN_SPECTRUM_SAMPLES`].
    pub spectrum: Option<RollSpectrum>,
}

/// Reads and analyses the recording at `path`. Errors name the file: unreadable, not MCAP,
/// without any MCAP record, or with a message that does not decode.
pub fn open(path: impl AsRef<Path>) -> Result<Analysis> {
    let rec = reader::read(path)?;
    analyse(&rec)
}

/// Analyses a recording read by [`reader::read`].
pub fn analyse(rec: &Recording) -> Result<Analysis> {
    if rec.messages == 0 && rec.metadata.is_empty() {
        return Err(Error::Empty {
            path: rec.path.clone(),
        });
    }
    let rate_hz = meta::control_rate_hz(rec);
    let period_s = rate_hz.map_or(0.0, |r| 1.0 / r);
    let run = meta::run_info(rec, period_s);
    let mut warnings = Vec::new();
    if rec.truncated {
        warnings.push(format!(
            "recording cut short (no footer: the daemon was killed or the disk filled): the \
             report covers the {} complete tick(s) read, {:.3} s",
            run.ticks, run.duration_s
        ));
    }
    warnings.extend(rec.warnings.iter().cloned());
    let selection = window::select(rec, run.kind.as_deref(), period_s, &mut warnings);
    let (window, window_note, series) = match selection {
        Ok(sel) => {
            let series = WindowSeries::from_ticks(&rec.ticks[sel.range], rate_hz.unwrap_or(0.0));
            (Some(sel.window), None, Some(series))
        }
        Err(note) => (None, Some(note), None),
    };
    let spectrum = series.as_ref().and_then(RollSpectrum::of);
    let report = Report {
        file: rec.path.display().to_string(),
        truncated: rec.truncated,
        warnings,
        run,
        window,
        window_note,
        boom: series.as_ref().map(|s| figures::boom(s, spectrum.as_ref())),
        tracking: series.as_ref().map(figures::tracking),
        timing: figures::timing(&rec.ticks),
        drops: figures::drops(rec),
        events: meta::events(rec),
    };
    Ok(Analysis {
        report,
        series,
        spectrum,
    })
}
