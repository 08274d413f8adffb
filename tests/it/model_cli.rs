//! `rigctl model …` end to end: the binary against suspension-model.md's figures.

// Test code: a failed unwrap is a failed test.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use crate::support::cli::{path_str as s, rigctl, temp_dir, text};
use rigd::csv::CsvFile;
use rigd::metrics;

const RIG: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/rig-configs/lab-hexapod.toml");

/// Mount motion with a quintic fade-in: roll 1.5° at 0.3 Hz, sway 10 mm at 0.7 Hz, heave
/// 40 mm at 1.1 Hz, sampled every `dt` s for `duration` s.
fn mount_csv(dt: f64, duration: f64) -> String {
    let mut out =
        String::from("# synthetic test motion\ntime_s,mount_roll_deg,mount_sway_m,mount_heave_m\n");
    let n = (duration / dt).round() as usize;
    for k in 0..=n {
        let t = k as f64 * dt;
        let tau = (t / 5.0).min(1.0);
        let w = tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau);
        let tau2 = 2.0 * std::f64::consts::PI;
        out.push_str(&format!(
            "{t},{},{},{}\n",
            w * 1.5 * (tau2 * 0.3 * t).sin(),
            w * 0.01 * (tau2 * 0.7 * t).sin(),
            w * 0.04 * (tau2 * 1.1 * t + 1.0).sin()
        ));
    }
    out
}

#[test]
fn modes_print_the_section_6_figures_for_both_sets() {
    let o = rigctl(&["model", "modes", "--rig", RIG]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let out = text(&o.stdout);
    assert!(out.contains("suspension parameters: initial"), "{out}");
    let roll = out.lines().find(|l| l.starts_with("roll ")).unwrap();
    let vert = out.lines().find(|l| l.starts_with("vertical ")).unwrap();
    for want in ["0.22555", "0.26737", "1.41717", "0.21734", "4.601", "41.8"] {
        assert!(roll.contains(want), "{want} missing in {roll}");
    }
    for want in ["0.60542", "0.72802", "3.80394", "0.41505", "2.409", "3.55"] {
        assert!(vert.contains(want), "{want} missing in {vert}");
    }
    assert!(out.contains("numerical Jacobian"), "{out}");

    let o = rigctl(&["model", "modes", "--rig", RIG, "--params", "optimum"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let out = text(&o.stdout);
    let roll = out.lines().find(|l| l.starts_with("roll ")).unwrap();
    let vert = out.lines().find(|l| l.starts_with("vertical ")).unwrap();
    for want in ["0.20768", "0.35868", "5.158", "29.9"] {
        assert!(roll.contains(want), "{want} missing in {roll}");
    }
    for want in ["0.53193", "0.95377", "6.255"] {
        assert!(vert.contains(want), "{want} missing in {vert}");
    }
}

#[test]
fn unknown_parameter_set_and_missing_rig_are_clear_errors() {
    let o = rigctl(&["model", "modes", "--rig", RIG, "--params", "best"]);
    assert_eq!(o.status.code(), Some(2));
    let err = text(&o.stderr);
    assert!(
        err.contains("unknown suspension parameter set `best`"),
        "{err}"
    );
    let o = rigctl(&["model", "modes", "--rig", "/nonexistent/rig.toml"]);
    assert!(!o.status.success());
    assert!(text(&o.stderr).contains("/nonexistent/rig.toml"));
}

#[test]
fn roll_release_writes_the_response_and_summarises_section_8_2() {
    let dir = temp_dir("roll-release");
    let out = dir.join("roll.csv");
    let o = rigctl(&[
        "model",
        "release",
        "--rig",
        RIG,
        "--roll-deg",
        "5.7",
        "--out",
        s(&out),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let err = text(&o.stderr);
    for want in [
        "u0 = +19.761 mm",
        "first overshoot -2.3778° at 2.314 s",
        "zero crossings 1.358, 3.667, 5.968, 8.269 s",
        "damped period 4.610 s",
        "log decrement 1.745 → ζ 0.268",
        "within 5 % of 5.700° after 7.54 s",
        "within 5 % of 19.761 mm after 3.50 s",
    ] {
        assert!(err.contains(want), "`{want}` missing in:\n{err}");
    }
    let f = CsvFile::read(&out).unwrap();
    assert_eq!(f.headers, ["time_s", "boom_roll_deg", "boom_disp_mm"]);
    assert_eq!(f.rows.len(), 20_001);
    let cols = f
        .numeric_columns(&["time_s", "boom_roll_deg", "boom_disp_mm"])
        .unwrap();
    assert_eq!((cols[0][0], cols[1][0]), (0.0, 5.7));
    assert!((cols[2][0] - 19.761).abs() < 5e-4);
    assert!((cols[0][20_000] - 20.0).abs() < 1e-9);
    // The first overshoot is in the file too.
    let min = cols[1].iter().copied().fold(f64::INFINITY, f64::min);
    assert!((min + 2.378).abs() < 6e-4, "{min}");

    // Optimum set, CSV on stdout.
    let o = rigctl(&[
        "model",
        "release",
        "--rig",
        RIG,
        "--params",
        "optimum",
        "--roll-deg",
        "5.7",
        "--duration-s",
        "12",
        "--dt-s",
        "0.002",
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let err = text(&o.stderr);
    for want in [
        "u0 = +21.151 mm",
        "first overshoot -1.7048° at 2.591 s",
        "damped period 5.163 s",
        "log decrement 2.414 → ζ 0.359",
    ] {
        assert!(err.contains(want), "`{want}` missing in:\n{err}");
    }
    let f = CsvFile::parse("stdout", &text(&o.stdout)).unwrap();
    assert_eq!(f.rows.len(), 6_001);
}

#[test]
fn heave_release_summarises_section_8_3() {
    let o = rigctl(&["model", "release", "--rig", RIG, "--lift-mm", "50"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let err = text(&o.stderr);
    for want in [
        "raised 50.000 mm",
        "first overshoot -1.7645 mm at 1.207 s",
        "zero crossings 0.918",
        "log decrement 6.680 → ζ 0.728",
        "within 5 % of 50.000 mm after 0.80 s",
        "largest extremum +0.01276° at 1.390 s",
    ] {
        assert!(err.contains(want), "`{want}` missing in:\n{err}");
    }
    let o = rigctl(&[
        "model",
        "release",
        "--rig",
        RIG,
        "--params",
        "optimum",
        "--lift-mm",
        "50",
    ]);
    let err = text(&o.stderr);
    for want in [
        "first overshoot -0.0025 mm at 3.116 s",
        "zero crossings 2.812 s",
        "within 5 % of 50.000 mm after 1.32 s",
        "largest extremum +0.01856° at 1.497 s",
    ] {
        assert!(err.contains(want), "`{want}` missing in:\n{err}");
    }
}

#[test]
fn release_needs_exactly_one_kind_and_sane_steps() {
    let o = rigctl(&["model", "release", "--rig", RIG]);
    assert_eq!(o.status.code(), Some(2));
    let o = rigctl(&[
        "model",
        "release",
        "--rig",
        RIG,
        "--roll-deg",
        "5",
        "--lift-mm",
        "50",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let o = rigctl(&[
        "model",
        "release",
        "--rig",
        RIG,
        "--roll-deg",
        "5",
        "--dt-s",
        "0",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("dt_s = 0"), "{}", text(&o.stderr));
    let o = rigctl(&["model", "release", "--rig", RIG, "--lift-mm", "5000"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).contains("lift_m = 5"),
        "{}",
        text(&o.stderr)
    );
}

#[test]
fn simulate_writes_inputs_and_outputs_and_a_consistent_summary() {
    let dir = temp_dir("simulate");
    let input = dir.join("mount.csv");
    std::fs::write(&input, mount_csv(0.002, 30.0)).unwrap();
    let out = dir.join("boom.csv");
    let o = rigctl(&[
        "model",
        "simulate",
        "--rig",
        RIG,
        "--input",
        s(&input),
        "--out",
        s(&out),
        "--json",
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(text(&o.stderr).is_empty(), "{}", text(&o.stderr));
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(json["parameters"], "initial");
    assert_eq!(json["summary"]["samples"], 15_001);

    let f = CsvFile::read(&out).unwrap();
    assert_eq!(
        f.headers,
        [
            "time_s",
            "mount_roll_deg",
            "mount_sway_m",
            "mount_heave_m",
            "boom_roll_deg",
            "boom_disp_mm"
        ]
    );
    let cols = f
        .numeric_columns(&["mount_roll_deg", "boom_roll_deg", "boom_disp_mm"])
        .unwrap();
    assert_eq!(cols[1].len(), 15_001);
    // The input roll is echoed.
    assert!((metrics::peak(&cols[0]).unwrap() - 1.5).abs() < 1e-3);
    // The summary describes the output columns.
    let roll = &json["summary"]["boom_roll_deg"];
    let disp = &json["summary"]["boom_disp_mm"];
    let num = |v: &serde_json::Value| v.as_f64().unwrap();
    assert!((num(&roll["rms"]) - metrics::rms(&cols[1]).unwrap()).abs() < 1e-9);
    assert!((num(&roll["std_dev"]) - metrics::std_dev(&cols[1]).unwrap()).abs() < 1e-9);
    assert!((num(&roll["peak"]) - metrics::peak(&cols[1]).unwrap()).abs() < 1e-9);
    assert!((num(&disp["rms"]) - metrics::rms(&cols[2]).unwrap()).abs() < 1e-9);
    // 1.5° of frame roll at 0.3 Hz: |θ/φ_v| ≈ 1.0 (section 6 table), plus some sway input.
    let gain = num(&roll["peak"]) / 1.5;
    assert!(gain > 0.8 && gain < 1.4, "{gain}");
    // 40 mm of heave at 1.1 Hz: the boom centre lags, |u/z_v| ≈ 0.93.
    let ratio = num(&disp["peak"]) / 40.0;
    assert!(ratio > 0.8 && ratio < 1.1, "{ratio}");

    // Text summary on stderr, CSV on stdout when no --out is given.
    let o = rigctl(&[
        "model",
        "simulate",
        "--rig",
        RIG,
        "--params",
        "optimum",
        "--input",
        s(&input),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let err = text(&o.stderr);
    assert!(err.contains("parameters: optimum"), "{err}");
    assert!(
        err.contains("boom roll (deg):") && err.contains("RMS"),
        "{err}"
    );
    assert_eq!(
        CsvFile::parse("stdout", &text(&o.stdout))
            .unwrap()
            .rows
            .len(),
        15_001
    );
}

#[test]
fn simulate_refuses_bad_input_naming_file_line_and_column() {
    let dir = temp_dir("bad-input");
    let head = "time_s,mount_roll_deg,mount_sway_m,mount_heave_m\n";
    let cases = [
        (
            "nan.csv",
            format!("{head}0,0,0,0\n0.01,NaN,0,0\n0.02,0,0,0\n"),
            "line 3, column 2 (`mount_roll_deg`)",
        ),
        (
            "back.csv",
            format!("{head}0,0,0,0\n0.01,0,0,0\n0.005,0,0,0\n"),
            "line 4, column 1 (`time_s`): time 0.005 s does not increase",
        ),
        (
            "gap.csv",
            format!("{head}0,0,0,0\n0.01,0,0,0\n0.02,0,0,0\n0.04,0,0,0\n"),
            "line 5, column 1 (`time_s`): step",
        ),
        (
            "cols.csv",
            "time_s,mount_roll_deg,mount_heave_m\n0,0,0\n".to_string(),
            "missing column `mount_sway_m`",
        ),
        (
            "short.csv",
            format!("{head}0,0,0,0\n0.01,0,0,0\n"),
            "2 samples, at least 3",
        ),
        (
            "fields.csv",
            format!("{head}0,0,0,0\n0.01,0,0\n"),
            "line 3: expected 4 fields, found 3",
        ),
        (
            "coarse.csv",
            format!("{head}0,0,0,0\n0.1,0,0,0\n0.2,0,0,0\n"),
            "dt_s = 0.1",
        ),
    ];
    for (name, body, want) in cases {
        let path = dir.join(name);
        std::fs::write(&path, body).unwrap();
        let o = rigctl(&["model", "simulate", "--rig", RIG, "--input", s(&path)]);
        assert_eq!(o.status.code(), Some(2), "{name}");
        let err = text(&o.stderr);
        assert!(err.contains(want), "{name}: `{want}` missing in {err}");
        assert!(err.contains(name), "{name}: file not named in {err}");
    }
    let o = rigctl(&[
        "model",
        "simulate",
        "--rig",
        RIG,
        "--input",
        s(&dir.join("absent.csv")),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("absent.csv: cannot read"));
}

#[test]
fn simulate_warns_when_the_input_does_not_start_at_rest() {
    let dir = temp_dir("warn");
    let path = dir.join("abrupt.csv");
    let mut body = String::from("time_s,mount_roll_deg,mount_sway_m,mount_heave_m\n");
    for k in 0..200 {
        let t = k as f64 * 0.001;
        body.push_str(&format!("{t},{},0,0\n", 1.0 + 0.5 * t));
    }
    std::fs::write(&path, body).unwrap();
    let out = dir.join("o.csv");
    let o = rigctl(&[
        "model",
        "simulate",
        "--rig",
        RIG,
        "--input",
        s(&path),
        "--out",
        s(&out),
    ]);
    assert!(o.status.success());
    assert!(text(&o.stderr).contains("does not start level and at rest"));
}

#[test]
fn simulate_takes_a_drive_signal_spec_as_the_mount_motion() {
    let spec = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/drive-signals/roll-sine-0.5hz.toml"
    );
    let dir = temp_dir("simulate-spec");
    let out = dir.join("boom.csv");
    let o = rigctl(&[
        "model",
        "simulate",
        "--rig",
        RIG,
        "--input",
        spec,
        "--out",
        s(&out),
        "--json",
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    // 60 s at the rig's 500 Hz control rate.
    assert_eq!(json["summary"]["samples"], 30_001);
    let f = CsvFile::read(&out).unwrap();
    let cols = f
        .numeric_columns(&["mount_roll_deg", "mount_sway_m", "boom_roll_deg"])
        .unwrap();
    // The spec rolls 3° about the pivot itself, so the pivot does not sway.
    assert!((metrics::peak(&cols[0]).unwrap() - 3.0).abs() < 1e-6);
    assert!(metrics::peak(&cols[1]).unwrap() < 1e-9);
    // At 0.5 Hz pure frame roll, |θ/φ_v| is 0.357 for the initial set (section 6 table).
    let steady: Vec<f64> = cols[2][10_000..25_000].to_vec();
    let gain = metrics::peak(&steady).unwrap() / 3.0;
    assert!((gain - 0.357).abs() < 0.02, "{gain}");
    // A broken spec is an error naming the spec file.
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "rate_hz = 500\n[source]\nkind = \"nonsense\"\n").unwrap();
    let o = rigctl(&["model", "simulate", "--rig", RIG, "--input", s(&bad)]);
    assert!(!o.status.success());
    assert!(text(&o.stderr).contains("bad.toml"), "{}", text(&o.stderr));
}
