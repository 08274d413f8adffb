//! `rigctl report` and `rigctl compare` on recordings made with the real `Recorder`: the
//! table, JSON, the report folder (default and `--out`), the percent change, a cut-short
//! recording's warning line, and the error paths with their exit codes.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed step is a failed test

use std::path::Path;
use std::process::{Command, Output};

use crate::support::report_common::*;

fn rigctl(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rigctl"))
        .args(args)
        .output()
        .unwrap()
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8(bytes.to_vec()).unwrap()
}

fn arg(p: &Path) -> &str {
    p.to_str().unwrap()
}

const FILES: [&str; 10] = [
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
];

#[test]
fn report_prints_the_table_and_fills_the_default_folder() {
    let dir = temp_dir("cli-report");
    let run = Synth::default().record(&dir);
    let out = rigctl(&["report", arg(&run)]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let table = text(&out.stdout);
    assert!(table.starts_with("Run report: "), "{table}");
    for line in [
        "  roll RMS                            0.7040",
        "  displacement RMS                    70.600",
        "  analysed   running part: cycles 600–5599, 10.000 s",
        "  rig        lab-hexapod: ",
        "  lateness   p50 49.0 µs   p99 98.0 µs   max 99.0 µs",
    ] {
        assert!(table.contains(line), "missing {line:?} in\n{table}");
    }
    // <name>-report/ next to the recording.
    let stem = run.file_stem().unwrap().to_string_lossy().into_owned();
    let folder = run.with_file_name(format!("{stem}-report"));
    for f in FILES {
        assert!(
            folder.join(f).is_file(),
            "{f} missing in {}",
            folder.display()
        );
    }
    assert_eq!(
        std::fs::read_to_string(folder.join("report.txt")).unwrap(),
        table
    );
    let stderr = text(&out.stderr);
    assert!(stderr.contains("wrote 10 file(s)"), "{stderr}");
    assert_png(&folder.join("boom_roll.png"), (1200, 600));
    assert_svg(
        &folder.join("boom_roll.svg"),
        &["measured (IMU)", "predicted (model)"],
    );
}

#[test]
fn report_json_goes_to_stdout_and_out_names_the_folder() {
    let dir = temp_dir("cli-json");
    let run = Synth::default().record(&dir);
    let folder = dir.join("elsewhere");
    let out = rigctl(&["report", arg(&run), "--json", "--out", arg(&folder)]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let roll = &v["boom"]["roll"];
    assert!((roll["measured"]["rms"].as_f64().unwrap() - 0.704).abs() < 1e-9);
    assert_eq!(roll["unit"], "deg");
    let corr = roll["agreement"]["correlation"].as_f64().unwrap();
    assert!((corr - 0.3f64.cos()).abs() < 1e-9, "{corr}");
    assert_eq!(v["window"]["basis"], "running");
    assert_eq!(v["run"]["rig"], "lab-hexapod");
    assert_eq!(v["truncated"], false);
    for f in FILES {
        assert!(folder.join(f).is_file(), "{f}");
    }
    let saved: serde_json::Value =
        serde_json::from_slice(&std::fs::read(folder.join("report.json")).unwrap()).unwrap();
    assert_eq!(saved, v);
}

#[test]
fn compare_prints_the_percent_change() {
    let dir = temp_dir("cli-compare");
    let a = Synth {
        run_name: "initial",
        ..Synth::default()
    }
    .record(&dir);
    let b = Synth {
        run_name: "optimum",
        roll_measured_amp_deg: 0.6001 * 2f64.sqrt(),
        disp_measured_amp_mm: 61.8 * 2f64.sqrt(),
        ..Synth::default()
    }
    .record(&dir);
    let out = rigctl(&["compare", arg(&a), arg(&b)]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let table = text(&out.stdout);
    let row = table
        .lines()
        .find(|l| l.contains("boom roll RMS, measured (IMU)"))
        .unwrap();
    assert!(row.contains("0.7040") && row.contains("0.6001"), "{row}");
    assert!(row.trim_end().ends_with("-14.76 %"), "{row}");
    let row = table
        .lines()
        .find(|l| l.contains("centre displacement RMS, measured (LVDT)"))
        .unwrap();
    assert!(row.trim_end().ends_with("-12.46 %"), "{row}");

    let out = rigctl(&["compare", arg(&a), arg(&b), "--json"]);
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let fig = v["figures"]
        .as_array()
        .unwrap()
        .iter()
        .find(|f| f["key"] == "boom.roll.measured.rms")
        .unwrap();
    let change = fig["change_pct"].as_f64().unwrap();
    assert!(
        (change - 100.0 * (0.6001 - 0.704) / 0.704).abs() < 1e-9,
        "{change}"
    );
    assert_eq!(v["a"]["run_name"], "initial");
}

#[test]
fn a_killed_recording_is_reported_with_a_warning_first() {
    let dir = temp_dir("cli-cut");
    let finished = std::fs::read(Synth::default().record(&dir)).unwrap();
    let chunks = chunk_ticks(&finished);
    let mut ticks = 0;
    let cut = chunks
        .iter()
        .find_map(|&(end, n)| {
            ticks += n;
            (ticks > RUN_AT + 1000 && ticks < PARK_AT).then_some(end)
        })
        .unwrap();
    let killed = dir.join("killed.mcap");
    std::fs::write(&killed, &finished[..cut]).unwrap();
    let out = rigctl(&["report", arg(&killed), "--out", arg(&dir.join("r"))]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let table = text(&out.stdout);
    let first = table.lines().next().unwrap();
    assert!(first.starts_with("warning: recording cut short"), "{first}");
    assert!(table.contains("roll RMS"), "{table}");
    assert!(table.contains("Run summary: none"), "{table}");
}

#[test]
fn a_run_without_a_running_part_says_so() {
    let dir = temp_dir("cli-never-ran");
    let run = Synth {
        runs: false,
        ..Synth::default()
    }
    .record(&dir);
    let out = rigctl(&["report", arg(&run), "--out", arg(&dir.join("r"))]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let table = text(&out.stdout);
    assert!(
        table.contains("analysed   nothing: no running part"),
        "{table}"
    );
    assert!(text(&out.stderr).contains("wrote 2 file(s)"));
}

#[test]
fn bad_inputs_exit_1_naming_the_file() {
    let dir = temp_dir("cli-errors");
    let foreign = dir.join("foreign.mcap");
    std::fs::write(&foreign, "time_s,roll_deg\n0,1\n").unwrap();
    let missing = dir.join("missing.mcap");
    for (path, reason) in [
        (&foreign, "not an MCAP recording"),
        (&missing, "cannot read recording"),
    ] {
        for args in [
            vec!["report", arg(path)],
            vec!["compare", arg(path), arg(path)],
        ] {
            let out = rigctl(&args);
            assert_eq!(out.status.code(), Some(1), "{args:?}");
            let err = text(&out.stderr);
            assert!(err.contains(reason), "{err}");
            assert!(err.contains(arg(path)), "{err}");
            assert!(out.stdout.is_empty());
        }
    }
    // Nothing was written for the bad file.
    assert!(!dir.join("foreign-report").exists());
}
