//! The text tables `rigctl report` and `rigctl compare` print (and `report.txt` holds).
//! Warnings come first, one `warning:` line each, so a cut-short recording is flagged before
//! any figure.

use std::fmt::Write as _;

use super::compare::Comparison;
use super::types::{QuantityFigures, Report, SeriesStats};

/// `v` with `prec` decimals, or `n/a`.
fn num(v: Option<f64>, prec: usize) -> String {
    match v {
        Some(v) if v.is_finite() => format!("{v:.prec$}"),
        _ => "n/a".to_string(),
    }
}

/// Decimals for a unit: enough for the paper's 0.0146° and 1.3164 mm.
fn prec(unit: &str) -> usize {
    match unit {
        "deg" | "1" => 4,
        "mm" => 3,
        "µs" | "s" => 3,
        "count" => 0,
        _ => 4,
    }
}

fn stats_rows(out: &mut String, name: &str, q: &QuantityFigures) {
    let p = prec(q.unit);
    type Get = fn(&SeriesStats) -> Option<f64>;
    let rows: [(&str, Get); 4] = [
        ("RMS", |s| s.rms),
        ("std dev", |s| s.std_dev),
        ("mean", |s| s.mean),
        ("peak", |s| s.peak),
    ];
    for (label, get) in rows {
        let _ = writeln!(
            out,
            "  {:<30}{:>12}{:>12}  {}",
            format!("{name} {label}"),
            num(get(&q.measured), p),
            num(get(&q.predicted), p),
            q.unit
        );
    }
}

impl Report {
    /// The report as a text table.
    pub fn to_text(&self) -> String {
        let mut o = String::new();
        for w in &self.warnings {
            let _ = writeln!(o, "warning: {w}");
        }
        if !self.warnings.is_empty() {
            o.push('\n');
        }
        let r = &self.run;
        let _ = writeln!(o, "Run report: {}", self.file);
        let or_unknown = |v: &Option<String>| v.clone().unwrap_or_else(|| "(not recorded)".into());
        let kind = r
            .kind
            .as_ref()
            .map(|k| format!(" (kind {k})"))
            .unwrap_or_default();
        let _ = writeln!(o, "  run        {}{kind}", or_unknown(&r.run_name));
        let rig = match (&r.rig, &r.rig_description) {
            (Some(n), Some(d)) => format!("{n}: {d}"),
            (n, _) => or_unknown(n),
        };
        let _ = writeln!(o, "  rig        {rig}");
        let _ = writeln!(o, "  signal     {}", or_unknown(&r.signal));
        let _ = writeln!(o, "  model set  {}", or_unknown(&r.model_parameters));
        let _ = writeln!(o, "  software   {}", or_unknown(&r.software));
        let _ = writeln!(o, "  started    {}", or_unknown(&r.started_utc));
        let cycles = r
            .cycles
            .map(|(a, b)| format!(" (cycles {a}–{b})"))
            .unwrap_or_default();
        let rate = r
            .control_rate_hz
            .map(|f| format!(" at {f:.1} Hz"))
            .unwrap_or_default();
        let _ = writeln!(
            o,
            "  recorded   {:.3} s, {} ticks{cycles}{rate}",
            r.duration_s, r.ticks
        );
        if !r.states.is_empty() {
            let states: Vec<String> = r
                .states
                .iter()
                .map(|s| format!("{} {:.3} s", s.state, s.duration_s))
                .collect();
            let _ = writeln!(o, "  states     {}", states.join(" → "));
        }
        match (&self.window, &self.window_note) {
            (Some(w), _) => {
                let _ = writeln!(
                    o,
                    "  analysed   {}: cycles {}–{}, {:.3} s from {:.3} s, {} ticks",
                    w.description, w.cycles.0, w.cycles.1, w.duration_s, w.start_s, w.ticks
                );
            }
            (None, Some(note)) => {
                let _ = writeln!(o, "  analysed   nothing: {note}");
            }
            (None, None) => {}
        }
        if let Some(b) = &self.boom {
            let _ = writeln!(
                o,
                "\n{:<32}{:>12}{:>12}",
                "Boom (analysed part)", "measured", "predicted"
            );
            stats_rows(&mut o, "roll", &b.roll);
            stats_rows(&mut o, "displacement", &b.displacement);
            let _ = writeln!(
                o,
                "  {:<30}{:>12}{:>12}",
                "valid samples roll / disp",
                b.roll.measured.samples,
                b.displacement.measured.samples
            );
            let _ = writeln!(
                o,
                "\n{:<24}{:>14}{:>12}{:>13}{:>12}{:>9}",
                "Sim vs measured", "RMSE", "max error", "correlation", "R²", "samples"
            );
            for (name, q) in [("roll", &b.roll), ("displacement", &b.displacement)] {
                let p = prec(q.unit);
                let a = q.agreement;
                let _ = writeln!(
                    o,
                    "  {:<22}{:>14}{:>12}{:>13}{:>12}{:>9}",
                    format!("{name} ({})", q.unit),
                    num(a.map(|a| a.rmse), p),
                    num(a.map(|a| a.max_error), p),
                    num(a.and_then(|a| a.correlation), 4),
                    num(a.and_then(|a| a.r_squared), 4),
                    a.map_or(0, |a| a.samples)
                );
            }
            if let Some(s) = &b.roll_spectrum {
                let _ = writeln!(
                    o,
                    "  roll spectrum peak: measured {} Hz, predicted {} Hz (Welch, {}-sample Hann \
                     segments, {:.4} Hz resolution)",
                    num(s.measured_peak_hz, 3),
                    num(s.predicted_peak_hz, 3),
                    s.segment_len,
                    s.resolution_hz
                );
            }
        }
        if let Some(t) = &self.tracking {
            let _ = writeln!(
                o,
                "\nPlatform tracking (measured − commanded; {} ticks, {} without FK)",
                t.samples, t.fk_failed
            );
            let _ = writeln!(
                o,
                "  {:<8}{:<6}{:>13}{:>12}{:>12}{:>9}",
                "dof", "unit", "commanded RMS", "RMS error", "max error", "lag ms"
            );
            for d in &t.dofs {
                let p = prec(d.unit);
                let _ = writeln!(
                    o,
                    "  {:<8}{:<6}{:>13}{:>12}{:>12}{:>9}",
                    d.dof,
                    d.unit,
                    num(d.commanded_rms, p),
                    num(d.rms_error, p),
                    num(d.max_error, p),
                    num(d.lag_ms, 1)
                );
            }
        }
        if let Some(t) = &self.timing {
            let _ = writeln!(o, "\nLoop timing (all {} ticks)", t.ticks);
            let _ = writeln!(
                o,
                "  lateness   p50 {:.1} µs   p99 {:.1} µs   max {:.1} µs",
                t.lateness_p50_us, t.lateness_p99_us, t.lateness_max_us
            );
            let _ = writeln!(
                o,
                "  compute    p50 {:.1} µs   p99 {:.1} µs   max {:.1} µs",
                t.compute_p50_us, t.compute_p99_us, t.compute_max_us
            );
            let _ = writeln!(
                o,
                "  overruns   {} during the recording ({} since the daemon started)",
                t.overruns, t.overruns_since_start
            );
        }
        let d = &self.drops;
        let _ = writeln!(o, "\nDrops");
        let _ = writeln!(
            o,
            "  record queue   {} dropped during the recording ({} since the queue was made)",
            d.queue_drops, d.queue_drops_total
        );
        let _ = writeln!(
            o,
            "  file           {} tick(s) missing in {} gap(s)",
            d.missing_ticks, d.gaps
        );
        let _ = writeln!(
            o,
            "\nEvents ({}, {} fault(s))",
            self.events.len(),
            self.run.faults
        );
        for e in &self.events {
            let _ = writeln!(
                o,
                "  {:>+10.3} s  cycle {:>8}  {}",
                e.time_s, e.cycle, e.text
            );
        }
        match &self.run.summary {
            Some(summary) => {
                let _ = writeln!(o, "\nRun summary");
                for (k, v) in summary {
                    let _ = writeln!(o, "  {k} = {v}");
                }
            }
            None => {
                let _ = writeln!(o, "\nRun summary: none (the recording was not finished)");
            }
        }
        o
    }
}

impl Comparison {
    /// The comparison as a text table.
    pub fn to_text(&self) -> String {
        let mut o = String::new();
        for (tag, run) in [("A", &self.a), ("B", &self.b)] {
            for w in &run.warnings {
                let _ = writeln!(o, "warning: run {tag}: {w}");
            }
        }
        if !o.is_empty() {
            o.push('\n');
        }
        let _ = writeln!(o, "Comparison: run B against run A");
        for (tag, run) in [("A", &self.a), ("B", &self.b)] {
            let name = run.run_name.as_deref().unwrap_or("(run name not recorded)");
            let set = run.model_parameters.as_deref().unwrap_or("not recorded");
            let _ = writeln!(
                o,
                "  {tag}  {}  {name}; model set {set}; {}",
                run.file, run.window
            );
        }
        let _ = writeln!(
            o,
            "\n  {:<50}{:<7}{:>13}{:>13}{:>11}",
            "figure", "unit", "A", "B", "change"
        );
        for f in &self.figures {
            let p = prec(f.unit);
            let change = f
                .change_pct
                .map_or_else(|| "n/a".to_string(), |c| format!("{c:+.2} %"));
            let _ = writeln!(
                o,
                "  {:<50}{:<7}{:>13}{:>13}{:>11}",
                f.label,
                f.unit,
                num(f.a, p),
                num(f.b, p),
                change
            );
        }
        o
    }
}
