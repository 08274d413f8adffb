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

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;

    use super::*;
    use crate::record::message::{
        DrivesMsg, EventMsg, ImuMsg, LegsMsg, LvdtMsg, MeasuredPoseMsg, PoseMsg, PredictionMsg,
        StateMsg, TimingMsg,
    };
    use crate::record::reader::{Stamped, TickRow};
    use crate::record::{Event, EventKind, NamedCode, TickRecord};

    fn row(cycle: u64, state: &'static str) -> TickRow {
        let t = TickRecord {
            cycle,
            tick_time_ns: cycle * 2_000_000,
            state: NamedCode::new(1, state),
            ..TickRecord::default()
        };
        let legs = LegsMsg::from_array(cycle, t.tick_time_ns, [0.0; 6]);
        TickRow {
            log_time_ns: t.tick_time_ns,
            state: StateMsg::from_tick(&t),
            commanded: PoseMsg::from_tick(&t),
            measured: MeasuredPoseMsg::from_tick(&t),
            leg_setpoint: legs.clone(),
            leg_feedback: legs.clone(),
            following_error: legs,
            drives: DrivesMsg::from_tick(&t),
            imu: ImuMsg::from_tick(&t),
            lvdt: LvdtMsg::from_tick(&t),
            prediction: PredictionMsg::from_tick(&t),
            timing: TimingMsg::from_tick(&t),
        }
    }

    /// Ticks 0.. in the given states, `n` of each.
    fn recording(states: &[(&'static str, u64)]) -> Recording {
        let mut ticks = Vec::new();
        for &(s, n) in states {
            for _ in 0..n {
                ticks.push(row(ticks.len() as u64, s));
            }
        }
        Recording {
            ticks,
            ..Recording::default()
        }
    }

    fn release_event(cycle: u64, accepted: bool) -> Stamped<EventMsg> {
        let e = Event {
            cycle,
            tick_time_ns: cycle * 2_000_000,
            kind: EventKind::Command {
                command: RELEASE_COMMAND,
                accepted,
                detail: "",
            },
        };
        Stamped {
            log_time_ns: e.tick_time_ns,
            msg: EventMsg::from_event(&e),
        }
    }

    #[test]
    fn the_first_running_stretch_is_the_window() {
        let rec = recording(&[
            ("engaging", 10),
            ("running", 20),
            ("parking", 5),
            ("running", 3),
        ]);
        let mut warnings = Vec::new();
        let sel = select(&rec, Some("signal"), 0.002, &mut warnings).unwrap();
        assert_eq!(sel.range, 10..30);
        assert_eq!(sel.window.basis, WindowBasis::Running);
        assert_eq!(sel.window.cycles, (10, 29));
        assert!((sel.window.duration_s - 0.04).abs() < 1e-12);
        assert!((sel.window.start_s - 0.02).abs() < 1e-12);
        assert_eq!(warnings.len(), 1);
        assert!(
            warnings[0].contains("more than one stretch"),
            "{warnings:?}"
        );
    }

    #[test]
    fn release_marker_from_event_or_metadata() {
        let mut rec = recording(&[("engaging", 10), ("running", 20), ("parking", 5)]);
        let mut warnings = Vec::new();
        // A refused release is no marker; the metadata key is used instead.
        rec.events.push(release_event(12, false));
        rec.metadata.insert(
            metadata::RUN.to_string(),
            BTreeMap::from([(RELEASE_CYCLE_KEY.to_string(), " 15 ".to_string())]),
        );
        assert_eq!(release_cycle(&rec), Some(15));
        let sel = select(&rec, Some(RELEASE_KIND), 0.002, &mut warnings).unwrap();
        assert_eq!(
            (sel.range.clone(), sel.window.basis),
            (15..30, WindowBasis::Release)
        );
        // An accepted release event wins over the metadata, and marks a release run by itself.
        rec.events.push(release_event(20, true));
        let sel = select(&rec, None, 0.002, &mut warnings).unwrap();
        assert_eq!(sel.range, 20..30);
        assert!(warnings.is_empty(), "{warnings:?}");
        // A release before running starts: the whole running part.
        rec.events.clear();
        rec.events.push(release_event(3, true));
        assert_eq!(
            select(&rec, None, 0.002, &mut warnings).unwrap().range,
            10..30
        );
        // A release after it: the whole running part, and a warning.
        rec.events.clear();
        rec.events.push(release_event(32, true));
        let sel = select(&rec, None, 0.002, &mut warnings).unwrap();
        assert_eq!(
            (sel.range, sel.window.basis),
            (10..30, WindowBasis::Running)
        );
        assert!(warnings[0].contains("lies after"), "{warnings:?}");
    }

    #[test]
    fn no_running_part_names_the_states_seen() {
        let rec = recording(&[("parked", 3), ("engaging", 4), ("fault", 2)]);
        let note = select(&rec, None, 0.002, &mut Vec::new()).unwrap_err();
        assert_eq!(
            note,
            "no running part: no tick in state `running` (states recorded: parked → engaging → fault)"
        );
        let note = select(&Recording::default(), None, 0.002, &mut Vec::new()).unwrap_err();
        assert!(note.contains("no complete tick"), "{note}");
    }
}
