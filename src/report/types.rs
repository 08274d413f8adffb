//! The report's figures as plain serde data: what `report.json` holds and the text table shows.
//!
//! Units are those of a report meant for people: boom roll and platform angles in degrees,
//! displacements in millimetres, times in seconds or microseconds, each named in the field or
//! in the quantity's `unit`. A figure that is not defined (no samples, no variance) is `None`
//! (`null` in JSON), never NaN.

use std::collections::BTreeMap;

use serde::Serialize;

/// Everything `rigctl report` says about one recording.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// The recording, as given.
    pub file: String,
    /// Whether the file ended before its footer (a killed daemon); the figures cover what
    /// was read.
    pub truncated: bool,
    /// Readable warnings: the reader's (truncation, incomplete ticks) and the report's own.
    pub warnings: Vec<String>,
    /// Who, what and when.
    pub run: RunInfo,
    /// The part of the run the boom and tracking figures cover; `None` when there is none.
    pub window: Option<Window>,
    /// Why there is no window, when there is none.
    pub window_note: Option<String>,
    /// Boom roll and centre displacement, measured vs predicted, over the window.
    pub boom: Option<BoomFigures>,
    /// Platform tracking (measured − commanded pose) over the window.
    pub tracking: Option<TrackingFigures>,
    /// Loop timing over every recorded tick; `None` for a recording without ticks.
    pub timing: Option<TimingFigures>,
    /// Records lost between the control thread and the file.
    pub drops: DropFigures,
    /// State changes, faults and operator commands, in order.
    pub events: Vec<EventLine>,
}

/// Run metadata.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunInfo {
    /// Run name (`run` metadata `run_name`).
    pub run_name: Option<String>,
    /// Kind of run (`run` metadata `kind`: `signal`, `release`, `hold`), when recorded.
    pub kind: Option<String>,
    /// Rig name from the recorded rig config.
    pub rig: Option<String>,
    /// Rig description from the recorded rig config.
    pub rig_description: Option<String>,
    /// The drive signal: `run` metadata `signal`, else the recorded spec's description or
    /// source.
    pub signal: Option<String>,
    /// The suspension parameter set of the run's live model: `run` metadata
    /// `suspension_parameters`, else the recorded rig config's `[suspension] parameters`.
    pub model_parameters: Option<String>,
    /// Software that recorded the run, e.g. `rigd 0.1.0`.
    pub software: Option<String>,
    /// Its version alone.
    pub software_version: Option<String>,
    /// Start of the recording, RFC 3339 UTC.
    pub started_utc: Option<String>,
    /// Ticks read.
    pub ticks: usize,
    /// First and last tick counter read.
    pub cycles: Option<(u64, u64)>,
    /// Control rate from the median tick spacing, Hz.
    pub control_rate_hz: Option<f64>,
    /// Recorded length: first to last tick plus one period, s.
    pub duration_s: f64,
    /// The motion states in order, with their length.
    pub states: Vec<StateSpan>,
    /// Fault events recorded.
    pub faults: usize,
    /// The `run_summary` metadata written when the recording was finished (absent when the
    /// daemon was killed).
    pub summary: Option<BTreeMap<String, String>>,
}

/// A stretch of ticks in one motion state.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StateSpan {
    /// State name, e.g. `running`.
    pub state: String,
    /// Start, s since the first tick.
    pub start_s: f64,
    /// Length, s (ticks × period).
    pub duration_s: f64,
    /// Ticks in it.
    pub ticks: usize,
}

/// Which part of a run the figures cover.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum WindowBasis {
    /// The ticks in state `running` (the played signal, fades included).
    Running,
    /// A release test: from the release instant to the end of `running` (the free response).
    Release,
}

/// The analysed part of the run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Window {
    /// How it was chosen.
    pub basis: WindowBasis,
    /// Readable description, e.g. `running part` or `release window (from cycle 1200)`.
    pub description: String,
    /// First and last tick counter in it.
    pub cycles: (u64, u64),
    /// Start, s since the first tick of the recording.
    pub start_s: f64,
    /// Length, s (ticks × period).
    pub duration_s: f64,
    /// Ticks in it.
    pub ticks: usize,
}

/// Statistics of one series.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SeriesStats {
    /// Valid samples used.
    pub samples: usize,
    /// Root mean square (about zero, as the paper's figures).
    pub rms: Option<f64>,
    /// Population standard deviation (about the mean).
    pub std_dev: Option<f64>,
    /// Mean.
    pub mean: Option<f64>,
    /// Largest magnitude.
    pub peak: Option<f64>,
}

/// Agreement of the prediction with the measurement, over samples where both are valid.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Agreement {
    /// Pairs used.
    pub samples: usize,
    /// RMS of predicted − measured.
    pub rmse: f64,
    /// Largest |predicted − measured|.
    pub max_error: f64,
    /// Pearson correlation; `None` when a series has no variance.
    pub correlation: Option<f64>,
    /// Coefficient of determination of the prediction; `None` when the measurement has no
    /// variance.
    pub r_squared: Option<f64>,
}

/// One boom quantity, measured and predicted.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct QuantityFigures {
    /// Unit of every figure here (`deg` or `mm`).
    pub unit: &'static str,
    /// The sensor (IMU roll, LVDT displacement), valid samples only.
    pub measured: SeriesStats,
    /// The suspension model.
    pub predicted: SeriesStats,
    /// Prediction vs measurement; `None` without a valid pair.
    pub agreement: Option<Agreement>,
}

/// Dominant frequencies of the boom-roll power spectrum.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SpectrumFigures {
    /// Welch segment length, samples (Hann window, 50 % overlap).
    pub segment_len: usize,
    /// Frequency resolution, Hz.
    pub resolution_hz: f64,
    /// Largest peak above DC of the measured roll, Hz.
    pub measured_peak_hz: Option<f64>,
    /// Largest peak above DC of the predicted roll, Hz.
    pub predicted_peak_hz: Option<f64>,
}

/// The paper's figures over the window.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BoomFigures {
    /// Boom roll: IMU vs model θ, deg.
    pub roll: QuantityFigures,
    /// Boom-centre displacement: LVDT vs model u, mm.
    pub displacement: QuantityFigures,
    /// Power spectrum of the boom roll; `None` for a window too short.
    pub roll_spectrum: Option<SpectrumFigures>,
}

/// Tracking of one pose component.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DofTracking {
    /// `surge`, `sway`, `heave`, `roll`, `pitch` or `yaw`.
    pub dof: &'static str,
    /// `mm` or `deg`.
    pub unit: &'static str,
    /// RMS of the commanded motion.
    pub commanded_rms: Option<f64>,
    /// RMS of measured − commanded.
    pub rms_error: Option<f64>,
    /// Largest |measured − commanded|.
    pub max_error: Option<f64>,
    /// Delay of the measured behind the commanded motion by cross-correlation, ms; `None`
    /// when the commanded motion is (nearly) constant.
    pub lag_ms: Option<f64>,
}

/// Platform tracking over the window.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrackingFigures {
    /// Ticks whose forward kinematics converged (the others are left out).
    pub samples: usize,
    /// Ticks without a converged forward kinematics.
    pub fk_failed: usize,
    /// Per pose component, in surge, sway, heave, roll, pitch, yaw order.
    pub dofs: Vec<DofTracking>,
}

/// Loop timing from the recorded per-tick timing.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TimingFigures {
    /// Ticks.
    pub ticks: usize,
    /// Wake-up lateness, median (nearest rank), µs.
    pub lateness_p50_us: f64,
    /// Wake-up lateness, 99th percentile (nearest rank), µs.
    pub lateness_p99_us: f64,
    /// Largest wake-up lateness, µs.
    pub lateness_max_us: f64,
    /// Tick compute time, median, µs.
    pub compute_p50_us: f64,
    /// Tick compute time, 99th percentile, µs.
    pub compute_p99_us: f64,
    /// Largest tick compute time, µs.
    pub compute_max_us: f64,
    /// Deadline overruns during the recording (last minus first counter).
    pub overruns: u64,
    /// The overrun counter at the last tick (since the daemon started).
    pub overruns_since_start: u64,
}

/// Records lost on the way to the file.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DropFigures {
    /// Records the record queue dropped during the recording (last minus first count).
    pub queue_drops: u64,
    /// The queue's drop counter at the end (since the queue was made); from the
    /// `run_summary` when present, else the last recorded count.
    pub queue_drops_total: u64,
    /// Tick counters missing between the first and the last tick read (dropped records and
    /// ticks the reader left out as incomplete).
    pub missing_ticks: u64,
    /// Runs of consecutive missing ticks.
    pub gaps: usize,
}

/// One event, readable.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EventLine {
    /// Tick counter.
    pub cycle: u64,
    /// Time, s since the first tick (negative if before it).
    pub time_s: f64,
    /// `state_change`, `fault` or `command`.
    pub kind: &'static str,
    /// What happened.
    pub text: String,
}
