//! Two runs side by side: every scalar figure of run A and run B with the percent change from
//! A to B, as the paper reports the re-tuned suspension against the initial one (RMS boom
//! roll 0.704° → 0.6001°, −14.76 %).

use serde::Serialize;

use super::series::DOFS;
use super::types::{QuantityFigures, Report};

/// One scalar figure of a report, named for comparison.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Figure {
    /// Stable key, e.g. `boom.roll.measured.rms`.
    pub key: String,
    /// Readable label.
    pub label: String,
    /// Unit (`deg`, `mm`, `µs`, `s`, `1` for a ratio, `count`).
    pub unit: &'static str,
    /// The value; `None` when the report has none.
    pub value: Option<f64>,
}

/// One figure of both runs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ComparedFigure {
    /// Stable key (as [`Figure::key`]).
    pub key: String,
    /// Readable label.
    pub label: String,
    /// Unit.
    pub unit: &'static str,
    /// Run A's value.
    pub a: Option<f64>,
    /// Run B's value.
    pub b: Option<f64>,
    /// 100 · (B − A) / |A|; `None` when either is missing or A is zero.
    pub change_pct: Option<f64>,
}

/// Identity of a compared run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ComparedRun {
    /// The recording.
    pub file: String,
    /// Run name.
    pub run_name: Option<String>,
    /// Drive signal.
    pub signal: Option<String>,
    /// Suspension parameter set of the run's live model.
    pub model_parameters: Option<String>,
    /// What the boom figures cover, or why there are none.
    pub window: String,
    /// The report's warnings.
    pub warnings: Vec<String>,
}

/// Run B against run A.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Comparison {
    /// The reference run.
    pub a: ComparedRun,
    /// The run compared with it.
    pub b: ComparedRun,
    /// Every figure either run has, in report order.
    pub figures: Vec<ComparedFigure>,
}

fn push(out: &mut Vec<Figure>, key: String, label: String, unit: &'static str, v: Option<f64>) {
    out.push(Figure {
        key,
        label,
        unit,
        value: v,
    });
}

fn quantity(
    out: &mut Vec<Figure>,
    (key, name, sensor, unit): (&str, &str, &str, &'static str),
    q: Option<&QuantityFigures>,
) {
    for (side, label, stats) in [
        (
            "measured",
            format!("measured ({sensor})"),
            q.map(|q| q.measured),
        ),
        (
            "predicted",
            "predicted (model)".to_string(),
            q.map(|q| q.predicted),
        ),
    ] {
        for (stat, stat_label, v) in [
            ("rms", "RMS", stats.and_then(|s| s.rms)),
            ("std_dev", "std dev", stats.and_then(|s| s.std_dev)),
            ("peak", "peak", stats.and_then(|s| s.peak)),
        ] {
            push(
                out,
                format!("boom.{key}.{side}.{stat}"),
                format!("{name} {stat_label}, {label}"),
                unit,
                v,
            );
        }
    }
    let a = q.and_then(|q| q.agreement);
    push(
        out,
        format!("boom.{key}.rmse"),
        format!("{name} RMSE sim vs measured"),
        unit,
        a.map(|a| a.rmse),
    );
    push(
        out,
        format!("boom.{key}.max_error"),
        format!("{name} max error sim vs measured"),
        unit,
        a.map(|a| a.max_error),
    );
    push(
        out,
        format!("boom.{key}.correlation"),
        format!("{name} correlation sim vs measured"),
        "1",
        a.and_then(|a| a.correlation),
    );
}

/// The scalar figures of a report, in report order.
pub fn figures(r: &Report) -> Vec<Figure> {
    let mut out = Vec::new();
    push(
        &mut out,
        "window.duration_s".into(),
        "analysed length".into(),
        "s",
        r.window.as_ref().map(|w| w.duration_s),
    );
    let boom = r.boom.as_ref();
    quantity(
        &mut out,
        ("roll", "boom roll", "IMU", "deg"),
        boom.map(|b| &b.roll),
    );
    quantity(
        &mut out,
        ("displacement", "centre displacement", "LVDT", "mm"),
        boom.map(|b| &b.displacement),
    );
    // Every DOF is listed whether or not the report has tracking, so two reports' lists
    // line up figure for figure.
    for (i, (dof, unit, _)) in DOFS.iter().enumerate() {
        let d = r.tracking.as_ref().and_then(|t| t.dofs.get(i));
        push(
            &mut out,
            format!("tracking.{dof}.rms_error"),
            format!("platform {dof} tracking RMS error"),
            unit,
            d.and_then(|d| d.rms_error),
        );
        push(
            &mut out,
            format!("tracking.{dof}.max_error"),
            format!("platform {dof} tracking max error"),
            unit,
            d.and_then(|d| d.max_error),
        );
    }
    let t = r.timing.as_ref();
    for (key, label, v) in [
        (
            "lateness_p50_us",
            "loop lateness p50",
            t.map(|t| t.lateness_p50_us),
        ),
        (
            "lateness_p99_us",
            "loop lateness p99",
            t.map(|t| t.lateness_p99_us),
        ),
        (
            "lateness_max_us",
            "loop lateness max",
            t.map(|t| t.lateness_max_us),
        ),
        (
            "compute_p99_us",
            "tick compute p99",
            t.map(|t| t.compute_p99_us),
        ),
    ] {
        push(&mut out, format!("timing.{key}"), label.into(), "µs", v);
    }
    push(
        &mut out,
        "timing.overruns".into(),
        "deadline overruns".into(),
        "count",
        t.map(|t| t.overruns as f64),
    );
    push(
        &mut out,
        "drops.queue_drops".into(),
        "record-queue drops".into(),
        "count",
        Some(r.drops.queue_drops as f64),
    );
    push(
        &mut out,
        "drops.missing_ticks".into(),
        "ticks missing from the file".into(),
        "count",
        Some(r.drops.missing_ticks as f64),
    );
    out
}

/// Percent change from `a` to `b`: 100 · (b − a) / |a|; `None` when `a` is zero.
pub fn percent_change(a: f64, b: f64) -> Option<f64> {
    (a != 0.0 && a.is_finite() && b.is_finite()).then(|| 100.0 * (b - a) / a.abs())
}

fn run_of(r: &Report) -> ComparedRun {
    ComparedRun {
        file: r.file.clone(),
        run_name: r.run.run_name.clone(),
        signal: r.run.signal.clone(),
        model_parameters: r.run.model_parameters.clone(),
        window: match (&r.window, &r.window_note) {
            (Some(w), _) => format!("{}, {:.3} s", w.description, w.duration_s),
            (None, Some(note)) => note.clone(),
            (None, None) => "no window".into(),
        },
        warnings: r.warnings.clone(),
    }
}

/// Run `b` against run `a`: every figure either has, with the percent change.
pub fn compare(a: &Report, b: &Report) -> Comparison {
    // Both lists hold the same keys in the same order (see `figures`).
    let rows = figures(a)
        .into_iter()
        .zip(figures(b))
        .filter(|(x, y)| x.value.is_some() || y.value.is_some())
        .map(|(x, y)| ComparedFigure {
            change_pct: x.value.zip(y.value).and_then(|(p, q)| percent_change(p, q)),
            unit: x.unit,
            key: x.key,
            label: x.label,
            a: x.value,
            b: y.value,
        })
        .collect();
    Comparison {
        a: run_of(a),
        b: run_of(b),
        figures: rows,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_papers_reductions() {
        // Initial → optimised suspension, paper figures: RMS boom roll and centre displacement.
        let roll = percent_change(0.704, 0.6001).unwrap();
        assert!((roll - -14.76).abs() < 0.005, "{roll}");
        // 70.6 → 61.8 mm is −12.46 % from the rounded figures (the paper's 12.43 % comes from
        // its unrounded RMS values).
        let disp = percent_change(70.6, 61.8).unwrap();
        assert!((disp - -12.46).abs() < 0.005, "{disp}");
        assert_eq!(percent_change(0.0, 1.0), None);
        assert_eq!(percent_change(-2.0, -1.0), Some(50.0));
    }
}
