//! Arbitrary text through `csv::CsvFile::parse` and the drive-signal CSV source
//! (`signal::csv_source::csv_signal`), then — for short signals — into a trajectory. Errors
//! must name the file; a signal the source accepts must satisfy the `Signal` invariants
//! (finite values, strictly increasing time from 0 s).

#![no_main]

use libfuzzer_sys::fuzz_target;
use rigd::csv::{CsvError, CsvFile};
use rigd::signal::csv_source::csv_signal;
use rigd::signal::{SignalError, Trajectory};

const FILE: &str = "fuzz.csv";

/// Longest trajectory built per input, samples (keeps every run fast).
const MAX_SAMPLES: f64 = 20_000.0;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let file = match CsvFile::parse(FILE, text) {
        Ok(f) => f,
        Err(e) => {
            assert!(e.to_string().starts_with(FILE), "{e}");
            if let CsvError::FieldCount { line, .. } | CsvError::DuplicateColumn { line, .. } = e {
                assert!(line >= 1 && line <= text.lines().count(), "line {line}");
            }
            return;
        }
    };
    assert!(
        file.rows
            .iter()
            .all(|r| r.fields.len() == file.headers.len())
    );
    let columns: Vec<&str> = file.headers.iter().map(String::as_str).collect();
    if let Err(e) = file.numeric_columns(&columns) {
        assert!(e.to_string().starts_with(FILE), "{e}");
    }
    let signal = match csv_signal(&file) {
        Ok(s) => s,
        Err(e) => {
            assert!(e.to_string().starts_with(FILE), "{e}");
            assert!(
                matches!(e, SignalError::Csv(_) | SignalError::CsvData { .. }),
                "{e:?}"
            );
            return;
        }
    };
    assert!(signal.len() >= 2);
    assert_eq!(signal.time_s[0], 0.0);
    if let Err(e) = signal.validate() {
        panic!("the CSV source returned an invalid signal: {e}");
    }
    let rate_hz = 50.0;
    if signal.duration_s() * rate_hz <= MAX_SAMPLES {
        match Trajectory::from_signal(&signal, rate_hz, [0.0, 0.0, 1.0]) {
            Ok(t) => assert!(t.len() >= 2),
            Err(e) => assert!(!e.0.is_empty()),
        }
    }
});
