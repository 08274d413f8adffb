//! Offline model runs over a mount-motion time series.
//!
//! The input is the motion of the pendulum pivot O itself: support-frame roll φ_v and pivot
//! sway y_v and heave z_v, sampled at a uniform step. Any source can provide it through
//! [`MountSeries::from_samples`] (a signal spec, a recorded log); CSV files go through
//! [`MountSeries::read_csv`]. The rates the momentum form needs are formed by
//! [`central_difference`]; the run then uses the same streaming [`SuspensionModel`] as the
//! daemon, so an offline run reproduces the live prediction.

use std::path::Path;

use crate::csv::{CsvFile, CsvWriter};
use crate::metrics;

use super::stepper::{Interpolation, SuspensionModel};
use super::{BoomState, MountInput, PhysicsError, SeriesError, SuspensionParams};

/// Column names of a mount-motion CSV file, in order.
pub const MOUNT_COLUMNS: [&str; 4] = ["time_s", "mount_roll_deg", "mount_sway_m", "mount_heave_m"];

/// Column names the simulation adds to the input columns.
pub const OUTPUT_COLUMNS: [&str; 2] = ["boom_roll_deg", "boom_disp_mm"];

/// Relative tolerance on each time step against the first step of the series.
pub const TIME_STEP_TOLERANCE: f64 = 1e-3;

/// Fewest samples a series must have (the end-point derivative needs three).
pub const MIN_SAMPLES: usize = 3;

/// Pivot motion sampled at a uniform step.
#[derive(Debug, Clone, PartialEq)]
pub struct MountSeries {
    /// Name used in messages (file name or source name).
    pub source_name: String,
    /// Sample times, s (uniform).
    pub time_s: Vec<f64>,
    /// The uniform step, s.
    pub dt_s: f64,
    /// Support-frame roll φ_v, rad.
    pub roll_rad: Vec<f64>,
    /// Pivot sway y_v, m.
    pub sway_m: Vec<f64>,
    /// Pivot heave z_v, m.
    pub heave_m: Vec<f64>,
}

impl MountSeries {
    /// A series from in-memory samples starting at `t0_s`, one every `dt_s` seconds.
    pub fn from_samples(
        source_name: &str,
        t0_s: f64,
        dt_s: f64,
        roll_rad: Vec<f64>,
        sway_m: Vec<f64>,
        heave_m: Vec<f64>,
    ) -> Result<Self, PhysicsError> {
        if !(dt_s.is_finite() && dt_s > 0.0 && t0_s.is_finite()) {
            return Err(PhysicsError::InvalidArgument {
                name: "dt_s",
                value: dt_s,
                reason: "must be greater than 0 (and t0_s finite)",
            });
        }
        let n = roll_rad.len();
        for (column, v) in [("sway_m", &sway_m), ("heave_m", &heave_m)] {
            if v.len() != n {
                return Err(SeriesError::LengthMismatch {
                    source_name: source_name.to_string(),
                    column,
                    found: v.len(),
                    expected: n,
                }
                .into());
            }
        }
        if n < MIN_SAMPLES {
            return Err(SeriesError::TooShort {
                source_name: source_name.to_string(),
                found: n,
                needed: MIN_SAMPLES,
            }
            .into());
        }
        for (column, v) in [
            ("roll_rad", &roll_rad),
            ("sway_m", &sway_m),
            ("heave_m", &heave_m),
        ] {
            if let Some((index, &value)) = v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
                return Err(SeriesError::NotFinite {
                    source_name: source_name.to_string(),
                    column,
                    index,
                    value,
                }
                .into());
            }
        }
        Ok(Self {
            source_name: source_name.to_string(),
            time_s: (0..n).map(|k| t0_s + k as f64 * dt_s).collect(),
            dt_s,
            roll_rad,
            sway_m,
            heave_m,
        })
    }

    /// Reads a CSV file with the columns [`MOUNT_COLUMNS`] (others are ignored).
    pub fn read_csv(path: &Path) -> Result<Self, SeriesError> {
        Self::from_csv(&CsvFile::read(path)?)
    }

    /// Parses CSV text; `name` is used in messages.
    pub fn parse_csv(name: &str, text: &str) -> Result<Self, SeriesError> {
        Self::from_csv(&CsvFile::parse(name, text)?)
    }

    fn from_csv(file: &CsvFile) -> Result<Self, SeriesError> {
        let cols = MOUNT_COLUMNS
            .iter()
            .map(|c| file.require(c))
            .collect::<Result<Vec<_>, _>>()?;
        let n = file.rows.len();
        if n < MIN_SAMPLES {
            return Err(SeriesError::TooShort {
                source_name: file.name.clone(),
                found: n,
                needed: MIN_SAMPLES,
            });
        }
        let mut time_s = Vec::with_capacity(n);
        let mut roll_rad = Vec::with_capacity(n);
        let mut sway_m = Vec::with_capacity(n);
        let mut heave_m = Vec::with_capacity(n);
        for row in &file.rows {
            let t = file.number(row, cols[0])?;
            if let Some(&prev) = time_s.last()
                && t <= prev
            {
                return Err(SeriesError::NonIncreasingTime {
                    source_name: file.name.clone(),
                    line: row.line,
                    column_index: cols[0] + 1,
                    time_s: t,
                    previous_s: prev,
                });
            }
            time_s.push(t);
            roll_rad.push(file.number(row, cols[1])?.to_radians());
            sway_m.push(file.number(row, cols[2])?);
            heave_m.push(file.number(row, cols[3])?);
        }
        // Each step is checked against the first one, so the message points at the first
        // row that breaks the rhythm; the step used is the mean, which is more accurate.
        let first_step = time_s[1] - time_s[0];
        for (k, w) in time_s.windows(2).enumerate() {
            let step = w[1] - w[0];
            if (step - first_step).abs() > TIME_STEP_TOLERANCE * first_step {
                return Err(SeriesError::NonUniformTime {
                    source_name: file.name.clone(),
                    line: file.rows[k + 1].line,
                    column_index: cols[0] + 1,
                    step_s: step,
                    uniform_step_s: first_step,
                });
            }
        }
        let dt_s = (time_s[n - 1] - time_s[0]) / (n - 1) as f64;
        Ok(Self {
            source_name: file.name.clone(),
            time_s,
            dt_s,
            roll_rad,
            sway_m,
            heave_m,
        })
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.time_s.len()
    }

    /// True when the series has no samples (never for a validated series).
    pub fn is_empty(&self) -> bool {
        self.time_s.is_empty()
    }

    /// The momentum-form inputs per sample, rates by [`central_difference`].
    pub fn inputs(&self) -> Vec<MountInput> {
        let roll_rate = central_difference(&self.roll_rad, self.dt_s);
        let sway_rate = central_difference(&self.sway_m, self.dt_s);
        let heave_rate = central_difference(&self.heave_m, self.dt_s);
        (0..self.len())
            .map(|k| MountInput {
                roll_rad: self.roll_rad[k],
                roll_rate_rad_per_s: roll_rate[k],
                sway_rate_m_per_s: sway_rate[k],
                heave_rate_m_per_s: heave_rate[k],
            })
            .collect()
    }
}

/// Time derivative of a uniformly sampled signal, second order throughout: central
/// differences (x_{k+1} − x_{k−1}) / 2h inside, and the one-sided (∓3x₀ ± 4x₁ ∓ x₂) / 2h at
/// the ends. Fewer than three samples give zeros.
pub fn central_difference(x: &[f64], dt_s: f64) -> Vec<f64> {
    let n = x.len();
    if n < 3 {
        return vec![0.0; n];
    }
    let inv_2h = 0.5 / dt_s;
    let mut d = Vec::with_capacity(n);
    d.push((-3.0 * x[0] + 4.0 * x[1] - x[2]) * inv_2h);
    d.extend(x.windows(3).map(|w| (w[2] - w[0]) * inv_2h));
    d.push((3.0 * x[n - 1] - 4.0 * x[n - 2] + x[n - 3]) * inv_2h);
    d
}

/// The model outputs over a series, one per input sample.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulationRun {
    /// Boom roll θ, rad.
    pub roll_rad: Vec<f64>,
    /// Boom-centre displacement u, m.
    pub disp_m: Vec<f64>,
}

/// Runs the model over `series` from `initial` (usually [`BoomState::equilibrium`], the
/// convention for driven runs: the input should start level and at rest, e.g. faded in).
pub fn simulate_series(
    p: &SuspensionParams,
    series: &MountSeries,
    initial: BoomState,
) -> Result<SimulationRun, PhysicsError> {
    let mut model = SuspensionModel::new(*p, series.dt_s, Interpolation::Quadratic)?;
    model.reset(initial);
    let mut run = SimulationRun {
        roll_rad: Vec::with_capacity(series.len()),
        disp_m: Vec::with_capacity(series.len()),
    };
    for (k, input) in series.inputs().iter().enumerate() {
        let y = model
            .step(input)
            .map_err(|_| PhysicsError::InvalidArgument {
                name: "time_s",
                value: series.time_s[k],
                reason: "is where the model diverged (input far outside its range)",
            })?;
        run.roll_rad.push(y.roll_rad);
        run.disp_m.push(y.disp_m);
    }
    Ok(run)
}

/// RMS, standard deviation, mean and peak of one output.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SeriesSummary {
    /// Root mean square.
    pub rms: f64,
    /// Standard deviation (population, about the mean).
    pub std_dev: f64,
    /// Mean.
    pub mean: f64,
    /// Largest magnitude.
    pub peak: f64,
}

impl SeriesSummary {
    /// The summary of `x` (`None` when empty).
    pub fn of(x: &[f64]) -> Option<Self> {
        Some(Self {
            rms: metrics::rms(x)?,
            std_dev: metrics::std_dev(x)?,
            mean: metrics::mean(x)?,
            peak: metrics::peak(x)?,
        })
    }
}

/// Summary of a simulation run in people's units.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SimulationSummary {
    /// Number of samples.
    pub samples: usize,
    /// Duration covered, s.
    pub duration_s: f64,
    /// Boom roll, degrees.
    pub boom_roll_deg: SeriesSummary,
    /// Boom-centre displacement, mm.
    pub boom_disp_mm: SeriesSummary,
}

impl SimulationSummary {
    /// The summary of `run` over `series`.
    pub fn of(series: &MountSeries, run: &SimulationRun) -> Option<Self> {
        let roll_deg: Vec<f64> = run.roll_rad.iter().map(|v| v.to_degrees()).collect();
        let disp_mm: Vec<f64> = run.disp_m.iter().map(|v| v * 1e3).collect();
        Some(Self {
            samples: series.len(),
            duration_s: series.time_s.last()? - series.time_s.first()?,
            boom_roll_deg: SeriesSummary::of(&roll_deg)?,
            boom_disp_mm: SeriesSummary::of(&disp_mm)?,
        })
    }
}

/// The input columns followed by [`OUTPUT_COLUMNS`], as CSV text.
pub fn simulation_csv(series: &MountSeries, run: &SimulationRun) -> String {
    let mut header: Vec<&str> = MOUNT_COLUMNS.to_vec();
    header.extend(OUTPUT_COLUMNS);
    let mut w = CsvWriter::with_header(&header);
    for k in 0..series.len().min(run.roll_rad.len()) {
        w.number(series.time_s[k])
            .number(series.roll_rad[k].to_degrees())
            .number(series.sway_m[k])
            .number(series.heave_m[k])
            .number(run.roll_rad[k].to_degrees())
            .number(run.disp_m[k] * 1e3);
        w.end_row();
    }
    w.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn central_difference_is_exact_for_quadratics() {
        let dt = 0.01;
        let x: Vec<f64> = (0..6)
            .map(|k| (k as f64 * dt).powi(2) * 3.0 + 1.0)
            .collect();
        let d = central_difference(&x, dt);
        for (k, v) in d.iter().enumerate() {
            assert!((v - 6.0 * k as f64 * dt).abs() < 1e-10, "{k}: {v}");
        }
        assert_eq!(central_difference(&[1.0, 2.0], dt), vec![0.0, 0.0]);
    }

    #[test]
    fn csv_errors_name_file_line_and_column() {
        let head = "time_s,mount_roll_deg,mount_sway_m,mount_heave_m\n";
        let e = MountSeries::parse_csv("in.csv", &format!("{head}0,0,0,0\n0.1,0,0,0\n0.1,0,0,0\n"))
            .unwrap_err();
        assert!(
            e.to_string()
                .starts_with("in.csv: line 4, column 1 (`time_s`)"),
            "{e}"
        );
        let e = MountSeries::parse_csv(
            "in.csv",
            &format!("{head}0,0,0,0\n0.1,0,0,0\n0.2,0,0,0\n0.4,0,0,0\n"),
        )
        .unwrap_err();
        assert!(
            matches!(e, SeriesError::NonUniformTime { line: 5, .. }),
            "{e}"
        );
        assert!(
            e.to_string().contains("uniform time step is required"),
            "{e}"
        );
        let e = MountSeries::parse_csv(
            "in.csv",
            &format!("{head}0,0,0,0\n0.1,0,nan,0\n0.2,0,0,0\n"),
        )
        .unwrap_err();
        assert!(
            e.to_string()
                .starts_with("in.csv: line 3, column 3 (`mount_sway_m`)"),
            "{e}"
        );
        let e = MountSeries::parse_csv("in.csv", "time_s,mount_roll_deg,mount_sway_m\n0,0,0\n")
            .unwrap_err();
        assert!(
            e.to_string().contains("missing column `mount_heave_m`"),
            "{e}"
        );
        let e = MountSeries::parse_csv("in.csv", &format!("{head}0,0,0,0\n")).unwrap_err();
        assert!(matches!(e, SeriesError::TooShort { found: 1, .. }));
    }

    #[test]
    fn from_samples_validates_lengths_and_values() {
        let ok =
            MountSeries::from_samples("sig", 0.0, 0.002, vec![0.0; 4], vec![0.0; 4], vec![0.0; 4])
                .unwrap();
        assert_eq!(ok.len(), 4);
        assert!((ok.time_s[3] - 0.006).abs() < 1e-15);
        let e =
            MountSeries::from_samples("sig", 0.0, 0.002, vec![0.0; 4], vec![0.0; 3], vec![0.0; 4])
                .unwrap_err();
        assert!(
            e.to_string().contains("`sway_m` has 3 samples, expected 4"),
            "{e}"
        );
        let e = MountSeries::from_samples(
            "sig",
            0.0,
            0.002,
            vec![0.0; 4],
            vec![0.0; 4],
            vec![0.0, f64::INFINITY, 0.0, 0.0],
        )
        .unwrap_err();
        assert!(e.to_string().contains("sample 1 of `heave_m`"), "{e}");
        assert!(MountSeries::from_samples("sig", 0.0, 0.0, vec![], vec![], vec![]).is_err());
    }
}
