//! The bad-input matrix of `tests/it/BAD_INPUT.md`: one test per row. Each feeds one kind of
//! malformed input from outside (rig config, signal spec, CSV, sbgECom capture, Modbus
//! reply, API request line) and asserts the exact error kind and that the message names
//! the file and the line, column or key. The last test checks that every test the table
//! names exists, so the table cannot rot.

// Test helpers outside #[test] fns fail loudly on broken fixtures; that is the point.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use crate::support::sbg_fixtures;

use std::path::{Path, PathBuf};
use std::time::Duration;

use rigd::api::ErrorCode;
use rigd::api::protocol::{MAX_REQUEST_LINE_BYTES, decode_request};
use rigd::config::{ConfigError, RegisterKind, RegisterType, RigConfig, WordOrder};
use rigd::csv::{CsvError, CsvFile};
use rigd::drivers::modbus::{DaqClient, DaqError, ExceptionCode, LinkFailure, PollSettings};
use rigd::drivers::sbg::{Log, decode_capture, encode};
use rigd::signal::csv_source::csv_signal;
use rigd::signal::field_log::{FieldLogConfig, synthetic_field_log};
use rigd::signal::resample::MAX_SAMPLES;
use rigd::signal::{SignalError, SignalSpec};
use tokio::io::{AsyncReadExt, AsyncWriteExt};

const LAB: &str = include_str!("../../rig-configs/lab-hexapod.toml");
const CFG: &str = "rig-configs/x.toml";
const SPEC: &str = "specs/x.toml";

/// A fresh folder for one test's files.
fn temp_dir(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("rigd-bad-input-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// 1-based line of the first line of `text` that starts with `prefix`.
fn line_of(text: &str, prefix: &str) -> usize {
    text.lines()
        .position(|l| l.starts_with(prefix))
        .unwrap_or_else(|| panic!("no line starts with {prefix:?}"))
        + 1
}

/// The lab config with one exact piece of text replaced (the piece must occur once).
fn lab_with(from: &str, to: &str) -> String {
    assert_eq!(LAB.matches(from).count(), 1, "{from:?} must occur once");
    LAB.replacen(from, to, 1)
}

/// Expects a parse error; returns (line, column, message) after checking the text names
/// the file at that position.
fn config_parse_error(text: &str) -> (usize, usize, String) {
    match RigConfig::from_toml_str(CFG, text) {
        Err(e @ ConfigError::Parse { .. }) => {
            let shown = e.to_string();
            let ConfigError::Parse {
                line,
                column,
                message,
                ..
            } = e
            else {
                unreachable!()
            };
            assert!(
                shown.starts_with(&format!("{CFG}:{line}:{column}: ")),
                "{shown}"
            );
            (line, column, message)
        }
        other => panic!("expected a parse error, got {other:?}"),
    }
}

// ---------------------------------------------------------------- rig configs

#[test]
fn config_empty_file_names_the_first_missing_key() {
    let (_, _, message) = config_parse_error("");
    assert!(message.contains("missing field `schema`"), "{message}");
}

#[test]
fn config_missing_table_is_named() {
    let start = LAB.find("[actuators]").unwrap();
    let end = LAB.find("[workspace]").unwrap();
    let text = format!("{}{}", &LAB[..start], &LAB[end..]);
    let (_, _, message) = config_parse_error(&text);
    assert!(message.contains("missing field `actuators`"), "{message}");
}

#[test]
fn config_missing_key_names_the_key_and_its_table_line() {
    let text = lab_with("max_jerk_m_per_s3 = 100.0\n", "");
    let (line, _, message) = config_parse_error(&text);
    assert!(
        message.contains("missing field `max_jerk_m_per_s3`"),
        "{message}"
    );
    assert_eq!(line, line_of(&text, "[actuators]"));
}

#[test]
fn config_duplicate_key_names_the_second_occurrence() {
    let text = lab_with("rate_hz = 500.0", "rate_hz = 500.0\nrate_hz = 250.0");
    let (line, column, message) = config_parse_error(&text);
    assert_eq!(message, "duplicate key");
    assert_eq!((line, column), (line_of(&text, "rate_hz = 250.0"), 1));
}

#[test]
fn config_duplicate_table_names_its_second_header() {
    let text = format!("{LAB}\n[control]\nrate_hz = 250.0\n");
    let (line, column, message) = config_parse_error(&text);
    assert_eq!(message, "duplicate key");
    // Line and column point at the name inside the second header.
    assert_eq!((line, column), (text.lines().count() - 1, 2));
}

#[test]
fn config_syntax_error_mid_file_names_line_and_column() {
    let text = lab_with("name = \"lab-hexapod\"", "name = \"lab-hexapod");
    let (line, column, message) = config_parse_error(&text);
    // The string runs to the end of its line, where the closing quote is missing.
    assert_eq!((line, column), (line_of(&text, "name = "), 20), "{message}");
    assert!(message.contains("expected `\"`"), "{message}");
}

#[test]
fn config_integer_too_large_for_toml_names_its_line() {
    let text = lab_with("bitrate = 1000000", "bitrate = 99999999999999999999");
    let (line, column, message) = config_parse_error(&text);
    assert_eq!(
        (line, column),
        (line_of(&text, "bitrate = "), 11),
        "{message}"
    );
    assert!(message.contains("expected i64"), "{message}");
}

#[test]
fn config_not_utf8_is_an_io_error_naming_the_file() {
    let dir = temp_dir("config-utf8");
    let path = dir.join("latin1.toml");
    std::fs::write(&path, b"name = \"r\xe9glage\"\n").unwrap();
    let err = RigConfig::load(&path).unwrap_err();
    assert!(matches!(err, ConfigError::Io { .. }), "{err:?}");
    let shown = err.to_string();
    assert!(
        shown.starts_with(&format!("{}: cannot read: ", path.display())),
        "{shown}"
    );
    assert!(shown.contains("UTF-8"), "{shown}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn config_directory_given_as_file_is_an_io_error_naming_it() {
    let dir = temp_dir("config-dir");
    let err = RigConfig::load(&dir).unwrap_err();
    assert!(matches!(err, ConfigError::Io { .. }), "{err:?}");
    assert!(
        err.to_string()
            .starts_with(&format!("{}: cannot read: ", dir.display())),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

// ---------------------------------------------------------------- signal specs

fn spec(text: &str) -> Result<SignalSpec, SignalError> {
    SignalSpec::from_toml_str(SPEC, text, Path::new("specs"))
}

const SINE: &str = "[source]\nkind = \"synthetic\"\nduration_s = 2\n\n[[source.components]]\nkind = \"sine\"\ndof = \"roll\"\namplitude_deg = 1\nfrequency_hz = 1\n";

/// Expects `SignalError::Invalid`; checks file, line and key and returns the message.
fn spec_invalid(text: &str, line: usize, key: &str) -> String {
    match spec(text) {
        Err(SignalError::Invalid {
            file,
            line: l,
            key: k,
            message,
        }) => {
            assert_eq!(
                (file.as_str(), l, k.as_str()),
                (SPEC, line, key),
                "{message}"
            );
            message
        }
        other => panic!("expected an invalid-value error, got {other:?}"),
    }
}

/// Expects `SignalError::Parse` at `line`; returns the message.
fn spec_parse(text: &str, line: usize) -> String {
    match spec(text) {
        Err(e @ SignalError::Parse { .. }) => {
            let shown = e.to_string();
            let SignalError::Parse {
                line: l, column, ..
            } = e
            else {
                unreachable!()
            };
            assert_eq!(l, line, "{shown}");
            assert!(
                shown.starts_with(&format!("{SPEC}:{line}:{column}: ")),
                "{shown}"
            );
            shown
        }
        other => panic!("expected a parse error, got {other:?}"),
    }
}

#[test]
fn spec_unknown_source_kind_lists_the_known_ones() {
    let m = spec_parse("[source]\nkind = \"mcap\"\n", 2);
    assert!(
        m.contains("unknown variant `mcap`") && m.contains("synthetic"),
        "{m}"
    );
}

#[test]
fn spec_unknown_step_kind_names_its_line() {
    let text = format!("{SINE}\n[[steps]]\nkind = \"smooth\"\n");
    let m = spec_parse(&text, line_of(&text, "kind = \"smooth\""));
    assert!(
        m.contains("unknown variant `smooth`") && m.contains("lowpass"),
        "{m}"
    );
}

#[test]
fn spec_unknown_key_names_the_key() {
    let text = SINE.replace("frequency_hz = 1", "frequency_hz = 1\nphase = 3");
    let m = spec_parse(&text, line_of(&text, "[[source.components]]"));
    assert!(m.contains("unknown field `phase`"), "{m}");
}

#[test]
fn spec_wrong_value_type_points_at_the_value() {
    let text = format!("rate_hz = \"fast\"\n{SINE}");
    let m = spec_parse(&text, 1);
    assert!(
        m.starts_with(&format!(
            "{SPEC}:1:11: invalid type: string \"fast\", expected f64"
        )),
        "{m}"
    );
}

#[test]
fn spec_nan_amplitude_names_the_component_key() {
    let text = SINE.replace("amplitude_deg = 1", "amplitude_deg = nan");
    let m = spec_invalid(
        &text,
        line_of(&text, "[[source.components]]"),
        "source.components[0].amplitude_deg",
    );
    assert!(m.contains("must be finite"), "{m}");
}

#[test]
fn spec_negative_duration_names_the_source_key() {
    let text = SINE.replace("duration_s = 2", "duration_s = -5");
    let m = spec_invalid(&text, 1, "source.duration_s");
    assert!(m.contains("-5") && m.contains("positive"), "{m}");
}

#[test]
fn spec_cutoff_above_nyquist_names_the_step_and_its_line() {
    let text = format!(
        "rate_hz = 100\n{SINE}\n[[steps]]\nkind = \"lowpass\"\norder = 2\ncutoff_hz = 80\n"
    );
    let spec = spec(&text).unwrap();
    match spec.build() {
        Err(SignalError::Step {
            file,
            line,
            index,
            kind,
            message,
        }) => {
            assert_eq!((file.as_str(), index, kind), (SPEC, 0, "lowpass"));
            assert_eq!(line, line_of(&text, "[[steps]]"));
            assert!(message.contains("Nyquist frequency 50 Hz"), "{message}");
        }
        other => panic!("expected a step error, got {other:?}"),
    }
}

#[test]
fn spec_missing_csv_file_is_an_io_error_naming_the_resolved_path() {
    let dir = temp_dir("spec-missing-csv");
    let text = "[source]\nkind = \"csv\"\nfile = \"nowhere.csv\"\n";
    let s = SignalSpec::from_toml_str("s.toml", text, &dir).unwrap();
    let err = s.build().unwrap_err();
    let want = dir.join("nowhere.csv").display().to_string();
    assert!(
        matches!(&err, SignalError::Csv(CsvError::Io { file, .. }) if *file == want),
        "{err:?}"
    );
    assert!(
        err.to_string().starts_with(&format!("{want}: cannot read")),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn spec_missing_spec_file_is_an_io_error_naming_it() {
    let err = SignalSpec::load(Path::new("/nonexistent/spec.toml")).unwrap_err();
    assert!(
        matches!(&err, SignalError::Io { file, action: "read", .. } if file == "/nonexistent/spec.toml"),
        "{err:?}"
    );
}

#[test]
fn spec_sbg_source_without_file_names_the_key() {
    let m = spec_invalid("[source]\nkind = \"sbg\"\n", 1, "source.file");
    assert!(m.contains("missing"), "{m}");
}

#[test]
fn spec_too_many_samples_is_refused_before_allocating() {
    // Each key is within its own limit (24 h, 10 kHz); together they are 864 M samples.
    let text = SINE
        .replace("duration_s = 2", "duration_s = 86400")
        .replace("[source]", "rate_hz = 10000\n[source]");
    let err = spec(&text).unwrap().build().unwrap_err();
    match &err {
        SignalError::Result { file, message } => {
            assert_eq!(file, SPEC);
            assert_eq!(
                *message,
                format!(
                    "source: a grid of 86400 s at 10000 Hz needs 864000001 samples; \
                     at most {MAX_SAMPLES} are allowed"
                )
            );
        }
        other => panic!("expected a result error, got {other:?}"),
    }
}

#[test]
fn spec_resample_rate_of_a_terahertz_is_refused_naming_the_step() {
    let text = format!("{SINE}\n[[steps]]\nkind = \"resample\"\nrate_hz = 1e12\n");
    match spec(&text).unwrap().build() {
        Err(SignalError::Step {
            line,
            index: 0,
            kind: "resample",
            message,
            ..
        }) => {
            assert_eq!(line, line_of(&text, "[[steps]]"));
            assert!(message.contains("samples; at most"), "{message}");
        }
        other => panic!("expected a step error, got {other:?}"),
    }
}

#[test]
fn spec_time_scale_to_years_is_refused_before_allocating() {
    let text = format!("{SINE}\n[[steps]]\nkind = \"time_scale\"\nfactor = 1e9\n");
    match spec(&text).unwrap().build() {
        Err(SignalError::Result { file, message }) => {
            assert_eq!(file, SPEC);
            assert!(message.contains("samples; at most"), "{message}");
        }
        other => panic!("expected a result error, got {other:?}"),
    }
}

#[test]
fn spec_signal_shorter_than_one_control_period_is_refused() {
    // Found by the signal_csv fuzz target: two rows 10 ms apart resampled to 50 Hz left a
    // one-sample trajectory, which every later stage assumes cannot exist.
    let dir = temp_dir("spec-short");
    std::fs::write(
        dir.join("short.csv"),
        "time_s,pitch_rad\n10,0.01\n10.01,0.02\n",
    )
    .unwrap();
    let text = "rate_hz = 50\n[source]\nkind = \"csv\"\nfile = \"short.csv\"\n";
    let err = SignalSpec::from_toml_str("s.toml", text, &dir)
        .unwrap()
        .build()
        .unwrap_err();
    match err {
        SignalError::Result { file, message } => {
            assert_eq!(file, "s.toml");
            let lasts = 10.01f64 - 10.0;
            assert!(
                message.starts_with(&format!(
                    "the signal lasts {lasts} s, less than one period at 50 Hz"
                )),
                "{message}"
            );
        }
        other => panic!("expected a result error, got {other:?}"),
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

// ---------------------------------------------------------------- CSV files

fn csv(text: &str) -> Result<rigd::signal::Signal, SignalError> {
    csv_signal(&CsvFile::parse("x.csv", text)?)
}

#[test]
fn csv_bad_number_names_line_column_and_text() {
    match csv("time_s,roll_deg\n0,1\n0.1,1.5.2\n") {
        Err(SignalError::Csv(e @ CsvError::BadNumber { .. })) => {
            assert_eq!(
                e.to_string(),
                "x.csv: line 3, column 2 (`roll_deg`): not a number: `1.5.2`"
            );
        }
        other => panic!("expected a bad number, got {other:?}"),
    }
}

#[test]
fn csv_nan_names_line_and_column() {
    match csv("time_s,heave_mm\n0,1\nNaN,2\n") {
        Err(SignalError::Csv(CsvError::BadNumber {
            line: 3,
            column_index: 1,
            column,
            reason,
            ..
        })) => {
            assert_eq!((column.as_str(), reason), ("time_s", "not a finite number"));
        }
        other => panic!("expected a bad number, got {other:?}"),
    }
}

#[test]
fn csv_missing_time_column_names_the_header_line() {
    match csv("# exported\nroll_deg,heave_mm\n1,2\n3,4\n") {
        Err(SignalError::Csv(e @ CsvError::MissingColumn { line: 2, .. })) => {
            assert!(e.to_string().contains("missing column `time_s`"), "{e}");
        }
        other => panic!("expected a missing column, got {other:?}"),
    }
}

#[test]
fn csv_wrong_field_count_names_the_row() {
    match csv("time_s,roll_deg\n0,1\n\n0.1\n") {
        Err(SignalError::Csv(CsvError::FieldCount {
            line: 4,
            expected: 2,
            found: 1,
            ..
        })) => {}
        other => panic!("expected a field count, got {other:?}"),
    }
}

#[test]
fn csv_non_increasing_time_names_the_row_and_time_column() {
    match csv("time_s,sway_m,roll_deg\n0,0,0\n0.2,0,0\n0.1,0,0\n") {
        Err(e @ SignalError::CsvData { .. }) => {
            assert!(
                e.to_string().starts_with(
                    "x.csv: line 4, column 1 (`time_s`): time 0.1 s does not increase"
                ),
                "{e}"
            );
        }
        other => panic!("expected a data error, got {other:?}"),
    }
}

#[test]
fn csv_times_that_merge_after_shifting_to_zero_are_refused_with_their_line() {
    // -1e20 s, 0 s and 1 s are increasing, but 1e20 + 1 rounds to 1e20 once time is
    // counted from the first row: the signal's time would stall.
    match csv("time_s,roll_deg\n-1e20,0\n0,1\n1,2\n") {
        Err(SignalError::CsvData {
            file,
            line: 4,
            column: Some((1, column)),
            message,
        }) => {
            assert_eq!((file.as_str(), column.as_str()), ("x.csv", "time_s"));
            assert!(message.contains("cannot be told apart"), "{message}");
        }
        other => panic!("expected a data error, got {other:?}"),
    }
}

#[test]
fn csv_empty_file_is_named() {
    assert!(matches!(
        csv("# only a comment\n\n"),
        Err(SignalError::Csv(CsvError::Empty { file })) if file == "x.csv"
    ));
}

#[test]
fn csv_duplicate_column_names_the_header_line() {
    assert!(matches!(
        csv("time_s,roll_deg,time_s\n0,1,0\n"),
        Err(SignalError::Csv(CsvError::DuplicateColumn { line: 1, column, .. })) if column == "time_s"
    ));
}

#[test]
fn csv_unknown_column_names_it() {
    match csv("time_s,roll_deg,bounce_m\n0,1,2\n1,2,3\n") {
        Err(SignalError::CsvData {
            line: 1,
            column: Some((3, column)),
            message,
            ..
        }) => {
            assert_eq!(column, "bounce_m");
            assert!(message.contains("unknown DOF `bounce`"), "{message}");
        }
        other => panic!("expected a data error, got {other:?}"),
    }
}

#[test]
fn csv_not_utf8_is_an_io_error_naming_the_file() {
    let dir = temp_dir("csv-utf8");
    let path = dir.join("latin1.csv");
    std::fs::write(&path, b"time_s,roll_deg\n0,1\n1,2 \xb0\n").unwrap();
    let err = CsvFile::read(&path).unwrap_err();
    assert!(matches!(&err, CsvError::Io { file, .. } if *file == path.display().to_string()));
    std::fs::remove_dir_all(&dir).unwrap();
}

// ---------------------------------------------------------------- sbgECom captures

/// Builds the spec `sbg.toml` reading `bytes` as `capture.sbg` with `dofs`, and the error
/// its build gives (the capture file's path, the message).
fn sbg_error(test: &str, bytes: &[u8], dofs: &str) -> (PathBuf, String) {
    let dir = temp_dir(test);
    let capture = dir.join("capture.sbg");
    std::fs::write(&capture, bytes).unwrap();
    let text = format!("[source]\nkind = \"sbg\"\nfile = \"capture.sbg\"\ndofs = {dofs}\n");
    let err = SignalSpec::from_toml_str("sbg.toml", &text, &dir)
        .unwrap()
        .build()
        .unwrap_err();
    let out = match err {
        SignalError::Sbg { file, message } => {
            assert_eq!(file, capture.display().to_string());
            (capture, message)
        }
        other => panic!("expected an sbg error, got {other:?}"),
    };
    std::fs::remove_dir_all(&dir).unwrap();
    out
}

#[test]
fn sbg_empty_capture_says_no_log_was_found() {
    let (_, m) = sbg_error("sbg-empty", b"", "[\"roll\"]");
    assert_eq!(
        m,
        "no sbgECom log found in 0 bytes (not a capture, or a different protocol)"
    );
}

#[test]
fn sbg_pure_garbage_says_no_log_was_found_in_its_bytes() {
    let garbage = sbg_fixtures::garbage(17, 5000);
    assert_eq!(decode_capture(&garbage).counters.frames_accepted, 0);
    let (_, m) = sbg_error("sbg-garbage", &garbage, "[\"roll\"]");
    assert!(m.starts_with("no sbgECom log found in 5000 bytes"), "{m}");
}

#[test]
fn sbg_capture_truncated_inside_its_first_frame_counts_it_and_finds_no_log() {
    let frame = sbg_fixtures::log_frame(&Log::EkfEuler(sbg_fixtures::worked_euler()));
    let cut = &frame[..frame.len() - 3];
    let c = decode_capture(cut);
    assert_eq!((c.counters.truncated_frames, c.logs.len()), (1, 0));
    let (_, m) = sbg_error("sbg-cut-frame", cut, "[\"roll\"]");
    assert!(
        m.starts_with(&format!("no sbgECom log found in {} bytes", cut.len())),
        "{m}"
    );
}

#[test]
fn sbg_capture_truncated_before_heave_converged_names_the_channel() {
    let log = synthetic_field_log(&FieldLogConfig::hongze_stand_in(6.0, 3)).unwrap();
    let bytes = log.to_sbg_bytes();
    // 1.5 s of 6 s, cut in the middle of a frame; heave converges after 2 s.
    let cut = &bytes[..bytes.len() / 4 + 7];
    assert_eq!(decode_capture(cut).counters.truncated_frames, 1);
    let (_, m) = sbg_error("sbg-truncated", cut, "[\"roll\", \"heave\"]");
    assert!(m.starts_with("heave: no usable SHIP_MOTION record"), "{m}");
}

#[test]
fn sbg_capture_without_ekf_euler_for_roll_names_the_log() {
    let mut bytes = Vec::new();
    for k in 0..50u32 {
        let ship = sbg_fixtures::ship(1_000_000 + k * 20_000, 0.01);
        assert!(ship.status.heave_valid());
        encode::log_frame(&Log::ShipMotion(ship), &mut bytes);
    }
    let (_, m) = sbg_error("sbg-no-euler", &bytes, "[\"roll\", \"heave\"]");
    assert_eq!(
        m,
        "roll: no usable EKF_EULER record in the capture (0 records)"
    );
}

#[test]
fn sbg_capture_whose_time_runs_backwards_names_the_log_and_time() {
    let mut bytes = Vec::new();
    for ts in [1_000_000u32, 1_005_000, 1_010_000, 1_007_000, 1_015_000] {
        encode::log_frame(&Log::EkfEuler(sbg_fixtures::euler(ts, 0.01)), &mut bytes);
    }
    let (_, m) = sbg_error("sbg-backwards", &bytes, "[\"roll\"]");
    assert!(
        m.starts_with("EKF_EULER time stamps do not increase at t = 0.007000 s"),
        "{m}"
    );
}

#[test]
fn sbg_capture_of_microsecond_records_over_half_an_hour_is_refused_before_allocating() {
    // The median interval is 1 µs, so the 30 min span would need 1.8 G grid samples.
    let mut bytes = Vec::new();
    for ts in [
        1_000_000u32,
        1_000_001,
        1_000_002,
        1_000_003,
        1_000_004,
        1_801_000_004,
    ] {
        encode::log_frame(&Log::EkfEuler(sbg_fixtures::euler(ts, 0.01)), &mut bytes);
    }
    let (_, m) = sbg_error("sbg-micro", &bytes, "[\"roll\"]");
    assert!(
        m.starts_with("1800.000 s of EKF_EULER at its median interval of 0.000001 s needs")
            && m.ends_with(&format!("samples; at most {MAX_SAMPLES} are allowed")),
        "{m}"
    );
}

// ---------------------------------------------------------------- Modbus replies

/// Answers one poll of `settings` with `reply` (the CRC is appended) over an in-memory
/// stream, then closes it; returns what the client made of it.
async fn poll_with_reply(settings: PollSettings, reply: &[u8]) -> DaqError {
    let mut frame = reply.to_vec();
    let mut crc = 0xFFFFu16;
    for &b in reply {
        crc ^= u16::from(b);
        for _ in 0..8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ 0xA001
            } else {
                crc >> 1
            };
        }
    }
    frame.extend_from_slice(&crc.to_le_bytes());
    let (client_end, mut device_end) = tokio::io::duplex(1024);
    let device = tokio::spawn(async move {
        let mut request = [0u8; 8];
        device_end.read_exact(&mut request).await.unwrap();
        device_end.write_all(&frame).await.unwrap();
        request
    });
    let mut client = DaqClient::attach(client_end, settings);
    let err = client.read().await.unwrap_err();
    let request = device.await.unwrap();
    assert_eq!(
        &request[..2],
        &[settings.slave_id, settings.function_code()]
    );
    err
}

fn lvdt_settings() -> PollSettings {
    PollSettings {
        slave_id: 7,
        register: 100,
        register_kind: RegisterKind::Holding,
        register_type: RegisterType::I16,
        word_order: WordOrder::Abcd,
        timeout: Duration::from_secs(2),
    }
}

#[tokio::test]
async fn modbus_reply_with_fewer_registers_than_asked_is_a_protocol_failure_not_a_panic() {
    // Found by the modbus_response fuzz target: byte count 0 for a one-register read made
    // tokio-modbus's read_holding_registers fail a debug assertion.
    match poll_with_reply(lvdt_settings(), &[7, 0x03, 0x00]).await {
        DaqError::Link(e @ LinkFailure::Protocol { slave: 7, .. }) => {
            assert_eq!(
                e.to_string(),
                "mismatched reply from slave 7: i16 value needs 1 register(s), got 0"
            );
        }
        other => panic!("expected a protocol failure, got {other:?}"),
    }
}

#[tokio::test]
async fn modbus_exception_reply_is_a_device_refusal_naming_slave_and_code() {
    match poll_with_reply(lvdt_settings(), &[7, 0x83, 0x02]).await {
        DaqError::Exception(e) => {
            assert_eq!(
                (e.slave, e.function, e.code),
                (7, 0x03, ExceptionCode::ILLEGAL_DATA_ADDRESS)
            );
            assert!(e.to_string().contains("illegal data address"), "{e}");
        }
        other => panic!("expected an exception, got {other:?}"),
    }
}

#[tokio::test]
async fn modbus_reply_from_another_slave_is_a_protocol_failure() {
    match poll_with_reply(lvdt_settings(), &[9, 0x03, 0x02, 0x12, 0x34]).await {
        DaqError::Link(e @ LinkFailure::Protocol { slave: 7, .. }) => {
            assert!(e.to_string().contains("header mismatch"), "{e}");
        }
        other => panic!("expected a protocol failure, got {other:?}"),
    }
}

// ---------------------------------------------------------------- API request lines

fn api_error(line: &[u8]) -> (Option<u64>, ErrorCode, String) {
    let bad = decode_request(line).unwrap_err();
    (bad.id, bad.error.code, bad.error.message)
}

#[test]
fn api_malformed_json_is_malformed_naming_the_column() {
    let line = br#"{"id":1,"type":"estop""#;
    let (id, code, m) = api_error(line);
    assert_eq!((id, code), (None, ErrorCode::Malformed));
    // The object is cut off: the parser names where the line ended.
    let at = format!("line 1 column {}", line.len());
    assert!(
        m.starts_with("not valid JSON: EOF while parsing an object") && m.ends_with(&at),
        "{m}"
    );
}

#[test]
fn api_unknown_request_echoes_the_id_and_lists_the_known_types() {
    let (id, code, m) = api_error(br#"{"id":2,"type":"self_destruct"}"#);
    assert_eq!((id, code), (Some(2), ErrorCode::UnknownRequest));
    assert!(
        m.contains("`self_destruct`") && m.contains("start_run"),
        "{m}"
    );
}

#[test]
fn api_missing_field_names_the_request_and_field() {
    let (id, code, m) = api_error(br#"{"id":3,"type":"hello"}"#);
    assert_eq!((id, code), (Some(3), ErrorCode::Malformed));
    assert!(
        m.starts_with("hello: ") && m.contains("missing field `protocol`"),
        "{m}"
    );
    let (id, code, m) = api_error(br#"{"type":"status"}"#);
    assert_eq!((id, code), (None, ErrorCode::Malformed));
    assert_eq!(m, "missing field `id`");
}

#[test]
fn api_out_of_range_value_names_the_field() {
    let (id, code, m) = api_error(br#"{"id":4,"type":"list_runs","limit":0}"#);
    assert_eq!((id, code), (Some(4), ErrorCode::Malformed));
    assert_eq!(m, "list_runs: limit = 0 must be between 1 and 1000");
}

#[test]
fn api_deeply_nested_json_is_malformed_not_a_stack_overflow() {
    // Within the line limit, but nested far deeper than any request.
    let mut line = br#"{"id":5,"type":"hello","protocol":1,"client":"#.to_vec();
    let depth = (MAX_REQUEST_LINE_BYTES - line.len() - 1) / 2;
    line.extend(std::iter::repeat_n(b'[', depth));
    line.extend(std::iter::repeat_n(b']', depth));
    line.push(b'}');
    assert!(line.len() <= MAX_REQUEST_LINE_BYTES);
    let (id, code, m) = api_error(&line);
    assert_eq!((id, code), (None, ErrorCode::Malformed));
    assert!(m.contains("recursion limit exceeded"), "{m}");
}

// ---------------------------------------------------------------- the table

/// Every test named in `tests/it/BAD_INPUT.md` exists in the test sources, and every test of
/// this file is in the table.
#[test]
fn every_test_named_in_the_table_exists() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    // The table, this file and the other test modules it names (`file.rs::test`, relative
    // to the table's folder).
    let tests = root.join("tests/it");
    let table = std::fs::read_to_string(tests.join("BAD_INPUT.md")).unwrap();
    let mut sources = String::new();
    for dir in [tests.clone(), root.join("hil-tests")] {
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "rs") {
                sources.push_str(&std::fs::read_to_string(&path).unwrap());
            }
        }
    }
    // `fn name(` also matches the tests inside `proptest!` blocks, which take arguments.
    let defined = |name: &str| sources.contains(&format!("fn {name}("));
    // Test names sit in the last column as `file.rs::name` in backticks.
    let mut named = Vec::new();
    for row in table.lines().filter(|l| l.starts_with('|')) {
        let last = row.trim_end_matches('|').rsplit('|').next().unwrap_or("");
        for cell in last.split('`').skip(1).step_by(2) {
            if let Some((file, name)) = cell.split_once("::") {
                assert!(
                    tests.join(file).exists(),
                    "{file} in the table does not exist"
                );
                assert!(
                    defined(name),
                    "test `{name}` named in BAD_INPUT.md does not exist"
                );
                named.push(name.to_string());
            }
        }
    }
    assert!(
        named.len() >= 40,
        "only {} tests found in the table",
        named.len()
    );
    let this = std::fs::read_to_string(tests.join("bad_input.rs")).unwrap();
    let mut lines = this.lines();
    while let Some(line) = lines.next() {
        if line != "#[test]" && line != "#[tokio::test]" {
            continue;
        }
        let signature = lines.next().unwrap();
        let name = signature
            .trim_start_matches("async ")
            .trim_start_matches("fn ")
            .split('(')
            .next()
            .unwrap();
        if name != "every_test_named_in_the_table_exists" {
            assert!(
                named.iter().any(|n| n == name),
                "test `{name}` of bad_input.rs is missing from BAD_INPUT.md"
            );
        }
    }
}
