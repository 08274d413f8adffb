//! Choosing the part of a run the boom and tracking figures cover.
//!
//! * A signal or hold run: the ticks in state `running` — the played drive signal with its
//!   fades, without the engage move before it or the park after it, whose motion is the rig's
//!   own and not the test's.
//! * A release run (`run` metadata `kind = "release"`, or a release marker present): from the
//!   release instant to the end of `running`, i.e. the boom's free response — the part the
//!   paper's release RMSE (0.0146°, 1.3164 mm) is about. The release instant is the first
//!   accepted `release` command event (how the control loop's release request is recorded),
//!   else the `run` metadata `release_cycle`. Without either, the whole running part is used
//!   and a warning says so.
//!
//! Only the first contiguous stretch of `running` is used (one file holds one run); a second
//! one is reported as a warning.

use std::ops::Range;

use crate::record::message::{RecordedEvent, metadata};
use crate::record::reader::Recording;

use super::types::{Window, WindowBasis};

/// State name of the played part of a run.
pub const RUNNING: &str = "running";

/// Command name under which a release request is recorded.
pub const RELEASE_COMMAND: &str = "release";

/// `run` metadata key of the run kind; [`RELEASE_KIND`] marks a release test.
pub const KIND_KEY: &str = "kind";

/// Run kind of a step-release test.
pub const RELEASE_KIND: &str = "release";

/// `run` metadata key of the release tick counter (used when no release event is recorded).
pub const RELEASE_CYCLE_KEY: &str = "release_cycle";

/// The chosen window: its tick range in [`Recording::ticks`] and its description.
#[derive(Debug, Clone, PartialEq)]
pub struct Selection {
    /// Indices into the recording's ticks.
    pub range: Range<usize>,
    /// The window as reported.
    pub window: Window,
}

/// The release instant's tick counter, from an accepted `release` command event or the `run`
/// metadata.
pub fn release_cycle(rec: &Recording) -> Option<u64> {
    rec.events
        .iter()
        .find_map(|e| match &e.msg.event {
            RecordedEvent::Command {
                command, accepted, ..
            } if command == RELEASE_COMMAND && *accepted => Some(e.msg.cycle),
            _ => None,
        })
        .or_else(|| {
            rec.metadata
                .get(metadata::RUN)?
                .get(RELEASE_CYCLE_KEY)?
                .trim()
                .parse()
                .ok()
        })
}

/// Picks the window, or says why there is none. `period_s` is the tick period; warnings are
/// appended to `warnings`.
pub fn select(
    rec: &Recording,
    kind: Option<&str>,
    period_s: f64,
    warnings: &mut Vec<String>,
) -> Result<Selection, String> {
    let ticks = &rec.ticks;
    if ticks.is_empty() {
        return Err("no running part: the recording holds no complete tick".to_string());
    }
    let is_running = |i: usize| ticks[i].state.state == RUNNING;
    let Some(start) = (0..ticks.len()).find(|&i| is_running(i)) else {
        let mut seen: Vec<&str> = Vec::new();
        for t in ticks {
            if seen.last() != Some(&&*t.state.state) {
                seen.push(&t.state.state);
            }
        }
        return Err(format!(
            "no running part: no tick in state `{RUNNING}` (states recorded: {})",
            seen.join(" → ")
        ));
    };
    let end = (start..ticks.len())
        .find(|&i| !is_running(i))
        .unwrap_or(ticks.len());
    if (end..ticks.len()).any(is_running) {
        warnings.push(format!(
            "more than one stretch of `{RUNNING}`; the figures cover the first (cycles {}–{})",
            ticks[start].cycle(),
            ticks[end - 1].cycle()
        ));
    }
    let t0_ns = ticks[0].state.tick_time_ns;
    let make = |range: Range<usize>, basis, description: String| {
        let (a, b) = (&ticks[range.start], &ticks[range.end - 1]);
        Selection {
            window: Window {
                basis,
                description,
                cycles: (a.cycle(), b.cycle()),
                start_s: a.state.tick_time_ns.saturating_sub(t0_ns) as f64 * 1e-9,
                duration_s: range.len() as f64 * period_s,
                ticks: range.len(),
            },
            range,
        }
    };
    let marker = release_cycle(rec);
    let release_run = kind == Some(RELEASE_KIND) || marker.is_some();
    if !release_run {
        return Ok(make(
            start..end,
            WindowBasis::Running,
            "running part".into(),
        ));
    }
    let running = format!(
        "running part (cycles {}–{})",
        ticks[start].cycle(),
        ticks[end - 1].cycle()
    );
    let Some(cycle) = marker else {
        warnings.push(format!(
            "release run without a release marker (an accepted `{RELEASE_COMMAND}` command \
             event or `run` metadata `{RELEASE_CYCLE_KEY}`): the figures cover the whole {running}"
        ));
        return Ok(make(
            start..end,
            WindowBasis::Running,
            "running part".into(),
        ));
    };
    match (start..end).find(|&i| ticks[i].cycle() >= cycle) {
        Some(from) => Ok(make(
            from..end,
            WindowBasis::Release,
            format!("release window (from cycle {cycle} to the end of `{RUNNING}`)"),
        )),
        None => {
            warnings.push(format!(
                "the release at cycle {cycle} lies after the {running}: the figures cover the \
                 whole running part"
            ));
            Ok(make(
                start..end,
                WindowBasis::Running,
                "running part".into(),
            ))
        }
    }
}
