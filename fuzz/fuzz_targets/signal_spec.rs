//! Arbitrary UTF-8 through `SignalSpec::from_toml_str`, and every spec that validates and
//! is small enough (synthetic, or the short `x.csv` / `x.sbg` files next to it) through
//! `build`: errors name the spec or data file, a built trajectory is finite.
//!
//! Specs resolve files against a scratch folder holding `x.csv` (2 s of roll and heave at
//! 100 Hz) and `x.sbg` (6 s of the synthetic field log), so seeds can name them.

#![no_main]

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;
use rigd::signal::field_log::{FieldLogConfig, synthetic_field_log};
use rigd::signal::{Dof, SignalError, SignalSpec, Source};

const FILE: &str = "fuzz.toml";

/// Largest synthetic source built per input, samples (keeps every run fast).
const MAX_SAMPLES: f64 = 20_000.0;

fn data_dir() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("rigd-fuzz-spec-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("scratch folder");
        let mut csv = String::from("time_s,roll_deg,heave_mm\n");
        for k in 0..=200 {
            let t = f64::from(k) / 100.0;
            let x = (std::f64::consts::TAU * t).sin();
            csv.push_str(&format!("{t},{},{}\n", 2.0 * x, 10.0 * x));
        }
        std::fs::write(dir.join("x.csv"), csv).expect("x.csv");
        let log = synthetic_field_log(&FieldLogConfig::hongze_stand_in(6.0, 7)).expect("log");
        std::fs::write(dir.join("x.sbg"), log.to_sbg_bytes()).expect("x.sbg");
        dir
    })
}

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let spec = match SignalSpec::from_toml_str(FILE, text, data_dir()) {
        Ok(s) => s,
        Err(e) => {
            assert!(e.to_string().starts_with(FILE), "{e}");
            match e {
                SignalError::Parse { line, .. } | SignalError::Invalid { line, .. } => {
                    assert!(line <= text.split('\n').count(), "line {line}");
                }
                other => panic!("parsing gave a non-parse error: {other:?}"),
            }
            return;
        }
    };
    let small = match &spec.source {
        Source::Synthetic { duration_s, .. } => duration_s * spec.rate_hz <= MAX_SAMPLES,
        Source::Csv { .. } | Source::Sbg { .. } => true,
    };
    if !small {
        return;
    }
    match spec.build() {
        Ok(t) => {
            assert!(t.len() >= 2);
            for d in Dof::ALL {
                assert!(t.column(d).iter().all(|v| v.is_finite()), "{d} not finite");
            }
        }
        Err(e) => {
            let m = e.to_string();
            // The spec, or a data file resolved against the spec's folder.
            let dir = data_dir().display().to_string();
            assert!(m.starts_with(FILE) || m.starts_with(&dir), "{m}");
        }
    }
});
