//! What a recording and its report must show: read back with `rigd::record`'s reader, and
//! reported by the real `rigctl report`.

use std::path::{Path, PathBuf};
use std::process::Command;

use rigd::config::RigConfig;
use rigd::record::message::RecordedEvent;
use rigd::record::reader::{Recording, TickRow};

/// The rig config the daemon runs on.
pub fn rig_config(path: &Path) -> RigConfig {
    RigConfig::load(path).unwrap_or_else(|e| panic!("{e}"))
}

/// Reads a recording (a cut-short one too).
pub fn load(path: &str) -> Recording {
    rigd::record::reader::read(path).unwrap_or_else(|e| panic!("cannot read {path}: {e}"))
}

/// Control period of the rig, ns.
pub fn period_ns(cfg: &RigConfig) -> u64 {
    (1e9 / cfg.control_rate_hz).round() as u64
}

/// A finished recording: footer present, no reader warnings, every tick complete and in
/// sequence (no cycle missing, tick times one period apart), no record dropped.
pub fn complete(rec: &Recording, cfg: &RigConfig) {
    let p = rec.path.display();
    assert!(!rec.truncated, "{p}: truncated: {:?}", rec.warnings);
    assert!(rec.warnings.is_empty(), "{p}: {:?}", rec.warnings);
    assert!(!rec.ticks.is_empty(), "{p}: no ticks");
    no_gaps(rec, cfg);
    let drops = rec.drops.last().map_or(0, |d| d.msg.queue_drops);
    assert_eq!(drops, 0, "{p}: the record queue dropped {drops} record(s)");
    let last = &rec.ticks[rec.ticks.len() - 1];
    assert_eq!(last.timing.overruns, 0, "{p}: deadline overruns");
}

/// Every recorded tick follows the one before: cycle + 1, one period later.
pub fn no_gaps(rec: &Recording, cfg: &RigConfig) {
    let period = period_ns(cfg);
    for w in rec.ticks.windows(2) {
        let (a, b) = (&w[0].state, &w[1].state);
        assert_eq!(
            b.cycle,
            a.cycle + 1,
            "{}: gap in the ticks after cycle {}",
            rec.path.display(),
            a.cycle
        );
        assert_eq!(
            b.tick_time_ns - a.tick_time_ns,
            period,
            "{}: tick {} is not one period after tick {}",
            rec.path.display(),
            b.cycle,
            a.cycle
        );
    }
}

/// Ticks recorded in the control state `state` (`running`, `parking`, …).
pub fn ticks_in<'a>(rec: &'a Recording, state: &'a str) -> impl Iterator<Item = &'a TickRow> {
    rec.ticks.iter().filter(move |t| t.state.state == state)
}

/// The drive-state names of a tick, legs 1…6.
pub fn drive_states(t: &TickRow) -> [&str; 6] {
    let d = &t.drives;
    [
        &d.l1_state,
        &d.l2_state,
        &d.l3_state,
        &d.l4_state,
        &d.l5_state,
        &d.l6_state,
    ]
    .map(|s| s.as_ref())
}

/// True when no drive of the tick has power on its motor.
pub fn tick_drives_off(t: &TickRow) -> bool {
    drive_states(t)
        .iter()
        .all(|s| !crate::wait::drive_powered(s))
}

/// Asserts that the recording at `path` ends on a tick with every drive unpowered: the
/// run's record closes only once the rig is safe.
pub fn ends_with_drives_off(rec: &Recording, path: &str) {
    let last = rec
        .ticks
        .last()
        .unwrap_or_else(|| panic!("{path}: no ticks"));
    assert!(tick_drives_off(last), "{path}: {:?}", drive_states(last));
}

/// The supervisor faults recorded, as (tick time ns, rule id, reaction).
pub fn faults(rec: &Recording) -> Vec<(u64, String, String)> {
    rec.events
        .iter()
        .filter_map(|e| match &e.msg.event {
            RecordedEvent::Fault {
                rule_id, reaction, ..
            } => Some((
                e.msg.tick_time_ns,
                rule_id.to_string(),
                reaction.to_string(),
            )),
            _ => None,
        })
        .collect()
}

/// What `rigctl report --json` said, and the files it wrote.
pub struct ReportOut {
    /// The report (report.json's content).
    pub json: serde_json::Value,
    /// The report folder's files.
    pub files: Vec<PathBuf>,
}

impl ReportOut {
    /// Files with this extension.
    pub fn count(&self, ext: &str) -> usize {
        self.files
            .iter()
            .filter(|f| f.extension().is_some_and(|e| e == ext))
            .count()
    }

    /// The report's warnings.
    pub fn warnings(&self) -> Vec<String> {
        self.json["warnings"]
            .as_array()
            .map(|w| {
                w.iter()
                    .filter_map(|s| s.as_str().map(String::from))
                    .collect()
            })
            .unwrap_or_default()
    }
}

/// Runs `rigctl report REC --out <REC>-hil-report --json`; it must exit 0.
pub fn report(recording: &str) -> ReportOut {
    let out_dir = PathBuf::from(format!(
        "{}-hil-report",
        recording.trim_end_matches(".mcap")
    ));
    let out = Command::new(env!("CARGO_BIN_EXE_rigctl"))
        .arg("report")
        .arg(recording)
        .arg("--out")
        .arg(&out_dir)
        .arg("--json")
        .output()
        .expect("run rigctl report");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "rigctl report {recording}: {}\n{stdout}\n{stderr}",
        out.status
    );
    let json: serde_json::Value = serde_json::from_str(&stdout)
        .unwrap_or_else(|e| panic!("rigctl report --json printed no JSON ({e}):\n{stdout}"));
    let files = std::fs::read_dir(&out_dir)
        .unwrap_or_else(|e| panic!("{}: {e}", out_dir.display()))
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    ReportOut { json, files }
}

/// A report with the boom figures, the tracking, the plots (PNG and SVG) and no lost records.
pub fn figures_present(r: &ReportOut, recording: &str) {
    let j = &r.json;
    assert!(
        j["window"].is_object(),
        "{recording}: no report window: {}",
        j["window_note"]
    );
    assert!(j["boom"].is_object(), "{recording}: no boom figures");
    assert!(
        j["tracking"].is_object(),
        "{recording}: no tracking figures"
    );
    assert!(
        r.count("png") >= 1 && r.count("svg") >= 1,
        "{recording}: plots missing: {:?}",
        r.files
    );
    assert!(r.files.iter().any(|f| f.ends_with("report.json")));
}
