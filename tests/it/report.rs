//! Reports of synthetic runs recorded with the real `Recorder`, against figures computed by
//! hand: RMS of a sine A/√2, RMSE of two phase-shifted sines with an offset, correlation cos φ,
//! tracking error of a lagged sine, nearest-rank lateness percentiles; the release window;
//! compare's percent change (the paper's −14.76 %); plots as valid PNG and SVG; a recording
//! cut at a chunk boundary; and the error paths.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed step is a failed test

use std::f64::consts::TAU;

use rigd::report::{self, WindowBasis, plot};

use crate::support::report_common::*;

fn close(what: &str, got: f64, want: f64, tol: f64) {
    assert!(
        (got - want).abs() <= tol,
        "{what}: got {got}, want {want} (±{tol})"
    );
}

#[test]
fn boom_figures_over_the_running_part_match_the_sines() {
    let dir = temp_dir("figures");
    let s = Synth::default();
    let a = report::open(s.record(&dir)).unwrap();
    let r = &a.report;
    assert!(!r.truncated);
    assert!(r.warnings.is_empty(), "{:?}", r.warnings);

    let w = r.window.as_ref().unwrap();
    assert_eq!(w.basis, WindowBasis::Running);
    assert_eq!(w.cycles, (RUN_AT, PARK_AT - 1));
    assert_eq!(w.ticks, (PARK_AT - RUN_AT) as usize);
    close("window length", w.duration_s, 10.0, 1e-9);
    close("window start", w.start_s, RUN_AT as f64 / RATE_HZ, 1e-9);

    let b = r.boom.as_ref().unwrap();
    let roll = &b.roll;
    assert_eq!(roll.unit, "deg");
    assert_eq!(roll.measured.samples, 5000);
    // Measured: A sin ωt over 5 whole periods, RMS A/√2 = the paper's 0.704°.
    close("roll rms", roll.measured.rms.unwrap(), 0.704, 1e-9);
    close("roll std", roll.measured.std_dev.unwrap(), 0.704, 1e-9);
    close("roll mean", roll.measured.mean.unwrap(), 0.0, 1e-9);
    let peak = s.roll_measured_amp_deg;
    close("roll peak", roll.measured.peak.unwrap(), peak, peak * 1e-5);
    // Predicted: B sin(ωt − φ) + c: RMS √(B²/2 + c²), std B/√2, mean c.
    let (bp, c) = (s.roll_predicted_amp_deg, s.roll_offset_deg);
    close(
        "pred rms",
        roll.predicted.rms.unwrap(),
        rms_sine(bp, c),
        1e-9,
    );
    close(
        "pred std",
        roll.predicted.std_dev.unwrap(),
        bp / 2f64.sqrt(),
        1e-9,
    );
    close("pred mean", roll.predicted.mean.unwrap(), c, 1e-9);
    let ag = roll.agreement.unwrap();
    assert_eq!(ag.samples, 5000);
    let rmse = rmse_sines(s.roll_measured_amp_deg, bp, s.roll_phase_rad, c);
    close("roll rmse", ag.rmse, rmse, 1e-9);
    close(
        "roll correlation",
        ag.correlation.unwrap(),
        s.roll_phase_rad.cos(),
        1e-9,
    );
    let var_m = s.roll_measured_amp_deg.powi(2) / 2.0;
    close(
        "roll R²",
        ag.r_squared.unwrap(),
        1.0 - rmse * rmse / var_m,
        1e-9,
    );
    // The error is a sine of amplitude |A − B e^{−iφ}| plus c: its peak is near amplitude + |c|.
    let err_amp = (s.roll_measured_amp_deg.powi(2) + bp * bp
        - 2.0 * s.roll_measured_amp_deg * bp * s.roll_phase_rad.cos())
    .sqrt();
    close("roll max error", ag.max_error, err_amp + c.abs(), 1e-3);

    let d = &b.displacement;
    assert_eq!(d.unit, "mm");
    close("disp rms", d.measured.rms.unwrap(), 70.6, 1e-7);
    let (dp, dc) = (s.disp_predicted_amp_mm, s.disp_offset_mm);
    close(
        "disp pred rms",
        d.predicted.rms.unwrap(),
        rms_sine(dp, dc),
        1e-7,
    );
    let dag = d.agreement.unwrap();
    close(
        "disp rmse",
        dag.rmse,
        rmse_sines(s.disp_measured_amp_mm, dp, s.disp_phase_rad, dc),
        1e-7,
    );
    close(
        "disp correlation",
        dag.correlation.unwrap(),
        s.disp_phase_rad.cos(),
        1e-9,
    );

    // Spectrum: 5000 samples → 2048-sample segments; the roll sine's bin.
    let sp = b.roll_spectrum.unwrap();
    assert_eq!(sp.segment_len, 2048);
    close("resolution", sp.resolution_hz, RATE_HZ / 2048.0, 1e-12);
    close(
        "roll peak hz",
        sp.measured_peak_hz.unwrap(),
        ROLL_HZ,
        sp.resolution_hz,
    );
    close(
        "pred peak hz",
        sp.predicted_peak_hz.unwrap(),
        ROLL_HZ,
        sp.resolution_hz,
    );
}

#[test]
fn tracking_timing_drops_metadata_and_events() {
    let dir = temp_dir("tracking");
    let s = Synth::default();
    let r = report::open(s.record(&dir)).unwrap().report;

    // Measured = commanded delayed by τ: the error is a sine of amplitude 2A sin(ωτ/2).
    let tau = s.lag_ticks as f64 / RATE_HZ;
    let t = r.tracking.as_ref().unwrap();
    assert_eq!((t.samples, t.fk_failed), (5000, 0));
    let by = |name: &str| t.dofs.iter().find(|d| d.dof == name).unwrap();
    let (roll, heave) = (by("roll"), by("heave"));
    assert_eq!((roll.unit, heave.unit), ("deg", "mm"));
    let roll_amp = 2.0 * s.platform_roll_amp_deg * (TAU * ROLL_HZ * tau / 2.0).sin();
    close(
        "roll rms err",
        roll.rms_error.unwrap(),
        roll_amp / 2f64.sqrt(),
        1e-9,
    );
    close(
        "roll max err",
        roll.max_error.unwrap(),
        roll_amp,
        roll_amp * 1e-4,
    );
    close(
        "roll commanded rms",
        roll.commanded_rms.unwrap(),
        s.platform_roll_amp_deg / 2f64.sqrt(),
        1e-9,
    );
    let heave_amp = 2.0 * s.platform_heave_amp_mm * (TAU * DISP_HZ * tau / 2.0).sin();
    close(
        "heave rms err",
        heave.rms_error.unwrap(),
        heave_amp / 2f64.sqrt(),
        1e-9,
    );
    close(
        "heave max err",
        heave.max_error.unwrap(),
        heave_amp,
        heave_amp * 1e-4,
    );
    close("roll lag", roll.lag_ms.unwrap(), tau * 1000.0, 1e-9);
    close("heave lag", heave.lag_ms.unwrap(), tau * 1000.0, 1e-9);
    let surge = by("surge");
    assert_eq!((surge.rms_error, surge.lag_ms), (Some(0.0), None));

    // Lateness (k mod 100) µs over 5800 ticks (100 skipped): values 0…99, 58 ticks each.
    // Nearest rank: p50 is rank 2900 → 49 µs (58 · 50 = 2900), p99 rank 5742 → 98 µs.
    let tm = r.timing.unwrap();
    assert_eq!(tm.ticks, 5800);
    assert_eq!(
        (tm.lateness_p50_us, tm.lateness_p99_us, tm.lateness_max_us),
        (49.0, 98.0, 99.0)
    );
    assert_eq!((tm.compute_p50_us, tm.compute_max_us), (100.0, 100.0));
    // Overrun counter 2 + k/1000: 2 at the first tick, 7 at the last (5899).
    assert_eq!((tm.overruns, tm.overruns_since_start), (5, 7));

    // Queue counter 3, then 7 from tick 3000; 100 ticks never reached the file.
    assert_eq!(r.drops.queue_drops, 4);
    assert_eq!(r.drops.queue_drops_total, 7);
    assert_eq!((r.drops.missing_ticks, r.drops.gaps), (100, 1));

    let run = &r.run;
    assert_eq!(run.run_name.as_deref(), Some("roll-sine-0.5hz"));
    assert_eq!(run.kind.as_deref(), Some("signal"));
    assert_eq!(run.rig.as_deref(), Some("lab-hexapod"));
    assert!(run.signal.as_deref().unwrap().starts_with("Roll sine, 3°"));
    assert_eq!(
        run.software_version.as_deref(),
        Some(env!("CARGO_PKG_VERSION"))
    );
    assert_eq!(
        run.started_utc.as_deref(),
        Some("2026-12-13T04:15:00.000000000Z")
    );
    assert_eq!(run.ticks, 5800);
    assert_eq!(run.cycles, Some((0, END_AT - 1)));
    close("rate", run.control_rate_hz.unwrap(), RATE_HZ, 1e-9);
    close("duration", run.duration_s, END_AT as f64 / RATE_HZ, 1e-9);
    let states: Vec<(&str, usize)> = run
        .states
        .iter()
        .map(|s| (s.state.as_str(), s.ticks))
        .collect();
    assert_eq!(
        states,
        [
            ("parked", 100),
            ("engaging", 500),
            ("running", 5000),
            ("parking", 200)
        ]
    );
    assert_eq!(run.faults, 1);
    let summary = run.summary.as_ref().unwrap();
    assert_eq!(summary["outcome"], "faulted");

    let texts: Vec<&str> = r.events.iter().map(|e| e.text.as_str()).collect();
    assert_eq!(
        texts,
        [
            "command start_run accepted",
            "state parked -> engaging (start_run)",
            "state engaging -> running (at_start_pose)",
            "fault SAF-010 following error: value 0.004 limit 0.003 leg 3; reaction park_cat1",
            "state running -> parking (fault)",
        ]
    );
    close(
        "event time",
        r.events[2].time_s,
        RUN_AT as f64 / RATE_HZ,
        1e-12,
    );

    // The table carries the same figures.
    let text = r.to_text();
    assert!(text.starts_with("Run report: "), "{text}");
    assert!(text.contains("roll RMS"), "{text}");
    assert!(text.contains("0.7040"), "{text}");
    assert!(text.contains("70.600"), "{text}");
    assert!(
        text.contains("p50 49.0 µs   p99 98.0 µs   max 99.0 µs"),
        "{text}"
    );
}

#[test]
fn a_release_run_is_measured_from_the_release() {
    let dir = temp_dir("release");
    let s = Synth {
        run_name: "release-roll",
        kind: "release",
        release_at: Some(2600),
        ..Synth::default()
    };
    let r = report::open(s.record(&dir)).unwrap().report;
    let w = r.window.as_ref().unwrap();
    assert_eq!(w.basis, WindowBasis::Release);
    assert_eq!(w.cycles, (2600, PARK_AT - 1));
    close("length", w.duration_s, 6.0, 1e-9);
    // 3 whole roll periods from t = 4 s: the sine figures hold exactly again.
    let roll = r.boom.unwrap().roll;
    assert_eq!(roll.measured.samples, 3000);
    close("rms", roll.measured.rms.unwrap(), 0.704, 1e-9);
    close(
        "rmse",
        roll.agreement.unwrap().rmse,
        rmse_sines(
            s.roll_measured_amp_deg,
            s.roll_predicted_amp_deg,
            s.roll_phase_rad,
            s.roll_offset_deg,
        ),
        1e-9,
    );

    // Declared a release but without a marker: the whole running part, with a warning.
    let dir = temp_dir("release-unmarked");
    let s = Synth {
        kind: "release",
        ..Synth::default()
    };
    let r = report::open(s.record(&dir)).unwrap().report;
    assert_eq!(r.window.as_ref().unwrap().basis, WindowBasis::Running);
    assert_eq!(r.window.as_ref().unwrap().ticks, 5000);
    assert!(
        r.warnings
            .iter()
            .any(|w| w.contains("without a release marker")),
        "{:?}",
        r.warnings
    );
}

#[test]
fn a_run_that_never_ran_says_so() {
    let dir = temp_dir("never-ran");
    let s = Synth {
        runs: false,
        ..Synth::default()
    };
    let a = report::open(s.record(&dir)).unwrap();
    let r = &a.report;
    assert!(r.window.is_none() && r.boom.is_none() && r.tracking.is_none());
    assert!(a.series.is_none());
    let note = r.window_note.as_deref().unwrap();
    assert!(note.starts_with("no running part"), "{note}");
    assert!(note.contains("parked → engaging → parking"), "{note}");
    assert!(r.to_text().contains("analysed   nothing: no running part"));
    // Metadata, timing and events are still there.
    assert_eq!(r.timing.unwrap().ticks, 5800);
    assert_eq!(r.events.len(), 4);
    // The folder gets the report files but no plots.
    let out = dir.join("out");
    let files = report::write_dir(&a, &out).unwrap();
    assert_eq!(files, [out.join("report.json"), out.join("report.txt")]);
}

#[test]
fn compare_gives_the_papers_reduction() {
    let dir = temp_dir("compare");
    let initial = Synth {
        run_name: "initial",
        ..Synth::default()
    };
    // The re-tuned suspension: RMS roll 0.6001°, displacement 61.8 mm.
    let optimum = Synth {
        run_name: "optimum",
        roll_measured_amp_deg: 0.6001 * 2f64.sqrt(),
        disp_measured_amp_mm: 61.8 * 2f64.sqrt(),
        ..Synth::default()
    };
    let a = report::open(initial.record(&dir)).unwrap().report;
    let b = report::open(optimum.record(&dir)).unwrap().report;
    let c = report::compare(&a, &b);
    let row = |key: &str| c.figures.iter().find(|f| f.key == key).unwrap();
    let roll = row("boom.roll.measured.rms");
    close("a", roll.a.unwrap(), 0.704, 1e-9);
    close("b", roll.b.unwrap(), 0.6001, 1e-9);
    close("roll change", roll.change_pct.unwrap(), -14.76, 0.005);
    let disp = row("boom.displacement.measured.rms");
    close(
        "disp change",
        disp.change_pct.unwrap(),
        100.0 * (61.8 - 70.6) / 70.6,
        1e-7,
    );
    // Unchanged figures: 0 %.
    close(
        "same prediction",
        row("boom.roll.predicted.rms").change_pct.unwrap(),
        0.0,
        1e-9,
    );
    assert_eq!(row("drops.missing_ticks").change_pct, Some(0.0));
    let text = c.to_text();
    assert!(text.contains("-14.76 %"), "{text}");
    assert!(
        text.contains("initial") && text.contains("optimum"),
        "{text}"
    );
}

#[test]
fn plots_are_valid_png_and_svg() {
    let dir = temp_dir("plots");
    let a = report::open(Synth::default().record(&dir)).unwrap();
    let out = dir.join("report");
    let files = report::write_dir(&a, &out).unwrap();
    let names: Vec<String> = files
        .iter()
        .map(|f| f.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        names,
        [
            "report.json",
            "report.txt",
            "boom_roll.png",
            "boom_roll.svg",
            "centre_displacement.png",
            "centre_displacement.svg",
            "platform_tracking.png",
            "platform_tracking.svg",
            "boom_roll_psd.png",
            "boom_roll_psd.svg",
        ]
    );
    let (w, h) = plot::PLOT_SIZE_PX;
    for stem in [
        plot::BOOM_ROLL,
        plot::CENTRE_DISPLACEMENT,
        plot::BOOM_ROLL_PSD,
    ] {
        assert_png(&out.join(format!("{stem}.png")), (w, h));
    }
    assert_png(&out.join("platform_tracking.png"), (w, h * 3 / 2));
    assert_svg(
        &out.join("boom_roll.svg"),
        &["measured (IMU)", "predicted (model)", "boom roll (deg)"],
    );
    assert_svg(
        &out.join("centre_displacement.svg"),
        &["measured (LVDT)", "centre displacement (mm)"],
    );
    assert_svg(
        &out.join("platform_tracking.svg"),
        &[
            "commanded",
            "measured (FK)",
            "platform roll (deg)",
            "platform heave (mm)",
        ],
    );
    assert_svg(
        &out.join("boom_roll_psd.svg"),
        &["PSD (deg²/Hz)", "frequency (Hz)"],
    );
    // The JSON is the report.
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("report.json")).unwrap()).unwrap();
    let rms = json["boom"]["roll"]["measured"]["rms"].as_f64().unwrap();
    close("json rms", rms, 0.704, 1e-9);
    assert_eq!(
        std::fs::read_to_string(out.join("report.txt")).unwrap(),
        a.report.to_text()
    );
}

#[test]
fn a_recording_cut_at_a_chunk_boundary_is_reported_as_far_as_it_goes() {
    let dir = temp_dir("cut");
    let finished_path = Synth::default().record(&dir);
    let finished = std::fs::read(&finished_path).unwrap();
    let chunks = chunk_ticks(&finished);
    // The first chunk boundary inside the running part, past 2 s of it.
    let mut ticks = 0;
    let (cut, ticks_kept) = chunks
        .iter()
        .find_map(|&(end, n)| {
            ticks += n;
            (ticks > RUN_AT + 1000 && ticks < PARK_AT).then_some((end, ticks))
        })
        .unwrap();
    let path = dir.join("killed.mcap");
    std::fs::write(&path, &finished[..cut]).unwrap();
    let r = report::open(&path).unwrap().report;
    assert!(r.truncated);
    assert!(
        r.warnings[0].starts_with("recording cut short"),
        "{:?}",
        r.warnings
    );
    assert!(r.to_text().starts_with("warning: recording cut short"));
    assert_eq!(r.run.ticks as u64, ticks_kept);
    assert!(r.run.summary.is_none());
    // The window is the running ticks read: from RUN_AT to the last tick kept.
    let w = r.window.as_ref().unwrap();
    assert_eq!(w.cycles, (RUN_AT, ticks_kept - 1));
    assert_eq!(w.ticks as u64, ticks_kept - RUN_AT);
    assert!(r.boom.unwrap().roll.measured.rms.is_some());
    assert!(
        r.to_text()
            .contains("Run summary: none (the recording was not finished)")
    );

    // Cut a little into the next chunk too: the same ticks, still a report.
    let path = dir.join("killed-mid-chunk.mcap");
    std::fs::write(&path, &finished[..cut + 100]).unwrap();
    let r2 = report::open(&path).unwrap().report;
    assert!(r2.truncated);
    assert_eq!(r2.run.ticks as u64, ticks_kept);
}

#[test]
fn unreadable_and_foreign_files_are_errors_naming_the_file() {
    let dir = temp_dir("errors");
    let missing = dir.join("no-such-run.mcap");
    let e = report::open(&missing).unwrap_err().to_string();
    assert!(e.starts_with("cannot read recording"), "{e}");
    assert!(e.contains("no-such-run.mcap"), "{e}");

    let text = dir.join("notes.mcap");
    std::fs::write(&text, "operator notes, not a recording\n").unwrap();
    let e = report::open(&text).unwrap_err().to_string();
    assert!(e.starts_with("not an MCAP recording"), "{e}");
    assert!(e.contains("notes.mcap"), "{e}");

    let empty = dir.join("empty.mcap");
    std::fs::write(&empty, b"").unwrap();
    let e = report::open(&empty).unwrap_err();
    assert!(matches!(e, report::Error::Empty { .. }), "{e}");
    assert!(e.to_string().contains("empty.mcap"), "{e}");

    // A folder cannot hold the report where a file is.
    let a = report::open(Synth::default().record(&dir)).unwrap();
    let blocked = dir.join("blocked");
    std::fs::write(&blocked, b"x").unwrap();
    let e = report::write_dir(&a, &blocked).unwrap_err().to_string();
    assert!(e.starts_with("cannot create report folder"), "{e}");
    assert!(e.contains("blocked"), "{e}");
}
