//! Arbitrary UTF-8 through `RigConfig::from_toml_str`: every input ends in a config or in an
//! error that names the file and, for parse errors, a line and column inside the text.

#![no_main]

use libfuzzer_sys::fuzz_target;
use rigd::config::{ConfigError, RigConfig};

const FILE: &str = "fuzz.toml";

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    match RigConfig::from_toml_str(FILE, text) {
        Ok(config) => {
            // A valid config is usable: derived figures are computed without panicking.
            assert!(config.control_period_s() > 0.0);
            let _ = config.cyclic_bus_load();
        }
        Err(e) => {
            let message = e.to_string();
            assert!(message.starts_with(FILE), "{message}");
            match e {
                ConfigError::Parse { line, column, .. } => {
                    let lines = text.split('\n').count();
                    assert!(line <= lines, "line {line} of {lines}");
                    assert!(line == 0 || column >= 1);
                }
                ConfigError::Invalid { problems, .. } => {
                    assert!(!problems.is_empty());
                    assert!(problems.iter().all(|p| !p.key.is_empty()), "{message}");
                }
                ConfigError::Io { .. } => panic!("no I/O when parsing text"),
            }
        }
    }
});
