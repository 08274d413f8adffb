//! Run metadata from the recording's metadata records, the motion states and the events.

use crate::record::message::{RecordedEvent, metadata};
use crate::record::reader::Recording;

use super::types::{EventLine, RunInfo, StateSpan};
use super::window::KIND_KEY;

/// Control rate from the median spacing of tick times, Hz; `None` with fewer than two ticks
/// or no positive spacing.
pub fn control_rate_hz(rec: &Recording) -> Option<f64> {
    let mut steps: Vec<u64> = rec
        .ticks
        .windows(2)
        .filter_map(|w| {
            let dt = w[1]
                .state
                .tick_time_ns
                .checked_sub(w[0].state.tick_time_ns)?;
            let dc = w[1].cycle().checked_sub(w[0].cycle())?;
            // Per tick, so a gap of dropped ticks does not stretch the period.
            (dc > 0 && dt > 0).then(|| dt / dc)
        })
        .collect();
    if steps.is_empty() {
        return None;
    }
    steps.sort_unstable();
    Some(1e9 / steps[steps.len() / 2] as f64)
}

fn text_field(toml_text: &str, path: &[&str]) -> Option<String> {
    let table: toml::Table = toml::from_str(toml_text).ok()?;
    let mut value = table.get(path[0])?;
    for key in &path[1..] {
        value = value.get(key)?;
    }
    value.as_str().map(str::to_string)
}

fn meta<'a>(rec: &'a Recording, record: &str, key: &str) -> Option<&'a str> {
    rec.metadata
        .get(record)?
        .get(key)
        .map(String::as_str)
        .filter(|s| !s.trim().is_empty())
}

/// The drive signal, readable: the `run` metadata `signal` if the daemon wrote one, else the
/// spec's `description`, else its source kind (and file).
fn signal(rec: &Recording) -> Option<String> {
    if let Some(s) = meta(rec, metadata::RUN, "signal") {
        return Some(s.to_string());
    }
    let spec = meta(rec, metadata::SIGNAL_SPEC, "text")?;
    text_field(spec, &["description"]).or_else(|| {
        let kind = text_field(spec, &["source", "kind"])?;
        Some(match text_field(spec, &["source", "file"]) {
            Some(file) => format!("{kind} source {file}"),
            None => format!("{kind} source"),
        })
    })
}

/// Run metadata; `period_s` is the tick period (for lengths).
pub fn run_info(rec: &Recording, period_s: f64) -> RunInfo {
    let rig_toml = meta(rec, metadata::RIG_CONFIG, "toml");
    let rig_field = |key| rig_toml.and_then(|t| text_field(t, &[key]));
    let version = meta(rec, metadata::SOFTWARE, "version").map(str::to_string);
    let software = meta(rec, metadata::SOFTWARE, "name").map(|name| {
        let mut s = name.to_string();
        if let Some(v) = &version {
            s = format!("{s} {v}");
        }
        if let Some(g) = meta(rec, metadata::SOFTWARE, "git_describe") {
            s = format!("{s} ({g})");
        }
        s
    });
    let t0 = rec.ticks.first().map_or(0, |t| t.state.tick_time_ns);
    let mut states: Vec<StateSpan> = Vec::new();
    for t in &rec.ticks {
        match states.last_mut() {
            Some(span) if span.state == t.state.state => span.ticks += 1,
            _ => states.push(StateSpan {
                state: t.state.state.to_string(),
                start_s: t.state.tick_time_ns.saturating_sub(t0) as f64 * 1e-9,
                duration_s: 0.0,
                ticks: 1,
            }),
        }
    }
    for span in &mut states {
        span.duration_s = span.ticks as f64 * period_s;
    }
    let duration_s = match (rec.ticks.first(), rec.ticks.last()) {
        (Some(a), Some(b)) => {
            b.state.tick_time_ns.saturating_sub(a.state.tick_time_ns) as f64 * 1e-9 + period_s
        }
        _ => 0.0,
    };
    RunInfo {
        run_name: meta(rec, metadata::RUN, "run_name").map(str::to_string),
        kind: meta(rec, metadata::RUN, KIND_KEY).map(str::to_string),
        rig: rig_field("name"),
        rig_description: rig_field("description"),
        signal: signal(rec),
        model_parameters: meta(rec, metadata::RUN, metadata::RUN_PARAMETERS_KEY)
            .map(str::to_string)
            .or_else(|| rig_toml.and_then(|t| text_field(t, &["suspension", "parameters"]))),
        software,
        software_version: version,
        started_utc: meta(rec, metadata::RUN, "started_utc").map(str::to_string),
        ticks: rec.ticks.len(),
        cycles: rec
            .ticks
            .first()
            .zip(rec.ticks.last())
            .map(|(a, b)| (a.cycle(), b.cycle())),
        control_rate_hz: (period_s > 0.0).then(|| 1.0 / period_s),
        duration_s,
        states,
        faults: rec
            .events
            .iter()
            .filter(|e| matches!(e.msg.event, RecordedEvent::Fault { .. }))
            .count(),
        summary: rec.metadata.get(metadata::RUN_SUMMARY).cloned(),
    }
}

/// Readable text of an event, as the `/log` channel words it.
fn describe(e: &RecordedEvent) -> (&'static str, String) {
    match e {
        RecordedEvent::StateChange {
            from, to, reason, ..
        } => ("state_change", format!("state {from} -> {to} ({reason})")),
        RecordedEvent::Fault {
            rule_id,
            reaction,
            leg,
            value,
            limit,
            detail,
            ..
        } => {
            let leg = leg.map(|l| format!(" leg {l}")).unwrap_or_default();
            (
                "fault",
                format!(
                    "fault {rule_id} {detail}: value {value} limit {limit}{leg}; reaction {reaction}"
                ),
            )
        }
        RecordedEvent::Command {
            command,
            accepted,
            detail,
        } => {
            let verdict = if *accepted { "accepted" } else { "refused" };
            let detail = if detail.is_empty() {
                String::new()
            } else {
                format!(": {detail}")
            };
            ("command", format!("command {command} {verdict}{detail}"))
        }
    }
}

/// The events, timed from the first tick.
pub fn events(rec: &Recording) -> Vec<EventLine> {
    let t0 = rec
        .ticks
        .first()
        .map(|t| t.state.tick_time_ns)
        .or_else(|| rec.events.first().map(|e| e.msg.tick_time_ns))
        .unwrap_or(0);
    rec.events
        .iter()
        .map(|e| {
            let (kind, text) = describe(&e.msg.event);
            EventLine {
                cycle: e.msg.cycle,
                time_s: (i128::from(e.msg.tick_time_ns) - i128::from(t0)) as f64 * 1e-9,
                kind,
                text,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;

    use super::*;

    fn with_meta(records: &[(&str, &str, &str)]) -> Recording {
        let mut rec = Recording::default();
        for (name, key, value) in records {
            rec.metadata
                .entry(name.to_string())
                .or_insert_with(BTreeMap::new)
                .insert(key.to_string(), value.to_string());
        }
        rec
    }

    #[test]
    fn signal_falls_back_from_run_metadata_to_the_spec() {
        let spec = "[source]\nkind = \"sbg\"\nfile = \"hongze-synthetic.sbg\"\n";
        let rec = with_meta(&[(metadata::SIGNAL_SPEC, "text", spec)]);
        assert_eq!(
            signal(&rec).as_deref(),
            Some("sbg source hongze-synthetic.sbg")
        );
        let rec = with_meta(&[
            (
                metadata::SIGNAL_SPEC,
                "text",
                "description = \"Heave sine\"\n",
            ),
            (metadata::RUN, "signal", "drive-signals/heave-sine-1hz.toml"),
        ]);
        assert_eq!(
            signal(&rec).as_deref(),
            Some("drive-signals/heave-sine-1hz.toml")
        );
        // Not TOML, and blank: nothing rather than an error.
        let rec = with_meta(&[(metadata::SIGNAL_SPEC, "text", "[[[")]);
        assert_eq!(signal(&rec), None);
        let rec = with_meta(&[(metadata::RUN, "signal", "  ")]);
        assert_eq!(signal(&rec), None);
    }

    #[test]
    fn software_and_rig_from_their_records() {
        let rec = with_meta(&[
            (metadata::SOFTWARE, "name", "rigd"),
            (metadata::SOFTWARE, "version", "1.2.3"),
            (metadata::SOFTWARE, "git_describe", "v1.2.3-4-gabc"),
            (metadata::RIG_CONFIG, "toml", "name = \"mock-rig\"\n"),
            (metadata::RUN, "kind", "hold"),
        ]);
        let info = run_info(&rec, 0.002);
        assert_eq!(info.software.as_deref(), Some("rigd 1.2.3 (v1.2.3-4-gabc)"));
        assert_eq!(info.software_version.as_deref(), Some("1.2.3"));
        assert_eq!(info.rig.as_deref(), Some("mock-rig"));
        assert_eq!(info.rig_description, None);
        assert_eq!(info.kind.as_deref(), Some("hold"));
        assert_eq!((info.ticks, info.duration_s, info.summary), (0, 0.0, None));
    }
}
