//! Human-readable text for the operator commands: status, run tables, the progress line
//! and the final comparison.

use std::fmt::Write as _;

use rigd::api::{Comparison, RunInfo, RunList, SensorStatus, StatusReply, Telemetry};

/// Left- or right-aligned columns, two spaces apart.
fn table(headers: &[&str], right: &[bool], rows: &[Vec<String>]) -> String {
    let mut widths: Vec<usize> = headers.iter().map(|h| h.chars().count()).collect();
    for row in rows {
        for (w, cell) in widths.iter_mut().zip(row) {
            *w = (*w).max(cell.chars().count());
        }
    }
    let mut out = String::new();
    let header: Vec<String> = headers.iter().map(|h| h.to_string()).collect();
    for row in std::iter::once(&header).chain(rows) {
        let mut line = String::new();
        for (k, cell) in row.iter().enumerate() {
            let w = widths[k];
            if k > 0 {
                line.push_str("  ");
            }
            if right.get(k).copied().unwrap_or(false) {
                let _ = write!(line, "{cell:>w$}");
            } else {
                let _ = write!(line, "{cell:<w$}");
            }
        }
        out.push_str(line.trim_end());
        out.push('\n');
    }
    out
}

fn or_dash(v: Option<String>) -> String {
    v.unwrap_or_else(|| "-".into())
}

fn fixed(v: Option<f64>, decimals: usize) -> String {
    or_dash(v.map(|x| format!("{x:.decimals$}")))
}

fn sensor(s: &SensorStatus) -> String {
    let mut out = if s.live { "live" } else { "STALE" }.to_string();
    if let Some(age) = s.age_ms {
        let _ = write!(out, ", newest {age:.1} ms old");
    }
    if let Some(rate) = s.rate_hz {
        let _ = write!(out, ", {rate:.1} Hz");
    }
    out
}

/// `rigctl status`.
pub fn status(reply: &StatusReply) -> String {
    let s = &reply.status;
    let mut out = String::new();
    let _ = writeln!(out, "rig        {}", s.rig);
    let _ = writeln!(out, "state      {}", s.state);
    if let Some(f) = &s.fault {
        let _ = writeln!(
            out,
            "fault      {} ({}, stop category {}, at {:.3} s)",
            f.reason, f.code, f.stop_category, f.at_s
        );
    }
    let control = match (&reply.control.holder, reply.control.you) {
        (None, _) => "nobody".to_string(),
        (Some(h), true) => format!("{h} (this client)"),
        (Some(h), false) => h.to_string(),
    };
    let _ = writeln!(out, "control    {control}");
    match &s.run {
        None => {
            let _ = writeln!(out, "run        none");
        }
        Some(r) => {
            let _ = writeln!(
                out,
                "run        {} ({} {}): {:.1} of {:.1} s, {:.1} s left",
                r.name,
                r.kind.name(),
                r.source,
                r.elapsed_s,
                r.total_s,
                (r.total_s - r.elapsed_s).max(0.0)
            );
            if let Some(c) = &r.comparison {
                out.push_str(&indent(&comparison_table(c)));
            }
        }
    }
    if let Some(p) = &s.recording_path {
        let _ = writeln!(out, "recording  {p}");
    }
    let _ = writeln!(out, "imu        {}", sensor(&s.sensors.imu));
    let _ = writeln!(out, "lvdt       {}", sensor(&s.sensors.lvdt));
    let t = &s.loop_timing;
    let _ = writeln!(
        out,
        "loop       {:.0} Hz, tick p50 {:.0} µs, p99 {:.0} µs, max {:.0} µs, {} overruns in {} ticks",
        t.rate_hz, t.p50_us, t.p99_us, t.max_us, t.overruns, t.ticks
    );
    let rows: Vec<Vec<String>> = s
        .drives
        .iter()
        .map(|d| {
            vec![
                d.leg.to_string(),
                d.node_id.to_string(),
                d.state.clone(),
                fixed(d.length_m, 4),
                fixed(d.following_error_mm, 3),
                or_dash(d.fault.clone()),
            ]
        })
        .collect();
    out.push_str("drives\n");
    out.push_str(&indent(&table(
        &["leg", "node", "state", "length m", "follow err mm", "fault"],
        &[true, true, false, true, true, false],
        &rows,
    )));
    out
}

fn indent(text: &str) -> String {
    text.lines().map(|l| format!("  {l}\n")).collect()
}

/// The sim-vs-measured figures as a small table.
pub fn comparison_table(c: &Comparison) -> String {
    let rows = vec![
        vec![
            "boom roll, deg".to_string(),
            format!("{:.4}", c.roll_rms_measured_deg),
            format!("{:.4}", c.roll_rms_predicted_deg),
            format!("{:.4}", c.roll_rmse_deg),
            fixed(c.roll_correlation, 3),
        ],
        vec![
            "centre displacement, mm".to_string(),
            format!("{:.4}", c.disp_rms_measured_mm),
            format!("{:.4}", c.disp_rms_predicted_mm),
            format!("{:.4}", c.disp_rmse_mm),
            fixed(c.disp_correlation, 3),
        ],
    ];
    let mut out = table(
        &["", "RMS measured", "RMS predicted", "RMSE", "correlation"],
        &[false, true, true, true, true],
        &rows,
    );
    let _ = writeln!(out, "({} samples compared)", c.samples);
    out
}

/// The end of a watched run: outcome, figures, recording.
pub fn final_report(run: &RunInfo) -> String {
    let mut out = format!(
        "run {} ({} {}) {} after {:.1} of {:.1} s\n",
        run.name,
        run.kind.name(),
        run.source,
        run.outcome.name(),
        run.elapsed_s,
        run.total_s
    );
    match &run.comparison {
        Some(c) => out.push_str(&comparison_table(c)),
        None => out.push_str("no sim-vs-measured figures (no sample compared)\n"),
    }
    match &run.recording_path {
        Some(p) => {
            let _ = writeln!(out, "recording: {p}");
        }
        None => out.push_str("recording: none\n"),
    }
    out
}

/// One progress line of a watched run.
pub fn progress_line(s: &Telemetry, dropped_frames: u64) -> String {
    let mut out = format!("{:<10}", s.state.name());
    match (s.run_elapsed_s, s.run_total_s) {
        (Some(elapsed), Some(total)) if total > 0.0 => {
            let fraction = (elapsed / total).clamp(0.0, 1.0);
            const WIDTH: usize = 20;
            let filled = (fraction * WIDTH as f64).round() as usize;
            let _ = write!(
                out,
                " {elapsed:6.1}/{total:.1} s [{}{}] {:3.0}%  {:.1} s left",
                "#".repeat(filled),
                "-".repeat(WIDTH - filled),
                fraction * 100.0,
                (total - elapsed).max(0.0)
            );
        }
        _ => {
            let _ = write!(out, " t = {:.1} s", s.t_s);
        }
    }
    if let Some(c) = &s.comparison {
        let _ = write!(
            out,
            " | roll RMS {:.3} (sim {:.3}) deg, disp RMS {:.1} (sim {:.1}) mm, RMSE {:.4} deg {:.2} mm",
            c.roll_rms_measured_deg,
            c.roll_rms_predicted_deg,
            c.disp_rms_measured_mm,
            c.disp_rms_predicted_mm,
            c.roll_rmse_deg,
            c.disp_rmse_mm
        );
        if let (Some(r), Some(d)) = (c.roll_correlation, c.disp_correlation) {
            let _ = write!(out, ", r {r:.3}/{d:.3}");
        }
    }
    if dropped_frames > 0 {
        let _ = write!(out, " ({dropped_frames} frames dropped)");
    }
    out
}

/// `rigctl runs`.
pub fn runs(list: &RunList) -> String {
    if list.runs.is_empty() {
        return "no runs\n".into();
    }
    let rows: Vec<Vec<String>> = list
        .runs
        .iter()
        .map(|r| {
            vec![
                r.name.clone(),
                r.kind.name().to_string(),
                r.started_utc.clone(),
                format!("{:.1}", r.elapsed_s),
                r.outcome.name().to_string(),
                fixed(r.comparison.map(|c| c.roll_rmse_deg), 4),
                fixed(r.comparison.map(|c| c.disp_rmse_mm), 4),
                or_dash(r.recording_path.clone()),
            ]
        })
        .collect();
    let mut out = table(
        &[
            "run",
            "kind",
            "started (UTC)",
            "length s",
            "outcome",
            "RMSE roll deg",
            "RMSE disp mm",
            "recording",
        ],
        &[false, false, false, true, false, true, true, false],
        &rows,
    );
    if list.total > list.runs.len() {
        let _ = writeln!(out, "({} of {} runs shown)", list.runs.len(), list.total);
    }
    out
}
