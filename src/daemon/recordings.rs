//! What the daemon writes into a run's recording besides the ticks (the `run` metadata's
//! extra keys, the `run_summary` pairs) and how it reads a run back from a file, also one
//! from an earlier daemon lifetime or one a killed daemon left without a summary.

use std::collections::BTreeMap;
use std::path::Path;

use crate::api::{Comparison, FaultInfo, RunInfo, RunKind, RunOutcome};
use crate::control::{RunEnd, RunSummary, SeriesComparison};
use crate::record::message::metadata;
use crate::record::reader::{Item, Reader, Row};

/// `run` metadata key: the run's kind (`signal`, `release`, `hold`).
pub const KEY_KIND: &str = "kind";
/// `run` metadata key: the signal spec path or a short description.
pub const KEY_SOURCE: &str = "source";
/// `run` metadata key: planned playout length, s.
pub const KEY_TOTAL_S: &str = "total_s";
/// `run_summary` key: the API outcome (`completed`, `stopped`, `faulted`, `estopped`).
pub const KEY_OUTCOME: &str = "outcome";

/// The `run_summary` pairs of a run (SI units): how it ended, the outcome, the fault and
/// the final sim-vs-measured figures.
pub fn summary_pairs(
    summary: Option<&RunSummary>,
    outcome: RunOutcome,
    fault: Option<&FaultInfo>,
) -> Vec<(String, String)> {
    let mut out = vec![(KEY_OUTCOME.to_string(), outcome.name().to_string())];
    if let Some(f) = fault {
        out.push(("fault.code".to_string(), f.code.clone()));
        out.push(("fault.reason".to_string(), f.reason.clone()));
    }
    let Some(s) = summary else {
        out.push(("end".to_string(), "unknown".to_string()));
        return out;
    };
    out.push(("end".to_string(), end_name(s.end).to_string()));
    out.push(("played_s".to_string(), s.played_s.to_string()));
    for (name, c) in [("roll_rad", &s.roll), ("disp_m", &s.disp)] {
        for (k, v) in series_fields(c) {
            out.push((format!("{name}.{k}"), v.to_string()));
        }
    }
    out
}

fn series_fields(c: &SeriesComparison) -> [(&'static str, f64); 9] {
    [
        ("samples", c.samples as f64),
        ("rms_measured", c.rms_measured),
        ("rms_predicted", c.rms_predicted),
        ("std_measured", c.std_measured),
        ("std_predicted", c.std_predicted),
        ("rmse", c.rmse),
        ("correlation", c.correlation.unwrap_or(f64::NAN)),
        ("peak_measured", c.peak_measured),
        ("peak_predicted", c.peak_predicted),
    ]
}

/// The run end's name.
pub fn end_name(end: RunEnd) -> &'static str {
    match end {
        RunEnd::Completed => "completed",
        RunEnd::Stopped => "stopped",
        RunEnd::Aborted => "aborted",
    }
}

/// The run recorded in `path`, or `None` if it is no rigd recording (no `run` metadata) or
/// cannot be opened. A file without `run_summary` (the daemon was killed during the run) is
/// [`RunOutcome::Unfinished`], its elapsed time the last playout time recorded.
pub fn run_info(path: &Path) -> Option<RunInfo> {
    let reader = Reader::open(path).ok()?;
    let mut run = None;
    let mut summary = None;
    let mut last_run_time_s: f64 = 0.0;
    // A damaged tail ends the iteration with an error: what was read before stands.
    for item in reader.map_while(Result::ok) {
        match item {
            Item::Metadata { name, pairs } if name == metadata::RUN => run = Some(pairs),
            Item::Metadata { name, pairs } if name == metadata::RUN_SUMMARY => {
                summary = Some(pairs);
            }
            Item::Message {
                row: Row::State(m), ..
            } if m.run_time_s.is_finite() => last_run_time_s = last_run_time_s.max(m.run_time_s),
            _ => {}
        }
    }
    let run = run?;
    let get = |k: &str| run.get(k).cloned().unwrap_or_default();
    let num = |m: &BTreeMap<String, String>, k: &str| m.get(k).and_then(|v| v.parse::<f64>().ok());
    let kind = match get(KEY_KIND).as_str() {
        "release" => RunKind::Release,
        "hold" => RunKind::Hold,
        _ => RunKind::Signal,
    };
    let name = path
        .file_stem()
        .map_or_else(String::new, |s| s.to_string_lossy().into_owned());
    let (outcome, elapsed_s, comparison) = match &summary {
        None => (RunOutcome::Unfinished, last_run_time_s, None),
        Some(s) => (
            outcome_of(s),
            num(s, "played_s").unwrap_or(last_run_time_s),
            comparison_of(s),
        ),
    };
    Some(RunInfo {
        name,
        kind,
        source: get(KEY_SOURCE),
        started_utc: get("started_utc"),
        total_s: num(&run, KEY_TOTAL_S)
            .filter(|v| v.is_finite())
            .unwrap_or(0.0),
        elapsed_s,
        outcome,
        comparison,
        recording_path: Some(path.display().to_string()),
    })
}

fn outcome_of(s: &BTreeMap<String, String>) -> RunOutcome {
    match s.get(KEY_OUTCOME).map(String::as_str) {
        Some("completed") => RunOutcome::Completed,
        Some("stopped") => RunOutcome::Stopped,
        Some("faulted") => RunOutcome::Faulted,
        Some("estopped") => RunOutcome::Estopped,
        // Recordings of `rigd --run` before the outcome key: the loop's end.
        _ => match s.get("end").map(String::as_str) {
            Some("completed") => RunOutcome::Completed,
            Some("stopped") => RunOutcome::Stopped,
            Some("aborted") => RunOutcome::Faulted,
            _ => RunOutcome::Unfinished,
        },
    }
}

/// The API comparison of the summary's figures (rad → deg, m → mm).
fn comparison_of(s: &BTreeMap<String, String>) -> Option<Comparison> {
    let series = |name: &str| {
        let f = |k: &str| {
            s.get(&format!("{name}.{k}"))
                .and_then(|v| v.parse::<f64>().ok())
        };
        Some(SeriesComparison {
            samples: f("samples")? as u64,
            rms_measured: f("rms_measured")?,
            rms_predicted: f("rms_predicted")?,
            std_measured: f("std_measured")?,
            std_predicted: f("std_predicted")?,
            peak_measured: f("peak_measured")?,
            peak_predicted: f("peak_predicted")?,
            rmse: f("rmse")?,
            max_abs_error: 0.0,
            correlation: f("correlation").filter(|r| r.is_finite()),
            window_rms_measured: 0.0,
            window_rms_predicted: 0.0,
        })
    };
    let c = super::status::comparison(&series("roll_rad")?, &series("disp_m")?)?;
    // Figures a NaN made it into the file as are not reported as numbers.
    let finite = [
        c.roll_rms_measured_deg,
        c.roll_rms_predicted_deg,
        c.disp_rms_measured_mm,
        c.disp_rms_predicted_mm,
        c.roll_rmse_deg,
        c.disp_rmse_mm,
    ]
    .iter()
    .all(|v| v.is_finite());
    finite.then_some(c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_outcome_and_figures_come_back_from_the_summary_pairs() {
        let roll = SeriesComparison {
            samples: 100,
            rms_measured: 0.01,
            rms_predicted: 0.011,
            rmse: 0.002,
            correlation: Some(0.9),
            ..SeriesComparison::default()
        };
        let disp = SeriesComparison {
            samples: 100,
            rms_measured: 0.02,
            rms_predicted: 0.019,
            rmse: 0.001,
            ..SeriesComparison::default()
        };
        let s = RunSummary {
            kind: crate::control::RunKind::Signal,
            end: RunEnd::Stopped,
            played_s: 3.5,
            roll,
            disp,
        };
        let pairs: BTreeMap<String, String> = summary_pairs(Some(&s), RunOutcome::Stopped, None)
            .into_iter()
            .collect();
        assert_eq!(outcome_of(&pairs), RunOutcome::Stopped);
        let c = comparison_of(&pairs).unwrap_or_else(|| panic!("no comparison in {pairs:?}"));
        assert_eq!(c.samples, 100);
        assert!((c.roll_rms_measured_deg - 0.01f64.to_degrees()).abs() < 1e-12);
        assert!((c.disp_rmse_mm - 1.0).abs() < 1e-12);
        assert_eq!(c.roll_correlation, Some(0.9));
        assert_eq!(c.disp_correlation, None, "no correlation recorded as NaN");
        let none: BTreeMap<String, String> = summary_pairs(None, RunOutcome::Unfinished, None)
            .into_iter()
            .collect();
        assert_eq!(outcome_of(&none), RunOutcome::Unfinished);
        assert_eq!(comparison_of(&none), None);
    }
}
