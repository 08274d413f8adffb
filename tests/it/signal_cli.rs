//! `rigctl signal …` end to end: show, export, gen-field-log and the error paths.

// Test helpers outside #[test] fns fail loudly on broken fixtures; that is the point.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;

use crate::support::cli::{rigctl, stderr, stdout, temp_dir};
use rigd::csv::CsvFile;

fn repo(path: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join(path)
        .display()
        .to_string()
}

/// The number after `label` on the line of DOF `dof` in `show` output, by column index.
fn stat(out: &str, dof: &str, column: usize) -> f64 {
    let line = out
        .lines()
        .find(|l| l.split_whitespace().next() == Some(dof))
        .unwrap_or_else(|| panic!("no {dof} line in\n{out}"));
    let numbers: Vec<f64> = line
        .split_whitespace()
        .filter_map(|w| w.parse().ok())
        .collect();
    numbers[column]
}

#[test]
fn show_reports_duration_rate_and_sine_statistics() {
    let o = rigctl(&[
        "signal",
        "show",
        &repo("drive-signals/roll-sine-0.5hz.toml"),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(
        out.contains("duration: 60.000 s at 500 Hz (30001 samples)"),
        "{out}"
    );
    // 3° at 0.5 Hz with 5 s raised-cosine fades (mean w² of a fade = 3/8) over 60 s.
    let rms = 3.0 / 2f64.sqrt() * ((50.0 + 2.0 * 5.0 * 3.0 / 8.0) / 60.0f64).sqrt();
    assert!((stat(&out, "roll", 0) - rms).abs() < 1e-3, "{out}");
    assert!((stat(&out, "roll", 1) - 3.0).abs() < 1e-3);
    let w = std::f64::consts::PI;
    assert!((stat(&out, "roll", 2) - 3.0 * w).abs() < 0.01);
    assert!(
        (stat(&out, "roll", 4) - 0.5).abs() < 0.01,
        "dominant frequency"
    );
    // Rolling about the pivot 1 m up swings the {P} origin sideways: sway ≈ sin(roll)·1 m.
    assert!(
        (stat(&out, "sway", 1) - 3f64.to_radians().sin()).abs() < 1e-4,
        "{out}"
    );
}

#[test]
fn export_writes_file_unit_columns_at_the_requested_rate() {
    let dir = temp_dir("export");
    let out = dir.join("poses.csv");
    let o = rigctl(&[
        "signal",
        "export",
        &repo("drive-signals/heave-sine-1hz.toml"),
        "--rate",
        "100",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = CsvFile::read(&out).unwrap();
    assert_eq!(
        csv.headers,
        [
            "time_s",
            "surge_m",
            "sway_m",
            "heave_m",
            "roll_deg",
            "pitch_deg",
            "yaw_deg"
        ]
    );
    assert_eq!(csv.rows.len(), 6001);
    let cols = csv
        .numeric_columns(&["time_s", "heave_m", "roll_deg"])
        .unwrap();
    for k in (1000..5000).step_by(113) {
        let t = cols[0][k];
        assert!((t - k as f64 / 100.0).abs() < 1e-12);
        let expected = 0.04 * (std::f64::consts::TAU * t).sin();
        assert!((cols[1][k] - expected).abs() < 1e-12, "t = {t}");
        assert_eq!(cols[2][k], 0.0);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn gen_field_log_writes_a_decodable_capture() {
    let dir = temp_dir("gen");
    let out = dir.join("f.sbg");
    let o = rigctl(&[
        "signal",
        "gen-field-log",
        "--out",
        out.to_str().unwrap(),
        "--seconds",
        "10",
        "--seed",
        "4",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    // 2000 EKF_EULER (49 B), 500 SHIP_MOTION (55 B), 10 STATUS (36 B) frames.
    let len = std::fs::metadata(&out).unwrap().len();
    assert_eq!(len, 2000 * 49 + 500 * 55 + 10 * 36);
    let spec = dir.join("s.toml");
    std::fs::write(&spec, "[source]\nkind = \"sbg\"\nfile = \"f.sbg\"\n").unwrap();
    let o = rigctl(&["signal", "show", spec.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    // Heave is valid after 2 s; the replay spans 2 s … 9.98 s of the log.
    assert!(stdout(&o).contains("duration: 7.980 s"), "{}", stdout(&o));
    let o = rigctl(&[
        "signal",
        "gen-field-log",
        "--out",
        out.to_str().unwrap(),
        "--seconds",
        "0.2",
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("--seconds"), "{}", stderr(&o));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn shipped_field_log_is_what_the_generator_writes() {
    let dir = temp_dir("shipped");
    let out = dir.join("h.sbg");
    let o = rigctl(&["signal", "gen-field-log", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let shipped = std::fs::read(repo("drive-signals/hongze-synthetic.sbg")).unwrap();
    let fresh = std::fs::read(&out).unwrap();
    assert_eq!(shipped.len(), fresh.len());
    let a = rigd::drivers::sbg::decode_capture(&shipped);
    let b = rigd::drivers::sbg::decode_capture(&fresh);
    assert_eq!(a.logs.len(), b.logs.len());
    for ((ta, ea), (tb, eb)) in a.ekf_euler().zip(b.ekf_euler()) {
        assert_eq!(ta, tb);
        // Same generator, seed and defaults: identical up to libm rounding on other hosts.
        assert!((ea.roll_rad - eb.roll_rad).abs() < 1e-6);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_specs_and_files_fail_naming_file_and_line_or_key() {
    let dir = temp_dir("bad");
    let spec = dir.join("s.toml");
    let spec_name = spec.display().to_string();
    let run = |text: &str| {
        std::fs::write(&spec, text).unwrap();
        rigctl(&["signal", "show", spec.to_str().unwrap()])
    };
    let o = run(
        "[source]\nkind = \"synthetic\"\nduration_s = 5\n[[source.components]]\nkind = \"sine\"\ndof = \"roll\"\namplitude_deg = 1\nfrequency_hz = 1\nphase = 3\n",
    );
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains(&format!("{spec_name}:4:1: unknown field `phase`")),
        "{}",
        stderr(&o)
    );
    let o = run(
        "[source]\nkind = \"synthetic\"\nduration_s = 5\n[[source.components]]\nkind = \"wobble\"\n",
    );
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("unknown variant `wobble`"),
        "{}",
        stderr(&o)
    );
    let o = run(
        "[source]\nkind = \"csv\"\nfile = \"x.csv\"\n\n[[steps]]\nkind = \"fade\"\nfade_in_s = -1\n",
    );
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains(&format!(
            "{spec_name}:5: steps[0].fade_in_s: = -1 must be a number ≥ 0"
        )),
        "{}",
        stderr(&o)
    );
    // CSV problems name the CSV file, line and column.
    let csv = dir.join("x.csv");
    let csv_name = csv.display().to_string();
    let ok_spec = "[source]\nkind = \"csv\"\nfile = \"x.csv\"\n";
    for (text, expected) in [
        (
            "time_s,roll_deg\n0,1\n0.1,NaN\n",
            format!("{csv_name}: line 3, column 2 (`roll_deg`)"),
        ),
        (
            "time_s,roll_deg\n0,1\n0,2\n",
            format!("{csv_name}: line 3, column 1 (`time_s`): time 0 s does not increase"),
        ),
        (
            "time_s,roll_parsec\n0,1\n1,2\n",
            format!("{csv_name}: line 1, column 2 (`roll_parsec`): unknown unit `parsec`"),
        ),
        (
            "time_s,wobble_m\n0,1\n1,2\n",
            format!("{csv_name}: line 1, column 2 (`wobble_m`): unknown DOF `wobble`"),
        ),
        ("", format!("{csv_name}: empty file")),
    ] {
        std::fs::write(&csv, text).unwrap();
        let o = run(ok_spec);
        assert!(!o.status.success(), "{text:?} was accepted");
        assert!(stderr(&o).contains(&expected), "{text:?}: {}", stderr(&o));
    }
    let o = rigctl(&["signal", "show", dir.join("missing.toml").to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("missing.toml: cannot read"),
        "{}",
        stderr(&o)
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn check_passes_shipped_specs_and_fails_with_readable_spans() {
    let rig = repo("rig-configs/lab-hexapod.toml");
    let o = rigctl(&[
        "signal",
        "check",
        &repo("drive-signals/roll-sine-0.5hz.toml"),
        "--rig",
        &rig,
    ]);
    assert!(o.status.success(), "{}{}", stdout(&o), stderr(&o));
    let out = stdout(&o);
    assert!(out.contains("OK: every sample within every limit"), "{out}");
    assert!(out.contains("leg speed ≤"), "{out}");
    let dir = temp_dir("check");
    let spec = dir.join("far.toml");
    // Roll 15° with heave 0.2 m: legs 2 and 3 beyond 2.00 m (kinematics notes, example 8).
    std::fs::write(
        &spec,
        "rate_hz = 250\n[source]\nkind = \"synthetic\"\nduration_s = 20\n[[source.components]]\nkind = \"step\"\ndof = \"roll\"\namplitude_deg = 15\nstart_s = 1\nrise_time_s = 10\n[[source.components]]\nkind = \"step\"\ndof = \"heave\"\namplitude_m = 0.2\nstart_s = 1\nrise_time_s = 10\n",
    )
    .unwrap();
    let o = rigctl(&["signal", "check", spec.to_str().unwrap(), "--rig", &rig]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(
        out.contains("note: ") && out.contains("checked at the rig's control rate 500 Hz"),
        "{out}"
    );
    assert!(out.contains("FAILED: 2 violation span(s)"), "{out}");
    let lines: Vec<&str> = out
        .lines()
        .filter(|l| l.contains("leg length ≤ max"))
        .collect();
    assert!(
        lines
            .iter()
            .any(|l| l.contains("leg 2") && l.contains("worst 2.0499 m")),
        "{out}"
    );
    assert!(
        lines
            .iter()
            .any(|l| l.contains("leg 3") && l.contains("worst 2.1224 m")),
        "{out}"
    );
    let o = rigctl(&[
        "signal",
        "check",
        spec.to_str().unwrap(),
        "--rig",
        dir.join("nope.toml").to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("nope.toml: cannot read"),
        "{}",
        stderr(&o)
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
