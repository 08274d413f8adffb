//! Property tests of the parsers of outside input: arbitrary text, and random edits of the
//! shipped files, never panic the rig-config loader, the CSV reader and CSV signal source,
//! the signal-spec parser, or the Modbus register decoder; every error names its file, and
//! whatever is accepted keeps the invariants of its type. (The sbgECom frame decoder has
//! its own, `tests/it/sbg_props.rs`; the fuzz targets in `fuzz/` push the same entry points
//! much further.)

// Test code: a failed unwrap is a failed test.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;

use proptest::prelude::*;
use rigd::config::{ConfigError, RegisterType, RigConfig, WordOrder};
use rigd::csv::CsvFile;
use rigd::drivers::modbus::registers::{MAX_REGISTERS, decode, encode};
use rigd::drivers::modbus::{RawValue, RegisterWords};
use rigd::signal::csv_source::csv_signal;
use rigd::signal::{SignalError, SignalSpec, Source};

const LAB: &str = include_str!("../../rig-configs/lab-hexapod.toml");
const SPECS: [&str; 4] = [
    include_str!("../../drive-signals/roll-sine-0.5hz.toml"),
    include_str!("../../drive-signals/heave-sweep-0.1-3hz.toml"),
    include_str!("../../drive-signals/iso8608-class-c-7kmh.toml"),
    include_str!("../../drive-signals/hongze-synthetic-replay.toml"),
];

/// Text made of what TOML and CSV files are made of, so random text gets past the first
/// token more often than arbitrary Unicode would.
fn file_text(max: usize) -> impl Strategy<Value = String> {
    let tokens = prop::sample::select(vec![
        "\n",
        " ",
        ",",
        "=",
        "[",
        "]",
        "[[",
        "]]",
        "\"",
        "'",
        "#",
        ".",
        "-",
        "+",
        "_",
        "{",
        "}",
        "0",
        "1",
        "9",
        "0.5",
        "1e3",
        "1e400",
        "-0",
        "nan",
        "inf",
        "-inf",
        "true",
        "18446744073709551616",
        "time_s",
        "roll_deg",
        "heave_mm",
        "sway_m",
        "pitch_rad",
        "kind",
        "source",
        "steps",
        "synthetic",
        "csv",
        "sine",
        "lowpass",
        "dof",
        "roll",
        "é",
        "\u{feff}",
        "\r\n",
        "\t",
    ]);
    prop::collection::vec(tokens, 0..max).prop_map(|t| t.concat())
}

/// Rounds `i` down to a character boundary of `text`.
fn boundary(text: &str, mut i: usize) -> usize {
    i = i.min(text.len());
    while !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// `text` with up to three spans replaced by `insert`s (positions and lengths scaled to
/// the text), the way a careless edit breaks a file.
fn edited(text: &str, edits: &[(f64, usize, String)]) -> String {
    let mut out = text.to_string();
    for (at, len, insert) in edits {
        let start = boundary(&out, (at * out.len() as f64) as usize);
        let end = boundary(&out, start + len);
        out.replace_range(start..end, insert);
    }
    out
}

fn edits() -> impl Strategy<Value = Vec<(f64, usize, String)>> {
    prop::collection::vec((0.0..1.0f64, 0usize..40, file_text(4)), 1..4)
}

/// The config loader's contract on any text.
fn check_config(text: &str) {
    match RigConfig::from_toml_str("x.toml", text) {
        Ok(c) => assert!(c.control_period_s() > 0.0),
        Err(e) => {
            let shown = e.to_string();
            assert!(shown.starts_with("x.toml"), "{shown}");
            match e {
                ConfigError::Parse { line, .. } => {
                    assert!(line <= text.split('\n').count(), "{shown}");
                }
                ConfigError::Invalid { problems, .. } => {
                    assert!(!problems.is_empty());
                    // One line per problem, each naming the file and a key.
                    for (p, l) in problems.iter().zip(shown.lines()) {
                        assert!(l.starts_with(&format!("x.toml: {}", p.key)), "{l}");
                    }
                }
                ConfigError::Io { .. } => panic!("I/O error without I/O: {shown}"),
            }
        }
    }
}

/// The CSV reader's and CSV source's contract on any text.
fn check_csv(text: &str) {
    let file = match CsvFile::parse("x.csv", text) {
        Ok(f) => f,
        Err(e) => {
            assert!(e.to_string().starts_with("x.csv: "), "{e}");
            return;
        }
    };
    assert!(
        file.rows
            .iter()
            .all(|r| r.fields.len() == file.headers.len())
    );
    let columns: Vec<&str> = file.headers.iter().map(String::as_str).collect();
    match file.numeric_columns(&columns) {
        Ok(cols) => assert!(cols.iter().flatten().all(|v| v.is_finite())),
        Err(e) => assert!(e.to_string().starts_with("x.csv: line "), "{e}"),
    }
    match csv_signal(&file) {
        Ok(s) => {
            assert_eq!(s.time_s.first(), Some(&0.0));
            s.validate().unwrap();
        }
        Err(e) => {
            assert!(e.to_string().starts_with("x.csv: "), "{e}");
            assert!(
                matches!(e, SignalError::Csv(_) | SignalError::CsvData { .. }),
                "{e:?}"
            );
        }
    }
}

/// The spec parser's contract on any text; small synthetic specs are built too.
fn check_spec(text: &str) {
    match SignalSpec::from_toml_str("x.toml", text, Path::new("/nonexistent")) {
        Ok(spec) => {
            let samples = match &spec.source {
                Source::Synthetic { duration_s, .. } => duration_s * spec.rate_hz,
                Source::Csv { .. } | Source::Sbg { .. } => 0.0,
            };
            if samples <= 5_000.0 {
                match spec.build() {
                    Ok(t) => assert!(t.len() >= 2),
                    Err(e) => {
                        let shown = e.to_string();
                        assert!(
                            shown.starts_with("x.toml") || shown.starts_with("/nonexistent/"),
                            "{shown}"
                        );
                    }
                }
            }
        }
        Err(e) => {
            let shown = e.to_string();
            assert!(shown.starts_with("x.toml:"), "{shown}");
            assert!(
                matches!(e, SignalError::Parse { .. } | SignalError::Invalid { .. }),
                "{e:?}"
            );
        }
    }
}

fn register_type() -> impl Strategy<Value = RegisterType> {
    prop::sample::select(vec![
        RegisterType::U16,
        RegisterType::I16,
        RegisterType::F32,
    ])
}

fn word_order() -> impl Strategy<Value = WordOrder> {
    prop::sample::select(vec![WordOrder::Abcd, WordOrder::Cdab])
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn config_loader_never_panics_on_arbitrary_text(text in any::<String>()) {
        check_config(&text);
    }

    #[test]
    fn config_loader_never_panics_on_toml_like_text(text in file_text(200)) {
        check_config(&text);
    }

    #[test]
    fn config_loader_never_panics_on_an_edited_lab_config(e in edits()) {
        check_config(&edited(LAB, &e));
    }

    #[test]
    fn csv_reader_never_panics_on_csv_like_text(text in file_text(120)) {
        check_csv(&text);
    }

    #[test]
    fn csv_reader_never_panics_on_numbers_of_any_size(
        rows in prop::collection::vec((any::<f64>(), any::<f64>()), 0..30),
        header in prop::sample::select(vec!["time_s,roll_deg", "time_s,heave_mm", "roll_deg,time_s"]),
    ) {
        let mut text = format!("{header}\n");
        for (a, b) in rows {
            text.push_str(&format!("{a},{b}\n"));
        }
        check_csv(&text);
    }

    #[test]
    fn spec_parser_never_panics_on_arbitrary_text(text in any::<String>()) {
        check_spec(&text);
    }

    #[test]
    fn spec_parser_never_panics_on_an_edited_shipped_spec(
        which in 0..SPECS.len(),
        e in edits(),
    ) {
        check_spec(&edited(SPECS[which], &e));
    }

    #[test]
    fn register_decoder_refuses_wrong_counts_and_inverts_encode(
        words in prop::collection::vec(any::<u16>(), 0..5),
        ty in register_type(),
        order in word_order(),
    ) {
        let needed = usize::from(ty.register_count());
        match decode(&words, ty, order) {
            Ok(raw) => {
                prop_assert_eq!(words.len(), needed);
                let back = encode(raw, ty, order);
                if !matches!(raw, RawValue::Volts(v) if v.is_nan()) {
                    prop_assert_eq!(back.as_slice(), &words[..]);
                }
            }
            Err(e) => {
                prop_assert_ne!(words.len(), needed);
                prop_assert_eq!((e.expected, e.got), (needed, words.len()));
            }
        }
        match RegisterWords::from_slice(&words) {
            Some(w) => prop_assert_eq!(w.as_slice(), &words[..]),
            None => prop_assert!(words.len() > MAX_REGISTERS),
        }
    }
}
