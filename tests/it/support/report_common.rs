//! Shared helpers of the report tests: synthetic runs recorded with the real `Recorder`, whose
//! figures are known by hand, and PNG / SVG checks.
#![allow(clippy::unwrap_used, clippy::expect_used)] // shared test helpers

use std::f64::consts::{PI, TAU};
use std::path::{Path, PathBuf};

use rigd::record::{
    Event, EventKind, ImuSample, LoopTiming, LvdtSample, NamedCode, Prediction, Record, Recorder,
    RecorderOptions, RunMetadata, TickRecord, queue,
};

/// 2026-12-13T04:15:00Z.
pub const STARTED_UTC_NS: u64 = 1_797_135_300 * 1_000_000_000;
/// Injected-clock reading at that instant.
pub const CLOCK_AT_START_NS: u64 = 7_000_000_000;
/// 500 Hz.
pub const RATE_HZ: f64 = 500.0;
pub const PERIOD_NS: u64 = 2_000_000;

pub const PARKED: NamedCode = NamedCode::new(2, "parked");
pub const ENGAGING: NamedCode = NamedCode::new(3, "engaging");
pub const RUNNING: NamedCode = NamedCode::new(4, "running");
pub const PARKING: NamedCode = NamedCode::new(5, "parking");

/// Phases of the synthetic run, as tick counters: parked 0..100, engaging 100..600,
/// running 600..5600 (10 s), parking 5600..5900.
pub const ENGAGE_AT: u64 = 100;
pub const RUN_AT: u64 = 600;
pub const PARK_AT: u64 = 5600;
pub const END_AT: u64 = 5900;
/// Ticks never sent (as if the queue had dropped them), inside the parking part: 100 of them,
/// one of each lateness value.
pub const SKIPPED: std::ops::Range<u64> = 5700..5800;

/// Boom-roll sine frequency (5 whole periods in the running part, 3 in a release window).
pub const ROLL_HZ: f64 = 0.5;
/// Displacement and heave sine frequency.
pub const DISP_HZ: f64 = 1.0;

pub const DEG: f64 = PI / 180.0;

/// A synthetic run: measured boom roll `A_m sin ωt`, predicted `A_p sin(ωt − φ) + c`, the same
/// form for the displacement; platform roll and heave commanded as sines and measured
/// `lag_ticks` later; time t from the start of `running`.
#[derive(Debug, Clone)]
pub struct Synth {
    pub run_name: &'static str,
    pub kind: &'static str,
    pub roll_measured_amp_deg: f64,
    pub roll_predicted_amp_deg: f64,
    pub roll_phase_rad: f64,
    pub roll_offset_deg: f64,
    pub disp_measured_amp_mm: f64,
    pub disp_predicted_amp_mm: f64,
    pub disp_phase_rad: f64,
    pub disp_offset_mm: f64,
    pub platform_roll_amp_deg: f64,
    pub platform_heave_amp_mm: f64,
    pub lag_ticks: u64,
    /// Tick of an accepted `release` command event, if any.
    pub release_at: Option<u64>,
    /// False: the run never reaches `running` (engaging goes straight to parking).
    pub runs: bool,
    /// Recorder flush interval (small: many chunks to cut at).
    pub flush_interval_ns: u64,
}

impl Default for Synth {
    fn default() -> Self {
        Self {
            run_name: "roll-sine-0.5hz",
            kind: "signal",
            // RMS 0.704° and 70.6 mm measured: the paper's initial suspension.
            roll_measured_amp_deg: 0.704 * 2f64.sqrt(),
            roll_predicted_amp_deg: 0.9,
            roll_phase_rad: 0.3,
            roll_offset_deg: 0.05,
            disp_measured_amp_mm: 70.6 * 2f64.sqrt(),
            disp_predicted_amp_mm: 95.0,
            disp_phase_rad: 0.2,
            disp_offset_mm: -1.5,
            platform_roll_amp_deg: 2.0,
            platform_heave_amp_mm: 20.0,
            lag_ticks: 5,
            release_at: None,
            runs: true,
            flush_interval_ns: 200_000_000,
        }
    }
}

/// RMS about zero of `a sin(ωt) + c` over whole periods.
pub fn rms_sine(a: f64, c: f64) -> f64 {
    (a * a / 2.0 + c * c).sqrt()
}

/// RMSE of `b sin(ωt − φ) + c` against `a sin(ωt)` over whole periods.
pub fn rmse_sines(a: f64, b: f64, phi: f64, c: f64) -> f64 {
    (c * c + (a * a + b * b - 2.0 * a * b * phi.cos()) / 2.0).sqrt()
}

impl Synth {
    fn state(&self, k: u64) -> NamedCode {
        match k {
            k if k < ENGAGE_AT => PARKED,
            k if k < RUN_AT => ENGAGING,
            k if k < PARK_AT && self.runs => RUNNING,
            k if k < PARK_AT => ENGAGING,
            _ => PARKING,
        }
    }

    /// Tick `k`.
    pub fn tick(&self, k: u64) -> TickRecord {
        let t = (k as f64 - RUN_AT as f64) / RATE_HZ;
        let t_lag = t - self.lag_ticks as f64 / RATE_HZ;
        let (wr, wd) = (TAU * ROLL_HZ, TAU * DISP_HZ);
        let state = self.state(k);
        let in_run = state == RUNNING;
        // Outside the run the boom hangs tilted: figures that took these ticks would be off.
        let (roll_m, roll_p, disp_m, disp_p) = if in_run {
            (
                self.roll_measured_amp_deg * (wr * t).sin(),
                self.roll_predicted_amp_deg * (wr * t - self.roll_phase_rad).sin()
                    + self.roll_offset_deg,
                self.disp_measured_amp_mm * (wd * t).sin(),
                self.disp_predicted_amp_mm * (wd * t - self.disp_phase_rad).sin()
                    + self.disp_offset_mm,
            )
        } else {
            (3.0, -3.0, 150.0, -150.0)
        };
        let pose = |t: f64| {
            [
                0.0,
                0.0,
                self.platform_heave_amp_mm * 1e-3 * (wd * t).sin(),
                self.platform_roll_amp_deg * DEG * (wr * t).sin(),
                0.0,
                0.0,
            ]
        };
        TickRecord {
            cycle: k,
            tick_time_ns: CLOCK_AT_START_NS + k * PERIOD_NS,
            run_time_s: if in_run { t } else { 0.0 },
            state,
            commanded_pose: pose(t),
            measured_pose: pose(t_lag),
            fk_ok: true,
            imu: ImuSample {
                roll_rad: roll_m * DEG,
                pitch_rad: 0.0,
                valid: k >= ENGAGE_AT,
                age_s: 0.002,
            },
            lvdt: LvdtSample {
                disp_mm: disp_m,
                valid: true,
                age_s: 0.002,
            },
            prediction: Prediction {
                boom_roll_rad: roll_p * DEG,
                centre_disp_m: disp_p * 1e-3,
            },
            timing: LoopTiming {
                lateness_ns: (k % 100) as i64 * 1000,
                compute_ns: 100_000,
                overruns: 2 + k / 1000,
            },
            // As the control thread would copy the queue's counter: 3 before, 7 after 3000.
            queue_drops: if k < 3000 { 3 } else { 7 },
            ..TickRecord::default()
        }
    }

    fn event_before(&self, k: u64) -> Vec<Event> {
        let tick_time_ns = CLOCK_AT_START_NS + k * PERIOD_NS;
        let ev = |kind| Event {
            cycle: k,
            tick_time_ns,
            kind,
        };
        let change = |from, to, reason| {
            ev(EventKind::StateChange {
                from,
                to,
                reason: NamedCode::new(1, reason),
            })
        };
        let mut out = Vec::new();
        match k {
            50 => out.push(ev(EventKind::Command {
                command: "start_run",
                accepted: true,
                detail: "",
            })),
            ENGAGE_AT => out.push(change(PARKED, ENGAGING, "start_run")),
            RUN_AT if self.runs => out.push(change(ENGAGING, RUNNING, "at_start_pose")),
            PARK_AT => {
                out.push(ev(EventKind::Fault {
                    rule_id: "SAF-010",
                    reaction: NamedCode::new(2, "park_cat1"),
                    leg_index: Some(2),
                    value: 0.004,
                    limit: 0.003,
                    detail: "following error",
                }));
                let from = if self.runs { RUNNING } else { ENGAGING };
                out.push(change(from, PARKING, "fault"));
            }
            _ => {}
        }
        if self.release_at == Some(k) {
            out.push(ev(EventKind::Command {
                command: "release",
                accepted: true,
                detail: "roll",
            }));
        }
        out
    }

    /// Records the run into `dir` with the real recorder; returns the finished file.
    pub fn record(&self, dir: &Path) -> PathBuf {
        let (tx, rx) = queue(16_384);
        let spec = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/drive-signals/roll-sine-0.5hz.toml"
        ))
        .unwrap();
        let meta = RunMetadata {
            started_utc_ns: STARTED_UTC_NS,
            clock_at_start_ns: CLOCK_AT_START_NS,
            rig_config_toml: std::fs::read_to_string(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/rig-configs/lab-hexapod.toml"
            ))
            .unwrap(),
            signal_spec: spec,
            extra: vec![("kind".to_string(), self.kind.to_string())],
        };
        let options = RecorderOptions {
            flush_interval_ns: self.flush_interval_ns,
            ..RecorderOptions::default()
        };
        let handle = Recorder::start_with_options(dir, self.run_name, meta, rx, options).unwrap();
        for k in 0..END_AT {
            for e in self.event_before(k) {
                tx.try_send(Record::Event(e)).unwrap();
            }
            if SKIPPED.contains(&k) {
                continue;
            }
            tx.try_send(Record::Tick(self.tick(k))).unwrap();
        }
        let info = handle
            .finish(vec![("outcome".to_string(), "faulted".to_string())])
            .unwrap();
        assert_eq!(info.drops, 0);
        info.path
    }
}

/// A fresh, empty folder under the system temp dir.
pub fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir()
        .join("rigd-report-tests")
        .join(format!("{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// (end offset, `/rig/state` messages) of each chunk of a finished file, per the mcap crate.
pub fn chunk_ticks(finished: &[u8]) -> Vec<(usize, u64)> {
    let summary = mcap::Summary::read(finished).unwrap().unwrap();
    let state = summary
        .channels
        .values()
        .find(|c| c.topic == "/rig/state")
        .unwrap()
        .id;
    let mut chunks: Vec<_> = summary.chunk_indexes.iter().collect();
    chunks.sort_by_key(|c| c.chunk_start_offset);
    chunks
        .into_iter()
        .map(|c| {
            let n = summary
                .stream_chunk(finished, c)
                .unwrap()
                .filter(|m| m.as_ref().unwrap().channel.id == state)
                .count() as u64;
            ((c.chunk_start_offset + c.chunk_length) as usize, n)
        })
        .collect()
}

/// Asserts `path` is a PNG of `size` that decodes whole.
pub fn assert_png(path: &Path, size: (u32, u32)) {
    let bytes = std::fs::read(path).unwrap();
    assert!(
        bytes.starts_with(b"\x89PNG\r\n\x1a\n"),
        "{}: no PNG signature",
        path.display()
    );
    let decoder = png::Decoder::new(std::io::Cursor::new(&bytes));
    let mut reader = decoder.read_info().unwrap();
    let info = reader.info();
    assert_eq!((info.width, info.height), size, "{}", path.display());
    let mut buf = vec![0; reader.output_buffer_size()];
    let frame = reader.next_frame(&mut buf).unwrap();
    let pixels = &buf[..frame.buffer_size()];
    // Not blank: a white background with dark text and coloured lines.
    let distinct: std::collections::HashSet<&[u8]> = pixels.chunks(3).take(2_000_000).collect();
    assert!(
        distinct.len() > 10,
        "{}: {} colours",
        path.display(),
        distinct.len()
    );
}

/// Asserts `path` is an SVG document holding line series and the given labels.
pub fn assert_svg(path: &Path, labels: &[&str]) {
    let text = std::fs::read_to_string(path).unwrap();
    assert!(text.trim_start().starts_with("<svg"), "{}", path.display());
    assert!(text.trim_end().ends_with("</svg>"), "{}", path.display());
    let lines = text.matches("<polyline").count();
    assert!(lines >= 2, "{}: {lines} polylines", path.display());
    for l in labels {
        assert!(text.contains(l), "{}: no {l:?}", path.display());
    }
}
